"""Wind, discrete gusts and Dryden turbulence for the compiled step (numba, float64).

The atmosphere moves; the aircraft's inertial state does not know it. The aerodynamics
see the velocity and body rates relative to the air, the kinematics (position, attitude,
momentum) the inertial ones:

    v_air = v_body - (R^T w_ned(h) + g_uvw),    omega_air = omega - g_pqr

where ``w_ned(h)`` is the steady wind (north, east, down; a linear shear with altitude
about a reference altitude) and ``g_uvw, g_pqr`` the gust velocity (discrete 1-cosine
gusts plus turbulence, body axes) and the gust rotation rates. That air-relative state
and the integrator that uses it (the still-air one with the wind as input, runaway catch
included) are in :mod:`gtm_gym.dynamics.kernels` (``full_step_wind``, ``long_step_wind``);
this module makes the gusts.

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

White noise comes from a counter-based generator (splitmix64 of key + counter; normals by
a ziggurat, :func:`normal`): the key is drawn per episode, the counter lives in the
per-aircraft state, so a state copy (or a pickle) continues the same gusts bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
from numba import int64, njit, uint64

# the layouts and the air-relative state live with the equations of motion, whose one
# integrator (kernels.full_step_wind / long_step_wind) reads them; re-exported here
from gtm_gym.dynamics.kernels import (  # noqa: F401
    MAX_GUSTS,
    WC,
    T,
    full_air_state,
    long_air_state,
)

_FT = 0.3048
_SQRT3 = math.sqrt(3.0)


# ------------------------------------------------------------------ generator
@njit(cache=True, nogil=True, inline="always")
def _splitmix(z):
    z = (z ^ (z >> uint64(30))) * uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> uint64(27))) * uint64(0x94D049BB133111EB)
    return z ^ (z >> uint64(31))


@njit(cache=True, nogil=True, inline="always")
def _bits(key, ctr):
    """64 random bits from (key, counter)."""
    # via int64: x86 converts float64 <-> int64 in one instruction, uint64 in several
    z = uint64(int64(key)) * uint64(0x9E3779B97F4A7C15) + uint64(int64(ctr)) * uint64(
        0xD1B54A32D192ED03
    )
    return _splitmix(z + uint64(0x632BE59BD9B4E019))


@njit(cache=True, nogil=True)
def uniform(key, ctr):
    """A uniform number in (0, 1] from (key, counter), 53 bits."""
    return (float(_bits(key, ctr) >> uint64(11)) + 1.0) * (1.0 / 9007199254740992.0)


# Ziggurat of Marsaglia and Tsang (2000), 256 layers of equal area v under
# f(x) = exp(-x^2 / 2): layer i >= 1 is [0, x_i] x [f(x_i), f(x_i+1)], layer 0 the strip
# [0, r] x [0, f(r)] plus the tail beyond r (width x_0 = v / f(r)). One 64-bit draw picks
# the layer (low 8 bits), the sign (bit 8) and the abscissa (top 53 bits); 98.5 % of the
# draws are accepted at once (1.02 draws per normal). Box-Muller, before, cost a log, a
# sqrt, a sin and a cos per pair (nine pairs per env-step with turbulence and noise on).
_ZIG_R = 3.6541528853610088
_ZIG_V = 0.004928673233974658  # the layer area, r f(r) + sqrt(pi/2) erfc(r / sqrt(2))


def _ziggurat_tables() -> tuple[np.ndarray, np.ndarray]:
    # scalar libm calls and the layer area as a literal: numpy's vectorised exp and libm's
    # erfc may differ in the last bit between CPUs and libraries, and the tables fix every
    # drawn number
    r, v = _ZIG_R, _ZIG_V
    x = np.zeros(257)
    x[0], x[1] = v / math.exp(-0.5 * r * r), r
    for i in range(1, 255):
        x[i + 1] = math.sqrt(-2.0 * math.log(v / x[i] + math.exp(-0.5 * x[i] * x[i])))
    x[256] = 0.0  # the top layer's inner edge (the recursion gives 0 up to rounding)
    f = np.array([math.exp(-0.5 * xi * xi) for xi in x])
    f[0] = 0.0  # the base strip reaches down to 0 (never read: layer 0 has no wedge)
    return x, f


_ZIG_X, _ZIG_F = _ziggurat_tables()


@njit(cache=True, nogil=True, inline="always")
def normal(state, k_key, k_ctr):
    """A standard normal from the generator (key ``state[k_key]``, counter
    ``state[k_ctr]``, advanced by the draws used: one, 98.5 % of the time)."""
    # the accepted first draw inline (no call: 18 normals per env-step with turbulence and
    # noise on), the rest of the ziggurat's loop in a call
    key, ctr = state[k_key], state[k_ctr]
    z, i, x = _layer_draw(key, ctr)
    if x < _ZIG_X[i + 1]:  # inside the layer's rectangle under the curve
        state[k_ctr] = ctr + 1.0
        return _signed(x, z)
    return _normal_rejected(state, k_ctr, key, ctr + 1.0, z, i, x)


@njit(cache=True, nogil=True, inline="always")
def _layer_draw(key, ctr):
    """One 64-bit draw ``z`` and what it picks: the layer ``i`` (low 8 bits) and the
    abscissa ``x`` in [0, x_i) (top 53 bits)."""
    z = _bits(key, ctr)
    i = int(z & uint64(0xFF))
    return z, i, float(int64(z >> uint64(11))) * (1.0 / 9007199254740992.0) * _ZIG_X[i]


@njit(cache=True, nogil=True, inline="always")
def _signed(x, z):
    """``x`` with the sign of bit 8 of ``z``, without a branch (it would be mispredicted
    half the time)."""
    return x * (1.0 - float(int64((z >> uint64(7)) & uint64(2))))


@njit(cache=True, nogil=True)
def _normal_rejected(state, k_ctr, key, ctr, z, i, x):
    """:func:`normal` after a draw ``z`` (layer ``i``, abscissa ``x``) outside its layer's
    rectangle, ``ctr`` the counter after it: the tail or the wedge test, and new draws
    until one is accepted."""
    while True:
        if i == 0:  # the tail beyond r (Marsaglia 1964)
            while True:
                a = -math.log(uniform(key, ctr)) / _ZIG_R
                b = -math.log(uniform(key, ctr + 1.0))
                ctr += 2.0
                if b + b > a * a:
                    break
            x = _ZIG_R + a
            break
        y = _ZIG_F[i] + uniform(key, ctr) * (_ZIG_F[i + 1] - _ZIG_F[i])
        ctr += 1.0
        if y < math.exp(-0.5 * x * x):  # under the curve in the layer's wedge
            break
        z, i, x = _layer_draw(key, ctr)
        ctr += 1.0
        if x < _ZIG_X[i + 1]:
            break
    state[k_ctr] = ctr
    return _signed(x, z)


@njit(cache=True, nogil=True, inline="always")
def normal_pair(state, k_key, k_ctr):
    """Two independent standard normals (:func:`normal`)."""
    n1 = normal(state, k_key, k_ctr)
    return n1, normal(state, k_key, k_ctr)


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
    return _ou_a(x, math.exp(-d), d, n)


@njit(cache=True, nogil=True, inline="always")
def _ou_a(x, a, d, n):
    """:func:`_ou` with its pole a = exp(-d) given."""
    return _ou_ae(x, a, math.expm1(-2.0 * d), n)


@njit(cache=True, nogil=True, inline="always")
def _ou_ae(x, a, em, n):
    """:func:`_ou` with its pole a = exp(-d) and em = expm1(-2 d) given."""
    return a * x + math.sqrt(-em) * n


@njit(cache=True, nogil=True, inline="always")
def _cascade_coefficients(d):
    """The pole e = exp(-d), expm1(-2d) and the Cholesky factor (l11, l21, l22) of the
    noise covariance of the exact step of x1' = -x1 + n, x2' = x1 - x2 (unit white noise)
    over d (:func:`_cascade_with`)."""
    e = math.exp(-d)
    em = math.expm1(-2.0 * d)  # e^-2d - 1, accurate for small d
    q11 = -0.5 * em
    q12 = 0.25 * (-em - 2.0 * d * (1.0 + em))
    q22 = 0.25 * (-em - (2.0 * d + 2.0 * d * d) * (1.0 + em))
    l11 = math.sqrt(q11)
    l21 = q12 / l11 if l11 > 0.0 else 0.0
    l22 = math.sqrt(max(q22 - l21 * l21, 0.0))
    return e, em, l11, l21, l22


@njit(cache=True, nogil=True, inline="always")
def _cascade_with(x1, x2, d, c, n1, n2):
    """The exact step of the cascade over d, its :func:`_cascade_coefficients` ``c`` given."""
    e, _, l11, l21, l22 = c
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
    # above 2000 ft the three scales are one (MIL-HDBK-1797): the filters of equal
    # d = ds / L share their exp, expm1 and covariance factor (the same numbers)
    du, dv, dw = ds / t[T.LU], ds / t[T.LV], ds / t[T.LW]
    cv = _cascade_coefficients(dv)
    cw = cv if dw == dv else _cascade_coefficients(dw)
    n1, n2 = normal_pair(t, T.KEY, T.CTR)
    if du == dv:  # the cascade's exp(-du) and expm1(-2 du)
        t[T.XU] = _ou_ae(t[T.XU], cv[0], cv[1], n1)
    else:
        t[T.XU] = _ou(t[T.XU], du, n1)
    # the p filter and the q_g pole share length 4b/pi: one exp for both
    # (exp(-ds pi / 4b) below is bit for bit exp(-dp): negation is exact)
    dp = ds * math.pi / (4.0 * span)
    aq = math.exp(-dp)
    t[T.XP] = _ou_a(t[T.XP], aq, dp, n2)
    n1, n2 = normal_pair(t, T.KEY, T.CTR)
    t[T.XV1], t[T.XV2] = _cascade_with(t[T.XV1], t[T.XV2], dv, cv, n1, n2)
    n1, n2 = normal_pair(t, T.KEY, T.CTR)
    t[T.XW1], t[T.XW2] = _cascade_with(t[T.XW1], t[T.XW2], dw, cw, n1, n2)
    wg = t[T.SW] * (_SQRT3 * t[T.XW1] + (1.0 - _SQRT3) * t[T.XW2])
    vg = t[T.SV] * (_SQRT3 * t[T.XV1] + (1.0 - _SQRT3) * t[T.XV2])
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
