"""What the robot reads from a person and what it says back, in the live loop.

The runner asks at most one question. A person's reply is read whole by the one reply reader
(:func:`asktoact.grounding.reader.read_answer`): every slot value it names, an option picked by
position, a re-command, talk that is no answer, or a call-off ("no", "cancel", "never mind",
"stop": nothing moves, the episode is ``cancelled``). Before it acts on an answered question the robot says what it will do; when it
could not use the reply it says so and what it does instead; when the final action does not
carry the value the person gave (the paper's pruning can only choose among its candidates) it
says that too. A command the reject option refuses gets "I did not understand" and no action.
"""

from __future__ import annotations

import re
from dataclasses import replace

from asktoact.grounding.labels import (
    actions_of,
    canonicalize,
    extract_attributes,
    normalize_text,
    parse_label,
)
from asktoact.grounding.numbers import number_problem
from asktoact.grounding.reader import (  # noqa: F401  (re-exported)
    NEITHER,
    Answer,
    is_yes_no,
    other_part_only,
    read_answer,
)

CANCELLED = "cancelled"
REJECTED = "rejected"
UNANSWERED = "unanswered"
"""Episode statuses beside the executor's (ok | blocked | timeout | unsupported | unresolved):
nothing was executed."""
_ACTION_SLOTS = ("direction", "angle", "distance", "traversal", "target")
"""Slots that name part of a motion: a reply's value for one of them must show in the action."""
NO_ACTION = "cancel command"
"""The final label of an episode that does nothing (it parses as the grammar's cancel)."""


def read_person_answer(question, text: str | None) -> Answer:
    """A person's free-text reply to ``question`` as an :class:`Answer`, read by the one reply
    reader (:func:`asktoact.grounding.reader.read_answer`). Never raises."""
    return read_answer(question, text)


def said_before_acting(question, answer: Answer, final: str, stated: dict | None = None) -> str:
    """What the robot says after the reply, before it acts (or does not), in the robot's voice
    (:mod:`asktoact.episodes.voice`). ``stated``: slot values the command itself gave ("go
    back": direction back); a final action that drops one of them, or a value of the reply, is
    said so, never done silently."""
    from asktoact.episodes import voice

    if answer.cancel:
        return voice.called_off()
    doing = voice.doing(final)
    if answer.text is None or not answer.text.strip():
        return f"I got no answer, so I'll {doing}."
    if answer.value is None and not answer.slots and not has_answer(answer):
        why = f" ({answer.problem})" if answer.problem else ""
        return f"I couldn't use {voice.quote(answer.text)}{why}, so I'll {doing}."
    given = {**(stated or {}), **{s: v for s, v in answer.slots.items() if v}}
    if answer.value is not None and answer.value != NEITHER:  # "neither": no value to apply
        given[question.slot] = answer.value
    attrs = extract_attributes(final)
    missed = [v for s, v in given.items() if s in attrs and attrs[s] != v]
    # a value of the reply that the final action has no place for ("two meters" when asked which
    # way to turn) is said too, never dropped silently
    missed += [
        v
        for s, v in answer.slots.items()
        if v and s in _ACTION_SLOTS and s not in attrs and v not in missed
    ]
    if missed and question.proposed is None:
        return f"I can't use {voice.join([voice.quote(v) for v in missed])} here, so I'll {doing}."
    return f"OK, {voice.plan(final)}"


def has_answer(answer: Answer) -> bool:
    """Whether a reply gives the robot something to act on or to stop on. No reply (end of
    input, a timeout), a blank one or one it cannot read is not an answer: the robot asked
    because it was unsure, so it does not move on its guess (the episode is ``unanswered``)."""
    # a reply that is a whole command of its own ("actually, go to the kitchen") replaces the
    # pending one, though it names no slot value of it
    command = getattr(answer, "status", None) == "command" and bool(getattr(answer, "command", ""))
    return answer.cancel or answer.value is not None or bool(answer.slots) or command


