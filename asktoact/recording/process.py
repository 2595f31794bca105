"""A run's recording logged from a process of its own: the default of ``demo``, ``run`` and
``bench logging``.

Why a process and not only a thread: each logging call is Python work inside rerun-sdk
(building an archetype costs 40 us for a ``Scalars`` and 0.7 ms for a ``BarChart``), plus the
JPEG encode and the after-action render, about 12 ms of CPU per demo episode. On a worker thread
of the run's own process that work holds the GIL the episode thread needs, so it adds to the
episode's wall time almost one for one, even with a free core (``bench logging`` on the idle
2-core machine: +49% to +56%). In a process of its own it runs beside the episode on the other
core, at idle priority (:func:`_background`); the episode thread only pickles the calls into a
pipe, an episode's in two writes (:data:`FLUSH_AFTER`; a raw frame is one copy), and at close
renders the last after-action frame itself while the process catches up.

One logging process serves every recording of the Python process that started it, one after
another or several at once. It starts with the first recording (``python -m
asktoact.recording.process``, so no ``__main__`` is re-imported), ignores Ctrl-C (the run closes
its recording after an interruption; SIGTERM alike), and ends when its parent does: the call
pipe closes (or, if a process that inherited the pipe keeps it open, the parent's pid changes:
:func:`asktoact.lifetime.watch_parent`), the process deletes the temporary files of recordings
never closed, and exits without a word. Calls go over one
pipe, enlarged to 1 MiB on Linux so that a frame does not wait for the process to read it; the
replies (a live stream's URLs, the outcome of ``close``, CPU seconds for the bench) come back
over another. The process keeps the :class:`~asktoact.recording.recorder.Recorder` of each
recording and calls it exactly as the run's thread would.
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import threading
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from asktoact.errors import ArtifactError
from asktoact.interrupts import at_exit, note
from asktoact.lifetime import watch_parent
from asktoact.recording.config import RecordingConfig
from asktoact.recording.interface import EpisodeRecorder

PIPE_BYTES = 1 << 20  # F_SETPIPE_SZ of the call pipe (Linux; elsewhere the system's default)
_F_SETPIPE_SZ = 1031
REMOTE_CALLS = frozenset({"begin_episode", "log_candidates", "log_parts", "log_decision", "log_answer",
                          "log_action", "log_speech", "log_scene", "log_world", "log_robot", "_log_execution",
                          "_settle", "end_episode"})  # fmt: skip
"""The recorder methods the logging process runs when a :class:`ProcessRecorder` sends them
(its explicit methods send these; any other name on the pipe is ignored)."""
FLUSH_AFTER = frozenset({"log_action", "end_episode", "close"})
"""Where a file-only recording writes its batch: before the motion (the command, its frame and
the decision are logged while the robot moves) and at the episode's end."""
MAX_BATCH = 64  # calls; a longer batch is written at once


class ProcessStartError(ArtifactError):
    """The logging process could not be started."""


def _widen(fd: int) -> None:
    try:
        import fcntl

        fcntl.fcntl(fd, _F_SETPIPE_SZ, PIPE_BYTES)
    except (ImportError, OSError):  # not Linux, or over /proc/sys/fs/pipe-max-size
        pass


