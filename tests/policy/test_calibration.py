"""Temperature scaling: the fit recovers a known temperature, ECE/NLL move the right way."""

import numpy as np
import pytest

from asktoact.policy.calibration import (
    Calibration,
    apply_temperature,
    calibration_report,
    ece,
    fit_temperature,
    gold_index,
    nll,
    write_reliability_diagram,
)


def _sharpened(seed=0, n=3000, c=6, temperature=3.0):
    """Labels drawn from softmax(z); the model reports softmax(3 z): over-confident by T = 3."""
    rng = np.random.default_rng(seed)
    z = rng.normal(size=(n, c)) * 1.5
    true = np.exp(z) / np.exp(z).sum(axis=1, keepdims=True)
    gold = np.array([rng.choice(c, p=p) for p in true])
    return apply_temperature(true, 1.0 / temperature), gold


def test_fit_recovers_the_temperature_and_lowers_nll_and_ece():
    probs, gold = _sharpened()
    t = fit_temperature(probs, gold)
    assert t == pytest.approx(3.0, rel=0.1)
    cal = apply_temperature(probs, t)
    assert nll(cal, gold) < nll(probs, gold)
    assert ece(cal, gold) < ece(probs, gold) / 2


def test_temperature_keeps_the_ranking_and_sums_to_one():
    probs, _ = _sharpened(n=50)
    cal = apply_temperature(probs, 2.5)
    assert np.allclose(cal.sum(axis=1), 1.0)
    assert (np.argsort(-cal, axis=1) == np.argsort(-probs, axis=1)).all()
    assert apply_temperature(probs, 1.0) is not None and np.allclose(
        apply_temperature(probs, 1.0), probs
    )


def test_zero_probabilities_stay_zero_and_unknown_golds_are_left_out():
    probs = np.array([[0.7, 0.3, 0.0], [0.2, 0.8, 0.0]])
    assert apply_temperature(probs, 2.0)[:, 2].tolist() == [0.0, 0.0]
    gold = gold_index(["a", "never seen"], ["a", "b", "c"])
    assert gold.tolist() == [0, -1]
    assert nll(probs, gold) == pytest.approx(-np.log(0.7))


def test_calibration_record_round_trips_and_rejects_bad_input(tmp_path):
    probs, gold = _sharpened(n=400)
    c = Calibration.fit("temperature", probs, gold)
    assert Calibration.from_dict(c.to_dict()) == c
    assert Calibration.from_dict(None) == Calibration()
    assert Calibration.fit("raw", probs, gold).temperature == 1.0
    with pytest.raises(ValueError):
        Calibration("platt")
    report = calibration_report(c.temperature, {"test": (probs, gold)})
    assert report["test"]["ece_calibrated"] < report["test"]["ece_raw"]
    path = write_reliability_diagram(tmp_path / "rel.png", report, "test")
    assert path.read_bytes()[:4] == b"\x89PNG"


def test_the_agent_reads_calibrated_probabilities_and_policy_json_keeps_the_temperature(tmp_path):
    from asktoact.policy import AskToAct, ThresholdPolicy, load_agent, save_policy

    classes = ["turn left 90 degrees", "turn right 90 degrees", "send image"]
    probs = np.array([0.6, 0.3, 0.1])
    calibrated = AskToAct(
        policy=ThresholdPolicy(tau=0.25), calibration=Calibration("temperature", 3.0)
    )
    raw = AskToAct(policy=ThresholdPolicy(tau=0.25))
    d_raw, d_cal = raw.decide(probs, classes, "turn"), calibrated.decide(probs, classes, "turn")
    assert d_raw.margin == pytest.approx(0.3) and not d_raw.asked
    assert d_cal.margin < 0.25 and d_cal.asked  # T = 3 softens the margin below tau
    assert d_cal.top_labels == d_raw.top_labels
    save_policy(tmp_path, calibrated)
    again = load_agent(tmp_path)
    assert again.calibration == Calibration("temperature", 3.0)
    assert again.decide(probs, classes, "turn").margin == pytest.approx(d_cal.margin)
