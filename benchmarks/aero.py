"""Speed of the aerodynamic coefficient evaluation.

Times, for the seed model and (if the reference folder is beside the checkout) an imported
GTMpw v2 table:

* one state through the Python API, ``model.coefficients(alpha, beta, ...)`` with floats;
* a batch of 4096 states through ``model.coefficients(arrays)`` and through the compiled
  ``gtm_gym.aero.kernel.eval_batch`` directly;
* the same table evaluated by plain vectorised numpy (the baseline), one state and 4096.

The numpy baseline is checked to agree with the kernel to 1e-12 relative before timing, so
the comparison is between equal computations. Numba compiles during a warm-up, not while
timed; every figure is the best of several repeats (``time.perf_counter``).

Run: ``.venv/bin/python benchmarks/aero.py``. Goals (issue): <= 0.3 us per state in a batch,
<= 3 us for a single-state call.
"""

from __future__ import annotations

import math
import os
import platform
import time

import numpy as np

from gtm_gym import aero
from gtm_gym.aero import kernel
from gtm_gym.aero.table import CoefficientTable

BATCH = 4096
REPEATS = 25
GOAL_BATCH_US = 0.3
GOAL_SINGLE_US = 3.0


class NumpyEvaluator:
    """Plain vectorised numpy evaluation of a CoefficientTable (the baseline).

    Per piece: a table of powers x_v**e for every state, the monomial of every term as the
    product over the variables of the gathered powers, and the sum per output as one matrix
    product with the (n_terms, n_outputs) coefficient matrix; the pieces are joined with
    np.where(alpha <= alpha0, pre, post).
    """

    def __init__(self, table: CoefficientTable) -> None:
        self.alpha0 = table.alpha0_rad
        self.max_exp = int(table.exponents.max())
        self.n_vars = len(table.variables)
        self.pieces = []
        for piece in (0, 1):
            sel = table.piece == piece
            exps = table.exponents[sel]
            coef = np.zeros((int(sel.sum()), len(table.outputs)))
            coef[np.arange(len(coef)), table.output[sel]] = table.value[sel]
            self.pieces.append((exps, coef))

    def piece(self, xs: np.ndarray, k: int) -> np.ndarray:
        exps, coef = self.pieces[k]
        # powers (n_vars, max_exp + 1, n): row e of variable v is x_v**e (row 0 exactly 1)
        pw = np.empty((self.n_vars, self.max_exp + 1, xs.shape[0]))
        pw[:, 0] = 1.0
        for e in range(1, self.max_exp + 1):
            pw[:, e] = pw[:, e - 1] * xs.T
        mono = pw[0, exps[:, 0]]  # (n_terms, n)
        for v in range(1, self.n_vars):
            mono *= pw[v, exps[:, v]]
        return (coef.T @ mono).T

    def __call__(self, xs: np.ndarray) -> np.ndarray:
        """(n, n_vars) states -> (n, n_outputs) piecewise coefficients."""
        pre = self.piece(xs, 0)
        post = self.piece(xs, 1)
        return np.where((xs[:, 0] <= self.alpha0)[:, None], pre, post)


def states(n: int, seed: int = 0) -> np.ndarray:
    """Random states over the valid envelope (both sides of alpha0)."""
    rng = np.random.default_rng(seed)
    d = math.radians
    lims = [
        (d(-5), d(85)),
        (d(-45), d(45)),
        (d(-20), d(20)),
        (d(-30), d(20)),
        (d(-30), d(30)),
        (-0.1, 0.1),
        (-0.007, 0.007),
        (-0.1, 0.1),
    ]
    return np.stack([rng.uniform(lo, hi, n) for lo, hi in lims], axis=-1)


