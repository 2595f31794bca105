"""The places a robot can reach from its pose, as features for ranking goto targets.

Plain data for grounding's referring-expression ranker (``asktoact.grounding.referring``),
which reads the words; this module reads none (no English: the targets arrive read into
:class:`~asktoact.sim.commands.TargetPhrase`, the command's words as a set). For a list of
candidate targets and an observation ``{"pose": {"x", "y", "yaw_deg"}, "room", "world"?}``:

- :func:`world_for` picks the world (``scenes/*.toml``): the observation's ``world``, else the
  world that has a room of its ``room`` name (each room name belongs to one world);
- :class:`WorldIndex` reads each phrase once per world with :func:`~.landmarks.lookup`: a room,
  hallway, doorway, object or start with a point, a relative phrase of a form ("room on
  left"), or absent from this world; candidates that name one place share its features;
- :func:`place_features` gives each distinct place its geometry from the pose (the robot's room
  is the observation's ``room``, else the room it stands in): for a room, how many doorways
  away it is, on which side (ahead / left / right / behind of the heading) and towards which
  compass heading lies the doorway it is reached through, that doorway's distance rank among
  the rooms as far away and its rank on its side (the first doorway on the left); for a
  doorway, whether it is one of the robot's room's and what it leads to, its side and ranks;
  for an object, whether it is in the robot's room, its side and ranks; and the share of its
  own name words the command says.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from asktoact.sim.commands import COMPASS_YAW_DEG, TargetPhrase
from asktoact.sim.constants import SCENES_DIR
from asktoact.sim.landmarks import current_room, lookup
from asktoact.sim.places import PlaceGraph, build_place_graph, is_hallway
from asktoact.sim.world_loader import load_world
from asktoact.sim.world_spec import heading_to, yaw_wrap_deg

GENERIC = frozenset(
    {
        "room",
        "rooms",
        "hallway",
        "hall",
        "door",
        "doorway",
        "the",
        "of",
        "a",
        "to",
        "with",
        "on",
        "and",
        "in",
        "area",
    }
)
"""Words of a place name that do not tell it apart from others of its kind."""
MAX_RANK = 2


def sector(bearing_deg: float) -> str:
    """ahead (within 45 degrees of the heading), left, right or behind."""
    b = yaw_wrap_deg(bearing_deg)
    if abs(b) <= 45.0:
        return "ahead"
    if abs(b) >= 135.0:
        return "behind"
    return "left" if b > 0 else "right"


def heading8(yaw_deg: float) -> str:
    """The nearest of the eight compass headings to a world yaw."""
    return min(COMPASS_YAW_DEG, key=lambda h: abs(yaw_wrap_deg(yaw_deg - COMPASS_YAW_DEG[h])))


def letters(text: str) -> list[str]:
    """The runs of letters a-z in a (lower-case) name, in order."""
    out, cur = [], []
    for ch in text:
        if "a" <= ch <= "z":
            cur.append(ch)
        elif cur:
            out.append("".join(cur))
            cur = []
    if cur:
        out.append("".join(cur))
    return out


# ------------------------------------------------------------------ worlds


@lru_cache(maxsize=8)
def world_graph(name: str) -> PlaceGraph:
    """The place graph of ``scenes/<name>.toml`` (built once per process)."""
    return build_place_graph(load_world(SCENES_DIR / f"{name}.toml"))


@lru_cache(maxsize=1)
def _room_worlds() -> dict[str, str]:
    out: dict[str, str] = {}
    for path in sorted(SCENES_DIR.glob("*.toml")):
        for room in load_world(path).rooms:
            out.setdefault(room.name, path.stem)
    return out


def world_for(obs) -> str | None:
    """The world of an observation (``world`` field, else the one with its ``room``), or None."""
    if not isinstance(obs, dict):
        return None
    world = obs.get("world")
    if isinstance(world, str) and (SCENES_DIR / f"{world}.toml").is_file():
        return world
    room = obs.get("room")
    return _room_worlds().get(room) if isinstance(room, str) else None


def _pose(obs) -> dict | None:
    pose = obs.get("pose") if isinstance(obs, dict) else None
    if not isinstance(pose, dict):
        return None
    try:
        x, y, yaw = float(pose["x"]), float(pose["y"]), float(pose["yaw_deg"])
    except (KeyError, TypeError, ValueError):
        return None
    if not all(math.isfinite(v) for v in (x, y, yaw)):
        return None
    return {"x": x, "y": y, "yaw_deg": yaw}


@dataclass(frozen=True)
class Place:
    """One candidate target read in one world."""

    kind: str  # room | hallway | doorway | object | start | rel | absent
    name: str = ""  # the world's name (rel: the phrase's form)
    point: tuple[float, float] | None = None
    room: str = ""  # the room the point lies in (a doorway: "")
    rooms: tuple[str, ...] = ()  # a doorway's two rooms
    words: frozenset = frozenset()  # its distinctive name words (name and aliases)
    sector: str = ""  # rel: the side the phrase points at


class WorldIndex:
    """Candidates read once in one world, and the room graph for hops and exit doorways."""

    def __init__(self, name: str):
        self.name = name
        self.graph = world_graph(name)
        spec = self.graph.spec
        self.adjacent: dict[str, list] = {r.name: [] for r in spec.rooms}
        for d in spec.doorways:
            if self.graph.traversable(d.name):
                a, b = d.rooms
                self.adjacent[a].append((b, d))
                self.adjacent[b].append((a, d))
        self._places: dict[str, Place] = {}
        self._hops: dict[str, dict[str, int]] = {}
        self._distinct: dict[tuple, tuple] = {}

    def place(self, phrase: TargetPhrase) -> Place:
        """How this world reads a candidate target (cached by its text)."""
        hit = self._places.get(phrase.text)
        if hit is None:
            hit = self._places[phrase.text] = self._read(phrase)
        return hit

    def _read(self, phrase: TargetPhrase) -> Place:
        g, spec = self.graph, self.graph.spec
        found = lookup(g, phrase.spellings or (phrase.text,)) if phrase.text else None
        if found is None:
            if phrase.form in ("unknown-name", "empty", "object"):
                return Place("absent")
            return Place("rel", phrase.form, sector=phrase.sector or "")
        kind, name = found
        if kind == "room":
            room = spec.room(name)
            node = g.nodes.get(f"room:{name}")
            point = (node.x, node.y) if node else room.center
            words = _name_words(room.name, room.aliases)
            return Place("hallway" if is_hallway(room) else "room", name, point, name, (), words)
        if kind == "doorway":
            d = next(d for d in spec.doorways if d.name == name)
            return Place("doorway", name, d.center, "", tuple(d.rooms), _name_words(name, ()))
        if kind == "object":
            o = next(o for o in spec.objects if o.name == name)
            return Place("object", name, (o.x, o.y), o.room, (), _name_words(o.name, o.aliases))
        s = spec.start(name)
        room = spec.room_at(s.x, s.y)
        return Place("start", name, (s.x, s.y), room.name if room else "", (), frozenset())

    def distinct(self, targets: Sequence[TargetPhrase]) -> tuple[list[Place], np.ndarray]:
        """The distinct places ``targets`` read as in this world, and each target's index into
        them (cached per target list: candidates that name one place share its features)."""
        key = tuple(t.text for t in targets)
        hit = self._distinct.get(key)
        if hit is None:
            places: list[Place] = []
            where: dict[Place, int] = {}
            which = [where.setdefault(self.place(t), len(where)) for t in targets]
            places = list(where)
            hit = self._distinct[key] = (places, np.asarray(which, dtype=np.int64))
        return hit

    def hops(self, here: str) -> dict[str, int]:
        """Room -> doorways crossed from ``here`` (breadth first; unreachable rooms absent)."""
        out = self._hops.get(here)
        if out is None:
            out, frontier = {here: 0}, [here]
            while frontier:
                nxt = []
                for r in frontier:
                    for other, _ in self.adjacent.get(r, ()):
                        if other not in out:
                            out[other] = out[r] + 1
                            nxt.append(other)
                frontier = nxt
            self._hops[here] = out
        return out

    def exit_door(self, here: str, room: str, pose: dict):
        """The doorway of ``here`` on a fewest-doorways path to ``room`` nearest the robot."""
        hops = self.hops(here)
        if room not in hops or hops[room] == 0:
            return None
        best = None
        for other, d in self.adjacent.get(here, ()):
            if self.hops(other).get(room, 10**6) == hops[room] - 1:
                dist = math.dist((pose["x"], pose["y"]), d.center)
                if best is None or dist < best[0]:
                    best = (dist, d)
        return best[1] if best else None


def _name_words(name: str, aliases: Sequence[str]) -> frozenset:
    words = {w for n in (name, *aliases) for w in letters(n)}
    return frozenset(w for w in words if w not in GENERIC)


@lru_cache(maxsize=8)
def world_index(name: str) -> WorldIndex:
    """The (cached) :class:`WorldIndex` of a world."""
    return WorldIndex(name)


def robot_room(index: WorldIndex, obs, pose: dict) -> str:
    """The observation's room when the world has it, else the room the pose stands in."""
    room = obs.get("room") if isinstance(obs, dict) else None
    if isinstance(room, str) and room in index.adjacent:
        return room
    return current_room(index.graph, pose).name


