"""World specs: rooms, doorways, objects and start places read from a TOML file in ``scenes/``.

A world is a readable spec (see ``scenes/main.toml``): rooms are named axis-aligned rectangles
with wall and floor colours, doorways are openings of a given width in the wall two rooms share,
objects have a shape, size, colour and pose, and start places are named poses. ``sim/mjcf.py``
turns a spec into MJCF, so a new layout is a spec edit. World frame: x = east, y = north,
z = up, yaw counter-clockwise from +x (east = 0, north = 90), metres and degrees.

Every name (room, doorway, object) and its 2D geometry stays available on the parsed spec, for
place lookup, path planning and 3D logging.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from asktoact.grounding.labels import normalize_place

from asktoact.errors import AskToActError

EPS = 1e-6
SHAPES = ("box", "cylinder", "sphere", "capsule")
SIDES = ("south", "north", "west", "east")
DOORWAY_RGBA = (0.2, 0.9, 0.3, 0.25)


class WorldSpecError(AskToActError):
    """A world spec is missing, unreadable or inconsistent."""


@dataclass(frozen=True)
class Room:
    """A named rectangle [x0, x1] x [y0, y1] with wall and floor colours."""

    name: str
    x0: float
    y0: float
    x1: float
    y1: float
    wall_rgba: tuple[float, float, float, float]
    floor_rgba: tuple[float, float, float, float]
    aliases: tuple[str, ...] = ()

    @property
    def center(self) -> tuple[float, float]:
        """Centre of the rectangle."""
        return ((self.x0 + self.x1) / 2, (self.y0 + self.y1) / 2)

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        """True when (x, y) lies inside the rectangle shrunk by ``margin``."""
        return (self.x0 + margin <= x <= self.x1 - margin) and (
            self.y0 + margin <= y <= self.y1 - margin
        )

    def side_line(self, side: str) -> tuple[str, float, float, float]:
        """(axis along the wall, fixed coordinate, start, end) of one side of the rectangle."""
        return {
            "south": ("x", self.y0, self.x0, self.x1),
            "north": ("x", self.y1, self.x0, self.x1),
            "west": ("y", self.x0, self.y0, self.y1),
            "east": ("y", self.x1, self.y0, self.y1),
        }[side]


@dataclass(frozen=True)
class Doorway:
    """An opening of ``width`` metres in the wall shared by two rooms, centred at ``center``."""

    name: str
    rooms: tuple[str, str]
    width: float
    axis: str  # "x": the wall runs east-west (fixed y); "y": the wall runs north-south (fixed x)
    line: float  # the fixed coordinate of the wall
    along: float  # centre coordinate along the wall
    aliases: tuple[str, ...] = ()

    @property
    def center(self) -> tuple[float, float]:
        """Centre of the opening in world x, y."""
        return (self.along, self.line) if self.axis == "x" else (self.line, self.along)

    @property
    def span(self) -> tuple[float, float]:
        """The opening's extent along the wall."""
        return (self.along - self.width / 2, self.along + self.width / 2)


@dataclass(frozen=True)
class WorldObject:
    """A named static object: shape, half sizes, floor position, height above floor, yaw, colour."""

    name: str
    shape: str
    size: tuple[float, ...]  # box: half x, y, z; cylinder/capsule: radius, half height; sphere: r
    x: float
    y: float
    z: float  # height of the object's bottom above the floor
    yaw_deg: float
    rgba: tuple[float, float, float, float]
    room: str
    collide: bool = True
    aliases: tuple[str, ...] = ()

    @property
    def half_extents(self) -> tuple[float, float, float]:
        """Half extents of the object's local bounding box."""
        if self.shape == "box":
            return (self.size[0], self.size[1], self.size[2])
        if self.shape == "sphere":
            return (self.size[0],) * 3
        half_h = self.size[1] + (self.size[0] if self.shape == "capsule" else 0.0)
        return (self.size[0], self.size[0], half_h)

    @property
    def center_z(self) -> float:
        """Height of the object's centre above the floor."""
        return self.z + self.half_extents[2]


@dataclass(frozen=True)
class StartPlace:
    """A named start pose."""

    name: str
    x: float
    y: float
    yaw_deg: float
    aliases: tuple[str, ...] = ()


