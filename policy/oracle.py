"""The deterministic clarification oracle: the answer the gold label gives to a question.

The oracle reads the gold label through the grammar (:func:`extract_attributes`) and answers the
asked slot with the gold label's value. When the gold label has no value for that slot it answers
:data:`NO_VALUE` explicitly ("there is no turn in what I meant"), which pruning reads as "keep the
candidates that lack this slot". A confirmation question (one that proposes a label) is answered
"yes" when the proposed label is the gold label and "no" otherwise.
"""

from __future__ import annotations

from asktoact.grounding.labels import canonicalize, extract_attributes

NO_VALUE = "no value"
"""The explicit answer for a slot that the gold label does not have."""


def oracle_answer(question, gold_label: str) -> str:
    """The gold label's answer to ``question`` (a :class:`~asktoact.policy.questions.Question`).

    Returns the slot value (e.g. ``"left"``, ``"90 degrees"``), ``"yes"``/``"no"`` for a
    confirmation that proposes a label, or :data:`NO_VALUE`.
    """
    if question.proposed is not None:
        return "yes" if canonicalize(question.proposed) == canonicalize(gold_label) else "no"
    return extract_attributes(gold_label).get(question.slot, NO_VALUE)
