"""The reject option: commands the robot does not understand get no action.

A classifier over a closed label set always names some label, so "asdf qwerty blorp" or "play
some music for me" would otherwise be carried out (or asked about). Two signals flag such input:

- ``known``: the share of the command's content words (not stopwords, not the place a goto
  names) that occur in the training instructions or are the grammar's own words (numbers, units,
  directions, verbs); nonsense and out-of-domain requests are mostly unknown words;
- ``top1``: the classifier's top-1 probability; unfamiliar commands spread it thin.

A command is refused when its known share is at most ``max_known``, or when it has an unknown
word and its top-1 probability is below ``min_top1`` (a vague but fully known command, "rotate",
is asked about, not refused). :meth:`RejectOption.fit` chooses each threshold on the
*validation* split: the largest grid value that refuses at most ``max_false_reject / 2`` of the
validation commands (all real, in-domain commands), so the two together refuse at most
``max_false_reject`` of them. The false-reject rate on the test split and the rejection rate on
written nonsense are reported by :func:`reject_report`; neither picks the thresholds.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from asktoact.errors import ArtifactError
from asktoact.io import write_json

REJECT_FILE = "reject.json"
NONSENSE_FILE = Path(__file__).with_name("nonsense.txt")
"""Out-of-domain and nonsense commands written for this project (one per line), never used
to choose the thresholds: only to report how many the reject option refuses."""
_GRID_KNOWN = tuple(np.round(np.arange(0.0, 0.5001, 0.05), 2))
"""At most "half the words unknown": a command most of whose words are known is left to the
top-1 signal (a small training set, like the embedded one, knows few words)."""
_GRID_TOP1 = tuple(np.round(np.arange(0.0, 0.5001, 0.01), 2))


_KNOWN_SYNONYMS = frozenset({"advance", "reverse", "scoot", "nudge"})
"""The motion synonyms the reject option knew as words before they were read as motions."""


def _grammar_words() -> frozenset:
    from asktoact.grounding.labels import ACTION_VERBS, COMPASS, MOTION_SYNONYMS
    from asktoact.grounding.numbers import TENS_WORDS, UNITS_WORDS
    from asktoact.grounding.slot_answers import DIRECTION_WORDS, LENGTH_UNITS

    # a motion synonym said as a motion reaches the reject option as its grammar verb
    # ("roll forward" is read "move forward", grounding.reader.command_text); left as it is
    # ("roll over"), it is no known word
    verbs = [v for v in ACTION_VERBS if v not in MOTION_SYNONYMS or v in _KNOWN_SYNONYMS]
    return frozenset(
        {
            *verbs,
            *DIRECTION_WORDS,
            *LENGTH_UNITS,
            *COMPASS,
            *UNITS_WORDS,
            *TENS_WORDS,
            "hundred",
            "half",
            "quarter",
            "degree",
            "degrees",
            "up",
            "off",  # "back off a little"
            "again",  # "then right again"
            "away",
            "into",
            "through",
            "image",
            "photo",
            "photograph",
            "picture",
            "pic",
            "stop",
            "cancel",
            "bit",
            "little",
            "touch",
            "tad",
            "slightly",
            # small amounts a person says ("turn a wee bit", "back up a tiny bit")
            "tiny",
            "wee",
            "teeny",
            "bitty",
            "smidge",
            "smidgen",
            "notch",
            "more",
            "further",
            "ahead",
        }
    )


STOPWORDS = frozenset(
    "a an the to of for me my you your i it is are be and or then please can could would will"
    " some this that there here in on at with".split()
)
"""Words that say nothing about the domain: a known "a" or "the" must not make "make me a
sandwich" look familiar."""


GRAMMAR_WORDS = _grammar_words()
"""Words the label grammar and the answer reader read whatever the training data held."""


def words(text: object) -> list[str]:
    """Lower-case word tokens of a command (digits count as one token each)."""
    return re.findall(r"[a-z]+|\d+", str(text or "").lower())


def content_words(text: object) -> list[str]:
    """The words that carry the command's meaning: no stopwords, and not the words of the
    place a one-goto command names ("drive to the wizard tower": an unknown place is for the
    world to refuse, with the reason, not a command the robot did not understand)."""
    from asktoact.grounding.labels import parse_label

    actions = parse_label(text).actions
    place = set()
    if len(actions) == 1 and actions[0].kind == "goto" and actions[0].target:
        place = set(words(actions[0].target))
    return [w for w in words(text) if w not in STOPWORDS and w not in place]


