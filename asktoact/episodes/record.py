"""The one episode record: what one command decided and did, in one schema for every file.

Written by the episode runner (``ask-to-act run``, the demo) and by the offline evaluation
(``ask-to-act eval``); read by execution scoring (``eval-exec``), the recording and the reports.
One line of an ``episodes.jsonl`` is :meth:`EpisodeRecord.to_dict`; :func:`read_episodes` reads a
file back, including the two shapes written before this schema existed (see :func:`upgrade`).

Adding a field: give it a default (``None``, or ``field(default_factory=...)``) and append it
to :class:`EpisodeRecord` below. Nothing else changes: :meth:`~EpisodeRecord.to_dict` writes
every field, :meth:`~EpisodeRecord.from_dict` fills what a file lacks with the default, and
older files stay readable. Bump :data:`SCHEMA_VERSION` (and teach :func:`upgrade` the old
shape) only when a field changes meaning or is renamed, never for a new optional one.
"""

from __future__ import annotations

import itertools
from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

from asktoact.errors import ArtifactError, AskToActError
from asktoact.io import iter_jsonl

SCHEMA_VERSION = 1
"""Version of the record's layout, written as ``schema_version`` on every line."""

OMITTED_WHEN_NONE = ("parts",)
"""Optional fields :meth:`EpisodeRecord.to_dict` leaves out when they are None."""

EPISODES_FILE = "episodes.jsonl"
"""The file name every command that writes episode records uses inside its output folder."""


@dataclass
class EpisodeRecord:
    """One episode: command, candidates and signals, the question and answer, the final label,
    and (when it was executed) the execution's status and poses.

    Offline evaluation leaves the execution fields ``None``; a record without a gold label has
    ``correct = None``. Keys a reader does not know are kept in :attr:`extra` and written back.
    """

    id: str
    instruction: str
    final_label: str
    gold_label: str | None = None
    correct: bool | None = None  # final label == gold (canonical); None without a gold label
    top_labels: list[str] = field(default_factory=list)  # top-k, most probable first
    top_probs: list[float] = field(default_factory=list)
    margin: float | None = None  # top-1 minus top-2 probability (policy.signals.margin)
    entropy: float | None = None
    confidence: float | None = None  # the ask policy's confidence; asked iff below tau
    tau: float | None = None
    asked: bool = False
    question: dict | None = None  # policy.questions.Question.to_dict(): type, slot, text, ...
    answer_text: str | None = None  # the reply's words as given
    answer_value: str | None = None  # the slot value the grammar read from them
    answer_slots: dict = field(default_factory=dict)  # every slot value the reply named
    said: list[str] = field(default_factory=list)  # what the robot said back (episodes/dialogue.py)
    index: int | None = None  # position in its run
    protocol: str | None = None  # question protocol: paper | open-target (policy.questions)
    answer_source: str | None = None  # oracle | noisy-oracle | scout (a SCOUT commander) | person
    status: str | None = None  # ok | blocked | timeout | unsupported | unresolved, or nothing
    # executed: cancelled (the person called it off) | rejected (a command not understood)
    start_pose: dict | None = None
    end_pose: dict | None = None
    sim_seconds: float | None = None
    seconds: dict = field(default_factory=dict)  # wall time per stage
    # the words grounded when they differ from what was said: the command with its
    # self-repairs applied ("turn right, I mean left" -> "turn left"); None: the instruction
    grounded_text: str | None = None
    # a parts model's per-part distributions of the command (grounding/parts_view.py: each
    # part's top values per clause, the command's photo and clause count, each head's top
    # classes); None, and not written, for a model without parts
    parts: dict | None = None
    schema_version: int = SCHEMA_VERSION
    extra: dict = field(default_factory=dict, repr=False)  # keys this version does not know

    @property
    def top1(self) -> str:
        """The always-act label: the most probable candidate (the final label without any)."""
        return self.top_labels[0] if self.top_labels else self.final_label

    def to_dict(self) -> dict:
        """The record as plain JSON-ready data (one line of ``episodes.jsonl``)."""
        out = asdict(self)
        extra = out.pop("extra")
        for name in OMITTED_WHEN_NONE:  # a record of a model without parts reads as before
            if out.get(name) is None:
                out.pop(name, None)
        return {**extra, **out}

    @classmethod
    def from_dict(cls, obj: object) -> EpisodeRecord:
        """A record from its dict form, or from an older shape; ArtifactError names the problem."""
        data = upgrade(obj)
        known = {f.name for f in fields(cls) if f.name != "extra"}
        required = [
            f.name for f in fields(cls) if f.default is MISSING and f.default_factory is MISSING
        ]
        missing = [k for k in required if data.get(k) is None]
        if missing:
            raise ArtifactError(f"episode record lacks {', '.join(missing)}")
        extra = {k: v for k, v in data.items() if k not in known}
        return cls(**{k: v for k, v in data.items() if k in known}, extra=extra)

    def _below_tau(self) -> bool:
        """Whether the margin was below the threshold (the policy would have asked)."""
        m, tau = self.margin, self.tau
        return m is not None and tau is not None and tau == tau and m == m and m < tau

    def line(self) -> str:
        """One printed line: command -> asked? question / answer -> action -> status, then what
        the robot said (its ``said``: the same words the recording's Dialogue holds). The
        person's words are quoted and cut on a word with an ellipsis; nothing reads ``None``."""
        from asktoact.episodes.voice import quote

        if self.status == "rejected":
            ask = "refused (not understood)"
        elif self.asked and self.question:
            said = quote(self.answer_text) if self.answer_text else "(no answer)"
            read = ", ".join(v for v in self.answer_slots.values() if v) or self.answer_value
            read = "call-off" if self.status == "cancelled" else read or "nothing usable"
            read = "no usable answer" if self.status == "unanswered" else read
            ask = f"ask: {self.question.get('text')} / {said} -> {read}"
        elif not self.asked and (self.final_label != self.top1 or self._below_tau()):
            ask = "act as said"  # the command itself settled it: a place named, or lacking
        else:
            ask = (
                f"act (margin {_num(self.margin)} >= tau {_num(self.tau)})"
                if self.tau is not None and self.tau == self.tau  # nan: a set policy
                else f"act (margin {_num(self.margin)}; one outcome)"
            )
        tail = f" -> {self.status}" if self.status is not None else ""
        robot = f" | robot: {' '.join(self.said)}" if self.said else ""
        head = f"[{self.index if self.index is not None else self.id}] {quote(self.instruction)}"
        if self.grounded_text:  # a self-repair: what the robot took the person to mean
            head += f" (meant: {quote(self.grounded_text)})"
        return f"{head} -> {ask} -> {self.final_label!r}{tail}{robot}"


