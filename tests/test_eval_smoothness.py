"""The elevator smoothness metrics reported next to success (agents.evaluate.ElevatorActivity)."""

from __future__ import annotations

import math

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
    res = run_episodes(
        lambda x: [[0.0, 0.0]] * len(x),
        "GTMStallRecoveryLongitudinal-v0",
        "stall",
        [0],
        {"max_episode_seconds": 2.0},
    )
    # a held zero command: the servo moves once towards 0 and settles, it never reverses
    assert res[0]["elevator_reversals_per_s"] == 0.0
    assert res[0]["elevator_rate_mean_dps"] >= 0.0
