"""Evaluate the pretrained policies and the baseline on the frozen suites of both fits.

Run: ``python -m agents.make_results [--out runs/results]``. Each (policy, suite) pair is one
``gtm-eval`` run (results.json, results.md, plots, rerun recordings in
``OUT/<suite>-<policy>/``). Every policy flies both fits: its own, and the other one (the cross
terms). ``agents/pretrained/RESULTS.md`` gets the side-by-side summary and every run's
``results.md`` verbatim, with the commands; the README's results block (between its
``results:begin`` / ``results:end`` markers) gets the summary table.
"""

from __future__ import annotations

import argparse
import functools
import importlib.util
import json
import subprocess
from pathlib import Path

from .evaluate import (
    atomic_write_text,
    load_suite,
    policy_fingerprint,
    run_suite,
    with_policy_observation,
)

ROOT = Path(__file__).resolve().parents[1]
FITS = ("cunis2018", "cunis2019")
# variant -> (suite per fit, policies: label -> path)
VARIANTS = {
    "longitudinal": (
        {"cunis2018": "longitudinal", "cunis2019": "longitudinal_cunis2019"},
        {
            "policy 2018": "agents/pretrained/longitudinal",
            "policy 2019": "agents/pretrained/longitudinal_cunis2019",
            "baseline": "baseline",
        },
    ),
    "6-DoF": (
        {"cunis2018": "full", "cunis2019": "full_cunis2019"},
        {
            "policy 2018": "agents/pretrained/full",
            "policy 2019": "agents/pretrained/full_cunis2019",
            "baseline": "baseline",
        },
    ),
}
# Robustness (issue 13): the mixed scenario of the nominal and the perturbed 6-DoF suites of each
# fit, flown by the nominal-trained policies, the robust one and the baseline.
ROBUST_SUITES = {
    ("nominal", "cunis2018"): "full",
    ("nominal", "cunis2019"): "full_cunis2019",
    ("perturbed", "cunis2018"): "full_robust",
    ("perturbed", "cunis2019"): "full_cunis2019_robust",
}
ROBUST_POLICIES = {
    "policy 2018": "agents/pretrained/full",
    "policy 2019": "agents/pretrained/full_cunis2019",
    "robust policy": "agents/pretrained/full_robust",
    "baseline": "baseline",
}
# The oracle's data per (variant, fit), as gtm-oracle writes it (issue 15), and its suite;
# several folders: each later one's scenarios replace the earlier ones' (oracle_rows)
ORACLE_DATA: dict[tuple[str, str], tuple[str | tuple[str, ...], str]] = {
    ("longitudinal", "cunis2018"): (
        "benchmarks/results/oracle_longitudinal/oracle.csv",
        "configs/benchmarks/longitudinal.yaml",
    ),
    ("longitudinal", "cunis2019"): (
        "benchmarks/results/oracle_longitudinal_cunis2019/oracle.csv",
        "configs/benchmarks/longitudinal_cunis2019.yaml",
    ),
    # partial: the first seeds of each scenario (the 6-DoF solves take minutes each)
    ("6-DoF", "cunis2019"): (
        (
            "benchmarks/results/oracle_full_cunis2019/oracle.csv",
            # nose_low and spiral with elastic load-factor limits (--elastic-nz 100)
            "benchmarks/results/oracle_full_cunis2019_elastic/oracle.csv",
            # stall and high_bank, the two scenarios furthest from the goal: seeds 0-19 (the
            # first ten are oracle_full_cunis2019's rows, solved with the same settings)
            "benchmarks/results/oracle_full_cunis2019_20/oracle.csv",
            # the same two to seed 29 (seeds 0-19 are the _20 rows, copied: same settings)
            "benchmarks/results/oracle_full_cunis2019_30/oracle.csv",
        ),
        "configs/benchmarks/full_cunis2019.yaml",
    ),
    # partial, and mostly upper bounds: on the 2018 fit IPOPT converges on few 6-DoF starts
    ("6-DoF", "cunis2018"): (
        (
            # the first seeds of stall, high_bank and deep_stall (and seeds 0-1 of the rest)
            "benchmarks/results/oracle_full_warm/oracle.csv",
            # nose_low, spiral and nose_high seeds 0-1 again with elastic load-factor limits
            "benchmarks/results/oracle_full_warm_elastic/oracle.csv",
        ),
        "configs/benchmarks/full.yaml",
    ),
}


