"""Runaway integration: caught inside the step, ended with the limit it crossed (issue 12)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import gtm_gym  # noqa: F401
from gtm_gym.dynamics import kernels as K

FULL_ID = "GTMStallRecovery-v0"
# A benign-looking state (found by a fuzz) whose seed-aero roll/yaw moments run away within
# one 5 ms physics step (p -3 -> 5e4 rad/s) after the agent step's second substep has
# already left the envelope (|phat| 0.31 > 0.107).
RUNAWAY_STATE = {"V": 36.5444, "alpha": 0.0209, "beta": -0.0884, "phi": -1.8985,
                 "theta": 0.1129, "p": 0.1975, "q": 0.0871, "r": -0.285, "altitude": 1083.0,
                 "xi": 0.1551, "eta": -0.1862, "zeta": 0.3958, "throttle": 0.476}  # fmt: skip
RUNAWAY_ACTION = np.array([-0.31048033, 0.64582151, 0.48216369, -0.67975139])


def _runaway_start():
    env = gym.make(FULL_ID).unwrapped
    env.reset(seed=0, options={"state": RUNAWAY_STATE})
    env._A0[:] = RUNAWAY_ACTION  # noqa: SLF001 (commands of this action, as the step sets them)
    from gtm_gym.envs import core

    core.apply_actions(core.FULL, env._A, env._U, env._setup.model.par, env._setup.cfg_array)  # noqa: SLF001
    return env, env._X[0].copy(), env._U[0].copy()  # noqa: SLF001


def test_integrator_rejects_a_runaway_step_and_stops_before_it():
    """The 7th physics step from this state runs away (old code: V 4e4 m/s, p 5e4 rad/s
    after it). The integrator must reject it, retry it in REFINE steps and stop at the last
    state that stays within the bail limits: finite, |rates| < RATE_BAIL_RAD_S, V < V_BAIL."""
    env, x, u = _runaway_start()
    st = np.empty(K.STEP_SCRATCH)
    m = env._setup.model  # noqa: SLF001
    a = m.aero
    flag = K.full_step(x, u, m.par, a.ints, a.vals, m.dints, m.dvals, a.alpha0,
                       a.blend_width_rad, False, False, m.dt, 10, m.method_id, st)  # fmt: skip
    assert flag == K.STOPPED
    assert np.isfinite(x).all()
    assert np.abs(x[K.FS.P : K.FS.R + 1]).max() < K.RATE_BAIL_RAD_S
    assert 0.0 < np.linalg.norm(x[K.FS.U : K.FS.W + 1]) < K.V_BAIL_MPS


def test_integrator_unchanged_when_nothing_runs_away():
    """A tame state: the step with the runaway check equals n single steps, bit for bit, and
    reports no stop."""
    env = gym.make(FULL_ID).unwrapped
    env.reset(seed=1, options={"state": {"V": 35.0, "alpha": 0.08}})
    m, a = env._setup.model, env._setup.model.aero  # noqa: SLF001
    x1, u = env._X[0].copy(), env._U[0].copy()  # noqa: SLF001
    x2 = x1.copy()
    st = np.empty(K.STEP_SCRATCH)
    args = (m.par, a.ints, a.vals, m.dints, m.dvals, a.alpha0, a.blend_width_rad, False, False,
            m.dt)  # fmt: skip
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
