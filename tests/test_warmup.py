"""``gtm-gym warmup``: every kernel the environments call is compiled by it."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from gtm_gym import warmup as wu
from gtm_gym.cli import main


def test_warmup_lists_the_kernels_and_leaves_nothing_to_compile(capsys):
    assert main(["warmup"]) == 0
    out = capsys.readouterr().out
    for name in (
        "envs.core.env_step:",
        "envs.core.env_step_parallel:",
        "envs.core.observe:",
        "dynamics.kernels.full_step:",
        "dynamics.kernels.long_step:",
        "aero.kernel.eval_batch:",
    ):
        assert f"gtm_gym.{name}" in out
    assert "kernels ready in" in out
    before = {k: len(d.signatures) for k, d in wu._dispatchers().items()}
    # other options and both ids afterwards: no kernel gains a signature (nothing left to
    # compile on a worker's first step)
    for env_id in wu.IDS:
        env = gym.make(
            env_id,
            action_mode="delta",
            observation="sensor",
            blend_width_deg=2.0,
            surface_lag=False,
            engine_lag=False,
            scenario="deep_stall",
        )
        env.reset(seed=1)
        env.step(np.zeros(env.action_space.shape, np.float32))
        venv = gym.make_vec(env_id, 3, vectorization_mode="vector_entry_point", info="minimal")
        venv.reset(seed=1)
        venv.step(np.zeros(venv.action_space.shape))
    after = {k: len(d.signatures) for k, d in wu._dispatchers().items()}
    assert after == before


def test_prefixed_id_resolves_in_a_fresh_process():
    """Gymnasium has no env plugin entry point, so a process that never imported gtm_gym
    resolves the id through its module prefix (what an RLlib env runner or a spawned async
    worker does); the plain id is unknown there."""
    import subprocess
    import sys

    code = (
        "import gymnasium as gym\n"
        "from gymnasium.error import NameNotFound\n"
        "try:\n"
        "    gym.make('GTMStallRecoveryLongitudinal-v0')\n"
        "    print('plain resolved')\n"
        "except NameNotFound:\n"
        "    print('plain unknown')\n"
        "env = gym.make('gtm_gym:GTMStallRecoveryLongitudinal-v0')\n"
        "print(env.reset(seed=0)[0].shape)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=600
    ).stdout.split("\n")
    assert out[:2] == ["plain unknown", "(11,)"]
