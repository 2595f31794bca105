"""The execution-priced ask policy: ask only when the probable candidates would leave the robot
in physically different places.

From the command-time pose the simulator executes the top-k candidates (``Prediction.outcomes``:
candidates that end in the same pose, status class and photos are one outcome;
:mod:`asktoact.sim.outcomes`). The probability mass is grouped by outcome and the robot would
act on the most probable outcome (its most probable label), so the risk of acting now is

    r = 1 - max_o sum_{y in top-k, outcome(y) = o} p_y

(the mass outside the top-k counts as risk: its outcomes are unknown). "turn left 90 degrees"
against "turn to face west" when facing north is one outcome, so no question; "move forward 2
feet" against "move forward 3 feet" is two.

The policy acts when r <= lambda and asks otherwise; lambda is set by conformal risk control
(Angelopoulos et al. 2022) on validation for the loss L_i(lambda) = 1[acts] * 1[the acted
outcome is not the gold label's], which grows with lambda and is bounded by B = 1:

    lambda_hat = max { lambda : n / (n + 1) * R_n(lambda) + B / (n + 1) <= alpha }

so that for an exchangeable test command E[L(lambda_hat)] <= alpha: the rate of acting without
a question and ending up somewhere else than the person meant is at most ``alpha``. What a
question costs is the other side: the smaller alpha, the more questions. A question asks about
one representative per outcome (policy/gain.py's best split, or the live loop's choice).

CRC's bound holds in expectation over the calibration draw: one fixed validation split can give
a lambda whose test loss is above alpha (measured here: 0.118 at alpha 0.1 on the paper split,
whose test is harder than its validation). :class:`ExecutionPricedRCPSPolicy`
(``execution-priced-rcps``) is the high-probability variant (risk-controlling prediction sets,
Bates et al. 2021, with Learn then Test's fixed-sequence search, Angelopoulos et al. 2021): the
largest lambda whose Hoeffding-Bentkus p-value for "the risk exceeds alpha" is below delta at
it and at every smaller lambda, so that P(E[L(lambda_hat)] <= alpha) >= 1 - delta over the
calibration draw. It asks more for the same alpha; that is the price of the stronger statement.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import ClassVar

import numpy as np
from scipy.stats import binom

from asktoact.policy.ask import AskDecision, Outcomes, Prediction, Validation, by_outcome
from asktoact.policy.calibration import apply_temperature, fit_temperature
from asktoact.policy.signals import top_k

NEVER_ACT = -1.0  # the threshold when no lambda meets the level: every command asks
ALWAYS_ACTS = NEVER_ACT  # the risk of a row decide acts on at any threshold (one outcome)


@dataclass
class ExecutionPricedPolicy:
    """Act on the most probable outcome when its risk is at most ``threshold`` (module doc)."""

    alpha: float = 0.1  # risk level: P(act and end in the wrong place) <= alpha
    threshold: float = NEVER_ACT  # lambda_hat from conformal risk control
    temperature: float = 1.0  # fitted on validation NLL
    k: int = 5  # candidates the simulator executes
    fitted: dict = field(default_factory=dict, compare=False)  # validation n, loss, ask rate

    name: ClassVar[str] = "execution-priced"
    uses_outcomes: ClassVar[bool] = True

    def __post_init__(self):
        if not 0.0 < float(self.alpha) < 1.0:
            raise ValueError(f"alpha must lie in (0, 1), got {self.alpha}")
        if not NEVER_ACT <= float(self.threshold) <= 1.0 or not float(self.temperature) > 0:
            raise ValueError("threshold must lie in [-1, 1] and temperature be positive")
        if int(self.k) < 1:
            raise ValueError("k must be at least 1")

    def outcome_risk(self, prediction: Prediction) -> tuple[float, tuple, tuple]:
        """(risk, representatives, masses) of one prediction's top-k outcomes."""
        p = apply_temperature(
            np.asarray(prediction.probs, dtype=np.float64)[None, :], self.temperature
        )[0]
        reps, mass = by_outcome(top_k(p, self.k), prediction, p)
        order = np.argsort(-np.asarray(mass), kind="stable")
        reps, mass = tuple(reps[i] for i in order), tuple(mass[i] for i in order)
        return float(np.clip(1.0 - mass[0], 0.0, 1.0)), reps, mass

    def decide(self, prediction: Prediction) -> AskDecision:
        """Ask when the risk of a wrong physical outcome is above the threshold."""
        risk, reps, mass = self.outcome_risk(prediction)
        ask = risk > self.threshold and len(reps) > 1
        return AskDecision(
            bool(ask), 1.0 - risk, 1.0 - self.threshold, reps, True, None if ask else reps[0], mass
        )

    def losses(self, validation: Validation, policy: ExecutionPricedPolicy | None = None):
        """(risk, wrong) per validation row: the risk of acting and whether the acted outcome
        misses the gold label's. A row whose top-k are all one outcome has nothing to ask about
        and :meth:`decide` acts on it whatever lambda is: its risk is :data:`ALWAYS_ACTS`, so
        the loss that risk control bounds is the loss of the decisions the policy makes."""
        policy = policy or self
        if validation.outcomes is None or len(validation.outcomes) != len(validation.golds):
            raise ValueError(
                f"{self.name} needs the candidates' outcomes on every validation "
                "row (command-time poses: eval --frames)"
            )
        risk, wrong = np.empty(len(validation.golds)), np.empty(len(validation.golds), bool)
        for i, out in enumerate(validation.outcomes):
            pred = Prediction(validation.probs[i], validation.classes, "", out)
            risk[i], reps, _ = policy.outcome_risk(pred)
            if len(reps) == 1:  # one outcome: decide acts at every lambda, so the loss counts it
                risk[i] = ALWAYS_ACTS
            wrong[i] = not acted_right(validation.classes[reps[0]], validation.golds[i], out)
        return risk, wrong

    def fit(self, validation: Validation) -> ExecutionPricedPolicy:
        """Temperature, then lambda_hat by conformal risk control at ``alpha``."""
        t = fit_temperature(validation.probs, validation.gold)
        scaled = replace(self, threshold=NEVER_ACT, temperature=t, fitted={})
        risk, wrong = self.losses(validation, scaled)
        lam = self.control(risk, wrong)
        acts = risk <= lam
        fitted = {
            "n": len(risk),
            "loss": float((acts & wrong).mean()),
            "ask_rate": float((~acts).mean()),
            "always_act_loss": float(wrong.mean()),
        }
        return replace(scaled, threshold=lam, fitted=fitted)

    def control(self, risk: np.ndarray, wrong: np.ndarray) -> float:
        """lambda_hat from the validation rows' risks and losses (CRC at ``alpha``)."""
        return risk_control(risk, wrong, self.alpha)

    def to_dict(self) -> dict:
        """JSON form for ``policy.json``."""
        return {
            "name": self.name,
            "alpha": float(self.alpha),
            "threshold": float(self.threshold),
            "temperature": float(self.temperature),
            "k": int(self.k),
            "fitted": self.fitted,
        }

    @classmethod
    def from_dict(cls, obj: dict) -> ExecutionPricedPolicy:
        """Read the JSON form back."""
        return cls(
            float(obj["alpha"]),
            float(obj["threshold"]),
            float(obj["temperature"]),
            int(obj["k"]),
            dict(obj.get("fitted") or {}),
        )


