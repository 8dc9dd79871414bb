"""The recovery oracle: its symbolic model equals the simulator's, and its solutions replay.

Needs the ``oracle`` extra (casadi); skipped with a reason without it. The solves that take
longer than a few seconds are marked ``slow`` (run with ``-m slow``); a fast subset runs in CI.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import gtm_gym  # noqa: F401  (registers the environments)

ca = pytest.importorskip("casadi", reason="the oracle needs casadi: pip install 'gtm-gym[oracle]'")

from gtm_gym.dynamics import symbolic  # noqa: E402

LONG = "GTMStallRecoveryLongitudinal-v0"
FULL = "GTMStallRecovery-v0"


def _visited(env_id: str, n_episodes: int, n_steps: int, seed: int, **kwargs):
    """(model, states, commands): states an env visits under random actions, and random
    commands inside the control limits (the states the oracle's model is evaluated at)."""
    env = gym.make(env_id, **kwargs).unwrapped
    model = env._setup.model  # noqa: SLF001 (the env's own model, same settings)
    p = model.params
    rng = np.random.default_rng(seed)
    lo = [p.eta_min_rad, p.thrust_idle_n]
    hi = [p.eta_max_rad, p.thrust_max_n]
    if env_id == FULL:
        lo = [p.xi_min_rad, p.eta_min_rad, p.zeta_min_rad, p.thrust_idle_n]
        hi = [p.xi_max_rad, p.eta_max_rad, p.zeta_max_rad, p.thrust_max_n]
    states, commands = [], []
    for ep in range(n_episodes):
        env.reset(seed=seed + ep)
        for _ in range(n_steps):
            states.append(env._X[0].copy())  # noqa: SLF001
            # a little outside the limits too: the clips are part of the model
            commands.append(rng.uniform(np.array(lo) * 1.1, np.array(hi) * 1.1))
            _, _, term, trunc, _ = env.step(rng.uniform(-1, 1, env.action_space.shape))
            if term or trunc:
                break
    return model, np.array(states), np.array(commands)


CASES = [
    (LONG, {}),  # the 6-DoF table in symmetric flight (with its pitch-rate terms)
    (LONG, {"aero": "report-longitudinal"}),  # the Section III fit
    (LONG, {"blend_width_deg": 4.0, "params": "gtm_design"}),
    (LONG, {"integrator": "rk4", "surface_lag": False, "engine_lag": False}),
    (FULL, {}),
    (FULL, {"blend_width_deg": 4.0, "surface_lag": False}),
]


@pytest.mark.parametrize(("env_id", "kwargs"), CASES)
def test_symbolic_derivatives_equal_the_model(env_id, kwargs):
    """rhs(x, u) = model.derivatives(x, u) to 1e-10 relative (measured: ~1e-14; the same
    monomials summed in the same order, so only libm differences remain)."""
    model, X, U = _visited(env_id, 4, 25, seed=3, **kwargs)
    f = symbolic.functions(model, 1)["rhs"]
    for x, u in zip(X, U, strict=True):
        want = model.derivatives(x, u)
        got = np.array(f(x, u)).ravel()
        scale = np.maximum(np.abs(want), 1e-12 * np.abs(want).max())
        assert np.all(np.abs(got - want) <= 1e-10 * scale), (x, u, got - want)


@pytest.mark.parametrize(("env_id", "kwargs"), CASES)
def test_symbolic_interval_equals_the_model_step(env_id, kwargs):
    """One 20 Hz interval (ten 5 ms steps, servo rate limits, clips and engine lag as the
    kernels do them) equals ``model.step(x, u, n_sub=10)``. Tolerance per state entry,
    relative to max(|x|, 1): 1e-12 longitudinal (measured 3e-17), 1e-10 6-DoF (measured
    3e-12: the stiff rate dynamics of the 2018 fit amplify rounding differences)."""
    model, X, U = _visited(env_id, 3, 30, seed=5, **kwargs)
    env = gym.make(env_id, **kwargs).unwrapped
    n_sub = env._setup.n_sub  # noqa: SLF001
    assert n_sub == 10 or kwargs.get("physics_hz")
    f = symbolic.functions(model, n_sub)["step"]
    tol = 1e-10 if env_id == FULL else 1e-12
    for x, u in zip(X, U, strict=True):
        want = model.step(x, u, n_sub=n_sub)
        got = np.array(f(x, u)).ravel()
        assert np.all(np.abs(got - want) <= tol * np.maximum(np.abs(want), 1.0)), got - want


def test_symbolic_outputs_equal_the_env_flight_quantities():
    """The quantities the success and failure tests read (alpha, gamma, nz, qhat, ...) equal
    the env's ``info["flight"]`` at the same state (1e-12 relative)."""
    env = gym.make(LONG, scenario="nose_low").unwrapped
    f = symbolic.functions(env._setup.model, 10)["outputs"]  # noqa: SLF001
    names = {"V": "V_mps", "alpha": "alpha_rad", "gamma": "gamma_rad", "theta": "theta_rad",
             "q": "q_rad_s", "qhat": "qhat", "nz": "nz_g", "thrust_n": "thrust_n",
             "altitude": "altitude_m"}  # fmt: skip
    rng = np.random.default_rng(0)
    _, info = env.reset(seed=0)
    for _ in range(40):
        _, _, term, trunc, info = env.step(rng.uniform(-1, 1, 2))
        out = np.array(f(env._X[0], env._U[0])).ravel()  # noqa: SLF001
        for k, g in names.items():
            got = out[symbolic.OUTPUT_NAMES.index(k)]
            assert math.isclose(got, info["flight"][g], rel_tol=1e-12, abs_tol=1e-12), k
        if term or trunc:
            break