# ------------------------------------------------------------------ features


def place_features(phrases: Sequence[TargetPhrase], said: frozenset, obs):
    """(the features (name, value) of each distinct place the candidates name, each
    candidate's index into them) for one command whose words are ``said``, from the pose of
    ``obs``; None when it has no pose or no known world."""
    world, pose = world_for(obs), _pose(obs)
    if world is None or pose is None:
        return None
    index = world_index(world)
    places, which = index.distinct(phrases)
    return _features(index, places, said, obs, pose), which


def _features(index: WorldIndex, places: Sequence[Place], said: frozenset, obs, pose: dict):
    here = robot_room(index, obs, pose)
    hops = index.hops(here)
    rows: list[list[tuple[str, float]]] = []
    ranked: list[tuple[str, float, str, int]] = []  # (group, distance, sector, place)
    for c, p in enumerate(places):
        feats: list[tuple[str, float]] = [(p.kind, 1.0)]
        if p.kind == "rel":
            feats += [(f"rel:{p.name}", 1.0), (f"rel:{p.name}|{p.sector or 'none'}", 1.0)]
        elif p.kind != "absent":
            group, ref = _geometry(index, p, here, hops, pose, feats)
            if ref is not None:
                dist = math.dist((pose["x"], pose["y"]), ref)
                world_yaw = heading_to(pose["x"], pose["y"], *ref)
                sec = sector(world_yaw - pose["yaw_deg"])
                feats += [(f"{group}|{sec}", 1.0), (f"{group}|to:{heading8(world_yaw)}", 1.0)]
                ranked.append((group, dist, sec, c))
            if p.words:
                share = len(p.words & said) / len(p.words)
                if share:
                    feats += [("named", share), (f"named|{p.kind}", share)]
        rows.append(feats)
    _ranks(ranked, rows)
    return rows


