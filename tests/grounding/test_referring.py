"""Referring expressions for goto targets (issue 22, item 1): candidate features from a
hand-built pose in the real main-trial world (asktoact/sim/referents.py), a ranker that learns
"on your left" from them (asktoact/grounding/referring.py), and the parts model's goto.target
head multiplied with it (trained, saved, loaded)."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from asktoact import situated
from asktoact.errors import ArtifactError
from asktoact.grounding import referring
from asktoact.grounding.models import load_model, make_model
from asktoact.grounding.referring import ReferringRanker, candidate_features
from asktoact.sim.landmarks import bearing
from asktoact.sim.referents import sector, world_for

situated.install()  # the app layer gives the ranker the simulator's places

# In scenes/main.toml the shoe start room (x 0-5, y 0-6) has two doorways: one in its north
# wall to the kitchen hallway (at x = 1.5) and one in its east wall to the tv room (at y = 3).
# From (4, 5) facing northeast the hallway's doorway is on the robot's left and the tv room's
# on its right; turned 180 degrees (facing southwest) the two swap sides.
ROOM = "shoe start room"
NORTHEAST = {"x": 4.0, "y": 5.0, "yaw_deg": 45.0}
SOUTHWEST = {**NORTHEAST, "yaw_deg": -135.0}
DOORS = {"kitchen hallway": (1.5, 6.0), "tv room": (5.0, 3.0)}
CANDIDATES = ["kitchen hallway", "tv room", "kitchen", "office", "dark room", "room"]


def obs(pose: dict) -> dict:
    return {"path": None, "pose": pose, "room": ROOM}


def names(feats) -> set[str]:
    return {name for name, _ in feats}


def test_world_comes_from_the_room_name():
    assert world_for(obs(NORTHEAST)) == "main"
    assert world_for({"pose": NORTHEAST, "room": "alley"}) == "train"
    assert world_for({"pose": NORTHEAST, "room": "no such room"}) is None
    assert candidate_features(CANDIDATES, "go left", {"room": ROOM}) is None  # no pose
    assert candidate_features(CANDIDATES, "go left", None) is None


def test_sides_of_the_doorways_flip_when_the_robot_turns_around():
    assert sector(bearing(NORTHEAST, DOORS["kitchen hallway"])) == "left"
    assert sector(bearing(NORTHEAST, DOORS["tv room"])) == "right"
    ne = dict(zip(CANDIDATES, candidate_features(CANDIDATES, "go", obs(NORTHEAST)), strict=True))
    sw = dict(zip(CANDIDATES, candidate_features(CANDIDATES, "go", obs(SOUTHWEST)), strict=True))
    assert "hallway|hop1|left" in names(ne["kitchen hallway"])
    assert "room|hop1|right" in names(ne["tv room"])
    assert "hallway|hop1|right" in names(sw["kitchen hallway"])
    assert "room|hop1|left" in names(sw["tv room"])
    # the kitchen lies beyond the hallway (two doorways), reached through the same doorway
    assert {"room|hop2", "room|hop2|left"} <= names(ne["kitchen"])
    assert "rel:room" in names(ne["room"])  # "room": a phrase the resolver reads from the pose


def test_the_command_naming_a_place_is_a_feature():
    feats = candidate_features(["tv room", "office"], "go into the tv room", obs(NORTHEAST))
    assert dict(feats[0]).get("named") == 1.0
    assert "named" not in names(feats[1])


def side_rows(n: int, seed: int) -> list[tuple[str, dict, str]]:
    """(command, observation, gold) rows: "the doorway on your left/right" from random poses in
    the shoe start room, gold the room beyond the doorway on that side."""
    rng, out = random.Random(seed), []
    while len(out) < n:
        pose = {"x": rng.uniform(1, 4), "y": rng.uniform(1, 5), "yaw_deg": rng.uniform(-180, 180)}
        sides = {place: sector(bearing(pose, p)) for place, p in DOORS.items()}
        side = rng.choice(["left", "right"])
        hits = [place for place, s in sides.items() if s == side]
        if len(hits) == 1:
            text = rng.choice(["go through the doorway on your {s}", "enter the {s} door"])
            out.append((text.format(s=side), obs(pose), hits[0]))
    return out


@pytest.fixture(scope="module")
def ranker():
    rows = side_rows(160, 0)
    return ReferringRanker().fit(CANDIDATES, *map(list, zip(*rows, strict=True)))


def test_ranker_puts_the_doorway_on_the_named_side_first(ranker):
    text = "go through the doorway on your left"
    lp = ranker.log_probs(CANDIDATES, [text, text], [obs(NORTHEAST), obs(SOUTHWEST)])
    assert CANDIDATES[int(np.argmax(lp[0]))] == "kitchen hallway"
    assert CANDIDATES[int(np.argmax(lp[1]))] == "tv room"
    np.testing.assert_allclose(np.exp(lp).sum(axis=1), 1.0, atol=1e-9)
    held_out = side_rows(60, 1)
    texts, observations, gold = map(list, zip(*held_out, strict=True))
    pred = np.argmax(ranker.log_probs(CANDIDATES, texts, observations), axis=1)
    assert np.mean([CANDIDATES[k] == g for k, g in zip(pred, gold, strict=True)]) > 0.9


def test_ranker_is_uniform_without_a_pose_or_a_place_source(ranker):
    lp = ranker.log_probs(CANDIDATES, ["go left"], [None])
    np.testing.assert_allclose(lp, math.log(1 / len(CANDIDATES)))
    source = referring.place_source()
    try:
        referring._SOURCE.clear()
        referring._WARNED.clear()
        with pytest.warns(RuntimeWarning, match="no place source"):
            assert candidate_features(CANDIDATES, "go left", obs(NORTHEAST)) is None
        lp = ranker.log_probs(CANDIDATES, ["go left"], [obs(NORTHEAST)])
        np.testing.assert_allclose(lp, math.log(1 / len(CANDIDATES)))
    finally:
        referring.set_place_source(source)


def parts_rows(n: int, seed: int) -> list[dict]:
    rows = []
    for i, (text, o, gold) in enumerate(side_rows(n, seed)):
        rows.append(
            {
                "id": f"s{seed}:{i}",
                "instruction": text,
                "label": f"move into {gold}",
                "file_name": f"s/{i}.jpg",
                "frame": o,
            }
        )
    rng = random.Random(seed)
    for i in range(n // 2):  # commands that are not gotos, with and without a pose
        k = rng.choice([1, 2, 3])
        rows.append(
            {
                "id": f"t{seed}:{i}",
                "instruction": f"turn left {45 * k} degrees",
                "label": f"turn left {45 * k} degrees",
                "file_name": f"t/{i}.jpg",
                "frame": obs(NORTHEAST) if i % 2 else None,
            }
        )
    return rows


def test_parts_model_multiplies_its_target_head_and_keeps_it_on_reload(tmp_path):
    clf = make_model("parts").fit(parts_rows(200, 0), parts_rows(60, 1))
    assert clf.config.referring and clf._referring is not None
    text = ["go through the doorway on your left"] * 2
    views = [obs(NORTHEAST), obs(SOUTHWEST)]
    probs = clf.predict_proba(text, images=views)
    top = [clf.classes_[int(k)] for k in np.argmax(probs, axis=1)]
    assert top == ["move into kitchen hallway", "move into tv room"]
    clf.save(tmp_path / "m")
    loaded = load_model(tmp_path / "m")
    assert loaded._referring is not None
    np.testing.assert_allclose(loaded.predict_proba(text, images=views), probs, atol=1e-6)
    off = make_model("parts", {"referring": False}).fit(parts_rows(200, 0), parts_rows(60, 1))
    assert off._referring is None and not off.config.referring
    (tmp_path / "m" / "referring.json").write_text("{broken", encoding="utf-8")
    with pytest.raises(ArtifactError):
        load_model(tmp_path / "m")
