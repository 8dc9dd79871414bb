"""The compiled environment step: actions -> commands -> physics -> observation, reward, end.

One call advances a batch of aircraft by one agent step (``n_sub`` physics
steps) and computes everything the Env needs, so that the Python side of a
step is a handful of array operations. The single Env is this batch with one
aircraft; the vector env uses it directly.

The step of one aircraft (:func:`_step_one`) composes the physics
(:mod:`gtm_gym.dynamics.kernels`), the end of the episode
(:mod:`gtm_gym.envs.termination`), the reward (:mod:`gtm_gym.envs.reward`) and the
observation (:mod:`gtm_gym.envs.observation`); this module holds the action map, the
flight quantities, the packed arguments and the kernels the envs call.

Every per-aircraft quantity lives in flat float64 arrays with named slots:

- ``G`` (:class:`G`): the flight quantities the reward, termination and
  observation read, the same for both models;
- ``EP`` (:class:`EP`): the episode accumulators (time, reference altitude,
  hold timer, peaks) that make episode metrics;
- ``cfg`` (:class:`CF`): the configuration (weights, thresholds, scales).
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np
from numba import njit, prange

from gtm_gym.dynamics import atmosphere as atm
from gtm_gym.dynamics.atmosphere import WC, T
from gtm_gym.dynamics.frames import dcm_terms
from gtm_gym.dynamics.kernels import (
    FC,
    FO,
    FS,
    LC,
    LO,
    LS,
    STEP_SCRATCH,
    WORK_SIZE,
    full_outputs,
    full_step_wind,
    long_outputs,
    long_step_wind,
)
from gtm_gym.dynamics.parameters import P
from gtm_gym.envs.layout import ACTION_DELTA, CF, END, EP, FULL, TERM, G
from gtm_gym.envs.observation import (  # noqa: F401  (NOISE_CHANNELS: re-exported)
    N_NOISE,
    NOISE_CHANNELS,
    emit_observation,
    write_observation,
)
from gtm_gym.envs.reward import control_effort_rate, reward_terms, update_peaks
from gtm_gym.envs.termination import in_data, outcome, step_end

# The slot enums, their names and the observation layout: gtm_gym.envs.layout.
OUT_SIZE = int(FO.N)  # scratch for model outputs (>= LO.N)


@njit(cache=True, nogil=True, inline="always")
def _clip(x, lo, hi):
    return lo if x < lo else (hi if x > hi else x)


@njit(cache=True, nogil=True, inline="always")
def _from_unit(a, lo, hi):
    """Action map: [-1, 1] -> [lo, hi] with 0 -> 0 deflection (lo < 0 < hi)."""
    return a * hi if a >= 0.0 else -a * lo


@njit(cache=True, nogil=True)
def _throttle_to_thrust(a, par):
    return par[P.T_IDLE] + 0.5 * (a + 1.0) * (par[P.T_MAX] - par[P.T_IDLE])


@njit(cache=True, nogil=True)
def apply_actions(kind, A, U, PAR, cfg):
    """Map actions (n, n_act) in [-1, 1] to commands ``U`` (absolute or delta); ``PAR``
    holds each aircraft's parameters."""
    delta = cfg[CF.ACTION_MODE] == ACTION_DELTA
    dt = cfg[CF.DT_AGENT]
    rs = cfg[CF.DELTA_SURFACE_RATE] * dt
    for i in range(A.shape[0]):
        par = PAR[i]
        rt = cfg[CF.DELTA_THROTTLE_RATE] * dt * (par[P.T_MAX] - par[P.T_IDLE])
        if kind == FULL:
            if delta:
                U[i, FC.XI] = _clip(U[i, FC.XI] + A[i, 0] * rs, par[P.XI_MIN], par[P.XI_MAX])
                U[i, FC.ETA] = _clip(U[i, FC.ETA] + A[i, 1] * rs, par[P.ETA_MIN], par[P.ETA_MAX])
                U[i, FC.ZETA] = _clip(
                    U[i, FC.ZETA] + A[i, 2] * rs, par[P.ZETA_MIN], par[P.ZETA_MAX]
                )
                U[i, FC.THRUST] = _clip(U[i, FC.THRUST] + A[i, 3] * rt, par[P.T_IDLE], par[P.T_MAX])
            else:
                U[i, FC.XI] = _from_unit(A[i, 0], par[P.XI_MIN], par[P.XI_MAX])
                U[i, FC.ETA] = _from_unit(A[i, 1], par[P.ETA_MIN], par[P.ETA_MAX])
                U[i, FC.ZETA] = _from_unit(A[i, 2], par[P.ZETA_MIN], par[P.ZETA_MAX])
                U[i, FC.THRUST] = _throttle_to_thrust(A[i, 3], par)
        else:
            lo, hi = par[P.ETA_MIN], par[P.ETA_MAX]
            if delta:
                U[i, LC.ETA] = _clip(U[i, LC.ETA] + A[i, 0] * rs, lo, hi)
                U[i, LC.THRUST] = _clip(U[i, LC.THRUST] + A[i, 1] * rt, par[P.T_IDLE], par[P.T_MAX])
            else:
                U[i, LC.ETA] = _from_unit(A[i, 0], lo, hi)
                U[i, LC.THRUST] = _throttle_to_thrust(A[i, 1], par)


