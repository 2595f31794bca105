"""The parts model (issue 22): composition, unseen labels from seen parts, the command-time
context, save/load, predict_parts, and a small embedded-data training run."""

from __future__ import annotations

import random

import numpy as np
import pytest

from asktoact.errors import ArtifactError
from asktoact.grounding.data import load_splits
from asktoact.grounding.labels import canonicalize
from asktoact.grounding.models import evaluate, load_model, make_model
from asktoact.grounding.models.parts_features import (
    amount_target,
    amount_value,
    read_numbers,
    relative_turn,
)
from asktoact.grounding.models.parts_universe import head_values, label_universe
from asktoact.grounding.parts import ABSENT, compose_label

NORTH = {"x": 0.0, "y": 0.0, "yaw_deg": 90.0}
TEMPLATES = [
    ("turn left {n} degrees", "turn left {n} degrees", (45, 90, 135)),
    ("rotate right {n}", "turn right {n} degrees", (30, 90)),
    ("go forward {n} feet", "move forward {n} feet", (1, 2, 3, 5)),
    ("back up {n} feet", "move back {n} feet", (1, 2)),
    ("take a photo", "send image", (0,)),
    ("go into the kitchen", "move into kitchen", (0,)),
    ("head to the office", "move to office", (0,)),
]


def make_rows(n: int, seed: int, prefix: str, shift: int = 0, templates=TEMPLATES) -> list[dict]:
    """Hand-made rows in the schema of grounding/data.py; ``shift`` adds to every amount (a
    validation split whose amounts training never had, as the corpus' has)."""
    rng = random.Random(seed)
    rows = []
    for i in range(n):
        text, label, amounts = rng.choice(templates)
        a = rng.choice(amounts) + (shift if amounts != (0,) else 0)
        rows.append(
            {
                "id": f"{prefix}:{i}",
                "instruction": text.format(n=a) + rng.choice(["", " please", " robot"]),
                "label": label.format(n=a),
                "file_name": f"{prefix}/frame{i:03d}.jpg",
            }
        )
    return rows


@pytest.fixture(scope="module")
def fitted():
    return make_model("parts", {"context": False}).fit(
        make_rows(300, 0, "tr"), make_rows(30, 1, "va") + make_rows(30, 2, "vb", shift=10)
    )


def test_compose_label_is_canonical():
    turn = {"kind": "turn", "direction": "left", "amount": "135"}
    assert compose_label([turn]) == "turn left 135 degrees"
    move = {"kind": "move", "direction": "forward", "amount": "7", "unit": "feet"}
    assert compose_label([move], photo=True) == "move forward 7 feet, send image"
    goto = {"kind": "goto", "mode": "to", "target": "blue barrel"}
    assert compose_label([goto], photo=True) == "move to blue barrel, send image"
    assert compose_label([{"kind": "turn", "direction": ABSENT, "amount": "180"}]) == (
        "turn 180 degrees"
    )
    assert compose_label([{"kind": "turn", "direction": "left"}]) is None  # no amount
    for label in ("turn to face west", "move into kitchen, turn right 90 degrees, send image"):
        clauses = [head_values(label)]  # every label parses into heads
        assert clauses
        assert canonicalize(label) == label


def test_universe_holds_unseen_products():
    universe = label_universe(["turn left 135 degrees", "turn right 90 degrees", "move to office"])
    assert universe[:3] == sorted(
        ["turn left 135 degrees", "turn right 90 degrees", "move to office"]
    )
    for unseen in ("turn right 135 degrees", "move forward 7 feet", "move into office, send image"):
        assert unseen in universe
    assert len(set(universe)) == len(universe)


def test_numbers_and_relative_turns():
    assert read_numbers("go forward seven feet then turn one eighty") == [7.0, 180.0]
    assert relative_turn("pivot to northwest", NORTH) == ("left", "45")
    assert relative_turn("then turn southeast", {**NORTH, "yaw_deg": 180.0}) == ("left", "135")
    assert relative_turn("face south", NORTH) == (None, "180")
    assert relative_turn("face south", None) is None
    assert amount_target("7", [7.0], None) == "#0"
    assert amount_target("45", [], ("left", "45")) == "@rel"
    assert amount_target("90", [], None) == "=90"
    assert amount_value("#1", [3.0, 12.0], None) == "12"
    assert amount_value("#1", [3.0], None) is None


