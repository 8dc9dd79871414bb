"""Robustness arguments: wind and gusts, Dryden turbulence, sensor noise and delay,
parameter randomisation, several aero models (gtm_gym.envs.perturbation)."""

from __future__ import annotations

import math
import pickle

import gymnasium as gym
import numpy as np
import pytest
from numba import njit

import gtm_gym  # noqa: F401  (registers the ids)
from gtm_gym.dynamics import FullModel
from gtm_gym.envs import ConfigError, trimmed_level_start
from gtm_gym.envs import perturbation as pert
from gtm_gym.envs.layout import CF

FULL_ID = "GTMStallRecovery-v0"
LONG_ID = "GTMStallRecoveryLongitudinal-v0"
IDS = (FULL_ID, LONG_ID)
# the quantities relative to the air mass (and the vertical motion), the same in a uniform
# horizontal wind; gamma and the ground track are not
AIR_KEYS = (
    "V_mps",
    "alpha_rad",
    "beta_rad",
    "phi_rad",
    "theta_rad",
    "p_rad_s",
    "q_rad_s",
    "r_rad_s",
    "altitude_m",
    "nz_g",
    "vertical_speed_mps",
    "eta_rad",
    "thrust_n",
)


def _trim(V: float = 40.0):
    state, action = trimmed_level_start(FullModel(), V)
    return state, float(action[1]), float(action[3])


def _action(env_id, eta_u, thr_u):
    a = [0.0, eta_u, 0.0, thr_u] if env_id == FULL_ID else [eta_u, thr_u]
    return np.array(a, dtype=np.float32)


def _flights(env, state, actions):
    _, info = env.reset(seed=0, options={"state": state})
    out = [info["flight"]]
    for a in actions:
        _, _, te, tr, info = env.step(a)
        out.append(info["flight"])
        assert not (te or tr), info["termination_reason"]
    return out


# --------------------------------------------------------------------------- wind
@pytest.mark.parametrize("env_id", IDS)
def test_uniform_wind_leaves_the_motion_relative_to_the_air_unchanged(env_id):
    """Galilean invariance: in a uniform horizontal wind the air-relative motion is the same
    for any commands, and the groundspeed is the airspeed plus the wind. With RK4 the two
    integrations (air-relative vs inertial coordinates) agree to ~1e-8; with the default
    ROS2 they differ by its O(dt^2) error (alpha ~5e-4 relative at 200 Hz, 25x less at
    1000 Hz), since its approximate Jacobian is not coordinate-invariant."""
    state = {"V": 38.0, "alpha": 0.15, "theta": 0.2, "q": 0.1, "throttle": 0.4, "altitude": 900.0}
    rng = np.random.default_rng(4)
    n_act = 4 if env_id == FULL_ID else 2
    actions = rng.uniform(-0.3, 0.3, (40, n_act)).astype(np.float32)
    still = _flights(gym.make(env_id, integrator="rk4"), state, actions)
    # a 10 m/s wind from the north: a headwind (the aircraft heads north)
    windy = _flights(
        gym.make(env_id, integrator="rk4", wind={"speed_mps": 10.0, "direction_deg": 0.0}),
        state,
        actions,
    )
    for a, b in zip(still, windy, strict=True):
        for k in AIR_KEYS:
            assert b[k] == pytest.approx(a[k], rel=1e-6, abs=1e-8), k
    f0, f1 = still[-1], windy[-1]
    assert f0["groundspeed_mps"] == pytest.approx(f0["V_mps"], rel=1e-12)
    # the headwind in body axes: -10 m/s along the horizontal direction of flight
    c, s = math.cos(f1["theta_rad"]), math.sin(f1["theta_rad"])
    if env_id == LONG_ID:
        assert f1["wind_u_mps"] == pytest.approx(-10.0 * c, rel=1e-9)
        assert f1["wind_w_mps"] == pytest.approx(-10.0 * s, rel=1e-9)
    assert math.hypot(f1["wind_u_mps"], f1["wind_v_mps"], f1["wind_w_mps"]) == pytest.approx(10.0)
    assert f1["groundspeed_mps"] < f1["V_mps"] - 8.0  # flying into the wind
    assert f1["north_m"] < f0["north_m"] - 0.4 * 10.0 * 2.0  # 2 s against a 10 m/s headwind


@pytest.mark.parametrize("env_id", IDS)
def test_trimmed_in_the_air_mass_stays_trimmed_in_a_headwind(env_id):
    state, eta_u, thr_u = _trim()
    env = gym.make(env_id, wind={"speed_mps": 8.0, "direction_deg": 0.0})
    flights = _flights(env, state, [_action(env_id, eta_u, thr_u)] * 40)
    V = [f["V_mps"] for f in flights]
    alpha = [f["alpha_rad"] for f in flights]
    assert max(abs(v - 40.0) for v in V) < 0.02  # airspeed held (the trim is to ~1e-3)
    assert max(abs(a - alpha[0]) for a in alpha) < 2e-4
    assert flights[-1]["groundspeed_mps"] == pytest.approx(32.0, abs=0.05)


