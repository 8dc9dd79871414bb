"""Physical checks of the equations of motion (gtm_gym.dynamics).

Reference: Cunis, Burlion, Condomines (2018), hal-01808649v1 ("the report"), Section II
(eqs. 77-95) and III (eqs. 102-105), with the corrections of MODEL_NOTES.md §3.

The 6-DoF reference below is written from the printed formulas and first principles only:
from the package it calls ``AeroModel.coefficients`` (the aerodynamic data) and nothing else
for the physics. The models are then driven through their public front ends.

Tolerances are stated where they are used, each with the reason for its size. Measured
numbers are printed (``pytest -s`` shows them).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from gtm_gym import aero
from gtm_gym.aero import AeroModel
from gtm_gym.dynamics import (
    FS,
    LS,
    FullModel,
    LongitudinalModel,
    NonFiniteStateError,
    Parameters,
)

DEG = math.pi / 180.0
SEED = Parameters.seed()
N_RANDOM = 300


# ----------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def seed_aero() -> AeroModel:
    return aero.load()


@pytest.fixture(scope="module")
def zero_aero(seed_aero) -> AeroModel:
    """The seed table with every term's value set to zero: no aerodynamic force or moment."""
    table = dataclasses.replace(seed_aero.table, value=np.zeros_like(seed_aero.table.value))
    return AeroModel(table, name="zero")


# ------------------------------------------------- independent reference formulas
def _quat_from_euler(phi, theta, psi):
    """Body -> NED unit quaternion (scalar first) of ZYX Euler angles."""
    c1, s1 = np.cos(psi / 2), np.sin(psi / 2)
    c2, s2 = np.cos(theta / 2), np.sin(theta / 2)
    c3, s3 = np.cos(phi / 2), np.sin(phi / 2)
    return np.stack(
        [
            c1 * c2 * c3 + s1 * s2 * s3,
            c1 * c2 * s3 - s1 * s2 * c3,
            c1 * s2 * c3 + s1 * c2 * s3,
            s1 * c2 * c3 - c1 * s2 * s3,
        ],
        axis=-1,
    )


def _euler(quat):
    """ZYX Euler angles (phi, theta, psi) of a body -> NED quaternion (normalised first)."""
    qn = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
    q0, q1, q2, q3 = (qn[..., i] for i in range(4))
    phi = np.arctan2(2 * (q0 * q1 + q2 * q3), 1 - 2 * (q1 * q1 + q2 * q2))
    theta = np.arcsin(np.clip(2 * (q0 * q2 - q1 * q3), -1.0, 1.0))
    psi = np.arctan2(2 * (q0 * q3 + q1 * q2), 1 - 2 * (q2 * q2 + q3 * q3))
    return phi, theta, psi


def _rot(quat):
    """Rotation matrix body -> NED of a unit quaternion (scalar first)."""
    q0, q1, q2, q3 = quat
    return np.array(
        [
            [
                q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3,
                2 * (q1 * q2 - q0 * q3),
                2 * (q1 * q3 + q0 * q2),
            ],
            [
                2 * (q1 * q2 + q0 * q3),
                q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3,
                2 * (q2 * q3 - q0 * q1),
            ],
            [
                2 * (q1 * q3 - q0 * q2),
                2 * (q2 * q3 + q0 * q1),
                q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3,
            ],
        ]
    )


def _make_state(V, alpha, beta, phi, theta, psi, p, q, r, alt=1000.0):
    """A full state (FS layout) built without the package's helpers."""
    V, alpha, beta, phi, theta, psi, p, q, r = np.broadcast_arrays(
        *(np.asarray(a, dtype=float) for a in (V, alpha, beta, phi, theta, psi, p, q, r))
    )
    x = np.zeros(V.shape + (FS.N,))
    x[..., FS.ALT] = alt
    x[..., FS.U] = V * np.cos(alpha) * np.cos(beta)
    x[..., FS.V] = V * np.sin(beta)
    x[..., FS.W] = V * np.sin(alpha) * np.cos(beta)
    x[..., FS.Q0 : FS.Q3 + 1] = _quat_from_euler(phi, theta, psi)
    x[..., FS.P] = p
    x[..., FS.Q] = q
    x[..., FS.R] = r
    return x


def _air_data(x):
    """V, alpha, beta, Euler angles, gamma, mu, chi of full states, from first principles.

    gamma and mu from the gravity direction in wind axes: with e_d the down unit vector in
    body axes, e_d . x_w = -sin(gamma), e_d . y_w = cos(gamma) sin(mu),
    e_d . z_w = cos(gamma) cos(mu) (wind axes = NED turned by chi, gamma, mu).
    """
    u, v, w = x[..., FS.U], x[..., FS.V], x[..., FS.W]
    V = np.sqrt(u * u + v * v + w * w)
    alpha = np.arctan2(w, u)
    beta = np.arcsin(v / V)
    phi, theta, psi = _euler(x[..., FS.Q0 : FS.Q3 + 1])
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    st, ct, sp, cp = np.sin(theta), np.cos(theta), np.sin(phi), np.cos(phi)
    sin_gamma = ca * cb * st - (sb * sp + sa * cb * cp) * ct
    cg_smu = st * ca * sb + sp * ct * cb - sa * sb * cp * ct
    cg_cmu = st * sa + ca * cp * ct
    gamma = np.arcsin(sin_gamma)
    mu = np.arctan2(cg_smu, cg_cmu)
    # velocity in NED: R(q) v_body, chi = its heading
    ve = np.einsum(
        "ij...,j...->i...",
        _rot(np.moveaxis(x[..., FS.Q0 : FS.Q3 + 1], -1, 0)),
        np.moveaxis(x[..., FS.U : FS.W + 1], -1, 0),
    )
    chi = np.arctan2(ve[1], ve[0])
    return dict(
        V=V, alpha=alpha, beta=beta, phi=phi, theta=theta, psi=psi, gamma=gamma, mu=mu, chi=chi
    )


