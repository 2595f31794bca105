"""The expected-gain rule: gains by hand, the chosen slot, pruning over the vocabulary."""

import numpy as np
import pytest

from asktoact.policy.gain import (
    SlotIndex,
    best_question,
    gain_decisions,
    oracle_resolve,
    slot_gains,
)

CLASSES = ["turn left 90 degrees", "turn right 90 degrees", "turn left 45 degrees",
           "move forward 3 feet", "move into kitchen", "move into office", "send image"]  # fmt: skip


def test_gain_by_hand():
    index = SlotIndex.build(CLASSES, "paper")
    p = np.array([0.4, 0.35, 0.05, 0.05, 0.05, 0.05, 0.05])
    gains = slot_gains(p, index)
    # direction: left {0.4, 0.05} -> 0.4; right 0.35; forward 0.05; absent {kitchen, office,
    # image} -> 0.05: 0.85 - 0.4 = 0.45
    assert gains["direction"][0] == pytest.approx(0.45)
    # angle: 90 {0.4, 0.35} -> 0.4; 45 -> 0.05; absent -> 0.05: 0.1
    assert gains["angle"][0] == pytest.approx(0.1)
    q = best_question(p, index)
    assert q.slot == "direction" and q.gain == pytest.approx(0.45)


def test_paper_protocol_asks_a_target_only_as_a_closed_choice():
    index = SlotIndex.build(CLASSES, "paper")
    p = np.array([0.02, 0.02, 0.02, 0.02, 0.45, 0.43, 0.04])
    q = best_question(p, index)
    assert q.slot == "target" and q.closed and set(q.options) == {"kitchen", "office"}
    # kitchen 0.45 + office 0.43 + neither max 0.04 - 0.45
    assert q.gain == pytest.approx(0.47)
    assert CLASSES[oracle_resolve(p, q, "move into office", index)] == "move into office"
    open_index = SlotIndex.build(CLASSES, "open-target")
    assert best_question(p, open_index).closed is False


def test_answers_prune_over_the_whole_vocabulary_and_no_split_confirms():
    index = SlotIndex.build(CLASSES, "paper")
    p = np.array([0.4, 0.35, 0.05, 0.05, 0.05, 0.05, 0.05])
    d = gain_decisions(np.stack([p, p]), ["turn right 90 degrees", "turn left 45 degrees"], index)
    assert d.correct_if_asked.tolist() == [True, False]  # left answer keeps the top-1 90 degrees
    same = SlotIndex.build(["stop", "cancel command"], "paper")
    q = best_question(np.array([0.6, 0.4]), same)
    assert q.proposed == "stop" and q.gain == 0.0
