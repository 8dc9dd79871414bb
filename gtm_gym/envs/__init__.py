"""Gymnasium environments: scenarios, rewards, termination, the Env and the vector env."""

from gtm_gym.envs.config import ConfigError, UnknownArgumentError
from gtm_gym.envs.setup import trimmed_level_start
from gtm_gym.envs.single import GTMStallRecoveryEnv, GTMStallRecoveryLongitudinalEnv
from gtm_gym.envs.vector import GTMStallRecoveryLongitudinalVectorEnv, GTMStallRecoveryVectorEnv

__all__ = [
    "ConfigError",
    "GTMStallRecoveryEnv",
    "GTMStallRecoveryLongitudinalEnv",
    "GTMStallRecoveryLongitudinalVectorEnv",
    "GTMStallRecoveryVectorEnv",
    "UnknownArgumentError",
    "trimmed_level_start",
]
