"""Uncertainty signals on hand-made probability vectors with hand-worked values."""

import math

import numpy as np
import pytest

from asktoact.policy import signals


def test_margin_is_top1_minus_top2_whatever_the_order():
    assert signals.margin(np.array([0.2, 0.5, 0.3])) == pytest.approx(0.2)
    rows = np.array([[0.1, 0.7, 0.2], [0.4, 0.4, 0.2]])
    np.testing.assert_allclose(signals.margin(rows), [0.5, 0.0])


def test_margin_of_a_single_label_is_one():
    assert signals.margin(np.array([1.0])) == 1.0


def test_entropy_in_nats_with_zero_terms():
    assert signals.entropy(np.array([0.5, 0.5, 0.0])) == pytest.approx(math.log(2))
    assert signals.entropy(np.array([1.0, 0.0])) == pytest.approx(0.0)
    assert signals.entropy(np.full(4, 0.25)) == pytest.approx(math.log(4))


def test_top_k_breaks_ties_toward_the_lower_index():
    np.testing.assert_array_equal(signals.top_k(np.array([0.2, 0.4, 0.4]), 2), [1, 2])
    assert signals.top1_prob(np.array([0.2, 0.4, 0.4])) == pytest.approx(0.4)


def test_feature_matrix_columns_are_margin_entropy_length():
    x = signals.feature_matrix(np.array([[0.5, 0.5], [0.9, 0.1]]), ["turn left", "go"])
    np.testing.assert_allclose(x[:, 0], [0.0, 0.8])
    assert x[0, 1] == pytest.approx(math.log(2))
    np.testing.assert_array_equal(x[:, 2], [2, 1])
    with pytest.raises(ValueError):
        signals.feature_matrix(np.array([[0.5, 0.5]]), ["a", "b"])