class LoggingProcess:
    """The process that runs the recorders, and the two pipes to it (see the module doc)."""

    def __init__(self):
        from multiprocessing.connection import Connection

        calls_r, calls_w = os.pipe()
        replies_r, replies_w = os.pipe()
        _widen(calls_w)
        cmd = [sys.executable, "-m", "asktoact.recording.process", str(calls_r), str(replies_w)]
        env = {
            **os.environ,
            "RERUN_ANALYTICS": os.environ.get("RERUN_ANALYTICS", "false"),
            "LP_NUM_THREADS": "1",
        }  # Mesa llvmpipe: its renders need no second thread
        try:  # what it prints goes to stderr: the run's stdout stays machine-readable
            self.proc = subprocess.Popen(
                cmd, pass_fds=(calls_r, replies_w), env=env, stdin=subprocess.DEVNULL, stdout=2
            )
        except OSError as exc:
            os.close(calls_w)
            os.close(replies_r)
            raise ProcessStartError(f"could not start the logging process ({exc})") from None
        finally:
            os.close(calls_r)
            os.close(replies_w)
        self.calls, self.replies = (
            Connection(calls_w, readable=False),
            Connection(replies_r, writable=False),
        )
        self.lock = threading.Lock()
        self.inbox: dict[tuple, object] = {}  # replies read while waiting for another one
        self.next_id = 0

    @property
    def alive(self) -> bool:
        return self.proc.poll() is None and not self.calls.closed

    def send(self, rid: int, calls: list[tuple]) -> None:
        """Hand calls ``(name, args, kwargs)`` of recorder ``rid`` to the process, in one write;
        an OSError when it is gone."""
        data = pickle.dumps((rid, calls), protocol=pickle.HIGHEST_PROTOCOL)
        with self.lock:
            self.calls.send_bytes(data)

    def wait(self, kind: str, rid: int):
        """The reply ``kind`` for recorder ``rid``; an ArtifactError when the process ended."""
        while (kind, rid) not in self.inbox:
            if self.replies.poll(0.5):
                try:
                    k, r, value = pickle.loads(self.replies.recv_bytes())
                except (EOFError, OSError):
                    raise ArtifactError(self.ended()) from None
                self.inbox[(k, r)] = value
            elif self.proc.poll() is not None:
                raise ArtifactError(self.ended())
        return self.inbox.pop((kind, rid))

    def ended(self) -> str:
        code = self.proc.poll()
        return f"the logging process ended (exit code {code})"

    def stop(self) -> None:
        """Close the call pipe (the process finishes what it was given and exits) and wait."""
        if not self.calls.closed:
            self.calls.close()
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.replies.close()


_PROCESS: LoggingProcess | None = None
_START = threading.Lock()


def logging_process() -> LoggingProcess:
    """The Python process's logging process, started now when there is none alive."""
    global _PROCESS
    with _START:
        if _PROCESS is None or not _PROCESS.alive:
            _PROCESS = LoggingProcess()
            at_exit(_PROCESS.stop)  # with Ctrl-C deferred, so it cannot be cut short
        return _PROCESS


