"""``gtm-train --engine rllib``: PPO with Ray RLlib from the same training YAML.

    gtm-train --engine rllib --config configs/longitudinal_ppo.yaml --num-env-runners 2
    RAY_ADDRESS=ray://head:10001 gtm-train --engine rllib --config ...   # an existing cluster

Needs ``pip install 'gtm-gym[rllib]'``. Each env runner steps ``n_envs`` aircraft of the
native vector env (``gym_env_vectorize_mode="vector_entry_point"``, autoreset NEXT_STEP:
what RLlib assumes; SAME_STEP would make it store every next episode's reset observation as
the last observation of an episode). The env id goes to the runners with its module prefix
(``gtm_gym:...``), so they resolve it without importing the package first.

From the YAML: ``env_id``, ``env_kwargs``, ``n_envs`` (per runner), ``n_timesteps``,
``seed``, ``eval`` (the same fixed validation upsets and ``metrics.csv`` columns as the SB3
engine) and of ``hyperparams`` ``n_steps`` (x ``n_envs`` x runners = the train batch),
``batch_size``, ``n_epochs``, ``learning_rate`` (a number, or ``lin_X``: X, not annealed),
``gamma``, ``gae_lambda``, ``clip_range``, ``ent_coef`` and ``policy_kwargs.net_arch``
(``pi`` layers). Not used: ``normalize`` (RLlib's MeanStdFilter would have to be shipped
with the policy; the observations are already scaled) and other SB3-only keys.

The run directory gets ``config.yaml``, ``command.txt``, ``metrics.csv`` and ``checkpoint/``
(the best validation success, else the last), which ``gtm-eval --policy RUN_DIR`` evaluates.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from .evaluate import run_episodes, summarize
from .rllib_policy import module_predict


def _number(x) -> float:
    if isinstance(x, str) and x.startswith("lin_"):
        return float(x[4:])
    return float(x)


def ppo_config(cfg: dict, num_env_runners: int):
    """The RLlib ``PPOConfig`` for a training config."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

    hp = dict(cfg.get("hyperparams") or {})
    n_envs = int(cfg["n_envs"])
    runners = max(1, num_env_runners)
    batch = int(hp.get("n_steps", 256)) * n_envs * runners
    net = (hp.get("policy_kwargs") or {}).get("net_arch", [64, 64])
    hidden = list(net["pi"] if isinstance(net, dict) else net)
    env_id = cfg["env_id"] if ":" in cfg["env_id"] else f"gtm_gym:{cfg['env_id']}"
    return (
        PPOConfig()
        .environment(env_id, env_config=dict(cfg.get("env_kwargs") or {}))
        .env_runners(
            num_env_runners=num_env_runners,
            num_envs_per_env_runner=n_envs,
            gym_env_vectorize_mode="vector_entry_point",
        )
        .training(
            train_batch_size_per_learner=batch,
            minibatch_size=min(batch, int(hp.get("batch_size", 1024))),
            num_epochs=int(hp.get("n_epochs", 5)),
            lr=_number(hp.get("learning_rate", 3e-4)),
            gamma=float(hp.get("gamma", 0.99)),
            lambda_=float(hp.get("gae_lambda", 0.95)),
            clip_param=float(hp.get("clip_range", 0.2)),
            entropy_coeff=float(hp.get("ent_coef", 0.0)),
            use_kl_loss=False,
        )
        .rl_module(model_config=DefaultModelConfig(fcnet_hiddens=hidden, vf_share_layers=False))
        .debugging(seed=int(cfg.get("seed", 0)))
    )


def train(
    cfg: dict, run_dir: Path, write_metrics, num_env_runners: int = 2, log=print
) -> list[dict]:
    """Train until ``n_timesteps``; validation rows written by ``write_metrics(path, rows)``
    (``agents.train.write_metrics``, passed in: this module is imported by it)."""
    import ray

    run_dir.mkdir(parents=True, exist_ok=True)
    if not ray.is_initialized():  # RAY_ADDRESS (an existing cluster) is honoured by ray.init
        ray.init(
            include_dashboard=False,
            log_to_driver=False,
            runtime_env={"env_vars": {"NUMBA_NUM_THREADS": "1"}},
        )
    algo = ppo_config(cfg, num_env_runners).build_algo()
    ev = cfg["eval"]
    scenarios = ev.get("scenarios") or [cfg["env_kwargs"].get("scenario", "mixed")]
    seeds = (
        [int(x) for x in ev["seeds"]]
        if ev.get("seeds")
        else list(range(int(ev["seed"]), int(ev["seed"]) + int(ev["n_episodes"])))
    )
    env_kwargs = {k: v for k, v in (cfg.get("env_kwargs") or {}).items() if k != "scenario"}
    rows: list[dict] = []
    t0 = time.time()
    steps, next_eval, best = 0, int(ev["freq"]), -1.0
    ckpt = run_dir / "checkpoint"
    try:
        while steps < int(float(cfg["n_timesteps"])):
            result = algo.train()
            steps = int(result["num_env_steps_sampled_lifetime"])
            if steps >= next_eval or steps >= int(float(cfg["n_timesteps"])):
                next_eval += int(ev["freq"])
                predict = module_predict(algo.get_module())
                res = []
                for sc in scenarios:
                    res += run_episodes(predict, cfg["env_id"], sc, seeds, env_kwargs)
                s = summarize(res)
                rows.append(
                    {
                        "timesteps": steps,
                        "success_rate": s["success_rate"],
                        "mean_reward": s["mean_return"],
                        "mean_altitude_loss": s["altitude_loss_mean_m"],
                        "wall_s": round(time.time() - t0, 1),
                    }
                )
                write_metrics(run_dir / "metrics.csv", rows)
                log(f"{steps} steps: validation success {s['success_rate']:.0%}")
                if s["success_rate"] > best or not ckpt.exists():
                    best = max(best, s["success_rate"])
                    tmp = run_dir / "checkpoint.tmp"
                    algo.save_to_path(str(tmp.resolve()))
                    if ckpt.exists():
                        import shutil

                        shutil.rmtree(ckpt)
                    os.replace(tmp, ckpt)  # never a half-written checkpoint
    finally:
        algo.stop()
    return rows


def main(cfg: dict, run_dir: Path, num_env_runners: int, write_metrics) -> int:
    try:
        import ray  # noqa: F401
    except ImportError:
        print(
            "gtm-train: error: --engine rllib needs Ray RLlib: pip install 'gtm-gym[rllib]'",
            file=sys.stderr,
        )
        return 2
    if cfg.get("algo", "ppo") != "ppo":
        print("gtm-train: error: --engine rllib trains PPO only", file=sys.stderr)
        return 2
    rows = train(cfg, run_dir, write_metrics, num_env_runners)
    best = max((r["success_rate"] for r in rows), default=float("nan"))
    print(
        f"run dir: {run_dir}\nsteps: {rows[-1]['timesteps'] if rows else 0}; "
        f"best validation success {best:.0%}"
    )
    return 0
