"""Wall time of an episode with and without :class:`gtm_gym.rerun.RerunRecorder`.

Run: ``python benchmarks/rerun_overhead.py [--episodes 20] [--scenario stall]``. Two kinds of
episode of the default env on the same seeds, with and without the recorder (interleaved so
that drifts in machine load affect both; the recorder writes to a temporary directory):

* ``short``: the default env as it is; with zero actions a stall ends in overspeed or
  success after 250-540 steps, with the baseline controller it recovers in ~150 steps.
* ``30 s``: ``success.hold_s = 60`` so that no episode ends early on success: they run to
  the 30 s time limit (600 agent steps) unless they fail.

Each with zero actions (the cheapest possible policy: the recorder's worst case) and with
``agents.baseline.BaselinePolicy`` (a cheap realistic policy), and the recorder synchronous
with ``blueprint="directory"`` (the layout in one ``.rbl`` file instead of in every
recording), and with ``background=True`` (whose writes are waited for, untimed, after each
recorded episode: the table shows the latency an agent sees with a spare core). Prints a
Markdown table of medians per episode and the relative overhead (goal <= 25 %).
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

import gymnasium as gym
import numpy as np

import gtm_gym  # noqa: F401  (registers the environments)
from gtm_gym.rerun import RerunRecorder

#: recorder keyword arguments of each mode
MODES = {
    "sync": {},
    "sync, .rbl": {"blueprint": "directory"},
    "background": {"background": True},
}
KINDS = {"short": {}, "30 s": {"max_episode_seconds": 30.0, "success": {"hold_s": 60.0}}}


def _policy(name: str, env):
    if name == "zero":
        a = np.zeros(env.action_space.shape)
        return lambda obs: a
    from agents.baseline import BaselinePolicy

    pol = BaselinePolicy(env.unwrapped.observation_names, env.unwrapped.variant)
    return lambda obs: pol.predict(obs)[0]


def episode(env, act, seed: int, scenario: str) -> tuple[float, int]:
    t0 = time.perf_counter()
    obs, _ = env.reset(seed=seed, options={"scenario": scenario})
    n = 0
    while True:
        obs, _, terminated, truncated, _ = env.step(act(obs))
        n += 1
        if terminated or truncated:
            return time.perf_counter() - t0, n


def measure(env_id, kwargs, policy, rec_kwargs, episodes, scenario, recorder=RerunRecorder):
    plain = gym.make(env_id, **kwargs)
    act = _policy(policy, plain)
    with tempfile.TemporaryDirectory() as tmp:
        recorded = recorder(gym.make(env_id, **kwargs), tmp, **rec_kwargs)
        episode(plain, act, 0, scenario)  # warm-up (JIT, caches)
        episode(recorded, act, 0, scenario)
        base, rec, steps = [], [], []
        for k in range(episodes):  # interleaved so drifts affect both
            t, n = episode(plain, act, k, scenario)
            base.append(t)
            steps.append(n)
            rec.append(episode(recorded, act, k, scenario)[0])
            if hasattr(recorded, "wait"):  # untimed: a background write must not slow the
                recorded.wait()  # next plain episode (it has a core of its own in practice)
        t0 = time.perf_counter()
        recorded.close()  # waits for background writes
        tail = time.perf_counter() - t0
        size = statistics.median(os.path.getsize(p) for p in recorded.written)
    b, r = statistics.median(base), statistics.median(rec)
    return {
        "steps": statistics.median(steps),
        "plain_ms": b * 1e3,
        "recorded_ms": r * 1e3,
        "overhead_pct": 100.0 * (r - b) / b,
        "close_ms": tail * 1e3,
        "file_kib": size / 1024,
    }


def main(argv=None, recorder=RerunRecorder) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--scenario", default="stall")
    ap.add_argument("--env", default="GTMStallRecovery-v0")
    ap.add_argument("--kinds", nargs="+", default=list(KINDS), choices=list(KINDS))
    ap.add_argument("--policies", nargs="+", default=["zero", "baseline"])
    ap.add_argument("--modes", nargs="+", default=list(MODES), choices=list(MODES))
    args = ap.parse_args(argv)
    print(f"{args.env}, scenario {args.scenario}, {args.episodes} episodes per row, medians")
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}, {os.cpu_count()} CPUs\n")
    print(
        "| episodes | policy | recorder | steps | without (ms) | with (ms) | overhead "
        "| close() (ms) | file (KiB) |"
    )
    print("|---|---|---|---:|---:|---:|---:|---:|---:|")
    for kind in args.kinds:
        for policy in args.policies:
            for mode in args.modes:
                m = measure(
                    args.env,
                    KINDS[kind],
                    policy,
                    MODES[mode],
                    args.episodes,
                    args.scenario,
                    recorder,
                )
                print(
                    f"| {kind} | {policy} | {mode} | {m['steps']:.0f} | {m['plain_ms']:.1f} "
                    f"| {m['recorded_ms']:.1f} | {m['overhead_pct']:+.0f} % "
                    f"| {m['close_ms']:.1f} | {m['file_kib']:.0f} |",
                    flush=True,
                )


if __name__ == "__main__":
    main()
