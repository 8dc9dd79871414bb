"""What the single and the vector env derive from their arguments: argument resolution, the
per-process caches (parameters, aero tables, stall speed, the top equilibrium), :class:`Setup`,
initial states, and the checks and helpers both envs share (reset options, episode metrics)."""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces

from gtm_gym import aero as aero_pkg
from gtm_gym.dynamics import (
    FullModel,
    LongitudinalModel,
    Parameters,
    frames,
    stall_speed,
    trim_level,
)
from gtm_gym.dynamics.kernels import FC, FS, LC, LS
from gtm_gym.dynamics.parameters import P
from gtm_gym.envs import config as config_mod
from gtm_gym.envs import core, layout
from gtm_gym.envs import perturbation as pert
from gtm_gym.envs.layout import (
    CF,
    END,
    END_NAMES,
    EP,
    FULL,
    G_NAMES,
    LONGITUDINAL,
    OBS_LAYOUT,
    TERM_NAMES,
    G,
)
from gtm_gym.envs.scenarios import InitialCondition, Sampler
from gtm_gym.envs.state_keys import START_STATE_KEYS, canonical_state

#: The keys of a start state (``reset(options={"state": ...})``, ``info["initial_condition"]``):
#: the one scheme of :mod:`gtm_gym.envs.state_keys`, which also lists the accepted aliases.
STATE_KEYS = START_STATE_KEYS
assert len(G_NAMES) == G.N and len(TERM_NAMES) == layout.TERM.N
_RUNNING, _TIME_LIMIT = int(END.RUNNING), int(END.TIME_LIMIT)
# Redraws of an initial state before a reset gives up. The 2018 fit rejects about 93 % of spiral
# draws (its pitch damping turns the turn's pitch rate into |nz| > 2.5 g), more under strong
# randomisation: 1000 keeps a failed reset below 1e-9 per episode there.
MAX_DRAWS = 1000
# With perturbations, a drawn aircraft may be unable to fly an upset at all (a strongly
# randomised 2018-fit aircraft and the spiral): after this many failed states, draw another.
STATE_DRAWS_PER_PERTURBATION = 100
# Longitudinal environments use the 6-DoF table in symmetric flight; this name selects the
# separate Section III fit of the report instead (it has no pitch damping).
REPORT_LONGITUDINAL = "report-longitudinal"


@functools.lru_cache(maxsize=16)
def _params(name: str) -> Parameters:
    return Parameters.named(name)


@functools.lru_cache(maxsize=16)
def _aero(name: str, blend_width_rad: float):  # an AeroModel, or a LongitudinalAeroModel
    if name == REPORT_LONGITUDINAL:
        return aero_pkg.load_longitudinal(blend_width_rad=blend_width_rad)
    return aero_pkg.load(name, blend_width_rad=blend_width_rad)


def resolve_params_name(aero_name: str, params_name: str | None) -> str:
    """The parameter set in use: as given, else the one the aero model is meant for."""
    if params_name is not None:
        return params_name
    if aero_name == REPORT_LONGITUDINAL:
        return "seed"
    return aero_pkg.model.default_params_name(aero_name)


@functools.lru_cache(maxsize=16)
def stall_speed_mps(aero_name: str, params_name: str) -> float:
    """1-g stall speed of the model (:func:`gtm_gym.dynamics.stall_speed`), cached per process."""
    cls = LongitudinalModel if aero_name == REPORT_LONGITUDINAL else FullModel
    return stall_speed(cls(_aero(aero_name, 0.0), _params(params_name)))[0]


@functools.lru_cache(maxsize=512)
def _top_equilibrium(
    aero_name: str, params_name: str, blend_width_rad: float, eta_deg: float, throttle: float
) -> tuple[float, float, float] | None:
    """The highest-alpha symmetric equilibrium above alpha0, or None (cached per process)."""
    from gtm_gym.dynamics.trim import equilibria

    params = _params(params_name)
    model = FullModel(_aero(aero_name, blend_width_rad), params)
    thrust = params.thrust_idle_n + throttle * (params.thrust_max_n - params.thrust_idle_n)
    eqs = [
        q for q in equilibria(model, math.radians(eta_deg), thrust) if q.alpha > model.aero.alpha0
    ]
    if not eqs:
        return None
    top = max(eqs, key=lambda q: q.alpha)
    return (float(top.alpha), float(top.V), float(top.gamma))