@dataclass(frozen=True)
class Wall:
    """One wall box: the inner half of a room side between doorway gaps."""

    name: str
    room: str
    side: str
    center: tuple[float, float, float]
    half_size: tuple[float, float, float]
    rgba: tuple[float, float, float, float]


@dataclass
class WorldSpec:
    """A parsed, validated world spec."""

    name: str
    title: str
    note: str
    wall_height: float
    wall_thickness: float
    default_start: str
    rooms: list[Room]
    doorways: list[Doorway]
    objects: list[WorldObject]
    starts: list[StartPlace]
    source: Path | None = None
    _walls: list[Wall] = field(default_factory=list, repr=False)

    # ------------------------------------------------------------ lookup

    def room(self, name: str) -> Room:
        """The room called ``name`` (or one of its aliases)."""
        key = normalize_place(name)
        for r in self.rooms:
            if key == r.name or key in r.aliases:
                return r
        raise WorldSpecError(f"world {self.name!r} has no room {name!r}")

    def room_at(self, x: float, y: float) -> Room | None:
        """The room containing (x, y), or None outside every room."""
        for r in self.rooms:
            if r.contains(x, y):
                return r
        return None

    def start(self, name: str) -> StartPlace:
        """A start place by name; a room name gives the room centre facing north."""
        key = normalize_place(name)
        for s in self.starts:
            if key == s.name or key in s.aliases:
                return s
        try:
            room = self.room(key)
        except WorldSpecError:
            names = ", ".join(s.name for s in self.starts)
            raise WorldSpecError(
                f"world {self.name!r} has no start place or room {name!r} (starts: {names})"
            ) from None
        return StartPlace(room.name, room.center[0], room.center[1], 90.0)

    def places(self) -> dict[str, tuple[float, float]]:
        """Every named place (rooms, doorways, objects, aliases included) -> world (x, y)."""
        out: dict[str, tuple[float, float]] = {}
        for item in [*self.rooms, *self.doorways, *self.objects]:
            xy = item.center if not isinstance(item, WorldObject) else (item.x, item.y)
            for key in (item.name, *item.aliases):
                out.setdefault(key, xy)
        return out

    def bounds(self) -> tuple[float, float, float, float]:
        """(x0, y0, x1, y1) of all rooms together."""
        return (
            min(r.x0 for r in self.rooms),
            min(r.y0 for r in self.rooms),
            max(r.x1 for r in self.rooms),
            max(r.y1 for r in self.rooms),
        )

    # ------------------------------------------------------------ geometry

    def walls(self) -> list[Wall]:
        """Wall boxes: each room side, inset by half the wall thickness, minus doorway gaps."""
        if not self._walls:
            self._walls = [
                w for r in self.rooms for side in SIDES for w in self._side_walls(r, side)
            ]
        return self._walls

    def _side_walls(self, room: Room, side: str) -> list[Wall]:
        axis, line, lo, hi = room.side_line(side)
        gaps = sorted(
            d.span
            for d in self.doorways
            if room.name in d.rooms and d.axis == axis and abs(d.line - line) < EPS
        )
        pieces, cursor = [], lo
        for g0, g1 in gaps:
            if g0 - cursor > EPS:
                pieces.append((cursor, g0))
            cursor = max(cursor, g1)
        if hi - cursor > EPS:
            pieces.append((cursor, hi))
        t = self.wall_thickness / 2  # the room's own half of the wall
        inward = {"south": 1, "north": -1, "west": 1, "east": -1}[side]
        h = self.wall_height / 2
        walls = []
        for k, (a, b) in enumerate(pieces):
            mid, half = (a + b) / 2, (b - a) / 2
            across = line + inward * t / 2
            center = (mid, across, h) if axis == "x" else (across, mid, h)
            half_size = (half, t / 2, h) if axis == "x" else (t / 2, half, h)
            walls.append(
                Wall(f"{room.name}:{side}:{k}", room.name, side, center, half_size, room.wall_rgba)
            )
        return walls

    def boxes(self) -> list[dict]:
        """Axis-aligned boxes of floors, walls, doorways and objects, for 3D logging.

        Each is ``{"name", "kind", "center", "half_size", "rgba"}``; objects add ``yaw_deg`` and
        ``shape`` (their box is the local bounding box, rotated by ``yaw_deg`` about z).
        """
        out = []
        for r in self.rooms:
            c = r.center
            half = ((r.x1 - r.x0) / 2, (r.y1 - r.y0) / 2, 0.005)
            out.append(_box(r.name, "floor", (c[0], c[1], -0.005), half, r.floor_rgba))
        for w in self.walls():
            out.append(_box(w.name, "wall", w.center, w.half_size, w.rgba))
        for d in self.doorways:
            t, h = self.wall_thickness / 2, self.wall_height / 2
            half = (d.width / 2, t, h) if d.axis == "x" else (t, d.width / 2, h)
            out.append(_box(d.name, "doorway", (*d.center, h), half, DOORWAY_RGBA))
        for o in self.objects:
            box = _box(o.name, "object", (o.x, o.y, o.center_z), o.half_extents, o.rgba)
            box.update(yaw_deg=o.yaw_deg, shape=o.shape)
            out.append(box)
        return out


