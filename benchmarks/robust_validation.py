"""Validation of a 6-DoF policy under the robust suites' perturbations, wider than the
training's: ``mixed`` upsets on each fit with moderate turbulence, strong randomisation and
moderate sensor noise, seeds 10010.. (disjoint from the benchmark's 0-49 and from the
10000-10009 that the training's best-model choice saw). How the shipped robust policy was
chosen among candidates (agents/pretrained/README.md).

    python benchmarks/robust_validation.py agents/pretrained/full_robust [--episodes 100]
    python benchmarks/robust_validation.py POLICY --training-validation

``--training-validation`` instead replays the training's own validation (the ``eval`` block
of the policy's ``config.yaml``: its scenarios, seeds and env arguments).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import gtm_gym  # noqa: F401  (registers the ids)
from gtm_gym.policies import PolicyLoadError, load_policy, model_path, run_config

try:  # a checkout (PYTHONPATH=.): its own agents/ first, not an older installed copy
    from agents.evaluate import load_suite, run_episodes, summarize, with_policy_observation
except ImportError:  # installed: the repository's agents/ folder is the package gtm_gym_agents
    from gtm_gym_agents.evaluate import (
        load_suite,
        run_episodes,
        summarize,
        with_policy_observation,
    )

# the robust suites, whose env arguments (fit and perturbations) the validation flies
SUITES = Path(__file__).resolve().parents[1] / "configs" / "benchmarks"
ROBUST_SUITES = {"cunis2018": "full_robust.yaml", "cunis2019": "full_cunis2019_robust.yaml"}
FIRST_SEED = 10010


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("policy", help="policy dir (model.zip + vecnormalize.pkl + config.yaml)")
    ap.add_argument("--episodes", type=int, default=100, help="mixed upsets per fit")
    ap.add_argument("--training-validation", action="store_true")
    args = ap.parse_args(argv)
    if args.episodes < 1:
        ap.error(f"--episodes must be >= 1, got {args.episodes}")
    try:
        policy = load_policy(args.policy)
    except PolicyLoadError as e:
        print(f"robust_validation: error: {args.policy}: {e}", file=sys.stderr)
        return 2
    if args.training_validation:
        cfg = run_config(model_path(args.policy))
        ev = cfg["eval"]
        seeds = list(range(int(ev["seed"]), int(ev["seed"]) + int(ev["n_episodes"])))
        kwargs = {k: v for k, v in cfg["env_kwargs"].items() if k != "scenario"}
        runs = {sc: (sc, kwargs) for sc in ev["scenarios"]}
    else:
        seeds = list(range(FIRST_SEED, FIRST_SEED + args.episodes))
        runs = {
            fit: ("mixed", dict(load_suite(SUITES / name).get("env_kwargs") or {}))
            for fit, name in ROBUST_SUITES.items()
        }
    every = []
    for label, (scenario, kwargs) in runs.items():
        kwargs = with_policy_observation(args.policy, kwargs)  # observation_history ...
        res = run_episodes(policy, "GTMStallRecovery-v0", scenario, seeds, kwargs, None)
        every += res
        s = summarize(res)
        print(
            f"{label}: success {s['success_rate']:.1%}, mean altitude loss "
            f"{s['altitude_loss_mean_m']:.1f} m ({len(res)} episodes)"
        )
    s = summarize(every)
    print(f"all: success {s['success_rate']:.1%} ({len(every)} episodes)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
