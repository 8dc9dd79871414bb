"""Stable-Baselines3 adapter for the native vector environments.

:class:`SB3VecEnv` wraps :class:`~gtm_gym.envs.vector.GTMStallRecoveryVectorEnv`
as a ``stable_baselines3.common.vec_env.VecEnv``: all aircraft are stepped in one
compiled call, and finished envs carry SB3's ``terminal_observation`` and
``TimeLimit.truncated`` in their info, plus the env's ``episode_metrics``.
:func:`make_sb3_vec_env` builds the env in autoreset mode SAME_STEP (SB3's own
convention); a vector env in NEXT_STEP or DISABLED mode is also handled (finished
envs are reset at once with ``reset_mask``), with the same transitions.

    >>> from gtm_gym.envs.sb3 import make_sb3_vec_env  # doctest: +SKIP
    >>> venv = make_sb3_vec_env("GTMStallRecoveryLongitudinal-v0", num_envs=8, seed=0)  # +SKIP
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

try:
    from stable_baselines3.common.vec_env import VecEnv
    from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvStepReturn
except ImportError as e:  # pragma: no cover - exercised only without the extra
    raise ImportError("gtm_gym.envs.sb3 needs Stable-Baselines3: pip install gtm-gym[train]") from e

import gymnasium as gym
from gymnasium.vector import AutoresetMode


class SB3VecEnv(VecEnv):
    """A native gtm_gym vector env seen as an SB3 ``VecEnv``.

    ``seed(s)`` stores ``[s + i]`` for the next ``reset()`` (env i then equals a
    single env reset with seed s + i); ``reset()`` uses and clears the stored
    seeds and options (``set_options``).
    """

    def __init__(self, venv: gym.vector.VectorEnv) -> None:
        self.venv = venv
        self.observation_names = getattr(venv, "observation_names", None)
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions: np.ndarray | None = None
        # Gymnasium's default when a vector env does not declare its mode
        self._same_step = (
            venv.metadata.get("autoreset_mode", AutoresetMode.NEXT_STEP) == AutoresetMode.SAME_STEP
        )

    # ------------------------------------------------------------- core API
    def reset(self) -> np.ndarray:
        seeds = [s for s in self._seeds if s is not None] if self._seeds else []
        if seeds and len(seeds) != self.num_envs:
            raise ValueError(f"seed(): expected {self.num_envs} seeds, got {len(seeds)}")
        opts = self._options[0] if self._options and self._options[0] else None
        seed: int | list[int] | None = None
        if seeds:
            # seed(s) stores [s + i]: pass s (the vector env's own convention), which also
            # avoids gymnasium's VectorEnv.reset refusing a list of seeds.
            consecutive = all(sd == seeds[0] + i for i, sd in enumerate(seeds))
            seed = int(seeds[0]) if consecutive else [int(sd) for sd in seeds]
        # (gymnasium types the seed as int | None; the native vector env also takes a list)
        obs, _ = self.venv.reset(seed=seed, options=opts)  # type: ignore[arg-type]
        self._reset_seeds()
        self._reset_options()
        return np.asarray(obs, dtype=np.float32)

    def step_async(self, actions: np.ndarray) -> None:
        actions = np.asarray(actions)
        want = (self.num_envs, *(self.action_space.shape or ()))
        if actions.shape != want:  # never reshaped: (4, 8) or (32,) for 8 envs is a bug
            raise ValueError(f"actions must have shape {want}, got {actions.shape}")
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait() called without step_async()")
        actions = self._actions
        self._actions = None
        obs, rewards, terminated, truncated, vinfos = self.venv.step(actions)
        terminated = np.asarray(terminated, dtype=bool)
        truncated = np.asarray(truncated, dtype=bool)
        dones = terminated | truncated
        reasons = vinfos.get("termination_reason")
        infos: list[dict] = [{} for _ in range(self.num_envs)]
        if reasons is not None:
            for i in range(self.num_envs):
                infos[i]["termination_reason"] = str(reasons[i])
        if dones.any():
            if self._same_step:
                final_obs = vinfos["final_obs"]
                metrics = vinfos.get("final_info", {}).get("episode_metrics", {})
            else:
                # NEXT_STEP / DISABLED: obs holds the last observations; start the finished
                # envs' next episodes now, as SB3 expects (the same draws as SAME_STEP)
                final_obs = obs
                metrics = vinfos.get("episode_metrics", {})
                obs, _ = self.venv.reset(options={"reset_mask": dones.copy()})
            for j in np.flatnonzero(dones):
                info = infos[j]
                info["terminal_observation"] = np.asarray(final_obs[j], dtype=np.float32)
                info["TimeLimit.truncated"] = bool(truncated[j] and not terminated[j])
                if metrics:
                    info["episode_metrics"] = {k: v[j] for k, v in metrics.items()}
        return (
            np.asarray(obs, dtype=np.float32),
            np.asarray(rewards, dtype=np.float32),
            dones,
            infos,
        )

    def close(self) -> None:
        self.venv.close()

    # ---------------------------------------------------------- attributes
    def _indices(self, indices: VecEnvIndices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        # One underlying object serves every env: the same value for each index.
        value = getattr(self.venv, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        if indices is not None and sorted(self._indices(indices)) != list(range(self.num_envs)):
            raise NotImplementedError(
                "SB3VecEnv.set_attr: the native vector env holds one value for all envs"
            )
        setattr(self.venv, attr_name, value)

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result for _ in self._indices(indices)]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        return [False] * len(self._indices(indices))

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None] * self.num_envs


def make_sb3_vec_env(
    env_id: str, num_envs: int = 1, seed: int | None = None, **env_kwargs: Any
) -> SB3VecEnv:
    """Build the native vector env for ``env_id`` and adapt it to SB3 (seeded if given).

    The env is made in autoreset mode SAME_STEP unless ``autoreset_mode`` is given.
    """
    import gtm_gym  # noqa: F401  (registers the ids)

    env_kwargs.setdefault("autoreset_mode", AutoresetMode.SAME_STEP)
    venv = gym.make_vec(
        env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **env_kwargs
    )
    sb3_env = SB3VecEnv(venv)
    if seed is not None:
        sb3_env.seed(seed)
    return sb3_env


__all__ = ["SB3VecEnv", "make_sb3_vec_env"]
