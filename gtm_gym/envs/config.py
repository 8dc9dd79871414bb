"""Environment configuration: defaults, validation, YAML loading.

Every keyword argument of the environments is a key here. Unknown keys,
wrong types and out-of-range values are refused at construction with a
message naming the key and what is allowed.
"""

from __future__ import annotations

import copy
import math
import numbers
import os
from collections.abc import Mapping
from importlib import resources
from typing import Any

import numpy as np
import yaml

from gtm_gym.aero.model import canonical_name
from gtm_gym.envs import perturbation
from gtm_gym.envs.errors import ConfigError, UnknownArgumentError
from gtm_gym.envs.layout import ALT_SCALE, TERM_NAMES

#: The reward terms (one list: :data:`gtm_gym.envs.layout.TERM_NAMES`).
REWARD_TERMS = TERM_NAMES

REWARD_PRESETS: dict[str, dict[str, float]] = {
    # per-second weights for the shaping terms, per-event for success/failure
    "dense": {
        "alpha_excess": 1.0,
        "flight_path": 1.0,
        "attitude": 0.5,
        "altitude_loss": 1.0,
        "load_factor": 2.0,
        "control_effort": 0.05,
        "control_rate": 0.1,
        "success": 10.0,
        "failure": 10.0,
        "lateral_effort": 0.0,
    },
    "sparse": {
        "alpha_excess": 0.0,
        "flight_path": 0.0,
        "attitude": 0.0,
        "altitude_loss": 0.0,
        "load_factor": 0.0,
        "control_effort": 0.0,
        "control_rate": 0.0,
        "success": 1.0,
        "failure": 1.0,
        "lateral_effort": 0.0,
    },
}

#: The fixed scales of the shaping reward terms (not arguments: the weights above scale the
#: terms): the reward kernel's (:func:`gtm_gym.envs.reward.reward_terms`), checked against
#: it by ``tests/test_reward_terms.py``; the env page quotes them from here.
REWARD_SCALES: dict[str, float] = {
    "alpha_excess_deg": 10.0,  # alpha above the success limit, per this many degrees
    "flight_path_deg": 30.0,  # gamma below the success limit, per this many degrees
    "attitude_deg": 180.0,  # |bank| per this many degrees
    "altitude_loss_m": ALT_SCALE,  # new altitude lost per step, per (and capped at) this
    "load_factor_margin_g": 0.5,  # penalised from this far inside the failure limits
    "load_factor_cap_g": 5.0,  # the excess is capped (a diverging step cannot dominate)
}

DEFAULTS: dict[str, Any] = {
    "aero": "cunis2018",
    "params": None,  # None: the parameter set the aero model is meant for
    "scenario": "mixed",
    "curriculum": 1.0,
    "reward": "dense",
    "reward_weights": {},
    "observation": "full",
    # frames per observation: the newest, then the agent steps before it (1: no history)
    "observation_history": 1,
    "action_mode": "absolute",
    "agent_hz": 20.0,
    "physics_hz": None,  # None: the aero model's default (PHYSICS_HZ_BY_MODEL, else 200)
    "integrator": "ros2",
    "max_episode_seconds": 30.0,
    "surface_lag": True,
    "engine_lag": True,
    "blend_width_deg": 0.0,
    "success": {
        "alpha_max_deg": 12.0,
        "bank_max_deg": 10.0,
        "gamma_min_deg": -5.0,
        "pitch_max_deg": 25.0,
        "rate_max_dps": 15.0,
        "speed_min_factor": 1.1,
        "hold_s": 3.0,
    },
    "failure": {
        "altitude_floor_m": 300.0,
        "nz_min": -1.0,
        "nz_max": 2.5,
        "overspeed_mps": 75.0,
    },
    "delta_surface_rate_dps": 120.0,
    "delta_throttle_rate": 1.0,
    "render_mode": None,
    # "full": termination_reason, time_s, flight, reward_terms every step; "minimal": nothing
    # but episode_metrics at an episode's end (faster under Gymnasium's Sync/AsyncVectorEnv)
    "info": "full",
    # robustness (gtm_gym.envs.perturbation; None / 0: still air, exact sensors, nominal)
    "wind": None,
    "turbulence": None,
    "sensor_noise": None,
    "observation_delay_steps": 0,
    "randomize": None,
}