class Setup:
    """Everything both the single and the vector env derive from a configuration."""

    def __init__(
        self, variant: str, config: str | os.PathLike | Mapping | None, kwargs: Mapping[str, Any]
    ) -> None:
        self.variant = variant
        self.kind = FULL if variant == "full" else LONGITUDINAL
        self.cfg = cfg = config_mod.resolve(config, kwargs)
        self.aero_names = names = pert.aero_names(cfg["aero"])
        if variant == "full" and REPORT_LONGITUDINAL in names:
            raise config_mod.ConfigError(
                f"aero={REPORT_LONGITUDINAL!r} is only for the longitudinal environment"
            )
        if len(names) > 1 and REPORT_LONGITUDINAL in names:
            raise config_mod.ConfigError(
                f"aero: {REPORT_LONGITUDINAL!r} (another table layout) cannot be in a list"
            )
        # each model flies the parameter set it is meant for unless params= is given
        self.params_names = [resolve_params_name(n, cfg["params"]) for n in names]
        self.params_name = self.params_names[0]
        params = _params(self.params_name)
        model_cls = FullModel if self.kind == FULL else LongitudinalModel
        self.models = []
        for name, pname in zip(names, self.params_names, strict=True):
            try:
                aero = _aero(name, math.radians(cfg["blend_width_deg"]))
            except ValueError as e:
                raise config_mod.ConfigError(f"aero: {e}") from e
            self.models.append(
                model_cls(
                    aero,
                    _params(pname),
                    surface_lag=cfg["surface_lag"],
                    engine_lag=cfg["engine_lag"],
                    method=cfg["integrator"],
                    dt=1.0 / cfg["physics_hz"],
                )
            )
        self.model = self.models[0]
        self.params = params
        self.n_sub = int(round(cfg["physics_hz"] / cfg["agent_hz"]))
        self.dt_agent = 1.0 / cfg["agent_hz"]
        self.max_steps = int(round(cfg["max_episode_seconds"] * cfg["agent_hz"]))
        self.stall_speed_mps = stall_speed_mps(names[0], self.params_name)
        self.n_act = 4 if self.kind == FULL else 2
        obs_mode = layout.OBS_FULL if cfg["observation"] == "full" else layout.OBS_SENSOR
        self.frame_names = OBS_LAYOUT[(self.kind, obs_mode)]
        self.frames = int(cfg["observation_history"])
        self.obs_names = layout.stacked_names(self.frame_names, self.frames)
        self.n_state = FS.N if self.kind == FULL else LS.N
        self.n_ctrl = FC.N if self.kind == FULL else LC.N
        self.cfg_array = self._cfg_array(obs_mode)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self.n_act,), dtype=np.float32)
        self.observation_space = spaces.Box(
            -np.inf, np.inf, shape=(len(self.obs_names),), dtype=np.float32
        )
        self.weights = config_mod.reward_weights(cfg)
        m = self.model
        self._robustness(cfg)
        # the step's constants, packed once (see core.pack_constants)
        self.si, self.sf = core.pack_constants(
            self.kind,
            m.par,
            m.aero.ints,
            m.aero.vals,
            m.dints,
            m.dvals,
            m.aero.alpha0,
            m.aero.blend_width_rad,
            getattr(m, "six_dof", True),
            not m.surface_lag,
            not m.engine_lag,
            m.dt,
            self.n_sub,
            m.method_id,
            self.cfg_array,
            wind=self.wind,
            turbulent=self.turbulence is not None,
            noise_sd=None if self.sensor is None else self.sensor[0],
            delay=self.delay,
            n_obs=len(self.frame_names),
            frames=self.frames,
            models=tuple(
                (q.aero.ints, q.aero.vals, q.dints, q.dvals, q.aero.alpha0) for q in self.models
            )
            if self.per_table
            else (),
        )
        # the per-episode perturbation draws, batched over the resetting aircraft
        self.episodes = pert.EpisodeDraws(
            self.models,
            names,
            self.kind,
            self.ranges,
            self.classes,
            self.stall_speeds,
            self.speed_min_factor,
            self.wind,
            self.turbulence,
            self.sensor,
            self.per_table,
            int(self.si[core.SI.TAB_VMAX]),
        )

    def _robustness(self, cfg: dict) -> None:
        """The perturbation arguments (validated by config.resolve), see gtm_gym.envs.
        perturbation."""
        self.wind = pert.wind_constants(cfg["wind"])
        self.wind_ned: tuple[float, float, float] | None = None
        if self.wind is not None:
            wn, we, wd = self.wind[:3].tolist()
            self.wind_ned = (wn, we, wd)
        self.turbulence = pert.turbulence_spec(cfg["turbulence"])
        self.sensor = pert.sensor_spec(cfg["sensor_noise"])
        self.delay = int(cfg["observation_delay_steps"])
        self.ranges = pert.randomize_ranges(cfg["randomize"])
        aero_random = any(k.startswith("aero_") for k in self.ranges or ())
        self.per_table = len(self.models) > 1 or aero_random
        self.perturbed = (
            self.wind is not None
            or self.turbulence is not None
            or self.sensor is not None
            or self.delay > 0
            or bool(self.ranges)
            or len(self.models) > 1
        )
        self.stall_speeds = [
            stall_speed_mps(n, q) for n, q in zip(self.aero_names, self.params_names, strict=True)
        ]
        self.classes = [
            pert.monomial_classes(q.aero.ints, q.aero.table.variables) for q in self.models
        ]
        self.speed_min_factor = cfg["success"]["speed_min_factor"]

    def _cfg_array(self, obs_mode: int) -> np.ndarray:
        cfg = self.cfg
        s, f = cfg["success"], cfg["failure"]
        env = self.model.aero.envelope
        a = np.zeros(CF.N)
        a[CF.KIND] = self.kind
        a[CF.OBS_MODE] = obs_mode
        a[CF.ACTION_MODE] = layout.ACTION_DELTA if cfg["action_mode"] == "delta" else 0
        a[CF.MAX_STEPS] = self.max_steps
        a[CF.DT_AGENT] = self.dt_agent
        a[CF.S_ALPHA] = math.radians(s["alpha_max_deg"])
        a[CF.S_BANK] = math.radians(s["bank_max_deg"])
        a[CF.S_GAMMA] = math.radians(s["gamma_min_deg"])
        a[CF.S_PITCH] = math.radians(s["pitch_max_deg"])
        a[CF.S_RATE] = math.radians(s["rate_max_dps"])
        a[CF.S_SPEED] = s["speed_min_factor"] * self.stall_speed_mps
        a[CF.S_HOLD] = s["hold_s"]
        a[CF.F_ALT_FLOOR] = f["altitude_floor_m"]
        a[CF.F_NZ_MIN] = f["nz_min"]
        a[CF.F_NZ_MAX] = f["nz_max"]
        a[CF.F_OVERSPEED] = f["overspeed_mps"]
        a[CF.E_ALPHA_MIN : CF.E_ALPHA_MIN + 6] = env.as_array()
        a[CF.W0 : CF.W0 + layout.TERM.N] = [config_mod.reward_weights(cfg)[t] for t in TERM_NAMES]
        a[CF.DELTA_SURFACE_RATE] = math.radians(cfg["delta_surface_rate_dps"])
        a[CF.DELTA_THROTTLE_RATE] = cfg["delta_throttle_rate"]
        return a

    # ------------------------------------------------------------ initial states
    def thrust(self, throttle: float) -> float:
        p = self.params
        return p.thrust_idle_n + throttle * (p.thrust_max_n - p.thrust_idle_n)

    def equilibrium(self, eta: float, throttle: float) -> tuple[float, float, float]:
        """(alpha, V, gamma) of the highest-alpha equilibrium, interpolated on a 1-deg eta grid."""
        lo = math.floor(math.degrees(eta))
        rows = [
            _top_equilibrium(
                self.aero_names[0],
                self.params_name,
                self.model.aero.blend_width_rad,
                float(d),
                round(throttle, 6),
            )
            for d in (lo, lo + 1)
        ]
        below, above = rows
        if below is None or above is None:
            raise ValueError(f"no high-alpha equilibrium near eta = {math.degrees(eta):.1f} deg")
        w = math.degrees(eta) - lo
        (a0, v0, g0), (a1, v1, g1) = below, above
        return ((1.0 - w) * a0 + w * a1, (1.0 - w) * v0 + w * v1, (1.0 - w) * g0 + w * g1)

    def build(
        self, ic: InitialCondition, par: np.ndarray | None = None
    ) -> tuple[np.ndarray, list, list]:
        """(state, commands, unit actions of the held commands) for an initial condition;
        ``par``: this episode's (randomised) parameter array, else the nominal ones.

        Plain Python on scalars: resets are frequent and numpy is slow on tiny arrays.
        """
        p = self.params
        if par is None:
            thrust = self.thrust(ic.throttle)
            engine_a0 = p.engine_a0
        else:
            t_idle, t_max = float(par[P.T_IDLE]), float(par[P.T_MAX])
            thrust = t_idle + ic.throttle * (t_max - t_idle)
            engine_a0 = float(par[P.ENG_A0])
        if self.kind == FULL:
            x = _full_state(ic, thrust, engine_a0)
            u = [ic.xi_rad, ic.eta_rad, ic.zeta_rad, thrust]
            a = [
                _unit(ic.xi_rad, p.xi_min_rad, p.xi_max_rad),
                _unit(ic.eta_rad, p.eta_min_rad, p.eta_max_rad),
                _unit(ic.zeta_rad, p.zeta_min_rad, p.zeta_max_rad),
            ]
        else:
            x = np.zeros(LS.N)
            x[LS.V] = ic.V_mps
            x[LS.GAMMA] = ic.theta_rad - ic.alpha_rad
            x[LS.Q] = ic.q_rad_s
            x[LS.THETA] = ic.theta_rad
            x[LS.ALT] = ic.altitude_m
            x[LS.ETA] = ic.eta_rad
            x[LS.ENG1] = thrust / engine_a0
            u = [ic.eta_rad, thrust]
            a = [_unit(ic.eta_rad, p.eta_min_rad, p.eta_max_rad)]
        a.append(min(1.0, max(-1.0, 2.0 * ic.throttle - 1.0)))
        return x, u, a

    def initial_condition_from(self, state: dict) -> InitialCondition:
        """The start state of ``reset(options={"state": ...})``: keys of the one scheme
        (:mod:`gtm_gym.envs.state_keys`: ``V_mps``, ``alpha_rad`` or ``alpha_deg``, ...; the
        short names ``V``, ``alpha``, ... as aliases), unset ones from a wings-level default."""
        given = canonical_state(state)
        d: dict[str, float] = {
            "V_mps": 35.0,
            "alpha_rad": 0.05,
            "beta_rad": 0.0,
            "phi_rad": 0.0,
            "theta_rad": given.get("alpha_rad", 0.05),
            "psi_rad": 0.0,
            "p_rad_s": 0.0,
            "q_rad_s": 0.0,
            "r_rad_s": 0.0,
            "altitude_m": 1000.0,
            "xi_rad": 0.0,
            "eta_rad": 0.0,
            "zeta_rad": 0.0,
            "throttle": 0.3,
        }
        d.update(given)
        if not 0.0 <= d["throttle"] <= 1.0:
            raise ValueError(f"options['state']['throttle'] must be in [0, 1], got {d['throttle']}")
        if d["V_mps"] <= 0:
            raise ValueError(f"options['state']['V_mps'] must be > 0 m/s, got {d['V_mps']}")
        return InitialCondition(scenario="custom", **d)


