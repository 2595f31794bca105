"""The one reply reader: one case per reply class, corpus-free (tests/app/test_scout_replies.py
runs the same classes over the commanders' real SCOUT replies)."""

import pytest

from asktoact.grounding.numbers import correct_number_typos, parse_number
from asktoact.grounding.reader import (
    ANSWERED,
    CANCELLED,
    COMMAND,
    SILENT,
    SOCIAL,
    UNREAD,
    VAGUE,
    Answer,
    after_correction,
    command_text,
    prepare,
    read_answer,
)
from asktoact.policy.questions import Question

ANGLE = Question("angle", "angle", "How far should I turn?", kind="turn", clause=0)
DISTANCE = Question("distance", "distance", "How far should I move forward?", kind="move")
DIRECTION = Question(
    "direction",
    "direction",
    "Which way should I turn, left or right?",
    ("left", "right"),
    kind="turn",
)
IMAGE = Question("image_request", "image", "Should I send a picture?", kind="photo")
PLACES = Question(
    "confirmation",
    "target",
    "Which room: the tv room or the office?",
    ("tv room", "office"),
    closed=True,
    kind="goto",
)
CONFIRM = Question(
    "confirmation",
    "confirmation",
    "Do you want me to move forward 3 feet?",
    ("yes", "no"),
    "move forward 3 feet",
)


@pytest.mark.parametrize(
    "question, text, value",
    [
        (ANGLE, "nintety", "90 degrees"),
        (ANGLE, "ninety degrees", "90 degrees"),
        (ANGLE, "one eighty", "180 degrees"),
        (ANGLE, "a quarter turn", "90 degrees"),
        (DISTANCE, "fiftey feet", "50 feet"),
        (DISTANCE, "2m", "2 meters"),
        (DISTANCE, "about twenty five feet", "25 feet"),
        (DISTANCE, "fifteen feet", "15 feet"),
    ],
)
def test_numbers_are_read_with_typos_and_units(question, text, value):
    a = read_answer(question, text)
    assert a.status == ANSWERED and a.value == value


def test_number_words_go_through_text2num_and_typos_are_corrected():
    assert parse_number("two hundred and ten") == 210.0
    assert parse_number("ninety five") == 95.0
    assert correct_number_typos("nintety") == "ninety" and correct_number_typos("three") == "three"
    assert correct_number_typos("there") == "there"  # an English word is never a number


def test_a_range_takes_its_first_value_and_keeps_the_other():
    a = read_answer(DISTANCE, "two or three feet")
    assert a.value == "2 feet" and a.alternatives == ("3 feet",)


def test_every_slot_of_a_reply_is_read():
    a = read_answer(ANGLE, "move fifty degrees left")
    assert a.value == "50 degrees" and a.slots.get("direction") == "left"


def test_the_left_one_is_a_direction_not_the_number_one():
    a = read_answer(DIRECTION, "yeah the left one")
    assert a.value == "left" and "amount" not in a.slots


@pytest.mark.parametrize(
    "text, value",
    [("left, no wait, right", "right"), ("right, sorry I meant left", "left")],
)
def test_a_correction_reads_what_follows_it(text, value):
    assert read_answer(DIRECTION, text).value == value


@pytest.mark.parametrize(
    "said, meant",
    [
        ("turn right, I mean left", "turn left"),
        ("move forward 3 feet, no, 2 feet", "move forward 2 feet"),
        ("go to the kitchen, sorry, the office", "go to the office"),
        ("back up four feet, make that six", "back up six feet"),
        ("turn left ninety degrees, no wait, forty five", "turn left forty five degrees"),
        ("head into the office, actually the kitchen", "head into the kitchen"),
        ("face west, sorry, east", "face east"),
        ("move two meters forward, I mean back", "move two meters back"),
        (
            "go to the luggage, no wait, go through the office doorway",
            "go through the office doorway",
        ),
        ("turn left then move forward 3 feet, no, 5 feet", "turn left then move forward 5 feet"),
        ("drive to the ladder, i meant to the luggage", "drive to the luggage"),
        ("left, no wait, right", "right"),
    ],
)
def test_a_command_is_grounded_on_its_repair(said, meant):
    """The part a self-repair repairs is replaced (a direction, a number and its unit, a place
    phrase, a heading), the rest of the command kept; a repair that is a command replaces it."""
    assert command_text(said) == meant


@pytest.mark.parametrize("said", ["turn left", "no, go left", "move forward 2 feet and then stop"])
def test_a_command_without_a_repair_is_grounded_as_said(said):
    assert command_text(said) == said


def test_a_correction_names_another_place():
    a = read_answer(PLACES, "sorry, I meant the kitchen")
    assert a.value == "neither" and a.slots.get("target") == "kitchen"


