"""One key scheme for start states (issue 11): the names with units of ``info["flight"]``."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from gtm_gym.envs.layout import G_NAMES
from gtm_gym.envs.scenarios import InitialCondition
from gtm_gym.envs.state_keys import (
    ACCEPTED_STATE_KEYS,
    SHORT_STATE_KEYS,
    START_STATE_KEYS,
    canonical_state,
)


def test_start_state_keys_are_the_flight_names_and_the_initial_condition_fields():
    # every start quantity but the lever position is reported by info["flight"] by that name
    assert set(START_STATE_KEYS) - set(G_NAMES) == {"throttle"}
    fields = [f.name for f in dataclasses.fields(InitialCondition)]
    assert fields == [*START_STATE_KEYS, "scenario"]


def test_short_names_read_the_same_fields():
    values = {k: float(i) + 0.5 for i, k in enumerate(START_STATE_KEYS)}
    ic = InitialCondition(**values, scenario="custom")
    assert len(SHORT_STATE_KEYS) == len(START_STATE_KEYS) - 1
    for short, canonical in SHORT_STATE_KEYS.items():
        assert getattr(ic, short) == values[canonical]
    assert ic.as_dict() == {**values, "scenario": "custom"}
    with pytest.raises(AttributeError):
        ic.V = 3.0  # the aliases are read-only: one field holds the value


def test_units_convert_and_canonical_keys_pass_unchanged():
    out = canonical_state({"V_mps": 40.0, "alpha_deg": 10.0, "q_dps": -3.0, "theta": 0.2})
    assert out == {
        "V_mps": 40.0,
        "alpha_rad": math.radians(10.0),  # the same product, bit for bit
        "q_rad_s": math.radians(-3.0),
        "theta_rad": 0.2,
    }
    # numpy scalars are numbers; the value is a Python float afterwards
    out = canonical_state({"altitude_m": np.float32(500.0)})
    assert out == {"altitude_m": 500.0} and type(out["altitude_m"]) is float
    # every accepted key maps to a canonical one, with factor 1 or the degree factor
    for key, (canonical, factor) in ACCEPTED_STATE_KEYS.items():
        assert canonical in START_STATE_KEYS
        assert factor in (1.0, math.pi / 180.0), key


@pytest.mark.parametrize(
    ("state", "needle"),
    [
        ({"alpha_rad": 0.1, "alpha_deg": 5.0}, "alpha is given twice (alpha_deg, alpha_rad)"),
        ({"V": 30.0, "V_mps": 30.0}, "V is given twice"),
        ({"alpha_dps": 1.0}, "unknown keys ['alpha_dps']"),
        ({"speed": 1.0}, "allowed ('V_mps', 'alpha_rad'"),
        ({"q_dps": True}, "options['state']['q_dps'] must be a finite number"),
        ({"V_mps": np.bool_(True)}, "must be a finite number"),
        ({"theta_deg": float("nan")}, "must be a finite number"),
        ({"altitude_m": "1000"}, "must be a finite number"),
    ],
)
def test_bad_start_states_name_the_key(state, needle):
    with pytest.raises(ValueError) as e:
        canonical_state(state)
    assert needle in str(e.value)


def test_not_a_mapping():
    with pytest.raises(ValueError, match="must be a dict of"):
        canonical_state([("V_mps", 30.0)])  # type: ignore[arg-type]


def test_env_start_state_in_any_accepted_keys_is_the_same_start_bit_for_bit():
    import gymnasium as gym

    import gtm_gym  # noqa: F401

    deg = {"V_mps": 35.0, "alpha_deg": 8.0, "theta_deg": 20.0, "q_dps": 2.0, "phi_deg": 20.0}
    rad = {
        "V_mps": 35.0,
        "alpha_rad": math.radians(8.0),
        "theta_rad": math.radians(20.0),
        "q_rad_s": math.radians(2.0),
        "phi_rad": math.radians(20.0),
    }
    short = {"V": 35.0, "alpha": rad["alpha_rad"], "theta": rad["theta_rad"]}
    short |= {"q": rad["q_rad_s"], "phi": rad["phi_rad"]}
    runs = []
    for state in (deg, rad, short):
        env = gym.make("GTMStallRecovery-v0")
        obs, info = env.reset(seed=3, options={"state": state})
        trace = [obs]
        action = np.full(env.action_space.shape, 0.1, dtype=np.float32)
        for _ in range(20):
            trace.append(env.step(action)[0])
        runs.append((np.array(trace), info))
    for trace, info in runs[1:]:
        np.testing.assert_array_equal(trace, runs[0][0])
        assert info["initial_condition"] == runs[0][1]["initial_condition"]
    ic = runs[0][1]["initial_condition"]
    assert list(ic) == [*START_STATE_KEYS, "scenario"]
    # the start's flight quantities are the initial condition, named alike
    flight = runs[0][1]["flight"]
    for key in ("V_mps", "alpha_rad", "theta_rad", "q_rad_s", "phi_rad", "altitude_m"):
        assert flight[key] == pytest.approx(ic[key], rel=1e-12, abs=1e-12), key


def test_env_refuses_a_bad_state_naming_the_key():
    import gymnasium as gym

    import gtm_gym  # noqa: F401

    env = gym.make("GTMStallRecoveryLongitudinal-v0")
    with pytest.raises(ValueError, match="alpha is given twice"):
        env.reset(seed=0, options={"state": {"alpha": 0.1, "alpha_deg": 3.0}})
    with pytest.raises(ValueError, match=r"\['V_mps'\] must be > 0 m/s"):
        env.reset(seed=0, options={"state": {"V_mps": -1.0}})