def test_discrete_gust_shape_and_effect():
    """A vertical 1-cosine gust: zero before its start, peak amplitude halfway through its
    length (in distance flown), zero after; it raises alpha while it acts."""
    state, eta_u, thr_u = _trim()
    gust = {"start_s": 0.5, "length_m": 20.0, "w_mps": -3.0}  # an up-gust (w is down)
    env = gym.make(FULL_ID, wind={"gusts": [gust]})
    flights = _flights(env, state, [_action(FULL_ID, eta_u, thr_u)] * 40)
    ww = np.array([f["wind_w_mps"] for f in flights])
    assert np.all(ww[:10] == 0.0)  # before 0.5 s
    assert -3.0 - 1e-12 <= ww.min() < -2.9  # 40 m/s x 50 ms = 2 m between samples
    assert abs(ww[-1]) < 1e-12  # 20 m take half a second
    alpha = np.array([f["alpha_rad"] for f in flights])
    # the air comes from below: alpha rises (less than the full 4.3 deg, the aircraft heaves)
    assert alpha.max() > alpha[0] + 0.3 * math.atan(3.0 / 40.0)


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"wind": {"speed_mps": 31.0}}, "wind.speed_mps"),
        ({"wind": {"speed": 3.0}}, "wind"),
        ({"wind": 3.0}, "wind"),
        ({"wind": {"gusts": [{"length_m": 10.0}]}}, "start_s"),
        ({"wind": {"gusts": [{"start_s": 1.0, "length_m": 1.0}]}}, "wind.gusts[0].length_m"),
        ({"wind": {"gusts": [{"start_s": 1.0, "length_m": 9.0}] * 5}}, "wind.gusts"),
    ],
)
def test_bad_wind_refused(kwargs, key):
    with pytest.raises(ConfigError, match=key.replace("[", r"\[").replace("]", r"\]")):
        gym.make(FULL_ID, **kwargs)


def test_no_wind_flight_quantities():
    env = gym.make(FULL_ID)
    _, info = env.reset(seed=0)
    f = info["flight"]
    assert f["wind_u_mps"] == f["wind_v_mps"] == f["wind_w_mps"] == 0.0
    assert f["groundspeed_mps"] == f["V_mps"]
    assert "perturbation" not in info
    assert pert.wind_constants(None) is None


# --------------------------------------------------------------------------- turbulence
def _turbulence_run(sigmas, lengths, ds, n, span=2.088, seed=7):
    """n samples of the gust (u, v, w, p, q, r) every ds metres, straight from the kernel."""
    from gtm_gym.dynamics import atmosphere as atm

    t = np.zeros(atm.T.N)
    t[atm.T.KEY] = seed
    t[atm.T.SU], t[atm.T.SV], t[atm.T.SW] = sigmas
    t[atm.T.LU], t[atm.T.LV], t[atm.T.LW] = lengths
    t[atm.T.SP] = atm.sigma_p(sigmas[2], lengths[2], span)
    atm.turbulence_start(t, span)
    return atm.turbulence_series(t, ds, n, span)


def _autocorr(x, lag):
    x = x - x.mean()
    return float(np.dot(x[:-lag], x[lag:]) / np.dot(x, x) * len(x) / (len(x) - lag))


@njit(cache=True)
def _normals(key, n):
    state = np.array([key, 0.0])
    out = np.empty(n)
    for k in range(n):
        out[k] = pert.atm.normal(state, 0, 1)
    return out, state[1]


def test_ziggurat_draws_are_standard_normal():
    """2e6 draws: mean and variance within 5 standard errors of 0 and 1; the
    Kolmogorov-Smirnov distance to the normal CDF below its 0.1 % critical value
    (1.95 / sqrt(n)); the share beyond the ziggurat's base r = 3.654 (drawn by the tail
    branch) and inside its top layer (|x| < 0.215, all wedge tests) within 5 binomial
    standard deviations of the normal's; about 2 % of the draws are rejected and redrawn."""
    n = 2_000_000
    x, used = _normals(4242.0, n)
    assert abs(x.mean()) < 5.0 / math.sqrt(n)
    assert abs(x.var() - 1.0) < 5.0 * math.sqrt(2.0 / n)
    xs = np.sort(x)
    cdf = 0.5 * (1.0 + np.vectorize(math.erf)(xs / math.sqrt(2.0)))
    ks = max(np.max(np.arange(1, n + 1) / n - cdf), np.max(cdf - np.arange(n) / n))
    assert ks < 1.95 / math.sqrt(n)
    for lo, hi in ((pert.atm._ZIG_R, np.inf), (0.0, pert.atm._ZIG_X[255])):
        p = math.erfc(lo / math.sqrt(2.0)) - math.erfc(hi / math.sqrt(2.0))
        share = float(np.mean((np.abs(x) >= lo) & (np.abs(x) < hi)))
        assert abs(share - p) < 5.0 * math.sqrt(p * (1.0 - p) / n), (lo, hi)
    assert 1.0 < used / n < 1.05
    assert (x > 0).any() and (x < 0).any()
    # the literal layer area is the curve's: base strip plus tail beyond r
    r = pert.atm._ZIG_R
    area = r * math.exp(-0.5 * r * r) + math.sqrt(0.5 * math.pi) * math.erfc(r / math.sqrt(2.0))
    assert pert.atm._ZIG_V == pytest.approx(area, rel=1e-14)
    assert pert.atm._ZIG_X[255] * (1.0 - pert.atm._ZIG_F[255]) == pytest.approx(area, rel=1e-9)


