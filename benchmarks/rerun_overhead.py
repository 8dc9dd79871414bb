"""Wall time of an episode with and without :class:`gtm_gym.rerun.RerunRecorder`.

Run: ``python benchmarks/rerun_overhead.py [--episodes 20] [--scenario stall]``. Each
episode runs a zero-action policy from the same seeds with and without the recorder
(interleaved); the recorder writes to a temporary directory. Prints the median time per
episode and the relative overhead (goal <= 25 %).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time

import gymnasium as gym
import numpy as np

import gtm_gym  # noqa: F401  (registers the environments)
from gtm_gym.rerun import RerunRecorder


def episode(env, seed: int, scenario: str) -> tuple[float, int]:
    t0 = time.perf_counter()
    env.reset(seed=seed, options={"scenario": scenario})
    a = np.zeros(env.action_space.shape)
    n = 0
    while True:
        _, _, terminated, truncated, _ = env.step(a)
        n += 1
        if terminated or truncated:
            return time.perf_counter() - t0, n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--scenario", default="stall")
    ap.add_argument("--env", default="GTMStallRecovery-v0")
    ap.add_argument("--background", action="store_true", help="RerunRecorder(background=True)")
    args = ap.parse_args()
    plain = gym.make(args.env)
    with tempfile.TemporaryDirectory() as tmp:
        recorded = RerunRecorder(gym.make(args.env), tmp, background=args.background)
        episode(plain, 0, args.scenario)  # warm-up (JIT, caches)
        episode(recorded, 0, args.scenario)
        base, rec, steps = [], [], []
        for k in range(args.episodes):  # interleaved so drifts affect both
            t, n = episode(plain, k, args.scenario)
            base.append(t)
            steps.append(n)
            rec.append(episode(recorded, k, args.scenario)[0])
        recorded.close()
    b, r = statistics.median(base), statistics.median(rec)
    print(
        f"{args.env} {args.scenario} background={args.background}: {args.episodes} episodes, "
        f"median {statistics.median(steps)} "
        f"steps; without recorder {b * 1e3:.1f} ms, with {r * 1e3:.1f} ms per episode: "
        f"overhead {100.0 * (r - b) / b:+.1f} %"
    )


if __name__ == "__main__":
    main()
