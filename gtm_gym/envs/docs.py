"""The environments' documentation page, its numbers filled in from the defaults.

:data:`ENV_DOC` is the class docstring of the envs (Gymnasium's sections). Every limit,
default and weight in it comes from the objects that define them: the argument defaults
(:data:`gtm_gym.envs.config.DEFAULTS`), the reward presets, the default aircraft parameters
(:meth:`gtm_gym.dynamics.Parameters.seed`), the aero data's envelope
(:class:`gtm_gym.aero.model.Envelope`), the reward terms' scales
(:data:`gtm_gym.envs.config.REWARD_SCALES`), the built-in models' stall speeds (computed as
the envs compute them, :func:`gtm_gym.envs.setup.stall_speed_mps`) and the observation
layout (:mod:`gtm_gym.envs.layout`), so the page cannot drift from the code.
"""

from __future__ import annotations

import math
import string
import textwrap
from collections.abc import Mapping
from typing import Any

from gtm_gym.aero.model import BUILTIN, Envelope
from gtm_gym.dynamics.parameters import Parameters
from gtm_gym.envs import config, setup
from gtm_gym.envs.layout import (
    FULL,
    LONGITUDINAL,
    OBS_DESCRIPTION,
    OBS_FULL,
    OBS_LAYOUT,
    OBS_SENSOR,
    TERM_NAMES,
)