def _report_rates(par: Parameters, model: AeroModel, x, ctrl):
    """Eqs. 77-81, 85-90, 93-95 of the report and the complete air-path equations.

    Symmetric aircraft (I_xy = I_yz = 0), ideal actuators: ``ctrl`` = (xi, eta, zeta, F).
    """
    d = _air_data(x)
    V, al, be = d["V"], d["alpha"], d["beta"]
    phi, th, gam, mu = d["phi"], d["theta"], d["gamma"], d["mu"]
    p, q, r = x[..., FS.P], x[..., FS.Q], x[..., FS.R]
    xi, eta, zeta, F = (ctrl[..., i] for i in range(4))
    b, c, m, g = par.b, par.c_A, par.m, par.g
    # eq. 91: normalised rates
    C = model.coefficients(al, be, xi, eta, zeta, b * p / (2 * V), c * q / (2 * V), b * r / (2 * V))
    qS = 0.5 * par.rho * par.S * V * V
    # eq. 77: aerodynamic forces and moments, the CG-offset cross product on the forces
    Xf, Yf, Zf = qS * C[..., 0], qS * C[..., 1], qS * C[..., 2]
    dx, dy, dz = np.subtract(par.x_cg, par.x_cg_ref)
    LA = qS * b * C[..., 3] + (Yf * dz - Zf * dy)
    MA = qS * c * C[..., 4] + (Zf * dx - Xf * dz)
    NA = qS * b * C[..., 5] + (Xf * dy - Yf * dx)
    ca, sa, cb, sb = np.cos(al), np.sin(al), np.cos(be), np.sin(be)
    # eqs. 78-80 (thrust X_f^F = F along x_f)
    Xa = (Xf * ca + Zf * sa + F * ca) * cb + Yf * sb
    Ya = -(Xf * ca + Zf * sa + F * ca) * sb + Yf * cb
    Za = -Xf * sa + Zf * ca - F * sa
    # eq. 81
    V_dot = (Xa - m * g * np.sin(gam)) / m
    # complete air-path equations (MODEL_NOTES §3), derived in the docstring of
    # test_air_path_rates_match_report_equations
    mV = m * V
    beta_dot = (Ya + m * g * np.cos(gam) * np.sin(mu)) / mV + p * sa - r * ca
    alpha_dot = (
        q - np.tan(be) * (p * ca + r * sa) + (Za + m * g * np.cos(gam) * np.cos(mu)) / (mV * cb)
    )
    gamma_dot = -(Za * np.cos(mu) + Ya * np.sin(mu) + m * g * np.cos(gam)) / mV
    chi_dot = (Ya * np.cos(mu) - Za * np.sin(mu)) / (mV * np.cos(gam))
    # eqs. 85-90, thrust moment M^F = l_t F
    Ix, Iy, Iz, Izx = par.I_x, par.I_y, par.I_z, par.I_zx
    Lf = LA - q * r * (Iz - Iy) + p * q * Izx
    Mf = MA + par.l_t * F - p * r * (Ix - Iz) - (p * p - r * r) * Izx
    Nf = NA - p * q * (Iy - Ix) - q * r * Izx
    det = Ix * Iz - Izx * Izx
    p_dot = (Iz * Lf + Izx * Nf) / det
    q_dot = Mf / Iy
    r_dot = (Izx * Lf + Ix * Nf) / det
    # eqs. 93-95
    phi_dot = p + q * np.sin(phi) * np.tan(th) + r * np.cos(phi) * np.tan(th)
    theta_dot = q * np.cos(phi) - r * np.sin(phi)
    psi_dot = q * np.sin(phi) / np.cos(th) + r * np.cos(phi) / np.cos(th)
    return dict(
        V=V_dot,
        alpha=alpha_dot,
        beta=beta_dot,
        gamma=gamma_dot,
        chi=chi_dot,
        phi=phi_dot,
        theta=theta_dot,
        psi=psi_dot,
        p=p_dot,
        q=q_dot,
        r=r_dot,
    )


def _random_flight(n: int, seed: int = 20180607):
    """``n`` random states and controls: V 20-60 m/s, alpha -5..60 deg, beta +-20 deg,
    any attitude with |theta| and |gamma| < 80 deg, rates up to 1 rad/s, surfaces within
    the limits, thrust 10-130 N."""
    rng = np.random.default_rng(seed)
    m = 4 * n
    V = rng.uniform(20, 60, m)
    al = rng.uniform(-5, 60, m) * DEG
    be = rng.uniform(-20, 20, m) * DEG
    phi = rng.uniform(-math.pi, math.pi, m)
    th = rng.uniform(-80, 80, m) * DEG
    psi = rng.uniform(-math.pi, math.pi, m)
    rates = rng.uniform(-1, 1, (3, m))
    x = _make_state(V, al, be, phi, th, psi, *rates)
    keep = np.abs(_air_data(x)["gamma"]) < 80 * DEG  # chi and mu are singular at |gamma| = 90
    x = x[keep][:n]
    assert len(x) == n
    ctrl = np.stack(
        [
            rng.uniform(SEED.xi_min_rad, SEED.xi_max_rad, n),
            rng.uniform(SEED.eta_min_rad, SEED.eta_max_rad, n),
            rng.uniform(SEED.zeta_min_rad, SEED.zeta_max_rad, n),
            rng.uniform(10, 130, n),
        ],
        axis=-1,
    )
    return x, ctrl


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def _max_rel(a, b, floor):
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), floor)))


# ------------------------------------------------------------- 1. air-path rates
def test_air_path_data_match_first_principles(seed_aero):
    """outputs(): V, alpha, beta, Euler angles, gamma, mu, chi against _air_data."""
    x, ctrl = _random_flight(N_RANDOM)
    model = FullModel(seed_aero, surface_lag=False, engine_lag=False)
    out = model.outputs(x, ctrl)
    ref = _air_data(x)
    worst = {}
    for k, v in ref.items():
        # angles: atan2/asin of O(1) arguments each carrying a few ulp, amplified at most
        # 1/cos(80 deg) = 5.8 by asin: 1e-12 rad is 1e3 times that.
        err = _wrap(out[k] - v) if k != "V" else (out[k] - v) / v
        worst[k] = float(np.max(np.abs(err)))
        assert worst[k] < 1e-12, (k, worst[k])
    print("air data max |error|:", {k: f"{v:.1e}" for k, v in worst.items()})


