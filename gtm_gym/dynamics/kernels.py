"""Compiled equations of motion, actuators and integrators (numba, float64).

Everything here is a pure function of (state, commands, parameters, aero
tables) writing into caller-provided arrays: no allocation in the hot path
except small scratch made once per batch call. Index classes :class:`FS`
(full state), :class:`LS` (longitudinal state), :class:`FC` / :class:`LC`
(commands) name every slot once.

Aero tables are passed as the packed (ints, vals) arrays of
:mod:`gtm_gym.aero.kernel`, plus (dints, dvals): the table of derivatives
with respect to (phat, qhat, rhat) used by the semi-implicit integrator.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np
from numba import njit

from gtm_gym.aero.kernel import eval_coefficients, eval_coefficients_powers
from gtm_gym.dynamics.frames import dcm_terms, euler_from_quaternion_scalar
from gtm_gym.dynamics.parameters import P


class FS(IntEnum):
    """Full (6-DoF) state: 18 float64, SI units, radians."""

    NORTH, EAST, ALT = 0, 1, 2  # position, m (altitude positive up)
    U, V, W = 3, 4, 5  # body-axis velocity, m/s
    Q0, Q1, Q2, Q3 = 6, 7, 8, 9  # unit quaternion body -> north-east-down, scalar first
    P, Q, R = 10, 11, 12  # body rates, rad/s
    XI, ETA, ZETA = 13, 14, 15  # actual surface deflections (actuator states), rad
    ENG1, ENG2 = 16, 17  # engine lag states; thrust = b0 * ENG1 + b1 * ENG2, N
    N = 18


# Slices of the full state (IntEnum cannot hold them)
POS, VEL, QUAT, RATES, SURFACES, RIGID = (
    slice(0, 3),
    slice(3, 6),
    slice(6, 10),
    slice(10, 13),
    slice(13, 16),
    slice(0, 13),
)


class FC(IntEnum):
    """Full-model commands: aileron, elevator, rudder (rad), thrust (N)."""

    XI, ETA, ZETA, THRUST = 0, 1, 2, 3
    N = 4


class LS(IntEnum):
    """Longitudinal state: 9 float64, SI units, radians."""

    V, GAMMA, Q, THETA, ALT, X = 0, 1, 2, 3, 4, 5  # alpha = theta - gamma (eq. 105)
    ETA, ENG1, ENG2 = 6, 7, 8
    N = 9


class LC(IntEnum):
    """Longitudinal commands: elevator (rad), thrust (N)."""

    ETA, THRUST = 0, 1
    N = 2


class FO(IntEnum):
    """Slots of :func:`full_outputs`."""

    V, ALPHA, BETA, GAMMA, CHI, MU, PHI, THETA, PSI = 0, 1, 2, 3, 4, 5, 6, 7, 8
    P, Q, R, PHAT, QHAT, RHAT, ALT, NZ = 9, 10, 11, 12, 13, 14, 15, 16
    FX, FY, FZ, L, M, N_, THRUST = 17, 18, 19, 20, 21, 22, 23
    XI, ETA, ZETA = 24, 25, 26
    N = 27


FO_NAMES = (
    "V",
    "alpha",
    "beta",
    "gamma",
    "chi",
    "mu",
    "phi",
    "theta",
    "psi",
    "p",
    "q",
    "r",
    "phat",
    "qhat",
    "rhat",
    "altitude",
    "nz",
    "X",
    "Y",
    "Z",
    "L",
    "M",
    "N",
    "thrust_n",
    "xi",
    "eta",
    "zeta",
)


class LO(IntEnum):
    """Slots of :func:`long_outputs`."""

    V, ALPHA, GAMMA, THETA, Q, QHAT, ALT, X, NZ, LIFT, DRAG, M, THRUST, ETA = range(14)
    N = 14


LO_NAMES = (
    "V",
    "alpha",
    "gamma",
    "theta",
    "q",
    "qhat",
    "altitude",
    "x",
    "nz",
    "lift_n",
    "drag_n",
    "M",
    "thrust_n",
    "eta",
)


# Integration methods
RK4, ROS2 = 0, 1
# ROS2 (Verwer et al. 1999): second order for any Jacobian approximation, L-stable.
_GAMMA_ROS2 = 1.0 + 1.0 / math.sqrt(2.0)

# Scratch layout (one float64 array per aircraft)
_WK_X8, _WK_C, _WK_TMP, _WK_DC, _WK_PW = 0, 8, 14, 32, 56
WORK_SIZE = 56 + 256  # power table of up to 8 variables x 32 powers


@njit(cache=True, nogil=True, inline="always")
def _clip(x, lo, hi):
    return lo if x < lo else (hi if x > hi else x)


@njit(cache=True, nogil=True, inline="always")
def _engine_thrust(e1, e2, par):
    """Thrust (N) of the engine-lag states: b0 e1 + b1 e2, within idle..max."""
    return _clip(par[P.ENG_B0] * e1 + par[P.ENG_B1] * e2, par[P.T_IDLE], par[P.T_MAX])


@njit(cache=True, nogil=True, inline="always")
def _engine_rates(thrust_cmd, e1, e2, par):
    """d(e1, e2)/dt of G(s) = (b1 s + b0) / (s^2 + a1 s + a0) driven by the clipped command."""
    tc = _clip(thrust_cmd, par[P.T_IDLE], par[P.T_MAX])
    return e2, tc - par[P.ENG_A0] * e1 - par[P.ENG_A1] * e2


@njit(cache=True, nogil=True)
def _surface_rate(cmd, pos, lo, hi, omega, rate_max):
    """First-order servo toward the clipped command, rate-limited."""
    d = omega * (_clip(cmd, lo, hi) - pos)
    return _clip(d, -rate_max, rate_max)


@njit(cache=True, nogil=True, inline="always")
def full_forces(x, u, par, ints, vals, alpha0, bw, surf_ideal, eng_ideal, wk):
    """Aerodynamic + thrust forces and moments about the CG, in body axes.

    Returns (FX, FY, FZ, L, M, N, T, V, alpha, beta, xi, eta, zeta) with the
    aero coefficients left in ``wk[_WK_C:_WK_C+6]``.
    """
    uu, vv, ww = x[FS.U], x[FS.V], x[FS.W]
    V = math.sqrt(uu * uu + vv * vv + ww * ww)
    alpha = math.atan2(ww, uu)
    beta = math.asin(_clip(vv / V, -1.0, 1.0))
    if surf_ideal:
        xi = _clip(u[FC.XI], par[P.XI_MIN], par[P.XI_MAX])
        eta = _clip(u[FC.ETA], par[P.ETA_MIN], par[P.ETA_MAX])
        zeta = _clip(u[FC.ZETA], par[P.ZETA_MIN], par[P.ZETA_MAX])
    else:
        xi, eta, zeta = x[FS.XI], x[FS.ETA], x[FS.ZETA]
    if eng_ideal:
        T = _clip(u[FC.THRUST], par[P.T_IDLE], par[P.T_MAX])
    else:
        T = _engine_thrust(x[FS.ENG1], x[FS.ENG2], par)
    b, c = par[P.B], par[P.C]
    x8 = wk[_WK_X8 : _WK_X8 + 8]
    x8[0] = alpha
    x8[1] = beta
    x8[2] = xi
    x8[3] = eta
    x8[4] = zeta
    x8[5] = b * x[FS.P] / (2.0 * V)
    x8[6] = c * x[FS.Q] / (2.0 * V)
    x8[7] = b * x[FS.R] / (2.0 * V)
    C = wk[_WK_C : _WK_C + 6]
    eval_coefficients(ints, vals, x8, alpha0, bw, C, wk[_WK_PW:], wk[_WK_TMP : _WK_TMP + 6])
    qS = 0.5 * par[P.RHO] * V * V * par[P.S]
    FX = qS * C[0]
    FY = qS * C[1]
    FZ = qS * C[2]
    dx, dy, dz = par[P.DCG], par[P.DCG + 1], par[P.DCG + 2]
    # eq. 77: CG-offset cross product on the aerodynamic forces only
    L = qS * b * C[3] + (FY * dz - FZ * dy)
    M = qS * c * C[4] + (FZ * dx - FX * dz) + par[P.LT] * T
    N = qS * b * C[5] + (FX * dy - FY * dx)
    return FX, FY, FZ, L, M, N, T, V, alpha, beta, xi, eta, zeta


@njit(cache=True, nogil=True, inline="always")
def full_rhs(x, u, par, ints, vals, alpha0, bw, surf_ideal, eng_ideal, xdot, wk):
    """Time derivative of the full state into ``xdot`` (18)."""
    FX, FY, FZ, L, M, N, T, V, alpha, beta, xi, eta, zeta = full_forces(
        x, u, par, ints, vals, alpha0, bw, surf_ideal, eng_ideal, wk
    )
    full_motion(x, u, par, surf_ideal, eng_ideal, FX, FY, FZ, L, M, N, T, xdot)


@njit(cache=True, nogil=True, inline="always")
def full_motion(x, u, par, surf_ideal, eng_ideal, FX, FY, FZ, L, M, N, T, xdot):
    """Rigid body and actuators of :func:`full_rhs` for given forces and moments (body axes,
    about the CG): the kinematics use the state's (inertial) velocity and rates."""
    dcm = dcm_terms(x[FS.Q0], x[FS.Q1], x[FS.Q2], x[FS.Q3])
    full_motion_dcm(x, u, par, surf_ideal, eng_ideal, FX, FY, FZ, L, M, N, T, dcm, xdot)


