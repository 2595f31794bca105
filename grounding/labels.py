"""The SCOUT action-label grammar: raw navigator text <-> structured actions <-> canonical label.

A SCOUT DM->RN instruction ("turn right 90,", "Turn right 90 degrees.", "send image",
"move into Conf room", "move to the wall ahead, turn to face south, image") parses into a
sequence of :class:`Action` records, which render back to one canonical label string, so surface
variants collapse to one label. Every layer reads labels through this module: the classifier's
label space, the clarification attributes (slots) that the oracle answers, question typing, and
(through :func:`asktoact.grounding.targets.read_label`, which also reads goto targets) what the
simulator executes.

The record types (:class:`Action`, :class:`ParsedLabel`), the compass yaws and the canonical
rendering (:meth:`Action.canonical`) belong to ``asktoact.sim.commands``, the input types sim/
executes; they are re-exported here under their old names.

Parsing never raises: what the grammar cannot read becomes an ``unparsed`` action with the text.
"""

from __future__ import annotations

import re
from functools import lru_cache

from asktoact.grounding.numbers import (
    NUMBER_WORD_PATTERN,
    format_number,
    number_problem,
    parse_number,
)
from asktoact.sim.commands import (  # noqa: F401  (re-exported: sim's input types)
    COMPASS_YAW_DEG,
    Action,
    ParsedLabel,
    unit_word,
)

ACTION_KINDS = ("turn", "face", "move", "goto", "photo", "stop", "cancel", "unparsed")
SLOTS = ("direction", "angle", "distance", "traversal", "image", "confirmation", "target")
"""Clarification slots: the paper's six question types' slots in its order, then ``target``
(ours: the open-target protocol's extension)."""
PAPER_SLOTS = SLOTS[:6]
"""The slots of the paper's six question types (no ``target``)."""

COMPASS = {
    "n": "north", "s": "south", "e": "east", "w": "west",
    "ne": "northeast", "nw": "northwest", "se": "southeast", "sw": "southwest",
    "north": "north", "south": "south", "east": "east", "west": "west",
    "northeast": "northeast", "northwest": "northwest",
    "southeast": "southeast", "southwest": "southwest",
}  # fmt: skip
FEET_PER_UNIT = {"feet": 1.0, "inches": 1.0 / 12.0, "meters": 1.0 / 0.3048}
METERS_PER_FOOT = 0.3048
MAX_LABEL_CHARS = 2000
"""Longer input is cut before parsing; SCOUT's longest label is under 200 characters."""


# ---------------------------------------------------------------- normalisation


def normalize_text(text: object) -> str:
    """Lower-case, strip markup and punctuation noise, collapse whitespace. Never raises."""
    if not isinstance(text, str):
        text = "" if text is None else str(text)
    t = text[:MAX_LABEL_CHARS].lower()
    t = re.sub(r"<[^>]*>", " ", t)  # <pause>, <beep> markup
    t = t.replace("\u2019", "'").replace('"', " ")
    t = re.sub(r"\.\s*\.\s*\.", " ", t)  # ". . ." ellipses
    t = re.sub(r"(?<!\d)\.(?!\d)", " ", t)  # full stops, but keep decimals like .25
    t = re.sub(r"[!?;:()\[\]]", " ", t)
    return re.sub(r"\s+", " ", t).strip()


def normalize_place(name: str) -> str:
    """Canonical spelling of a place or landmark ("the Conf room" -> "conference room")."""
    t = normalize_text(name)
    t = re.sub(r"^(?:(?:the|a|an)\s+)+", "", t)  # "the the turn": every leading article
    t = re.sub(r"\s*-\s*", " - ", t)
    t = re.sub(r"\bconf\b(?:\s+room)?", "conference room", t)
    return t


# ---------------------------------------------------------------- parsing one clause

