"""A parts model in the live runner (issue 22): every command's per-part distributions are in
the episode record and in the Rerun recording (one table per part beside the candidates), read
back with the project's readers; a model without parts writes neither."""

from __future__ import annotations

import json
import os

import pytest

os.environ.setdefault("RERUN_ANALYTICS", "false")
os.environ.setdefault("MUJOCO_GL", "egl")

from asktoact.episodes.record import EpisodeRecord  # noqa: E402
from asktoact.episodes.runner import EpisodeRunner, EpisodeSpec, OracleAnswers  # noqa: E402
from asktoact.grounding.data import load_splits  # noqa: E402
from asktoact.grounding.models import make_model  # noqa: E402
from asktoact.grounding.parts_view import PARTS_SHOWN  # noqa: E402
from asktoact.policy import AskToAct, ThresholdPolicy  # noqa: E402
from asktoact.recording import paths as P  # noqa: E402
from asktoact.recording.config import RecordingConfig  # noqa: E402
from asktoact.recording.readback import episode_records, read_recording  # noqa: E402
from asktoact.recording.recorder import Recorder  # noqa: E402
from asktoact.sim import SimConfig, make_env  # noqa: E402

START = "kitchen hallway"


@pytest.fixture(scope="module")
def parts_model():
    """A small parts model on the embedded data (a few seconds): the runner gives it the
    robot's pose and room."""
    splits = load_splits("embedded")
    cfg = {"threads": 1, "max_iter": 150, "head_max_iter": 60}
    return make_model("parts", cfg).fit(splits["train"][:250], splits["validation"][:60])


@pytest.fixture(scope="module")
def env():
    e = make_env("main", config=SimConfig(width=64, height=48))
    yield e
    e.close()


def _runner(model, env, recorder=None):
    env.reset(seed=0, options={"start": START})
    agent = AskToAct(policy=ThresholdPolicy(0.0), mechanism="prune", k=5)
    return EpisodeRunner(model, agent, env, OracleAnswers(), recorder)


def test_parts_reach_the_record_and_the_recording(parts_model, env, tmp_path):
    path = tmp_path / "parts.rrd"
    specs = [
        EpisodeSpec("go forward 7 feet", "move forward 7 feet"),
        EpisodeSpec("take a photo", "send image"),
    ]
    with Recorder(RecordingConfig(path=str(path))) as rec:
        results = _runner(parts_model, env, rec).run_all(specs)
    move, photo = (r.parts for r in results)
    # the record: each part's top values, per clause, with probabilities
    assert move["source"] == "model" and set(move["clauses"][0]) >= {"kind", "amount", "unit"}
    assert next(iter(move["clauses"][0]["kind"])) == "move"
    assert next(iter(move["clauses"][0]["amount"])) == "7"  # a number the command says
    assert next(iter(photo["command"]["photo"])) == "yes"
    for dist in [*move["clauses"][0].values(), *move["command"].values()]:
        assert 0 < len(dist) <= 3 and all(0.0 <= p <= 1.0 for p in dist.values())
        assert list(dist.values()) == sorted(dist.values(), reverse=True)
    assert "move.amount@0" in move["heads"]
    # written and read back with the record
    again = EpisodeRecord.from_dict(json.loads(json.dumps(results[0].to_dict())))
    assert again.parts == move
    # the recording: one table per part, and all of them, at each episode; the whole record
    data = read_recording(path)
    for part in PARTS_SHOWN:
        rows = data[P.part_entity(part)]
        assert [r["episode"] for r in rows] == [0, 1]
        assert rows[0]["TextDocument:text"][0].startswith(f"**{part}**")
    kind_doc = data[P.part_entity("kind")][0]["TextDocument:text"][0]
    assert "| clause 1 |" in kind_doc and "| move |" in kind_doc
    amount_doc = data[P.part_entity("amount")][0]["TextDocument:text"][0]
    assert "| 7 |" in amount_doc
    overview = data[P.CANDIDATES_PARTS_TABLE][1]["TextDocument:text"][0]
    assert "| photo | command | yes" in overview and "move.amount@0" in overview
    assert [r["parts"] for r in episode_records(path)] == [move, photo]


def test_a_model_without_parts_records_none(env, tmp_path):
    rows = [
        {"id": str(i), "instruction": t, "label": lab, "file_name": "x.jpg"}
        for i, (t, lab) in enumerate(
            [("turn left", "turn left 90 degrees"), ("take a photo", "send image")] * 3
        )
    ]
    model = make_model("tfidf", {"char_ngrams": (0, 0), "max_iter": 100}).fit(rows)
    path = tmp_path / "plain.rrd"
    with Recorder(RecordingConfig(path=str(path))) as rec:
        result = _runner(model, env, rec).run(EpisodeSpec("take a photo", "send image"))
    assert result.parts is None and "parts" not in result.to_dict()
    data = read_recording(path)
    assert not any(e.startswith(P.CANDIDATES_PARTS) for e in data)
    assert "parts" not in episode_records(path)[0]