@njit(cache=True, nogil=True, inline="always")
def full_motion_dcm(x, u, par, surf_ideal, eng_ideal, FX, FY, FZ, L, M, N, T, dcm, xdot):
    """:func:`full_motion` with the body -> NED matrix of ``x`` given (``dcm_terms``: the
    moving-air rhs computes it once for the wind and the kinematics)."""
    m = par[P.M]
    g = par[P.G]
    uu, vv, ww = x[FS.U], x[FS.V], x[FS.W]
    q0, q1, q2, q3 = x[FS.Q0], x[FS.Q1], x[FS.Q2], x[FS.Q3]
    p, q, r = x[FS.P], x[FS.Q], x[FS.R]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = dcm
    # position
    xdot[FS.NORTH] = r00 * uu + r01 * vv + r02 * ww
    xdot[FS.EAST] = r10 * uu + r11 * vv + r12 * ww
    xdot[FS.ALT] = -(r20 * uu + r21 * vv + r22 * ww)
    # translation: m (v' + w x v) = F_aero + F_thrust + m g
    xdot[FS.U] = (FX + T) / m + g * r20 - (q * ww - r * vv)
    xdot[FS.V] = FY / m + g * r21 - (r * uu - p * ww)
    xdot[FS.W] = FZ / m + g * r22 - (p * vv - q * uu)
    # attitude
    xdot[FS.Q0] = -0.5 * (p * q1 + q * q2 + r * q3)
    xdot[FS.Q1] = 0.5 * (p * q0 + r * q2 - q * q3)
    xdot[FS.Q2] = 0.5 * (q * q0 - r * q1 + p * q3)
    xdot[FS.Q3] = 0.5 * (r * q0 + q * q1 - p * q2)
    # rotation: J w' = M - w x (J w), full inertia tensor
    J = par[P.J : P.J + 9]
    hx = J[0] * p + J[1] * q + J[2] * r
    hy = J[3] * p + J[4] * q + J[5] * r
    hz = J[6] * p + J[7] * q + J[8] * r
    mx = L - (q * hz - r * hy)
    my = M - (r * hx - p * hz)
    mz = N - (p * hy - q * hx)
    Ji = par[P.JINV : P.JINV + 9]
    xdot[FS.P] = Ji[0] * mx + Ji[1] * my + Ji[2] * mz
    xdot[FS.Q] = Ji[3] * mx + Ji[4] * my + Ji[5] * mz
    xdot[FS.R] = Ji[6] * mx + Ji[7] * my + Ji[8] * mz
    # actuators
    if surf_ideal:
        xdot[FS.XI] = 0.0
        xdot[FS.ETA] = 0.0
        xdot[FS.ZETA] = 0.0
    else:
        w_s, rmax = par[P.SERVO_W], par[P.SERVO_RATE]
        xdot[FS.XI] = _surface_rate(u[FC.XI], x[FS.XI], par[P.XI_MIN], par[P.XI_MAX], w_s, rmax)
        xdot[FS.ETA] = _surface_rate(
            u[FC.ETA], x[FS.ETA], par[P.ETA_MIN], par[P.ETA_MAX], w_s, rmax
        )
        xdot[FS.ZETA] = _surface_rate(
            u[FC.ZETA], x[FS.ZETA], par[P.ZETA_MIN], par[P.ZETA_MAX], w_s, rmax
        )
    if eng_ideal:
        xdot[FS.ENG1] = 0.0
        xdot[FS.ENG2] = 0.0
    else:
        xdot[FS.ENG1], xdot[FS.ENG2] = _engine_rates(u[FC.THRUST], x[FS.ENG1], x[FS.ENG2], par)


