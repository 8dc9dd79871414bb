"""The Dryden turbulence step alone: nanoseconds of CPU time per ``turbulence_advance`` call.

Run: ``.venv/bin/python benchmarks/turbulence.py [--calls 2000000] [--repeats 3]``.
Times :func:`gtm_gym.dynamics.atmosphere.turbulence_series` (one call per sample, six normals
each) for three sets of scale lengths: all equal (the medium/high-altitude forms, above
2000 ft), two equal, all different (low altitude), and the standard normal alone. Best of
``--repeats``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from numba import njit

from gtm_gym.dynamics import atmosphere as atm

T = atm.T
SPAN_M = 1.6


@njit(cache=True)
def _normals(t, n):
    s = 0.0
    for _ in range(n):
        s += atm.normal(t, T.KEY, T.CTR)
    return s


def _state(lengths: tuple[float, float, float]) -> np.ndarray:
    t = np.zeros(int(T.N))
    t[T.KEY] = 12345.0
    t[T.SU], t[T.SV], t[T.SW] = 1.5, 1.5, 1.0
    t[T.LU], t[T.LV], t[T.LW] = lengths
    t[T.SP] = atm.sigma_p(1.0, lengths[2], SPAN_M)
    atm.turbulence_start(t, SPAN_M)
    return t


def _best_cpu_s(run, repeats: int) -> float:
    """The least CPU time (s) of ``repeats`` calls of ``run()``."""
    best = np.inf
    for _ in range(repeats):
        c = time.process_time()
        run()
        best = min(best, time.process_time() - c)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=2_000_000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    n = args.calls
    print("| scale lengths L_u, L_v, L_w (m) | ns per call (CPU) |")
    print("|---|---:|")
    for lengths in ((533.4, 533.4, 533.4), (500.0, 500.0, 300.0), (200.0, 150.0, 60.0)):
        t = _state(lengths)
        atm.turbulence_series(t, 2.0, 10, SPAN_M)  # compile / load
        best = _best_cpu_s(lambda t=t: atm.turbulence_series(t, 2.0, n, SPAN_M), args.repeats)
        print(f"| {lengths[0]:g}, {lengths[1]:g}, {lengths[2]:g} | {best / n * 1e9:.0f} |")
    t = _state((100.0, 100.0, 100.0))
    _normals(t, 10)
    best = _best_cpu_s(lambda: _normals(t, 5 * n), args.repeats)
    print(f"| (one standard normal) | {best / (5 * n) * 1e9:.1f} |")


if __name__ == "__main__":
    main()
