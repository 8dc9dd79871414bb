"""TorchRL takes the env as it is: GymEnv's argument probing, and its vector reader on the
native vector env in the modes it accepts (SAME_STEP, DISABLED; it refuses NEXT_STEP).

Needs torchrl (``pip install torchrl``; skipped otherwise).
"""

from __future__ import annotations

import gymnasium as gym
import pytest

pytest.importorskip("torchrl", reason="needs TorchRL: pip install torchrl")

import gtm_gym  # noqa: F401

LONG = "GTMStallRecoveryLongitudinal-v0"


def test_gym_env_probes_frameskip_and_builds():
    import torch
    from torchrl.envs import GymEnv
    from torchrl.envs.utils import check_env_specs

    torch.manual_seed(0)  # the rollout's random actions
    env = GymEnv(LONG)  # passes frameskip, falls back on the TypeError
    env.set_seed(0)  # and its upsets: an unseeded run can end an episode early
    check_env_specs(env)
    td = env.rollout(30)
    assert td["next", "observation"].shape == (30, 11)


@pytest.mark.parametrize("mode", ["same_step", "disabled"])
def test_gym_wrapper_reads_the_native_vector_env(mode):
    from torchrl.envs import GymWrapper

    venv = gym.make_vec(
        LONG,
        3,
        vectorization_mode="vector_entry_point",
        info="minimal",
        max_episode_seconds=1.0,
        autoreset_mode=mode,
    )
    import torch

    torch.manual_seed(0)  # random actions and upsets seeded: an early failure changes the count
    env = GymWrapper(venv)
    env.set_seed(0)
    td = env.rollout(45, break_when_any_done=False)
    done = td["next", "done"][..., 0]
    alt = venv.unwrapped.observation_names.index("altitude_change")
    assert int(done.sum()) == 6  # 1 s episodes, three envs, 45 steps
    # the last observation of each episode is its own (a reset observation has 0 altitude
    # change), and the step after starts the next episode from its reset observation
    assert (td["next", "observation"][..., alt][done] != 0).all()
    assert (td["observation"][:, 1:, alt][done[:, :-1]] == 0).all()
