"""The compiled observation (:mod:`gtm_gym.envs.observation`) on hand-built inputs.

Flight quantities and parameters written slot by slot give known observation entries, named
by :data:`~gtm_gym.envs.layout.OBS_LAYOUT` (so the kernel's order and the layout agree); then
the sensors: bias and noise on the right channels, and the delay ring.

Tolerance: the observation is float32, so an entry is its float64 value rounded once
(relative error <= 2**-24 = 6e-8): rel 1e-7 (abs 1e-7 near zero). The values chosen differ
from each other by far more than that.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gtm_gym.dynamics import atmosphere as atm
from gtm_gym.dynamics.atmosphere import T
from gtm_gym.dynamics.parameters import P
from gtm_gym.envs import observation as ob
from gtm_gym.envs.layout import (
    CF,
    EP,
    FULL,
    G_NAMES,
    LONGITUDINAL,
    OBS_FULL,
    OBS_LAYOUT,
    OBS_SENSOR,
    G,
)

TOL = {"rel": 1e-7, "abs": 1e-7}


def hand_par():
    """Deflection limits -20/+20, -30/+20, -30/+30 deg; thrust 2 .. 42 N."""
    par = np.zeros(P.N)
    par[P.XI_MIN], par[P.XI_MAX] = math.radians(-20.0), math.radians(20.0)
    par[P.ETA_MIN], par[P.ETA_MAX] = math.radians(-30.0), math.radians(20.0)
    par[P.ZETA_MIN], par[P.ZETA_MAX] = math.radians(-30.0), math.radians(30.0)
    par[P.T_IDLE], par[P.T_MAX] = 2.0, 42.0
    return par


def hand_g():
    g = np.zeros(G.N)
    g[G.V], g[G.ALPHA], g[G.BETA], g[G.GAMMA] = 50.0, 0.3, -0.05, -0.2
    g[G.PHI], g[G.THETA] = math.pi / 6.0, math.pi / 3.0  # sin 1/2, cos sqrt(3)/2 ...
    g[G.P], g[G.Q], g[G.R] = 0.4, -0.25, 0.125
    g[G.ALT], g[G.VS], g[G.NZ] = 950.0, -10.0, 2.5
    g[G.XI], g[G.ETA], g[G.ZETA] = math.radians(-10.0), math.radians(-15.0), math.radians(30.0)
    g[G.THRUST] = 32.0  # 3/4 of the way from idle: 0.5 on the -1 .. 1 scale
    return g


# hand_g on the observation's scales (layout.OBS_DESCRIPTION)
WANT = {
    "V": (50.0 - 40.0) / 20.0,
    "alpha": 0.3,
    "beta": -0.05,
    "gamma": -0.2,
    "sin_phi": 0.5,
    "cos_phi": math.sqrt(3.0) / 2.0,
    "sin_theta": math.sqrt(3.0) / 2.0,
    "cos_theta": 0.5,
    "p": 0.4,
    "q": -0.25,
    "r": 0.125,
    "altitude_change": (950.0 - 1000.0) / 100.0,
    "vertical_speed": -10.0 / 20.0,
    "nz": 1.5,
    "xi": -0.5,  # -10 deg of -20
    "eta": -0.5,  # -15 deg of -30
    "zeta": 1.0,  # 30 deg of +30
    "thrust": 0.5,
}


def hand_ep():
    """The episode began at 1000 m (the altitude change is measured from there)."""
    ep = np.zeros(EP.N)
    ep[EP.ALT0] = 1000.0
    return ep


def write(kind, mode, g=None):
    cfg = np.zeros(CF.N)
    cfg[CF.OBS_MODE] = mode
    ep = hand_ep()
    obs = np.full(len(OBS_LAYOUT[kind, mode]) + 1, np.nan, np.float32)  # one spare slot
    ob.write_observation(kind, hand_g() if g is None else g, ep, hand_par(), cfg, obs)
    return obs


@pytest.mark.parametrize("kind", [FULL, LONGITUDINAL])
@pytest.mark.parametrize("mode", [OBS_FULL, OBS_SENSOR])
def test_each_entry_of_a_known_state(kind, mode):
    names = OBS_LAYOUT[kind, mode]
    obs = write(kind, mode)
    assert np.isnan(obs[-1])  # writes exactly the layout's length
    for name, value in zip(names, obs[:-1], strict=True):
        assert value == pytest.approx(WANT[name], **TOL), name


@pytest.mark.parametrize(
    ("slot", "value", "entry", "want"),
    [
        (G.THRUST, 2.0, "thrust", -1.0),
        (G.THRUST, 42.0, "thrust", 1.0),
        (G.THRUST, 22.0, "thrust", 0.0),
        (G.ETA, math.radians(20.0), "eta", 1.0),
        (G.ETA, math.radians(-30.0), "eta", -1.0),
        (G.ETA, 0.0, "eta", 0.0),
        (G.XI, math.radians(5.0), "xi", 0.25),
        (G.ZETA, math.radians(-7.5), "zeta", -0.25),
    ],
)
def test_actuator_scales(slot, value, entry, want):
    """Deflections on the action scale (0 -> 0, each limit -> +-1), thrust idle -> -1."""
    g = hand_g()
    g[slot] = value
    obs = write(FULL, OBS_FULL, g)
    assert obs[OBS_LAYOUT[FULL, OBS_FULL].index(entry)] == pytest.approx(want, **TOL)


def test_noise_channels_are_flight_quantities():
    assert len(ob.NOISE_CHANNELS) == len(ob.NOISE_G) == ob.N_NOISE == 12
    aliases = {"airspeed_mps": "V_mps"}  # the one channel named otherwise in info["flight"]
    for ch, slot in zip(ob.NOISE_CHANNELS, ob.NOISE_G, strict=True):
        assert G_NAMES[slot] == aliases.get(ch, ch)


def rng_state(key=12345.0):
    t = np.zeros(T.N)
    t[T.KEY] = key
    return t


def emit(g, rng, bias, sd, hist, hist_k, delay, start, kind=FULL, noise=True):
    cfg = np.zeros(CF.N)
    ep = hand_ep()
    obs = np.zeros(len(OBS_LAYOUT[kind, OBS_FULL]), np.float32)
    gn = np.zeros(G.N)
    k = ob.emit_observation(
        kind, g, ep, hand_par(), cfg, obs, rng, bias, hist, hist_k, noise, delay, sd, gn, start
    )
    return obs, gn, k


def test_bias_shifts_each_channel_and_leaves_g_true():
    """Zero noise, a distinct bias per channel: the noisy copy is g plus the bias (the same
    float64 addition, so compared exactly: zero times a draw adds 0.0); g is untouched."""
    g = hand_g()
    g0 = g.copy()
    bias = np.arange(1.0, 13.0) / 8.0
    rng = rng_state()
    obs, gn, k = emit(g, rng, bias, np.zeros(12), np.zeros(0), 7.0, 0, False)
    assert (g == g0).all() and k == 7.0  # no delay: the ring counter passes unchanged
    want = g0.copy()
    for c, slot in enumerate(ob.NOISE_G):
        want[slot] += bias[c]
    assert (gn == want).all()
    ref = rng_state()
    for _ in range(12):
        atm.normal(ref, T.KEY, T.CTR)
    assert rng[T.CTR] == ref[T.CTR]  # one normal per channel drawn even at zero noise
    clean = np.zeros_like(obs)
    ob.write_observation(FULL, want, hand_ep(), hand_par(), np.zeros(CF.N), clean)
    assert (obs == clean).all()  # the observation is written from the noisy copy


def test_noise_scales_the_generator_draws_per_channel():
    """Channel c gets sd[c] times the c-th normal of the generator."""
    g = hand_g()
    sd = np.linspace(0.5, 6.0, 12)
    rng = rng_state(777.0)
    ref = rng.copy()
    draws = []
    for _ in range(12):
        draws.append(atm.normal(ref, T.KEY, T.CTR))
    _, gn, _ = emit(g, rng, np.zeros(12), sd, np.zeros(0), 0.0, 0, False)
    for c, slot in enumerate(ob.NOISE_G):
        assert gn[slot] - g[slot] == pytest.approx(sd[c] * draws[c], rel=1e-12, abs=1e-12)
    assert rng[T.CTR] == ref[T.CTR]


@pytest.mark.parametrize("delay", [1, 3])
def test_delay_gives_the_observation_of_delay_steps_ago(delay):
    """Airspeed 40, 41, 42 ... m/s, observed 0, 0.05, 0.1 ...: the ring (delay + 1
    observations) gives step k the observation of step k - delay, the first one before."""
    m = len(OBS_LAYOUT[FULL, OBS_FULL])
    hist = np.full((delay + 1) * m, np.nan)
    k = 5.0
    seen = []
    for step in range(8):
        g = hand_g()
        g[G.V] = 40.0 + step
        obs, _, k = emit(
            g, rng_state(), np.zeros(12), np.zeros(12), hist, k, delay, step == 0, noise=False
        )
        seen.append(float(obs[0]) * 20.0)  # back to m/s above 40
        assert k == (0.0 if step == 0 else float(step))
    want = [max(0, s - delay) for s in range(8)]
    assert seen == pytest.approx(want, **TOL)
