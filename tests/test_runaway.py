"""Runaway integration: caught inside the step, ended with the limit it crossed (issue 12)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import gtm_gym  # noqa: F401
from gtm_gym.dynamics import kernels as K

FULL_ID = "GTMStallRecovery-v0"
# A benign-looking state (found by a fuzz) whose seed-aero roll/yaw moments run away within
# one 5 ms physics step (p -3 -> 5e4 rad/s) after the agent step's second substep has
# already left the envelope (|phat| 0.31 > 0.107).
RUNAWAY_STATE = {
    "V": 36.5444,
    "alpha": 0.0209,
    "beta": -0.0884,
    "phi": -1.8985,
    "theta": 0.1129,
    "p": 0.1975,
    "q": 0.0871,
    "r": -0.285,
    "altitude": 1083.0,
    "xi": 0.1551,
    "eta": -0.1862,
    "zeta": 0.3958,
    "throttle": 0.476,
}
RUNAWAY_ACTION = np.array([-0.31048033, 0.64582151, 0.48216369, -0.67975139])


def _runaway_start():
    env = gym.make(FULL_ID).unwrapped
    env.reset(seed=0, options={"state": RUNAWAY_STATE})
    env._A0[:] = RUNAWAY_ACTION
    from gtm_gym.envs import core

    core.apply_actions(core.FULL, env._A, env._U, env._PAR, env._setup.cfg_array)
    return env, env._X[0].copy(), env._U[0].copy()


def test_integrator_rejects_a_runaway_step_and_stops_before_it():
    """The 7th physics step from this state runs away (old code: V 4e4 m/s, p 5e4 rad/s
    after it). The integrator must reject it, retry it in REFINE steps and stop at the last
    state that stays within the bail limits: finite, |rates| < RATE_BAIL_RAD_S, V < V_BAIL."""
    env, x, u = _runaway_start()
    st = np.empty(K.STEP_SCRATCH)
    m = env._setup.model
    a = m.aero
    flag = K.full_step(
        x,
        u,
        m.par,
        a.ints,
        a.vals,
        m.dints,
        m.dvals,
        a.alpha0,
        a.blend_width_rad,
        False,
        False,
        m.dt,
        10,
        m.method_id,
        st,
    )
    assert flag == K.STOPPED
    assert np.isfinite(x).all()
    assert np.abs(x[K.FS.P : K.FS.R + 1]).max() < K.RATE_BAIL_RAD_S
    assert 0.0 < np.linalg.norm(x[K.FS.U : K.FS.W + 1]) < K.V_BAIL_MPS


def test_integrator_unchanged_when_nothing_runs_away():
    """A tame state: the step with the runaway check equals n single steps, bit for bit, and
    reports no stop."""
    env = gym.make(FULL_ID).unwrapped
    env.reset(seed=1, options={"state": {"V": 35.0, "alpha": 0.08}})
    m, a = env._setup.model, env._setup.model.aero
    x1, u = env._X[0].copy(), env._U[0].copy()
    x2 = x1.copy()
    st = np.empty(K.STEP_SCRATCH)
    args = (
        m.par,
        a.ints,
        a.vals,
        m.dints,
        m.dvals,
        a.alpha0,
        a.blend_width_rad,
        False,
        False,
        m.dt,
    )
    assert K.full_step(x1, u, *args, 10, m.method_id, st) == 0
    for _ in range(10):
        assert K.full_step(x2, u, *args, 1, m.method_id, st) == 0
    assert np.array_equal(x1, x2)


def test_runaway_step_ends_with_the_limit_it_crossed():
    """The env step from the runaway state ends with an envelope reason, never non_finite,
    with finite observation and reward."""
    env = gym.make(FULL_ID)
    env.reset(seed=0, options={"state": RUNAWAY_STATE})
    obs, r, te, tr, info = env.step(RUNAWAY_ACTION)
    assert te and not tr
    assert info["termination_reason"].startswith("envelope_")
    assert np.isfinite(obs).all() and np.isfinite(r)
    assert abs(info["flight"]["p_rad_s"]) < K.RATE_BAIL_RAD_S


def test_failed_step_ends_at_the_crossing_not_after_the_runaway():
    """From RUNAWAY_STATE the second of the agent step's ten physics steps leaves the
    envelope (|phat| 0.31 > 0.107, p -10.9 rad/s); the rest of the step runs away (old code:
    p 5e4 rad/s, nz 9e5 g at the end of the step). The episode must end with the state of
    that crossing: envelope_phat, p within 1 % of -10.89 rad/s, V near 36.6 m/s."""
    env = gym.make(FULL_ID)
    env.reset(seed=0, options={"state": RUNAWAY_STATE})
    obs, r, te, tr, info = env.step(RUNAWAY_ACTION)
    f = info["flight"]
    assert te and info["termination_reason"] == "envelope_phat"
    assert f["p_rad_s"] == pytest.approx(-10.89, rel=0.01)
    assert f["V_mps"] == pytest.approx(36.6, abs=0.1)
    assert abs(f["nz_g"]) < 2.5
    assert np.abs(obs).max() < 15.0  # p in rad/s is the largest entry
    m = info["episode_metrics"]
    assert -1.0 <= m["nz_min"] <= m["nz_max"] <= 2.5


def test_failed_step_in_moving_air_ends_at_the_crossing():
    """The same start in moving air (a 2 m/s steady wind: the moving-air integrator): the
    step is caught and ends at the crossing too (old code: the moving-air step had no
    runaway catch and ran on to p ~5e4 rad/s, ending non_finite or with the peaks of the
    runaway). The light wind moves the crossing little: p within 5 % of -10.89 rad/s."""
    env = gym.make(FULL_ID, wind={"speed_mps": 2.0, "direction_deg": 90.0})
    env.reset(seed=0, options={"state": RUNAWAY_STATE})
    obs, r, te, tr, info = env.step(RUNAWAY_ACTION)
    f = info["flight"]
    assert te and info["termination_reason"].startswith("envelope_")
    assert f["p_rad_s"] == pytest.approx(-10.89, rel=0.05)
    assert abs(f["nz_g"]) < 2.5
    assert np.isfinite(obs).all() and np.isfinite(r) and np.abs(obs).max() < 15.0
    m = info["episode_metrics"]
    assert -1.0 <= m["nz_min"] <= m["nz_max"] <= 2.5