def said_without_answer(answer: Answer) -> str:
    """What the robot says when the reply gave it nothing to act on: that it will not move."""
    from asktoact.episodes import voice

    if answer.text is None or not answer.text.strip():
        return "I got no answer, so I won't move."
    why = f" ({answer.problem})" if answer.problem else ""
    return f"I couldn't use {voice.quote(answer.text)}{why}, so I won't move."


def said_for_other_part(values) -> str:
    """What the robot says when a reply answered another part than the one asked ("two
    meters" to "How far should I turn?"): it cannot use it for that question, and it does not
    move on a guess of the part it asked about."""
    from asktoact.episodes import voice

    return f"I can't use {voice.join([voice.quote(v) for v in values])} for that, so I won't move."


def meaningless(instruction: str) -> bool:
    """A command without a single letter or digit (only punctuation, or only the replacement
    characters of unreadable bytes): there is nothing to ground, so it is refused."""
    return not re.search(r"[^\W_]", instruction.replace("\ufffd", ""))


def rejected_words(instruction: str) -> str:
    """What the robot says to a command it refuses."""
    from asktoact.episodes import voice
    from asktoact.grounding.reader import not_a_command

    kind = not_a_command(instruction)
    if kind is not None:  # talk, not a command: answered as talk
        return voice.not_a_command(instruction, kind)
    return voice.refused(instruction, number_problem(instruction))


def refuses(reject, probs, instruction: str) -> bool:
    """Whether the live loop refuses a command: talk that is no command ("thanks", "what's two
    plus two": grounding.reader.not_a_command), a number it cannot use, or the reject option."""
    from asktoact.grounding.reader import not_a_command

    if number_problem(instruction) is not None or not_a_command(instruction) is not None:
        return True
    return reject is not None and reject.refuses(probs, instruction)


_NOT_PLACES = {"bit", "little", "more", "while", "way", "around", "further", "farther", "there",
               "here", "it", "that", "this", "up", "down", "over", "again", "on", "ahead", "some",
               "few", "next", "other", "behind", "front", "wall", "end",
               # a small amount said as a goto's object ("move slightly", "go back a tad")
               "slightly", "tad", "touch", "smidge", "smidgen", "tiny", "wee", "teeny", "bitty",
               "hair", "notch", "skosh", "nudge", "fraction", "lot"}  # fmt: skip


_LEAD = re.compile(
    r"^(?:(?:over|up|down|on|right|straight|back|get|go|wards|the|a|an|to|"
    r"toward|towards|that|this)\s+)+"
)
"""Words the grammar leaves at the front of a goto target ("drive over to the fridge": "over
to the fridge"; "move towards the piano": "wards the piano")."""


def place_name(target: str) -> str:
    """A goto target without the words of the motion before the name ("over to the fridge" ->
    "fridge"; "up to the sofa" -> "sofa")."""
    t = normalize_text(target)
    return _LEAD.sub("", t).removesuffix(" please").strip()