@njit(cache=True, nogil=True)
def flight_quantities(
    kind, x, u, par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal, g, out, wk
):
    """Fill ``g`` (:class:`G`) from a state; ``out`` is scratch for the model outputs."""
    if kind == FULL:
        full_outputs(x, u, par, ints, vals, alpha0, bw, surf_ideal, eng_ideal, out, wk)
        g[G.V] = out[FO.V]
        g[G.ALPHA] = out[FO.ALPHA]
        g[G.BETA] = out[FO.BETA]
        g[G.GAMMA] = out[FO.GAMMA]
        g[G.PHI] = out[FO.PHI]
        g[G.THETA] = out[FO.THETA]
        g[G.PSI] = out[FO.PSI]
        g[G.P] = out[FO.P]
        g[G.Q] = out[FO.Q]
        g[G.R] = out[FO.R]
        g[G.PHAT] = out[FO.PHAT]
        g[G.QHAT] = out[FO.QHAT]
        g[G.RHAT] = out[FO.RHAT]
        g[G.ALT] = x[FS.ALT]
        g[G.NORTH] = x[FS.NORTH]
        g[G.EAST] = x[FS.EAST]
        g[G.NZ] = out[FO.NZ]
        g[G.VS] = out[FO.V] * math.sin(out[FO.GAMMA])
        g[G.XI] = out[FO.XI]
        g[G.ETA] = out[FO.ETA]
        g[G.ZETA] = out[FO.ZETA]
        g[G.THRUST] = out[FO.THRUST]
        g[G.GROUNDSPEED] = out[FO.V]
    else:
        long_outputs(x, u, par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal, out, wk)
        g[G.V] = out[LO.V]
        g[G.ALPHA] = out[LO.ALPHA]
        g[G.BETA] = 0.0
        g[G.GAMMA] = out[LO.GAMMA]
        g[G.PHI] = 0.0
        g[G.THETA] = out[LO.THETA]
        g[G.PSI] = 0.0
        g[G.P] = 0.0
        g[G.Q] = out[LO.Q]
        g[G.R] = 0.0
        g[G.PHAT] = 0.0
        g[G.QHAT] = out[LO.QHAT]
        g[G.RHAT] = 0.0
        g[G.ALT] = x[LS.ALT]
        g[G.NORTH] = x[LS.X]
        g[G.EAST] = 0.0
        g[G.NZ] = out[LO.NZ]
        g[G.VS] = x[LS.V] * math.sin(x[LS.GAMMA])
        g[G.XI] = 0.0
        g[G.ETA] = out[LO.ETA]
        g[G.ZETA] = 0.0
        g[G.THRUST] = out[LO.THRUST]
        g[G.GROUNDSPEED] = x[LS.V]
    g[G.WIND_U] = 0.0
    g[G.WIND_V] = 0.0
    g[G.WIND_W] = 0.0


@njit(cache=True, nogil=True)
def flight_quantities_air(
    kind,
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
    wc,
    t,
    g,
    out,
    wk,
    xa,
    f=1.0,
):
    """:func:`flight_quantities` in moving air (gust at fraction ``f`` of the step, G0 + f
    (G1 - G0); 1: its end): the aero quantities of the air-relative state, the rates, gamma
    and vertical speed inertial."""
    if kind == FULL:
        wu, wv, ww = atm.full_air_state(x, wc, t, f, xa)
        flight_quantities(
            kind, xa, u, par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal, g, out, wk
        )
        g[G.P] = x[FS.P]
        g[G.Q] = x[FS.Q]
        g[G.R] = x[FS.R]
        uu, vv, ww_ = x[FS.U], x[FS.V], x[FS.W]
        # down component of the inertial velocity (third row of the body -> NED matrix)
        r20, r21, r22 = dcm_terms(x[FS.Q0], x[FS.Q1], x[FS.Q2], x[FS.Q3])[6:]
        vd = r20 * uu + r21 * vv + r22 * ww_
        gs = math.sqrt(uu * uu + vv * vv + ww_ * ww_)
        g[G.GAMMA] = -math.asin(_clip(vd / gs, -1.0, 1.0)) if gs > 0.0 else 0.0
        g[G.VS] = -vd
        g[G.GROUNDSPEED] = gs
    else:
        wu, ww = atm.long_air_state(x, wc, t, f, xa)
        wv = 0.0
        flight_quantities(
            kind, xa, u, par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal, g, out, wk
        )
        g[G.Q] = x[LS.Q]
        g[G.GAMMA] = x[LS.GAMMA]
        g[G.VS] = x[LS.V] * math.sin(x[LS.GAMMA])
        g[G.GROUNDSPEED] = x[LS.V]
    g[G.WIND_U] = wu
    g[G.WIND_V] = wv
    g[G.WIND_W] = ww


