"""Robustness arguments of the environments: wind, turbulence, sensor noise and delay,
per-episode parameter randomisation, several aero models.

Everything per step runs in the compiled step (:mod:`gtm_gym.envs.core`,
:mod:`gtm_gym.dynamics.atmosphere`); this module holds the presets, the validation
(:class:`~gtm_gym.envs.config.ConfigError` naming the key and its allowed range) and the
per-episode draws, made in Python at reset from the episode's own generator.

Ranges and the reasons for them: ``docs/robustness.md``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from gtm_gym.dynamics import atmosphere as atm
from gtm_gym.dynamics.atmosphere import MAX_GUSTS, WC
from gtm_gym.dynamics.parameters import P
from gtm_gym.envs.errors import ConfigError

if TYPE_CHECKING:
    from gtm_gym.dynamics.models import FullModel, LongitudinalModel

_KT = 0.514444

# MIL-F-8785C / MIL-HDBK-1797 low-altitude model: wind speed at 20 ft (15, 30, 45 knots)
TURBULENCE_PRESETS: dict[str, float] = {"light": 15 * _KT, "moderate": 30 * _KT, "severe": 45 * _KT}
TURBULENCE_KEYS = (
    "sigma_u_mps",
    "sigma_v_mps",
    "sigma_w_mps",
    "length_u_m",
    "length_v_m",
    "length_w_m",
)

WIND_RANGES: dict[str, tuple[float, float]] = {
    "speed_mps": (0.0, 30.0),
    "direction_deg": (-360.0, 360.0),  # where the wind blows from, clockwise from north
    "shear_mps_per_m": (-0.1, 0.1),  # change of the speed per metre of altitude
    "vertical_mps": (-10.0, 10.0),  # updraft positive
}
GUST_RANGES: dict[str, tuple[float, float]] = {
    "start_s": (0.0, 600.0),
    "length_m": (5.0, 2000.0),
    "u_mps": (-20.0, 20.0),
    "v_mps": (-20.0, 20.0),
    "w_mps": (-20.0, 20.0),
}

# per channel (noise std, bias std); units of the channel name. A bias is drawn once per
# episode (normal, this std) and held; the noise is white, a new draw every agent step.
_D = math.radians
SENSOR_PRESETS: dict[str, dict[str, tuple[float, float]]] = {
    "low": {
        "airspeed_mps": (0.2, 0.2),
        "alpha_rad": (_D(0.1), _D(0.2)),
        "beta_rad": (_D(0.1), _D(0.2)),
        "gamma_rad": (_D(0.1), _D(0.1)),
        "phi_rad": (_D(0.1), _D(0.2)),
        "theta_rad": (_D(0.1), _D(0.2)),
        "p_rad_s": (_D(0.2), _D(0.1)),
        "q_rad_s": (_D(0.2), _D(0.1)),
        "r_rad_s": (_D(0.2), _D(0.1)),
        "altitude_m": (0.5, 1.0),
        "vertical_speed_mps": (0.1, 0.1),
        "nz_g": (0.005, 0.005),
    },
    "moderate": {
        "airspeed_mps": (0.5, 0.5),
        "alpha_rad": (_D(0.25), _D(0.5)),
        "beta_rad": (_D(0.25), _D(0.5)),
        "gamma_rad": (_D(0.25), _D(0.25)),
        "phi_rad": (_D(0.25), _D(0.5)),
        "theta_rad": (_D(0.25), _D(0.5)),
        "p_rad_s": (_D(0.5), _D(0.3)),
        "q_rad_s": (_D(0.5), _D(0.3)),
        "r_rad_s": (_D(0.5), _D(0.3)),
        "altitude_m": (1.0, 2.0),
        "vertical_speed_mps": (0.25, 0.2),
        "nz_g": (0.01, 0.01),
    },
    "high": {
        "airspeed_mps": (1.0, 1.0),
        "alpha_rad": (_D(0.5), _D(1.0)),
        "beta_rad": (_D(0.5), _D(1.0)),
        "gamma_rad": (_D(0.5), _D(0.5)),
        "phi_rad": (_D(0.5), _D(1.0)),
        "theta_rad": (_D(0.5), _D(1.0)),
        "p_rad_s": (_D(1.0), _D(0.5)),
        "q_rad_s": (_D(1.0), _D(0.5)),
        "r_rad_s": (_D(1.0), _D(0.5)),
        "altitude_m": (2.0, 5.0),
        "vertical_speed_mps": (0.5, 0.5),
        "nz_g": (0.02, 0.02),
    },
}
# upper bounds of explicit values (per channel, both noise and bias)
SENSOR_MAX: dict[str, float] = {
    "airspeed_mps": 10.0,
    "alpha_rad": 0.2,
    "beta_rad": 0.2,
    "gamma_rad": 0.2,
    "phi_rad": 0.2,
    "theta_rad": 0.2,
    "p_rad_s": 0.5,
    "q_rad_s": 0.5,
    "r_rad_s": 0.5,
    "altitude_m": 50.0,
    "vertical_speed_mps": 5.0,
    "nz_g": 0.5,
}
MAX_DELAY_STEPS = 20

AERO_OUTPUTS = ("X", "Y", "Z", "l", "m", "n")
AERO_CLASSES = ("static", "control", "damping")
# parameter -> (kind, allowed bounds of any range). "factor" multiplies the nominal value,
# "offset" adds to it (metres).
RANDOMIZE_PARAMS: dict[str, tuple[str, tuple[float, float]]] = {
    "mass": ("factor", (0.5, 1.5)),
    "cg_x_m": ("offset", (-0.1, 0.1)),
    "cg_z_m": ("offset", (-0.05, 0.05)),
    "inertia_x": ("factor", (0.5, 1.5)),
    "inertia_y": ("factor", (0.5, 1.5)),
    "inertia_z": ("factor", (0.5, 1.5)),
    "air_density": ("factor", (0.5, 1.5)),
    "servo_bandwidth": ("factor", (0.2, 2.0)),
    "servo_rate_limit": ("factor", (0.2, 2.0)),
    "engine_lag": ("factor", (0.25, 4.0)),
    "thrust_max": ("factor", (0.5, 1.5)),
    **{f"aero_{c}_{o}": ("factor", (0.0, 3.0)) for c in AERO_CLASSES for o in AERO_OUTPUTS},
}


def _preset(mass, cg_x, cg_z, inertia, rho, static, control, damping, servo, lag, thrust):
    d = {
        "mass": mass,
        "cg_x_m": cg_x,
        "cg_z_m": cg_z,
        "inertia_x": inertia,
        "inertia_y": inertia,
        "inertia_z": inertia,
        "air_density": rho,
        "servo_bandwidth": servo,
        "servo_rate_limit": servo,
        "engine_lag": lag,
        "thrust_max": thrust,
    }
    for o in AERO_OUTPUTS:
        d[f"aero_static_{o}"] = static
        d[f"aero_control_{o}"] = control
        d[f"aero_damping_{o}"] = damping
    return d


# the reasons for each size: docs/robustness.md
RANDOMIZE_PRESETS: dict[str, dict[str, tuple[float, float]]] = {
    "mild": _preset(
        (0.95, 1.05),
        (-0.01, 0.01),
        (-0.005, 0.005),
        (0.9, 1.1),
        (0.95, 1.05),
        (0.95, 1.05),
        (0.9, 1.1),
        (0.8, 1.2),
        (0.9, 1.1),
        (0.8, 1.25),
        (0.95, 1.05),
    ),
    "strong": _preset(
        (0.9, 1.1),
        (-0.02, 0.02),
        (-0.01, 0.01),
        (0.8, 1.2),
        (0.9, 1.1),
        (0.9, 1.1),
        (0.7, 1.3),
        (0.5, 1.5),
        (0.7, 1.3),
        (0.67, 1.5),
        (0.85, 1.1),
    ),
}
_PKEY_TAG = 0x6774_6D31_3352  # separates the perturbation stream from the scenario stream


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _number(key: str, v: Any, lo: float, hi: float) -> float:
    if not _is_number(v) or not lo <= v <= hi:
        raise ConfigError(f"{key} must be a number in [{lo}, {hi}], got {v!r}")
    return float(v)


def _mapping(key: str, v: Any, allowed: Sequence[str]) -> Mapping:
    if not isinstance(v, Mapping):
        raise ConfigError(f"{key} must be a mapping with keys {tuple(allowed)}, got {v!r}")
    unknown = set(v) - set(allowed)
    if unknown:
        raise ConfigError(
            f"{key}: unknown keys {sorted(map(str, unknown))}; allowed {', '.join(allowed)}"
        )
    return v


# ------------------------------------------------------------------ validation
def aero_names(aero: Any) -> tuple[str, ...]:
    """The aero model names of ``aero=`` (a name or a list of 1..4 names; a name listed twice
    is drawn twice as often)."""
    if isinstance(aero, str):
        names: tuple = (aero,)
    elif isinstance(aero, (list, tuple)):
        names = tuple(aero)
    else:
        raise ConfigError(f"aero must be a model name or a list of names, got {aero!r}")
    from gtm_gym.envs.core import MAX_MODELS

    if not 1 <= len(names) <= MAX_MODELS:
        raise ConfigError(f"aero: a list of 1 to {MAX_MODELS} model names, got {len(names)}")
    for n in names:
        if not isinstance(n, str) or not n:
            raise ConfigError(f"aero: model names must be non-empty strings, got {n!r}")
    return names


def validate(cfg: dict) -> None:
    """Check the robustness arguments of a merged configuration (raises ConfigError)."""
    aero_names(cfg["aero"])
    wind_constants(cfg["wind"])
    turbulence_spec(cfg["turbulence"])
    sensor_spec(cfg["sensor_noise"])
    d = cfg["observation_delay_steps"]
    if not isinstance(d, int) or isinstance(d, bool) or not 0 <= d <= MAX_DELAY_STEPS:
        raise ConfigError(
            f"observation_delay_steps must be an integer in [0, {MAX_DELAY_STEPS}], got {d!r}"
        )
    randomize_ranges(cfg["randomize"])


def wind_constants(wind: Any) -> np.ndarray | None:
    """The :class:`~gtm_gym.dynamics.atmosphere.WC` array of ``wind=`` (None: still air)."""
    if wind is None:
        return None
    allowed = (*WIND_RANGES, "gusts")
    w = _mapping("wind", wind, allowed)
    vals = {k: 0.0 for k in WIND_RANGES}
    for k, (lo, hi) in WIND_RANGES.items():
        if k in w:
            vals[k] = _number(f"wind.{k}", w[k], lo, hi)
    gusts = w.get("gusts", [])
    if not isinstance(gusts, (list, tuple)) or len(gusts) > MAX_GUSTS:
        raise ConfigError(f"wind.gusts must be a list of at most {MAX_GUSTS} gusts, got {gusts!r}")
    a = np.zeros(WC.N)
    # the air moves toward direction + 180 deg
    d = math.radians(vals["direction_deg"])
    a[WC.WN] = -vals["speed_mps"] * math.cos(d)
    a[WC.WE] = -vals["speed_mps"] * math.sin(d)
    a[WC.WD] = -vals["vertical_mps"]
    a[WC.SHN] = -vals["shear_mps_per_m"] * math.cos(d)
    a[WC.SHE] = -vals["shear_mps_per_m"] * math.sin(d)
    a[WC.N_GUSTS] = len(gusts)
    for gi, raw in enumerate(gusts):
        gust = _mapping(f"wind.gusts[{gi}]", raw, tuple(GUST_RANGES))
        for key in ("start_s", "length_m"):
            if key not in gust:
                raise ConfigError(f"wind.gusts[{gi}] needs {key}")
        for j, (key, (lo, hi)) in enumerate(GUST_RANGES.items()):
            value = _number(f"wind.gusts[{gi}].{key}", gust.get(key, 0.0), lo, hi)
            a[int(WC.GUST0) + 5 * gi + j] = value
    return a


def turbulence_spec(turb: Any) -> tuple[str, Any] | None:
    """("w20", wind speed at 20 ft) for presets and ``{"w20_mps": ...}``, ("explicit",
    six values) for explicit intensities and scales, or None."""
    if turb is None:
        return None
    if isinstance(turb, str):
        if turb not in TURBULENCE_PRESETS:
            raise ConfigError(
                f"turbulence must be None, one of {tuple(TURBULENCE_PRESETS)} or a mapping, "
                f"got {turb!r}"
            )
        return ("w20", TURBULENCE_PRESETS[turb])
    t = _mapping("turbulence", turb, ("w20_mps", *TURBULENCE_KEYS))
    if "w20_mps" in t:
        if len(t) != 1:
            raise ConfigError(
                "turbulence: give either w20_mps or all of " + ", ".join(TURBULENCE_KEYS)
            )
        return ("w20", _number("turbulence.w20_mps", t["w20_mps"], 0.0, 50.0))
    missing = [k for k in TURBULENCE_KEYS if k not in t]
    if missing:
        raise ConfigError(f"turbulence: missing {missing} (or give w20_mps alone)")
    vals = [_number(f"turbulence.{k}", t[k], 0.0, 20.0) for k in TURBULENCE_KEYS[:3]]
    vals += [_number(f"turbulence.{k}", t[k], 1.0, 5000.0) for k in TURBULENCE_KEYS[3:]]
    return ("explicit", tuple(vals))


def turbulence_values(spec: tuple[str, Any], altitude_m: float, span_m: float) -> dict:
    """Intensities and scales at an altitude (the episode's start), and sigma_p."""
    kind, v = spec
    vals = atm.dryden_scales(altitude_m, v) if kind == "w20" else v
    out = dict(zip(TURBULENCE_KEYS, (float(x) for x in vals), strict=True))
    out["sigma_p_rad_s"] = atm.sigma_p(out["sigma_w_mps"], out["length_w_m"], span_m)
    return out


def sensor_spec(sn: Any) -> np.ndarray | None:
    """(2, 12) array: noise std and bias std per channel (core.NOISE_CHANNELS), or None."""
    if sn is None:
        return None
    from gtm_gym.envs.core import NOISE_CHANNELS

    if isinstance(sn, str):
        if sn not in SENSOR_PRESETS:
            raise ConfigError(
                f"sensor_noise must be None, one of {tuple(SENSOR_PRESETS)} or a mapping, "
                f"got {sn!r}"
            )
        spec = SENSOR_PRESETS[sn]
    else:
        m = _mapping("sensor_noise", sn, NOISE_CHANNELS)
        spec = {}
        for ch, v in m.items():
            v = _mapping(f"sensor_noise.{ch}", v, ("noise", "bias"))
            hi = SENSOR_MAX[ch]
            spec[ch] = (
                _number(f"sensor_noise.{ch}.noise", v.get("noise", 0.0), 0.0, hi),
                _number(f"sensor_noise.{ch}.bias", v.get("bias", 0.0), 0.0, hi),
            )
    a = np.zeros((2, len(NOISE_CHANNELS)))
    for k, ch in enumerate(NOISE_CHANNELS):
        a[:, k] = spec.get(ch, (0.0, 0.0))
    return a


def randomize_ranges(r: Any) -> dict[str, tuple[float, float]] | None:
    """parameter -> (lo, hi) of ``randomize=`` (None: nominal)."""
    if r is None:
        return None
    if isinstance(r, str):
        if r not in RANDOMIZE_PRESETS:
            raise ConfigError(
                f"randomize must be None, one of {tuple(RANDOMIZE_PRESETS)} or a mapping of "
                f"parameter -> [low, high], got {r!r}"
            )
        return dict(RANDOMIZE_PRESETS[r])
    m = _mapping("randomize", r, tuple(RANDOMIZE_PARAMS))
    out = {}
    for k, v in m.items():
        lo_b, hi_b = RANDOMIZE_PARAMS[k][1]
        if not isinstance(v, (list, tuple)) or len(v) != 2:
            raise ConfigError(f"randomize.{k} must be [low, high] within [{lo_b}, {hi_b}]")
        lo = _number(f"randomize.{k}[0]", v[0], lo_b, hi_b)
        hi = _number(f"randomize.{k}[1]", v[1], lo_b, hi_b)
        if lo > hi:
            raise ConfigError(f"randomize.{k}: low ({lo}) must be <= high ({hi})")
        out[k] = (lo, hi)
    return out


# ------------------------------------------------------------------ draws
def generator(seed: int | None) -> np.random.Generator:
    """The perturbation generator of an episode stream: separate from the scenario's, so the
    initial conditions of a seed do not depend on the perturbations."""
    if seed is None:
        return np.random.default_rng()
    return np.random.default_rng([int(seed), _PKEY_TAG])


class ParameterDraw:
    """The per-episode draw of a ``randomize=`` range table, prepared once."""

    def __init__(self, ranges: dict[str, tuple[float, float]] | None) -> None:
        ranges = ranges or {}
        self.keys = [k for k in RANDOMIZE_PARAMS if k in ranges]
        self.low = np.array([ranges[k][0] for k in self.keys])
        self.span = np.array([ranges[k][1] for k in self.keys]) - self.low

    def __call__(self, rng: np.random.Generator) -> dict[str, float]:
        """One value per parameter, uniform in its range, in the order of RANDOMIZE_PARAMS:
        the same numbers as one ``rng.uniform(low, high)`` per parameter in that order
        (``low + (high - low) * next_double`` each), at a tenth of the cost."""
        if not self.keys:
            return {}
        v = self.low + self.span * rng.random(len(self.keys))
        return dict(zip(self.keys, v.tolist(), strict=True))


def draw_parameters(
    ranges: dict[str, tuple[float, float]] | None, rng: np.random.Generator
) -> dict[str, float]:
    """One value per parameter, uniform in its range, in the order of RANDOMIZE_PARAMS
    (see :class:`ParameterDraw`, which prepares a table once for many draws)."""
    return ParameterDraw(ranges)(rng)


def apply_parameters(par: np.ndarray, d: dict[str, float]) -> np.ndarray:
    """A copy of the parameter array (:class:`P`) with the drawn values applied.

    In Python floats (the same IEEE operations as numpy's, several times faster on a
    handful of scalars: this runs at every reset)."""
    if not d:
        return par.copy()
    p = par.tolist()
    get = d.get
    p[P.M] *= get("mass", 1.0)
    p[P.RHO] *= get("air_density", 1.0)
    p[P.DCG] += get("cg_x_m", 0.0)
    p[P.DCG + 2] += get("cg_z_m", 0.0)
    k = [math.sqrt(get(n, 1.0)) for n in ("inertia_x", "inertia_y", "inertia_z")]
    j0 = int(P.J)
    # D J D with D = diag(k): stays positive definite
    J = [p[j0 + 3 * r + c] * (k[r] * k[c]) for r in range(3) for c in range(3)]
    p[j0 : j0 + 9] = J
    p[P.JINV : P.JINV + 9] = np.linalg.inv(np.array(J).reshape(3, 3)).ravel().tolist()
    p[P.SERVO_W] *= get("servo_bandwidth", 1.0)
    p[P.SERVO_RATE] *= get("servo_rate_limit", 1.0)
    lag = get("engine_lag", 1.0)  # time scale: G(s) -> G(lag s), unit DC gain kept
    p[P.ENG_A1] /= lag
    p[P.ENG_B1] /= lag
    p[P.ENG_A0] /= lag * lag
    p[P.ENG_B0] /= lag * lag
    p[P.T_MAX] *= get("thrust_max", 1.0)
    return np.array(p)


def monomial_classes(ints: np.ndarray, variables: Sequence[str]) -> np.ndarray:
    """Class (0 static, 1 control, 2 damping) of each monomial of a packed table: damping if
    it holds a rate (p/q/r hat), else control if it holds a surface, else static."""
    stride = int(ints[1])
    n_mono = int(ints[6])
    f = ints[7 : 7 + 3 * n_mono].reshape(n_mono, 3)
    var = f // stride
    used = (f % stride) > 0
    rate = np.isin(np.array(variables)[var], ("phat", "qhat", "rhat")) & used
    ctrl = np.isin(np.array(variables)[var], ("xi", "eta", "zeta")) & used
    return np.where(rate.any(1), 2, np.where(ctrl.any(1), 1, 0))


class TableScaler:
    """The aero scale factors of a model, applied per output and monomial class (see
    :func:`monomial_classes`); the rate-derivative table takes the damping factors.

    Everything that does not depend on the draw (classes, which factor goes where) is
    worked out once; :meth:`write` then costs two array products into the caller's rows.
    """

    def __init__(self, model, classes: np.ndarray, outputs: Sequence[str]) -> None:
        from gtm_gym.aero.model import RATE_JACOBIAN_LAYOUT

        self.vals = model.aero.vals
        self.dvals = model.dvals
        self.n_cols = int(model.aero.ints[3])
        self.n_dcols = int(model.dints[3])
        self.classes = np.asarray(classes)
        names = [_canonical(o) for o in outputs]
        # the key of each scale factor per class and column (padding columns: none), and of
        # each derivative column
        pad = [""] * (self.n_cols - len(names))
        self.keys = [[f"aero_{cls}_{o}" for o in names] + pad for cls in AERO_CLASSES]
        self.dkeys = [f"aero_damping_{o}" for _, o in RATE_JACOBIAN_LAYOUT]
        self.dkeys += [""] * (self.n_dcols - len(self.dkeys))

    def factors(self, d: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """(per class and column, per derivative column) scale factors of a draw."""
        get = d.get
        s = np.array([[get(k, 1.0) for k in row] for row in self.keys])
        ds = np.array([get(k, 1.0) for k in self.dkeys])
        return s, ds

    def write(
        self, factors: tuple[np.ndarray, np.ndarray], vals_out: np.ndarray, dvals_out: np.ndarray
    ) -> None:
        """The scaled (vals, dvals) into the given rows (of their lengths)."""
        s, ds = factors
        np.multiply(
            self.vals.reshape(-1, self.n_cols),
            s[self.classes],
            out=vals_out.reshape(-1, self.n_cols),
        )
        np.multiply(
            self.dvals.reshape(-1, self.n_dcols), ds, out=dvals_out.reshape(-1, self.n_dcols)
        )


def scaled_tables(
    model, d: dict[str, float], classes: np.ndarray, outputs: Sequence[str]
) -> tuple[np.ndarray, np.ndarray]:
    """(vals, dvals) of a model with the aero scale factors of ``d`` applied per output and
    monomial class; the rate-derivative table takes the damping factors."""
    sc = TableScaler(model, classes, outputs)
    vals, dvals = np.empty_like(sc.vals), np.empty_like(sc.dvals)
    sc.write(sc.factors(d), vals, dvals)
    return vals, dvals


def _canonical(output: str) -> str:
    """The 6-DoF output a coefficient is scaled as (the Section III fit: lift as Z, drag as
    X, pitch moment as m)."""
    return {"CL": "Z", "CD": "X", "Cm": "m"}.get(output, output)


def stall_factor(d: dict[str, float]) -> float:
    """Change of the 1-g stall speed with mass, density and the static Z scale."""
    if not d:
        return 1.0
    return math.sqrt(d.get("mass", 1.0) / (d.get("air_density", 1.0) * d.get("aero_static_Z", 1.0)))


# ------------------------------------------------------------------ batched episode draws
class EpisodeDraws:
    """The per-episode perturbation draws of a configuration, batched over the aircraft
    that reset: random numbers from each aircraft's own generator (numpy, in the order of
    :func:`draw_parameters`, the model choice, the generator key and the sensor biases),
    everything derived from them in one compiled call per reset round
    (:mod:`gtm_gym.envs.perturbation_kernels`), the inverse inertias in one numpy call.

    The numbers are those of the Python reference (:func:`apply_parameters`,
    :class:`TableScaler`, :func:`turbulence_values`, :func:`stall_factor`), bit for bit.
    Each aircraft's draws live in a record row (:meth:`new_records`, layout
    :class:`~gtm_gym.envs.perturbation_kernels.I`) from which the reset's
    ``info["perturbation"]`` is built (:meth:`info`, :meth:`stacked_info`).
    """

    def __init__(
        self,
        models: Sequence,
        model_names: Sequence[str],
        kind: int,
        ranges: dict[str, tuple[float, float]] | None,
        classes: Sequence[np.ndarray],
        stall_speeds: Sequence[float],
        speed_min_factor: float,
        wind: np.ndarray | None,
        turbulence: tuple[str, Any] | None,
        sensor: np.ndarray | None,
        per_table: bool,
        tab_vmax: int,
    ) -> None:
        from gtm_gym.aero.model import RATE_JACOBIAN_LAYOUT
        from gtm_gym.envs import perturbation_kernels as pk
        from gtm_gym.envs.layout import FULL

        self.model_names = tuple(model_names)
        self.models = tuple(models)
        self.classes = tuple(classes)
        self.n_models = len(models)
        self.kind = kind
        draw = ParameterDraw(ranges)
        self.param_keys = tuple(draw.keys)
        self.n_par = len(self.param_keys)
        self.low, self.span = draw.low.astype(np.float64), draw.span.astype(np.float64)
        col = {k: j for j, k in enumerate(self.param_keys)}
        self.pcol = np.full(pk.N_PCOL, -1, dtype=np.int64)
        for slot, key in (
            (pk.C_MASS, "mass"),
            (pk.C_RHO, "air_density"),
            (pk.C_CGX, "cg_x_m"),
            (pk.C_CGZ, "cg_z_m"),
            (pk.C_IX, "inertia_x"),
            (pk.C_IY, "inertia_y"),
            (pk.C_IZ, "inertia_z"),
            (pk.C_SERVO_W, "servo_bandwidth"),
            (pk.C_SERVO_RATE, "servo_rate_limit"),
            (pk.C_LAG, "engine_lag"),
            (pk.C_THRUST, "thrust_max"),
            (pk.C_STATIC_Z, "aero_static_Z"),
        ):
            self.pcol[slot] = col.get(key, -1)
        self.par_nom = np.array([q.par for q in models], dtype=np.float64)
        self.speed_nom = np.array([speed_min_factor * v for v in stall_speeds])
        # the aero tables of each model, padded, and which drawn value scales each entry
        self.per_table = bool(per_table)
        self.tab_vmax = int(tab_vmax)
        nv = [len(q.aero.vals) for q in models]
        nd = [len(q.dvals) for q in models]
        nc = [int(q.aero.ints[3]) for q in models]
        ndc = [int(q.dints[3]) for q in models]
        self.vals_m = np.zeros((self.n_models, max(nv)))
        self.dvals_m = np.zeros((self.n_models, max(nd)))
        self.cls_m = np.zeros(
            (self.n_models, max(v // c for v, c in zip(nv, nc, strict=True))), dtype=np.int64
        )
        self.tcol_m = np.full((self.n_models, len(AERO_CLASSES), max(nc)), -1, dtype=np.int64)
        self.dcol_m = np.full((self.n_models, max(ndc)), -1, dtype=np.int64)
        for m, (q, cls) in enumerate(zip(models, classes, strict=True)):
            self.vals_m[m, : nv[m]] = q.aero.vals
            self.dvals_m[m, : nd[m]] = q.dvals
            self.cls_m[m, : len(cls)] = cls
            for o, out in enumerate(_canonical(o) for o in q.aero.table.outputs):
                for c, cname in enumerate(AERO_CLASSES):
                    self.tcol_m[m, c, o] = col.get(f"aero_{cname}_{out}", -1)
            if ndc[m] < len(RATE_JACOBIAN_LAYOUT):  # no rate-derivative table (Section III fit)
                if self.per_table:
                    raise ConfigError(
                        f"randomize: the aero_* scale factors need a 6-DoF table; aero="
                        f"{model_names[m]!r} has none (use cunis2018 or cunis2019)"
                    )
                continue
            for j, (_, out) in enumerate(RATE_JACOBIAN_LAYOUT):
                self.dcol_m[m, j] = col.get(f"aero_damping_{out}", -1)
        self.nvals_m, self.ndvals_m = np.array(nv), np.array(nd)
        self.ncols_m, self.ndcols_m = np.array(nc), np.array(ndc)
        # the starts
        self.full_wind = wind is not None and kind == FULL
        self.long_wind = None if wind is None or kind == FULL else tuple(wind[:3].tolist())
        self.wind_ned = np.zeros(3) if wind is None else np.array(wind[:3], dtype=np.float64)
        self.turb_kind, self.turb = 0, np.zeros(6)
        if turbulence is not None:
            k, v = turbulence
            self.turb_kind = 1 if k == "w20" else 2
            self.turb = np.array([v] if k == "w20" else list(v), dtype=np.float64)
        self.sensor = sensor is not None
        self.bias_sd = np.zeros(12) if sensor is None else np.array(sensor[1], dtype=np.float64)
        self.keyed = turbulence is not None or sensor is not None
        self.n_noise = len(self.bias_sd)
        self.t0 = int(pk.I.PARAMS) + self.n_par
        self.b0 = self.t0 + pk.N_TURB
        self.width = self.b0 + self.n_noise
        self.turb_names = (*TURBULENCE_KEYS, "sigma_p_rad_s")
        from gtm_gym.envs.core import NOISE_CHANNELS

        self.noise_names = tuple(NOISE_CHANNELS)

    def new_records(self, n: int) -> np.ndarray:
        """Zeroed records for ``n`` aircraft."""
        return np.zeros((n, self.width))

    def draw(
        self,
        rngs: Sequence[np.random.Generator],
        rows: npt.ArrayLike,
        rec: np.ndarray,
        PAR: np.ndarray,
        TAB: np.ndarray,
    ) -> None:
        """New aircraft for ``rows``: draws from ``rngs[i]`` for row i, written into the
        records, the parameter rows and (per-aircraft tables) the table rows."""
        rows_a = np.asarray(rows, dtype=np.int64)
        m = rows_a.size
        k_par = self.n_par
        model = np.zeros(m, dtype=np.int64)
        z = np.empty((m, self.n_noise)) if self.sensor else np.empty((0, 0))
        n_models, keyed, sensor = self.n_models, self.keyed, self.sensor
        # per aircraft, in this order: the parameters' uniforms, the model, the generator
        # key, the biases' normals. The uniforms and the key come as the bit generator's
        # raw 64-bit outputs (one call instead of two), which write_draws turns into the
        # numbers of rng.random() and rng.integers(0, 2**52), bit for bit
        raw = np.zeros((m, k_par + 1), dtype=np.uint64)
        n_raw = k_par + 1 if keyed else k_par
        for r, i in enumerate(rows_a.tolist()):
            g = rngs[i]
            bits = g.bit_generator
            if type(bits) is not np.random.PCG64:  # the identities hold for PCG64 only:
                # the same numbers from the calls, as the raw outputs that give them
                u_r = g.random(k_par)
                raw[r, :k_par] = (u_r * 2.0**53).astype(np.uint64) << np.uint64(11)
                if n_models > 1:
                    model[r] = g.integers(n_models)
                if keyed:
                    raw[r, k_par] = np.uint64(g.integers(0, 2**52)) << np.uint64(12)
            elif n_models > 1:  # the model's draw sits between the uniforms and the key
                if k_par:
                    raw[r, :k_par] = bits.random_raw(k_par)
                model[r] = g.integers(n_models)
                if keyed:
                    raw[r, k_par] = bits.random_raw()
            elif n_raw:
                raw[r, :n_raw] = bits.random_raw(n_raw)
            if sensor:
                g.standard_normal(out=z[r])
        J = np.empty((m, 9))
        from gtm_gym.envs.perturbation_kernels import write_draws

        write_draws(
            rows_a,
            model,
            raw,
            z,
            self.low,
            self.span,
            self.pcol,
            self.par_nom,
            self.speed_nom,
            self.vals_m,
            self.nvals_m,
            self.dvals_m,
            self.ndvals_m,
            self.ncols_m,
            self.ndcols_m,
            self.cls_m,
            self.tcol_m,
            self.dcol_m,
            self.tab_vmax,
            self.per_table,
            sensor,
            self.bias_sd,
            rec,
            PAR,
            TAB,
            J,
        )
        if k_par:  # the inverse inertias, all rows in one (per-matrix identical) numpy call
            ji = int(P.JINV)
            PAR[rows_a, ji : ji + 9] = np.linalg.inv(J.reshape(m, 3, 3)).reshape(m, 9)

    def start(
        self,
        rows: npt.ArrayLike,
        altitudes: npt.ArrayLike,
        rec: np.ndarray,
        X: np.ndarray,
        PAR: np.ndarray,
        PTB: np.ndarray,
    ) -> None:
        """Episode starts of ``rows`` (states already in ``X``, relative to the air) from
        the initial altitudes: the steady wind added to the velocity, the perturbation rows
        and the turbulence values of the records."""
        rows_a = np.asarray(rows, dtype=np.int64)
        if self.long_wind is not None:  # Python's math.hypot (not libm's): in Python
            from gtm_gym.dynamics.kernels import LS

            wn, _, wd = self.long_wind
            for i in rows_a.tolist():
                x = X[i]
                v, gam = float(x[LS.V]), float(x[LS.GAMMA])
                vx = v * math.cos(gam) + wn
                vz = v * math.sin(gam) - wd
                x[LS.V] = math.hypot(vx, vz)
                x[LS.GAMMA] = math.atan2(vz, vx)
        from gtm_gym.envs.perturbation_kernels import write_starts

        write_starts(
            rows_a,
            np.asarray(altitudes, dtype=np.float64),
            self.n_par,
            self.full_wind,
            self.wind_ned,
            self.turb_kind,
            self.turb,
            self.sensor,
            rec,
            X,
            PAR,
            PTB,
        )

    def info(self, row: np.ndarray) -> dict:
        """``info["perturbation"]`` of one aircraft's record (Python floats)."""
        out: dict = {}
        v = row.tolist()
        if self.n_par:
            out["parameters"] = dict(zip(self.param_keys, v[3 : self.t0], strict=True))
        if self.n_models > 1:
            out["aero"] = self.model_names[int(v[0])]
        if self.turb_kind:
            out["turbulence"] = dict(zip(self.turb_names, v[self.t0 : self.b0], strict=True))
        if self.sensor:
            out["sensor_bias"] = dict(zip(self.noise_names, v[self.b0 :], strict=True))
        return out

    def episode_model(self, row: np.ndarray) -> FullModel | LongitudinalModel:
        """The dynamics model one aircraft flies (its record ``row``): the drawn aero model
        with the drawn parameters and aero scale factors applied, through the Python
        references (:func:`apply_parameters`, :func:`scaled_tables`), which give the
        compiled draw's numbers bit for bit. Its ``aero.table`` stays the nominal one."""
        v = row.tolist()
        m = int(v[0])
        q = self.models[m]
        d = dict(zip(self.param_keys, v[3 : self.t0], strict=True))
        par = apply_parameters(q.par, d)
        if not self.per_table:
            return q.with_arrays(par)
        vals, dvals = scaled_tables(q, d, self.classes[m], q.aero.table.outputs)
        return q.with_arrays(par, vals, dvals)

    def stacked_info(self, rec: np.ndarray, rows: npt.ArrayLike, n: int) -> dict:
        """The vector env's ``info["perturbation"]`` for ``rows`` of ``n`` aircraft: per
        group one (entries, n) block, NaN (names: "") where a row is not listed."""
        rows_a = np.asarray(rows, dtype=np.int64)
        out: dict = {}
        if not rows_a.size:
            return out
        from gtm_gym.envs.perturbation_kernels import stacked_records

        block = stacked_records(rec, rows_a, n)
        if self.n_par:
            out["parameters"] = dict(zip(self.param_keys, block[3 : self.t0], strict=True))
        if self.n_models > 1:
            col = np.full(n, "", dtype=object)
            col[rows_a] = np.array(self.model_names, dtype=object)[rec[rows_a, 0].astype(int)]
            out["aero"] = col
        if self.turb_kind:
            out["turbulence"] = dict(zip(self.turb_names, block[self.t0 : self.b0], strict=True))
        if self.sensor:
            out["sensor_bias"] = dict(zip(self.noise_names, block[self.b0 :], strict=True))
        return out
