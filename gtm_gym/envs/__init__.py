"""Gymnasium environments: scenarios, rewards, termination, the Env and the vector env."""

from gtm_gym.envs.config import ConfigError, UnknownArgumentError
from gtm_gym.envs.gtm_env import (
    GTMStallRecoveryEnv,
    GTMStallRecoveryLongitudinalEnv,
    GTMStallRecoveryLongitudinalVectorEnv,
    GTMStallRecoveryVectorEnv,
)

__all__ = [
    "ConfigError",
    "GTMStallRecoveryEnv",
    "GTMStallRecoveryLongitudinalEnv",
    "GTMStallRecoveryLongitudinalVectorEnv",
    "GTMStallRecoveryVectorEnv",
    "UnknownArgumentError",
]
