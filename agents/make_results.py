"""Evaluate the pretrained policies and the baseline on the frozen suites; write RESULTS.md.

Run: ``python -m agents.make_results [--out runs/results]``. Each (policy, suite) pair is
one ``gtm-eval`` run (results.json, results.md, plots, rerun recordings in
``OUT/<variant>-<policy>/``); ``agents/pretrained/RESULTS.md`` is assembled from the
``results.md`` files verbatim, with the commands.
"""

from __future__ import annotations

import argparse
import subprocess
from pathlib import Path

from agents.evaluate import atomic_write_text, load_suite, run_suite

ROOT = Path(__file__).resolve().parents[1]
PAIRS = [
    ("longitudinal", "agents/pretrained/longitudinal"),
    ("longitudinal", "baseline"),
    ("full", "agents/pretrained/full"),
    ("full", "baseline"),
]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="runs/results")
    args = ap.parse_args(argv)
    out = Path(args.out)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                            capture_output=True, text=True).stdout.strip()  # fmt: skip
    parts = [
        "# Pretrained policies: benchmark results",
        "",
        "Made by `python -m agents.make_results` (commit "
        f"`{commit or 'unknown'}`): each table is the `results.md` that `gtm-eval` writes, for the",
        "frozen suites `configs/benchmarks/*.yaml` (50 seeded upsets per scenario), each policy",
        "next to the classical baseline (`agents/baseline.py`) on the same upsets.",
    ]
    for variant, policy in PAIRS:
        suite_path = f"configs/benchmarks/{variant}.yaml"
        name = Path(policy).name
        run_dir = out / f"{variant}-{name}"
        print(f"== {policy} on {suite_path}")
        run_suite(policy, load_suite(ROOT / suite_path), run_dir, n_rerun=1)
        parts += [
            "",
            f"## {variant}: `{policy}`",
            "",
            f"`gtm-eval --policy {policy} --suite {suite_path} --out {run_dir}`",
            "",
            (run_dir / "results.md").read_text().strip().replace("# Evaluation", "### Evaluation"),
        ]
    atomic_write_text(ROOT / "agents" / "pretrained" / "RESULTS.md", "\n".join(parts) + "\n")
    print("wrote agents/pretrained/RESULTS.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