def oracle_paths(csv_paths: str | tuple[str, ...]) -> list[str]:
    """The files of an :data:`ORACLE_DATA` entry that exist, in order."""
    paths = (csv_paths,) if isinstance(csv_paths, str) else tuple(csv_paths)
    return [p for p in paths if (ROOT / p).is_file()]


def oracle_rows(csv_paths: str | tuple[str, ...]) -> list[dict]:
    """The oracle rows of one (variant, fit): of each file in turn, the rows of the scenarios
    it holds replacing those of the files before it (missing files are skipped)."""
    from .oracle import read_results

    rows: list[dict] = []
    for path in oracle_paths(csv_paths):
        new = read_results(ROOT / path)
        scenarios = {r["scenario"] for r in new}
        rows = [r for r in rows if r["scenario"] not in scenarios] + new
    return rows


README_BEGIN = "<!-- results:begin (python -m agents.make_results) -->"
README_END = "<!-- results:end -->"


def _cell(s: dict) -> str:
    loss = s.get("altitude_loss_mean_m")
    return f"{s['success_rate']:.0%} / {'-' if loss is None else f'{loss:.1f}'}"


def own_policy(fit: str) -> str:
    """The label of the policy trained on ``fit``."""
    return "policy 2018" if fit == "cunis2018" else "policy 2019"


def paired(policy: dict, baseline: dict, scenario: str) -> tuple[float, float, int]:
    """Mean altitude loss of policy and baseline over the seeds both recover, and their count."""
    base = {e["seed"]: e for e in baseline["episodes"][scenario]}
    pairs = [
        (e["altitude_loss_m"], base[e["seed"]]["altitude_loss_m"])
        for e in policy["episodes"][scenario]
        if e["recovered"] and e["seed"] in base and base[e["seed"]]["recovered"]
    ]
    if not pairs:
        return float("nan"), float("nan"), 0
    a = [p for p, _ in pairs]
    b = [q for _, q in pairs]
    return sum(a) / len(a), sum(b) / len(b), len(pairs)


def goal_table(reports: dict) -> list[str]:
    """Each policy against the baseline on its own fit (the issue's goals)."""
    lines = [
        "Each policy against the baseline on its own fit: success, and mean altitude loss (m) "
        "over the upsets both recover.",
        "",
        "| variant | fit | scenario | policy success | baseline success | both recover "
        "| policy alt loss | baseline alt loss |",
        "|---|---|---|---:|---:|---:|---:|---:|",
    ]
    for variant in VARIANTS:
        for fit in FITS:
            own = own_policy(fit)
            pol, base = reports[(variant, fit, own)], reports[(variant, fit, "baseline")]
            for sc in pol["summary"]:
                a, b, n = paired(pol, base, sc)
                lines.append(
                    f"| {variant} | {fit} | {sc} | {pol['summary'][sc]['success_rate']:.0%} "
                    f"| {base['summary'][sc]['success_rate']:.0%} | {n} | {a:.1f} | {b:.1f} |"
                )
    return lines


def summary_tables(reports: dict) -> list[str]:
    """Markdown: success / mean altitude loss per variant, scenario, fit and policy."""
    lines = [
        "Success rate / mean altitude loss (m), 50 seeded upsets per scenario; the policies "
        "trained on one fit are also flown on the other (cross terms, in italics).",
        "",
        "| variant | scenario | fit flown | " + " | ".join(VARIANTS["6-DoF"][1]) + " |",
        "|---|---|---|---:|---:|---:|",
    ]
    for variant, (_, policies) in VARIANTS.items():
        scenarios = list(reports[(variant, FITS[0], "baseline")]["summary"])
        for sc in scenarios:
            for fit in FITS:
                cells = []
                for label in policies:
                    s = reports[(variant, fit, label)]["summary"][sc]
                    cross = label != "baseline" and not label.endswith(fit[-4:])
                    cells.append(f"*{_cell(s)}*" if cross else _cell(s))
                lines.append(f"| {variant} | {sc} | {fit} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "Elevator smoothness on each policy's own fit (mean |elevator rate| in deg/s / elevator "
        "reversals per second; `agents.evaluate.ElevatorActivity`):",
        "",
        "| variant | scenario | fit | baseline | policy |",
        "|---|---|---|---:|---:|",
    ]
    for variant in VARIANTS:
        scenarios = list(reports[(variant, FITS[0], "baseline")]["summary"])
        for fit in FITS:
            own = own_policy(fit)
            for sc in scenarios:
                row = []
                for label in ("baseline", own):
                    s = reports[(variant, fit, label)]["summary"][sc]
                    rate, rev = s.get("elevator_rate_mean_dps"), s.get("elevator_reversals_per_s")
                    row.append("-" if rate is None else f"{rate:.1f} / {rev:.2f}")
                lines.append(f"| {variant} | {sc} | {fit} | " + " | ".join(row) + " |")
    return lines


