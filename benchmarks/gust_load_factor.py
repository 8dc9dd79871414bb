"""How much load factor does the turbulence alone put on the aircraft? Trimmed level flight,
controls held at trim, in the env's Dryden turbulence.

    python benchmarks/gust_load_factor.py [--aero cunis2018] [--turbulence moderate]
        [--speeds 40,55,70] [--episodes 40] [--seconds 5]

A recovery ends in failure when nz leaves [-1, 2.5] g (``failure.nz_min``/``nz_max``), and
the turbulence's vertical gusts move nz whatever the controller does: a policy that pulls to
the limit in still air fails in gusts unless it keeps a margin. This flies the nominal
aircraft of ``--aero`` from wings-level trim at each speed (``reset(options={"state": ...})``,
the env's own trim inputs held, the nz failure limits widened so nothing ends the flight
early), ``--episodes`` seeds for ``--seconds`` each (short, so the open-loop aircraft stays
near its trim), and prints per speed the standard deviation of nz and its 99th percentile
excursion from its mean (trim nz is cos(alpha), not 1), and the standard deviations of
alpha and beta. The figures are from the env's steps (20 Hz samples of ``info["flight"]``).
"""

from __future__ import annotations

import argparse
import sys

import gymnasium as gym
import numpy as np

import gtm_gym  # noqa: F401  (registers the ids)
from gtm_gym.dynamics.trim import trim_level

ENV_ID = "GTMStallRecovery-v0"
WIDE_NZ = {"nz_min": -10.0, "nz_max": 10.0}  # nothing ends a flight for its load factor


def trim_start(env, speed_mps: float) -> tuple[dict, np.ndarray]:
    """(reset state, held action) of wings-level trim at ``speed_mps`` for the env's model."""
    env.reset(seed=0)
    model, _ = env.unwrapped.episode_model()
    p = model.params
    t = trim_level(model, speed_mps)
    throttle = (t.thrust_n - p.thrust_idle_n) / (p.thrust_max_n - p.thrust_idle_n)
    state = {"V": speed_mps, "alpha": t.alpha, "theta": t.alpha, "eta": t.eta, "throttle": throttle}
    eta_unit = t.eta / p.eta_max_rad if t.eta >= 0 else -t.eta / p.eta_min_rad
    return state, np.array([0.0, eta_unit, 0.0, 2.0 * throttle - 1.0], dtype=np.float32)


def gust_response(
    aero: str, turbulence: str, speed_mps: float, episodes: int, seconds: float
) -> dict[str, float]:
    """nz, alpha and beta statistics of trimmed flight held open loop in ``turbulence``."""
    env = gym.make(
        ENV_ID,
        aero=aero,
        turbulence=turbulence,
        failure=WIDE_NZ,
        success={"hold_s": 60.0},  # longer than any flight here: no success ends one
        max_episode_seconds=max(seconds, 1.0) + 1.0,
    )
    state, action = trim_start(env, speed_mps)
    n_steps = int(round(seconds / env.unwrapped.dt))
    nz, alpha, beta = [], [], []
    for seed in range(episodes):
        env.reset(seed=seed, options={"state": state})
        for _ in range(n_steps):
            _, _, term, trunc, info = env.step(action)
            f = info["flight"]
            nz.append(f["nz_g"])
            alpha.append(f["alpha_rad"])
            beta.append(f["beta_rad"])
            if term or trunc:
                break
    env.close()
    nz_a = np.array(nz)
    return {
        "nz_std_g": float(nz_a.std()),
        "nz_p99_excursion_g": float(np.quantile(np.abs(nz_a - nz_a.mean()), 0.99)),
        "alpha_std_deg": float(np.degrees(np.std(alpha))),
        "beta_std_deg": float(np.degrees(np.std(beta))),
        "samples": float(nz_a.size),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--aero", default="cunis2018")
    ap.add_argument("--turbulence", default="moderate")
    ap.add_argument("--speeds", default="40,55,70", help="comma-separated trim speeds (m/s)")
    ap.add_argument("--episodes", type=int, default=40)
    ap.add_argument("--seconds", type=float, default=5.0)
    args = ap.parse_args(argv)
    try:
        speeds = [float(s) for s in args.speeds.split(",")]
    except ValueError:
        print(f"--speeds must be comma-separated numbers, got {args.speeds!r}", file=sys.stderr)
        return 2
    if args.episodes < 1 or not 0.0 < args.seconds <= 30.0:
        print("--episodes must be >= 1 and --seconds in (0, 30]", file=sys.stderr)
        return 2
    print(f"{args.aero}, turbulence {args.turbulence}, {args.episodes} x {args.seconds:g} s")
    print("speed_mps  nz_std_g  nz_p99_excursion_g  alpha_std_deg  beta_std_deg")
    for v in speeds:
        r = gust_response(args.aero, args.turbulence, v, args.episodes, args.seconds)
        print(
            f"{v:9.1f}  {r['nz_std_g']:8.3f}  {r['nz_p99_excursion_g']:18.3f}  "
            f"{r['alpha_std_deg']:13.2f}  {r['beta_std_deg']:12.2f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
