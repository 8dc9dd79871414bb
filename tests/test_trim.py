"""Trim, equilibria and linearisation (gtm_gym.dynamics.trim)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gtm_gym import aero
from gtm_gym.dynamics import (
    FS,
    LS,
    FullModel,
    LongitudinalModel,
    Parameters,
    TrimError,
    eigenvalues,
    equilibria,
    linearize,
    trim_level,
)

SPEEDS = (30.0, 35.0, 40.0, 45.0, 50.0)

# Regression values: computed once by trim_level itself (seed FullModel, seed parameters,
# gamma = 0) and pasted here. They guard against unnoticed changes, they are not an
# independent reference: test_level_trim_physics checks the physics.
# (V m/s, alpha deg, eta deg, thrust N)
LEVEL_TRIMS = (
    (30.0, 11.2333220196, -2.6212049932, 37.9441963413),
    (35.0, 7.3625806529, -1.1963381927, 23.2163056867),
    (40.0, 5.2792249342, -0.5226068160, 19.3905303603),
    (45.0, 3.9273973533, -0.0620858657, 19.4814634506),
    (50.0, 2.9801472265, 0.2857641969, 21.6817847409),
)

# Drift allowed over a 60 s hold started exactly at the trim (m/s, rad, m/s). The trim is
# a fixed point of the integrator up to its residual (< 1e-13 here): measured drifts are
# at most 4e-12 (altitude rate, Section III fit at 50 m/s), mostly exactly 0. The only
# unstable modes (phugoid at 30 m/s, Re 0.051 1/s; spiral, Re up to 0.17 1/s but not
# excited in symmetric flight) amplify that residual by at most e^(0.17*60) ~ 2.5e4.
HOLD_TOL = 1e-8


@pytest.fixture(scope="module")
def full():
    return FullModel()


@pytest.fixture(scope="module")
def long6():
    return LongitudinalModel(aero.load())


@pytest.fixture(scope="module")
def level_trims(full):
    return {V: trim_level(full, V) for V in SPEEDS}


# ------------------------------------------------------------------ level trim
@pytest.mark.parametrize(("V", "alpha_deg", "eta_deg", "thrust_n"), LEVEL_TRIMS)
def test_level_trim_regression_table(full, V, alpha_deg, eta_deg, thrust_n):
    t = trim_level(full, V)
    assert t.residual < 1e-9
    assert t.V == V and t.gamma == 0.0
    assert t.alpha_deg == pytest.approx(alpha_deg, rel=1e-6, abs=1e-6)
    assert t.eta_deg == pytest.approx(eta_deg, rel=1e-6, abs=1e-6)
    assert t.thrust_n == pytest.approx(thrust_n, rel=1e-6, abs=1e-6)


def test_level_trim_physics(full, level_trims):
    """Force and moment balances recomputed from the aero table and the parameters alone."""
    p = Parameters.seed()
    model = aero.load()
    dx = p.x_cg[0] - p.x_cg_ref[0]
    dz = p.x_cg[2] - p.x_cg_ref[2]
    W = p.m * p.g
    for V, t in level_trims.items():
        CX, CY, CZ, Cl, Cm, Cn = model.coefficients(t.alpha, eta=t.eta)
        ca, sa = math.cos(t.alpha), math.sin(t.alpha)
        CL, CD = CX * sa - CZ * ca, -CX * ca - CZ * sa
        qS = 0.5 * p.rho * V**2 * p.S
        cg = math.cos(t.gamma)
        # lift balances weight, thrust balances drag, the pitch moment vanishes (eq. 104)
        assert abs(qS * CL - (W * cg - t.thrust_n * sa)) < 1e-9 * W
        assert abs(t.thrust_n * ca - qS * CD - W * math.sin(t.gamma)) < 1e-9 * W
        M = p.l_t * t.thrust_n + qS * (p.c_A * Cm + CZ * dx - CX * dz)
        assert abs(M) < 1e-9 * qS * p.c_A
        assert CY == Cl == Cn == 0.0  # symmetric flight
        assert p.thrust_idle_n <= t.thrust_n <= p.thrust_max_n
        assert p.eta_min_rad <= t.eta <= p.eta_max_rad
        assert t.feasible
        assert t.alpha < model.alpha0  # the pre-stall branch
        # the state is the wings-level flight of the result; the real (clipped) model agrees
        o = full.outputs(t.state, t.controls)
        assert o["V"] == pytest.approx(V, abs=1e-12)
        assert o["alpha"] == pytest.approx(t.alpha, abs=1e-12)
        assert o["theta"] == pytest.approx(t.alpha + t.gamma, abs=1e-12)
        assert o["gamma"] == pytest.approx(t.gamma, abs=1e-12)
        assert o["q"] == o["p"] == o["r"] == o["beta"] == o["phi"] == 0.0
        xd = full.derivatives(t.state, t.controls)
        assert np.max(np.abs(np.delete(xd, [FS.NORTH, FS.EAST, FS.ALT]))) < 1e-9
    alphas = [level_trims[V].alpha for V in SPEEDS]
    assert np.all(np.diff(alphas) < 0.0)  # alpha decreases with V


@pytest.mark.parametrize("gamma_deg", [-3.0, 4.0])
def test_trim_on_a_slope(full, long6, gamma_deg):
    gamma = math.radians(gamma_deg)
    t = trim_level(full, 40.0, gamma)
    tl = trim_level(long6, 40.0, gamma)
    assert t.residual < 1e-9 and tl.residual < 1e-9
    assert full.outputs(t.state, t.controls)["gamma"] == pytest.approx(gamma, abs=1e-12)
    assert abs(t.alpha - tl.alpha) < 1e-9 and abs(t.thrust_n - tl.thrust_n) < 1e-9
    level = trim_level(full, 40.0)
    assert (t.thrust_n - level.thrust_n) * gamma_deg > 0.0  # climbing costs thrust


def test_infeasible_trim_is_flagged(full):
    """A steep descent needs thrust below idle: solved with the limits lifted, marked."""
    p = full.params
    t = trim_level(full, 50.0, math.radians(-10.0))
    assert t.thrust_n < p.thrust_idle_n
    assert not t.feasible and t.limits_exceeded == ("thrust",)  # the elevator is in range
    assert t.residual < 1e-9
    # the model itself clips the thrust to idle, so for it this is not an equilibrium
    assert abs(full.derivatives(t.state, t.controls)[FS.U]) > 0.1


def test_trim_does_not_converge_raises(full):
    with pytest.raises(TrimError, match="Newton did not converge"):
        trim_level(full, 1e-3)


@pytest.mark.parametrize("V", SPEEDS)
def test_longitudinal_model_has_the_same_trims(full, long6, level_trims, V):
    t, tl = level_trims[V], trim_level(long6, V)
    assert tl.residual < 1e-9
    assert abs(t.alpha - tl.alpha) < 1e-9
    assert abs(t.eta - tl.eta) < 1e-9
    assert abs(t.thrust_n - tl.thrust_n) < 1e-9
    assert tl.state[LS.THETA] == pytest.approx(tl.alpha, abs=1e-15)


def test_section_iii_model_trims(level_trims):
    """The separate Section III fit trims too (different numbers: a different fit)."""
    m = LongitudinalModel()
    for V in SPEEDS:
        t = trim_level(m, V)
        assert t.residual < 1e-9 and t.feasible
        assert abs(t.alpha - level_trims[V].alpha) < math.radians(1.0)


# ------------------------------------------------------------------ holds in simulation
def _drift(model, t, X):
    o = model.outputs(X, t.controls)
    slot = FS.ALT if isinstance(model, FullModel) else LS.ALT
    hdot = model.derivatives(X, t.controls)[:, slot] - t.V * math.sin(t.gamma)
    return (
        np.max(np.abs(o["V"] - t.V)),
        np.max(np.abs(o["alpha"] - t.alpha)),
        np.max(np.abs(o["gamma"] - t.gamma)),
        np.max(np.abs(hdot)),
    )


@pytest.mark.parametrize("V", SPEEDS)
@pytest.mark.parametrize("kind", ["full_lags", "full_ideal", "long6", "long3"])
def test_trim_holds_for_60_s(kind, V):
    model = {
        "full_lags": FullModel(),  # the default: servo and engine lags on
        "full_ideal": FullModel(surface_lag=False, engine_lag=False),
        "long6": LongitudinalModel(aero.load()),
        "long3": LongitudinalModel(),  # the Section III fit
    }[kind]
    t = trim_level(model, V)
    times, X = model.simulate(t.state, t.controls, 60.0)  # ROS2, 5 ms
    assert times[-1] == pytest.approx(60.0)
    dV, dalpha, dgamma, dhdot = _drift(model, t, X)
    print(f"{kind} V={V}: dV={dV:.1e} dalpha={dalpha:.1e} dgamma={dgamma:.1e} dhdot={dhdot:.1e}")
    assert dV < HOLD_TOL and dalpha < HOLD_TOL and dgamma < HOLD_TOL and dhdot < HOLD_TOL
    if kind == "full_lags":  # the actuators sit at their own equilibrium
        assert np.max(np.abs(X[:, FS.ETA] - t.eta)) < 1e-12
        thrust = model.outputs(X, t.controls)["thrust_n"]
        assert np.max(np.abs(thrust - t.thrust_n)) < 1e-9


def _reduced_longitudinal_modes(model, t):
    """(reduced eigenvalues, phugoid): with the lags on, the engine adds the pair of
    s^2 + 1.336 s + 0.7314 = 0 (-0.668 +- 0.534j); the phugoid is the slower pair."""
    ev = eigenvalues(model, t.state, t.controls, reduced=True)
    pairs = ev[ev.imag > 0]
    if model.engine_lag:
        p = model.params
        engine = np.roots([1.0, p.engine_a1, p.engine_a0])
        engine = engine[engine.imag > 0][0]
        assert np.min(np.abs(pairs - engine)) < 1e-6
        pairs = pairs[np.abs(pairs - engine) > 1e-6]
    assert pairs.size == 1
    return ev, pairs[0]


@pytest.mark.parametrize("V", [30.0, 40.0])
def test_perturbed_trim_follows_the_linearisation(long6, V):
    """A 1e-4 m/s speed perturbation evolves as exp(A t): the phugoid of the 2018 fit is
    unstable at 30 m/s (grows ~13x in 50 s) and decays at 35 m/s and above."""
    t = trim_level(long6, V)
    A, _ = linearize(long6, t.state, t.controls)
    d0 = np.zeros(LS.N)
    d0[LS.V] = 1e-4
    times, X = long6.simulate(t.state + d0, t.controls, 60.0)
    w, vec = np.linalg.eig(A)
    c = np.linalg.solve(vec, d0)
    lin = np.real(vec @ (c[:, None] * np.exp(np.outer(w, times))))[LS.V]
    sim = X[:, LS.V] - t.V
    err = np.max(np.abs(sim - lin)) / np.max(np.abs(sim))
    _, ph = _reduced_longitudinal_modes(long6, t)
    print(f"V={V}: phugoid {ph:.4f} 1/s, max |dV| {np.max(np.abs(sim)):.2e}, rel err {err:.1e}")
    assert err < 1e-3  # measured 4e-4 (30 m/s, nonlinear: scales with the perturbation), 7e-7
    if V == 30.0:
        assert ph.real > 0.0 and np.max(np.abs(sim[times >= 50.0])) > 5e-4
    else:
        assert ph.real < 0.0 and np.max(np.abs(sim[times >= 50.0])) < 1e-4


def test_spiral_divergence_matches_its_eigenvalue(full):
    """The 2018 fit's spiral is divergent (C_l,rhat ~ 20 with C_n,rhat ~ -14, MODEL_NOTES
    §7): a sideslip perturbation of the 40 m/s trim grows in bank at the rate of the
    positive real eigenvalue of the linearisation."""
    t = trim_level(full, 40.0)
    ev = eigenvalues(full, t.state, t.controls, reduced=True)
    spiral = ev[0]
    assert spiral.imag == 0.0 and 0.01 < spiral.real < 0.2
    x0 = t.state.copy()
    x0[FS.V] += 1e-4
    times, X = full.simulate(x0, t.controls, 60.0)
    phi = full.outputs(X, t.controls)["phi"]
    sel = times > 20.0
    rate = np.polyfit(times[sel], np.log(np.abs(phi[sel])), 1)[0]
    print(f"spiral eigenvalue {spiral.real:.5f} 1/s, fitted bank growth {rate:.5f} 1/s")
    assert rate == pytest.approx(spiral.real, rel=0.01)


# ------------------------------------------------------------------ equilibria
def test_high_alpha_equilibrium_full_nose_up_idle(full, long6):
    """MODEL_NOTES §7: eta = -30 deg, idle thrust: a stable equilibrium near alpha = 40 deg."""
    p = Parameters.seed()
    eta = math.radians(-30.0)
    eqs = equilibria(full, eta, p.thrust_idle_n)
    assert len(eqs) == 1  # the aero moment is nose-up below alpha ~ 40 deg: no other balance
    e = eqs[0]
    print(f"alpha={e.alpha_deg:.4f} deg V={e.V:.4f} m/s gamma={e.gamma_deg:.4f} deg")
    assert 38.0 < e.alpha_deg < 43.0
    assert e.residual < 1e-9 and e.feasible
    assert e.eta == eta and e.thrust_n == p.thrust_idle_n
    assert 20.0 < e.V < 30.0 and -50.0 < e.gamma_deg < -30.0  # a steep high-alpha glide
    ev = eigenvalues(full, e.state, e.controls, reduced=True)
    assert np.all(ev.real < 0.0)  # stable, lateral modes included
    # the same equilibrium for the longitudinal model with the same aero
    el = equilibria(long6, eta, p.thrust_idle_n)
    assert len(el) == 1
    assert abs(el[0].alpha - e.alpha) < 1e-9 and abs(el[0].V - e.V) < 1e-8
    assert abs(el[0].gamma - e.gamma) < 1e-9
    # it holds, and a perturbation returns to it
    x0 = e.state.copy()
    x0[FS.U] += 0.5
    times, X = full.simulate(x0, e.controls, 60.0)
    o = full.outputs(X[-1], e.controls)
    assert abs(o["alpha"] - e.alpha) < 2e-3 and abs(o["V"] - e.V) < 0.05


def test_equilibria_without_thrust(full):
    """T = 0 (below idle: infeasible, solved anyway): the aero moment alone must vanish."""
    eqs = equilibria(full, math.radians(-30.0), 0.0)
    assert len(eqs) == 1
    e = eqs[0]
    assert e.residual < 1e-9 and not e.feasible and 38.0 < e.alpha_deg < 43.0
    assert abs(full.aero.coefficients(e.alpha, eta=e.eta)[4]) < 0.05  # C_m ~ 0 (CG offset)


def test_section_iii_high_alpha_equilibrium():
    """The Section III fit puts the same equilibrium lower (about 23.6 deg)."""
    eqs = equilibria(LongitudinalModel(), math.radians(-30.0), Parameters.seed().thrust_idle_n)
    assert len(eqs) == 1
    assert 20.0 < eqs[0].alpha_deg < 27.0 and eqs[0].residual < 1e-9


@pytest.mark.parametrize(
    ("eta_deg", "thrust_n"), [(-10.0, 20.0), (-5.0, 50.0), (0.0, 7.8), (5.0, 136.3)]
)
def test_equilibria_are_equilibria(full, long6, eta_deg, thrust_n):
    eta = math.radians(eta_deg)
    eqs = equilibria(full, eta, thrust_n)
    assert eqs, "at least one equilibrium"
    assert [e.alpha for e in eqs] == sorted(e.alpha for e in eqs)
    for e in eqs:
        assert e.residual < 1e-9
        assert full.aero.envelope.alpha_min_rad <= e.alpha <= full.aero.envelope.alpha_max_rad
        xd = full.derivatives(e.state, e.controls)
        assert np.max(np.abs(np.delete(xd, [FS.NORTH, FS.EAST, FS.ALT]))) < 1e-9
    el = equilibria(long6, eta, thrust_n)
    assert len(el) == len(eqs)
    for a, b in zip(eqs, el, strict=True):
        assert abs(a.alpha - b.alpha) < 1e-9 and abs(a.V - b.V) < 1e-8


def test_equilibria_contain_the_level_trim(full, level_trims):
    t = level_trims[40.0]
    eqs = equilibria(full, t.eta, t.thrust_n)
    match = [e for e in eqs if abs(e.alpha - t.alpha) < 1e-8]
    assert len(match) == 1
    assert abs(match[0].V - 40.0) < 1e-7 and abs(match[0].gamma) < 1e-9


# ------------------------------------------------------------------ linearisation
def test_pitch_pole_and_phugoid_at_30_m_s(long6):
    t = trim_level(long6, 30.0)
    ev, ph = _reduced_longitudinal_modes(long6, t)
    real = ev[ev.imag == 0.0].real
    pitch = real.min()
    print(f"eigenvalues at the 30 m/s trim: {np.array2string(ev, precision=4)}")
    print(f"pitch pole {pitch:.2f} 1/s (MODEL_NOTES §7: near -170)")
    assert pitch == pytest.approx(-170.0, rel=0.2)
    # the phugoid: a lightly (here negatively) damped pair of period 10..60 s
    zeta = -ph.real / abs(ph)
    period = 2.0 * math.pi / ph.imag
    print(f"phugoid {ph:.4f} 1/s: damping ratio {zeta:.3f}, period {period:.1f} s")
    assert abs(zeta) < 0.3 and 10.0 < period < 60.0
    # the raw A carries exact zeros for altitude and distance
    raw = eigenvalues(long6, t.state, t.controls)
    assert np.sum(np.abs(raw) < 1e-12) == 2
    assert np.min(np.abs(raw.real - pitch)) < 1e-6 * abs(pitch)


def test_linearize_finite_differences_converged(long6):
    t = trim_level(long6, 30.0)
    A, B = linearize(long6, t.state, t.controls)
    assert A.shape == (LS.N, LS.N) and B.shape == (LS.N, 2)
    for eps in (1e-5, 1e-7):
        A2, B2 = linearize(long6, t.state, t.controls, eps=eps)
        assert np.max(np.abs(A2 - A)) < 1e-7 * np.max(np.abs(A))  # measured 3e-9, 2e-11
        assert np.max(np.abs(B2 - B)) < 1e-7 * np.max(np.abs(B))
    # known entries: theta' = q, x' = V cos(gamma), servo and engine lags
    assert A[LS.THETA, LS.Q] == pytest.approx(1.0, abs=1e-9)
    assert A[LS.ALT, LS.GAMMA] == pytest.approx(30.0, rel=1e-9)
    assert A[LS.ETA, LS.ETA] == pytest.approx(-long6.params.servo_omega_rad_s, rel=1e-9)
    assert B[LS.ENG2, 1] == pytest.approx(1.0, rel=1e-9)


def test_full_linearisation_quaternion_direction(full, level_trims):
    """The quaternion rows of A have the quaternion as a left null vector (its norm is
    conserved), so A has an eigenvalue 0 besides those of position and heading."""
    t = level_trims[30.0]
    A, B = linearize(full, t.state, t.controls)
    q = t.state[FS.Q0 : FS.Q3 + 1]
    assert np.max(np.abs(q @ A[FS.Q0 : FS.Q3 + 1])) < 1e-9
    raw = eigenvalues(full, t.state, t.controls)
    # north, east, altitude, quaternion norm, heading
    assert np.sum(np.abs(raw) < 1e-7) == 5
    red = eigenvalues(full, t.state, t.controls, reduced=True)
    assert red.size == 13  # 8 rigid-body modes + 5 actuator states
    assert np.min(np.abs(red)) > 1e-3
    # every flight mode of the reduced system is in the raw spectrum
    for lam in red:
        assert np.min(np.abs(raw - lam)) < 1e-5 * max(1.0, abs(lam))
    ideal = FullModel(surface_lag=False, engine_lag=False)
    assert eigenvalues(ideal, t.state, t.controls, reduced=True).size == 8


# ------------------------------------------------------------------ arguments
@pytest.mark.parametrize("V", [0.0, -30.0, math.nan, math.inf, "fast", None])
def test_bad_speed(full, V):
    with pytest.raises(ValueError, match=r"\bV\b"):
        trim_level(full, V)


@pytest.mark.parametrize("gamma", [math.pi / 2, -2.0, math.nan, math.inf, "up"])
def test_bad_gamma(full, gamma):
    with pytest.raises(ValueError, match="gamma"):
        trim_level(full, 40.0, gamma)


def test_bad_equilibria_arguments(full):
    with pytest.raises(ValueError, match="eta"):
        equilibria(full, math.nan, 10.0)
    with pytest.raises(ValueError, match="thrust_n"):
        equilibria(full, 0.0, math.inf)
    with pytest.raises(ValueError, match="n_grid"):
        equilibria(full, 0.0, 10.0, n_grid=3)


def test_bad_model_and_linearize_arguments(full):
    with pytest.raises(TypeError, match="model"):
        trim_level(object(), 40.0)
    with pytest.raises(TypeError, match="model"):
        equilibria("full", 0.0, 10.0)
    t = trim_level(full, 40.0)
    with pytest.raises(ValueError, match="eps"):
        linearize(full, t.state, t.controls, eps=0.0)
    with pytest.raises(ValueError, match="state"):
        linearize(full, t.state[:9], t.controls)
