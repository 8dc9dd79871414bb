"""First-use cost: numba compiling the kernels on a fresh machine (an empty cache).

Run: ``.venv/bin/python benchmarks/compile_time.py``. A subprocess with a new empty
``NUMBA_CACHE_DIR`` times its first ``FullModel.step``, first env step and first vector
(threaded) env step; a second subprocess with the now-filled cache times the same.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile

CHILD = r"""
import time
t0 = time.perf_counter()
import numpy as np
import gymnasium as gym
import gtm_gym
from gtm_gym.dynamics import FullModel
m = FullModel()
m.step(m.state(40.0, 0.09), m.controls(0.0, -0.01, 0.0, 20.0))
t1 = time.perf_counter()
env = gym.make("GTMStallRecovery-v0"); env.reset(seed=0); env.step(np.zeros(4, np.float32))
t2 = time.perf_counter()
v = gym.make_vec("GTMStallRecovery-v0", num_envs=256, vectorization_mode="vector_entry_point")
v.reset(seed=0); v.step(np.zeros((256, 4)))
t3 = time.perf_counter()
print(f"{t1 - t0:.1f} {t2 - t1:.1f} {t3 - t2:.1f}")
"""


def main() -> None:
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        rows = []
        for label in ("empty cache (first use)", "filled cache"):
            out = subprocess.run(
                [sys.executable, "-c", CHILD], env=env, check=True, capture_output=True, text=True
            ).stdout.split()
            rows.append((label, *map(float, out)))
    print(f"load {os.getloadavg()[0]:.2f}\n")
    print("| cache | import + FullModel.step (s) | + env step (s) | + vector env step (s) |")
    print("|---|---:|---:|---:|")
    for label, a, b, c in rows:
        print(f"| {label} | {a:.1f} | {b:.1f} | {c:.1f} |")


if __name__ == "__main__":
    import argparse

    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()  # --help
    main()
