"""Which drawn aircraft does a policy fail on? Drawn parameters of failures against recoveries.

    gtm-eval --policy agents/pretrained/full \\
        --suite configs/benchmarks/full_robust_still_air.yaml \\
        --env-kwargs sensor_noise=null --out runs/eval_randomized --no-plots
    python benchmarks/perturbation_failures.py runs/eval_randomized/results.json

Reads a ``gtm-eval`` results file of a suite with ``randomize=``, resets the suite's env at
each episode's seed to read its drawn parameters (``info["perturbation"]``), and prints, per
parameter, its mean position inside its range (0: the low end, 1: the high end) over the
failed and over the recovered episodes, the largest differences first. With tens of failures
this is a lead to follow, not a finding.
"""

from __future__ import annotations

import argparse
import json
import sys

import gymnasium as gym
import numpy as np

import gtm_gym  # noqa: F401  (registers the ids)
from gtm_gym.envs import perturbation as pert


def positions(results: dict) -> tuple[list[str], np.ndarray, np.ndarray]:
    """(parameter names, positions in range (episodes, parameters), failed (episodes,))."""
    kw = dict(results["env_kwargs"])
    ranges = pert.randomize_ranges(kw.get("randomize"))
    if not ranges:
        raise ValueError("the results' env_kwargs have no randomize= ranges")
    episodes = results["episodes"]
    rows, failed = [], []
    keys: list[str] = []
    for scenario, eps in episodes.items() if isinstance(episodes, dict) else [(None, episodes)]:
        env = gym.make(results["env_id"], **dict(kw, scenario=scenario or eps[0]["scenario"]))
        for e in eps:
            _, info = env.reset(seed=int(e["seed"]))
            d = info["perturbation"]["parameters"]
            keys = list(d)
            lo = np.array([ranges[k][0] for k in keys])
            span = np.array([ranges[k][1] - ranges[k][0] for k in keys])
            x = (np.array([d[k] for k in keys]) - lo) / np.where(span > 0, span, 1.0)
            rows.append(x)
            failed.append(not e["recovered"])
        env.close()
    return keys, np.array(rows), np.array(failed)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", help="a gtm-eval results.json (a suite with randomize=)")
    ap.add_argument("--top", type=int, default=8, help="parameters to print")
    args = ap.parse_args(argv)
    try:
        with open(args.results, encoding="utf-8") as f:
            results = json.load(f)
    except (OSError, ValueError) as e:
        print(f"perturbation_failures: error: cannot read {args.results}: {e}", file=sys.stderr)
        return 2
    try:
        keys, x, failed = positions(results)
    except ValueError as e:
        print(f"perturbation_failures: error: {e}", file=sys.stderr)
        return 2
    if failed.all() or not failed.any():
        print(f"{int(failed.sum())} of {len(failed)} episodes failed: nothing to compare")
        return 0
    diff = x[failed].mean(0) - x[~failed].mean(0)
    print(f"{int(failed.sum())} failures, {int((~failed).sum())} recoveries")
    print(f"{'parameter':<24} {'failures':>8} {'recoveries':>10}")
    for i in np.argsort(-np.abs(diff))[: args.top]:
        print(f"{keys[i]:<24} {x[failed, i].mean():>8.2f} {x[~failed, i].mean():>10.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