def test_dryden_statistics():
    """Long-run standard deviations within 10 % of the intensities; autocorrelations at
    0.25, 0.5 and 1 scale lengths within 20 % of the Dryden forms exp(-x/L) (u) and
    (1 - x/2L) exp(-x/L) (v, w). 2e6 m through scales of 40-80 m: ~1e4 scale lengths."""
    sig, lengths, ds = (1.5, 1.2, 0.9), (80.0, 60.0, 40.0), 1.0
    g = _turbulence_run(sig, lengths, ds, 2_000_000)
    for k in range(3):
        assert g[:, k].std() == pytest.approx(sig[k], rel=0.10), k
        for frac in (0.25, 0.5, 1.0):
            lag = int(round(frac * lengths[k] / ds))
            expect = math.exp(-frac) if k == 0 else (1.0 - 0.5 * frac) * math.exp(-frac)
            assert _autocorr(g[:, k], lag) == pytest.approx(expect, rel=0.20), (k, frac)
    # the roll gust: first order with length 4b/pi and its Dryden intensity
    assert g[:, 3].std() == pytest.approx(pert.atm.sigma_p(0.9, 40.0, 2.088), rel=0.10)
    assert np.isfinite(g).all()


def _exact_filter_steps(lengths, ds, n, span, z):
    """The filters' exact discrete steps in plain Python from the normals ``z`` (in the
    kernel's order: the six of the stationary start, then six per step): the states
    (u, p, v1, v2, w1, w2) after each step."""

    def cascade(x1, x2, d, n1, n2):
        e, em = math.exp(-d), math.expm1(-2.0 * d)
        q11 = -0.5 * em
        q12 = 0.25 * (-em - 2.0 * d * (1.0 + em))
        q22 = 0.25 * (-em - (2.0 * d + 2.0 * d * d) * (1.0 + em))
        l11 = math.sqrt(q11)
        l21 = q12 / l11
        l22 = math.sqrt(max(q22 - l21 * l21, 0.0))
        return e * x1 + l11 * n1, e * (d * x1 + x2) + l21 * n1 + l22 * n2

    s = [z[0], z[1], math.sqrt(0.5) * z[2], math.sqrt(0.125) * (z[2] + z[3])]
    s += [math.sqrt(0.5) * z[4], math.sqrt(0.125) * (z[4] + z[5])]
    out = []
    dp = ds * math.pi / (4.0 * span)
    for k in range(n):
        n1, n2, n3, n4, n5, n6 = z[6 + 6 * k : 12 + 6 * k]
        du = ds / lengths[0]
        s[0] = math.exp(-du) * s[0] + math.sqrt(-math.expm1(-2.0 * du)) * n1
        s[1] = math.exp(-dp) * s[1] + math.sqrt(-math.expm1(-2.0 * dp)) * n2
        s[2], s[3] = cascade(s[2], s[3], ds / lengths[1], n3, n4)
        s[4], s[5] = cascade(s[4], s[5], ds / lengths[2], n5, n6)
        out.append(list(s))
    return np.array(out)


@pytest.mark.parametrize(
    "lengths", [(533.4, 533.4, 533.4), (300.0, 300.0, 120.0), (80.0, 60.0, 40.0)]
)
def test_turbulence_filters_are_the_exact_steps(lengths):
    """The kernel's filter states (which share the exponentials of filters of equal scale
    length: above 2000 ft all three are one) against the exact discrete steps written out
    in plain Python with the same normals, to 1e-12 (libm against LLVM's math: a few ulp
    over 300 steps)."""
    from gtm_gym.dynamics import atmosphere as atm

    span, ds, n = 2.088, 2.1, 300
    t = np.zeros(atm.T.N)
    t[atm.T.KEY] = 99.0
    t[atm.T.SU], t[atm.T.SV], t[atm.T.SW] = 1.5, 1.5, 1.0
    t[atm.T.LU], t[atm.T.LV], t[atm.T.LW] = lengths
    t[atm.T.SP] = atm.sigma_p(1.0, lengths[2], span)
    atm.turbulence_start(t, span)
    got = []
    for _ in range(n):
        atm.turbulence_advance(t, ds, span)
        got.append([t[atm.T.XU], t[atm.T.XP], t[atm.T.XV1], t[atm.T.XV2]])
        got[-1] += [t[atm.T.XW1], t[atm.T.XW2]]
    z, _ = _normals(99.0, 6 + 6 * n)  # the same generator: the kernel's normals, in order
    want = _exact_filter_steps(lengths, ds, n, span, z)
    np.testing.assert_allclose(np.array(got), want, rtol=1e-12, atol=1e-12)


