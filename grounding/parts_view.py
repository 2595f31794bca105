"""A command's per-part distributions as the episode record and the recording carry them.

:func:`command_parts` asks a model with ``predict_parts`` (the parts model) for one command's
:class:`~asktoact.grounding.parts.PartsPrediction`; :func:`part_tops` keeps each part's most
probable values with their probabilities, the form of the episode record's ``parts`` field:

    {"source": "model",
     "clauses": [{"kind": {"turn": 0.97, "move": 0.02}, "direction": {...}, ...}, ...],
     "command": {"photo": {"no": 0.99, ...}, "clauses": {"1": 0.98, ...}},
     "heads": {"turn.amount@0": {"#0": 0.91, ...}, ...}}

``clauses[i][part]`` is part ``part`` of clause ``i`` (:data:`~asktoact.grounding.parts.
CLAUSE_PARTS`: kind, direction, amount, unit, heading, mode, target) marginalised from the
composed label distribution; ``command`` holds photo and the clause count; ``heads`` each
part head's own top classes (an amount head's classes point at a number the command says,
``#0``, or name a value, ``=90``; each is conditional on its part applying, so a photo request
still has a ``face.heading@0`` head). A value ``""`` (:data:`~asktoact.grounding.parts.ABSENT`)
means the part does not apply. Models without ``predict_parts`` give None: their records and
recordings carry no parts.
"""

from __future__ import annotations

from asktoact.grounding.parts import ABSENT, CLAUSE_PARTS, COMMAND_PARTS, PartsPrediction

TOP = 3
"""Values kept per part."""
DIGITS = 4
"""Decimals of a kept probability."""
PARTS_SHOWN = (*CLAUSE_PARTS, *COMMAND_PARTS)
"""Every part, in the order the recording shows them (one entity each)."""


def _top(dist: dict, k: int) -> dict[str, float]:
    ranked = sorted(dist.items(), key=lambda kv: (-float(kv[1]), str(kv[0])))[:k]
    return {str(v): round(float(p), DIGITS) for v, p in ranked}


def part_tops(pred: PartsPrediction, k: int = TOP) -> dict:
    """The record form of a prediction (module docstring): each part's top ``k`` values."""
    heads = pred.extra.get("heads", {}) if isinstance(pred.extra, dict) else {}
    return {
        "source": pred.source,
        "clauses": [{p: _top(c.get(p, {}), k) for p in CLAUSE_PARTS} for c in pred.clauses],
        "command": {p: _top(pred.command.get(p, {}), k) for p in COMMAND_PARTS},
        "heads": {h: _top(d, k) for h, d in sorted(heads.items())},
    }


def command_parts(model, text: str, observations=None, k: int = TOP) -> dict | None:
    """One command's :func:`part_tops` from ``model.predict_parts`` (``observations``: the
    list of one observation the model's ``predict_proba`` is given), None for a model without
    per-part predictions."""
    predict = getattr(model, "predict_parts", None)
    if not callable(predict):
        return None
    return part_tops(predict([text], images=observations)[0], k)


def part_rows(parts: dict, part: str) -> list[tuple[str, str, float]]:
    """(where, value, probability) rows of one part: per clause (``clause 1`` ...) for a
    clause part, ``command`` for photo and the clause count; ABSENT shown as ``—``."""
    if part in COMMAND_PARTS:
        dists = [("command", parts.get("command", {}).get(part, {}))]
    else:
        dists = [
            (f"clause {i}", c.get(part, {})) for i, c in enumerate(parts.get("clauses", []), 1)
        ]
    return [
        (where, v if v != ABSENT else "—", float(p)) for where, d in dists for v, p in d.items()
    ]
