"""What ``randomize="strong"`` costs the native vector env, and how much of it is the
per-aircraft aero tables: the strong preset against the same preset without its ``aero_*``
scale factors (no table copies), each as a fraction of the nominal env in the same run, at
1024 aircraft (1024 table copies, more than the L3 cache holds) and at 64.

    python benchmarks/randomize_cost.py [--seconds 2]

Env-steps per CPU second, best of three timings each, random actions, resets included.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import gtm_gym  # noqa: F401  (registers the ids)
from gtm_gym.envs.perturbation import RANDOMIZE_PRESETS


def _rate(kwargs: dict, n: int, seconds: float) -> float:
    venv = gym.make_vec(
        "GTMStallRecovery-v0", num_envs=n, vectorization_mode="vector_entry_point", **kwargs
    )
    venv.reset(seed=0)
    acts = np.random.default_rng(0).uniform(-1, 1, (16, *venv.action_space.shape))
    acts = acts.astype(np.float32)
    for k in range(20):  # compile and warm the caches
        venv.step(acts[k % 16])
    best = 0.0
    for _ in range(3):
        c0, k = time.process_time(), 0
        while time.process_time() - c0 < seconds:
            venv.step(acts[k % 16])
            k += 1
        best = max(best, k * n / (time.process_time() - c0))
    venv.close()
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=2.0)
    seconds = ap.parse_args(argv).seconds
    strong = RANDOMIZE_PRESETS["strong"]
    no_aero = {k: v for k, v in strong.items() if not k.startswith("aero_")}
    for n in (1024, 64):
        base = _rate({}, n, seconds)
        full = _rate({"randomize": "strong"}, n, seconds) / base
        params = _rate({"randomize": no_aero}, n, seconds) / base
        print(
            f"{n} aircraft: nominal {base:,.0f} env-steps per CPU s; randomize strong "
            f"{full:.1%}, without the aero scale factors {params:.1%} of nominal"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