def robust_table(out: Path, reports: dict, reuse: bool = False) -> tuple[list[str], list[str]]:
    """Mixed-scenario success / altitude loss, nominal and perturbed, per fit and policy."""
    cells, sections = {}, []
    for (cond, fit), suite_name in ROBUST_SUITES.items():
        suite_path = f"configs/benchmarks/{suite_name}.yaml"
        for label, policy in ROBUST_POLICIES.items():
            key = ("6-DoF", fit, label)
            if cond == "nominal" and key in reports:
                cells[(cond, fit, label)] = reports[key]["summary"]["mixed"]
                continue
            suite = load_suite(ROOT / suite_path)
            suite["scenarios"] = {"mixed": suite["scenarios"]["mixed"]}
            run_dir = out / f"{suite_name}-mixed-{Path(policy).name}"
            rep = load_cached(run_dir, suite, policy) if reuse else None
            if rep is None or not (run_dir / "results.md").is_file():
                print(f"== {policy} on {suite_path} (mixed)")
                rep = evaluate_into(policy, suite, run_dir, plots=False, n_rerun=0)
            cells[(cond, fit, label)] = rep["summary"]["mixed"]
            sections += [
                "",
                f"## robustness, {cond} {fit}: {label} (`{policy}`)",
                "",
                f"`gtm-eval --policy {policy} --suite {suite_path} --out {run_dir}` (mixed only)",
                "",
                (run_dir / "results.md").read_text().strip().replace("# Eval", "### Eval"),
            ]
    lines = [
        "Robustness: the 6-DoF `mixed` scenario (50 upsets), nominal and perturbed (moderate "
        "Dryden turbulence, strong parameter randomisation, moderate sensor noise: "
        "`configs/benchmarks/full_robust*.yaml`); success / mean altitude loss (m).",
        "",
        "| fit | condition | " + " | ".join(ROBUST_POLICIES) + " |",
        "|---|---|" + "---:|" * len(ROBUST_POLICIES),
    ]
    for fit in FITS:
        for cond in ("nominal", "perturbed"):
            row = [_cell(cells[(cond, fit, label)]) for label in ROBUST_POLICIES]
            lines.append(f"| {fit} | {cond} | " + " | ".join(row) + " |")
    return lines, sections


#: Beside a cached report: the trajectory fingerprints of the code that made it.
FINGERPRINT_FILE = "trajectory_fingerprint.txt"


@functools.cache
def trajectory_fingerprints() -> str | None:
    """The nominal and perturbed trajectory fingerprints of this checkout
    (``benchmarks/trajectory_hash.py``, a few seconds), or None without that script: equal
    fingerprints mean the envs give the same numbers, so a cached report still holds."""
    script = ROOT / "benchmarks" / "trajectory_hash.py"
    if not script.is_file():
        return None
    spec = importlib.util.spec_from_file_location("_gtm_trajectory_hash", script)
    if spec is None or spec.loader is None:
        return None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return f"{mod.fingerprint()} {mod.perturbed_fingerprint()}"


def evaluate_into(policy: str, suite: dict, run_dir: Path, **kwargs) -> dict:
    """:func:`run_suite` into ``run_dir``, stamped with the code's trajectory fingerprints
    (:data:`FINGERPRINT_FILE`) for :func:`load_cached`."""
    rep = run_suite(policy, suite, run_dir, **kwargs)
    code = trajectory_fingerprints()
    if code is not None:
        atomic_write_text(run_dir / FINGERPRINT_FILE, code + "\n")
    return rep


