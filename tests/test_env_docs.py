"""The env docstring's numbers come from the defaults (gtm_gym.envs.docs), not typed by hand."""

from __future__ import annotations

import copy
import math

from gtm_gym.aero.model import Envelope
from gtm_gym.dynamics import Parameters
from gtm_gym.envs import config, docs
from gtm_gym.envs.layout import OBS_DESCRIPTION, OBS_LAYOUT, TERM_NAMES
from gtm_gym.envs.single import GTMStallRecoveryEnv, GTMStallRecoveryLongitudinalEnv
from gtm_gym.envs.vector import GTMStallRecoveryVectorEnv


def test_envs_carry_the_generated_page():
    assert GTMStallRecoveryEnv.__doc__ == docs.ENV_DOC
    assert GTMStallRecoveryLongitudinalEnv.__doc__ == docs.ENV_DOC
    assert "$" not in docs.ENV_DOC  # every placeholder filled
    assert GTMStallRecoveryVectorEnv.__doc__  # its own page, not checked here


def test_page_states_the_default_limits_and_weights():
    doc = " ".join(docs.ENV_DOC.split())  # line breaks fall anywhere
    s, f = config.DEFAULTS["success"], config.DEFAULTS["failure"]
    assert f"alpha < {s['alpha_max_deg']:g} deg" in doc
    assert f"|bank| < {s['bank_max_deg']:g} deg" in doc
    assert f"held for {s['hold_s']:g} s" in doc
    assert f"({f['altitude_floor_m']:g} m)" in doc
    assert f"[{f['nz_min']:g}, {f['nz_max']:g}] g" in doc
    assert f"``max_episode_seconds`` ({config.DEFAULTS['max_episode_seconds']:g} s)" in doc
    p = Parameters.seed()
    assert f"idle ({p.thrust_idle_n:g} N)" in doc and f"({p.thrust_max_n:g} N)" in doc
    assert "aileron +-20 deg, elevator -30..+20 deg, rudder +-30 deg" in doc
    dense = config.REWARD_PRESETS["dense"]
    for t in TERM_NAMES:
        assert f"``{t}`` {dense[t]:g}" in doc
    sc = config.REWARD_SCALES
    assert f"(alpha - success alpha)+ / {sc['alpha_excess_deg']:g} deg" in doc
    assert f"(success gamma - gamma)+ / {sc['flight_path_deg']:g} deg" in doc
    assert f"|bank| / {sc['attitude_deg']:g} deg" in doc
    alt = sc["altitude_loss_m"]
    assert f"min(new altitude lost, {alt:g} m) / {alt:g} m" in doc
    assert f"beyond {sc['load_factor_margin_g']:g} g" in doc
    assert f"at most {sc['load_factor_cap_g']:g} g" in doc
    for layout in OBS_LAYOUT.values():
        assert ", ".join(layout) in doc
    for name, description in OBS_DESCRIPTION.items():
        assert f"``{name}``" in doc and description in doc


def test_page_follows_changed_defaults():
    """A different default changes the page: nothing in it is a copy of the number."""
    d = copy.deepcopy(config.DEFAULTS)
    d["success"]["alpha_max_deg"] = 13.5
    d["failure"]["overspeed_mps"] = 81.0
    d["agent_hz"] = 25.0
    p = Parameters.seed().replace(thrust_max_n=140.0, xi_max_rad=math.radians(25.0))
    e = Envelope(alpha_max_rad=math.radians(80.0))
    scales = dict(config.REWARD_SCALES, alpha_excess_deg=7.5, altitude_loss_m=40.0)
    scales["load_factor_cap_g"] = 4.25
    doc = docs.env_docstring(
        defaults=d,
        params=p,
        envelope=e,
        physics_hz_by_model={"x": 50.0},
        stall_speeds_mps={"x": 31.04, "y": 26.96},
        reward_scales=scales,
    )
    doc = " ".join(doc.split())
    assert "alpha < 13.5 deg" in doc and "(81 m/s)" in doc and "``agent_hz`` (25)" in doc
    assert "(140 N)" in doc and "aileron -20..+25 deg" in doc and "-5..80 deg" in doc
    assert "50 on x, 200 otherwise" in doc
    assert "stall_speed`: 31.0 m/s on x, 27.0 m/s on y)" in doc
    assert "success alpha)+ / 7.5 deg" in doc and "lost, 40 m) / 40 m" in doc
    assert "at most 4.25 g" in doc
    assert doc != docs.ENV_DOC


def test_quoted_stall_speeds_are_the_models():
    """The page quotes each built-in model's stall speed as the env computes it (the env's
    function and cache), and that is the trim's :func:`stall_speed` of the model."""
    from gtm_gym import aero
    from gtm_gym.dynamics import FullModel, stall_speed
    from gtm_gym.envs import setup

    quoted = docs.builtin_stall_speeds_mps()
    assert set(quoted) == set(aero.model.BUILTIN) == {"cunis2018", "cunis2019"}
    doc = " ".join(docs.ENV_DOC.split())
    assert ", ".join(f"{v:.1f} m/s on {k}" for k, v in quoted.items()) in doc
    for name, v in quoted.items():
        params = getattr(Parameters, aero.model.default_params_name(name))()
        assert v == stall_speed(FullModel(aero.load(name), params))[0]
        # the success speed of a default env of that model: speed_min_factor x this speed
        s = setup.Setup("full", None, {"aero": name})
        assert s.stall_speed_mps == v
    # the published 1-g stall speed of the GTM is about 28.6 m/s (MODEL_NOTES section 8)
    assert 27.0 < quoted["cunis2018"] < 28.6 and 27.5 < quoted["cunis2019"] < 29.0
