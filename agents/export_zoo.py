"""Export a shipped policy (or a gtm-train run) to the RL Baselines3 Zoo's log layout.

    python -m agents.export_zoo agents/pretrained/longitudinal --out logs/
    python -m rl_zoo3.enjoy --algo ppo --env GTMStallRecoveryLongitudinal-v0 -f logs/ \\
        --gym-packages gtm_gym --exp-id 1

Writes ``<out>/<algo>/<env_id>_<exp_id>/<env_id>.zip`` and, in ``<env_id>/`` beside it,
``vecnormalize.pkl``, ``config.yml`` (``normalize`` set, so the Zoo loads the statistics;
without them the policy does not fly) and ``args.yml`` (the env_kwargs the policy was trained
with). Files are copied atomically.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import yaml

from .evaluate import atomic_write, atomic_write_text


def export(policy_dir: str | Path, out: str | Path, exp_id: int = 1) -> Path:
    """Export; returns the Zoo log directory (``<out>/<algo>/<env_id>_<exp_id>``)."""
    src = Path(policy_dir)
    cfg = yaml.safe_load((src / "config.yaml").read_text())
    model = src / "best_model.zip" if (src / "best_model.zip").is_file() else src / "model.zip"
    stats = src / (
        "best_vecnormalize.pkl" if model.name == "best_model.zip" else "vecnormalize.pkl"
    )
    if not model.is_file():
        raise FileNotFoundError(f"no model.zip or best_model.zip in {src}")
    env_id, algo = cfg["env_id"], cfg.get("algo", "ppo")
    log = Path(out) / algo / f"{env_id}_{exp_id}"
    sub = log / env_id
    sub.mkdir(parents=True, exist_ok=True)

    def copy(a: Path, b: Path) -> None:
        atomic_write(b, lambda f: f.write(a.read_bytes()), "wb")

    copy(model, log / f"{env_id}.zip")
    zoo_cfg = {
        "policy": cfg["hyperparams"].get("policy", "MlpPolicy"),
        "n_envs": cfg.get("n_envs"),
        "n_timesteps": cfg.get("n_timesteps"),
    }
    if cfg.get("normalize"):
        if not stats.is_file():
            raise FileNotFoundError(f"{src}: normalize is set but {stats.name} is missing")
        copy(stats, sub / "vecnormalize.pkl")
        zoo_cfg["normalize"] = "{'norm_obs': True, 'norm_reward': False}"
    atomic_write_text(sub / "config.yml", yaml.safe_dump(zoo_cfg, sort_keys=False))
    args = {
        "algo": algo,
        "env": env_id,
        "seed": cfg.get("seed"),
        "env_kwargs": dict(cfg.get("env_kwargs") or {}),
    }
    atomic_write_text(sub / "args.yml", yaml.safe_dump(args, sort_keys=False))
    return log


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m agents.export_zoo", description=__doc__.splitlines()[0]
    )
    ap.add_argument("policy", help="policy dir (model.zip + vecnormalize.pkl + config.yaml)")
    ap.add_argument("--out", default="logs", help="the Zoo's log folder (-f)")
    ap.add_argument("--exp-id", type=int, default=1)
    a = ap.parse_args(argv)
    try:
        log = export(a.policy, a.out, a.exp_id)
    except (OSError, KeyError, yaml.YAMLError) as e:
        print(f"export_zoo: error: {e}", file=sys.stderr)
        return 2
    print(f"exported to {log}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
