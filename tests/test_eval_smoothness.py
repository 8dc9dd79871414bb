"""The elevator smoothness metrics reported next to success (agents.evaluate.ElevatorActivity)."""

from __future__ import annotations

import math

import gymnasium as gym
import pytest

from agents.evaluate import ElevatorActivity, run_episodes


def feed(values_deg, dt=0.05):
    act = ElevatorActivity(math.radians(values_deg[0]), dt)
    for v in values_deg[1:]:
        act.add(math.radians(v))
    return act.metrics()


def test_a_limit_cycle_counts_its_reversals_and_travel():
    m = feed([0.0, 1.0, 2.0, 1.0, 2.0])  # up, up, down, up: two reversals in 0.2 s
    assert m["elevator_reversals_per_s"] == pytest.approx(2 / 0.2)
    assert m["elevator_rate_mean_dps"] == pytest.approx(4.0 / 0.2)


def test_motion_inside_the_dead_band_is_not_a_reversal():
    m = feed([0.0, 0.01, -0.01, 0.01, -0.01, 0.01])
    assert m["elevator_reversals_per_s"] == 0.0
    assert m["elevator_rate_mean_dps"] == pytest.approx(0.09 / 0.25)


def test_held_elevator_is_perfectly_smooth_in_an_episode():
    env_id, kw = "GTMStallRecoveryLongitudinal-v0", {"max_episode_seconds": 2.0}
    _, info = gym.make(env_id, scenario="stall", **kw).reset(seed=0)
    eta0 = info["flight"]["eta_rad"]
    res = run_episodes(lambda x: [[0.0, 0.0]] * len(x), env_id, "stall", [0], kw)
    m = res[0]
    # a held zero command: the servo moves once towards 0 and settles, it never reverses, and
    # its travel is at most |eta0| (the start's held elevator) over the episode
    assert eta0 != 0.0
    assert m["elevator_reversals_per_s"] == 0.0
    assert 0.0 < m["elevator_rate_mean_dps"] <= math.degrees(abs(eta0)) / m["duration_s"] + 1e-9