def test_a_pointing_word_or_an_aside_is_no_place():
    assert not read_answer(PLACES, "up to it obviously").slots.get("target")
    assert not read_answer(PLACES, "the one to your left").slots.get("target")
    a = read_answer(DISTANCE, "yes the one to your left")
    assert "direction" not in a.slots and not a.usable


def test_neither_with_another_place():
    a = read_answer(PLACES, "neither, the fridge")
    assert a.value == "neither" and a.slots.get("target") == "fridge"
    assert read_answer(PLACES, "the office").value == "office"


@pytest.mark.parametrize("text", ["trun left", "turn left", "go into the kitchen"])
def test_a_command_of_its_own_is_a_re_command(text):
    a = read_answer(DISTANCE, text)
    assert a.status == COMMAND and a.command and a.usable


def test_an_answer_that_starts_with_a_verb_is_still_an_answer():
    a = read_answer(DISTANCE, "go two feet")
    assert a.status == ANSWERED and a.value == "2 feet"


@pytest.mark.parametrize("text", ["a bit more", "not too far", "I don't know", "a little"])
def test_vague_amounts_are_no_guess(text):
    a = read_answer(DISTANCE, text)
    assert a.status == VAGUE and a.value is None and not a.usable


@pytest.mark.parametrize(
    "text", ["thanks", "thank you robot", "where are you right now?", "I was asking where you are"]
)
def test_social_talk_is_not_an_answer(text):
    a = read_answer(DISTANCE, text)
    assert a.status == SOCIAL and a.value is None and not a.usable


def test_yes_no_and_call_offs():
    assert read_answer(IMAGE, "yes please").value == "yes"
    assert read_answer(IMAGE, "no").value == "no"
    assert read_answer(CONFIRM, "yeah").value == "yes"
    assert read_answer(CONFIRM, "no").status == CANCELLED
    assert read_answer(DISTANCE, "never mind").status == CANCELLED


def test_unread_and_silent_replies():
    assert read_answer(ANGLE, "purple").status == UNREAD
    assert read_answer(ANGLE, "").status == SILENT and read_answer(ANGLE, None).status == SILENT
    assert Answer("x", None).status == UNREAD and Answer(None, None).status == SILENT


def test_helpers():
    assert after_correction("left no wait right") == ("right", True)
    assert after_correction("left") == ("left", False)
    assert prepare("Trun rigth 2m") == "turn right 2 m"


GOTO_WHICH = Question(
    "confirmation",
    "target",
    "Should I go up to the orange bucket with rope?",
    ("orange bucket with rope",),
    closed=True,
    kind="goto",
)


@pytest.mark.parametrize(
    "text, place",
    [
        ("walk up to the shopping bag", "shopping bag"),
        ("scoot over into the office", "office"),
        ("please make your way to the foyer", "foyer"),
        ("no, roll over to the couch", "couch"),
        ("head all the way to the conference room", "conference room"),
        ("approach the ladder", "ladder"),
        ("over to the tv", "tv"),
    ],
)
def test_a_place_said_after_a_verb_of_going_is_the_place_not_the_verb(text, place):
    """A reply that names another place with any verb of going ("walk up to", "scoot over
    into", "make your way to") gives the place; the verb never becomes part of its name."""
    answer = read_answer(GOTO_WHICH, text)
    assert answer.slots.get("target") == place, answer
    assert not any(
        w in str(v).split() for v in answer.slots.values() for w in ("walk", "scoot", "roll")
    ), answer


TURN_PAIR = Question(
    "angle",
    "angle",
    "How far should I turn left, 90 degrees or 45 degrees?",
    ("90 degrees", "45 degrees"),
    kind="turn",
)
MOVE_PAIR = Question(
    "distance",
    "distance",
    "How far should I move forward, 5 feet or 18 inches?",
    ("5 feet", "18 inches"),
    kind="move",
)


@pytest.mark.parametrize(
    "question, text, value",
    [
        (TURN_PAIR, "slight turn", "45 degrees"),
        (TURN_PAIR, "just a touch", "45 degrees"),
        (TURN_PAIR, "the bigger one", "90 degrees"),
        (MOVE_PAIR, "not too far", "18 inches"),
        (MOVE_PAIR, "the shorter distance", "18 inches"),
        (MOVE_PAIR, "a lot", "5 feet"),
    ],
)
def test_a_reply_picks_an_offered_amount_by_its_size(question, text, value):
    """To a question that offers two amounts, "a little" is the smaller and "a lot" the larger
    (compared in one unit: 18 inches < 5 feet); an open "How far?" stays vague (no guess)."""
    a = read_answer(question, text)
    assert a.status == ANSWERED and a.value == value, a
    assert read_answer(DISTANCE, text).value is None


@pytest.mark.parametrize("text", ["a little more", "more or less", "three feet or a bit more"])
def test_a_reply_that_says_both_sizes_or_a_number_is_not_picked_by_size(text):
    assert read_answer(MOVE_PAIR, text).value in (None, "3 feet")


