"""Which starts does at least one controller recover? The union over several evaluations.

    python benchmarks/recovered_by_any.py runs/a/results.json runs/b/results.json ...

Reads ``gtm-eval`` results files of one suite (the same scenarios and seeds, e.g. several
policies on ``configs/benchmarks/full_robust_still_air.yaml``) and prints, per scenario,
each file's failed seeds, the seeds every file fails, and how many starts at least one of
them recovers. Every recovery is a flight of the env, so that count is a lower bound on what
is achievable from those starts. Where the files carry altitude losses, it also prints each
file's mean loss over the starts every file recovers: candidates compared on the same flights
(the selection tables of agents/pretrained/README.md).
"""

from __future__ import annotations

import argparse
import json
import sys


def _groups(results: dict):
    episodes = results["episodes"]
    return episodes.items() if isinstance(episodes, dict) else [("", episodes)]


def outcomes(results: dict) -> dict[str, dict[int, bool]]:
    """scenario -> {seed: recovered} (scenario "" for a results file without scenarios)."""
    return {
        name: {int(e["seed"]): bool(e["recovered"]) for e in eps} for name, eps in _groups(results)
    }


def losses(results: dict) -> dict[str, dict[int, float]]:
    """scenario -> {seed: altitude loss (m)} of the episodes that carry one."""
    return {
        name: {int(e["seed"]): float(e["altitude_loss_m"]) for e in eps if "altitude_loss_m" in e}
        for name, eps in _groups(results)
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", nargs="+", help="gtm-eval results.json files of one suite")
    args = ap.parse_args(argv)
    per_file = []
    for path in args.results:
        try:
            with open(path, encoding="utf-8") as f:
                results = json.load(f)
        except (OSError, ValueError) as e:
            print(f"recovered_by_any: error: cannot read {path}: {e}", file=sys.stderr)
            return 2
        per_file.append((path, outcomes(results), losses(results)))
    ran = {name: set(o) for name, o in per_file[0][1].items()}
    for path, o, _ in per_file[1:]:
        if {name: set(x) for name, x in o.items()} != ran:
            print(
                f"recovered_by_any: error: {path} ran other starts than {args.results[0]}",
                file=sys.stderr,
            )
            return 2
    for scenario, all_seeds in ran.items():
        failed = [(path, {k for k, ok in o[scenario].items() if not ok}) for path, o, _ in per_file]
        print(f"{scenario or 'episodes'}: {len(all_seeds)} starts")
        for path, f in failed:
            print(f"  {path}: {len(all_seeds) - len(f)} recovered, fails {sorted(f)}")
        common = set.intersection(*(f for _, f in failed))
        print(f"  failed by all: {sorted(common)}")
        print(f"  recovered by at least one: {len(all_seeds) - len(common)} of {len(all_seeds)}")
        by_all = all_seeds - set.union(*(f for _, f in failed))
        if by_all and all(by_all <= set(loss[scenario]) for _, _, loss in per_file):
            print(f"  recovered by all: {len(by_all)}; mean altitude loss over them:")
            for path, _, loss in per_file:
                mean = sum(loss[scenario][s] for s in by_all) / len(by_all)
                print(f"    {path}: {mean:.2f} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
