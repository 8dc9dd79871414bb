"""Compiled per-episode writes of the perturbation rows, batched over the aircraft that reset.

:class:`gtm_gym.envs.perturbation.EpisodeDraws` draws the random numbers of each resetting
aircraft from its own generator (numpy, in the order of the draws before this module) and
hands them here in one call per reset round:

* :func:`write_draws`: the drawn parameter values, the aircraft's parameter array
  (:class:`~gtm_gym.dynamics.parameters.P`, all but the inverse inertia, which numpy
  inverts for all rows at once), its scaled aero tables and the success speed;
* :func:`write_starts`: per initial state, the steady wind added to the body velocity
  (6-DoF), the atmosphere and perturbation row (:class:`~gtm_gym.envs.core.PT`) and the
  turbulence intensities and scales at the start altitude.

Every number is the same IEEE operation, in the same order, as the Python reference it
replaces (:func:`~gtm_gym.envs.perturbation.apply_parameters`,
:class:`~gtm_gym.envs.perturbation.TableScaler`,
:func:`~gtm_gym.envs.perturbation.turbulence_values`,
:func:`~gtm_gym.envs.perturbation.stall_factor`, the 6-DoF wind of the env's reset), so
trajectories are bit-identical (``tests/test_perturbation_kernels.py`` compares them, the
golden fingerprints pin the whole).

Per-row layout ``I`` of the episode record (``info["perturbation"]`` is built from it):
model index, generator key, success speed, then the drawn parameter values, the seven
turbulence values (:data:`~gtm_gym.envs.perturbation.TURBULENCE_KEYS` and sigma_p), the
sensor biases.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np
from numba import njit

from gtm_gym.dynamics.atmosphere import MAX_GUSTS, T
from gtm_gym.dynamics.frames import dcm_terms
from gtm_gym.dynamics.kernels import FS
from gtm_gym.dynamics.parameters import P
from gtm_gym.envs.core import N_NOISE, PT

_FT = 0.3048
_HIGH_L = 1750.0 * _FT  # the medium/high-altitude Dryden scale (m), as atmosphere.dryden_scales


class I(IntEnum):  # noqa: E742  (the project's slot-enum naming)
    """Head of a per-row episode record; then the drawn values (``n_params``), the
    turbulence values (``N_TURB``) and the biases (``N_NOISE``)."""

    MODEL, KEY, SPEED_MIN = 0, 1, 2
    PARAMS = 3


# raw PCG64 output -> rng.random()'s number (top 53 bits times 2**-53) and
# rng.integers(0, 2**52)'s (top 52 bits)
_SHIFT_U, _SHIFT_KEY = np.uint64(11), np.uint64(12)
_TWO_M53 = 1.0 / 9007199254740992.0

N_TURB = 7  # sigma_u, sigma_v, sigma_w, L_u, L_v, L_w (SI), sigma_p (rad/s)

# parameter slots of ``pcol`` (the drawn-value column of each, or -1)
(
    C_MASS,
    C_RHO,
    C_CGX,
    C_CGZ,
    C_IX,
    C_IY,
    C_IZ,
    C_SERVO_W,
    C_SERVO_RATE,
    C_LAG,
    C_THRUST,
    C_STATIC_Z,
) = range(12)
N_PCOL = 12


@njit(cache=True, nogil=True, inline="always")
def _get(v, c, default):
    return v[c] if c >= 0 else default


@njit(cache=True, nogil=True, inline="always")
def _apply_parameters(p, v, pcol):
    """:func:`gtm_gym.envs.perturbation.apply_parameters` on row ``p`` (the nominal
    values), operation for operation, inverse inertia excepted; returns
    :func:`~gtm_gym.envs.perturbation.stall_factor`."""
    p[P.M] *= _get(v, pcol[C_MASS], 1.0)
    p[P.RHO] *= _get(v, pcol[C_RHO], 1.0)
    p[P.DCG] += _get(v, pcol[C_CGX], 0.0)
    p[P.DCG + 2] += _get(v, pcol[C_CGZ], 0.0)
    k0 = math.sqrt(_get(v, pcol[C_IX], 1.0))
    k1 = math.sqrt(_get(v, pcol[C_IY], 1.0))
    k2 = math.sqrt(_get(v, pcol[C_IZ], 1.0))
    for a in range(3):
        ka = k0 if a == 0 else (k1 if a == 1 else k2)
        for c in range(3):
            kc = k0 if c == 0 else (k1 if c == 1 else k2)
            p[P.J + 3 * a + c] = p[P.J + 3 * a + c] * (ka * kc)
    p[P.SERVO_W] *= _get(v, pcol[C_SERVO_W], 1.0)
    p[P.SERVO_RATE] *= _get(v, pcol[C_SERVO_RATE], 1.0)
    lag = _get(v, pcol[C_LAG], 1.0)
    p[P.ENG_A1] /= lag
    p[P.ENG_B1] /= lag
    p[P.ENG_A0] /= lag * lag
    p[P.ENG_B0] /= lag * lag
    p[P.T_MAX] *= _get(v, pcol[C_THRUST], 1.0)
    return math.sqrt(
        _get(v, pcol[C_MASS], 1.0) / (_get(v, pcol[C_RHO], 1.0) * _get(v, pcol[C_STATIC_Z], 1.0))
    )


@njit(cache=True, nogil=True, inline="always")
def _scale_tables(
    t, m, v, vals_m, nvals_m, dvals_m, ndvals_m, ncols_m, ndcols_m, cls_m, tcol_m, dcol_m, vmax, fac
):
    """:meth:`gtm_gym.envs.perturbation.TableScaler.write` of model ``m`` into row ``t``:
    each entry times the drawn factor of its monomial's class and its column."""
    nc = ncols_m[m]
    for c in range(3):
        for col in range(nc):
            j = tcol_m[m, c, col]
            fac[c, col] = v[j] if j >= 0 else 1.0
    q = 0
    for mono in range(nvals_m[m] // nc):
        c = cls_m[m, mono]
        for col in range(nc):
            t[q] = vals_m[m, q] * fac[c, col]
            q += 1
    nd = ndcols_m[m]
    for col in range(nd):
        j = dcol_m[m, col]
        fac[0, col] = v[j] if j >= 0 else 1.0
    q = 0
    for _ in range(ndvals_m[m] // nd):
        for col in range(nd):
            t[vmax + q] = dvals_m[m, q] * fac[0, col]
            q += 1


@njit(cache=True, nogil=True)
def write_draws(
    rows,
    model,
    raw,
    z,
    low,
    span,
    pcol,
    par_nom,
    speed_nom,
    vals_m,
    nvals_m,
    dvals_m,
    ndvals_m,
    ncols_m,
    ndcols_m,
    cls_m,
    tcol_m,
    dcol_m,
    vmax,
    per_table,
    sensor,
    bias_sd,
    rec,
    PAR,
    TAB,
    J,
):
    """One episode's draws for aircraft ``rows[k]`` (k-th row of ``model``, ``raw``, ``z``).

    ``raw``: PCG64 raw outputs (uint64), one per drawn parameter (in ``low``/``span``
    order) then the generator key's; ``z``: the standard normals of the sensor biases.
    Each uniform is ``rng.random()``'s number of its raw output (the top 53 bits times
    2**-53), the key ``rng.integers(0, 2**52)``'s (the top 52 bits: numpy's bounded draw
    of range 2**52 never rejects; ``tests/test_perturbation_kernels.py``). Writes the values, the
    model, the key, the success speed and the biases into ``rec`` (layout :class:`I`), the
    parameter array into ``PAR`` (inverse inertia excepted: the caller inverts ``J``, as
    numpy does; its rows are also written into ``J``, k-th row for ``rows[k]``) and, with
    ``per_table``, the scaled aero tables into ``TAB``.
    """
    n_par = low.shape[0]
    b0 = I.PARAMS + n_par + N_TURB
    fac = np.empty((3, max(tcol_m.shape[2], dcol_m.shape[1])))
    for k in range(rows.shape[0]):
        i = rows[k]
        m = model[k]
        r = rec[i]
        r[I.MODEL] = m
        r[I.KEY] = float(raw[k, n_par] >> _SHIFT_KEY)
        v = r[I.PARAMS : I.PARAMS + n_par]
        for j in range(n_par):
            v[j] = low[j] + span[j] * (float(raw[k, j] >> _SHIFT_U) * _TWO_M53)
        p = PAR[i]
        for j in range(p.shape[0]):
            p[j] = par_nom[m, j]
        # no draws: the nominal row as it is (apply_parameters copies it)
        stall = _apply_parameters(p, v, pcol) if n_par > 0 else 1.0
        for j in range(9):
            J[k, j] = p[P.J + j]
        r[I.SPEED_MIN] = speed_nom[m] * stall
        if sensor:
            for j in range(N_NOISE):
                r[b0 + j] = z[k, j] * bias_sd[j]
        if per_table:
            _scale_tables(
                TAB[i],
                m,
                v,
                vals_m,
                nvals_m,
                dvals_m,
                ndvals_m,
                ncols_m,
                ndcols_m,
                cls_m,
                tcol_m,
                dcol_m,
                vmax,
                fac,
            )


@njit(cache=True, nogil=True)
def _dryden_low(hf, w20):
    k = 0.177 + 0.000823 * hf
    sw = 0.1 * w20
    su = sw / k**0.4
    lu = hf / k**1.2
    return su, sw, lu * _FT, hf * _FT


@njit(cache=True, nogil=True)
def dryden_scales(altitude_m, w20):
    """:func:`gtm_gym.dynamics.atmosphere.dryden_scales`, compiled (the same numbers)."""
    h = max(altitude_m / _FT, 10.0)
    if h <= 1000.0:
        su, sw, lu, lw = _dryden_low(h, w20)
        return su, su, sw, lu, lu, lw
    hsu, hsw, _, _ = _dryden_low(1000.0, w20)
    if h >= 2000.0:
        return hsu, hsu, hsw, _HIGH_L, _HIGH_L, _HIGH_L
    w = (h - 1000.0) / 1000.0
    su, sw, lu, lw = _dryden_low(1000.0, w20)
    return (
        (1.0 - w) * su + w * hsu,
        (1.0 - w) * su + w * hsu,
        (1.0 - w) * sw + w * hsw,
        (1.0 - w) * lu + w * _HIGH_L,
        (1.0 - w) * lu + w * _HIGH_L,
        (1.0 - w) * lw + w * _HIGH_L,
    )


@njit(cache=True, nogil=True)
def sigma_p(sigma_w, length_w_m, span_m):
    """:func:`gtm_gym.dynamics.atmosphere.sigma_p`, compiled (the same numbers)."""
    if sigma_w == 0.0:
        return 0.0
    return (
        sigma_w
        * math.sqrt(0.8 * math.pi**2 / (8.0 * span_m))
        * (math.pi / (4.0 * span_m)) ** (1.0 / 6.0)
        / length_w_m ** (1.0 / 3.0)
    )


@njit(cache=True, nogil=True)
def write_starts(
    rows, altitude, n_par, full_wind, wind_ned, turb_kind, turb, sensor, rec, X, PAR, PTB
):
    """The start of an episode for aircraft ``rows[k]`` from initial altitude
    ``altitude[k]``: with ``full_wind`` the steady wind (north, east, down) added to the
    6-DoF body velocity in ``X``; the perturbation row in ``PTB`` (generator key, shear
    reference altitude, gust onsets, turbulence, biases, model, success speed; the rest
    zero); the turbulence values in ``rec``. ``turb_kind``: 0 none, 1 ``turb[0]`` is the
    wind speed at 20 ft, 2 ``turb`` holds the six intensities and scales."""
    t0 = I.PARAMS + n_par
    b0 = t0 + N_TURB
    for k in range(rows.shape[0]):
        i = rows[k]
        r = rec[i]
        if full_wind:  # x[U:W+1] += R^T w, R body -> NED
            x = X[i]
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = dcm_terms(
                x[FS.Q0], x[FS.Q1], x[FS.Q2], x[FS.Q3]
            )
            wn, we, wd = wind_ned[0], wind_ned[1], wind_ned[2]
            x[FS.U] += r00 * wn + r10 * we + r20 * wd
            x[FS.V] += r01 * wn + r11 * we + r21 * wd
            x[FS.W] += r02 * wn + r12 * we + r22 * wd
        pt = PTB[i]
        for j in range(pt.shape[0]):
            pt[j] = 0.0
        pt[T.KEY] = r[I.KEY]
        pt[T.H_REF] = altitude[k]
        for j in range(MAX_GUSTS):
            pt[T.GON + j] = -1.0
        if turb_kind > 0:
            if turb_kind == 1:
                su, sv, sw, lu, lv, lw = dryden_scales(altitude[k], turb[0])
            else:
                su, sv, sw, lu, lv, lw = turb[0], turb[1], turb[2], turb[3], turb[4], turb[5]
            sp = sigma_p(sw, lw, PAR[i, P.B])
            pt[T.SU], pt[T.SV], pt[T.SW] = su, sv, sw
            pt[T.LU], pt[T.LV], pt[T.LW] = lu, lv, lw
            pt[T.SP] = sp
            r[t0], r[t0 + 1], r[t0 + 2], r[t0 + 3] = su, sv, sw, lu
            r[t0 + 4], r[t0 + 5], r[t0 + 6] = lv, lw, sp
        if sensor:
            for j in range(N_NOISE):
                pt[PT.BIAS + j] = r[b0 + j]
        pt[PT.MODEL] = r[I.MODEL]
        pt[PT.SPEED_MIN] = r[I.SPEED_MIN]


@njit(cache=True, nogil=True)
def stacked_records(rec, rows, n):
    """The records of aircraft ``rows`` as columns of a (record width, ``n``) block, NaN
    in the columns of the others (the vector env's ``info["perturbation"]`` is views of
    it): numpy's ``full`` and column scatter in one pass."""
    w = rec.shape[1]
    block = np.empty((w, n))
    flat = block.ravel()
    for q in range(flat.shape[0]):
        flat[q] = np.nan
    for k in range(rows.shape[0]):
        i = rows[k]
        for j in range(w):
            block[j, i] = rec[i, j]
    return block
