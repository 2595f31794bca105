"""Referring expressions for goto targets, ranked against the places the robot can reach.

The wizard wrote the place the robot would reach from where it stood, not the commander's
words: "go through the doorway on your left" -> ``move into office hallway``. A text classifier
over targets cannot learn that in general; this module ranks every goto target the model knows
against the robot's command-time pose in its world:

- :func:`world_for` picks the world (``scenes/*.toml``) of an observation: its ``world`` field,
  else the world that has a room of the observation's ``room`` name (each room name belongs to
  one world), else none (then every candidate scores the same and nothing changes).
- :class:`WorldIndex` reads each candidate target once per world with the grammar
  (:func:`~asktoact.grounding.targets.parse_target`) and the world's names
  (:func:`~asktoact.sim.landmarks.lookup`): a room, hallway, doorway, object or start with a
  point, or a relative phrase of a form ("room on left", "front wall ahead"), or absent from
  this world.
- :func:`candidate_features` gives each candidate its geometry from the pose (the robot's room
  is the observation's ``room``, else the room it stands in): for a room, how many doorways
  away it is, on which side (ahead / left / right / behind, from the robot's heading) lies the
  doorway it is reached through, that doorway's distance rank among the rooms as far away, and
  its rank on its side (first doorway on the left); for a doorway, whether it is one of the
  robot's room's, its side, rank and side rank; for an object, whether it is in the robot's
  room, its side and ranks; and whether the command says the candidate's own name words.
- :class:`ReferringRanker` scores a candidate by the bilinear form ``g(c)^T W s(x) + b_c`` of
  those features ``g(c)`` and the command's words ``s(x)`` (with a constant word, so every
  feature also has a weight alone): a conditional logit over the candidates, fitted by L-BFGS on
  the training rows whose first clause is a goto, which gives ``log p(target | command, pose)``.

The parts model (``PartsConfig.referring``) multiplies its ``goto.target@0`` head with this
distribution (the two weights chosen on validation). Live, the runner hands a ``uses_pose``
model ``{"pose": env.pose, "room": env.room()}``, so the same resolution runs from the robot's
current pose.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.sparse as sp
from scipy.optimize import minimize

from asktoact.grounding.labels import normalize_text
from asktoact.grounding.models.parts_features import heading8
from asktoact.grounding.targets import parse_target
from asktoact.sim.constants import SCENES_DIR
from asktoact.sim.landmarks import current_room, lookup
from asktoact.sim.places import PlaceGraph, build_place_graph, is_hallway
from asktoact.sim.world_loader import load_world
from asktoact.sim.world_spec import heading_to, yaw_wrap_deg

ALWAYS = "<always>"
"""The constant word: a feature crossed with it is the feature's weight alone."""
GENERIC = frozenset({"room", "rooms", "hallway", "hall", "door", "doorway", "the", "of", "a",
                     "to", "with", "on", "-", "and", "in", "area"})  # fmt: skip
"""Words of a place name that do not tell it apart from others of its kind."""
_WORD = re.compile(r"[a-z]+")
MAX_RANK = 2
SPATIAL = frozenset({
    "left", "right", "ahead", "front", "straight", "forward", "behind", "back", "backwards",
    "around", "closest", "nearest", "near", "close", "first", "second", "third", "next", "other",
    "far", "farthest", "furthest", "last", "end", "opposite", "across", "side", "through",
    "into", "enter", "exit", "leave", "out", "in", "door", "doorway", "doors", "entrance",
    "opening", "room", "hallway", "hall", "corridor", "alley", "object", "thing", "that", "this",
    "there", "where", "came", "start", "starting", "previous", "original", "yellow", "orange",
    "red", "blue", "green", "black", "white", "north", "south", "east", "west", "northeast",
    "northwest", "southeast", "southwest", "up", "down",
})  # fmt: skip
"""The words the ranker crosses with the geometry (words that point, not names: a name is
read by the ``named`` feature and by the target head)."""


def sector(bearing_deg: float) -> str:
    """ahead (within 45 degrees of the heading), left, right or behind."""
    b = yaw_wrap_deg(bearing_deg)
    if abs(b) <= 45.0:
        return "ahead"
    if abs(b) >= 135.0:
        return "behind"
    return "left" if b > 0 else "right"


