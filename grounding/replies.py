"""A person's whole reply to one question: every slot it names, a call-off, or an offered option.

:func:`~asktoact.grounding.slot_answers.parse_answer` reads one slot from an answer, as the offline
oracle's words are read. A person says more and less than that: "left, 20 degrees" names two
slots, "into the kitchen" a traversal and a target, "the second one" picks an offered option by
position, "never mind" calls the episode off, "-5 feet" names a number that cannot be used.
:func:`read_reply` returns all of it as a :class:`Reply`; the live loop turns it into an action
(or into no action), and :func:`stated_slots` reads the same slots from a command itself so that
the robot never asks for a value the command already gave.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field

from asktoact.grounding.labels import normalize_text, parse_label
from asktoact.grounding.numbers import find_number, format_number, number_problem
from asktoact.grounding.slot_answers import (
    ANSWER_RULES,
    DIRECTION_WORDS,
    LENGTH_UNITS,
    TRAVERSAL_ANSWERS,
    _direction,
    angle_value,
    distance_value,
    spoken_amounts,
    turn_amounts,
)
from asktoact.grounding.slot_answers import yes_no as read_yes_no

CANCEL = re.compile(
    r"^(?:(?:oh\s+)?(?:no|nope|nah)\s*,?\s*)?(?:cancel(?:\s+(?:that|it|this))?|never\s*mind"
    r"|forget\s+(?:it|that|about it)|stop(?:\s+(?:it|that|there))?|abort|halt|don'?t"
    r"|do\s+not(?:\s+move)?|do\s+nothing|nothing|none|neither(?:\s+(?:one|of them))?"
    r"|no(?:pe|ne)?|nah|quit|wait|hold\s+on)(?:\s+(?:please|thanks|thank you))?$"
)
"""Replies that call the episode off: nothing moves."""
_CANCEL_ANYWHERE = re.compile(
    r"\b(?:never\s*mind|forget\s+(?:it|that|about\s+it)|cancel(?:\s+(?:that|it|this|the"
    r"\s+command|everything))?|abort|call\s+it\s+off|scratch\s+that|don'?t\s+bother"
    r"|don'?t\s+do\s+(?:it|that|anything)|do\s+nothing)\b"
)
"""Call-offs that mean the same inside a longer reply ("actually never mind", "oh forget
it, I'll do it myself"); the short words ("no", "stop", "wait") call off only on their own."""
_HEDGE = re.compile(
    r"^(?:(?:actually|oh|ah|sorry|um+|uh+|er+|hmm+|well|ok(?:ay)?|wait|hey)[\s,.!]+)+"
)
_FILLERS = re.compile(
    r"^(?:(?:um+|uh+|er+|hmm+|well|ok(?:ay)?|so|like|please|just|maybe|i think|i'd say|"
    r"i would say|i mean|let'?s say|make it|about|around|roughly|approximately|go|turn|move)"
    r"[\s,]+)+"
)
_ORDINALS = (
    (0, r"\b(?:the\s+)?(?:first|1st|former|top)(?:\s+one)?\b"),
    (1, r"\b(?:the\s+)?(?:second|2nd|latter|other)(?:\s+one)?\b"),
    (2, r"\b(?:the\s+)?(?:third|3rd)(?:\s+one)?\b"),
    (-1, r"\b(?:the\s+)?last(?:\s+one)?\b"),
    (
        0,
        r"^(?:either|either one|whichever|any|you choose|your choice|you decide|doesn'?t matter|"
        r"i don'?t care|up to you|your call)$",
    ),
)
"""Picking an offered option by position; "either" takes the robot's own first option."""
AMOUNT = "amount"
"""A number given without a unit beside a direction ("right, 60"): the angle of a turn or the
distance (in feet) of a move, whichever action the answer ends up in (policy/fill.py)."""
_SLOT_WORDS = {
    *DIRECTION_WORDS,
    *LENGTH_UNITS,
    "degree",
    "degrees",
    "the",
    "a",
    "it",
    "more",
    "bit",
    # a small amount, not a place ("go back some", "go forward a little bit")
    *"some little tad touch slightly smidge smidgen tiny wee teeny bitty notch".split(),
}
_STRICT_TRAVERSAL = re.compile(r"\b(?:into|inside|through|thru|in to)\b")


@dataclass(frozen=True)
class Reply:
    """What one reply says: slot values, a call-off, an offered option, or why it is unusable."""

    text: str
    slots: dict[str, str] = field(default_factory=dict)  # every slot value the reply names
    cancel: bool = False  # the person called the episode off
    choice: int | None = None  # index of the offered option picked by position
    problem: str | None = None  # why a number in the reply cannot be used

    @property
    def usable(self) -> bool:
        """Whether the reply gives the robot anything to act on (or to stop on)."""
        return self.cancel or bool(self.slots)

    def to_dict(self) -> dict:
        """JSON-ready form for episode records."""
        return {
            "text": self.text,
            "slots": dict(self.slots),
            "cancel": self.cancel,
            "choice": self.choice,
            "problem": self.problem,
        }


def _clean(text: object) -> str:
    t = normalize_text(text)
    t = re.sub(r"[\s,]*\b(?:please|thanks|thank you|robot)$", "", t)
    t = re.sub(r"[,]+\s*$", "", t).strip()
    return _FILLERS.sub("", t).strip()


def _all_slots(t: str, asked: str | None) -> dict[str, str]:
    """Every slot value ``t`` names; numbers without a unit count only for the asked slot."""
    out = {}
    if d := _direction(t):
        out["direction"] = d
    if a := angle_value(t, bare=asked == "angle"):
        out["angle"] = a
    if (d := distance_value(t, bare=asked == "distance")) and "angle" not in out:
        out["distance"] = d
    if "angle" not in out and "distance" not in out and "direction" in out:
        if found := find_number(spoken_amounts(t)):  # "right, 60": an amount of that action
            out[AMOUNT] = format_number(found[0])
    if asked == "traversal" or _STRICT_TRAVERSAL.search(t):
        mode = next((m for m, pattern in TRAVERSAL_ANSWERS if re.search(pattern, t)), None)
        if mode:
            out["traversal"] = mode
    if asked == "target" or "traversal" in out:
        if (place := ANSWER_RULES["target"](t)) and not _only_slot_words(place):
            out["target"] = place
    return out


def _only_slot_words(place: str) -> bool:
    """A "place" that is really a direction or amount ("left 20 degrees")."""
    words = re.split(r"[^\w.']+", place)
    return all(w in _SLOT_WORDS or w.replace(".", "").isdigit() for w in words if w)


def read_reply(
    text: object, slot: str, options: Sequence[str] = (), *, yes_no: bool = False
) -> Reply:
    """Read a reply to a question about ``slot`` that offered ``options``.

    ``yes_no``: the question was yes or no ("Do you want me to ...?", "Should I send an
    image?"): "no" answers the image question and calls off a proposed action. Never raises.
    """
    raw = text if isinstance(text, str) else ("" if text is None else str(text))
    t = _clean(raw)
    if not t:
        return Reply(raw)
    calls_off = bool(CANCEL.match(_HEDGE.sub("", t)) or _CANCEL_ANYWHERE.search(t))
    if calls_off and not (yes_no and slot == "image" and read_yes_no(t) == "no"):
        return Reply(raw, cancel=True)
    if yes_no:
        value = read_yes_no(t)
        if value == "no" and slot != "image":
            return Reply(raw, cancel=True)
        if value is not None:
            return Reply(raw, {slot: value})
        # "three metres" to "Should I send an image after I move forward 10 feet?": a value
        # for another slot, read with units only
        return Reply(raw, _all_slots(t, None), problem=number_problem(t))
    problem = number_problem(t)
    t = re.sub(r"^(?:no|nope|not that|actually)\b[\s,]*", "", t)  # "no, left": a correction
    for index, pattern in _ORDINALS if options else ():  # before numbers: "the first one"
        if re.search(pattern, t) and -len(options) <= index < len(options):
            return Reply(raw, {slot: options[index]}, choice=index % len(options))
    return Reply(raw, _all_slots(t, slot), problem=problem)


GLUED_UNIT = re.compile(r"(\d)(m|cm|mm|ft|in|deg|meters?|metres?|feet|foot|inch(?:es)?)\b")


def space_units(text: str) -> str:
    """``text`` with a unit glued to its number spaced off ("2m forward" -> "2 m forward")."""
    return GLUED_UNIT.sub(r"\1 \2", text)


def stated_slots(instruction: object) -> dict[str, str]:
    """The slot values a one-clause command states itself ("move forward 7 feet" -> direction
    forward, distance 7 feet): numbers only with their unit, or right after a turn's or a move's
    direction ("turn left 20"). Compound commands state nothing here (which clause a value
    belongs to is the classifier's job)."""
    # hedges before the command ("um move left two feet") and spoken amounts ("one and a half
    # feet") are read first, so the grammar sees the command itself
    t = _HEDGE.sub("", turn_amounts(spoken_amounts(space_units(normalize_text(instruction)))))
    t = t.strip()
    parsed = parse_label(t)
    if len(parsed.actions) != 1 or number_problem(t):
        return {}
    action = parsed.actions[0]
    kind = action.kind
    if kind == "goto" and _only_slot_words(action.target or ""):  # "go back", "go 50 cm forward"
        kind = "move"
    out = {}
    if (d := _direction(t)) and kind in ("turn", "move", "face", "unparsed"):
        out["direction"] = d
    bare_turn = kind == "turn" or bool(re.search(r"\b(?:turn|rotate|spin)\b", t))
    if a := angle_value(t, bare=bare_turn and "direction" in out):
        if re.search(r"\d|degree|turn|around|angle", t) and not re.search(r"\baround\b", t):
            out["angle"] = a
    move = kind == "move" or bool(re.search(r"\b(?:move|go|drive|back up)\b", t))
    if (d := distance_value(t, bare=move and "direction" in out)) and "angle" not in out:
        out["distance"] = d
    return out


def stated_place(instruction: object, known_targets) -> dict[str, str]:
    """The place a one-goto command names, when the label vocabulary knows it (or a near-miss
    of it: "the kitchn"): ``{"target": name}``, plus ``traversal`` when the command says
    ``into`` or ``through`` ("go to" is left to the classifier: commanders say it of rooms they
    mean to enter)."""
    import difflib

    actions = parse_label(instruction).actions
    if len(actions) != 1 or actions[0].kind != "goto" or not actions[0].target:
        return {}
    a, known = actions[0], set(known_targets)
    target = re.sub(r"^(?:over|on|back|down|up|around)\s+(?:to|into|towards?)\s+(?:the\s+)?", "",
                    a.target)  # "head over to the foyer"  # fmt: skip
    if target in known:
        name = target
    else:
        close = difflib.get_close_matches(target, sorted(known), n=1, cutoff=0.86)
        if not close:
            return {}
        name = close[0]
    out = {"target": name}
    if a.mode in ("into", "through"):
        out["traversal"] = a.mode
    return out
