"""The native vector environments: equal to the single env, autoreset, and a random-action fuzz."""

from __future__ import annotations

import collections

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import gtm_gym  # noqa: F401  (registers the ids)
from gtm_gym.envs import ConfigError, GTMStallRecoveryLongitudinalVectorEnv
from gtm_gym.envs import scenarios as scen
from gtm_gym.envs.core import END_NAMES, G

FULL_ID = "GTMStallRecovery-v0"
LONG_ID = "GTMStallRecoveryLongitudinal-v0"
IDS = (FULL_ID, LONG_ID)
ENDS = set(END_NAMES) - {"running"}


def _make_vec(env_id, n, **kwargs):
    return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)


@pytest.mark.parametrize("env_id", IDS)
def test_vector_spaces_and_metadata(env_id):
    venv = _make_vec(env_id, 3)
    single = gym.make(env_id)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    assert venv.single_observation_space == single.observation_space
    assert venv.single_action_space == single.action_space
    assert venv.observation_space.shape == (3, *single.observation_space.shape)
    assert venv.action_space.shape == (3, *single.action_space.shape)
    obs, infos = venv.reset(seed=0)
    assert obs.dtype == np.float32 and venv.observation_space.contains(obs)
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.zeros((2, single.action_space.shape[0])))
    with pytest.raises(ValueError, match="finite"):
        venv.step(np.full(venv.action_space.shape, np.nan))
    with pytest.raises(ConfigError, match="bogus"):
        _make_vec(env_id, 2, bogus=1)
    with pytest.raises(ValueError, match="unknown"):
        venv.reset(options={"state": {}})


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("kwargs", [{}, {"action_mode": "delta", "observation": "sensor"}])
def test_vector_equals_single(env_id, kwargs):
    n, seed, n_steps = 4, 100, 200
    kwargs = dict(kwargs, max_episode_seconds=3.0)  # short episodes: several autoresets
    venv = _make_vec(env_id, n, **kwargs)
    singles = [gym.make(env_id, **kwargs) for _ in range(n)]
    obs, _ = venv.reset(seed=seed)
    for i, env in enumerate(singles):
        o, _ = env.reset(seed=seed + i)
        np.testing.assert_array_equal(obs[i], o)
    rng = np.random.default_rng(0)
    n_ends = collections.Counter()
    for _ in range(n_steps):
        actions = rng.uniform(-1.2, 1.2, size=venv.action_space.shape).astype(np.float32)
        obs, rew, term, trunc, infos = venv.step(actions)
        for i, env in enumerate(singles):
            o, r, te, tr, info = env.step(actions[i])
            assert (rew[i], term[i], trunc[i]) == (r, te, tr)
            assert infos["termination_reason"][i] == info["termination_reason"]
            for k, v in info["reward_terms"].items():
                assert infos["reward_terms"][k][i] == v
            if te or tr:
                n_ends[info["termination_reason"]] += 1
                assert infos["_final_obs"][i]
                np.testing.assert_array_equal(infos["final_obs"][i], o)
                m = infos["final_info"]["episode_metrics"]
                assert infos["final_info"]["_episode_metrics"][i]
                for key, value in info["episode_metrics"].items():
                    assert m[key][i] == value or (value != value and m[key][i] != m[key][i])
                # the last step's flight quantities and commands, from before the autoreset
                assert infos["final_info"]["_flight"][i] and infos["final_info"]["_commands"][i]
                for key, value in info["flight"].items():
                    assert infos["final_info"]["flight"][key][i] == value
                np.testing.assert_array_equal(
                    infos["final_info"]["commands"][i], env.unwrapped._U[0]
                )
                o, _ = env.reset()  # the vector env drew env i's next episode from its generator
            elif "_final_obs" in infos:
                assert not infos["_final_obs"][i]
            np.testing.assert_array_equal(obs[i], o)
    assert sum(n_ends.values()) >= n  # the autoreset was exercised
    assert "time_limit" in n_ends


def test_vector_seed_list_and_max_episode_steps():
    venv = _make_vec(FULL_ID, 2, max_episode_steps=30)
    env = gym.make(FULL_ID, max_episode_seconds=1.5)
    obs, _ = venv.reset(seed=[5, 9])
    o, _ = env.reset(seed=9)
    np.testing.assert_array_equal(obs[1], o)
    ended = np.zeros(2, dtype=bool)
    for _ in range(30):
        _, _, term, trunc, infos = venv.step(np.zeros((2, 4)))
        ended |= term | trunc
    assert ended.all()
    assert set(infos["termination_reason"]) <= ENDS


