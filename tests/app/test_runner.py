"""The episode runner end to end: a real (tiny) TF-IDF model, the AskToAct agent, the MuJoCo
``main`` world and a Rerun recording read back with rerun's own reader."""

from __future__ import annotations

import io
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

os.environ.setdefault("RERUN_ANALYTICS", "false")
os.environ.setdefault("MUJOCO_GL", "egl")

from asktoact.cli.main import main  # noqa: E402
from asktoact.episodes.demo import DEMO_EPISODES, cached_model, terminal_commands  # noqa: E402
from asktoact.episodes.dialogue import read_person_answer  # noqa: E402
from asktoact.episodes.runner import (  # noqa: E402
    EpisodeRunner,
    EpisodeSpec,
    KeyboardAnswers,
    OracleAnswers,
    ScriptedAnswers,
    parse_person_answer,
)
from asktoact.grounding.models import make_model  # noqa: E402
from asktoact.policy import AskToAct, ThresholdPolicy  # noqa: E402
from asktoact.recording import paths as P  # noqa: E402
from asktoact.recording.config import RecordingConfig  # noqa: E402
from asktoact.recording.readback import read_recording  # noqa: E402
from asktoact.recording.recorder import Recorder  # noqa: E402
from asktoact.sim import SimConfig, make_env  # noqa: E402

TINY = [
    ("turn left", "turn left 90 degrees"), ("turn to your left", "turn left 90 degrees"),
    ("turn right", "turn right 90 degrees"), ("turn to your right", "turn right 90 degrees"),
    ("go forward two feet", "move forward 2 feet"), ("move up two feet", "move forward 2 feet"),
    ("go forward five feet", "move forward 5 feet"), ("move up five feet", "move forward 5 feet"),
    ("take a photo", "send image"), ("send a picture", "send image"),
]  # fmt: skip
START = "kitchen hallway"  # facing east, five metres of open floor


def _tiny_model():
    rows = [
        {"id": str(i), "instruction": t, "label": lab, "file_name": "x.jpg"}
        for i, (t, lab) in enumerate(TINY * 3)
    ]
    return make_model("tfidf", {"char_ngrams": (0, 0), "max_iter": 200}).fit(rows)


@pytest.fixture(scope="module")
def model():
    return _tiny_model()


@pytest.fixture(scope="module")
def model_dir(model, tmp_path_factory):
    folder = tmp_path_factory.mktemp("model")
    model.save(folder)
    return folder


@pytest.fixture(scope="module")
def env():
    e = make_env("main", config=SimConfig(width=64, height=48))
    yield e
    e.close()


def _runner(model, env, tau, answers, recorder=None):
    env.reset(seed=0, options={"start": START})
    agent = AskToAct(policy=ThresholdPolicy(tau), mechanism="prune", k=5)
    return EpisodeRunner(model, agent, env, answers, recorder)


def test_tau_zero_acts_and_the_robot_moves(model, env):
    r = _runner(model, env, 0.0, OracleAnswers()).run(
        EpisodeSpec("go forward two feet", "move forward 2 feet")
    )
    assert not r.asked and r.question is None
    assert r.final_label == r.top_labels[0] and r.status == "ok" and r.correct
    moved = np.hypot(r.end_pose["x"] - r.start_pose["x"], r.end_pose["y"] - r.start_pose["y"])
    assert moved == pytest.approx(0.6096, abs=0.06)


def test_a_persons_words_pick_the_candidate(model, env):
    runner = _runner(model, env, 1.0, ScriptedAnswers())  # tau 1: always ask
    r = runner.run(
        EpisodeSpec("turn", None, {"direction": "to the right please", "angle": "ninety"})
    )
    assert r.asked and r.question["slot"] == "direction"  # the top pair: turn left / turn right
    assert r.answer_text == "to the right please" and r.answer_value == "right"
    assert r.final_label == "turn right 90 degrees" and r.status == "ok" and r.correct is None
    assert r.end_pose["yaw_deg"] == pytest.approx(r.start_pose["yaw_deg"] - 90.0, abs=3.0)


def test_keyboard_answers_read_through_the_grammar():
    from asktoact.policy import Question

    q = Question("distance", "distance", "How far should I move?", ("2 feet", "5 feet"))
    said = []
    src = KeyboardAnswers(read=lambda prompt: said.append(prompt) or "about two feet")
    spec = EpisodeSpec("move forward")
    assert src.answer(q, spec).value == "2 feet"
    assert said == ["robot: How far should I move?\nyou> "]

    def eof(prompt):
        raise EOFError

    assert KeyboardAnswers(read=eof).answer(q, spec).value is None
    confirm = Question("confirmation", "confirmation", "Do you want me to stop?", (), "stop")
    assert parse_person_answer(confirm, "yes do it") == "yes"
    # "no" to a proposed action calls the episode off (nothing moves), it picks nothing else
    assert read_person_answer(confirm, "nope").cancel
    assert parse_person_answer(q, "   ") is None
    where = Question(
        "target", "target", "Where should I go, kitchen or foyer?", ("kitchen", "foyer")
    )
    assert parse_person_answer(where, "the kitchen") == "kitchen"
    way = Question("direction", "direction", "Which way should I turn, left or right?")
    assert parse_person_answer(way, "umm to the left") == "left"


def test_terminal_commands_end_cleanly_at_end_of_input():
    lines = iter(["turn left", "", "take a photo"])

    def read_eof(prompt):
        try:
            return next(lines)
        except StopIteration:
            raise EOFError from None

    specs = list(terminal_commands(read=read_eof, write=lambda *a: None))
    assert [s.instruction for s in specs] == ["turn left", "take a photo"]