@njit(cache=True, nogil=True)
def start_episode(g, ep):
    """Reset the accumulators from the first flight quantities."""
    ep[EP.T] = 0.0
    ep[EP.STEPS] = 0.0
    ep[EP.ALT0] = g[G.ALT]
    ep[EP.ALT_MIN] = g[G.ALT]
    ep[EP.PEAK_ALPHA] = g[G.ALPHA]
    ep[EP.NZ_MIN] = g[G.NZ]
    ep[EP.NZ_MAX] = g[G.NZ]
    ep[EP.HOLD] = 0.0
    ep[EP.T_RECOVER] = np.nan
    ep[EP.ACTIVITY] = 0.0


class PT(IntEnum):
    """Per-aircraft perturbation slots: the atmosphere state (:class:`~gtm_gym.dynamics.
    atmosphere.T`, generator included) first, then the env's own."""

    SPEED_MIN = T.N  # success speed (stall speed x factor of this aircraft)
    MODEL = T.N + 1  # index of this episode's aero table
    HIST_K = T.N + 2  # observation ring counter (delay, frames)
    BIAS = T.N + 3  # N_NOISE (12) sensor biases, channels NOISE_CHANNELS
    N = T.N + 3 + N_NOISE


_N_T, _N_PT = int(T.N), int(PT.N)


@njit(cache=True, nogil=True, inline="always")
def _physics(
    kind,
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
    dt_phys,
    n_sub,
    method,
    st,
    wind,
    wc,
    t,
    j0,
    j1,
):
    """Physics steps ``j0`` to ``j1 - 1`` of an agent step's ``n_sub``, in still or moving
    air; True if the integrator stopped before a runaway (see ``kernels.STOPPED``)."""
    # one integrator for still and moving air, with its runaway catch
    if kind == FULL:
        r = full_step_wind(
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
            dt_phys,
            n_sub,
            method,
            st,
            wind,
            wc,
            t,
            j0,
            j1,
        )
    else:
        r = long_step_wind(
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
            dt_phys,
            n_sub,
            method,
            st,
            wind,
            wc,
            t,
            j0,
            j1,
        )
    return r != 0


@njit(cache=True, nogil=True, inline="always")
def _quantities(
    kind,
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
    g,
    out,
    wk,
    xa,
    wind,
    wc,
    t,
    f,
):
    """Flight quantities of ``x`` into ``g``, in still or moving air (gust at fraction
    ``f`` of the agent step)."""
    if wind:
        flight_quantities_air(
            kind,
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
            wc,
            t,
            g,
            out,
            wk,
            xa,
            f,
        )
    else:
        flight_quantities(
            kind, x, u, par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal, g, out, wk
        )


@njit(cache=True, nogil=True)
def _redo_to_crossing(
    kind,
    x,
    xs,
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
    dt_phys,
    n_sub,
    method,
    cfg,
    st,
    g,
    out,
    wk,
    xa,
    wind,
    wc,
    t,
):
    """Redo an agent step from its start ``xs`` one physics step at a time, checking the
    limits after each; stop at the first state past one (or where the integrator stops).
    Returns (outcome code, stopped); ``x`` and ``g`` are that state's."""
    for k in range(x.shape[0]):
        x[k] = xs[k]
    code = END.RUNNING
    stopped = False
    for j in range(n_sub):
        stopped = _physics(
            kind,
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
            dt_phys,
            n_sub,
            method,
            st,
            wind,
            wc,
            t,
            j,
            j + 1,
        )
        _quantities(
            kind,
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
            g,
            out,
            wk,
            xa,
            wind,
            wc,
            t,
            (j + 1.0) / n_sub,
        )
        code = outcome(g, x, cfg)
        if code != END.RUNNING or stopped:
            break
    return code, stopped


