"""A parse-regression dump of the command and reply reader, to diff before and after a change:

    python scripts/reader_regression.py > /tmp/reader_before.txt
    SCOUT_ROOT=/path/to/ARL-SCOUT python scripts/reader_regression.py > /tmp/reader_after.txt
    diff /tmp/reader_before.txt /tmp/reader_after.txt

One line per command (the embedded data's commands, and with ``SCOUT_ROOT`` set the SCOUT
corpus's: every row's instruction and first command): what the live loop reads of it (the
words it grounds, whether it is talk, the grammar's action kinds and canonical label, the slots
the words state). One line per reply (a row's commander answer to the wizard's question, typed
by :func:`~asktoact.evaluation.scout_answers.wizard_question_type`): the reader's status, value,
slots and re-command. Lines are sorted and unique, so the dump does not depend on row order.
The output holds corpus text: write it outside the repository, never commit it.
"""

from __future__ import annotations

import os
import sys

from asktoact.evaluation.scout_answers import wizard_question_type
from asktoact.grounding.embedded import build_embedded
from asktoact.grounding.labels import parse_label
from asktoact.grounding.reader import command_text, not_a_command, read_answer
from asktoact.grounding.replies import stated_slots
from asktoact.policy.questions import QUESTION_TYPES, Question


def _slots(d: dict) -> str:
    return ",".join(f"{k}={v}" for k, v in sorted(d.items())) or "-"


def command_line(source: str, text: str) -> str:
    """What the reader and the grammar extract from one command."""
    meant = command_text(text)
    parsed = parse_label(meant)
    kinds = "+".join(a.kind for a in parsed.actions)
    return (
        f"cmd\t{source}\t{text}\tmeant={meant if meant != text else '='}"
        f"\ttalk={not_a_command(text) or '-'}\tkinds={kinds}\tlabel={parsed.canonical}"
        f"\tstated={_slots(stated_slots(meant))}"
    )


def reply_line(source: str, question_text: str, reply: str) -> str:
    """What the reply reader extracts from one reply to a wizard's question."""
    qtype = wizard_question_type(question_text) or "confirmation"
    slot = QUESTION_TYPES.get(qtype, "confirmation")
    question = Question(qtype, slot, question_text)
    a = read_answer(question, reply)
    return (
        f"reply\t{source}\t{slot}\t{question_text}\t{reply}\tstatus={a.status}"
        f"\tvalue={a.value}\tslots={_slots(a.slots)}\tcommand={a.command or '-'}"
    )


def rows_lines(source: str, rows) -> set[str]:
    out: set[str] = set()
    for r in rows:
        for key in ("instruction", "first_command"):
            if r.get(key):
                out.add(command_line(source, r[key]))
        if r.get("commander_answer") and r.get("wizard_question"):
            out.add(reply_line(source, r["wizard_question"], r["commander_answer"]))
    return out


def main() -> None:
    lines = rows_lines("embedded", [r for rows in build_embedded().values() for r in rows])
    root = os.environ.get("SCOUT_ROOT")
    if root:
        from asktoact.grounding.scout import read_corpus

        rows, _ = read_corpus(root, progress=False)
        lines |= rows_lines("scout", rows)
    out = sys.stdout
    for line in sorted(lines):
        out.write(line.replace("\n", " ") + "\n")


if __name__ == "__main__":
    main()
