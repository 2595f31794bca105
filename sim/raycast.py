"""2D ray casts against a world's walls and collidable objects: "the wall ahead", "as far as
you can". Walls are the axis-aligned boxes of :meth:`WorldSpec.walls` (doorway gaps are open),
objects their floor footprints (rotated boxes or circles).
"""

from __future__ import annotations

import math

from asktoact.sim import constants as C
from asktoact.sim.places import PlaceGraph

WALL_GAP = 0.3  # a "move to the wall" stops with the robot's front this far from it (m)


def ray_distance(graph: PlaceGraph, x: float, y: float, yaw_deg: float) -> float:
    """Distance from (x, y) along ``yaw_deg`` to the first wall or collidable object."""
    dx, dy = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    best = 1e3
    for w in graph.spec.walls():
        t = _ray_box(x, y, dx, dy, w.center[0], w.center[1], w.half_size[0], w.half_size[1])
        best = min(best, t)
    for o in graph.obstacles:
        if o.half is None:
            t = _ray_circle(x, y, dx, dy, o.x, o.y, o.radius)
        else:  # into the object's frame
            c, s = math.cos(-o.yaw), math.sin(-o.yaw)
            lx, ly = c * (x - o.x) - s * (y - o.y), s * (x - o.x) + c * (y - o.y)
            t = _ray_box(lx, ly, c * dx - s * dy, s * dx + c * dy, 0.0, 0.0, *o.half)
        best = min(best, t)
    return best


def _ray_box(x, y, dx, dy, cx, cy, hx, hy) -> float:
    t0, t1 = 0.0, math.inf
    for p, d, lo, hi in ((x, dx, cx - hx, cx + hx), (y, dy, cy - hy, cy + hy)):
        if abs(d) < 1e-12:
            if not lo <= p <= hi:
                return math.inf
            continue
        a, b = (lo - p) / d, (hi - p) / d
        t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
    return t0 if t0 <= t1 else math.inf


def _ray_circle(x, y, dx, dy, cx, cy, r) -> float:
    fx, fy = x - cx, y - cy
    b = fx * dx + fy * dy
    c = fx * fx + fy * fy - r * r
    disc = b * b - c
    if disc < 0:
        return math.inf
    t = -b - math.sqrt(disc)
    return t if t >= 0 else (0.0 if c <= 0 else math.inf)


def clear_ahead(graph: PlaceGraph, pose: dict, yaw_deg: float) -> float:
    """How far the robot can drive along ``yaw_deg`` and stop ``WALL_GAP`` short of a hit."""
    side = C.FOOTPRINT_HALF[1]
    lx, ly = -math.sin(math.radians(yaw_deg)), math.cos(math.radians(yaw_deg))
    hits = [
        ray_distance(graph, pose["x"] + k * side * lx, pose["y"] + k * side * ly, yaw_deg)
        for k in (-1.0, 0.0, 1.0)
    ]
    return max(0.0, min(hits) - C.FOOTPRINT_HALF[0] - WALL_GAP)
