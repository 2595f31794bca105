"""Question typing: from the leading candidate pair (top-1, top-2) to one targeted question.

A pair of labels is mapped to a dominant confusion type by deterministic rules over the two
labels' attributes (:func:`rule_type`): the slots whose values differ, preferring slots where both
labels have a value (a real contrast, "left or right?") over slots only one label has, and then
the paper's order direction, angle, distance, traversal, image request, confirmation, target.
A pair whose attributes do not differ at all gets a confirmation question that proposes the
top-1 label ("Do you want me to ...?").

:meth:`QuestionTyper.mine` mines frequent (top-1, top-2) pairs on validation and stores, for each,
the differing slot whose answer most often recovers the gold label there (ties to the rule
order); the map is saved, and at test time a pair not in it falls back to the same rules.
"""

from __future__ import annotations

import json
from collections import Counter, defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from asktoact.base import ArtifactError
from asktoact.grounding.labels import SLOTS, actions_of
from asktoact.policy.mechanisms import label_attributes, prune
from asktoact.policy.oracle import oracle_answer

QUESTION_TYPES = {
    "direction": "direction",
    "angle": "angle",
    "distance": "distance",
    "traversal": "traversal",
    "image_request": "image",
    "confirmation": "confirmation",
    "target": "target",
}
"""Confusion type -> the label slot its question asks about."""
SLOT_TYPES = {slot: qtype for qtype, slot in QUESTION_TYPES.items()}
PAIR_SEPARATOR = " || "
_TRAVERSAL_WORDS = {"into": "into it", "through": "through it", "to": "up to it"}


@dataclass(frozen=True)
class Question:
    """One clarification question: its confusion type, the slot it asks, and words for a person.

    ``options`` are the values the leading pair offers (may be empty); ``proposed`` is the label a
    confirmation question proposes, else None.
    """

    type: str
    slot: str
    text: str
    options: tuple[str, ...] = ()
    proposed: str | None = None

    def to_dict(self) -> dict:
        """The question as a JSON-ready dict."""
        return {
            "type": self.type,
            "slot": self.slot,
            "text": self.text,
            "options": list(self.options),
            "proposed": self.proposed,
        }


def differing_slots(label_a: str, label_b: str) -> list[str]:
    """Slots whose values differ between two labels, contrasts first, then in SLOTS order."""
    a, b = label_attributes(label_a), label_attributes(label_b)
    diff = [s for s in SLOTS if a.get(s) != b.get(s)]
    return sorted(diff, key=lambda s: (not (s in a and s in b), SLOTS.index(s)))


def rule_type(label_a: str, label_b: str) -> str:
    """The dominant confusion type of a pair by the rules alone."""
    diff = differing_slots(label_a, label_b)
    return SLOT_TYPES[diff[0]] if diff else "confirmation"


def _verb(label: str) -> str:
    kinds = [a.kind for a in actions_of(label)]
    return "turn" if kinds and kinds[0] in ("turn", "face") else "go"


def _options(qtype: str, label_a: str, label_b: str) -> tuple[str, ...]:
    slot = QUESTION_TYPES[qtype]
    values = [label_attributes(x).get(slot) for x in (label_a, label_b)]
    return tuple(dict.fromkeys(v for v in values if v))


def question_text(qtype: str, options: Sequence[str], label_a: str) -> str:
    """Natural-language words of a question of ``qtype`` for a person."""
    pair = " or ".join(options) if len(options) == 2 else ""
    if qtype == "direction":
        return f"Which way should I {_verb(label_a)}" + (f", {pair}?" if pair else "?")
    if qtype == "angle":
        return "How far should I turn" + (f", {pair}?" if pair else "?")
    if qtype == "distance":
        return "How far should I move" + (f", {pair}?" if pair else "?")
    if qtype == "traversal":
        if len(options) == 2:
            words = " or ".join(_TRAVERSAL_WORDS.get(o, o) for o in options)
            return f"Should I go {words}?"
        return "Should I go into it, through it, or up to it?"
    if qtype == "image_request":
        return "Should I send an image?"
    if qtype == "target":
        return "Where should I go" + (f", {pair}?" if pair else "?")
    return "Is that a yes or a no?"


