"""Where a policy's failures happen: per scenario and termination reason, the flights' peak
alpha, load-factor extremes and durations, from a ``gtm-eval`` results.json.

    gtm-eval --policy agents/pretrained/full_robust --suite configs/benchmarks/full_robust.yaml \\
        --scenarios mixed,nose_high --out runs/fr
    python benchmarks/failure_states.py runs/fr/results.json

A failure's reason says which limit ended the flight, not what state the aircraft was in;
this prints, for the episodes of each reason, how many there are and the min / median / max
of ``peak_alpha_deg``, ``nz_min``, ``nz_max`` and ``duration_s`` (the episode metrics
``gtm-eval`` stores), so a load-factor failure at alpha 55 deg reads differently from one at
a 2.5 g pull.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

FIELDS = ("peak_alpha_deg", "nz_min", "nz_max", "duration_s")


def failure_states(results: dict) -> dict[str, dict[str, dict]]:
    """scenario -> reason -> {"count": n, field: (min, median, max)} over its failures."""
    out: dict[str, dict[str, dict]] = {}
    for scenario, episodes in (results.get("episodes") or {}).items():
        by_reason: dict[str, list[dict]] = {}
        for e in episodes:
            if not e["recovered"]:
                by_reason.setdefault(e["termination_reason"], []).append(e)
        rows: dict[str, dict] = {}
        for reason, eps in sorted(by_reason.items(), key=lambda kv: -len(kv[1])):
            row: dict = {"count": len(eps)}
            for f in FIELDS:
                x = np.array([e[f] for e in eps], dtype=float)
                row[f] = (float(x.min()), float(np.median(x)), float(x.max()))
            rows[reason] = row
        out[scenario] = rows
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", help="a gtm-eval results.json")
    args = ap.parse_args(argv)
    path = Path(args.results)
    try:
        results = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        print(f"failure_states: cannot read {path}: {e}", file=sys.stderr)
        return 2
    print(f"{results.get('policy')} on {results.get('env_id')} {results.get('env_kwargs')}")
    for scenario, rows in failure_states(results).items():
        n = len(results["episodes"][scenario])
        print(f"{scenario}: {n} episodes, {sum(r['count'] for r in rows.values())} failures")
        for reason, r in rows.items():
            cells = "  ".join(
                f"{f} {lo:.2f} / {mid:.2f} / {hi:.2f}"
                for f, (lo, mid, hi) in ((f, r[f]) for f in FIELDS)
            )
            print(f"  {reason:15s} {r['count']:3d}  (min / median / max) {cells}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
