"""The execution-priced policy in the live loop prices from the robot's current pose: two
probable candidates that end in the same place are not asked about, two that end apart are,
and the same pair flips when the robot faces another way (the runner's OutcomeProbe, the
MuJoCo ``main`` world)."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from asktoact.episodes.runner import EpisodeRunner, EpisodeSpec, OracleAnswers  # noqa: E402
from asktoact.grounding.models import make_model  # noqa: E402
from asktoact.grounding.targets import read_label  # noqa: E402
from asktoact.policy import AskToAct  # noqa: E402
from asktoact.policy.priced import ExecutionPricedPolicy  # noqa: E402
from asktoact.sim import SimConfig, make_env  # noqa: E402
from asktoact.sim.outcomes import OutcomeProbe  # noqa: E402

# one command, two labels each: the model splits its mass between them
ROWS = [
    ("rotate please", "turn left 90 degrees"),
    ("rotate please", "turn to face north"),
    ("drive ahead", "move forward 2 feet"),
    ("drive ahead", "move forward 5 feet"),
]
START = "kitchen hallway"  # facing east, open floor ahead


@pytest.fixture(scope="module")
def runner():
    rows = [
        {"id": str(i), "instruction": t, "label": lab, "file_name": "x.jpg"}
        for i, (t, lab) in enumerate(ROWS * 4)
    ]
    model = make_model("tfidf", {"char_ngrams": (0, 0), "max_iter": 200}).fit(rows)
    env = make_env("main", config=SimConfig(width=32, height=24))
    agent = AskToAct(policy=ExecutionPricedPolicy(alpha=0.1, threshold=0.3), mechanism="prune")
    probe = (OutcomeProbe(read_label), "main")
    yield EpisodeRunner(model, agent, env, OracleAnswers(), probe=probe)
    probe[0].close()
    env.close()


def _run(runner, text, gold, yaw=None):
    runner.env.reset(seed=0, options={"start": START})
    if yaw is not None:
        runner.env.reset(options={"pose": {**runner.env.pose, "yaw_deg": yaw}})
    return runner.run(EpisodeSpec(text, gold_label=gold))


def test_candidates_that_end_in_one_place_are_not_asked_about(runner):
    rec = _run(runner, "rotate please", "turn to face north")  # facing east: both face north
    assert set(rec.top_labels[:2]) == {"turn left 90 degrees", "turn to face north"}
    assert not rec.asked
    assert rec.status == "ok" and abs(((runner.env.pose["yaw_deg"] - 90) + 180) % 360 - 180) < 15


def test_candidates_that_end_apart_are_asked_about(runner):
    rec = _run(runner, "drive ahead", "move forward 5 feet")  # 2 feet and 5 feet: two places
    assert set(rec.top_labels[:2]) == {"move forward 2 feet", "move forward 5 feet"}
    assert rec.asked and rec.final_label == "move forward 5 feet"


def test_the_price_is_read_from_the_robots_current_pose(runner):
    rec = _run(runner, "rotate please", "turn to face north", yaw=90.0)  # facing north now
    assert rec.asked  # a left turn now faces west, the other stays north: two places
    assert rec.final_label == "turn to face north"
