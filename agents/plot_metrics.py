"""Plot a training run's evaluation curve (metrics.csv) as a PNG.

    python -m agents.plot_metrics runs/<run>/metrics.csv learning_curve.png [--title TEXT]

Two panels against timesteps: validation success rate and mean episode reward; a
dashed line marks the first best validation point (the run's best_model.zip).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from .evaluate import atomic_write
from .train import read_metrics


def plot_metrics(csv_path: str | Path, png_path: str | Path, title: str | None = None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = read_metrics(Path(csv_path))
    if not rows:
        raise ValueError(f"{csv_path}: no rows")
    t = [int(r["timesteps"]) / 1e6 for r in rows]
    succ = [100.0 * float(r["success_rate"]) for r in rows]
    rew = [float(r["mean_reward"]) for r in rows]
    fig, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    axes[0].plot(t, succ, "o-", ms=3)
    axes[0].set_ylabel("validation success (%)")
    axes[0].set_ylim(-2, 102)
    axes[1].plot(t, rew, "o-", ms=3, color="C1")
    axes[1].set_ylabel("mean episode reward")
    axes[1].set_xlabel("timesteps (millions)")
    best = succ.index(max(succ))  # the first maximum: the run's best_model.zip
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.axvline(t[best], ls="--", lw=1, color="gray")
    axes[0].annotate("best_model", (t[best], 5), fontsize=8, color="gray")
    wall = rows[-1].get("wall_s")
    axes[0].set_title(title or f"{Path(csv_path).parent.name} (wall {wall} s)", fontsize=9)
    fig.tight_layout()
    atomic_write(png_path, lambda f: fig.savefig(f, format="png", dpi=100), "wb")
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="plot_metrics", description=__doc__.splitlines()[0])
    ap.add_argument("metrics", help="metrics.csv of a run")
    ap.add_argument("png", help="output PNG")
    ap.add_argument("--title", default=None)
    args = ap.parse_args(argv)
    if not Path(args.metrics).is_file():
        print(f"plot_metrics: error: no such file: {args.metrics}", file=sys.stderr)
        return 2
    try:
        plot_metrics(args.metrics, args.png, args.title)
    except KeyError as e:
        print(f"plot_metrics: error: {args.metrics} has no {e} column", file=sys.stderr)
        return 2
    except (OSError, ValueError) as e:
        print(f"plot_metrics: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
