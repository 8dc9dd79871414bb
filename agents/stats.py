"""Error bars for evaluation results, numpy only.

* :func:`wilson_interval`: the Wilson score interval of a success rate (good coverage at
  the small counts and the rates near 0 or 1 that benchmarks produce).
* :func:`bootstrap_ci`: a seeded percentile bootstrap of a statistic (mean altitude loss).
* :func:`iqm` and :func:`aggregate_runs`: rliable-style aggregates over training seeds
  (Agarwal et al. 2021): the interquartile mean over runs x tasks with a stratified bootstrap
  over runs.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

Z95 = 1.959963984540054  # two-sided 95 % normal quantile


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion; (0, 1) for ``n == 0``."""
    if n < 0 or not 0 <= successes <= n:
        raise ValueError(f"need 0 <= successes <= n, got {successes} of {n}")
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    z2 = z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def episodes_for_half_width(half_width: float, z: float = Z95) -> int:
    """Episodes so that a success rate's 95 % interval is at most +-half_width at any rate
    (the worst case p = 0.5 of the normal approximation, which Wilson does not exceed)."""
    return math.ceil(z * z * 0.25 / (half_width * half_width))


def bootstrap_ci(
    x: Sequence[float],
    stat: Callable[[np.ndarray], float] = np.mean,
    n_boot: int = 2000,
    seed: int = 0,
    level: float = 0.95,
) -> tuple[float, float] | None:
    """Percentile bootstrap interval of ``stat`` over the finite values of ``x`` (seeded,
    so the same data give the same interval); None for no finite value."""
    a = np.asarray(x, dtype=float)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return None
    if a.size == 1:
        return float(a[0]), float(a[0])
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, a.size, size=(n_boot, a.size))
    boots = np.apply_along_axis(stat, 1, a[idx]) if stat is not np.mean else a[idx].mean(1)
    lo, hi = np.quantile(boots, [(1 - level) / 2, (1 + level) / 2])
    return float(lo), float(hi)


def iqm(x: np.ndarray) -> float:
    """Interquartile mean: the mean after cutting ``int(n / 4)`` values at each end of the
    sorted values (``scipy.stats.trim_mean(x, 0.25)``, which rliable uses)."""
    a = np.sort(np.asarray(x, dtype=float).ravel())
    if a.size == 0:
        return float("nan")
    cut = int(0.25 * a.size)
    return float(a[cut : a.size - cut].mean())


def aggregate_runs(scores: np.ndarray, n_boot: int = 2000, seed: int = 0) -> dict:
    """rliable-style aggregates of a (runs, tasks) score matrix with 95 % stratified
    bootstrap intervals (runs resampled with replacement within each task).

    Returns ``{"mean": (point, lo, hi), "median": ..., "iqm": ...}`` (over all scores).
    """
    s = np.asarray(scores, dtype=float)
    if s.ndim == 1:
        s = s[:, None]
    n_runs, n_tasks = s.shape
    rng = np.random.default_rng(seed)
    stats = {"mean": np.mean, "median": np.median, "iqm": iqm}
    boots = {k: np.empty(n_boot) for k in stats}
    for b in range(n_boot):
        idx = rng.integers(0, n_runs, size=(n_runs, n_tasks))
        sample = np.take_along_axis(s, idx, axis=0)
        for k, f in stats.items():
            boots[k][b] = f(sample)
    out = {}
    for k, f in stats.items():
        lo, hi = np.quantile(boots[k], [0.025, 0.975])
        out[k] = (float(f(s)), float(lo), float(hi))
    return out