def test_air_path_rates_match_report_equations(seed_aero):
    """air_path_rates = eqs. 81, 85-95 and the complete forms of eqs. 82-84.

    The complete air-path equations, from m (dv/dt + omega x v) = F in body axes with
    v = V x_w, x_w = (ca cb, sb, sa cb), y_w = dx_w/dbeta, z_w = (dx_w/dalpha)/cb:
    dv/dt = V' x_w + V beta' y_w + V cb alpha' z_w and omega x x_w . y_w = omega . z_w, so
      V'     = X_a/m - g sin(gamma)                                   (eq. 81)
      beta'  = (Y_a + m g cos(gamma) sin(mu))/(m V) + p sa - r ca
      alpha' = q - tan(beta)(p ca + r sa) + (Z_a + m g cos(gamma) cos(mu))/(m V cb)
    and from the NED velocity V (cg cchi, cg schi, -sg) turned by mu into wind axes:
      gamma' = -(Z_a cos(mu) + Y_a sin(mu) + m g cos(gamma))/(m V)
      chi'   = (Y_a cos(mu) - Z_a sin(mu))/(m V cos(gamma))
    (eqs. 82-84 are these without gravity/kinematic terms, MODEL_NOTES §3).
    """
    x, ctrl = _random_flight(N_RANDOM)
    model = FullModel(seed_aero, surface_lag=False, engine_lag=False)
    got = model.air_path_rates(x, ctrl)
    ref = _report_rates(SEED, seed_aero, x, ctrl)
    worst = {}
    for k, v in ref.items():
        # Both sides evaluate the same quantities in float64 through different but
        # well-conditioned formulas (|gamma|, |theta| < 80 deg): rounding differences are
        # ~1e-15 relative. 1e-10 relative leaves room for a few orders of cancellation;
        # the absolute floor 1e-12 (SI units) matters only for rates within 1e-2 of zero,
        # where cancelling O(100) terms leave ~1e-14 of rounding.
        assert np.all(np.abs(got[k] - v) <= 1e-10 * np.abs(v) + 1e-12), k
        worst[k] = _max_rel(got[k], v, 1e-2)
    print(
        "air_path_rates vs report, max relative error:", {k: f"{e:.1e}" for k, e in worst.items()}
    )


def test_mu_dot_matches_central_difference(seed_aero):
    """mu' against a central difference of mu along the trajectory direction.

    d mu/dt = grad(mu) . f(x) (chain rule), so the difference of mu(x + s f) at s = +-h is the
    time derivative along the trajectory. It is taken along the tangent rather than between
    integrated states because the seed model's rate terms are stiff (pitch poles of
    -1e4 1/s at these rates, MODEL_NOTES §7): the third time derivative of mu along the real
    trajectory is ~1e8 and swamps any usable step, while mu(x + s f) is pure geometry.
    Error of the difference: h^2/6 |d^3 mu/ds^3| (estimated with a wider stencil) + rounding
    ~ 1e-16 / h.
    """
    x, ctrl = _random_flight(N_RANDOM)
    model = FullModel(seed_aero, surface_lag=False, engine_lag=False)
    f = model.derivatives(x, ctrl)
    mu_dot = model.air_path_rates(x, ctrl)["mu"]

    def mu_at(s):
        return _air_data(x + s * f)["mu"]

    h, H = 1e-5, 1e-3
    mu0 = mu_at(0.0)
    fd = _wrap(mu_at(h) - mu_at(-h)) / (2 * h)
    third = (
        _wrap(mu_at(2 * H) - mu0)
        - 2 * _wrap(mu_at(H) - mu0)
        + 2 * _wrap(mu_at(-H) - mu0)
        - _wrap(mu_at(-2 * H) - mu0)
    ) / (2 * H**3)
    # factor 2 on the truncation estimate for its own O(H^2) error; the 1e-9 rad/s floor
    # is 20x the rounding of mu (~1e-15 rad) divided by 2h.
    bound = 2 * h * h / 6 * np.abs(third) + 1e-9
    err = np.abs(fd - mu_dot)
    print(
        f"mu-dot vs FD: max |err| {err.max():.1e} rad/s, max err/bound {np.max(err / bound):.2f},"
        f" max relative {_max_rel(fd, mu_dot, 1.0):.1e}"
    )
    assert np.all(err <= bound)


def test_mu_dot_matches_difference_along_integrated_trajectory(seed_aero):
    """mu' against mu of integrated states: RK4 steps of h from each random state.

    With x_0..x_4 the states at t = 0, h, .., 4h, the central differences
    D1 = (mu_3 - mu_1)/2h and D2 = (mu_4 - mu_0)/4h are both centred on x_2, with errors
    h^2/6 mu''' and 4 h^2/6 mu''': the error of D1 is (D2 - D1)/3 (Richardson). The seed
    model's stiff rate terms make mu''' ~ 1e8 1/s^3 here, so h = 1 us (RK4 is stable and
    exact to ~(lambda h)^5 ~ 1e-9 for lambda ~ 2e4 1/s) and the check is loose in absolute
    terms (the tangent-direction test above is the tight one).
    """
    x, ctrl = _random_flight(N_RANDOM)
    model = FullModel(seed_aero, surface_lag=False, engine_lag=False, method="rk4")
    h = 1e-6
    xs = [x]
    for _ in range(4):
        xs.append(model.step(xs[-1], ctrl, dt=h))
    mu = [_air_data(s)["mu"] for s in xs]
    d1 = _wrap(mu[3] - mu[1]) / (2 * h)
    d2 = _wrap(mu[4] - mu[0]) / (4 * h)
    mu_dot = model.air_path_rates(xs[2], ctrl)["mu"]
    # factor 2 on the estimate for its O(h^4) error; the 1e-8 rad/s floor is 20x the
    # rounding of mu (~1e-15 rad) over 2h
    bound = 2 * np.abs(d2 - d1) / 3 + 1e-8
    err = np.abs(d1 - mu_dot)
    print(
        f"mu-dot vs trajectory FD: max |err| {err.max():.1e} rad/s, max err/bound "
        f"{np.max(err / bound):.2f}, max relative {_max_rel(d1, mu_dot, 1.0):.1e}"
    )
    assert np.all(err <= bound)