def load_cached(run_dir: Path, suite: dict, policy: str) -> dict | None:
    """A ``gtm-eval`` report in ``run_dir`` if it is of this suite (same env, env kwargs,
    scenarios and seeds), of this policy's current files (``policy_sha256``) and of code
    with the same trajectory fingerprints (:func:`trajectory_fingerprints`), else None: a
    cache that cannot be a stale other suite's, an older policy's or older numbers'."""
    path = run_dir / "results.json"
    if not path.is_file():
        return None
    code = trajectory_fingerprints()
    stamp = run_dir / FINGERPRINT_FILE
    if code is None or not stamp.is_file() or stamp.read_text(encoding="utf-8").strip() != code:
        return None
    try:
        rep = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    fingerprint = policy_fingerprint(policy if policy == "baseline" else ROOT / policy)
    if fingerprint is None or rep.get("policy_sha256") != fingerprint:
        return None
    flown = with_policy_observation(
        policy if policy == "baseline" else ROOT / policy, suite.get("env_kwargs")
    )
    if rep.get("env_id") != suite["env_id"] or dict(rep.get("env_kwargs") or {}) != flown:
        return None
    eps = rep.get("episodes") or {}
    for name, seeds in suite["scenarios"].items():
        if [int(e["seed"]) for e in eps.get(name, [])] != [int(sd) for sd in seeds]:
            return None
    if set(eps) != set(suite["scenarios"]):
        return None
    return rep


