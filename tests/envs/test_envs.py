"""The Gymnasium environments: registration, Gymnasium's own checker, determinism for a seed,
the dialogue's act/ask/answer/reward semantics, command-time poses, vectorisation."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip(
    "gymnasium", reason="gymnasium is not installed: pip install -e '.[test]' (or '.[rl]')"
)
from gymnasium.utils.env_checker import check_env  # noqa: E402

import asktoact.envs  # noqa: E402,F401 - registers the ids
from asktoact.envs.dialogue import DialogueConfig  # noqa: E402
from asktoact.envs.robot import PRIMITIVES, box_label  # noqa: E402
from asktoact.envs.wrappers import NumericObservation  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")  # the checker's advice


@pytest.fixture(scope="module")
def model():
    """A small TF-IDF model on the embedded training split (seconds, no cache)."""
    from asktoact.grounding.data import load_splits
    from asktoact.grounding.models import make_model

    train = load_splits("embedded")["train"][:600]
    return make_model("tfidf", {"threads": 1, "C": 2.0}).fit(train)  # C=2: converges fast


def dialogue(model, **kw):
    settings = {"classifier": model, "limit": 40, "frame_size": 32, "poses": "start", **kw}
    return gym.make("AskToAct/Dialogue-v0", **settings)


def test_ids_are_registered():
    for env_id in asktoact.envs.ENVS:
        assert env_id in gym.registry


@pytest.mark.parametrize("action_type", ["text", "discrete", "box"])
def test_robot_passes_check_env_and_is_deterministic(action_type):
    env = gym.make(
        "AskToAct/Robot-v0",
        render_mode="rgb_array",
        frame_size=32,
        action_type=action_type,
        pose_noise_m=0.05,
        pose_noise_deg=5.0,
    )
    check_env(env.unwrapped)
    a, _ = env.reset(seed=3)
    b, _ = env.reset(seed=3)
    c, _ = env.reset(seed=4)
    np.testing.assert_array_equal(a["pose"], b["pose"])
    np.testing.assert_array_equal(a["frame"], b["frame"])
    assert not np.array_equal(a["pose"], c["pose"])
    frame = env.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    env.close()


def test_robot_actions_move_the_base():
    env = gym.make("AskToAct/Robot-v0", frame_size=32)
    obs, _ = env.reset(seed=0)
    after, reward, term, trunc, info = env.step("turn left 90 degrees")
    assert (reward, info["status"]) == (0.0, "ok")
    turned = (after["pose"][2] - obs["pose"][2] + 180) % 360 - 180
    assert turned == pytest.approx(90, abs=3)
    _, reward, _, _, info = env.step("dance a little")
    assert reward == -1.0 and info["status"] != "ok"
    assert box_label(90, -0.5) == "turn left 90 degrees, move back 0.5 meters"
    assert box_label(0, 0) == "stop" and "send image" in PRIMITIVES
    env.close()


def test_dialogue_passes_check_env(model):
    env = dialogue(model, render_mode="rgb_array")
    check_env(env.unwrapped)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert env.render().shape == (32, 32, 3)
    env.close()


def test_dialogue_reset_is_deterministic_for_a_seed(model):
    env = dialogue(model)
    first = [env.reset(seed=s)[1]["row"] for s in (1, 2, 3)]
    again = [env.reset(seed=s)[1]["row"] for s in (1, 2, 3)]
    assert first == again and len(set(first)) > 1
    env.close()


def test_dialogue_act_ask_answer_reward(model):
    env = dialogue(model, ask_cost=0.05, limit=400)
    inner = env.unwrapped
    k = inner.config.top_k
    rows = [inner.table.rows[i] for i in range(len(inner.table.rows))]
    # a row whose gold label is a candidate but not the top one: an ask can recover it
    pick = next(i for i, r in enumerate(rows) if r["label"] in inner.table.labels[i][1:])
    obs, info = env.reset(options={"row": pick})
    assert obs["questions"] == 0 and obs["answer"] == "" and info["action_mask"].all()
    gold = info["gold_label"]
    # acting on the gold candidate succeeds; on a wrong one it (normally) does not
    right = info["candidates"].index(gold)
    _, reward, terminated, _, act = env.step(right)
    assert terminated and reward == 1.0 and act["success"] and act["label_correct"]
    # ask every type in turn: the oracle's answer prunes toward the gold label
    recovered = False
    for t in range(len(inner.qtypes)):
        env.reset(options={"row": pick})
        obs, reward, terminated, _, asked = env.step(k + t)
        assert not terminated and reward == pytest.approx(-0.05)
        assert obs["questions"] == 1 and asked["answer_source"] == "oracle"
        assert gold in asked["candidates"]  # the oracle never prunes the gold label away
        assert not asked["action_mask"][k:].any()  # one question (the paper's), then act
        recovered |= asked["candidates"][0] == gold
        _, final, terminated, _, act = env.step(k)  # another ask: acts on candidate 0
        assert terminated and act["forced_act"] and final == float(act["success"])
    assert recovered


def test_dialogue_noisy_and_real_answers(model):
    env = dialogue(model, answers="noisy", epsilon=1.0)
    env.reset(seed=0)
    _, _, _, _, info = env.step(env.unwrapped.config.top_k)
    assert info["answer_source"] == "noisy oracle"
    env.close()
    real = dialogue(model, answers="real", split="validation")
    obs, info = real.reset(seed=0)
    row = real.unwrapped.table.rows[real.unwrapped._i]
    assert row["wizard_asked"] and obs["command"] == row["first_command"]
    _, _, _, _, info = real.step(real.unwrapped.config.top_k)
    assert info["answer_source"] == "commander's reply"
    real.close()


def test_dialogue_command_time_pose_is_reenacted(model):
    from asktoact.grounding.data import load_splits
    from asktoact.grounding.targets import read_label
    from asktoact.sim.env import make_env

    train = load_splits("embedded")["train"]
    env = gym.make("AskToAct/Dialogue-v0", classifier=model, frame_size=0)
    table = env.unwrapped.table
    trial = train[0]["trial"]
    rows = table.trial_rows(trial)
    second = next(i for i, r in enumerate(table.rows) if r["id"] == rows[1]["id"])
    pose, world = table.pose(second)
    sim = make_env(world)
    sim.reset(seed=42)
    sim.execute(read_label(rows[0]["label"]))
    assert pose == pytest.approx(sim.pose, abs=1e-9)
    sim.close()
    env.close()


def test_vector_env_and_numeric_wrapper(model):
    envs = gym.make_vec(
        "AskToAct/Dialogue-v0",
        num_envs=2,
        vectorization_mode="sync",
        classifier=model,
        limit=20,
        frame_size=0,
        poses="start",
    )
    obs, _ = envs.reset(seed=0)
    assert obs["probs"].shape == (2, 5)
    _, rewards, terminated, _, _ = envs.step(np.array([0, 1]))
    assert terminated.all() and set(rewards) <= {0.0, 1.0}
    envs.close()
    flat = NumericObservation(dialogue(model, frame_size=0))
    vec, _ = flat.reset(seed=0)
    assert flat.observation_space.contains(vec) and vec.shape == (5 + 1 + 9 + 2,)


def test_config_validation():
    with pytest.raises(ValueError):
        DialogueConfig(answers="psychic")
    with pytest.raises(ValueError):
        DialogueConfig(top_k=1)
    with pytest.raises(ValueError):
        DialogueConfig(poses="anywhere")


def test_dialogue_outcomes_group_candidates_from_the_episodes_pose(model):
    env = dialogue(model, outcomes=True, limit=25, frame_size=0)
    merged = 0
    for i in range(25):
        _, info = env.reset(options={"row": i})
        out = info["outcomes"]
        assert out["labels"] == info["candidates"] and len(out["group"]) == len(out["labels"])
        if info["gold_label"] in out["labels"]:  # the gold label is in its own outcome
            assert out["gold_group"] == out["group"][out["labels"].index(info["gold_label"])]
        merged += len(set(out["group"])) < len(out["group"])
    assert merged > 0  # some candidates end in one place from the row's pose
    # after an answer prunes the candidates, the outcomes are the remaining candidates'
    env.reset(options={"row": 0})
    _, _, _, _, info = env.step(env.unwrapped.config.top_k)
    assert info["outcomes"]["labels"] == info["candidates"]
    env.close()