@dataclass
class ExecutionPricedRCPSPolicy(ExecutionPricedPolicy):
    """:class:`ExecutionPricedPolicy` with lambda from the high-probability bound (module doc):
    with probability at least ``1 - delta`` over the validation draw, the expected execution
    loss of acting is at most ``alpha``."""

    delta: float = 0.1  # the chance, over the calibration draw, that the bound fails

    name: ClassVar[str] = "execution-priced-rcps"

    def __post_init__(self):
        super().__post_init__()
        if not 0.0 < float(self.delta) < 1.0:
            raise ValueError(f"delta must lie in (0, 1), got {self.delta}")

    def control(self, risk: np.ndarray, wrong: np.ndarray) -> float:
        """lambda_hat by the Hoeffding-Bentkus fixed-sequence test at ``alpha``, ``delta``."""
        return risk_control_hb(risk, wrong, self.alpha, self.delta)

    def to_dict(self) -> dict:
        """JSON form for ``policy.json``: the base fields and ``delta``."""
        return {**super().to_dict(), "delta": float(self.delta)}

    @classmethod
    def from_dict(cls, obj: dict) -> ExecutionPricedRCPSPolicy:
        """Read the JSON form back."""
        base = ExecutionPricedPolicy.from_dict(obj)
        return cls(
            base.alpha, base.threshold, base.temperature, base.k, base.fitted, float(obj["delta"])
        )


def hb_p_value(loss: float, n: int, alpha: float) -> float:
    """The Hoeffding-Bentkus p-value of H0: risk > alpha, from the mean ``loss`` of ``n``
    losses in [0, 1] (Bates et al. 2021, eq. 16; Angelopoulos et al. 2021): the smaller of
    Hoeffding's exp(-n h(min(loss, alpha), alpha)) and Bentkus' e P(Binom(n, alpha) <= n loss)."""
    if n <= 0:
        return 1.0
    a = min(float(loss), alpha)

    def h(x: float, y: float) -> float:  # the Bernoulli relative entropy, 0 log 0 = 0
        out = (1 - x) * np.log((1 - x) / (1 - y))
        return out + (x * np.log(x / y) if x > 0 else 0.0)

    hoeffding = float(np.exp(-n * h(a, alpha)))
    bentkus = float(np.e * binom.cdf(np.ceil(n * float(loss)), n, alpha))
    return min(hoeffding, bentkus, 1.0)


