"""Free-text clarification answers -> the slot values the label grammar extracts.

A person answers "to the left", "about two feet", "ninety", "the kitchen", "yes please"; each
slot has one small rule here, so the simulated oracle, scripted answers and a live person are
all read the same way as the attributes of a gold label.
"""

from __future__ import annotations

import re
from collections.abc import Callable

from asktoact.grounding.labels import (
    COMPASS,
    SLOTS,
    normalize_place,
    normalize_text,
    unit_word,
)
from asktoact.grounding.numbers import (
    NUMBER_WORD_PATTERN,
    find_number,
    format_number,
    number_problem,
    parse_number,
)

DIRECTION_WORDS = {
    "left": "left", "right": "right", "forward": "forward", "forwards": "forward",
    "ahead": "forward", "back": "back", "backward": "back", "backwards": "back",
    "counterclockwise": "left", "anticlockwise": "left", "clockwise": "right",
}  # fmt: skip
LENGTH_UNITS = {
    "mm": ("meters", 0.001), "millimeter": ("meters", 0.001), "millimeters": ("meters", 0.001),
    "millimetre": ("meters", 0.001), "millimetres": ("meters", 0.001),
    "cm": ("meters", 0.01), "centimeter": ("meters", 0.01), "centimeters": ("meters", 0.01),
    "centimetre": ("meters", 0.01), "centimetres": ("meters", 0.01),
    "m": ("meters", 1.0), "meter": ("meters", 1.0), "meters": ("meters", 1.0),
    "metre": ("meters", 1.0), "metres": ("meters", 1.0),
    "in": ("inches", 1.0), "inch": ("inches", 1.0), "inches": ("inches", 1.0),
    '"': ("inches", 1.0), "ft": ("feet", 1.0), "foot": ("feet", 1.0), "feet": ("feet", 1.0),
    "'": ("feet", 1.0), "yd": ("feet", 3.0), "yds": ("feet", 3.0), "yard": ("feet", 3.0),
    "yards": ("feet", 3.0),
}  # fmt: skip
"""Spoken length unit -> (the grammar's unit, factor): centimetres and millimetres become
meters, yards feet, so every distance renders in the label grammar's three units."""
_LENGTH = "(?:" + "|".join(sorted(map(re.escape, LENGTH_UNITS), key=len, reverse=True)) + ")"
_TURN_UNIT = r"(?:degrees?|deg|°)"
_AMOUNTS = (  # spoken amounts -> digits, before numbers are read ("half a meter" -> "0.5 meter")
    (re.compile(rf"\b(?:an?|one)\s+({_LENGTH}|turn)\s+and\s+a\s+half\b"), r"1.5 \1"),
    (re.compile(r"\bhalf\s+(?:of\s+)?an?\b"), "0.5"),
    (re.compile(r"\bthree\s+quarters?\s+(?:of\s+)?(?:an?\s+)?"), "0.75 "),
    (re.compile(r"\b(?:a|one)\s+quarter\s+(?:of\s+)?(?:an?\s+)?"), "0.25 "),
    (re.compile(r"\b(?:a|one)\s+half\s+(?:of\s+)?(?:an?\s+)?"), "0.5 "),
    (re.compile(rf"\b(?:an?)\s+({_LENGTH}|turn)\b"), r"1 \1"),
)
_WHOLE_TURN = re.compile(
    r"\b(?:all the way (?:a)?round|full (?:circle|turn|rotation|spin)|complete (?:circle|turn)"
    r"|(?:a )?(?:whole|full) 360)\b"
)
_HALF_TURN = re.compile(
    r"\b(?:half (?:turn|circle)|about face|turn (?:a)?round|around|other way)\b"
)  # "round" alone is a shape ("brown, not round"), never a half turn
_RIGHT_ANGLE = re.compile(r"\b(?:a )?right angle\b")
TRAVERSAL_ANSWERS = (
    ("through", r"\b(?:through|thru|past|across)\b"),
    ("into", r"\b(?:into|inside|in to|go in|enter)\b"),
    ("to", r"\b(?:to|stop at|at it|up to|just outside|in front of)\b"),
)
"""(mode, pattern) in order of precedence: "go through to the other side" is ``through``."""
NO_WORDS = ("no", "nope", "nah", "negative", "don't", "dont", "do not")
YES_WORDS = ("yes", "yeah", "yea", "yep", "yup", "sure", "please", "correct", "affirmative",
             "do it", "ok", "okay", "right on", "go ahead", "that's right", "exactly")  # fmt: skip
"""The one list of words that say yes or no (:func:`yes_no` reads them)."""
_NO_START = r"^(?:no|nope|nah|negative|don'?t|do not)\b"
_NO = _NO_START + r"|\b(?:no|nope|don'?t|do not|negative)\b"
_YES = r"\b(?:" + "|".join(re.escape(w) for w in YES_WORDS) + r")\b"