def trimmed_level_start(
    model: FullModel | LongitudinalModel, speed_mps: float, gamma_rad: float = 0.0
) -> tuple[dict[str, float], np.ndarray]:
    """Steady wings-level flight of ``model`` at ``speed_mps`` and flight-path angle
    ``gamma_rad``: ``(state, action)``, the start state for ``reset(options={"state":
    state})`` and the ``action_mode="absolute"`` action that holds its elevator and throttle
    (``[xi, eta, zeta, throttle]`` for a :class:`FullModel`, ``[eta, throttle]`` for a
    :class:`LongitudinalModel`; with ``action_mode="delta"`` zeros hold them).

    Raises :class:`gtm_gym.dynamics.TrimError` where no trim exists (below the stall speed)
    and ``ValueError`` where the trim needs thrust or elevator beyond the limits.

    Trim the model the env flies: ``env.unwrapped.episode_model()[0]`` after a reset (the
    drawn aircraft of a perturbed episode). ``LongitudinalModel()`` with no arguments is the
    report's separate Section III fit, not what the longitudinal env flies."""
    p = model.params
    t = trim_level(model, speed_mps, gamma_rad)
    if not t.feasible:
        # name only what is out of range (both when both are)
        needs = []
        if "thrust" in t.limits_exceeded:
            needs.append(
                f"thrust {t.thrust_n:.2f} N (allowed [{p.thrust_idle_n}, {p.thrust_max_n}])"
            )
        if "eta" in t.limits_exceeded:
            needs.append(
                f"eta {math.degrees(t.eta):.2f} deg (allowed [{math.degrees(p.eta_min_rad):.1f}, "
                f"{math.degrees(p.eta_max_rad):.1f}])"
            )
        raise ValueError(
            f"trimmed_level_start: speed_mps={speed_mps}, gamma_rad={gamma_rad} needs "
            + " and ".join(needs)
        )
    throttle = (t.thrust_n - p.thrust_idle_n) / (p.thrust_max_n - p.thrust_idle_n)
    state = {
        "V_mps": float(speed_mps),
        "alpha_rad": float(t.alpha),
        "theta_rad": float(t.alpha + gamma_rad),
        "eta_rad": float(t.eta),
        "throttle": float(throttle),
    }
    eta_action = _unit(t.eta, p.eta_min_rad, p.eta_max_rad)
    throttle_action = 2.0 * throttle - 1.0
    if isinstance(model, FullModel):
        action = [0.0, eta_action, 0.0, throttle_action]
    else:
        action = [eta_action, throttle_action]
    return state, np.array(action, dtype=np.float32)


