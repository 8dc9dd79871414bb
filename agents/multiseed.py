"""Multi-seed training and rliable-style aggregates (numpy only).

    gtm-train --config configs/longitudinal_ppo.yaml --seeds 0 1 2 3 4 [--jobs 2]
    python -m agents.multiseed runs/longitudinal_ppo-seeds-20260101-120000   # re-aggregate

Each seed trains in its own local process (``gtm-train --set seed=S``; ``--jobs`` at a time)
into ``<out>/<name>-seeds-<time>/seed_<S>/``. The group directory then gets
``aggregate.json``, ``aggregate.md`` and ``learning_curve_seeds.png``: at every validation
point the mean and the interquartile mean (IQM) of the runs' validation success with 95 %
bootstrap intervals (over runs), and for the final validation point the mean, median and IQM
of success and of mean altitude loss with stratified bootstrap intervals
(:func:`agents.stats.aggregate_runs`, as rliable computes them).

What is reproducible where: one seed on one machine is bit-identical run to run (same
package versions, ``NUMBA_NUM_THREADS=1``); across machines only statistically, which is what
these intervals are for: compare a re-run's seeds against them, not one run against one run.
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .evaluate import atomic_write, atomic_write_text
from .stats import aggregate_runs, bootstrap_ci, iqm


def run_seeds(
    config: str,
    seeds: Sequence[int],
    out: str | Path,
    jobs: int = 1,
    extra: Sequence[str] = (),
    name: str | None = None,
) -> Path:
    """Train every seed in a subprocess (``jobs`` at a time); returns the group directory."""
    stem = name or Path(config).stem
    group = Path(out) / f"{stem}-seeds-{time.strftime('%Y%m%d-%H%M%S')}"
    group.mkdir(parents=True, exist_ok=False)
    pending = list(seeds)
    running: list[tuple[int, subprocess.Popen]] = []
    failed = []
    while pending or running:
        while pending and len(running) < max(1, jobs):
            s = pending.pop(0)
            cmd = [sys.executable, "-m", f"{__package__}.train", "--config", config, *extra]
            cmd += ["--set", f"seed={s}", "--set", f"name=seed_{s}", "--out", str(group)]
            with open(group / f"seed_{s}.log", "w") as log:  # the child keeps its own handle
                running.append((s, subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)))
        time.sleep(0.5)
        for item in list(running):
            s, p = item
            if p.poll() is not None:
                running.remove(item)
                if p.returncode != 0:
                    failed.append(s)
    if failed:
        raise RuntimeError(f"seeds {failed} failed: see {group}/seed_<S>.log")
    # gtm-train names each run dir <name>-<time>: give them the stable seed_<S> names
    for d in sorted(group.glob("seed_*-*")):
        if d.is_dir():
            d.rename(group / d.name.split("-")[0])
    return group


def _rows(run: Path) -> list[dict]:
    """A run's metrics.csv rows (the format of agents.train.write_metrics)."""
    with open(run / "metrics.csv", newline="") as f:
        return list(csv.DictReader(f))


