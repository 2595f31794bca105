"""The ask-policy registry: every entry fits on the embedded data, decides, and round-trips
through policy.json with identical decisions; a corrupt policy.json is a clear error; the
conformal coverage guarantee and the execution-priced policy's behaviour."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from asktoact.errors import ArtifactError
from asktoact.grounding.data import load_splits
from asktoact.policy import AskToAct, load_agent, save_policy
from asktoact.policy.ask import AskPolicy, Outcomes, Prediction, Validation
from asktoact.policy.calibration import apply_temperature as scaled
from asktoact.policy.conformal import ConformalSets
from asktoact.policy.oracle import oracle_answer
from asktoact.policy.priced import (
    ExecutionPricedPolicy,
    ExecutionPricedRCPSPolicy,
    acted_right,
    hb_p_value,
    risk_control,
    risk_control_hb,
)
from asktoact.policy.registry import ASK_POLICIES, make_policy, policy_from_dict
from asktoact.policy.set_policies import LACPolicy, MondrianPolicy, coverage


def _probs(golds, classes, rng, sharp=3.0):
    """A model stand-in: the gold label (or, now and then, another) made likely."""
    index = {c: i for i, c in enumerate(classes)}
    logits = rng.normal(0, 1, (len(golds), len(classes)))
    for i, g in enumerate(golds):
        j = index[g] if rng.random() > 0.06 else rng.integers(len(classes))
        logits[i, j] += sharp + rng.normal(0, 1)
    e = np.exp(logits - logits.max(axis=1, keepdims=True))
    return e / e.sum(axis=1, keepdims=True)


@pytest.fixture(scope="module")
def embedded():
    """The embedded data's validation and test rows with stand-in probabilities over its train
    vocabulary (no model training: these tests are about the policies)."""
    splits = load_splits("embedded", seed=42)
    classes = tuple(sorted({r["label"] for r in splits["train"]}))
    rng = np.random.default_rng(0)
    out = {}
    for name in ("validation", "test"):
        rows = [r for r in splits[name] if r["label"] in classes][:150]
        probs = _probs([r["label"] for r in rows], classes, rng)
        out[name] = (rows, probs)
    rows, probs = out["validation"]
    top = probs.argmax(axis=1)
    now = np.array([classes[t] == r["label"] for t, r in zip(top, rows, strict=True)])
    draw = rng.random(len(rows))  # asking fixes most wrong top-1s and breaks a few right ones
    asked = np.where(now, draw > 0.3, draw < 0.6)
    counts = np.array([sum(r["label"] == c for r in splits["train"]) for c in classes])
    outs = [_outcomes(p, classes, r["label"]) for p, r in zip(probs, rows, strict=True)]
    v = Validation(
        probs,
        classes,
        [r["label"] for r in rows],
        [r["instruction"] for r in rows],
        now,
        asked,
        train_counts=counts,
        outcomes=outs,
    )
    return v, out["test"]


def _outcomes(p, classes, gold=None):
    """Top-5 outcomes where every turn of the same size is one outcome (a stand-in simulator)."""
    labels = tuple(classes[i] for i in np.argsort(-p, kind="stable")[:5])
    keys = [" ".join(w for w in lab.split() if w not in ("left", "right")) for lab in labels]
    ids = tuple(keys.index(k) for k in keys)
    gold_group = -1
    if gold is not None:
        gk = " ".join(w for w in gold.split() if w not in ("left", "right"))
        gold_group = ids[keys.index(gk)] if gk in keys else -1
    return Outcomes(labels, ids, gold_group)


def _decisions(policy, rows, probs, classes):
    return [
        policy.decide(Prediction(p, classes, r["instruction"], _outcomes(p, classes)))
        for p, r in zip(probs, rows, strict=True)
    ]


@pytest.mark.parametrize("name", list(ASK_POLICIES))
def test_every_policy_fits_decides_and_round_trips(name, embedded, tmp_path):
    v, (rows, probs) = embedded
    policy = make_policy(name).fit(v)
    assert isinstance(policy, AskPolicy) and policy.name == name
    decisions = _decisions(policy, rows, probs, v.classes)
    assert 0 < sum(d.ask for d in decisions) < len(decisions)  # it both acts and asks
    save_policy(tmp_path, AskToAct(policy=policy))
    again = load_agent(tmp_path).policy
    assert type(again) is type(policy)
    assert _decisions(again, rows, probs, v.classes) == decisions


def test_the_agent_asks_a_set_policy_its_own_question_and_a_person_a_choice(embedded):
    v, _ = embedded
    policy = LACPolicy(alpha=0.1, thresholds={"all": 0.75})  # keeps labels with p >= 0.25
    classes = ("turn left 90 degrees", "move forward 2 feet", "send image")
    p = np.array([0.5, 0.45, 0.05])
    agent = AskToAct(policy=policy, mechanism="prune", choices=True)
    d = agent.decide(p, classes, "do it")
    assert d.asked and d.question.text == "Should I turn left 90 degrees, or move forward 2 feet?"
    answer = oracle_answer(d.question, "move forward 2 feet")
    assert agent.resolve(d, answer).final == "move forward 2 feet"
    same = Outcomes(classes[:2], (0, 0))  # both leave the robot in one place: nothing to ask
    assert not agent.decide(p, classes, "do it", outcomes=same).asked
    slot = AskToAct(policy=policy, mechanism="prune").decide(p, classes, "do it")
    assert slot.asked and slot.slot_question is not None  # no person: the splitting question


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{not json", "cannot read policy file"),
        ('{"schema": 99, "policy": {}}', "schema 99"),
        ('{"schema": 2, "policy": {"name": "telepathy"}}', "unknown ask policy 'telepathy'"),
        ('{"schema": 2, "policy": {"name": "conformal-lac", "alpha": 0.1}}', "lacks 'thresholds'"),
        ('{"schema": 2, "policy": {"name": "threshold", "tau": 7}}', "tau must lie in"),
        ('{"schema": 2}', "no 'policy' entry"),
    ],
)
def test_a_corrupt_policy_file_is_a_clear_error(tmp_path, text, message):
    (tmp_path / "policy.json").write_text(text)
    with pytest.raises(ArtifactError, match=message):
        load_agent(tmp_path)


def test_an_old_schema_1_policy_file_still_loads(tmp_path):
    agent = AskToAct()
    save_policy(tmp_path, agent)
    obj = json.loads((tmp_path / "policy.json").read_text())
    obj["schema"] = 1
    (tmp_path / "policy.json").write_text(json.dumps(obj))
    assert load_agent(tmp_path).policy == agent.policy
    with pytest.raises(ArtifactError, match="unknown ask policy"):
        policy_from_dict({"name": None})


def _exchangeable(rng, n, c=12):
    """Rows whose gold label is drawn from the row's own (calibrated) distribution."""
    logits = rng.normal(0, 2.0, (n, c))
    p = np.exp(logits) / np.exp(logits).sum(axis=1, keepdims=True)
    gold = np.array([rng.choice(c, p=row) for row in p])
    return p, gold


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    alpha=st.sampled_from([0.05, 0.1, 0.2, 0.3]),
    n_cal=st.integers(60, 400),
)
def test_conformal_sets_match_crepes_and_cover_exchangeable_rows(seed, alpha, n_cal):
    rng = np.random.default_rng(seed)
    classes = tuple(f"move forward {i} feet" for i in range(1, 13))
    p_cal, g_cal = _exchangeable(rng, n_cal)
    p_test, g_test = _exchangeable(rng, 3000)
    v = Validation(
        p_cal,
        classes,
        [classes[g] for g in g_cal],
        [""] * n_cal,
        np.zeros(n_cal),
        np.zeros(n_cal),
        train_counts=np.full(12, 50),
    )
    policy = LACPolicy(alpha=alpha).fit(v)
    sets = policy.sets(p_test, classes)
    # the stored threshold gives crepes' sets (non-smoothed p-values >= alpha)
    ref = ConformalSets.fit(scaled(p_cal, policy.temperature), g_cal, np.full(12, 50))
    assert np.array_equal(sets, ref.p_values(scaled(p_test, policy.temperature)) >= alpha)
    covered = sets[np.arange(len(g_test)), g_test].mean()
    # conditional on the calibration rows coverage is Beta-distributed around >= 1 - alpha
    slack = 4 * (np.sqrt(alpha * (1 - alpha) / (n_cal + 2)) + np.sqrt(alpha * (1 - alpha) / 3000))
    assert covered >= 1 - alpha - slack