# --------------------------------------------------- 2. quaternion kinematics
def test_quaternion_kinematics_match_euler_rates(seed_aero):
    """d/dt of the Euler angles of q, through q' = derivatives(), equals eqs. 93-95."""
    x, ctrl = _random_flight(N_RANDOM)
    model = FullModel(seed_aero, surface_lag=False, engine_lag=False)
    xd = model.derivatives(x, ctrl)
    q0, q1, q2, q3 = (x[:, FS.Q0 + i] for i in range(4))
    d0, d1, d2, d3 = (xd[:, FS.Q0 + i] for i in range(4))
    # phi = atan2(A, B), theta = asin(C), psi = atan2(D, E), differentiated analytically
    A, B = 2 * (q0 * q1 + q2 * q3), 1 - 2 * (q1 * q1 + q2 * q2)
    Ad, Bd = 2 * (d0 * q1 + q0 * d1 + d2 * q3 + q2 * d3), -4 * (q1 * d1 + q2 * d2)
    Cq, Cd = 2 * (q0 * q2 - q1 * q3), 2 * (d0 * q2 + q0 * d2 - d1 * q3 - q1 * d3)
    D, E = 2 * (q0 * q3 + q1 * q2), 1 - 2 * (q2 * q2 + q3 * q3)
    Dd, Ed = 2 * (d0 * q3 + q0 * d3 + d1 * q2 + q1 * d2), -4 * (q2 * d2 + q3 * d3)
    from_q = {
        "phi": (B * Ad - A * Bd) / (A * A + B * B),
        "theta": Cd / np.sqrt(1 - Cq * Cq),
        "psi": (E * Dd - D * Ed) / (D * D + E * E),
    }
    phi, th, _ = _euler(x[:, FS.Q0 : FS.Q3 + 1])
    p, q, r = x[:, FS.P], x[:, FS.Q], x[:, FS.R]
    eqs = {
        "phi": p + q * np.sin(phi) * np.tan(th) + r * np.cos(phi) * np.tan(th),  # eq. 93
        "theta": q * np.cos(phi) - r * np.sin(phi),  # eq. 94
        "psi": (q * np.sin(phi) + r * np.cos(phi)) / np.cos(th),  # eq. 95
    }
    worst = {}
    for k in eqs:
        # same float64 quantity by two routes, |theta| < 80 deg: rounding ~1e-15 relative,
        # amplified at most 1/cos^2(80 deg) = 33 near the limit. Floor as in test 1.
        assert np.all(np.abs(from_q[k] - eqs[k]) <= 1e-10 * np.abs(eqs[k]) + 1e-12), k
        worst[k] = _max_rel(from_q[k], eqs[k], 1e-2)
    # q . q' = 0: the kinematics preserve the norm (rounding only)
    qdotq = np.abs(q0 * d0 + q1 * d1 + q2 * d2 + q3 * d3)
    assert qdotq.max() < 1e-14
    print(
        "Euler rates from q' vs eqs. 93-95, max relative:",
        {k: f"{e:.1e}" for k, e in worst.items()},
        f"max |q.q'| {qdotq.max():.1e}",
    )


# ----------------------------------------------------- 3. free fall, torque-free
@pytest.mark.parametrize("method", ["rk4", "ros2"])
def test_free_fall_is_ballistic(zero_aero, method):
    """No aerodynamics, no thrust, no rotation: the trajectory is the analytic ballistic one.

    With omega = 0 the attitude is constant, the body-axis velocity is linear in time and
    the position quadratic; RK4 (order 4) and ROS2 (here Heun's method: the rate Jacobian
    is zero) integrate such polynomials exactly, so only rounding remains.
    """
    par = SEED.replace(thrust_idle_n=0.0)
    model = FullModel(zero_aero, par, surface_lag=False, engine_lag=False, method=method, dt=0.01)
    x0 = _make_state(30.0, 0.2, 0.1, 0.3, 0.4, 1.0, 0.0, 0.0, 0.0, alt=2000.0)
    u = np.zeros(4)
    R0 = _rot(x0[FS.Q0 : FS.Q3 + 1])
    v0 = R0 @ x0[FS.U : FS.W + 1]  # NED
    g = par.g
    x = x0
    worst_pos = worst_vel = 0.0
    for k in range(1, 11):  # 10 s in 1-s chunks
        x = model.step(x, u, n_sub=100)
        t = float(k)
        ve = _rot(x[FS.Q0 : FS.Q3 + 1]) @ x[FS.U : FS.W + 1]
        v_exact = v0 + np.array([0.0, 0.0, g * t])
        pos = np.array([x[FS.NORTH], x[FS.EAST], -x[FS.ALT]])  # NED
        pos_exact = np.array([0.0, 0.0, -2000.0]) + v0 * t + np.array([0.0, 0.0, 0.5 * g * t * t])
        worst_vel = max(worst_vel, np.max(np.abs(ve - v_exact)) / np.linalg.norm(v_exact))
        worst_pos = max(worst_pos, np.max(np.abs(pos - pos_exact)) / np.linalg.norm(pos_exact))
        assert np.all(x[FS.P : FS.R + 1] == 0.0)
    # 1000 steps of rounding ~1e-16 each: 1e-11 relative is a 100x margin
    print(
        f"free fall ({method}): max relative error position {worst_pos:.1e}, "
        f"velocity {worst_vel:.1e}"
    )
    assert worst_pos < 1e-11 and worst_vel < 1e-11
    assert np.allclose(x[FS.Q0 : FS.Q3 + 1], x0[FS.Q0 : FS.Q3 + 1], rtol=0, atol=1e-15)


def _torque_free_errors(model, x0, J, dts, duration=10.0):
    R0 = _rot(x0[FS.Q0 : FS.Q3 + 1])
    w0 = x0[FS.P : FS.R + 1]
    H0 = R0 @ J @ w0
    E0 = 0.5 * w0 @ J @ w0
    eH, eE, eq = [], [], []
    for dt in dts:
        x = model.step(x0, np.zeros(4), dt=dt, n_sub=int(round(duration / dt)))
        w = x[FS.P : FS.R + 1]
        H = _rot(x[FS.Q0 : FS.Q3 + 1]) @ J @ w
        eH.append(np.linalg.norm(H - H0) / np.linalg.norm(H0))
        eE.append(abs(0.5 * w @ J @ w - E0) / E0)
        eq.append(abs(np.linalg.norm(x[FS.Q0 : FS.Q3 + 1]) - 1.0))
    return np.array(eH), np.array(eE), np.array(eq)