def test_dryden_scales_follow_the_handbook():
    su, sv, sw, lu, lv, lw = pert.atm.dryden_scales(100.0 * 0.3048, 30 * 0.514444)
    # MIL-F-8785C low altitude, h = 100 ft: L_w = h, L_u = h / (0.177 + 0.000823 h)^1.2,
    # sigma_w = 0.1 W20, sigma_u / sigma_w = 1 / (0.177 + 0.000823 h)^0.4
    k = 0.177 + 0.0823
    assert lw == pytest.approx(100.0 * 0.3048)
    assert lu == pytest.approx(100.0 / k**1.2 * 0.3048)
    assert sw == pytest.approx(0.1 * 30 * 0.514444)
    assert su == pytest.approx(sw / k**0.4) and sv == su
    high = pert.atm.dryden_scales(1000.0, 1.0)
    assert high[3:] == pytest.approx((1750 * 0.3048,) * 3)


def test_zero_turbulence_is_exactly_still_air():
    zero = dict.fromkeys(pert.TURBULENCE_KEYS[:3], 0.0) | dict.fromkeys(
        pert.TURBULENCE_KEYS[3:], 100.0
    )
    env = gym.make(FULL_ID, turbulence=zero)
    ref = gym.make(FULL_ID)
    acts = np.random.default_rng(2).uniform(-1, 1, (30, 4)).astype(np.float32)
    _, i1 = env.reset(seed=11)
    _, i0 = ref.reset(seed=11)
    assert i1["perturbation"]["turbulence"]["sigma_w_mps"] == 0.0
    for a in acts:
        _, _, te, tr, i1 = env.step(a)
        _, _, te0, tr0, i0 = ref.step(a)
        f1, f0 = i1["flight"], i0["flight"]
        assert f1["wind_u_mps"] == f1["wind_v_mps"] == f1["wind_w_mps"] == 0.0
        for k in AIR_KEYS:
            if k == "vertical_speed_mps":  # from the inertial velocity vs V sin(gamma)
                assert f1[k] == pytest.approx(f0[k], rel=1e-12, abs=1e-12)
            else:
                assert f1[k] == f0[k], k  # the same arithmetic on the same numbers
        if te or tr:
            break


@pytest.mark.parametrize("env_id", IDS)
def test_turbulence_same_seed_single_and_vector(env_id):
    kw = {"turbulence": "moderate", "scenario": "stall"}
    n = 3
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)
    _, vinfo = venv.reset(seed=20)
    n_act = venv.single_action_space.shape[0]
    acts = np.random.default_rng(5).uniform(-1, 1, (15, n, n_act)).astype(np.float32)
    vobs = [venv.step(a)[0] for a in acts]
    for i in range(n):
        env = gym.make(env_id, **kw)
        _, info = env.reset(seed=20 + i)
        tv = info["perturbation"]["turbulence"]
        assert tv["sigma_w_mps"] == vinfo["perturbation"]["turbulence"]["sigma_w_mps"][i] > 0
        for k, a in enumerate(acts):
            obs, _, te, tr, info = env.step(a[i])
            assert np.array_equal(obs, vobs[k][i])
            if te or tr:
                break
    # gusts differ between seeds and make the flight differ from still air
    assert not np.array_equal(vobs[-1][0], vobs[-1][1])


def test_turbulence_state_round_trips():
    env = gym.make(FULL_ID, turbulence="severe", sensor_noise="moderate").unwrapped
    env.reset(seed=3)
    acts = np.random.default_rng(1).uniform(-0.2, 0.2, (20, 4)).astype(np.float32)
    for a in acts[:5]:
        env.step(a)
    state = env.get_state()
    blob = pickle.dumps(env)
    ref = [env.step(a)[0] for a in acts[5:]]
    env.set_state(state)
    assert all(np.array_equal(env.step(a)[0], r) for a, r in zip(acts[5:], ref, strict=True))
    env2 = pickle.loads(blob)
    assert all(np.array_equal(env2.step(a)[0], r) for a, r in zip(acts[5:], ref, strict=True))


