"""rgb_array rendering: fixed shape and dtype, frames change as the aircraft moves."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

import gtm_gym  # noqa: F401
from gtm_gym.envs.layout import EP, G
from gtm_gym.envs.render import HEIGHT, WIDTH, Renderer, draw_frame


def test_frames_fixed_shape_and_change():
    env = gym.make("GTMStallRecovery-v0", render_mode="rgb_array")
    env.reset(seed=1, options={"scenario": "high_bank"})
    frames = [env.render()]
    for _ in range(20):
        env.step(np.array([0.5, -0.5, 0.0, 0.5]))
        frames.append(env.render())
    env.close()
    for f in frames:
        assert f.shape == (HEIGHT, WIDTH, 3) and f.dtype == np.uint8
    assert not np.array_equal(frames[0], frames[-1])


def test_horizon_follows_bank_and_pitch():
    g = np.zeros(G.N)
    g[G.V] = 30.0
    ep = np.zeros(EP.N)
    level = draw_frame(g, ep)
    ground = np.array([140, 95, 50], dtype=np.uint8)
    assert (level[190, 160] == ground).all() and not (level[40, 160] == ground).all()
    g[G.PHI] = np.radians(80.0)  # right bank: the ground on the right
    right = draw_frame(g, ep)
    assert (right[60, 190] == ground).all() and not (right[60, 50] == ground).all()
    g[G.PHI] = 0.0
    g[G.THETA] = np.radians(-15.0)  # nose down: the horizon moves up
    assert (draw_frame(g, ep)[90, 160] == ground).all()


def test_renderer_modes():
    with pytest.raises(ValueError):
        Renderer("ascii")


def test_human_mode_without_display_warns_once(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    r = Renderer("human")
    with pytest.warns(UserWarning, match="RerunRecorder"):
        assert r.render(np.zeros(G.N), np.zeros(EP.N)) is None
    with warnings.catch_warnings(record=True) as later:
        warnings.simplefilter("always")  # a repeated warning would be recorded, not filtered
        assert r.render(np.zeros(G.N), np.zeros(EP.N)) is None
        assert r.render(np.zeros(G.N), np.zeros(EP.N)) is None
    assert later == []
    r.close()


def test_record_video(tmp_path):
    pytest.importorskip("moviepy", reason="RecordVideo needs moviepy")
    env = gym.wrappers.RecordVideo(
        gym.make("GTMStallRecovery-v0", render_mode="rgb_array"), str(tmp_path / "videos")
    )
    env.reset(seed=0)
    for _ in range(10):
        env.step(np.zeros(4))
    env.close()
    (video,) = (tmp_path / "videos").glob("*.mp4")
    assert video.stat().st_size > 0
