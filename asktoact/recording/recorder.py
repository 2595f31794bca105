"""The one module that owns a run's Rerun recording: entity paths, timelines and the blueprint.

Everything else logs through :class:`Recorder`; no other module names an entity path. A run
writes one ``.rrd`` (``recordings/<name>.rrd``) holding every episode of the run:

- timelines: ``episode`` (sequence, the episode index) and ``sim_time`` (duration, seconds of
  simulated time, cumulative over the run so that episodes follow one another);
- ``world/...`` the static floor plan (walls, doorways, objects, floors) as 3D boxes, the robot
  as a transform over sim time with its body and heading arrow, and each episode's trajectory;
- ``camera/command`` the command-time frame, ``camera/after`` the frame after the action;
- ``dialogue`` text log lines, in order: command, question, answer, action, status;
- ``candidates/probs`` the top-k probabilities as a bar chart and ``candidates/table`` the same
  candidates with their labels (bar charts carry no labels);
- ``signals/{margin,entropy,tau,asked}`` scalars;
- ``episode/record`` the whole episode record as named values, for tools and tests.

The default blueprint travels with the file: in rerun-sdk 0.41 a blueprint given only to
``rr.init`` is lost on save, so it is passed to ``save``/``set_sinks`` as ``default_blueprint``.
"""

from __future__ import annotations

import json
import os
import sys
import uuid
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

# The project-wide convention; the rerun binaries read their opt-out from rerun's config file,
# which asktoact.recording.viewer sets (`rerun analytics disable`) before it starts any viewer.
os.environ.setdefault("RERUN_ANALYTICS", "false")

import rerun as rr  # noqa: E402
import rerun.blueprint as rrb  # noqa: E402
import rerun_bindings  # noqa: E402

APPLICATION_ID = "ask-to-act"

# ---------------------------------------------------------------- timelines
TIMELINE_EPISODE = "episode"
TIMELINE_SIM = "sim_time"

# ---------------------------------------------------------------- entity paths
WORLD = "world"
WORLD_PARTS = {"wall": "world/walls", "doorway": "world/doorways", "object": "world/objects",
               "floor": "world/floors"}  # fmt: skip
"""Box kind (sim's ``world.boxes()``) -> entity."""
ROBOT = "world/robot"
ROBOT_BODY = "world/robot/body"
ROBOT_HEADING = "world/robot/heading"
TRAJECTORY = "world/trajectory"
CAMERA_COMMAND = "camera/command"
CAMERA_AFTER = "camera/after"
DIALOGUE = "dialogue"  # one entity, so lines at the same time keep the order they were said
CANDIDATES = "candidates"
CANDIDATES_PROBS = "candidates/probs"
CANDIDATES_TABLE = "candidates/table"
SIGNALS = "signals"
SIGNAL_MARGIN = "signals/margin"
SIGNAL_ENTROPY = "signals/entropy"
SIGNAL_TAU = "signals/tau"
SIGNAL_ASKED = "signals/asked"
EPISODE_RECORD = "episode/record"

ROBOT_HALF_SIZE = (0.254, 0.215, 0.09)  # the Jackal's footprint (sim/constants.FOOTPRINT_HALF)
ROBOT_Z = 0.09
STATUS_LEVEL = {
    "ok": "INFO",
    "blocked": "WARN",
    "timeout": "WARN",
    "unresolved": "WARN",
    "unsupported": "ERROR",
}
KIND_COLOR = {"wall": (170, 170, 180, 255), "doorway": (90, 200, 120, 120),
              "object": (220, 140, 60, 255), "floor": (235, 230, 215, 60)}  # fmt: skip
"""Fallback colours when a box carries none."""


@dataclass
class RecordingConfig:
    """Where a run's recording goes and how much it keeps."""

    path: str | None = "recordings/run.rrd"  # the .rrd file; None keeps no file
    spawn: bool = False  # also stream to a native viewer started now
    serve: bool = False  # also host a gRPC server on 127.0.0.1 (the web viewer connects to it)
    grpc_port: int = 9876  # port of the spawned viewer or of the served gRPC server
    jpeg_quality: int = 85  # camera frames as JPEG; 0 logs raw RGB
    max_pose_samples: int = 60  # robot transforms kept per episode (the trajectory keeps all)
    focus: tuple[float, float] | None = None  # (x, y) the 3D view opens on; None: whole world

    def __post_init__(self):
        if self.path is None and not (self.spawn or self.serve):
            raise ValueError("a recording needs a path, --spawn or --serve")
        if self.path is not None and not str(self.path).endswith(".rrd"):
            raise ValueError(f"recording path must end in .rrd, got {self.path!r}")
        if not 0 <= int(self.jpeg_quality) <= 100:
            raise ValueError("jpeg_quality must be within 0..100")
        if int(self.max_pose_samples) < 2:
            raise ValueError("max_pose_samples must be at least 2")
        if not 0 < int(self.grpc_port) < 65536:
            raise ValueError(f"invalid port {self.grpc_port}")


