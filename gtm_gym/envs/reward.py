"""The reward of one agent step: its terms, from the flight quantities, the episode and cfg.

Compiled functions the env step (:mod:`gtm_gym.envs.core`) calls for one aircraft, in this
order: :func:`update_peaks` (the episode's peaks and the new altitude lost),
:func:`control_effort_rate` (from the actions), then :func:`reward_terms` with the step's
final outcome code. The terms are in the order of :class:`~gtm_gym.envs.layout.TERM`
(names :data:`~gtm_gym.envs.layout.TERM_NAMES`, the keys of ``info["reward_terms"]``), each
with its weight ``cfg[CF.W0 + k]``:

- shaping per second of flight (times the agent step ``dt``): ``alpha_excess``
  -w (alpha - ``CF.S_ALPHA``)+ / 10 deg; ``flight_path`` -w (``CF.S_GAMMA`` - gamma)+ /
  30 deg; ``attitude`` -w |bank| / 180 deg; ``load_factor`` -w (g beyond 0.5 g inside the
  failure limits ``CF.F_NZ_MIN``, ``CF.F_NZ_MAX``, capped at 5 g); ``control_effort``
  -w mean(a^2); ``lateral_effort`` -w mean(aileron^2, rudder^2) of the 6-DoF actions (0 on the
  longitudinal model: it charges cross-control without charging the throttle, which the
  optimal recoveries use at its limits);
- per step: ``altitude_loss`` -w (new altitude lost, m) / ``ALT_SCALE`` (capped at
  ``ALT_SCALE``); ``control_rate`` -w mean((a - a_prev)^2);
- events: ``success`` +w, ``failure`` -w (:func:`~gtm_gym.envs.termination.is_failure`).

A non-finite end has no shaping terms (only the failure penalty).
"""

from __future__ import annotations

import math

from numba import njit

from gtm_gym.dynamics.kernels import FC
from gtm_gym.envs.layout import ALT_SCALE, CF, END, EP, TERM, G
from gtm_gym.envs.termination import is_failure


@njit(cache=True, nogil=True, inline="always")
def update_peaks(ep, g, valid):
    """The new altitude lost this step (m, >= 0: below the episode's lowest altitude so far)
    and the episode's peaks (lowest altitude, highest alpha, lowest and highest nz) updated
    with ``g``; a state that is not ``valid`` (:func:`~gtm_gym.envs.termination.in_data`)
    counts for neither (0 m)."""
    alt_drop = max(0.0, ep[EP.ALT_MIN] - g[G.ALT]) if valid else 0.0
    if valid:
        ep[EP.ALT_MIN] = min(ep[EP.ALT_MIN], g[G.ALT])
        ep[EP.PEAK_ALPHA] = max(ep[EP.PEAK_ALPHA], g[G.ALPHA])
        ep[EP.NZ_MIN] = min(ep[EP.NZ_MIN], g[G.NZ])
        ep[EP.NZ_MAX] = max(ep[EP.NZ_MAX], g[G.NZ])
    return alt_drop


@njit(cache=True, nogil=True, inline="always")
def control_effort_rate(a, a_prev):
    """(mean(a^2), mean((a - a_prev)^2), lateral) of one aircraft's actions (the clipped
    actions of this step and of the step before); ``lateral`` is mean(a[0]^2, a[2]^2) of the
    6-DoF actions (aileron, elevator, rudder, throttle), 0 for the two longitudinal ones."""
    n = a.shape[0]
    effort = 0.0
    rate = 0.0
    for j in range(n):
        effort += a[j] * a[j]
        d = a[j] - a_prev[j]
        rate += d * d
    # the 6-DoF actions are in command order (FC); the longitudinal ones have no lateral
    lateral = 0.5 * (a[FC.XI] * a[FC.XI] + a[FC.ZETA] * a[FC.ZETA]) if n == FC.N else 0.0
    return effort / n, rate / n, lateral


@njit(cache=True, nogil=True, inline="always")
def reward_terms(code, g, alt_drop, effort, rate, lateral, cfg, terms):
    """Write the :class:`~gtm_gym.envs.layout.TERM` terms of a step into ``terms`` and return
    their sum (added in ``TERM`` order): ``code`` is the step's final outcome
    (:class:`~gtm_gym.envs.layout.END`), ``alt_drop`` (m) from :func:`update_peaks`,
    ``effort``, ``rate`` and ``lateral`` from :func:`control_effort_rate`."""
    w = cfg[CF.W0 : CF.W0 + TERM.N]
    dt = cfg[CF.DT_AGENT]
    if code == END.NON_FINITE:
        for k in range(TERM.N):
            terms[k] = 0.0
    else:
        nz = g[G.NZ]
        terms[TERM.ALPHA] = (
            -w[TERM.ALPHA] * dt * max(0.0, g[G.ALPHA] - cfg[CF.S_ALPHA]) / (math.pi / 18.0)
        )
        terms[TERM.FLIGHT_PATH] = (
            -w[TERM.FLIGHT_PATH] * dt * max(0.0, cfg[CF.S_GAMMA] - g[G.GAMMA]) / (math.pi / 6.0)
        )
        terms[TERM.ATTITUDE] = -w[TERM.ATTITUDE] * dt * abs(g[G.PHI]) / math.pi
        terms[TERM.ALTITUDE] = -w[TERM.ALTITUDE] * min(alt_drop, ALT_SCALE) / ALT_SCALE
        # penalised from 0.5 g inside the failure limits, so the agent feels them coming;
        # capped at 5 g of excess so that a diverging step cannot make a huge reward
        excess = max(0.0, nz - cfg[CF.F_NZ_MAX] + 0.5) + max(0.0, cfg[CF.F_NZ_MIN] + 0.5 - nz)
        terms[TERM.LOAD] = -w[TERM.LOAD] * dt * min(excess, 5.0)
        terms[TERM.EFFORT] = -w[TERM.EFFORT] * dt * effort
        terms[TERM.RATE] = -w[TERM.RATE] * rate
        terms[TERM.LATERAL] = -w[TERM.LATERAL] * dt * lateral
    terms[TERM.SUCCESS] = w[TERM.SUCCESS] if code == END.SUCCESS else 0.0
    terms[TERM.FAILURE] = -w[TERM.FAILURE] if is_failure(code) else 0.0
    total = 0.0
    for k in range(TERM.N):
        total += terms[k]
    return total