def command_words(text: str) -> list[str]:
    """The distinct words of a command (clarification answers included), sorted."""
    return sorted(set(_WORD.findall(normalize_text(str(text)))))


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

    def place(self, target: str) -> Place:
        """How this world reads a candidate target (cached)."""
        hit = self._places.get(target)
        if hit is None:
            hit = self._places[target] = self._read(target)
        return hit

    def _read(self, target: str) -> Place:
        g, spec = self.graph, self.graph.spec
        phrase = parse_target("to", target)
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

    def distinct(self, targets: Sequence[str]) -> tuple[list[Place], np.ndarray]:
        """The distinct places ``targets`` read as in this world, and each target's index into
        them (cached per target list: candidates that name one place share its features)."""
        key = tuple(targets)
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
    words = {w for n in (name, *aliases) for w in _WORD.findall(n)}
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


def candidate_features(
    targets: Sequence[str], text: str, obs
) -> list[list[tuple[str, float]]] | None:
    """Each candidate's geometric features (name, value) for one command from the pose of
    ``obs``; None when the observation has no pose or no known world."""
    read = _read_candidates(targets, obs)
    if read is None:
        return None
    index, places, which = read
    feats = place_features(index, places, text, obs)
    return [feats[k] for k in which]


def _read_candidates(targets: Sequence[str], obs):
    """(world index, its distinct places, each candidate's place index) or None."""
    world = world_for(obs)
    if world is None or _pose(obs) is None:
        return None
    index = world_index(world)
    return (index, *index.distinct(targets))


def place_features(index: WorldIndex, places: Sequence[Place], text: str, obs):
    """The features of each distinct place of one world for one command (see the module
    docstring); ``obs`` must have a pose."""
    pose = _pose(obs)
    here = robot_room(index, obs, pose)
    hops = index.hops(here)
    said = set(command_words(text))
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


# ------------------------------------------------------------------ the ranker


@dataclass
class RankerSettings:
    """The ranker's fit settings."""

    C: float = 1.0  # inverse L2 strength
    max_iter: int = 100  # L-BFGS iterations at most
    min_word_count: int = 5  # a pointing word must occur in this many training goto commands