def blueprint(focus: tuple[float, float] | None = None) -> rrb.Blueprint:
    """The default layout: 3D world and dialogue left; cameras, candidates, signals right.

    With ``focus`` (x, y) the 3D view opens looking nearly straight down on that point (the
    walls are taller than a hallway is wide); without it, it frames the whole world."""
    eye = None
    if focus is not None:
        x, y = (float(v) for v in focus)
        eye = rrb.EyeControls3D(
            position=(x, y - 3.5, 16.0), look_target=(x, y, 0.0), eye_up=(0, 0, 1)
        )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(origin=WORLD, name="World", eye_controls=eye),
                rrb.TextLogView(origin=DIALOGUE, name="Dialogue"),
                row_shares=[3, 2],
            ),
            rrb.Vertical(
                rrb.Horizontal(
                    rrb.Spatial2DView(origin=CAMERA_COMMAND, name="Camera at command"),
                    rrb.Spatial2DView(origin=CAMERA_AFTER, name="Camera after action"),
                ),
                rrb.Horizontal(
                    rrb.BarChartView(origin=CANDIDATES_PROBS, name="Top-k probabilities"),
                    rrb.TextDocumentView(origin=CANDIDATES_TABLE, name="Candidates"),
                ),
                rrb.TimeSeriesView(origin=SIGNALS, name="Margin, entropy, tau"),
                row_shares=[2, 2, 1],
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline=TIMELINE_SIM),
        collapse_panels=True,
    )


def candidates_markdown(labels: Sequence[str], probs: Sequence[float]) -> str:
    """The labelled candidate table: rank, probability, label (markdown)."""
    rows = ["| # | p | label |", "|---|---|---|"]
    for i, (label, p) in enumerate(zip(labels, probs, strict=True), 1):
        safe = str(label).replace("|", "\\|")
        rows.append(f"| {i} | {float(p):.3f} | {safe} |")
    return "\n".join(rows)