@njit(cache=True, nogil=True, inline="always")
def _observation(kind, g, ep, par, cfg, obs, pt, hist, noise, delay, frames, noise_sd, gn, start):
    """The observation of one aircraft, through the sensors when they are modelled (and its
    earlier frames)."""
    if noise or delay > 0 or frames > 1:
        pt[PT.HIST_K] = emit_observation(
            kind,
            g,
            ep,
            par,
            cfg,
            obs,
            pt[:_N_T],
            pt[PT.BIAS : PT.BIAS + N_NOISE],
            hist,
            pt[PT.HIST_K],
            noise,
            delay,
            noise_sd,
            gn,
            start,
            frames,
        )
    else:
        write_observation(kind, g, ep, par, cfg, obs)


@njit(cache=True, nogil=True)
def _step_one(
    i,
    kind,
    X,
    U,
    A,
    A_prev,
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
    dt_phys,
    n_sub,
    method,
    cfg,
    EPS,
    GQ,
    OBS,
    REW,
    TERMS,
    CODE,
    st,
    out,
    wk,
    gn,
    xa,
    pt,
    hist,
    fl,
    wc,
    noise_sd,
):
    """Aircraft ``i`` of :func:`env_step` (commands already set from the actions); ``par``,
    the tables and ``pt`` are this aircraft's, ``fl`` the perturbation flags."""
    wind, turb, noise, delay, frames = fl
    dt = cfg[CF.DT_AGENT]
    x = X[i]
    u = U[i]
    ep = EPS[i]
    g = GQ[i]
    t = pt[:_N_T]
    xs = xa[_N_XA_SCR:]  # the state at the start of the step (kept to redo it)
    for k in range(x.shape[0]):
        xs[k] = x[k]
    if wind:
        # the gust knots of this step: the field moves past at the last airspeed
        atm.gusts_advance(t, wc, g[G.V] * dt, ep[EP.T] + dt, turb, par[P.B])
    stopped = _physics(
        kind,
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
        dt_phys,
        n_sub,
        method,
        st,
        wind,
        wc,
        t,
        0,
        n_sub,
    )
    _quantities(
        kind,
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
        g,
        out,
        wk,
        xa,
        wind,
        wc,
        t,
        1.0,
    )
    ep[EP.T] += dt
    ep[EP.STEPS] += 1.0
    code = outcome(g, x, cfg)
    if (code != END.RUNNING and n_sub > 1) or stopped:
        # a limit was crossed during the step (or the integrator stopped before a runaway):
        # redo it one physics step at a time and end the episode at the first state past
        # a limit, so that the terminal observation, reward and peaks are those of the
        # crossing, not of the flight after it (rare: once per failed episode; the same
        # physics steps, bit for bit)
        code, stopped = _redo_to_crossing(
            kind,
            x,
            xs,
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
            dt_phys,
            n_sub,
            method,
            cfg,
            st,
            g,
            out,
            wk,
            xa,
            wind,
            wc,
            t,
        )
    if stopped and code == END.RUNNING:
        # the integrator stopped before a runaway at a state inside every limit: it cannot go
        # on, and there is no limit to name (rare: benchmarks/fuzz.py counts it)
        code = END.NON_FINITE
    # the episode's peaks (not of a state outside the data's envelope, or diverged), the
    # actions' effort and rate, then the success hold and the time limit
    alt_drop = update_peaks(ep, g, in_data(code))
    effort, rate, lateral = control_effort_rate(A[i], A_prev[i])
    for j in range(A.shape[1]):
        ep[EP.ACTIVITY] += abs(A[i, j] - A_prev[i, j])
        A_prev[i, j] = A[i, j]
    code = step_end(code, g, ep, cfg, pt[PT.SPEED_MIN])
    REW[i] = reward_terms(code, g, alt_drop, effort, rate, lateral, cfg, TERMS[i])
    CODE[i] = code
    if code == END.NON_FINITE:
        for k in range(OBS.shape[1]):
            OBS[i, k] = 0.0  # the observation stays finite; the episode ends here
    else:
        _observation(
            kind, g, ep, par, cfg, OBS[i], pt, hist, noise, delay, frames, noise_sd, gn, False
        )


_N_G_SCR, _N_XA_SCR = int(G.N), int(FS.N)
# the last view holds the air-relative state, then the state at the start of a step
SCRATCH_SIZE = STEP_SCRATCH + OUT_SIZE + WORK_SIZE + _N_G_SCR + 2 * _N_XA_SCR


