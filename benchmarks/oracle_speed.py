"""The oracle's cost per IPOPT iteration with the CasADi virtual machine and with ``jit``.

    python benchmarks/oracle_speed.py [--scenario nose_low --seed 0 --horizon 8 --iters 30]

Builds the longitudinal multiple-shooting NLP of one frozen-suite start, runs IPOPT for a
fixed number of iterations from the baseline's flight (the same work in every run), and
prints CPU time (``time.process_time``: the machine's load does not enter) for building
the solver (with ``jit``: gcc compiling the interval function and the derivatives IPOPT
asks for), for the iterations, and per call of the constraint Jacobian and the Lagrangian's
Hessian (IPOPT's own timers), and gcc's CPU time (child processes). The jit run is made
three times in one process: the second and third (a 1.5x longer horizon) reuse the compiled
functions (what every start after the first of a suite run costs).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

try:  # a checkout run with PYTHONPATH=. first (the installed package may be another checkout's)
    from agents import oracle
except ImportError:
    from gtm_gym_agents import oracle


def _children() -> float:
    t = os.times()
    return t.children_user + t.children_system


def run(setup, n: int, iters: int, jit: bool) -> dict:
    c0, t0, k0 = time.process_time(), time.perf_counter(), _children()
    prob = oracle._Problem(setup, n, jit)
    prob.max_iter = iters
    solver, lbg, ubg, lbx, ubx = prob.build("main")
    ctrl = next(c for c in oracle._controllers(setup) if c[0] == "baseline_guess")
    X, U, _ = oracle._rollout(setup, ctrl[1], None, n, project=True)
    w0 = prob.pack(X, oracle._decision_controls(setup, U), "main")
    c1 = time.process_time()
    solver(x0=w0, lbg=lbg, ubg=ubg, lbx=lbx, ubx=ubx)
    c2, t2, k2 = time.process_time(), time.perf_counter(), _children()
    st = solver.stats()
    per = {}
    for k in ("nlp_jac_g", "nlp_hess_l", "nlp_grad_f", "nlp_g"):
        calls = st.get(f"n_call_{k}", 0)
        per[k] = st.get(f"t_proc_{k}", float("nan")) / max(calls, 1)
    return {
        "wall_s": t2 - t0,
        "gcc_s": k2 - k0,
        "build_s": c1 - c0,
        "solve_s": c2 - c1,
        "iters": st["iter_count"],
        "per": per,
        "status": st["return_status"],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="nose_low")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--horizon", type=float, default=8.0)
    ap.add_argument("--iters", type=int, default=30)
    args = ap.parse_args()
    setup = oracle._Setup("GTMStallRecoveryLongitudinal-v0", args.scenario, args.seed, None)
    n = int(round(args.horizon / setup.dt))
    print(f"{args.scenario} seed {args.seed}, N = {n} agent steps, {args.iters} iterations")
    n2 = int(round(1.5 * n))
    for label, jit, nn in (
        ("virtual machine", False, n),
        ("jit, first", True, n),
        ("jit, reused", True, n),
        ("jit, 1.5x horizon", True, n2),
    ):
        r = run(setup, nn, args.iters, jit)
        p = r["per"]
        print(
            f"{label:>16}: build {r['build_s']:7.2f} s CPU, {r['iters']} iterations "
            f"{r['solve_s']:7.2f} s CPU ({r['solve_s'] / max(r['iters'], 1):.3f} s each); "
            f"per call: jac_g {1e3 * p['nlp_jac_g']:.1f} ms, hess_l "
            f"{1e3 * p['nlp_hess_l']:.1f} ms, g {1e3 * p['nlp_g']:.2f} ms  "
            f"({r['status']}); gcc {r['gcc_s']:.0f} s CPU, wall {r['wall_s']:.0f} s"
        )
    print(f"(numpy {np.__version__}; CPU time of this process)")


if __name__ == "__main__":
    main()