_TEMPLATE = string.Template(
    """Stall and upset recovery of NASA's Generic Transport Model (GTM T2, 5.5 % scale, 26 kg).

    ## Description
    The aircraft starts in an upset drawn from a named scenario (deep stall, stall, nose high,
    nose low, high bank, steep spiral, or a mixture) and the agent must recover it to steady,
    wings-level flight and hold it. The physics is the piecewise polynomial aerodynamic model
    of Cunis, Burlion and Condomines (the 2018 report by default, ``aero="cunis2019"`` for
    their corrected 2019 fit) with rigid-body equations of motion
    (:mod:`gtm_gym.dynamics`), integrated with a semi-implicit ROS2 step at ``physics_hz``.

    ## Action Space
    ``Box(-1, 1, (4,), float32)`` (full): aileron, elevator, rudder, throttle;
    ``Box(-1, 1, (2,), float32)`` (longitudinal): elevator, throttle. Surfaces map 0 -> 0 deg
    and +-1 -> the limits (aileron ${xi_range}, elevator ${eta_range}, rudder
    ${zeta_range}; negative elevator pitches nose up); throttle -1 -> idle
    (${thrust_idle_n} N), +1 -> full (${thrust_max_n} N). With
    ``action_mode="delta"`` actions are command rates (surfaces up to
    ``delta_surface_rate_dps``, default ${delta_surface_rate_dps} deg/s; throttle
    ``delta_throttle_rate``, default ${delta_throttle_rate}, of the range per second).
    Commands pass through the actuator model (${servo_hz} Hz servos rate-limited at
    ${servo_rate_dps} deg/s, engine lag) unless switched off.
    A non-finite action or a wrong shape raises ``ValueError``; finite actions outside the
    box are clipped.

    ## Observation Space
    ``Box(-inf, inf, float32)``; ``observation="full"`` (default) or ``"sensor"`` (no alpha,
    beta, gamma). Entries in order (``gtm_gym.envs.layout.OBS_LAYOUT``):

${observation_layouts}

${observation_table}

    ``observation_history=k`` (1 default, up to 8) stacks the last k observations, newest
    first: shape k times the above, names of the earlier frames suffixed with their age in
    agent steps (``alpha_t-1``); a reset fills every frame with the first observation.
    ``info["flight"]`` holds the physical state in SI units (names with units).

    ## Rewards
    A sum of named terms, ``info["reward_terms"]`` each step; weights from ``reward``
    (preset ``"dense"`` default, or ``"sparse"``: success/failure only) and
    ``reward_weights``. Shaping terms are per second of flight (times the agent step):
    ``alpha_excess`` -w (alpha - success alpha)+ / ${alpha_excess_deg} deg; ``flight_path``
    -w (success gamma - gamma)+ / ${flight_path_deg} deg; ``attitude`` -w |bank| /
    ${attitude_deg} deg; ``altitude_loss`` -w min(new altitude lost, ${altitude_loss_m} m) /
    ${altitude_loss_m} m (per step); ``load_factor`` -w (g beyond ${load_factor_margin_g} g
    inside the failure limits, at most ${load_factor_cap_g} g);
    ``control_effort`` -w mean(a^2); ``control_rate`` -w mean((a - a_prev)^2) (per step);
    ``success`` +w once; ``failure`` -w once; ``lateral_effort`` -w mean(aileron^2,
    rudder^2) (6-DoF; 0 on the longitudinal model: cross-control without the throttle)
    (``gtm_gym.envs.config.REWARD_SCALES``).
    The ``"dense"`` weights:
${dense_weights}.

    ## Starting State
    Drawn by the scenario (``scenario``; YAML files in ``gtm_gym/envs/scenarios``) from the
    environment's generator; redrawn until it lies inside the model's valid envelope and
    the failure limits. ``reset(options={"scenario": name, "state": {...}, "curriculum": c})``
    switches scenario, starts from an exact state (the ``info["flight"]`` names: V_mps,
    alpha_rad, beta_rad, phi_rad, theta_rad, psi_rad, p_rad_s, q_rad_s, r_rad_s, altitude_m,
    xi_rad, eta_rad, zeta_rad, and throttle 0..1; angles also as ``_deg``, rates as ``_dps``;
    :mod:`gtm_gym.envs.state_keys`) or scales severity (0..1).
    :func:`gtm_gym.envs.trimmed_level_start` gives a trimmed start and the action that
    holds it.

    ## Episode End
    Terminated on success: alpha < ${alpha_max_deg} deg, |bank| < ${bank_max_deg} deg,
    gamma > ${gamma_min_deg} deg, pitch < ${pitch_max_deg} deg (no longer a nose-high upset),
    |p|, |q|, |r| < ${rate_max_dps} deg/s and V >= ${speed_min_factor} x the model's 1-g stall
    speed (:func:`gtm_gym.dynamics.stall_speed`: ${stall_speeds}), held for ${hold_s} s
    (``success``); or on failure: altitude below
    ``failure.altitude_floor_m`` (${altitude_floor_m} m), leaving the aero data's envelope
    (alpha ${alpha_min_env}..${alpha_max_env} deg, |beta| ${beta_max_env} deg,
    |p_hat| ${phat_max}, |q_hat| ${qhat_max}, |r_hat| ${rhat_max}), load factor outside
    [${nz_min}, ${nz_max}] g, V above ``failure.overspeed_mps`` (${overspeed_mps} m/s), or a
    non-finite state.
    Truncated (not terminated) after ``max_episode_seconds`` (${max_episode_seconds} s).
    ``info["termination_reason"]`` is always present ("running" until the end); the last step
    carries ``info["episode_metrics"]``: recovered, time_to_recover_s, altitude_loss_m,
    peak_alpha_deg, nz_min, nz_max, control_activity (mean |delta a| per second per channel),
    duration_s, termination_reason.

    ## Arguments
    ``gym.make("GTMStallRecovery-v0", **kwargs)`` or ``config=`` (a YAML path or dict with the
    same keys; keyword arguments win): ``aero`` ("cunis2018", the default, alias "seed": the
    2018 report; "cunis2019": the authors' corrected fit; or a name imported with
    ``gtm-gym import-gtmpw``), ``params`` (None: the set the aero model is meant for, "seed"
    for cunis2018, "gtm_design" for cunis2019; or "seed" | "gtm_design"), ``scenario``,
    ``curriculum``, ``reward``, ``reward_weights``, ``observation``, ``observation_history``,
    ``action_mode``, ``agent_hz`` (${agent_hz}), ``physics_hz`` (None:
    ${physics_hz_defaults}; an integer multiple of agent_hz), ``integrator`` ("ros2" | "rk4"),
    ``max_episode_seconds``, ``surface_lag``, ``engine_lag``, ``blend_width_deg`` (smooth
    blend of the aero pieces), ``success`` and ``failure`` mappings (keys as above),
    ``delta_surface_rate_dps``, ``delta_throttle_rate``, ``render_mode``, ``info`` ("full"
    default; "minimal": ``info`` is empty except ``episode_metrics`` at an episode's end, for
    speed under Gymnasium's Sync/AsyncVectorEnv; the vector env then returns only the
    autoreset keys and ``episode_metrics``). Unknown keys, wrong types and out-of-range
    values raise ``gtm_gym.envs.config.ConfigError`` naming the key (unknown keys also
    ``TypeError``: :class:`~gtm_gym.envs.config.UnknownArgumentError`).

    ## Current state (read-only)
    ``env.unwrapped.flight`` (flight quantities, indexed by ``gtm_gym.envs.layout.G``, names
    ``flight_names``), ``commands`` (after the action map, names ``command_names``),
    ``reward_terms`` (names ``reward_term_names``) are live read-only numpy views (one row,
    or ``(num_envs, ...)`` for the vector env); ``episode`` gives ``time_s``, ``step``,
    ``max_steps`` and ``initial_condition`` (:mod:`gtm_gym.envs.views`).

    Robustness (``docs/robustness.md``; defaults give the nominal env bit for bit):
    ``wind`` (steady wind, shear, 1-cosine gusts), ``turbulence`` ("light" | "moderate" |
    "severe" | intensities and scales: Dryden), ``sensor_noise`` ("low" | "moderate" | "high"
    | per-channel noise and bias), ``observation_delay_steps``, ``randomize`` ("mild" |
    "strong" | parameter -> [low, high]) and ``aero`` as a list of models (one drawn per
    episode). The reset's ``info["perturbation"]`` lists the episode's draws; in moving air
    ``info["flight"]`` has ``V_mps``, alpha and beta relative to the air, gamma and
    ``groundspeed_mps`` inertial and the wind in body axes (``wind_u_mps``, ...).

    ## Vectorized environment
    ``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point",
    autoreset_mode=...)`` gives :class:`GTMStallRecoveryVectorEnv`: all aircraft in one
    compiled call. ``autoreset_mode`` NEXT_STEP (default, Gymnasium's: the step after an end
    resets that env), SAME_STEP (the last observation in ``infos["final_obs"]``, its info in
    ``infos["final_info"]``: ``episode_metrics``, ``flight`` (the single env's
    ``info["flight"]`` as arrays) and ``commands`` (the commands of the last step, after the
    action map); the returned observation starts the next episode) or DISABLED (reset with
    ``options={"reset_mask": mask}``). Env i reset with seed s equals a single env reset with
    seed s + i.
    ``gtm_gym.envs.sb3.SB3VecEnv`` adapts it to Stable-Baselines3.

    ## Version History
    * v0: initial release.
"""
)