def _geometry(index: WorldIndex, p: Place, here: str, hops, pose, feats):
    """Adds the candidate's relation to the robot's room; returns (rank group, the point its
    side and distance are read from)."""
    if p.kind in ("room", "hallway"):
        h = hops.get(p.name)
        if h is None:
            feats.append((f"{p.kind}|unreachable", 1.0))
            return f"{p.kind}|far", p.point
        if h == 0:
            feats.append((f"{p.kind}|here", 1.0))
            return f"{p.kind}|here", None
        hop = min(h, 3)
        feats.append((f"{p.kind}|hop{hop}", 1.0))
        door = index.exit_door(here, p.name, pose)
        point_side = sector(heading_to(pose["x"], pose["y"], *p.point) - pose["yaw_deg"])
        feats.append((f"{p.kind}|hop{hop}|pt:{point_side}", 1.0))
        return f"{p.kind}|hop{hop}", (door.center if door is not None else p.point)
    if p.kind == "doorway":
        mine = "mine" if here in p.rooms else "other"
        feats.append((f"door|{mine}", 1.0))
        if mine == "mine":
            beyond = p.rooms[1] if p.rooms[0] == here else p.rooms[0]
            into = "hallway" if is_hallway(index.graph.spec.room(beyond)) else "room"
            feats.append((f"door|mine|to:{into}", 1.0))
        return f"door|{mine}", p.point
    where = "here" if p.room == here else "near" if hops.get(p.room) == 1 else "far"
    feats.append((f"{p.kind}|{where}", 1.0))
    return f"{p.kind}|{where}", p.point


def _ranks(ranked, rows) -> None:
    """Distance rank within each group, and within each (group, side)."""
    groups: dict = {}
    sides: dict = {}
    for group, _dist, sec, c in sorted(ranked, key=lambda r: r[1]):
        r = groups.setdefault(group, 0)
        groups[group] = r + 1
        s = sides.setdefault((group, sec), 0)
        sides[(group, sec)] = s + 1
        rows[c] += [
            (f"{group}|rank{min(r, MAX_RANK)}", 1.0),
            (f"{group}|{sec}|srank{min(s, 1)}", 1.0),
        ]
