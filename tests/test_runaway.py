"""Runaway integration: caught inside the step, ended with the limit it crossed (issue 12)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import gtm_gym  # noqa: F401
from gtm_gym.dynamics import frames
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
    # the model's own kernel arguments (par, tables, alpha0, blend width)
    flag = K.full_step(x, u, *m._step_consts, False, False, m.dt, 10, m.method_id, st)
    assert flag == K.STOPPED
    assert np.isfinite(x).all()
    assert np.abs(x[K.FS.P : K.FS.R + 1]).max() < K.RATE_BAIL_RAD_S
    assert 0.0 < np.linalg.norm(x[K.FS.U : K.FS.W + 1]) < K.V_BAIL_MPS


def test_integrator_unchanged_when_nothing_runs_away():
    """A tame state: the step with the runaway check equals n single steps, bit for bit, and
    reports no stop."""
    env = gym.make(FULL_ID).unwrapped
    env.reset(seed=1, options={"state": {"V": 35.0, "alpha": 0.08}})
    m = env._setup.model
    x1, u = env._X[0].copy(), env._U[0].copy()
    x2 = x1.copy()
    st = np.empty(K.STEP_SCRATCH)
    args = (*m._step_consts, False, False, m.dt)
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


# Two starts found by benchmarks/fuzz.py (uniform random actions, 6-DoF, vector env row
# states: full state, action) that ended non_finite with one level of refinement: from
# each, the seed fit gives roll accelerations of ~1e6 rad/s^2 (beta -13 and -7 deg), which
# a 5 ms step and its 8 refined steps cannot follow; a reference integration in 1.2 us
# steps stays bounded (nose_low: in the envelope for the whole agent step; high_bank: leaves
# it through |p_hat| > 0.107 within 6 us).
FUZZ_STARTS = {
    "high_bank": (
        [
            45.75150181652002,
            1.3786077827270258,
            1018.7799263392691,
            39.81427515112788,
            -9.780340843600557,
            0.5696845909778412,
            0.7507191670074127,
            -0.6602820963160733,
            -0.006520808666079144,
            -0.020143600137230287,
            -2.2713367529644657,
            0.1327479962238171,
            3.8271386208705707,
            -0.23178329681029494,
            -0.25570130311168754,
            0.3624863868213641,
            61.88874453119673,
            10.246599078277338,
        ],
        [-0.8639473671003115, 0.6960437831949284, -0.5317539352725638, -0.21484874403657384],
    ),
    "nose_low": (
        [
            12.177917459510844,
            0.3238280394297667,
            900.5698483631343,
            56.202586584077046,
            -6.89723468968538,
            2.78531345079866,
            0.9482445165243268,
            -0.23575436942899264,
            -0.20728040309857232,
            -0.0478230976409643,
            -5.285871088405896,
            -0.011957146152498141,
            -0.0363496854751888,
            -0.24670654966956979,
            -0.04103917985286239,
            0.49735576226166256,
            150.9411996672976,
            -6.075826746853406,
        ],
        [0.005290999147617326, 0.8197042075669816, -0.5463283368026328, -0.04736055515985371],
    ),
}


@pytest.mark.parametrize("scenario", sorted(FUZZ_STARTS))
def test_fuzz_found_runaways_are_followed_not_non_finite(scenario):
    """From each start the agent step must not end non_finite (old code: the integrator
    stopped inside every limit, so the episode ended non_finite): the deeper refinement
    follows it, and the step either goes on or ends with a named limit; the observation
    stays finite and the body rates below the bail limit."""
    x, a = FUZZ_STARTS[scenario]
    env = gym.make(FULL_ID, scenario=scenario)
    env.reset(seed=0)
    env.unwrapped._X[0] = x
    obs, r, te, tr, info = env.step(np.array(a))
    reason = info.get("termination_reason", "running")
    assert reason != "non_finite"
    assert not te or reason.startswith(("envelope_", "load_factor", "altitude", "overspeed"))
    f = info["flight"]
    assert max(abs(f["p_rad_s"]), abs(f["q_rad_s"]), abs(f["r_rad_s"])) < K.RATE_BAIL_RAD_S
    assert np.isfinite(obs).all() and np.isfinite(r) and np.abs(obs).max() < 15.0


def _air(wind_n_mps=0.0, gust_w_mps=0.0):
    """Wind constants and an atmosphere state: a steady north wind and a held vertical
    gust (the same at both knots of the agent step)."""
    wc = np.zeros(K.WC.N)
    wc[K.WC.WN] = wind_n_mps
    t = np.zeros(K.T.N)
    t[K.T.G0 + 2] = t[K.T.G1 + 2] = gust_w_mps
    return wc, t


def test_moving_air_is_the_still_air_integrator():
    """One integrator: in air that does not move, the moving-air step equals the still-air
    step bit for bit, the runaway stop included (so the catch covers both)."""
    env, x, u = _runaway_start()
    m = env._setup.model
    args = (*m._step_consts, False, False, m.dt, 10, m.method_id)
    st = np.empty(K.STEP_SCRATCH)
    x1, x2 = x.copy(), x.copy()
    f1 = K.full_step(x1, u, *args, st)
    f2 = K.full_step_wind(x2, u, *args, st, True, *_air(), 0, 10)
    assert f1 == f2 == K.STOPPED
    assert np.array_equal(x1, x2)


def test_runaway_in_moving_air_is_caught():
    """The runaway start carried by a steady 8 m/s wind (the same motion relative to the air,
    so the same runaway): the moving-air step rejects the runaway step and stops before it
    (the old moving-air integrator had no catch and returned the runaway state)."""
    env, x, u = _runaway_start()
    m = env._setup.model
    st = np.empty(K.STEP_SCRATCH)
    wind = np.array([8.0, 0.0, 0.0])  # north, east, down
    wc, t = _air(wind_n_mps=wind[0])
    q0, q1, q2, q3 = x[K.FS.Q0 : K.FS.Q3 + 1]
    R = np.array(frames.dcm_terms(q0, q1, q2, q3)).reshape(3, 3)
    x[K.FS.U : K.FS.W + 1] += R.T @ wind  # inertial = air-relative + wind
    flag = K.full_step_wind(
        x,
        u,
        *m._step_consts,
        False,
        False,
        m.dt,
        10,
        m.method_id,
        st,
        True,
        wc,
        t,
        0,
        10,
    )
    assert flag == K.STOPPED
    assert np.isfinite(x).all()
    assert np.abs(x[K.FS.P : K.FS.R + 1]).max() < K.RATE_BAIL_RAD_S
    assert 0.0 < np.linalg.norm(x[K.FS.U : K.FS.W + 1]) < K.V_BAIL_MPS


def test_perturbed_runaway_ends_with_a_limit_reason():
    """The runaway start in a steady wind, with sensor noise and delay: the env step ends with
    the limit it crossed, never non_finite, with a finite observation and reward and sane
    rates (the moving-air step before the runaway catch returned p = -137 rad/s,
    V = 1018 m/s from here)."""
    env = gym.make(
        FULL_ID,
        wind={"speed_mps": 6.0, "direction_deg": 30.0},
        sensor_noise="moderate",
        observation_delay_steps=1,
    )
    env.reset(seed=0, options={"state": RUNAWAY_STATE})
    obs, r, te, tr, info = env.step(RUNAWAY_ACTION)
    assert te and not tr
    assert info["termination_reason"].startswith("envelope_")
    assert np.isfinite(obs).all() and np.isfinite(r)
    f = info["flight"]
    assert max(abs(f["p_rad_s"]), abs(f["q_rad_s"]), abs(f["r_rad_s"])) < K.RATE_BAIL_RAD_S
    assert f["groundspeed_mps"] < K.V_BAIL_MPS