def _unit(deflection: float, lo: float, hi: float) -> float:
    """Deflection -> action scale ([-1, 1], 0 -> 0), the inverse of the action map."""
    a = deflection / hi if deflection >= 0 else -deflection / lo
    return min(1.0, max(-1.0, a))


def _full_state(ic: InitialCondition, thrust: float, engine_a0: float) -> np.ndarray:
    """FullModel.state for one aircraft without numpy broadcasting (resets are frequent)."""
    x = np.zeros(FS.N)
    ca, sa, cb, sb = (
        math.cos(ic.alpha_rad),
        math.sin(ic.alpha_rad),
        math.cos(ic.beta_rad),
        math.sin(ic.beta_rad),
    )
    x[FS.ALT] = ic.altitude_m
    x[FS.U] = ic.V_mps * ca * cb
    x[FS.V] = ic.V_mps * sb
    x[FS.W] = ic.V_mps * sa * cb
    x[FS.Q0 : FS.Q3 + 1] = frames.quaternion_from_euler_scalar.py_func(
        ic.phi_rad, ic.theta_rad, ic.psi_rad
    )
    x[FS.P], x[FS.Q], x[FS.R] = ic.p_rad_s, ic.q_rad_s, ic.r_rad_s
    x[FS.XI], x[FS.ETA], x[FS.ZETA] = ic.xi_rad, ic.eta_rad, ic.zeta_rad
    x[FS.ENG1] = thrust / engine_a0
    return x


