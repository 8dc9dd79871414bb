"""GTMStallRecovery-v0 and GTMStallRecoveryLongitudinal-v0: the environments."""

from __future__ import annotations

import copy
import functools
import math
import os
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from gtm_gym import aero as aero_pkg
from gtm_gym.dynamics import FullModel, LongitudinalModel, Parameters, frames, stall_speed
from gtm_gym.dynamics.kernels import FC, FS, LC, LS
from gtm_gym.dynamics.parameters import P
from gtm_gym.envs import config as config_mod
from gtm_gym.envs import core, layout
from gtm_gym.envs import perturbation as pert
from gtm_gym.envs.docs import ENV_DOC as _DOC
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
from gtm_gym.envs.views import COMMAND_NAMES, EpisodeStatus, read_only

STATE_KEYS = ("V", "alpha", "beta", "phi", "theta", "psi", "p", "q", "r", "altitude", "xi",
              "eta", "zeta", "throttle")  # fmt: skip
assert len(G_NAMES) == G.N and len(TERM_NAMES) == layout.TERM.N
_RUNNING, _TIME_LIMIT = int(END.RUNNING), int(END.TIME_LIMIT)
# Redraws of an initial state before a reset gives up. The 2018 fit rejects about 93 % of spiral
# draws (its pitch damping turns the turn's pitch rate into |nz| > 2.5 g), more under strong
# randomisation: 1000 keeps a failed reset below 1e-9 per episode there.
MAX_DRAWS = 1000
# With perturbations, a drawn aircraft may be unable to fly an upset at all (a strongly
# randomised 2018-fit aircraft and the spiral): after this many failed states, draw another.
STATE_DRAWS_PER_PERTURBATION = 100
PARALLEL_MIN_ENVS = 256
# Longitudinal environments use the 6-DoF table in symmetric flight; this name selects the
# separate Section III fit of the report instead (it has no pitch damping).
REPORT_LONGITUDINAL = "report-longitudinal"


@functools.lru_cache(maxsize=16)
def _params(name: str) -> Parameters:
    return Parameters.named(name)


@functools.lru_cache(maxsize=16)
def _aero(name: str, blend_width_rad: float):
    if name == REPORT_LONGITUDINAL:
        return aero_pkg.load_longitudinal(blend_width_rad=blend_width_rad)
    return aero_pkg.load(name, blend_width_rad=blend_width_rad)


def _params_name(aero_name: str, params_name: str | None) -> str:
    """The parameter set in use: as given, else the one the aero model is meant for."""
    if params_name is not None:
        return params_name
    if aero_name == REPORT_LONGITUDINAL:
        return "seed"
    return aero_pkg.model.default_params_name(aero_name)


@functools.lru_cache(maxsize=16)
def _stall_speed(aero_name: str, params_name: str) -> float:
    """1-g stall speed of the model (:func:`gtm_gym.dynamics.stall_speed`), cached per process."""
    cls = LongitudinalModel if aero_name == REPORT_LONGITUDINAL else FullModel
    return stall_speed(cls(_aero(aero_name, 0.0), _params(params_name)))[0]


@functools.lru_cache(maxsize=512)
def _top_equilibrium(aero_name: str, params_name: str, blend_width_rad: float, eta_deg: float,
                     throttle: float) -> tuple[float, float, float] | None:  # fmt: skip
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