@pytest.mark.parametrize(
    "products",
    [dict(), dict(I_xy=0.3, I_yz=-0.5)],
    ids=["I_zx", "I_zx+I_xy+I_yz"],
)
@pytest.mark.parametrize("method,order", [("rk4", 4), ("ros2", 2)])
def test_torque_free_body_conserves_momentum_and_energy(zero_aero, products, method, order):
    """Zero aero and thrust: inertial angular momentum R(q) J omega and 0.5 omega.J.omega are
    conserved to integrator accuracy, with the integrator's order of convergence."""
    par = SEED.replace(thrust_idle_n=0.0, **products)  # seed I_zx = 0.371 != 0
    J = par.inertia_tensor
    model = FullModel(zero_aero, par, surface_lag=False, engine_lag=False, method=method)
    x0 = _make_state(30.0, 0.1, 0.05, 0.3, 0.2, 0.5, 1.0, 0.6, -0.8)  # tumbling, 1 rad/s
    dts = (0.01, 0.005, 0.0025)
    eH, eE, eq = _torque_free_errors(model, x0, J, dts)
    oH = np.log2(eH[:-1] / eH[1:])
    oE = np.log2(eE[:-1] / eE[1:])
    print(
        f"torque-free {method} {list(products) or ['I_zx']}: |dH|/|H| {eH}, orders {oH}; "
        f"|dE|/E {eE}, orders {oE}; max |norm(q)-1| {eq.max():.1e}"
    )
    # order of the momentum error: RK4 4 (measured 4.00), ROS2 2 (measured 2.00-2.01)
    assert np.all((oH > order - 0.5) & (oH < order + 0.5)), oH
    # energy: RK4 4 (measured 3.8-4.0 at these steps); ROS2 at least its order 2 (it
    # measures 3.0: with the zero rate Jacobian ROS2 is Heun's method on the rates, whose
    # leading error is orthogonal to grad E)
    assert np.all(oE > order - 0.5), oE
    # the errors themselves are integrator-sized: above rounding, small in absolute terms
    assert eH[0] < (1e-9 if method == "rk4" else 1e-3) and eH[-1] > 1e-14
    # the quaternion is renormalised every step
    assert eq.max() < 1e-15


# ---------------------------------------------------------- 4. symmetric flight
def test_seed_lateral_coefficients_vanish_in_symmetric_flight(seed_aero):
    """Every Y, l, n term of the seed table has a factor beta, xi, zeta, phat or rhat.

    So at beta = p = r = xi = zeta = 0 the side force, roll and yaw moments are exactly
    zero, and with y_cg = 0, I_xy = I_yz = 0 the symmetric plane is invariant. (The seed
    table is not mirror symmetric: X, Z, m have terms odd in beta, and Y, l, n have phat^2,
    rhat^2 terms; these only matter once symmetry is broken.)
    """
    t = seed_aero.table
    lateral_vars = [t.variables.index(v) for v in ("beta", "xi", "zeta", "phat", "rhat")]
    lateral_out = np.isin(t.output, [t.outputs.index(o) for o in ("Y", "l", "n")])
    independent = lateral_out & (t.exponents[:, lateral_vars].sum(axis=1) == 0)
    assert not independent.any(), [t.source[i] for i in np.flatnonzero(independent)]
    C = seed_aero.coefficients(np.linspace(-5, 85, 91) * DEG, 0.0, 0.0, -0.2, 0.0, 0.0, 0.003)
    assert np.all(C[:, [1, 3, 5]] == 0.0)


@pytest.mark.parametrize(
    "V,alpha_deg,eta_deg,thrust",
    [(30.0, 5.0, -5.0, 20.0), (25.0, 5.0, -5.0, 20.0), (25.0, 5.0, -5.0, 7.8)],
    ids=["stall-35deg-recover", "stall-to-36deg", "stall-28deg-idle"],
)
def test_symmetric_flight_stays_symmetric(seed_aero, V, alpha_deg, eta_deg, thrust):
    """Wings level, beta = p = r = 0, xi = zeta = 0: 30 s through a stall stays symmetric.

    Exactly zero, not just small: the lateral coefficients vanish identically (test above),
    the gravity and kinematic terms of v', p', r' and of the q1, q3 quaternion components
    are products with zero factors, so every lateral derivative is 0.0 in floating point.
    """
    model = FullModel(seed_aero)  # default integrator, step, actuator lags
    x = model.state(V, alpha_deg * DEG, eta=eta_deg * DEG, thrust_n=thrust)
    u = model.controls(0.0, eta_deg * DEG, 0.0, thrust)
    worst, alpha_max = 0.0, -1.0
    n_chunk = int(round(0.5 / model.dt))
    for _ in range(60):  # 30 s in 0.5-s chunks
        x = model.step(x, u, n_sub=n_chunk, check=True)
        o = model.outputs(x, u)
        alpha_max = max(alpha_max, float(o["alpha"]))
        lateral = [
            o["beta"],
            o["p"],
            o["r"],
            o["phi"],
            o["psi"],
            x[FS.V],
            x[FS.Q1],
            x[FS.Q3],
            x[FS.EAST],
            x[FS.XI],
            x[FS.ZETA],
        ]
        worst = max(worst, float(np.max(np.abs(lateral))))
    print(
        f"symmetric flight V={V} eta={eta_deg}: alpha max {alpha_max / DEG:.1f} deg, "
        f"max |lateral| {worst:.1e}"
    )
    assert alpha_max > 20 * DEG  # through the stall (alpha_0 = 16.1 deg)
    assert worst <= 1e-12


