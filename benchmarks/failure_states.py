"""Where a policy's failures happen: per scenario and termination reason, the flights' peak
alpha, load-factor extremes and durations, from a ``gtm-eval`` results.json.

    gtm-eval --policy agents/pretrained/full_robust --suite configs/benchmarks/full_robust.yaml \\
        --scenarios mixed,nose_high --out runs/fr
    python benchmarks/failure_states.py runs/fr/results.json

A failure's reason says which limit ended the flight, not what state the aircraft was in;
this prints, for the episodes of each reason, how many there are and the min / median / max
of ``peak_alpha_deg``, ``nz_min``, ``nz_max`` and ``duration_s`` (the episode metrics
``gtm-eval`` stores), so a load-factor failure at alpha 55 deg reads differently from one at
a 2.5 g pull. With ``--starts`` it also resets the env of every failed episode (its seed and
scenario, the results' env arguments) and prints the start: airspeed, alpha, pitch, flight
path, pitch rate, bank and altitude, so a cluster of failures in one corner of a scenario's
draw shows (the longitudinal cunis2019 nose_low failures all start faster than 45 m/s on a
flight path steeper than -43 deg: agents/pretrained/README.md). ``--all-starts`` prints
every episode's start, recovered or not, with its altitude loss (the 2018 6-DoF policy's
high_bank losses by start bank: agents/pretrained/README.md).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

FIELDS = ("peak_alpha_deg", "nz_min", "nz_max", "duration_s")
#: The start quantities ``--starts`` prints: (name, key of ``info["flight"]``, scale).
START_FIELDS = (
    ("V_mps", "V_mps", 1.0),
    ("alpha_deg", "alpha_rad", 180.0 / np.pi),
    ("theta_deg", "theta_rad", 180.0 / np.pi),
    ("gamma_deg", "gamma_rad", 180.0 / np.pi),
    ("q_dps", "q_rad_s", 180.0 / np.pi),
    ("phi_deg", "phi_rad", 180.0 / np.pi),
    ("altitude_m", "altitude_m", 1.0),
)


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


def failure_starts(results: dict, every: bool = False) -> dict[str, list[dict]]:
    """scenario -> one row per failed episode (with ``every``, per episode): its seed,
    reason, altitude loss (m) and start (the reset's ``info["flight"]`` in
    :data:`START_FIELDS` units), in the results' order."""
    import gymnasium as gym

    import gtm_gym  # noqa: F401 (registers the envs)

    out: dict[str, list[dict]] = {}
    for scenario, episodes in (results.get("episodes") or {}).items():
        failed = [e for e in episodes if every or not e["recovered"]]
        if not failed:
            continue
        kw = dict(results.get("env_kwargs") or {})
        kw["scenario"] = scenario
        env = gym.make(results["env_id"], **kw)
        rows = []
        for e in failed:
            _, info = env.reset(seed=int(e["seed"]))
            f = info["flight"]
            row = {
                "seed": int(e["seed"]),
                "reason": e["termination_reason"],
                "altitude_loss_m": float(e.get("altitude_loss_m", float("nan"))),
            }
            row.update({name: float(f[key]) * scale for name, key, scale in START_FIELDS})
            rows.append(row)
        env.close()
        out[scenario] = rows
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", help="a gtm-eval results.json")
    ap.add_argument(
        "--starts", action="store_true", help="also print every failed episode's start state"
    )
    ap.add_argument(
        "--all-starts",
        action="store_true",
        help="also print every episode's start state and altitude loss, recovered or not",
    )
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
    if args.starts or args.all_starts:
        which = "" if args.all_starts else "failed "
        names = [n for n, _, _ in START_FIELDS] + ["loss_m"]
        for scenario, rows in failure_starts(results, args.all_starts).items():
            print(f"{scenario}: the {which}episodes' starts")
            print("  seed   reason          " + " ".join(f"{n:>10s}" for n in names))
            for r in rows:
                x = [r[n] for n, _, _ in START_FIELDS] + [r["altitude_loss_m"]]
                print(f"  {r['seed']:<6d} {r['reason']:15s} " + " ".join(f"{v:10.2f}" for v in x))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
