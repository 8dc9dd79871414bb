"""Wind, discrete gusts and Dryden turbulence for the compiled step (numba, float64).

The atmosphere moves; the aircraft's inertial state does not know it. The aerodynamics
see the velocity and body rates relative to the air, the kinematics (position, attitude,
momentum) the inertial ones:

    v_air = v_body - (R^T w_ned(h) + g_uvw),    omega_air = omega - g_pqr

where ``w_ned(h)`` is the steady wind (north, east, down; a linear shear with altitude
about a reference altitude) and ``g_uvw, g_pqr`` the gust velocity (discrete 1-cosine
gusts plus turbulence, body axes) and the gust rotation rates.

Turbulence: the Dryden forms of MIL-F-8785C / MIL-HDBK-1797 as a frozen field in space
(Taylor's hypothesis: the aircraft flies ``ds = V_air dt`` through it each update), so the
filters have constant coefficients per unit distance and the discretisation is exact for
any step, any airspeed:

- u: H(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + L_u s / V), a first-order Gauss-Markov
  process, updated with x' = a x + sqrt(1 - a^2) n, a = exp(-ds / L_u);
- v, w: H(s) = sigma sqrt(L / (pi V)) (1 + sqrt(3) L s / V) / (1 + L s / V)^2, realised as
  the cascade x1' = -x1 + n, x2' = x1 - x2 (in distance / L) with output
  sqrt(3) x1 + (1 - sqrt(3)) x2 (unit variance), advanced with its exact transition
  exp(A d) and the Cholesky factor of its exact noise covariance (closed forms below);
- p: H(s) = sigma_w sqrt(0.8 / V) (pi / 4b)^(1/6) / (L_w^(1/3) (1 + 4b s / (pi V))): a
  first-order process with length 4b/pi and (V-independent) standard deviation
  sigma_p = sigma_w sqrt(0.8 pi^2 / (8 b)) (pi / 4b)^(1/6) / L_w^(1/3);
- q, r: q_g = -(dw_g/dx) / (1 + 4b/pi d/dx), r_g = +(dv_g/dx) / (1 + 3b/pi d/dx) (Etkin's
  equivalent rotation of the air: the relative rates are omega - omega_g), the gradients
  taken as finite differences of the w_g, v_g samples along the path (exact pole, held
  input: not an exact discretisation, these two are small next to the aircraft's rates).

White noise comes from a counter-based generator (splitmix64 of key + counter): the key
is drawn per episode, the counter lives in the per-aircraft state, so a state copy (or a
pickle) continues the same gusts bit for bit.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np
from numba import njit, uint64

from gtm_gym.dynamics.frames import dcm_terms
from gtm_gym.dynamics.kernels import (
    _GAMMA_ROS2,
    FC,
    FS,
    LC,
    LS,
    MAX_DEPTH,
    REFINE,
    RK4,
    STOPPED,
    X0_AIR,
    _all_finite,
    _clip,
    _engine_rates,
    _inv3,
    _normalise_quaternion,
    _refined_done,
    _rk4_stage_input,
    _sane_full,
    _sane_long,
    _solve_w,
    _solve_w_long,
    _surface_rate,
    full_forces,
    full_motion,
    full_rate_jacobian,
    long_forces,
    long_pitch_jacobian,
)
from gtm_gym.dynamics.parameters import P

_FT = 0.3048
MAX_GUSTS = 4
_SQRT3 = math.sqrt(3.0)


class WC(IntEnum):
    """Wind constants (the same for every aircraft of an env)."""

    WN, WE, WD = 0, 1, 2  # steady wind at the reference altitude, NED, m/s (the air's motion)
    SHN, SHE = 3, 4  # d(WN)/dh, d(WE)/dh, 1/s
    N_GUSTS = 5
    GUST0 = 6  # MAX_GUSTS x (start_s, length_m, u_mps, v_mps, w_mps)
    N = 6 + 5 * MAX_GUSTS


class T(IntEnum):
    """Per-aircraft atmosphere state (part of the env's per-aircraft buffer)."""

    KEY, CTR = 0, 1  # generator key (an integer < 2**52) and counter (exact in float64)
    H_REF, DIST = 2, 3  # shear reference altitude (m); distance flown through the air (m)
    SU, SV, SW, LU, LV, LW, SP = 4, 5, 6, 7, 8, 9, 10  # turbulence intensities, scales
    XU, XV1, XV2, XW1, XW2, XP, XQ, XR = 11, 12, 13, 14, 15, 16, 17, 18  # filter states
    WPREV, VPREV = 19, 20  # the last w_g, v_g samples (for the gust gradients)
    G0 = 21  # 6: gust (u, v, w, p, q, r) at the start of the agent step
    G1 = 27  # 6: at its end (linear in between)
    GON = 33  # MAX_GUSTS: distance at each discrete gust's onset (-1: not started)
    N = 33 + MAX_GUSTS


# ------------------------------------------------------------------ generator
@njit(cache=True, nogil=True, inline="always")
def _splitmix(z):
    z = (z ^ (z >> uint64(30))) * uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> uint64(27))) * uint64(0x94D049BB133111EB)
    return z ^ (z >> uint64(31))