# --------------------------------------------- 5. longitudinal = full, symmetric
def _symmetric_pair(seed_aero, n, seed=7):
    rng = np.random.default_rng(seed)
    V = rng.uniform(20, 60, n)
    al = rng.uniform(-5, 60, n) * DEG
    # |theta| = |alpha + gamma| < 80 deg: the full model's Euler angles are unique there
    gam = rng.uniform(np.maximum(-60, -80 - al / DEG), np.minimum(60, 80 - al / DEG)) * DEG
    q = rng.uniform(-1, 1, n)
    eta_state = rng.uniform(SEED.eta_min_rad, SEED.eta_max_rad, n)
    thrust = rng.uniform(10, 130, n)
    eng2 = rng.uniform(-20, 20, n)
    full = FullModel(seed_aero)
    lon = LongitudinalModel(seed_aero)
    xf = full.state(V, al, theta=al + gam, q=q, eta=eta_state, thrust_n=thrust)
    xl = lon.state(V, al, gam, q, eta=eta_state, thrust_n=thrust)
    xf[:, FS.ENG2] = eng2
    xl[:, LS.ENG2] = eng2
    eta_cmd = rng.uniform(-40, 30, n) * DEG  # also beyond the limits
    thrust_cmd = rng.uniform(0, 150, n)
    uf = full.controls(0.0, eta_cmd, 0.0, thrust_cmd)
    ul = lon.controls(eta_cmd, thrust_cmd)
    return full, lon, xf, xl, uf, ul


def test_longitudinal_derivatives_equal_full_in_symmetric_flight(seed_aero):
    full, lon, xf, xl, uf, ul = _symmetric_pair(seed_aero, N_RANDOM)
    rf = full.air_path_rates(xf, uf)
    xdf = full.derivatives(xf, uf)
    xdl = lon.derivatives(xl, ul)
    pairs = {
        "V": (rf["V"], xdl[:, LS.V]),
        "alpha": (rf["alpha"], xdl[:, LS.THETA] - xdl[:, LS.GAMMA]),
        "gamma": (rf["gamma"], xdl[:, LS.GAMMA]),
        "q": (rf["q"], xdl[:, LS.Q]),
        "theta": (rf["theta"], xdl[:, LS.THETA]),
        "altitude": (xdf[:, FS.ALT], xdl[:, LS.ALT]),
        "x": (xdf[:, FS.NORTH], xdl[:, LS.X]),
        "eta": (xdf[:, FS.ETA], xdl[:, LS.ETA]),
        "eng1": (xdf[:, FS.ENG1], xdl[:, LS.ENG1]),
        "eng2": (xdf[:, FS.ENG2], xdl[:, LS.ENG2]),
    }
    worst = {}
    for k, (a, b) in pairs.items():
        # eqs. 102-104 vs the rigid body in body axes: same float64 physics by two routes
        # (the C_L, C_D <-> C_X, C_Z rotation, the inverse inertia): rounding ~1e-15.
        assert np.all(np.abs(a - b) <= 1e-10 * np.abs(b) + 1e-12), k
        worst[k] = _max_rel(a, b, 1e-2)
    print(
        "longitudinal vs full derivatives, max relative:", {k: f"{e:.1e}" for k, e in worst.items()}
    )


def _long_vs_full(seed_aero, method, dt, V, alpha, gamma, q, eta, thrust, duration=10.0):
    full = FullModel(seed_aero, method=method, dt=dt)
    lon = LongitudinalModel(seed_aero, method=method, dt=dt)
    xf = full.state(V, alpha, theta=alpha + gamma, q=q)
    xl = lon.state(V, alpha, gamma, q)
    uf = full.controls(0.0, eta, 0.0, thrust)
    ul = lon.controls(eta, thrust)
    n = int(round(0.5 / dt))
    diff = dict.fromkeys(("V", "alpha", "gamma", "q", "theta", "altitude"), 0.0)
    alpha_max = alpha
    for _ in range(int(round(duration / 0.5))):
        xf = full.step(xf, uf, n_sub=n, check=True)
        xl = lon.step(xl, ul, n_sub=n, check=True)
        of, ol = full.outputs(xf, uf), lon.outputs(xl, ul)
        alpha_max = max(alpha_max, float(ol["alpha"]))
        for k in diff:
            diff[k] = max(diff[k], abs(float(of[k] - ol[k])))
    return diff, alpha_max


# worst difference over 10 s allowed at dt = 5 ms (ROS2 measures up to V 1.0e-6 m/s, angles
# 8.3e-8 rad, q 1.1e-8 rad/s, altitude 1.2e-5 m; RK4 20-2000x less): 8-20x the ROS2 numbers
_LONG_TOL = dict(V=2e-5, alpha=1e-6, gamma=1e-6, q=2e-7, theta=1e-6, altitude=1e-4)


@pytest.mark.parametrize("method,min_ratio", [("rk4", 8.0), ("ros2", 2.0)])
@pytest.mark.parametrize(
    "case",
    [(30.0, 5 * DEG, 6 * DEG, 0.1, -3 * DEG, 30.0), (25.0, 5 * DEG, 0.0, 0.0, -5 * DEG, 20.0)],
    ids=["climb-q0.1", "stall-25deg"],
)
def test_longitudinal_trajectory_equals_full(seed_aero, method, min_ratio, case):
    """Same ODE in two coordinate sets: the trajectories differ by integrator error only.

    The difference shrinks with dt: halving dt divides it by ~16 for RK4 (measured 14.7-29.3)
    and by ~4 for ROS2 (measured 2.3-6.7: the two ROS2 use different Jacobian
    approximations, so their O(dt^2) errors differ in constant and partly cancel; at least
    2 asserts the difference is an integrator error and not a modelling one).
    """
    d1, alpha_max = _long_vs_full(seed_aero, method, 0.005, *case)
    d2, _ = _long_vs_full(seed_aero, method, 0.0025, *case)
    print(
        f"longitudinal vs full, {method}, alpha max {alpha_max / DEG:.1f} deg: dt 5 ms",
        {k: f"{v:.1e}" for k, v in d1.items()},
        "ratio 5/2.5 ms",
        {k: f"{d1[k] / d2[k]:.1f}" for k in d1},
    )
    for k, tol in _LONG_TOL.items():
        assert d1[k] < tol, (k, d1[k])
        assert d1[k] / d2[k] > min_ratio, (k, d1[k], d2[k])