def _num(v: float) -> str:
    """A number as the page prints it: shortest of 6 significant digits (12.0 -> 12)."""
    return f"{v:g}"


def _deg_range(lo_rad: float, hi_rad: float) -> str:
    lo, hi = math.degrees(lo_rad), math.degrees(hi_rad)
    return f"+-{_num(hi)} deg" if math.isclose(-lo, hi) else f"{_num(lo)}..+{_num(hi)} deg"


def _observation_layouts() -> str:
    lines = []
    for kind, kname in ((FULL, "6-DoF"), (LONGITUDINAL, "longitudinal")):
        for mode, mname in ((OBS_FULL, "full"), (OBS_SENSOR, "sensor")):
            names = OBS_LAYOUT[kind, mode]
            lines.append(
                textwrap.fill(
                    f"- {kname}, ``{mname}`` ({len(names)}): {', '.join(names)}",
                    width=92,
                    initial_indent="    ",
                    subsequent_indent="      ",
                )
            )
    return "\n".join(lines)


def _observation_table() -> str:
    width = max(len(n) for n in OBS_DESCRIPTION) + 4
    rows = [f"    | {'entry':<{width}} | value |", f"    |{'-' * (width + 2)}|-------|"]
    rows += [f"    | {'``' + n + '``':<{width}} | {d} |" for n, d in OBS_DESCRIPTION.items()]
    return "\n".join(rows)


