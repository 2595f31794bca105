"""Logging off the episode's critical path: a worker thread, and JPEG encoding with OpenCV.

rerun's own ``Image.compress`` encodes in Python through Pillow (about 27 ms for a 320x240 frame
on the project's loaded 2-core machine); OpenCV's libjpeg-turbo takes a few ms and releases the
GIL. Each logging call of an episode (building rerun archetypes is Python work, 0.1-0.5 ms a
call) goes to :class:`LogWorker` and runs there in order; :meth:`LogWorker.drain` waits for all
of them and the recorder calls it before closing. An error on the worker is kept and raised by
the next :meth:`~LogWorker.drain`, never lost.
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


class LogWorker:
    """One thread that runs the recording's logging calls in the order they were submitted.

    The episode thread hands each call over and goes on; the worker runs it (rerun's clock is
    thread-local, and only the worker sets it, so times stay consistent). With ``threaded``
    False every call runs at once on the caller's thread."""

    def __init__(self, threaded: bool = True):
        self.error: BaseException | None = None
        self.jobs: queue.Queue | None = queue.Queue() if threaded else None
        self.thread: threading.Thread | None = None
        if threaded:
            self.thread = threading.Thread(target=self._work, name="rrd-log", daemon=True)
            self.thread.start()

    def call(self, fn, *args, **kwargs) -> None:
        """Run ``fn(*args, **kwargs)`` on the worker (now, when there is none)."""
        if self.thread is None:
            fn(*args, **kwargs)
        else:
            self.jobs.put((fn, args, kwargs))

    def _work(self) -> None:
        while True:
            job = self.jobs.get()
            try:
                if job is _STOP:
                    return
                if self.error is None:  # after a failure the rest is skipped, then reported
                    fn, args, kwargs = job
                    fn(*args, **kwargs)
            except BaseException as exc:  # kept for drain(); the worker must not die silently
                self.error = exc
            finally:
                self.jobs.task_done()

    def drain(self) -> None:
        """Wait until every submitted call ran; raise the worker's error if one happened."""
        if self.jobs is not None and self.thread is not None:
            self.jobs.join()
        if self.error is not None:
            error, self.error = self.error, None
            raise RuntimeError(f"the recording could not log everything: {error}") from error

    def stop(self) -> None:
        """Drain, then end the worker thread (later calls run at once). Idempotent."""
        try:
            self.drain()
        finally:
            if self.thread is not None and self.thread.is_alive():
                self.jobs.put(_STOP)
                self.thread.join(timeout=30)
            self.thread = None
