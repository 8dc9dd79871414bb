"""What can the elevator do from a nose-high upset on each fit? A push held open loop, and the
forward force of a pitch-up.

    python benchmarks/pitch_authority.py [--seeds 0,1,2,3,4] [--throttle -1]

Two measurements per built-in fit (nominal aircraft, still air, the ``nose_high`` scenario's
starts of the frozen suites' seeds):

- **Push:** full nose-down elevator (action +1) and the ``--throttle`` action held from the
  start until the episode ends: the most nose-down pitch rate in the first second, and how
  and when the episode ends. On the 2018 fit the pitch damping (C_m,q_hat -2383 against
  -42.3 at trim, MODEL_NOTES 7b) holds the rate to a few deg/s, so the nose stays up while
  the flight path falls and alpha climbs into the deep stall (where the fit's C_Z,q_hat
  reverses the normal force: ``gust_load_factor.py --normal-force``).
- **Pitch-up:** the change of the body-axis forces a pitch rate of ``--pitch-rate-dps``
  (default 9, the 2018 policy's in its nose_high recoveries) makes at ``--speed`` (30 m/s),
  alpha 8 deg, eta -30 deg, in newtons (``qbar S dC``; +X is forward). On the 2018 fit the
  q_hat terms of C_X make it a forward force larger than full thrust: the 2018 policy's
  nose_high recoveries pitch up at full thrust and ride it.
"""

from __future__ import annotations

import argparse
import math
import sys

import gymnasium as gym
import numpy as np

import gtm_gym  # noqa: F401  (registers the ids)

ENV_ID = "GTMStallRecovery-v0"
FITS = ("cunis2018", "cunis2019")


def push(aero: str, seed: int, throttle_action: float) -> dict:
    """Full nose-down elevator held from ``nose_high`` start ``seed``: the most nose-down
    pitch rate in the first second (deg/s), the episode's end reason and time (s)."""
    env = gym.make(ENV_ID, aero=aero, scenario="nose_high")
    env.reset(seed=seed)
    action = np.array([0.0, 1.0, 0.0, throttle_action], dtype=np.float32)
    dt = env.unwrapped.dt
    q_min, k = 0.0, 0
    while True:
        _, _, term, trunc, info = env.step(action)
        k += 1
        if k * dt <= 1.0 + 1e-9:
            q_min = min(q_min, info["flight"]["q_rad_s"])
        if term or trunc:
            env.close()
            return {
                "q_min_first_s_dps": math.degrees(q_min),
                "end": info["termination_reason"],
                "end_s": k * dt,
            }


def pitch_up_force(
    aero: str, pitch_rate_dps: float = 9.0, speed_mps: float = 30.0
) -> tuple[float, float]:
    """(forward force, upward force) in N that the pitch rate adds at ``speed_mps``, alpha
    8 deg, eta -30 deg (body axes: -Z is up), on the nominal ``aero`` model."""
    env = gym.make(ENV_ID, aero=aero)
    env.reset(seed=0)
    model, _ = env.unwrapped.episode_model()
    env.close()
    p = model.params
    qhat = math.radians(pitch_rate_dps) * p.c_A / (2.0 * speed_mps)
    alpha, eta = math.radians(8.0), math.radians(-30.0)
    c0 = model.aero.coefficients(alpha, 0.0, 0.0, eta, 0.0, 0.0, 0.0, 0.0)
    cq = model.aero.coefficients(alpha, 0.0, 0.0, eta, 0.0, 0.0, qhat, 0.0)
    qbar_s = 0.5 * p.rho * speed_mps**2 * p.S
    return float(qbar_s * (cq[0] - c0[0])), float(-qbar_s * (cq[2] - c0[2]))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0,1,2,3,4", help="comma-separated nose_high seeds")
    ap.add_argument("--throttle", type=float, default=-1.0, help="held action in [-1, 1]")
    ap.add_argument("--pitch-rate-dps", type=float, default=9.0)
    ap.add_argument("--speed", type=float, default=30.0, help="m/s, for the pitch-up force")
    args = ap.parse_args(argv)
    try:
        seeds = [int(s) for s in args.seeds.split(",")]
    except ValueError:
        print(f"--seeds must be comma-separated integers, got {args.seeds!r}", file=sys.stderr)
        return 2
    if not -1.0 <= args.throttle <= 1.0:
        print(f"--throttle must be in [-1, 1], got {args.throttle}", file=sys.stderr)
        return 2
    if not 10.0 <= args.speed <= 75.0 or not 0.0 < abs(args.pitch_rate_dps) <= 60.0:
        print(
            f"--speed must be in [10, 75] m/s and --pitch-rate-dps in [-60, 60] (not 0), got "
            f"{args.speed} and {args.pitch_rate_dps}",
            file=sys.stderr,
        )
        return 2
    print(f"push: full nose-down elevator, throttle action {args.throttle:g}, held")
    print("fit        seed  q_min_first_s_dps  end             end_s")
    for aero in FITS:
        for s in seeds:
            r = push(aero, s, args.throttle)
            print(
                f"{aero:9s}  {s:4d}  {r['q_min_first_s_dps']:17.1f}  {r['end']:14s}  "
                f"{r['end_s']:5.2f}"
            )
    print(
        f"pitch-up: {args.pitch_rate_dps:g} deg/s at {args.speed:g} m/s, alpha 8 deg, eta -30 deg"
    )
    print("fit        forward_force_n  upward_force_n")
    for aero in FITS:
        fx, fz = pitch_up_force(aero, args.pitch_rate_dps, args.speed)
        print(f"{aero:9s}  {fx:15.1f}  {fz:14.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
