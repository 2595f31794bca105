"""Conformal prediction sets as ask policies (KnowNo-style: ask unless one outcome is left).

Three registry entries, all split conformal at a fixed miscoverage ``alpha`` on temperature-
scaled probabilities (policy/calibration.py; scaling keeps the ranking), calibrated on the
validation rows whose gold label is in the model's vocabulary (policy/conformal.py, crepes):

- ``conformal-lac``: the LAC score 1 - p_y (Sadinle et al. 2019), smallest sets on average;
- ``conformal-aps``: the APS score (Romano et al. 2020), the mass ranked at or above y;
- ``conformal-mondrian``: LAC calibrated per label-frequency cluster (rare < 10 training rows
  <= medium < 100 <= frequent), so each cluster gets its own threshold. Rare labels sit in sets
  of dozens of labels at that threshold, which nobody can be asked about, so the asked set is
  kept *askable*: its ``max_set`` most probable members (default 5). The full Mondrian set's
  coverage and size are reported beside the asked set's (:func:`coverage`);
- ``conformal-clustered``: clustered conformal (Ding et al. 2023): the labels with enough
  validation rows are pooled by the distribution of their LAC scores (k-means on score
  quantiles, on one part of the validation rows) and every cluster is calibrated on the rest;
  labels with too few rows to be clustered fall back to their frequency bucket (Ding et al.'s
  single null cluster would give the rare labels LAC's marginal threshold, i.e. LAC's rare
  coverage). Asked like the Mondrian policy, about its ``max_set`` most probable members.

A set is merged by outcome when the simulator says where its members leave the robot
(``Prediction.outcomes``): members that execute the same are one outcome. The policy asks when
more than one outcome is left, the question that splits them best (policy/gain.py), or, in the
live loop, the choice between them ("Should I turn left 90 degrees, or move forward 2 feet?").
One outcome: act on its most probable member. An empty set acts on the top-1.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import ClassVar

import numpy as np

from asktoact.policy.ask import AskDecision, Prediction, Validation, by_outcome, check_unit
from asktoact.policy.calibration import apply_temperature, fit_temperature
from asktoact.policy.conformal import (
    BUCKETS,
    ConformalSets,
    bucket_of,
    category_thresholds,
    nonconformity,
    set_threshold,
)

DEFAULT_ALPHA = 0.1
ASKABLE = 5  # the Mondrian policy asks about at most this many members


@dataclass
class ConformalPolicy:
    """A split conformal set policy (one of the three registry entries below)."""

    alpha: float = DEFAULT_ALPHA  # miscoverage: the set holds the gold with P >= 1 - alpha
    temperature: float = 1.0  # fitted on validation NLL
    thresholds: dict = field(default_factory=lambda: {"all": float("inf")})  # cluster -> q
    clusters: dict = field(default_factory=dict)  # label -> cluster (Mondrian); others: "all"
    max_set: int | None = None  # the asked set's size limit (None: the whole set)

    name: ClassVar[str] = "conformal"
    uses_outcomes: ClassVar[bool] = True  # members that execute the same are one outcome
    score: ClassVar[str] = "lac"
    binning: ClassVar[str] = "marginal"
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        self.alpha = check_unit("alpha", self.alpha)
        if not 0.0 < self.alpha < 1.0:
            raise ValueError(f"alpha must lie in (0, 1), got {self.alpha}")
        if not float(self.temperature) > 0:
            raise ValueError(f"temperature must be positive, got {self.temperature}")
        self.thresholds = {str(k): float(v) for k, v in dict(self.thresholds).items()}
        self.clusters = {str(k): str(v) for k, v in dict(self.clusters).items()}
        unknown = set(self.clusters.values()) - set(self.thresholds)
        if unknown or not self.thresholds:
            raise ValueError(f"clusters without a threshold: {sorted(unknown)}")
        if self.max_set is not None and int(self.max_set) < 1:
            raise ValueError("max_set must be at least 1")

    # ------------------------------------------------------------ fitting
    def fit(self, validation: Validation) -> ConformalPolicy:
        """Temperature, then the cluster thresholds at ``alpha`` on the validation rows."""
        t = fit_temperature(validation.probs, validation.gold)
        counts = validation.train_counts
        if counts is None:
            if self.binning != "marginal":
                raise ValueError(f"{self.name} needs the training label counts")
            counts = np.ones(len(validation.classes), dtype=np.int64)
        probs = apply_temperature(validation.probs, t)
        sets = ConformalSets.fit(
            probs, validation.gold, counts, score=self.score, binning=self.binning
        )
        by_bin = category_thresholds(sets, self.alpha)
        if self.binning == "marginal":
            return replace(self, temperature=t, thresholds={"all": by_bin[0]}, clusters={})
        names = {i: b for i, b in enumerate(BUCKETS)}
        clusters = {
            c: names[int(b)] for c, b in zip(validation.classes, sets.label_bins, strict=True)
        }
        thresholds = {names[b]: q for b, q in by_bin.items()}
        thresholds.setdefault("all", float("inf"))  # a label the fit never saw: never rejected
        return replace(self, temperature=t, thresholds=thresholds, clusters=clusters)

    # ------------------------------------------------------------ sets
    def _label_thresholds(self, classes: Sequence[str]) -> np.ndarray:
        key = tuple(classes)
        if key not in self._cache:
            default = self.thresholds.get("all", self.thresholds.get("rare", float("inf")))
            self._cache.clear()
            self._cache[key] = np.array(
                [self.thresholds.get(self.clusters.get(c, "all"), default) for c in classes]
            )
        return self._cache[key]

    def slack(self, probs: np.ndarray, classes: Sequence[str]) -> np.ndarray:
        """(N, C) score minus the label's threshold: a label is in the set where it is <= 0."""
        p = apply_temperature(np.atleast_2d(np.asarray(probs, dtype=np.float64)), self.temperature)
        return nonconformity(p, self.score) - self._label_thresholds(classes)[None, :]

    def sets(self, probs: np.ndarray, classes: Sequence[str]) -> np.ndarray:
        """(N, C) membership of the full conformal sets."""
        return self.slack(probs, classes) <= 0

    def asked_members(self, probs: np.ndarray, in_set: np.ndarray) -> np.ndarray:
        """The members the policy asks about, most probable first (at most ``max_set``)."""
        idx = np.flatnonzero(in_set)
        idx = idx[np.argsort(-np.asarray(probs)[idx], kind="stable")]
        return idx if self.max_set is None else idx[: int(self.max_set)]

    # ------------------------------------------------------------ deciding
    def decide(self, prediction: Prediction) -> AskDecision:
        """Ask when the set (merged by outcome) holds more than one outcome."""
        p = np.asarray(prediction.probs, dtype=np.float64)
        slack = self.slack(p, prediction.classes)[0]
        second = float(np.partition(slack, 1)[1]) if len(slack) > 1 else float("inf")
        members = self.asked_members(p, slack <= 0)
        if len(members) == 0:  # an empty set guarantees nothing: act on the top-1
            return AskDecision(False, -second, 0.0)
        reps, mass = by_outcome(members, prediction, p)
        ask = len(reps) > 1
        return AskDecision(ask, -second, 0.0, reps, True, None if ask else reps[0], mass)

    # ------------------------------------------------------------ policy.json
    def to_dict(self) -> dict:
        """JSON form for ``policy.json`` (inf thresholds as the strings JSON lacks)."""
        return {
            "name": self.name,
            "score": self.score,
            "binning": self.binning,
            "alpha": self.alpha,
            "temperature": self.temperature,
            "thresholds": {k: _num(v) for k, v in self.thresholds.items()},
            "clusters": self.clusters,
            "max_set": self.max_set,
        }

    @classmethod
    def from_dict(cls, obj: dict) -> ConformalPolicy:
        """Read the JSON form back."""
        if (
            obj.get("score", cls.score) != cls.score
            or obj.get("binning", cls.binning) != cls.binning
        ):
            raise ValueError(f"a {obj.get('score')}/{obj.get('binning')} entry under {cls.name}")
        thresholds = obj["thresholds"]
        if not isinstance(thresholds, dict):
            raise TypeError("thresholds must map clusters to numbers")
        return cls(
            alpha=float(obj["alpha"]),
            temperature=float(obj["temperature"]),
            thresholds={k: float(v) for k, v in thresholds.items()},
            clusters=dict(obj.get("clusters") or {}),
            max_set=None if obj.get("max_set") is None else int(obj["max_set"]),
        )


