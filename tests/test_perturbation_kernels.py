"""The batched, compiled per-episode perturbation draws (gtm_gym.envs.perturbation.
EpisodeDraws, gtm_gym.envs.perturbation_kernels) give the numbers of the Python reference
(apply_parameters, TableScaler, turbulence_values, stall_factor and the wind added to the
initial velocity) bit for bit: same generator streams, same parameter rows, tables,
perturbation rows, initial states and info["perturbation"]."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import gtm_gym  # noqa: F401  (registers the ids)
from gtm_gym.dynamics import atmosphere as atm
from gtm_gym.dynamics import frames
from gtm_gym.dynamics.kernels import FS, LS
from gtm_gym.dynamics.parameters import P
from gtm_gym.envs import ConfigError, core, layout
from gtm_gym.envs import perturbation as pert
from gtm_gym.envs import perturbation_kernels as pk

FULL_ID = "GTMStallRecovery-v0"
LONG_ID = "GTMStallRecoveryLongitudinal-v0"
WIND = {
    "speed_mps": 7.0,
    "direction_deg": 25.0,
    "vertical_mps": 1.0,
    "gusts": [{"start_s": 1.0, "length_m": 40.0, "w_mps": 2.0}],
}
CASES = [
    (
        FULL_ID,
        {
            "randomize": "strong",
            "turbulence": "moderate",
            "sensor_noise": "high",
            "wind": WIND,
            "aero": ["cunis2018", "cunis2019"],
        },
    ),
    (
        LONG_ID,
        {
            "randomize": "strong",
            "turbulence": "moderate",
            "sensor_noise": "moderate",
            "wind": WIND,
            "aero": ["cunis2018", "cunis2019"],
        },
    ),
    (FULL_ID, {"randomize": "mild", "turbulence": {"w20_mps": 20.0}}),
    (
        FULL_ID,
        {
            "randomize": {"mass": [0.8, 1.2], "aero_control_m": [0.5, 1.5]},
            "turbulence": {
                "sigma_u_mps": 1.0,
                "sigma_v_mps": 2.0,
                "sigma_w_mps": 0.5,
                "length_u_m": 200.0,
                "length_v_m": 100.0,
                "length_w_m": 50.0,
            },
        },
    ),
    (LONG_ID, {"turbulence": "severe", "aero": ["cunis2019", "cunis2018"]}),
    (FULL_ID, {"sensor_noise": "low", "observation_delay_steps": 2}),
    (LONG_ID, {"randomize": {"cg_x_m": [-0.02, 0.02], "inertia_y": [0.7, 1.3]}}),
]


def _episodes(s) -> pert.EpisodeDraws:
    return pert.EpisodeDraws(
        s.models,
        s.aero_names,
        s.kind,
        s.ranges,
        s.classes,
        s.stall_speeds,
        s.speed_min_factor,
        s.wind,
        s.turbulence,
        s.sensor,
        s.per_table,
        int(s.si[core.SI.TAB_VMAX]),
    )


def _reference(s, rng, ic_altitude, x):
    """The per-episode draw and start in Python (the reference implementation)."""
    params = pert.ParameterDraw(s.ranges)(rng)
    model = int(rng.integers(len(s.models))) if len(s.models) > 1 else 0
    key = int(rng.integers(0, 2**52)) if (s.turbulence or s.sensor is not None) else 0
    bias = (
        rng.standard_normal(core.N_NOISE) * s.sensor[1]
        if s.sensor is not None
        else np.zeros(core.N_NOISE)
    )
    q = s.models[model]
    par = pert.apply_parameters(q.par, params)
    tab = None
    if s.per_table:
        sc = pert.TableScaler(q, s.classes[model], q.aero.table.outputs)
        vals, dvals = np.empty_like(sc.vals), np.empty_like(sc.dvals)
        sc.write(sc.factors(params), vals, dvals)
        tab = (vals, dvals)
    x = x.copy()
    if s.wind is not None:
        wn, we, wd = s.wind[:3].tolist()
        if s.kind == layout.FULL:
            R = frames.dcm_from_quaternion(x[FS.Q0 : FS.Q3 + 1])
            # R^T w summed in order (a BLAS product's rounding depends on the CPU's kernel)
            for k in range(3):
                x[FS.U + k] += R[0, k] * wn + R[1, k] * we + R[2, k] * wd
        else:
            vx = x[LS.V] * math.cos(x[LS.GAMMA]) + wn
            vz = x[LS.V] * math.sin(x[LS.GAMMA]) - wd
            x[LS.V] = math.hypot(vx, vz)
            x[LS.GAMMA] = math.atan2(vz, vx)
    pt = np.zeros(core.PT.N)
    pt[atm.T.KEY] = key
    pt[atm.T.H_REF] = ic_altitude
    pt[atm.T.GON : atm.T.GON + atm.MAX_GUSTS] = -1.0
    info: dict = {}
    if params:
        info["parameters"] = dict(params)
    if len(s.models) > 1:
        info["aero"] = s.aero_names[model]
    if s.turbulence is not None:
        tv = pert.turbulence_values(s.turbulence, ic_altitude, float(par[P.B]))
        T = atm.T
        pt[[T.SU, T.SV, T.SW, T.LU, T.LV, T.LW, T.SP]] = list(tv.values())
        info["turbulence"] = tv
    if s.sensor is not None:
        pt[core.PT.BIAS : core.PT.BIAS + core.N_NOISE] = bias
        info["sensor_bias"] = dict(zip(core.NOISE_CHANNELS, bias.tolist(), strict=True))
    pt[core.PT.MODEL] = model
    pt[core.PT.SPEED_MIN] = s.speed_min_factor * s.stall_speeds[model] * pert.stall_factor(params)
    return par, tab, model, x, pt, info


def _same(a, b) -> bool:
    """Bit-identical float arrays."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.mark.parametrize(("env_id", "kwargs"), CASES)