def risk_control_hb(risk: np.ndarray, wrong: np.ndarray, alpha: float, delta: float) -> float:
    """The largest lambda (searched over the rows' own risks, smallest first) such that the
    Hoeffding-Bentkus p-value of "the loss of acting when risk <= lambda exceeds alpha" is below
    ``delta`` at it and at every smaller candidate (fixed-sequence testing: the loss grows with
    lambda, so one failure ends the search); NEVER_ACT when the first already fails."""
    r = np.asarray(risk, dtype=np.float64)
    w = np.asarray(wrong, bool)
    n = len(r)
    if n == 0:
        return NEVER_ACT
    values = np.unique(r)
    order = np.argsort(r, kind="stable")
    wrong_sorted = np.cumsum(w[order])
    upto = np.searchsorted(r[order], values, side="right")
    lam = NEVER_ACT
    for value, count in zip(values, wrong_sorted[upto - 1], strict=True):
        if hb_p_value(count / n, n, alpha) >= delta:
            break
        lam = float(value)
    return lam


def acted_right(label: str, gold: str, outcomes: Outcomes | None) -> bool:
    """Whether acting on ``label`` leaves the robot where ``gold`` would."""
    if label == gold:
        return True
    if outcomes is None or outcomes.gold_group is None or outcomes.gold_group < 0:
        return False
    where = dict(zip(outcomes.labels, outcomes.group, strict=True))
    return where.get(label) == outcomes.gold_group


def risk_control(risk: np.ndarray, wrong: np.ndarray, alpha: float, bound: float = 1.0) -> float:
    """The largest lambda with n/(n+1) R_n(lambda) + B/(n+1) <= alpha (conformal risk control,
    Angelopoulos et al. 2022) for the loss 1[risk <= lambda] * wrong, searched over the rows'
    own risks (the loss only steps there; stopping at a step is the conservative side);
    NEVER_ACT when acting on no row at all is the only lambda that meets the level, or none is."""
    r = np.asarray(risk, dtype=np.float64)
    w = np.asarray(wrong, bool)
    n = len(r)
    if n == 0 or bound / (n + 1) > alpha:
        return NEVER_ACT
    values = np.unique(r)
    order = np.argsort(r, kind="stable")
    wrong_sorted = np.cumsum(w[order])
    upto = np.searchsorted(r[order], values, side="right")  # rows with risk <= each value
    loss = wrong_sorted[upto - 1] / n
    ok = n / (n + 1) * loss + bound / (n + 1) <= alpha  # a prefix: the loss grows with lambda
    return float(values[ok].max()) if ok.any() else NEVER_ACT


def measured_risk(
    policy: ExecutionPricedPolicy,
    probs: np.ndarray,
    classes: Sequence[str],
    golds: Sequence[str],
    outcomes: Sequence[Outcomes],
    groups: Sequence[str] | None = None,
    *,
    resamples: int = 2000,
    seed: int = 42,
) -> dict:
    """On test rows: the execution loss of acting (against the level alpha), the ask rate and
    the acted-right rate, with 95% bootstrap intervals over ``groups`` (file_name)."""
    rows = Validation(
        probs,
        classes,
        golds,
        [""] * len(golds),
        np.zeros(len(golds)),
        np.zeros(len(golds)),
        outcomes=outcomes,
    )
    risk, wrong = policy.losses(rows)
    acts = risk <= policy.threshold
    loss = (acts & wrong).astype(float)
    g = np.asarray(groups if groups is not None else np.arange(len(loss)).astype(str))
    keys, inverse = np.unique(g, return_inverse=True)
    rng = np.random.default_rng(seed)
    draws = []
    for _ in range(resamples):
        pick = np.bincount(rng.integers(0, len(keys), len(keys)), minlength=len(keys))
        w = pick[inverse]
        draws.append((w * loss).sum() / w.sum())
    lo, hi = np.percentile(draws, [2.5, 97.5])
    return {
        "alpha": policy.alpha,
        "threshold": policy.threshold,
        "n": len(loss),
        "loss": float(loss.mean()),
        "loss_low": float(lo),
        "loss_high": float(hi),
        "ask_rate": float((~acts).mean()),
        "always_act_loss": float(wrong.mean()),
        "level_met": bool(loss.mean() <= policy.alpha),
    }
