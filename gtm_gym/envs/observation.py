"""The observation of one aircraft: the layout's entries, through the sensors if modelled.

Compiled functions the env step (:mod:`gtm_gym.envs.core`) calls:

- :func:`write_observation`: the float32 observation from the flight quantities ``g``
  (:class:`~gtm_gym.envs.layout.G`), in the order of
  :data:`~gtm_gym.envs.layout.OBS_LAYOUT` (scaled as in
  :data:`~gtm_gym.envs.layout.OBS_DESCRIPTION`);
- :func:`emit_observation`: the same through the sensors: noise and bias on the channels
  :data:`NOISE_CHANNELS`, then a delay of whole agent steps (a ring of observations).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gtm_gym.dynamics import atmosphere as atm
from gtm_gym.dynamics.atmosphere import T
from gtm_gym.dynamics.parameters import P
from gtm_gym.envs.layout import (
    ALT_SCALE,
    CF,
    EP,
    FULL,
    OBS_SENSOR,
    V_OFFSET,
    V_SCALE,
    VS_SCALE,
    G,
)

#: Sensor channels (names of ``info["flight"]``, physical units): the order of the noise
#: standard deviations and biases.
NOISE_CHANNELS = (
    "airspeed_mps",
    "alpha_rad",
    "beta_rad",
    "gamma_rad",
    "phi_rad",
    "theta_rad",
    "p_rad_s",
    "q_rad_s",
    "r_rad_s",
    "altitude_m",
    "vertical_speed_mps",
    "nz_g",
)
#: The flight-quantity slot of each channel of :data:`NOISE_CHANNELS`.
NOISE_G = (
    int(G.V),
    int(G.ALPHA),
    int(G.BETA),
    int(G.GAMMA),
    int(G.PHI),
    int(G.THETA),
    int(G.P),
    int(G.Q),
    int(G.R),
    int(G.ALT),
    int(G.VS),
    int(G.NZ),
)
N_NOISE = len(NOISE_G)
# the same as an array for the compiled code (a tuple indexed by a loop variable compiles
# to a branch per entry)
_NOISE_G = np.array(NOISE_G, dtype=np.int64)


@njit(cache=True, nogil=True, inline="always")
def to_unit(x, lo, hi):
    """Inverse of the action map: deflection in [lo, hi] -> [-1, 1] with 0 -> 0 (lo < 0 < hi)."""
    return x / hi if x >= 0.0 else -x / lo


@njit(cache=True, nogil=True)
def write_observation(kind, g, ep, par, cfg, obs):
    """The observation (float32) of one aircraft of variant ``kind`` (``FULL`` or
    ``LONGITUDINAL``), layout :data:`~gtm_gym.envs.layout.OBS_LAYOUT` for the mode
    ``cfg[CF.OBS_MODE]``; ``ep[EP.ALT0]`` is the altitude the change is measured from,
    ``par`` the aircraft's parameters (deflection limits, thrust range)."""
    sensor = cfg[CF.OBS_MODE] == OBS_SENSOR
    thrust = 2.0 * (g[G.THRUST] - par[P.T_IDLE]) / (par[P.T_MAX] - par[P.T_IDLE]) - 1.0
    eta = to_unit(g[G.ETA], par[P.ETA_MIN], par[P.ETA_MAX])
    k = 0
    obs[k] = (g[G.V] - V_OFFSET) / V_SCALE
    k += 1
    if not sensor:
        obs[k] = g[G.ALPHA]
        k += 1
        if kind == FULL:
            obs[k] = g[G.BETA]
            k += 1
        obs[k] = g[G.GAMMA]
        k += 1
    if kind == FULL:
        obs[k] = math.sin(g[G.PHI])
        obs[k + 1] = math.cos(g[G.PHI])
        k += 2
    obs[k] = math.sin(g[G.THETA])
    obs[k + 1] = math.cos(g[G.THETA])
    k += 2
    if kind == FULL:
        obs[k] = g[G.P]
        obs[k + 1] = g[G.Q]
        obs[k + 2] = g[G.R]
        k += 3
    else:
        obs[k] = g[G.Q]
        k += 1
    obs[k] = (g[G.ALT] - ep[EP.ALT0]) / ALT_SCALE
    obs[k + 1] = g[G.VS] / VS_SCALE
    obs[k + 2] = g[G.NZ] - 1.0
    k += 3
    if kind == FULL:
        obs[k] = to_unit(g[G.XI], par[P.XI_MIN], par[P.XI_MAX])
        obs[k + 1] = eta
        obs[k + 2] = to_unit(g[G.ZETA], par[P.ZETA_MIN], par[P.ZETA_MAX])
        k += 3
    else:
        obs[k] = eta
        k += 1
    obs[k] = thrust


@njit(cache=True, nogil=True)
def emit_observation(
    kind, g, ep, par, cfg, obs, rng, bias, hist, hist_k, noise, delay, noise_sd, gn, start, frames=1
):
    """The observation through the sensors; returns the ring counter to keep (``hist_k``
    unchanged without a ring: no delay and one frame).

    With ``noise``: each channel of :data:`NOISE_CHANNELS` gets its ``bias`` plus
    ``noise_sd`` times a standard normal drawn from the generator state ``rng`` (slots
    ``T.KEY``, ``T.CTR`` of :class:`~gtm_gym.dynamics.atmosphere.T`; its counter advances by
    one per channel) on a copy ``gn`` of the flight quantities (``g`` stays true). With
    ``delay`` > 0 agent steps: ``obs`` is the observation of ``delay`` steps ago from the
    ring ``hist`` of ``delay + frames`` observations, position ``hist_k`` (the ring is
    filled with the first observation at an episode ``start``). With ``frames`` > 1,
    ``obs`` holds that many frames of ``obs.shape[0] // frames`` entries, newest first: the
    frame of ``delay`` steps ago, then of ``delay + 1`` ... ``delay + frames - 1`` steps ago.
    """
    if noise:
        for k in range(g.shape[0]):
            gn[k] = g[k]
        for c in range(N_NOISE):
            gn[_NOISE_G[c]] += bias[c] + noise_sd[c] * atm.normal(rng, T.KEY, T.CTR)
        write_observation(kind, gn, ep, par, cfg, obs)  # (a call per branch: measured faster)
    else:
        write_observation(kind, g, ep, par, cfg, obs)
    if delay > 0 or frames > 1:
        m = obs.shape[0] // frames
        d1 = delay + frames
        if start:
            for j in range(d1):
                for k in range(m):
                    hist[j * m + k] = obs[k]
            for j in range(1, frames):
                for k in range(m):
                    obs[j * m + k] = obs[k]
            hist_k = 0.0
        else:
            kk = int(hist_k) + 1
            o = (kk % d1) * m
            for k in range(m):
                hist[o + k] = obs[k]
            # frame a is the one of delay + a steps ago (kk - delay - a, kept non-negative)
            for a in range(frames):
                o = ((kk + frames - a) % d1) * m
                for k in range(m):
                    obs[a * m + k] = hist[o + k]
            hist_k = float(kk)
    return hist_k
