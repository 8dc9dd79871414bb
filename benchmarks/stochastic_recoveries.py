"""Which starts can some flight recover? Stochastic rollouts of trained policies as a search.

    python benchmarks/stochastic_recoveries.py \\
        --suite configs/benchmarks/full_robust_still_air.yaml --seeds 6,9,12 \\
        --policy agents/pretrained/full --policy agents/pretrained/full_robust --rollouts 50

A policy's deterministic flight that fails says nothing about the start: another flight may
recover it. This flies each start (the suite's env arguments, its first scenario) once
deterministically and ``--rollouts`` times with the policy's own Gaussian action noise
(``predict(deterministic=False)``, torch seeded per rollout), and reports per start and
policy how many flights recover and the least altitude loss among them. Every recovery is a
flight of the env itself, so a start with one is recoverable (a certificate the oracle's
"none found" cannot give); the least loss is an upper bound on the optimum. Writes
``--out`` (JSON, atomically) with the per-start figures and the best flight's actions.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import gtm_gym  # noqa: F401  (registers the ids)
from gtm_gym.policies import load_policy

try:  # a checkout (PYTHONPATH=.): its own agents/ first, not an older installed copy
    from agents.evaluate import atomic_write_text, load_suite, with_policy_observation
except ImportError:  # installed: the repository's agents/ folder is the package gtm_gym_agents
    from gtm_gym_agents.evaluate import atomic_write_text, load_suite, with_policy_observation


def fly(env, seed: int, policy, deterministic: bool) -> tuple[dict, np.ndarray]:
    """One episode from the start ``seed``: (episode metrics, actions flown)."""
    obs, _ = env.reset(seed=seed)
    actions = []
    while True:
        o = obs[None, :]
        if policy.normalizer is not None:
            o = policy.normalizer(o)
        a = np.clip(policy.model.predict(o, deterministic=deterministic)[0][0], -1.0, 1.0)
        actions.append(np.asarray(a, dtype=np.float64))
        obs, _, term, trunc, info = env.step(a)
        if term or trunc:
            return info["episode_metrics"], np.array(actions)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", required=True, help="benchmark YAML (its first scenario)")
    ap.add_argument("--seeds", required=True, help="comma-separated start seeds")
    ap.add_argument("--policy", action="append", required=True, help="policy dir (repeatable)")
    ap.add_argument("--rollouts", type=int, default=50, help="stochastic flights per start")
    ap.add_argument("--out", default=None, help="JSON file for the results")
    args = ap.parse_args(argv)
    if args.rollouts < 0:
        print(f"--rollouts must be >= 0, got {args.rollouts}", file=sys.stderr)
        return 2
    try:
        seeds = [int(s) for s in args.seeds.split(",")]
    except ValueError:
        print(f"--seeds must be comma-separated integers, got {args.seeds!r}", file=sys.stderr)
        return 2
    import torch

    suite = load_suite(args.suite)
    scenario = next(iter(suite["scenarios"]))
    kw = dict(suite.get("env_kwargs") or {}, scenario=scenario)
    results: dict = {"suite": args.suite, "scenario": scenario, "rollouts": args.rollouts}
    starts: dict = {}
    for pol in args.policy:
        pkw = with_policy_observation(pol, kw)
        env = gym.make(suite["env_id"], **pkw)
        policy = load_policy(
            pol,
            observation_shape=env.observation_space.shape,
            action_shape=env.action_space.shape,
        )
        for seed in seeds:
            m_det, _ = fly(env, seed, policy, True)
            losses, best = [], None
            for k in range(args.rollouts):
                torch.manual_seed(k)
                m, acts = fly(env, seed, policy, False)
                if m["recovered"]:
                    losses.append(float(m["altitude_loss_m"]))
                    if best is None or losses[-1] < best[0]:
                        best = (losses[-1], k, acts)
            row = {
                "deterministic": m_det["termination_reason"],
                "recovered": len(losses),
                "least_loss_m": None if best is None else round(best[0], 3),
                "best_rollout": None if best is None else best[1],
                "best_actions": None if best is None else best[2].tolist(),
            }
            starts.setdefault(str(seed), {})[pol] = row
            print(
                f"seed {seed:>3} {Path(pol).name:>16}: deterministic {row['deterministic']:<15}"
                f" stochastic {len(losses):>3}/{args.rollouts} recovered, least loss "
                f"{row['least_loss_m']} m",
                flush=True,
            )
        env.close()
    results["starts"] = starts
    if args.out:
        atomic_write_text(args.out, json.dumps(results, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
