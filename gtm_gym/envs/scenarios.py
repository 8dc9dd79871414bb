"""Upset scenarios: named initial-state distributions read from YAML files.

A scenario file (``gtm_gym/envs/scenarios/<name>.yaml``) says what it draws:

- ``draw``: each key a ``[low, high]`` uniform range or a constant. Keys:
  ``V_mps, alpha_deg, beta_deg, phi_deg, bank_abs_deg, bank_sign, theta_deg,
  gamma_deg, psi_deg, p_dps, q_dps, r_dps, xi_deg, eta_deg, zeta_deg,
  throttle, altitude_m, perturb_alpha_deg, perturb_V_mps``;
- ``mild``: the value each range shrinks to at ``curriculum = 0`` (severity
  scales linearly up to the full range at 1);
- ``equilibrium``: start in the model's highest-alpha equilibrium for a drawn
  held elevator and throttle (``deep_stall``);
- ``mixture``: a mixture of other scenarios (names or YAML paths), each drawn equally
  often (a name listed k times is drawn k times as often: a weighting);
- ``variants``: which environments accept it (``full``, ``longitudinal``).

Draws use only the generator passed in, in a fixed key order, so a seed
fixes the state. Draws outside the model's valid envelope or the failure
limits are redrawn (bounded), so every initial state is valid.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import numpy as np
import yaml

from gtm_gym.envs.config import ConfigError

DRAW_KEYS = (
    "V_mps",
    "alpha_deg",
    "beta_deg",
    "phi_deg",
    "bank_abs_deg",
    "bank_sign",
    "theta_deg",
    "gamma_deg",
    "psi_deg",
    "p_dps",
    "q_dps",
    "r_dps",
    "xi_deg",
    "eta_deg",
    "zeta_deg",
    "throttle",
    "altitude_m",
    "perturb_alpha_deg",
    "perturb_V_mps",
)
DEFAULT_DRAW = {
    "V_mps": 35.0,
    "alpha_deg": 5.0,
    "beta_deg": 0.0,
    "psi_deg": 0.0,
    "p_dps": 0.0,
    "q_dps": 0.0,
    "r_dps": 0.0,
    "xi_deg": 0.0,
    "eta_deg": 0.0,
    "zeta_deg": 0.0,
    "throttle": 0.3,
    "altitude_m": 1000.0,
    "perturb_alpha_deg": 0.0,
    "perturb_V_mps": 0.0,
}


class ScenarioError(ConfigError):
    """A scenario name or file that cannot be used (a ConfigError, so a ValueError)."""


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    variants: tuple[str, ...]
    draw: dict[str, Any] = field(default_factory=dict)
    mild: dict[str, float] = field(default_factory=dict)
    equilibrium: dict[str, Any] | None = None
    mixture: tuple[str, ...] = ()


def _scenario_dir():
    return resources.files("gtm_gym.envs").joinpath("scenarios")


def available() -> list[str]:
    return sorted(p.name[:-5] for p in _scenario_dir().iterdir() if p.name.endswith(".yaml"))


@functools.cache
def load(name: str) -> Scenario:
    """The shipped scenario ``name`` (or a path to a YAML file of the same form)."""
    if not isinstance(name, str) or not name:
        raise ScenarioError(f"a scenario is a name or a YAML file path, got {name!r}")
    if name.endswith((".yaml", ".yml")):
        try:
            with open(name, encoding="utf-8") as f:
                path_text = f.read()
        except (OSError, UnicodeDecodeError) as e:
            raise ScenarioError(f"scenario file {name}: cannot read it: {e}") from e
        where = name
    else:
        ref = _scenario_dir().joinpath(f"{name}.yaml")
        if not ref.is_file():
            raise ScenarioError(f"unknown scenario {name!r}; available: {', '.join(available())}")
        path_text = ref.read_text(encoding="utf-8")
        where = f"scenario {name}"
    try:
        data = yaml.safe_load(path_text) or {}
    except yaml.YAMLError as e:
        raise ScenarioError(f"{where}: not valid YAML: {' '.join(str(e).split())}") from e
    if not isinstance(data, dict):
        raise ScenarioError(f"{where}: must hold a mapping, got {type(data).__name__}")
    allowed = {"name", "description", "variants", "draw", "mild", "equilibrium", "mixture"}
    extra = set(data) - allowed
    if extra:
        raise ScenarioError(f"{where}: unknown keys {sorted(extra)}; allowed {sorted(allowed)}")
    draw = dict(data.get("draw") or {})
    for key, value in draw.items():
        if key not in DRAW_KEYS:
            raise ScenarioError(f"{where}: unknown draw key {key!r}; allowed {DRAW_KEYS}")
        ok = isinstance(value, (int, float)) or (
            isinstance(value, list) and len(value) == 2 and value[0] <= value[1]
        )
        if not ok:
            raise ScenarioError(f"{where}: draw.{key} must be a number or [low, high]")
    return Scenario(
        name=str(data.get("name", name)),
        description=str(data.get("description", "")).strip(),
        variants=tuple(data.get("variants", ("full", "longitudinal"))),
        draw=draw,
        mild=dict(data.get("mild") or {}),
        equilibrium=data.get("equilibrium"),
        mixture=tuple(data.get("mixture") or ()),
    )


def for_variant(name: str, variant: str) -> Scenario:
    sc = load(name)
    if variant not in sc.variants:
        ok = [n for n in available() if variant in load(n).variants]
        raise ScenarioError(
            f"scenario {name!r} is not available for the {variant} environment; "
            f"available: {', '.join(ok)}"
        )
    return sc


def _scaled(u: float, spec, mild, curriculum: float) -> float:
    """A uniform draw ``u`` in [0, 1) mapped to the (curriculum-scaled) range ``spec``."""
    if isinstance(spec, list):
        lo, hi = float(spec[0]), float(spec[1])
        if mild is not None:
            lo = mild + curriculum * (lo - mild)
            hi = mild + curriculum * (hi - mild)
        return lo + u * (hi - lo)
    return float(spec)


def _uniform(rng: np.random.Generator, spec, mild, curriculum: float) -> float:
    if isinstance(spec, list):
        lo, hi = float(spec[0]), float(spec[1])
        if mild is not None:
            lo = mild + curriculum * (lo - mild)
            hi = mild + curriculum * (hi - mild)
        return float(rng.uniform(lo, hi))
    return float(spec)


def _alias(canonical: str) -> property:
    return property(lambda self: getattr(self, canonical), doc=f"``{canonical}`` (read-only alias)")


@dataclass
class InitialCondition:
    """Physical initial state (SI units, rad) and held controls, named in the one key scheme
    (:data:`gtm_gym.envs.state_keys.START_STATE_KEYS`: the names ``info["flight"]`` uses).
    The short names of earlier versions (``ic.V``, ``ic.alpha``, ...) read the same fields."""

    V_mps: float
    alpha_rad: float
    beta_rad: float
    phi_rad: float
    theta_rad: float
    psi_rad: float
    p_rad_s: float
    q_rad_s: float
    r_rad_s: float
    altitude_m: float
    xi_rad: float
    eta_rad: float
    zeta_rad: float
    throttle: float
    scenario: str
    # the short names of earlier versions (state_keys.SHORT_STATE_KEYS), read-only
    V = _alias("V_mps")
    alpha = _alias("alpha_rad")
    beta = _alias("beta_rad")
    phi = _alias("phi_rad")
    theta = _alias("theta_rad")
    psi = _alias("psi_rad")
    p = _alias("p_rad_s")
    q = _alias("q_rad_s")
    r = _alias("r_rad_s")
    altitude = _alias("altitude_m")
    xi = _alias("xi_rad")
    eta = _alias("eta_rad")
    zeta = _alias("zeta_rad")

    def as_dict(self) -> dict:
        """The fields by name (the reset's ``info["initial_condition"]``)."""
        return dict(self.__dict__)


class Sampler:
    """Draws initial conditions of one scenario for one environment variant.

    ``equilibrium_fn(eta_rad, throttle) -> (alpha, V, gamma)`` supplies the
    high-alpha equilibria for ``equilibrium`` scenarios (cached per call site).
    """

    def __init__(self, name: str, variant: str, equilibrium_fn=None) -> None:
        self.scenario = for_variant(name, variant)
        self.variant = variant
        self.equilibrium_fn = equilibrium_fn
        if self.scenario.mixture:
            self.parts = [
                for_variant(n, variant)
                for n in self.scenario.mixture
                if variant in load(n).variants
            ]
        else:
            self.parts = [self.scenario]

    def sample(self, rng: np.random.Generator, curriculum: float = 1.0) -> InitialCondition:
        sc = (
            self.parts[int(rng.integers(len(self.parts)))] if len(self.parts) > 1 else self.parts[0]
        )
        d = {}
        # one draw of uniforms in a fixed key order (a single generator call is ~10x cheaper)
        u = rng.random(len(DRAW_KEYS)).tolist()  # Python floats: same values, cheaper arithmetic
        for key, uk in zip(DRAW_KEYS, u, strict=True):
            spec = sc.draw.get(key, DEFAULT_DRAW.get(key))
            if spec is None:
                continue
            if key == "bank_sign":
                d[key] = (1.0 if uk >= 0.5 else -1.0) if isinstance(spec, list) else float(spec)
                continue
            d[key] = _scaled(uk, spec, sc.mild.get(key), curriculum)
        rad = math.radians
        longitudinal = self.variant == "longitudinal"
        if sc.equilibrium is not None:
            eq = sc.equilibrium
            eta = rad(_uniform(rng, eq["eta_deg"], None, curriculum))
            throttle = _uniform(rng, eq.get("throttle", 0.0), None, curriculum)
            alpha, V, gamma = self.equilibrium_fn(eta, throttle)
            alpha += rad(d["perturb_alpha_deg"])
            V += d["perturb_V_mps"]
            theta = alpha + gamma
            d["eta_deg"] = math.degrees(eta)
            d["throttle"] = throttle
        else:
            V = d["V_mps"]
            alpha = rad(d["alpha_deg"])
            if "theta_deg" in d:
                theta = rad(d["theta_deg"])
            else:
                theta = alpha + rad(d.get("gamma_deg", 0.0))
        phi = rad(d.get("phi_deg", 0.0))
        if "bank_abs_deg" in d:
            phi = rad(d["bank_abs_deg"]) * d.get("bank_sign", 1.0)
            phi = math.atan2(math.sin(phi), math.cos(phi))
        ic = InitialCondition(
            V_mps=V,
            alpha_rad=alpha,
            beta_rad=rad(d["beta_deg"]),
            phi_rad=phi,
            theta_rad=theta,
            psi_rad=rad(d["psi_deg"]),
            p_rad_s=rad(d["p_dps"]),
            q_rad_s=rad(d["q_dps"]),
            r_rad_s=rad(d["r_dps"]),
            altitude_m=d["altitude_m"],
            xi_rad=rad(d["xi_deg"]),
            eta_rad=rad(d["eta_deg"]),
            zeta_rad=rad(d["zeta_deg"]),
            throttle=d["throttle"],
            scenario=sc.name,
        )
        if longitudinal:
            ic.beta_rad = ic.phi_rad = ic.psi_rad = ic.p_rad_s = ic.r_rad_s = 0.0
            ic.xi_rad = ic.zeta_rad = 0.0
        return ic
