"""Headless frames: shapes, content, and motion that still runs when rendering is off."""

from __future__ import annotations

import numpy as np
import pytest
from asktoact.sim import WORLDS, SimConfig, make_env


def _env_or_skip(world: str, **kw):
    env = make_env(world, SimConfig(width=160, height=120, **kw))
    if not env.renderer.available:
        env.close()
        pytest.skip(f"offscreen rendering unavailable here: {env.renderer.error}")
    return env


@pytest.mark.parametrize("world", sorted(WORLDS))
def test_cameras_give_frames_with_content(world):
    env = _env_or_skip(world)
    obs, _ = env.reset(seed=0)
    frames = {cam: env.render(cam) for cam in ("front", "follow", "overview")}
    env.close()
    assert obs["frame"].shape == (120, 160, 3)
    for cam, f in frames.items():
        assert f.shape == (120, 160, 3) and f.dtype == np.uint8, cam
        assert f.std() > 5, f"{cam} frame is flat"
    assert not np.array_equal(frames["front"], frames["overview"])


def test_photo_frame_changes_when_the_robot_turns():
    env = _env_or_skip("main")
    env.reset(options={"start": "shoe start room"})
    r = env.execute("send image, turn left 90 degrees, send image")
    env.close()
    assert r.status == "ok" and len(r.frames) == 2
    assert np.abs(r.frames[0].astype(int) - r.frames[1].astype(int)).mean() > 5
    assert r.to_dict()["frames"] == {"count": 2, "shape": [120, 160, 3]}


def test_no_renderer_motion_runs_and_photo_is_unsupported():
    env = make_env("main", SimConfig(render=False, final_frame=True))
    obs, info = env.reset()
    r = env.execute("turn left 45 degrees, send image")
    env.close()
    assert obs["frame"] is None and info["render_error"]
    assert [a.status for a in r.actions] == ["ok", "unsupported"]
    assert r.status == "unsupported" and r.frames == []
