"""Outcomes per scenario and wall time per start of stored oracle results.

    python benchmarks/oracle_summary.py benchmarks/results/oracle_longitudinal \\
        benchmarks/results/oracle_longitudinal_cunis2019

The figures the README and ``benchmarks/results/oracle.md`` quote, from each folder's
``oracle.csv`` (``benchmarks/oracle_import.py`` prints the same after an import).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

try:  # a checkout run with PYTHONPATH=. first (the installed package may be another checkout's)
    from agents import oracle
except ImportError:
    from gtm_gym_agents import oracle


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", help="results folders with oracle.csv")
    args = ap.parse_args(argv)
    for folder in args.folders:
        path = Path(folder) / "oracle.csv"
        if not path.is_file():
            print(f"oracle_summary: no {path}", file=sys.stderr)
            return 2
        print(f"{folder}: {path.read_text(encoding='utf-8').splitlines()[0]}")
        print(oracle.coverage_summary(oracle.read_results(path)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
