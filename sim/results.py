"""Result records of ``Env.execute``: one per primitive action and one for the whole label.

Statuses: ``ok`` (done within tolerance), ``blocked`` (a wall or object stopped the motion),
``timeout`` (the action ran past its time limit outside tolerance), ``unsupported`` (the action
kind or camera is not available here), ``unresolved`` (a goto target or face landmark names
nothing in this world, or no collision-free path reaches it). A compound result's status is
the first non-ok action status, else ``ok``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

STATUSES = ("ok", "blocked", "timeout", "unsupported", "unresolved")
POSE_DECIMALS = 6
"""Decimals of a pose in an execution result (micrometres, micro-degrees)."""
RECORD_POSE_DECIMALS = 4
"""Decimals of a pose in the frames index and in execution-scoring results (0.1 mm)."""


def round_pose(pose: dict, decimals: int = POSE_DECIMALS) -> dict:
    """A pose as plain floats rounded to ``decimals``: the one pose-rounding helper (execution
    results keep 6 decimals; the frames index and execution scoring keep 4)."""
    return {k: round(float(v), decimals) for k, v in pose.items()}


@dataclass
class Outcome:
    """What an executor reports: status, why, remaining error and any frames."""

    status: str
    reason: str = ""
    error: float | None = None
    frames: list[np.ndarray] = field(default_factory=list)


@dataclass
class ActionResult:
    """What one primitive action did."""

    action: dict  # Action.to_dict()
    status: str
    reason: str
    start_pose: dict
    end_pose: dict
    sim_seconds: float
    wall_seconds: float
    error: float | None = None  # remaining error: degrees for turn/face, metres for move
    frames: list[np.ndarray] = field(default_factory=list, repr=False)

    def to_dict(self) -> dict:
        """JSON-ready; frames are summarised as their count and shape."""
        out = {
            "action": self.action,
            "status": self.status,
            "reason": self.reason,
            "start_pose": round_pose(self.start_pose),
            "end_pose": round_pose(self.end_pose),
            "sim_seconds": round(self.sim_seconds, 4),
            "wall_seconds": round(self.wall_seconds, 4),
            "frames": len(self.frames),
        }
        if self.error is not None:
            out["error"] = round(self.error, 6)
        return out


@dataclass
class ExecResult:
    """What one ``execute`` call did: the overall status and every action's result."""

    label: str
    status: str
    start_pose: dict
    end_pose: dict
    sim_seconds: float
    wall_seconds: float
    actions: list[ActionResult]
    frames: list[np.ndarray] = field(default_factory=list, repr=False)
    trajectory: list[dict] = field(default_factory=list, repr=False)
    skipped: list[dict] = field(default_factory=list)  # actions not run after a failure

    def to_dict(self, trajectory: bool = False) -> dict:
        """JSON-ready; frames become ``{"count", "shape"}``, the trajectory only on request."""
        out = {
            "label": self.label,
            "status": self.status,
            "start_pose": round_pose(self.start_pose),
            "end_pose": round_pose(self.end_pose),
            "sim_seconds": round(self.sim_seconds, 4),
            "wall_seconds": round(self.wall_seconds, 4),
            "actions": [a.to_dict() for a in self.actions],
            "frames": {
                "count": len(self.frames),
                "shape": list(self.frames[0].shape) if self.frames else None,
            },
            "skipped": list(self.skipped),
        }
        if trajectory:
            out["trajectory"] = [round_pose(s) for s in self.trajectory]
        return out


def overall_status(statuses: list[str]) -> str:
    """The first non-ok status, else ok (ok for an empty list)."""
    return next((s for s in statuses if s != "ok"), "ok")