def test_recorded_episode_reads_back(model, env, tmp_path):
    path = tmp_path / "run.rrd"
    with Recorder(RecordingConfig(path=str(path))) as rec:
        runner = _runner(model, env, 1.0, OracleAnswers(), rec)
        results = runner.run_all(
            [
                EpisodeSpec("go forward five feet", "move forward 5 feet"),
                EpisodeSpec("take a photo", "send image"),
            ]
        )
    data = read_recording(path)
    lines = [row["TextLog:text"][0] for row in data[P.DIALOGUE]]
    assert lines[0] == "[0] command: go forward five feet"
    assert any(
        line.startswith("robot asks") and results[0].question["text"] in line for line in lines
    )
    assert f"action: {results[0].final_label}" in lines
    bars = data[P.CANDIDATES_PROBS]
    assert np.allclose(bars[0]["BarChart:values"][0]["buffer"], results[0].top_probs, atol=1e-6)
    frames = [r for r in data[P.CAMERA_COMMAND] if r.get("EncodedImage:blob")]
    blob = bytes(frames[0]["EncodedImage:blob"][0])
    assert Image.open(io.BytesIO(blob)).size == (64, 48)
    after = [r for r in data[P.CAMERA_AFTER] if r.get("EncodedImage:blob")]
    assert [r["episode"] for r in after] == [0, 1]  # both frames of every episode
    assert len(data[P.ROBOT_WHEELS][0]["Cylinders3D:radii"]) == 4  # the MJCF's own wheels
    xs = [row["Transform3D:translation"][0][0] for row in data[P.ROBOT] if row["episode"] == 0]
    assert max(xs) - min(xs) > 1.0  # five feet east, if the oracle's answer kept it
    record = json.loads(data[P.EPISODE_RECORD][1]["json"][0])
    assert record["instruction"] == "take a photo" and record["status"] == results[1].status
    assert len(data[P.WORLD_PARTS["wall"]][0]["Boxes3D:centers"]) > 20  # the main world's walls
    if shutil.which("rerun"):
        proc = subprocess.run(["rerun", "rrd", "verify", str(path)], capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr


def test_corrupt_cache_is_retrained(model, tmp_path):
    folder = tmp_path / "cache" / "demo-model"
    folder.mkdir(parents=True)
    (folder / "model.json").write_text("{not json")
    calls = []
    got = cached_model(folder, lambda: calls.append(1) or _tiny_model(), log=lambda m: None)
    assert calls == [1] and list(got.classes_) == list(model.classes_)
    again = cached_model(folder, lambda: calls.append(1) or _tiny_model(), log=lambda m: None)
    assert calls == [1] and list(again.classes_) == list(model.classes_)  # loaded, not trained


def test_demo_cli_prints_a_line_per_episode(model_dir, tmp_path, capsys):
    rec = tmp_path / "demo.rrd"
    rc = main(
        ["demo", "--model", str(model_dir), "--record", str(rec), "--tau", "0.6", "--size", "64x48"]
    )
    out = capsys.readouterr().out
    assert rc == 0
    lines = [line for line in out.splitlines() if line.startswith("[")]
    assert len(lines) == len(DEMO_EPISODES) and all(" -> " in line for line in lines)
    assert rec.stat().st_size > 10_000


def test_demo_interactive_reads_the_terminal(model_dir, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("sys.stdin", io.StringIO("turn\nleft\n"))
    rec = tmp_path / "typed.rrd"
    rc = main(
        [
            "demo",
            "--interactive",
            "--model",
            str(model_dir),
            "--record",
            str(rec),
            "--tau",
            "1.0",
            "--size",
            "64x48",
        ]
    )
    out = capsys.readouterr().out
    assert rc == 0 and "robot:" in out and "1 episode:" in out


def test_run_cli_needs_a_model(capsys):
    assert main(["run", "--limit", "2"]) == 2
    assert "required: --model" in capsys.readouterr().err
    assert main(["run", "--episodes", "2"]) == 2  # the old count flag names its replacement
    assert "run --limit N" in capsys.readouterr().err


def test_run_cli_evaluates_and_records(model_dir, tmp_path, capsys):
    rec, out = tmp_path / "run.rrd", tmp_path / "run"
    rc = main(
        [
            "run",
            "--model",
            str(model_dir),
            "--split",
            "test",
            "--limit",
            "3",
            "--record",
            str(rec),
            "--out",
            str(out),
            "--size",
            "64x48",
            "--seed",
            "3",
        ]
    )
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)  # stdout is the summary alone
    assert summary["episodes"] == 3 and 0.0 <= summary["accuracy"] <= 1.0
    assert len((out / "episodes.jsonl").read_text().splitlines()) == 3
    written = json.loads((out / "summary.json").read_text())
    assert written["settings"]["seed"] == 3 and written["episodes"] == 3
    data = read_recording(rec)
    assert [row["episode"] for row in data[P.CANDIDATES_PROBS]] == [0, 1, 2]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the display check is Linux's")
def test_spawn_without_a_display_is_a_clear_error(model_dir, tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    rc = main(["demo", "--spawn", "--model", str(model_dir), "--record", str(tmp_path / "s.rrd")])
    assert rc == 2 and "--spawn needs a display" in capsys.readouterr().err


def test_a_clause_said_without_its_verb_takes_the_one_before():
    from asktoact.episodes.runner import _elliptical

    assert _elliptical(["turn right", "then right again"]) == ["turn right", "turn right again"]
    assert _elliptical(["move forward 2 feet", "take a picture"])[1] == "take a picture"
    assert _elliptical(["go to the kitchen", "the tv room"])[1] == "the tv room"  # no way/amount
