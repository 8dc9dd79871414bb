"""Bring the finished rows of a ``gtm-oracle`` run made elsewhere into a results folder.

    python benchmarks/oracle_import.py /work/oracle_runs/long2018 \\
        benchmarks/results/oracle_longitudinal

Copies every row (and its action sequence) of ``SRC/oracle.json`` into ``DST`` and rewrites
the stored command's ``--out`` to ``DST``, so the first line of ``DST/oracle.csv`` stays
the command that regenerates (or, resumed, completes) the data there. The rows already in
``DST`` are kept only if they were made by the same command (the same options but
``--out`` and ``--workers``); otherwise they are replaced (``--replace`` required: data of two
settings is never mixed under one command). Written atomically.

    python benchmarks/oracle_import.py /work/oracle_runs/deep2018 \
        benchmarks/results/oracle_longitudinal --replace-scenarios

replaces only the rows of the scenarios the run solved (its ``--scenarios``) and keeps
``DST``'s other rows and its command (a scenario new to ``DST`` is added to that command's
``--scenarios``); the two commands must agree but for ``--out``, ``--workers`` and
``--scenarios``, so ``DST``'s command regenerates every row. Rows of other scenarios stay as
they were made (by the code of their run).

    python benchmarks/oracle_import.py /work/oracle_runs/mixed_5_9 \
        benchmarks/results/oracle_full_warm --merge

adds a run's rows to ``DST``'s, replacing only the rows of the same starts: for a suite split
over processes or machines (``--seeds``, ``--max-starts``, ``--scenarios`` and ``--workers``
choose the starts and how many are solved at once, never how one is solved, so only they may
differ). Every row must be a start that ``DST``'s command selects (a scenario new to ``DST``
joins its ``--scenarios``), so that command still regenerates every row.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

try:  # a checkout run with PYTHONPATH=. first (the installed package may be another checkout's)
    from agents import oracle
    from agents.evaluate import load_suite
except ImportError:
    from gtm_gym_agents import oracle
    from gtm_gym_agents.evaluate import load_suite


def _same_solves(a: str, b: str, free: tuple[str, ...]) -> bool:
    """Whether two ``gtm-oracle`` commands solve alike: the same solver options and the same
    selection options but those in ``free`` (``--out`` and ``--workers``, which choose where
    and how many at once, never how a start is solved, are always free)."""
    (a_opts, a_sel), (b_opts, b_sel) = oracle.split_command(a), oracle.split_command(b)
    ignored = {"--out", "--workers", *free}
    kept = [f for f in oracle.SELECTION_OPTIONS if f not in ignored]
    return a_opts == b_opts and all(a_sel.get(f) == b_sel.get(f) for f in kept)


def _read(folder: Path) -> dict | str:
    """A folder's ``oracle.json`` (:func:`agents.oracle.read_folder`), or why it cannot be read."""
    try:
        return oracle.read_folder(folder)
    except ValueError as e:
        return str(e)


def _replace_scenarios(src: dict, dst_dir: Path) -> tuple[list[dict], dict, str] | str:
    """DST's rows with SRC's scenarios replaced by SRC's rows, and DST's command; or an error."""
    if not (dst_dir / "oracle.json").is_file():
        return f"{dst_dir} has no oracle.json to update"
    old = _read(dst_dir)
    if isinstance(old, str):
        return old
    if not _same_solves(src["command"], old["command"], ("--scenarios",)):
        return (
            f"the commands differ beyond --out, --workers and --scenarios: {src['command']!r} "
            f"and {old['command']!r}"
        )
    src_sc = oracle.split_command(src["command"])[1].get("--scenarios")
    dst_sc = oracle.split_command(old["command"])[1].get("--scenarios")
    if src_sc is None:
        return "the source command has no --scenarios (use --replace for a whole run)"
    names = src_sc.split(",")
    command = old["command"]
    outside = [n for n in names if dst_sc is not None and n not in dst_sc.split(",")]
    if outside:  # new scenarios: DST's command runs them too from now on
        command = oracle.with_scenarios(command, outside)
    got = {str(r["scenario"]) for r in src["results"]}
    if not got <= set(names):
        return f"the source has rows of scenarios {sorted(got - set(names))} it was not run on"
    rows, actions = [], {}
    for r in old["results"]:
        if str(r["scenario"]) not in names:
            actions[(str(r["scenario"]), int(r["seed"]))] = r.pop("actions")
            rows.append(r)
    for r in src["results"]:
        actions[(str(r["scenario"]), int(r["seed"]))] = r.pop("actions")
        rows.append(r)
    return rows, actions, command