@njit(cache=True, nogil=True)
def uniform(key, ctr):
    """A uniform number in (0, 1] from (key, counter), 53 bits."""
    z = uint64(key) * uint64(0x9E3779B97F4A7C15) + uint64(ctr) * uint64(0xD1B54A32D192ED03)
    z = _splitmix(z + uint64(0x632BE59BD9B4E019))
    return (float(z >> uint64(11)) + 1.0) * (1.0 / 9007199254740992.0)


@njit(cache=True, nogil=True)
def normal_pair(state, k_key, k_ctr):
    """Two independent standard normals (Box-Muller); advances the counter by 2."""
    key, ctr = state[k_key], state[k_ctr]
    u1 = uniform(key, ctr)
    u2 = uniform(key, ctr + 1.0)
    state[k_ctr] = ctr + 2.0
    r = math.sqrt(-2.0 * math.log(u1))
    a = 2.0 * math.pi * u2
    return r * math.cos(a), r * math.sin(a)


# ------------------------------------------------------------------ Dryden
def dryden_scales(altitude_m: float, sigma_w20_mps: float) -> tuple[float, ...]:
    """(sigma_u, sigma_v, sigma_w, L_u, L_v, L_w) of MIL-F-8785C / MIL-HDBK-1797 at an
    altitude, SI units: the low-altitude forms below 1000 ft (from the wind speed at 20 ft,
    ``sigma_w20_mps``), 1750 ft scales and the medium/high-altitude intensity above 2000 ft,
    linear in between (as the handbook's figure). Altitudes below 10 ft use 10 ft."""
    h = max(altitude_m / _FT, 10.0)

    def low(hf: float) -> tuple[float, ...]:
        k = 0.177 + 0.000823 * hf
        sw = 0.1 * sigma_w20_mps
        su = sw / k**0.4
        lu = hf / k**1.2
        return su, su, sw, lu * _FT, lu * _FT, hf * _FT

    # medium/high altitude: sigma from the probability-of-exceedance table near 2000 ft,
    # here taken equal to the low-altitude sigma at 1000 ft (MIL-HDBK-1797 fig. 266 joins them)
    high = (*(low(1000.0)[:3]), 1750.0 * _FT, 1750.0 * _FT, 1750.0 * _FT)
    if h <= 1000.0:
        return low(h)
    if h >= 2000.0:
        return high
    w = (h - 1000.0) / 1000.0
    lo = low(1000.0)
    return tuple((1.0 - w) * a + w * b for a, b in zip(lo, high, strict=True))


def sigma_p(sigma_w: float, length_w_m: float, span_m: float) -> float:
    """Standard deviation (rad/s) of the Dryden roll-gust p_g (see the module docstring)."""
    if sigma_w == 0.0:
        return 0.0
    return (
        sigma_w
        * math.sqrt(0.8 * math.pi**2 / (8.0 * span_m))
        * (math.pi / (4.0 * span_m)) ** (1.0 / 6.0)
        / length_w_m ** (1.0 / 3.0)
    )


@njit(cache=True, nogil=True, inline="always")
def _ou(x, d, n):
    """Exact step of the unit-variance first-order process over d = distance / length."""
    a = math.exp(-d)
    return a * x + math.sqrt(-math.expm1(-2.0 * d)) * n


@njit(cache=True, nogil=True, inline="always")
def _cascade(x1, x2, d, n1, n2):
    """Exact step of x1' = -x1 + n, x2' = x1 - x2 (unit white noise) over d."""
    e = math.exp(-d)
    em = math.expm1(-2.0 * d)  # e^-2d - 1, accurate for small d
    q11 = -0.5 * em
    q12 = 0.25 * (-em - 2.0 * d * (1.0 + em))
    q22 = 0.25 * (-em - (2.0 * d + 2.0 * d * d) * (1.0 + em))
    l11 = math.sqrt(q11)
    l21 = q12 / l11 if l11 > 0.0 else 0.0
    l22 = math.sqrt(max(q22 - l21 * l21, 0.0))
    return e * x1 + l11 * n1, e * (d * x1 + x2) + l21 * n1 + l22 * n2


