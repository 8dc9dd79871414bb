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
from gtm_gym.envs.layout import END_NAMES, G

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
    # Gymnasium's default, so its vector wrappers and libraries assuming it work unmodified
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert venv.autoreset_mode is AutoresetMode.NEXT_STEP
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
    venv = _make_vec(env_id, n, autoreset_mode="same_step", **kwargs)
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


@pytest.mark.parametrize(
    ("mode", "expected"),
    [
        (AutoresetMode.SAME_STEP, AutoresetMode.SAME_STEP),
        ("NEXT_STEP", AutoresetMode.NEXT_STEP),
        ("next_step", AutoresetMode.NEXT_STEP),
        ("SameStep", AutoresetMode.SAME_STEP),
        ("disabled", AutoresetMode.DISABLED),
    ],
)
def test_autoreset_mode_argument(mode, expected):
    venv = _make_vec(LONG_ID, 2, autoreset_mode=mode)
    assert venv.autoreset_mode is expected
    assert venv.metadata["autoreset_mode"] is expected
    # the class default is untouched by an instance's choice
    assert type(venv).metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP


def test_autoreset_mode_refused_with_its_name():
    with pytest.raises(ConfigError, match="autoreset_mode"):
        _make_vec(LONG_ID, 2, autoreset_mode="sometimes")


def _ended_run(env_id, mode, n, seed, kwargs, n_steps, rng_seed=0):
    """Step a vector env in ``mode`` and the single envs s + i alongside, checking each step
    against Gymnasium's definition of the mode; returns the number of episode ends."""
    venv = _make_vec(env_id, n, autoreset_mode=mode, **kwargs)
    singles = [gym.make(env_id, **kwargs) for _ in range(n)]
    obs, _ = venv.reset(seed=seed)
    for i, env in enumerate(singles):
        np.testing.assert_array_equal(obs[i], env.reset(seed=seed + i)[0])
    rng = np.random.default_rng(rng_seed)
    pending = np.zeros(n, dtype=bool)  # ended at the previous step
    ends = 0
    for _ in range(n_steps):
        actions = rng.uniform(-1.0, 1.0, size=venv.action_space.shape).astype(np.float32)
        if mode == "disabled" and pending.any():
            with pytest.raises(RuntimeError, match="reset_mask"):
                venv.step(actions)
            obs, infos = venv.reset(options={"reset_mask": pending.copy()})
            for i in np.flatnonzero(pending):
                np.testing.assert_array_equal(obs[i], singles[i].reset()[0])
            pending[:] = False
        obs, rew, term, trunc, infos = venv.step(actions)
        for i, env in enumerate(singles):
            if pending[i]:  # NEXT_STEP: this step resets env i; its action is ignored
                o, _ = env.reset()
                assert (rew[i], term[i], trunc[i]) == (0.0, False, False)
                assert infos["termination_reason"][i] == "running"
                assert not infos.get("_episode_metrics", np.zeros(n, bool))[i]
                np.testing.assert_array_equal(obs[i], o)
                continue
            o, r, te, tr, info = env.step(actions[i])
            assert (rew[i], term[i], trunc[i]) == (r, te, tr)
            if not (te or tr):
                np.testing.assert_array_equal(obs[i], o)
                continue
            ends += 1
            if mode == "same_step":
                np.testing.assert_array_equal(infos["final_obs"][i], o)
                last = infos["final_info"]
                o, _ = env.reset()  # the returned observation starts the next episode
                np.testing.assert_array_equal(obs[i], o)
            else:
                assert "final_obs" not in infos and "final_info" not in infos
                np.testing.assert_array_equal(obs[i], o)  # the last observation itself
                last = infos
            assert last["_episode_metrics"][i] and last["_flight"][i] and last["_commands"][i]
            for key, value in info["episode_metrics"].items():
                got = last["episode_metrics"][key][i]
                assert got == value or (value != value and got != got)
            for key, value in info["flight"].items():
                assert last["flight"][key][i] == value
        pending = (term | trunc) if mode != "same_step" else pending
    return ends


@pytest.mark.parametrize("mode", ["next_step", "same_step", "disabled"])
@pytest.mark.parametrize("env_id", IDS)
def test_autoreset_modes_follow_gymnasium(env_id, mode):
    """Each mode's observation at an episode end, final_obs/final_info and the step after;
    env i seeded s equals a single env seeded s + i throughout."""
    ends = _ended_run(env_id, mode, 3, 40, {"max_episode_seconds": 2.0}, 140)
    assert ends >= 6  # 2 s episodes over 7 s: every env ended at least twice


def test_next_step_ignores_the_action_of_the_reset_step():
    outs = []
    for a in (-1.0, 1.0):
        venv = _make_vec(LONG_ID, 2, max_episode_seconds=1.0)
        venv.reset(seed=1)
        for _ in range(20):
            *_, term, trunc, _ = venv.step(np.zeros((2, 2)))
        assert (term | trunc).all()
        outs.append(venv.step(np.full((2, 2), a))[:2])
    np.testing.assert_array_equal(outs[0][0], outs[1][0])
    np.testing.assert_array_equal(outs[0][1], [0.0, 0.0])


