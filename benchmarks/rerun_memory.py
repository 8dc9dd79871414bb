"""Resident memory while :class:`gtm_gym.rerun.RerunRecorder` records many episodes.

Run: ``python benchmarks/rerun_memory.py [--episodes 10000] [--seconds 1]``. Records every
episode of a single env (zero actions, episodes cut at ``--seconds`` of flight) into a
temporary directory, deleting the files as it goes, and prints the process RSS (from
``/proc/self/statm``) every tenth of the run and the growth per 1000 episodes after the
first tenth (warm-up: caches, the numba kernels, rerun's own start-up).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import gymnasium as gym
import numpy as np

import gtm_gym  # noqa: F401
from gtm_gym.rerun import RerunRecorder


def rss_mib() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=10_000)
    ap.add_argument("--seconds", type=float, default=1.0, help="flight time per episode")
    ap.add_argument("--env", default="GTMStallRecovery-v0")
    args = ap.parse_args()
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="gtm_rerun_mem_") as d:
        env = RerunRecorder(gym.make(args.env, max_episode_seconds=args.seconds), d)
        zero = np.zeros(env.action_space.shape)
        marks = {max(1, args.episodes * k // 10) for k in range(1, 11)}
        first = None
        print("| episodes | RSS (MiB) |\n|---:|---:|")
        for ep in range(1, args.episodes + 1):
            env.reset(seed=ep)
            while True:
                _, _, te, tr, _ = env.step(zero)
                if te or tr:
                    break
            if ep % 100 == 0:
                for name in os.listdir(d):
                    if name.endswith(".rrd"):
                        os.unlink(os.path.join(d, name))
            if ep in marks:
                r = rss_mib()
                first = (ep, r) if first is None else first
                print(f"| {ep} | {r:.1f} |", flush=True)
        env.close()
        last = rss_mib()
    n = args.episodes - first[0]
    per_k = (last - first[1]) / n * 1000 if n else float("nan")
    print(
        f"\ngrowth after episode {first[0]}: {last - first[1]:+.1f} MiB over {n} episodes "
        f"({per_k:+.2f} MiB per 1000 episodes); {time.perf_counter() - t0:.0f} s"
    )


if __name__ == "__main__":
    main()