# -------------------------------------------------------------- 6. actuators
@pytest.fixture(scope="module")
def actuator_models(zero_aero):
    """Aerodynamics play no part in the actuator states: zero aero keeps the body tame."""
    kw = dict(method="rk4")
    return {
        "surfaces": FullModel(zero_aero, surface_lag=True, engine_lag=False, **kw),
        "engine": FullModel(zero_aero, surface_lag=False, engine_lag=True, **kw),
        "ideal": FullModel(zero_aero, surface_lag=False, engine_lag=False, **kw),
        "long": LongitudinalModel(zero_aero, surface_lag=True, engine_lag=True, **kw),
        "full": FullModel(zero_aero, surface_lag=True, engine_lag=True, **kw),
    }


def test_surface_lag_first_order_5hz(actuator_models):
    """Small step (rate omega * step = 63 deg/s < 300 deg/s): 63.2 % at t = 1/omega."""
    model = actuator_models["surfaces"]
    omega = SEED.servo_omega_rad_s
    assert math.isclose(1 / omega, 0.0318, abs_tol=5e-5)  # 31.8 ms
    step = np.array([2.0, -2.0, 2.0]) * DEG
    x0 = model.state(30.0, 0.05)
    u = model.controls(*step, 20.0)
    n = 40
    x = model.step(x0, u, dt=1 / omega / n, n_sub=n)
    frac = x[FS.XI : FS.ZETA + 1] / step
    # RK4 on x' = -omega x with omega dt = 1/40: relative error (omega dt)^4 / 120 per unit
    # time ~ 3e-9 at t = 1/omega (measured 1.2e-9)
    print(f"surface step: fraction at 1/omega {frac}, 1 - 1/e = {1 - math.exp(-1):.6f}")
    assert np.allclose(frac, 1 - math.exp(-1), rtol=0, atol=1e-8)


def test_surface_rate_limit_300_deg_s(actuator_models):
    """A 20-deg step is rate limited at 300 deg/s until the error is 300/omega = 9.5 deg,
    then first order."""
    model = actuator_models["surfaces"]
    omega, rmax = SEED.servo_omega_rad_s, SEED.servo_rate_max_rad_s
    step = 20 * DEG
    x = model.state(30.0, 0.05)
    u = model.controls(0.0, step, 0.0, 20.0)
    dt = 1e-3
    t = np.arange(1, 301) * dt
    eta = np.empty_like(t)
    for k in range(len(t)):
        x = model.step(x, u, dt=dt)
        eta[k] = x[FS.ETA]
    rate = np.diff(np.r_[0.0, eta]) / dt
    t1 = (step - rmax / omega) / rmax  # end of the rate-limited part, 34.8 ms
    exact = np.where(t < t1, rmax * t, step - rmax / omega * np.exp(-omega * (t - t1)))
    err = np.max(np.abs(eta - exact))
    print(f"rate limit: max rate {np.max(rate) / DEG:.3f} deg/s, max |eta - exact| {err:.1e} rad")
    # constant rate: RK4 exact up to rounding
    assert np.allclose(rate[t < t1 - dt], rmax, rtol=1e-10)
    assert np.max(rate) <= rmax * (1 + 1e-10)
    # the kink at t1 costs RK4 its order for one step: error O(dt^2 * omega * rmax) = 1e-5
    # rad at most (measured 2.3e-6)
    assert err < 1e-5


def test_surface_position_limits_clip(actuator_models):
    model = actuator_models["surfaces"]
    lo = np.array([SEED.xi_min_rad, SEED.eta_min_rad, SEED.zeta_min_rad])
    hi = np.array([SEED.xi_max_rad, SEED.eta_max_rad, SEED.zeta_max_rad])
    assert np.allclose(lo / DEG, [-20, -30, -30]) and np.allclose(hi / DEG, [20, 20, 30])
    for cmd, limit in ((hi + 25 * DEG, hi), (lo - 25 * DEG, lo)):
        x = model.state(30.0, 0.05)
        u = model.controls(*cmd, 20.0)
        seen = []
        for _ in range(50):  # 0.5 s = 16 time constants
            x = model.step(x, u, dt=0.01)
            seen.append(x[FS.XI : FS.ZETA + 1].copy())
        seen = np.array(seen)
        assert np.all((seen >= lo - 1e-12) & (seen <= hi + 1e-12))
        assert np.allclose(seen[-1], limit, rtol=0, atol=1e-6)  # e^-16 of the travel
    ideal = actuator_models["ideal"]
    x = ideal.step(ideal.state(30.0, 0.05), ideal.controls(*(hi + 25 * DEG), 500.0))
    assert np.array_equal(x[FS.XI : FS.ZETA + 1], hi)
    assert (
        ideal.outputs(x, ideal.controls(*(hi + 25 * DEG), 500.0))["thrust_n"] == SEED.thrust_max_n
    )


def _engine_step(T0, T1, t):
    """Analytic step response of G(s) = (b1 s + b0)/(s^2 + a1 s + a0) from T0 to T1."""
    a1, a0, b1, b0 = SEED.engine_a1, SEED.engine_a0, SEED.engine_b1, SEED.engine_b0
    p1, p2 = np.roots([1.0, a1, a0])
    res = (b1 * p1 + b0) / (p1 * (p1 - p2))  # residue of G(s)/s at p1; p2 is its conjugate
    return T0 + (T1 - T0) * (1.0 + 2.0 * np.real(res * np.exp(p1 * t)))


def test_engine_lag(actuator_models):
    """Thrust follows G(s): unit DC gain, a non-minimum-phase dip, 10 % at 0.81 s, 90 % at
    3.59 s (MODEL_NOTES §5: "10-90 % rise 0.8-3.6 s")."""
    model = actuator_models["engine"]
    T0, T1 = 40.0, 100.0  # above idle: the dip is not hidden by the idle clip
    x = model.state(30.0, 0.05, thrust_n=T0)
    u = model.controls(0.0, 0.0, 0.0, T1)
    dt = 0.01
    t = np.arange(1, 4001) * dt  # 40 s: e^(-0.668 * 40) = 2.5e-12 of the step left
    thrust = np.empty_like(t)
    for k in range(len(t)):
        x = model.step(x, u, dt=dt)
        thrust[k] = model.outputs(x, u)["thrust_n"]
    err = np.max(np.abs(thrust - _engine_step(T0, T1, t)))
    frac = (thrust - T0) / (T1 - T0)
    t10, t90 = t[np.argmax(frac >= 0.1)], t[np.argmax(frac >= 0.9)]
    print(
        f"engine: max |T - analytic| {err:.1e} N, dip {frac.min() * 100:.2f} % at "
        f"{t[frac.argmin()]:.2f} s, 10 % at {t10:.2f} s, 90 % at {t90:.2f} s, "
        f"final {thrust[-1]:.9f} N"
    )
    # RK4, dt = 10 ms on poles of modulus 0.86 1/s: (0.0086)^4 per unit time, ~1e-8 N on a
    # 60-N step (measured 2e-9)
    assert err < 1e-7
    assert abs(thrust[-1] - T1) < 1e-6  # DC gain 1
    assert frac[t < 0.3].min() < -0.01  # initial dip (analytic: -1.26 % at 0.18 s)
    assert thrust[0] < T0
    assert 0.8 <= t10 <= 0.83 and 3.55 <= t90 <= 3.6  # dt = 10 ms resolution
    assert 0.8 <= t90 - t10 <= 3.6