def _num(x: float) -> float | str:
    return x if np.isfinite(x) else ("inf" if x > 0 else "-inf")


@dataclass
class LACPolicy(ConformalPolicy):
    """Split conformal, LAC score, one threshold for every label."""

    name: ClassVar[str] = "conformal-lac"
    score: ClassVar[str] = "lac"
    binning: ClassVar[str] = "marginal"


@dataclass
class APSPolicy(ConformalPolicy):
    """Split conformal, APS score (non-randomised), one threshold for every label."""

    name: ClassVar[str] = "conformal-aps"
    score: ClassVar[str] = "aps"
    binning: ClassVar[str] = "marginal"


@dataclass
class MondrianPolicy(ConformalPolicy):
    """LAC calibrated per label-frequency cluster; asks about its ``max_set`` most probable."""

    max_set: int | None = ASKABLE

    name: ClassVar[str] = "conformal-mondrian"
    score: ClassVar[str] = "lac"
    binning: ClassVar[str] = "bucket"


NEVER_SEEN = "unseen"
"""The cluster of labels never seen in training (a composing model's universe has them): Ding et
al.'s null cluster, calibrated on every calibration row (the marginal LAC threshold)."""
CLUSTER_QUANTILES = (0.5, 0.6, 0.7, 0.8, 0.9)
"""Score quantiles that embed a label for clustering (Ding et al. add 1 - alpha)."""


