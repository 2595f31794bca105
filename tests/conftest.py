"""Fixtures shared by every test package: a hand-made corpus in SCOUT's tab-delimited layout."""

from __future__ import annotations

from pathlib import Path

import pytest

DIALOGUE_HEADER = "id\ttime\tstream\ttext\ttu\trel\tant\tcontext\n"
ISCOUT_HEADER = "id\ttime\tstream\ttext\tcontext\tnotes\n"


def _write_tsv(path: Path, header: str, rows) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    body = ["\t".join(f'"{c}"' if i == 3 else c for i, c in enumerate(r)) + "\n" for r in rows]
    path.write_text(header + "".join(body), encoding="utf-8")


@pytest.fixture
def write_trial():
    """``write_trial(root, trial, dialogue, iscout)`` writes one trial's dialogue-structure and
    iSCOUT files under ``root``. Dialogue rows of 7 fields (id, time, stream, text, tu, rel,
    ant; rel = antecedent, ant = relation, as the corpus swaps the header names) get a
    ``context`` column; shorter rows are written as they are, to test malformed input."""

    def write(root: Path, trial: str, dialogue, iscout) -> None:
        rows = [r + ("None",) if len(r) == 7 else r for r in dialogue]
        _write_tsv(root / f"data/dialogue-structure/tab-delimited/{trial}_dialogue-structure.txt",
                   DIALOGUE_HEADER, rows)  # fmt: skip
        _write_tsv(root / f"data/iSCOUT/tab-delimited/{trial}_iscout.txt", ISCOUT_HEADER, iscout)

    return write