class ReferringRanker:
    """A conditional logit over candidate targets (module docstring)."""

    def __init__(self, settings: RankerSettings | None = None):
        self.settings = settings if settings is not None else RankerSettings()
        self.words: list[str] = []
        self.features: list[str] = []
        self.W = np.zeros((0, 0))  # (features, words)
        self.bias: dict[str, float] = {}
        self._index: tuple[dict, dict] | None = None  # word and feature columns, built once
        self._bias_of: tuple = ((), np.zeros(0))  # (targets, their biases) of the last call

    # ---------------------------------------------------------- encoding

    def _encode(self, targets: Sequence[str], texts: Sequence[str], obs: Sequence, grow=False):
        """(word matrix (N, words) CSR, place feature index and values (N, P, K), each
        candidate's place (N, C), has-pose (N,)): features are computed once per distinct place
        of the row's world."""
        if grow or self._index is None or len(self._index[1]) != len(self.features):
            self._index = (
                {w: i for i, w in enumerate(self.words)},
                {f: i for i, f in enumerate(self.features)},
            )
        word_index, feat_index = self._index
        rows, cols = [], []
        N, C = len(texts), len(targets)
        per_row, has = [], np.zeros(N, dtype=bool)
        pmap = np.zeros((N, C), dtype=np.int64)
        for n, (text, o) in enumerate(zip(texts, obs, strict=True)):
            for w in (ALWAYS, *command_words(text)):
                if w in word_index:
                    rows.append(n)
                    cols.append(word_index[w])
            read = _read_candidates(targets, o)
            if read is None:
                per_row.append(None)
                continue
            index, places, which = read
            has[n], pmap[n] = True, which
            coded = []
            for fl in place_features(index, places, text, o):
                ids = []
                for name, value in fl:
                    j = feat_index.get(name)
                    if j is None and grow:
                        j = feat_index[name] = len(self.features)
                        self.features.append(name)
                    if j is not None:
                        ids.append((j, value))
                coded.append(ids)
            per_row.append(coded)
        K = max((len(ids) for coded in per_row if coded for ids in coded), default=1)
        P = max((len(coded) for coded in per_row if coded), default=1)
        gidx = np.zeros((N, P, K), dtype=np.int64)
        gval = np.zeros((N, P, K), dtype=np.float64)
        for n, coded in enumerate(per_row):
            for c, ids in enumerate(coded or ()):
                for k, (j, v) in enumerate(ids):
                    gidx[n, c, k], gval[n, c, k] = j, v
        S = sp.csr_matrix(
            (np.ones(len(rows)), (np.asarray(rows, dtype=np.int64), cols)),
            shape=(N, max(len(self.words), 1)),
        )
        return S, gidx, gval, pmap, has

    @staticmethod
    def _place_scores(W, S, gidx, gval) -> np.ndarray:
        V = np.asarray(S @ W.T)  # (N, features)
        n = np.arange(len(V))[:, None, None]
        return (V[n, gidx] * gval).sum(axis=2)  # (N, P)

    # ---------------------------------------------------------- fit and predict

    def fit(self, targets: Sequence[str], texts: Sequence[str], obs: Sequence, gold: Sequence[str]):
        """Fit on rows whose gold target is among ``targets`` and that have a pose."""
        index = {t: i for i, t in enumerate(targets)}
        keep = [i for i, g in enumerate(gold) if g in index]
        texts = [texts[i] for i in keep]
        obs = [obs[i] for i in keep]
        y = np.asarray([index[gold[i]] for i in keep], dtype=np.int64)
        counts: dict[str, int] = {}
        for t in texts:
            for w in command_words(t):
                counts[w] = counts.get(w, 0) + 1
        self.words = [ALWAYS] + sorted(
            w for w, k in counts.items() if k >= self.settings.min_word_count and w in SPATIAL
        )
        self.features = []
        S, gidx, gval, pmap, has = self._encode(targets, texts, obs, grow=True)
        S, gidx, gval, pmap, y = S[has], gidx[has], gval[has], pmap[has], y[has]
        G, Wn, C = len(self.features), S.shape[1], len(targets)
        N, P = len(y), gidx.shape[1]
        if not N or not G:
            self.W, self.bias = np.zeros((G, Wn)), {}
            return self
        lam = 1.0 / (self.settings.C * N)
        rows = np.arange(N)
        flat_g = (rows[:, None, None] * G + gidx).ravel()
        flat_p = (rows[:, None] * P + pmap).ravel()

        def objective(theta):
            W = theta[: G * Wn].reshape(G, Wn)
            b = theta[G * Wn :]
            s = self._place_scores(W, S, gidx, gval)[rows[:, None], pmap] + b[None, :]
            s -= s.max(axis=1, keepdims=True)
            e = np.exp(s)
            Z = e.sum(axis=1)
            loss = (np.log(Z) - s[rows, y]).mean() + 0.5 * lam * (theta @ theta)
            D = e / Z[:, None]
            D[rows, y] -= 1.0
            D /= N
            dP = np.bincount(flat_p, weights=D.ravel(), minlength=N * P).reshape(N, P)
            dV = np.bincount(
                flat_g, weights=(dP[:, :, None] * gval).ravel(), minlength=N * G
            ).reshape(N, G)
            dW = np.asarray((S.T @ dV).T)
            grad = np.concatenate([dW.ravel(), D.sum(axis=0)]) + lam * theta
            return loss, grad

        res = minimize(
            objective,
            np.zeros(G * Wn + C),
            jac=True,
            method="L-BFGS-B",
            options={"maxiter": self.settings.max_iter},
        )
        self.W = res.x[: G * Wn].reshape(G, Wn)
        self.bias = {t: float(v) for t, v in zip(targets, res.x[G * Wn :], strict=True) if v}
        self._bias_of = ((), np.zeros(0))
        return self

    def log_probs(self, targets: Sequence[str], texts: Sequence[str], obs: Sequence) -> np.ndarray:
        """(N, len(targets)) log p(target | command, pose); rows without a pose or world are
        uniform (log 1/C)."""
        N, C = len(texts), len(targets)
        if not C:
            return np.zeros((N, 0))
        out = np.full((N, C), -math.log(C))
        if not self.features or not N:
            return out
        S, gidx, gval, pmap, has = self._encode(targets, texts, obs)
        if not has.any():
            return out
        if self._bias_of[0] != tuple(targets):
            self._bias_of = (tuple(targets), np.asarray([self.bias.get(t, 0.0) for t in targets]))
        b = self._bias_of[1]
        ps = self._place_scores(self.W, S[has], gidx[has], gval[has])
        s = ps[np.arange(int(has.sum()))[:, None], pmap[has]] + b[None, :]
        s -= s.max(axis=1, keepdims=True)
        out[has] = s - np.log(np.exp(s).sum(axis=1, keepdims=True))
        return out

    # ---------------------------------------------------------- storage

    def to_meta(self) -> dict:
        """Words, features and biases (JSON); the matrix is :attr:`W` (weights file)."""
        return {"words": self.words, "features": self.features, "bias": self.bias}

    @classmethod
    def from_meta(cls, meta: dict, W: np.ndarray) -> ReferringRanker:
        """Rebuild a saved ranker; ValueError when the parts do not fit together."""
        r = cls()
        words, features, bias = meta.get("words"), meta.get("features"), meta.get("bias")
        if not (isinstance(words, list) and isinstance(features, list) and isinstance(bias, dict)):
            raise ValueError("the referring ranker's table needs words, features and bias")
        if W.shape != (len(features), max(len(words), 1)) and W.size:
            raise ValueError(f"referring weights have shape {W.shape}, expected "
                             f"({len(features)}, {len(words)})")  # fmt: skip
        r.words, r.features = [str(w) for w in words], [str(f) for f in features]
        r.bias = {str(k): float(v) for k, v in bias.items()}
        r.W = np.asarray(W, dtype=np.float64).reshape(len(r.features), max(len(r.words), 1))
        return r


