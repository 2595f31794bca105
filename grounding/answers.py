"""Free-text clarification answers -> the slot values the label grammar extracts.

A person answers "to the left", "about two feet", "ninety", "the kitchen", "yes please"; each
slot has one small rule here, so the simulated oracle, scripted answers and a live person are
all read the same way as the attributes of a gold label.
"""

from __future__ import annotations

import re
from collections.abc import Callable

from asktoact.grounding.labels import (
    _UNIT,
    COMPASS,
    SLOTS,
    _unit,
    _unit_word,
    normalize_place,
    normalize_text,
)
from asktoact.grounding.numbers import find_number, format_number

DIRECTION_WORDS = {
    "left": "left", "right": "right", "forward": "forward", "forwards": "forward",
    "ahead": "forward", "back": "back", "backward": "back", "backwards": "back",
}  # fmt: skip
TRAVERSAL_ANSWERS = (
    ("through", r"\b(?:through|thru|past|across)\b"),
    ("into", r"\b(?:into|inside|in to|go in|enter)\b"),
    ("to", r"\b(?:to|stop at|at it|up to|just outside|in front of)\b"),
)
"""(mode, pattern) in order of precedence: "go through to the other side" is ``through``."""
_NO = r"^(?:no|nope|nah|negative|don'?t|do not)\b|\b(?:no|nope|don'?t|do not|negative)\b"
_YES = r"\b(?:yes|yeah|yep|sure|please|correct|affirmative|do it|ok(?:ay)?)\b"


def _direction(t: str) -> str | None:
    squashed = t.replace(" ", "").replace("-", "")
    if squashed in COMPASS and (len(squashed) > 1):  # "north east", "ne"
        return COMPASS[squashed]
    for word in re.split(r"\s+", t):
        if word in DIRECTION_WORDS:
            return DIRECTION_WORDS[word]
        if word in COMPASS and (len(word) > 2 or word in ("ne", "nw", "se", "sw")):
            return COMPASS[word]
    return None


def _angle(t: str) -> str | None:
    found = find_number(t)
    return None if found is None else f"{format_number(found[0])} degrees"


def _distance(t: str) -> str | None:
    found = find_number(t)
    if found is None:
        return None
    value = found[0]
    unit = _unit(m.group(1)) if (m := re.search(_UNIT, t[found[2] :])) else "feet"
    return f"{format_number(value)} {_unit_word(value, unit)}"


def _traversal(t: str) -> str | None:
    return next((mode for mode, pattern in TRAVERSAL_ANSWERS if re.search(pattern, t)), None)


def _yes_no(t: str) -> str | None:
    if re.match(r"^(?:no|nope|nah|negative|don'?t|do not)\b", t):
        return "no"
    if re.search(_YES, t):
        return "yes"
    return "no" if re.search(_NO, t) else None


def _target(t: str) -> str | None:
    return normalize_place(re.sub(r"^(?:to|into|through|the)\s+", "", t)) or None


ANSWER_RULES: dict[str, Callable[[str], str | None]] = {
    "direction": _direction,
    "angle": _angle,
    "distance": _distance,
    "traversal": _traversal,
    "image": _yes_no,
    "confirmation": _yes_no,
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