def _box(name, kind, center, half_size, rgba) -> dict:
    return {
        "name": name,
        "kind": kind,
        "center": tuple(float(v) for v in center),
        "half_size": tuple(float(v) for v in half_size),
        "rgba": tuple(float(v) for v in rgba),
    }


# ---------------------------------------------------------------- parsing


def load_world(path: str | Path) -> WorldSpec:
    """Read and validate a world spec TOML file."""
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise WorldSpecError(f"world spec not found: {path}") from None
    except tomllib.TOMLDecodeError as exc:
        raise WorldSpecError(f"world spec {path} is not valid TOML: {exc}") from None
    try:
        spec = parse_world(raw)
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise WorldSpecError(f"world spec {path}: {exc!r}") from None
    spec.source = path
    return spec


def parse_world(raw: dict) -> WorldSpec:
    """Build a validated :class:`WorldSpec` from the TOML tables."""
    rooms = [_room(r) for r in raw["rooms"]]
    _check_unique([r.name for r in rooms], "room")
    _check_no_overlap(rooms)
    by_name = {r.name: r for r in rooms}
    doorways = [_doorway(d, by_name) for d in raw.get("doorways", [])]
    spec = WorldSpec(
        name=str(raw["name"]),
        title=str(raw.get("title", raw["name"])),
        note=str(raw.get("note", "")),
        wall_height=float(raw.get("wall_height", 2.2)),
        wall_thickness=float(raw.get("wall_thickness", 0.12)),
        default_start=normalize_place(str(raw["default_start"])),
        rooms=rooms,
        doorways=doorways,
        objects=[],
        starts=[],
    )
    spec.objects = [_object(o, spec) for o in raw.get("objects", [])]
    spec.starts = [_start(s, spec) for s in raw.get("starts", [])]
    _check_unique([x.name for x in [*rooms, *doorways, *spec.objects]], "place")
    _check_unique([s.name for s in spec.starts], "start")
    spec.start(spec.default_start)
    if spec.wall_thickness <= 0 or spec.wall_height <= 0:
        raise ValueError("wall_height and wall_thickness must be positive")
    return spec


def _rgba(v, default=(0.8, 0.8, 0.8, 1.0)) -> tuple[float, float, float, float]:
    v = list(default if v is None else v)
    if len(v) == 3:
        v.append(1.0)
    if len(v) != 4 or not all(0.0 <= float(c) <= 1.0 for c in v):
        raise ValueError(f"colour must be 3 or 4 numbers in [0, 1], got {v}")
    return tuple(float(c) for c in v)


def _names(d: dict) -> tuple[str, tuple[str, ...]]:
    return normalize_place(d["name"]), tuple(normalize_place(a) for a in d.get("aliases", []))


def _room(d: dict) -> Room:
    name, aliases = _names(d)
    x0, y0, x1, y1 = (float(v) for v in d["rect"])
    if x1 - x0 <= 0.5 or y1 - y0 <= 0.5:
        raise ValueError(f"room {name!r}: rect must be x0 < x1, y0 < y1, at least 0.5 m wide")
    wall = _rgba(d.get("wall_rgba"))
    floor = _rgba(d.get("floor_rgba"), (0.55, 0.5, 0.45, 1.0))
    return Room(name, x0, y0, x1, y1, wall, floor, aliases)