class _Setup:
    """Everything both the single and the vector env derive from a configuration."""

    def __init__(self, variant: str, config, kwargs: dict) -> None:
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
        self.params_names = [_params_name(n, cfg["params"]) for n in names]
        self.params_name = self.params_names[0]
        params = _params(self.params_name)
        model_cls = FullModel if self.kind == FULL else LongitudinalModel
        self.models = []
        for name, pname in zip(names, self.params_names, strict=True):
            try:
                aero = _aero(name, math.radians(cfg["blend_width_deg"]))
            except ValueError as e:
                raise config_mod.ConfigError(f"aero: {e}") from e
            self.models.append(model_cls(
                aero, _params(pname), surface_lag=cfg["surface_lag"],
                engine_lag=cfg["engine_lag"], method=cfg["integrator"],
                dt=1.0 / cfg["physics_hz"],
            ))  # fmt: skip
        self.model = self.models[0]
        self.params = params
        self.n_sub = int(round(cfg["physics_hz"] / cfg["agent_hz"]))
        self.dt_agent = 1.0 / cfg["agent_hz"]
        self.max_steps = int(round(cfg["max_episode_seconds"] * cfg["agent_hz"]))
        self.stall_speed_mps = _stall_speed(names[0], self.params_name)
        self.n_act = 4 if self.kind == FULL else 2
        obs_mode = layout.OBS_FULL if cfg["observation"] == "full" else layout.OBS_SENSOR
        self.obs_names = OBS_LAYOUT[(self.kind, obs_mode)]
        self.n_state = FS.N if self.kind == FULL else LS.N
        self.n_ctrl = FC.N if self.kind == FULL else LC.N
        self.cfg_array = self._cfg_array(obs_mode)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self.n_act,), dtype=np.float32)
        self.observation_space = spaces.Box(
            -np.inf, np.inf, shape=(len(self.obs_names),), dtype=np.float32
        )
        self.weights = config_mod.reward_weights(cfg)
        m = self.model
        self._robustness(cfg, len(self.obs_names))
        # the step's constants, packed once (see core.pack_constants)
        self.si, self.sf = core.pack_constants(
            self.kind, m.par, m.aero.ints, m.aero.vals, m.dints, m.dvals, m.aero.alpha0,
            m.aero.blend_width_rad, getattr(m, "six_dof", True), not m.surface_lag,
            not m.engine_lag, m.dt, self.n_sub, m.method_id, self.cfg_array,
            wind=self.wind, turbulent=self.turbulence is not None,
            noise_sd=None if self.sensor is None else self.sensor[0],
            delay=self.delay, n_obs=len(self.obs_names),
            models=tuple((q.aero.ints, q.aero.vals, q.dints, q.dvals, q.aero.alpha0)
                         for q in self.models) if self.per_table else (),
        )  # fmt: skip

    def _robustness(self, cfg: dict, n_obs: int) -> None:
        """The perturbation arguments (validated by config.resolve), see gtm_gym.envs.
        perturbation."""
        self.wind = pert.wind_constants(cfg["wind"])
        self.wind_ned = None if self.wind is None else tuple(self.wind[:3].tolist())
        self.turbulence = pert.turbulence_spec(cfg["turbulence"])
        self.sensor = pert.sensor_spec(cfg["sensor_noise"])
        self.delay = int(cfg["observation_delay_steps"])
        self.ranges = pert.randomize_ranges(cfg["randomize"])
        aero_random = bool(self.ranges) and any(k.startswith("aero_") for k in self.ranges)
        self.per_table = len(self.models) > 1 or aero_random
        self.perturbed = (
            self.wind is not None or self.turbulence is not None or self.sensor is not None
            or self.delay > 0 or bool(self.ranges) or len(self.models) > 1
        )  # fmt: skip
        self.stall_speeds = [
            _stall_speed(n, q) for n, q in zip(self.aero_names, self.params_names, strict=True)
        ]
        self.classes = [
            pert.monomial_classes(q.aero.ints, q.aero.table.variables) for q in self.models
        ]
        self.param_draw = pert.ParameterDraw(self.ranges)
        self.speed_min_factor = cfg["success"]["speed_min_factor"]
        self.scalers = [
            pert.TableScaler(q, c, q.aero.table.outputs)
            for q, c in zip(self.models, self.classes, strict=True)
        ]

    # ------------------------------------------------------------ perturbations
    def draw(self, rng: np.random.Generator) -> dict:
        """One episode's perturbation draws (in a fixed order from ``rng``)."""
        params = self.param_draw(rng)
        model = int(rng.integers(len(self.models))) if len(self.models) > 1 else 0
        key = int(rng.integers(0, 2**52)) if (self.turbulence or self.sensor is not None) else 0
        bias = (
            rng.standard_normal(core.N_NOISE) * self.sensor[1]
            if self.sensor is not None
            else np.zeros(core.N_NOISE)
        )
        q = self.models[model]
        par = pert.apply_parameters(q.par, params)
        # the aero scale factors; the scaled tables are written straight into the row
        tab = self.scalers[model].factors(params) if self.per_table else None
        return {"params": params, "model": model, "key": key, "bias": bias, "par": par,
                "tab": tab}  # fmt: skip

    def write_row(self, env, i: int, d: dict, ic: InitialCondition) -> dict:
        """Write an episode's draws into row ``i`` of ``env``'s buffer; returns the
        info["perturbation"] of the episode."""
        env._PAR[i] = d["par"]
        if d["tab"] is not None:
            sc = self.scalers[d["model"]]
            vmax = int(self.si[core.SI.TAB_VMAX])
            row = env._TAB[i]
            sc.write(d["tab"], row[: len(sc.vals)], row[vmax : vmax + len(sc.dvals)])
        # the row in a list first, then one copy (numpy is slow on single elements)
        T = pert.atm.T
        pt = [0.0] * core.PT.N
        pt[T.KEY] = d["key"]
        pt[T.H_REF] = ic.altitude
        pt[T.GON : T.GON + pert.MAX_GUSTS] = [-1.0] * pert.MAX_GUSTS
        info: dict = {}
        if d["params"]:
            info["parameters"] = dict(d["params"])
        if len(self.models) > 1:
            info["aero"] = self.aero_names[d["model"]]
        if self.turbulence is not None:
            tv = pert.turbulence_values(self.turbulence, ic.altitude, float(d["par"][P.B]))
            pt[T.SU], pt[T.SV], pt[T.SW] = tv["sigma_u_mps"], tv["sigma_v_mps"], tv["sigma_w_mps"]
            pt[T.LU], pt[T.LV], pt[T.LW] = tv["length_u_m"], tv["length_v_m"], tv["length_w_m"]
            pt[T.SP] = tv["sigma_p_rad_s"]
            info["turbulence"] = tv
        if self.sensor is not None:
            bias = d["bias"].tolist()
            pt[core.PT.BIAS : core.PT.BIAS + core.N_NOISE] = bias
            info["sensor_bias"] = dict(zip(core.NOISE_CHANNELS, bias, strict=True))
        pt[core.PT.MODEL] = d["model"]
        pt[core.PT.SPEED_MIN] = (
            self.speed_min_factor * self.stall_speeds[d["model"]] * pert.stall_factor(d["params"])
        )
        env._PT[i] = pt
        return info

    def add_wind(self, x: np.ndarray) -> None:
        """Initial conditions are relative to the air: add the steady wind at the start."""
        if self.wind is None:
            return
        wn, we, wd = self.wind_ned
        if self.kind == FULL:
            R = frames.dcm_from_quaternion(x[FS.Q0 : FS.Q3 + 1])
            x[FS.U : FS.W + 1] += R.T @ np.array([wn, we, wd])
        else:
            vx = x[LS.V] * math.cos(x[LS.GAMMA]) + wn
            vz = x[LS.V] * math.sin(x[LS.GAMMA]) - wd
            x[LS.V] = math.hypot(vx, vz)
            x[LS.GAMMA] = math.atan2(vz, vx)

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
        a[CF.W0 : CF.W0 + 9] = [config_mod.reward_weights(cfg)[t] for t in TERM_NAMES]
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
            )  # fmt: skip
            for d in (lo, lo + 1)
        ]
        if any(r is None for r in rows):
            raise ValueError(f"no high-alpha equilibrium near eta = {math.degrees(eta):.1f} deg")
        w = math.degrees(eta) - lo
        return tuple((1.0 - w) * a + w * b for a, b in zip(rows[0], rows[1], strict=True))

    def build(self, ic: InitialCondition, par: np.ndarray | None = None
              ) -> tuple[np.ndarray, list, list]:  # fmt: skip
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
            u = [ic.xi, ic.eta, ic.zeta, thrust]
            a = [
                _unit(ic.xi, p.xi_min_rad, p.xi_max_rad),
                _unit(ic.eta, p.eta_min_rad, p.eta_max_rad),
                _unit(ic.zeta, p.zeta_min_rad, p.zeta_max_rad),
            ]
        else:
            x = np.zeros(LS.N)
            x[LS.V] = ic.V
            x[LS.GAMMA] = ic.theta - ic.alpha
            x[LS.Q] = ic.q
            x[LS.THETA] = ic.theta
            x[LS.ALT] = ic.altitude
            x[LS.ETA] = ic.eta
            x[LS.ENG1] = thrust / engine_a0
            u = [ic.eta, thrust]
            a = [_unit(ic.eta, p.eta_min_rad, p.eta_max_rad)]
        a.append(min(1.0, max(-1.0, 2.0 * ic.throttle - 1.0)))
        return x, u, a

    def initial_condition_from(self, state: dict) -> InitialCondition:
        if not isinstance(state, dict):
            raise ValueError(f"options['state'] must be a dict of {STATE_KEYS}")
        unknown = set(state) - set(STATE_KEYS)
        if unknown:
            raise ValueError(
                f"options['state']: unknown keys {sorted(unknown)}; allowed {STATE_KEYS}"
            )
        d = {"V": 35.0, "alpha": 0.05, "beta": 0.0, "phi": 0.0, "theta": None, "psi": 0.0,
             "p": 0.0, "q": 0.0, "r": 0.0, "altitude": 1000.0, "xi": 0.0, "eta": 0.0,
             "zeta": 0.0, "throttle": 0.3}  # fmt: skip
        d.update(state)
        if d["theta"] is None:
            d["theta"] = d["alpha"]
        for k, v in d.items():
            if not config_mod._is_number(v) or not math.isfinite(float(v)):
                raise ValueError(f"options['state'][{k!r}] must be a finite number, got {v!r}")
        if not 0.0 <= d["throttle"] <= 1.0:
            raise ValueError(f"options['state']['throttle'] must be in [0, 1], got {d['throttle']}")
        if d["V"] <= 0:
            raise ValueError(f"options['state']['V'] must be > 0 m/s, got {d['V']}")
        return InitialCondition(scenario="custom", **{k: float(v) for k, v in d.items()})