def aggregate(group: str | Path, n_boot: int = 2000, seed: int = 0) -> dict:
    """Aggregate the ``seed_*/metrics.csv`` of a group directory (see the module doc)."""
    group = Path(group)
    runs = sorted(d for d in group.iterdir() if d.is_dir() and (d / "metrics.csv").is_file())
    if not runs:
        raise ValueError(f"{group}: no seed_*/metrics.csv")
    curves = {r.name: _rows(r) for r in runs}
    # validation points every run reached (a final row at the same step counts once)
    common = sorted(set.intersection(*({int(x["timesteps"]) for x in c} for c in curves.values())))
    if not common:
        raise ValueError(f"{group}: the runs share no validation point")

    def at(rows, t, key):
        vals = [
            float(x[key]) for x in rows if int(x["timesteps"]) == t and x[key] not in ("", None)
        ]
        return vals[-1] if vals else float("nan")

    curve = []
    for t in common:
        succ = np.array([at(c, t, "success_rate") for c in curves.values()])
        lo_m, hi_m = bootstrap_ci(succ, seed=seed, n_boot=n_boot) or (np.nan, np.nan)
        lo_i, hi_i = bootstrap_ci(succ, stat=iqm, seed=seed, n_boot=n_boot) or (np.nan, np.nan)
        curve.append(
            {
                "timesteps": t,
                "success_mean": float(np.nanmean(succ)),
                "success_mean_ci95": [lo_m, hi_m],
                "success_iqm": iqm(succ[np.isfinite(succ)]),
                "success_iqm_ci95": [lo_i, hi_i],
            }
        )
    final_t = common[-1]
    final_succ = np.array([[at(c, final_t, "success_rate")] for c in curves.values()])
    final_loss = np.array([[at(c, final_t, "mean_altitude_loss")] for c in curves.values()])
    out = {
        "runs": [r.name for r in runs],
        "final_timesteps": final_t,
        "final_success": {k: list(v) for k, v in aggregate_runs(final_succ, n_boot, seed).items()},
        "final_altitude_loss_m": {
            k: list(v) for k, v in aggregate_runs(final_loss, n_boot, seed).items()
        },
        "per_run_final_success": dict(
            zip([r.name for r in runs], final_succ[:, 0].tolist(), strict=True)
        ),
        "curve": curve,
    }
    atomic_write_text(group / "aggregate.json", json.dumps(out, indent=1))
    atomic_write_text(group / "aggregate.md", markdown(out))
    plot(out, group / "learning_curve_seeds.png")
    return out


def markdown(agg: dict) -> str:
    def row(name, d, scale, unit):
        return "\n".join(
            f"| {name} | {k} | {v[0] * scale:.1f}{unit} "
            f"| [{v[1] * scale:.1f}, {v[2] * scale:.1f}] |"
            for k, v in d.items()
        )

    return (
        f"# {len(agg['runs'])} seeds at {agg['final_timesteps']} steps\n\n"
        "Point estimate and 95 % stratified bootstrap interval over the runs (rliable-style).\n\n"
        "| metric | aggregate | value | 95 % CI |\n|---|---|---:|---|\n"
        + row("validation success", agg["final_success"], 100.0, " %")
        + "\n"
        + row("mean altitude loss", agg["final_altitude_loss_m"], 1.0, " m")
        + "\n"
    )


def plot(agg: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.array([c["timesteps"] for c in agg["curve"]]) / 1e6
    fig, ax = plt.subplots(figsize=(7, 4))
    for key, label in (("success_mean", "mean"), ("success_iqm", "IQM")):
        y = 100 * np.array([c[key] for c in agg["curve"]])
        ci = 100 * np.array([c[key + "_ci95"] for c in agg["curve"]], dtype=float)
        ax.plot(t, y, "o-", ms=3, label=f"{label} over {len(agg['runs'])} seeds")
        ax.fill_between(t, ci[:, 0], ci[:, 1], alpha=0.25)
    ax.set_xlabel("timesteps (millions)")
    ax.set_ylabel("validation success (%)")
    ax.set_ylim(-2, 102)
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title("validation success, 95 % bootstrap bands over seeds")
    fig.tight_layout()
    atomic_write(path, lambda f: fig.savefig(f, format="png", dpi=100), "wb")
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m agents.multiseed",
        description="Re-aggregate a multi-seed group: aggregate.json, aggregate.md and the "
        "seeds' learning curve, from its seed_*/metrics.csv.",
    )
    ap.add_argument("group", help="group directory (gtm-train --seeds ... made it)")
    args = ap.parse_args(argv)
    if not Path(args.group).is_dir():
        print(f"multiseed: {args.group} is not a directory", file=sys.stderr)
        return 2
    try:
        agg = aggregate(args.group)
    except KeyError as e:
        print(
            f"multiseed: {args.group}: a seed's metrics.csv has no {e} column "
            "(not written by gtm-train)",
            file=sys.stderr,
        )
        return 2
    except (OSError, ValueError) as e:
        print(f"multiseed: {e}", file=sys.stderr)
        return 2
    print(markdown(agg))
    return 0


if __name__ == "__main__":
    sys.exit(main())