def test_batched_draws_equal_the_python_reference(env_id, kwargs):
    env = gym.make(env_id, **kwargs).unwrapped
    s = env._setup
    ep = _episodes(s)
    n = 40
    rows = [3, 0, 17, 39, 8, 21]  # any subset, any order
    seeds = {i: 100 + i for i in rows}
    rngs = [pert.generator(seeds.get(i, 0)) for i in range(n)]
    ref_rngs = {i: pert.generator(seeds[i]) for i in rows}
    rec = ep.new_records(n)
    width = s.models[0].par.size
    PAR = np.zeros((n, width))
    TAB = np.zeros((n, max(int(s.si[core.SI.TAB_LEN]), 1)))
    PTB = np.zeros((n, core.PT.N))
    n_state = FS.N if s.kind == layout.FULL else LS.N
    X = np.zeros((n, n_state))
    state_rng = np.random.default_rng(5)
    for rnd in range(3):  # a redraw of the same rows continues each generator
        ep.draw(rngs, rows, rec, PAR, TAB)
        alts = state_rng.uniform(20.0, 2600.0, len(rows))  # the Dryden forms' three bands
        for i in rows:
            X[i] = state_rng.normal(size=n_state)
            if s.kind == layout.FULL:
                X[i, FS.U] += 40.0
                X[i, FS.Q0 : FS.Q3 + 1] /= np.linalg.norm(X[i, FS.Q0 : FS.Q3 + 1])
            else:
                X[i, LS.V] += 40.0
        x_in = X.copy()
        ep.start(rows, alts, rec, X, PAR, PTB)
        for k, i in enumerate(rows):
            par, tab, model, x, pt, info = _reference(s, ref_rngs[i], float(alts[k]), x_in[i])
            assert _same(PAR[i], par), (rnd, i, np.flatnonzero(PAR[i] != par))
            if tab is not None:
                vmax = int(s.si[core.SI.TAB_VMAX])
                assert _same(TAB[i, : len(tab[0])], tab[0])
                assert _same(TAB[i, vmax : vmax + len(tab[1])], tab[1])
            assert _same(X[i], x), (rnd, i)
            assert _same(PTB[i], pt), (rnd, i, np.flatnonzero(PTB[i] != pt))
            got = ep.info(rec[i])
            assert got == info
            assert all(
                type(v) is float for d in got.values() if isinstance(d, dict) for v in d.values()
            )
        # the generators are where the reference left them
        for i in rows:
            assert rngs[i].random() == ref_rngs[i].random()


def test_stacked_info_matches_the_per_row_info():
    env = gym.make(FULL_ID, **CASES[0][1]).unwrapped
    ep = _episodes(env._setup)
    n = 12
    rngs = [pert.generator(i) for i in range(n)]
    rec = ep.new_records(n)
    PAR, TAB = np.zeros((n, P.N)), np.zeros((n, int(env._setup.si[core.SI.TAB_LEN])))
    X, PTB = np.zeros((n, FS.N)), np.zeros((n, core.PT.N))
    X[:, FS.Q0] = 1.0
    rows = [1, 4, 5, 11]
    ep.draw(rngs, rows, rec, PAR, TAB)
    ep.start(rows, [300.0, 100.0, 900.0, 1500.0], rec, X, PAR, PTB)
    st = ep.stacked_info(rec, rows, n)
    assert set(st) == {"parameters", "aero", "turbulence", "sensor_bias"}
    for i in range(n):
        info = ep.info(rec[i])
        for group, value in st.items():
            if group == "aero":
                assert value[i] == (info["aero"] if i in rows else "")
                continue
            for key, col in value.items():
                if i in rows:
                    assert col[i] == info[group][key]
                else:
                    assert math.isnan(col[i])
    # the block of the former numpy construction, bit for bit (NaN bits included)
    block = np.full((ep.width, n), np.nan)
    block[:, rows] = rec[rows].T
    expect = {
        "parameters": block[3 : ep.t0],
        "turbulence": block[ep.t0 : ep.b0],
        "sensor_bias": block[ep.b0 :],
    }
    for group, rows_of in expect.items():
        got = np.array(list(st[group].values()))
        assert got.tobytes() == rows_of.tobytes(), group
        assert all(v.flags.c_contiguous and v.dtype == np.float64 for v in st[group].values())
    assert ep.stacked_info(rec, [], n) == {}


