"""Label equivalence by execution (issue 22): hand-checked pairs, the cache, and the eval
breakdowns built on it."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from asktoact.evaluation.breakdowns import (
    accuracy_breakdowns,
    execution_equivalence,
    format_breakdowns,
    frequency_bucket,
    is_goto,
)
from asktoact.evaluation.equivalence import ExecutionCache, same_execution

NORTH = {"x": 5.0, "y": 1.5, "yaw_deg": 90.0}  # middle of the training alley, facing north


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    path = tmp_path_factory.mktemp("exec") / "executions.jsonl"
    with ExecutionCache(path=path) as c:
        yield c


@pytest.mark.parametrize(
    ("a", "b", "same"),
    [
        ("turn left 90 degrees", "turn to face west", True),  # facing north
        ("turn right 90 degrees", "turn to face east", True),
        ("turn right 90 degrees", "turn to face west", False),
        ("turn 180 degrees", "turn left 180 degrees", True),
        ("send image", "turn 0 degrees", False),  # same pose, but no photo
        ("move forward 2 feet", "move forward 3 feet", False),  # 0.30 m apart
        ("turn left 90 degrees, send image", "turn to face west, send image", True),
    ],
)
def test_hand_checked_pairs(cache, a, b, same):
    assert cache.same("train", NORTH, a, b) is same


def test_cache_reuses_and_persists(cache):
    before = cache.executed
    assert cache.same("train", NORTH, "turn left 90 degrees", "turn to face west")
    assert cache.executed == before  # both executions were memoised
    with ExecutionCache(path=cache.path) as again:
        assert again.same("train", NORTH, "turn left 90 degrees", "turn to face west")
        assert again.executed == 0  # read back from the file
    assert same_execution("train", NORTH, "turn left 90", "turn left 90 degrees")  # no run


def test_breakdowns_by_frequency_goto_and_execution(cache):
    assert [frequency_bucket(n) for n in (0, 2, 3, 9, 10)] == ["never", "1-2", "3-9", "3-9", "10+"]
    assert is_goto("move into alley room 2, send image") and not is_goto("send image")
    eps = [
        SimpleNamespace(
            id="a",
            gold_label="turn to face west",
            top1="turn left 90 degrees",
            final_label="turn to face west",
        ),
        SimpleNamespace(
            id="b",
            gold_label="move into alley room 2",
            top1="send image",
            final_label="move into alley room 2",
        ),
    ]
    index = {"a": {"world": "train", "pose": NORTH}}  # "b" has no pose: not executed
    equivalent = execution_equivalence(eps, index, cache)
    assert equivalent == {"a": {"always_act": True, "ask_to_act": True}}
    train = ["turn to face west"] * 10 + ["move into alley room 2"]
    b = accuracy_breakdowns(eps, train, equivalent)
    assert b["all"]["always_act"] == 0.0 and b["all"]["ask_to_act"] == 1.0
    assert b["all"]["always_act_exec"] == 1.0 and b["exec_rows"] == 1
    assert b["by_train_frequency"]["10+"]["rows"] == 1
    assert b["by_train_frequency"]["1-2"]["ask_to_act"] == 1.0
    assert b["goto"]["rows"] == 1 and b["goto"]["always_act"] == 0.0
    assert "train never" in format_breakdowns(b)


def test_exchange_execution_scores_a_final_label_by_where_it_leaves_the_robot(cache):
    from asktoact.evaluation.scout_answers import exchange_execution, summarize_exchange_execution

    golds = ["turn left 90 degrees", "send image"]
    base = {"golds": golds, "group": "g1", "top1": "turn right 90 degrees"}
    done = [
        # string-wrong, execution-right: facing north, a left quarter turn faces west
        {**base, "ids": ["1"], "real_final": "turn to face west", "oracle_final": "send image"},
        # the whole exchange, in order, by another wording
        {
            **base,
            "ids": ["2"],
            "group": "g2",
            "real_final": "turn to face west, send image",
            "oracle_final": "turn right 90 degrees",
        },
        {
            **base,
            "ids": ["3"],
            "real_final": "turn left 90 degrees",
            "oracle_final": "x",
        },  # no pose
    ]
    index = {i: {"world": "train", "pose": NORTH} for i in ("1", "2")}
    assert exchange_execution(done, index, cache) == 2
    assert "exec" not in done[2]
    one, two = done[0]["exec"], done[1]["exec"]
    assert one["real_answers"] == {"any": True, "all": False}
    assert one["oracle"] == {"any": True, "all": False} and one["always_act"]["any"] is False
    assert two["real_answers"] == {"any": False, "all": True}
    assert two["oracle"] == {"any": False, "all": False}
    s = summarize_exchange_execution(done, seed=0)
    assert s["n"] == 2 and s["any_clause"]["real_answers"]["estimate"] == 0.5
    assert s["all_clauses"]["real_answers"]["estimate"] == 0.5
    assert s["any_clause"]["always_act"]["estimate"] == 0.0
    assert summarize_exchange_execution([], seed=0) == {"n": 0}