def _num(value: float | None) -> str:
    return "?" if value is None else f"{value:.2f}"


# The evaluation's own shape before this schema (``ask-to-act eval`` up to commit 01c329a).
_LEGACY_EVAL = {"gold": "gold_label", "top5": "top_labels", "top5_probs": "top_probs",
                "final": "final_label"}  # fmt: skip


def upgrade(obj: object) -> dict[str, Any]:
    """The current dict form of a record of any known version.

    Known older shapes: the runner's ``EpisodeResult`` (today's field names, no
    ``schema_version``) loads as it is; the evaluation's dict (``gold``/``top5``/``final``,
    the question flattened into ``question_type``/``question``/``slot``, ``answer``) is renamed.
    A newer ``schema_version`` than this code knows is an error, not a guess.
    """
    if not isinstance(obj, dict):
        raise ArtifactError("an episode record must be a JSON object")
    version = obj.get("schema_version")
    if version is not None:
        if not isinstance(version, int) or version > SCHEMA_VERSION or version < 1:
            raise ArtifactError(
                f"episode record schema_version {version!r} is not one this code reads "
                f"(1..{SCHEMA_VERSION}); update ask-to-act or rewrite the file"
            )
        return dict(obj)
    if "final" not in obj and "gold" not in obj:
        return {**obj, "schema_version": SCHEMA_VERSION}  # the runner's EpisodeResult
    return _from_legacy_eval(obj)


def _from_legacy_eval(obj: dict) -> dict[str, Any]:
    data = {_LEGACY_EVAL.get(k, k): v for k, v in obj.items()}
    question = data.pop("question", None)
    qtype, slot = data.pop("question_type", None), data.pop("slot", None)
    if isinstance(question, str) or qtype is not None:
        question = {"type": qtype, "slot": slot, "text": question}
    data["question"] = question
    if "answer" in data:  # the oracle's slot value: the words and the value are the same
        data["answer_text"] = data["answer_value"] = data.pop("answer")
    data.setdefault("instruction", "")
    data["schema_version"] = SCHEMA_VERSION
    return data


def _check(obj: object) -> str | None:
    try:
        EpisodeRecord.from_dict(obj)
    except ArtifactError as exc:
        return str(exc)
    return None


def read_episodes(path: str | Path, limit: int | None = None) -> list[EpisodeRecord]:
    """The records of an ``episodes.jsonl`` (or a folder holding one), first ``limit`` only."""
    path = Path(path)
    if path.is_dir():
        path = path / EPISODES_FILE
    if not path.is_file():
        raise ArtifactError(
            f"episodes file not found: {path} (write one with `ask-to-act eval` or `run`)"
        )
    if limit is not None and limit < 1:
        raise AskToActError(f"the episode limit must be at least 1, got {limit}")
    records = (EpisodeRecord.from_dict(o) for o in iter_jsonl(path, _check))
    out = list(itertools.islice(records, limit))
    if not out:  # scoring nothing would report "0 rows, 0.0%" as if it had worked
        raise ArtifactError(f"{path}: no episode records (the file is empty); nothing to score")
    return out


def write_episodes(path: str | Path, records) -> int:
    """Write records atomically as JSON lines; returns how many."""
    from asktoact.io import write_jsonl

    return write_jsonl(path, (r.to_dict() for r in records))
