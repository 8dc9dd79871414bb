"""The built-in corrected fit (cunis2019) and the per-model facts of issue 10.

Figures pinned here are the 2019 paper's (level trim at 35 m/s) and MODEL_NOTES §7b (high-alpha
equilibrium and its lateral root); the listing comparisons skip when shared/reference is absent.
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gtmpw_util import oracle_coefficients, read_oracle, reference

import gtm_gym  # noqa: F401
from gtm_gym import aero
from gtm_gym.aero.gtmpw import parse_gtmpw
from gtm_gym.dynamics import (
    FullModel,
    LongitudinalModel,
    Parameters,
    eigenvalues,
    equilibria,
    stall_speed,
    trim_level,
)

ROOT = Path(__file__).resolve().parents[1]


def _generator():
    spec = importlib.util.spec_from_file_location("gen", ROOT / "tools" / "generate_cunis2019.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


# ------------------------------------------------------------------ the data file
def test_shipped_table_is_the_importers_output_on_the_listing():
    listing = reference("v2")
    shipped = aero.model.builtin_path("cunis2019").read_text(encoding="utf-8")
    assert shipped == _generator().render(listing)
    table = aero.load("cunis2019").table
    imported = parse_gtmpw(listing)
    assert table.n_terms == imported.n_terms == 1464
    np.testing.assert_array_equal(table.exponents, imported.exponents)
    np.testing.assert_array_equal(table.value, imported.value)  # repr round-trips exactly


def test_load_equals_an_independent_evaluation_of_the_listing():
    folder = reference("v2")
    alpha0, polys = read_oracle(folder)
    model = aero.load("cunis2019")
    rng = np.random.default_rng(7)
    d = math.radians
    n = 5000
    x = (
        rng.uniform(d(-5), d(85), n),
        rng.uniform(d(-45), d(45), n),
        rng.uniform(d(-20), d(20), n),
        rng.uniform(d(-30), d(20), n),
        rng.uniform(d(-30), d(30), n),
        rng.uniform(-0.107, 0.107, n),
        rng.uniform(-0.0075, 0.0075, n),
        rng.uniform(-0.112, 0.112, n),
    )
    pre, s_pre = oracle_coefficients(polys, x, 1)
    post, s_post = oracle_coefficients(polys, x, 2)
    is_pre = (x[0] <= alpha0)[:, None]
    want, scale = np.where(is_pre, pre, post), np.where(is_pre, s_pre, s_post)
    err = np.max(np.abs(model.coefficients(*x) - want) / np.maximum(1.0, scale))
    assert err <= 1e-12, err  # same tolerance argument as tests/test_aero_gtmpw.py (RTOL)


@pytest.mark.parametrize(
    ("output", "piece", "exps", "value"),
    [  # read by hand from the listing's C_X alpha blocks
        ("X", "pre", (0,) * 8, -0.038732),
        ("X", "pre", (1, 0, 0, 0, 0, 0, 0, 0), 0.24362),
        ("X", "pre", (2, 0, 0, 0, 0, 0, 0, 0), 4.4516),
        ("X", "pre", (3, 0, 0, 0, 0, 0, 0, 0), -17.394),
        ("X", "post", (0,) * 8, 0.01884),
        ("X", "post", (3, 0, 0, 0, 0, 0, 0, 0), -0.022361),
    ],
)
def test_hand_pinned_terms(output, piece, exps, value):
    t = aero.load("cunis2019").table
    mask = t.terms(output, piece, "alpha") & np.all(t.exponents == np.array(exps), axis=1)
    assert mask.sum() == 1
    assert math.isclose(float(t.value[mask][0]), value, rel_tol=0, abs_tol=1e-12)


def test_table_shape_and_provenance():
    t = aero.load("cunis2019").table
    assert (t.n_terms, t.max_degree) == (1464, 4)
    assert math.isclose(math.degrees(t.alpha0_rad), 16.111, abs_tol=5e-4)
    head = aero.model.builtin_path("cunis2019").read_text(encoding="utf-8")[:2000]
    for fact in (
        "a91f8b62882b06362d309d7330270fce0ac3e6ec",
        "GPL",
        "hal-01808649v3",
        "fullenvelope_xzm.m",
        "fullenvelope_yln.m",
        "Cunis",
    ):
        assert fact in head


def test_names_and_alias():
    assert {"cunis2018", "cunis2019", "seed"} <= set(aero.available())
    a, b = aero.load("seed"), aero.load("cunis2018")
    assert a.name == b.name == "cunis2018"
    np.testing.assert_array_equal(a.table.value, b.table.value)
    with pytest.raises(ValueError, match="unknown aero model"):
        aero.load("cunis2020")


# ------------------------------------------------------------------ parameters per model
def test_each_model_names_its_parameter_set():
    assert FullModel(aero="cunis2019").params == Parameters.gtm_design()
    assert FullModel(aero="cunis2018").params == Parameters.seed()
    assert FullModel(aero="cunis2019", params=Parameters.seed()).params == Parameters.seed()
    assert LongitudinalModel(aero="cunis2019").params == Parameters.gtm_design()
    env = gym.make("GTMStallRecovery-v0", aero="cunis2019").unwrapped
    assert env._setup.params == Parameters.gtm_design()
    env = gym.make("GTMStallRecovery-v0", aero="cunis2019", params="seed").unwrapped
    assert env._setup.params == Parameters.seed()
    assert gym.make("GTMStallRecovery-v0").unwrapped._setup.params == Parameters.seed()


# ------------------------------------------------------------------ the paper's figures
def test_level_trim_35_mps_matches_the_2019_paper():
    r = trim_level(FullModel(aero="cunis2019"), 35.0)
    # printed 6.716 deg, -1.145 deg, 28.14 N: within half a unit of the last printed digit
    assert abs(r.alpha_deg - 6.716) <= 5e-4
    assert abs(r.eta_deg - -1.145) <= 5e-4
    assert abs(r.thrust_n - 28.14) <= 5e-3


def test_high_alpha_equilibrium_and_its_lateral_instability():
    m = FullModel(aero="cunis2019", surface_lag=False, engine_lag=False)
    eq = equilibria(m, math.radians(-30.0), m.params.thrust_idle_n)[-1]
    # MODEL_NOTES §7b prints alpha 22.2 deg, V 27.0 m/s, gamma -22.9 deg (26.95 m/s here)
    assert abs(eq.alpha_deg - 22.2) <= 0.05 and abs(eq.V - 27.0) <= 0.1
    assert abs(eq.gamma_deg - -22.9) <= 0.05
    lm = LongitudinalModel(aero="cunis2019", surface_lag=False, engine_lag=False)
    eql = equilibria(lm, math.radians(-30.0), lm.params.thrust_idle_n)[-1]
    assert abs(eql.alpha - eq.alpha) < 1e-6
    assert np.all(eigenvalues(lm, eql.state, eql.controls, reduced=True).real < 0)
    eig6 = eigenvalues(m, eq.state, eq.controls, reduced=True)
    unstable = eig6[eig6.real > 0]
    # one real lateral root near +0.7 1/s (MODEL_NOTES §7b): it rolls off within seconds
    assert len(unstable) == 1 and abs(unstable[0].imag) < 1e-9
    assert 0.5 < unstable[0].real < 0.9


def test_short_period_and_dutch_roll_oscillate_on_2019_not_on_2018():
    def modes(name):
        m = FullModel(aero=name, surface_lag=False, engine_lag=False)
        r = trim_level(m, 35.0)
        return eigenvalues(m, r.state, r.controls, reduced=True)

    e19, e18 = modes("cunis2019"), modes("cunis2018")
    # 2019: short period -2.47 +- 4.90j and Dutch roll -0.70 +- 5.13j (MODEL_NOTES §7b)
    assert np.min(np.abs(e19 - (-2.47 + 4.90j))) < 0.02
    assert np.min(np.abs(e19 - (-0.70 + 5.13j))) < 0.02
    # 2018: no oscillation faster than the phugoid; its fastest poles are real near -176
    assert np.max(np.abs(e18.imag)) < 0.5 and e18.real.min() < -150


# ------------------------------------------------------------------ stall speed
@pytest.mark.parametrize(("name", "want"), [("cunis2018", 27.587), ("cunis2019", 28.104)])
def test_stall_speed_per_model(name, want):
    m = FullModel(aero=name)
    vs, alpha_max = stall_speed(m)
    assert abs(vs - want) < 5e-3
    assert alpha_max <= m.aero.alpha0 + 1e-12  # from the attached-flow piece
    # the published 1-g stall speed of the GTM is about 28.6 m/s (MODEL_NOTES §8)
    assert abs(vs - 28.6) / 28.6 < 0.05
    # independent check: at V_s and C_L,max the lift equals the weight
    c = m.aero.coefficients_pre(alpha_max)
    cl = c[0] * math.sin(alpha_max) - c[2] * math.cos(alpha_max)
    p = m.params
    assert math.isclose(0.5 * p.rho * vs**2 * p.S * cl, p.m * p.g, rel_tol=1e-12)
    env = gym.make("GTMStallRecovery-v0", aero=name).unwrapped
    assert env._setup.stall_speed_mps == vs


# ------------------------------------------------------------------ imported 2018 listing
def test_trim_and_deep_stall_on_an_imported_2018_listing(tmp_path, monkeypatch):
    folder = reference("v1")
    monkeypatch.setenv("GTM_GYM_DATA_DIR", str(tmp_path))
    parse_gtmpw(folder).save(aero.model.user_table_path("gtmpw2018"))
    m = FullModel(aero="gtmpw2018")
    r = trim_level(m, 35.0)
    assert r.residual < 1e-7 and 5.0 < r.alpha_deg < 9.0
    eqs = equilibria(m, math.radians(-30.0), m.params.thrust_idle_n)
    assert eqs and eqs[-1].alpha > m.aero.alpha0
    env = gym.make("GTMStallRecovery-v0", aero="gtmpw2018", scenario="deep_stall")
    obs, info = env.reset(seed=0)
    assert np.all(np.isfinite(obs)) and info["flight"]["alpha_rad"] > m.aero.alpha0


def test_cunis2019_env_episode_runs_and_is_deterministic():
    def run():
        env = gym.make("GTMStallRecovery-v0", aero="cunis2019", scenario="mixed")
        obs, _ = env.reset(seed=3)
        out = [obs]
        for k in range(100):
            obs, r, te, tr, _ = env.step(np.full(4, 0.3 * math.sin(0.1 * k), np.float32))
            out.append(obs)
            if te or tr:
                break
        return np.array(out)

    a, b = run(), run()
    assert np.array_equal(a, b) and np.all(np.isfinite(a))


def test_physics_rate_default_per_model():
    # cunis2019 runs ROS2 at 10 ms by default (integration study), everything else at 5 ms
    assert gym.make("GTMStallRecovery-v0", aero="cunis2019").unwrapped.config["physics_hz"] == 100
    assert gym.make("GTMStallRecovery-v0").unwrapped.config["physics_hz"] == 200
    env = gym.make("GTMStallRecovery-v0", aero="cunis2019", physics_hz=200.0).unwrapped
    assert env.config["physics_hz"] == 200 and env._setup.n_sub == 10