@pytest.mark.parametrize(
    ("value", "key"),
    [
        ("stormy", "turbulence"),
        ({"sigma_u_mps": 1.0}, "missing"),
        ({"w20_mps": -1.0}, "turbulence.w20_mps"),
        (dict.fromkeys(pert.TURBULENCE_KEYS, 1.0) | {"length_w_m": 0.1}, "turbulence.length_w_m"),
    ],
)
def test_bad_turbulence_refused(value, key):
    with pytest.raises(ConfigError, match=key):
        gym.make(FULL_ID, turbulence=value)


# --------------------------------------------------------------------------- sensors
def _paired(env_id, kw, n=60, seed=8):
    """(obs, flights) of an env with ``kw`` and of the nominal env, the same seed/actions."""
    out = []
    for k in (kw, {}):
        env = gym.make(env_id, scenario="stall", **k)
        obs, info = env.reset(seed=seed)
        acts = np.random.default_rng(3).uniform(-0.5, 0.5, (n, *env.action_space.shape))
        o, f, pinfo = [obs], [info["flight"]], info.get("perturbation")
        for a in acts.astype(np.float32):
            obs, _, te, tr, info = env.step(a)
            o.append(obs)
            f.append(info["flight"])
            if te or tr:
                break
        out.append((np.array(o), f, pinfo, env.unwrapped.observation_names))
    return out


@pytest.mark.parametrize("env_id", IDS)
def test_sensor_noise_and_bias(env_id):
    kw = {"sensor_noise": {"q_rad_s": {"noise": 0.01}, "airspeed_mps": {"bias": 0.5}}}
    (o1, f1, p1, names), (o0, f0, _, _) = _paired(env_id, kw)
    assert f1 == f0  # info["flight"] is the true state: the noise never reaches the physics
    iq, iv = names.index("q"), names.index("V")
    dq = o1[:, iq] - o0[:, iq]
    assert len(dq) > 40
    assert dq.std() == pytest.approx(0.01, rel=0.25)  # ~50 samples: +-10 % (1 sigma)
    bias = p1["sensor_bias"]["airspeed_mps"]
    assert p1["sensor_bias"]["q_rad_s"] == 0.0
    # V is observed as (V - 40) / 20: a constant offset bias / 20
    np.testing.assert_allclose(o1[:, iv] - o0[:, iv], bias / 20.0, atol=1e-5)
    others = [k for k, n in enumerate(names) if n not in ("q", "V")]
    assert np.array_equal(o1[:, others], o0[:, others])


def test_sensor_bias_draws_per_episode():
    env = gym.make(FULL_ID, sensor_noise={"alpha_rad": {"bias": 0.02}})
    b = [env.reset(seed=s)[1]["perturbation"]["sensor_bias"]["alpha_rad"] for s in range(200)]
    assert np.std(b) == pytest.approx(0.02, rel=0.2)
    assert len(set(b)) == 200


@pytest.mark.parametrize("env_id", IDS)
def test_observation_delay(env_id):
    (o2, f2, _, _), (o0, f0, _, _) = _paired(env_id, {"observation_delay_steps": 2})
    assert f2 == f0
    assert np.array_equal(o2[:3], np.repeat(o0[:1], 3, axis=0))
    assert np.array_equal(o2[2:], o0[:-2])


def test_sensor_presets_and_bad_values():
    for name in pert.SENSOR_PRESETS:
        spec = pert.sensor_spec(name)
        assert spec.shape == (2, 12) and (spec > 0).all()
    assert (pert.sensor_spec("high") > pert.sensor_spec("low")).all()
    with pytest.raises(ConfigError, match="sensor_noise.alpha_rad.noise"):
        gym.make(FULL_ID, sensor_noise={"alpha_rad": {"noise": 1.0}})
    with pytest.raises(ConfigError, match="sensor_noise"):
        gym.make(FULL_ID, sensor_noise={"speed": {"noise": 1.0}})
    with pytest.raises(ConfigError, match="observation_delay_steps"):
        gym.make(FULL_ID, observation_delay_steps=1.5)


# --------------------------------------------------------------------------- randomisation
@pytest.mark.parametrize("preset", ["mild", "strong"])
def test_randomised_parameters_inside_their_ranges(preset):
    from gtm_gym.dynamics.parameters import P

    env = gym.make(FULL_ID, randomize=preset)
    ranges = pert.RANDOMIZE_PRESETS[preset]
    seen = {k: [] for k in ranges}
    nominal = env.unwrapped._setup.model.par
    for seed in range(40):
        _, info = env.reset(seed=seed)
        d = info["perturbation"]["parameters"]
        assert set(d) == set(ranges)
        for k, v in d.items():
            lo, hi = ranges[k]
            assert lo <= v <= hi, (k, v)
            seen[k].append(v)
        par = env.unwrapped._PAR[0]
        assert par[P.M] == pytest.approx(nominal[P.M] * d["mass"])
        assert par[P.T_MAX] == pytest.approx(nominal[P.T_MAX] * d["thrust_max"])
        assert par[P.J + 4] == pytest.approx(nominal[P.J + 4] * d["inertia_y"])
        assert par[P.ENG_A0] == pytest.approx(nominal[P.ENG_A0] / d["engine_lag"] ** 2)
    for k, v in seen.items():  # uniform draws spread over the range
        lo, hi = ranges[k]
        assert max(v) - min(v) > 0.6 * (hi - lo), k