@njit(cache=True, nogil=True, inline="always")
def _scratch(row):
    """(integrator scratch, model outputs, aero work, noisy flight quantities, air-relative
    state + start state) views of one scratch row."""
    o = STEP_SCRATCH + OUT_SIZE
    return (
        row[:STEP_SCRATCH],
        row[STEP_SCRATCH:o],
        row[o : o + WORK_SIZE],
        row[o + WORK_SIZE : o + WORK_SIZE + _N_G_SCR],
        row[o + WORK_SIZE + _N_G_SCR : o + WORK_SIZE + _N_G_SCR + 2 * _N_XA_SCR],
    )


@njit(cache=True, nogil=True)
def _check_actions(A):
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            if not math.isfinite(A[i, j]):
                return False
            A[i, j] = _clip(A[i, j], -1.0, 1.0)
    return True


# ------------------------------------------------------------------ packed arguments
# Numba unboxes every array argument on each call: an empty call costs 2.6 us with 17
# arrays, the step's old count, and 1.4 us with 5 (`benchmarks/env_profile.py`), against a
# ~25 us single-env step. The step now takes five: ``si`` / ``sf``,
# the constants (model tables, parameters, configuration) packed once per env; ``buf``,
# every per-aircraft float64 array in contiguous blocks (layout :func:`state_layout`); the
# observations (float32) and outcome codes (int64). The kernels unpack views, free.

MAX_MODELS = 4


class SI(IntEnum):
    """Header of the packed integer constants ``si`` (then ints, dints, other models')."""

    KIND, N_PAR, N_VALS, N_DVALS, N_INTS, N_DINTS, SIX_DOF, SURF_IDEAL, ENG_IDEAL = range(9)
    N_SUB, METHOD = 9, 10
    # perturbations: moving air (wind, gusts or turbulence), turbulence, sensor noise,
    # observation delay (steps); per-aircraft aero tables (block TAB: each row the vals then,
    # from TAB_VMAX, the dvals of the aircraft's model, scaled); the observation ring length
    WIND, TURB, NOISE, DELAY, PER_TABLE, TAB_LEN, TAB_VMAX, HIST_LEN, N_MODELS = range(11, 20)
    FRAMES = 20  # observation frames (observation_history)
    DIR = 21  # MAX_MODELS x (ints offset, ints length, dints offset, dints length, n vals,
    # n dvals), offsets into si
    N = 21 + 6 * MAX_MODELS


class SF(IntEnum):
    """Head of the packed float constants ``sf`` (then par, vals, dvals, cfg)."""

    ALPHA0, BLEND, DT_PHYS = 0, 1, 2
    WC0 = 3  # wind constants (:class:`~gtm_gym.dynamics.atmosphere.WC`)
    NOISE0 = 3 + WC.N  # sensor noise standard deviations, NOISE_CHANNELS
    ALPHA0_M = 3 + WC.N + N_NOISE  # MAX_MODELS alpha0 of the per-aircraft models
    N = 3 + WC.N + N_NOISE + MAX_MODELS