def test_conformal_coverage_holds_on_average_over_calibration_draws():
    rng = np.random.default_rng(1)
    classes = tuple(f"move forward {i} feet" for i in range(1, 13))
    hits = []
    for _ in range(60):
        p_cal, g_cal = _exchangeable(rng, 100)
        p_test, g_test = _exchangeable(rng, 200)
        v = Validation(
            p_cal,
            classes,
            [classes[g] for g in g_cal],
            [""] * 100,
            np.zeros(100),
            np.zeros(100),
            train_counts=np.full(12, 50),
        )
        sets = LACPolicy(alpha=0.1).fit(v).sets(p_test, classes)
        hits.append(sets[np.arange(200), g_test].mean())
    assert np.mean(hits) >= 0.9 - 3 * np.std(hits) / np.sqrt(len(hits))


def test_mondrian_sets_are_kept_askable_and_both_coverages_are_reported(embedded):
    v, (rows, probs) = embedded
    policy = MondrianPolicy(alpha=0.1).fit(v)
    table = coverage(policy, probs, v.classes, [r["label"] for r in rows], v.train_counts)
    assert (
        table["asked"]["max_size"] <= 5 and table["set"]["max_size"] >= table["asked"]["max_size"]
    )
    assert table["asked"]["coverage"] <= table["set"]["coverage"]
    assert set(policy.thresholds) >= {"rare", "frequent"}