class Recorder:
    """Logs a run's episodes to one Rerun recording; call :meth:`close` (or use ``with``)."""

    def __init__(self, config: RecordingConfig):
        self.config = config
        self.sim_offset = 0.0  # sim seconds of the episodes already logged
        self.spans: list[tuple[float, float]] = []  # (start, end) on sim_time of each episode
        self.episode = -1
        self.stream = rr.RecordingStream(APPLICATION_ID, recording_id=uuid.uuid4())
        self.urls: dict[str, str] = {}
        self.closed = False
        self._open_sinks()
        self._log_robot_shape()

    # ------------------------------------------------------------ sinks
    def _open_sinks(self) -> None:
        cfg, bp = self.config, blueprint(self.config.focus)
        if cfg.path is not None:
            Path(cfg.path).parent.mkdir(parents=True, exist_ok=True)
        if cfg.path is not None and not (cfg.spawn or cfg.serve):
            self.stream.save(cfg.path, default_blueprint=bp)
            return
        sinks: list = [rr.FileSink(cfg.path)] if cfg.path is not None else []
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

    def close(self) -> None:
        """Flush, and finalise the file (its footer is written here); a served gRPC stream or
        a spawned viewer's connection stays open until the process ends. Idempotent."""
        if self.closed:
            return
        self.closed = True
        try:
            self.stream.flush()
        except RuntimeError as exc:  # a viewer closed or unreachable: the file still completes
            print(f"warning: rerun stream: {exc}", file=sys.stderr)
        if not (self.config.serve or self.config.spawn):
            self.stream.disconnect()
        else:  # drops only the file-like sink of the tee, the streaming ones stay live
            rerun_bindings.finalize_deferred_sinks(recording=self.stream.to_native())

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------ static world
    def _log_robot_shape(self) -> None:
        body = rr.Boxes3D(half_sizes=[ROBOT_HALF_SIZE], colors=[(240, 90, 20)], fill_mode="solid")
        arrow = rr.Arrows3D(
            origins=[(0, 0, ROBOT_Z)], vectors=[(0.7, 0, 0)], colors=[(255, 220, 0)]
        )
        self.stream.log(ROBOT_BODY, body, static=True)
        self.stream.log(ROBOT_HEADING, arrow, static=True)

    def log_world(self, boxes: Sequence[dict]) -> None:
        """Log the world's boxes ({name, kind, center, half_size, rgba}) once, as static data."""
        by_kind: dict[str, list[dict]] = {}
        for box in boxes:
            by_kind.setdefault(str(box.get("kind", "object")), []).append(box)
        s = self.stream
        s.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for kind, items in by_kind.items():
            path = WORLD_PARTS.get(kind, f"world/{kind}")
            colors = [
                _rgba255(b.get("rgba"), KIND_COLOR.get(kind, (200, 200, 200, 255))) for b in items
            ]
            s.log(
                path,
                rr.Boxes3D(
                    centers=[tuple(b["center"]) for b in items],
                    half_sizes=[tuple(b["half_size"]) for b in items],
                    colors=colors,
                    labels=[str(b.get("name", "")) for b in items] if kind == "object" else None,
                    fill_mode="solid" if kind != "doorway" else "majorwireframe",
                ),
                static=True,
            )

    # ------------------------------------------------------------ one episode
    def _at(self, sim_seconds: float) -> None:
        self.stream.set_time(TIMELINE_EPISODE, sequence=self.episode)
        self.stream.set_time(TIMELINE_SIM, duration=self.sim_offset + float(sim_seconds))

    def begin_episode(self, index: int, command: str, frame: np.ndarray | None, pose=None) -> None:
        """Start episode ``index`` at the current sim time: the command and its frame."""
        self.episode = int(index)
        self._at(0.0)
        self.stream.log(DIALOGUE, rr.TextLog(f"[{index}] command: {command}", level="INFO"))
        if frame is not None:
            self._log_image(CAMERA_COMMAND, frame)
        if pose is not None:
            self._log_pose(pose)

    def log_candidates(
        self,
        labels: Sequence[str],
        probs: Sequence[float],
        margin: float,
        entropy: float,
        tau: float,
    ) -> None:
        """The top-k candidates (bar chart and labelled table) and the ask signals."""
        s = self.stream
        s.log(CANDIDATES_PROBS, rr.BarChart(np.asarray(probs, dtype=np.float32)))
        s.log(
            CANDIDATES_TABLE,
            rr.TextDocument(candidates_markdown(labels, probs), media_type="text/markdown"),
        )
        s.log(SIGNAL_MARGIN, rr.Scalars(float(margin)))
        s.log(SIGNAL_ENTROPY, rr.Scalars(float(entropy)))
        s.log(SIGNAL_TAU, rr.Scalars(float(tau)))

    def log_decision(
        self, asked: bool, question: str | None = None, slot: str | None = None
    ) -> None:
        """The ask decision, and the question when one was asked."""
        self.stream.log(SIGNAL_ASKED, rr.Scalars(1.0 if asked else 0.0))
        if asked and question:
            where = f" [{slot}]" if slot else ""
            self.stream.log(DIALOGUE, rr.TextLog(f"robot asks{where}: {question}", level="INFO"))

    def log_answer(self, text: str | None, value: str | None) -> None:
        """The answer as given and the slot value the grammar read from it."""
        shown = "(no answer)" if not text else text
        self.stream.log(DIALOGUE, rr.TextLog(f"answer: {shown} -> {value}", level="INFO"))

    def log_action(self, label: str) -> None:
        """The final label the controller executes."""
        self.stream.log(DIALOGUE, rr.TextLog(f"action: {label}", level="INFO"))

    def log_execution(self, result: dict, frame: np.ndarray | None = None) -> float:
        """The executed motion (trajectory, poses over sim time, after-frame) and its status.

        ``result`` is an execution record (``ExecutionResult.to_dict()``-like). Returns the
        episode's sim seconds; the next episode starts after them.
        """
        traj = list(result.get("trajectory") or [])
        t0 = float(traj[0].get("t", 0.0)) if traj else 0.0  # env time at the start of the motion
        self._log_poses(_downsample(traj, int(self.config.max_pose_samples)), t0)
        duration = float(
            result.get("sim_seconds") or (traj[-1].get("t", 0.0) - t0 if traj else 0.0)
        )
        self._at(duration)
        if traj:
            strip = [(float(p["x"]), float(p["y"]), 0.02) for p in traj]
            self.stream.log(
                TRAJECTORY, rr.LineStrips3D([strip], colors=[(30, 120, 230)], radii=[0.05])
            )
        if result.get("end_pose"):
            self._log_pose(result["end_pose"])
        if frame is not None:
            self._log_image(CAMERA_AFTER, frame)
        status = str(result.get("status", "unknown"))
        level = STATUS_LEVEL.get(status, "WARN")
        self.stream.log(DIALOGUE, rr.TextLog(f"status: {status}", level=level))
        return duration

    def end_episode(self, record: dict, duration: float) -> None:
        """Log the whole episode record as named values and advance the sim clock."""
        self._at(duration)
        values = {k: v for k, v in record.items() if isinstance(v, (str, bool, int, float))}
        values = {k: float(v) if isinstance(v, int) and not isinstance(v, bool) else v
                  for k, v in values.items()}  # fmt: skip
        values["json"] = json.dumps(record, default=str, ensure_ascii=False)
        self.stream.log(EPISODE_RECORD, rr.AnyValues(**values))
        self.spans.append((self.sim_offset, self.sim_offset + max(float(duration), 0.0)))
        self.sim_offset += max(float(duration), 0.0) + 0.5  # a visible gap between episodes

    # ------------------------------------------------------------ helpers
    def _log_pose(self, pose: dict) -> None:
        yaw = np.deg2rad(float(pose.get("yaw_deg", 0.0)))
        self.stream.log(
            ROBOT,
            rr.Transform3D(
                translation=(float(pose["x"]), float(pose["y"]), ROBOT_Z),
                rotation=rr.RotationAxisAngle(axis=(0, 0, 1), radians=float(yaw)),
            ),
        )

    def _log_poses(self, points: list[dict], t0: float) -> None:
        """The robot's transform at each trajectory sample, in one columnar call."""
        if not points:
            return
        times = [self.sim_offset + float(p.get("t", 0.0)) - t0 for p in points]
        yaw = np.deg2rad([float(p.get("yaw_deg", 0.0)) for p in points])
        self.stream.send_columns(
            ROBOT,
            indexes=[
                rr.TimeColumn(TIMELINE_EPISODE, sequence=[self.episode] * len(points)),
                rr.TimeColumn(TIMELINE_SIM, duration=times),
            ],
            columns=rr.Transform3D.columns(
                translation=[(float(p["x"]), float(p["y"]), ROBOT_Z) for p in points],
                rotation_axis_angle=[
                    rr.RotationAxisAngle(axis=(0, 0, 1), radians=float(a)) for a in yaw
                ],  # fmt: skip
            ),
        )

    def _log_image(self, path: str, frame: np.ndarray) -> None:
        img = np.ascontiguousarray(np.asarray(frame, dtype=np.uint8)[..., :3])
        archetype = rr.Image(img)
        if self.config.jpeg_quality > 0:
            archetype = archetype.compress(jpeg_quality=int(self.config.jpeg_quality))
        self.stream.log(path, archetype)


