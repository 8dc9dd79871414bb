"""CPU time the parallel vector env's idle numba workers burn between steps.

Run: ``.venv/bin/python benchmarks/thread_wait.py [--num-envs 1024] [--seconds 2]``. Each
row runs in a fresh process (the OpenMP wait policy is fixed when the pool starts):

* ``library`` (what ``GTMStallRecoveryVectorEnv`` does, :mod:`gtm_gym.envs.threads`:
  passive waiting);
* ``spinning`` (numba's OpenMP default, ``GOMP_SPINCOUNT=300000`` set by hand: the library
  then leaves the policy alone);
* ``serial`` (``parallel=False``).

For each: the CPU time used while the main thread sleeps 2 ms and 10 ms after a step (the
time Python spends on resets and infos), and the nominal and all-on vector env's env-steps
per wall and per CPU second (random actions, resets included, best of 3, as
``benchmarks/env.py``) with the load average.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

CHILD = r"""
import json, os, sys, time
import gymnasium as gym, numpy as np
sys.path.insert(0, os.path.join(os.getcwd(), "benchmarks"))
import env as B
import numba
n, seconds, parallel = int(sys.argv[1]), float(sys.argv[2]), sys.argv[3] == "1"
out = {}
v = gym.make_vec("GTMStallRecovery-v0", num_envs=n, vectorization_mode="vector_entry_point",
                 parallel=parallel)
v.reset(seed=0)
a = np.zeros(v.action_space.shape, dtype=np.float32)
for _ in range(5):
    v.step(a)
for pause in (0.002, 0.01):
    cpu = 0.0
    for _ in range(20):
        v.step(a)
        c0 = time.process_time()
        time.sleep(pause)
        cpu += time.process_time() - c0
    out[f"idle_{pause * 1e3:g}ms"] = cpu / 20
for name, kw in (("nominal", {}), ("all on", B.ALL_ON)):
    out[name] = B.best(B._vector_rate, lambda: gym.make_vec(
        "GTMStallRecovery-v0", num_envs=n, vectorization_mode="vector_entry_point",
        parallel=parallel, **kw), seconds, 3)
out["layer"] = numba.threading_layer() if parallel else "-"
print(json.dumps(out))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--num-envs", type=int, default=1024)
    ap.add_argument("--seconds", type=float, default=2.0)
    args = ap.parse_args()
    cases = (
        ("library (passive waiting)", {}, "1"),
        ("spinning (OpenMP default)", {"GOMP_SPINCOUNT": "300000"}, "1"),
        ("serial (parallel=False)", {}, "0"),
    )
    rows = []
    for name, env, par in cases:
        e = {k: v for k, v in os.environ.items() if k not in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")}
        e.update(env)
        load0 = os.getloadavg()[0]
        res = subprocess.run(
            [sys.executable, "-c", CHILD, str(args.num_envs), str(args.seconds), par],
            env=e,
            capture_output=True,
            text=True,
            check=True,
        )
        rows.append((name, json.loads(res.stdout.strip().splitlines()[-1]), load0))
    n, sec = args.num_envs, args.seconds
    print(f"{n} aircraft, best of 3 runs of {sec:g} s; {os.cpu_count()} CPUs\n")
    print(
        "| threads | layer | idle CPU, 2 ms sleep | idle CPU, 10 ms sleep | nominal wall / CPU "
        "| all on wall / CPU | all on / nominal (CPU) | load |"
    )
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    for name, r, load in rows:
        (nw, nc), (aw, ac) = r["nominal"], r["all on"]
        print(
            f"| {name} | {r['layer']} | {r['idle_2ms'] * 1e3:.2f} ms | "
            f"{r['idle_10ms'] * 1e3:.2f} ms | {nw:,.0f} / {nc:,.0f} | {aw:,.0f} / {ac:,.0f} | "
            f"{ac / nc:.1%} | {load:.2f} |"
        )


if __name__ == "__main__":
    main()
