"""The transcript suite: person-style exchanges through the demo's own live loop.

``transcripts.toml`` holds the exchanges (command, the answer a person gives, what must hold);
each runs through :func:`asktoact.episodes.session.open_session` with ``person=True`` (the demo's
model, the live mechanism (``parts``), the reject option) and :class:`ScriptedAnswers`, from the demo's start.
The pass count is printed; every exchange must pass.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from asktoact.episodes.demo import DEMO_START  # noqa: E402
from asktoact.episodes.runner import EpisodeSpec, RunnerConfig, ScriptedAnswers  # noqa: E402
from asktoact.episodes.session import SessionConfig, open_session  # noqa: E402

TRANSCRIPTS = Path(__file__).with_name("transcripts.toml")


def load_exchanges() -> list[dict]:
    """The committed exchanges."""
    return tomllib.loads(TRANSCRIPTS.read_text(encoding="utf-8"))["exchange"]


def check(ex: dict, record) -> list[str]:
    """What an exchange expected that the episode record does not show."""
    problems = []
    question = record.question or {}
    if "ask" in ex:
        asked = question.get("slot") if record.asked else "none"
        if asked != ex["ask"]:
            problems.append(f"asked {asked!r}, expected {ex['ask']!r}")
    if "question_has" in ex and ex["question_has"] not in (question.get("text") or ""):
        problems.append(f"question {question.get('text')!r} lacks {ex['question_has']!r}")
    if "final" in ex and record.final_label != ex["final"]:
        problems.append(f"final {record.final_label!r}, expected {ex['final']!r}")
    if "status" in ex and record.status != ex["status"]:
        problems.append(f"status {record.status!r}, expected {ex['status']!r}")
    if "meant" in ex and record.grounded_text != ex["meant"]:
        problems.append(f"grounded {record.grounded_text!r}, expected {ex['meant']!r}")
    said = " ".join(record.said)
    if "said_has" in ex and ex["said_has"] not in said:
        problems.append(f"robot said {said!r}, lacks {ex['said_has']!r}")
    return problems


def test_exchanges_are_many_and_cover_every_class():
    exchanges = load_exchanges()
    assert len(exchanges) >= 40
    classes = {ex["class"] for ex in exchanges}
    assert {
        "answer-honoured",
        "stated-slot",
        "answer-reading",
        "answer-unusable",
        "cancel",
        "reject",
        "question-wording",
        "place",
        "self-repair",
        "unknown-thing",
        "face-object",
        "compound",
        "said-as-read",
        "unstated-turn",
        "compound-one-vague",
        "not-a-command",
        "full-rotation",
        "face-named",
        "vague-motion",
        "reply-recommand",
        "reply-reask",
        "face-unknown",
    } <= classes


@pytest.mark.slow
def test_transcripts_pass_through_the_demo_runner(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("ASKTOACT_CACHE", os.environ.get("ASKTOACT_CACHE", str(tmp_path)))
    runner, _ = open_session(
        SessionConfig(size="64x48"), ScriptedAnswers(), None, log=lambda m: None, person=True
    )
    runner.config = RunnerConfig(use_frames=False, record_frames=False)  # text model: no frames
    failures, exchanges = [], load_exchanges()
    for i, ex in enumerate(exchanges):
        spec = EpisodeSpec(ex["command"], answer=ex.get("answer"), start=DEMO_START, id=str(i))
        record = runner.run(spec)
        problems = check(ex, record)
        if problems:
            failures.append(
                f"{ex['command']!r} / {ex.get('answer')!r}: {'; '.join(problems)}\n"
                f"    {record.line()}"
            )
    with capsys.disabled():
        print(f"\ntranscripts: {len(exchanges) - len(failures)} / {len(exchanges)} pass")
        for line in failures:
            print("  FAIL " + line)
    assert not failures


@pytest.mark.slow
def test_a_way_never_said_is_asked_first_under_a_priced_policy(tmp_path, monkeypatch):
    # a set or priced policy asks its own question; when that is another part of a turn whose
    # way was never said ("How far should I turn right?"), the answer would turn the model's
    # guessed way unasked, so the way is asked instead (the margin policy's rule, for every one)
    monkeypatch.setenv("ASKTOACT_CACHE", os.environ.get("ASKTOACT_CACHE", str(tmp_path)))
    cfg = SessionConfig(size="64x48", policy="execution-priced")
    runner, _ = open_session(cfg, ScriptedAnswers(), None, log=lambda m: None, person=True)
    runner.config = RunnerConfig(use_frames=False, record_frames=False)
    said = [ex["command"] for ex in load_exchanges() if ex.get("ask") == "direction"]
    said += ["turn a little", "rotate a smidge", "spin a bit", "pivot slightly"]
    wrong = []
    for i, command in enumerate(said):
        record = runner.run(EpisodeSpec(command, answer="left", start=DEMO_START, id=str(i)))
        slot = (record.question or {}).get("slot") if record.asked else None
        turns = record.top_labels and record.top_labels[0].startswith("turn")
        if turns and slot != "direction":
            wrong.append(f"{command!r}: asked {slot!r} ({record.line()})")
    assert len(said) >= 8 and not wrong, wrong