@njit(cache=True, nogil=True)
def turbulence_start(t, span):
    """Draw the filter states from their stationary distribution and set the gust samples."""
    t[T.XU], t[T.XP] = normal_pair(t, T.KEY, T.CTR)
    n1, n2 = normal_pair(t, T.KEY, T.CTR)
    # stationary covariance of the cascade: [[1/2, 1/4], [1/4, 1/4]]
    t[T.XV1] = math.sqrt(0.5) * n1
    t[T.XV2] = math.sqrt(0.125) * n1 + math.sqrt(0.125) * n2
    n1, n2 = normal_pair(t, T.KEY, T.CTR)
    t[T.XW1] = math.sqrt(0.5) * n1
    t[T.XW2] = math.sqrt(0.125) * n1 + math.sqrt(0.125) * n2
    t[T.XQ] = 0.0
    t[T.XR] = 0.0
    t[T.WPREV] = t[T.SW] * (_SQRT3 * t[T.XW1] + (1.0 - _SQRT3) * t[T.XW2])
    t[T.VPREV] = t[T.SV] * (_SQRT3 * t[T.XV1] + (1.0 - _SQRT3) * t[T.XV2])
    _turbulence_sample(t, t[T.WPREV], t[T.VPREV])


@njit(cache=True, nogil=True, inline="always")
def _turbulence_sample(t, wg, vg):
    g1 = T.G1
    t[g1] = t[T.SU] * t[T.XU]
    t[g1 + 1] = vg
    t[g1 + 2] = wg
    t[g1 + 3] = t[T.SP] * t[T.XP]
    t[g1 + 4] = t[T.XQ]
    t[g1 + 5] = t[T.XR]


@njit(cache=True, nogil=True)
def turbulence_advance(t, ds, span):
    """Fly ``ds`` metres through the turbulence field: new samples into G1 (velocities and
    rates, body axes). Six normals per call."""
    if ds <= 1e-9:  # (nearly) still: the field does not move past the aircraft
        _turbulence_sample(t, t[T.WPREV], t[T.VPREV])
        return
    n1, n2 = normal_pair(t, T.KEY, T.CTR)
    t[T.XU] = _ou(t[T.XU], ds / t[T.LU], n1)
    t[T.XP] = _ou(t[T.XP], ds * math.pi / (4.0 * span), n2)
    n1, n2 = normal_pair(t, T.KEY, T.CTR)
    t[T.XV1], t[T.XV2] = _cascade(t[T.XV1], t[T.XV2], ds / t[T.LV], n1, n2)
    n1, n2 = normal_pair(t, T.KEY, T.CTR)
    t[T.XW1], t[T.XW2] = _cascade(t[T.XW1], t[T.XW2], ds / t[T.LW], n1, n2)
    wg = t[T.SW] * (_SQRT3 * t[T.XW1] + (1.0 - _SQRT3) * t[T.XW2])
    vg = t[T.SV] * (_SQRT3 * t[T.XV1] + (1.0 - _SQRT3) * t[T.XV2])
    aq = math.exp(-ds * math.pi / (4.0 * span))
    ar = math.exp(-ds * math.pi / (3.0 * span))
    t[T.XQ] = aq * t[T.XQ] - (1.0 - aq) * (wg - t[T.WPREV]) / ds
    t[T.XR] = ar * t[T.XR] + (1.0 - ar) * (vg - t[T.VPREV]) / ds
    t[T.WPREV] = wg
    t[T.VPREV] = vg
    _turbulence_sample(t, wg, vg)


@njit(cache=True, nogil=True)
def gusts_advance(t, wc, ds, time_end, turbulent, span):
    """Advance the gust knots one agent step: G0 <- G1, then G1 = turbulence (if on) plus
    the discrete 1-cosine gusts at the distance flown by ``time_end``."""
    for k in range(6):
        t[T.G0 + k] = t[T.G1 + k]
    if turbulent:
        turbulence_advance(t, ds, span)
    else:
        for k in range(6):
            t[T.G1 + k] = 0.0
    t[T.DIST] += ds
    discrete_gusts(t, wc, time_end)