_NUM = NUMBER_WORD_PATTERN
_DIR_LR = r"(left|right)"
_UNIT = r"((?:feet|foot|ft|inches|inch|in|meters|meter|metres|metre|m)\b|')"
_RE_TURN = re.compile(
    rf"^(?:turn|rotate|spin)(?:\s+(?:around|round))?(?:\s+to\s+(?:the|your)\s+)?\s*"
    rf"(?:{_DIR_LR}\s*)?(?:(?P<num>{_NUM})\s*(?:degrees?|deg|°)?)?\s*(?:to\s+(?:the|your)\s+)?"
    rf"(?:{_DIR_LR})?$"
)
_RE_FACE = re.compile(
    r"^(?:(?:turn|rotate|pivot|spin)\s+(?:and\s+|to\s+|around\s+(?:and\s+|to\s+)?)?)?(?:to\s+)?"
    r"face\s+(?:the\s+)?(?P<what>.+)$"
    r"|^(?:turn|rotate|pivot|look)\s+(?:towards?|at)\s+(?:the\s+)?(?P<at>.+)$"
)
_NOT_LANDMARKS = frozenset(
    "left right forward forwards back backward backwards ahead around me you us way".split()
)
"""What "turn towards ..." can end in that is no landmark ("turn towards the left")."""
_RE_MOVE = re.compile(
    r"^(?:move|go|drive)?\s*"
    r"(?P<dir>forward|forwards|ahead|straight|back|backward|backwards|left|right)?"
    rf"\s*(?:about|approximately|roughly|around|approx)?\s*(?P<num>{_NUM})\s*(?P<unit>{_UNIT})?"
    r"\s*(?P<dir2>forward|forwards|back|backward|backwards)?$"
)
_RE_BACKUP = re.compile(rf"^back\s*up\s*(?P<num>{_NUM})?\s*(?P<unit>{_UNIT})?$")
_RE_GOTO = re.compile(
    r"^(?:move|go|going|drive|head|return|proceed|continue)\s+(?:forward\s+|back\s+|straight\s+)?"
    r"(?P<mode>into|in\s+to|through|thru|to|towards|toward|until|as close as you can to|as far as)?"
    r"\s*(?P<target>.*)$"
)
_PHOTO = re.compile(
    r"^(?:(?:send|take|snap)\s+(?:an?\s+)?)?(?:image|photo|picture|pic|photograph)s?"
    r"(?:\s+of\s+(?P<of>.+))?$"
)


def _turn(clause: str) -> Action | None:
    if clause in ("turn around", "turn round", "about face"):
        return Action("turn", degrees=180.0)
    m = _RE_TURN.match(clause)
    if not m:
        return None
    direction = m.group(1) or m.group(3)
    num = parse_number(m.group("num")) if m.group("num") else None
    if num is None and "around" in clause:
        num = 180.0
    if num is None and direction is None:
        return None
    if num is None:  # "turn left": SCOUT's wizard reads a bare turn as 90 degrees
        num = 90.0
    return Action("turn", direction=direction, degrees=float(num))


_RE_FACE_HEADING = re.compile(
    r"^(?:turn|point|look)\s+(?:to\s+(?:the\s+)?|so\s+you'?re\s+facing\s+)?(?:directly\s+|due\s+)?"
    r"(?P<what>(?:north|south)(?:\s*-?\s*(?:east|west))?|east|west|ne|nw|se|sw)$"
)


def _face(clause: str) -> Action | None:
    m = _RE_FACE.match(clause) or _RE_FACE_HEADING.match(clause)
    if not m:
        return None
    what = (m.group("what") or m.groupdict().get("at") or "").strip()
    if not what or (m.groupdict().get("at") and what.split()[-1] in _NOT_LANDMARKS):
        return None
    if what in ("other way", "opposite way", "other direction", "opposite direction"):
        return Action("turn", degrees=180.0)
    squashed = what.replace(" ", "").replace("-", "")
    if squashed in COMPASS:
        return Action("face", heading=COMPASS[squashed])
    return Action("face", landmark=normalize_place(what))


def _unit(unit: str | None) -> str:
    if unit in (None, ""):
        return "feet"  # a bare distance in SCOUT means feet
    unit = unit.strip()
    if unit in ("feet", "foot", "ft", "'"):
        return "feet"
    if unit in ("inches", "inch", "in"):
        return "inches"
    return "meters"


def _move(clause: str) -> Action | None:
    m = _RE_BACKUP.match(clause)
    if m:
        value = parse_number(m.group("num")) if m.group("num") else None
        if value is None:
            return None
        return _move_action("back", value, _unit(m.group("unit")))
    m = _RE_MOVE.match(clause)
    if not m or not (clause.startswith(("move", "go", "drive")) or m.group("dir")):
        return None
    value = parse_number(m.group("num"))
    if value is None:
        return None
    d = m.group("dir") or m.group("dir2") or "forward"
    d = {"forwards": "forward", "ahead": "forward", "straight": "forward"}.get(d, d)
    d = {"backward": "back", "backwards": "back"}.get(d, d)
    return _move_action(d, value, _unit(m.group("unit")))


def _move_action(direction: str, value: float, unit: str) -> Action:
    meters = value * FEET_PER_UNIT[unit] * METERS_PER_FOOT
    return Action("move", direction=direction, meters=round(meters, 4), value=value, unit=unit)


