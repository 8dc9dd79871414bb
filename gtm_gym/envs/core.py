"""The compiled environment step: actions -> commands -> physics -> observation, reward, end.

One call advances a batch of aircraft by one agent step (``n_sub`` physics
steps) and computes everything the Env needs, so that the Python side of a
step is a handful of array operations. The single Env is this batch with one
aircraft; the vector env uses it directly.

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
    full_step,
    long_outputs,
    long_step,
)
from gtm_gym.dynamics.parameters import P

FULL, LONGITUDINAL = 0, 1


class G(IntEnum):
    """Flight quantities shared by both models (SI units, rad)."""

    V, ALPHA, BETA, GAMMA, PHI, THETA, P, Q, R = 0, 1, 2, 3, 4, 5, 6, 7, 8
    PHAT, QHAT, RHAT, ALT, NZ, VS, XI, ETA, ZETA, THRUST = 9, 10, 11, 12, 13, 14, 15, 16, 17, 18
    PSI, NORTH, EAST = 19, 20, 21
    N = 22


#: Names (with units) of the :class:`G` slots, in order: the keys of ``info["flight"]``.
G_NAMES = (
    "V_mps", "alpha_rad", "beta_rad", "gamma_rad", "phi_rad", "theta_rad", "p_rad_s",
    "q_rad_s", "r_rad_s", "phat", "qhat", "rhat", "altitude_m", "nz_g", "vertical_speed_mps",
    "xi_rad", "eta_rad", "zeta_rad", "thrust_n", "psi_rad", "north_m", "east_m",
)  # fmt: skip


class EP(IntEnum):
    """Episode accumulators."""

    T, STEPS, ALT0, ALT_MIN, PEAK_ALPHA, NZ_MIN, NZ_MAX, HOLD, T_RECOVER, ACTIVITY = range(10)
    N = 10


class CF(IntEnum):
    """Configuration slots."""

    KIND, OBS_MODE, ACTION_MODE, MAX_STEPS = 0, 1, 2, 3
    DT_AGENT = 4
    # success
    S_ALPHA, S_BANK, S_GAMMA, S_RATE, S_SPEED, S_HOLD = 5, 6, 7, 8, 9, 10
    # failure
    F_ALT_FLOOR, F_NZ_MIN, F_NZ_MAX, F_OVERSPEED = 11, 12, 13, 14
    # envelope (alpha_min, alpha_max, beta_max, phat_max, qhat_max, rhat_max)
    E_ALPHA_MIN, E_ALPHA_MAX, E_BETA, E_PHAT, E_QHAT, E_RHAT = 15, 16, 17, 18, 19, 20
    # reward weights (order of TERM)
    W0 = 21  # 9 entries
    # action mapping: delta mode rates (rad/s for surfaces, fraction/s for throttle)
    DELTA_SURFACE_RATE, DELTA_THROTTLE_RATE = 30, 31
    S_PITCH = 32
    N = 33


class TERM(IntEnum):
    """Reward terms (info["reward_terms"] keys in this order)."""

    ALPHA, FLIGHT_PATH, ATTITUDE, ALTITUDE, LOAD, EFFORT, RATE, SUCCESS, FAILURE = range(9)
    N = 9


TERM_NAMES = (
    "alpha_excess", "flight_path", "attitude", "altitude_loss", "load_factor",
    "control_effort", "control_rate", "success", "failure",
)  # fmt: skip


class END(IntEnum):
    """Step outcome codes (0: running)."""

    RUNNING, SUCCESS, ALTITUDE_FLOOR, ENVELOPE_ALPHA, ENVELOPE_BETA = 0, 1, 2, 3, 4
    ENVELOPE_PHAT, ENVELOPE_QHAT, ENVELOPE_RHAT, LOAD_FACTOR, OVERSPEED, NON_FINITE = (
        5, 6, 7, 8, 9, 10,
    )  # fmt: skip
    TIME_LIMIT = 11
    N = 12


END_NAMES = (
    "running", "success", "altitude_floor", "envelope_alpha", "envelope_beta",
    "envelope_phat", "envelope_qhat", "envelope_rhat", "load_factor", "overspeed",
    "non_finite", "time_limit",
)  # fmt: skip

OBS_FULL, OBS_SENSOR = 0, 1
OUT_SIZE = int(FO.N)  # scratch for model outputs (>= LO.N)
ACTION_ABSOLUTE, ACTION_DELTA = 0, 1

# Observation layouts: (name, unit, scale description); the kernel writes them in this order.
OBS_LAYOUT = {
    (FULL, OBS_FULL): (
        "V", "alpha", "beta", "gamma", "sin_phi", "cos_phi", "sin_theta", "cos_theta",
        "p", "q", "r", "altitude_change", "vertical_speed", "nz", "xi", "eta", "zeta", "thrust",
    ),
    (FULL, OBS_SENSOR): (
        "V", "sin_phi", "cos_phi", "sin_theta", "cos_theta", "p", "q", "r",
        "altitude_change", "vertical_speed", "nz", "xi", "eta", "zeta", "thrust",
    ),
    (LONGITUDINAL, OBS_FULL): (
        "V", "alpha", "gamma", "sin_theta", "cos_theta", "q", "altitude_change",
        "vertical_speed", "nz", "eta", "thrust",
    ),
    (LONGITUDINAL, OBS_SENSOR): (
        "V", "sin_theta", "cos_theta", "q", "altitude_change", "vertical_speed", "nz", "eta",
        "thrust",
    ),
}  # fmt: skip
# Observation scaling: obs = (value - offset) / scale
V_OFFSET, V_SCALE = 40.0, 20.0
ALT_SCALE, VS_SCALE = 100.0, 20.0
# |flight quantity| (SI) beyond which a state counts as non-finite (diverged)
DIVERGED = 1e6


@njit(cache=True, nogil=True, inline="always")
def _clip(x, lo, hi):
    return lo if x < lo else (hi if x > hi else x)


@njit(cache=True, nogil=True, inline="always")
def _to_unit(x, lo, hi):
    """Inverse of the action map: deflection -> [-1, 1] with 0 -> 0."""
    return x / hi if x >= 0.0 else -x / lo


@njit(cache=True, nogil=True, inline="always")
def _from_unit(a, lo, hi):
    """Action map: [-1, 1] -> [lo, hi] with 0 -> 0 deflection (lo < 0 < hi)."""
    return a * hi if a >= 0.0 else -a * lo


@njit(cache=True, nogil=True)
def _throttle_to_thrust(a, par):
    return par[P.T_IDLE] + 0.5 * (a + 1.0) * (par[P.T_MAX] - par[P.T_IDLE])


@njit(cache=True, nogil=True)
def apply_actions(kind, A, U, par, cfg):
    """Map actions (n, n_act) in [-1, 1] to commands ``U`` (absolute or delta)."""
    delta = cfg[CF.ACTION_MODE] == ACTION_DELTA
    dt = cfg[CF.DT_AGENT]
    rs = cfg[CF.DELTA_SURFACE_RATE] * dt
    rt = cfg[CF.DELTA_THROTTLE_RATE] * dt * (par[P.T_MAX] - par[P.T_IDLE])
    for i in range(A.shape[0]):
        if kind == FULL:
            if delta:
                U[i, FC.XI] = _clip(U[i, FC.XI] + A[i, 0] * rs, par[P.XI_MIN], par[P.XI_MAX])
                U[i, FC.ETA] = _clip(U[i, FC.ETA] + A[i, 1] * rs, par[P.ETA_MIN], par[P.ETA_MAX])
                U[i, FC.ZETA] = _clip(U[i, FC.ZETA] + A[i, 2] * rs, par[P.ZETA_MIN],
                                      par[P.ZETA_MAX])  # fmt: skip
                U[i, FC.THRUST] = _clip(U[i, FC.THRUST] + A[i, 3] * rt, par[P.T_IDLE],
                                        par[P.T_MAX])  # fmt: skip
            else:
                U[i, FC.XI] = _from_unit(A[i, 0], par[P.XI_MIN], par[P.XI_MAX])
                U[i, FC.ETA] = _from_unit(A[i, 1], par[P.ETA_MIN], par[P.ETA_MAX])
                U[i, FC.ZETA] = _from_unit(A[i, 2], par[P.ZETA_MIN], par[P.ZETA_MAX])
                U[i, FC.THRUST] = _throttle_to_thrust(A[i, 3], par)
        else:
            lo, hi = par[P.ETA_MIN], par[P.ETA_MAX]
            if delta:
                U[i, LC.ETA] = _clip(U[i, LC.ETA] + A[i, 0] * rs, lo, hi)
                U[i, LC.THRUST] = _clip(U[i, LC.THRUST] + A[i, 1] * rt, par[P.T_IDLE],
                                        par[P.T_MAX])  # fmt: skip
            else:
                U[i, LC.ETA] = _from_unit(A[i, 0], lo, hi)
                U[i, LC.THRUST] = _throttle_to_thrust(A[i, 1], par)


@njit(cache=True, nogil=True)
def flight_quantities(kind, x, u, par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal,
                      g, out, wk):  # fmt: skip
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


@njit(cache=True, nogil=True)
def write_observation(kind, g, ep, par, cfg, obs):
    """The observation (float32) of one aircraft, layout :data:`OBS_LAYOUT`."""
    sensor = cfg[CF.OBS_MODE] == OBS_SENSOR
    thrust = 2.0 * (g[G.THRUST] - par[P.T_IDLE]) / (par[P.T_MAX] - par[P.T_IDLE]) - 1.0
    eta = _to_unit(g[G.ETA], par[P.ETA_MIN], par[P.ETA_MAX])
    k = 0
    obs[k] = (g[G.V] - V_OFFSET) / V_SCALE
    k += 1
    if not sensor:
        obs[k] = g[G.ALPHA]
        k += 1
        if kind == FULL:
            obs[k] = g[G.BETA]
            k += 1
        obs[k] = g[G.GAMMA]
        k += 1
    if kind == FULL:
        obs[k] = math.sin(g[G.PHI])
        obs[k + 1] = math.cos(g[G.PHI])
        k += 2
    obs[k] = math.sin(g[G.THETA])
    obs[k + 1] = math.cos(g[G.THETA])
    k += 2
    if kind == FULL:
        obs[k] = g[G.P]
        obs[k + 1] = g[G.Q]
        obs[k + 2] = g[G.R]
        k += 3
    else:
        obs[k] = g[G.Q]
        k += 1
    obs[k] = (g[G.ALT] - ep[EP.ALT0]) / ALT_SCALE
    obs[k + 1] = g[G.VS] / VS_SCALE
    obs[k + 2] = g[G.NZ] - 1.0
    k += 3
    if kind == FULL:
        obs[k] = _to_unit(g[G.XI], par[P.XI_MIN], par[P.XI_MAX])
        obs[k + 1] = eta
        obs[k + 2] = _to_unit(g[G.ZETA], par[P.ZETA_MIN], par[P.ZETA_MAX])
        k += 3
    else:
        obs[k] = eta
        k += 1
    obs[k] = thrust


@njit(cache=True, nogil=True)
def _outcome(g, x, cfg):
    """Failure code of a state (0 if none), checked in a fixed order."""
    for k in range(x.shape[0]):
        if not math.isfinite(x[k]):
            return END.NON_FINITE
    for k in range(G.N):
        # a diverged integration can stay finite in float64 yet overflow the float32 observation
        if not math.isfinite(g[k]) or abs(g[k]) > DIVERGED:
            return END.NON_FINITE
    if g[G.ALT] < cfg[CF.F_ALT_FLOOR]:
        return END.ALTITUDE_FLOOR
    if not (cfg[CF.E_ALPHA_MIN] <= g[G.ALPHA] <= cfg[CF.E_ALPHA_MAX]):
        return END.ENVELOPE_ALPHA
    if abs(g[G.BETA]) > cfg[CF.E_BETA]:
        return END.ENVELOPE_BETA
    if abs(g[G.PHAT]) > cfg[CF.E_PHAT]:
        return END.ENVELOPE_PHAT
    if abs(g[G.QHAT]) > cfg[CF.E_QHAT]:
        return END.ENVELOPE_QHAT
    if abs(g[G.RHAT]) > cfg[CF.E_RHAT]:
        return END.ENVELOPE_RHAT
    if g[G.NZ] < cfg[CF.F_NZ_MIN] or g[G.NZ] > cfg[CF.F_NZ_MAX]:
        return END.LOAD_FACTOR
    if g[G.V] > cfg[CF.F_OVERSPEED]:
        return END.OVERSPEED
    return END.RUNNING


@njit(cache=True, nogil=True)
def recovered_now(g, cfg):
    """The success conditions (without the hold time)."""
    rate = max(abs(g[G.P]), abs(g[G.Q]), abs(g[G.R]))
    return (
        g[G.ALPHA] < cfg[CF.S_ALPHA]
        and g[G.THETA] < cfg[CF.S_PITCH]
        and abs(g[G.PHI]) < cfg[CF.S_BANK]
        and g[G.GAMMA] > cfg[CF.S_GAMMA]
        and rate < cfg[CF.S_RATE]
        and g[G.V] >= cfg[CF.S_SPEED]
    )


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


@njit(cache=True, nogil=True)
def _step_one(i, kind, X, U, A, A_prev, par, ints, vals, dints, dvals, alpha0, bw, six_dof,
              surf_ideal, eng_ideal, dt_phys, n_sub, method, cfg, EPS, GQ, OBS, REW, TERMS,
              CODE, st, out, wk):  # fmt: skip
    """Aircraft ``i`` of :func:`env_step` (commands already set from the actions)."""
    n_act = A.shape[1]
    dt = cfg[CF.DT_AGENT]
    w = cfg[CF.W0 : CF.W0 + TERM.N]
    x = X[i]
    u = U[i]
    if kind == FULL:
        stopped = full_step(x, u, par, ints, vals, dints, dvals, alpha0, bw, surf_ideal,
                            eng_ideal, dt_phys, n_sub, method, st)  # fmt: skip
    else:
        stopped = long_step(x, u, par, ints, vals, dints, dvals, alpha0, bw, six_dof,
                            surf_ideal, eng_ideal, dt_phys, n_sub, method, st)  # fmt: skip
    g = GQ[i]
    flight_quantities(kind, x, u, par, ints, vals, alpha0, bw, six_dof, surf_ideal, eng_ideal,
                      g, out, wk)  # fmt: skip
    ep = EPS[i]
    ep[EP.T] += dt
    ep[EP.STEPS] += 1.0
    code = _outcome(g, x, cfg)
    if stopped and code == END.RUNNING:
        # the integrator stopped before a runaway at a state inside every limit: it cannot go
        # on, and there is no limit to name (rare: benchmarks/fuzz.py counts it)
        code = END.NON_FINITE
    # accumulators
    # a state outside the data's envelope (or diverged) is extrapolation: keep it out of the
    # episode's peaks and altitude loss (a runaway step can show thousands of g)
    valid = (
        code == END.RUNNING
        or code == END.SUCCESS
        or code == END.TIME_LIMIT
        or (code == END.ALTITUDE_FLOOR or code == END.LOAD_FACTOR or code == END.OVERSPEED)
    )
    alt_drop = max(0.0, ep[EP.ALT_MIN] - g[G.ALT]) if valid else 0.0
    if valid:
        ep[EP.ALT_MIN] = min(ep[EP.ALT_MIN], g[G.ALT])
        ep[EP.PEAK_ALPHA] = max(ep[EP.PEAK_ALPHA], g[G.ALPHA])
        ep[EP.NZ_MIN] = min(ep[EP.NZ_MIN], g[G.NZ])
        ep[EP.NZ_MAX] = max(ep[EP.NZ_MAX], g[G.NZ])
    effort = 0.0
    rate = 0.0
    for j in range(n_act):
        effort += A[i, j] * A[i, j]
        d = A[i, j] - A_prev[i, j]
        rate += d * d
        ep[EP.ACTIVITY] += abs(d)
        A_prev[i, j] = A[i, j]
    effort /= n_act
    rate /= n_act
    if code == END.RUNNING:
        if recovered_now(g, cfg):
            ep[EP.HOLD] += dt
            if ep[EP.HOLD] >= cfg[CF.S_HOLD] - 1e-9:
                code = END.SUCCESS
                ep[EP.T_RECOVER] = ep[EP.T] - ep[EP.HOLD]
        else:
            ep[EP.HOLD] = 0.0
    if code == END.RUNNING and ep[EP.STEPS] >= cfg[CF.MAX_STEPS]:
        code = END.TIME_LIMIT
    terms = TERMS[i]
    if code == END.NON_FINITE:
        for k in range(TERM.N):
            terms[k] = 0.0
    else:
        nz = g[G.NZ]
        terms[TERM.ALPHA] = (
            -w[TERM.ALPHA] * dt * max(0.0, g[G.ALPHA] - cfg[CF.S_ALPHA]) / (math.pi / 18.0)
        )
        terms[TERM.FLIGHT_PATH] = (
            -w[TERM.FLIGHT_PATH] * dt * max(0.0, cfg[CF.S_GAMMA] - g[G.GAMMA]) / (math.pi / 6.0)
        )
        terms[TERM.ATTITUDE] = -w[TERM.ATTITUDE] * dt * abs(g[G.PHI]) / math.pi
        terms[TERM.ALTITUDE] = -w[TERM.ALTITUDE] * min(alt_drop, ALT_SCALE) / ALT_SCALE
        # penalised from 0.5 g inside the failure limits, so the agent feels them coming;
        # capped at 5 g of excess so that a diverging step cannot make a huge reward
        excess = max(0.0, nz - cfg[CF.F_NZ_MAX] + 0.5) + max(0.0, cfg[CF.F_NZ_MIN] + 0.5 - nz)
        terms[TERM.LOAD] = -w[TERM.LOAD] * dt * min(excess, 5.0)
        terms[TERM.EFFORT] = -w[TERM.EFFORT] * dt * effort
        terms[TERM.RATE] = -w[TERM.RATE] * rate
    terms[TERM.SUCCESS] = w[TERM.SUCCESS] if code == END.SUCCESS else 0.0
    failed = code != END.RUNNING and code != END.SUCCESS and code != END.TIME_LIMIT
    terms[TERM.FAILURE] = -w[TERM.FAILURE] if failed else 0.0
    total = 0.0
    for k in range(TERM.N):
        total += terms[k]
    REW[i] = total
    CODE[i] = code
    if code == END.NON_FINITE:
        for k in range(OBS.shape[1]):
            OBS[i, k] = 0.0  # the observation stays finite; the episode ends here
    else:
        write_observation(kind, g, ep, par, cfg, OBS[i])


SCRATCH_SIZE = STEP_SCRATCH + OUT_SIZE + WORK_SIZE


@njit(cache=True, nogil=True, inline="always")
def _scratch(row):
    """(integrator scratch, model outputs, aero work) views of one scratch row."""
    return (
        row[:STEP_SCRATCH],
        row[STEP_SCRATCH : STEP_SCRATCH + OUT_SIZE],
        row[STEP_SCRATCH + OUT_SIZE :],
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


class SI(IntEnum):
    """Header of the packed integer constants ``si`` (then ints, dints)."""

    KIND, N_PAR, N_VALS, N_DVALS, N_INTS, N_DINTS, SIX_DOF, SURF_IDEAL, ENG_IDEAL = range(9)
    N_SUB, METHOD = 9, 10
    N = 11


class SF(IntEnum):
    """Head of the packed float constants ``sf`` (then par, vals, dvals, cfg)."""

    ALPHA0, BLEND, DT_PHYS = 0, 1, 2
    N = 3


def pack_constants(kind: int, par: np.ndarray, ints: np.ndarray, vals: np.ndarray,
                   dints: np.ndarray, dvals: np.ndarray, alpha0: float, blend_width: float,
                   six_dof: bool, surf_ideal: bool, eng_ideal: bool, dt_phys: float,
                   n_sub: int, method: int,
                   cfg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """(si, sf) for the packed kernels: everything of a step that is fixed per env."""
    head = np.zeros(SI.N, dtype=np.int64)
    head[SI.KIND] = kind
    head[SI.N_PAR], head[SI.N_VALS], head[SI.N_DVALS] = len(par), len(vals), len(dvals)
    head[SI.N_INTS], head[SI.N_DINTS] = len(ints), len(dints)
    head[SI.SIX_DOF], head[SI.SURF_IDEAL], head[SI.ENG_IDEAL] = six_dof, surf_ideal, eng_ideal
    head[SI.N_SUB], head[SI.METHOD] = n_sub, method
    si = np.concatenate([head, np.asarray(ints, np.int64), np.asarray(dints, np.int64)])
    sf = np.concatenate([[alpha0, blend_width, dt_phys], par, vals, dvals, cfg]).astype(np.float64)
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
        si[SI.KIND], par, ints, vals, dints, dvals, sf[SF.ALPHA0], sf[SF.BLEND],
        si[SI.SIX_DOF] != 0, si[SI.SURF_IDEAL] != 0, si[SI.ENG_IDEAL] != 0, sf[SF.DT_PHYS],
        si[SI.N_SUB], si[SI.METHOD], cfg,
    )  # fmt: skip


# plain ints (IntEnum members of different classes do not unify in compiled code)
_N_FS, _N_LS, _N_FC, _N_LC = int(FS.N), int(LS.N), int(FC.N), int(LC.N)
_N_EP, _N_G, _N_TERM = int(EP.N), int(G.N), int(TERM.N)


@njit(cache=True, nogil=True)
def state_layout(kind, n):
    """Block offsets in ``buf`` for ``n`` aircraft: X, U, A, A_prev, EP, G, REW, TERMS,
    scratch (one row per aircraft), then the total length. A tuple: every step unpacks it,
    and an array would be an allocation per call."""
    full = kind == FULL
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
    return (0, o1, o2, o3, o4, o5, o6, o7, o8, o8 + n * SCRATCH_SIZE)


@njit(cache=True, nogil=True, inline="always")
def _block(buf, offsets, k, n):
    return buf[offsets[k] : offsets[k + 1]].reshape((n, (offsets[k + 1] - offsets[k]) // n))


@njit(cache=True, nogil=True, inline="always")
def _state(kind, buf, n):
    """(X, U, A, A_prev, EP, G, REW, TERMS, SCR) views of ``buf`` (REW flat)."""
    o = state_layout(kind, n)
    return (
        _block(buf, o, 0, n), _block(buf, o, 1, n), _block(buf, o, 2, n), _block(buf, o, 3, n),
        _block(buf, o, 4, n), _block(buf, o, 5, n), buf[o[6] : o[7]], _block(buf, o, 7, n),
        _block(buf, o, 8, n),
    )  # fmt: skip


@njit(cache=True, nogil=True)
def env_step(si, sf, buf, OBS, CODE):
    """One agent step for every aircraft of the batch (``n = CODE.shape[0]``).

    Inputs: the actions (block A of ``buf``), clipped here to [-1, 1] in place;
    if any is non-finite nothing is stepped and -1 is returned (the caller
    raises). Written in place: A_prev (the actions), G flight quantities, REW
    rewards, TERMS reward terms, ``OBS`` observations, ``CODE`` outcomes
    (:class:`END`; TIME_LIMIT means truncated). Only the first scratch row is
    used; nothing is allocated.
    """
    (kind, par, ints, vals, dints, dvals, alpha0, bw, six_dof, surf_ideal, eng_ideal, dt_phys,
     n_sub, method, cfg) = _constants(si, sf)  # fmt: skip
    n = CODE.shape[0]
    X, U, A, A_prev, EPS, GQ, REW, TERMS, SCR = _state(kind, buf, n)
    if not _check_actions(A):
        return -1
    apply_actions(kind, A, U, par, cfg)
    st, out, wk = _scratch(SCR[0])
    for i in range(n):
        _step_one(i, kind, X, U, A, A_prev, par, ints, vals, dints, dvals, alpha0, bw, six_dof,
                  surf_ideal, eng_ideal, dt_phys, n_sub, method, cfg, EPS, GQ, OBS, REW, TERMS,
                  CODE, st, out, wk)  # fmt: skip
    return 0


@njit(cache=True, nogil=True, parallel=True)
def env_step_parallel(si, sf, buf, OBS, CODE):
    """:func:`env_step` with the aircraft spread over threads (each is independent,
    so the result is bit-identical to the serial call; a scratch row per aircraft)."""
    (kind, par, ints, vals, dints, dvals, alpha0, bw, six_dof, surf_ideal, eng_ideal, dt_phys,
     n_sub, method, cfg) = _constants(si, sf)  # fmt: skip
    n = CODE.shape[0]
    X, U, A, A_prev, EPS, GQ, REW, TERMS, SCR = _state(kind, buf, n)
    if not _check_actions(A):
        return -1
    apply_actions(kind, A, U, par, cfg)
    for i in prange(n):
        st, out, wk = _scratch(SCR[i])  # threads never share scratch
        _step_one(i, kind, X, U, A, A_prev, par, ints, vals, dints, dvals, alpha0, bw, six_dof,
                  surf_ideal, eng_ideal, dt_phys, n_sub, method, cfg, EPS, GQ, OBS, REW, TERMS,
                  CODE, st, out, wk)  # fmt: skip
    return 0


@njit(cache=True, nogil=True)
def observe(si, sf, buf, OBS, rows, start, codes):
    """Flight quantities and observations of aircraft ``rows`` without stepping (resets).

    With ``start`` true their episode accumulators are started from these states.
    ``codes[k]`` gets the outcome code of row ``rows[k]`` (used to validate draws).
    """
    (kind, par, ints, vals, dints, dvals, alpha0, bw, six_dof, surf_ideal, eng_ideal, dt_phys,
     n_sub, method, cfg) = _constants(si, sf)  # fmt: skip
    X, U, A, A_prev, EPS, GQ, REW, TERMS, SCR = _state(kind, buf, OBS.shape[0])
    st, out, wk = _scratch(SCR[0])
    for k in range(rows.shape[0]):
        i = rows[k]
        g = GQ[i]
        flight_quantities(kind, X[i], U[i], par, ints, vals, alpha0, bw, six_dof, surf_ideal,
                          eng_ideal, g, out, wk)  # fmt: skip
        if start:
            start_episode(g, EPS[i])
        codes[k] = _outcome(g, X[i], cfg)
        write_observation(kind, g, EPS[i], par, cfg, OBS[i])
