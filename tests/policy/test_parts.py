"""The ``parts`` mechanism: part questions chosen by value, answers applied to the whole label
space, compound commands."""

import numpy as np

from asktoact.grounding.reader import read_answer
from asktoact.policy import AskToAct, ThresholdPolicy
from asktoact.policy.oracle import NO_VALUE, oracle_answer
from asktoact.policy.parts import (
    apply_answer,
    as_question,
    choose_part,
    compose,
    part_question_for,
)

CLASSES = ["move forward 4 feet", "move back 4 feet", "move forward 3 feet", "move back 3 feet",
           "turn left 90 degrees", "turn right 90 degrees", "turn left 45 degrees",
           "move forward 6 feet", "move into kitchen", "move into office",
           "turn left 90 degrees, send image", "send image", "move forward 2 feet"]  # fmt: skip


def _p(**weights):
    p = np.full(len(CLASSES), 1e-4)
    for label, w in weights.items():
        p[CLASSES.index(label.replace("_", " "))] = w
    return p / p.sum()


def test_the_part_worth_most_is_asked_with_options_from_the_whole_distribution():
    # direction splits 0.45/0.45 (worth 0.45); the distance is 4 feet either way (worth ~0)
    p = np.array([0.45, 0.45] + [0.1 / (len(CLASSES) - 2)] * (len(CLASSES) - 2))
    pq = choose_part(p, CLASSES)
    assert (pq.kind, pq.slot) == ("move", "direction") and pq.gain > 0.3
    q = as_question(pq, CLASSES[0])
    assert q.text == "Which way should I move, forward or back?" and q.kind == "move"


def test_a_stated_part_is_never_asked():
    p = np.array([0.45, 0.45] + [0.1 / (len(CLASSES) - 2)] * (len(CLASSES) - 2))
    assert choose_part(p, CLASSES, stated={"direction": "forward"}).slot != "direction"


def test_the_answer_reaches_a_label_outside_the_top_5_and_composes_new_values():
    probs = np.linspace(1.0, 0.1, len(CLASSES))
    q = part_question_for(probs, CLASSES, "distance")
    # 2 feet is the 13th label: out of any top-5, reached by the answer
    assert apply_answer(probs, CLASSES, q, "2 feet") == "move forward 2 feet"
    # 7 feet is no label at all: written into the most probable move
    assert apply_answer(probs, CLASSES, q, "7 feet") == "move forward 7 feet"


def test_every_slot_of_a_reply_is_applied():
    probs = np.linspace(1.0, 0.1, len(CLASSES))
    q = part_question_for(probs, CLASSES, "distance")
    a = read_answer(q, "back, two feet")
    assert apply_answer(probs, CLASSES, q, a.value, a.slots) == "move back 2 feet"


def test_compound_commands_ask_one_clause_and_keep_the_other():
    assert compose("turn left 90 degrees, send image", (("turn", "angle", "30 degrees"),)) == (
        "turn left 30 degrees, send image"
    )
    classes = [
        "turn left 90 degrees, move forward 2 feet",
        "turn right 90 degrees, move forward 2 feet",
        "move forward 2 feet",
    ]
    p = np.array([0.5, 0.4, 0.1])
    q = as_question(choose_part(p, classes), classes[0])
    assert q.kind == "turn" and q.slot == "direction" and q.text.startswith("First, the turn:")
    assert apply_answer(p, classes, q, "right") == classes[1]


def test_the_oracle_answers_the_clause_a_part_question_is_about():
    q = part_question_for(np.ones(len(CLASSES)), CLASSES, "angle")
    assert oracle_answer(q, "move forward 2 feet, turn right 45 degrees") == "45 degrees"
    assert oracle_answer(q, "send image") == NO_VALUE