def _goto(clause: str) -> Action | None:
    if clause.startswith("enter "):  # "enter the room"
        target = normalize_place(clause[len("enter ") :])
        return Action("goto", mode="into", target=target) if target else None
    m = _RE_GOTO.match(clause)
    if not m:
        return None
    mode = (m.group("mode") or "").replace("in to", "into").replace("thru", "through")
    target = m.group("target").strip()
    if not target:
        return None
    if mode in ("towards", "toward", "until", "as close as you can to", "as far as", ""):
        mode = "to"
    if clause.startswith("return") and target in (
        "start",
        "starting point",
        "start point",
        "starting position",
    ):
        target = "start"
    return Action("goto", mode=mode, target=normalize_place(target))


def parse_clause(clause: str) -> Action:
    """Parse one normalised clause into an Action (``unparsed`` when nothing matches)."""
    c = re.sub(
        r"^(?:then|and|and then|please|robot|ok(?:ay)?|can you|could you)\s+", "", clause.strip()
    )
    c = re.sub(r"^(?:mvoe|moce)\b", "move", c)  # typos in the wizard's typed text
    c = re.sub(r"\s+(?:please|now)$", "", c)
    if not c:
        return Action("unparsed", text=clause)
    if c in ("stop", "halt", "stop moving", "freeze"):
        return Action("stop")
    if c in ("cancel", "cancel command", "cancel that", "never mind", "nevermind"):
        return Action("cancel")
    problem = number_problem(c)
    if problem is not None:  # "move forward -5 feet", "turn 1e400": refused, never a goto target
        return Action("unparsed", text=c[:80], reason=f"{problem} in {c[:60]!r}")
    photo = _PHOTO.match(c)
    if photo:
        return Action(
            "photo", target=normalize_place(photo.group("of")) if photo.group("of") else None
        )
    for parser in (_face, _turn, _move, _goto):
        action = parser(c)
        if action is not None:
            return action
    return Action("unparsed", text=c)


# ---------------------------------------------------------------- whole labels

MOTION_SYNONYMS = {
    "roll": "move", "inch": "move", "creep": "move", "crawl": "move", "shuffle": "move",
    "slide": "move", "edge": "move", "wheel": "move", "scoot": "move", "nudge": "move",
    "step": "move", "shift": "move", "ease": "move", "glide": "move", "scooch": "move",
    "scootch": "move", "budge": "move", "advance": "move forward", "reverse": "move back", "swivel": "turn",
    "twist": "turn", "swing": "turn", "veer": "turn",
}  # fmt: skip
"""Motion verbs the grammar has no rule for, and the grammar verb each means ("roll forward a
bit" is "move forward a bit", "swivel left" is "turn left", "reverse 2 feet" is "move back 2
feet"); read as that verb (without its way when one is said) when a way or an amount follows (:func:`asktoact.grounding.reader.command_text`)."""
ACTION_VERBS = (
    "turn", "rotate", "spin", "pivot", "face", "move", "go", "drive", "head", "back", "walk",
    "enter", "proceed", "travel", "navigate", "continue", "take", "send", "snap", "capture",
    "grab", "shoot",
    *MOTION_SYNONYMS,
)  # fmt: skip
"""Verbs a person starts an action with (the grammar's own and the ones people say for them,
:data:`MOTION_SYNONYMS` included): a clause starts at "and <verb>", the reject option counts them
as known words, and the reply reader's command test (a reply that starts with one) reads them."""
_SPLIT = re.compile(
    r"\s*,(?!\d{3}(?!\d))\s*|\s+(?:and\s+)?then\s+|\s+and\s+(?=(?:image|photo|"
    + "|".join(ACTION_VERBS)
    + r")\b)"
)
_CONNECTIVES = {"then", "and", "and then", "next", "can you", "could you", "please", "robot"}
_PHOTO_SUFFIX = re.compile(
    r"^(?P<head>.+?)\s+(?P<photo>(?:send|take|snap|capture|grab|shoot)\s+(?:an?\s+)?"
    r"(?:image|photo|picture|pic|snapshot|shot))$"
)


_RUN_ON = re.compile(
    r"(degrees|degree|feet|foot|ft|meters|image|photo|\d)\s+"
    r"(?=(?:move|turn|rotate|send|take|image|photo|picture)\b)"
)
"""A clause that starts right after a complete one, without a comma ("turn right 90 degrees
move forward 3 feet")."""
_RUN_ON_ACTION = re.compile(
    r"(\S)\s+(?=(?:turn|rotate|move)\s+(?:left|right|forward|back|to|into|through|around|\d)\b)"
)
"""The same before a clause that plainly starts an action ("... doorway turn to face north")."""


_TARGET_RUN_ON = re.compile(r"\s+(?=(?:move|turn|go|stop|face|send|take|image|photo)\b)")
"""Inside a goto target or face landmark the first pass kept whole, any action word starts a
new clause ("the kitchen turn left"): the looser rule of :func:`split_target_clause`."""


