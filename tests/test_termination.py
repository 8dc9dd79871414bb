"""The compiled end-of-episode code (:mod:`gtm_gym.envs.termination`) on hand-built inputs.

Flight quantities, state and configuration are written slot by slot: a known state gives a
known :class:`~gtm_gym.envs.layout.END` code. The limits are round numbers and every check
compares with a strict or non-strict inequality, so the states just inside and outside a
limit are exact (no tolerance); ``test_env.py`` covers the same code through the env.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gtm_gym.envs import termination as tm
from gtm_gym.envs.layout import CF, DIVERGED, END, END_NAMES, EP, G

DT = 0.05


def hand_cfg():
    cfg = np.zeros(CF.N)
    cfg[CF.DT_AGENT], cfg[CF.MAX_STEPS] = DT, 600.0
    cfg[CF.S_ALPHA], cfg[CF.S_BANK] = math.radians(12.0), math.radians(10.0)
    cfg[CF.S_GAMMA], cfg[CF.S_PITCH] = math.radians(-5.0), math.radians(25.0)
    cfg[CF.S_RATE], cfg[CF.S_HOLD] = math.radians(15.0), 3.0
    cfg[CF.F_ALT_FLOOR], cfg[CF.F_NZ_MIN], cfg[CF.F_NZ_MAX] = 300.0, -1.0, 2.5
    cfg[CF.F_OVERSPEED] = 75.0
    cfg[CF.E_ALPHA_MIN], cfg[CF.E_ALPHA_MAX] = -0.2, 0.8
    cfg[CF.E_BETA], cfg[CF.E_PHAT], cfg[CF.E_QHAT], cfg[CF.E_RHAT] = 0.5, 0.1, 0.06, 0.1
    return cfg


def level():
    """Recovered level flight: 40 m/s at 1000 m, alpha 3 deg, 1 g, no rates."""
    g = np.zeros(G.N)
    g[G.V], g[G.ALT], g[G.NZ] = 40.0, 1000.0, 1.0
    g[G.ALPHA], g[G.THETA] = math.radians(3.0), math.radians(3.0)
    return g


X = np.ones(13)  # a finite state vector (outcome only checks it is finite)

# one change per limit, just past it, and the code it gives
PAST = [
    (G.ALT, 299.0, END.ALTITUDE_FLOOR),
    (G.ALPHA, 0.81, END.ENVELOPE_ALPHA),
    (G.ALPHA, -0.21, END.ENVELOPE_ALPHA),
    (G.BETA, -0.51, END.ENVELOPE_BETA),
    (G.PHAT, 0.11, END.ENVELOPE_PHAT),
    (G.QHAT, -0.07, END.ENVELOPE_QHAT),
    (G.RHAT, 0.11, END.ENVELOPE_RHAT),
    (G.NZ, 2.6, END.LOAD_FACTOR),
    (G.NZ, -1.1, END.LOAD_FACTOR),
    (G.V, 75.5, END.OVERSPEED),
]
# the same quantities exactly at their limits: inside
AT = [
    (G.ALT, 300.0),
    (G.ALPHA, 0.8),
    (G.ALPHA, -0.2),
    (G.BETA, 0.5),
    (G.PHAT, -0.1),
    (G.QHAT, 0.06),
    (G.RHAT, -0.1),
    (G.NZ, 2.5),
    (G.NZ, -1.0),
    (G.V, 75.0),
]


def test_a_state_inside_every_limit_runs():
    assert tm.outcome(level(), X, hand_cfg()) == END.RUNNING


@pytest.mark.parametrize(("slot", "value", "code"), PAST)
def test_each_limit_gives_its_code(slot, value, code):
    g = level()
    g[slot] = value
    assert END_NAMES[tm.outcome(g, X, hand_cfg())] == END_NAMES[code]


@pytest.mark.parametrize(("slot", "value"), AT)
def test_a_state_at_a_limit_is_inside(slot, value):
    g = level()
    g[slot] = value
    assert tm.outcome(g, X, hand_cfg()) == END.RUNNING


def test_the_order_of_the_checks():
    """A state past the limits from row k of PAST on names row k's code: the checks run in
    the order of PAST (altitude, envelope, load factor, overspeed), the first one wins."""
    cfg = hand_cfg()
    for k, (_, _, code) in enumerate(PAST):
        g = level()
        for slot, value, _ in PAST[k:]:
            g[slot] = value
        assert END_NAMES[tm.outcome(g, X, cfg)] == END_NAMES[code], k


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_state_or_quantity(bad):
    cfg = hand_cfg()
    x = X.copy()
    x[5] = bad
    g = level()
    g[G.ALT] = 0.0  # also below the floor: non-finite comes first
    assert tm.outcome(g, x, cfg) == END.NON_FINITE
    g = level()
    g[G.THRUST] = bad  # a quantity no limit reads
    assert tm.outcome(g, X, cfg) == END.NON_FINITE


def test_diverged_quantity_is_non_finite():
    """Finite in float64 yet beyond DIVERGED (it would overflow nothing, but it is a runaway)."""
    g = level()
    g[G.P] = DIVERGED * 1.5
    assert tm.outcome(g, X, hand_cfg()) == END.NON_FINITE
    g[G.P] = DIVERGED
    assert tm.outcome(g, X, hand_cfg()) == END.RUNNING


# each success condition broken on its own (level() meets them all at 30 m/s min speed)
NOT_RECOVERED = [
    (G.ALPHA, math.radians(12.0)),  # strict: at the limit is not recovered
    (G.THETA, math.radians(25.0)),
    (G.PHI, math.radians(-10.0)),
    (G.GAMMA, math.radians(-5.0)),
    (G.P, math.radians(-15.0)),
    (G.Q, math.radians(15.0)),
    (G.R, math.radians(16.0)),
    (G.V, 29.9),
]


def test_recovered_now_level_flight():
    assert tm.recovered_now(level(), hand_cfg(), 30.0)
    assert tm.recovered_now(level(), hand_cfg(), 40.0)  # airspeed >= the minimum
    assert not tm.recovered_now(level(), hand_cfg(), 40.5)


@pytest.mark.parametrize(("slot", "value"), NOT_RECOVERED)
def test_recovered_now_each_condition(slot, value):
    g = level()
    g[slot] = value
    assert not tm.recovered_now(g, hand_cfg(), 30.0)
    g[slot] = 0.9 * value if slot != G.V else 30.0  # just inside
    assert tm.recovered_now(g, hand_cfg(), 30.0)


def fly_steps(cfg, g, n, ep=None):
    """``n`` agent steps at ``g`` through step_end, the env's bookkeeping of T and STEPS."""
    ep = np.zeros(EP.N) if ep is None else ep
    ep[EP.T_RECOVER] = np.nan
    codes = []
    for _ in range(n):
        ep[EP.T] += DT
        ep[EP.STEPS] += 1.0
        codes.append(tm.step_end(END.RUNNING, g, ep, cfg, 30.0))
    return codes, ep


