"""The single environments: API conformance, arguments, determinism, episode ends, scenarios."""

from __future__ import annotations

import math
import pickle
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import gtm_gym
from gtm_gym.dynamics import FullModel
from gtm_gym.envs import ConfigError, trimmed_level_start
from gtm_gym.envs import scenarios as scen
from gtm_gym.envs.layout import END_NAMES

FULL_ID = "GTMStallRecovery-v0"
LONG_ID = "GTMStallRecoveryLongitudinal-v0"
IDS = (FULL_ID, LONG_ID)

# Gymnasium's own test suite ignores exactly these (tests/envs/test_envs.py): the observation
# space is deliberately unbounded (V, rates and altitude change have no hard limits).
CHECK_ENV_ALLOWED = (
    "A Box observation space minimum value is -infinity",
    "A Box observation space maximum value is infinity",
)


def _actions(env, n: int, seed: int = 123) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.0, 1.0, size=(n, *env.action_space.shape)).astype(np.float32)


def _rollout(env, seed: int, actions: np.ndarray):
    """(obs list, rewards, flights, reasons) of one episode (at most len(actions) steps)."""
    obs, info = env.reset(seed=seed)
    out_obs, rews, flights, reasons = [obs], [], [info["flight"]], []
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out_obs.append(obs)
        rews.append(r)
        flights.append(info["flight"])
        reasons.append(info["termination_reason"])
        if term or trunc:
            break
    return np.array(out_obs), np.array(rews), flights, reasons


# --------------------------------------------------------------------------- API conformance
GRID = [
    {},
    {"observation": "sensor"},
    {"action_mode": "delta"},
    {"reward": "sparse", "scenario": "stall"},
    {"scenario": "deep_stall", "observation": "sensor", "action_mode": "delta"},
    {"integrator": "rk4", "physics_hz": 1000.0, "scenario": "nose_low"},
]


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("kwargs", GRID, ids=lambda k: ",".join(f"{a}={b}" for a, b in k.items()))
def test_gymnasium_check_env(env_id, kwargs):
    env = gym.make(env_id, **kwargs)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)
    unexpected = [
        str(w.message) for w in caught if not any(a in str(w.message) for a in CHECK_ENV_ALLOWED)
    ]
    assert not unexpected, unexpected
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env(env_id):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(env)
    env.close()


