"""The robot's voice: what it says it will do, and what it did, in one short plain sentence.

Every sentence the robot says about an episode is made here, from the structured action (the
label read through the grammar) and the executor's result (its status, each action's reason
and poses), never from a label's own text: "move into office, send image" is said "I'll go into
the office and take a picture." before, and "I went into the office and took a picture."
after. What happened is said whenever it differs from the plan ("I started to move forward 5
feet but hit a wall after 1.2 m, so I didn't take the picture."; "I don't know a place called
the dragon room, so I didn't move."), and a command it knows it cannot do is never said as
"I will try". The person's own words are quoted with :func:`quote` (cut on a word, with an
ellipsis); no Python value (None, a dict) ever reaches a sentence.

The runner puts these sentences in the episode record's ``said``; the terminal line, the
recording's Dialogue log and its episode index all read them from there, so they cannot differ.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Iterable, Mapping, Sequence

from asktoact.grounding.labels import Action, actions_of, format_number
from asktoact.grounding.phrases import (  # noqa: F401  (re-exported: the voice's words)
    NO_ACTION_KINDS,
    QUOTE_CHARS,
    doing,
    done,
    join,
    place_words,
    plan,
    quote,
    sentence,
    verbs,
)

# ---------------------------------------------------------------- after the execution


def _moved_m(result: Mapping) -> float:
    s, e = result.get("start_pose") or {}, result.get("end_pose") or {}
    try:
        return math.hypot(float(e["x"]) - float(s["x"]), float(e["y"]) - float(s["y"]))
    except (KeyError, TypeError, ValueError):
        return 0.0


def _turned_deg(result: Mapping) -> float:
    s, e = result.get("start_pose") or {}, result.get("end_pose") or {}
    try:
        return abs((float(e["yaw_deg"]) - float(s["yaw_deg"]) + 180.0) % 360.0 - 180.0)
    except (KeyError, TypeError, ValueError):
        return 0.0


def _how_far(a: Action, result: Mapping) -> str:
    """ " after 1.2 m" / " after 40 degrees" / "" (no progress worth saying)."""
    if a.kind in ("turn", "face"):
        deg = _turned_deg(result)
        return f" after {deg:.0f} degrees" if deg >= 1.0 else " before I could turn"
    if a.kind in ("move", "goto"):
        m = _moved_m(result)
        return f" after {m:.1f} m" if m >= 0.05 else " before I could move"
    return ""


def _hit(reason: str) -> str:
    """What stopped a motion, from the controller's "contact with <geom>" (sim/constants.py's
    geom names): "a wall" (``wall:...``), "the shovel" (``object:shovel``), else "something"."""
    from asktoact.sim import constants as C

    m = re.search(r"contact with ([^;]+)", reason or "")
    name = m.group(1).strip() if m else ""
    if name.startswith(C.WALL_PREFIX):
        return "a wall"
    if name.startswith(C.OBJECT_PREFIX):
        return place_words(name[len(C.OBJECT_PREFIX) :])
    return "something"


def _offer(name: str, pool: Sequence[str], k: int = 3) -> list[str]:
    """Up to ``k`` names of ``pool`` to offer instead of ``name``: those sharing a word with it
    first ("dragon room": the rooms), then the closest spellings, then the world's order."""
    said = set(name.split())

    def rank(p: str) -> tuple:
        return (-len(said & set(p.split())), -difflib.SequenceMatcher(None, name, p).ratio())

    shared = sorted((p for p in pool if p != name and said & set(p.split())), key=rank)
    close = difflib.get_close_matches(name, [p for p in pool if p not in shared], k, 0.6)
    rest = [p for p in pool if p != name and p not in shared and p not in close]
    return [*shared, *close, *rest][:k]


def _unknown(
    reason: str,
    places: Mapping[str, Sequence[str]] | None,
    mode: str | None = None,
    facing: bool = False,
) -> tuple[str, str]:
    """("I don't know a room called the dragon room here", "; I can go to the kitchen, ...");
    a place gone into or through is offered rooms, one gone to objects; a thing to face
    (``facing``) is a thing, and things are offered to face ("; I can face the couch, ...")."""
    m = re.search(r"no (.+?) called '([^']+)'", reason or "")
    if m is None:
        return "I don't know where that is", ""
    kind, name = m.group(1), m.group(2)
    kind = "place" if "," in kind or " or " in kind else kind
    if facing and kind == "place":
        kind = "thing"
    if kind in ("place", "object", "thing"):
        kind_of_pool = "room" if mode in ("into", "through") and kind == "place" else "object"
    else:
        kind_of_pool = kind
    pool = _offer(name, (places or {}).get(kind_of_pool) or [])
    verb = "face" if facing else "go to"
    offer = f"; I can {verb} {join([place_words(p) for p in pool], 'or')}" if pool else ""
    article = "an" if kind[0] in "aeiou" else "a"
    return f"I don't know {article} {kind} called {place_words(name)} here", offer


