"""The one writer of a run's Rerun recording: entity paths (:mod:`.paths`), timelines, blueprint.

Everything else logs through :class:`Recorder`. A run writes one ``.rrd`` holding every episode
of the run, as one recording with two timelines (one file per run, not one per episode: the
episode index, the running accuracy and ask rate, and the comparison of episodes need the whole
run in one place; ``ask-to-act view --episode N`` jumps to one, ``--video`` exports a range):

- ``episode`` (sequence, the episode index) and ``sim_time`` (duration, seconds of simulated
  time, cumulative over the run so that episodes follow one another, 0.5 s apart);
- ``world/...`` the static house (walls, doorways, labelled objects, floors, room names), the
  robot drawn from the compiled MJCF's own visual geoms with its pose over sim time, the current
  episode's trajectory, and two pinhole cameras (``world/cameras/command`` and ``/after``) with
  their frustums where the command-time and the after-action frames were taken;
- ``dialogue`` text lines in order: episode header, command, question, answer, action, status,
  gold and correctness (when the gold label is known);
- ``candidates/table`` the top-k as a markdown table of labelled bars, ``candidates/probs`` a
  bar chart over rank; with a parts model, ``candidates/parts/<part>`` each part's top values
  (kind, direction, amount, unit, heading, mode, target, photo, clauses) and
  ``candidates/parts/all`` all of them with each part head's top classes;
- ``signals/{margin,entropy,tau,asked}`` (``asked`` as markers) and ``progress/{accuracy,
  ask_rate}`` running over episodes;
- ``episodes`` the episode index (one row per episode) and ``episode/record`` the whole record.

Every episode logging call runs on one worker thread, in order, off the episode's critical path:
frames are JPEG-encoded there (OpenCV), and the after-action frame is rendered there from a
copy of the robot's state (:mod:`.afterframes`), or is the next command's frame when nothing
moved in between. ``demo`` and ``run`` go further: :func:`.process.open_recorder` runs this
recorder in a logging process of its own, so its Python work shares no GIL with the episode.
The default blueprint travels with the file: in rerun-sdk 0.41 a blueprint given only to
``rr.init`` is lost on save, so it is passed to ``save``/``set_sinks`` as ``default_blueprint``.
"""

from __future__ import annotations

import functools
import json
import os
import sys
import uuid
from collections.abc import Sequence
from pathlib import Path

import numpy as np

# The project-wide convention; the rerun binaries read their opt-out from rerun's config file,
# which asktoact.recording.viewer sets (`rerun analytics disable`) before it starts any viewer.
os.environ.setdefault("RERUN_ANALYTICS", "false")

import rerun as rr  # noqa: E402
import rerun_bindings  # noqa: E402

from asktoact.errors import ArtifactError  # noqa: E402
from asktoact.interrupts import note  # noqa: E402
from asktoact.recording import rows, scene  # noqa: E402
from asktoact.recording.atomic import PartFile  # noqa: E402
from asktoact.recording.config import RecordingConfig  # noqa: E402
from asktoact.recording.encoder import LogWorker  # noqa: E402
from asktoact.recording.layout import INDEX_ARCHETYPE, blueprint  # noqa: E402
from asktoact.recording.paths import (  # noqa: E402
    APPLICATION_ID,
    CAMERA_AFTER,
    CAMERA_COMMAND,
    CANDIDATES_PARTS_TABLE,
    CANDIDATES_PROBS,
    CANDIDATES_TABLE,
    DIALOGUE,
    EPISODE_RECORD,
    EPISODES,
    EPISODES_TABLE,
    PROGRESS_ACCURACY,
    PROGRESS_ASK_RATE,
    SIGNAL_ASKED,
    SIGNAL_ENTROPY,
    SIGNAL_MARGIN,
    SIGNAL_TAU,
    TIMELINE_EPISODE,
    TIMELINE_SIM,
    TRAIL,
    TRAJECTORY,
    part_entity,
)
from asktoact.recording.rows import candidates_markdown  # noqa: E402
from asktoact.recording.scene_log import PATH_COLOR, TRAIL_COLOR, SceneLogging  # noqa: E402
from asktoact.recording.speech_log import SpeechLogging  # noqa: E402

STATUS_LEVEL = {"ok": "INFO", "blocked": "WARN", "timeout": "WARN", "unresolved": "WARN",
                "cancelled": "WARN", "rejected": "WARN", "unanswered": "WARN",
                "unsupported": "ERROR"}  # fmt: skip