def _merge(src: dict, dst_dir: Path) -> tuple[list[dict], dict, str] | str:
    """DST's rows with SRC's added (a start in both: SRC's row), and DST's command (a
    scenario new to it added to its ``--scenarios``); or an error."""
    old = _read(dst_dir)
    if isinstance(old, str):
        return old
    (src_opts, _), (dst_opts, dst_sel) = (
        oracle.split_command(src["command"]),
        oracle.split_command(old["command"]),
    )
    if src_opts != dst_opts:
        return (
            f"the commands differ beyond {', '.join(oracle.SELECTION_OPTIONS)}: "
            f"{src['command']!r} and {old['command']!r}"
        )
    if "--suite" not in dst_opts:
        return f"{dst_dir}'s command names no --suite: {old['command']!r}"
    try:
        suite = load_suite(dst_opts[dst_opts.index("--suite") + 1])
    except (OSError, ValueError) as e:
        return f"{dst_dir}'s suite: {e}"
    # DST's selection with every scenario: a scenario new to it joins its --scenarios
    chosen = set(oracle.selected_starts(suite, {**dst_sel, "--scenarios": ""}))
    names = dst_sel["--scenarios"].split(",") if dst_sel.get("--scenarios") else None
    added = []
    for r in src["results"]:
        name, seed = str(r["scenario"]), int(r["seed"])
        if (name, seed) not in chosen:
            return (
                f"{name} seed {seed} is not a start {dst_dir}'s command selects "
                f"({old['command']!r}): that command would not regenerate it"
            )
        if names is not None and name not in names and name not in added:
            added.append(name)
    command = oracle.with_scenarios(old["command"], added) if added else old["command"]
    by_key, actions = {}, {}
    for r in [*old["results"], *src["results"]]:
        key = (str(r["scenario"]), int(r["seed"]))
        actions[key] = r.pop("actions")
        by_key[key] = r
    return list(by_key.values()), actions, command


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("src", help="folder of the run (oracle.json)")
    ap.add_argument("dst", help="results folder to update")
    ap.add_argument(
        "--replace",
        action="store_true",
        help="drop DST's rows when they were made by another command",
    )
    ap.add_argument(
        "--replace-scenarios",
        action="store_true",
        help="replace only the rows of SRC's --scenarios, keep DST's others and its command",
    )
    ap.add_argument(
        "--merge",
        action="store_true",
        help="add SRC's rows to DST's (a start in both: SRC's row); the commands may differ "
        "only in --out, --scenarios, --max-starts, --seeds and --workers",
    )
    args = ap.parse_args(argv)
    if sum((args.replace, args.replace_scenarios, args.merge)) > 1:
        print(
            "oracle_import: --replace, --replace-scenarios and --merge exclude each other",
            file=sys.stderr,
        )
        return 2
    src = _read(Path(args.src))
    if isinstance(src, str):
        print(f"oracle_import: {src}", file=sys.stderr)
        return 2
    dst_dir = Path(args.dst)
    if args.merge or args.replace_scenarios:
        got = _merge(src, dst_dir) if args.merge else _replace_scenarios(src, dst_dir)
        if isinstance(got, str):
            print(f"oracle_import: {got}", file=sys.stderr)
            return 2
        rows, actions, command = got
        oracle._write_results(dst_dir, rows, actions, command)
        what = "merged" if args.merge else "replace their scenarios' rows"
        print(
            f"{len(src['results'])} rows from {args.src} {what}; {len(rows)} rows in "
            f"{dst_dir}; command: {command}"
        )
        print(oracle.coverage_summary(rows))
        return 0
    src_args = shlex.split(src["command"])
    if "--out" not in src_args[:-1]:
        print("oracle_import: the source command has no --out", file=sys.stderr)
        return 2
    src_args[src_args.index("--out") + 1] = str(args.dst)
    command = " ".join(shlex.quote(a) for a in src_args)
    rows, actions = [], {}
    if (dst_dir / "oracle.json").is_file():
        old = _read(dst_dir)
        if isinstance(old, str):
            print(f"oracle_import: {old}", file=sys.stderr)
            return 2
        if _same_solves(old["command"], src["command"], ()):
            for r in old["results"]:
                actions[(str(r["scenario"]), int(r["seed"]))] = r.pop("actions")
                rows.append(r)
        elif not args.replace:
            print(
                f"oracle_import: {dst_dir} holds rows of another command "
                f"({old['command']!r}); use --replace",
                file=sys.stderr,
            )
            return 2
    by_key = {(str(r["scenario"]), int(r["seed"])): r for r in rows}
    for r in src["results"]:
        key = (str(r["scenario"]), int(r["seed"]))
        actions[key] = r.pop("actions")
        by_key[key] = r
    dst_dir.mkdir(parents=True, exist_ok=True)
    oracle._write_results(dst_dir, list(by_key.values()), actions, command)
    print(
        f"{len(src['results'])} rows from {args.src}; {len(by_key)} rows in {dst_dir}; "
        f"command: {command}"
    )
    print(oracle.coverage_summary(list(by_key.values())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