def test_vector_scenario_and_curriculum_options():
    venv = GTMStallRecoveryLongitudinalVectorEnv(num_envs=3)
    venv.reset(seed=0, options={"scenario": "nose_high", "curriculum": 0.0})
    np.testing.assert_allclose(venv._G[:, G.THETA], np.radians(25.0), rtol=0, atol=1e-12)


def _fuzz(env_id, scenario, n_envs, n_steps, seed):
    venv = _make_vec(env_id, n_envs, scenario=scenario)
    venv.reset(seed=seed)
    rng = np.random.default_rng(seed)
    ends = collections.Counter()
    steps = 0
    shape = venv.action_space.shape
    for _ in range(n_steps):
        actions = rng.uniform(-1.0, 1.0, size=shape)
        obs, rew, term, trunc, infos = venv.step(actions)
        steps += n_envs
        assert np.isfinite(obs).all() and np.isfinite(rew).all()
        done = term | trunc
        assert not (term & trunc).any()
        reasons = infos["termination_reason"]
        assert (reasons[~done] == "running").all()
        if done.any():
            assert np.isfinite(infos["final_obs"][done]).all()
            for r in reasons[done]:
                assert r in ENDS
                ends[str(r)] += 1
            assert (reasons[trunc] == "time_limit").all()
            assert (reasons[term] != "time_limit").all()
    return steps, ends


FUZZ_CASES = [(FULL_ID, "mixed", 256, 200)] + [
    (FULL_ID, n, 256, 60) for n in scen.available() if n != "mixed"
]
FUZZ_CASES += [(LONG_ID, "mixed", 256, 120)] + [
    (LONG_ID, n, 256, 60)
    for n in scen.available()
    if n != "mixed" and "longitudinal" in scen.load(n).variants
]
_FUZZ_TOTAL: dict = {"steps": 0, "ends": collections.Counter()}


@pytest.mark.parametrize(("env_id", "scenario", "n_envs", "n_steps"), FUZZ_CASES)
def test_random_action_fuzz(env_id, scenario, n_envs, n_steps, capsys):
    steps, ends = _fuzz(env_id, scenario, n_envs, n_steps, seed=len(scenario))
    _FUZZ_TOTAL["steps"] += steps
    _FUZZ_TOTAL["ends"].update(ends)
    with capsys.disabled():
        print(f"\n{env_id} {scenario}: {steps} steps, ends {dict(sorted(ends.items()))}")


def test_fuzz_total():
    """Runs after the fuzz cases (file order): at least 100 000 steps in all."""
    total = _FUZZ_TOTAL["steps"]
    if total == 0:
        pytest.skip("fuzz cases not run in this session")
    print(f"\nfuzz total: {total} env steps; histogram {dict(_FUZZ_TOTAL['ends'].most_common())}")
    assert total >= 100_000
    assert set(_FUZZ_TOTAL["ends"]) <= ENDS


@pytest.mark.parametrize("env_id", ["GTMStallRecovery-v0", "GTMStallRecoveryLongitudinal-v0"])
def test_parallel_step_equals_serial(env_id):
    """The threaded step gives the same numbers, bit for bit, as the serial one."""
    envs = [
        gym.make_vec(env_id, num_envs=96, vectorization_mode="vector_entry_point", parallel=p)
        for p in (False, True)
    ]
    rng = np.random.default_rng(3)
    outs = [env.reset(seed=11)[0] for env in envs]
    np.testing.assert_array_equal(outs[0], outs[1])
    for _ in range(60):  # with autoresets on the way
        a = rng.uniform(-1, 1, (96, *envs[0].single_action_space.shape))
        r0, r1 = (env.step(a) for env in envs)
        for x, y in zip(r0[:4], r1[:4], strict=True):
            np.testing.assert_array_equal(x, y)


def test_vector_pickle_round_trip():
    """A pickled vector env continues exactly, resets included: its state arrays are views of
    one buffer, and the views are rebuilt on unpickling (numpy would copy them apart)."""
    import pickle

    env = _make_vec(FULL_ID, 8)
    env.reset(seed=2)
    rng = np.random.default_rng(5)
    acts = rng.uniform(-1, 1, (80, 8, 4))
    for a in acts[:10]:
        env.step(a)
    clone = pickle.loads(pickle.dumps(env))
    ends = 0
    for a in acts[10:]:
        r0, r1 = env.step(a), clone.step(a)
        for x, y in zip(r0[:4], r1[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(r0[4]["reward_terms"]["attitude"],
                                      r1[4]["reward_terms"]["attitude"])  # fmt: skip
        ends += int(np.sum(r0[2] | r0[3]))
    assert ends > 0  # autoresets happened in both