def unknown_place(instruction: str, top1: str, env, known=None) -> str | None:
    """The command's own label when it starts with a goto to a place this world cannot resolve
    (and the classifier's top-1 goes somewhere else), else None: the episode then ends
    ``unresolved`` with the resolver's reason instead of driving to (or asking about) places
    nobody named. Only the target's own words decide ("drive over to the fridge" names the
    fridge; "go over there", "the room on the left" name no place). ``known``: the grounding
    model's words; a face whose thing the model faces by words it knows ("look toward the
    sofa": the couch) is the model's, one named by a word it never saw ("face the fridge") is
    the world's to refuse."""
    from asktoact.grounding.slot_answers import DIRECTION_WORDS, LENGTH_UNITS
    from asktoact.grounding.targets import parse_target
    from asktoact.sim.landmarks import Unresolved, resolve
    from asktoact.sim.navigation import place_graph

    actions = parse_label(instruction).actions
    if not actions or not _thing_of(actions[0]):  # a goto, or a face towards a thing
        return None
    if any(x.kind in ("unparsed", "cancel") for x in actions):
        return None
    a = actions[0]
    name = place_name(_thing_of(a))
    words = set(re.findall(r"[a-z]+", name))
    if not words or words & (_NOT_PLACES | set(DIRECTION_WORDS) | set(LENGTH_UNITS)):
        return None  # "go forward some", "go over there", "the room on the left": not a name
    if re.search(r"\d", name):
        return None  # "go to 3 feet ahead": a distance, not a name
    a = replace(a, **{"target" if a.kind == "goto" else "landmark": name})
    top = actions_of(top1)
    if a.kind == "face" and top and top[0].kind == "face" and (known is None or words <= known):
        return None  # the model faces a thing it knows by another name ("the sofa": the couch)
    if any(f.kind == a.kind and place_name(_thing_of(f) or "") == name for f in actions_of(top1)):
        return None
    if not isinstance(resolve(place_graph(env), parse_target(a.mode, name), env.pose), Unresolved):
        return None
    return ", ".join(x.canonical() for x in (a, *actions[1:]))  # the rest is not done either


def _thing_of(a) -> str | None:
    """The thing a goto goes to or a face faces (a landmark, not a compass heading)."""
    return a.target if a.kind == "goto" else a.landmark if a.kind == "face" else None


def _named_goto(instruction: str):
    """The command's own first action when it is a goto to (or a face towards) a phrase that
    names something (not "over there", not a distance), with the whole parse; else None."""
    from asktoact.grounding.slot_answers import DIRECTION_WORDS, LENGTH_UNITS

    actions = parse_label(instruction).actions
    if not actions or not _thing_of(actions[0]):
        return None
    if any(x.kind in ("unparsed", "cancel") for x in actions):
        return None
    name = place_name(_thing_of(actions[0]))
    words = set(re.findall(r"[a-z]+", name))
    if not words or words & (_NOT_PLACES | set(DIRECTION_WORDS) | set(LENGTH_UNITS)):
        return None
    if re.search(r"\d", name):
        return None
    field = "target" if actions[0].kind == "goto" else "landmark"
    return replace(actions[0], **{field: name}), actions


_COLOURS = {
    "red": (0.8, 0.1, 0.1), "orange": (1.0, 0.55, 0.0), "yellow": (1.0, 0.9, 0.0),
    "green": (0.2, 0.7, 0.3), "blue": (0.2, 0.3, 0.9), "purple": (0.5, 0.2, 0.7),
    "pink": (1.0, 0.6, 0.7), "brown": (0.5, 0.3, 0.15), "black": (0.05, 0.05, 0.05),
    "white": (0.95, 0.95, 0.95), "gray": (0.5, 0.5, 0.5), "grey": (0.5, 0.5, 0.5),
}  # fmt: skip
"""Colour words and a typical colour of each: a colour a command gives a thing is checked
against the colour the world gives it (its ``rgba``)."""


def _colours_of(rgba) -> set[str]:
    """The colour words a thing of colour ``rgba`` answers to: the nearest and those nearly as
    near."""
    d = {
        w: sum((a - b) ** 2 for a, b in zip(tuple(rgba)[:3], c, strict=True)) ** 0.5
        for w, c in _COLOURS.items()
    }
    best = min(d.values())
    return {w for w, v in d.items() if v <= best + 0.3}


def _world_thing(graph, env, mode: str | None, name: str) -> tuple[str | None, tuple[str, ...]]:
    """(the world's canonical name a target phrase picks out, or None; the words of the phrase
    that none of that thing's names or aliases has: "red chair" -> ("chair", ("red",)))."""
    from asktoact.grounding.targets import parse_target
    from asktoact.sim.landmarks import describe_object, lookup

    phrase = parse_target(mode, name)
    hit = lookup(graph, phrase.spellings)
    if hit is not None:
        return hit[1], ()
    obj = describe_object(graph, env.pose, phrase.obj)
    if obj is None or phrase.obj is None:
        return None, ()
    known = {w.rstrip("s") for n in (obj.name, *obj.aliases) for w in n.split()}
    return obj.name, tuple(w for w in phrase.obj.words if w not in known)


