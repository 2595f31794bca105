"""The clarification mechanisms: what one answer does to the candidates of one episode.

One registry, :data:`MECHANISMS` (name -> an object with the :class:`Mechanism` interface):

- ``prune`` (the paper's): the highest-ranked of the top-k candidates compatible with the answer
  (:mod:`asktoact.policy.pruning`); the top-1 unchanged when none is compatible or there is no
  usable answer;
- ``rerun`` (the paper's): append ``Clarification: <slot> = <value>`` to the instruction
  (:func:`asktoact.grounding.labels.append_clarification`, the same string clarification
  augmentation appends at training time) and take the classifier's new argmax;
- ``fill`` (ours, the live default before ``parts``): the answer written into the action through the label
  grammar (:mod:`asktoact.policy.fill`), and the command's own slot values written into the
  candidates before the policy decides;
- ``parts`` (ours, issue 25, the live default): a question about the part of the command worth most, its answer
  applied to the whole distribution (:mod:`asktoact.policy.parts`).

An answer of ``None`` means "no usable answer" (a person's reply the grammar could not read):
the top-1 stays. :data:`~asktoact.policy.oracle.NO_VALUE` means "the intended action has no value
for this slot": pruning keeps the candidates that lack the slot; rerun has nothing to append and
keeps the top-1 (a clarification-augmented model never saw an empty slot at training time).

Adding a mechanism is one class with the :class:`Mechanism` interface and one entry in
:data:`MECHANISMS`; the agent, the evaluation and the command-line choices read it from there.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Protocol

import numpy as np

from asktoact.grounding.labels import actions_of, append_clarification, normalize_text
from asktoact.grounding.replies import stated_place, stated_slots
from asktoact.policy import signals
from asktoact.policy.fill import constrain, fill_resolve, question_avoiding, rewrite_leading
from asktoact.policy.oracle import NO_VALUE
from asktoact.policy.pruning import prune

if TYPE_CHECKING:
    from asktoact.policy.agent import Decision
    from asktoact.policy.questions import Question, QuestionTyper

DEFAULT_MECHANISM = "prune"
"""The mechanism of an agent, an eval and a sweep nobody configured (the paper's); the live loop
uses ``parts`` (:data:`asktoact.episodes.session.LIVE_MECHANISM`)."""


@dataclass(frozen=True)
class Resolved:
    """What a mechanism made of one answer: the final label, and the rerun's input and top-k
    when the model read a clarified instruction."""

    final: str
    clarified_instruction: str | None = None
    rerun_top_labels: tuple[str, ...] = ()


class Mechanism(Protocol):
    """What an answer does to the candidates of one episode."""

    name: str
    reruns: bool  # resolve() reads the model again (``rerun(text)``) on a clarified instruction

    def prepare(
        self,
        probs: np.ndarray,
        classes: Sequence[str],
        instruction: str,
        *,
        places: frozenset | None,
        k: int,
    ) -> tuple[Sequence[str], np.ndarray, dict[str, str]]:
        """Before the policy decides: (classes, probabilities, stated), the candidates as this
        mechanism ranks them and the slot values the command itself states ({} for none)."""
        ...

    def question(
        self,
        typer: QuestionTyper,
        probs: np.ndarray,
        classes: Sequence[str],
        top_labels: Sequence[str],
        stated: Mapping[str, str],
        *,
        no_value: bool = False,
    ) -> Question:
        """The one question to ask when the policy asks (the typer's for the leading pair, unless
        the mechanism asks its own); ``no_value``: the answerer says "that part does not apply"
        (the exact oracle; :attr:`AskToAct.no_value_answers`), for mechanisms that price it."""
        ...

    def resolve(
        self,
        decision: Decision,
        answer: str | None,
        *,
        slots: Mapping[str, str] | None,
        rerun: Callable[[str], Sequence[float]] | None,
        k: int,
        command: str | None = None,
    ) -> Resolved:
        """The final label after the answer to the decision's question (``slots``: every slot
        value the reply named; ``rerun``: the model's probabilities over the decision's classes
        for a text; ``command``: a command of its own the reply held, for mechanisms that
        ground it again)."""
        ...


PHOTO_WORDS = re.compile(
    r"\b(?:photo\w*|pictures?|pics?|images?|snap\w*|shots?|capture|film|camera|shoot|selfie)\b"
)
"""Words of a command that speaks of a picture (the photo part is asked only then)."""


def merge_full_turns(
    probs: np.ndarray, classes: Sequence[str], k: int
) -> tuple[list[str], np.ndarray]:
    """The distribution with every full turn of its ``2k`` leading labels written without its
    way ("turn left 360 degrees" -> "turn 360 degrees", the corpus's label of an undirected full
    rotation), labels that become the same merged (probabilities summed), most probable
    first; the rest untouched."""

    def undirected(label: str) -> str:
        acts = actions_of(label)
        full = [
            replace(a, direction=None)
            if a.kind == "turn" and a.degrees and a.degrees % 360 == 0
            else a
            for a in acts
        ]
        return ", ".join(a.canonical() for a in full) if full != list(acts) else label

    return rewrite_leading(probs, classes, k, undirected)


def rerun_text(instruction: str, slot: str, value: str | None) -> str | None:
    """The instruction with the clarification appended, or None when there is nothing to append."""
    if value is None or value == NO_VALUE:
        return None
    return append_clarification(instruction, slot, value)


def clarified_text(decision: Decision, answer: str | None) -> str | None:
    """The rerun input for an answer, or None when there is nothing to append: no question,
    no usable answer, ``NO_VALUE``, or a confirmation of a proposed label (not a slot value;
    "yes" keeps the top-1 it proposed, and "no" names no alternative for the model)."""
    q = decision.question
    if not decision.asked or q is None or q.proposed is not None or q.closed:
        return None  # a closed choice (paper protocol) names no slot value to append
    return rerun_text(decision.instruction, q.slot, answer)


class _TypedQuestion:
    """Mechanisms that ask the question typer's question about the leading pair."""

    def question(self, typer, probs, classes, top_labels, stated, *, no_value=False):
        """The typer's question, or the next slot the command does not state (whoever answers)."""
        return question_avoiding(typer, top_labels, stated)


