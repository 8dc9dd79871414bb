"""CleanRL-style PPO (continuous actions) in one file, on the native vector env.

    python examples/cleanrl_ppo.py --total-timesteps 200000 --out runs/cleanrl

Torch only (``pip install 'gtm-gym[train]'``). The env is the native vector env in
Gymnasium's default autoreset mode NEXT_STEP, wrapped in Gymnasium's vector
``NormalizeObservation`` (which needs that mode). Under NEXT_STEP the step after an episode
end is the reset of that env, not a transition: it is masked out of the loss, and a time-limit
end bootstraps from the last observation, which that mode returns. Read top to bottom.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import torch
from gymnasium.wrappers.vector import NormalizeObservation
from torch import nn
from torch.distributions.normal import Normal

import gtm_gym  # noqa: F401  (registers the ids)


@dataclass
class Args:
    env_id: str = "GTMStallRecoveryLongitudinal-v0"
    """the environment id"""
    seed: int = 0
    """seed of torch, the env (env i gets seed + i) and the action sampling"""
    num_envs: int = 8
    """aircraft in the native vector env"""
    num_steps: int = 256
    """steps per env per rollout"""
    total_timesteps: int = 200_000
    """env steps in all"""
    learning_rate: float = 3e-4
    """Adam learning rate (linearly annealed to 0)"""
    gamma: float = 0.99
    """discount factor"""
    gae_lambda: float = 0.95
    """GAE lambda"""
    num_minibatches: int = 8
    """minibatches per epoch"""
    update_epochs: int = 10
    """epochs per rollout"""
    clip_coef: float = 0.2
    """PPO clip range"""
    ent_coef: float = 0.0
    """entropy bonus"""
    vf_coef: float = 0.5
    """value loss weight"""
    max_grad_norm: float = 0.5
    """gradient clipping"""
    out: str | None = None
    """file to save the policy and the observation statistics to (torch.save)"""


class Agent(nn.Module):
    def __init__(self, n_obs: int, n_act: int) -> None:
        super().__init__()

        def mlp(n_out: int, std: float) -> nn.Sequential:
            last = nn.Linear(64, n_out)
            nn.init.orthogonal_(last.weight, std)
            nn.init.zeros_(last.bias)
            return nn.Sequential(
                nn.Linear(n_obs, 64), nn.Tanh(), nn.Linear(64, 64), nn.Tanh(), last
            )

        self.critic = mlp(1, 1.0)
        self.actor_mean = mlp(n_act, 0.01)
        self.actor_logstd = nn.Parameter(torch.zeros(1, n_act))

    def value(self, x: torch.Tensor) -> torch.Tensor:
        return self.critic(x).squeeze(-1)

    def action_and_value(self, x: torch.Tensor, action: torch.Tensor | None = None):
        mean = self.actor_mean(x)
        dist = Normal(mean, self.actor_logstd.expand_as(mean).exp())
        if action is None:
            action = dist.sample()
        return action, dist.log_prob(action).sum(-1), dist.entropy().sum(-1), self.value(x)


def make_env(args: Args):
    venv = gym.make_vec(
        args.env_id, num_envs=args.num_envs, vectorization_mode="vector_entry_point", info="minimal"
    )
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    return NormalizeObservation(venv)


def train(args: Args) -> dict:
    """Train; returns the agent, the observation statistics and a few counts."""
    torch.manual_seed(args.seed)
    torch.set_num_threads(1)  # small networks: threads only contend with the env
    envs = make_env(args)
    n, T = args.num_envs, args.num_steps
    n_obs = envs.single_observation_space.shape[0]
    n_act = envs.single_action_space.shape[0]
    agent = Agent(n_obs, n_act)
    optimizer = torch.optim.Adam(agent.parameters(), lr=args.learning_rate, eps=1e-5)
    batch = n * T
    n_updates = max(1, args.total_timesteps // batch)
    obs_buf = torch.zeros((T, n, n_obs))
    act_buf = torch.zeros((T, n, n_act))
    logp_buf, rew_buf, done_buf, val_buf, valid_buf = (torch.zeros((T, n)) for _ in range(5))

    next_obs = torch.as_tensor(envs.reset(seed=args.seed)[0], dtype=torch.float32)
    prev_done = torch.zeros(n)  # ended at the previous step: this step is that env's reset
    episodes, masked, returns = 0, 0, []
    t0 = time.perf_counter()
    for update in range(n_updates):
        for g in optimizer.param_groups:
            g["lr"] = (1.0 - update / n_updates) * args.learning_rate
        for t in range(T):
            obs_buf[t] = next_obs
            valid_buf[t] = 1.0 - prev_done
            with torch.no_grad():
                action, logp, _, value = agent.action_and_value(next_obs)
            act_buf[t], logp_buf[t], val_buf[t] = action, logp, value
            obs, reward, term, trunc, infos = envs.step(action.numpy())
            next_obs = torch.as_tensor(obs, dtype=torch.float32)
            reward = torch.as_tensor(reward, dtype=torch.float32)
            if trunc.any():  # time limit: bootstrap from the last observation (NEXT_STEP)
                with torch.no_grad():
                    v_last = agent.value(next_obs)
                reward = reward + args.gamma * v_last * torch.as_tensor(trunc, dtype=torch.float32)
            rew_buf[t] = reward
            done = torch.as_tensor(term | trunc, dtype=torch.float32)
            done_buf[t] = done
            masked += int(prev_done.sum())
            prev_done = done
            if "_episode_metrics" in infos:
                episodes += int(infos["_episode_metrics"].sum())
        with torch.no_grad():  # GAE; a done step cuts the chain, a masked step is dropped
            next_value = agent.value(next_obs)
            adv = torch.zeros((T, n))
            last = torch.zeros(n)
            for t in reversed(range(T)):
                nv = next_value if t == T - 1 else val_buf[t + 1]
                nonterminal = 1.0 - done_buf[t]
                delta = rew_buf[t] + args.gamma * nv * nonterminal - val_buf[t]
                last = delta + args.gamma * args.gae_lambda * nonterminal * last
                adv[t] = last
            ret = adv + val_buf
        keep = valid_buf.reshape(-1) > 0
        b_obs, b_act = obs_buf.reshape(-1, n_obs)[keep], act_buf.reshape(-1, n_act)[keep]
        b_logp, b_adv = logp_buf.reshape(-1)[keep], adv.reshape(-1)[keep]
        b_ret = ret.reshape(-1)[keep]
        size = b_obs.shape[0]
        mb = max(1, size // args.num_minibatches)
        for _ in range(args.update_epochs):
            perm = torch.randperm(size)
            for start in range(0, size, mb):
                i = perm[start : start + mb]
                _, logp, ent, v = agent.action_and_value(b_obs[i], b_act[i])
                ratio = (logp - b_logp[i]).exp()
                a = b_adv[i]
                a = (a - a.mean()) / (a.std() + 1e-8) if a.numel() > 1 else a
                pg = torch.max(
                    -a * ratio, -a * ratio.clamp(1 - args.clip_coef, 1 + args.clip_coef)
                ).mean()
                v_loss = 0.5 * ((v - b_ret[i]) ** 2).mean()
                loss = pg - args.ent_coef * ent.mean() + args.vf_coef * v_loss
                optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), args.max_grad_norm)
                optimizer.step()
        returns.append(float(rew_buf.sum() / max(1, episodes)))
        print(
            f"update {update + 1}/{n_updates}: {(update + 1) * batch} steps, "
            f"{episodes} episodes, {(update + 1) * batch / (time.perf_counter() - t0):.0f} "
            f"steps/s, v_loss {v_loss.item():.3f}"
        )
    rms = envs.obs_rms
    result = {
        "agent": agent,
        "obs_mean": np.array(rms.mean),
        "obs_var": np.array(rms.var),
        "epsilon": envs.epsilon,
        "episodes": episodes,
        "masked_steps": masked,
        "steps": n_updates * batch,
    }
    if args.out:
        saved = {
            "state_dict": agent.state_dict(),
            "n_obs": n_obs,
            "n_act": n_act,
            "obs_mean": result["obs_mean"],
            "obs_var": result["obs_var"],
            "epsilon": envs.epsilon,
            "args": dataclasses.asdict(args),
        }
        torch.save(saved, args.out)
    envs.close()
    return result


def act(result: dict, obs: np.ndarray) -> np.ndarray:
    """The trained policy's mean action for raw observations (normalised as in training)."""
    x = (obs - result["obs_mean"]) / np.sqrt(result["obs_var"] + result["epsilon"])
    with torch.no_grad():
        mean = result["agent"].actor_mean(torch.as_tensor(x, dtype=torch.float32))
    return np.clip(mean.numpy(), -1.0, 1.0)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for f in dataclasses.fields(Args):
        ap.add_argument(
            "--" + f.name.replace("_", "-"),
            type=type(f.default) if f.default is not None else str,
            default=f.default,
        )
    train(Args(**vars(ap.parse_args(argv))))


if __name__ == "__main__":
    main()