@dataclass
class ClusteredPolicy(ConformalPolicy):
    """Clustered conformal (Ding et al. 2023, module doc); the clusters and their thresholds
    are fitted on disjoint parts of the validation rows (file_name groups kept together)."""

    max_set: int | None = ASKABLE
    n_clusters: int = 4  # k-means clusters of the labels with enough rows
    cluster_frac: float = 0.5  # share of validation groups used to cluster (the rest calibrate)
    min_rows: int = 10  # clustering rows a label needs to be clustered (Ding et al.'s n_alpha)
    seed: int = 42

    name: ClassVar[str] = "conformal-clustered"
    score: ClassVar[str] = "lac"
    binning: ClassVar[str] = "clustered"

    def __post_init__(self):
        super().__post_init__()
        if int(self.n_clusters) < 1 or int(self.min_rows) < 1:
            raise ValueError("n_clusters and min_rows must be at least 1")
        if not 0.0 < float(self.cluster_frac) < 1.0:
            raise ValueError(f"cluster_frac must lie in (0, 1), got {self.cluster_frac}")

    def fit(self, validation: Validation) -> ClusteredPolicy:
        """Temperature on all validation rows; clusters on one part, thresholds on the rest."""
        t = fit_temperature(validation.probs, validation.gold)
        counts = validation.train_counts
        if counts is None:
            raise ValueError(f"{self.name} needs the training label counts")
        probs = apply_temperature(validation.probs, t)
        gold = validation.gold
        keep = np.flatnonzero(gold >= 0)
        scores = nonconformity(probs[keep], "lac")[np.arange(len(keep)), gold[keep]]
        groups = np.asarray(validation.groups or [str(i) for i in range(len(gold))])[keep]
        keys = np.unique(groups)
        rng = np.random.default_rng(self.seed)
        chosen = set(rng.permutation(keys)[: int(round(self.cluster_frac * len(keys)))])
        part = np.array([g in chosen for g in groups])
        clusters = cluster_labels(
            scores[part],
            gold[keep][part],
            np.asarray(counts),
            validation.classes,
            self.alpha,
            n_clusters=self.n_clusters,
            min_rows=self.min_rows,
            seed=self.seed,
        )
        cal_gold = [validation.classes[g] for g in gold[keep][~part]]
        cal_cluster = np.array([clusters[c] for c in cal_gold])
        thresholds = {
            name: set_threshold(scores[~part][cal_cluster == name], self.alpha)
            for name in sorted(set(clusters.values()) - {NEVER_SEEN})
        }
        # Ding et al.'s null cluster: the labels never seen in training get the marginal threshold
        thresholds[NEVER_SEEN] = set_threshold(scores[~part], self.alpha)
        thresholds.setdefault("all", float("inf"))
        return replace(self, temperature=t, thresholds=thresholds, clusters=clusters)

    def to_dict(self) -> dict:
        """JSON form: the base entry and the clustering settings."""
        out = super().to_dict()
        out.update(
            n_clusters=int(self.n_clusters),
            cluster_frac=float(self.cluster_frac),
            min_rows=int(self.min_rows),
            seed=int(self.seed),
        )
        return out

    @classmethod
    def from_dict(cls, obj: dict) -> ClusteredPolicy:
        """Read the JSON form back."""
        base = super().from_dict(obj)
        return replace(
            base,
            n_clusters=int(obj.get("n_clusters", cls.n_clusters)),
            cluster_frac=float(obj.get("cluster_frac", cls.cluster_frac)),
            min_rows=int(obj.get("min_rows", cls.min_rows)),
            seed=int(obj.get("seed", cls.seed)),
        )