def _miscoloured(graph, env, mode: str | None, name: str) -> bool:
    """Whether a target phrase gives its thing a colour the world's thing does not have ("the
    red chair" where the chair is black)."""
    from asktoact.grounding.targets import parse_target
    from asktoact.sim.landmarks import describe_object

    phrase = parse_target(mode, name)
    said = {w for w in (phrase.obj.words if phrase.obj else ()) if w in _COLOURS}
    obj = describe_object(graph, env.pose, phrase.obj) if said else None
    return obj is not None and not said <= _colours_of(obj.rgba)


def _top_thing(graph, env, top1: str) -> tuple[str | None, str | None]:
    """(the kind, the world thing) of the top-1's first action when it goes to or faces one."""
    acts = actions_of(top1)
    if not acts or not _thing_of(acts[0]):
        return None, None
    return acts[0].kind, _world_thing(graph, env, acts[0].mode, _thing_of(acts[0]))[0]


def unknown_description(instruction: str, top1: str, env) -> str | None:
    """The target phrase of a goto (or face) command that describes something this world does not have,
    though a thing of that kind exists ("go to the red chair": the house's chair is no red
    chair), when the classifier's top-1 does not go to that thing either or the phrase gives it a
    colour the world's thing has not; else None. The robot
    then says it does not know it, and offers what it does know, instead of asking between
    places nobody named."""
    from asktoact.sim.navigation import place_graph

    got = _named_goto(instruction)
    if got is None:
        return None
    a, _ = got
    try:
        graph = place_graph(env)
        thing, unknown = _world_thing(graph, env, a.mode, _thing_of(a))
        if thing is None or not unknown:
            return None
        # a colour the world's thing has not is said so even where the model goes there
        if _top_thing(graph, env, top1)[1] == thing and not _miscoloured(
            graph, env, a.mode, _thing_of(a)
        ):
            return None
    except (AttributeError, TypeError):  # a stand-in env without a place graph
        return None
    return _thing_of(a)


def _named_reading(instruction: str, env):
    """(the command's own label, its first action, the thing it names, the place graph) when
    its goto (or face) names a place or object of this world by one of its names, with no word
    the thing lacks; else None."""
    from asktoact.sim.navigation import place_graph

    got = _named_goto(instruction)
    if got is None:
        return None
    a, actions = got
    try:
        graph = place_graph(env)
        thing, unknown = _world_thing(graph, env, a.mode, _thing_of(a))
    except (AttributeError, TypeError):
        return None
    if thing is None or unknown:
        return None
    return ", ".join(x.canonical() for x in (a, *actions[1:])), a, thing, graph


def face_target(instruction: str, top1: str, env) -> str | None:
    """The command's own label when it only faces a thing (and maybe takes a picture) that
    this world's resolver finds from the robot's pose ("face the door": the nearest doorway),
    and the top-1 faces another or does something else; else None. Facing names its target:
    there is no way, amount or photo left to ask about."""
    from asktoact.grounding.targets import parse_target
    from asktoact.sim.landmarks import Unresolved, resolve
    from asktoact.sim.navigation import place_graph

    actions = parse_label(instruction).actions
    if not actions or actions[0].kind != "face" or not actions[0].landmark:
        return None
    if any(x.kind not in ("face", "photo") for x in actions) or len(actions) > 2:
        return None
    got = _named_goto(instruction)
    if got is None:
        return None
    a, _ = got
    label = ", ".join(x.canonical() for x in (a, *actions[1:]))
    if canonicalize(label) == canonicalize(top1):
        return None
    try:
        where = resolve(place_graph(env), parse_target(None, a.landmark), env.pose)
    except (AttributeError, TypeError):  # a stand-in env without a place graph
        return None
    return None if isinstance(where, Unresolved) else label