def test_reset_mask_is_checked_and_resets_only_the_masked_envs():
    venv = _make_vec(LONG_ID, 3)
    obs0, _ = venv.reset(seed=0)
    for _ in range(5):
        obs, *_ = venv.step(np.zeros((3, 2)))
    obs2, _ = venv.reset(seed=[None, 7, None], options={"reset_mask": np.array([0, 1, 0], bool)})
    np.testing.assert_array_equal(obs2[[0, 2]], obs[[0, 2]])
    np.testing.assert_array_equal(obs2[1], gym.make(LONG_ID).reset(seed=7)[0])
    for bad, err in [
        ([True, False, True], TypeError),
        (np.zeros(3, bool), ValueError),
        (np.ones(2, bool), ValueError),
        (np.ones(3, int), TypeError),
    ]:
        with pytest.raises(err, match="reset_mask"):
            venv.reset(options={"reset_mask": bad})


def test_gymnasium_vector_wrappers_work_in_the_default_mode():
    """NormalizeObservation (which refuses anything but NEXT_STEP), FlattenObservation and
    RecordEpisodeStatistics on the native env: the running statistics are those of the raw
    observations of a twin env (reset observations included), episodes are counted once."""
    from gymnasium.wrappers.vector import (
        FlattenObservation,
        NormalizeObservation,
        RecordEpisodeStatistics,
    )

    n, kw = 4, {"max_episode_seconds": 2.0}
    venv = RecordEpisodeStatistics(
        NormalizeObservation(FlattenObservation(_make_vec(LONG_ID, n, **kw)))
    )
    twin = _make_vec(LONG_ID, n, **kw)
    obs, _ = venv.reset(seed=0)
    raw = [twin.reset(seed=0)[0]]
    rng = np.random.default_rng(0)
    episodes = 0
    for _ in range(100):
        a = rng.uniform(-1, 1, (n, 2))
        obs, _, term, trunc, infos = venv.step(a)
        raw.append(twin.step(a)[0])
        if "_episode" in infos:
            episodes += int(infos["_episode"].sum())
            # 2 s at 20 Hz is the longest episode: the reset step is not counted in it
            assert (infos["episode"]["l"][infos["_episode"]] <= 40).all()
    assert episodes >= n
    rms = venv.env.obs_rms
    x = np.concatenate(raw).astype(np.float64)
    # float32 running sums over 404 rows: agreement to ~1e-5 relative
    np.testing.assert_allclose(rms.mean, x.mean(axis=0), rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(rms.var, x.var(axis=0), rtol=1e-3, atol=1e-6)
    expect = (raw[-1] - rms.mean) / np.sqrt(rms.var + venv.env.epsilon)
    np.testing.assert_allclose(obs, expect, rtol=1e-5, atol=1e-5)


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
    venv = _make_vec(env_id, n_envs, scenario=scenario, autoreset_mode=AutoresetMode.SAME_STEP)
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


@pytest.mark.parametrize(("env_id", "scenario", "n_envs", "n_steps"), FUZZ_CASES)
def test_random_action_fuzz(env_id, scenario, n_envs, n_steps, capsys):
    steps, ends = _fuzz(env_id, scenario, n_envs, n_steps, seed=len(scenario))
    assert steps == n_envs * n_steps
    with capsys.disabled():
        print(f"\n{env_id} {scenario}: {steps} steps, ends {dict(sorted(ends.items()))}")


def test_fuzz_total():
    """The fuzz cases cover every scenario of both variants, 100 000 env steps or more in all
    (each case checks its own steps and ends; this needs no other test to have run)."""
    total = sum(n_envs * n_steps for _, _, n_envs, n_steps in FUZZ_CASES)
    assert total >= 100_000
    for env_id, variant in ((FULL_ID, "full"), (LONG_ID, "longitudinal")):
        want = {n for n in scen.available() if variant in scen.load(n).variants}
        assert {s for e, s, _, _ in FUZZ_CASES if e == env_id} == want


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
        np.testing.assert_array_equal(
            r0[4]["reward_terms"]["attitude"], r1[4]["reward_terms"]["attitude"]
        )
        ends += int(np.sum(r0[2] | r0[3]))
    assert ends > 0  # autoresets happened in both


@pytest.mark.parametrize("mode", ["next_step", "same_step"])
def test_minimal_info_vector(mode):
    """info="minimal": no per-step keys, only the autoreset keys and episode_metrics at ends;
    the numbers are those of the full-info env."""
    kw = {"max_episode_seconds": 1.0, "autoreset_mode": mode}
    full, lean = _make_vec(LONG_ID, 3, **kw), _make_vec(LONG_ID, 3, info="minimal", **kw)
    np.testing.assert_array_equal(full.reset(seed=2)[0], lean.reset(seed=2)[0])
    ends = 0
    for _ in range(45):
        a = np.zeros((3, 2))
        f, m = full.step(a), lean.step(a)
        for x, y in zip(f[:4], m[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        done = f[2] | f[3]
        if not done.any():
            assert m[4] == {}
            continue
        ends += 1
        last_f = f[4]["final_info"] if mode == "same_step" else f[4]
        last_m = m[4]["final_info"] if mode == "same_step" else m[4]
        assert set(last_m) == {"episode_metrics", "_episode_metrics"}
        expected = {"final_obs", "_final_obs", "final_info", "_final_info"}
        assert set(m[4]) == (expected if mode == "same_step" else set(last_m))
        for i in np.flatnonzero(done):
            for key, value in last_f["episode_metrics"].items():
                got = last_m["episode_metrics"][key][i]
                assert got == value[i] or (got != got and value[i] != value[i]), key
    assert ends >= 2