@njit(cache=True, nogil=True, inline="always")
def full_rate_jacobian(x, par, dints, dvals, alpha0, bw, jac, jv, wk):
    """Columns d/d(p, q, r) of the Jacobian: rates (3x3 into ``jac``), velocity (``jv``).

    Aero rate terms plus the kinematic -omega x v terms of the velocity rows;
    gyroscopic terms are left out (slow next to the damping). Uses the aero
    inputs and power table left in ``wk`` by the last :func:`full_forces` call at
    this state (``dints`` packed with the coefficients' stride).
    """
    uu, vv, ww = x[FS.U], x[FS.V], x[FS.W]
    V = math.sqrt(uu * uu + vv * vv + ww * ww)
    x8 = wk[_WK_X8 : _WK_X8 + 8]
    dC = wk[_WK_DC : _WK_DC + 9]
    # same state as that call: its power table is reused (the tables share a stride)
    eval_coefficients_powers(
        dints, dvals, x8[0], alpha0, bw, dC, wk[_WK_PW:], wk[_WK_TMP : _WK_TMP + 9]
    )
    qS = 0.5 * par[P.RHO] * V * V * par[P.S]
    b, c, m = par[P.B], par[P.C], par[P.M]
    dx, dy, dz = par[P.DCG], par[P.DCG + 1], par[P.DCG + 2]
    Ji = par[P.JINV : P.JINV + 9]
    for j in range(3):  # d/dp, d/dq, d/dr; dC layout: aero.model.RATE_JACOBIAN_LAYOUT
        scale = qS * (c if j == 1 else b) / (2.0 * V)  # qS d(rate_hat)/d(rate)
        if j == 1:
            dFX, dFY, dFZ = scale * dC[0], 0.0, scale * dC[1]
            dl, dm, dn = 0.0, dC[2], 0.0
        else:
            o = 3 if j == 0 else 6
            dFX, dFY, dFZ = 0.0, scale * dC[o], 0.0
            dl, dm, dn = dC[o + 1], 0.0, dC[o + 2]
        dL = scale * b * dl + (dFY * dz - dFZ * dy)
        dM = scale * c * dm + (dFZ * dx - dFX * dz)
        dN = scale * b * dn + (dFX * dy - dFY * dx)
        for i in range(3):
            jac[3 * i + j] = Ji[3 * i] * dL + Ji[3 * i + 1] * dM + Ji[3 * i + 2] * dN
        jv[j] = dFX / m
        jv[3 + j] = dFY / m
        jv[6 + j] = dFZ / m
    # -(omega x v)
    jv[1] -= ww
    jv[2] += vv
    jv[3] += ww
    jv[5] -= uu
    jv[6] -= vv
    jv[7] += uu


@njit(cache=True, nogil=True, inline="always")
def _inv3(a, out):
    """Inverse of a row-major 3x3 matrix."""
    c00 = a[4] * a[8] - a[5] * a[7]
    c01 = a[5] * a[6] - a[3] * a[8]
    c02 = a[3] * a[7] - a[4] * a[6]
    det = a[0] * c00 + a[1] * c01 + a[2] * c02
    inv = 1.0 / det
    out[0] = c00 * inv
    out[1] = (a[2] * a[7] - a[1] * a[8]) * inv
    out[2] = (a[1] * a[5] - a[2] * a[4]) * inv
    out[3] = c01 * inv
    out[4] = (a[0] * a[8] - a[2] * a[6]) * inv
    out[5] = (a[2] * a[3] - a[0] * a[5]) * inv
    out[6] = c02 * inv
    out[7] = (a[1] * a[6] - a[0] * a[7]) * inv
    out[8] = (a[0] * a[4] - a[1] * a[3]) * inv


# ------------------------------------------------------------------ moving air
# The aerodynamics see the velocity and rates relative to the air, the kinematics the
# inertial ones (gtm_gym.dynamics.atmosphere: the turbulence and gusts that fill these).
MAX_GUSTS = 4


class WC(IntEnum):
    """Wind constants (the same for every aircraft of an env)."""

    WN, WE, WD = 0, 1, 2  # steady wind at the reference altitude, NED, m/s (the air's motion)
    SHN, SHE = 3, 4  # d(WN)/dh, d(WE)/dh, 1/s
    N_GUSTS = 5
    GUST0 = 6  # MAX_GUSTS x (start_s, length_m, u_mps, v_mps, w_mps)
    N = 6 + 5 * MAX_GUSTS


class T(IntEnum):
    """Per-aircraft atmosphere state (part of the env's per-aircraft buffer); the step
    reads H_REF and the gust knots G0, G1, :mod:`~gtm_gym.dynamics.atmosphere` the rest."""

    KEY, CTR = 0, 1  # generator key (an integer < 2**52) and counter (exact in float64)
    H_REF, DIST = 2, 3  # shear reference altitude (m); distance flown through the air (m)
    SU, SV, SW, LU, LV, LW, SP = 4, 5, 6, 7, 8, 9, 10  # turbulence intensities, scales
    XU, XV1, XV2, XW1, XW2, XP, XQ, XR = 11, 12, 13, 14, 15, 16, 17, 18  # filter states
    WPREV, VPREV = 19, 20  # the last w_g, v_g samples (for the gust gradients)
    G0 = 21  # 6: gust (u, v, w, p, q, r) at the start of the agent step
    G1 = 27  # 6: at its end (linear in between)
    GON = 33  # MAX_GUSTS: distance at each discrete gust's onset (-1: not started)
    N = 33 + MAX_GUSTS


@njit(cache=True, nogil=True, inline="always")
def _steady_ned(wc, h_ref, h):
    dh = h - h_ref
    return wc[WC.WN] + wc[WC.SHN] * dh, wc[WC.WE] + wc[WC.SHE] * dh, wc[WC.WD]


@njit(cache=True, nogil=True, inline="always")
def full_air_state(x, wc, t, f, xa):
    """``xa`` = ``x`` with the velocity and rates relative to the air, the gust taken at
    fraction ``f`` of the agent step; returns the wind (u, v, w) in body axes."""
    wn, we, wd = _steady_ned(wc, t[T.H_REF], x[FS.ALT])
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = dcm_terms(x[FS.Q0], x[FS.Q1], x[FS.Q2], x[FS.Q3])
    g0, g1 = T.G0, T.G1
    wu = r00 * wn + r10 * we + r20 * wd + t[g0] + f * (t[g1] - t[g0])
    wv = r01 * wn + r11 * we + r21 * wd + t[g0 + 1] + f * (t[g1 + 1] - t[g0 + 1])
    ww = r02 * wn + r12 * we + r22 * wd + t[g0 + 2] + f * (t[g1 + 2] - t[g0 + 2])
    for k in range(FS.N):
        xa[k] = x[k]
    xa[FS.U] = x[FS.U] - wu
    xa[FS.V] = x[FS.V] - wv
    xa[FS.W] = x[FS.W] - ww
    xa[FS.P] = x[FS.P] - (t[g0 + 3] + f * (t[g1 + 3] - t[g0 + 3]))
    xa[FS.Q] = x[FS.Q] - (t[g0 + 4] + f * (t[g1 + 4] - t[g0 + 4]))
    xa[FS.R] = x[FS.R] - (t[g0 + 5] + f * (t[g1 + 5] - t[g0 + 5]))
    return wu, wv, ww


