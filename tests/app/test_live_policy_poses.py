"""Fitting execution-priced live with the validation rows' own command-time poses
(``--policy-poses``): the candidates are grouped by where the simulator leaves the robot, so
the fit's loss is the execution-level one, never above the label-level one."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from asktoact.episodes.demo import demo_model  # noqa: E402
from asktoact.episodes.live_policy import fit_live_policy, live_validation  # noqa: E402
from asktoact.errors import AskToActError  # noqa: E402
from asktoact.policy.priced import ExecutionPricedPolicy  # noqa: E402

ROWS = 30


@pytest.fixture(scope="module")
def model():
    return demo_model(log=lambda _line: None)


@pytest.fixture(scope="module")
def fits(model):
    return (
        live_validation(model, "embedded", poses="reenact", limit=ROWS),
        live_validation(model, "embedded", limit=ROWS),
    )


def test_validation_rows_get_outcomes_from_their_own_poses(fits):
    posed, plain = fits
    assert len(posed.outcomes) == ROWS
    for o, p in zip(posed.outcomes, plain.outcomes, strict=True):
        assert o.labels == p.labels and p.group == tuple(range(len(p.labels)))
        assert max(o.group) < len(o.labels) and o.group[0] == 0
    merged = sum(len(set(o.group)) < len(o.labels) for o in posed.outcomes)
    assert merged > 0  # some candidates end in one place from where the robot stood
    # a gold label outside the candidates can still be reached by one of them
    assert sum(o.gold_group >= 0 for o in posed.outcomes) >= sum(
        p.gold_group >= 0 for p in plain.outcomes
    )


def test_the_execution_level_fit_never_loses_more_than_the_label_level_one(fits):
    posed, plain = fits
    a = ExecutionPricedPolicy(alpha=0.2).fit(posed)
    b = ExecutionPricedPolicy(alpha=0.2).fit(plain)
    assert a.fitted["always_act_loss"] <= b.fitted["always_act_loss"]
    risk_a, _ = a.losses(posed)
    risk_b, _ = a.losses(plain)
    assert np.all(risk_a <= risk_b + 1e-12)  # merged outcomes only add mass to the best one


def test_a_bad_pose_source_is_a_clear_error(model):
    with pytest.raises(AskToActError, match="policy-poses"):
        fit_live_policy("execution-priced", model, None, log=lambda _l: None, poses="nowhere")
