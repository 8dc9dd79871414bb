"""The envs' public read-only views: flight, commands, reward_terms, episode."""

from __future__ import annotations

import copy
import math
import pickle

import gymnasium as gym
import numpy as np
import pytest

import gtm_gym  # noqa: F401
from gtm_gym.dynamics import FC, LC, Parameters
from gtm_gym.envs.layout import G_NAMES, TERM, TERM_NAMES, G


def _single(env_id="GTMStallRecovery-v0", **kw):
    return gym.make(env_id, **kw).unwrapped


def test_single_views_match_info_and_stay_live():
    env = _single()
    obs, info = env.reset(seed=4)
    flight, commands, terms = env.flight, env.commands, env.reward_terms
    assert flight.shape == (G.N,) and commands.shape == (FC.N,) and terms.shape == (TERM.N,)
    assert env.flight_names == G_NAMES and env.reward_term_names == TERM_NAMES
    assert env.command_names == ("xi_rad", "eta_rad", "zeta_rad", "thrust_n")
    assert dict(zip(G_NAMES, flight.tolist(), strict=True)) == info["flight"]
    assert not terms.any()  # nothing accumulated before the first step
    ep = env.episode
    assert (ep.time_s, ep.step, ep.max_steps) == (0.0, 0, 600)  # 30 s at 20 Hz
    assert ep.initial_condition.as_dict() == info["initial_condition"]
    rng = np.random.default_rng(0)
    for k in range(1, 6):
        a = rng.uniform(-1, 1, 4)
        _, _, _, _, info = env.step(a)
        # the same arrays (views), now showing the new state
        assert dict(zip(G_NAMES, flight.tolist(), strict=True)) == info["flight"]
        assert dict(zip(TERM_NAMES, terms.tolist(), strict=True)) == info["reward_terms"]
        assert env.episode.step == k and env.episode.time_s == info["time_s"]
        # absolute action map: +a -> a * max deflection, -a -> a * |min| (0 -> 0)
        p = Parameters.seed()  # the set cunis2018, the default model, is meant for
        want = a[1] * p.eta_max_rad if a[1] >= 0 else -a[1] * p.eta_min_rad
        assert commands[FC.ETA] == pytest.approx(want, rel=1e-12)
        assert commands[FC.THRUST] == pytest.approx(
            p.thrust_idle_n + 0.5 * (a[3] + 1) * (p.thrust_max_n - p.thrust_idle_n), rel=1e-12
        )
    assert info["flight"]["altitude_m"] == flight[G.ALT]


@pytest.mark.parametrize("name", ["flight", "commands", "reward_terms"])
def test_views_cannot_be_written(name):
    env = _single()
    env.reset(seed=0)
    before = env.get_state()
    with pytest.raises(ValueError, match="read-only"):
        getattr(env, name)[0] = 1.0
    np.testing.assert_array_equal(env.get_state()["G"], before["G"])


def test_episode_status_is_frozen():
    env = _single()
    env.reset(seed=0)
    with pytest.raises(AttributeError):
        env.episode.step = 3  # type: ignore[misc]


@pytest.mark.parametrize("clone", [copy.deepcopy, lambda e: pickle.loads(pickle.dumps(e))])
def test_views_follow_a_copied_env(clone):
    """A copy's views show the copy's state, not the original's."""
    env = _single("GTMStallRecoveryLongitudinal-v0")
    env.reset(seed=2)
    other = clone(env)
    other.step(np.array([1.0, 1.0]))
    assert other.episode.step == 1 and env.episode.step == 0
    assert other.flight[G.ALT] != env.flight[G.ALT] or other.flight[G.V] != env.flight[G.V]
    assert other.commands.shape == (LC.N,) and other.commands[LC.ETA] != env.commands[LC.ETA]


def test_vector_views():
    n = 3
    venv = gym.make_vec(
        "GTMStallRecoveryLongitudinal-v0", num_envs=n, vectorization_mode="vector_entry_point"
    ).unwrapped
    venv.reset(seed=10)
    assert venv.flight.shape == (n, G.N) and venv.commands.shape == (n, LC.N)
    assert venv.reward_terms.shape == (n, TERM.N)
    ep = venv.episode
    assert ep.max_steps == 600 and ep.step.tolist() == [0] * n and len(ep.initial_condition) == n
    for i in range(n):  # env i reset with seed s is the single env reset with seed s + i
        single = _single("GTMStallRecoveryLongitudinal-v0")
        _, info = single.reset(seed=10 + i)
        np.testing.assert_array_equal(venv.flight[i], single.flight)
        assert ep.initial_condition[i].as_dict() == info["initial_condition"]
    _, _, _, _, infos = venv.step(np.zeros((n, 2)))
    for name in TERM_NAMES:
        np.testing.assert_array_equal(
            venv.reward_terms[:, TERM_NAMES.index(name)], infos["reward_terms"][name]
        )
    assert venv.episode.step.tolist() == [1] * n
    assert venv.episode.time_s.tolist() == [0.05] * n
    with pytest.raises(ValueError, match="read-only"):
        venv.episode.time_s[0] = 0.0
    with pytest.raises(ValueError, match="read-only"):
        venv.flight[0, G.ALT] = 0.0


def test_views_are_documented_angles_in_rad():
    env = _single(scenario="high_bank")
    _, info = env.reset(seed=1)
    assert math.degrees(abs(env.flight[G.PHI])) > 30.0  # high_bank starts banked beyond 30 deg
    assert env.flight[G.PHI] == info["flight"]["phi_rad"]


def test_model_state_setup_and_step_past_end():
    """The oracle's needs, without private attributes: the integrator state (read-only), the
    resolved setup, and a step that goes on past the episode's end with the env's kernel."""
    env = gym.make("GTMStallRecoveryLongitudinal-v0").unwrapped
    env.reset(seed=0, options={"state": {"altitude_m": 310.0, "theta_deg": -30.0}})
    assert env.model_state.shape == (env.setup.model.n_state,)
    with pytest.raises(ValueError):
        env.model_state[0] = 1.0
    dive = np.array([-1.0, -1.0], dtype=np.float32)
    ref = gym.make("GTMStallRecoveryLongitudinal-v0").unwrapped
    ref.reset(seed=0, options={"state": {"altitude_m": 310.0, "theta_deg": -30.0}})
    codes = []
    while True:  # step() ends at the altitude floor ...
        obs_ref, _, term, trunc, info = ref.step(dive)
        obs, code = env.step_past_end(dive)
        np.testing.assert_array_equal(obs, obs_ref)  # ... and is the same step till then
        codes.append(code)
        if term or trunc:
            break
    assert info["termination_reason"] == "altitude_floor"
    with pytest.raises(RuntimeError):
        ref.step(dive)
    before = env.model_state.copy()
    obs, code = env.step_past_end(dive)  # ... step_past_end goes on
    assert not np.array_equal(env.model_state, before) and np.isfinite(obs).all()
    with pytest.raises(ValueError, match="shape"):
        env.step_past_end(np.zeros(3))