def test_learns_and_composes_unseen_labels(fitted):
    probs = fitted.predict_proba(["turn left 90 degrees", "take a photo", "go into the kitchen"])
    assert probs.shape == (3, len(fitted.classes_))
    np.testing.assert_allclose(probs.sum(axis=1), 1.0, atol=1e-9)
    top = [fitted.classes_[int(i)] for i in np.argmax(probs, axis=1)]
    assert top == ["turn left 90 degrees", "send image", "move into kitchen"]
    train_labels = {r["label"] for r in make_rows(300, 0, "tr")}
    # an unseen angle with a seen direction, and an unseen distance: composed, never trained
    for text, label in (
        ("rotate right 135", "turn right 135 degrees"),
        ("go forward 7 feet", "move forward 7 feet"),
    ):
        assert label not in train_labels
        assert fitted.top_k(text, 1)[0][0] == label, fitted.top_k(text, 3)


def test_predict_parts_shape(fitted):
    preds = fitted.predict_parts(["go forward 7 feet", "take a photo"])
    assert len(preds) == 2
    assert preds[0].source == "model"
    assert preds[0].best("kind")[0] == "move"
    assert preds[0].best("amount")[0] == "7"
    assert preds[1].best("photo")[0] == "yes"
    assert "move.amount@0" in preds[0].extra["heads"]
    for dist in preds[0].clauses[0].values():
        assert abs(sum(dist.values()) - 1.0) < 1e-6


def test_save_load_round_trip_and_corruption(fitted, tmp_path):
    fitted.save(tmp_path / "m")
    loaded = load_model(tmp_path / "m")
    assert loaded.classes_ == fitted.classes_
    texts = ["rotate right 135", "go into the kitchen please"]
    np.testing.assert_allclose(loaded.predict_proba(texts), fitted.predict_proba(texts), atol=1e-6)
    weights = tmp_path / "m" / "weights.safetensors"
    data = bytearray(weights.read_bytes())
    data[-5] ^= 0xFF
    weights.write_bytes(bytes(data))
    with pytest.raises(ArtifactError, match="checksum"):
        load_model(tmp_path / "m")


def test_context_changes_the_turn_a_heading_means():
    """With the command-time heading, "turn to northwest" is the relative turn the wizard wrote."""
    rng = random.Random(3)
    rows = []
    for i in range(240):
        yaw = rng.choice([0.0, 90.0, 180.0, -90.0])
        target = rng.choice(["northwest", "northeast", "southwest", "southeast"])
        rel = relative_turn(f"turn to {target}", {"yaw_deg": yaw})
        label = canonicalize(f"turn {rel[0]} {rel[1]} degrees")
        rows.append(
            {
                "id": f"c:{i}",
                "instruction": f"turn to {target}",
                "label": label,
                "file_name": f"c/{i}.jpg",
                "frame": {"path": None, "pose": {"x": 0, "y": 0, "yaw_deg": yaw}, "room": None},
            }
        )
    clf = make_model("parts").fit(rows[:200], rows[200:])
    obs = [{"path": None, "pose": NORTH, "room": None}]
    probs = clf.predict_proba(["turn to northwest"], images=obs)
    assert clf.classes_[int(np.argmax(probs[0]))] == "turn left 45 degrees"
    east = [{"path": None, "pose": {**NORTH, "yaw_deg": 0.0}, "room": None}]
    probs = clf.predict_proba(["turn to northwest"], images=east)
    assert clf.classes_[int(np.argmax(probs[0]))] == "turn left 135 degrees"


@pytest.mark.slow
def test_learns_on_embedded_data():
    splits = load_splits("embedded")
    clf = make_model("parts", {"context": False}).fit(splits["train"], splits["validation"])
    assert evaluate(clf, splits["test"])["accuracy"] > 0.8


@pytest.mark.slow
def test_learns_on_embedded_data_with_the_referring_ranker():
    """The default model (context and the goto-target ranker on) trains on the embedded data,
    whose rows carry no command-time pose: the ranker then has nothing to rank and the model
    is as good as without it."""
    splits = load_splits("embedded")
    clf = make_model("parts").fit(splits["train"], splits["validation"])
    assert clf.config.referring and clf._referring is not None
    assert evaluate(clf, splits["test"])["accuracy"] > 0.8


def test_reads_the_pose_only_with_context():
    """A parts model with context asks the runner and offline scoring for observations (the
    command-time pose and room); without, it is a text model."""
    from asktoact.grounding.observations import needs_observations

    assert needs_observations(make_model("parts"))
    assert not needs_observations(make_model("parts", {"context": False}))
    with pytest.raises(ValueError):
        make_model("parts", {"head_max_iter": 0})