TURN_ANGLE = Question(
    "angle",
    "angle",
    "How far should I turn, 45 degrees or 30 degrees?",
    ("45 degrees", "30 degrees"),
    kind="turn",
)
TURN_WAY = Question(
    "direction",
    "direction",
    "Which way should I turn, left or right?",
    ("left", "right"),
    kind="turn",
)
MODE = Question(
    "traversal", "traversal", "Should I go into it or up to it?", ("into", "to"), kind="goto"
)


@pytest.mark.parametrize(
    ("question", "text", "values"),
    [
        (TURN_ANGLE, "two meters", ("2 meters",)),
        (DISTANCE, "90 degrees", ("90 degrees",)),
        (MODE, "move left", ("left",)),
        (DISTANCE, "to the left", ("left",)),
        (TURN_WAY, "forward", ("forward",)),
        (PLACES, "drive forward a bit", ("forward",)),  # a way and an amount are no place
    ],
)
def test_a_reply_about_another_part_is_no_answer(question, text, values):
    from asktoact.grounding.reader import other_part_only

    assert other_part_only(question, read_answer(question, text)) == values


@pytest.mark.parametrize(
    ("question", "text"),
    [
        (DISTANCE, "turn left"),
        (DISTANCE, "no, turn right instead"),
        (MODE, "go into the kitchen"),
        (DISTANCE, "two feet"),
        (MODE, "sorry, I meant the kitchen"),
        (TURN_ANGLE, "never mind"),
        (TURN_WAY, "left"),
        (TURN_WAY, "north"),
    ],
)
def test_a_whole_command_a_correction_or_an_answer_is_not_refused(question, text):
    from asktoact.grounding.reader import other_part_only

    assert other_part_only(question, read_answer(question, text)) is None


def test_a_small_amount_is_no_place_a_command_goes_to():
    from asktoact.grounding.replies import stated_slots

    assert stated_slots("go back some") == {"direction": "back"}
    assert stated_slots("go forward a little bit") == {"direction": "forward"}


def test_a_reply_that_repeats_the_command_is_not_refused():
    from asktoact.grounding.reader import other_part_only

    a = read_answer(TURN_ANGLE, "two feet")  # "go forward two feet", asked about a turn
    assert other_part_only(TURN_ANGLE, a) == ("2 feet",)
    assert other_part_only(TURN_ANGLE, a, {"direction": "forward", "distance": "2 feet"}) is None


@pytest.mark.parametrize(
    ("text", "kind"),
    [
        ("what's two plus two", "question"),
        ("Where are you right now?", "question"),
        ("is it raining", "question"),
        ("which way is north", "question"),
        ("thanks a lot", "social"),
        ("nice job robot", "social"),
        ("good morning", "social"),
        ("can you turn left?", None),
        ("could you go to the kitchen", None),
        ("do a barrel roll", None),
        ("what about turning left", None),
        ("turn left", None),
        ("", None),
        ("???", None),
    ],
)
def test_talk_that_is_no_command_is_told_apart_from_commands(text, kind):
    from asktoact.grounding.reader import not_a_command

    assert not_a_command(text) == kind


@pytest.mark.parametrize(
    ("text", "meant"),
    [
        ("turn a quarter turn to the left", "turn 90 degrees to the left"),
        ("do a half turn", "turn 180 degrees"),
        ("make three quarters of a turn right", "turn 270 degrees right"),
        ("spin around twice", "turn 360 degrees"),
        ("turn left", "turn left"),
        ("go forward a quarter of a meter", "go forward a quarter of a meter"),
        # "photograph" said as the verb of a photo request
        ("go over to the crate and photograph it", "go over to the crate and take a picture"),
        ("photograph the room", "take a picture"),
        ("please photograph the barrel", "please take a picture of the barrel"),
        ("send me a photograph", "send me a photograph"),
        # typos of directions and motion words, as in replies
        ("turn rigth ninety degrees", "turn right ninety degrees"),
        ("Turn Left", "Turn Left"),
    ],
)
def test_spoken_turn_amounts_and_photo_verbs_are_read_as_the_grammar_says_them(text, meant):
    assert command_text(text) == meant


def test_a_couple_is_two_and_the_other_way_reverses_the_asked_way():
    text = "How far should I move back, 6 feet or 4 feet?"
    back = Question("distance", "distance", text, ("6 feet", "4 feet"), kind="move")
    assert read_answer(back, "a couple of feet").value == "2 feet"
    assert read_answer(back, "a few feet").status == VAGUE
    other = read_answer(back, "no, the other way")
    assert other.value is None and other.slots == {"direction": "forward"}
    assert read_answer(back, "the other one").value == "4 feet"  # the other option offered