def test_execution_priced_does_not_ask_when_every_candidate_executes_the_same():
    classes = ("turn left 90 degrees", "turn to face west", "move forward 2 feet")
    policy = ExecutionPricedPolicy(alpha=0.1, threshold=0.05)
    p = np.array([0.5, 0.48, 0.02])
    same = Outcomes(classes, (0, 0, 0))
    d = policy.decide(Prediction(p, classes, "", same))
    assert not d.ask and d.confidence == pytest.approx(1.0)
    apart = Outcomes(classes, (0, 1, 2))
    assert policy.decide(Prediction(p, classes, "", apart)).ask
    # the mass of one outcome can outweigh a more probable single label: act on that outcome
    q = np.array([0.4, 0.3, 0.3])
    turns_differ = Outcomes(classes, (0, 1, 1))
    d = ExecutionPricedPolicy(threshold=0.45).decide(Prediction(q, classes, "", turns_differ))
    assert not d.ask and classes[d.act] == "turn to face west"


def test_risk_control_bounds_the_expected_loss_on_exchangeable_rows():
    rng = np.random.default_rng(3)
    losses = []
    for _ in range(200):
        risk = rng.uniform(0, 1, 301)
        wrong = rng.random(301) < risk  # a calibrated risk
        lam = risk_control(risk[:300], wrong[:300], 0.1)
        losses.append(float(risk[300] <= lam and wrong[300]))
    assert np.mean(losses) <= 0.1 + 3 * np.sqrt(0.1 * 0.9 / 200)
    assert risk_control(np.array([0.5]), np.array([True]), 0.1) == -1.0  # too few rows


def test_the_risk_controlled_loss_is_the_loss_of_the_decisions_made():
    # a row whose top-k all execute the same is acted on at any lambda (nothing to ask about),
    # however much mass lies outside the top-k: the fit must count its loss
    rng = np.random.default_rng(5)
    classes = tuple(f"move forward {i} feet" for i in range(1, 13))
    n = 400
    one = np.arange(n) % 10 == 0  # one outcome, flat probabilities: much mass outside the top-5
    probs = np.array([rng.dirichlet(np.full(12, 3.0 if o else 0.3)) for o in one])
    golds = [classes[rng.choice(12, p=p)] for p in probs]  # calibrated
    outs = []
    for i in range(n):
        labels = tuple(classes[j] for j in np.argsort(-probs[i], kind="stable")[:5])
        group = (0,) * 5 if one[i] else tuple(int(g) for g in rng.integers(0, 3, 5))
        group = tuple(sorted(set(group)).index(g) for g in group)
        gold = group[labels.index(golds[i])] if golds[i] in labels else -1
        outs.append(Outcomes(labels, group, gold))
    v = Validation(probs, classes, golds, [""] * n, np.zeros(n), np.zeros(n), outcomes=outs)
    policy = ExecutionPricedPolicy(alpha=0.1).fit(v)
    made = []
    for p, g, o in zip(probs, golds, outs, strict=True):
        d = policy.decide(Prediction(p, classes, "", o))
        made.append(not d.ask and not acted_right(classes[d.act], g, o))
    assert policy.fitted["loss"] == pytest.approx(np.mean(made))
    assert n / (n + 1) * np.mean(made) + 1 / (n + 1) <= 0.1  # the CRC bound, on what it does