def pack_constants(
    kind: int,
    par: np.ndarray,
    ints: np.ndarray,
    vals: np.ndarray,
    dints: np.ndarray,
    dvals: np.ndarray,
    alpha0: float,
    blend_width: float,
    six_dof: bool,
    surf_ideal: bool,
    eng_ideal: bool,
    dt_phys: float,
    n_sub: int,
    method: int,
    cfg: np.ndarray,
    *,
    wind: np.ndarray | None = None,
    turbulent: bool = False,
    noise_sd: np.ndarray | None = None,
    delay: int = 0,
    n_obs: int = 0,
    frames: int = 1,
    models: tuple = (),
) -> tuple[np.ndarray, np.ndarray]:
    """(si, sf) for the packed kernels: everything of a step that is fixed per env.

    ``wind``: :class:`WC` constants (moving air when given, or when ``turbulent``);
    ``noise_sd``: per-channel sensor noise (NOISE_CHANNELS); ``delay``: observation delay in
    agent steps (``n_obs`` entries a frame); ``frames``: frames per observation (the newest
    first); ``models``: (ints, vals, dints, dvals, alpha0)
    per aero model for per-aircraft tables (empty: every aircraft flies ``ints, vals``).
    """
    if len(models) > MAX_MODELS:
        raise ValueError(f"at most {MAX_MODELS} aero models per env, got {len(models)}")
    head = np.zeros(SI.N, dtype=np.int64)
    head[SI.KIND] = kind
    head[SI.N_PAR], head[SI.N_VALS], head[SI.N_DVALS] = len(par), len(vals), len(dvals)
    head[SI.N_INTS], head[SI.N_DINTS] = len(ints), len(dints)
    head[SI.SIX_DOF], head[SI.SURF_IDEAL], head[SI.ENG_IDEAL] = six_dof, surf_ideal, eng_ideal
    head[SI.N_SUB], head[SI.METHOD] = n_sub, method
    head[SI.WIND] = wind is not None or turbulent
    head[SI.TURB] = turbulent
    head[SI.NOISE] = noise_sd is not None
    head[SI.DELAY] = delay
    head[SI.FRAMES] = frames
    head[SI.HIST_LEN] = (delay + frames) * n_obs if delay > 0 or frames > 1 else 0
    parts = [head, np.asarray(ints, np.int64), np.asarray(dints, np.int64)]
    o = SI.N + len(ints) + len(dints)
    head[SI.PER_TABLE] = len(models) > 0
    head[SI.N_MODELS] = len(models)
    alpha0_m = np.zeros(MAX_MODELS)
    if models:
        vmax = max(len(m[1]) for m in models)
        head[SI.TAB_VMAX] = vmax
        head[SI.TAB_LEN] = vmax + max(len(m[3]) for m in models)
        for k, (mi, mv, mdi, mdv, ma0) in enumerate(models):
            d = SI.DIR + 6 * k
            head[d], head[d + 1] = o, len(mi)
            head[d + 2], head[d + 3] = o + len(mi), len(mdi)
            head[d + 4], head[d + 5] = len(mv), len(mdv)
            parts += [np.asarray(mi, np.int64), np.asarray(mdi, np.int64)]
            o += len(mi) + len(mdi)
            alpha0_m[k] = ma0
    si = np.concatenate(parts)
    wc = np.zeros(WC.N) if wind is None else np.asarray(wind, np.float64)
    sd = np.zeros(N_NOISE) if noise_sd is None else np.asarray(noise_sd, np.float64)
    sf = np.concatenate(
        [[alpha0, blend_width, dt_phys], wc, sd, alpha0_m, par, vals, dvals, cfg]
    ).astype(np.float64)
    return si, sf


@njit(cache=True, nogil=True, inline="always")
def _constants(si, sf):
    """Views and scalars of (si, sf), in the order the step kernels take them."""
    n_par, n_vals, n_dvals = si[SI.N_PAR], si[SI.N_VALS], si[SI.N_DVALS]
    o = SI.N
    ints = si[o : o + si[SI.N_INTS]]
    o += si[SI.N_INTS]
    dints = si[o : o + si[SI.N_DINTS]]
    o = SF.N
    par = sf[o : o + n_par]
    o += n_par
    vals = sf[o : o + n_vals]
    o += n_vals
    dvals = sf[o : o + n_dvals]
    cfg = sf[o + n_dvals :]
    return (
        si[SI.KIND],
        par,
        ints,
        vals,
        dints,
        dvals,
        sf[SF.ALPHA0],
        sf[SF.BLEND],
        si[SI.SIX_DOF] != 0,
        si[SI.SURF_IDEAL] != 0,
        si[SI.ENG_IDEAL] != 0,
        sf[SF.DT_PHYS],
        si[SI.N_SUB],
        si[SI.METHOD],
        cfg,
    )


@njit(cache=True, nogil=True, inline="always")
def _perturbation(si, sf):
    """(flags (wind, turbulence, noise, delay, frames), per-aircraft tables, wind constants,
    noise)."""
    fl = (si[SI.WIND] != 0, si[SI.TURB] != 0, si[SI.NOISE] != 0, si[SI.DELAY], si[SI.FRAMES])
    return (
        fl,
        si[SI.PER_TABLE] != 0,
        sf[SF.WC0 : SF.WC0 + WC.N],
        sf[SF.NOISE0 : SF.NOISE0 + N_NOISE],
    )


@njit(cache=True, nogil=True, inline="always")
def _tables(i, per_table, si, sf, PTB, TAB, ints, vals, dints, dvals, alpha0):
    """Aero tables of aircraft ``i``: its own (model index, scaled copy) or the env's."""
    if per_table:
        m = int(PTB[i, PT.MODEL])
        d = SI.DIR + 6 * m
        vmax = si[SI.TAB_VMAX]
        return (
            si[si[d] : si[d] + si[d + 1]],
            TAB[i, : si[d + 4]],
            si[si[d + 2] : si[d + 2] + si[d + 3]],
            TAB[i, vmax : vmax + si[d + 5]],
            sf[SF.ALPHA0_M + m],
        )
    return ints, vals, dints, dvals, alpha0


