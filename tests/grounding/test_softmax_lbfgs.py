"""The fast TF-IDF solver: duplicate rows as weights and merged identical columns leave the
problem unchanged, and it reaches scikit-learn's multinomial L-BFGS model on the same data."""

from __future__ import annotations

import random

import numpy as np
import scipy.sparse as sp

from asktoact.grounding.models import make_model
from asktoact.grounding.models.softmax_lbfgs import collapse_rows, fit_softmax, merge_columns

WORDS = ["turn", "left", "right", "go", "forward", "two", "feet", "take", "photo", "kitchen"]


def _rows(n: int, seed: int) -> list[dict]:
    rng = random.Random(seed)
    labels = ["turn left 90 degrees", "turn right 90 degrees", "move forward 2 feet", "send image"]
    rows = []
    for i in range(n):
        k = rng.randrange(len(labels))
        words = [WORDS[(k * 2 + j) % len(WORDS)] for j in range(2)] + rng.sample(WORDS, 2)
        rows.append({"id": str(i), "instruction": " ".join(words), "label": labels[k]})
    rows += [dict(rows[0], id=f"dup{i}") for i in range(30)]  # verbatim repeats, as in SCOUT
    return rows


def test_collapse_rows_counts_pairs_in_first_seen_order():
    texts, y, w = collapse_rows(["a", "b", "a", "a", "b"], np.array([0, 1, 0, 2, 1]))
    assert texts == ["a", "b", "a"]
    assert y.tolist() == [0, 1, 2]
    assert w.tolist() == [2.0, 2.0, 1.0]


def test_merge_columns_keeps_products_and_norms():
    X = sp.csr_matrix(np.array([[1.0, 0.5, 1.0, 0.0], [0.0, 2.0, 0.0, 2.0], [3.0, 0.0, 3.0, 0.0]]))
    merged, group, scale = merge_columns(X)
    assert merged.shape == (3, 3) and group.tolist() == [0, 1, 0, 2]
    np.testing.assert_allclose(scale, [np.sqrt(2), 1.0, 1.0])
    v = np.array([0.3, -1.0, 2.0])  # merged weights -> original weights v[group] / scale[group]
    np.testing.assert_allclose(merged @ v, X @ (v / scale)[group])
    np.testing.assert_allclose((v**2).sum(), (((v / scale)[group]) ** 2).sum())


def test_fast_solver_reaches_the_sklearn_model():
    rows = _rows(300, 0)
    config = {"C": 5.0, "tol": 1e-6}
    fast = make_model("tfidf", dict(config, solver="fast")).fit(rows)
    slow = make_model("tfidf", dict(config, solver="sklearn")).fit(rows)
    probe = [r["instruction"] for r in _rows(60, 1)] + ["zzz", "photo kitchen"]
    p_fast, p_slow = fast.predict_proba(probe), slow.predict_proba(probe)
    assert fast.classes_ == slow.classes_
    assert np.abs(p_fast - p_slow).max() < 0.02  # float32 vs float64, same optimum
    assert (p_fast.argmax(1) == p_slow.argmax(1)).mean() >= 0.98


def test_fit_softmax_weights_equal_repeated_rows():
    rng = np.random.default_rng(0)
    X = sp.csr_matrix(rng.random((20, 6)) * (rng.random((20, 6)) < 0.5))
    y = rng.integers(0, 3, 20)
    reps = np.repeat(np.arange(20), 3)
    a, b, _ = fit_softmax(X, y, 3, C=2.0, max_iter=500, weights=np.full(20, 3.0), tol=1e-7)
    c, d, _ = fit_softmax(X[reps], y[reps], 3, C=2.0, max_iter=500, tol=1e-7)
    np.testing.assert_allclose(a, c, atol=2e-3)
    np.testing.assert_allclose(b - b.mean(), d - d.mean(), atol=2e-3)
