"""The grammar on the real SCOUT DM->RN label strings (needs the corpus at SCOUT_ROOT)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from asktoact.grounding.labels import canonicalize, parse_label
from asktoact.grounding.scout import read_corpus

ROOT = os.environ.get("SCOUT_ROOT", "")
pytestmark = [
    pytest.mark.corpus,
    pytest.mark.skipif(
        not ROOT or not (Path(ROOT) / "data/dialogue-structure").is_dir(),
        reason="SCOUT corpus not found: set SCOUT_ROOT to the ARL-SCOUT folder",
    ),
]


@pytest.fixture(scope="module")
def corpus_rows():
    rows, _ = read_corpus(ROOT, progress=False)
    return rows


def test_most_corpus_labels_parse_into_structured_actions(corpus_rows):
    structured = sum(parse_label(r["label_raw"]).structured for r in corpus_rows)
    assert structured / len(corpus_rows) >= 0.97


def test_canonical_corpus_labels_are_fixed_points(corpus_rows):
    labels = {r["label"] for r in corpus_rows}
    moved = [lab for lab in labels if canonicalize(lab) != lab]
    assert len(moved) <= 0.01 * len(labels), moved[:10]


def test_frequent_label_kinds_are_structured(corpus_rows):
    for r in corpus_rows:
        raw = r["label_raw"].lower().strip(" ,.")
        if raw in ("photo", "image", "send image"):
            assert r["label"] == "send image"
        if raw.startswith("turn to face ") and raw.split()[-1] in (
            "north",
            "south",
            "east",
            "west",
        ):
            assert parse_label(raw).actions[0].kind == "face"