class ProcessRecorder:
    """The :class:`~asktoact.recording.recorder.Recorder` interface, logged from the logging
    process. The sim-time spans of the episodes are kept here too (``demo`` reads them)."""

    def __init__(self, config: RecordingConfig):
        from dataclasses import replace

        if config.path is not None:  # the one error a Recorder raises at once: a bad folder
            Path(config.path).parent.mkdir(parents=True, exist_ok=True)
        self.config = config
        self.spans: list[tuple[float, float]] = []
        self.sim_offset = 0.0
        self.after_frames = None  # True once the scene is logged: the process renders them
        self._env = None
        self._last_state = None  # the robot's qpos after the last episode's motion
        self.closed, self.saved = False, False
        self.error: str | None = None  # the process ended under us
        # a file-only recording sends an episode's calls in two writes (FLUSH_AFTER); a live
        # one (a viewer watching) sends each call at once
        self.live = config.live
        self.batch: list[tuple] = []
        self.proc = logging_process()
        with _START:
            self.rid, self.proc.next_id = self.proc.next_id, self.proc.next_id + 1
        # the process's recorder runs every call at once: the process is its worker
        self._send("open", replace(config, threaded_frames=False))
        self._urls: dict[str, str] | None = None if self.live else {}  # live: the process's

    @property
    def urls(self) -> dict[str, str]:
        """The live stream's URLs (``viewer``, ``grpc``), once the process opened them."""
        if self._urls is None:
            value = self.proc.wait("opened", self.rid)
            if isinstance(value, BaseException):
                raise value
            self._urls = dict(value)
        return self._urls

    def _send(self, name: str, *args, **kwargs) -> None:
        if self.error is not None or self.closed:
            return
        self.batch.append((name, args, kwargs))
        if self.live or name in FLUSH_AFTER or len(self.batch) >= MAX_BATCH:
            self._flush()

    def _flush(self) -> None:
        calls, self.batch = self.batch, []
        if not calls or self.error is not None:
            return
        try:
            self.proc.send(self.rid, calls)
        except OSError:  # a broken pipe: close() says so
            self.error = self.proc.ended()

    def begin_episode(
        self,
        index: int,
        command: str,
        frame: np.ndarray | None,
        pose=None,
        episode_id: str | None = None,
        state=None,
    ) -> None:
        """As ``Recorder.begin_episode``, in the logging process."""
        self._send("begin_episode", index, command, frame, pose, episode_id, state)

    def log_candidates(
        self,
        labels: Sequence[str],
        probs: Sequence[float],
        margin: float,
        entropy: float,
        tau: float,
    ) -> None:
        """As ``Recorder.log_candidates``, in the logging process."""
        self._send("log_candidates", labels, probs, margin, entropy, tau)

    def log_parts(self, parts: dict) -> None:
        """As ``Recorder.log_parts``, in the logging process."""
        self._send("log_parts", parts)

    def log_decision(
        self, asked: bool, question: str | None = None, slot: str | None = None
    ) -> None:
        """As ``Recorder.log_decision``, in the logging process."""
        self._send("log_decision", asked, question, slot)

    def log_answer(self, text: str | None, value: str | None, cancel: bool = False) -> None:
        """As ``Recorder.log_answer``, in the logging process."""
        self._send("log_answer", text, value, cancel)

    def log_speech(
        self,
        who: str,
        text: str,
        confidence: float | None = None,
        samples=None,
        rate: int = 16000,
        role: str = "",
    ) -> None:
        """As ``Recorder.log_speech``, in the logging process."""
        self._send("log_speech", who, text, confidence, samples, rate, role)

    def log_action(self, label: str, said: Sequence[str] = ()) -> None:
        """As ``Recorder.log_action`` (with what the robot says before it), in the logging
        process."""
        self._send("log_action", label, list(said))

    def log_scene(self, spec) -> None:
        """As ``Recorder.log_scene`` (a :class:`~asktoact.recording.scene.SceneSpec`)."""
        self._send("log_scene", spec)

    def log_world(self, boxes: Sequence[dict], rooms: Sequence | None = None) -> None:
        """As ``Recorder.log_world``, in the logging process."""
        self._send("log_world", boxes, rooms)

    def log_robot(self, parts: Sequence) -> None:
        """As ``Recorder.log_robot``, in the logging process."""
        self._send("log_robot", parts)

    def log_env(self, env) -> None:
        """The static scene of an environment (see ``SceneLogging.log_env``)."""
        from asktoact.recording.scene_log import scene_of

        self._send("log_scene", scene_of(env))
        self.after_frames = True
        self._env = env  # close renders the last after-action frame with it (_settle_here)

    def log_execution(self, result: dict, frame=None, render=None, state=None) -> float:
        """As ``Recorder.log_execution``: a blank front frame's chase frame is rendered here."""
        from asktoact.recording.recorder import after_frame_inputs, episode_duration

        duration = episode_duration(result)
        frame, camera, state = after_frame_inputs(frame, render, state, self.after_frames)
        self._send("_log_execution", result, frame, camera, duration, state)
        self._last_state = state
        return duration

    def _settle_here(self) -> None:
        """Render the last episode's after-action frame here, with the env's own renderer,
        while the process finishes what it was sent (it would render it at close, after all
        else). Not when the robot moved since, or nothing renders: then the process does."""
        from asktoact.errors import AskToActError
        from asktoact.recording.scene import frame_is_blank

        env, state, self._last_state = self._env, self._last_state, None
        if env is None or state is None:
            return
        try:
            if not np.array_equal(np.asarray(env.data.qpos, dtype=np.float64), state):
                return
            front = env.render("front")
            chase = env.render("follow") if frame_is_blank(front) else None
        except AskToActError:
            return
        self._send("_settle", front, state, chase)

    def end_episode(self, record: dict, duration: float) -> None:
        """As ``Recorder.end_episode``; the episode's span on sim time is kept here too."""
        from asktoact.recording.recorder import advance

        rec = record.to_dict() if hasattr(record, "to_dict") else dict(record)
        self._send("end_episode", rec, duration)
        self.sim_offset = advance(self.spans, self.sim_offset, duration)

    def cpu_seconds(self) -> float:
        """CPU seconds the logging process has used so far (every recording of it)."""
        self._flush()
        try:  # also after close: the bench asks once the round is over
            self.proc.send(self.rid, [("cpu", (), {})])
        except OSError:
            raise ArtifactError(self.proc.ended()) from None
        return float(self.proc.wait("cpu", self.rid))

    def close(self) -> None:
        """Wait until the process logged everything and finished the file (see
        ``Recorder.close``); its errors are raised here. Idempotent."""
        if self.closed:
            return
        if self.error is None:
            self._settle_here()
            self._send("close")
            try:
                value = self.proc.wait("closed", self.rid)
            except ArtifactError as exc:
                self.error = str(exc)
            else:
                self.closed, self.saved = True, bool(value["saved"])
                if self.config.path is not None:  # the process wrote it: say so on this side
                    ok = self.saved and value["error"] is None
                    note(self.config.path, "written" if ok else "kept")
                if value["warnings"]:
                    print(value["warnings"], end="", file=sys.stderr)
                if value["error"] is not None:
                    raise value["error"]
                return
        self.closed = True
        self._remove_parts()
        if self.config.path is not None:
            note(self.config.path, "kept")
        where = f"; {self.config.path} was not written" if self.config.path else ""
        raise ArtifactError(f"{self.error}{where}")

    def _remove_parts(self) -> None:
        """Delete the temporary files the dead process left for this target."""
        if self.config.path is None:
            return
        target = Path(self.config.path)
        for part in target.parent.glob(f".{target.name}.{self.proc.proc.pid}-*.part"):
            part.unlink(missing_ok=True)

    def __enter__(self) -> ProcessRecorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def thread_recorder(config: RecordingConfig):
    """The recorder that logs from a worker thread of this process."""
    from asktoact.recording.recorder import Recorder

    return Recorder(config)


