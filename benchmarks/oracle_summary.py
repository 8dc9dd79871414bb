"""Outcomes per scenario and wall time per start of stored oracle results.

    python benchmarks/oracle_summary.py benchmarks/results/oracle_longitudinal \\
        benchmarks/results/oracle_longitudinal_cunis2019

The figures the README and ``benchmarks/results/oracle.md`` quote, from each folder's
``oracle.csv`` (``benchmarks/oracle_import.py`` prints the same after an import). With
``--pitch``, also the range of the start's pitch per scenario and outcome (each start reset
through ``gym.make`` with the suite's env arguments): the figures the scenario files quote.
With ``--policy-results results.json`` (``gtm-eval``'s, on the same suite), also the results
table's oracle columns for that policy (:func:`agents.oracle.compare`), without replaying:

    python benchmarks/oracle_summary.py benchmarks/results/oracle_longitudinal \\
        --policy-results runs/results/longitudinal-longitudinal/results.json --largest 3

(``--largest N``: also each scenario's N starts with the largest loss ratio, the starts that
make its mean.)

Given several results files (two policies on the same suite), each file's columns are over
the starts every file recovers, so that the loss ratios compare the same flights.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import gymnasium as gym

import gtm_gym  # noqa: F401  (registers the ids)

try:  # a checkout run with PYTHONPATH=. first (the installed package may be another checkout's)
    from agents import oracle
except ImportError:
    from gtm_gym_agents import oracle


def pitch_ranges(rows: list[dict], env_kwargs: dict) -> list[str]:
    """Per scenario and outcome: how many starts, and their start pitch range (deg)."""
    by: dict[tuple[str, str], list[float]] = {}
    for r in rows:
        env = gym.make(str(r["env_id"]), scenario=str(r["scenario"]), **env_kwargs)
        _, info = env.reset(seed=int(r["seed"]))
        env.close()
        theta = math.degrees(info["initial_condition"]["theta_rad"])
        by.setdefault((str(r["scenario"]), str(r["outcome"])), []).append(theta)
    return [
        f"{sc} {out}: {len(v)} starts, pitch {min(v):.1f} to {max(v):.1f} deg"
        for (sc, out), v in sorted(by.items())
    ]


def _on_starts_all_recover(per_file: list[dict]) -> list[dict]:
    """Each file's episodes (scenario -> episodes) of only the starts every file recovers."""
    out: list[dict] = [{} for _ in per_file]
    for scenario in set.intersection(*(set(eps) for eps in per_file)):
        keep = set.intersection(
            *({int(e["seed"]) for e in eps[scenario] if e["recovered"]} for eps in per_file)
        )
        for i, eps in enumerate(per_file):
            out[i][scenario] = [e for e in eps[scenario] if int(e["seed"]) in keep]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", help="results folders with oracle.csv")
    ap.add_argument("--pitch", action="store_true", help="start pitch range per outcome")
    ap.add_argument(
        "--policy-results",
        metavar="RESULTS_JSON",
        nargs="+",
        default=[],
        help="gtm-eval's results.json on the same suite: the oracle columns for that policy "
        "(several: each over the starts every one recovers)",
    )
    ap.add_argument(
        "--largest",
        metavar="N",
        type=int,
        default=0,
        help="with --policy-results: also the N starts per scenario with the largest "
        "policy / oracle loss ratio (each loss floored at 1 m)",
    )
    args = ap.parse_args(argv)
    if args.largest < 0:
        ap.error(f"--largest must be >= 0, got {args.largest}")
    per_file = []
    for name in args.policy_results:
        try:
            per_file.append(json.loads(Path(name).read_text(encoding="utf-8"))["episodes"])
        except (OSError, ValueError, KeyError, TypeError) as e:
            print(f"oracle_summary: --policy-results {name}: {e}", file=sys.stderr)
            return 2
    if len(per_file) > 1:
        per_file = _on_starts_all_recover(per_file)
    for folder in args.folders:
        path = Path(folder) / "oracle.csv"
        if not path.is_file():
            print(f"oracle_summary: no {path}", file=sys.stderr)
            return 2
        first_line = path.read_text(encoding="utf-8").splitlines()[0]
        print(f"{folder}: {first_line}")
        rows = oracle.read_results(path)
        print(oracle.coverage_summary(rows))
        if args.pitch:
            command = first_line.removeprefix("# regenerate: ")
            print("\n".join(pitch_ranges(rows, oracle.suite_env_kwargs(command))))
        for name, episodes in zip(args.policy_results, per_file, strict=True):
            if len(per_file) > 1:
                print(f"{name}, on the starts every results file recovers:")
            print(oracle.comparison_markdown(oracle.compare(rows, episodes)))
            for sc, ranked in oracle.largest_ratios(rows, episodes, args.largest).items():
                starts = ", ".join(
                    f"seed {s} {p:.1f} m against {o:.1f} m ({r:.2f})" for s, p, o, r in ranked
                )
                print(f"{sc}, largest ratios (policy against oracle loss): {starts}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
