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
    doc = docs.env_docstring(defaults=d, params=p, envelope=e, physics_hz_by_model={"x": 50.0})
    doc = " ".join(doc.split())
    assert "alpha < 13.5 deg" in doc and "(81 m/s)" in doc and "``agent_hz`` (25)" in doc
    assert "(140 N)" in doc and "aileron -20..+25 deg" in doc and "-5..80 deg" in doc
    assert "50 on x, 200 otherwise" in doc
    assert doc != docs.ENV_DOC


def test_quoted_stall_speeds_are_the_models():
    """The stall speeds are results of the trim, not defaults: quoted, and checked here."""
    from gtm_gym import aero
    from gtm_gym.dynamics import FullModel, stall_speed

    for name in ("cunis2018", "cunis2019"):
        params = getattr(Parameters, aero.model.default_params_name(name))()
        v = stall_speed(FullModel(aero.load(name), params))[0]
        assert f"{v:.1f} m/s on {name}" in " ".join(docs.ENV_DOC.split())