def oracle_table(reports: dict) -> list[str]:
    """The oracle columns (issue 15) per scenario for the own policy and the baseline, from the
    committed oracle data, with how many of the suite's starts that data covers."""
    from .oracle import _by_guess, compare, losses_cell, ratio_cell, success_cell

    lines: list[str] = []
    for (variant, fit), (csv_path, suite_path) in ORACLE_DATA.items():
        rows = oracle_rows(csv_path)
        present = oracle_paths(csv_path)
        sources = " + ".join(f"`{c}`" for c in present)
        if len(present) > 1:
            sources += ", a later file's scenarios replacing the earlier's"
        suite = load_suite(ROOT / suite_path)
        own = own_policy(fit)
        if (variant, fit, own) not in reports or not rows:
            continue
        solved = {(r["scenario"], int(r["seed"])) for r in rows if r.get("status") != "error"}
        rows = [r for r in rows if (r["scenario"], int(r["seed"])) in solved]
        n_all = sum(len(v) for v in suite["scenarios"].values())
        n_solved = sum(
            (sc, int(sd)) in solved for sc, seeds in suite["scenarios"].items() for sd in seeds
        )
        cols = {
            label: compare(rows, reports[(variant, fit, label)]["episodes"])
            for label in (own, "baseline")
        }
        partial = "" if n_solved == n_all else " (partial: not the suite's figures)"
        lines += [
            f"Recovery oracle, {variant} on {fit} ({sources}; `gtm-oracle`): {n_solved} of "
            f"{n_all} starts of `{suite_path}` solved{partial}. Oracle success over the starts "
            "solved; policy success on the starts the oracle recovers; mean ratio of the "
            "policy's altitude loss to the oracle's over the starts both recover (each loss "
            "floored at 1 m: two flights that both lose less count 1), and the two mean "
            "losses over those starts. 95 % intervals in "
            "brackets: Wilson for success, a seeded bootstrap over the starts for the ratio "
            "(with 10-20 starts they are wide: read them before a difference between two "
            'policies). "k a guess\'s flight": recoveries where IPOPT found nothing '
            "better than a controller's own flight (an upper bound, not an optimum; the "
            "policy's ratio over its own flight is 1).",
            "",
            f"| scenario | starts solved | oracle success | {own} success on oracle-recovered "
            f"| {own} / oracle loss | mean loss, {own} / oracle (m) "
            "| baseline success on oracle-recovered | baseline / oracle loss |",
            "|---|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for sc, seeds in suite["scenarios"].items():
            c = cols[own].get(sc)
            if c is None:
                lines.append(f"| {sc} | 0 of {len(seeds)} | - | - | - | - | - | - |")
                continue
            b = cols["baseline"][sc]
            cells = [success_cell(c), ratio_cell(c), losses_cell(c), success_cell(b), ratio_cell(b)]
            lines.append(
                f"| {sc} | {c['starts']} of {len(seeds)} | {c['oracle_success']:.0%} "
                f"({c['oracle_recovered']}{_by_guess(c)}) | " + " | ".join(cells) + " |"
            )
        lines.append("")
    return lines


def update_readme(table: list[str]) -> None:
    path = ROOT / "README.md"
    text = path.read_text(encoding="utf-8")
    if README_BEGIN not in text or README_END not in text:
        print("README.md has no results markers; not updated")
        return
    head, rest = text.split(README_BEGIN, 1)
    _, tail = rest.split(README_END, 1)
    atomic_write_text(
        path, head + README_BEGIN + "\n" + "\n".join(table) + "\n" + README_END + tail
    )
    print("updated the results block of README.md")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="runs/results")
    ap.add_argument("--no-readme", action="store_true", help="leave README.md as it is")
    ap.add_argument("--no-plots", action="store_true", help="skip trajectory plots and maps")
    ap.add_argument(
        "--reuse",
        action="store_true",
        help="use a run's results.json in OUT when it is of the same suite "
        "instead of evaluating again",
    )
    ap.add_argument(
        "--oracle-table",
        action="store_true",
        help="only print the oracle columns (issue 15) of the suites with oracle "
        "data, evaluating (with --reuse: reading) just those",
    )
    args = ap.parse_args(argv)
    out = Path(args.out)
    if args.oracle_table:
        reports = {}
        for variant, fit in ORACLE_DATA:
            suites, policies = VARIANTS[variant]
            suite_path = f"configs/benchmarks/{suites[fit]}.yaml"
            suite = load_suite(ROOT / suite_path)
            for label in (own_policy(fit), "baseline"):
                run_dir = out / f"{suites[fit]}-{Path(policies[label]).name}"
                rep = load_cached(run_dir, suite, policies[label]) if args.reuse else None
                if rep is None:
                    print(f"== {policies[label]} on {suite_path}")
                    rep = evaluate_into(policies[label], suite, run_dir, plots=False)
                reports[(variant, fit, label)] = rep
        print("\n".join(oracle_table(reports)))
        return 0
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
    ).stdout.strip()
    reports, sections = {}, []
    for variant, (suites, policies) in VARIANTS.items():
        for fit in FITS:
            suite_path = f"configs/benchmarks/{suites[fit]}.yaml"
            for label, policy in policies.items():
                run_dir = out / f"{suites[fit]}-{Path(policy).name}"
                suite = load_suite(ROOT / suite_path)
                cached = load_cached(run_dir, suite, policy) if args.reuse else None
                if cached is not None and (run_dir / "results.md").is_file():
                    print(f"== {policy} on {suite_path}: reusing {run_dir / 'results.json'}")
                    reports[(variant, fit, label)] = cached
                else:
                    print(f"== {policy} on {suite_path}")
                    reports[(variant, fit, label)] = evaluate_into(
                        policy, suite, run_dir, plots=not args.no_plots, n_rerun=1
                    )
                sections += [
                    "",
                    f"## {variant} on {fit}: {label} (`{policy}`)",
                    "",
                    f"`gtm-eval --policy {policy} --suite {suite_path} --out {run_dir}`",
                    "",
                    (run_dir / "results.md").read_text().strip().replace("# Eval", "### Eval"),
                ]
    table = summary_tables(reports)
    goals = goal_table(reports)
    robust, robust_sections = robust_table(out, reports, args.reuse)
    oracle = oracle_table(reports)
    parts = [
        "# Pretrained policies: benchmark results on both fits",
        "",
        f"Made by `python -m agents.make_results` (commit `{commit or 'unknown'}`): every policy "
        "and the classical baseline (`agents/baseline.py`) on the frozen suites "
        "`configs/benchmarks/*.yaml` (50 seeded upsets per scenario; the `_cunis2019` suites "
        "use the same seeds on the corrected fit).",
        "",
        "## Summary",
        "",
        *table,
        "",
        *goals,
        "",
        *robust,
        "",
        *oracle,
        *sections,
        *robust_sections,
    ]
    atomic_write_text(ROOT / "agents" / "pretrained" / "RESULTS.md", "\n".join(parts) + "\n")
    print("wrote agents/pretrained/RESULTS.md")
    if not args.no_readme:
        update_readme([*table, "", *robust])
    print("\n".join(table))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