def _direction(t: str) -> str | None:
    t = re.sub(r"\b(counter|anti)[\s-]+clockwise\b", "counterclockwise", t)
    squashed = t.replace(" ", "").replace("-", "")
    if squashed in COMPASS and (len(squashed) > 1):  # "north east", "ne"
        return COMPASS[squashed]
    for word in re.split(r"[^\w']+", t):
        if word in DIRECTION_WORDS:
            return DIRECTION_WORDS[word]
        if word in COMPASS and (len(word) > 2 or word in ("ne", "nw", "se", "sw")):
            return COMPASS[word]
    return None


def spoken_amounts(t: str) -> str:
    """``t`` with spoken amounts as digits: "half a meter" -> "0.5 meter", "a foot and a half"
    -> "1.5 foot", "a quarter turn" -> "0.25 turn"; "two and a half" stays for the number
    reader."""
    t = re.sub(rf"\b({NUMBER_WORD_PATTERN})()\s+and\s+a\s+half\b", _plus_half, t)
    for pattern, repl in _AMOUNTS:
        t = pattern.sub(repl, t)
    return re.sub(
        rf"\b({NUMBER_WORD_PATTERN})\s+({_LENGTH}|turns?)\s+and\s+a\s+half\b", _plus_half, t
    )


_TURN_VERB = r"(?:turn|rotate|spin|pivot)"
_FULLY = r"(?:completely|fully|entirely|all\s+the\s+way|the\s+whole\s+way|full)"
_TURN_PHRASES = (  # after spoken_amounts: "0.25 turn" -> "90 degrees"
    (re.compile(rf"\b(?:all the way (?:a)?round|{_TURN_VERB}\s+(?:a)?round)\s+twice\b"), "360"),
    # a full rotation said as going round: "spin all the way around", "turn around completely",
    # "spin around once fully", "go around in a circle", "spin in a full circle" ("turn around"
    # alone stays a half turn)
    (
        re.compile(
            rf"\b(?:{_FULLY}\s+(?:a)?round(?:\s+(?:once|one\s+time))?(?:\s+{_FULLY})?"
            rf"|(?:a)?round\s+(?:once\s+|one\s+time\s+)?{_FULLY}"
            r"|(?:(?:a)?round\s+)?in\s+(?:an?\s+)?(?:(?:full|whole|complete)\s+)?circle)\b"
        ),
        "360",
    ),
    (
        re.compile(r"\b(?:an?\s+)?(?:full|whole|complete)\s+(?:turn|circle|rotation|spin|360)\b"),
        "360",
    ),
    (re.compile(r"\b(?:an?\s+)?half\s+(?:turn|circle|rotation|spin)\b"), "180"),
)

_BARE_FULL = re.compile(
    rf"\b({_TURN_VERB}|do|make|pull|perform|take)((?:\s+(?:left|right))?)\s+(?:an?\s+)?(?:360|three\s+sixty|three\s+hundred\s+(?:and\s+)?sixty)\b"
    r"(?!\s*(?:degrees?|deg|°|feet|foot|ft|inch(?:es)?|meters?|metres?|m|cm|yards?)\b)"
)
"""A full turn said by its number alone: "do a 360", "turn 360", "pull a three sixty"."""


def turn_amounts(text: str) -> str:
    """A command's spoken turn amounts as degrees, so the grammar and the classifier read one
    turn: "turn a quarter turn to the left" -> "turn 90 degrees to the left", "do a half turn"
    -> "turn 180 degrees", "make three quarters of a turn right" -> "turn 270 degrees right",
    "spin around twice" -> "turn 360 degrees"; text without one is returned unchanged."""
    t = spoken_amounts(text)
    t, n = _BARE_FULL.subn(r"\1\2 360 degrees", t)
    changed = bool(n)
    for pattern, degrees in _TURN_PHRASES:
        t, n = pattern.subn(f"{degrees} degrees", t)
        changed |= bool(n)

    def _turns(m: re.Match) -> str:
        value = parse_number(m.group(1))
        return m.group(0) if value is None else f"{format_number(value * 360)} degrees"

    t, n = re.subn(rf"\b({NUMBER_WORD_PATTERN})\s+turns?\b", _turns, t)
    if not (changed or n):
        return text
    t = re.sub(
        rf"\b(?:{_TURN_VERB}|do|make|take|perform|give\s+me|go|pull)\s+(?:an?\s+)?(?=\d[\d.]*\s+degrees\b)",
        "turn ",
        t,
    )
    if not re.search(rf"\b{_TURN_VERB}\b", t):  # "a quarter turn to the left"
        t = re.sub(r"(\d[\d.]*\s+degrees\b)", r"turn \1", t, count=1)
    return re.sub(r"\s+", " ", t).strip()


def _plus_half(m: re.Match) -> str:
    value = parse_number(m.group(1))
    if value is None:
        return m.group(0)
    return f"{format_number(value + 0.5)} {m.group(2)}".rstrip()


