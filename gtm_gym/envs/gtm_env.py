"""Compatibility module: the environments used to live here.

They now live in:

- :mod:`gtm_gym.envs.single`: :class:`GTMStallRecoveryEnv`,
  :class:`GTMStallRecoveryLongitudinalEnv`;
- :mod:`gtm_gym.envs.vector`: :class:`GTMStallRecoveryVectorEnv`,
  :class:`GTMStallRecoveryLongitudinalVectorEnv`;
- :mod:`gtm_gym.envs.setup`: argument resolution, caches, initial states, :func:`reset_options`
  and the constants (``STATE_KEYS``, ``MAX_DRAWS``, ...);
- :mod:`gtm_gym.envs.packed`: the per-aircraft state both envs share.

This module re-exports the names it had; new code imports from the modules above.
"""

from gtm_gym.envs.layout import END_NAMES, G_NAMES, TERM_NAMES
from gtm_gym.envs.setup import (
    MAX_DRAWS,
    REPORT_LONGITUDINAL,
    STATE_DRAWS_PER_PERTURBATION,
    STATE_KEYS,
    reset_options,
)
from gtm_gym.envs.single import GTMStallRecoveryEnv, GTMStallRecoveryLongitudinalEnv
from gtm_gym.envs.vector import (
    PARALLEL_MIN_ENVS,
    GTMStallRecoveryLongitudinalVectorEnv,
    GTMStallRecoveryVectorEnv,
)

__all__ = [
    "END_NAMES",
    "G_NAMES",
    "MAX_DRAWS",
    "PARALLEL_MIN_ENVS",
    "REPORT_LONGITUDINAL",
    "STATE_DRAWS_PER_PERTURBATION",
    "STATE_KEYS",
    "TERM_NAMES",
    "GTMStallRecoveryEnv",
    "GTMStallRecoveryLongitudinalEnv",
    "GTMStallRecoveryLongitudinalVectorEnv",
    "GTMStallRecoveryVectorEnv",
    "reset_options",
]
