"""The ``parts`` mechanism: one question about one part of the command, chosen by its value, and
the answer applied to the whole label space.

**The question.** A label's clauses have parts (grounding/parts.py): a turn's direction and
amount, a move's direction and distance, a goto's mode and target, a face's heading, and the
command's photo. For every part that some probable label has, the answer splits the label space
into groups by that part's value; answered, the robot can act on the most probable label of the
answered group, so the expected success after asking is ``sum_v max_{y: part(y) = v} p_y``
and the question's value is that minus ``max_y p_y`` (what acting now gets), less the part's
cost of asking (:data:`PART_COST`: a yes-or-no question is cheaper than an amount). The robot
asks the part worth most; a part the command states is worth nothing (it is never asked again);
when no part separates the probable labels it asks to confirm the top-1. The value depends on
who answers (``no_value`` of :func:`choose_part`): a person cannot say "that part does not
apply", the exact oracle can (and so tells the action's kind). The options offered
are the part's two most probable values over the whole distribution (``How far should I move,
2 feet or 6 feet?`` even when the top-5 labels all say 4 feet), and in a compound command the
question names its clause ("First, the turn: which way should I turn, left or right?").

**The answer.** Every label of the distribution (the model's vocabulary, the train labels, and
the labels the command's stated values composed) is scored against the answer: a label that
already has the answered value keeps its probability; one of the right kind with another value
is rewritten with the answered value through the grammar (``move back 6 feet`` + ``2 feet`` ->
``move back 2 feet``), at :data:`COMPOSE_WEIGHT` of its probability; a label that cannot carry
the value drops out. Labels that become the same are summed; the most probable wins. So the gold
is reached when it was outside the top-5, and when no label had the answered value at all. Every
slot the reply names is applied (a reply can fill several parts: "left, 20 degrees"); a reply
that is a command of its own (grounding/reader.py ``command``) is grounded again, together with
the first command, and its stated values written in the same way.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from asktoact.grounding.labels import actions_of, parse_label
from asktoact.grounding.parts import clause_kinds, clause_slots
from asktoact.grounding.phrases import place_words
from asktoact.grounding.replies import AMOUNT
from asktoact.policy.fill import set_action_slot
from asktoact.policy.oracle import NEITHER, NO_VALUE
from asktoact.policy.questions import SLOT_TYPES, Question

PART_COST = {"direction": 0.02, "angle": 0.03, "distance": 0.03, "traversal": 0.02,
             "target": 0.03, "image": 0.01}  # fmt: skip
"""What asking a part costs, in metres of expected execution error (an amount is harder to
answer than a choice between two ways); a few centimetres, it only orders questions of similar
value, never outweighs a part whose answer moves the robot elsewhere."""
TURN_RADIUS_M = 1.0
"""A heading error counts as the arc it sweeps at this distance (1 m per radian): 30 degrees the
wrong way is 0.52 m, left instead of right for a 30-degree turn 1.05 m."""
GOTO_MISS_M = 3.0
"""The error of going to another place than the one meant (its position is not known offline)."""
NEAR_PLACE_M = 1.5
"""The error of going to a place named after the same room or thing as the one meant."""
MODE_MISS_M = 1.0
"""The error of another way to the right place (into it, not up to it)."""
PHOTO_MISS_M = 0.5
"""The error of a photo too many or too few."""
COMPOSE_WEIGHT = 0.5
"""A label rewritten with the answered value counts at this share of its probability (its other
parts were predicted; the value was said), below a label that had the value already."""
MAX_LABELS = 400
"""The most probable labels considered per episode (the tail's mass is negligible)."""
KIND_SLOTS = {"turn": ("direction", "angle"), "move": ("direction", "distance"),
              "face": ("direction", "target"), "goto": ("traversal", "target"),
              "photo": ("image",)}  # fmt: skip
"""The parts a question can ask about each kind of clause, by the slot the answer fills."""
ORDINALS = ("First", "Then", "After that", "Last")
_PASSABLE = re.compile(
    r"\b(?:room|hall(?:way)?|door(?:way)?|opening|entrance|exit|corridor|kitchen|office|foyer"
    r"|lobby|stairwell|alley|bathroom|bedroom|garage|closet|passage|gate)\b"
)
_ROOMISH = re.compile(r"\b(?:room|kitchen|office|hall(?:way)?|lobby|foyer|bedroom|bathroom)\b")


@lru_cache(maxsize=65536)
def _parts_of(label: str) -> tuple[tuple[str, ...], tuple[tuple[tuple[str, str], ...], ...], bool]:
    """(clause kinds, per-clause slot values, has a photo) of a label, cached."""
    slots = tuple(tuple(sorted(c.items())) for c in clause_slots(label))
    return clause_kinds(label), slots, any(a.kind == "photo" for a in actions_of(label))


def part_value(label: str, kind: str, slot: str) -> str | None:
    """The value of ``slot`` in ``label``'s first clause of ``kind`` (the photo part: "yes" or
    "no"); None when the label has no such clause or the clause lacks the slot."""
    kinds, slots, photo = _parts_of(label)
    if kind == "photo":
        return "yes" if photo else "no"
    for k, s in zip(kinds, slots, strict=True):
        if k == kind:
            return dict(s).get(slot)
    return None


@dataclass(frozen=True)
class PartQuestion:
    """A question about one part: the clause ``kind`` and the ``slot`` its answer fills."""

    kind: str
    slot: str
    value: float  # expected success gained, less the part's cost
    gain: float
    entropy: float  # of the part's value distribution (nats)
    options: tuple[str, ...] = ()
    proposed: str | None = None  # a confirmation of the top-1 (no part separates the labels)
    way: str | None = None  # an amount question's direction, when the labels agree on it


def _head(p: np.ndarray, classes: Sequence[str]) -> tuple[np.ndarray, list[str]]:
    order = np.argsort(-p, kind="stable")[:MAX_LABELS]
    return p[order], [str(classes[i]) for i in order]


def part_table(p, classes, kind: str, slot: str) -> dict[str | None, tuple[float, float]]:
    """Per value of the part (None: the label has no such part): (total, largest) probability."""
    q, labels = _head(np.asarray(p, dtype=np.float64), classes)
    table: dict[str | None, list[float]] = {}
    for prob, label in zip(q, labels, strict=True):
        v = part_value(label, kind, slot)
        row = table.setdefault(v, [0.0, 0.0])
        row[0] += float(prob)
        row[1] = max(row[1], float(prob))
    return {v: (t, m) for v, (t, m) in table.items()}


@dataclass(frozen=True)
class Outcome:
    """Where a label nominally leaves the robot from a pose at the origin facing north (what
    the error of acting on one label when another was meant is measured on, with no world):
    the end pose after its turns, faces and moves, the places it goes to (target, mode), the
    landmarks it faces and the photos it takes."""

    x: float
    y: float
    yaw: float  # radians
    gotos: tuple[tuple[str, str], ...] = ()
    faces: tuple[str, ...] = ()
    photos: int = 0


_MOVE_YAW = {"forward": 0.0, "back": math.pi, "left": math.pi / 2, "right": -math.pi / 2}


@lru_cache(maxsize=65536)
def nominal_outcome(label: str) -> Outcome:
    """The label's :class:`Outcome` (module doc): turns and moves composed from the origin;
    a compass heading sets the yaw; a goto or a landmark is kept by name."""
    from asktoact.sim.commands import COMPASS_YAW_DEG

    x, y, yaw = 0.0, 0.0, math.pi / 2
    gotos, faces, photos = [], [], 0
    for a in actions_of(label):
        if a.kind == "turn":
            sign = -1.0 if a.direction == "right" else 1.0
            yaw += sign * math.radians(a.degrees if a.degrees is not None else 90.0)
        elif a.kind == "move" and a.meters is not None:
            heading = yaw + _MOVE_YAW.get(a.direction or "forward", 0.0)
            x, y = x + a.meters * math.cos(heading), y + a.meters * math.sin(heading)
        elif a.kind == "face" and a.heading in COMPASS_YAW_DEG:
            yaw = math.radians(COMPASS_YAW_DEG[a.heading])
        elif a.kind == "face":
            faces.append(str(a.landmark or a.target or ""))
        elif a.kind == "goto":
            gotos.append((str(a.target or ""), str(a.mode or "to")))
        elif a.kind == "photo":
            photos += 1
    return Outcome(x, y, yaw, tuple(gotos), tuple(faces), photos)


def _list_miss(a: Sequence, b: Sequence, miss) -> float:
    """The error of two lists of named steps: each position that differs, each one missing."""
    cost = sum(miss(u, v) for u, v in zip(a, b, strict=False))
    return cost + abs(len(a) - len(b)) * miss(None, None)


def _goto_miss(u, v) -> float:
    if u is None:
        return GOTO_MISS_M
    if u[0] != v[0]:  # places named after one room ("office", "office - hall doorway") adjoin
        near = set(re.findall(r"[a-z]{3,}", u[0])) & set(re.findall(r"[a-z]{3,}", v[0]))
        return NEAR_PLACE_M if near else GOTO_MISS_M
    return 0.0 if u[1] == v[1] else MODE_MISS_M


def _face_miss(u, v) -> float:
    return 0.0 if u is not None and u == v else TURN_RADIUS_M * math.pi / 2


@lru_cache(maxsize=262144)
def execution_error(a: str, b: str) -> float:
    """The nominal execution error (metres) of acting on label ``a`` when ``b`` was meant: the
    distance between their end positions, the heading difference as an arc at
    :data:`TURN_RADIUS_M`, a place, a landmark or a photo missed. Left for right is far more
    than 30 for 45 degrees; forward for back far more than 2 for 3 feet."""
    if a == b:
        return 0.0
    u, v = nominal_outcome(a), nominal_outcome(b)
    turn = abs((u.yaw - v.yaw + math.pi) % (2 * math.pi) - math.pi)
    return (
        math.hypot(u.x - v.x, u.y - v.y)
        + TURN_RADIUS_M * turn
        + _list_miss(u.gotos, v.gotos, _goto_miss)
        + _list_miss(u.faces, v.faces, _face_miss)
        + PHOTO_MISS_M * abs(u.photos - v.photos)
    )


FACTOR_LABELS = 30
"""The most probable labels that carry a part which its value is factored out of (the value
model's cost stays a few milliseconds per question)."""
FACTOR_VALUES = 8
"""The most probable values of a part weighed (their mass scales the gain; a place has many).
With FACTOR_LABELS these keep one question to about 0.1-0.4 s on the 3,232-label TF-IDF model
(the wizard exchanges: 61 s for the whole eval, the numbers as with 60 labels and all values)."""


def _score(
    q: np.ndarray,
    labels: Sequence[str],
    kind: str,
    slot: str,
    closed: bool,
    no_value: bool = False,
):
    """(gain, entropy, options) of asking a part, in metres of expected execution error.

    ``no_value`` says who answers (:func:`choose_part`). A person's value is taken as
    independent of the label's other parts (a model's labels tie "30 degrees" to "left" only by
    how often they were said together; the answer "30 degrees" says nothing of the way): over
    the labels that carry the part, the truth is any of them with any of the part's values,
    weighted by the part's marginal and the label's share. The exact oracle's value is the gold
    label's, a label of the vocabulary with its parts as they go together: with ``no_value``
    the truth after a value is the labels that carry it, as they are (joint). The
    gain is the expected error of acting on the top-1 now, less that of acting, after each
    answer, on the most probable label with the answered value written in. A label without
    the part gets no value named for it (a person asked which way to turn cannot say one for
    a move), so it adds nothing; with ``no_value`` (an answerer that says "that part does not
    apply", the exact oracle's :data:`~asktoact.policy.oracle.NO_VALUE`) the labels without
    the part are one more answer, after which the robot acts on the most probable of them. A
    closed choice answers with one of its two options or "neither" (the rest, one group; with
    ``no_value`` the labels without the part join that group, as the oracle answers them)."""
    table = part_table(q, labels, kind, slot)
    named = sorted((v for v in table if v is not None), key=lambda v: -table[v][0])
    options = tuple(named[:2])
    total = sum(t for t, _ in table.values()) or 1.0
    entropy = -sum(t / total * math.log(t / total) for t, _ in table.values() if t > 0)
    carriers = [
        (float(w), lab)
        for w, lab in zip(q, labels, strict=True)
        if part_value(lab, kind, slot) is not None
    ][:FACTOR_LABELS]
    share = sum(w for w, _ in carriers)
    named = named[:FACTOR_VALUES]
    mass = sum(table[v][0] for v in named)
    if not carriers or share <= 0 or mass <= 0:
        return 0.0, entropy, options
    absent: dict[str, float] = {}  # no_value: the labels without the part, one answer
    if no_value:
        for w, lab in zip(q, labels, strict=True):
            if w > 0 and part_value(lab, kind, slot) is None and len(absent) < FACTOR_LABELS:
                absent[lab] = absent.get(lab, 0.0) + float(w)
    outside = table.get(None, (0.0, 0.0))[0] if absent else 0.0  # all of their mass
    groups: dict[str, list[str]] = {}
    for v in named:
        groups.setdefault(v if not closed or v in options else "\0rest", []).append(v)
    held = sum(w for w, lab in carriers if part_value(lab, kind, slot) in named)
    if no_value and held <= 0:
        return 0.0, entropy, options
    truths = []  # one per answer group, in the order of ``groups``
    for values in groups.values():
        truth: dict[str, float] = {}
        if no_value:  # the oracle's value is the gold label's: the labels carrying it, as they are
            for w, lab in carriers:
                if part_value(lab, kind, slot) in values:
                    truth[lab] = truth.get(lab, 0.0) + w / held
        else:  # a person's value: any of the group's values with any carrier (factored)
            for v in values:
                pv = table[v][0] / mass
                for w, lab in carriers:
                    t = compose(lab, ((kind, slot, v),)) or lab
                    truth[t] = truth.get(t, 0.0) + pv * w / share
        truths.append(truth)
    if outside > 0:  # the carriers weigh ``mass`` of the head, the labels without ``outside``
        scale = mass / (mass + outside)
        truths = [{t: w * scale for t, w in truth.items()} for truth in truths]
        kept = sum(absent.values())
        rest = {t: w / kept * outside / (mass + outside) for t, w in absent.items()}
        if closed and "\0rest" in groups:  # "neither": the rest and the labels without
            i = list(groups).index("\0rest")
            for t, w in rest.items():
                truths[i][t] = truths[i].get(t, 0.0) + w
        else:
            truths.append(rest)
        mass = mass + outside
    whole: dict[str, float] = {}
    for truth in truths:
        for t, w in truth.items():
            whole[t] = whole.get(t, 0.0) + w
    first = max(whole, key=whole.get)  # what it acts on unasked, under the same belief
    now = sum(w * execution_error(first, t) for t, w in whole.items())
    after = 0.0
    for truth in filter(None, truths):  # after each answer: the most probable label with it
        act = max(truth, key=truth.get)
        after += sum(w * execution_error(act, t) for t, w in truth.items())
    return max((now - after) * mass, 0.0), entropy, options


def candidate_parts(classes_top: Sequence[str]) -> list[tuple[str, str]]:
    """(kind, slot) pairs the leading labels have, in the order of the top-1's clauses."""
    seen: dict[tuple[str, str], None] = {}
    for label in classes_top:
        kinds, _, _ = _parts_of(label)
        for k in (*kinds, "photo"):
            for s in KIND_SLOTS.get(k, ()):
                seen.setdefault((k, s), None)
    return list(seen)


def choose_part(
    p,
    classes,
    *,
    stated: Mapping[str, str] | None = None,
    slots: Sequence[str] | None = None,
    closed_target: bool = True,
    no_value: bool = False,
) -> PartQuestion:
    """The part question worth most (see the module doc); ``slots`` limits the slots asked
    (a wizard's question type), ``stated`` the slot values the command gave (never asked).

    ``no_value`` says who answers. False (a person, the SCOUT replies, the person-like
    oracle): asked which way to turn about a move, one cannot say; a label without the part
    adds nothing to the question's value, and a part of the top-1's own clauses is asked
    first. True (the exact oracle, :func:`~asktoact.policy.oracle.oracle_answer`): "that part
    does not apply" is an answer, which tells the action's kind; the value prices it (see
    :func:`_score`) and any leading label's part competes on that value alone."""
    p = np.asarray(p, dtype=np.float64).reshape(-1)
    q, labels = _head(p, classes)
    # asked freely of a person, a part of the top-1's own clauses first (never "which way
    # should I move?" when it would turn and a part of the turn is worth asking); a part of
    # another leading label's clause only when none of the top-1's is; a wizard's question
    # type may concern any
    own = set(_parts_of(labels[0])[0]) | {"photo"}
    parts = candidate_parts(labels[:20])
    best = None
    if slots is None and not no_value:
        best = _best_part(
            q, labels, [c for c in parts if c[0] in own], stated, slots, closed_target
        )
    if best is None:
        best = _best_part(q, labels, parts, stated, slots, closed_target, no_value)
    if best is None:
        return PartQuestion("", "confirmation", 0.0, 0.0, 0.0, ("yes", "no"), labels[0])
    return replace(best, way=_agreed_way(q, labels, best, stated))


def _best_part(
    q, labels, parts, stated, slots, closed_target, no_value=False
) -> PartQuestion | None:
    """The part of ``parts`` worth most (None when none is worth anything)."""
    best = None
    for kind, slot in parts:
        if (stated and slot in stated) or (slots is not None and slot not in slots):
            continue
        if slot == "traversal" and not _passable(part_value(labels[0], "goto", "target")):
            continue  # no "through" a couch: a mode is asked only of a room or a doorway
        closed = closed_target and slot == "target"
        gain, entropy, options = _score(q, labels, kind, slot, closed, no_value)
        value = gain - PART_COST.get(slot, 0.005)
        if gain > 1e-9 and (best is None or (value, entropy) > (best.value, best.entropy)):
            best = PartQuestion(kind, slot, value, gain, entropy, options)
    return best


def _agreed_way(q, labels, pq: PartQuestion, stated) -> str | None:
    """The direction an amount question can name: the stated one, or the one the labels of
    that kind agree on (90% of their mass); None otherwise (never a guess in the question)."""
    if pq.slot not in ("angle", "distance"):
        return None
    if stated and stated.get("direction"):
        return stated["direction"]
    table = {v: t for v, (t, _) in part_table(q, labels, pq.kind, "direction").items() if v}
    total = sum(table.values())
    way = max(table, key=table.get) if table else None
    return way if way and table[way] >= 0.9 * total else None


def _passable(target: str | None) -> bool:
    """Whether one can go into or through ``target`` (a room, a hallway, a doorway)."""
    return bool(target) and bool(_PASSABLE.search(target))


def _clause_index(label: str, kind: str) -> int | None:
    kinds, _, _ = _parts_of(label)
    return kinds.index(kind) if kind in kinds else None


def _said(options: Sequence[str]) -> str:
    return " or ".join(options)


def question_words(pq: PartQuestion, top: str) -> str:
    """Words for a part question: the part named, its options offered, its clause named in a
    compound command ("First, the turn: ...")."""
    if pq.proposed is not None:
        return f"Do you want me to {pq.proposed}?"
    verb = {"turn": "turn", "move": "move", "face": "face", "goto": "go"}.get(pq.kind, "go")
    opts = [o for o in pq.options if o]
    if pq.slot == "direction":
        text = f"Which way should I {verb}" + (f", {_said(opts)}?" if len(opts) > 1 else "?")
    elif pq.slot in ("angle", "distance"):
        verb = f"{verb} {pq.way}" if pq.way else verb  # "How far should I move back, ...?"
        text = f"How far should I {verb}" + (f", {_said(opts)}?" if len(opts) > 1 else "?")
    elif pq.slot == "traversal":
        text = (
            "Should I go "
            + (
                " or ".join(f"{m} it" if m != "to" else "up to it" for m in opts)
                or "into it or through it"
            )
            + "?"
        )
    elif pq.slot == "target":
        noun = "Which room" if opts and all(_ROOMISH.search(o) for o in opts) else "Where to"
        text = f"{noun}: " + " or ".join(place_words(o) for o in opts) + "?" if opts else "Where?"
    else:
        text = "Should I send a picture?"
    kinds, _, _ = _parts_of(top)
    i = _clause_index(top, pq.kind)
    if len(kinds) > 1 and i is not None and pq.kind != "photo":
        text = f"{ORDINALS[min(i, len(ORDINALS) - 1)]}, the {pq.kind}: {text[0].lower()}{text[1:]}"
    return text


def as_question(pq: PartQuestion, top: str, closed_target: bool = True) -> Question:
    """The :class:`Question` record of a part question (for answers, records and a person).
    ``closed_target``: a place is asked as the choice between the two offered places (the paper
    protocol: answered with one of them or "neither"); else the two are offered and any place
    may be named (open-target)."""
    if pq.proposed is not None:
        return Question(
            "confirmation", "confirmation", question_words(pq, top), ("yes", "no"), pq.proposed
        )
    closed = closed_target and pq.slot == "target" and len(pq.options) > 1
    qtype = "confirmation" if closed else SLOT_TYPES[pq.slot]
    return Question(
        qtype,
        pq.slot,
        question_words(pq, top),
        pq.options,
        closed=closed,
        clause=_clause_index(top, pq.kind),
        kind=pq.kind,
    )


def _carrier(slot: str, asked_kind: str, top: str) -> str | None:
    """The clause kind another slot of the reply goes to: the asked clause when it carries the
    slot, else the top-1's first clause that does."""
    if slot == "image":
        return "photo"
    if slot in KIND_SLOTS.get(asked_kind, ()):
        return asked_kind
    kinds, _, _ = _parts_of(top)
    return next((k for k in kinds if slot in KIND_SLOTS.get(k, ())), None)


def assignment(
    question: Question, value: str | None, slots: Mapping[str, str] | None, top: str
) -> tuple[tuple[str, str, str], ...]:
    """The (kind, slot, value) triples an answer writes: the asked part, then every other slot
    the reply named, each on the clause that carries it (a unitless amount on the asked kind)."""
    kind = question.kind or next(iter(_parts_of(top)[0]), "turn")
    if question.slot == "image":
        kind = "photo"
    out: dict[tuple[str, str], str] = {}
    if value is not None and value not in (NO_VALUE, NEITHER) and question.proposed is None:
        out[(kind, question.slot)] = value
    for slot, v in (slots or {}).items():
        if not v or v in (NO_VALUE, NEITHER) or slot == "confirmation":
            continue
        if slot == AMOUNT:
            k = kind if kind in ("turn", "move") else _carrier("angle", kind, top)
            slot, v = ("angle", f"{v} degrees") if k == "turn" else ("distance", f"{v} feet")
            if v == "1 feet":
                v = "1 foot"
        k = _carrier(slot, kind, top)
        if k is not None:
            out.setdefault((k, slot), v)
    return tuple((k, s, v) for (k, s), v in out.items())


@lru_cache(maxsize=262144)
def compose(label: str, triples: tuple[tuple[str, str, str], ...]) -> str | None:
    """``label`` with every (kind, slot, value) written in, or None when it cannot carry one
    of them (no clause of that kind, or a value the action cannot take)."""
    actions = list(actions_of(label))
    for kind, slot, value in triples:
        if kind == "photo":
            has = any(a.kind == "photo" for a in actions)
            if value == "yes" and not has:
                actions.append(parse_label("send image").actions[0])
            elif value == "no" and has:
                actions = [a for a in actions if a.kind != "photo"]
            continue
        i = next((j for j, a in enumerate(actions) if a.kind == kind), None)
        if i is None:
            return None
        new = set_action_slot(actions[i], slot, value)
        if new is None:
            return None
        actions[i] = new
    if not actions:
        return None
    composed = parse_label(", ".join(a.canonical() for a in actions))
    return composed.canonical if composed.structured else None


def apply_answer(
    p,
    classes,
    question: Question,
    value: str | None,
    slots: Mapping[str, str] | None = None,
    places=None,
) -> str:
    """The final label: the answer applied to every label of the distribution (module doc).
    A place is written in only when a label of the distribution goes there or ``places`` (the
    world's names, live) has it."""
    q, labels = _head(np.asarray(p, dtype=np.float64).reshape(-1), classes)
    top = labels[0]
    if question.proposed is not None:  # a confirmation: yes keeps it, no takes the next one
        if value == "yes":
            return question.proposed
        rest = [lab for lab in labels if lab != question.proposed]
        return rest[0] if value == "no" and rest else top
    kind = "photo" if question.slot == "image" else (question.kind or "")
    keep = np.ones(len(labels), dtype=bool)
    if value == NO_VALUE:  # the oracle's "there is no such part": the labels without it
        keep = np.array([part_value(lab, kind, question.slot) is None for lab in labels])
    elif value == NEITHER and question.options:
        keep = np.array(
            [part_value(lab, kind, question.slot) not in question.options for lab in labels]
        )
    triples = assignment(question, value, slots, top)
    known = set(places or ()) | {
        part_value(str(lab), k, "target") for lab in classes for k in ("goto", "face")
    }
    # a place nobody's label goes to and the world does not have is not written in
    triples = tuple(t for t in triples if t[1] != "target" or t[2] in known)
    scores: dict[str, float] = {}
    for prob, label, ok in zip(q, labels, keep, strict=True):
        if not ok:
            continue
        new = compose(label, triples) if triples else label
        if new is not None:
            scores[new] = scores.get(new, 0.0) + float(prob) * (
                1.0 if new == label else COMPOSE_WEIGHT
            )
    if not scores:
        return top
    return max(scores, key=lambda lab: (scores[lab], -labels.index(lab) if lab in labels else 0))


def part_question_for(
    p, classes, slot: str, stated: Mapping[str, str] | None = None, closed_target: bool = True
) -> Question:
    """The part question about ``slot`` (a wizard's question type): the clause worth most that
    has the slot; the top-1's first clause that carries it when no clause separates the labels
    (a confirmation of the top-1 when none does)."""
    p = np.asarray(p, dtype=np.float64).reshape(-1)
    pq = choose_part(p, classes, stated=None, slots=(slot,), closed_target=closed_target)
    q, labels = _head(p, classes)
    top = labels[0]
    if pq.proposed is not None:
        kind = "photo" if slot == "image" else _carrier(slot, "", top)
        if kind is None:
            return as_question(pq, top)
        gain, entropy, options = _score(q, labels, kind, slot, closed_target and slot == "target")
        pq = PartQuestion(kind, slot, gain, gain, entropy, options)
    return as_question(pq, top, closed_target)
