"""Shared fixtures for the sim tests: one environment per world, rendering off unless asked."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("HF_HUB_OFFLINE", "1")

from asktoact.sim import WORLDS, SimConfig, make_env  # noqa: E402


@pytest.fixture(scope="module", params=sorted(WORLDS))
def any_env(request):
    """A motion-only environment for each registered world."""
    env = make_env(request.param, SimConfig(render=False))
    yield env
    env.close()


@pytest.fixture(scope="module")
def alley():
    """The training alley: 20 m of straight floor for long moves."""
    env = make_env("train", SimConfig(render=False))
    yield env
    env.close()


@pytest.fixture(scope="module")
def house():
    """The main-trial house, motion only."""
    env = make_env("main", SimConfig(render=False))
    yield env
    env.close()
