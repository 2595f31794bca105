"""Pick MuJoCo's OpenGL backend before mujoco is imported, and survive a missing one.

``MUJOCO_GL`` defaults to ``egl`` (headless offscreen rendering on CPU through Mesa's llvmpipe,
or on a GPU). When the backend's libraries are missing, ``import mujoco`` can fail outright;
then rendering is switched off (``MUJOCO_GL=disable``) and the reason is kept in
:data:`GL_BACKEND_ERROR`, so physics still runs and photo actions report ``unsupported``.
"""

from __future__ import annotations

import ctypes
import os
import sys

GL_BACKEND_ERROR: str | None = None
"""Why rendering is off, or None when the backend loaded."""

EGL_PACKAGES = "libegl1 libegl-mesa0 libgl1-mesa-dri libopengl0"


def _disable(reason: str) -> None:
    global GL_BACKEND_ERROR
    GL_BACKEND_ERROR = reason
    os.environ["MUJOCO_GL"] = "disable"


def import_mujoco():
    """Import mujoco with a working GL backend, or with rendering disabled; return the module."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    backend = os.environ["MUJOCO_GL"].strip().lower()
    if "mujoco" not in sys.modules and backend == "egl":
        try:
            ctypes.CDLL("libEGL.so.1")
        except OSError as exc:
            _disable(f"MUJOCO_GL=egl but libEGL cannot be loaded ({exc}); apt: {EGL_PACKAGES}")
    try:
        import mujoco
    except (AttributeError, ImportError, OSError, RuntimeError) as exc:
        for name in [m for m in sys.modules if m == "mujoco" or m.startswith("mujoco.")]:
            del sys.modules[name]
        _disable(f"MUJOCO_GL={backend} failed to load: {exc!r}")
        import mujoco
    return mujoco