def episode_metrics(ep: np.ndarray, g: np.ndarray, code: int, n_act: int) -> dict:
    t = float(ep[EP.T])
    return {
        "recovered": bool(code == END.SUCCESS),
        "time_to_recover_s": float(ep[EP.T_RECOVER]) if code == END.SUCCESS else float("nan"),
        "altitude_loss_m": float(ep[EP.ALT0] - ep[EP.ALT_MIN]),
        "peak_alpha_deg": math.degrees(ep[EP.PEAK_ALPHA]),
        "nz_min": float(ep[EP.NZ_MIN]),
        "nz_max": float(ep[EP.NZ_MAX]),
        "control_activity": float(ep[EP.ACTIVITY]) / max(t, 1e-9) / n_act,
        "duration_s": t,
        "termination_reason": END_NAMES[code],
    }


def check_scenario(value: Any) -> str:
    """A scenario option: a name or the path of a scenario YAML file."""
    if not isinstance(value, (str, os.PathLike)) or not os.fspath(value):
        raise config_mod.ConfigError(
            "options['scenario'] must be a scenario name or the path of a scenario YAML file, "
            f"got {value!r}"
        )
    return os.fspath(value)


def check_curriculum(value: Any) -> float:
    if (
        not config_mod.is_number(value)
        or not math.isfinite(float(value))
        or not 0.0 <= value <= 1.0
    ):
        raise config_mod.ConfigError(
            f"options['curriculum'] must be a number in [0, 1], got {value!r}"
        )
    return float(value)


def reset_options(options: Any, allowed: tuple[str, ...], variant: str, equilibrium: Any) -> dict:
    """The checked reset ``options`` of the single and the vector env, before anything
    changes: a dict of the ``allowed`` keys; "scenario" becomes (name, Sampler),
    "curriculum" a float in [0, 1]; other keys are left to the caller."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise ValueError(f"reset options must be a dict, got {type(options).__name__}")
    options = dict(options)
    unknown = set(options) - set(allowed)
    if unknown:
        raise ValueError(
            f"reset options: unknown keys {sorted(unknown)}; allowed {', '.join(allowed)}"
        )
    if "scenario" in options:
        name = check_scenario(options["scenario"])
        options["scenario"] = (name, Sampler(name, variant, equilibrium))
    if "curriculum" in options:
        options["curriculum"] = check_curriculum(options["curriculum"])
    return options