@njit(cache=True, nogil=True, inline="always")
def long_air_state(x, wc, t, f, xa):
    """``xa`` = ``x`` with V, gamma and q relative to the air (the aircraft flies north in
    the vertical plane: the north and down wind and the body u, w, q gusts); returns the
    wind (u, w) in body axes."""
    wn, we, wd = _steady_ned(wc, t[T.H_REF], x[LS.ALT])
    g0, g1 = T.G0, T.G1
    gu = t[g0] + f * (t[g1] - t[g0])
    gw = t[g0 + 2] + f * (t[g1 + 2] - t[g0 + 2])
    gq = t[g0 + 4] + f * (t[g1 + 4] - t[g0 + 4])
    ct, sth = math.cos(x[LS.THETA]), math.sin(x[LS.THETA])
    # body x = (cos theta, sin theta), body z = (sin theta, -cos theta) in (north, up)
    wx = wn + gu * ct + gw * sth
    wz = -wd + gu * sth - gw * ct
    V, gam = x[LS.V], x[LS.GAMMA]
    ax = V * math.cos(gam) - wx
    az = V * math.sin(gam) - wz
    for k in range(LS.N):
        xa[k] = x[k]
    xa[LS.V] = math.sqrt(ax * ax + az * az)
    xa[LS.GAMMA] = math.atan2(az, ax)
    xa[LS.Q] = x[LS.Q] - gq
    return wx * ct + wz * sth, wx * sth - wz * ct


@njit(cache=True, nogil=True, inline="always")
def _gust_parts(t, f):
    """The gust at fraction ``f`` of the agent step as :func:`full_air_state` adds it:
    the velocity increments f (G1 - G0) (the G0 term is added first, in that order) and
    the whole rotation rates. The same for both rhs calls of a substep: computed once."""
    g0, g1 = T.G0, T.G1
    return (
        f * (t[g1] - t[g0]),
        f * (t[g1 + 1] - t[g0 + 1]),
        f * (t[g1 + 2] - t[g0 + 2]),
        t[g0 + 3] + f * (t[g1 + 3] - t[g0 + 3]),
        t[g0 + 4] + f * (t[g1 + 4] - t[g0 + 4]),
        t[g0 + 5] + f * (t[g1 + 5] - t[g0 + 5]),
    )


@njit(cache=True, nogil=True, inline="always")
def _air_state_forces(x, wc, t, gust, dcm, xa):
    """The slots of :func:`full_air_state`'s ``xa`` that :func:`full_forces` and
    :func:`full_rate_jacobian` read (velocity, rates, actuators), the same operations in
    the same order, from the rotation matrix ``dcm`` of ``x`` and :func:`_gust_parts`."""
    wn, we, wd = _steady_ned(wc, t[T.H_REF], x[FS.ALT])
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = dcm
    du, dv, dw, gp, gq, gr = gust
    g0 = T.G0
    xa[FS.U] = x[FS.U] - (r00 * wn + r10 * we + r20 * wd + t[g0] + du)
    xa[FS.V] = x[FS.V] - (r01 * wn + r11 * we + r21 * wd + t[g0 + 1] + dv)
    xa[FS.W] = x[FS.W] - (r02 * wn + r12 * we + r22 * wd + t[g0 + 2] + dw)
    xa[FS.P] = x[FS.P] - gp
    xa[FS.Q] = x[FS.Q] - gq
    xa[FS.R] = x[FS.R] - gr
    for k in range(FS.XI, FS.N):
        xa[k] = x[k]


@njit(cache=True, nogil=True, inline="always")
def _full_rhs_wind(
    x, u, par, ints, vals, alpha0, bw, surf_ideal, eng_ideal, moving, wc, t, gust, xdot, wk, xa
):
    """:func:`full_rhs`, in moving air if ``moving`` (the forces at the air-relative state,
    written to ``xa``: the slots the forces read; the gust ``gust`` of
    :func:`_gust_parts`), else ``wc, t, gust, xa`` are not read."""
    xf = x
    if moving:
        # one rotation matrix for the wind and the kinematics (the same operations as
        # full_air_state and full_motion each computing it)
        dcm = dcm_terms(x[FS.Q0], x[FS.Q1], x[FS.Q2], x[FS.Q3])
        _air_state_forces(x, wc, t, gust, dcm, xa)
        xf = xa
    else:
        dcm = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # set below
    FX, FY, FZ, L, M, N, T_, V, alpha, beta, xi, eta, zeta = full_forces(
        xf, u, par, ints, vals, alpha0, bw, surf_ideal, eng_ideal, wk
    )
    if not moving:
        # in still air after the forces, as full_motion does: nine values kept live across
        # the forces measured slower
        dcm = dcm_terms(x[FS.Q0], x[FS.Q1], x[FS.Q2], x[FS.Q3])
    full_motion_dcm(x, u, par, surf_ideal, eng_ideal, FX, FY, FZ, L, M, N, T_, dcm, xdot)


# A step whose result has a body rate beyond this, or an airspeed outside (0, V_BAIL), ran
# away: far outside the data envelope (|p_hat| <= 0.107 is ~8 rad/s at 75 m/s), where the
# seed fit's cubic rate terms diverge within microseconds. Such a step is rejected and redone
# as REFINE steps, a runaway one of those as REFINE smaller ones, down to MAX_DEPTH levels
# (dt / 8**4, ~1 us: near the envelope's edge the seed fit gives roll accelerations of 1e6
# rad/s^2, which only such steps follow); if one runs away at the deepest level, integration
# stops at the last state before it (the step functions return STOPPED) so that no runaway
# state leaves the integrator.
RATE_BAIL_RAD_S = 50.0
V_BAIL_MPS = 1000.0
REFINE = 8
MAX_DEPTH = 4  # refinement levels; each level's count of steps left is a 4-bit digit
STOPPED = 1


@njit(cache=True, nogil=True, inline="always")
def _refined_done(depth, left):
    """After a sane step at refinement ``depth`` (0: a whole substep): count it in ``left``
    (a 4-bit digit per level) and climb back up the levels it completes. Returns (depth,
    left, the factor the step size grows by: a power of REFINE, exact)."""
    grow = 1.0
    while depth > 0:
        sh = 4 * (depth - 1)
        left -= 1 << sh
        if (left >> sh) & 15:
            break
        depth -= 1
        grow *= REFINE
    return depth, left, grow


@njit(cache=True, nogil=True)
def _sane_full(x):
    w2 = x[FS.U] * x[FS.U] + x[FS.V] * x[FS.V] + x[FS.W] * x[FS.W]
    return (
        abs(x[FS.P]) < RATE_BAIL_RAD_S
        and abs(x[FS.Q]) < RATE_BAIL_RAD_S
        and abs(x[FS.R]) < RATE_BAIL_RAD_S
        and 0.0 < w2 < V_BAIL_MPS * V_BAIL_MPS
    )  # False for NaN too


@njit(cache=True, nogil=True)
def _all_finite(a):
    for i in range(a.shape[0]):
        if not math.isfinite(a[i]):
            return False
    return True