def combine(head_probs: np.ndarray, ref_logp: np.ndarray, head_weight: float, weight: float):
    """The product of the target head and the ranker: softmax(h log p_head + w log p_ref)."""
    s = head_weight * np.log(np.maximum(head_probs, 1e-6)) + weight * ref_logp
    s -= s.max(axis=1, keepdims=True)
    e = np.exp(s)
    return e / e.sum(axis=1, keepdims=True)


# ------------------------------------------------------------------ the parts model's hook

HEAD = "goto.target@0"
"""The head the ranker multiplies: the target of a first-clause goto (the command-time pose is
where that clause starts; a later clause starts wherever the earlier ones end)."""
FILE = "referring.json"
WEIGHTS_FILE = "referring.safetensors"


class ReferringHook:
    """The ranker and its validation-chosen weights, as the parts model uses them."""

    def __init__(self, ranker: ReferringRanker, head_weight: float = 1.0, weight: float = 0.0):
        self.ranker, self.head_weight, self.weight = ranker, float(head_weight), float(weight)
        self.table: dict = {}
        self.fixed: tuple | None = None  # (texts, ranker log-probs) while weights are chosen

    @classmethod
    def fit(cls, values, train_rows, *, C=1.0, threads=0) -> ReferringHook:
        """Fit the ranker on the training rows whose first clause is a goto (targets
        ``values``, the head's vocabulary); weight 0 until :func:`fit_for_parts` chooses it."""
        from threadpoolctl import threadpool_limits

        from asktoact.grounding.models.parts_universe import head_values

        texts, obs, gold = [], [], []
        for r in train_rows:
            target = head_values(r["label"]).get(HEAD)
            if target is not None:
                texts.append(str(r["instruction"]))
                obs.append(r.get("frame"))
                gold.append(target)
        with threadpool_limits(threads if threads > 0 else None):
            ranker = ReferringRanker(RankerSettings(C=C)).fit(values, texts, obs, gold)
        return cls(ranker)

    def apply(self, values, head_probs: np.ndarray, texts, obs) -> np.ndarray:
        """The head's (N, values) probabilities times the ranker's (unchanged at weight 0)."""
        if self.weight == 0.0 and self.head_weight == 1.0:
            return head_probs
        if self.fixed is not None and self.fixed[0] is texts:
            ref = self.fixed[1]
        else:
            ref = self.ranker.log_probs(values, list(texts), list(obs))
        return combine(head_probs, ref, self.head_weight, self.weight)

    def save(self, folder) -> None:
        """``referring.json`` (words, features, biases, weights) and the matrix."""
        import json
        from pathlib import Path

        from safetensors.numpy import save_file

        meta = dict(self.ranker.to_meta(), head_weight=self.head_weight, weight=self.weight,
                    selection=self.table)  # fmt: skip
        Path(folder, FILE).write_text(json.dumps(meta, ensure_ascii=False), encoding="utf-8")
        W = np.ascontiguousarray(self.ranker.W, dtype=np.float32)
        save_file(
            {"W": W if W.size else np.zeros((0, 1), np.float32)}, str(Path(folder, WEIGHTS_FILE))
        )

    @classmethod
    def load(cls, folder) -> ReferringHook:
        """Read a saved hook; ArtifactError naming the file when it is missing or broken."""
        import json
        from pathlib import Path

        from safetensors.numpy import load_file

        from asktoact.errors import ArtifactError
        from asktoact.grounding.models.weights import check_weights_file

        path = Path(folder, FILE)
        try:
            meta = json.loads(path.read_text(encoding="utf-8"))
            if not isinstance(meta, dict):
                raise ValueError("not a table")
            n_feat, n_words = len(meta.get("features") or []), len(meta.get("words") or [])
            check_weights_file(Path(folder, WEIGHTS_FILE), {"W": (None, None)})
            W = np.asarray(load_file(str(Path(folder, WEIGHTS_FILE)))["W"], dtype=np.float64)
            if W.size == 0:
                W = np.zeros((n_feat, max(n_words, 1)))
            ranker = ReferringRanker.from_meta(meta, W)
            hook = cls(ranker, float(meta.get("head_weight", 1.0)), float(meta.get("weight", 0.0)))
        except ArtifactError:
            raise
        except (OSError, UnicodeDecodeError, ValueError, TypeError, KeyError) as exc:
            raise ArtifactError(f"{path}: cannot read the referring ranker ({exc})") from None
        hook.table = dict(meta.get("selection") or {})
        return hook


