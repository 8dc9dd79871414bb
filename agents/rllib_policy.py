"""A policy from an RLlib checkpoint: ``predict(obs_batch) -> actions`` (for gtm-eval).

Kept apart from :mod:`agents.rllib_train` so that :mod:`agents.evaluate` can load
checkpoints without importing the trainer (which imports it). Needs ``gtm-gym[rllib]``.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

RLLIB_MARKER = "rllib_checkpoint.json"  # written by RLlib in every algorithm checkpoint


def module_predict(module):
    """``predict(obs_batch) -> actions``: the mean action of an RLlib torch RLModule."""
    import torch

    def predict(obs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            out = module.forward_inference({"obs": torch.as_tensor(obs, dtype=torch.float32)})
        inputs = out["action_dist_inputs"].numpy()
        n = inputs.shape[-1] // 2  # a diagonal Gaussian: means, then log stds
        return np.clip(inputs[..., :n], -1.0, 1.0)

    return predict


def load_checkpoint_policy(path: str | os.PathLike):
    """``predict`` of the RLModule in an algorithm checkpoint directory (``checkpoint/``)."""
    from ray.rllib.core.rl_module.rl_module import RLModule

    p = Path(path)
    module = RLModule.from_checkpoint(
        p / "learner_group" / "learner" / "rl_module" / "default_policy"
    )
    return module_predict(module)
