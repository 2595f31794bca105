"""Full rotations, motion synonyms and small amounts as the command reader reads them."""

from __future__ import annotations

import numpy as np
import pytest

from asktoact.grounding.labels import ACTION_VERBS, MOTION_SYNONYMS
from asktoact.grounding.reader import _VERB_START, command_text
from asktoact.grounding.slot_answers import turn_amounts
from asktoact.policy.mechanisms import PHOTO_WORDS, merge_full_turns


@pytest.mark.parametrize(
    "said, meant",
    [
        ("spin a whole circle", "turn 360 degrees"),
        ("rotate around fully", "turn 360 degrees"),
        ("make a 360 to the left", "turn 360 degrees to the left"),
        ("turn around", "turn around"),  # a half turn, left alone
        ("turn 360 feet", "turn 360 feet"),  # a distance, no turn amount
    ],
)
def test_full_turns(said, meant):
    assert turn_amounts(said) == meant


@pytest.mark.parametrize(
    "said, meant",
    [
        ("glide ahead a smidgen", "move ahead a little"),
        ("crawl back", "move back"),
        ("veer left", "turn left"),
        ("swivel a skosh to the right", "turn a little to the right"),
        ("reverse six feet", "move back six feet"),
        ("take a step forward", "take a step forward"),  # the noun
        ("four steps forward", "four steps forward"),  # a count of steps, not the verb
        ("roll over", "roll over"),  # no way or amount: not a motion
    ],
)
def test_motion_synonyms_and_small_amounts(said, meant):
    assert command_text(said) == meant


def test_one_verb_list_rules_reply_commands():
    for verb in (*ACTION_VERBS, *MOTION_SYNONYMS):
        assert _VERB_START.match(f"{verb} forward"), verb
    assert not _VERB_START.match("hmm forward")


def test_full_turns_merge_without_their_way():
    classes = ["turn left 360 degrees", "turn right 360 degrees", "turn left 90 degrees"]
    labels, p = merge_full_turns(np.array([0.4, 0.35, 0.25]), classes, k=3)
    assert labels[0] == "turn 360 degrees" and p[0] == pytest.approx(0.75)
    assert "turn left 90 degrees" in labels and len(labels) == 2
    assert PHOTO_WORDS.search("snap a pic") and not PHOTO_WORDS.search("face the door")


@pytest.mark.parametrize(
    "command, classes, asks_photo",
    [
        # a picture added to the leading action, in a command that speaks of none: not asked
        ("face the door", ["turn to face doorway, send image", "turn to face doorway"], False),
        # a leading picture alone is another action, so it stays a question
        ("wait nevermind", ["send image", "cancel command"], True),
        ("turn a hundred and eight degrees", ["send image", "turn 108 degrees"], True),
        # the command asks for a picture: the part is the command's, never stated "no"
        ("face the door and snap a pic", ["turn to face doorway", "send image"], True),
    ],
)
def test_the_photo_part_is_settled_by_a_command_that_speaks_of_no_picture(
    command, classes, asks_photo
):
    from asktoact.policy.mechanisms import PartsMechanism

    _, _, stated = PartsMechanism().prepare(np.array([0.6, 0.4]), classes, command, k=2)
    assert (stated.get("image") != "no") is asks_photo