@njit(cache=True, nogil=True)
def _sane_long(x):
    return abs(x[LS.Q]) < RATE_BAIL_RAD_S and 0.0 < x[LS.V] < V_BAIL_MPS


@njit(cache=True, nogil=True)
def _normalise_quaternion(x):
    n = math.sqrt(x[FS.Q0] ** 2 + x[FS.Q1] ** 2 + x[FS.Q2] ** 2 + x[FS.Q3] ** 2)
    for k in range(FS.Q0, FS.Q3 + 1):
        x[k] /= n


@njit(cache=True, nogil=True, inline="always")
def _rk4_stage_input(x, st, stage, n, dt, y):
    """y = x + c_stage dt k_(stage-1), the classical RK4 stage inputs (k_i at st[i*n:])."""
    if stage == 0:
        for i in range(n):
            y[i] = x[i]
    else:
        c = 1.0 if stage == 3 else 0.5
        o = (stage - 1) * n
        for i in range(n):
            y[i] = x[i] + c * dt * st[o + i]


@njit(cache=True, nogil=True)
def full_step(
    x, u, par, ints, vals, dints, dvals, alpha0, bw, surf_ideal, eng_ideal, dt, n_sub, method, st
):
    """Advance one full state ``x`` (in place) by ``n_sub`` substeps of ``dt`` in still air.

    ``st`` is scratch of at least ``STEP_SCRATCH`` floats.
    Ideal actuators hold the clipped command in the actuator slots.
    Returns 0, or ``STOPPED`` when a runaway stopped the integration early: ``x`` is then
    the last state before it (see ``RATE_BAIL_RAD_S``), or the non-finite result of a
    non-finite state or command.
    """
    return full_step_wind(
        x,
        u,
        par,
        ints,
        vals,
        dints,
        dvals,
        alpha0,
        bw,
        surf_ideal,
        eng_ideal,
        dt,
        n_sub,
        method,
        st,
        False,
        st,
        st,
        0,
        n_sub,
    )


@njit(cache=True, nogil=True)
def full_step_wind(
    x,
    u,
    par,
    ints,
    vals,
    dints,
    dvals,
    alpha0,
    bw,
    surf_ideal,
    eng_ideal,
    dt,
    n_sub,
    method,
    st,
    moving,
    wc,
    t,
    j0,
    j1,
):
    """:func:`full_step`, in moving air if ``moving``: wind constants ``wc`` (:class:`WC`)
    and the aircraft's atmosphere state ``t`` (:class:`T`); the gust goes linearly from G0
    to G1 over the ``n_sub`` substeps (held within each, at its middle). The one
    integrator of both: the runaway catch covers moving air too.

    Runs substeps ``j0`` to ``j1 - 1`` of the ``n_sub`` (all of them: 0, n_sub), so that a
    step can be redone one substep at a time, bit for bit (the gust fraction is that of
    the substep; still air does not read it)."""
    n = FS.N
    k1 = st[0:n]
    k2 = st[n : 2 * n]
    k3 = st[2 * n : 3 * n]
    k4 = st[3 * n : 4 * n]
    y = st[4 * n : 5 * n]
    x0 = st[5 * n : 6 * n]  # the state before the current (sub)step, to reject it
    jac = st[6 * n : 6 * n + 9]
    wmat = st[6 * n + 9 : 6 * n + 18]
    jv = st[6 * n + 18 : 6 * n + 27]
    xa = st[6 * n + 27 : 7 * n + 27]  # the air-relative state (moving air)
    wk = st[7 * n + 27 :]
    if surf_ideal:
        x[FS.XI] = _clip(u[FC.XI], par[P.XI_MIN], par[P.XI_MAX])
        x[FS.ETA] = _clip(u[FC.ETA], par[P.ETA_MIN], par[P.ETA_MAX])
        x[FS.ZETA] = _clip(u[FC.ZETA], par[P.ZETA_MIN], par[P.ZETA_MAX])
    if eng_ideal:
        x[FS.ENG1] = _clip(u[FC.THRUST], par[P.T_IDLE], par[P.T_MAX]) / par[P.ENG_A0]
        x[FS.ENG2] = 0.0
    h = dt
    done = j0  # substeps of dt completed
    depth = 0  # refinement level of the current step (0: a whole substep of dt)
    left = 0  # refined steps left at each level (a 4-bit digit per level, see _refined_done)
    while done < j1:
        for i in range(n):
            x0[i] = x[i]
        gh = _GAMMA_ROS2 * h
        if moving:  # the gust at the middle of the substep (held within it)
            gust = _gust_parts(t, (done + 0.5) / n_sub)
        else:
            gust = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        if method == RK4:
            # stages in a loop: one call site, so the inlined rhs is compiled once for RK4
            for stage in range(4):
                _rk4_stage_input(x, st, stage, n, h, y)
                _full_rhs_wind(
                    y,
                    u,
                    par,
                    ints,
                    vals,
                    alpha0,
                    bw,
                    surf_ideal,
                    eng_ideal,
                    moving,
                    wc,
                    t,
                    gust,
                    st[stage * n : (stage + 1) * n],
                    wk,
                    xa,
                )
            for i in range(n):
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        else:
            # ROS2 with W = I - gamma dt J, J nonzero only in the body-rate columns
            _full_rhs_wind(
                x,
                u,
                par,
                ints,
                vals,
                alpha0,
                bw,
                surf_ideal,
                eng_ideal,
                moving,
                wc,
                t,
                gust,
                k1,
                wk,
                xa,
            )
            # the aero part of the Jacobian at the state the forces saw (air-relative in
            # moving air; W-method: any approximation keeps the order)
            full_rate_jacobian(xa if moving else x, par, dints, dvals, alpha0, bw, jac, jv, wk)
            for i in range(9):
                jac[i] = -gh * jac[i]
            jac[0] += 1.0
            jac[4] += 1.0
            jac[8] += 1.0
            _inv3(jac, wmat)
            _solve_w(x, wmat, jv, gh, k1)
            for i in range(n):
                y[i] = x[i] + h * k1[i]
            _full_rhs_wind(
                y,
                u,
                par,
                ints,
                vals,
                alpha0,
                bw,
                surf_ideal,
                eng_ideal,
                moving,
                wc,
                t,
                gust,
                k2,
                wk,
                xa,
            )
            for i in range(n):
                k2[i] -= 2.0 * k1[i]
            _solve_w(x, wmat, jv, gh, k2)
            for i in range(n):
                x[i] += h * (1.5 * k1[i] + 0.5 * k2[i])
        _normalise_quaternion(x)
        if _sane_full(x):
            if depth:
                depth, left, grow = _refined_done(depth, left)
                h *= grow
                if depth:
                    continue
            done += 1
            continue
        # a runaway (see RATE_BAIL_RAD_S): reject the step; retry it in REFINE steps, and
        # stop at the last sane state if one runs away at the deepest level
        if not (_all_finite(x0) and _all_finite(u)):
            return STOPPED  # non-finite input: the non-finite result is kept, never hidden
        for i in range(n):
            x[i] = x0[i]
        if depth == MAX_DEPTH:
            return STOPPED
        depth += 1
        h /= REFINE
        left += REFINE << (4 * (depth - 1))
    return 0