def _unit(deflection: float, lo: float, hi: float) -> float:
    """Deflection -> action scale ([-1, 1], 0 -> 0), the inverse of the action map."""
    a = deflection / hi if deflection >= 0 else -deflection / lo
    return min(1.0, max(-1.0, a))


def _full_state(ic: InitialCondition, thrust: float, engine_a0: float) -> np.ndarray:
    """FullModel.state for one aircraft without numpy broadcasting (resets are frequent)."""
    x = np.zeros(FS.N)
    ca, sa, cb, sb = math.cos(ic.alpha), math.sin(ic.alpha), math.cos(ic.beta), math.sin(ic.beta)
    x[FS.ALT] = ic.altitude
    x[FS.U] = ic.V * ca * cb
    x[FS.V] = ic.V * sb
    x[FS.W] = ic.V * sa * cb
    x[FS.Q0 : FS.Q3 + 1] = frames.quaternion_from_euler_scalar.py_func(ic.phi, ic.theta, ic.psi)
    x[FS.P], x[FS.Q], x[FS.R] = ic.p, ic.q, ic.r
    x[FS.XI], x[FS.ETA], x[FS.ZETA] = ic.xi, ic.eta, ic.zeta
    x[FS.ENG1] = thrust / engine_a0
    return x


def _stack(infos: list[dict], rows, n: int) -> dict:
    """Per-aircraft perturbation infos as the vector env's arrays (rows not listed: NaN /
    empty). Each group of numbers (a dict entry, e.g. the parameters) becomes one
    (keys, n) array whose rows are the entries: one numpy call per group and step rather
    than one per aircraft and key (which cost more than the compiled step)."""
    rows = list(rows)
    out: dict = {}
    if not rows:
        return out
    first = infos[rows[0]]
    if any(infos[i].keys() != first.keys() for i in rows):
        return _stack_general(infos, rows, n)
    for key, value in first.items():
        if isinstance(value, dict):
            names = tuple(value)
            if any(tuple(infos[i][key]) != names for i in rows):
                return _stack_general(infos, rows, n)
            block = np.full((len(names), n), np.nan)
            block[:, rows] = np.array([list(infos[i][key].values()) for i in rows]).T
            out[key] = dict(zip(names, block, strict=True))
        else:
            col = np.full(n, "", dtype=object)
            for i in rows:
                col[i] = infos[i][key]
            out[key] = col
    return out


def _stack_general(infos: list[dict], rows: list, n: int) -> dict:
    """:func:`_stack` for rows whose infos differ in their keys."""
    out: dict = {}
    for i in rows:
        for key, value in infos[i].items():
            if isinstance(value, dict):
                d = out.setdefault(key, {})
                for k, v in value.items():
                    if k not in d:
                        d[k] = np.full(n, np.nan)
                    d[k][i] = v
            else:
                if key not in out:
                    out[key] = np.full(n, "", dtype=object)
                out[key][i] = value
    return out


def _metrics(ep: np.ndarray, g: np.ndarray, code: int, n_act: int) -> dict:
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


def _autoreset_mode(mode: AutoresetMode | str) -> AutoresetMode:
    """An AutoresetMode from the enum, its value ("NextStep") or its name ("next_step")."""
    if isinstance(mode, AutoresetMode):
        return mode
    if isinstance(mode, str):
        key = mode.replace("-", "_").replace(" ", "_").lower()
        for m in AutoresetMode:
            if key in (m.name.lower(), m.value.lower()):
                return m
    allowed = ", ".join(f"{m.name} ({m.value!r})" for m in AutoresetMode)
    raise config_mod.ConfigError(f"autoreset_mode must be one of {allowed}, got {mode!r}")


