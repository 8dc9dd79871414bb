"""The environments' data layout, in one place: every slot enum with its names and units.

The compiled step (:mod:`gtm_gym.envs.core`), the envs, the recorder (:mod:`gtm_gym.rerun`)
and the evaluator (``agents/evaluate.py``) all index the same flat float64 arrays by these
enums and name their slots with these tuples; nothing else defines them.

- :class:`G` / :data:`G_NAMES`: the flight quantities (SI units, rad; names with units, the
  keys of ``info["flight"]``);
- :class:`TERM` / :data:`TERM_NAMES`: the reward terms (keys of ``info["reward_terms"]`` and
  of ``reward_weights``);
- :class:`END` / :data:`END_NAMES`: step outcomes (``info["termination_reason"]``);
- :class:`EP`: episode accumulators; :class:`CF`: the compiled configuration;
- :data:`OBS_LAYOUT` / :data:`OBS_DESCRIPTION`: the observation vector per variant and mode,
  with each entry's scaling and unit (:data:`V_OFFSET` ... :data:`VS_SCALE`).

Plain Python (no numba): importing it compiles nothing.

>>> from gtm_gym.envs.layout import G, G_NAMES, OBS_LAYOUT, FULL, OBS_SENSOR
>>> G_NAMES[G.ALT]
'altitude_m'
>>> len(OBS_LAYOUT[FULL, OBS_SENSOR])
15
"""

from __future__ import annotations

from enum import IntEnum

#: Model variants (``CF.KIND``) and their names (``env.variant``-style strings).
FULL, LONGITUDINAL = 0, 1
VARIANT_NAMES = ("full", "longitudinal")


class G(IntEnum):
    """Flight quantities shared by both models (SI units, rad)."""

    V, ALPHA, BETA, GAMMA, PHI, THETA, P, Q, R = 0, 1, 2, 3, 4, 5, 6, 7, 8
    PHAT, QHAT, RHAT, ALT, NZ, VS, XI, ETA, ZETA, THRUST = 9, 10, 11, 12, 13, 14, 15, 16, 17, 18
    PSI, NORTH, EAST = 19, 20, 21
    # the wind (steady + gusts + turbulence, body axes, m/s) and the inertial speed;
    # V, alpha, beta and the hatted rates are relative to the air, gamma and VS inertial
    WIND_U, WIND_V, WIND_W, GROUNDSPEED = 22, 23, 24, 25
    N = 26


#: Names (with units) of the :class:`G` slots, in order: the keys of ``info["flight"]``.
G_NAMES = (
    "V_mps",
    "alpha_rad",
    "beta_rad",
    "gamma_rad",
    "phi_rad",
    "theta_rad",
    "p_rad_s",
    "q_rad_s",
    "r_rad_s",
    "phat",
    "qhat",
    "rhat",
    "altitude_m",
    "nz_g",
    "vertical_speed_mps",
    "xi_rad",
    "eta_rad",
    "zeta_rad",
    "thrust_n",
    "psi_rad",
    "north_m",
    "east_m",
    "wind_u_mps",
    "wind_v_mps",
    "wind_w_mps",
    "groundspeed_mps",
)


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
    W0 = 21  # TERM.N (10) entries
    # action mapping: delta mode rates (rad/s for surfaces, fraction/s for throttle)
    DELTA_SURFACE_RATE, DELTA_THROTTLE_RATE = 31, 32
    S_PITCH = 33
    N = 34


class TERM(IntEnum):
    """Reward terms (info["reward_terms"] keys in this order)."""

    ALPHA, FLIGHT_PATH, ATTITUDE, ALTITUDE, LOAD, EFFORT, RATE, SUCCESS, FAILURE = range(9)
    # last, so that a zero weight adds -0.0 after the others: the sum is unchanged, bit for bit
    LATERAL = 9
    N = 10


#: Names of the :class:`TERM` slots, in order: the keys of ``info["reward_terms"]``, of
#: ``reward_weights`` and of the reward presets.
TERM_NAMES = (
    "alpha_excess",
    "flight_path",
    "attitude",
    "altitude_loss",
    "load_factor",
    "control_effort",
    "control_rate",
    "success",
    "failure",
    "lateral_effort",
)


