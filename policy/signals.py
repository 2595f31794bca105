"""Uncertainty signals of one probability vector: margin, entropy, top-1 probability, length.

Probabilities are the classifier's raw softmax outputs, as in the paper (no temperature scaling,
no calibration). Every function takes a 1-D vector (one episode) or a 2-D array (N x C, one row
per episode) and returns a float or an (N,) array.
"""

from __future__ import annotations

import numpy as np

FEATURES = ("margin", "entropy", "length")
"""The learned ask policy's input features, in this order."""


def _as_2d(probs: np.ndarray) -> tuple[np.ndarray, bool]:
    arr = np.asarray(probs, dtype=np.float64)
    if arr.ndim == 1:
        return arr[None, :], True
    if arr.ndim != 2:
        raise ValueError(f"probabilities must be 1-D or 2-D, got shape {arr.shape}")
    return arr, False


def _back(values: np.ndarray, single: bool) -> float | np.ndarray:
    return float(values[0]) if single else values


def top_k(probs: np.ndarray, k: int) -> np.ndarray:
    """Indices of the k most probable labels per row, most probable first.

    Ties are broken toward the lower label index (a stable sort), so a ranking is deterministic.
    """
    arr, single = _as_2d(probs)
    k = max(1, min(int(k), arr.shape[1]))
    order = np.argsort(-arr, axis=1, kind="stable")[:, :k]
    return order[0] if single else order


def margin(probs: np.ndarray) -> float | np.ndarray:
    """p1 - p2: the top-1 probability minus the runner-up's (1.0 with a single label)."""
    arr, single = _as_2d(probs)
    if arr.shape[1] < 2:
        return _back(np.ones(arr.shape[0]), single)
    part = -np.partition(-arr, 1, axis=1)[:, :2]
    return _back(part[:, 0] - part[:, 1], single)


def entropy(probs: np.ndarray) -> float | np.ndarray:
    """Shannon entropy in nats, -sum p log p, with 0 log 0 = 0."""
    arr, single = _as_2d(probs)
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = np.where(arr > 0, arr * np.log(np.where(arr > 0, arr, 1.0)), 0.0)
    return _back(-terms.sum(axis=1), single)


def top1_prob(probs: np.ndarray) -> float | np.ndarray:
    """The largest probability of each row."""
    arr, single = _as_2d(probs)
    return _back(arr.max(axis=1), single)


def instruction_length(text: str) -> int:
    """Instruction length in whitespace-separated words."""
    return len(str(text).split())


def feature_matrix(probs: np.ndarray, instructions: list[str]) -> np.ndarray:
    """The (N, 3) matrix [margin, entropy, length] the learned ask policy reads."""
    arr, _ = _as_2d(probs)
    if arr.shape[0] != len(instructions):
        raise ValueError(f"{arr.shape[0]} probability rows for {len(instructions)} instructions")
    lengths = np.array([instruction_length(t) for t in instructions], dtype=np.float64)
    return np.column_stack([margin(arr), entropy(arr), lengths])
