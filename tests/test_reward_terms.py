"""The value of every reward term, recomputed in the test from the documented formulas.

The env's docstring (``## Rewards``): shaping terms per second of flight (times the agent
step dt): ``alpha_excess`` -w (alpha - 12 deg)+ / 10 deg; ``flight_path`` -w (-5 deg -
gamma)+ / 30 deg; ``attitude`` -w |bank| / 180 deg; ``load_factor`` -w (g beyond 0.5 g inside
the failure limits [-1, 2.5] g, capped at 5 g); ``control_effort`` -w mean(a^2); per step:
``altitude_loss`` -w (new altitude lost, m) / 100 (capped at 100 m); ``control_rate`` -w
mean((a - a_prev)^2); events: ``success`` +w, ``failure`` -w; ``lateral_effort`` -w
mean(aileron^2, rudder^2) per second (6-DoF only, 0 on the longitudinal model). The states
are built by hand (``options["state"]``); the flight quantities after each step come from
``env.flight``. Distinct weights, so a term using another term's weight fails.

The second part pins the compiled functions of :mod:`gtm_gym.envs.reward` on hand-built inputs
(flight quantities, episode accumulators and configuration written slot by slot): each term's
value for a known state is worked out by hand in the test.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import gtm_gym  # noqa: F401
from gtm_gym.envs import config, reward
from gtm_gym.envs.layout import CF, END, END_NAMES, EP, TERM, TERM_NAMES, G

W = {
    "alpha_excess": 1.3,
    "flight_path": 0.7,
    "attitude": 0.45,
    "altitude_loss": 1.9,
    "load_factor": 2.2,
    "control_effort": 0.35,
    "control_rate": 0.6,
    "success": 11.0,
    "failure": 13.0,
    "lateral_effort": 0.8,
}
DT = 0.05  # 20 Hz agent step
#: The terms' fixed scales as documented; the kernel is checked against them below, and so
#: is ``config.REWARD_SCALES`` (which the env page quotes).
SCALES = {
    "alpha_excess_deg": 10.0,
    "flight_path_deg": 30.0,
    "attitude_deg": 180.0,
    "altitude_loss_m": 100.0,
    "load_factor_margin_g": 0.5,
    "load_factor_cap_g": 5.0,
}
FAILURES = {
    "altitude_floor",
    "envelope_alpha",
    "envelope_beta",
    "envelope_phat",
    "envelope_qhat",
    "envelope_rhat",
    "load_factor",
    "overspeed",
}


def expected(g, a, a_prev, alt_min_before, reason):
    """The documented terms for flight quantities ``g`` after a step with actions ``a``."""
    a, a_prev = np.clip(a, -1, 1), np.asarray(a_prev)
    margin, alt = SCALES["load_factor_margin_g"], SCALES["altitude_loss_m"]
    excess = max(0.0, g[G.NZ] - (2.5 - margin)) + max(0.0, (-1.0 + margin) - g[G.NZ])
    return {
        "alpha_excess": -W["alpha_excess"]
        * DT
        * max(0.0, g[G.ALPHA] - math.radians(12.0))
        / math.radians(SCALES["alpha_excess_deg"]),
        "flight_path": -W["flight_path"]
        * DT
        * max(0.0, math.radians(-5.0) - g[G.GAMMA])
        / math.radians(SCALES["flight_path_deg"]),
        "attitude": -W["attitude"] * DT * abs(g[G.PHI]) / math.radians(SCALES["attitude_deg"]),
        "altitude_loss": -W["altitude_loss"] * min(max(0.0, alt_min_before - g[G.ALT]), alt) / alt,
        "load_factor": -W["load_factor"] * DT * min(excess, SCALES["load_factor_cap_g"]),
        "control_effort": -W["control_effort"] * DT * float(np.mean(a**2)),
        "control_rate": -W["control_rate"] * float(np.mean((a - a_prev) ** 2)),
        "success": W["success"] if reason == "success" else 0.0,
        "failure": -W["failure"] if reason in FAILURES else 0.0,
        # aileron and rudder of the 6-DoF actions; none on the longitudinal model
        "lateral_effort": -W["lateral_effort"] * DT * 0.5 * (a[0] ** 2 + a[2] ** 2)
        if a.shape[0] == 4
        else 0.0,
    }


def fly(env_id, state, actions):
    """Step from ``state`` with ``actions`` (one row per step, repeated last) until the end;
    check every term each step. Returns the set of terms seen non-zero and the end."""
    env = gym.make(env_id, reward=W).unwrapped
    env.reset(seed=0, options={"state": state})
    # the held commands as actions: 0 surfaces, throttle 2 * 0.5 - 1 = 0
    a_prev = np.zeros(env.action_space.shape)
    alt_min = float(env.flight[G.ALT])
    seen = set()
    for k in range(200):
        a = np.asarray(actions[min(k, len(actions) - 1)], dtype=float)
        _, r, te, tr, info = env.step(a)
        want = expected(env.flight, a, a_prev, alt_min, info["termination_reason"])
        got = info["reward_terms"]
        for name, value in want.items():
            assert got[name] == pytest.approx(value, rel=1e-9, abs=1e-15), (k, name)
        assert r == pytest.approx(sum(want.values()), rel=1e-9, abs=1e-15)
        seen |= {n for n, v in got.items() if v != 0.0}
        a_prev = np.clip(a, -1, 1)
        alt_min = min(alt_min, float(env.flight[G.ALT]))
        if te or tr:
            return seen, info["termination_reason"]
    return seen, "running"


LEVEL = {
    "V": 40.0,
    "alpha": math.radians(3.0),
    "theta": math.radians(3.0),
    "altitude": 1000.0,
    "throttle": 0.5,
}


def test_terms_of_a_banked_stalled_descent():
    """alpha 20 deg, gamma -15 deg, bank 40 deg, surfaces moving: every shaping term."""
    state = {
        "V": 32.0,
        "alpha": math.radians(20.0),
        "theta": math.radians(5.0),
        "phi": math.radians(40.0),
        "altitude": 1000.0,
        "throttle": 0.5,
    }
    acts = [[0.4, 0.6, -0.3, 0.9], [-0.8, 0.2, 0.5, 0.1], [1.7, -2.0, 0.0, -1.0]]  # last: clipped
    seen, _ = fly("GTMStallRecovery-v0", state, acts * 4)
    want = {
        "alpha_excess",
        "flight_path",
        "attitude",
        "altitude_loss",
        "control_effort",
        "control_rate",
        "lateral_effort",
    }
    assert want <= seen


def test_load_factor_term_in_a_hard_pull():
    state = {
        "V": 60.0,
        "alpha": math.radians(2.0),
        "theta": math.radians(2.0),
        "altitude": 1000.0,
        "throttle": 0.5,
    }
    seen, _ = fly("GTMStallRecoveryLongitudinal-v0", state, [[-1.0, 0.0]])
    assert "load_factor" in seen and "lateral_effort" not in seen


def test_failure_term_at_the_altitude_floor():
    state = {"V": 40.0, "theta": -0.5, "altitude": 302.0, "throttle": 0.5}
    seen, reason = fly("GTMStallRecovery-v0", state, [[0.0, 0.0, 0.0, 0.0]])
    assert reason == "altitude_floor" and "failure" in seen


def test_success_term_after_the_hold():
    """Gentle level flight is recovered from the start: success after 3 s (60 steps)."""
    seen, reason = fly("GTMStallRecoveryLongitudinal-v0", LEVEL, [[0.0, 0.0]])
    assert reason == "success" and "success" in seen


# ---------------------------------------------------------------- the compiled terms, by hand


def hand_cfg():
    """The defaults the docstring states (dt 0.05 s, alpha 12 deg, gamma -5 deg, nz limits
    [-1, 2.5] g) and the distinct weights W, slot by slot."""
    cfg = np.zeros(CF.N)
    cfg[CF.DT_AGENT] = DT
    cfg[CF.S_ALPHA] = math.radians(12.0)
    cfg[CF.S_GAMMA] = math.radians(-5.0)
    cfg[CF.F_NZ_MIN], cfg[CF.F_NZ_MAX] = -1.0, 2.5
    cfg[CF.W0 : CF.W0 + TERM.N] = [W[n] for n in TERM_NAMES]
    return cfg


def hand_g(alpha_deg=3.0, gamma_deg=0.0, phi_deg=0.0, nz=1.0, alt_m=1000.0):
    g = np.zeros(G.N)
    g[G.ALPHA], g[G.GAMMA] = math.radians(alpha_deg), math.radians(gamma_deg)
    g[G.PHI], g[G.NZ], g[G.ALT], g[G.V] = math.radians(phi_deg), nz, alt_m, 40.0
    return g


def terms_of(code, g, alt_drop=0.0, effort=0.0, rate=0.0, lateral=0.0):
    t = np.full(TERM.N, np.nan)  # every slot must be written
    total = reward.reward_terms(code, g, alt_drop, effort, rate, lateral, hand_cfg(), t)
    return dict(zip(TERM_NAMES, t, strict=True)), total, t


# Tolerance: each value below is a handful of float64 operations (a degree-to-radian
# conversion, a division by pi / 18 ...), so it is exact up to a few ulp: rel 1e-12. A wrong
# weight, scale or limit changes a value by far more (the weights differ by >= 10 %).
REL = 1e-12


def test_every_shaping_term_of_a_known_state():
    """alpha 22 deg (10 deg over 12), gamma -35 deg (30 deg under -5), bank 90 deg (half of
    180), 50 m of new altitude lost (half of 100), nz 3 g (1 g beyond 2.5 - 0.5), effort
    0.5, rate 0.25, lateral 0.25: each term is its weight times 1, 1/2 or 1/4 (times dt where
    per second)."""
    got, total, t = terms_of(
        END.RUNNING,
        hand_g(22.0, -35.0, 90.0, 3.0),
        alt_drop=50.0,
        effort=0.5,
        rate=0.25,
        lateral=0.25,
    )
    want = {
        "alpha_excess": -1.3 * DT * 1.0,
        "flight_path": -0.7 * DT * 1.0,
        "attitude": -0.45 * DT * 0.5,
        "altitude_loss": -1.9 * 0.5,
        "load_factor": -2.2 * DT * 1.0,
        "control_effort": -0.35 * DT * 0.5,
        "control_rate": -0.6 * 0.25,
        "success": 0.0,
        "failure": 0.0,
        "lateral_effort": -0.8 * DT * 0.25,
    }
    assert list(got) == list(want)  # the order of TERM_NAMES
    for name, value in want.items():
        assert got[name] == pytest.approx(value, rel=REL, abs=0.0), name
    # the sum, added in TERM order: the same float operations, so equal bit for bit
    s = 0.0
    for v in t:
        s += v
    assert total == s


def test_terms_below_their_thresholds_are_zero():
    """Level flight inside every limit: alpha 11 deg, gamma -4 deg, nz in [-0.5, 2] g."""
    for nz in (-0.5, 1.0, 2.0):
        got, total, _ = terms_of(END.RUNNING, hand_g(11.0, -4.0, 0.0, nz))
        assert not any(got.values()) and total == 0.0, nz


def test_load_factor_below_and_capped():
    """nz -1.2 g: 0.7 g below -1 + 0.5; nz 100 g (a diverging step): capped at 5 g."""
    got, _, _ = terms_of(END.RUNNING, hand_g(nz=-1.2))
    assert got["load_factor"] == pytest.approx(-2.2 * DT * 0.7, rel=REL)
    got, _, _ = terms_of(END.RUNNING, hand_g(nz=100.0))
    assert got["load_factor"] == pytest.approx(-2.2 * DT * 5.0, rel=REL)


def test_altitude_loss_capped_at_the_scale():
    got, _, _ = terms_of(END.RUNNING, hand_g(), alt_drop=250.0)
    assert got["altitude_loss"] == pytest.approx(-1.9, rel=REL)


@pytest.mark.parametrize("code", range(END.N))
def test_event_terms_of_every_outcome(code):
    """success: +w only on a success; failure: -w on every end but success and the time
    limit; a non-finite end has no shaping terms at all."""
    name = END_NAMES[code]
    got, total, _ = terms_of(code, hand_g(22.0), effort=0.5, lateral=0.5)
    assert got["success"] == (11.0 if name == "success" else 0.0)
    assert got["failure"] == (-13.0 if name in FAILURES | {"non_finite"} else 0.0)
    if name == "non_finite":
        assert total == -13.0 and sum(v != 0.0 for v in got.values()) == 1
    else:
        assert got["alpha_excess"] == pytest.approx(-1.3 * DT, rel=REL)
        assert got["control_effort"] == pytest.approx(-0.35 * DT * 0.5, rel=REL)
        assert got["lateral_effort"] == pytest.approx(-0.8 * DT * 0.5, rel=REL)


def test_control_effort_and_rate_are_means_of_squares():
    """Dyadic numbers: the means are exact (0.375 = (0.25 + 0.25 + 1) / 4; the lateral
    effort of (aileron, elevator, rudder, throttle) = (0.5, -0.5, 1, 0) is (0.25 + 1) / 2; the
    two longitudinal actions have none)."""
    a, prev = np.array([0.5, -0.5, 1.0, 0.0]), np.zeros(4)
    assert reward.control_effort_rate(a, prev) == (0.375, 0.375, 0.625)
    assert reward.control_effort_rate(a, a.copy()) == (0.375, 0.0, 0.625)
    # elevator and throttle alone: no lateral effort
    assert reward.control_effort_rate(np.array([0.0, 1.0, 0.0, -1.0]), np.zeros(4))[2] == 0.0
    assert reward.control_effort_rate(np.array([1.0, -1.0]), np.array([-1.0, 1.0])) == (
        1.0,
        4.0,
        0.0,
    )


def test_peaks_and_new_altitude_lost():
    """From 1000 m: down to 980 m loses 20 m; back up to 990 m loses none; an invalid state
    (outside the data) at 500 m and 40 g counts for nothing."""
    ep = np.zeros(EP.N)
    ep[EP.ALT_MIN], ep[EP.PEAK_ALPHA], ep[EP.NZ_MIN], ep[EP.NZ_MAX] = 1000.0, 0.1, 1.0, 1.0
    assert reward.update_peaks(ep, hand_g(alpha_deg=20.0, nz=2.0, alt_m=980.0), True) == 20.0
    assert ep[EP.ALT_MIN] == 980.0 and ep[EP.NZ_MAX] == 2.0 and ep[EP.NZ_MIN] == 1.0
    assert ep[EP.PEAK_ALPHA] == math.radians(20.0)
    assert reward.update_peaks(ep, hand_g(alpha_deg=5.0, nz=0.5, alt_m=990.0), True) == 0.0
    assert ep[EP.ALT_MIN] == 980.0 and ep[EP.NZ_MIN] == 0.5
    assert ep[EP.PEAK_ALPHA] == math.radians(20.0)
    before = ep.copy()
    assert reward.update_peaks(ep, hand_g(alpha_deg=60.0, nz=40.0, alt_m=500.0), False) == 0.0
    assert (ep == before).all()


def test_the_configs_scales_are_the_kernels():
    """The page quotes ``config.REWARD_SCALES``; the kernel is checked against SCALES above."""
    assert config.REWARD_SCALES == SCALES