@dataclass
class RejectOption:
    """Refuse a command when few of its words are known or the top-1 probability is low."""

    vocabulary: frozenset = field(default_factory=frozenset, repr=False)
    max_known: float = -1.0  # refuse when the known-word share is at most this (-1: never)
    min_top1: float = 0.0  # refuse a command with unknown words whose top-1 is below this

    def known_share(self, instruction: str) -> float:
        """Share of the command's content words (not :data:`STOPWORDS`, not the place a goto
        names) in the training vocabulary or the grammar's own words (numbers, units,
        directions, verbs); 1.0 for no such words."""
        ws = content_words(instruction)
        known = sum(w in self.vocabulary or w in GRAMMAR_WORDS or w.isdigit() for w in ws)
        return 1.0 if not ws else known / len(ws)

    def why(self, probs, instruction: str) -> str | None:
        """The reason to refuse ``instruction`` (with the model's ``probs``), or None."""
        known = self.known_share(instruction)
        if known <= self.max_known:
            return f"only {known:.0%} of its words are known (at most {self.max_known:.0%})"
        top1 = float(np.max(np.asarray(probs, dtype=np.float64)))
        if known < 1.0 and top1 < self.min_top1:
            return f"unknown words and a top-1 probability {top1:.2f} below {self.min_top1:.2f}"
        return None

    def knowing(self, names) -> RejectOption:
        """The same option with the words of ``names`` (the world's places) known too."""
        extra = {w for name in names for w in words(name)}
        return replace(self, vocabulary=self.vocabulary | extra)

    def refuses(self, probs, instruction: str) -> bool:
        """Whether the command is refused."""
        return self.why(probs, instruction) is not None

    @classmethod
    def fit(
        cls,
        train_instructions: Iterable[str],
        val_instructions: Sequence[str],
        val_probs: np.ndarray,
        *,
        max_false_reject: float = 0.01,
    ) -> RejectOption:
        """Thresholds on validation: each the largest grid value refusing at most half of
        ``max_false_reject`` of the validation commands."""
        vocab = frozenset(w for t in train_instructions for w in words(t))
        probe = cls(vocab)
        known = np.array([probe.known_share(t) for t in val_instructions])
        top1 = np.asarray(val_probs, dtype=np.float64).max(axis=1)
        budget = max_false_reject / 2
        max_known = max(g for g in (-1.0, *_GRID_KNOWN) if np.mean(known <= g) <= budget)
        unknown = known < 1.0
        min_top1 = max(g for g in _GRID_TOP1 if np.mean(unknown & (top1 < g)) <= budget)
        return cls(vocab, float(max_known), float(min_top1))

    def rate(self, probs: np.ndarray, instructions: Sequence[str]) -> float:
        """Share of ``instructions`` refused."""
        if not len(instructions):
            return float("nan")
        return float(
            np.mean([self.refuses(p, t) for p, t in zip(probs, instructions, strict=True)])
        )

    def to_dict(self) -> dict:
        """JSON form (``reject.json``)."""
        return {
            "max_known": self.max_known,
            "min_top1": self.min_top1,
            "vocabulary": sorted(self.vocabulary),
        }

    @classmethod
    def from_dict(cls, obj: dict) -> RejectOption:
        """Read the JSON form back."""
        try:
            return cls(
                frozenset(map(str, obj["vocabulary"])),
                float(obj["max_known"]),
                float(obj["min_top1"]),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ArtifactError(f"malformed reject option: {exc}") from None

    def save(self, out_dir: str | Path) -> Path:
        """Write ``reject.json`` into ``out_dir``."""
        path = Path(out_dir) / REJECT_FILE
        write_json(path, self.to_dict())
        return path

    @classmethod
    def load(cls, path: str | Path) -> RejectOption:
        """Read ``reject.json`` (or the folder holding one)."""
        path = Path(path)
        if path.is_dir():
            path = path / REJECT_FILE
        try:
            return cls.from_dict(json.loads(path.read_text(encoding="utf-8")))
        except (OSError, json.JSONDecodeError) as exc:
            raise ArtifactError(f"cannot read reject option {path}: {exc}") from None


def nonsense_commands() -> list[str]:
    """The written nonsense and out-of-domain commands (:data:`NONSENSE_FILE`)."""
    lines = NONSENSE_FILE.read_text(encoding="utf-8").splitlines()
    return [t.strip() for t in lines if t.strip() and not t.startswith("#")]


def reject_report(reject: RejectOption, model, val, test) -> dict:
    """Validation and test false-reject rates and the nonsense rejection rate of ``reject``
    (``val`` / ``test``: scored splits with ``probs`` and ``instructions``)."""
    nonsense = nonsense_commands()
    probs = np.asarray(model.predict_proba(nonsense), dtype=np.float64)
    return {
        "max_known": reject.max_known,
        "min_top1": reject.min_top1,
        "vocabulary_words": len(reject.vocabulary),
        "validation_false_reject": reject.rate(val.probs, val.instructions),
        "test_false_reject": reject.rate(test.probs, test.instructions),
        "test_n": len(test.instructions),
        "nonsense_n": len(nonsense),
        "nonsense_reject": reject.rate(probs, nonsense),
        "nonsense_accepted": [
            t for p, t in zip(probs, nonsense, strict=True) if not reject.refuses(p, t)
        ],
    }


def fit_and_report(model, train_rows, val, test) -> tuple[RejectOption, dict]:
    """The reject option fitted on validation (training rows give the vocabulary) and its report
    (``ask-to-act eval`` writes both); an image-reading model gets no nonsense rate (nonsense
    has no frame)."""
    reject = RejectOption.fit((r["instruction"] for r in train_rows), val.instructions, val.probs)
    if getattr(getattr(model, "model", model), "uses_images", False):
        return reject, {
            "max_known": reject.max_known,
            "min_top1": reject.min_top1,
            "test_false_reject": reject.rate(test.probs, test.instructions),
        }
    return reject, reject_report(reject, model, val, test)