# plain ints (IntEnum members of different classes do not unify in compiled code)
_N_FS, _N_LS, _N_FC, _N_LC = int(FS.N), int(LS.N), int(FC.N), int(LC.N)
_N_EP, _N_G, _N_TERM, _N_P = int(EP.N), int(G.N), int(TERM.N), int(P.N)
N_BLOCKS = 13


@njit(cache=True, nogil=True)
def state_layout(si, n):
    """Block offsets in ``buf`` for ``n`` aircraft: X, U, A, A_prev, EP, G, REW, TERMS,
    scratch (one row per aircraft), PT (perturbation state), PAR (parameters), TAB (aero
    tables, empty unless per aircraft), HIST (observation ring, empty without delay and
    history), then the total length. A tuple: every step unpacks it, and an array would be
    an allocation per call."""
    full = si[SI.KIND] == FULL
    n_state = _N_FS if full else _N_LS
    n_ctrl = _N_FC if full else _N_LC
    n_act = 4 if full else 2
    o1 = n * n_state
    o2 = o1 + n * n_ctrl
    o3 = o2 + n * n_act
    o4 = o3 + n * n_act
    o5 = o4 + n * _N_EP
    o6 = o5 + n * _N_G
    o7 = o6 + n
    o8 = o7 + n * _N_TERM
    o9 = o8 + n * SCRATCH_SIZE
    o10 = o9 + n * _N_PT
    o11 = o10 + n * _N_P
    o12 = o11 + n * si[SI.TAB_LEN]
    return (0, o1, o2, o3, o4, o5, o6, o7, o8, o9, o10, o11, o12, o12 + n * si[SI.HIST_LEN])