def test_actuators_off_are_immediate(actuator_models):
    ideal = actuator_models["ideal"]
    x0 = ideal.state(30.0, 0.05, thrust_n=40.0)
    u = ideal.controls(0.1, -0.2, 0.15, 90.0)
    x = ideal.step(x0, u, dt=0.001)
    assert np.array_equal(x[FS.XI : FS.ZETA + 1], [0.1, -0.2, 0.15])
    o = ideal.outputs(x, u)
    assert (o["xi"], o["eta"], o["zeta"], o["thrust_n"]) == (0.1, -0.2, 0.15, 90.0)
    xd = ideal.derivatives(x, u)
    assert np.all(xd[FS.XI :] == 0.0)
    # thrust command clipped to [idle, max]
    for cmd, expect in ((0.0, SEED.thrust_idle_n), (500.0, SEED.thrust_max_n)):
        uc = ideal.controls(0.0, 0.0, 0.0, cmd)
        assert ideal.outputs(ideal.step(x0, uc), uc)["thrust_n"] == expect


def test_longitudinal_actuators_equal_full(actuator_models):
    """The longitudinal model's elevator and engine lags are the full model's."""
    full, lon = actuator_models["full"], actuator_models["long"]
    xf = full.state(30.0, 0.05, eta=0.0, thrust_n=40.0)
    xl = lon.state(30.0, 0.05, eta=0.0, thrust_n=40.0)
    uf = full.controls(0.0, 20 * DEG, 0.0, 100.0)
    ul = lon.controls(20 * DEG, 100.0)
    for _ in range(100):
        xf = full.step(xf, uf, dt=0.01)
        xl = lon.step(xl, ul, dt=0.01)
        assert xf[FS.ETA] == xl[LS.ETA]
        assert xf[FS.ENG1] == xl[LS.ENG1] and xf[FS.ENG2] == xl[LS.ENG2]


# ---------------------------------------------------------- 7. non-finite numbers
_RHS_SLOTS = [s for s in FS if s not in (FS.N, FS.NORTH, FS.EAST, FS.ALT)]


@pytest.mark.parametrize("slot", _RHS_SLOTS, ids=lambda s: s.name)
def test_nan_in_state_gives_nan(seed_aero, slot):
    """With the lags on every state slot but position enters the derivative."""
    model = FullModel(seed_aero)
    x = model.state(30.0, 0.1, 0.05, 0.2, 0.1, 0.3, 0.1, 0.1, 0.1, thrust_n=30.0)
    u = model.controls(0.01, -0.05, 0.02, 30.0)
    x[slot] = np.nan
    assert np.isnan(model.derivatives(x, u)).any()
    assert np.isnan(model.step(x, u)).any()  # check=False: returned, not hidden
    with pytest.raises(NonFiniteStateError):
        model.step(x, u, check=True)


@pytest.mark.parametrize("slot", [FS.NORTH, FS.EAST, FS.ALT], ids=lambda s: s.name)
def test_nan_in_position_is_caught_by_step(seed_aero, slot):
    """Flat earth, constant density: the derivative does not depend on position, but the
    position stays NaN and step(check=True) refuses it."""
    model = FullModel(seed_aero)
    x = model.state(30.0, 0.1)
    x[slot] = np.nan
    u = model.controls(0.0, -0.05, 0.0, 30.0)
    assert np.isfinite(model.derivatives(x, u)).all()
    with pytest.raises(NonFiniteStateError):
        model.step(x, u, check=True)


@pytest.mark.parametrize("lag", [True, False], ids=["lags", "ideal"])
@pytest.mark.parametrize("j", range(4), ids=["xi", "eta", "zeta", "thrust"])
def test_nan_in_controls_gives_nan(seed_aero, lag, j):
    model = FullModel(seed_aero, surface_lag=lag, engine_lag=lag)
    x = model.state(30.0, 0.1, thrust_n=30.0)
    u = model.controls(0.01, -0.05, 0.02, 30.0)
    u[j] = np.nan
    assert np.isnan(model.derivatives(x, u)).any()
    with pytest.raises(NonFiniteStateError):
        model.step(x, u, check=True)


@pytest.mark.parametrize("lag", [True, False], ids=["lags", "ideal"])
def test_nan_longitudinal(seed_aero, lag):
    for model in (
        LongitudinalModel(seed_aero, surface_lag=lag, engine_lag=lag),
        LongitudinalModel(surface_lag=lag, engine_lag=lag),
    ):
        x = model.state(30.0, 0.1, thrust_n=30.0)
        u = model.controls(-0.05, 30.0)
        for slot in (LS.V, LS.GAMMA, LS.Q, LS.THETA):
            xn = x.copy()
            xn[slot] = np.nan
            assert np.isnan(model.derivatives(xn, u)).any()
            with pytest.raises(NonFiniteStateError):
                model.step(xn, u, check=True)
        for j in range(2):
            un = u.copy()
            un[j] = np.nan
            assert np.isnan(model.derivatives(x, un)).any()
            with pytest.raises(NonFiniteStateError):
                model.step(x, un, check=True)


def test_step_check_passes_finite_state(seed_aero):
    model = FullModel(seed_aero)
    x = model.state(30.0, 0.1, thrust_n=30.0)
    assert np.isfinite(model.step(x, model.controls(0.0, -0.05, 0.0, 30.0), check=True)).all()