def unknown_thing(
    name: str, places: Mapping[str, Sequence[str]] | None, facing: bool = False
) -> str:
    """What the robot says to a command that describes something the world lacks ("go to the
    red chair" where the chair is no red chair): it does not know it, did not move, and what it
    can go to (or, ``facing``, face) instead (things sharing a word with it first)."""
    unknown, offer = _unknown(f"no object called '{name}'", places, facing=facing)
    return sentence(f"{unknown}, so I didn't move{offer}")


def _failed(a: Action, result: Mapping, places) -> str:
    """Why action ``a`` did not finish, as the clause after "I started to ... but"."""
    status, reason = str(result.get("status", "")), str(result.get("reason") or "")
    if status == "blocked":
        return f"hit {_hit(reason)}{_how_far(a, result)}"
    if status == "timeout":
        return f"ran out of time{_how_far(a, result)}"
    return "could not finish"


def report(
    label: str,
    status: str | None,
    executed: Mapping | None = None,
    places: Mapping[str, Sequence[str]] | None = None,
) -> str:
    """What the robot says after executing ``label``: what it did, and how it ended when that
    differs from the plan. ``executed`` is the execution's record (``ExecResult.to_dict()``:
    per-action status, reason and poses); ``places`` the world's names by kind (room, object,
    ...), offered when a name is unknown."""
    acts = list(actions_of(label))
    if not acts or all(a.kind in NO_ACTION_KINDS for a in acts):
        return "I didn't do anything."
    if status in (None, "ok"):
        note = ""
        results = list((executed or {}).get("actions") or [])
        if any("direction not given" in str(r.get("reason") or "") for r in results):
            note = " (you didn't say which way, so I went left)"
        return sentence(f"I {done(label)}{note}")
    results = list((executed or {}).get("actions") or [])
    k = next((i for i, r in enumerate(results) if r.get("status") != "ok"), len(results))
    first = results[k] if k < len(results) else {"status": status, "reason": ""}
    a = acts[min(k, len(acts) - 1)]
    before = join([verbs(x)[1] for x in acts[:k]])
    rest = [verbs(x)[0] for x in acts[k + 1 :]]
    skipped = f", so I didn't {join(rest)}" if rest else ""
    head = f"I {before}, then " if before else "I "
    reason = str(first.get("reason") or "")
    if first.get("status", status) == "unresolved":
        unknown, offer = _unknown(reason, places, a.mode, facing=a.kind == "face")
        if before:
            return sentence(f"I {before}, but {unknown}{offer}")
        rest_too = f" or {join(rest, 'or')}" if rest else ""  # "... or take a picture"
        return sentence(f"{unknown}, so I didn't move{rest_too}{offer}")
    if first.get("status", status) == "unsupported":
        why = _unsupported(reason)
        return sentence(
            f"{head if before else 'I '}can't {verbs(a)[0]}{why}{skipped}"
            if not before
            else f"{head}couldn't {verbs(a)[0]}{why}{skipped}"
        )
    return sentence(f"{head}started to {verbs(a)[0]} but {_failed(a, first, places)}{skipped}")


def _unsupported(reason: str) -> str:
    m = re.search(r"beyond the limit of ([\d.]+)", reason)
    if m:
        return f": that is more than I can do at once (at most {format_number(float(m.group(1)))})"
    if "render" in reason or "camera" in reason:
        return ": I have no working camera here"
    return ""


# ---------------------------------------------------------------- other episode lines


def refused(instruction: str, problem: str | None = None) -> str:
    """A command it does not act on: "I didn't understand “asdf”, so I didn't move."."""
    why = f" ({problem})" if problem else ""
    if problem:
        return f"I can't use the number in {quote(instruction)}{why}, so I didn't move."
    return f"I didn't understand {quote(instruction)}, so I didn't move."


def not_a_command(instruction: str, kind: str) -> str:
    """Talk that is no command: thanks or a greeting is answered, a question to the robot is
    said to be one it cannot answer; neither moves the robot."""
    if kind == "question":
        return (
            f"I can't answer questions like {quote(instruction)}; I only carry out commands, "
            "so I didn't move."
        )
    said = instruction.lower()
    if re.search(r"\b(?:hello|hi|hey|good\s+(?:morning|afternoon|evening))\b", said):
        reply = "Hello."
    elif re.search(r"\b(?:job|work|done|great|perfect|awesome)\b", said) and not re.search(
        r"\bthank", said
    ):
        reply = "Thank you."
    else:
        reply = "You're welcome."
    return f"{reply} Tell me where to go or how to turn, and I'll do it."


def called_off() -> str:
    """A person called the episode off."""
    return "OK, I won't do anything."


def names_by_kind(named: Iterable[tuple[str, str]]) -> dict[str, list[str]]:
    """{kind: [canonical names]} of ``sim.landmarks.named_places(...).values()``, in order."""
    out: dict[str, list[str]] = {}
    for kind, name in named:
        if name not in out.setdefault(kind, []):
            out[kind].append(name)
    return out