@njit(cache=True, nogil=True, inline="always")
def _block(buf, offsets, k, n):
    return buf[offsets[k] : offsets[k + 1]].reshape((n, (offsets[k + 1] - offsets[k]) // n))


@njit(cache=True, nogil=True, inline="always")
def _state(si, buf, n):
    """(X, U, A, A_prev, EP, G, REW, TERMS, SCR, PT, PAR, TAB, HIST) views of ``buf``."""
    o = state_layout(si, n)
    return (
        _block(buf, o, 0, n),
        _block(buf, o, 1, n),
        _block(buf, o, 2, n),
        _block(buf, o, 3, n),
        _block(buf, o, 4, n),
        _block(buf, o, 5, n),
        buf[o[6] : o[7]],
        _block(buf, o, 7, n),
        _block(buf, o, 8, n),
        _block(buf, o, 9, n),
        _block(buf, o, 10, n),
        _block(buf, o, 11, n),
        _block(buf, o, 12, n),
    )


@njit(cache=True, nogil=True)
def env_step(si, sf, buf, OBS, CODE):
    """One agent step for every aircraft of the batch (``n = CODE.shape[0]``).

    Inputs: the actions (block A of ``buf``), clipped here to [-1, 1] in place;
    if any is non-finite nothing is stepped and -1 is returned (the caller
    raises). Written in place: A_prev (the actions), G flight quantities, REW
    rewards, TERMS reward terms, ``OBS`` observations, ``CODE`` outcomes
    (:class:`END`; TIME_LIMIT means truncated), the perturbation state. Only the
    first scratch row is used; nothing is allocated.
    """
    (
        kind,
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
        dt_phys,
        n_sub,
        method,
        cfg,
    ) = _constants(si, sf)
    fl, per_table, wc, noise_sd = _perturbation(si, sf)
    n = CODE.shape[0]
    X, U, A, A_prev, EPS, GQ, REW, TERMS, SCR, PTB, PAR, TAB, HIST = _state(si, buf, n)
    if not _check_actions(A):
        return -1
    apply_actions(kind, A, U, PAR, cfg)
    st, out, wk, gn, xa = _scratch(SCR[0])
    for i in range(n):
        ti, tv, tdi, tdv, ta0 = _tables(
            i, per_table, si, sf, PTB, TAB, ints, vals, dints, dvals, alpha0
        )
        _step_one(
            i,
            kind,
            X,
            U,
            A,
            A_prev,
            PAR[i],
            ti,
            tv,
            tdi,
            tdv,
            ta0,
            bw,
            six_dof,
            surf_ideal,
            eng_ideal,
            dt_phys,
            n_sub,
            method,
            cfg,
            EPS,
            GQ,
            OBS,
            REW,
            TERMS,
            CODE,
            st,
            out,
            wk,
            gn,
            xa,
            PTB[i],
            HIST[i],
            fl,
            wc,
            noise_sd,
        )
    return 0


@njit(cache=True, nogil=True)
def _step_row(i, si, sf, buf, OBS, CODE):
    """Aircraft ``i`` of :func:`env_step_parallel` with its own scratch row (a call, not
    inlined: numba's parallel analysis then never sees the nested tuples of views)."""
    (
        kind,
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
        dt_phys,
        n_sub,
        method,
        cfg,
    ) = _constants(si, sf)
    fl, per_table, wc, noise_sd = _perturbation(si, sf)
    n = CODE.shape[0]
    X, U, A, A_prev, EPS, GQ, REW, TERMS, SCR, PTB, PAR, TAB, HIST = _state(si, buf, n)
    st, out, wk, gn, xa = _scratch(SCR[i])  # threads never share scratch
    ti, tv, tdi, tdv, ta0 = _tables(
        i, per_table, si, sf, PTB, TAB, ints, vals, dints, dvals, alpha0
    )
    _step_one(
        i,
        kind,
        X,
        U,
        A,
        A_prev,
        PAR[i],
        ti,
        tv,
        tdi,
        tdv,
        ta0,
        bw,
        six_dof,
        surf_ideal,
        eng_ideal,
        dt_phys,
        n_sub,
        method,
        cfg,
        EPS,
        GQ,
        OBS,
        REW,
        TERMS,
        CODE,
        st,
        out,
        wk,
        gn,
        xa,
        PTB[i],
        HIST[i],
        fl,
        wc,
        noise_sd,
    )


@njit(cache=True, nogil=True, parallel=True)
def env_step_parallel(si, sf, buf, OBS, CODE):
    """:func:`env_step` with the aircraft spread over threads (each is independent,
    so the result is bit-identical to the serial call; a scratch row per aircraft)."""
    (
        kind,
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
        dt_phys,
        n_sub,
        method,
        cfg,
    ) = _constants(si, sf)
    n = CODE.shape[0]
    X, U, A, A_prev, EPS, GQ, REW, TERMS, SCR, PTB, PAR, TAB, HIST = _state(si, buf, n)
    if not _check_actions(A):
        return -1
    apply_actions(kind, A, U, PAR, cfg)
    for i in prange(n):
        _step_row(i, si, sf, buf, OBS, CODE)
    return 0


@njit(cache=True, nogil=True)
def observe(si, sf, buf, OBS, rows, start, codes):
    """Flight quantities and observations of aircraft ``rows`` without stepping (resets).

    With ``start`` true their episode accumulators are started from these states (and,
    in moving air, the turbulence drawn from its stationary distribution and the gusts
    set). ``codes[k]`` gets the outcome code of row ``rows[k]`` (used to validate draws).
    """
    (
        kind,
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
        dt_phys,
        n_sub,
        method,
        cfg,
    ) = _constants(si, sf)
    fl, per_table, wc, noise_sd = _perturbation(si, sf)
    wind, turb, noise, delay, frames = fl
    X, U, A, A_prev, EPS, GQ, REW, TERMS, SCR, PTB, PAR, TAB, HIST = _state(si, buf, OBS.shape[0])
    st, out, wk, gn, xa = _scratch(SCR[0])
    for k in range(rows.shape[0]):
        i = rows[k]
        ti, tv, tdi, tdv, ta0 = _tables(
            i, per_table, si, sf, PTB, TAB, ints, vals, dints, dvals, alpha0
        )
        g = GQ[i]
        p_i = PAR[i]
        pt = PTB[i]
        if wind:
            t = pt[:_N_T]
            if start:
                if turb:
                    atm.turbulence_start(t, p_i[P.B])
                else:
                    for j in range(6):
                        t[T.G1 + j] = 0.0
                atm.discrete_gusts(t, wc, 0.0)
                for j in range(6):
                    t[T.G0 + j] = t[T.G1 + j]
            flight_quantities_air(
                kind,
                X[i],
                U[i],
                p_i,
                ti,
                tv,
                ta0,
                bw,
                six_dof,
                surf_ideal,
                eng_ideal,
                wc,
                t,
                g,
                out,
                wk,
                xa,
            )
        else:
            flight_quantities(
                kind, X[i], U[i], p_i, ti, tv, ta0, bw, six_dof, surf_ideal, eng_ideal, g, out, wk
            )
        if start:
            start_episode(g, EPS[i])
        codes[k] = outcome(g, X[i], cfg)
        _observation(
            kind,
            g,
            EPS[i],
            p_i,
            cfg,
            OBS[i],
            pt,
            HIST[i],
            noise,
            delay,
            frames,
            noise_sd,
            gn,
            start,
        )