def best_time(fn, number: int, repeats: int = REPEATS) -> float:
    """Best over ``repeats`` of the mean time (s) of one call, over ``number`` calls."""
    fn()  # warm-up (numba compile, caches)
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def check_agreement(model, base: NumpyEvaluator, xs: np.ndarray) -> float:
    """Largest |kernel - numpy| relative to max(1, sum of |terms|); asserts <= 1e-12."""
    out = np.empty((xs.shape[0], 6))
    kernel.eval_batch(model.ints, model.vals, xs, -1, model.alpha0, 0.0, out)
    want = base(xs)
    # scale: sum of |terms|, i.e. the |coefficient| table at |x|, piece chosen by alpha
    t = model.table
    abs_base = NumpyEvaluator(
        CoefficientTable(
            t.variables,
            t.outputs,
            t.alpha0_rad,
            t.output,
            t.piece,
            t.block,
            t.exponents,
            np.abs(t.value),
            t.source,
        )
    )
    absx = np.abs(xs)
    scale = np.where(
        (xs[:, 0] <= t.alpha0_rad)[:, None], abs_base.piece(absx, 0), abs_base.piece(absx, 1)
    )
    rel = float(np.max(np.abs(out - want) / np.maximum(1.0, scale)))
    assert rel <= 1e-12, f"{model.name}: numpy baseline and kernel differ by {rel:.2e} (rel)"
    # the single-state Python path gives the same numbers
    for i in range(0, xs.shape[0], 97):
        single = model.coefficients(*(float(v) for v in xs[i]))
        np.testing.assert_array_equal(single, out[i])
    return rel


def bench(model) -> list[tuple[str, str, float]]:
    """Rows (path, states per call, us per state)."""
    xs = states(BATCH)
    cols = tuple(np.ascontiguousarray(xs[:, j]) for j in range(8))
    base = NumpyEvaluator(model.table)
    rel = check_agreement(model, base, xs)
    print(f"{model.name}: {model.table.n_terms} terms; kernel == numpy to {rel:.1e} (rel)")
    x1 = tuple(float(v) for v in xs[1])
    xs1 = xs[1:2].copy()
    out = np.empty((BATCH, 6))
    ints, vals, a0 = model.ints, model.vals, model.alpha0
    rows = []
    t = best_time(lambda: model.coefficients(*x1), number=2000)
    rows.append(("`model.coefficients(floats)`", "1", t * 1e6))
    t = best_time(lambda: base(xs1), number=200)
    rows.append(("numpy baseline", "1", t * 1e6))
    t = best_time(lambda: model.coefficients(*cols), number=20)
    rows.append(("`model.coefficients(arrays)`", str(BATCH), t / BATCH * 1e6))
    t = best_time(lambda: kernel.eval_batch(ints, vals, xs, -1, a0, 0.0, out), number=20)
    rows.append(("`kernel.eval_batch`", str(BATCH), t / BATCH * 1e6))
    t = best_time(lambda: base(xs), number=3)
    rows.append(("numpy baseline", str(BATCH), t / BATCH * 1e6))
    return rows


def main() -> None:
    print(
        f"# Aero coefficient evaluation ({platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}, best of {REPEATS})\n"
    )
    models = [aero.load("cunis2018"), aero.load("cunis2019")]
    table = []
    for model in models:
        rows = bench(model)
        numpy_us = {n: us for path, n, us in rows if path == "numpy baseline"}
        for path, n, us in rows:
            goal = GOAL_SINGLE_US if n == "1" else GOAL_BATCH_US
            met = "" if path == "numpy baseline" else ("yes" if us <= goal else "**no**")
            speedup = numpy_us[n] / us
            table.append((model.name, path, n, us, 1e6 / us, speedup, goal, met))
    print()
    print("| model | path | states/call | us/state | evaluations/s | x numpy | goal us | met |")
    print("|---|---|---:|---:|---:|---:|---:|---|")
    for name, path, n, us, per_s, speedup, goal, met in table:
        print(
            f"| {name} | {path} | {n} | {us:.3f} | {per_s:,.0f} | {speedup:.1f} | {goal} | {met} |"
        )


if __name__ == "__main__":
    import argparse

    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()  # --help
    main()
