"""sim: action labels -> motion of a Jackal-like base in MuJoCo worlds, with camera frames.

``MUJOCO_GL`` defaults to ``egl`` (headless offscreen rendering) and must be set before mujoco
is first imported, so :mod:`asktoact.sim.gl` does it here, before any submodule imports mujoco,
and switches rendering off instead of failing when the backend's libraries are missing.
"""

from asktoact.sim.gl import import_mujoco

import_mujoco()

from asktoact.sim.config import SimConfig  # noqa: E402
from asktoact.sim.env import WORLDS, Env, load_world_spec, make_env  # noqa: E402
from asktoact.sim.results import STATUSES, ActionResult, ExecResult  # noqa: E402

__all__ = [
    "WORLDS",
    "STATUSES",
    "ActionResult",
    "Env",
    "ExecResult",
    "SimConfig",
    "load_world_spec",
    "make_env",
]