def test_success_after_the_hold():
    """Recovered from the first step: success on step 60 (3 s of 0.05 s steps; the sum of
    the steps is 2.9999999999999973, hence the 1e-9 s slack), the hold began at t = 0."""
    codes, ep = fly_steps(hand_cfg(), level(), 60)
    assert codes[:59] == [END.RUNNING] * 59 and codes[59] == END.SUCCESS
    assert ep[EP.HOLD] < 3.0  # without the slack the hold would need a 61st step
    assert ep[EP.T_RECOVER] == pytest.approx(0.0, abs=1e-12)


def test_a_break_restarts_the_hold():
    cfg = hand_cfg()
    codes, ep = fly_steps(cfg, level(), 40)
    bad = level()
    bad[G.PHI] = math.radians(20.0)
    ep[EP.T] += DT
    ep[EP.STEPS] += 1.0
    assert tm.step_end(END.RUNNING, bad, ep, cfg, 30.0) == END.RUNNING and ep[EP.HOLD] == 0.0
    codes, ep = fly_steps(cfg, level(), 60, ep)
    assert codes.index(END.SUCCESS) == 59
    # the hold began after the 41st step: t = 41 dt (40 steps, the break, then 60 more)
    assert ep[EP.T_RECOVER] == pytest.approx(41 * DT, abs=1e-9)


def test_time_limit_and_its_precedence():
    cfg = hand_cfg()
    cfg[CF.MAX_STEPS] = 10.0
    stalled = level()
    stalled[G.ALPHA] = math.radians(20.0)
    codes, _ = fly_steps(cfg, stalled, 10)
    assert codes == [END.RUNNING] * 9 + [END.TIME_LIMIT]
    # a success on the last step is a success; a failure code passes unchanged
    cfg[CF.MAX_STEPS] = 60.0
    codes, _ = fly_steps(cfg, level(), 60)
    assert codes[-1] == END.SUCCESS
    ep = np.zeros(EP.N)
    ep[EP.STEPS] = 100.0
    assert tm.step_end(END.LOAD_FACTOR, level(), ep, cfg, 30.0) == END.LOAD_FACTOR
    assert ep[EP.HOLD] == 0.0


def test_classes_of_codes():
    failures = {
        "altitude_floor",
        "envelope_alpha",
        "envelope_beta",
        "envelope_phat",
        "envelope_qhat",
        "envelope_rhat",
        "load_factor",
        "overspeed",
        "non_finite",
    }
    outside_data = {
        "envelope_alpha",
        "envelope_beta",
        "envelope_phat",
        "envelope_qhat",
        "envelope_rhat",
        "non_finite",
    }
    for code, name in enumerate(END_NAMES[: END.N]):
        assert tm.is_failure(code) == (name in failures), name
        assert tm.in_data(code) == (name not in outside_data), name
