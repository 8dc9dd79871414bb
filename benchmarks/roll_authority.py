"""How fast can each fit roll? Full aileron held from wings-level trim, with the rudder
centred or at either stop.

    python benchmarks/roll_authority.py [--speeds 35,45] [--seconds 10]

Per built-in fit (nominal aircraft, still air, 6-DoF env, absolute actions), from the level
trim at each speed (:func:`gtm_gym.envs.trimmed_level_start`): the aileron at the stop that
rolls right, elevator and throttle held at trim, the rudder at -1, 0 or +1. Prints the bank
after 1 s and after ``--seconds`` (or where the episode ended first) and the mean roll rate
over that time. On the 2018 fit the roll damping is about 50 times the wind-tunnel data's
(C_l,p_hat -12.85 against -0.251 at trim, MODEL_NOTES 7b), so the aircraft rolls a few
degrees per second: from the ``high_bank`` scenario's steepest banks (up to 180 deg) a
wings-level recovery inside the 30 s episode is a race against the clock (the shipped 2018
policy's recoveries from there roll while diving and lose 80-320 m; agents/pretrained/README.md).
"""

from __future__ import annotations

import argparse
import sys

import gymnasium as gym
import numpy as np

import gtm_gym  # noqa: F401  (registers the ids)
from gtm_gym.envs import trimmed_level_start

try:  # a checkout (PYTHONPATH=.): its own agents/ first, not an older installed copy
    from agents import oracle
except ImportError:  # installed: the repository's agents/ folder is the package gtm_gym_agents
    from gtm_gym_agents import oracle

ENV_ID = "GTMStallRecovery-v0"
FITS = ("cunis2018", "cunis2019")


def roll(aero: str, speed_mps: float, rudder: float, seconds: float) -> dict:
    """Full right-rolling aileron from level trim at ``speed_mps`` with ``rudder`` (action)
    held, through :func:`agents.oracle.replay`: bank (deg) after 1 s and at the end, the
    time flown (s), the mean roll rate over it (deg/s, bank unwrapped) and how the episode
    ended ("" at the time limit)."""
    # no success end: the trim starts inside the success conditions
    kw = {
        "aero": aero,
        "action_mode": "absolute",
        "max_episode_seconds": seconds,
        "success": {"hold_s": 60.0},
    }
    env = gym.make(ENV_ID, **kw)
    env.reset(seed=0)
    model, _ = env.unwrapped.episode_model()
    env.close()
    state, trim_action = trimmed_level_start(model, speed_mps)
    action = np.asarray(trim_action, dtype=np.float64).copy()
    # a negative deflection gives a positive moment (the report's signs, MODEL_NOTES 5):
    # aileron -1 rolls right
    action[0], action[2] = -1.0, rudder
    r = oracle.replay(ENV_ID, None, 0, action[None, :], kw, state)
    tr = r["trajectory"]
    bank = np.unwrap(tr["phi_deg"], period=360.0)  # starts level: 0 deg
    t = float(tr["t"][-1])
    reason = r["metrics"]["termination_reason"]
    return {
        "bank_1s_deg": float(np.interp(1.0, tr["t"], bank)) if t >= 1.0 else float("nan"),
        "bank_end_deg": float(bank[-1]),
        "t_s": t,
        "rate_dps": float(bank[-1]) / t,
        "end": "" if reason == "time_limit" else reason,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", default="35,45", help="comma-separated trim speeds (m/s)")
    ap.add_argument("--seconds", type=float, default=10.0, help="how long to hold (s)")
    a = ap.parse_args(argv)
    try:
        speeds = [float(x) for x in a.speeds.split(",")]
    except ValueError:
        print(
            f"roll_authority: --speeds must be comma-separated numbers, got {a.speeds!r}",
            file=sys.stderr,
        )
        return 2
    if not 1.0 <= a.seconds <= 600.0:
        print(f"roll_authority: --seconds must be in [1, 600], got {a.seconds}", file=sys.stderr)
        return 2
    print(
        "| fit | V (m/s) | rudder | bank at 1 s (deg) | bank at end (deg) | time (s) "
        "| mean roll rate (deg/s) | ended |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---|")
    for aero in FITS:
        for v in speeds:
            for rudder in (-1.0, 0.0, 1.0):
                r = roll(aero, v, rudder, a.seconds)
                print(
                    f"| {aero} | {v:g} | {rudder:+g} | {r['bank_1s_deg']:.1f} "
                    f"| {r['bank_end_deg']:.1f} | {r['t_s']:.2f} | {r['rate_dps']:.1f} "
                    f"| {r['end'] or '-'} |"
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
