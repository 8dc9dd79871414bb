"""Speed of the full (6-DoF) model's integrator steps, RK4 and ROS2.

Times one integrator step of ``FullModel()`` (seed aero, actuator lags on):

* one state from Python: ``FullModel.step(state, controls)``;
* one state, the compiled ``kernels.full_step`` called from Python once per step, and the
  compiled loop (``full_step`` with ``n_sub`` = 1000 steps in one call);
* a batch of 4096 states: ``kernels.full_step_batch`` (one step per call, and 10 per call);
* the wall time to simulate 30 s of flight of one aircraft at the default dt:
  ``FullModel.simulate`` (Python loop, every state recorded) and the compiled loop.

ROS2 runs at the default dt (5 ms); RK4 at 1 ms, where it is stable for the varied batch
states (at 5 ms RK4 diverges as soon as the aircraft rolls; see the note printed at the end).

Warm-up (numba compile) before timing; best of several repeats (``time.perf_counter``).
Run: ``.venv/bin/python benchmarks/dynamics.py``. Goals (issue): <= 1.5 us per state-step in
a batch, <= 10 us per single-state step from Python.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import time

import numpy as np

from gtm_gym.dynamics import FullModel
from gtm_gym.dynamics import kernels as K

BATCH = 4096
REPEATS = 25
GOAL_BATCH_US = 1.5
GOAL_SINGLE_US = 10.0
RK4_DT = 0.001  # RK4 is unstable at the default 5 ms as soon as the aircraft rolls


def best_time(fn, number: int, repeats: int = REPEATS, setup=None) -> float:
    """Best over ``repeats`` of the mean time (s) of one call of ``fn`` over ``number`` calls."""
    if setup:
        setup()
    fn()  # warm-up (numba compile)
    best = math.inf
    for _ in range(repeats):
        if setup:
            setup()
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def batch_states(model: FullModel, n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Varied but tame flight states (so no state diverges while being stepped repeatedly)."""
    rng = np.random.default_rng(seed)
    d = math.radians
    x = model.state(
        V=rng.uniform(25, 45, n),
        alpha=rng.uniform(d(0), d(25), n),
        beta=rng.uniform(d(-5), d(5), n),
        phi=rng.uniform(d(-60), d(60), n),
        theta=rng.uniform(d(-20), d(30), n),
        p=rng.uniform(-0.2, 0.2, n),
        q=rng.uniform(-0.2, 0.2, n),
        r=rng.uniform(-0.2, 0.2, n),
        eta=rng.uniform(d(-10), d(5), n),
        thrust_n=rng.uniform(10, 60, n),
    )
    u = model.controls(
        xi=rng.uniform(d(-5), d(5), n),
        eta=rng.uniform(d(-10), d(5), n),
        zeta=rng.uniform(d(-5), d(5), n),
        thrust_n=rng.uniform(10, 60, n),
    )
    return x, u