RECORD_VALUES = ("id", "instruction", "final_label", "gold_label", "correct", "asked", "status",
                 "margin", "tau")  # fmt: skip
"""Record fields also logged as named values (the rest is in ``json``: each value costs a call's
worth of conversion, and every field is in the JSON anyway)."""


def _on_worker(method):
    """Run a recorder method on its log worker, in call order (the caller goes on at once)."""

    @functools.wraps(method)
    def call(self, *args, **kwargs) -> None:
        self.worker.call(method, self, *args, **kwargs)

    return call


def after_frame_inputs(frame, render, state, after_frames) -> tuple:
    """(frame, camera, state) for logging an execution's after-action frame, on the caller's
    (the env's) thread: a given front frame that is blank (facing a wall) is replaced by the
    chase camera's, rendered now with ``render``; without a frame, a copy of ``state`` (the
    robot's qpos) for rendering off this thread when the recorder has ``after_frames``."""
    from asktoact.errors import AskToActError

    camera = "front"
    if frame is not None and render is not None and scene.frame_is_blank(frame):
        try:
            frame, camera = render("follow"), "follow"
        except AskToActError:
            pass
    if frame is None and state is not None and after_frames is not None:
        return frame, camera, np.array(state, dtype=np.float64, copy=True)
    return frame, camera, None


def advance(spans: list, offset: float, duration: float) -> float:
    """Append an episode's (start, end) on ``sim_time`` to ``spans``; the next one's start."""
    duration = max(float(duration), 0.0)
    spans.append((offset, offset + duration))
    return offset + duration + 0.5  # a visible gap between episodes


def episode_duration(result: dict) -> float:
    """Sim seconds of an execution record: its own, else its trajectory's span."""
    traj = result.get("trajectory") or []
    span = float(traj[-1].get("t", 0.0)) - float(traj[0].get("t", 0.0)) if traj else 0.0
    return float(result.get("sim_seconds") or span)