def test_the_agent_runs_the_parts_mechanism():
    agent = AskToAct(policy=ThresholdPolicy(tau=1.0), mechanism="parts")
    p = _p(move_forward_4_feet=0.4, move_back_4_feet=0.35, turn_left_90_degrees=0.1)
    d = agent.decide(p, CLASSES, "go four feet")
    assert d.asked and d.question.slot == "direction"
    assert agent.resolve(d, "back").final == "move back 4 feet"
    # a re-command is grounded again with the first command, then written in
    again = agent.resolve(
        d, None, rerun=lambda text: _p(turn_left_90_degrees=0.9), command="turn left"
    )
    assert again.final == "turn left 90 degrees" and again.clarified_instruction


TURNS = ["turn right 45 degrees", "turn left 30 degrees", "turn left 45 degrees",
         "turn right 30 degrees", "turn left 20 degrees", "turn right 20 degrees",
         "move forward 3 feet", "move back 3 feet", "move forward 5 feet"]  # fmt: skip


def test_the_way_is_asked_before_the_amount_when_both_are_unknown():
    # the accuracy of either answer is alike, but left for right is a far larger error than
    # 30 for 45 degrees: the execution-error value asks the way
    from asktoact.policy.parts import execution_error

    p = np.array([0.27, 0.14, 0.13, 0.07, 0.12, 0.05, 0.1, 0.07, 0.05])
    pq = choose_part(p, TURNS)
    assert (pq.kind, pq.slot) == ("turn", "direction"), pq
    assert execution_error("turn left 30 degrees", "turn right 30 degrees") > 3 * execution_error(
        "turn left 30 degrees", "turn left 45 degrees"
    )
    # the way stated, the amount is what is left to ask
    assert choose_part(p, TURNS, stated={"direction": "right"}).slot == "angle"


def test_a_move_of_unknown_way_asks_the_way_and_a_known_way_asks_how_far():
    moves = ["move forward 5 feet", "move back 3 feet", "move forward 1 foot", "move back 6 feet"]
    p = np.array([0.35, 0.25, 0.25, 0.15])
    assert choose_part(p, moves).slot == "direction"
    fwd = ["move forward 5 feet", "move forward 1 foot", "move forward 2 meters"]
    assert choose_part(np.array([0.4, 0.35, 0.25]), fwd).slot == "distance"


def test_a_part_of_another_kind_than_the_top_1_is_not_asked_freely():
    # the moves' way splits them, but the robot would turn: it asks about the turn
    p = np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.3, 0.2, 0.2, 0.0]) + 1e-4
    pq = choose_part(p / p.sum(), TURNS)
    assert pq.kind == "turn"


def test_an_answerer_that_says_no_value_is_asked_about_another_kind_a_person_is_not():
    # the turns hold 0.6, the moves 0.4: a person asked the moves' way about a turn cannot
    # say, so the turn's amount is asked; the exact oracle answers "no value" for a turn,
    # which tells the kind, and the moves' way (1.8 m apart) is then worth more
    p = np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.3, 0.2, 0.2, 0.0]) + 1e-4
    p = p / p.sum()
    person = choose_part(p, TURNS)
    oracle = choose_part(p, TURNS, no_value=True)
    assert (person.kind, person.slot) == ("turn", "angle")
    assert (oracle.kind, oracle.slot) == ("move", "direction") and oracle.gain > person.gain
    q = as_question(oracle, TURNS[0])
    assert oracle_answer(q, "turn right 45 degrees") == NO_VALUE
    assert apply_answer(p, TURNS, q, NO_VALUE) == "turn right 45 degrees"
    assert apply_answer(p, TURNS, q, "back") == "move back 3 feet"


def test_the_agent_values_a_question_for_its_answerer_and_never_stores_it(tmp_path):
    from asktoact.policy import load_agent, save_policy

    p = np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.3, 0.2, 0.2, 0.0]) + 1e-4
    p = p / p.sum()
    kinds = {}
    for no_value in (False, True):
        agent = AskToAct(
            policy=ThresholdPolicy(tau=1.0), mechanism="parts", no_value_answers=no_value
        )
        kinds[no_value] = agent.decide(p, TURNS, "turn a bit").question.kind
    assert kinds == {False: "turn", True: "move"}
    save_policy(tmp_path, agent)  # the live loop's agent answers to a person
    assert load_agent(tmp_path).no_value_answers is False