class _AsRanked(_TypedQuestion):
    """Mechanisms that take the classifier's candidates as they are."""

    def prepare(self, probs, classes, instruction, *, places=None, k):
        """The candidates unchanged; the command states nothing this mechanism reads."""
        return classes, probs, {}


class PruneMechanism(_AsRanked):
    """The paper's structured pruning of the top-k candidates."""

    name = "prune"
    reruns = False

    def resolve(self, decision, answer, *, slots=None, rerun=None, k, command=None):
        """The highest-ranked top-k candidate compatible with the answer."""
        q = decision.question
        options = q.options if q.closed else None
        return Resolved(prune(decision.top_labels, q.slot, answer, q.proposed, options))


class RerunMechanism(_AsRanked):
    """The paper's append-and-rerun: the model reads the clarified instruction once."""

    name = "rerun"
    reruns = True

    def resolve(self, decision, answer, *, slots=None, rerun=None, k, command=None):
        """The new argmax over the decision's classes; the top-1 when nothing is appended."""
        text = clarified_text(decision, answer)
        if text is None:
            return Resolved(decision.top_labels[0])
        if rerun is None:
            raise ValueError("the rerun mechanism needs a rerun callable")
        p = np.asarray(rerun(text), dtype=np.float64).reshape(-1)
        labels = tuple(decision.classes[i] for i in signals.top_k(p, k))
        return Resolved(labels[0], text, labels)


