"""gtm_gym: stall and upset recovery of NASA's Generic Transport Model as Gymnasium environments.

``import gtm_gym`` registers ``GTMStallRecovery-v0`` (6-DoF) and
``GTMStallRecoveryLongitudinal-v0``; ``gym.make("gtm_gym:GTMStallRecovery-v0")``
works without the import.
"""

from gymnasium.envs.registration import register, registry

from gtm_gym._atomic import write_atomic
from gtm_gym._numba_cache import invalidate_stale_caches

__version__ = "0.1.0"  # the one version source (pyproject.toml reads it)
__all__ = ["__version__", "write_atomic"]

invalidate_stale_caches()

_ENVS = {
    "GTMStallRecovery-v0": ("GTMStallRecoveryEnv", "GTMStallRecoveryVectorEnv"),
    "GTMStallRecoveryLongitudinal-v0": (
        "GTMStallRecoveryLongitudinalEnv",
        "GTMStallRecoveryLongitudinalVectorEnv",
    ),
}

for _id, (_env, _vec) in _ENVS.items():
    if _id not in registry:
        # No max_episode_steps: the env truncates itself after max_episode_seconds.
        register(
            id=_id,
            entry_point=f"gtm_gym.envs.single:{_env}",
            vector_entry_point=f"gtm_gym.envs.vector:{_vec}",
            disable_env_checker=False,
        )