def build_question(qtype: str, label_a: str, label_b: str) -> Question:
    """The question of type ``qtype`` about the leading pair (top-1 ``label_a``, top-2 ``label_b``)."""
    if qtype not in QUESTION_TYPES:
        raise ValueError(f"unknown question type {qtype!r}")
    slot = QUESTION_TYPES[qtype]
    if qtype == "confirmation" and slot not in label_attributes(label_a):
        return Question(qtype, slot, f"Do you want me to {label_a}?", ("yes", "no"), label_a)
    options = _options(qtype, label_a, label_b)
    return Question(qtype, slot, question_text(qtype, options, label_a), options)


def pair_key(label_a: str, label_b: str) -> str:
    """The question map's key of an ordered pair."""
    return f"{label_a}{PAIR_SEPARATOR}{label_b}"


class QuestionTyper:
    """Maps a leading candidate pair to a question: the mined map first, else the rules."""

    def __init__(self, pair_types: dict[str, str] | None = None, *, source: str = "rules"):
        pair_types = dict(pair_types or {})
        bad = {t for t in pair_types.values() if t not in QUESTION_TYPES}
        if bad:
            raise ArtifactError(f"unknown question types in the question map: {sorted(bad)}")
        self.pair_types = pair_types
        self.source = source

    def type_of(self, label_a: str, label_b: str) -> str:
        """The confusion type of an ordered pair (the map, then the reversed pair, then rules)."""
        for key in (pair_key(label_a, label_b), pair_key(label_b, label_a)):
            if key in self.pair_types:
                return self.pair_types[key]
        return rule_type(label_a, label_b)

    def question(self, candidates: Sequence[str]) -> Question:
        """The question for ranked candidates (at least the top-1; top-2 when there is one)."""
        label_a = candidates[0]
        label_b = candidates[1] if len(candidates) > 1 else candidates[0]
        return build_question(self.type_of(label_a, label_b), label_a, label_b)

    @classmethod
    def mine(
        cls,
        rankings: Sequence[Sequence[str]],
        golds: Sequence[str],
        *,
        min_count: int = 2,
        source: str = "",
    ) -> QuestionTyper:
        """Mine the map from validation rankings (top-k labels per row) and gold labels.

        Pairs (top-1, top-2) seen at least ``min_count`` times are kept; each gets the differing
        slot whose oracle answer, with pruning over that row's ranking, recovers the gold label
        in the most of the pair's rows (ties to the rule order).
        """
        rows_of: dict[str, list[int]] = defaultdict(list)
        for i, ranking in enumerate(rankings):
            if len(ranking) > 1 and ranking[0] != ranking[1]:
                rows_of[pair_key(ranking[0], ranking[1])].append(i)
        counts = Counter({key: len(rows) for key, rows in rows_of.items()})
        pair_types = {}
        for key, n in counts.items():
            if n < min_count:
                continue
            label_a, label_b = key.split(PAIR_SEPARATOR)
            pair_types[key] = _dominant(
                label_a,
                label_b,
                [rankings[i] for i in rows_of[key]],
                [golds[i] for i in rows_of[key]],
            )
        return cls(pair_types, source=source or "mined")

    def to_dict(self) -> dict:
        """The JSON form stored in ``policy.json``."""
        return {"source": self.source, "pair_types": dict(sorted(self.pair_types.items()))}

    @classmethod
    def from_dict(cls, obj: dict) -> QuestionTyper:
        """Read the JSON form back."""
        if not isinstance(obj, dict) or not isinstance(obj.get("pair_types", {}), dict):
            raise ArtifactError("question map must be an object with a 'pair_types' object")
        return cls(obj.get("pair_types", {}), source=str(obj.get("source", "file")))

    @classmethod
    def load(cls, path: str | Path | None) -> QuestionTyper:
        """A typer from a ``policy.json`` or question-map JSON file; rules only for None."""
        if path is None:
            return cls()
        path = Path(path)
        try:
            obj = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise ArtifactError(f"cannot read question map {path}: {exc}") from None
        return cls.from_dict(obj.get("question_map", obj))


def _dominant(label_a: str, label_b: str, rankings: list, golds: list) -> str:
    slots = differing_slots(label_a, label_b)
    if not slots:
        return "confirmation"
    best, best_hits = slots[0], -1
    for slot in slots:
        q = build_question(SLOT_TYPES[slot], label_a, label_b)
        hits = sum(
            prune(r, q.slot, oracle_answer(q, g), q.proposed) == g
            for r, g in zip(rankings, golds, strict=True)
        )
        if hits > best_hits:
            best, best_hits = slot, hits
    return SLOT_TYPES[best]
