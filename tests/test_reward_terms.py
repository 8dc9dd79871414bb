"""The value of every reward term, recomputed in the test from the documented formulas.

The env's docstring (``## Rewards``): shaping terms per second of flight (times the agent
step dt): ``alpha_excess`` -w (alpha - 12 deg)+ / 10 deg; ``flight_path`` -w (-5 deg -
gamma)+ / 30 deg; ``attitude`` -w |bank| / 180 deg; ``load_factor`` -w (g beyond 0.5 g inside
the failure limits [-1, 2.5] g, capped at 5 g); ``control_effort`` -w mean(a^2); per step:
``altitude_loss`` -w (new altitude lost, m) / 100 (capped at 100 m); ``control_rate`` -w
mean((a - a_prev)^2); events: ``success`` +w, ``failure`` -w. The states are built by hand
(``options["state"]``); the flight quantities after each step come from ``env.flight``.
Distinct weights, so a term using another term's weight fails.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import gtm_gym  # noqa: F401
from gtm_gym.envs.layout import G

W = {
    "alpha_excess": 1.3,
    "flight_path": 0.7,
    "attitude": 0.45,
    "altitude_loss": 1.9,
    "load_factor": 2.2,
    "control_effort": 0.35,
    "control_rate": 0.6,
    "success": 11.0,
    "failure": 13.0,
}
DT = 0.05  # 20 Hz agent step
FAILURES = {
    "altitude_floor",
    "envelope_alpha",
    "envelope_beta",
    "envelope_phat",
    "envelope_qhat",
    "envelope_rhat",
    "load_factor",
    "overspeed",
}


def expected(g, a, a_prev, alt_min_before, reason):
    """The documented terms for flight quantities ``g`` after a step with actions ``a``."""
    a, a_prev = np.clip(a, -1, 1), np.asarray(a_prev)
    excess = max(0.0, g[G.NZ] - (2.5 - 0.5)) + max(0.0, (-1.0 + 0.5) - g[G.NZ])
    return {
        "alpha_excess": -W["alpha_excess"]
        * DT
        * max(0.0, g[G.ALPHA] - math.radians(12.0))
        / math.radians(10.0),
        "flight_path": -W["flight_path"]
        * DT
        * max(0.0, math.radians(-5.0) - g[G.GAMMA])
        / math.radians(30.0),
        "attitude": -W["attitude"] * DT * abs(g[G.PHI]) / math.pi,
        "altitude_loss": -W["altitude_loss"]
        * min(max(0.0, alt_min_before - g[G.ALT]), 100.0)
        / 100.0,
        "load_factor": -W["load_factor"] * DT * min(excess, 5.0),
        "control_effort": -W["control_effort"] * DT * float(np.mean(a**2)),
        "control_rate": -W["control_rate"] * float(np.mean((a - a_prev) ** 2)),
        "success": W["success"] if reason == "success" else 0.0,
        "failure": -W["failure"] if reason in FAILURES else 0.0,
    }


def fly(env_id, state, actions):
    """Step from ``state`` with ``actions`` (one row per step, repeated last) until the end;
    check every term each step. Returns the set of terms seen non-zero and the end."""
    env = gym.make(env_id, reward=W).unwrapped
    env.reset(seed=0, options={"state": state})
    # the held commands as actions: 0 surfaces, throttle 2 * 0.5 - 1 = 0
    a_prev = np.zeros(env.action_space.shape)
    alt_min = float(env.flight[G.ALT])
    seen = set()
    for k in range(200):
        a = np.asarray(actions[min(k, len(actions) - 1)], dtype=float)
        _, r, te, tr, info = env.step(a)
        want = expected(env.flight, a, a_prev, alt_min, info["termination_reason"])
        got = info["reward_terms"]
        for name, value in want.items():
            assert got[name] == pytest.approx(value, rel=1e-9, abs=1e-15), (k, name)
        assert r == pytest.approx(sum(want.values()), rel=1e-9, abs=1e-15)
        seen |= {n for n, v in got.items() if v != 0.0}
        a_prev = np.clip(a, -1, 1)
        alt_min = min(alt_min, float(env.flight[G.ALT]))
        if te or tr:
            return seen, info["termination_reason"]
    return seen, "running"


LEVEL = {
    "V": 40.0,
    "alpha": math.radians(3.0),
    "theta": math.radians(3.0),
    "altitude": 1000.0,
    "throttle": 0.5,
}


def test_terms_of_a_banked_stalled_descent():
    """alpha 20 deg, gamma -15 deg, bank 40 deg, surfaces moving: every shaping term."""
    state = {
        "V": 32.0,
        "alpha": math.radians(20.0),
        "theta": math.radians(5.0),
        "phi": math.radians(40.0),
        "altitude": 1000.0,
        "throttle": 0.5,
    }
    acts = [[0.4, 0.6, -0.3, 0.9], [-0.8, 0.2, 0.5, 0.1], [1.7, -2.0, 0.0, -1.0]]  # last: clipped
    seen, _ = fly("GTMStallRecovery-v0", state, acts * 4)
    want = {
        "alpha_excess",
        "flight_path",
        "attitude",
        "altitude_loss",
        "control_effort",
        "control_rate",
    }
    assert want <= seen


def test_load_factor_term_in_a_hard_pull():
    state = {
        "V": 60.0,
        "alpha": math.radians(2.0),
        "theta": math.radians(2.0),
        "altitude": 1000.0,
        "throttle": 0.5,
    }
    seen, _ = fly("GTMStallRecoveryLongitudinal-v0", state, [[-1.0, 0.0]])
    assert "load_factor" in seen


def test_failure_term_at_the_altitude_floor():
    state = {"V": 40.0, "theta": -0.5, "altitude": 302.0, "throttle": 0.5}
    seen, reason = fly("GTMStallRecovery-v0", state, [[0.0, 0.0, 0.0, 0.0]])
    assert reason == "altitude_floor" and "failure" in seen


def test_success_term_after_the_hold():
    """Gentle level flight is recovered from the start: success after 3 s (60 steps)."""
    seen, reason = fly("GTMStallRecoveryLongitudinal-v0", LEVEL, [[0.0, 0.0]])
    assert reason == "success" and "success" in seen
