"""Gymnasium's own vectorisation (Sync/AsyncVectorEnv of single envs) with the full and the
minimal ``info``, beside ``Pendulum-v1`` measured in the same run.

Run: ``.venv/bin/python benchmarks/vector_speed.py [--seconds 3] [--num-envs 4]``.
Prints env-steps per wall second (random actions, resets included; the best of
``--repeats`` rounds, each round measuring every row once, interleaved, so that load changes
hit all rows alike), the ratio to Pendulum-v1 vectorised the same way, and the load average
before and after. ``info="full"``
is the env's per-step info as before the switch existed (same code path), so the two GTM rows
of a kind are the before/after of ``info="minimal"``.
"""

from __future__ import annotations

import argparse
import os
import time

import gymnasium as gym
import numpy as np

import gtm_gym  # noqa: F401  (registers the ids; forked async workers inherit it)


def rate(venv, seconds: float) -> float:
    venv.reset(seed=0)
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1.0, 1.0, size=(16, *venv.action_space.shape)).astype(np.float32)
    for k in range(20):  # warm-up
        venv.step(acts[k % 16])
    n = 0
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for k in range(16):
            venv.step(acts[k])
        n += 16
    r = n * venv.num_envs / (time.perf_counter() - t0)
    venv.close()
    return r


def single_rate(env, seconds: float) -> float:
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1.0, 1.0, size=(256, *env.action_space.shape)).astype(np.float32)
    n = 0
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for k in range(256):
            *_, term, trunc, _ = env.step(acts[k])
            if term or trunc:
                env.reset()
        n += 256
    env.close()
    return n / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--num-envs", type=int, default=4)
    ap.add_argument("--env-id", default="GTMStallRecovery-v0")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    s, n, eid = args.seconds, args.num_envs, args.env_id
    load0 = os.getloadavg()
    cases = {("single", "pendulum"): lambda: single_rate(gym.make("Pendulum-v1"), s)}
    for mode in ("sync", "async"):
        cases[(mode, "pendulum")] = lambda m=mode: rate(
            gym.make_vec("Pendulum-v1", n, vectorization_mode=m), s
        )
    for info in ("full", "minimal"):
        cases[("single", info)] = lambda i=info: single_rate(gym.make(eid, info=i), s)
        for mode in ("sync", "async"):
            cases[(mode, info)] = lambda m=mode, i=info: rate(
                gym.make_vec(eid, n, vectorization_mode=m, info=i), s
            )
    best: dict = {}
    for _ in range(args.repeats):
        for key, fn in cases.items():
            best[key] = max(best.get(key, 0.0), fn())
    pend = {m: best[(m, "pendulum")] for m in ("single", "sync", "async")}
    rows = [(m, i, best[(m, i)]) for i in ("full", "minimal") for m in ("single", "sync", "async")]
    load1 = os.getloadavg()
    print(
        f"{eid}, {n} envs, {s:g} s each; load average (1/5/15 min) before "
        f"{load0[0]:.2f}/{load0[1]:.2f}/{load0[2]:.2f}, after "
        f"{load1[0]:.2f}/{load1[1]:.2f}/{load1[2]:.2f}; {os.cpu_count()} CPUs\n"
    )
    print("| vectorisation | info | GTM env-steps/s | Pendulum-v1 env-steps/s | ratio |")
    print("|---|---|---:|---:|---:|")
    for mode, info, r in rows:
        label = "single env" if mode == "single" else f"{mode} x{n}"
        print(f"| {label} | {info} | {r:,.0f} | {pend[mode]:,.0f} | {r / pend[mode]:.2f} |")


if __name__ == "__main__":
    main()
