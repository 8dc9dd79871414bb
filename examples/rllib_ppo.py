"""Ray RLlib PPO on the native vector env with several env runners.

    python examples/rllib_ppo.py --num-env-runners 2 --iterations 20

Needs ``pip install 'gtm-gym[rllib]'``. Each env runner steps ``--num-envs`` aircraft of the
native vector env in one compiled call. Two things matter: the id carries its module
(``gtm_gym:...``) because the runners never import gtm_gym, and the env stays in its default
autoreset mode NEXT_STEP, which RLlib assumes. The same PPO from a training YAML, with
validation and a checkpoint gtm-eval reads: ``gtm-train --engine rllib --config ...``.
"""

from __future__ import annotations

import argparse

import ray
from ray.rllib.algorithms.ppo import PPOConfig
from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig


def build(env_id: str, num_env_runners: int, num_envs: int, seed: int):
    return (
        PPOConfig()
        .environment(f"gtm_gym:{env_id}", env_config={"info": "minimal"})
        .env_runners(
            num_env_runners=num_env_runners,
            num_envs_per_env_runner=num_envs,
            gym_env_vectorize_mode="vector_entry_point",
        )
        .training(
            train_batch_size_per_learner=256 * num_envs * max(1, num_env_runners),
            minibatch_size=1024,
            num_epochs=5,
            lr=3e-4,
            gamma=0.99,
        )
        .rl_module(model_config=DefaultModelConfig(fcnet_hiddens=[64, 64]))
        .debugging(seed=seed)
        .build_algo()
    )


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env-id", default="GTMStallRecoveryLongitudinal-v0")
    ap.add_argument("--num-env-runners", type=int, default=2)
    ap.add_argument("--num-envs", type=int, default=8, help="aircraft per env runner")
    ap.add_argument("--iterations", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    ray.init(include_dashboard=False)  # or RAY_ADDRESS=... for an existing cluster
    algo = build(args.env_id, args.num_env_runners, args.num_envs, args.seed)
    for i in range(args.iterations):
        r = algo.train()
        ret = r["env_runners"].get("episode_return_mean", float("nan"))
        print(
            f"iteration {i + 1}: {r['num_env_steps_sampled_lifetime']} steps, "
            f"episode return {ret:.2f}"
        )
    algo.stop()


if __name__ == "__main__":
    main()