@njit(cache=True, nogil=True, inline="always")
def _solve_w(x, wmat, jv, gh, k):
    """k <- W^-1 k for W = I - gh J, J nonzero only in the (p, q, r) columns.

    Rate rows: a 3x3 solve; velocity and quaternion rows then follow by
    substitution (k_i = f_i + gh J_i,omega k_omega), so the forces and the
    attitude change driven by a fast-decaying rate are implicit too.
    """
    a, b, c = k[FS.P], k[FS.Q], k[FS.R]
    kp = wmat[0] * a + wmat[1] * b + wmat[2] * c
    kq = wmat[3] * a + wmat[4] * b + wmat[5] * c
    kr = wmat[6] * a + wmat[7] * b + wmat[8] * c
    k[FS.P] = kp
    k[FS.Q] = kq
    k[FS.R] = kr
    k[FS.U] += gh * (jv[0] * kp + jv[1] * kq + jv[2] * kr)
    k[FS.V] += gh * (jv[3] * kp + jv[4] * kq + jv[5] * kr)
    k[FS.W] += gh * (jv[6] * kp + jv[7] * kq + jv[8] * kr)
    q0, q1, q2, q3 = x[FS.Q0], x[FS.Q1], x[FS.Q2], x[FS.Q3]
    h = 0.5 * gh
    k[FS.Q0] += h * (-q1 * kp - q2 * kq - q3 * kr)
    k[FS.Q1] += h * (q0 * kp - q3 * kq + q2 * kr)
    k[FS.Q2] += h * (q3 * kp + q0 * kq - q1 * kr)
    k[FS.Q3] += h * (-q2 * kp + q1 * kq + q0 * kr)


STEP_SCRATCH = 7 * FS.N + 27 + WORK_SIZE


@njit(cache=True, nogil=True)
def full_outputs(x, u, par, ints, vals, alpha0, bw, surf_ideal, eng_ideal, out, wk):
    """Derived quantities of a full state into ``out`` (slots :class:`FO`)."""
    FX, FY, FZ, L, M, N, T, V, alpha, beta, xi, eta, zeta = full_forces(
        x, u, par, ints, vals, alpha0, bw, surf_ideal, eng_ideal, wk
    )
    q0, q1, q2, q3 = x[FS.Q0], x[FS.Q1], x[FS.Q2], x[FS.Q3]
    out[FO.V] = V
    out[FO.ALPHA] = alpha
    out[FO.BETA] = beta
    out[FO.PHI], out[FO.THETA], out[FO.PSI] = euler_from_quaternion_scalar(q0, q1, q2, q3)
    # air-path axes in NED: x_a along V, z_a in the body symmetry plane
    ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    xa0, xa1, xa2 = ca * cb, sb, sa * cb
    ya0, ya1, ya2 = -ca * sb, cb, -sa * sb
    za0, za1, za2 = -sa, 0.0, ca
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = dcm_terms(q0, q1, q2, q3)
    Xn = r00 * xa0 + r01 * xa1 + r02 * xa2
    Xe = r10 * xa0 + r11 * xa1 + r12 * xa2
    Xd = r20 * xa0 + r21 * xa1 + r22 * xa2
    Yd = r20 * ya0 + r21 * ya1 + r22 * ya2
    Zd = r20 * za0 + r21 * za1 + r22 * za2
    out[FO.GAMMA] = -math.asin(_clip(Xd, -1.0, 1.0))
    out[FO.CHI] = math.atan2(Xe, Xn)
    out[FO.MU] = math.atan2(Yd, Zd)
    out[FO.P] = x[FS.P]
    out[FO.Q] = x[FS.Q]
    out[FO.R] = x[FS.R]
    out[FO.PHAT] = wk[_WK_X8 + 5]
    out[FO.QHAT] = wk[_WK_X8 + 6]
    out[FO.RHAT] = wk[_WK_X8 + 7]
    out[FO.ALT] = x[FS.ALT]
    out[FO.NZ] = -FZ / (par[P.M] * par[P.G])
    out[FO.FX] = FX
    out[FO.FY] = FY
    out[FO.FZ] = FZ
    out[FO.L] = L
    out[FO.M] = M
    out[FO.N_] = N
    out[FO.THRUST] = T
    out[FO.XI] = xi
    out[FO.ETA] = eta
    out[FO.ZETA] = zeta


# ------------------------------------------------------------------ longitudinal
@njit(cache=True, nogil=True, inline="always")
def long_forces(x, u, par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal, wk):
    """(lift, drag, pitch moment incl. thrust, T, alpha, eta, qhat, CZ) of eqs. 102-104.

    ``six_dof`` = 1: ``ints, vals`` is a 6-DoF table used in symmetric flight;
    0: the Section III (C_L, C_D, C_m) table.
    """
    V = x[LS.V]
    alpha = x[LS.THETA] - x[LS.GAMMA]
    if surf_ideal:
        eta = _clip(u[LC.ETA], par[P.ETA_MIN], par[P.ETA_MAX])
    else:
        eta = x[LS.ETA]
    if eng_ideal:
        T = _clip(u[LC.THRUST], par[P.T_IDLE], par[P.T_MAX])
    else:
        T = _engine_thrust(x[LS.ENG1], x[LS.ENG2], par)
    c = par[P.C]
    qhat = c * x[LS.Q] / (2.0 * V)
    x8 = wk[_WK_X8 : _WK_X8 + 8]
    C = wk[_WK_C : _WK_C + 6]
    ca, sa = math.cos(alpha), math.sin(alpha)
    if six_dof:
        x8[0] = alpha
        x8[1] = 0.0
        x8[2] = 0.0
        x8[3] = eta
        x8[4] = 0.0
        x8[5] = 0.0
        x8[6] = qhat
        x8[7] = 0.0
        eval_coefficients(ints, vals, x8, alpha0, bw, C, wk[_WK_PW:], wk[_WK_TMP : _WK_TMP + 6])
        CX, CZ, Cm = C[0], C[2], C[4]
        CL = CX * sa - CZ * ca
        CD = -CX * ca - CZ * sa
    else:
        x8[0] = alpha
        x8[1] = eta
        eval_coefficients(ints, vals, x8, alpha0, bw, C, wk[_WK_PW:], wk[_WK_TMP : _WK_TMP + 6])
        CL, CD, Cm = C[0], C[1], C[2]
        # MODEL_NOTES §2: body-axis coefficients for eq. 104
        CZ = -CL * ca - CD * sa
        CX = CL * sa - CD * ca
    qS = 0.5 * par[P.RHO] * V * V * par[P.S]
    dx, dz = par[P.DCG], par[P.DCG + 2]
    # eq. 104: l_t T + qS c Cm - qS CZ (x_ref - x_cg) + qS CX (z_ref - z_cg)
    M = par[P.LT] * T + qS * c * Cm + qS * CZ * dx - qS * CX * dz
    return qS * CL, qS * CD, M, T, alpha, eta, qhat, CZ