def test_unit_aero_scales_reproduce_the_nominal_trajectory():
    """Per-aircraft tables with every factor 1: the same numbers as the shared table."""
    kw = {"randomize": {"aero_static_X": [1.0, 1.0], "aero_damping_m": [1.0, 1.0]}}
    (o1, f1, p1, _), (o0, f0, _, _) = _paired(FULL_ID, kw)
    assert np.array_equal(o1, o0) and f1 == f0
    assert p1["parameters"] == {"aero_static_X": 1.0, "aero_damping_m": 1.0}


def test_heavier_aircraft_sinks():
    state, eta_u, thr_u = _trim()
    acts = [_action(FULL_ID, eta_u, thr_u)] * 20
    heavy = _flights(gym.make(FULL_ID, randomize={"mass": [1.2, 1.2]}), state, acts)
    nominal = _flights(gym.make(FULL_ID), state, acts)
    assert heavy[0]["nz_g"] == pytest.approx(nominal[0]["nz_g"] / 1.2)  # same lift, more weight
    # 20 % more weight than lift: it sinks (-0.9 m/s after 1 s, the trim holds 0)
    assert heavy[-1]["vertical_speed_mps"] < nominal[-1]["vertical_speed_mps"] - 0.5


def test_aero_scale_factors_by_monomial_class():
    from gtm_gym.aero.model import RATE_JACOBIAN_LAYOUT

    setup = gym.make(FULL_ID).unwrapped._setup
    m = setup.model
    cls = setup.classes[0]
    d = {"aero_control_m": 0.5, "aero_damping_Z": 2.0, "aero_static_l": 3.0}
    vals, dvals = pert.scaled_tables(m, d, cls, m.aero.table.outputs)
    v0, v1 = m.aero.vals.reshape(-1, 6), vals.reshape(-1, 6)
    assert (cls == 0).any() and (cls == 1).any() and (cls == 2).any()
    np.testing.assert_array_equal(v1[cls == 1, 4], 0.5 * v0[cls == 1, 4])
    np.testing.assert_array_equal(v1[cls == 2, 2], 2.0 * v0[cls == 2, 2])
    np.testing.assert_array_equal(v1[cls == 0, 3], 3.0 * v0[cls == 0, 3])
    np.testing.assert_array_equal(v1[cls == 0, 4], v0[cls == 0, 4])
    j = RATE_JACOBIAN_LAYOUT.index(("qhat", "Z"))
    dv0, dv1 = m.dvals.reshape(-1, 12), dvals.reshape(-1, 12)
    np.testing.assert_array_equal(dv1[:, j], 2.0 * dv0[:, j])


def test_randomisation_same_seed_single_and_vector():
    kw = {"randomize": "strong", "scenario": "stall"}
    venv = gym.make_vec(FULL_ID, num_envs=3, vectorization_mode="vector_entry_point", **kw)
    vobs, vinfo = venv.reset(seed=40)
    masses = vinfo["perturbation"]["parameters"]["mass"]
    assert len(set(masses.tolist())) == 3
    for i in range(3):
        obs, info = gym.make(FULL_ID, **kw).reset(seed=40 + i)
        assert info["perturbation"]["parameters"]["mass"] == masses[i]
        assert np.array_equal(obs, vobs[i])


@pytest.mark.parametrize(
    ("value", "key"),
    [
        ("wild", "randomize"),
        ({"mass": [0.9]}, "randomize.mass"),
        ({"mass": [1.1, 0.9]}, "randomize.mass"),
        ({"mass": [0.1, 1.0]}, r"randomize.mass\[0\]"),
        ({"wingspan": [1.0, 1.1]}, "randomize"),
    ],
)
def test_bad_randomize_refused(value, key):
    with pytest.raises(ConfigError, match=key):
        gym.make(FULL_ID, randomize=value)


# --------------------------------------------------------------------------- aero lists
def _scaled_csv(tmp_path, name, eta_factor):
    """The seed table with its elevator terms scaled, as a CSV model file."""
    import dataclasses

    from gtm_gym import aero

    table = aero.load().table
    eta = table.exponents[:, table.variables.index("eta")] > 0
    value = np.where(eta, table.value * eta_factor, table.value)
    path = tmp_path / f"{name}.csv"
    dataclasses.replace(table, value=value).save(path)
    return str(path)


