"""Where a single-env step's time goes (the figures behind the speed notes).

Run: ``.venv/bin/python benchmarks/env_profile.py``. For ``GTMStallRecovery-v0`` (unwrapped,
defaults) it times, best of several repeats:

* ``env.step`` with random actions (no resets), and ``env.reset()``;
* the compiled step alone (``core.env_step`` on the env's five packed arrays);
* the physics alone: the ten ROS2 substeps of one agent step, compiled, on one state;
* building the step's ``info`` dict;
* numba's cost of calling a compiled function that does nothing with 17 and with 5 array
  arguments (the step's argument count before and after packing).
"""

from __future__ import annotations

import os
import time

import gymnasium as gym
import numpy as np
from numba import njit

import gtm_gym  # noqa: F401  (registers the ids)
from gtm_gym.dynamics import kernels as K
from gtm_gym.envs import core

REPEATS = 7


def best_us(fn, number: int) -> float:
    fn()  # warm-up
    best = float("inf")
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best * 1e6


@njit(cache=True)
def _nothing(*arrays):
    return 0


def main() -> None:
    env = gym.make("GTMStallRecovery-v0").unwrapped
    env.reset(seed=0)
    buf0 = env._buf.copy()
    rng = np.random.default_rng(0)
    acts = rng.uniform(-0.3, 0.3, (64, 4)).astype(np.float32)
    k = [0]

    def step():
        if k[0] % 20 == 0:  # restart from the first state: no episode ends, no reset
            env._buf[:] = buf0
            env._needs_reset = False
        env.step(acts[k[0] % 64])
        k[0] += 1

    def kernel():
        if k[0] % 20 == 0:
            env._buf[:] = buf0
        env._A0[:] = acts[k[0] % 64]
        core.env_step(*env._step_args)
        k[0] += 1

    s = env._setup
    m = s.model
    x0, u0 = env._X[0].copy(), env._U[0].copy()
    x = x0.copy()
    st = np.empty(K.STEP_SCRATCH)
    si, ei = m._flags

    def physics():
        x[:] = x0
        K.full_step(x, u0, *m._step_consts, si, ei, m.dt, s.n_sub, m.method_id, st)

    arrays = [np.zeros(4) for _ in range(17)]
    rows = [
        ("`env.step` (random actions, no resets)", best_us(step, 20000)),
        ("`env.reset()`", best_us(lambda: env.reset(), 2000)),
        ("compiled step alone (`core.env_step`, 5 arrays)", best_us(kernel, 20000)),
        (f"physics alone ({s.n_sub} ROS2 substeps, compiled, one call)", best_us(physics, 20000)),
        ("`info` dict of a step", best_us(lambda: env._info(0), 20000)),
        ("empty compiled call, 17 array arguments", best_us(lambda: _nothing(*arrays), 50000)),
        ("empty compiled call, 5 array arguments", best_us(lambda: _nothing(*arrays[:5]), 50000)),
    ]
    print(
        f"GTMStallRecovery-v0 unwrapped, defaults; best of {REPEATS}; load "
        f"{os.getloadavg()[0]:.2f}\n"
    )
    print("| what | us per call |")
    print("|---|---:|")
    for name, us in rows:
        print(f"| {name} | {us:.2f} |")


if __name__ == "__main__":
    import argparse

    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()  # --help
    main()