LABEL_GRID = (0.0, 0.25, 0.5, 1.0, 1.5, 2.0)
"""Ranker weights (head weight 1) tried on the parts model's validation labels."""


def fit_for_parts(model, train_rows, val_rows) -> ReferringHook | None:
    """The hook of a parts model whose heads and universe are fitted: the ranker over its
    ``goto.target@0`` values, its weight in the product chosen by the whole model's validation
    top-1 (then NLL) over every validation row with the model's current combination (the
    combination is chosen after, given the hook); None (and ``referring`` set False) without
    context or that head."""
    import dataclasses
    import time

    cfg = model.config
    if not (cfg.referring and cfg.context and HEAD in model.head_classes):
        model.config = dataclasses.replace(cfg, referring=False)
        return None
    start, values = time.perf_counter(), model._index.values[HEAD]
    hook = ReferringHook.fit(values, train_rows, C=cfg.referring_C, threads=cfg.threads)
    val = list(val_rows or [])
    if val:
        texts, obs = [str(r["instruction"]) for r in val], [r.get("frame") for r in val]
        heads = model._head_probs(model._features(texts, obs))
        index = {c: i for i, c in enumerate(model.classes_)}
        gold = np.asarray([index.get(r["label"], -1) for r in val])
        hook.fixed = (texts, hook.ranker.log_probs(values, texts, obs))
        model._referring, best = hook, None
        for w in LABEL_GRID:
            hook.weight = w
            P = model._combine(*model._components_from(heads, texts, obs))
            acc = float((P.argmax(axis=1) == gold).mean())
            nll = float(-np.log(np.maximum(P[np.arange(len(gold)), gold], 1e-12))[gold >= 0].mean())
            hook.table[str(w)] = (round(acc, 4), round(nll, 4))
            if best is None or (acc, -nll) > best[0]:
                best = ((acc, -nll), w)
        hook.weight, hook.fixed = best[1], None
    if model.log is not None:
        model.log(f"parts: referring ranker: {len(hook.ranker.features)} features x "
                  f"{len(hook.ranker.words)} words, weight {hook.weight} (validation top-1, "
                  f"NLL by weight: {hook.table}), {time.perf_counter() - start:.1f} s")  # fmt: skip
    return hook
