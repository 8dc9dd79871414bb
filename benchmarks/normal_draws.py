"""Cost of the noise generator's standard normals (``gtm_gym.dynamics.atmosphere.normal``, a
ziggurat) against Box-Muller on the same counter-based uniforms (what the generator used
before the eighth session; kept here only as the comparison), and the draws per normal.

    python benchmarks/normal_draws.py [--n 10000000]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from numba import njit

from gtm_gym.dynamics import atmosphere as atm


@njit(cache=True)
def _ziggurat(n):
    state = np.array([12345.0, 0.0])
    s = 0.0
    for _ in range(n):
        s += atm.normal(state, 0, 1)
    return s, state[1]


@njit(cache=True)
def _box_muller(n):
    s = 0.0
    for i in range(0, n, 2):
        r = math.sqrt(-2.0 * math.log(atm.uniform(12345.0, float(i))))
        a = 2.0 * math.pi * atm.uniform(12345.0, float(i + 1))
        s += r * math.cos(a) + r * math.sin(a)
    return s


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10_000_000, help="normals per timing")
    n = ap.parse_args(argv).n
    _ziggurat(100), _box_muller(100)  # compile
    t = time.perf_counter()
    _, used = _ziggurat(n)
    zig = (time.perf_counter() - t) / n * 1e9
    t = time.perf_counter()
    _box_muller(n)
    bm = (time.perf_counter() - t) / n * 1e9
    print(f"ziggurat {zig:.1f} ns per normal ({used / n:.4f} generator draws per normal)")
    print(f"Box-Muller {bm:.1f} ns per normal (same uniforms)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
