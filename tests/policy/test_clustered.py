"""Clustered conformal (Ding et al. 2023): labels pooled by their score distribution, each
cluster calibrated on validation rows the clustering did not see, the sets crepes' Mondrian
sets, and class-conditional coverage in every cluster on exchangeable rows."""

from __future__ import annotations

import numpy as np
import pytest

from asktoact.policy.ask import Validation
from asktoact.policy.calibration import apply_temperature
from asktoact.policy.conformal import ConformalSets, nonconformity
from asktoact.policy.registry import policy_from_dict
from asktoact.policy.set_policies import NEVER_SEEN, ClusteredPolicy, cluster_labels

CLASSES = tuple(f"move forward {i} feet" for i in range(1, 13))


def _rows(rng, n):
    """Exchangeable rows: labels 0-5 are predicted sharply, 6-11 barely (the two halves have
    different LAC score distributions)."""
    gold = rng.integers(0, 12, n)
    logits = rng.normal(0, 1, (n, 12))
    logits[np.arange(n), gold] += np.where(gold < 6, 5.0, 1.0)
    p = np.exp(logits - logits.max(axis=1, keepdims=True))
    return p / p.sum(axis=1, keepdims=True), gold


def _validation(p, gold, counts):
    n = len(gold)
    return Validation(
        p,
        CLASSES,
        [CLASSES[g] for g in gold],
        [""] * n,
        np.zeros(n),
        np.zeros(n),
        train_counts=counts,
        groups=tuple(str(i) for i in range(n)),
    )


def test_labels_are_pooled_by_score_distribution_and_the_rest_by_frequency():
    rng = np.random.default_rng(0)
    p, gold = _rows(rng, 2000)
    scores = nonconformity(p, "lac")[np.arange(len(gold)), gold]
    counts = np.array([500] * 10 + [3, 0])
    few = np.isin(gold, [10, 11])
    clusters = cluster_labels(
        scores[~few], gold[~few], counts, CLASSES, 0.1, n_clusters=2, min_rows=10
    )
    assert clusters[CLASSES[10]] == "rare" and clusters[CLASSES[11]] == NEVER_SEEN
    sharp = {clusters[c] for c in CLASSES[:6]}
    flat = {clusters[c] for c in CLASSES[6:10]}
    assert len(sharp) == 1 and len(flat) == 1 and sharp != flat


@pytest.mark.parametrize("alpha", [0.1, 0.2])
def test_clustered_sets_are_crepes_mondrian_sets_and_cover_each_cluster(alpha):
    rng = np.random.default_rng(int(alpha * 100))
    counts = np.full(12, 500)
    p_cal, g_cal = _rows(rng, 1600)
    policy = ClusteredPolicy(alpha=alpha, n_clusters=2, min_rows=10).fit(
        _validation(p_cal, g_cal, counts)
    )
    assert set(policy.clusters.values()) == {"c0", "c1"}
    p_test, g_test = _rows(rng, 6000)
    sets = policy.sets(p_test, CLASSES)
    # the same sets as crepes' Mondrian p-values with the fitted clusters as categories,
    # calibrated on the rows the clustering did not use
    names = sorted(set(policy.clusters.values()))
    bins = np.array([names.index(policy.clusters[c]) for c in CLASSES])
    keys = np.unique([str(i) for i in range(1600)])  # the fit's own draw of clustering groups
    chosen = set(np.random.default_rng(policy.seed).permutation(keys)[:800])
    cal = np.array([str(i) not in chosen for i in range(1600)])
    ref = ConformalSets.fit(
        apply_temperature(p_cal, policy.temperature)[cal], g_cal[cal], counts, binning="bucket"
    )
    ref.label_bins, ref.cal_bins = bins, bins[g_cal[cal]]
    assert np.array_equal(
        sets, ref.p_values(apply_temperature(p_test, policy.temperature)) >= alpha
    )
    hit = sets[np.arange(len(g_test)), g_test]
    slack = 4 * (np.sqrt(alpha * (1 - alpha) / 400) + np.sqrt(alpha * (1 - alpha) / 3000))
    for name in names:  # class-conditional coverage per cluster, not only on average
        rows = bins[g_test] == names.index(name)
        assert hit[rows].mean() >= 1 - alpha - slack
    back = policy_from_dict(policy.to_dict())
    assert back == policy and np.array_equal(back.sets(p_test, CLASSES), sets)
