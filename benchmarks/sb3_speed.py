"""SB3 PPO training speed on the native vector env against Pendulum-v1 (same PPO settings).

Run: ``.venv/bin/python benchmarks/sb3_speed.py [--timesteps 32768] [--n-envs 16]``.
Prints environment steps per second of ``PPO.learn`` for GTMStallRecovery-v0 and
GTMStallRecoveryLongitudinal-v0 through :class:`gtm_gym.envs.sb3.SB3VecEnv`, and for
Pendulum-v1 through SB3's ``DummyVecEnv`` (its usual vectorisation), all with the same
network, ``n_steps`` and one torch thread. The issue's goal: GTM >= 90 % of Pendulum.
"""

from __future__ import annotations

import argparse
import os
import time

import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

from gtm_gym.envs.sb3 import make_sb3_vec_env


def rate(venv, timesteps: int) -> float:
    model = PPO("MlpPolicy", venv, n_steps=256, batch_size=1024, n_epochs=4, seed=0, verbose=0)
    model.learn(2048)  # warm-up: numba cache load, torch init
    t0 = time.perf_counter()
    model.learn(timesteps, reset_num_timesteps=False)
    return timesteps / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timesteps", type=int, default=32768)
    ap.add_argument("--n-envs", type=int, default=16)
    args = ap.parse_args()
    torch.set_num_threads(1)
    rows = []
    for env_id in ("GTMStallRecovery-v0", "GTMStallRecoveryLongitudinal-v0"):
        venv = make_sb3_vec_env(env_id, args.n_envs, seed=0)
        rows.append((env_id + " (SB3VecEnv)", rate(venv, args.timesteps)))
    pend = make_vec_env("Pendulum-v1", n_envs=args.n_envs, seed=0)
    rows.append(("Pendulum-v1 (DummyVecEnv)", rate(pend, args.timesteps)))
    ref = rows[-1][1]
    la = os.getloadavg()
    print(
        f"PPO, {args.n_envs} envs, {args.timesteps} timesteps; load average (1/5/15 min) "
        f"{la[0]:.2f}/{la[1]:.2f}/{la[2]:.2f} at the end; {os.cpu_count()} CPUs\n"
    )
    print("| environment | steps/s | vs Pendulum-v1 |")
    print("|---|---:|---:|")
    for name, r in rows:
        print(f"| {name} | {r:,.0f} | {r / ref:.0%} |")


if __name__ == "__main__":
    main()