def split_target_clause(text: str) -> tuple[str, str | None]:
    """(head, the rest) of a goto target or face landmark with a clause run into it, else
    (text, None). The grammar's second pass over a target; :func:`split_clauses` is the first."""
    head, *rest = _TARGET_RUN_ON.split(text, maxsplit=1)
    return (head, rest[0]) if rest else (text, None)


def split_clauses(text: str) -> list[str]:
    """The clauses of a normalised label: commas, "then", "and <action>", a clause run on after
    a complete one, a trailing photo request; connectives dropped."""
    out: list[str] = []
    for part in _SPLIT.split(_RUN_ON.sub(r"\1, ", text)):
        for p in _RUN_ON_ACTION.sub(r"\1, ", part or "").split(", "):
            m = _PHOTO_SUFFIX.match(p)  # "turn to face north send image"
            out.extend([m.group("head"), m.group("photo")] if m else [p])
    kept = [p for p in out if p and p.strip() and p.strip() not in _CONNECTIVES]
    return [p for p in kept if not _filler_only(p)] or kept  # "ok" alone stays itself


_FILLERS = frozenset(
    "then and next can could would will you please robot okay ok now so um uh well".split()
)
"""Words a clause of only which says nothing ("can you please" before "take a pic")."""


def _filler_only(clause: str) -> bool:
    words = clause.split()
    return bool(words) and all(w in _FILLERS for w in words)


def parse_label(text: object) -> ParsedLabel:
    """Parse a raw label into actions, canonical label and attributes. Never raises."""
    raw = text if isinstance(text, str) else ("" if text is None else str(text))
    norm = normalize_text(raw)
    clauses = split_clauses(norm)
    actions = tuple(parse_clause(c) for c in clauses) or (Action("unparsed", text=""),)
    if len(raw) > MAX_LABEL_CHARS:  # the tail was never read: say so, never a silent "ok"
        cut = f"text after character {MAX_LABEL_CHARS} of {len(raw)}"
        actions += (Action("unparsed", text="...", reason=f"label cut short: {cut} not read"),)
    canonical = ", ".join(a.canonical() for a in actions)
    return ParsedLabel(
        raw=raw, canonical=canonical, actions=actions, attributes=_attributes(actions)
    )


def canonicalize(text: object) -> str:
    """The canonical label of a raw label string."""
    return parse_label(text).canonical


def extract_attributes(label: object) -> dict[str, str]:
    """Clarification attributes (slot -> value) of a label, by deterministic rules."""
    return parse_label(label).attributes


@lru_cache(maxsize=65536)
def _cached_attributes(label: str) -> tuple[tuple[str, str], ...]:
    return tuple(sorted(extract_attributes(label).items()))


def label_attributes(label: str) -> dict[str, str]:
    """The label's clarification attributes, cached (labels repeat across episodes): what the
    question typer, pruning, fill and the expected-gain policy compare."""
    return dict(_cached_attributes(label))


def actions_of(label: object) -> tuple[Action, ...]:
    """The structured actions of a label."""
    return parse_label(label).actions


# ---------------------------------------------------------------- rendering and attributes


def _attributes(actions: tuple[Action, ...]) -> dict[str, str]:
    attrs: dict[str, str] = {}

    def put(slot: str, value: str | None) -> None:
        if value and slot not in attrs:
            attrs[slot] = value

    for a in actions:
        if a.kind == "turn":
            put("direction", a.direction)
            put("angle", f"{format_number(a.degrees or 0)} degrees")
        elif a.kind == "face":
            put("direction", a.heading)
            put("target", a.landmark)
        elif a.kind == "move":
            put("direction", a.direction)
            put(
                "distance",
                f"{format_number(a.value or 0)} {unit_word(a.value or 0, a.unit or 'feet')}",
            )
        elif a.kind == "goto":
            put("traversal", a.mode)
            put("target", a.target)
        elif a.kind == "photo":
            put("image", "yes")
        elif a.kind == "unparsed" and a.text in (
            "yes",
            "yeah",
            "yep",
            "correct",
            "affirmative",
            "no",
            "nope",
            "negative",
        ):
            put(
                "confirmation",
                "yes" if a.text in ("yes", "yeah", "yep", "correct", "affirmative") else "no",
            )
    if "image" not in attrs and any(a.kind in ("turn", "face", "move", "goto") for a in actions):
        attrs["image"] = "no"
    return attrs


# ---------------------------------------------------------------- clarification strings

CLARIFICATION_PREFIX = "Clarification:"


def append_clarification(instruction: str, slot: str, value: str) -> str:
    """The instruction with a structured clarification appended, as the paper writes it:
    ``"turn a bit left Clarification: angle = 45 degrees"``. Used by clarification
    augmentation at training time and by append-and-rerun at decision time, so the two match."""
    return f"{instruction.rstrip()} {CLARIFICATION_PREFIX} {slot} = {value}"
