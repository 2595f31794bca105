"""Answer sources: who answers the robot's one question in an episode.

``oracle`` (the gold label's slot value, :func:`asktoact.policy.oracle_answer`), ``scripted``
(the episode's own words, read through the grammar like a person's reply) and ``person`` (a
person at the keyboard). Each has the :class:`AnswerSource` interface, ``answer(question, spec)
-> Answer``; :data:`ANSWER_SOURCES` is the registry the commands read their choices from.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol

from asktoact.episodes.dialogue import Answer, read_person_answer
from asktoact.grounding.reader import oracle_reply
from asktoact.policy import oracle_answer
from asktoact.policy.choice import LABEL_SLOT, choice_slots

if TYPE_CHECKING:
    from asktoact.episodes.runner import EpisodeSpec


class AnswerSource(Protocol):
    """Who answers the robot's one question in an episode."""

    name: str  # its key in ANSWER_SOURCES

    def answer(self, question, spec: EpisodeSpec) -> Answer:
        """The answer to ``question`` (a :class:`~asktoact.policy.questions.Question`) in the
        episode ``spec``: the words as given and the asked slot's value."""
        ...


class OracleAnswers:
    """The gold label answers (policy.oracle_answer); needs ``gold_label`` on every episode."""

    name = "oracle"

    def answer(self, question, spec: EpisodeSpec) -> Answer:
        """The oracle's slot value, as text and value."""
        if spec.gold_label is None:
            return Answer(None, None)
        return oracle_reply(question, oracle_answer(question, spec.gold_label))


class ScriptedAnswers:
    """The episode's own scripted words, read through the grammar like a person's reply."""

    name = "scripted"

    def __init__(self):
        self._asked: tuple[EpisodeSpec | None, int] = (None, 0)  # (episode, times asked in it)

    def answer(self, question, spec: EpisodeSpec) -> Answer:
        """The scripted text for the asked slot (or the one text), parsed into a slot value; a
        choice between labels is answered with the text for a slot the options differ in. A
        list of texts answers each time the question is asked in the episode in turn (no answer
        once they run out)."""
        given = spec.answer
        if isinstance(given, list | tuple):
            last, n = self._asked
            n = n + 1 if last is spec else 0
            self._asked = (spec, n)
            given = given[n] if n < len(given) else None
        text = given.get(question.slot) if isinstance(given, dict) else given
        if text is None and isinstance(given, dict) and question.slot == LABEL_SLOT:
            text = next((given[s] for s in choice_slots(question) if s in given), None)
        return read_person_answer(question, text)


class KeyboardAnswers:
    """A person at the keyboard: the question is printed, the reply read from ``read``."""

    name = "person"

    def __init__(self, read: Callable[[str], str] = input, write: Callable[[str], None] = print):
        self.read, self.write = read, write

    def answer(self, question, spec: EpisodeSpec) -> Answer:
        """Ask in words, read one line (end of input is no answer), parse it."""
        try:
            text = self.read(f"robot: {question.text}\nyou> ")
        except EOFError:
            return Answer(None, None)
        return read_person_answer(question, text)

    def tell(self, words: str) -> None:
        """What the robot says back (its plan, or why it will not act)."""
        self.write(f"robot: {words}")


ANSWER_SOURCES: dict[str, type[AnswerSource]] = {
    "oracle": OracleAnswers,
    "scripted": ScriptedAnswers,
    "person": KeyboardAnswers,
}
"""Every answer source by name; each class builds with no arguments (a person's reads the
terminal). A source may also ``tell(words)``: what the robot says back (the runner calls it when
there)."""


def parse_person_answer(question, text: str | None) -> str | None:
    """A free-text reply -> the asked slot's value (``"about two feet"`` -> ``"2 feet"``), or
    None (:func:`~asktoact.episodes.dialogue.read_person_answer` reads the whole reply)."""
    return read_person_answer(question, text).value