def test_compiled_dryden_forms_equal_the_python_ones():
    """The compiled Dryden intensities, scales and roll-gust sigma are the Python forms'
    numbers, across the low, blended and high altitude bands."""
    for h in np.concatenate([np.linspace(-5.0, 3000.0, 997), [304.8, 609.6, 3.0479]]):
        for w20 in (0.0, 7.7, 15.43, 23.15):
            assert pk.dryden_scales(h, w20) == atm.dryden_scales(h, w20)
            v = atm.dryden_scales(h, w20)
            assert pk.sigma_p(v[2], v[5], 2.09) == atm.sigma_p(v[2], v[5], 2.09)


def test_aero_factors_on_the_section_iii_fit_are_refused_at_construction():
    """The report's longitudinal fit has no rate-derivative table to scale: a clear error
    naming randomize at construction (it used to fail inside the first reset)."""
    with pytest.raises(ConfigError, match="randomize"):
        gym.make(LONG_ID, aero="report-longitudinal", randomize="strong")
    env = gym.make(LONG_ID, aero="report-longitudinal", randomize={"mass": [0.9, 1.1]})
    _, info = env.reset(seed=0)
    assert set(info["perturbation"]["parameters"]) == {"mass"}


def _raw_uniforms(raw):
    return (raw >> np.uint64(11)) * (1.0 / 2.0**53)


def _raw_key(raw):
    return (raw >> np.uint64(12)).astype(np.float64)


def test_raw_outputs_give_numpys_uniforms_and_key():
    """EpisodeDraws.draw takes PCG64's raw 64-bit outputs for the uniforms and the key (the
    conversions of perturbation_kernels.write_draws): they are the numbers of rng.random()
    (top 53 bits times 2**-53) and rng.integers(0, 2**52) (top 52 bits) bit for bit, and
    the generator ends where those calls leave it (many seeds, so that any rejection in
    numpy's bounded draw would show)."""
    for seed in range(300):
        a, b = pert.generator(seed), pert.generator(seed)
        u = a.random(29)
        key = a.integers(0, 2**52, size=40)
        raw = b.bit_generator.random_raw(69)
        assert _same(_raw_uniforms(raw[:29]), u)
        assert _same(_raw_key(raw[29:]), key.astype(np.float64))
        assert a.bit_generator.state == b.bit_generator.state
        # one at a time or as one array: the same numbers
        c = pert.generator(seed)
        one = [c.bit_generator.random_raw() for _ in range(69)]
        assert np.array_equal(np.array(one, dtype=np.uint64), raw)
    # the uniforms cover [0, 1) to the last bit
    assert _raw_uniforms(np.array([0, 2**64 - 1], dtype=np.uint64)).tolist() == [
        0.0,
        1.0 - 2.0**-53,
    ]


@pytest.mark.parametrize("bits", [np.random.PCG64, np.random.MT19937])
def test_draws_from_any_bit_generator_equal_the_sequential_calls(bits):
    """The batched draw gives the per-aircraft sequential calls' numbers (uniforms, model,
    key, normals in that order), for PCG64 (raw outputs) and another bit generator (the
    calls themselves), one aero model or two; generators end in the same state."""
    for kwargs in (CASES[0][1], {"randomize": "strong", "sensor_noise": "moderate"}):
        env = gym.make(FULL_ID, **kwargs).unwrapped
        ep = _episodes(env._setup)
        n = 9
        rngs = [np.random.Generator(bits(50 + i)) for i in range(n)]
        refs = [np.random.Generator(bits(50 + i)) for i in range(n)]
        rec = ep.new_records(n)
        PAR, TAB = np.zeros((n, P.N)), np.zeros((n, int(env._setup.si[core.SI.TAB_LEN])))
        rows = [7, 2, 3, 8]
        ep.draw(rngs, rows, rec, PAR, TAB)
        for i in rows:
            g = refs[i]
            v = ep.low + ep.span * g.random(ep.n_par)
            model = int(g.integers(ep.n_models)) if ep.n_models > 1 else 0
            key = float(g.integers(0, 2**52))
            bias = g.standard_normal(ep.n_noise) * ep.bias_sd
            assert rec[i, pk.I.MODEL] == model
            assert rec[i, pk.I.KEY] == key
            assert _same(rec[i, pk.I.PARAMS : pk.I.PARAMS + ep.n_par], v)
            assert _same(rec[i, ep.b0 :], bias)
            # where the calls left it (the next raw outputs agree)
            assert np.array_equal(
                rngs[i].bit_generator.random_raw(4), g.bit_generator.random_raw(4)
            )
        untouched = [i for i in range(n) if i not in rows]
        assert not rec[untouched].any()