def test_the_hoeffding_bentkus_p_value_is_a_valid_p_value_for_a_risk_above_alpha():
    # under H0 (true risk exactly alpha, the hardest case) P(p <= delta) <= delta; the bound is
    # conservative, so the rejection rate must not exceed delta (binomial noise allowed)
    rng = np.random.default_rng(11)
    n, alpha, delta = 400, 0.1, 0.1
    p = [hb_p_value(rng.binomial(n, alpha) / n, n, alpha) for _ in range(4000)]
    assert np.mean(np.asarray(p) <= delta) <= delta + 3 * np.sqrt(delta * (1 - delta) / 4000)
    # far below alpha it rejects; at or above alpha it never does
    assert hb_p_value(0.02, n, alpha) < 1e-3
    assert hb_p_value(0.1, n, alpha) > delta
    assert hb_p_value(0.3, n, alpha) == pytest.approx(1.0)  # Hoeffding's term is 1 above alpha
    assert hb_p_value(0.0, 0, alpha) == 1.0


def test_the_high_probability_bound_holds_per_calibration_draw_not_only_on_average():
    # CRC bounds E[loss] over calibration draws; RCPS bounds P(risk(lambda_hat) > alpha) by
    # delta. With a calibrated risk the true loss of acting when risk <= lam is known in closed
    # form: P(risk <= lam and wrong) = integral_0^lam r dr = lam^2 / 2 (risk ~ U(0, 1))
    rng = np.random.default_rng(4)
    alpha, delta, n = 0.1, 0.1, 500
    above_hb, above_crc, asks_hb, asks_crc = 0, 0, [], []
    for _ in range(300):
        risk = rng.uniform(0, 1, n)
        wrong = rng.random(n) < risk
        lam_hb = risk_control_hb(risk, wrong, alpha, delta)
        lam_crc = risk_control(risk, wrong, alpha)
        above_hb += max(lam_hb, 0.0) ** 2 / 2 > alpha
        above_crc += max(lam_crc, 0.0) ** 2 / 2 > alpha
        asks_hb.append(1 - max(lam_hb, 0.0))
        asks_crc.append(1 - max(lam_crc, 0.0))
    assert above_hb / 300 <= delta  # the 1 - delta statement
    assert above_crc / 300 > delta  # CRC alone overshoots on a good share of draws
    assert np.mean(asks_hb) > np.mean(asks_crc)  # the price: more questions
    assert risk_control_hb(np.array([0.5]), np.array([True]), alpha, delta) == -1.0


def test_the_rcps_policy_fits_more_cautiously_and_round_trips():
    rng = np.random.default_rng(5)
    classes = tuple(f"move forward {i} feet" for i in range(1, 13))
    n = 600
    probs = np.array([rng.dirichlet(np.full(12, 0.3)) for _ in range(n)])
    golds = [classes[rng.choice(12, p=p)] for p in probs]
    outs = []
    for i in range(n):
        labels = tuple(classes[j] for j in np.argsort(-probs[i], kind="stable")[:5])
        group = tuple(range(5))
        gold = labels.index(golds[i]) if golds[i] in labels else -1
        outs.append(Outcomes(labels, group, gold))
    v = Validation(probs, classes, golds, [""] * n, np.zeros(n), np.zeros(n), outcomes=outs)
    crc = ExecutionPricedPolicy(alpha=0.1).fit(v)
    hb = ExecutionPricedRCPSPolicy(alpha=0.1, delta=0.1).fit(v)
    assert hb.threshold <= crc.threshold and hb.fitted["ask_rate"] >= crc.fitted["ask_rate"]
    assert hb.fitted["loss"] <= crc.fitted["loss"] <= 0.1
    back = policy_from_dict(json.loads(json.dumps(hb.to_dict())))
    assert isinstance(back, ExecutionPricedRCPSPolicy) and back == hb
    with pytest.raises(ValueError, match="delta"):
        ExecutionPricedRCPSPolicy(delta=1.5)