class Recorder(SceneLogging, SpeechLogging):
    """Logs a run's episodes to one Rerun recording; call :meth:`close` (or use ``with``)."""

    def __init__(self, config: RecordingConfig):
        self.config = config
        self.sim_offset = 0.0  # sim seconds of the episodes already logged
        self.spans: list[tuple[float, float]] = []  # (start, end) on sim_time of each episode
        self.episode = -1
        self.stream = rr.RecordingStream(APPLICATION_ID, recording_id=uuid.uuid4())
        self.urls: dict[str, str] = {}
        self.closed = False
        self.mounts: dict[str, scene.CameraMount] = {}  # camera name -> mount on the robot
        self.tally = {"episodes": 0, "asked": 0, "scored": 0, "correct": 0}
        self._said = 0  # robot lines of this episode logged before its action (log_action)
        self._index: list[dict] = []  # the index rows so far (the Episodes table)
        self._trail: list[np.ndarray] = []  # every episode's path so far, (x, y), thinned
        self._last_pose: dict | None = None
        self._pinholes: set[tuple] = set()
        self._last_image: list = []  # (frame array, its archetype), newest first: see _image
        self.after_frames = None  # an AfterFrames, set by log_env
        self._pending: tuple | None = None  # an after-action frame not logged yet: see _settle
        self.saved = False  # whether the file sink is open (see _save)
        self.bounds: tuple[float, float, float, float] | None = None  # the house, once logged
        self._robot_drawn = False
        # the file is written under a temporary name and renamed when complete (atomic.py)
        self.part = PartFile(config.path) if config.path is not None else None
        self._open_sinks()
        self.worker = LogWorker(config.threaded_frames)  # episode logging runs on it, in order
        self._log_styles()

    # ------------------------------------------------------------ sinks
    def _open_sinks(self) -> None:
        cfg, bp = self.config, blueprint(self.config.focus)
        if cfg.path is not None:
            Path(cfg.path).parent.mkdir(parents=True, exist_ok=True)
        if cfg.path is not None and not cfg.live:
            return  # the file opens at the first episode (_save): a run without one leaves
            # an existing file as it was; until then rerun buffers the stream in memory
        sinks: list = [rr.FileSink(str(self.part.path))] if self.part is not None else []
        if cfg.spawn:
            from asktoact.recording.viewer import spawn_native_viewer

            url = spawn_native_viewer(cfg.grpc_port)
            sinks.append(rr.GrpcSink(url))
            self.urls["viewer"] = url
        if cfg.serve:
            server = rr.GrpcServerSink(bind_ip="127.0.0.1", port=cfg.grpc_port)
            sinks.append(server)
            self.urls["grpc"] = server.uri
        self.stream.set_sinks(*sinks, default_blueprint=bp)

    @property
    def file_only(self) -> bool:
        """True when the recording goes to a file and nowhere else (its opening is deferred)."""
        return self.config.path is not None and not self.config.live

    def _save(self) -> None:
        """Open the file sink (the one write path of a file-only recording) with the blueprint,
        framed on the house when no focus was given; the buffered stream goes into it."""
        focus = self.config.focus if self.config.focus is not None else self.bounds
        bp = blueprint(focus)  # the buffered stream drains into the file: bounded like close
        try:
            self.part.wait_for(lambda: self.stream.save(str(self.part.path), default_blueprint=bp))
        except ArtifactError:
            self.closed = True  # the stream is stuck on a dead writer: close() must not touch it
            raise
        self.saved = True

    def close(self) -> None:
        """Flush, and finalise the file (its footer is written here); a served gRPC stream or
        a spawned viewer's connection stays open until the process ends. Idempotent. A
        file-only recording without a single episode writes nothing and says so."""
        if self.closed:
            return
        self.closed = True
        try:
            self.worker.call(self._settle, None, None)  # the last episode's after frame
            if self.after_frames is not None:
                self.worker.call(self.after_frames.close)  # on the thread that rendered
            self.worker.stop()  # every queued call is in the stream before the footer
        except RuntimeError as exc:
            print(f"warning: {exc}", file=sys.stderr)
        if self.file_only and not self.saved and self.config.keep_empty:
            self._save()
        if self.file_only and not self.saved:
            print(
                f"warning: no episode was recorded; {self.config.path} was not written "
                "(an existing file there is left as it was)",
                file=sys.stderr,
            )
            note(self.config.path, "kept")
            self.stream.disconnect()
            return
        if self.part is None or not self.file_only:  # a viewer's stream may rightly take time
            self._finish_stream()
        else:
            self.part.wait_for(self._finish_stream)  # a stalled write (full disk) is an error
        if self.part is not None:
            self.part.commit()  # read back whole, then renamed over the target; else an error

    def _finish_stream(self) -> None:
        try:
            self.stream.flush()
        except RuntimeError as exc:  # a viewer closed or unreachable: the file still completes
            print(f"warning: rerun stream: {exc}", file=sys.stderr)
        if not self.config.live:
            self.stream.disconnect()
        else:  # drops only the file-like sink of the tee, the streaming ones stay live
            rerun_bindings.finalize_deferred_sinks(recording=self.stream.to_native())

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _say(self, text: str, level: str = "INFO") -> None:
        """One Dialogue entry, wrapped (rerun's text log shows one line of an entry, cut at the
        view's edge): a long one goes on over indented lines at the same time."""
        for line in rows.wrapped(text):
            self.stream.log(DIALOGUE, rr.TextLog(line, level=level))

    # ------------------------------------------------------------ one episode
    def _at(self, sim_seconds: float) -> None:
        self.stream.set_time(TIMELINE_EPISODE, sequence=self.episode)
        self.stream.set_time(TIMELINE_SIM, duration=self.sim_offset + float(sim_seconds))

    @_on_worker
    def begin_episode(
        self,
        index: int,
        command: str,
        frame: np.ndarray | None,
        pose=None,
        episode_id: str | None = None,
        state=None,
    ) -> None:
        """Start episode ``index`` at the current sim time: the command and its frame (taken
        with the robot at ``state``, its qpos). A start pose away from the last end pose is
        said in the dialogue (the run reset the robot)."""
        if self.file_only and not self.saved:
            self._save()
        self._settle(frame, state)
        self.episode = int(index)
        self._at(0.0)
        s = self.stream
        s.log(TRAJECTORY, rr.Clear(recursive=False))  # the last episode's path goes
        if pose is not None:
            if rows.moved(self._last_pose, pose):
                s.log(
                    DIALOGUE,
                    rr.TextLog(
                        f"[{index}] reset: the robot starts at {rows.where(pose)}", level="DEBUG"
                    ),
                )
            self._log_pose(pose)
            self._log_room_objects(pose)
        who = f" ({episode_id})" if episode_id and str(episode_id) != str(index) else ""
        self._say(f"[{index}] command{who}: {command}")
        if frame is not None:
            self._log_frame(CAMERA_COMMAND, frame, pose, "front", 0.0)

    @_on_worker
    def log_candidates(
        self,
        labels: Sequence[str],
        probs: Sequence[float],
        margin: float,
        entropy: float,
        tau: float,
    ) -> None:
        """The top-k candidates (a table of labelled bars, a bar chart over rank) and the ask
        signals."""
        s = self.stream
        p = np.asarray(probs, dtype=np.float32)
        ranks = np.arange(1, len(p) + 1, dtype=np.float32)
        s.log(CANDIDATES_PROBS, rr.BarChart(p, abscissa=ranks))
        s.log(
            CANDIDATES_TABLE,
            rr.TextDocument(candidates_markdown(labels, probs), media_type="text/markdown"),
        )
        s.log(SIGNAL_MARGIN, rr.Scalars(float(margin)))
        s.log(SIGNAL_ENTROPY, rr.Scalars(float(entropy)))
        s.log(SIGNAL_TAU, rr.Scalars(float(tau)))

    @_on_worker
    def log_parts(self, parts: dict) -> None:
        """A parts model's per-part distributions: one markdown table of labelled bars per
        part (``candidates/parts/<part>``) and all of them in ``candidates/parts/all``."""
        from asktoact.grounding.parts_view import PARTS_SHOWN

        s = self.stream
        for part in PARTS_SHOWN:
            doc = rows.part_markdown(parts, part)
            s.log(part_entity(part), rr.TextDocument(doc, media_type="text/markdown"))
        doc = rows.parts_markdown(parts)
        s.log(CANDIDATES_PARTS_TABLE, rr.TextDocument(doc, media_type="text/markdown"))

    @_on_worker
    def log_decision(
        self, asked: bool, question: str | None = None, slot: str | None = None
    ) -> None:
        """The ask decision, and the question when one was asked."""
        self.stream.log(SIGNAL_ASKED, rr.Scalars(1.0 if asked else 0.0))
        if asked and question:
            where = f" [{slot}]" if slot else ""
            self._say(f"robot asks{where}: {question}")

    @_on_worker
    def log_answer(self, text: str | None, value: str | None, cancel: bool = False) -> None:
        """The answer as given and what the grammar read from it (the slot value, a call-off,
        or nothing it could use)."""
        self._say(rows.answer_line(text, value, cancel))

    @_on_worker
    def log_speech(
        self,
        who: str,
        text: str,
        confidence: float | None = None,
        samples=None,
        rate: int = 16000,
        role: str = "",
    ) -> None:
        """One utterance heard or spoken (text, confidence, waveform, audio; :mod:`.speech_log`)."""
        self._log_speech(who, text, confidence, samples, rate, role)

    @_on_worker
    def log_action(self, label: str, said: Sequence[str] = ()) -> None:
        """What the robot says before it acts (the episode record's first ``said`` lines),
        then the final label the controller executes."""
        for words in said:
            self._say(f"robot says: {words}")
        self._said = len(said)  # end_episode logs the rest of the record's lines
        self.stream.log(DIALOGUE, rr.TextLog(f"action: {label}", level="INFO"))

    def log_execution(
        self, result: dict, frame: np.ndarray | None = None, render=None, state=None
    ) -> float:
        """The executed motion (trajectory, poses over sim time, after-frame) and its status.

        ``result`` is an execution record (``ExecutionResult.to_dict()``-like). The after-action
        frame is ``frame``, or with ``state`` (the robot's qpos at the end; after
        :meth:`log_env`) rendered on the worker thread, or taken from the next command's frame
        when that shows the same state. When the front camera's frame is blank (facing a wall),
        the chase camera's frame is logged instead (``render(camera)`` renders it when a frame
        is given), and the dialogue says so. Returns the episode's sim seconds; the next
        episode starts after them.
        """
        duration = episode_duration(result)
        frame, camera, state = after_frame_inputs(frame, render, state, self.after_frames)
        self.worker.call(self._log_execution, result, frame, camera, duration, state)
        return duration

    def _settle(self, frame: np.ndarray | None, state, chase: np.ndarray | None = None) -> None:
        """Log the pending after-action frame (on the worker): the next command's ``frame``
        (and the ``chase`` camera's, when given) when it shows the same ``state``, else one
        rendered from the pending state."""
        if self._pending is None:
            return
        qpos, end, duration, episode, offset = self._pending
        self._pending = None
        same = frame is not None and state is not None and np.array_equal(state, qpos)
        after, camera = self.after_frames.outcome(
            qpos, frame if same else None, chase if same else None
        )
        if after is None:
            return
        now = (self.episode, self.sim_offset)
        self.episode, self.sim_offset = episode, offset
        self._at(duration)
        self._log_after_frame(after, end, camera, duration)
        self.episode, self.sim_offset = now

    def _log_after_frame(self, frame: np.ndarray, end, camera: str, duration: float) -> None:
        if camera != "front":
            self.stream.log(
                DIALOGUE,
                rr.TextLog(
                    "after-action frame from the chase camera: the front camera faces a wall",
                    level="DEBUG",
                ),
            )
        self._log_frame(CAMERA_AFTER, frame, end, camera, duration)

    def _log_execution(self, result: dict, frame, camera: str, duration: float, state=None) -> None:
        traj = list(result.get("trajectory") or [])
        t0 = float(traj[0].get("t", 0.0)) if traj else 0.0  # env time at the start of the motion
        self._log_poses(rows.downsample(traj, int(self.config.max_pose_samples)), t0)
        self._at(duration)
        if traj:
            strip = np.array([(p["x"], p["y"], 0.04) for p in traj], dtype=np.float32)
            self.stream.log(TRAJECTORY, rr.LineStrips3D([strip], colors=[PATH_COLOR], radii=[0.06]))
            self._trail.append(strip[:: max(1, len(strip) // 50)][:, :2])
            self.stream.log(
                TRAIL,
                rr.LineStrips3D(
                    [np.column_stack([t, np.full(len(t), 0.03, np.float32)]) for t in self._trail],
                    colors=[TRAIL_COLOR],
                    radii=[0.035],
                ),
            )
        end = result.get("end_pose")
        if end:
            self._log_pose(end)
            self._log_room_objects(end)  # the room it ended in
        if frame is not None:
            self._log_after_frame(frame, end, camera, duration)
        status = str(result.get("status", "unknown"))
        level = STATUS_LEVEL.get(status, "WARN")
        self.stream.log(DIALOGUE, rr.TextLog(f"status: {status}", level=level))
        if state is not None:  # the frame comes later (_settle), or now for a live viewer
            self._pending = (state, end, duration, self.episode, self.sim_offset)
            if not self.file_only:
                self._settle(None, None)

    @_on_worker
    def end_episode(self, record: dict, duration: float) -> None:
        """The verdict (gold, correctness), the episode's row of the index, the running
        accuracy and ask rate, and the whole record as named values; then advance the clock."""
        self._at(duration)
        rec = record.to_dict() if hasattr(record, "to_dict") else dict(record)
        s = self.stream
        for text, level in rows.verdict_lines(rec, skip_said=self._said):
            self._say(text, level)
        row = rows.index_row(rec)
        s.log(EPISODES, rr.DynamicArchetype(INDEX_ARCHETYPE, components=row))
        self._index.append(row)
        s.log(
            EPISODES_TABLE,
            rr.TextDocument(rows.index_markdown(self._index), media_type="text/markdown"),
        )
        self._log_progress(rec)
        values = {k: rec[k] for k in RECORD_VALUES if isinstance(rec.get(k), (str, bool, float))}
        values["json"] = json.dumps(rec, default=str, ensure_ascii=False)  # the whole record
        s.log(EPISODE_RECORD, rr.AnyValues(**values))
        if rec.get("end_pose"):
            self._last_pose = dict(rec["end_pose"])
        self.sim_offset = advance(self.spans, self.sim_offset, duration)
        self._said = 0

    def _log_progress(self, rec: dict) -> None:
        t = self.tally
        t["episodes"] += 1
        t["asked"] += bool(rec.get("asked"))
        if rec.get("correct") is not None:
            t["scored"] += 1
            t["correct"] += bool(rec["correct"])
            self.stream.log(PROGRESS_ACCURACY, rr.Scalars(t["correct"] / t["scored"]))
        self.stream.log(PROGRESS_ASK_RATE, rr.Scalars(t["asked"] / t["episodes"]))