def test_aero_list_identical_models_reproduce_nominal(tmp_path):
    copy = _scaled_csv(tmp_path, "copy", 1.0)
    kw = {"scenario": "stall"}
    venv = gym.make_vec(
        FULL_ID, num_envs=6, vectorization_mode="vector_entry_point", aero=["seed", copy], **kw
    )
    ref = gym.make_vec(FULL_ID, num_envs=6, vectorization_mode="vector_entry_point", **kw)
    o1, info = venv.reset(seed=1)
    o0, _ = ref.reset(seed=1)
    assert set(info["perturbation"]["aero"].tolist()) == {"seed", copy}
    acts = np.random.default_rng(0).uniform(-1, 1, (30, 6, 4)).astype(np.float32)
    for a in acts:
        assert np.array_equal(o1, o0)
        o1 = venv.step(a)[0]
        o0 = ref.step(a)[0]


def test_aero_list_each_aircraft_flies_its_model(tmp_path):
    weak = _scaled_csv(tmp_path, "weak", 0.5)
    kw = {"scenario": "stall"}
    venv = gym.make_vec(
        FULL_ID, num_envs=6, vectorization_mode="vector_entry_point", aero=["seed", weak], **kw
    )
    _, info = venv.reset(seed=30)
    names = info["perturbation"]["aero"].tolist()
    assert set(names) == {"seed", weak}
    acts = np.random.default_rng(0).uniform(-1, 1, (10, 6, 4)).astype(np.float32)
    vobs = [venv.step(a)[0] for a in acts]
    for i, name in enumerate(names):
        env = gym.make(FULL_ID, aero=name, **kw)
        env.reset(seed=30 + i)
        for k, a in enumerate(acts):
            obs, _, te, tr, _ = env.step(a[i])
            assert np.array_equal(obs, vobs[k][i]), (i, name, k)
            if te or tr:
                break


def test_aero_list_weights_by_repeated_names(tmp_path):
    """aero=[a, a, b]: a is drawn for 2/3 of the aircraft (within 4 binomial standard
    deviations over 50 resets of 64 aircraft)."""
    weak = _scaled_csv(tmp_path, "weak", 0.5)
    venv = gym.make_vec(
        FULL_ID, num_envs=64, vectorization_mode="vector_entry_point", aero=["seed", "seed", weak]
    )
    n_a = n = 0
    for s in range(0, 64 * 50, 64):
        _, info = venv.reset(seed=s)
        names = info["perturbation"]["aero"].tolist()
        n_a += names.count("seed")
        n += len(names)
    assert abs(n_a / n - 2 / 3) < 4.0 * math.sqrt(2 / 9 / n)
    with pytest.raises(ConfigError, match="1 to 4"):
        gym.make(FULL_ID, aero=["seed"] * 5)


def test_bad_aero_lists_refused():
    with pytest.raises(ConfigError, match="1 to 4"):
        gym.make(FULL_ID, aero=[])
    with pytest.raises(ConfigError, match="aero"):
        gym.make(FULL_ID, aero=["seed", "no-such-model"])


# --------------------------------------------------------------------------- plumbing
ALL_ON = {
    "turbulence": "moderate",
    "randomize": "strong",
    "sensor_noise": "moderate",
    "observation_delay_steps": 1,
    "wind": {
        "speed_mps": 5.0,
        "direction_deg": 30.0,
        "gusts": [{"start_s": 1.0, "length_m": 30.0, "w_mps": -2.0}],
    },
}


def test_config_file_with_every_robustness_argument(tmp_path):
    import yaml

    path = tmp_path / "robust.yaml"
    path.write_text(yaml.safe_dump(ALL_ON))
    env = gym.make(FULL_ID, config=str(path))
    _, info = env.reset(seed=0)
    p = info["perturbation"]
    assert set(p) == {"parameters", "turbulence", "sensor_bias"}
    for k in pert.TURBULENCE_KEYS:
        assert p["turbulence"][k] > 0.0
    for _ in range(30):
        obs, r, te, tr, info = env.step(env.action_space.sample())
        assert np.isfinite(obs).all() and np.isfinite(r)
        if te or tr:
            break


@pytest.mark.parametrize("mode", ["same_step", "next_step"])
def test_vector_env_all_on_pickles_and_autoresets(mode):
    venv = gym.make_vec(
        FULL_ID, num_envs=4, vectorization_mode="vector_entry_point", autoreset_mode=mode, **ALL_ON
    )
    venv.reset(seed=0)
    acts = np.random.default_rng(0).uniform(-1, 1, (80, 4, 4)).astype(np.float32)
    for a in acts[:10]:
        venv.step(a)
    clone = pickle.loads(pickle.dumps(venv))
    resets, started = 0, np.zeros(4, dtype=bool)
    for a in acts[10:]:
        o1, r1, te, tr, info = venv.step(a)
        o2, r2, *_ = clone.step(a)
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2)
        # the new episodes' draws: at the end's step (same_step) or at the next (next_step)
        expect = (te | tr) if mode == "same_step" else started
        if expect.any():
            resets += 1
            assert np.array_equal(info["_perturbation"], expect)
            assert np.isfinite(info["perturbation"]["parameters"]["mass"][expect]).all()
        else:
            assert "perturbation" not in info
        started = te | tr
    assert resets > 0