def _shared_edge(a: Room, b: Room) -> tuple[str, float, float, float] | None:
    """(axis along the wall, fixed coordinate, lo, hi) of the edge two rooms share, if any."""
    for xa, xb in ((a.x1, b.x0), (a.x0, b.x1)):
        if abs(xa - xb) < EPS:
            lo, hi = max(a.y0, b.y0), min(a.y1, b.y1)
            if hi - lo > EPS:
                return ("y", xa, lo, hi)
    for ya, yb in ((a.y1, b.y0), (a.y0, b.y1)):
        if abs(ya - yb) < EPS:
            lo, hi = max(a.x0, b.x0), min(a.x1, b.x1)
            if hi - lo > EPS:
                return ("x", ya, lo, hi)
    return None


def _doorway(d: dict, rooms: dict[str, Room]) -> Doorway:
    name, aliases = _names(d)
    a, b = (normalize_place(n) for n in d["between"])
    for r in (a, b):
        if r not in rooms:
            raise ValueError(f"doorway {name!r}: unknown room {r!r}")
    edge = _shared_edge(rooms[a], rooms[b])
    if edge is None:
        raise ValueError(f"doorway {name!r}: rooms {a!r} and {b!r} share no wall")
    axis, line, lo, hi = edge
    width = float(d.get("width", 0.9))
    along = float(d.get("at", (lo + hi) / 2))
    if width <= 0 or along - width / 2 < lo - EPS or along + width / 2 > hi + EPS:
        raise ValueError(f"doorway {name!r}: width {width} at {along} does not fit in [{lo}, {hi}]")
    return Doorway(name, (a, b), width, axis, line, along, aliases)


def _object(d: dict, spec: WorldSpec) -> WorldObject:
    name, aliases = _names(d)
    shape = str(d.get("shape", "box"))
    size = tuple(float(v) for v in d["size"])
    need = {"box": 3, "cylinder": 2, "capsule": 2, "sphere": 1}
    if shape not in SHAPES or len(size) != need[shape] or min(size) <= 0:
        raise ValueError(f"object {name!r}: shape {shape!r} needs {need.get(shape)} positive sizes")
    x, y = (float(v) for v in d["pos"])
    room = spec.room_at(x, y)
    if room is None:
        raise ValueError(f"object {name!r} at ({x}, {y}) is outside every room")
    if "room" in d and normalize_place(d["room"]) != room.name:
        raise ValueError(f"object {name!r} is in {room.name!r}, not {d['room']!r}")
    return WorldObject(
        name, shape, size, x, y, float(d.get("z", 0.0)), float(d.get("yaw_deg", 0.0)),
        _rgba(d.get("rgba")), room.name, bool(d.get("collide", True)), aliases,
    )  # fmt: skip


def _start(d: dict, spec: WorldSpec) -> StartPlace:
    name, aliases = _names(d)
    x, y, yaw = (float(v) for v in d["pose"])
    if spec.room_at(x, y) is None:
        raise ValueError(f"start {name!r} at ({x}, {y}) is outside every room")
    return StartPlace(name, x, y, yaw, aliases)


def _check_unique(names: list[str], what: str) -> None:
    seen = set()
    for n in names:
        if n in seen:
            raise ValueError(f"duplicate {what} name {n!r}")
        seen.add(n)


def _check_no_overlap(rooms: list[Room]) -> None:
    for i, a in enumerate(rooms):
        for b in rooms[i + 1 :]:
            w = min(a.x1, b.x1) - max(a.x0, b.x0)
            h = min(a.y1, b.y1) - max(a.y0, b.y0)
            if w > EPS and h > EPS:
                raise ValueError(f"rooms {a.name!r} and {b.name!r} overlap")


def yaw_wrap_deg(deg: float) -> float:
    """Wrap an angle to [-180, 180)."""
    return (deg + 180.0) % 360.0 - 180.0


def heading_to(x0: float, y0: float, x1: float, y1: float) -> float:
    """World yaw in degrees from (x0, y0) towards (x1, y1)."""
    return math.degrees(math.atan2(y1 - y0, x1 - x0))
