"""The recording module: a synthetic episode written with Recorder reads back with RrdReader."""

from __future__ import annotations

import io
import os
import shutil
import subprocess

import numpy as np
import pytest
from PIL import Image

os.environ.setdefault("RERUN_ANALYTICS", "false")

from asktoact.recording import recorder as R  # noqa: E402

BOXES = [
    {"name": "wall:a:north:0", "kind": "wall", "center": [0, 2, 0.5], "half_size": [2, 0.05, 0.5],
     "rgba": [0.7, 0.7, 0.7, 1]},
    {"name": "door:a-b", "kind": "doorway", "center": [2, 0, 0.5], "half_size": [0.05, 0.4, 0.5]},
    {"name": "shoe", "kind": "object", "center": [1, 1, 0.1], "half_size": [0.1, 0.05, 0.05],
     "rgba": [0.9, 0.2, 0.2, 1]},
]  # fmt: skip


def _episode(rec: R.Recorder, index: int, frame: np.ndarray, x0: float) -> None:
    rec.begin_episode(index, "turn a bit left", frame, pose={"x": x0, "y": 0.0, "yaw_deg": 0.0})
    rec.log_candidates(
        ["turn left 45 degrees", "turn left 90 degrees"], [0.55, 0.30], 0.25, 1.1, 0.4
    )
    rec.log_decision(True, "How far should I turn?", "angle")
    rec.log_answer("about forty five", "45 degrees")
    rec.log_action("turn left 45 degrees")
    traj = [{"t": 0.1 * i, "x": x0 + 0.1 * i, "y": 0.05 * i, "yaw_deg": 4.5 * i} for i in range(11)]
    result = {"status": "ok", "sim_seconds": 1.0, "trajectory": traj, "end_pose": traj[-1]}
    duration = rec.log_execution(result, frame)
    rec.end_episode({"index": index, "command": "turn a bit left", "asked": True}, duration)


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "synthetic.rrd"
    frame = np.zeros((48, 64, 3), np.uint8)
    frame[:, :32] = 200
    with R.Recorder(R.RecordingConfig(path=str(path), max_pose_samples=5)) as rec:
        rec.log_world(BOXES)
        _episode(rec, 0, frame, 0.0)
        _episode(rec, 1, frame, 1.0)
    return path, R.read_recording(path)


def test_entities_and_values_read_back(written):
    _, data = written
    for path in (R.WORLD_PARTS["wall"], R.WORLD_PARTS["object"], R.ROBOT, R.TRAJECTORY,
                 R.CAMERA_COMMAND, R.CAMERA_AFTER, R.CANDIDATES_PROBS, R.CANDIDATES_TABLE,
                 R.SIGNAL_MARGIN, R.SIGNAL_TAU, R.DIALOGUE, R.EPISODE_RECORD):  # fmt: skip
        assert path in data, f"{path} missing; have {sorted(data)}"
    assert data[R.WORLD_PARTS["wall"]][0]["static"]
    assert data[R.WORLD_PARTS["object"]][0]["Boxes3D:labels"] == ["shoe"]
    lines = [r["TextLog:text"][0] for r in data[R.DIALOGUE] if r["episode"] == 0]
    assert [line.split(":")[0] for line in lines] == [
        "[0] command",
        "robot asks [angle]",
        "answer",
        "action",
        "status",
    ]  # in the order said
    assert lines[0] == "[0] command: turn a bit left" and "How far should I turn?" in lines[1]
    assert lines[2] == "answer: about forty five -> 45 degrees"
    assert lines[3] == "action: turn left 45 degrees" and lines[4] == "status: ok"
    bars = data[R.CANDIDATES_PROBS]
    assert [r["episode"] for r in bars] == [0, 1]
    assert np.allclose(bars[0]["BarChart:values"][0]["buffer"], [0.55, 0.30], atol=1e-6)
    assert "turn left 90 degrees" in data[R.CANDIDATES_TABLE][0]["TextDocument:text"][0]
    assert data[R.SIGNAL_TAU][0]["Scalars:scalars"] == [pytest.approx(0.4)]


def test_image_size_and_pose_moves(written):
    _, data = written
    blob = bytes(data[R.CAMERA_COMMAND][0]["EncodedImage:blob"][0])
    assert Image.open(io.BytesIO(blob)).size == (64, 48)
    poses = [r for r in data[R.ROBOT] if r["episode"] == 0]
    xs = [r["Transform3D:translation"][0][0] for r in poses]
    assert len(poses) <= 5 + 2 and xs[-1] - xs[0] == pytest.approx(1.0, abs=1e-5)
    angle = poses[-1]["Transform3D:rotation_axis_angle"][0]["angle"]
    assert angle == pytest.approx(np.deg2rad(45.0), abs=1e-5)


def test_sim_time_runs_on_across_episodes(written):
    _, data = written
    starts = [r["sim_time"] for r in data[R.DIALOGUE] if "command:" in r["TextLog:text"][0]]
    assert starts[0] == 0.0 and starts[1] >= 1.0  # episode 1 starts after episode 0's second
    assert all(r["episode"] == 1 for r in data[R.ROBOT] if r["sim_time"] > starts[1])


def test_blueprint_travels_with_the_file(written):
    from rerun.chunk import RrdReader

    path, _ = written
    reader = RrdReader(path)
    assert [r.application_id for r in reader.recordings()] == [R.APPLICATION_ID]
    assert len(reader.blueprints()) == 1


@pytest.mark.skipif(shutil.which("rerun") is None, reason="the rerun CLI is not on PATH")
def test_rrd_verify_passes(written):
    path, _ = written
    proc = subprocess.run(["rerun", "rrd", "verify", str(path)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_config_validation():
    with pytest.raises(ValueError):
        R.RecordingConfig(path="x.txt")
    with pytest.raises(ValueError):
        R.RecordingConfig(path=None)
    with pytest.raises(ValueError):
        R.RecordingConfig(jpeg_quality=101)


def test_candidates_table_escapes_pipes():
    md = R.candidates_markdown(["a | b"], [1.0])
    assert "a \\| b" in md and md.count("\n") == 2