# Physics rate per built-in model when ``physics_hz`` is not given. The corrected 2019 fit is far
# less stiff than the 2018 one (roll pole -4 1/s against -175): ROS2 at 10 ms keeps its errors
# 13-89x below what 5 ms gives on the 2018 fit (benchmarks/results/integration.md), at half the
# cost. Everything else, imported tables included, runs at 200 Hz.
PHYSICS_HZ_BY_MODEL = {"cunis2019": 100.0}
DEFAULT_PHYSICS_HZ = 200.0

_NUMBER_RANGES: dict[str, tuple[float, float]] = {
    "curriculum": (0.0, 1.0),
    "agent_hz": (1.0, 100.0),
    "physics_hz": (20.0, 2000.0),
    "max_episode_seconds": (1.0, 600.0),
    "blend_width_deg": (0.0, 10.0),
    "delta_surface_rate_dps": (1.0, 300.0),
    "delta_throttle_rate": (0.01, 10.0),
    "success.alpha_max_deg": (-5.0, 30.0),
    "success.bank_max_deg": (0.0, 90.0),
    "success.gamma_min_deg": (-45.0, 45.0),
    "success.pitch_max_deg": (0.0, 90.0),
    "success.rate_max_dps": (0.1, 180.0),
    "success.speed_min_factor": (0.5, 3.0),
    "success.hold_s": (0.0, 60.0),
    "failure.altitude_floor_m": (-1e5, 1e5),
    "failure.nz_min": (-10.0, 1.0),
    "failure.nz_max": (1.0, 10.0),
    "failure.overspeed_mps": (10.0, 300.0),
}
_CHOICES: dict[str, tuple] = {
    "params": (None, "seed", "gtm_design"),
    "observation": ("full", "sensor"),
    "action_mode": ("absolute", "delta"),
    "integrator": ("ros2", "rk4"),
    "render_mode": (None, "rgb_array", "human"),
    "info": ("full", "minimal"),
}
_BOOLS = ("surface_lag", "engine_lag")


# frames an observation may stack (observation_history); 8 frames are 0.4 s at 20 Hz
MAX_OBSERVATION_HISTORY = 8

# a reward weight above this could overflow a reward (float32 in SB3) for absurd states
MAX_REWARD_WEIGHT = 1e6


def is_number(v: Any) -> bool:
    """A real number, Python or numpy scalar (``np.float32(30)``), but not a bool."""
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))


def is_integer(v: Any) -> bool:
    """An integer, Python or numpy, but not a bool."""
    return isinstance(v, numbers.Integral) and not isinstance(v, (bool, np.bool_))


def load_config_file(path: str | os.PathLike) -> dict:
    try:
        with open(path, encoding="utf-8") as f:
            data = yaml.safe_load(f)
    except OSError as e:
        raise ConfigError(f"config: cannot read {path}: {e}") from e
    except UnicodeDecodeError as e:
        raise ConfigError(f"config: {path} is not UTF-8 text ({e.reason} at byte {e.start})") from e
    except yaml.YAMLError as e:
        raise ConfigError(f"config: {path} is not valid YAML: {e}") from e
    if data is None:
        return {}
    if not isinstance(data, Mapping):
        raise ConfigError(f"config: {path} must hold a mapping of arguments, got {type(data)}")
    return dict(data)


def resolve(config: str | os.PathLike | Mapping | None, kwargs: Mapping[str, Any]) -> dict:
    """Defaults, then ``config`` (YAML path or mapping), then keyword arguments; validated."""
    merged = copy.deepcopy(DEFAULTS)
    layers = []
    if config is not None:
        if isinstance(config, Mapping):
            layers.append(dict(config))
        elif isinstance(config, (str, os.PathLike)):
            layers.append(load_config_file(config))
        else:
            raise ConfigError(f"config must be a YAML path or a mapping, got {type(config)}")
    layers.append(dict(kwargs))
    for layer in layers:
        for key, value in layer.items():
            if key not in DEFAULTS:
                # Python's wording for a bad keyword, which argument probers match on
                raise UnknownArgumentError(
                    f"got an unexpected keyword argument {key!r} (unknown argument {key!r}; "
                    f"allowed: {', '.join(sorted(DEFAULTS))})"
                )
            if isinstance(DEFAULTS[key], dict) and key != "reward_weights":
                if not isinstance(value, Mapping):
                    raise ConfigError(f"{key} must be a mapping, got {value!r}")
                for sub, v in value.items():
                    if sub not in DEFAULTS[key]:
                        raise UnknownArgumentError(
                            f"unknown argument {key}.{sub}; allowed: "
                            f"{', '.join(sorted(DEFAULTS[key]))}"
                        )
                    merged[key][sub] = v
            else:
                merged[key] = value
    if merged["physics_hz"] is None:
        # a list of models shares one physics rate: the finest any of them needs
        names = merged["aero"] if isinstance(merged["aero"], (list, tuple)) else [merged["aero"]]
        merged["physics_hz"] = max(
            (_model_physics_hz(n) for n in names if isinstance(n, str)),
            default=DEFAULT_PHYSICS_HZ,
        )
    validate(merged)
    return merged


