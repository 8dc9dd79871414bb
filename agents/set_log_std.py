"""Set the exploration noise of a PPO run before resuming it: its policy's log standard deviations.

Run: ``python -m agents.set_log_std RUN_DIR --log-std -4.6 -3.0`` (one value per action
dimension, natural log of the Gaussian's standard deviation in action units), then
``gtm-train --resume RUN_DIR ...``. Only ``log_std`` changes in ``RUN_DIR/model.zip`` (the
network, the optimiser state and the step count stay); the file is replaced atomically.

Why: PPO learns its noise, and a policy trained with it learns a mean action that works under
that noise. Where the good actions lie on a knife edge (riding the 2.5 g limit out of a steep
dive on the corrected fit), the noise keeps the policy from learning the edge. Lowering it for
a fine-tuning phase let the longitudinal cunis2019 policy learn it (agents/pretrained/README.md).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

#: Allowed log standard deviations: std from 2e-9 (effectively deterministic) to e^2 (7.4,
#: wider than the whole [-1, 1] action range).
LOG_STD_RANGE = (-20.0, 2.0)


def set_log_std(run_dir: str | Path, log_std: list[float]) -> list[float]:
    """Replace the PPO policy's ``log_std`` in ``run_dir/model.zip`` by ``log_std`` (one value
    per action dimension); returns the previous values. ``ValueError`` for a wrong count or a
    value outside :data:`LOG_STD_RANGE`, ``FileNotFoundError`` without a model.zip."""
    import torch
    from stable_baselines3 import PPO

    from .train import save_model

    path = Path(run_dir) / "model.zip"
    if not path.is_file():
        raise FileNotFoundError(f"set_log_std: no model.zip in {run_dir}")
    lo, hi = LOG_STD_RANGE
    for k, v in enumerate(log_std):
        if not (math.isfinite(v) and lo <= v <= hi):
            raise ValueError(f"set_log_std: log_std[{k}] must be in [{lo}, {hi}], got {v}")
    from gtm_gym.policies import run_config

    algo = run_config(path).get("algo", "ppo")
    if algo != "ppo":
        raise ValueError(
            f"set_log_std: {run_dir} is a {algo} run; only a PPO policy has a log_std to set"
        )
    model = PPO.load(str(path), device="cpu")
    current = model.policy.log_std
    if len(log_std) != current.numel():
        raise ValueError(
            f"set_log_std: the policy has {current.numel()} action dimensions, "
            f"got {len(log_std)} log_std values"
        )
    before = [float(x) for x in current.detach().cpu()]
    with torch.no_grad():
        current.copy_(torch.tensor(log_std, dtype=current.dtype))
    save_model(model, path)
    return before


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run_dir", help="run directory with model.zip (a PPO model)")
    ap.add_argument(
        "--log-std",
        type=float,
        nargs="+",
        required=True,
        help="one value per action dimension (natural log of the standard deviation)",
    )
    args = ap.parse_args(argv)
    from gtm_gym.policies import PolicyLoadError

    try:
        before = set_log_std(args.run_dir, args.log_std)
    except (ValueError, FileNotFoundError, PolicyLoadError) as e:
        print(e, file=sys.stderr)
        return 2
    print(f"log_std {[round(b, 4) for b in before]} -> {args.log_std} in {args.run_dir}/model.zip")
    return 0


if __name__ == "__main__":
    sys.exit(main())