@njit(cache=True, nogil=True, inline="always")
def long_rhs(x, u, par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal, xdot, wk):
    """Eqs. 102-105 plus altitude, distance and actuators, into ``xdot`` (9)."""
    lift, drag, M, T, alpha, eta, qhat, CZ = long_forces(
        x, u, par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal, wk
    )
    long_motion(x, u, par, surf_ideal, eng_ideal, lift, drag, M, T, alpha, False, 0.0, xdot)


@njit(cache=True, nogil=True, inline="always")
def long_motion(x, u, par, surf_ideal, eng_ideal, lift, drag, M, T, alpha, moving, gamma_air, xdot):
    """The motion of :func:`long_rhs` for given aero forces. In moving air (``moving``)
    lift and drag act across and along the air-relative velocity (flight-path angle
    ``gamma_air``), resolved on the inertial flight path, and the thrust along the body x
    axis at theta - gamma; in still air that is ``alpha``."""
    m, g = par[P.M], par[P.G]
    V, gam = x[LS.V], x[LS.GAMMA]
    if moving:
        d = gamma_air - gam
        cd, sd = math.cos(d), math.sin(d)
        a_i = x[LS.THETA] - gam
        xdot[LS.V] = (T * math.cos(a_i) - drag * cd - lift * sd - m * g * math.sin(gam)) / m
        xdot[LS.GAMMA] = (T * math.sin(a_i) - drag * sd + lift * cd - m * g * math.cos(gam)) / (
            m * V
        )
    else:
        xdot[LS.V] = (T * math.cos(alpha) - drag - m * g * math.sin(gam)) / m
        xdot[LS.GAMMA] = (T * math.sin(alpha) + lift - m * g * math.cos(gam)) / (m * V)
    xdot[LS.Q] = M / par[P.J + 4]
    xdot[LS.THETA] = x[LS.Q]
    xdot[LS.ALT] = V * math.sin(gam)
    xdot[LS.X] = V * math.cos(gam)
    if surf_ideal:
        xdot[LS.ETA] = 0.0
    else:
        xdot[LS.ETA] = _surface_rate(
            u[LC.ETA],
            x[LS.ETA],
            par[P.ETA_MIN],
            par[P.ETA_MAX],
            par[P.SERVO_W],
            par[P.SERVO_RATE],
        )
    if eng_ideal:
        xdot[LS.ENG1] = 0.0
        xdot[LS.ENG2] = 0.0
    else:
        xdot[LS.ENG1], xdot[LS.ENG2] = _engine_rates(u[LC.THRUST], x[LS.ENG1], x[LS.ENG2], par)


@njit(cache=True, nogil=True, inline="always")
def _long_rhs_wind(
    x,
    u,
    par,
    ints,
    vals,
    alpha0,
    bw,
    six_dof,
    surf_ideal,
    eng_ideal,
    moving,
    wc,
    t,
    f,
    xdot,
    wk,
    xa,
):
    """:func:`long_rhs`, in moving air if ``moving`` (see :func:`_full_rhs_wind`)."""
    xf = x
    if moving:
        long_air_state(x, wc, t, f, xa)
        xf = xa
    lift, drag, M, T, alpha, eta, qhat, CZ = long_forces(
        xf, u, par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal, wk
    )
    long_motion(
        x, u, par, surf_ideal, eng_ideal, lift, drag, M, T, alpha, moving, xf[LS.GAMMA], xdot
    )


@njit(cache=True, nogil=True)
def long_pitch_jacobian(x, par, dints, dvals, alpha0, bw, six_dof, jq, wk):
    """d(V', gamma', q', theta')/dq into ``jq`` (4) from the pitch-rate terms.

    All zero but d theta'/dq = 1 for the Section III fit (no rate terms).
    Uses the aero inputs and powers left in ``wk`` by the last :func:`long_forces` call.
    """
    jq[0] = 0.0
    jq[1] = 0.0
    jq[2] = 0.0
    jq[3] = 1.0
    if not six_dof:
        return
    V = x[LS.V]
    alpha = x[LS.THETA] - x[LS.GAMMA]
    x8 = wk[_WK_X8 : _WK_X8 + 8]
    dC = wk[_WK_DC : _WK_DC + 9]
    # the power table of that call is reused (the tables share a stride)
    eval_coefficients_powers(
        dints, dvals, x8[0], alpha0, bw, dC, wk[_WK_PW:], wk[_WK_TMP : _WK_TMP + 9]
    )
    qS = 0.5 * par[P.RHO] * V * V * par[P.S]
    c, m = par[P.C], par[P.M]
    scale = qS * c / (2.0 * V)
    dFX, dFZ = scale * dC[0], scale * dC[1]  # aero.model.RATE_JACOBIAN_LAYOUT
    ca, sa = math.cos(alpha), math.sin(alpha)
    dlift = dFX * sa - dFZ * ca
    ddrag = -dFX * ca - dFZ * sa
    jq[0] = -ddrag / m
    jq[1] = dlift / (m * V)
    jq[2] = (scale * c * dC[2] + dFZ * par[P.DCG] - dFX * par[P.DCG + 2]) / par[P.J + 4]


@njit(cache=True, nogil=True, inline="always")
def _solve_w_long(jq, w, gh, k):
    """k <- W^-1 k for W = I - gh J with J nonzero only in the q column."""
    kq = w * k[LS.Q]
    k[LS.Q] = kq
    k[LS.V] += gh * jq[0] * kq
    k[LS.GAMMA] += gh * jq[1] * kq
    k[LS.THETA] += gh * jq[3] * kq


@njit(cache=True, nogil=True)
def long_step(
    x,
    u,
    par,
    ints,
    vals,
    dints,
    dvals,
    alpha0,
    bw,
    six_dof,
    surf_ideal,
    eng_ideal,
    dt,
    n_sub,
    method,
    st,
):
    """Advance one longitudinal state in place in still air (see :func:`full_step`)."""
    return long_step_wind(
        x,
        u,
        par,
        ints,
        vals,
        dints,
        dvals,
        alpha0,
        bw,
        six_dof,
        surf_ideal,
        eng_ideal,
        dt,
        n_sub,
        method,
        st,
        False,
        st,
        st,
        0,
        n_sub,
    )