def builtin_stall_speeds_mps() -> dict[str, float]:
    """The 1-g stall speed of each built-in aero model with its own parameter set (m/s).

    From :func:`gtm_gym.envs.setup.stall_speed_mps`, the function (and cache) the envs use
    for the success speed.
    """
    return {
        name: setup.stall_speed_mps(name, setup.resolve_params_name(name, None)) for name in BUILTIN
    }


def env_docstring(
    defaults: Mapping[str, Any] | None = None,
    params: Parameters | None = None,
    envelope: Envelope | None = None,
    physics_hz_by_model: Mapping[str, float] | None = None,
    stall_speeds_mps: Mapping[str, float] | None = None,
    reward_scales: Mapping[str, float] | None = None,
) -> str:
    """The env class docstring with the numbers of the given (default: the shipped) objects.

    ``stall_speeds_mps``: aero model name -> 1-g stall speed (default
    :func:`builtin_stall_speeds_mps`); ``reward_scales``: as
    :data:`gtm_gym.envs.config.REWARD_SCALES` (the default).
    """
    d = config.DEFAULTS if defaults is None else defaults
    p = Parameters.seed() if params is None else params
    e = Envelope() if envelope is None else envelope
    hz = config.PHYSICS_HZ_BY_MODEL if physics_hz_by_model is None else physics_hz_by_model
    vs = builtin_stall_speeds_mps() if stall_speeds_mps is None else stall_speeds_mps
    scales = config.REWARD_SCALES if reward_scales is None else reward_scales
    dense = config.REWARD_PRESETS["dense"]
    s, f = d["success"], d["failure"]
    values = {
        "xi_range": _deg_range(p.xi_min_rad, p.xi_max_rad),
        "eta_range": _deg_range(p.eta_min_rad, p.eta_max_rad),
        "zeta_range": _deg_range(p.zeta_min_rad, p.zeta_max_rad),
        "thrust_idle_n": _num(p.thrust_idle_n),
        "thrust_max_n": _num(p.thrust_max_n),
        "servo_hz": _num(p.servo_omega_rad_s / (2.0 * math.pi)),
        "servo_rate_dps": _num(math.degrees(p.servo_rate_max_rad_s)),
        "delta_surface_rate_dps": _num(d["delta_surface_rate_dps"]),
        "delta_throttle_rate": _num(d["delta_throttle_rate"]),
        "observation_layouts": _observation_layouts(),
        "observation_table": _observation_table(),
        "dense_weights": textwrap.fill(
            ", ".join(f"``{t}`` {_num(dense[t])}" for t in TERM_NAMES),
            width=92,
            initial_indent="    ",
            subsequent_indent="    ",
        ),
        **{k: _num(v) for k, v in s.items()},
        **{k: _num(v) for k, v in f.items()},
        "alpha_min_env": _num(math.degrees(e.alpha_min_rad)),
        "alpha_max_env": _num(math.degrees(e.alpha_max_rad)),
        "beta_max_env": _num(math.degrees(e.beta_max_rad)),
        "phat_max": _num(e.phat_max),
        "qhat_max": _num(e.qhat_max),
        "rhat_max": _num(e.rhat_max),
        "max_episode_seconds": _num(d["max_episode_seconds"]),
        "agent_hz": _num(d["agent_hz"]),
        "stall_speeds": ", ".join(f"{v:.1f} m/s on {k}" for k, v in vs.items()),
        **{k: _num(v) for k, v in scales.items()},
        "physics_hz_defaults": ", ".join(
            [f"{_num(v)} on {k}" for k, v in hz.items()]
            + [f"{_num(config.DEFAULT_PHYSICS_HZ)} otherwise"]
        ),
    }
    return _TEMPLATE.substitute(values)


#: The envs' class docstring (the shipped defaults).
ENV_DOC = env_docstring()