class END(IntEnum):
    """Step outcome codes (0: running)."""

    RUNNING, SUCCESS, ALTITUDE_FLOOR, ENVELOPE_ALPHA, ENVELOPE_BETA = 0, 1, 2, 3, 4
    ENVELOPE_PHAT, ENVELOPE_QHAT, ENVELOPE_RHAT, LOAD_FACTOR, OVERSPEED, NON_FINITE = range(5, 11)
    TIME_LIMIT = 11
    N = 12


#: Names of the :class:`END` codes: the values of ``info["termination_reason"]``.
END_NAMES = (
    "running",
    "success",
    "altitude_floor",
    "envelope_alpha",
    "envelope_beta",
    "envelope_phat",
    "envelope_qhat",
    "envelope_rhat",
    "load_factor",
    "overspeed",
    "non_finite",
    "time_limit",
)

#: Observation modes (``CF.OBS_MODE``) and action modes (``CF.ACTION_MODE``).
OBS_FULL, OBS_SENSOR = 0, 1
ACTION_ABSOLUTE, ACTION_DELTA = 0, 1

#: Observation scaling: obs = (value - offset) / scale.
V_OFFSET, V_SCALE = 40.0, 20.0
ALT_SCALE, VS_SCALE = 100.0, 20.0

_FULL_OBS = (
    "V",
    "alpha",
    "beta",
    "gamma",
    "sin_phi",
    "cos_phi",
    "sin_theta",
    "cos_theta",
    "p",
    "q",
    "r",
    "altitude_change",
    "vertical_speed",
    "nz",
    "xi",
    "eta",
    "zeta",
    "thrust",
)
_LONG_OBS = (
    "V",
    "alpha",
    "gamma",
    "sin_theta",
    "cos_theta",
    "q",
    "altitude_change",
    "vertical_speed",
    "nz",
    "eta",
    "thrust",
)
#: Without air data (alpha, beta, gamma): what a sensor-only aircraft measures.
_AIR_DATA = ("alpha", "beta", "gamma")

#: Observation entries per (variant, mode), in the order the kernel writes them.
OBS_LAYOUT = {
    (FULL, OBS_FULL): _FULL_OBS,
    (FULL, OBS_SENSOR): tuple(n for n in _FULL_OBS if n not in _AIR_DATA),
    (LONGITUDINAL, OBS_FULL): _LONG_OBS,
    (LONGITUDINAL, OBS_SENSOR): tuple(n for n in _LONG_OBS if n not in _AIR_DATA),
}


def stacked_names(names: tuple[str, ...], frames: int) -> tuple[str, ...]:
    """The observation names with ``frames`` frames (``observation_history``): the newest
    frame's names, then each earlier frame's with the age in agent steps (``alpha_t-1``)."""
    return tuple(names) + tuple(f"{n}_t-{a}" for a in range(1, frames) for n in names)


#: What each observation entry is, with its unit and scaling.
OBS_DESCRIPTION = {
    "V": f"(V - {V_OFFSET:g}) / {V_SCALE:g}, airspeed V in m/s",
    "alpha": "angle of attack (rad)",
    "beta": "sideslip (rad)",
    "gamma": "flight-path angle (rad)",
    "sin_phi": "sin of the bank angle",
    "cos_phi": "cos of the bank angle",
    "sin_theta": "sin of the pitch angle",
    "cos_theta": "cos of the pitch angle",
    "p": "roll rate (rad/s)",
    "q": "pitch rate (rad/s)",
    "r": "yaw rate (rad/s)",
    "altitude_change": f"altitude change since the reset / {ALT_SCALE:g} m",
    "vertical_speed": f"vertical speed / {VS_SCALE:g} m/s (up positive)",
    "nz": "load factor nz - 1 (g)",
    "xi": "actual aileron (the action scale, -1..1)",
    "eta": "actual elevator (the action scale, -1..1)",
    "zeta": "actual rudder (the action scale, -1..1)",
    "thrust": "thrust (-1 idle .. 1 full)",
}

#: |flight quantity| (SI) beyond which a state counts as non-finite (diverged).
DIVERGED = 1e6