def _check_scenario(value: Any) -> str:
    """A scenario option: a name or the path of a scenario YAML file."""
    if not isinstance(value, (str, os.PathLike)) or not os.fspath(value):
        raise config_mod.ConfigError(
            "options['scenario'] must be a scenario name or the path of a scenario YAML file, "
            f"got {value!r}"
        )
    return os.fspath(value)


def _check_curriculum(value: Any) -> float:
    if (not config_mod._is_number(value) or not math.isfinite(float(value))
            or not 0.0 <= value <= 1.0):  # fmt: skip
        raise config_mod.ConfigError(
            f"options['curriculum'] must be a number in [0, 1], got {value!r}"
        )
    return float(value)


def reset_options(options: Any, allowed: tuple[str, ...], variant: str,
                  equilibrium: Any) -> dict:  # fmt: skip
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
        name = _check_scenario(options["scenario"])
        options["scenario"] = (name, Sampler(name, variant, equilibrium))
    if "curriculum" in options:
        options["curriculum"] = _check_curriculum(options["curriculum"])
    return options


def _reset_mask(mask, n: int) -> np.ndarray | None:
    """``options["reset_mask"]`` checked as Gymnasium's SyncVectorEnv checks it."""
    if mask is None:
        return None
    if not isinstance(mask, np.ndarray):
        raise TypeError(f"options['reset_mask'] must be a numpy array, got {type(mask)}")
    if mask.shape != (n,):
        raise ValueError(f"options['reset_mask'] must have shape ({n},), got {mask.shape}")
    if mask.dtype != np.bool_:
        raise TypeError(f"options['reset_mask'] must have dtype bool, got {mask.dtype}")
    if not mask.any():
        raise ValueError("options['reset_mask'] must have at least one True value")
    return mask


class _PackedState:
    """Per-aircraft arrays as views of one buffer (the compiled step's calling convention).

    ``_X, _U, _A, _A_prev, _EP, _G, _REW, _TERMS`` are views of ``_buf`` (layout
    :func:`core.state_layout`); ``_OBS`` and ``_CODE`` are separate (other dtypes).
    Views do not survive pickling (numpy copies them), so they are rebuilt from the buffer.

    The public read-only views (:mod:`gtm_gym.envs.views`): ``flight``, ``commands``,
    ``reward_terms`` (rows of ``_G``, ``_U``, ``_TERMS``: one for the single env, all for
    the vector env), built once per binding so reading them costs an attribute lookup.
    """

    # block index in core.state_layout of each view (8: scratch, not viewed)
    _VIEWS = {"_X": 0, "_U": 1, "_A": 2, "_A_prev": 3, "_EP": 4, "_G": 5, "_REW": 6,
              "_TERMS": 7, "_PT": 9, "_PAR": 10, "_TAB": 11, "_HIST": 12}  # fmt: skip
    _STATE_KEYS = ("X", "U", "A_prev", "EP", "G", "OBS", "PT", "PAR", "TAB", "HIST")
    _SINGLE = False  # the public views show row 0 only
    #: names of the ``flight`` and ``reward_terms`` entries (keys of info["flight"] / ...)
    flight_names = G_NAMES
    reward_term_names = TERM_NAMES

    def _allocate(self, n: int) -> None:
        s = self._setup
        self._n_rows = n
        self._buf = np.zeros(int(core.state_layout(s.si, n)[-1]))
        self._OBS = np.zeros((n, len(s.obs_names)), dtype=np.float32)
        self._CODE = np.zeros(n, dtype=np.int64)
        self._bind()
        # every aircraft flies the nominal parameters and success speed until drawn otherwise
        self._PAR[:] = s.model.par
        self._PT[:, core.PT.SPEED_MIN] = s.cfg_array[CF.S_SPEED]

    def _bind(self) -> None:
        s, n = self._setup, self._n_rows
        o = core.state_layout(s.si, n)
        for name, k in self._VIEWS.items():
            block = self._buf[o[k] : o[k + 1]]
            setattr(self, name, block if name == "_REW" else block.reshape(n, -1))
        self._step_args = (s.si, s.sf, self._buf, self._OBS, self._CODE)
        rows = 0 if self._SINGLE else slice(None)
        self._public = tuple(read_only(a[rows]) for a in (self._G, self._U, self._TERMS))

    # attributes a failed reset or set_state must leave as they were (those present)
    _SNAPSHOT_ATTRS = (
        "_sampler", "_scenario_name", "_curriculum", "_ic", "_ics", "_needs_reset", "_started",
        "_rngs", "_np_random", "_np_random_seed", "_prng", "_prngs", "_perturbation", "_pinfo",
        "_ended", "_any_ended",
    )  # fmt: skip

    def _snapshot(self) -> tuple:
        """Everything a reset or set_state changes: the buffer (aircraft, episode, the
        perturbation rows: drawn parameters, turbulence filters, noise generator, tables,
        observation ring), observations, codes, attributes and every generator's state."""
        attrs = {k: copy.copy(self.__dict__[k]) for k in self._SNAPSHOT_ATTRS if k in self.__dict__}
        gens = [attrs.get("_np_random"), attrs.get("_prng"), *(attrs.get("_rngs") or ()),
                *(attrs.get("_prngs") or ())]  # fmt: skip
        states = [(g, copy.deepcopy(g.bit_generator.state)) for g in gens if g is not None]
        return self._buf.copy(), self._OBS.copy(), self._CODE.copy(), attrs, states

    def _restore(self, snap: tuple) -> None:
        buf, obs, code, attrs, states = snap
        self._buf[...] = buf
        self._OBS[...] = obs
        self._CODE[...] = code
        self.__dict__.update(attrs)
        for g, state in states:
            g.bit_generator.state = state

    def _observe(self, rows: np.ndarray, codes: np.ndarray) -> None:
        """Flight quantities, observations and episode start of ``rows``; outcomes -> codes."""
        s = self._setup
        core.observe(s.si, s.sf, self._buf, self._OBS, rows, True, codes)

    # ------------------------------------------------------- public read-only views
    @property
    def flight(self) -> np.ndarray:
        """The current flight quantities (SI units, rad), indexed by :class:`layout.G`.

        A live read-only view: ``(G.N,)`` for the single env, ``(num_envs, G.N)`` for
        the vector env; entry names in ``flight_names``.
        """
        return self._public[0]

    @property
    def commands(self) -> np.ndarray:
        """The current commands after the action map (rad, thrust N); names in
        ``command_names``. A live read-only view (one row, or one per env)."""
        return self._public[1]

    @property
    def reward_terms(self) -> np.ndarray:
        """The last step's reward terms (zero after a reset); names in
        ``reward_term_names``. A live read-only view (one row, or one per env)."""
        return self._public[2]

    @property
    def command_names(self) -> tuple[str, ...]:
        """Names (with units) of the ``commands`` entries."""
        return COMMAND_NAMES[self._setup.variant]

    @property
    def max_steps(self) -> int:
        """Agent steps after which an episode is truncated."""
        return self._setup.max_steps

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        for key in (*self._VIEWS, "_step_args", "_public", "_A0", "_G0", "_TERMS0"):
            state.pop(key, None)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._bind()


