"""Compile (or load from numba's cache) every kernel the environments use, ahead of time.

``gtm-gym warmup`` runs this: for container images and cluster nodes, so that a fresh
worker does not pay the compilation on its first step. It drives each code path once
(both environments, single and vector, serial and threaded, both integrators, the trim
solver behind the scenarios) and reports every compiled function of the package with its
number of signatures and whether they came from the on-disk cache.
"""

from __future__ import annotations

import importlib
import time
from dataclasses import dataclass

KERNEL_MODULES = (
    "gtm_gym.aero.kernel",
    "gtm_gym.dynamics.frames",
    "gtm_gym.dynamics.kernels",
    "gtm_gym.envs.core",
    "gtm_gym.envs.observation",
    "gtm_gym.envs.reward",
    "gtm_gym.envs.termination",
)
IDS = ("GTMStallRecovery-v0", "GTMStallRecoveryLongitudinal-v0")


@dataclass(frozen=True)
class Compiled:
    name: str  # module.function
    signatures: int
    cache_hits: int  # signatures loaded from numba's on-disk cache
    cache_misses: int  # signatures compiled in this process


def _dispatchers() -> dict[str, object]:
    from numba.core.dispatcher import Dispatcher

    out = {}
    for modname in KERNEL_MODULES:
        mod = importlib.import_module(modname)
        for name, obj in vars(mod).items():
            if isinstance(obj, Dispatcher) and obj.__module__ == modname:
                out[f"{modname}.{name}"] = obj
    return out


def _drive() -> None:
    import gymnasium as gym
    import numpy as np

    import gtm_gym  # noqa: F401  (registers the ids)
    from gtm_gym.envs import scenarios

    for env_id in IDS:
        variant = "full" if env_id == IDS[0] else "longitudinal"
        env = gym.make(env_id)
        for name in scenarios.available():  # the trim solver behind some of them
            if variant in scenarios.load(name).variants:
                env.reset(seed=0, options={"scenario": name})
        env.close()
        for integrator in ("ros2", "rk4"):
            env = gym.make(env_id, integrator=integrator)
            env.reset(seed=0)
            for _ in range(3):
                env.step(env.action_space.sample() * 0.0)
            env.close()
        for parallel in (False, True):
            venv = gym.make_vec(
                env_id, num_envs=2, vectorization_mode="vector_entry_point", parallel=parallel
            )
            venv.reset(seed=0)
            venv.step(np.zeros(venv.action_space.shape))
            venv.close()
    # the trim solver and the model API (dynamics.FullModel / LongitudinalModel)
    from gtm_gym.dynamics import FullModel, LongitudinalModel

    for model in (FullModel(), LongitudinalModel()):
        model.step(model.state(40.0, 0.09), model.controls(thrust_n=20.0))


def warmup() -> tuple[list[Compiled], float]:
    """Drive every kernel once; (the package's compiled functions, seconds taken)."""
    t0 = time.perf_counter()
    _drive()
    seconds = time.perf_counter() - t0
    rows = []
    for name, d in sorted(_dispatchers().items()):
        n = len(d.signatures)
        if n:
            st = d.stats
            rows.append(
                Compiled(name, n, sum(st.cache_hits.values()), sum(st.cache_misses.values()))
            )
    return rows, seconds
