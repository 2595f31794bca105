"""The third clarification mechanism, ``fill``: the answer is written into the action.

Pruning (the paper's) can only pick one of the top-k candidates, and rerun only a label in the
classifier's vocabulary; a person who answers "two feet" to "How far should I move back, 6 feet
or 4 feet?" gets neither. ``fill`` takes the top-ranked candidate *of the right kind* (one with an
action that carries the asked slot) and sets that slot to the answer through the label grammar,
so ``move back 6 feet`` + ``2 feet`` -> ``move back 2 feet``, whether or not any candidate or
training label had that value: the executor runs any label the grammar parses.

The same composition constrains the candidates by what the command itself states
(:func:`constrain`, with :func:`asktoact.grounding.replies.stated_slots`): "move forward 7 feet"
ranks ``move forward 7 feet`` first even when the classifier only knows 4 and 3 feet, so the
robot never asks for a value the command gave. The paper's ``prune`` and ``rerun`` stay as they
are for the offline reproduction; ``fill`` was the live default before ``parts`` (policy/parts.py) and is evaluated beside them.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from functools import lru_cache

import numpy as np

from asktoact.grounding.labels import (
    COMPASS,
    FEET_PER_UNIT,
    METERS_PER_FOOT,
    Action,
    actions_of,
    label_attributes,
    parse_label,
)
from asktoact.grounding.numbers import parse_number
from asktoact.grounding.replies import AMOUNT
from asktoact.policy.oracle import NEITHER, NO_VALUE
from asktoact.policy.pruning import prune

SLOT_KINDS = {
    "direction": ("turn", "face", "move"),
    "angle": ("turn",),
    "distance": ("move",),
    "traversal": ("goto",),
    "target": ("goto", "face"),
}
"""Action kinds that carry each slot (the image slot is the photo action itself)."""


def set_action_slot(a: Action, slot: str, value: str, strict: bool = False) -> Action | None:
    """``a`` with ``slot`` = ``value``, or None when this action cannot carry that value."""
    if slot == "direction":
        compass = COMPASS.get(value.replace(" ", ""))
        if compass:  # strict (a command's own words): "turn northwest" may be a left turn
            return Action("face", heading=compass) if a.kind == "face" or not strict else None
        if a.kind == "turn" and value in ("left", "right"):
            return replace(a, direction=value, degrees=a.degrees or 90.0)
        if a.kind == "move" and value in ("forward", "back", "left", "right"):
            return replace(a, direction=value)
        return None
    if slot == "angle" and a.kind == "turn":
        degrees = parse_number(value.split()[0]) if value.split() else None
        return None if degrees is None else replace(a, degrees=degrees)
    if slot == "distance" and a.kind == "move":
        parts = value.split()
        amount = parse_number(parts[0]) if parts else None
        unit = {"foot": "feet", "inch": "inches", "meter": "meters"}.get(parts[-1], parts[-1])
        if amount is None or unit not in FEET_PER_UNIT:
            return None
        meters = round(amount * FEET_PER_UNIT[unit] * METERS_PER_FOOT, 4)
        return replace(a, value=amount, unit=unit, meters=meters)
    if slot == "traversal" and a.kind == "goto" and value in ("into", "through", "to"):
        return replace(a, mode=value)
    if slot == "target" and a.kind == "goto":
        return replace(a, target=value)
    if slot == "target" and a.kind == "face" and a.landmark:
        return replace(a, landmark=value)
    return None


@lru_cache(maxsize=65536)
def set_slot(label: str, slot: str, value: str, strict: bool = False) -> str | None:
    """``label`` with ``slot`` set to ``value``, rendered and re-read through the grammar; None
    when the label has no action that carries the slot (it is not of the right kind). With
    ``strict`` a compass heading replaces only a heading (a person's answer "south" may turn a
    turn into a face; a command's own "turn northwest" constrains only face candidates)."""
    actions = list(actions_of(label))
    if slot == "image":
        photos = [a for a in actions if a.kind == "photo"]
        if value == "yes":
            return label if photos else ", ".join([label, "send image"])
        rest = [a.canonical() for a in actions if a.kind != "photo"]
        return ", ".join(rest) if value == "no" and rest else None
    for i, a in enumerate(actions):
        if a.kind in SLOT_KINDS.get(slot, ()):
            new = set_action_slot(a, slot, value, strict)
            if new is None:
                return None
            actions[i] = new
            composed = parse_label(", ".join(x.canonical() for x in actions))
            return composed.canonical if composed.structured else None
    return None


def set_slots(label: str, slots: Mapping[str, str], strict: bool = False) -> str | None:
    """``label`` with every slot set, or None when one of them does not fit it. A unitless
    ``amount`` becomes the angle of a turn or the distance in feet of a move."""
    slots = dict(slots)
    if (amount := slots.pop(AMOUNT, None)) is not None:
        kinds = [a.kind for a in actions_of(label)]
        if "turn" in kinds and "angle" not in slots:
            slots["angle"] = f"{amount} degrees"
        elif "move" in kinds and "distance" not in slots:
            slots["distance"] = f"{amount} {'foot' if amount == '1' else 'feet'}"
    for slot, value in slots.items():
        label = set_slot(label, slot, value, strict)
        if label is None:
            return None
    return label


def fill(
    candidates: Sequence[str],
    slots: Mapping[str, str | None],
    proposed: str | None = None,
) -> str:
    """The final label: one of the asked pair (top-1, top-2) when it already has every answered
    value, else the top-ranked candidate that can take every answered slot value, with those
    values set. A confirmation (``proposed``) keeps the proposed label on "yes" and takes
    the next candidate on "no"; :data:`NO_VALUE` keeps the candidates that lack the slot (as
    pruning does); no usable value keeps the top-1."""
    if not candidates:
        raise ValueError("fill needs at least one candidate")
    if proposed is not None:
        answer = next(iter(slots.values()), None)
        if answer == "yes":
            return proposed
        others = [c for c in candidates if c != proposed]
        return others[0] if answer == "no" and others else candidates[0]
    values = {s: v for s, v in slots.items() if v and v != NO_VALUE}
    absent = {s for s, v in slots.items() if v == NO_VALUE}
    pool = [c for c in candidates if not absent & set(_slots_of(c))] or list(candidates)
    if not values:
        return pool[0]
    for label in candidates[:2]:  # the asked pair: one of them as it is, when it agrees
        if all(label_attributes(label).get(s) == v for s, v in values.items()):
            return label
    for label in pool:
        composed = set_slots(label, values)
        if composed is not None:
            return composed
    return pool[0]


@lru_cache(maxsize=65536)
def _slots_of(label: str) -> tuple[str, ...]:
    attrs = parse_label(label).attributes
    return tuple(s for s in attrs if not (s == "image" and attrs[s] == "no"))


def constrain(
    probs: np.ndarray, classes: Sequence[str], stated: Mapping[str, str], k: int
) -> tuple[list[str], np.ndarray]:
    """The distribution with the command's stated slot values written into its leading labels.

    The ``2k`` most probable labels of the right kind get the stated values (those of another
    kind are kept as they are); labels that become the same (or equal a label further down) are
    merged, their probabilities summed. Returns (labels, probabilities), the rewritten labels
    first, most probable first, then the untouched rest.
    """

    def write(label: str) -> str:
        stated_here = {s: v for s, v in stated.items() if _fits(label, s)}
        return set_slots(label, stated_here, strict=True) or label

    return rewrite_leading(probs, classes, k, write)


def rewrite_leading(
    probs: np.ndarray, classes: Sequence[str], k: int, rewrite: Callable[[str], str]
) -> tuple[list[str], np.ndarray]:
    """The distribution with its ``2k`` most probable labels passed through ``rewrite``; labels
    that become the same (or equal a label further down) merged, their probabilities summed.
    Returns (labels, probabilities): the rewritten labels first, most probable first, then the
    untouched rest."""
    p = np.asarray(probs, dtype=np.float64).reshape(-1)
    order = np.argsort(-p, kind="stable")[: max(2 * k, 2)]
    merged: dict[str, float] = {}
    for i in order:
        new = rewrite(str(classes[i]))
        merged[new] = merged.get(new, 0.0) + float(p[i])
    head = set(int(i) for i in order)
    tail = []
    for i, label in enumerate(classes):
        if i in head:
            continue
        if label in merged:
            merged[label] += float(p[i])
        else:
            tail.append(i)
    ranked = sorted(merged.items(), key=lambda kv: -kv[1])
    labels = [lab for lab, _ in ranked] + [str(classes[i]) for i in tail]
    return labels, np.concatenate([[q for _, q in ranked], p[tail]])


def _fits(label: str, slot: str) -> bool:
    return any(a.kind in SLOT_KINDS.get(slot, ()) for a in actions_of(label))


def question_avoiding(typer, candidates: Sequence[str], stated: Mapping[str, str]):
    """The typer's question for the leading pair, unless it asks a slot the command states:
    then the next differing slot the command does not state, else a confirmation of the top-1
    ("Do you want me to move forward 7 feet?")."""
    from asktoact.policy.questions import SLOT_TYPES, build_question, differing_slots

    q = typer.question(candidates)
    if q.slot not in stated or q.proposed is not None:
        return q
    a = candidates[0]
    b = candidates[1] if len(candidates) > 1 else a
    free = [s for s in differing_slots(a, b, typer.protocol) if s not in stated]
    return build_question(SLOT_TYPES[free[0]] if free else "confirmation", a, b, typer.protocol)


def fill_resolve(question, candidates: Sequence[str], answer: str | None, slots=None) -> str:
    """The ``fill`` mechanism's final label for one answered question: every slot the reply
    named (``slots``; the asked slot's ``answer`` when there are none). A closed choice between
    named places keeps pruning's reading when the answer is one of its options or "neither" (the
    options are the candidates' own values); a person's other place is written in."""
    if question.closed and (answer in question.options or answer == NEITHER or not slots):
        return prune(candidates, question.slot, answer, None, question.options)
    values = dict(slots or {})
    if answer is not None:
        values[question.slot] = answer
    return fill(candidates, values, question.proposed)
