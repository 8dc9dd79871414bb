"""``observation_history=k``: the observation stacks the last k frames, newest first, in the
single env, the vector env and through the sensors (noise, delay); the evaluation tools fly
a policy with its training run's value."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
import yaml

import gtm_gym  # noqa: F401  (registers the ids)
from gtm_gym.envs import ConfigError
from gtm_gym.policies import observation_kwargs

FULL_ID = "GTMStallRecovery-v0"
LONG_ID = "GTMStallRecoveryLongitudinal-v0"
SENSORS = {"sensor_noise": "moderate", "observation_delay_steps": 2, "turbulence": "light"}


def _fly(env, seed, n, rng_seed=0):
    """(observations, rewards, ends) of ``n`` small random actions from a reset."""
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(rng_seed)
    out, rew, ends = [obs], [], []
    for _ in range(n):
        a = rng.uniform(-0.2, 0.2, env.action_space.shape).astype(np.float32)
        obs, r, te, tr, _ = env.step(a)
        out.append(obs)
        rew.append(r)
        ends.append((te, tr))
        if te or tr:
            break
    return out, rew, ends


@pytest.mark.parametrize("env_id", [FULL_ID, LONG_ID])
@pytest.mark.parametrize("kwargs", [{}, SENSORS], ids=["exact", "sensors"])
def test_frames_are_the_earlier_observations(env_id, kwargs):
    """Frame a of step t is, exactly, the one-frame observation of step t - a (the first
    observation before the reset's); the flight itself is unchanged (same rewards, ends)."""
    k = 3
    one, rew1, ends1 = _fly(gym.make(env_id, **kwargs), 5, 60)
    env = gym.make(env_id, observation_history=k, **kwargs)
    stacked, rew, ends = _fly(env, 5, 60)
    m = one[0].shape[0]
    assert env.observation_space.shape == (k * m,)
    assert rew == rew1 and ends == ends1
    for t, o in enumerate(stacked):
        for a in range(k):
            assert (o[a * m : (a + 1) * m] == one[max(t - a, 0)]).all(), (t, a)


def test_names_say_the_frame_age():
    env = gym.make(FULL_ID, observation_history=2)
    names = env.unwrapped.observation_names
    m = len(gym.make(FULL_ID).unwrapped.observation_names)
    assert len(names) == 2 * m and len(set(names)) == 2 * m
    assert names[m:] == tuple(f"{n}_t-1" for n in names[:m])


def test_vector_env_matches_single_envs_and_survives_pickling():
    """Aircraft i of a vector env with seed s flies as a single env with seed s + i, history
    included; a pickled copy continues bit for bit."""
    kw = {"observation_history": 4, **SENSORS}
    venv = gym.make_vec(FULL_ID, num_envs=3, vectorization_mode="vector_entry_point", **kw)
    single = gym.make(FULL_ID, **kw)
    obs_v, _ = venv.reset(seed=11)
    obs_s, _ = single.reset(seed=13)
    assert (obs_v[2] == obs_s).all()
    rng = np.random.default_rng(1)
    for _ in range(15):
        a = rng.uniform(-0.2, 0.2, (3, 4)).astype(np.float32)
        obs_v, *_ = venv.step(a)
        obs_s, *_ = single.step(a[2])
        assert (obs_v[2] == obs_s).all()
    copy = pickle.loads(pickle.dumps(venv))
    a = rng.uniform(-0.2, 0.2, (3, 4)).astype(np.float32)
    assert (copy.step(a)[0] == venv.step(a)[0]).all()


def test_state_round_trip_keeps_the_history():
    env = gym.make(FULL_ID, observation_history=3).unwrapped
    env.reset(seed=2)
    for _ in range(5):
        env.step(np.zeros(4, np.float32))
    state = env.get_state()
    a = np.full(4, 0.1, np.float32)
    want = env.step(a)[0]
    env.step(a)
    env.set_state(state)
    assert (env.step(a)[0] == want).all()


@pytest.mark.parametrize("bad", [0, 9, 2.5, True, "4", None])
def test_bad_history_is_refused_with_its_range(bad):
    with pytest.raises(ConfigError, match=r"observation_history must be an integer in \[1, 8\]"):
        gym.make(FULL_ID, observation_history=bad)


def _fake_run(tmp_path, env_kwargs):
    (tmp_path / "config.yaml").write_text(yaml.safe_dump({"env_kwargs": env_kwargs}))
    (tmp_path / "model.zip").write_bytes(b"")
    return tmp_path


def test_evaluation_flies_the_training_observation(tmp_path):
    """The evaluator adds the run's observation arguments, keeps the rest of the suite's, and
    refuses a suite that sets another history (its observations would mean other things)."""
    from agents.evaluate import with_policy_observation

    run = _fake_run(tmp_path, {"observation_history": 4, "randomize": "strong", "aero": "x"})
    assert observation_kwargs(run) == {"observation_history": 4}
    assert with_policy_observation(str(run), {"aero": "cunis2019"}) == {
        "aero": "cunis2019",
        "observation_history": 4,
    }
    assert with_policy_observation(str(run), {"observation_history": 4}) == {
        "observation_history": 4
    }
    with pytest.raises(ValueError, match="trained with observation_history=4"):
        with_policy_observation(str(run), {"observation_history": 2})
    assert with_policy_observation("baseline", {"a": 1}) == {"a": 1}


def test_replay_flies_a_history_policy(tmp_path):
    """``gtm-gym replay --policy RUN`` makes the env with the run's observation_history (it
    used to make the default env and refuse the model's observation shape)."""
    pytest.importorskip("stable_baselines3")
    pytest.importorskip("rerun")
    from policy_util import write_untrained_policy

    from gtm_gym import cli

    write_untrained_policy(tmp_path, LONG_ID, {"observation_history": 2})
    out = tmp_path / "x.rrd"
    args = ["--policy", str(tmp_path), "--env", LONG_ID, "-o", str(out), "--no-view"]
    assert cli.replay_main(args) == 0
    assert out.stat().st_size > 0