@njit(cache=True, nogil=True)
def long_step_wind(
    x,
    u,
    par,
    ints,
    vals,
    dints,
    dvals,
    alpha0,
    bw,
    six_dof,
    surf_ideal,
    eng_ideal,
    dt,
    n_sub,
    method,
    st,
    moving,
    wc,
    t,
    j0,
    j1,
):
    """:func:`long_step`, in moving air if ``moving`` (see :func:`full_step_wind`)."""
    n = LS.N
    k1 = st[0:n]
    k2 = st[n : 2 * n]
    k3 = st[2 * n : 3 * n]
    k4 = st[3 * n : 4 * n]
    y = st[4 * n : 5 * n]
    x0 = st[5 * n : 6 * n]
    jq = st[6 * n : 6 * n + 4]
    xa = st[6 * n + 4 : 7 * n + 4]  # the air-relative state (moving air)
    wk = st[6 * n + 27 :]
    if surf_ideal:
        x[LS.ETA] = _clip(u[LC.ETA], par[P.ETA_MIN], par[P.ETA_MAX])
    if eng_ideal:
        x[LS.ENG1] = _clip(u[LC.THRUST], par[P.T_IDLE], par[P.T_MAX]) / par[P.ENG_A0]
        x[LS.ENG2] = 0.0
    h = dt
    done = j0
    depth = 0
    left = 0
    while done < j1:  # runaway steps rejected and refined as in full_step_wind
        for i in range(n):
            x0[i] = x[i]
        gh = _GAMMA_ROS2 * h
        f = (done + 0.5) / n_sub
        if method == RK4:
            for stage in range(4):  # one call site (see full_step_wind)
                _rk4_stage_input(x, st, stage, n, h, y)
                _long_rhs_wind(
                    y,
                    u,
                    par,
                    ints,
                    vals,
                    alpha0,
                    bw,
                    six_dof,
                    surf_ideal,
                    eng_ideal,
                    moving,
                    wc,
                    t,
                    f,
                    st[stage * n : (stage + 1) * n],
                    wk,
                    xa,
                )
            for i in range(n):
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        else:
            _long_rhs_wind(
                x,
                u,
                par,
                ints,
                vals,
                alpha0,
                bw,
                six_dof,
                surf_ideal,
                eng_ideal,
                moving,
                wc,
                t,
                f,
                k1,
                wk,
                xa,
            )
            long_pitch_jacobian(xa if moving else x, par, dints, dvals, alpha0, bw, six_dof, jq, wk)
            w = 1.0 / (1.0 - gh * jq[2])
            _solve_w_long(jq, w, gh, k1)
            for i in range(n):
                y[i] = x[i] + h * k1[i]
            _long_rhs_wind(
                y,
                u,
                par,
                ints,
                vals,
                alpha0,
                bw,
                six_dof,
                surf_ideal,
                eng_ideal,
                moving,
                wc,
                t,
                f,
                k2,
                wk,
                xa,
            )
            for i in range(n):
                k2[i] -= 2.0 * k1[i]
            _solve_w_long(jq, w, gh, k2)
            for i in range(n):
                x[i] += h * (1.5 * k1[i] + 0.5 * k2[i])
        if _sane_long(x):
            if depth:
                depth, left, grow = _refined_done(depth, left)
                h *= grow
                if depth:
                    continue
            done += 1
            continue
        if not (_all_finite(x0) and _all_finite(u)):
            return STOPPED
        for i in range(n):
            x[i] = x0[i]
        if depth == MAX_DEPTH:
            return STOPPED
        depth += 1
        h /= REFINE
        left += REFINE << (4 * (depth - 1))
    return 0


@njit(cache=True, nogil=True)
def long_outputs(x, u, par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal, out, wk):
    """Derived quantities of a longitudinal state into ``out`` (slots :class:`LO`)."""
    lift, drag, M, T, alpha, eta, qhat, CZ = long_forces(
        x, u, par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal, wk
    )
    qS = 0.5 * par[P.RHO] * x[LS.V] ** 2 * par[P.S]
    out[LO.V] = x[LS.V]
    out[LO.ALPHA] = alpha
    out[LO.GAMMA] = x[LS.GAMMA]
    out[LO.THETA] = x[LS.THETA]
    out[LO.Q] = x[LS.Q]
    out[LO.QHAT] = qhat
    out[LO.ALT] = x[LS.ALT]
    out[LO.X] = x[LS.X]
    out[LO.NZ] = -qS * CZ / (par[P.M] * par[P.G])
    out[LO.LIFT] = lift
    out[LO.DRAG] = drag
    out[LO.M] = M
    out[LO.THRUST] = T
    out[LO.ETA] = eta


# ------------------------------------------------------------------ batches
@njit(cache=True, nogil=True)
def full_step_batch(
    X, U, par, ints, vals, dints, dvals, alpha0, bw, surf_ideal, eng_ideal, dt, n_sub, method
):
    st = np.empty(STEP_SCRATCH)
    for i in range(X.shape[0]):
        full_step(
            X[i],
            U[i],
            par,
            ints,
            vals,
            dints,
            dvals,
            alpha0,
            bw,
            surf_ideal,
            eng_ideal,
            dt,
            n_sub,
            method,
            st,
        )


@njit(cache=True, nogil=True)
def long_step_batch(
    X,
    U,
    par,
    ints,
    vals,
    dints,
    dvals,
    alpha0,
    bw,
    six_dof,
    surf_ideal,
    eng_ideal,
    dt,
    n_sub,
    method,
):
    st = np.empty(STEP_SCRATCH)
    for i in range(X.shape[0]):
        long_step(
            X[i],
            U[i],
            par,
            ints,
            vals,
            dints,
            dvals,
            alpha0,
            bw,
            six_dof,
            surf_ideal,
            eng_ideal,
            dt,
            n_sub,
            method,
            st,
        )


@njit(cache=True, nogil=True)
def full_rhs_batch(X, U, par, ints, vals, alpha0, bw, surf_ideal, eng_ideal, XD):
    wk = np.empty(WORK_SIZE)
    for i in range(X.shape[0]):
        full_rhs(X[i], U[i], par, ints, vals, alpha0, bw, surf_ideal, eng_ideal, XD[i], wk)


@njit(cache=True, nogil=True)
def full_outputs_batch(X, U, par, ints, vals, alpha0, bw, surf_ideal, eng_ideal, OUT):
    wk = np.empty(WORK_SIZE)
    for i in range(X.shape[0]):
        full_outputs(X[i], U[i], par, ints, vals, alpha0, bw, surf_ideal, eng_ideal, OUT[i], wk)


@njit(cache=True, nogil=True)
def long_rhs_batch(X, U, par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal, XD):
    wk = np.empty(WORK_SIZE)
    for i in range(X.shape[0]):
        long_rhs(X[i], U[i], par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal, XD[i], wk)


@njit(cache=True, nogil=True)
def long_outputs_batch(X, U, par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal, OUT):
    wk = np.empty(WORK_SIZE)
    for i in range(X.shape[0]):
        long_outputs(
            X[i], U[i], par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal, OUT[i], wk
        )