class FillMechanism(_TypedQuestion):
    """Ours: the answer (every slot the reply names) written into the action."""

    name = "fill"
    reruns = False

    def prepare(self, probs, classes, instruction, *, places=None, k):
        """The command's own slot values (and a place of the world it names) written into the
        leading candidates, so the robot never asks for a value the command gave."""
        stated = stated_slots(instruction)
        if places:
            stated.update(stated_place(instruction, places))
        if stated:
            classes, probs = constrain(probs, classes, stated, k)
        return classes, probs, stated

    def resolve(self, decision, answer, *, slots=None, rerun=None, k, command=None):
        """The top-ranked candidate of the right kind with the answered values set."""
        candidates = decision.pool or decision.top_labels  # a policy's own set, when it has one
        return Resolved(fill_resolve(decision.question, candidates, answer, slots))


class PartsMechanism(FillMechanism):
    """Ours (issue 25, :mod:`asktoact.policy.parts`): the part worth most asked, its answer
    applied to the whole distribution; a reply that is a command of its own grounded again."""

    name = "parts"
    reruns = False  # the model reads a reply again only when it is a command of its own

    def prepare(self, probs, classes, instruction, *, places=None, k):
        """As ``fill``'s, and two parts the command settles by what it does not say: a full
        turn's way, when it says none (the two ways end alike: "turn 360" is ``turn 360
        degrees``, whatever side the candidates turn), and the photo, when it speaks of no
        picture (stated ``no``: never asked), unless the leading candidate is a picture alone."""
        classes, probs, stated = super().prepare(probs, classes, instruction, places=places, k=k)
        if "direction" not in stated:
            classes, probs = merge_full_turns(probs, classes, k)
        lead = actions_of(str(classes[int(np.argmax(probs))])) if len(classes) else ()
        photo_only = bool(lead) and all(a.kind == "photo" for a in lead)
        if not photo_only and not PHOTO_WORDS.search(normalize_text(instruction)):
            # a picture added to the leading action is not asked about; a leading picture
            # alone ("send image" for "wait nevermind") still is: it is another action
            stated = {**stated, "image": "no"}
        return classes, probs, stated

    def question(self, typer, probs, classes, top_labels, stated, *, no_value=False):
        """The part question worth most (a place as a closed choice under the paper protocol);
        ``no_value``: its value counts "that part does not apply" as an answer (choose_part)."""
        from asktoact.policy.parts import as_question, choose_part
        from asktoact.policy.questions import PAPER

        closed = typer.protocol == PAPER
        part = choose_part(probs, classes, stated=stated, closed_target=closed, no_value=no_value)
        return as_question(part, top_labels[0], closed)

    def resolve(self, decision, answer, *, slots=None, rerun=None, k, command=None):
        """Every label scored against the answer; a re-command first grounded again (the reply
        alone or with the first command, whichever the model reads surer), its values written
        wherever they fit (the question no longer applies)."""
        from asktoact.policy.parts import apply_answer
        from asktoact.policy.questions import Question

        q, p, classes, text = decision.question, decision.probs, decision.classes, None
        if command and rerun is not None:
            texts = (command, f"{decision.instruction.rstrip()} {command}")
            grounded = [np.asarray(rerun(t), dtype=np.float64).reshape(-1) for t in texts]
            best = int(np.argmax([g.max() for g in grounded]))
            text, p = texts[best], grounded[best]
            classes = decision.vocabulary or decision.classes
            stated = {**(slots or {}), **stated_slots(command)}
            if stated:
                classes, p = constrain(p, classes, stated, k)
            q, answer = Question("command", "command", command), None
        if p is None:
            raise ValueError("the parts mechanism needs the decision's probabilities")
        places = {v for s_, v in decision.stated.items() if s_ == "target"}
        return Resolved(apply_answer(p, classes, q, answer, slots, places), text)


MECHANISMS: dict[str, Mechanism] = {
    m.name: m for m in (PruneMechanism(), RerunMechanism(), FillMechanism(), PartsMechanism())
}
"""Every mechanism by name; ``tuple(MECHANISMS)`` are the command-line choices."""
