"""Ray RLlib sampling throughput with 1 and 2 env runners, beside Pendulum-v1.

Run (needs ``gtm-gym[rllib]``): ``python benchmarks/rllib_sampling.py [--steps 4000]``.
Each env runner steps ``--num-envs`` aircraft of the native vector env
(``vector_entry_point``; ``info`` full and minimal) or ``--num-envs`` Pendulum-v1 envs
(Gymnasium's SyncVectorEnv, RLlib's default), with the PPO module acting (inference only, no
learning). Prints env-steps per wall second over all runners, the ratio to Pendulum-v1 with
the same runners, and the load average before and after.
"""

from __future__ import annotations

import argparse
import os
import time

try:
    import ray
    from ray.rllib.algorithms.ppo import PPOConfig
except ImportError as e:  # the optional extra is not installed
    msg = f"rllib_sampling: needs gtm-gym[rllib] (pip install -e '.[rllib]'): {e}"
    raise SystemExit(msg) from None


def rate(
    env: str, env_config: dict, vectorize: str, runners: int, num_envs: int, steps: int
) -> float:
    algo = (
        PPOConfig()
        .environment(env, env_config=env_config)
        .env_runners(
            num_env_runners=runners,
            num_envs_per_env_runner=num_envs,
            gym_env_vectorize_mode=vectorize,
        )
        .build_algo()
    )
    group = algo.env_runner_group

    def sample(n):
        return group.foreach_env_runner(
            lambda r: sum(len(e) for e in r.sample(num_timesteps=n)), local_env_runner=False
        )

    sample(200)  # warm-up: kernels loaded, module built
    t0 = time.perf_counter()
    counts = sample(steps)
    r = sum(counts) / (time.perf_counter() - t0)
    algo.stop()
    return r


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=4000, help="env steps per runner")
    ap.add_argument("--num-envs", type=int, default=8)
    ap.add_argument("--env-id", default="GTMStallRecoveryLongitudinal-v0")
    args = ap.parse_args()
    threads = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    ray.init(include_dashboard=False, log_to_driver=False, runtime_env={"env_vars": threads})
    load0 = os.getloadavg()
    rows = []
    for runners in (1, 2):
        pend = rate("Pendulum-v1", {}, "sync", runners, args.num_envs, args.steps)
        for info in ("full", "minimal"):
            r = rate(
                f"gtm_gym:{args.env_id}",
                {"info": info},
                "vector_entry_point",
                runners,
                args.num_envs,
                args.steps,
            )
            rows.append((runners, info, r, pend))
    load1 = os.getloadavg()
    print(
        f"{args.env_id}, {args.num_envs} envs per runner, {args.steps} steps per runner; "
        f"load before {load0[0]:.2f}/{load0[1]:.2f}/{load0[2]:.2f}, after "
        f"{load1[0]:.2f}/{load1[1]:.2f}/{load1[2]:.2f}; {os.cpu_count()} CPUs\n"
    )
    print("| env runners | info | GTM env-steps/s | Pendulum-v1 env-steps/s | ratio |")
    print("|---:|---|---:|---:|---:|")
    for runners, info, r, pend in rows:
        print(f"| {runners} | {info} | {r:,.0f} | {pend:,.0f} | {r / pend:.2f} |")
    ray.shutdown()


if __name__ == "__main__":
    main()
