"""The compiled vector step alone, nominal and with the robustness arguments on, side by side.

Run: ``.venv/bin/python benchmarks/step_kernel.py [--parallel] [--num-envs 1024]``.
``benchmarks/env.py`` times whole ``step`` calls (resets and infos included); this script
times only the compiled step (``core.env_step``, or ``core.env_step_parallel`` with
``--parallel``) on each vector env's own packed arrays, so that a change to the kernels shows
without the Python side's noise. Each env is first run ``--warm`` steps through ``step``
(so that its aircraft are spread over their episodes, as in a long run), then its buffer is
saved; a timing restores it and calls the compiled step ``--steps`` times with fixed random
actions (episodes that end are not reset: this is the kernel's cost, not an env rollout).
The configurations are timed in turn in each round, so that load changes hit them alike;
printed: microseconds of CPU time per env-step (best of ``--rounds``; with ``--parallel``
the CPU time of both threads) and the ratio of nominal to each, with the load average.
"""

from __future__ import annotations

import argparse
import os
import time

import gymnasium as gym
import numpy as np
from env import ALL_ON  # the same "all on" as benchmarks/env.py

import gtm_gym  # noqa: F401  (registers the ids)
from gtm_gym.envs import core

CONFIGS = {
    "nominal": {},
    "turbulence moderate": {"turbulence": "moderate"},
    "randomize strong": {"randomize": "strong"},
    "sensor noise moderate + 1-step delay": {
        "sensor_noise": "moderate",
        "observation_delay_steps": 1,
    },
    "all on": ALL_ON,
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--num-envs", type=int, default=1024)
    ap.add_argument("--parallel", action="store_true", help="time env_step_parallel")
    ap.add_argument("--warm", type=int, default=150, help="steps through step() first")
    ap.add_argument("--steps", type=int, default=20, help="compiled steps per timing")
    ap.add_argument("--rounds", type=int, default=9)
    args = ap.parse_args()
    n = args.num_envs
    fn = core.env_step_parallel if args.parallel else core.env_step
    load0 = os.getloadavg()
    runs = {}
    for name, kw in CONFIGS.items():
        venv = gym.make_vec(
            "GTMStallRecovery-v0",
            num_envs=n,
            vectorization_mode="vector_entry_point",
            parallel=args.parallel,
            **kw,
        ).unwrapped
        venv.reset(seed=1)
        rng = np.random.default_rng(0)
        warm = rng.uniform(-1.0, 1.0, (16, n, 4)).astype(np.float32)
        for k in range(args.warm):
            venv.step(warm[k % 16])
        acts = rng.uniform(-1.0, 1.0, (args.steps, n, 4))
        runs[name] = (venv, venv._buf.copy(), acts)

    def once(name: str) -> float:
        venv, buf0, acts = runs[name]
        venv._buf[:] = buf0
        step_args, A = venv._step_args, venv._A
        c0 = time.process_time()
        for a in acts:
            A[...] = a
            fn(*step_args)
        return (time.process_time() - c0) / (len(acts) * n) * 1e6

    for name in runs:
        once(name)  # warm-up
    best = dict.fromkeys(runs, float("inf"))
    for _ in range(args.rounds):
        for name in runs:
            best[name] = min(best[name], once(name))
    load1 = os.getloadavg()
    print(
        f"compiled {'parallel' if args.parallel else 'serial'} step alone, {n} aircraft, "
        f"after {args.warm} steps; best of {args.rounds} rounds of {args.steps} steps; load "
        f"average (1 min) before {load0[0]:.2f}, after {load1[0]:.2f}; {os.cpu_count()} CPUs\n"
    )
    print("| configuration | us per env-step (CPU) | nominal / this |")
    print("|---|---:|---:|")
    for name, us in best.items():
        print(f"| {name} | {us:.2f} | {best['nominal'] / us:.1%} |")


if __name__ == "__main__":
    main()