def cluster_labels(
    scores: np.ndarray,
    gold: np.ndarray,
    train_counts: np.ndarray,
    classes: Sequence[str],
    alpha: float,
    *,
    n_clusters: int,
    min_rows: int,
    seed: int = 42,
) -> dict[str, str]:
    """label -> cluster name. Labels with at least ``min_rows`` rows among ``(scores, gold)``
    are embedded by their score quantiles (:data:`CLUSTER_QUANTILES` and 1 - alpha) and
    clustered by k-means (scikit-learn, weighted by sqrt(rows) as Ding et al.) into ``c0``...;
    the rest get their training-frequency bucket, or :data:`NEVER_SEEN` (count 0)."""
    from sklearn.cluster import KMeans

    counts = np.asarray(train_counts)
    out = {
        c: (NEVER_SEEN if int(n) == 0 else bucket_of(int(n)))
        for c, n in zip(classes, counts, strict=True)
    }
    rows = np.bincount(gold, minlength=len(classes))
    big = np.flatnonzero(rows >= min_rows)
    if len(big) == 0:
        return out
    levels = sorted({*CLUSTER_QUANTILES, 1.0 - alpha})
    emb = np.array([np.quantile(scores[gold == j], levels) for j in big])
    k = min(int(n_clusters), len(big))
    km = KMeans(n_clusters=k, n_init=10, random_state=seed)
    assign = km.fit_predict(emb, sample_weight=np.sqrt(rows[big]))
    for j, a in zip(big, assign, strict=True):
        out[classes[j]] = f"c{int(a)}"
    return out


CONFORMAL_POLICIES = (LACPolicy, APSPolicy, MondrianPolicy, ClusteredPolicy)


def coverage(
    policy: ConformalPolicy,
    probs: np.ndarray,
    classes: Sequence[str],
    golds: Sequence[str],
    train_counts: np.ndarray,
) -> dict:
    """The coverage table's row: in-vocabulary, all rows (an unseen gold is a miss) and per
    training-frequency bucket; mean set size, singleton share and ask rate (no outcomes), for
    the full set and, where the policy limits it, the asked set."""
    probs = np.asarray(probs, dtype=np.float64)
    full = policy.sets(probs, classes)
    asked = np.zeros_like(full)
    for i in range(len(full)):
        asked[i, policy.asked_members(probs[i], full[i])] = True
    index = {c: i for i, c in enumerate(classes)}
    gold = np.array([index.get(g, -1) for g in golds])
    counts = dict(zip(classes, np.asarray(train_counts).tolist(), strict=True))
    # a gold never seen in training is "unseen" even where a composing model's universe has it
    bucket = np.array([bucket_of(counts[g]) if counts.get(g, 0) > 0 else "unseen" for g in golds])
    out = {
        "policy": policy.name,
        "alpha": policy.alpha,
        "target": 1 - policy.alpha,
        "n": len(golds),
        "n_unseen": int((gold < 0).sum()),
    }
    for name, member in (("set", full), ("asked", asked)):
        if name == "asked" and policy.max_set is None:
            continue
        hit = (gold >= 0) & member[np.arange(len(gold)), np.maximum(gold, 0)]
        size = member.sum(axis=1)
        row = {
            "coverage": float(hit[gold >= 0].mean()),
            "coverage_all_rows": float(hit.mean()),
            "mean_size": float(size.mean()),
            "max_size": int(size.max()),
            "singleton": float((size == 1).mean()),
            "empty": float((size == 0).mean()),
            "ask_rate": float((size > 1).mean()),
        }
        for b in BUCKETS:
            sel = bucket == b
            row[f"coverage_{b}"] = float(hit[sel].mean()) if sel.any() else None
            row[f"n_{b}"] = int(sel.sum())
            row[f"mean_size_{b}"] = float(size[sel].mean()) if sel.any() else None
        out[name] = row
    return out