def test_make_without_import_in_subprocess():
    code = (
        "import sys, gymnasium as gym\n"
        "assert 'gtm_gym' not in sys.modules\n"
        "env = gym.make('gtm_gym:GTMStallRecovery-v0')\n"
        "obs, info = env.reset(seed=0)\n"
        "obs, r, te, tr, info = env.step(env.action_space.sample())\n"
        "assert obs.shape == (18,) and obs.dtype.name == 'float32'\n"
        "print('ok')\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "ok"


@pytest.mark.parametrize(
    ("env_id", "n_act", "n_full", "n_sensor"), [(FULL_ID, 4, 18, 15), (LONG_ID, 2, 11, 9)]
)
def test_spaces(env_id, n_act, n_full, n_sensor):
    for obs_mode, n_obs in (("full", n_full), ("sensor", n_sensor)):
        env = gym.make(env_id, observation=obs_mode)
        assert env.action_space.shape == (n_act,)
        assert env.observation_space.shape == (n_obs,)
        assert len(env.unwrapped.observation_names) == n_obs
        obs, _ = env.reset(seed=1)
        assert obs.dtype == np.float32 and env.observation_space.contains(obs)


# ------------------------------------------------------------------------------ arguments
@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"bogus": 1}, "bogus"),
        ({"success": {"bogus": 1}}, "success.bogus"),
        ({"agent_hz": "20"}, "agent_hz"),
        ({"surface_lag": 1}, "surface_lag"),
        ({"observation": "pixels"}, "observation"),
        ({"curriculum": 1.5}, "curriculum"),
        ({"failure": {"nz_max": 50.0}}, "failure.nz_max"),
        ({"max_episode_seconds": 0.0}, "max_episode_seconds"),
        ({"physics_hz": 210.0}, "physics_hz"),
        ({"scenario": "no_such_scenario"}, "scenario"),
        ({"aero": "no_such_aero"}, "aero"),
        ({"reward": "dancing"}, "reward"),
        ({"reward_weights": {"style": 1.0}}, "reward_weights"),
        ({"reward_weights": {"success": -1.0}}, "reward_weights.success"),
    ],
)
@pytest.mark.parametrize("env_id", IDS)
def test_bad_arguments_refused(env_id, kwargs, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        gym.make(env_id, **kwargs)


@pytest.mark.parametrize("env_id", IDS)
def test_unknown_arguments_are_also_type_errors(env_id):
    """An unknown keyword is a TypeError as in plain Python (and still a ConfigError), so a
    wrapper that probes an argument and falls back on TypeError works (TorchRL's GymEnv
    tries ``frameskip``); bad values of known keys stay ValueErrors only."""
    for make in (
        gym.make,
        lambda i, **kw: gym.make_vec(i, 2, vectorization_mode="vector_entry_point", **kw),
    ):
        for kwargs in ({"frameskip": 4}, {"success": {"hold": 1.0}}):
            with pytest.raises(TypeError, match="unknown argument") as e:
                make(env_id, **kwargs)
            assert isinstance(e.value, ConfigError)
            if "frameskip" in kwargs:  # Python's wording, which TorchRL's GymEnv matches
                assert "unexpected keyword argument 'frameskip'" in str(e.value)
    with pytest.raises(ConfigError) as e:
        gym.make(env_id, agent_hz=-1.0)
    assert not isinstance(e.value, TypeError)

    def probe(**kwargs):  # the pattern of TorchRL's GymEnv._build_env
        try:
            return gym.make(env_id, frameskip=2, **kwargs)
        except TypeError:
            return gym.make(env_id, **kwargs)

    assert probe(max_episode_seconds=2.0).unwrapped.config["max_episode_seconds"] == 2.0


@pytest.mark.parametrize("env_id", IDS)
def test_minimal_info_single(env_id):
    """info="minimal": empty info every step and at reset, episode_metrics at the end, the
    same trajectory as with the full info."""
    kw = {"max_episode_seconds": 1.0}
    full, lean = gym.make(env_id, **kw), gym.make(env_id, info="minimal", **kw)
    o1, i1 = full.reset(seed=4)
    o2, i2 = lean.reset(seed=4)
    np.testing.assert_array_equal(o1, o2)
    assert "flight" in i1 and i2 == {}
    a = np.zeros(full.action_space.shape, dtype=np.float32)
    for _ in range(20):
        r1, r2 = full.step(a), lean.step(a)
        for x, y in zip(r1[:4], r2[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        if r1[2] or r1[3]:
            break
        assert r2[4] == {}
    assert r1[3] and list(r2[4]) == ["episode_metrics"]
    for key, value in r1[4]["episode_metrics"].items():
        got = r2[4]["episode_metrics"][key]
        assert got == value or (got != got and value != value), key
    with pytest.raises(ConfigError, match="info"):
        gym.make(env_id, info="lean")


def test_scenario_not_for_variant():
    with pytest.raises(ConfigError, match="high_bank"):
        gym.make(LONG_ID, scenario="high_bank")
    with pytest.raises(ConfigError, match="report-longitudinal"):
        gym.make(FULL_ID, aero="report-longitudinal")


def test_config_dict_and_yaml(tmp_path):
    env = gym.make(FULL_ID, config={"agent_hz": 10.0, "scenario": "stall"})
    assert env.unwrapped.config["agent_hz"] == 10.0 and env.unwrapped.dt == 0.1
    path = tmp_path / "cfg.yaml"
    path.write_text("agent_hz: 10.0\nscenario: stall\nsuccess:\n  hold_s: 5.0\n")
    env = gym.make(FULL_ID, config=str(path), agent_hz=40.0)  # keyword arguments win
    cfg = env.unwrapped.config
    assert cfg["agent_hz"] == 40.0 and cfg["scenario"] == "stall"
    assert cfg["success"]["hold_s"] == 5.0 and cfg["success"]["alpha_max_deg"] == 12.0
    path.write_text("agent_hz: 10.0\nwhatever: 1\n")
    with pytest.raises(ConfigError, match="whatever"):
        gym.make(FULL_ID, config=path)
    with pytest.raises(ConfigError, match="config"):
        gym.make(FULL_ID, config=tmp_path / "missing.yaml")


@pytest.mark.parametrize("env_id", IDS)
def test_bad_actions(env_id):
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    n = env.action_space.shape[0]
    for bad in (np.zeros(n + 1), np.zeros((1, n)), np.zeros(0)):
        with pytest.raises(ValueError, match="shape"):
            env.step(bad)
    for value in (np.nan, np.inf, -np.inf):
        a = np.zeros(n)
        a[-1] = value
        with pytest.raises(ValueError, match="finite"):
            env.step(a)


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("action_mode", ["absolute", "delta"])
def test_out_of_box_actions_are_clipped(env_id, action_mode):
    a = gym.make(env_id, action_mode=action_mode).unwrapped
    b = gym.make(env_id, action_mode=action_mode).unwrapped
    acts = _actions(a, 200) * 3.0
    oa, ra, fa, _ = _rollout(a, 5, acts)
    ob, rb, fb, _ = _rollout(b, 5, np.clip(acts, -1.0, 1.0))
    np.testing.assert_array_equal(oa, ob)
    np.testing.assert_array_equal(ra, rb)
    assert fa == fb


def test_step_before_reset_raises():
    env = gym.make(FULL_ID).unwrapped
    with pytest.raises(RuntimeError):
        env.step(np.zeros(4))


# ---------------------------------------------------------------------------- determinism
@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_same_trajectory(env_id):
    a, b = gym.make(env_id), gym.make(env_id)
    acts = _actions(a, 600)
    for seed in (0, 7):
        oa, ra, fa, reasons_a = _rollout(a, seed, acts)
        ob, rb, fb, reasons_b = _rollout(b, seed, acts)
        np.testing.assert_array_equal(oa, ob)
        np.testing.assert_array_equal(ra, rb)
        assert fa == fb and reasons_a == reasons_b
        assert reasons_a[-1] != "running"
    o1, *_ = _rollout(a, 1, acts[:5])
    o2, *_ = _rollout(a, 2, acts[:5])
    assert not np.array_equal(o1[0], o2[0])


@pytest.mark.parametrize("env_id", IDS)
def test_get_state_set_state(env_id):
    env = gym.make(env_id, scenario="stall").unwrapped
    acts = _actions(env, 100, seed=3) * 0.3
    env.reset(seed=11)
    for a in acts[:20]:
        env.step(a)
    saved = env.get_state()

    def cont():
        res = []
        for a in acts[20:]:
            obs, r, te, tr, info = env.step(a)
            res.append((obs, r, te, tr, info["flight"], info["termination_reason"]))
            if te or tr:
                break
        # the generator continues too: the next reset is the same draw
        obs, info = env.reset()
        res.append((obs, info["initial_condition"]))
        return res

    def same(x, y):
        assert len(x) == len(y)
        for u, v in zip(x, y, strict=True):
            np.testing.assert_array_equal(u[0], v[0])
            assert u[1:] == v[1:]

    first = cont()
    env.set_state(saved)
    same(first, cont())
    env.set_state(saved)
    same(first, cont())
    other = gym.make(env_id, scenario="stall").unwrapped  # into a fresh env
    other.reset(seed=0)
    other.set_state(saved)
    env = other
    same(first, cont())


@pytest.mark.parametrize("env_id", IDS)
def test_pickle_round_trip(env_id):
    env = gym.make(env_id).unwrapped
    env.reset(seed=4)
    acts = _actions(env, 50)
    for a in acts[:10]:
        env.step(a)
    clone = pickle.loads(pickle.dumps(env))
    for a in acts[10:]:
        o1, r1, te1, tr1, i1 = env.step(a)
        o2, r2, te2, tr2, i2 = clone.step(a)
        np.testing.assert_array_equal(o1, o2)
        assert (r1, te1, tr1, i1["flight"]) == (r2, te2, tr2, i2["flight"])
        if te1 or tr1:
            break
    # the wrapped env pickles too
    pickle.loads(pickle.dumps(gym.make(env_id))).reset(seed=0)


# ----------------------------------------------------------------------- hand-made states
def _trim_state(V: float = 40.0):
    state, action = trimmed_level_start(FullModel(), V)
    return state, float(action[1]), float(action[3])


def _hold(env, action, n: int):
    for k in range(1, n + 1):
        obs, r, te, tr, info = env.step(action)
        assert "termination_reason" in info
        if te or tr:
            return k, r, te, tr, info
        assert info["termination_reason"] == "running"
    raise AssertionError(f"no end in {n} steps")


@pytest.mark.parametrize("env_id", IDS)
def test_success_on_trimmed_level_flight(env_id):
    env = gym.make(env_id)
    state, eta_u, thr_u = _trim_state()
    action = np.array(
        [0.0, eta_u, 0.0, thr_u] if env_id == FULL_ID else [eta_u, thr_u], dtype=np.float32
    )
    _, info = env.reset(seed=0, options={"state": state})
    assert info["termination_reason"] == "running"
    assert info["flight"]["V_mps"] == pytest.approx(40.0)
    k, r, te, tr, info = _hold(env, action, 100)
    assert (k, te, tr, info["termination_reason"]) == (60, True, False, "success")
    m = info["episode_metrics"]
    assert m["recovered"] and m["time_to_recover_s"] == 0.0 and m["termination_reason"] == "success"
    assert m["duration_s"] == pytest.approx(3.0)
    assert r == pytest.approx(10.0, abs=0.01)
    assert info["reward_terms"]["success"] == 10.0


@pytest.mark.parametrize("env_id", IDS)
def test_trimmed_level_start_holds_a_climb(env_id):
    # a 3-deg climb at 45 m/s trimmed on the model the env flies: held for 4 s, the
    # airspeed, the flight path and the pitch rate stay at the trim's (ROS2 at 5 ms
    # integrates it far better than these bounds; a wrong action map, or the trim of another
    # model such as LongitudinalModel()'s Section III fit, drifts metres per second)
    gamma = math.radians(3.0)
    env = gym.make(env_id, success={"hold_s": 60.0})
    env.reset(seed=0)
    state, action = trimmed_level_start(env.unwrapped.episode_model()[0], 45.0, gamma)
    assert action.shape == ((4,) if env_id == FULL_ID else (2,))
    env.reset(seed=0, options={"state": state})
    for _ in range(80):
        _, _, te, tr, info = env.step(action)
        assert not (te or tr)
    f = info["flight"]
    assert f["V_mps"] == pytest.approx(45.0, abs=0.05)
    assert f["gamma_rad"] == pytest.approx(gamma, abs=math.radians(0.1))
    assert abs(f["q_rad_s"]) < math.radians(0.1)


def test_trimmed_level_start_refuses_a_trim_beyond_the_limits():
    # a 30-deg descent at 60 m/s needs thrust below idle: named, with the allowed range
    with pytest.raises(ValueError, match=r"thrust .* N \(allowed \[7.8") as refused:
        trimmed_level_start(FullModel(), 60.0, math.radians(-30.0))
    # the elevator that trim needs is inside its range, so it is not named
    assert "eta" not in str(refused.value)


@pytest.mark.parametrize("env_id", IDS)
def test_time_limit_truncates(env_id):
    env = gym.make(env_id, max_episode_seconds=2.0, success={"hold_s": 60.0})
    state, eta_u, thr_u = _trim_state()
    action = np.array([0.0, eta_u, 0.0, thr_u] if env_id == FULL_ID else [eta_u, thr_u])
    env.reset(seed=0, options={"state": state})
    k, r, te, tr, info = _hold(env, action, 100)
    assert (k, te, tr, info["termination_reason"]) == (40, False, True, "time_limit")
    m = info["episode_metrics"]
    assert not m["recovered"] and math.isnan(m["time_to_recover_s"])
    assert info["reward_terms"]["failure"] == 0.0 and abs(r) < 0.01
    with pytest.raises(RuntimeError):
        env.step(action)


@pytest.mark.parametrize(
    ("state", "action", "reason", "max_steps"),
    [
        (
            {"V": 40.0, "alpha": 0.05, "theta": math.radians(-30.0), "altitude": 305.0},
            [0.0, 0.0, 0.0, 0.0],
            "altitude_floor",
            10,
        ),
        (
            {"V": 74.0, "alpha": 0.0, "theta": math.radians(-60.0), "throttle": 1.0},
            [0.0, 0.0, 0.0, 1.0],
            "overspeed",
            5,
        ),
        ({"V": 50.0, "alpha": math.radians(6.0)}, [0.0, -1.0, 0.0, -1.0], "load_factor", 30),
    ],
)
@pytest.mark.parametrize("env_id", IDS)
def test_failures(env_id, state, action, reason, max_steps):
    env = gym.make(env_id)
    action = np.array(action if env_id == FULL_ID else [action[1], action[3]])
    env.reset(seed=0, options={"state": state})
    k, r, te, tr, info = _hold(env, action, max_steps)
    assert (te, tr, info["termination_reason"]) == (True, False, reason)
    assert info["episode_metrics"]["termination_reason"] == reason
    assert not info["episode_metrics"]["recovered"]
    assert info["reward_terms"]["failure"] == -10.0


@pytest.mark.parametrize(
    ("state", "reason"),
    [
        ({"alpha": math.radians(87.0)}, "envelope_alpha"),
        ({"alpha": math.radians(-8.0)}, "envelope_alpha"),
        ({"V": 60.0, "alpha": math.radians(12.0)}, "load_factor"),
        ({"altitude": 200.0}, "altitude_floor"),
        ({"V": 80.0, "alpha": 0.0}, "overspeed"),
    ],
)
@pytest.mark.parametrize("env_id", IDS)
def test_invalid_start_states_refused(env_id, state, reason):
    env = gym.make(env_id)
    with pytest.raises(ValueError, match=reason):
        env.reset(seed=0, options={"state": state})


@pytest.mark.parametrize(
    "state", [{"bogus": 1.0}, {"V": float("nan")}, {"V": -1.0}, {"throttle": 2.0}, {"V": "fast"}]
)
def test_bad_state_option(state):
    env = gym.make(FULL_ID)
    with pytest.raises(ValueError):
        env.reset(seed=0, options={"state": state})


# ---------------------------------------------------------------------------- scenarios
_IC_KEYS = {  # draw key -> (initial_condition key, degrees?)
    "V_mps": ("V_mps", False),
    "alpha_deg": ("alpha_rad", True),
    "beta_deg": ("beta_rad", True),
    "phi_deg": ("phi_rad", True),
    "theta_deg": ("theta_rad", True),
    "p_dps": ("p_rad_s", True),
    "q_dps": ("q_rad_s", True),
    "r_dps": ("r_rad_s", True),
    "xi_deg": ("xi_rad", True),
    "eta_deg": ("eta_rad", True),
    "zeta_deg": ("zeta_rad", True),
    "throttle": ("throttle", False),
    "altitude_m": ("altitude_m", False),
}
_LATERAL = {"beta_rad", "phi_rad", "p_rad_s", "r_rad_s", "xi_rad", "zeta_rad"}


def _check_draw(ic: dict, variant: str) -> None:
    sc = scen.load(ic["scenario"])
    draw = dict(sc.draw)
    if sc.equilibrium is not None:
        draw["eta_deg"] = sc.equilibrium["eta_deg"]
        draw["throttle"] = sc.equilibrium.get("throttle", 0.0)
        for k in ("V_mps", "alpha_deg", "theta_deg"):
            draw.pop(k, None)
    for key, spec in draw.items():
        if key not in _IC_KEYS:
            continue
        name, deg = _IC_KEYS[key]
        if variant == "longitudinal" and name in _LATERAL:
            assert ic[name] == 0.0
            continue
        lo, hi = (spec, spec) if not isinstance(spec, list) else spec
        value = math.degrees(ic[name]) if deg else ic[name]
        assert lo - 1e-9 <= value <= hi + 1e-9, (ic["scenario"], key, value, spec)
    if "bank_abs_deg" in draw and variant == "full":
        lo, hi = draw["bank_abs_deg"]
        assert lo - 1e-9 <= abs(math.degrees(ic["phi_rad"])) <= hi + 1e-9
        assert -math.pi <= ic["phi_rad"] <= math.pi
    if "gamma_deg" in draw:
        lo, hi = draw["gamma_deg"]
        assert lo - 1e-9 <= math.degrees(ic["theta_rad"] - ic["alpha_rad"]) <= hi + 1e-9


@pytest.mark.parametrize(
    ("env_id", "scenario"),
    [(FULL_ID, n) for n in scen.available()]
    + [(LONG_ID, n) for n in scen.available() if "longitudinal" in scen.load(n).variants],
)
def test_scenario_draws_valid(env_id, scenario):
    variant = "full" if env_id == FULL_ID else "longitudinal"
    env = gym.make(env_id, scenario=scenario).unwrapped
    env.reset(seed=0)
    seen = set()
    for _ in range(200):
        obs, info = env.reset()
        assert np.isfinite(obs).all() and info["termination_reason"] == "running"
        ic = info["initial_condition"]
        seen.add(ic["scenario"])
        assert info["scenario"] == ic["scenario"]
        _check_draw(ic, variant)
    if scenario == "mixed":
        expected = {n for n in scen.load("mixed").mixture if variant in scen.load(n).variants}
        assert seen == expected
    else:
        assert seen == {scenario}


@pytest.mark.parametrize(
    "path, weights",
    [
        (
            "longitudinal_nose_low_x2.yaml",
            {"deep_stall": 1, "stall": 1, "nose_high": 1, "nose_low": 2},
        ),
        (
            "longitudinal_stall_nose_low_x2.yaml",
            {"deep_stall": 1, "stall": 2, "nose_high": 1, "nose_low": 2},
        ),
    ],
)
def test_training_mixtures_weight_by_repeated_names(path, weights):
    """The training scenario files (configs/scenarios/): a name listed twice in a mixture is
    drawn twice as often. 3000 resets: each share within 4 binomial standard deviations
    (at most 3.6 %) of its weight's."""
    file = Path(__file__).resolve().parents[1] / "configs" / "scenarios" / path
    env = gym.make(LONG_ID, scenario=str(file)).unwrapped
    n = 3000
    counts = dict.fromkeys(weights, 0)
    env.reset(seed=0)
    for _ in range(n):
        counts[env.reset()[1]["initial_condition"]["scenario"]] += 1
    total = sum(weights.values())
    for name, w in weights.items():
        p = w / total
        assert abs(counts[name] / n - p) < 4 * math.sqrt(p * (1 - p) / n), (name, counts)


@pytest.mark.parametrize("env_id", IDS)
def test_scenario_option_and_curriculum(env_id):
    env = gym.make(env_id)
    _, info = env.reset(seed=0, options={"scenario": "stall"})
    assert info["scenario"] == "stall"
    _, info = env.reset()  # the choice persists
    assert info["scenario"] == "stall"
    _, info = env.reset(options={"scenario": "nose_high", "curriculum": 0.0})
    ic = info["initial_condition"]
    assert ic["theta_rad"] == math.radians(25.0) and ic["q_rad_s"] == 0.0 and ic["phi_rad"] == 0.0
    _, info = env.reset(options={"curriculum": 1.0})
    assert 25.0 <= math.degrees(info["initial_condition"]["theta_rad"]) <= 60.0
    with pytest.raises(ValueError, match="unknown"):
        env.reset(options={"difficulty": 1.0})
    with pytest.raises(ValueError, match="curriculum"):
        env.reset(options={"curriculum": 2.0})
    with pytest.raises(ConfigError, match="scenario"):
        env.reset(options={"scenario": "no_such_scenario"})


def test_curriculum_argument():
    env = gym.make(FULL_ID, scenario="nose_high", curriculum=0.0)
    for seed in range(5):
        _, info = env.reset(seed=seed)
        assert info["initial_condition"]["theta_rad"] == math.radians(25.0)


# ------------------------------------------------------------------------------ rewards
@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("action_mode", ["absolute", "delta"])
def test_reward_terms_sum_to_reward(env_id, action_mode):
    env = gym.make(env_id, action_mode=action_mode, scenario="mixed")
    acts = _actions(env, 300)
    for seed in range(3):
        env.reset(seed=seed)
        for a in acts:
            _, r, te, tr, info = env.step(a)
            terms = info["reward_terms"]
            assert set(terms) == set(gtm_gym.envs.config.REWARD_TERMS)
            assert sum(terms.values()) == pytest.approx(r, rel=1e-12, abs=1e-15)
            assert all(v <= 0.0 for k, v in terms.items() if k != "success")
            if te or tr:
                break


@pytest.mark.parametrize("env_id", IDS)
def test_sparse_reward(env_id):
    env = gym.make(env_id, reward="sparse")
    acts = _actions(env, 600)
    ends = set()
    for seed in range(6):
        env.reset(seed=seed)
        for a in acts:
            _, r, te, tr, info = env.step(a)
            if te or tr:
                reason = info["termination_reason"]
                ends.add(reason)
                expected = {"success": 1.0, "time_limit": 0.0}.get(reason, -1.0)
                assert r == expected
                break
            assert r == 0.0
    assert ends and ends <= set(END_NAMES) - {"running"}


def test_reward_weights_override():
    env = gym.make(FULL_ID, reward="sparse", reward_weights={"failure": 3.0})
    env.reset(seed=0, options={"state": {"altitude": 302.0, "theta": -0.5, "V": 40.0}})
    _, r, te, _, info = _hold(env, np.zeros(4), 20)
    assert te and info["termination_reason"] == "altitude_floor" and r == -3.0


def test_diverging_step_ends_non_finite_with_finite_obs():
    """A benign-looking state (found by the fuzz) whose seed-aero roll/yaw moments make the
    integration diverge within one agent step: float64-finite but beyond float32, so it must end
    as "non_finite" with a finite (zero) observation, not return inf."""
    from test_runaway import RUNAWAY_ACTION, RUNAWAY_STATE  # the same start, found once

    env = gym.make(FULL_ID)
    env.reset(seed=0, options={"state": RUNAWAY_STATE})
    obs, r, te, tr, info = env.step(RUNAWAY_ACTION)
    assert np.isfinite(obs).all() and np.isfinite(r)
    # the runaway leaves the data's envelope within the step (or overflows): it must end here,
    # as a failure of that kind, with the failure penalty
    runaway = {
        "non_finite",
        "envelope_alpha",
        "envelope_beta",
        "envelope_phat",
        "envelope_qhat",
        "envelope_rhat",
    }
    assert te and not tr and info["termination_reason"] in runaway
    assert info["reward_terms"]["failure"] == -10.0


def test_non_finite_state_ends_with_zero_observation_and_only_the_failure_term():
    """A state that is not finite (restored with set_state) ends the episode at once as
    "non_finite": the observation is zero (finite), the shaping terms are zero and the
    reward is the failure penalty alone; the episode's peaks keep the last valid values."""
    from gtm_gym.dynamics import FS

    env = gym.make(FULL_ID).unwrapped
    env.reset(seed=0)
    state = env.get_state()
    state["X"][0, FS.P] = np.nan
    env.set_state(state)
    obs, r, te, tr, info = env.step(np.zeros(4))
    assert te and not tr and info["termination_reason"] == "non_finite"
    assert not obs.any() and np.isfinite(obs).all()
    terms = info["reward_terms"]
    assert terms.pop("failure") == -10.0 and not any(terms.values()) and r == -10.0
    m = info["episode_metrics"]
    assert np.isfinite([m["altitude_loss_m"], m["peak_alpha_deg"], m["nz_min"], m["nz_max"]]).all()


def test_outcome_flags_diverged_quantities():
    from gtm_gym.envs.layout import END, G
    from gtm_gym.envs.termination import outcome

    env = gym.make(FULL_ID).unwrapped
    env.reset(seed=0)
    g, x, cfg = env._G[0].copy(), env._X[0].copy(), env._setup.cfg_array
    assert outcome(g, x, cfg) == END.RUNNING
    g[G.P] = 1e30  # finite in float64, inf in the float32 observation
    assert outcome(g, x, cfg) == END.NON_FINITE
    g[G.P] = np.nan
    assert outcome(g, x, cfg) == END.NON_FINITE