def _downsample(points: list, n: int) -> list:
    if len(points) <= n:
        return points
    idx = np.unique(np.linspace(0, len(points) - 1, n).round().astype(int))
    return [points[i] for i in idx]


def _rgba255(rgba, fallback) -> tuple[int, int, int, int]:
    if rgba is None:
        return tuple(fallback)
    vals = [float(v) for v in rgba]
    if len(vals) == 3:
        vals.append(1.0)
    if max(vals) <= 1.0:
        vals = [v * 255.0 for v in vals]
    return tuple(int(round(min(max(v, 0.0), 255.0))) for v in vals[:4])


# ---------------------------------------------------------------- reading back


def read_recording(path: str | Path) -> dict[str, list[dict]]:
    """Every logged row of a recording file, by entity path (without the leading ``/``).

    Each row holds ``episode`` (int or None), ``sim_time`` (seconds or None), ``static`` and one
    entry per component column (``"TextLog:text"`` ...) with that row's values as Python lists.
    Rows are sorted by episode, then sim time. Read with rerun's own ``RrdReader``.
    """
    import pyarrow as pa
    from rerun.chunk import RrdReader

    path = Path(path)
    if not path.is_file():
        from asktoact.base import ArtifactError

        raise ArtifactError(f"recording not found: {path}")
    out: dict[str, list[dict]] = {}
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        names = [n for n in batch.schema.names if n not in ("rerun.controls.RowId", "log_time")]
        cols = {}
        for name in names:
            col = batch.column(name)
            if name == TIMELINE_SIM:
                col = col.cast(pa.int64())
            cols[name] = col.to_pylist()
        for i in range(batch.num_rows):
            row = {n: cols[n][i] for n in names}
            row["static"] = chunk.is_static
            row.setdefault(TIMELINE_EPISODE, None)
            sim = row.get(TIMELINE_SIM)
            row[TIMELINE_SIM] = None if sim is None else sim / 1e9
            out.setdefault(chunk.entity_path.lstrip("/"), []).append(row)
    for rows in out.values():
        rows.sort(key=lambda r: (r[TIMELINE_EPISODE] or -1, r[TIMELINE_SIM] or 0.0))
    return out
