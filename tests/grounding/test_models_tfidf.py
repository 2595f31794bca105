"""TF-IDF + logistic regression: the classifier interface, save/load without pickle, augmentation,
and the train / predict command line, on small hand-made rows."""

from __future__ import annotations

import json
import random

import numpy as np
import pytest

from asktoact.cli.main import main
from asktoact.errors import ArtifactError
from asktoact.grounding.data import write_splits
from asktoact.grounding.labels import CLARIFICATION_PREFIX, extract_attributes
from asktoact.grounding.models import MODELS, augment_rows, load_model, make_model
from asktoact.grounding.models.tfidf import TfidfConfig

TEMPLATES = [
    ("turn left", "turn left 90 degrees"),
    ("turn right", "turn right 90 degrees"),
    ("go forward two feet", "move forward 2 feet"),
    ("take a photo", "send image"),
    ("go into the kitchen", "move into kitchen"),
]


def make_rows(n: int, seed: int, prefix: str) -> list[dict]:
    """Hand-made rows in the schema of grounding/data.py."""
    rng = random.Random(seed)
    rows = []
    for i in range(n):
        text, label = rng.choice(TEMPLATES)
        rows.append(
            {
                "id": f"{prefix}{i}",
                "instruction": text + rng.choice(["", " please", " now", " robot"]),
                "label": label,
                "file_name": "t/frame001.jpg",
            }
        )
    return rows


@pytest.fixture()
def fitted():
    return make_model("tfidf").fit(make_rows(80, 0, "tr"))


def test_registry_and_interface(fitted):
    assert set(MODELS) == {"tfidf", "transformer", "tfidf_image", "fusion", "parts"}
    assert fitted.classes_ == sorted(label for _, label in TEMPLATES)
    probs = fitted.predict_proba(["turn left please", "snap a photo", "zzz"])
    assert probs.shape == (3, len(TEMPLATES))
    np.testing.assert_allclose(probs.sum(axis=1), 1.0, atol=1e-9)
    assert fitted.classes_[int(np.argmax(probs[0]))] == "turn left 90 degrees"
    assert fitted.classes_[int(np.argmax(probs[1]))] == "send image"


def test_save_load_roundtrip_has_no_pickle(fitted, tmp_path):
    fitted.save(tmp_path / "m")
    names = sorted(p.name for p in (tmp_path / "m").iterdir())
    assert names == ["model.json", "vocab.json", "weights.safetensors"]
    assert json.loads((tmp_path / "m" / "model.json").read_text())["kind"] == "tfidf"
    again = load_model(tmp_path / "m")
    texts = ["turn right now", "go to the kitchen", "two feet forward"]
    np.testing.assert_allclose(again.predict_proba(texts), fitted.predict_proba(texts), atol=1e-12)
    assert again.classes_ == fitted.classes_


@pytest.mark.parametrize("damage", ["missing", "manifest", "weights", "kind"])
def test_corrupt_model_folder_is_an_artifact_error(fitted, tmp_path, damage):
    folder = tmp_path / "m"
    fitted.save(folder)
    if damage == "missing":
        (folder / "model.json").unlink()
    elif damage == "manifest":
        (folder / "model.json").write_text("{not json")
    elif damage == "weights":
        (folder / "weights.safetensors").write_bytes(b"\x00garbage")
    else:
        manifest = json.loads((folder / "model.json").read_text())
        (folder / "model.json").write_text(json.dumps(dict(manifest, kind="nope")))
    with pytest.raises(ArtifactError):
        load_model(folder)


def test_augmentation_appends_one_gold_attribute_only_to_some_rows():
    rows = make_rows(400, 1, "tr")
    out = augment_rows(rows, 0.55, seed=7)
    assert [r["id"] for r in out] == [r["id"] for r in rows]
    augmented = [
        (r, o) for r, o in zip(rows, out, strict=True) if o["instruction"] != r["instruction"]
    ]
    assert 0.45 < len(augmented) / len(rows) < 0.65
    for row, new in augmented:
        head, tail = new["instruction"].split(f" {CLARIFICATION_PREFIX} ")
        assert head == row["instruction"]
        slot, value = tail.split(" = ")
        assert extract_attributes(row["label"])[slot] == value
        assert row["label"] not in tail
    assert augment_rows(rows, 0.55, seed=7) == out  # deterministic for a seed
    assert augment_rows(rows, 0.55, seed=8) != out
    assert all("clarification" not in r for r in augment_rows(rows, 0.0, seed=7))
    with pytest.raises(ValueError):
        augment_rows(rows, 1.5, seed=7)


def test_config_validation():
    with pytest.raises(ValueError):
        TfidfConfig(C=0)
    with pytest.raises(ValueError):
        TfidfConfig(word_ngrams=(0, 0), char_ngrams=(0, 0))
    with pytest.raises(ValueError):
        make_model("tfidf", {"nonsense": 1})


def test_train_and_predict_cli(tmp_path, capsys):
    data = tmp_path / "data"
    splits = {"train": make_rows(80, 2, "tr"), "validation": make_rows(20, 3, "va")}
    splits["test"] = make_rows(20, 4, "te")
    write_splits(data, splits, {})
    out = tmp_path / "model"
    assert main(["train", "--model", "tfidf", "--data", str(data), "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    for key in ("val_accuracy", "val_top5", "test_accuracy", "test_top5", "train_seconds"):
        assert key in metrics
    assert metrics["settings"]["clar_aug"] == 0.55 and metrics["settings"]["seed"] == 42
    assert metrics["val_top5"] >= metrics["val_accuracy"] > 0.5
    capsys.readouterr()
    assert main(["predict", "--model", str(out), "turn", "left", "please"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 6 and lines[-1].startswith("margin")
    assert lines[0].split("  ", 1)[1] == "turn left 90 degrees"
    probs = [float(line.split()[0]) for line in lines[:5]]
    assert probs == sorted(probs, reverse=True)
    assert float(lines[-1].split()[1]) == pytest.approx(probs[0] - probs[1], abs=2e-4)


def test_cli_errors_are_messages(tmp_path, capsys):
    assert main(["predict", "--model", str(tmp_path / "none"), "hi"]) == 2
    assert "error:" in capsys.readouterr().err
    assert main(["train", "--model", "tfidf", "--data", str(tmp_path), "--out", "x"]) == 2


@pytest.mark.parametrize("sublinear", [True, False])
@pytest.mark.parametrize("analyzer", ["word", "char_wb"])
def test_fast_transform_equals_scikit_learn_transform(sublinear, analyzer):
    """tfidf_transform (the one-command fast path) gives the vectorizer's own transform."""
    from sklearn.feature_extraction.text import TfidfVectorizer

    from asktoact.grounding.models.tfidf import tfidf_transform

    train = [text for text, _ in TEMPLATES] + ["turn left ninety degrees", "go go go forward"]
    kwargs = {"ngram_range": (1, 2) if analyzer == "word" else (2, 4)}
    vec = TfidfVectorizer(analyzer=analyzer, sublinear_tf=sublinear, **kwargs).fit(train)
    texts = ["", "zzz unknown words", "turn left turn left turn left", "Go Forward two FEET", "x"]
    fast, slow = tfidf_transform(vec, texts), vec.transform(texts)
    assert fast.shape == slow.shape and fast.dtype == slow.dtype
    assert abs(fast - slow).max() < 1e-12
    norms = np.asarray(fast.multiply(fast).sum(axis=1)).ravel()
    assert np.allclose(norms[np.diff(fast.indptr) > 0], 1.0) and norms[0] == 0.0