class GTMStallRecoveryEnv(_PackedState, gym.Env):
    __doc__ = _DOC
    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 20}
    variant = "full"

    def __init__(self, config=None, **kwargs: Any) -> None:
        self._setup = s = _Setup(self.variant, config, kwargs)
        self.config = s.cfg
        self.render_mode = s.cfg["render_mode"]
        self.metadata = dict(self.metadata, render_fps=int(round(s.cfg["agent_hz"])))
        self.action_space = s.action_space
        self.observation_space = s.observation_space
        self.observation_names = s.obs_names
        self.dt = s.dt_agent
        self._sampler = Sampler(s.cfg["scenario"], self.variant, s.equilibrium)
        self._curriculum = s.cfg["curriculum"]
        self._row0 = np.zeros(1, dtype=np.int64)
        self._code0 = np.zeros(1, dtype=np.int64)
        self._allocate(1)
        self._needs_reset = True
        self._act_shape = (s.n_act,)
        self._scenario_name = s.cfg["scenario"]
        self._ic: InitialCondition | None = None
        self._renderer = None
        self._minimal = s.cfg["info"] == "minimal"
        self._prng: np.random.Generator | None = None  # perturbation draws (if any)
        self._perturbation: dict = {}

    _SINGLE = True

    def _bind(self) -> None:
        super()._bind()
        self._A0, self._G0, self._TERMS0 = self._A[0], self._G[0], self._TERMS[0]

    @property
    def episode(self) -> EpisodeStatus:
        """Time, steps, step limit and initial condition of the current episode."""
        ep = self._EP[0]
        return EpisodeStatus(float(ep[EP.T]), int(ep[EP.STEPS]), self._setup.max_steps, self._ic)

    # --------------------------------------------------------------- gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        # options are checked before anything changes, and a reset that fails anyway (no
        # valid draw, a state outside the envelope) leaves the env exactly as it was
        s = self._setup
        options = reset_options(options, ("scenario", "state", "curriculum"), self.variant,
                                s.equilibrium)  # fmt: skip
        if "state" in options:
            options["state"] = s.initial_condition_from(options["state"])
        snap = self._snapshot()
        try:
            return self._reset(seed, options)
        except BaseException:
            self._restore(snap)
            raise

    def _reset(self, seed: int | None, options: dict):
        super().reset(seed=seed)
        s = self._setup
        if "scenario" in options:
            self._scenario_name, self._sampler = options["scenario"]
        if "curriculum" in options:
            self._curriculum = options["curriculum"]
        draw = None
        if s.perturbed:
            if seed is not None or self._prng is None:
                self._prng = pert.generator(seed)
            draw = s.draw(self._prng)
        if "state" in options:
            ic = options["state"]
            code = self._start(ic, draw)
            if code != END.RUNNING:
                raise ValueError(
                    "options['state'] starts outside the valid envelope or limits: "
                    f"{END_NAMES[code]}"
                )
        else:
            ic = self._draw_start(draw)
        self._needs_reset = False
        if self._minimal:
            return self._OBS[0].copy(), {}
        info = self._info(END.RUNNING)
        info["scenario"] = ic.scenario
        info["initial_condition"] = ic.as_dict()
        if s.perturbed:
            info["perturbation"] = self._perturbation
        return self._OBS[0].copy(), info

    def _draw_start(self, draw) -> InitialCondition:
        """Draw initial conditions until one is valid and start from it (see MAX_DRAWS)."""
        tries = 0
        while True:
            ic = self._sampler.sample(self.np_random, self._curriculum)
            if self._start(ic, draw) == END.RUNNING:
                return ic
            tries += 1
            if tries >= MAX_DRAWS:
                raise RuntimeError(
                    f"scenario {self._scenario_name!r}: no valid draw in {MAX_DRAWS}"
                )
            if self._setup.perturbed and tries % STATE_DRAWS_PER_PERTURBATION == 0:
                draw = self._setup.draw(self._prng)  # this aircraft cannot fly it: another one

    def _start(self, ic: InitialCondition, draw: dict | None = None) -> int:
        s = self._setup
        if draw is None:
            x, u, a = s.build(ic)
        else:
            x, u, a = s.build(ic, draw["par"])
            s.add_wind(x)
            self._perturbation = s.write_row(self, 0, draw, ic)
        self._X[0] = x
        self._U[0] = u
        self._A_prev[0] = a
        self._ic = ic
        self._TERMS[:] = 0.0
        self._observe(self._row0, self._code0)
        return int(self._code0[0])

    def step(self, action):
        if self._needs_reset:
            raise RuntimeError("call reset() before step() (the episode has ended or not started)")
        shape = np.shape(action)
        if shape != self._act_shape:
            raise ValueError(f"action must have shape {self._act_shape}, got {shape}")
        self._A0[:] = action  # converted in place (no float64 copy of the action per step)
        # the kernel checks finiteness and clips before it changes anything
        if core.env_step(*self._step_args) < 0:
            raise ValueError(f"action must be finite, got {action}")
        code = int(self._CODE[0])
        terminated = code != _RUNNING and code != _TIME_LIMIT
        truncated = code == _TIME_LIMIT
        info = {} if self._minimal else self._info(code)
        if terminated or truncated:
            self._needs_reset = True
            info["episode_metrics"] = _metrics(self._EP[0], self._G[0], code, self._setup.n_act)
        if self.render_mode == "human":
            self.render()
        return self._OBS[0].copy(), float(self._REW[0]), terminated, truncated, info

    def _info(self, code: int) -> dict:
        # G_NAMES / TERM_NAMES have the arrays' lengths by construction (checked at import)
        return {
            "termination_reason": END_NAMES[code],
            "time_s": self._EP.item(0, EP.T),
            "flight": dict(zip(G_NAMES, self._G0.tolist())),  # noqa: B905
            "reward_terms": dict(zip(TERM_NAMES, self._TERMS0.tolist())),  # noqa: B905
        }

    # -------------------------------------------------------------- state I/O
    def get_state(self) -> dict:
        """Everything needed to continue this episode exactly (a deep copy): the aircraft,
        the perturbation state (turbulence filters, noise generator, drawn parameters)."""
        state = {key: getattr(self, f"_{key}").copy() for key in self._STATE_KEYS}
        state.update({
            "rng": self.np_random.bit_generator.state, "needs_reset": self._needs_reset,
            "scenario": self._scenario_name, "curriculum": self._curriculum,
            "prng": None if self._prng is None else self._prng.bit_generator.state,
            "perturbation": copy.deepcopy(self._perturbation),
        })  # fmt: skip
        return state

    def set_state(self, state: dict) -> None:
        """Restore a state from :meth:`get_state`; the continuation is bit-identical.

        Everything is checked before anything is written: a bad state raises ``ValueError``
        and leaves the env as it was.
        """
        keys = (*self._STATE_KEYS, "rng", "needs_reset", "scenario", "curriculum", "prng",
                "perturbation")  # fmt: skip
        if not isinstance(state, dict):
            raise ValueError(f"set_state: expected a dict from get_state(), got {type(state)}")
        missing = [k for k in keys if k not in state]
        if missing:
            raise ValueError(f"set_state: missing keys {missing}")
        arrays = {}
        for key in self._STATE_KEYS:
            arr = getattr(self, f"_{key}")
            try:
                value = np.array(state[key], dtype=arr.dtype)
            except (TypeError, ValueError) as e:
                raise ValueError(f"set_state: {key} is not a numeric array: {e}") from e
            if value.shape != arr.shape:
                raise ValueError(f"set_state: {key} has shape {value.shape}, expected {arr.shape}")
            # non-finite values are kept: the next step ends the episode as non_finite
            arrays[key] = value
        name = _check_scenario(state["scenario"])
        sampler = (
            self._sampler
            if name == self._scenario_name
            else Sampler(name, self.variant, self._setup.equilibrium)
        )
        curriculum = _check_curriculum(state["curriculum"])
        if not isinstance(state["needs_reset"], (bool, np.bool_)):
            raise ValueError(f"set_state: needs_reset must be a bool, got {state['needs_reset']!r}")
        rngs = []
        for key in ("rng", "prng"):
            if key == "prng" and state[key] is None:
                rngs.append(None)
                continue
            g = np.random.default_rng()
            try:
                g.bit_generator.state = state[key]
            except (TypeError, ValueError, KeyError) as e:
                raise ValueError(f"set_state: {key} is not a generator state: {e}") from e
            rngs.append(g)
        if not isinstance(state["perturbation"], dict):
            raise ValueError("set_state: perturbation must be a dict (from get_state())")
        # all checked: write
        for key, value in arrays.items():
            getattr(self, f"_{key}")[...] = value
        self._sampler, self._scenario_name, self._curriculum = sampler, name, curriculum
        self.np_random.bit_generator.state = rngs[0].bit_generator.state
        self._needs_reset = bool(state["needs_reset"])
        self._prng = rngs[1]
        self._perturbation = copy.deepcopy(state["perturbation"])

    # -------------------------------------------------------------- rendering
    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode=...")
            return None
        if self._renderer is None:
            from gtm_gym.envs.render import Renderer

            self._renderer = Renderer(self.render_mode, self.variant)
        return self._renderer.render(self._G[0], self._EP[0])

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


