"""A failed reset or set_state leaves the env exactly as it was; option types (issue 12)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import gtm_gym  # noqa: F401
from gtm_gym.envs.config import ConfigError

FULL_ID = "GTMStallRecovery-v0"
LONG_ID = "GTMStallRecoveryLongitudinal-v0"
BAD_OPTIONS = [
    {"state": {"altitude": 100.0}},  # below the altitude floor
    {"state": {"alpha": 2.0}},  # outside the envelope
    {"curriculum": 5},
    {"scenario": "stall", "curriculum": 5},  # the scenario must not stay either
    {"scenario": "nope"},
    {"scenario": None},
    {"scenario": ["stall"]},
    {"scenario": "/no/such/file.yaml"},
    {"curriculum": True},
    {"state": {"V": True}},
]


def _fingerprint(env) -> tuple:
    u = env.unwrapped
    return (
        u._buf.copy(),
        u._OBS.copy(),
        u._scenario_name,
        u._curriculum,
        u.np_random.bit_generator.state,
    )


def _continue(env, n: int = 20) -> list:
    rng = np.random.default_rng(0)
    out = []
    for _ in range(n):
        o, r, te, tr, _ = env.step(rng.uniform(-1, 1, env.action_space.shape))
        out.append((o.tobytes(), r, te, tr))
        if te or tr:
            out.append(("reset", env.reset()[0].tobytes()))
    return out


@pytest.mark.parametrize("options", BAD_OPTIONS, ids=repr)
def test_failed_reset_leaves_single_env_as_it_was(options):
    env = gym.make(FULL_ID, scenario="nose_low")
    ref = gym.make(FULL_ID, scenario="nose_low")
    for e in (env, ref):
        e.reset(seed=4)
        e.step(np.zeros(4))
    before = _fingerprint(env)
    with pytest.raises(ValueError):
        env.reset(seed=99, options=options)
    after = _fingerprint(env)
    assert np.array_equal(before[0], after[0], equal_nan=True)
    assert np.array_equal(before[1], after[1])
    assert before[2:] == after[2:]
    # the episode goes on as if the reset had not been tried, later resets included
    assert _continue(env, 200) == _continue(ref, 200)


@pytest.mark.parametrize(
    "options", [{"scenario": "nope"}, {"curriculum": 5}, {"scenario": "stall", "curriculum": -1}]
)
def test_failed_reset_leaves_vector_env_and_its_autoresets_as_they_were(options):
    venv = gym.make_vec(
        FULL_ID, num_envs=3, vectorization_mode="vector_entry_point", scenario="spiral"
    )
    ref = gym.make_vec(
        FULL_ID, num_envs=3, vectorization_mode="vector_entry_point", scenario="spiral"
    )
    venv.reset(seed=1)
    ref.reset(seed=1)
    with pytest.raises(ValueError):
        venv.reset(seed=50, options=options)
    rng = np.random.default_rng(2)
    for _ in range(150):  # autoresets keep drawing from spiral with the old generators
        a = rng.uniform(-1, 1, (3, 4))
        o1, r1, *_ = venv.step(a)
        o2, r2, *_ = ref.step(a)
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)


ROBUST = {
    "turbulence": "moderate",
    "randomize": "strong",
    "sensor_noise": "moderate",
    "observation_delay_steps": 1,
}


@pytest.mark.parametrize("env_id", [FULL_ID, LONG_ID])
def test_failed_reset_leaves_perturbation_state_as_it_was(env_id):
    """With every robustness argument on, the state also holds the perturbation draws,
    turbulence filter states, observation ring and the noise and draw generators: a reset
    that fails after its draws (a state outside the envelope, single env) or on a bad option
    (vector env) must leave all of them as they were, so the continuation is identical."""
    env, ref = (gym.make(env_id, scenario="nose_low", **ROBUST) for _ in range(2))
    for e in (env, ref):
        e.reset(seed=3)
        e.step(np.zeros(e.action_space.shape))
    with pytest.raises(ValueError):
        env.reset(seed=77, options={"state": {"alpha": 2.0}})
    assert _continue(env, 120) == _continue(ref, 120)
    venv, vref = (
        gym.make_vec(
            env_id,
            num_envs=3,
            vectorization_mode="vector_entry_point",
            scenario="nose_high",
            **ROBUST,
        )
        for _ in range(2)
    )
    venv.reset(seed=5)
    vref.reset(seed=5)
    with pytest.raises(ValueError):
        venv.reset(seed=60, options={"scenario": "stall", "curriculum": 2})
    rng = np.random.default_rng(3)
    for _ in range(120):
        a = rng.uniform(-1, 1, (3, *venv.single_action_space.shape))
        o1, r1, *_ = venv.step(a)
        o2, r2, *_ = vref.step(a)
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)


def test_failed_vector_reset_when_no_draw_is_valid_restores_everything():
    """A vector reset that fails inside the draws (here: no valid draw, forced by a
    sampler that always gives an outside-the-envelope state) leaves buffer, generators,
    scenario and episodes as they were."""
    venv = gym.make_vec(
        FULL_ID, num_envs=2, vectorization_mode="vector_entry_point", scenario="spiral", **ROBUST
    )
    venv.reset(seed=1)
    u = venv.unwrapped
    buf = u._buf.copy()
    states = [g.bit_generator.state for g in (*u._rngs, *u._prngs)]

    class _Bad:
        def sample(self, rng, curriculum):
            from gtm_gym.envs.scenarios import InitialCondition

            rng.random()
            return InitialCondition(
                scenario="bad",
                V_mps=35.0,
                alpha_rad=2.0,
                beta_rad=0.0,
                phi_rad=0.0,
                theta_rad=2.0,
                psi_rad=0.0,
                p_rad_s=0.0,
                q_rad_s=0.0,
                r_rad_s=0.0,
                altitude_m=1000.0,
                xi_rad=0.0,
                eta_rad=0.0,
                zeta_rad=0.0,
                throttle=0.3,
            )

    u._sampler = _Bad()
    with pytest.raises(RuntimeError, match="no valid draw"):
        venv.reset(seed=9)
    assert np.array_equal(u._buf, buf, equal_nan=True)
    assert [g.bit_generator.state for g in (*u._rngs, *u._prngs)] == states


def test_failed_vector_reset_with_bad_seed_changes_nothing():
    venv = gym.make_vec(LONG_ID, num_envs=2, vectorization_mode="vector_entry_point")
    obs, _ = venv.reset(seed=1)
    for bad in (-1, [1, 2, 3], [1.5, 2], True):
        with pytest.raises(ValueError, match="seed"):
            venv.reset(seed=bad)
    np.testing.assert_array_equal(venv.unwrapped._OBS, obs)


def test_set_state_checks_everything_before_writing():
    env = gym.make(FULL_ID).unwrapped
    env.reset(seed=0)
    env.step(np.zeros(4))
    good = env.get_state()
    before = _fingerprint(env)
    bad_states = [
        {**good, "OBS": np.zeros(3)},  # wrong shape, after X/U/... would have been written
        {**good, "X": [["nope"] * 18]},
        {**good, "scenario": "nope"},
        {**good, "rng": {"bit_generator": "nope"}},
        {k: v for k, v in good.items() if k != "curriculum"},
        {**good, "curriculum": 7.0},
        {**good, "X": good["X"] + 1.0, "G": np.zeros(3)},
    ]
    for bad in bad_states:
        with pytest.raises(ValueError):
            env.set_state(bad)
        after = _fingerprint(env)
        assert np.array_equal(before[0], after[0], equal_nan=True)
        assert np.array_equal(before[1], after[1])
        assert before[2:] == after[2:]
    env.set_state(good)  # and a good one still works


def test_numpy_scalars_accepted_and_bools_refused():
    env = gym.make(
        FULL_ID,
        agent_hz=np.float64(20.0),
        max_episode_seconds=np.int64(30),
        reward_weights={"failure": np.float32(5.0)},
    )
    env.reset(
        seed=0,
        options={
            "state": {"V": np.float32(30.0), "alpha": np.float64(0.1)},
            "curriculum": np.float32(0.5),
        },
    )
    with pytest.raises(ConfigError, match="agent_hz"):
        gym.make(FULL_ID, agent_hz=True)
    with pytest.raises(ValueError, match="'V'"):
        env.reset(options={"state": {"V": np.bool_(True)}})
    with pytest.raises(ConfigError, match="num_envs"):
        gym.make_vec(FULL_ID, num_envs=True, vectorization_mode="vector_entry_point")
    venv = gym.make_vec(FULL_ID, num_envs=np.int64(2), vectorization_mode="vector_entry_point")
    assert venv.num_envs == 2


def test_scenario_option_errors_name_the_problem(tmp_path):
    env = gym.make(FULL_ID)
    with pytest.raises(ConfigError, match="scenario"):
        env.reset(options={"scenario": None})
    with pytest.raises(ConfigError, match="scenario"):
        env.reset(options={"scenario": ["stall"]})
    with pytest.raises(ConfigError, match="cannot read"):
        env.reset(options={"scenario": str(tmp_path / "missing.yaml")})
    bad = tmp_path / "bad.yaml"
    bad.write_text("- a list\n")
    with pytest.raises(ConfigError, match="mapping"):
        env.reset(options={"scenario": str(bad)})


def test_non_utf8_config_and_overflowing_weights_are_config_errors(tmp_path):
    p = tmp_path / "cfg.yaml"
    p.write_bytes(b"scenario: st\xe4ll\n")
    with pytest.raises(ConfigError, match="UTF-8"):
        gym.make(FULL_ID, config=str(p))
    with pytest.raises(ConfigError, match="reward_weights.failure"):
        gym.make(FULL_ID, reward_weights={"failure": 1e308})
    with pytest.raises(ConfigError, match="reward.alpha_excess"):
        gym.make(FULL_ID, reward={"alpha_excess": 1e300})


def test_sb3_vec_env_refuses_any_action_shape_but_num_envs_by_action_dim():
    pytest.importorskip("stable_baselines3")
    from gtm_gym.envs.sb3 import make_sb3_vec_env

    venv = make_sb3_vec_env(FULL_ID, num_envs=8, seed=0)
    venv.reset()
    for shape in [(4, 8), (32,), (8, 4, 1), (1, 4), (8, 2)]:
        with pytest.raises(ValueError, match=r"\(8, 4\)"):
            venv.step(np.zeros(shape, np.float32))
    obs, *_ = venv.step(np.zeros((8, 4), np.float32))
    assert obs.shape == (8, 18)