def bench(method: str, dt: float, aero: str = "cunis2018") -> list[tuple[str, str, float]]:
    model = FullModel(aero=aero, method=method, dt=dt)
    mid = model.method_id
    si, ei = model._flags
    a = model.aero
    par, ints, vals, dints, dvals = model.par, a.ints, a.vals, model.dints, model.dvals
    a0, bw, dt = a.alpha0, a.blend_width_rad, model.dt
    x0 = model.state(V=30.0, alpha=math.radians(6.0), eta=math.radians(-3.0), thrust_n=25.0)
    u0 = model.controls(eta=math.radians(-3.0), thrust_n=25.0)
    rows = []

    state = {"x": x0}

    def py_step():
        state["x"] = model.step(state["x"], u0)

    def reset():
        state["x"] = x0.copy()

    t = best_time(py_step, number=500, setup=reset)
    rows.append(("`FullModel.step` (Python)", "1", t * 1e6))
    assert np.all(np.isfinite(state["x"]))

    x = x0.copy()
    st = np.empty(K.STEP_SCRATCH)

    def kernel_step(n_sub=1):
        K.full_step(x, u0, par, ints, vals, dints, dvals, a0, bw, si, ei, dt, n_sub, mid, st)

    def reset_x():
        x[:] = x0

    t = best_time(kernel_step, number=1000, setup=reset_x)
    rows.append(("`kernels.full_step`, one call per step", "1", t * 1e6))
    t = best_time(lambda: kernel_step(1000), number=1, setup=reset_x)
    rows.append(("`kernels.full_step`, compiled loop (n_sub=1000)", "1", t / 1000 * 1e6))
    assert np.all(np.isfinite(x))

    X0, U = batch_states(model, BATCH)
    X = X0.copy()

    def batch_step(n_sub=1):
        K.full_step_batch(X, U, par, ints, vals, dints, dvals, a0, bw, si, ei, dt, n_sub, mid)

    def reset_batch():
        X[:] = X0

    t = best_time(batch_step, number=2, setup=reset_batch)
    rows.append(("`kernels.full_step_batch`, 1 step per call", str(BATCH), t / BATCH * 1e6))
    t = best_time(lambda: batch_step(10), number=1, setup=reset_batch)
    rows.append(("`kernels.full_step_batch`, 10 steps per call", str(BATCH), t / BATCH / 10 * 1e6))
    assert np.all(np.isfinite(X)), "a benchmark state diverged"
    return rows


def wall_30s(method: str, dt: float) -> tuple[float, float, int]:
    model = FullModel(method=method, dt=dt)
    x0 = model.state(V=30.0, alpha=math.radians(6.0), eta=math.radians(-3.0), thrust_n=25.0)
    u0 = model.controls(eta=math.radians(-3.0), thrust_n=25.0)
    n = int(round(30.0 / model.dt))
    t_py = best_time(lambda: model.simulate(x0, u0, 30.0), number=1, repeats=3)
    t_c = best_time(lambda: model.step(x0, u0, n_sub=n), number=1, repeats=10)
    return t_py, t_c, n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--aero", default="cunis2018", help="built-in or imported aero model name")
    aero = ap.parse_args().aero
    default = FullModel(aero=aero)
    dts = {"ros2": default.dt, "rk4": RK4_DT}
    print(
        f"# Full-model integrator steps ({platform.machine()}, {os.cpu_count()} CPUs, "
        f"load {os.getloadavg()[0]:.2f}; {aero} aero, actuator lags on, best of {REPEATS})\n"
    )
    print("| method | dt | path | states | us/state-step | state-steps/s | goal us | met |")
    print("|---|---:|---|---:|---:|---:|---:|---|")
    for method, dt in dts.items():
        for path, n, us in bench(method, dt, aero):
            goal = GOAL_SINGLE_US if n == "1" else GOAL_BATCH_US
            met = "yes" if us <= goal else "**no**"
            print(
                f"| {method.upper()} | {dt * 1e3:g} ms | {path} | {n} | {us:.3f} | {1e6 / us:,.0f} "
                f"| {goal} | {met} |"
            )
    print()
    print(
        "| method | dt | 30 s of flight, steps | `FullModel.simulate` (Python loop) "
        "| compiled loop (`FullModel.step(n_sub=steps)`) |"
    )
    print("|---|---:|---:|---:|---:|")
    for method, dt in (("ros2", default.dt), ("rk4", default.dt), ("rk4", RK4_DT)):
        t_py, t_c, n = wall_30s(method, dt)
        print(
            f"| {method.upper()} | {dt * 1e3:g} ms | {n} | {t_py * 1e3:.1f} ms "
            f"| {t_c * 1e3:.2f} ms |"
        )
    print(
        f"\nThe default step is {default.method.upper()} at {default.dt * 1e3:g} ms. RK4 is timed "
        f"at {RK4_DT * 1e3:g} ms: at 5 ms it is unstable in roll (d p'/d p is about -1000 1/s "
        "at 30 m/s, alpha 13 deg; RK4 needs dt < 2.8 / 1000 s), so the varied batch states "
        "diverge; the level, symmetric 30 s flight stays finite at 5 ms only because no lateral "
        "motion is excited. The cost per step does not depend on dt."
    )


if __name__ == "__main__":
    main()