def angle_value(t: str, *, bare: bool = True) -> str | None:
    """The angle a reply names ("20 degrees", "a quarter turn", "all the way around"); a number
    without a unit counts only with ``bare`` (the question asked for an angle)."""
    if number_problem(t) is not None:
        return None
    t = spoken_amounts(t)
    if _WHOLE_TURN.search(t):
        return "360 degrees"
    if m := re.search(rf"\b({NUMBER_WORD_PATTERN})\s*turns?\b", t):
        turns = parse_number(m.group(1))
        return None if turns is None else f"{format_number(turns * 360)} degrees"
    if _RIGHT_ANGLE.search(t):
        return "90 degrees"
    found = find_number(t)
    rest = t[found[2] :] if found is not None else ""
    if re.match(rf"^\s*({_LENGTH})(?=\W|$)", rest):  # "two meters" is never 2 degrees
        return None
    if found is not None and (bare or re.match(rf"^\s*{_TURN_UNIT}", rest)):
        return f"{format_number(found[0])} degrees"
    return "180 degrees" if found is None and _HALF_TURN.search(t) else None


def _angle(t: str) -> str | None:
    return angle_value(t)


def distance_value(t: str, *, bare: bool = True) -> str | None:
    """The distance a reply names, in the grammar's units ("50 cm" -> "0.5 meters", "a yard"
    -> "3 feet", "half a meter" -> "0.5 meters"); a number without a unit means feet (SCOUT's
    habit) and counts only with ``bare``."""
    if number_problem(t) is not None:  # "-5 feet": refused, never read as 5 feet
        return None
    t = spoken_amounts(t)
    for m in re.finditer(r"\b" + NUMBER_WORD_PATTERN + r"(?=\W|$)", t):
        value = parse_number(m.group(0))
        if value is None:
            continue
        u = re.match(rf"^\s*({_LENGTH})(?=\W|$)", t[m.end() :])
        if u is None and (not bare or re.match(rf"^\s*{_TURN_UNIT}", t[m.end() :])):
            continue  # "90 degrees" is never 90 feet
        unit, factor = LENGTH_UNITS[u.group(1)] if u else ("feet", 1.0)
        value = round(value * factor, 6)
        return f"{format_number(value)} {unit_word(value, unit)}"
    return None


def _distance(t: str) -> str | None:
    return distance_value(t)


def _traversal(t: str) -> str | None:
    return next((mode for mode, pattern in TRAVERSAL_ANSWERS if re.search(pattern, t)), None)


def yes_no(text: object) -> str | None:
    """Yes, no or None: "yes", "no" or None for what a reply says to a yes-or-no question ("yeah the left one" is
    yes, "no, don't" no, "left" neither). The one public reader of yes and no."""
    t = normalize_text(text)
    if re.match(_NO_START, t):
        return "no"
    if re.search(_YES, t):
        return "yes"
    return "no" if re.search(_NO, t) else None


_PRONOUNS = {"it", "there", "that", "this", "that one", "this one", "here", "them", "one"}


# English verbs of going somewhere (a closed class), the particles that may follow them and the
# prepositions before the place: "walk up to the shopping bag", "scoot over into the office",
# "please make your way to the foyer" name the place after them, never the verb
_GO_VERB = (
    r"(?:go|move|head|drive|walk|run|roll|come|get|travel|proceed|navigate|continue|approach"
    r"|return|steer|ride|scoot|wander|hurry|zip|cruise|pop|step|back|make\s+your\s+way"
    r"|find\s+your\s+way|take\s+yourself)"
)
_GO_PARTICLE = (
    r"(?:(?:up|over|down|back|across|along|on|out|around|straight|ahead|all\s+the\s+way)\s+)*"
)
_GO_PREP = r"(?:(?:in\s*)?to|into|inside|through|thru|toward?s?|up\s+to|at)\s+"
_GO_PHRASE = re.compile(
    rf"^(?:(?:please|just|now|ok|okay|so|then|and)\s+)*(?:{_GO_VERB}\s+{_GO_PARTICLE}(?:{_GO_PREP})?"
    rf"|{_GO_PARTICLE}{_GO_PREP})"
)


def _target(t: str) -> str | None:
    t = _GO_PHRASE.sub("", t, count=1)
    place = normalize_place(t)
    return None if not place or place in _PRONOUNS else place


ANSWER_RULES: dict[str, Callable[[str], str | None]] = {
    "direction": _direction,
    "angle": _angle,
    "distance": _distance,
    "traversal": _traversal,
    "image": yes_no,
    "confirmation": yes_no,
    "target": _target,
}
"""One rule per clarification slot (the keys are :data:`SLOTS`)."""


def parse_answer(slot: str, text: object) -> str | None:
    """The value of ``slot`` in a free-text answer, or None; never raises."""
    rule = ANSWER_RULES.get(slot) if slot in SLOTS else None
    t = normalize_text(text)
    if rule is None or not t:
        return None
    t = re.sub(r"^(?:um+|uh+|about|around|roughly|maybe|like|just|go|turn|move)\s+", "", t)
    t = re.sub(r"^(?:about|around|roughly)\s+", "", t)
    return rule(t)