def named_target(instruction: str, top1: str, env) -> str | None:
    """The command's own label when its goto (or face) names a place or object of this world by one of
    its names ("go to the chair") and the classifier's top-1 goes somewhere else (a model whose
    labels lack the chair); else None. The robot goes where the person said."""
    reading = _named_reading(instruction, env)
    if reading is None:
        return None
    said, a, thing, graph = reading
    try:
        kind, top = _top_thing(graph, env, top1)
    except (AttributeError, TypeError):
        return None
    if kind is None or (kind, top) == (a.kind, thing):
        return None  # the model reads no place or object, or reads this one as said
    return said


def said_as_read(instruction: str, top1: str, env) -> str | None:
    """The command's own label when it names a place or object of this world by one of its
    names and reads, word for word, as the model's top-1 ("look at the tv" and top-1 ``turn to
    face tv``); else None. The person said exactly what the robot would do, so a question about
    it is not worth asking; a reading that differs from the top-1 in any part (``move to
    kitchen`` against ``move through kitchen``) still leaves the question to the policy."""
    reading = _named_reading(instruction, env)
    if reading is None or canonicalize(reading[0]) != canonicalize(top1):
        return None
    return reading[0]


_MIRROR = {"left": "right", "right": "left"}


def unstated_turn_question(instruction: str, top1: str):
    """The question "Which way should I turn, left or right?" when ``top1`` turns left or right
    and the command gives no way to turn ("rotate 90", "spin thirty degrees"): the two ways end
    as far apart as a turn can, so the model's guess of a part the person did not say is not
    acted on however sure it is. None when the command says the way (a side word, clockwise,
    a heading) or the top-1 is not one turn with a side."""
    from asktoact.grounding.replies import stated_slots
    from asktoact.policy.questions import build_question

    acts = actions_of(top1)
    if len(acts) != 1 or acts[0].kind != "turn" or acts[0].direction not in _MIRROR:
        return None
    said = parse_label(instruction).actions
    if len(said) != 1 or said[0].kind not in ("turn", "unparsed"):
        return None  # a compound or another kind of action: its parts are the model's to read
    if "direction" in stated_slots(instruction) or _SIDE_WORD.search(normalize_text(instruction)):
        return None
    mirror = replace(acts[0], direction=_MIRROR[acts[0].direction]).canonical()
    return build_question("direction", top1, mirror)


_SIDE_WORD = re.compile(
    r"\b(?:left|right|clockwise|counter\s*-?\s*clockwise|anti\s*-?\s*clockwise|north|south|east"
    r"|west|port|starboard|around|back|other\s+way)\b"
)


def cannot_reach(final: str, env) -> bool:
    """Whether ``final`` starts with a goto to a place this world does not have (from the
    robot's pose now): the robot then does not say it will go there (it says, after, that it
    does not know the place)."""
    from asktoact.grounding.targets import parse_target
    from asktoact.sim.landmarks import Unresolved, resolve
    from asktoact.sim.navigation import place_graph

    acts = actions_of(final)
    if not acts or acts[0].kind != "goto" or not acts[0].target:
        return False
    try:
        target = resolve(place_graph(env), parse_target(acts[0].mode, acts[0].target), env.pose)
    except (AttributeError, TypeError):  # a stand-in env without a place graph
        return False
    return isinstance(target, Unresolved)


def world_place_names(env) -> frozenset:
    """The canonical names of the world's rooms, doorways, objects and start places."""
    from asktoact.sim.landmarks import named_places
    from asktoact.sim.navigation import place_graph

    return frozenset(name for _, name in named_places(place_graph(env)).values())