class GTMStallRecoveryLongitudinalEnv(GTMStallRecoveryEnv):
    __doc__ = _DOC
    variant = "longitudinal"


class GTMStallRecoveryVectorEnv(_PackedState, gym.vector.VectorEnv):
    """N aircraft stepped in one compiled call; see :class:`GTMStallRecoveryEnv`.

    ``autoreset_mode`` (a ``gymnasium.vector.AutoresetMode`` or its name/value, e.g.
    ``"next_step"``, ``"SameStep"``), as Gymnasium 1.x defines the modes; in
    ``self.autoreset_mode`` and ``metadata["autoreset_mode"]``:

    * ``NEXT_STEP`` (default, Gymnasium's): the step where env i ends returns its last
      observation, with ``episode_metrics``, ``flight`` (keyed by ``G_NAMES``) and
      ``commands`` in ``infos`` (masks ``_episode_metrics``, ``_flight``, ``_commands``). The
      next ``step`` resets env i instead of stepping it (its action is ignored): first
      observation of the new episode, reward 0, terminated and truncated False.
    * ``SAME_STEP``: the step where env i ends already returns the next episode's first
      observation; the last one is in ``infos["final_obs"][i]``, its info in
      ``infos["final_info"]`` (``episode_metrics``, ``flight``, ``commands`` with their
      masks), masks ``_final_obs``, ``_final_info``.
    * ``DISABLED``: as NEXT_STEP at the end, but nothing resets by itself: call
      ``reset(options={"reset_mask": mask})``; stepping an ended env raises RuntimeError.

    ``reset(options={"reset_mask": mask})`` (bool array of shape (num_envs,)) resets only
    the masked envs in any mode. New episodes are drawn from env i's own generator, so env i
    reset with seed s equals a single env reset with seed s + i in every mode.

    ``parallel``: step the aircraft on numba's threads (bit-identical results). Default:
    from 256 aircraft on a multi-core machine; pass ``False`` when a learner shares the
    cores (it measured 2.4 times slower there), ``True`` to force it. Other keyword
    arguments are the single env's.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}
    variant = "full"

    def __init__(self, num_envs: int = 1, max_episode_steps: int | None = None, config=None,
                 parallel: bool | None = None,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 **kwargs: Any) -> None:  # fmt: skip
        if not config_mod.is_integer(num_envs) or num_envs < 1:
            raise config_mod.ConfigError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        num_envs = int(num_envs)
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        self.metadata = dict(type(self).metadata, autoreset_mode=self.autoreset_mode)
        if kwargs.get("render_mode") is not None:
            raise ValueError("the vector env does not render; use a single env or RerunRecorder")
        if max_episode_steps is not None:
            agent_hz = kwargs.get("agent_hz", config_mod.DEFAULTS["agent_hz"])
            kwargs["max_episode_seconds"] = max_episode_steps / agent_hz
        self._setup = s = _Setup(self.variant, config, kwargs)
        self.config = s.cfg
        self.num_envs = n = num_envs
        self.single_action_space = s.action_space
        self.single_observation_space = s.observation_space
        self.action_space = batch_space(s.action_space, n)
        self.observation_space = batch_space(s.observation_space, n)
        self.observation_names = s.obs_names
        self.render_mode = None
        self._allocate(n)  # with a scratch row per aircraft for the threads
        self._rngs = [seeding.np_random(None)[0] for _ in range(n)]
        self._prngs = [pert.generator(None) for _ in range(n)] if s.perturbed else []
        self._pinfo: list[dict] = [{} for _ in range(n)]
        self._ics: list[InitialCondition | None] = [None] * n  # current episodes' draws
        self._sampler = Sampler(s.cfg["scenario"], self.variant, s.equilibrium)
        self._curriculum = s.cfg["curriculum"]
        self._end_names = np.array(END_NAMES)
        self._started = False
        # envs that ended at the last step (NEXT_STEP resets them at the next one)
        self._ended = np.zeros(n, dtype=bool)
        self._any_ended = False
        self._minimal = s.cfg["info"] == "minimal"
        # threads: bit-identical results either way; they pay off for large batches on an
        # otherwise idle machine, and hurt next to a learner on the same cores
        if parallel is None:
            parallel = n >= PARALLEL_MIN_ENVS and (os.cpu_count() or 1) > 1
        self._step_fn = core.env_step_parallel if parallel else core.env_step

    @property
    def ended(self) -> np.ndarray:
        """Per env, read-only: did its episode end on the last step? With NEXT_STEP autoreset
        the next ``step`` resets those envs (and ignores their actions)."""
        return read_only(self._ended)

    @property
    def episode(self) -> EpisodeStatus:
        """Per env: time (read-only view), steps, and initial conditions; the step limit."""
        return EpisodeStatus(
            read_only(self._EP[:, EP.T]),
            self._EP[:, EP.STEPS].astype(np.int64),
            self._setup.max_steps,
            tuple(self._ics),
        )

    def _reset_rows(self, rows) -> None:
        """New episodes for envs ``rows``, each drawn from its own generator (redrawn until
        valid, as the single env does) and observed in one compiled call per round."""
        s = self._setup
        pending = np.asarray(rows, dtype=np.int64)
        draws = {i: s.draw(self._prngs[i]) for i in pending.tolist()} if s.perturbed else {}
        failed = dict.fromkeys(pending.tolist(), 0)
        for _ in range(MAX_DRAWS):
            ics = []
            for i in pending.tolist():
                ic = self._sampler.sample(self._rngs[i], self._curriculum)
                if s.perturbed:
                    x, u, a = s.build(ic, draws[i]["par"])
                    s.add_wind(x)
                    self._pinfo[i] = s.write_row(self, i, draws[i], ic)
                else:
                    x, u, a = s.build(ic)
                self._X[i] = x
                self._U[i] = u
                self._A_prev[i] = a
                ics.append(ic)
            codes = np.empty(pending.size, dtype=np.int64)
            self._observe(pending, codes)
            for i, ic, code in zip(pending.tolist(), ics, codes.tolist(), strict=True):
                if code == _RUNNING:
                    self._ics[i] = ic
            pending = pending[codes != _RUNNING]
            if not pending.size:
                return
            if s.perturbed:  # as the single env: a new aircraft after every 100 failed states
                for i in pending.tolist():
                    failed[i] += 1
                    if failed[i] % STATE_DRAWS_PER_PERTURBATION == 0:
                        draws[i] = s.draw(self._prngs[i])
        raise RuntimeError(f"no valid draw in {MAX_DRAWS}")

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict | None = None):
        """Reset every env, or with ``options={"reset_mask": mask}`` only the masked ones.

        ``seed``: an int s seeds env i with s + i; a list gives one seed (or None) per env.
        """
        options = reset_options(options, ("scenario", "curriculum", "reset_mask"), self.variant,
                                self._setup.equilibrium)  # fmt: skip
        mask = _reset_mask(options.pop("reset_mask", None), self.num_envs)
        seeds: list | None = None
        if seed is not None:
            if not isinstance(seed, (list, tuple)) and not config_mod.is_integer(seed):
                raise ValueError(f"seed must be an integer >= 0 or a list of them, got {seed!r}")
            seeds = (
                list(seed)
                if isinstance(seed, (list, tuple))
                else [int(seed) + i for i in range(self.num_envs)]
            )
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed list must have {self.num_envs} entries")
            bad = [sd for sd in seeds if sd is not None and not (config_mod.is_integer(sd)
                                                                  and sd >= 0)]  # fmt: skip
            if bad:
                raise ValueError(f"seeds must be integers >= 0 (or None), got {bad[0]!r}")
        curriculum = options.get("curriculum", self._curriculum)
        sampler = options["scenario"][1] if "scenario" in options else self._sampler
        # everything validated: change state from here on; a reset that fails anyway (no
        # valid draw) leaves every env as it was
        snap = self._snapshot()
        try:
            return self._reset(seeds, mask, sampler, curriculum)
        except BaseException:
            self._restore(snap)
            raise

    def _reset(self, seeds: list | None, mask: np.ndarray | None, sampler: Sampler,
               curriculum: float):  # fmt: skip
        first = seeds[0] if seeds else None
        super().reset(seed=first if isinstance(first, int) else None)
        rows = np.arange(self.num_envs) if mask is None else np.flatnonzero(mask)
        if seeds is not None:
            for i in rows.tolist():
                if seeds[i] is not None:
                    self._rngs[i] = seeding.np_random(int(seeds[i]))[0]
                    if self._setup.perturbed:
                        self._prngs[i] = pert.generator(int(seeds[i]))
        self._sampler, self._curriculum = sampler, curriculum
        self._TERMS[rows] = 0.0
        self._reset_rows(rows)
        self._ended[rows] = False
        self._any_ended = bool(self._ended.any())
        self._started = True
        infos: dict = {}
        if self._setup.perturbed:
            infos["perturbation"] = _stack(self._pinfo, rows, self.num_envs)
            infos["_perturbation"] = np.zeros(self.num_envs, dtype=bool)
            infos["_perturbation"][rows] = True
        return self._OBS.copy(), infos

    def step(self, actions):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        s = self._setup
        shape = np.shape(actions)
        if shape != (self.num_envs, s.n_act):
            raise ValueError(f"actions must have shape ({self.num_envs}, {s.n_act}), got {shape}")
        mode = self.autoreset_mode
        self._A[...] = actions  # converted in place, as in the single env
        restart = None
        if self._any_ended:
            if mode is AutoresetMode.DISABLED:
                raise RuntimeError(
                    f"envs {np.flatnonzero(self._ended).tolist()} have ended and autoreset_mode "
                    "is DISABLED: reset them with reset(options={'reset_mask': mask})"
                )
            if not np.isfinite(self._A).all():  # before the resets below change anything
                raise ValueError("actions must be finite")
            # NEXT_STEP: the envs that ended last step start a new episode instead of stepping
            restart = np.flatnonzero(self._ended)
            self._reset_rows(restart)
            # (with the perturbation state: turbulence, noise generator, observation ring)
            held = (self._X, self._U, self._A_prev, self._EP, self._G, self._OBS, self._PT,
                    self._HIST)  # fmt: skip
            kept = [a[restart] for a in held]
        if self._step_fn(*self._step_args) < 0:
            raise ValueError("actions must be finite")
        if restart is not None:
            for a, k in zip(held, kept, strict=True):
                a[restart] = k
            self._REW[restart] = 0.0
            self._TERMS[restart] = 0.0
            self._CODE[restart] = _RUNNING
        code = self._CODE
        terminated = (code != END.RUNNING) & (code != END.TIME_LIMIT)
        truncated = code == END.TIME_LIMIT
        infos: dict = (
            {}
            if self._minimal
            else {
                "termination_reason": self._end_names[code],
                # one copy, columns as views (not one array per term)
                "reward_terms": dict(zip(TERM_NAMES, self._TERMS.copy().T, strict=True)),
            }
        )
        ended = terminated | truncated
        done = np.flatnonzero(ended)
        if restart is not None and s.perturbed:  # the draws of the episodes started here
            infos["perturbation"] = _stack(self._pinfo, restart, self.num_envs)
            infos["_perturbation"] = np.zeros(self.num_envs, dtype=bool)
            infos["_perturbation"][restart] = True
        if done.size:
            last = self._final_info(done, ended)
            if mode is AutoresetMode.SAME_STEP:
                infos["final_obs"] = self._OBS.copy()
                infos["_final_obs"] = ended
                infos["final_info"] = last
                infos["_final_info"] = ended.copy()
                self._reset_rows(done)
                if s.perturbed:  # the new episodes' draws
                    infos["perturbation"] = _stack(self._pinfo, done, self.num_envs)
                    infos["_perturbation"] = ended.copy()
            else:
                infos.update(last)
        if mode is not AutoresetMode.SAME_STEP:
            self._ended = ended.copy()
            self._any_ended = bool(done.size)
        return self._OBS.copy(), self._REW.copy(), terminated, truncated, infos

    def _final_info(self, done: np.ndarray, ended: np.ndarray) -> dict:
        """The info of the envs ``done`` at their last step (the single env's, batched)."""
        s = self._setup
        code = self._CODE
        metrics = [_metrics(self._EP[i], self._G[i], int(code[i]), s.n_act) for i in done]
        out: dict = {"episode_metrics": {}}
        for key in metrics[0]:
            col = np.zeros(self.num_envs, dtype=object)
            for i, m in zip(done, metrics, strict=True):
                col[i] = m[key]
            out["episode_metrics"][key] = col
        out["_episode_metrics"] = ended.copy()
        if self._minimal:
            return out
        # the flight quantities and commands of the last step, before a reset overwrites
        # them (info["flight"] of the single env; commands after the action map)
        out["flight"] = dict(zip(G_NAMES, self._G.copy().T, strict=True))
        out["_flight"] = ended.copy()
        out["commands"] = self._U.copy()
        out["_commands"] = ended.copy()
        return out

    def close_extras(self, **kwargs: Any) -> None:
        pass


class GTMStallRecoveryLongitudinalVectorEnv(GTMStallRecoveryVectorEnv):
    __doc__ = GTMStallRecoveryVectorEnv.__doc__
    variant = "longitudinal"
