"""Which starts does at least one controller recover? The union over several evaluations.

    python benchmarks/recovered_by_any.py runs/a/results.json runs/b/results.json ...

Reads ``gtm-eval`` results files of one suite (the same scenarios and seeds, e.g. several
policies on ``configs/benchmarks/full_robust_still_air.yaml``) and prints, per scenario,
each file's failed seeds, the seeds every file fails, and how many starts at least one of
them recovers. Every recovery is a flight of the env, so that count is a lower bound on what
is achievable from those starts.
"""

from __future__ import annotations

import argparse
import json
import sys


def outcomes(results: dict) -> dict[str, dict[int, bool]]:
    """scenario -> {seed: recovered} (scenario "" for a results file without scenarios)."""
    episodes = results["episodes"]
    groups = episodes.items() if isinstance(episodes, dict) else [("", episodes)]
    return {name: {int(e["seed"]): bool(e["recovered"]) for e in eps} for name, eps in groups}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", nargs="+", help="gtm-eval results.json files of one suite")
    args = ap.parse_args(argv)
    per_file = []
    for path in args.results:
        with open(path, encoding="utf-8") as f:
            per_file.append((path, outcomes(json.load(f))))
    ran = {name: set(o) for name, o in per_file[0][1].items()}
    for path, o in per_file[1:]:
        if {name: set(x) for name, x in o.items()} != ran:
            print(
                f"recovered_by_any: error: {path} ran other starts than {args.results[0]}",
                file=sys.stderr,
            )
            return 2
    for scenario, all_seeds in ran.items():
        failed = [(path, {k for k, ok in o[scenario].items() if not ok}) for path, o in per_file]
        print(f"{scenario or 'episodes'}: {len(all_seeds)} starts")
        for path, f in failed:
            print(f"  {path}: {len(all_seeds) - len(f)} recovered, fails {sorted(f)}")
        common = set.intersection(*(f for _, f in failed))
        print(f"  failed by all: {sorted(common)}")
        print(f"  recovered by at least one: {len(all_seeds) - len(common)} of {len(all_seeds)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