RECORDERS: dict[str, Callable[[RecordingConfig], EpisodeRecorder]] = {
    "process": ProcessRecorder,
    "thread": thread_recorder,
}
"""Every recorder by name: config -> an :class:`~asktoact.recording.interface.EpisodeRecorder`."""


def open_recorder(config: RecordingConfig) -> EpisodeRecorder:
    """The recorder of ``config``: logged from the logging process (``config.log_process``),
    else from a worker thread of this process."""
    if config.log_process:
        try:
            return RECORDERS["process"](config)
        except ProcessStartError as exc:
            print(f"warning: {exc}; logging from a thread of this process instead", file=sys.stderr)

    return RECORDERS["thread"](config)


# ---------------------------------------------------------------- the process's side


def _reply(replies, kind: str, rid: int, value) -> None:
    try:
        data = pickle.dumps((kind, rid, value))
    except Exception:  # an exception that does not pickle: its words do
        if isinstance(value, dict):
            value = {**value, "error": ArtifactError(str(value.get("error")))}
        else:
            value = ArtifactError(str(value))
        data = pickle.dumps((kind, rid, value))
    replies.send_bytes(data)


def _open(config: RecordingConfig):
    from asktoact.recording.recorder import Recorder

    return Recorder(config)


def serve(calls, replies) -> None:
    """Run recorders on the calls until the call pipe closes."""
    import queue
    import signal

    # The run closes its recording after Ctrl-C or SIGTERM (both reach this process too when
    # they are sent to the terminal's process group), so neither ends the process: the call pipe
    # closing does, and so does the parent's death however it comes (asktoact/lifetime.py).
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    recorders: dict[int, object] = {}
    watch_parent(lambda: _drop_parts(recorders))
    inbox: queue.SimpleQueue = queue.SimpleQueue()

    def read() -> None:  # reads at once, so the run's writes never wait for a slow call
        while True:
            try:
                inbox.put(calls.recv_bytes())
            except BaseException:  # the pipe closed (or the reader broke): the process ends,
                inbox.put(None)  # and the run's close says so instead of waiting forever
                return

    threading.Thread(target=read, name="rrd-read", daemon=True).start()
    _background()
    renderers = _Renderers()
    failed: dict[int, BaseException] = {}
    live: list = []  # closed recorders with a viewer stream: it stays up while the run lives

    def call(rid: int, name: str, args: tuple, kwargs: dict) -> None:
        if name == "cpu":
            import time

            _reply(replies, "cpu", rid, time.process_time())
        elif name == "open":
            try:
                recorders[rid] = _open(*args)
                if recorders[rid].config.live:
                    _reply(replies, "opened", rid, recorders[rid].urls)
            except BaseException as exc:  # close raises it; a live stream's URLs now
                failed[rid] = exc
                if args[0].live:
                    _reply(replies, "opened", rid, exc)
        elif name == "close":
            _reply(
                replies,
                "closed",
                rid,
                _close(recorders.pop(rid, None), failed.pop(rid, None), live),
            )
        elif rid in recorders and rid not in failed and name in REMOTE_CALLS:
            try:
                getattr(recorders[rid], name)(*args, **kwargs)
                if name == "log_scene":
                    recorders[rid].after_frames = renderers.get(*args)
            except BaseException as exc:  # kept for close, like the worker thread's errors
                failed[rid] = exc

    try:
        while (data := inbox.get()) is not None:
            rid, batch = pickle.loads(data)
            for name, args, kwargs in batch:
                call(rid, name, args, kwargs)
    except OSError:  # a reply to a parent that is gone (BrokenPipeError): nobody to tell
        pass
    _drop_parts(recorders)