def test_sb3_adapter_with_perturbations():
    pytest.importorskip("stable_baselines3")
    from gtm_gym.envs.sb3 import make_sb3_vec_env

    venv = make_sb3_vec_env(FULL_ID, 4, 0, **ALL_ON)
    obs = venv.reset()
    assert obs.shape == (4, 18)
    for _ in range(40):
        obs, rew, dones, infos = venv.step(np.zeros((4, 4), dtype=np.float32))
        assert np.isfinite(obs).all()


def test_aero_list_both_fits():
    """aero=["cunis2018", "cunis2019"]: each aircraft flies its drawn fit with that fit's own
    parameter set, exactly as a single env of that fit (one physics rate for the list)."""
    from gtm_gym import aero

    if "cunis2019" not in aero.available():
        pytest.skip("the built-in cunis2019 model is not in this checkout")
    kw = {"scenario": "stall", "physics_hz": 200.0}
    venv = gym.make_vec(
        FULL_ID,
        num_envs=6,
        vectorization_mode="vector_entry_point",
        aero=["cunis2018", "cunis2019"],
        **kw,
    )
    _, info = venv.reset(seed=50)
    names = info["perturbation"]["aero"].tolist()
    assert set(names) == {"cunis2018", "cunis2019"}
    acts = np.random.default_rng(1).uniform(-1, 1, (10, 6, 4)).astype(np.float32)
    vobs = [venv.step(a)[0] for a in acts]
    for i, name in enumerate(names):
        env = gym.make(FULL_ID, aero=name, **kw)
        env.reset(seed=50 + i)
        for k, a in enumerate(acts):
            obs, _, te, tr, _ = env.step(a[i])
            assert np.array_equal(obs, vobs[k][i]), (i, name, k)
            if te or tr:
                break


@pytest.mark.parametrize(
    ("env_id", "kwargs"),
    [
        (FULL_ID, {"randomize": "strong", "aero": ["cunis2018", "cunis2019"]}),
        (LONG_ID, {"randomize": "strong"}),
        (FULL_ID, {"randomize": {"mass": [0.9, 1.1]}}),  # parameters only, nominal tables
        (FULL_ID, {}),
    ],
)
def test_episode_model_is_the_aircraft_the_env_flies(env_id, kwargs):
    """The env's episode_model() integrates, in its own step, to the env's state bit for bit
    (the drawn parameters, tables and model), while the nominal model does not."""
    env = gym.make(env_id, scenario="stall", **kwargs).unwrapped
    speed_nominal = gym.make(env_id, scenario="stall").unwrapped._setup.cfg_array[CF.S_SPEED]
    moved = 0.0
    for seed in range(3):
        _, info = env.reset(seed=seed)
        model, speed_min = env.episode_model()
        assert np.array_equal(model.par, env._PAR[0])
        # the success speed scales with the 1-g stall speed: sqrt(m / (rho C_Z scale))
        d = info.get("perturbation", {}).get("parameters", {})
        if info.get("perturbation", {}).get("aero", "cunis2018") == "cunis2018":
            k = d.get("mass", 1.0) / (d.get("air_density", 1.0) * d.get("aero_static_Z", 1.0))
            assert speed_min == pytest.approx(speed_nominal * math.sqrt(k), rel=1e-12)
        rng = np.random.default_rng(seed)
        for _ in range(5):
            a = rng.uniform(-1.0, 1.0, env.action_space.shape).astype(np.float32)
            env.step_past_end(a)  # the commands of a, then their flight from this state
            x, u = env.model_state.copy(), env.commands.copy()
            env.step_past_end(a)
            n_sub = env._setup.n_sub
            assert np.array_equal(model.step(x, u, n_sub=n_sub), env.model_state)
            nominal = env._setup.model.step(x, u, n_sub=n_sub)
            moved = max(moved, float(np.max(np.abs(nominal - env.model_state))))
    assert (moved > 1e-6) == bool(kwargs)


def test_episode_model_needs_a_reset_and_keeps_the_nominal_model():
    env = gym.make(FULL_ID, randomize="strong").unwrapped
    with pytest.raises(RuntimeError, match="reset"):
        env.episode_model()
    nominal = env._setup.model.par.copy()
    env.reset(seed=1)
    model, _ = env.episode_model()
    assert model is not env._setup.model
    assert np.array_equal(env._setup.model.par, nominal)
    assert not np.array_equal(model.par, nominal)