@njit(cache=True, nogil=True)
def discrete_gusts(t, wc, time_s):
    """Add the discrete gusts to G1: v = A (1 - cos(2 pi x / length)) / 2 for 0 <= x <= length,
    x the distance flown through the air since the gust's start time (MIL-F-8785C 3.7.4)."""
    for k in range(int(wc[WC.N_GUSTS])):
        o = WC.GUST0 + 5 * k
        if t[T.GON + k] < 0.0:
            if time_s < wc[o] - 1e-9:
                continue
            t[T.GON + k] = t[T.DIST]
        x = t[T.DIST] - t[T.GON + k]
        length = wc[o + 1]
        if x <= length:
            f = 0.5 * (1.0 - math.cos(2.0 * math.pi * x / length))
            t[T.G1] += f * wc[o + 2]
            t[T.G1 + 1] += f * wc[o + 3]
            t[T.G1 + 2] += f * wc[o + 4]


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
def full_rhs_air(x, u, par, ints, vals, alpha0, bw, surf_ideal, eng_ideal, wc, t, f, xdot,
                 wk, xa):  # fmt: skip
    """:func:`~gtm_gym.dynamics.kernels.full_rhs` in moving air (``xa`` scratch)."""
    full_air_state(x, wc, t, f, xa)
    FX, FY, FZ, L, M, N, T_, V, alpha, beta, xi, eta, zeta = full_forces(
        xa, u, par, ints, vals, alpha0, bw, surf_ideal, eng_ideal, wk
    )
    full_motion(x, u, par, surf_ideal, eng_ideal, FX, FY, FZ, L, M, N, T_, xdot)


@njit(cache=True, nogil=True)
def full_step_air(x, u, par, ints, vals, dints, dvals, alpha0, bw, surf_ideal, eng_ideal,
                  dt, n_sub, method, st, wc, t, j0, j1):  # fmt: skip
    """:func:`~gtm_gym.dynamics.kernels.full_step` in moving air; the gust goes linearly
    from G0 to G1 over the ``n_sub`` substeps (held within each, at its middle).

    Runs substeps ``j0`` to ``j1 - 1`` of the ``n_sub`` (all of them: 0, n_sub), so that a
    step can be redone one substep at a time, bit for bit. A runaway substep is rejected
    and refined as in :func:`~gtm_gym.dynamics.kernels.full_step` (same return value)."""
    n = FS.N
    k1 = st[0:n]
    k2 = st[n : 2 * n]
    k4 = st[3 * n : 4 * n]
    k3 = st[2 * n : 3 * n]
    y = st[4 * n : 5 * n]
    xa = st[5 * n : 6 * n]
    jac = st[6 * n : 6 * n + 9]
    wmat = st[6 * n + 9 : 6 * n + 18]
    jv = st[6 * n + 18 : 6 * n + 27]
    wk = st[6 * n + 27 :]
    x0 = st[X0_AIR : X0_AIR + n]
    if surf_ideal:
        x[FS.XI] = _clip(u[FC.XI], par[P.XI_MIN], par[P.XI_MAX])
        x[FS.ETA] = _clip(u[FC.ETA], par[P.ETA_MIN], par[P.ETA_MAX])
        x[FS.ZETA] = _clip(u[FC.ZETA], par[P.ZETA_MIN], par[P.ZETA_MAX])
    if eng_ideal:
        x[FS.ENG1] = _clip(u[FC.THRUST], par[P.T_IDLE], par[P.T_MAX]) / par[P.ENG_A0]
        x[FS.ENG2] = 0.0
    h = dt
    j = j0
    depth = 0  # refinement level (see kernels.full_step)
    left = 0
    while j < j1:
        for i in range(n):
            x0[i] = x[i]
        f = (j + 0.5) / n_sub
        gh = _GAMMA_ROS2 * h
        if method == RK4:
            for stage in range(4):
                _rk4_stage_input(x, st, stage, n, h, y)
                full_rhs_air(y, u, par, ints, vals, alpha0, bw, surf_ideal, eng_ideal, wc, t,
                             f, st[stage * n : (stage + 1) * n], wk, xa)  # fmt: skip
            for i in range(n):
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        else:
            full_rhs_air(x, u, par, ints, vals, alpha0, bw, surf_ideal, eng_ideal, wc, t, f,
                         k1, wk, xa)  # fmt: skip
            # the aero part of the Jacobian at the air-relative state (W-method: any
            # approximation keeps the order)
            full_rate_jacobian(xa, par, dints, dvals, alpha0, bw, jac, jv, wk)
            for i in range(9):
                jac[i] = -gh * jac[i]
            jac[0] += 1.0
            jac[4] += 1.0
            jac[8] += 1.0
            _inv3(jac, wmat)
            _solve_w(x, wmat, jv, gh, k1)
            for i in range(n):
                y[i] = x[i] + h * k1[i]
            full_rhs_air(y, u, par, ints, vals, alpha0, bw, surf_ideal, eng_ideal, wc, t, f,
                         k2, wk, xa)  # fmt: skip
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
            j += 1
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