def _drop_parts(recorders: dict) -> None:
    """Delete the temporary files of recordings never closed (their run ended first)."""
    for rec in list(recorders.values()):
        part = getattr(rec, "part", None)
        if part is not None:
            part.path.unlink(missing_ok=True)


def _background() -> None:
    """Run at background priority: the episodes come first, logging takes the idle CPU.

    ``ASKTOACT_LOG_PRIORITY``: ``idle`` (Linux SCHED_IDLE, the default where there is one),
    a nice value such as ``10``, or ``normal``."""
    want = os.environ.get("ASKTOACT_LOG_PRIORITY", "idle")
    if want == "normal":
        return
    if want == "idle" and hasattr(os, "SCHED_IDLE"):
        try:
            os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
            return
        except OSError:
            want = "10"
    try:
        os.nice(int(want) if want.lstrip("-").isdigit() else 10)
    except OSError:
        pass


class _Renderers:
    """The after-action renderers of the logging process, one per model and frame size, kept
    across recordings (making a renderer and its GL context costs about 30 ms)."""

    def __init__(self):
        self.by_key: dict[tuple, object] = {}

    def get(self, spec):
        import hashlib

        from asktoact.recording.afterframes import AfterFrames

        digest = hashlib.sha1(pickle.dumps(spec.model)).hexdigest()
        key = (digest, spec.width, spec.height)
        if key not in self.by_key:
            self.by_key[key] = AfterFrames(spec.model, spec.width, spec.height)
            self.by_key[key].shared = True
        return self.by_key[key]


def _close(rec, error: BaseException | None, live: list) -> dict:
    """Close one recorder: whether its file was written, the exception to raise, and the
    warnings it printed (the run prints them, so they reach its own stderr)."""
    import contextlib
    import io

    out = {"saved": False, "error": None, "warnings": ""}
    if rec is None:
        out["error"] = error if error is not None else ArtifactError("the recording never opened")
        return out
    said = io.StringIO()
    with contextlib.redirect_stderr(said):
        if error is not None:
            print(f"warning: the recording could not log everything: {error}", file=sys.stderr)
        try:
            rec.close()
        except BaseException as exc:
            out["error"] = exc
    out["warnings"], out["saved"] = said.getvalue(), bool(rec.saved)
    if rec.config.live:
        live.append(rec)
    return out


def main(argv: list[str]) -> int:
    from multiprocessing.connection import Connection

    calls = Connection(int(argv[0]), writable=False)
    replies = Connection(int(argv[1]), readable=False)
    serve(calls, replies)
    try:  # the run's stderr may be a pipe nobody reads any more: no "Exception ignored" then
        sys.stderr.flush()
    except OSError:
        sys.stderr = open(os.devnull, "w")  # noqa: SIM115
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
