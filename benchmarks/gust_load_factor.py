"""How much load factor does the turbulence alone put on the aircraft? Trimmed level flight,
controls held at trim, in the env's Dryden turbulence.

    python benchmarks/gust_load_factor.py [--aero cunis2018] [--turbulence moderate]
        [--speeds 40,55,70] [--episodes 40] [--seconds 5]
    python benchmarks/gust_load_factor.py --normal-force [--aero cunis2019] [--qhat -5e-4]

A recovery ends in failure when nz leaves [-1, 2.5] g (``failure.nz_min``/``nz_max``), and
the turbulence's vertical gusts move nz whatever the controller does: a policy that pulls to
the limit in still air fails in gusts unless it keeps a margin. This flies the nominal
aircraft of ``--aero`` from wings-level trim at each speed (``reset(options={"state": ...})``,
the env's own trim inputs held, the nz failure limits widened so nothing ends the flight
early), ``--episodes`` seeds for ``--seconds`` each (short, so the open-loop aircraft stays
near its trim), and prints per speed the standard deviation of nz and its 99th percentile
excursion from its mean (trim nz is cos(alpha), not 1), and the standard deviations of
alpha and beta. The figures are from the env's steps (20 Hz samples of ``info["flight"]``).

``--normal-force`` instead prints the fit's body-axis normal-force coefficient C_Z at
alpha 20-60 deg (eta -5 deg) at zero and at a small nose-down normalised pitch rate
(``--qhat``, default -5e-4: -3.3 deg/s at 16 m/s), and the slope C_Z,q_hat at the 35 m/s trim
(2018 fit -2194, 2019 fit -37.8: 58 times; MODEL_NOTES 7b gives -2196 and -37.8). The 2018
fit's slope turns such a rate into a reversal of the normal force at high
alpha, so nz drops below -1 g in a stall (C_Z > 0 pushes the aircraft down in body axes).
"""

from __future__ import annotations

import argparse
import sys

import gymnasium as gym
import numpy as np

import gtm_gym  # noqa: F401  (registers the ids)
from gtm_gym.envs import trimmed_level_start

ENV_ID = "GTMStallRecovery-v0"
WIDE_NZ = {"nz_min": -10.0, "nz_max": 10.0}  # nothing ends a flight for its load factor


def trim_start(env, speed_mps: float) -> tuple[dict, np.ndarray]:
    """(reset state, held action) of wings-level trim at ``speed_mps`` for the env's model."""
    env.reset(seed=0)
    model, _ = env.unwrapped.episode_model()
    return trimmed_level_start(model, speed_mps)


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


def nominal_model(aero: str):
    """The dynamics model the 6-DoF env flies for ``aero`` (its parameters included)."""
    env = gym.make(ENV_ID, aero=aero)
    env.reset(seed=0)
    model, _ = env.unwrapped.episode_model()
    env.close()
    return model


def normal_force(aero: str, qhat: float, alphas_deg=(20, 30, 40, 45, 50, 55, 60)) -> list:
    """(alpha_deg, C_Z at q_hat 0, C_Z at ``qhat``) of the nominal ``aero`` model, eta -5 deg."""
    model = nominal_model(aero)
    eta = np.radians(-5.0)
    rows = []
    for a in alphas_deg:
        c0 = model.aero.coefficients(np.radians(a), 0.0, 0.0, eta, 0.0, 0.0, 0.0, 0.0)
        cq = model.aero.coefficients(np.radians(a), 0.0, 0.0, eta, 0.0, 0.0, qhat, 0.0)
        rows.append((float(a), float(c0[2]), float(cq[2])))
    return rows


def normal_force_pitch_slope(aero: str, speed_mps: float = 35.0) -> tuple[float, float]:
    """(trim alpha in deg, dC_Z/dq_hat there) of the nominal ``aero`` model in wings-level
    trim at ``speed_mps``; a central difference (+-1e-6 in q_hat)."""
    model = nominal_model(aero)
    state, _ = trimmed_level_start(model, speed_mps)
    alpha, eta, h = state["alpha_rad"], state["eta_rad"], 1e-6

    def c_z(qhat: float) -> float:
        return float(model.aero.coefficients(alpha, 0.0, 0.0, eta, 0.0, 0.0, qhat, 0.0)[2])

    return float(np.degrees(alpha)), (c_z(h) - c_z(-h)) / (2.0 * h)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--aero", default="cunis2018")
    ap.add_argument("--turbulence", default="moderate")
    ap.add_argument("--speeds", default="40,55,70", help="comma-separated trim speeds (m/s)")
    ap.add_argument("--episodes", type=int, default=40)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--normal-force", action="store_true", help="print C_Z against alpha")
    ap.add_argument("--qhat", type=float, default=-5e-4, help="with --normal-force")
    args = ap.parse_args(argv)
    if args.normal_force:
        print(f"{args.aero}: C_Z at eta -5 deg, q_hat 0 and {args.qhat:g}")
        print("alpha_deg  C_Z(q_hat=0)  C_Z(q_hat)")
        for a, c0, cq in normal_force(args.aero, args.qhat):
            print(f"{a:9.0f}  {c0:12.3f}  {cq:10.3f}")
        alpha_trim, slope = normal_force_pitch_slope(args.aero)
        print(f"C_Z,q_hat at the 35 m/s trim (alpha {alpha_trim:.2f} deg): {slope:.1f}")
        return 0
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
