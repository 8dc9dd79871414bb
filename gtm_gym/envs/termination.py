"""How an episode ends: the outcome code of a state, the recovered test and the hold timer.

Compiled functions the env step (:mod:`gtm_gym.envs.core`) calls for one aircraft. They read
the flight quantities ``g`` (:class:`~gtm_gym.envs.layout.G`), the episode accumulators
``ep`` (:class:`~gtm_gym.envs.layout.EP`) and the configuration ``cfg``
(:class:`~gtm_gym.envs.layout.CF`) and return codes of :class:`~gtm_gym.envs.layout.END`
(the values of ``info["termination_reason"]`` are :data:`~gtm_gym.envs.layout.END_NAMES`).

- :func:`outcome`: the failure code of a state (0, ``END.RUNNING``, if none), checked in a
  fixed order, so that a state past several limits always names the same one;
- :func:`recovered_now`: the success conditions without the hold time;
- :func:`step_end`: the code after a step, from the limit code: the hold timer, success
  after ``CF.S_HOLD`` seconds recovered, the time limit;
- :func:`is_failure` and :func:`in_data`: classes of codes (a failure gets the failure
  penalty; a state outside the aero data's envelope is kept out of the episode's peaks).
"""

from __future__ import annotations

import math

from numba import njit

from gtm_gym.envs.layout import CF, DIVERGED, END, EP, G


@njit(cache=True, nogil=True)
def outcome(g, x, cfg):
    """Failure code of a state (``END.RUNNING`` if none), checked in a fixed order: a
    non-finite state ``x`` or flight quantity ``g`` (or one beyond
    :data:`~gtm_gym.envs.layout.DIVERGED`), the altitude floor, the envelope (alpha, beta,
    the hatted rates), the load factor, overspeed."""
    for k in range(x.shape[0]):
        if not math.isfinite(x[k]):
            return END.NON_FINITE
    for k in range(G.N):
        # a diverged integration can stay finite in float64 yet overflow the float32 observation
        if not math.isfinite(g[k]) or abs(g[k]) > DIVERGED:
            return END.NON_FINITE
    if g[G.ALT] < cfg[CF.F_ALT_FLOOR]:
        return END.ALTITUDE_FLOOR
    if not (cfg[CF.E_ALPHA_MIN] <= g[G.ALPHA] <= cfg[CF.E_ALPHA_MAX]):
        return END.ENVELOPE_ALPHA
    if abs(g[G.BETA]) > cfg[CF.E_BETA]:
        return END.ENVELOPE_BETA
    if abs(g[G.PHAT]) > cfg[CF.E_PHAT]:
        return END.ENVELOPE_PHAT
    if abs(g[G.QHAT]) > cfg[CF.E_QHAT]:
        return END.ENVELOPE_QHAT
    if abs(g[G.RHAT]) > cfg[CF.E_RHAT]:
        return END.ENVELOPE_RHAT
    if g[G.NZ] < cfg[CF.F_NZ_MIN] or g[G.NZ] > cfg[CF.F_NZ_MAX]:
        return END.LOAD_FACTOR
    if g[G.V] > cfg[CF.F_OVERSPEED]:
        return END.OVERSPEED
    return END.RUNNING


@njit(cache=True, nogil=True)
def recovered_now(g, cfg, speed_min):
    """The success conditions (without the hold time): alpha, pitch, |bank|, every body
    rate below their limits, gamma above its limit, airspeed at least ``speed_min`` (m/s)."""
    rate = max(abs(g[G.P]), abs(g[G.Q]), abs(g[G.R]))
    return (
        g[G.ALPHA] < cfg[CF.S_ALPHA]
        and g[G.THETA] < cfg[CF.S_PITCH]
        and abs(g[G.PHI]) < cfg[CF.S_BANK]
        and g[G.GAMMA] > cfg[CF.S_GAMMA]
        and rate < cfg[CF.S_RATE]
        and g[G.V] >= speed_min
    )


@njit(cache=True, nogil=True, inline="always")
def step_end(code, g, ep, cfg, speed_min):
    """The code after a step whose state has the limit code ``code`` (:func:`outcome`).

    A running state that is recovered (:func:`recovered_now`) adds the agent step to the
    hold timer ``ep[EP.HOLD]`` (one that is not restarts it at 0); at ``CF.S_HOLD`` seconds
    (less 1e-9 s for the sum of the steps' rounding) it is a success and ``ep[EP.T_RECOVER]``
    the time the hold began. A still running episode at ``CF.MAX_STEPS`` steps
    (``ep[EP.STEPS]``) ends on the time limit (a truncation). Other codes pass unchanged.
    """
    if code == END.RUNNING:
        if recovered_now(g, cfg, speed_min):
            ep[EP.HOLD] += cfg[CF.DT_AGENT]
            if ep[EP.HOLD] >= cfg[CF.S_HOLD] - 1e-9:
                code = END.SUCCESS
                ep[EP.T_RECOVER] = ep[EP.T] - ep[EP.HOLD]
        else:
            ep[EP.HOLD] = 0.0
    if code == END.RUNNING and ep[EP.STEPS] >= cfg[CF.MAX_STEPS]:
        code = END.TIME_LIMIT
    return code


@njit(cache=True, nogil=True, inline="always")
def is_failure(code):
    """True for an end that is neither a success nor the time limit (nor running)."""
    return code != END.RUNNING and code != END.SUCCESS and code != END.TIME_LIMIT


@njit(cache=True, nogil=True, inline="always")
def in_data(code):
    """True unless the state is outside the aero data's envelope or diverged (the envelope
    codes, non-finite): there the model extrapolates (a runaway step can show thousands of
    g), so the episode's peaks and altitude loss leave it out."""
    return (
        code == END.RUNNING
        or code == END.SUCCESS
        or code == END.TIME_LIMIT
        or (code == END.ALTITUDE_FLOOR or code == END.LOAD_FACTOR or code == END.OVERSPEED)
    )
