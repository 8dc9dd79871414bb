"""Read-only views of an environment's current state, for recorders, evaluators and tests.

The envs expose (on ``env.unwrapped``) live, read-only numpy views of their state arrays and
a small frozen record of the episode counters, so that code outside :mod:`gtm_gym.envs`
never needs a private attribute:

- ``flight``: the flight quantities (SI units, rad), indexed by :class:`~gtm_gym.envs.layout.G`
  (names with units in ``flight_names``, the keys of ``info["flight"]``);
- ``commands``: the commands after the action map (surfaces in rad, thrust in N), indexed by
  :class:`~gtm_gym.dynamics.FC` (6-DoF) or :class:`~gtm_gym.dynamics.LC` (longitudinal),
  names in ``command_names``;
- ``reward_terms``: the last step's reward terms, names in ``reward_term_names`` (the keys of
  ``info["reward_terms"]``);
- ``episode``: an :class:`EpisodeStatus` (time, steps, step limit, initial condition).

Shapes: one row for a single env, ``(num_envs, ...)`` for the vector env. The arrays are
views: they always show the current values (``.copy()`` keeps a snapshot) and writing to
them raises ``ValueError``. Reading them costs nothing in ``step``.

>>> import gymnasium as gym, gtm_gym
>>> from gtm_gym.envs.layout import G
>>> env = gym.make("GTMStallRecoveryLongitudinal-v0").unwrapped
>>> _ = env.reset(seed=0)
>>> float(env.flight[G.ALT]) == env.episode.initial_condition.altitude
True
>>> env.flight_names[G.ALT], env.command_names, env.episode.step
('altitude_m', ('eta_rad', 'thrust_n'), 0)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gtm_gym.envs.scenarios import InitialCondition

#: Command names (with units) per variant, in the order of ``commands``.
COMMAND_NAMES = {
    "full": ("xi_rad", "eta_rad", "zeta_rad", "thrust_n"),
    "longitudinal": ("eta_rad", "thrust_n"),
}


def read_only(a: np.ndarray) -> np.ndarray:
    """A view of ``a`` that cannot be written through (``a`` itself stays writable)."""
    v = a.view()
    v.flags.writeable = False
    return v


@dataclass(frozen=True)
class EpisodeStatus:
    """The episode counters of an env (arrays of ``num_envs`` for the vector env).

    ``time_s``: simulated time since the reset (s); ``step``: agent steps taken;
    ``max_steps``: the step limit (truncation); ``initial_condition``: the episode's start
    (``None`` before the first reset; a tuple, one per env, for the vector env).
    """

    time_s: float | np.ndarray
    step: int | np.ndarray
    max_steps: int
    initial_condition: InitialCondition | None | tuple[InitialCondition | None, ...]
