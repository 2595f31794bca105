"""Camera frames to a recording off the episode's critical path: JPEG with OpenCV, on a thread.

rerun's own ``Image.compress`` encodes in Python through Pillow (about 27 ms for a 320x240 frame
on the project's 2-core machine); OpenCV's libjpeg-turbo takes a few ms and releases the GIL.
The episode thread hands a frame over with the times it belongs to and goes on; the worker
encodes it and logs it with those times (rerun's clock is thread-local, so it sets its own).
:meth:`FrameEncoder.drain` waits for every queued frame; the recorder calls it before closing.
An encoding error is kept and raised by the next :meth:`~FrameEncoder.drain`, never lost.
"""

from __future__ import annotations

import queue
import threading

import numpy as np
import rerun as rr

_STOP = object()


def encode_jpeg(frame: np.ndarray, quality: int) -> bytes:
    """JPEG bytes of an HxWx3 RGB uint8 frame."""
    import cv2

    rgb = np.ascontiguousarray(np.asarray(frame, dtype=np.uint8)[..., :3])
    ok, buf = cv2.imencode(".jpg", rgb[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise RuntimeError("OpenCV could not encode the frame as JPEG")
    return buf.tobytes()


def image_archetype(frame: np.ndarray, quality: int):
    """The frame as a rerun archetype: an encoded JPEG, or raw RGB with ``quality`` 0."""
    if quality <= 0:
        return rr.Image(np.ascontiguousarray(np.asarray(frame, dtype=np.uint8)[..., :3]))
    return rr.EncodedImage(contents=encode_jpeg(frame, quality), media_type="image/jpeg")


class FrameEncoder:
    """A worker thread that encodes frames and logs them to ``stream`` at given times."""

    def __init__(self, stream: rr.RecordingStream, quality: int, threaded: bool = True):
        self.stream, self.quality = stream, int(quality)
        self.error: BaseException | None = None
        self.jobs: queue.Queue | None = queue.Queue() if threaded else None
        self.thread: threading.Thread | None = None
        if threaded:
            self.thread = threading.Thread(target=self._work, name="rrd-frames", daemon=True)
            self.thread.start()

    def submit(self, path: str, frame: np.ndarray, times: dict) -> None:
        """Log ``frame`` at ``path`` with ``times`` ({timeline: (kind, value)}) once encoded."""
        job = (path, np.array(frame, dtype=np.uint8, copy=True), dict(times))
        if self.jobs is None:
            self._log(*job)
        else:
            self.jobs.put(job)

    def _log(self, path: str, frame: np.ndarray, times: dict) -> None:
        for timeline, (kind, value) in times.items():
            self.stream.set_time(timeline, **{kind: value})
        self.stream.log(path, image_archetype(frame, self.quality))

    def _work(self) -> None:
        while True:
            job = self.jobs.get()
            try:
                if job is _STOP:
                    return
                if self.error is None:
                    self._log(*job)
            except BaseException as exc:  # kept for drain(); the worker must not die silently
                self.error = exc
            finally:
                self.jobs.task_done()

    def drain(self) -> None:
        """Wait until every submitted frame is logged; raise a worker error if one happened."""
        if self.jobs is not None:
            self.jobs.join()
        if self.error is not None:
            error, self.error = self.error, None
            raise RuntimeError(f"a camera frame could not be logged: {error}") from error

    def stop(self) -> None:
        """Drain, then end the worker thread. Idempotent."""
        try:
            self.drain()
        finally:
            if self.thread is not None and self.thread.is_alive():
                self.jobs.put(_STOP)
                self.thread.join(timeout=30)
            self.thread = None