def _model_physics_hz(name: str) -> float:
    """The default physics rate of an aero model name (aliases resolved by the aero layer)."""
    return PHYSICS_HZ_BY_MODEL.get(canonical_name(name), DEFAULT_PHYSICS_HZ)


def validate(cfg: dict) -> None:  # noqa: C901 (one check per configuration key)
    for key, (lo, hi) in _NUMBER_RANGES.items():
        head, _, sub = key.partition(".")
        v = cfg[head][sub] if sub else cfg[head]
        if not is_number(v) or not math.isfinite(v) or not (lo <= v <= hi):
            raise ConfigError(f"{key} must be a number in [{lo}, {hi}], got {v!r}")
    for key, choices in _CHOICES.items():
        if cfg[key] not in choices:
            raise ConfigError(f"{key} must be one of {choices}, got {cfg[key]!r}")
    for key in _BOOLS:
        if not isinstance(cfg[key], bool):
            raise ConfigError(f"{key} must be true or false, got {cfg[key]!r}")

    h = cfg["observation_history"]
    if not is_integer(h) or not 1 <= h <= MAX_OBSERVATION_HISTORY:
        raise ConfigError(
            f"observation_history must be an integer in [1, {MAX_OBSERVATION_HISTORY}], got {h!r}"
        )
    perturbation.validate(cfg)  # aero (a name or a list), wind, turbulence, noise, randomize
    for key in ("scenario",):
        if not isinstance(cfg[key], str) or not cfg[key]:
            raise ConfigError(f"{key} must be a non-empty string, got {cfg[key]!r}")
    reward = cfg["reward"]
    if isinstance(reward, str):
        if reward not in REWARD_PRESETS:
            raise ConfigError(f"reward must be one of {tuple(REWARD_PRESETS)} or a mapping")
    elif isinstance(reward, Mapping):
        _check_weights("reward", reward)
    else:
        raise ConfigError(f"reward must be a preset name or a mapping, got {reward!r}")
    if not isinstance(cfg["reward_weights"], Mapping):
        raise ConfigError("reward_weights must be a mapping of term -> weight")
    _check_weights("reward_weights", cfg["reward_weights"])
    ratio = cfg["physics_hz"] / cfg["agent_hz"]
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise ConfigError(
            f"physics_hz ({cfg['physics_hz']}) must be an integer multiple of agent_hz "
            f"({cfg['agent_hz']})"
        )
    steps = cfg["max_episode_seconds"] * cfg["agent_hz"]
    if abs(steps - round(steps)) > 1e-6:
        raise ConfigError("max_episode_seconds * agent_hz must be a whole number of steps")
    if cfg["failure"]["nz_min"] >= cfg["failure"]["nz_max"]:
        raise ConfigError("failure.nz_min must be < failure.nz_max")


def _check_weights(name: str, weights: Mapping) -> None:
    for term, w in weights.items():
        if term not in REWARD_TERMS:
            raise ConfigError(f"{name}: unknown reward term {term!r}; allowed: {REWARD_TERMS}")
        if not is_number(w) or not math.isfinite(w) or not 0 <= w <= MAX_REWARD_WEIGHT:
            raise ConfigError(
                f"{name}.{term} must be a number in [0, {MAX_REWARD_WEIGHT:g}], got {w!r}"
            )


def reward_weights(cfg: dict) -> dict[str, float]:
    reward = cfg["reward"]
    base = (
        dict(REWARD_PRESETS[reward]) if isinstance(reward, str) else {t: 0.0 for t in REWARD_TERMS}
    )
    if not isinstance(reward, str):
        base.update(reward)
    base.update(cfg["reward_weights"])
    return {t: float(base[t]) for t in REWARD_TERMS}


def packaged(name: str) -> str:
    """Path of a file shipped in ``gtm_gym/envs/`` (works from an installed wheel)."""
    return str(resources.files("gtm_gym.envs").joinpath(name))
