"""Environment throughput: steps per second with random actions, resets included.

Run: ``.venv/bin/python benchmarks/env.py [--seconds 5] [--repeats 3] [--num-envs 1024]``.
Prints a Markdown table: the registered single envs (with Gymnasium's default wrappers), the
unwrapped env, the native vector env (env-steps per second) nominal and with the robustness
arguments on (turbulence, randomisation, sensor noise, all of them: the ratios to the nominal
vector env are printed below the table) and ``Pendulum-v1`` as a reference measured in the
same run, with each row's ratio to it and the load average before and after. Each figure
is the best of ``--repeats`` runs of ``--seconds``.
"""

from __future__ import annotations

import argparse
import os
import time

import gymnasium as gym
import numpy as np

import gtm_gym  # noqa: F401  (registers the ids)

# every robustness argument on (docs/robustness.md)
ALL_ON = {
    "turbulence": "moderate",
    "randomize": "strong",
    "sensor_noise": "moderate",
    "observation_delay_steps": 1,
    "wind": {"speed_mps": 5.0, "direction_deg": 30.0},
}


def _single_rate(env, seconds: float, seed: int) -> tuple[float, float]:
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    acts = rng.uniform(-1.0, 1.0, size=(4096, *env.action_space.shape)).astype(np.float32)
    n = 0
    t0, c0 = time.perf_counter(), time.process_time()
    deadline = t0 + seconds
    while True:
        for k in range(256):
            _, _, term, trunc, _ = env.step(acts[(n + k) % 4096])
            if term or trunc:
                env.reset()
        n += 256
        if time.perf_counter() >= deadline:
            break
    return n / (time.perf_counter() - t0), n / (time.process_time() - c0)


def _vector_rate(venv, seconds: float, seed: int) -> float:
    venv.reset(seed=seed)
    rng = np.random.default_rng(seed)
    acts = rng.uniform(-1.0, 1.0, size=(16, *venv.action_space.shape)).astype(np.float32)
    n = 0
    t0, c0 = time.perf_counter(), time.process_time()
    deadline = t0 + seconds
    while time.perf_counter() < deadline:
        venv.step(acts[n % 16])  # default autoreset (NEXT_STEP): resets are inside step
        n += 1
    # CPU time counts every thread: its rate is per core of work
    return n * venv.num_envs / (time.perf_counter() - t0), n * venv.num_envs / (
        time.process_time() - c0
    )


def best(fn, make, seconds: float, repeats: int) -> tuple[float, float]:
    """Best (wall, CPU-time) rates over the repeats."""
    env = make()
    fn(env, 0.2, 0)  # warm-up (numba cache load, first resets)
    rates = [fn(env, seconds, r + 1) for r in range(repeats)]
    env.close()
    return max(w for w, _ in rates), max(c for _, c in rates)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--num-envs", type=int, default=1024)
    args = ap.parse_args()
    s, r, n = args.seconds, args.repeats, args.num_envs
    load0 = os.getloadavg()

    def vec(env_id, **kw):
        return lambda: gym.make_vec(
            env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw
        )

    full = "GTMStallRecovery-v0"
    robust = [
        ("turbulence moderate", {"turbulence": "moderate"}),
        ("randomize strong", {"randomize": "strong"}),
        (
            "sensor noise moderate + 1-step delay",
            {"sensor_noise": "moderate", "observation_delay_steps": 1},
        ),
        ("all on", ALL_ON),
    ]

    rows = [
        (
            "`gym.make('GTMStallRecovery-v0')`",
            "steps/s",
            best(_single_rate, lambda: gym.make("GTMStallRecovery-v0"), s, r),
        ),
        (
            "`gym.make('GTMStallRecoveryLongitudinal-v0')`",
            "steps/s",
            best(_single_rate, lambda: gym.make("GTMStallRecoveryLongitudinal-v0"), s, r),
        ),
        (
            "`GTMStallRecovery-v0` unwrapped",
            "steps/s",
            best(_single_rate, lambda: gym.make("GTMStallRecovery-v0").unwrapped, s, r),
        ),
        (
            f"`GTMStallRecovery-v0` vector env, {n} aircraft",
            "env-steps/s",
            best(_vector_rate, vec("GTMStallRecovery-v0"), s, r),
        ),
        (
            f"`GTMStallRecoveryLongitudinal-v0` vector env, {n} aircraft",
            "env-steps/s",
            best(_vector_rate, vec("GTMStallRecoveryLongitudinal-v0"), s, r),
        ),
        (
            f"`GTMStallRecovery-v0` vector env, {n} aircraft, aero=cunis2019",
            "env-steps/s",
            best(_vector_rate, vec("GTMStallRecovery-v0", aero="cunis2019"), s, r),
        ),
        (
            f"`GTMStallRecoveryLongitudinal-v0` vector env, {n} aircraft, aero=cunis2019",
            "env-steps/s",
            best(_vector_rate, vec("GTMStallRecoveryLongitudinal-v0", aero="cunis2019"), s, r),
        ),
        *[
            (
                f"`GTMStallRecovery-v0` vector env, {n} aircraft, {name}",
                "env-steps/s",
                best(_vector_rate, vec(full, **kw), s, r),
            )
            for name, kw in robust
        ],
        (
            "`gym.make('GTMStallRecovery-v0')`, all on",
            "steps/s",
            best(_single_rate, lambda: gym.make(full, **ALL_ON), s, r),
        ),
        (
            "`gym.make('Pendulum-v1')` (reference)",
            "steps/s",
            best(_single_rate, lambda: gym.make("Pendulum-v1"), s, r),
        ),
    ]
    load1 = os.getloadavg()
    pw, pc = rows[-1][2]
    print(
        f"best of {r} runs of {s:g} s, random actions, resets included; load average "
        f"(1/5/15 min) before {load0[0]:.2f}/{load0[1]:.2f}/{load0[2]:.2f}, after "
        f"{load1[0]:.2f}/{load1[1]:.2f}/{load1[2]:.2f}; {os.cpu_count()} CPUs"
    )
    print("(per CPU second: robust to other load; the vector env's counts both threads;")
    print(" the ratios divide by Pendulum-v1 measured in this run, the same way)\n")
    print(
        "| environment | unit | per wall second | per CPU second | wall / Pendulum-v1 "
        "| CPU / Pendulum-v1 |"
    )
    print("|---|---|---:|---:|---:|---:|")
    for name, unit, (wall, cpu) in rows:
        print(f"| {name} | {unit} | {wall:,.0f} | {cpu:,.0f} | {wall / pw:.2f} | {cpu / pc:.2f} |")
    nominal = rows[3][2][1]
    for name, _, (_, cpu) in rows:
        if not name.startswith("`GTMStallRecovery-v0` vector env") or not any(
            name.endswith(r) for r, _ in robust
        ):
            continue
        print(
            f"\n{name.split(', ')[-1]}: {cpu / nominal:.1%} of the nominal vector env "
            "(per CPU second, same run)"
        )


if __name__ == "__main__":
    main()