# ------------------------------------------------------------------ longitudinal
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
def long_rhs_air(x, u, par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal, wc, t, f,
                 xdot, wk, xa):  # fmt: skip
    """Eqs. 102-105 in moving air: lift and drag act across and along the air-relative
    velocity, resolved on the inertial flight path (d = gamma_air - gamma)."""
    long_air_state(x, wc, t, f, xa)
    lift, drag, M, T_, alpha, eta, qhat, CZ = long_forces(
        xa, u, par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal, wk
    )
    m, g = par[P.M], par[P.G]
    V, gam = x[LS.V], x[LS.GAMMA]
    d = xa[LS.GAMMA] - gam
    cd, sd = math.cos(d), math.sin(d)
    a_i = x[LS.THETA] - gam  # thrust along the body x axis
    xdot[LS.V] = (T_ * math.cos(a_i) - drag * cd - lift * sd - m * g * math.sin(gam)) / m
    xdot[LS.GAMMA] = (T_ * math.sin(a_i) - drag * sd + lift * cd - m * g * math.cos(gam)) / (m * V)
    xdot[LS.Q] = M / par[P.J + 4]
    xdot[LS.THETA] = x[LS.Q]
    xdot[LS.ALT] = V * math.sin(gam)
    xdot[LS.X] = V * math.cos(gam)
    if surf_ideal:
        xdot[LS.ETA] = 0.0
    else:
        xdot[LS.ETA] = _surface_rate(
            u[LC.ETA], x[LS.ETA], par[P.ETA_MIN], par[P.ETA_MAX], par[P.SERVO_W],
            par[P.SERVO_RATE],
        )  # fmt: skip
    if eng_ideal:
        xdot[LS.ENG1] = 0.0
        xdot[LS.ENG2] = 0.0
    else:
        xdot[LS.ENG1], xdot[LS.ENG2] = _engine_rates(u[LC.THRUST], x[LS.ENG1], x[LS.ENG2], par)


@njit(cache=True, nogil=True)
def long_step_air(x, u, par, ints, vals, dints, dvals, alpha0, bw, six_dof, surf_ideal,
                  eng_ideal, dt, n_sub, method, st, wc, t, j0, j1):  # fmt: skip
    """:func:`~gtm_gym.dynamics.kernels.long_step` in moving air (see :func:`full_step_air`)."""
    n = LS.N
    k1 = st[0:n]
    k2 = st[n : 2 * n]
    k3 = st[2 * n : 3 * n]
    k4 = st[3 * n : 4 * n]
    y = st[4 * n : 5 * n]
    xa = st[5 * n : 6 * n]
    jq = st[6 * n : 6 * n + 4]
    wk = st[6 * n + 27 :]
    x0 = st[X0_AIR : X0_AIR + n]
    if surf_ideal:
        x[LS.ETA] = _clip(u[LC.ETA], par[P.ETA_MIN], par[P.ETA_MAX])
    if eng_ideal:
        x[LS.ENG1] = _clip(u[LC.THRUST], par[P.T_IDLE], par[P.T_MAX]) / par[P.ENG_A0]
        x[LS.ENG2] = 0.0
    h = dt
    j = j0
    depth = 0
    left = 0
    while j < j1:  # runaway substeps rejected and refined as in full_step_air
        for i in range(n):
            x0[i] = x[i]
        f = (j + 0.5) / n_sub
        gh = _GAMMA_ROS2 * h
        if method == RK4:
            for stage in range(4):
                _rk4_stage_input(x, st, stage, n, h, y)
                long_rhs_air(y, u, par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal,
                             wc, t, f, st[stage * n : (stage + 1) * n], wk, xa)  # fmt: skip
            for i in range(n):
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        else:
            long_rhs_air(x, u, par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal, wc,
                         t, f, k1, wk, xa)  # fmt: skip
            long_pitch_jacobian(xa, par, dints, dvals, alpha0, bw, six_dof, jq, wk)
            w = 1.0 / (1.0 - gh * jq[2])
            _solve_w_long(jq, w, gh, k1)
            for i in range(n):
                y[i] = x[i] + h * k1[i]
            long_rhs_air(y, u, par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal, wc,
                         t, f, k2, wk, xa)  # fmt: skip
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
            j += 1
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
def turbulence_series(t, ds, n, span):
    """``n`` turbulence samples (u, v, w, p, q, r) every ``ds`` metres from state ``t`` (for
    statistics and plots; the step uses :func:`turbulence_advance` directly)."""
    out = np.empty((n, 6))
    for k in range(n):
        turbulence_advance(t, ds, span)
        for j in range(6):
            out[k, j] = t[T.G1 + j]
    return out
