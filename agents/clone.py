"""Behaviour cloning from oracle recoveries: fine-tune a PPO policy's mean towards the oracle.

Run: ``python -m agents.clone RUN --demos DEMOS [DEMOS ...] --out OUT``, where each
``DEMOS`` is a ``gtm-oracle --out`` folder (``oracle.json``: the least-loss action sequence
of every start it recovered). Then ``gtm-eval --policy OUT ...``, or ``gtm-train --resume
OUT ...`` to go on with PPO from the clone. ``--report`` instead of ``--out`` only measures:
the policy's loss and saturation on the demonstrations (below), fitting and writing nothing.

What it does:

1. Every recovered start is replayed through ``gym.make`` (the suite's env arguments, with the
   observation arguments of RUN's training), and the observation before each of the oracle's
   actions is kept: the demonstrations are (observation, oracle action) pairs on the oracle's
   own flights.
2. Anchors: RUN's policy flies ``--anchor-episodes`` episodes of its own training scenario
   (deterministically, seeds from ``--anchor-seed``), and its mean action at every step is
   kept. Cloning only the demonstrations would change the policy wherever they say nothing;
   the anchors hold it where it already works.
3. The actor (``mlp_extractor.policy_net`` and ``action_net``) is trained by Adam on
   ``demo_loss + anchor_weight * anchor_loss``, each the mean squared error between the
   policy's mean action and the target, in the env's [-1, 1] action units. A target at a
   bound (the oracle's idle throttle is -1) is one-sided: a mean beyond it is what the env's
   clip makes of it anyway, so it costs nothing. The value network, ``log_std`` and the
   observation statistics are left as they are (a PPO resume refits the value network).

The policy cloned is the one ``gtm-eval --policy RUN`` flies: ``best_model.zip`` where the
folder has one, else ``model.zip``. ``OUT`` is RUN's folder without its ``best_*`` files
(they would be the uncloned policy, and evaluation prefers them), with the new ``model.zip``
and ``clone.json``: the command, the demonstration folders and starts used, and the two
losses before and after (the anchors' ``null`` without anchors), and per action the policy's
mean action (before the env's clip) over the demonstrations' states, before and after,
against the targets', and the share of those states where the mean lies past a bound the
target is not at (``policy_saturated_*``: there the clip hides every change of the mean, and
PPO's noise rarely reaches past it). Where RUN was itself cloned, its ``clone.json``
travels on under ``earlier_clones`` (oldest first), so a folder keeps its whole lineage.
Every file is written atomically. Same inputs and ``--seed``, same clone.

What it was for, and what it did (agents/pretrained/README.md, eighteenth session): PPO's
Gaussian policy can hold a mean far past an action bound (the longitudinal cunis2019 policy's
throttle averaged 2.9 over the nose_low demonstrations' states: full throttle through the
dive, where the oracle idles), and its noise then never reaches the other actions. Cloning
the throttle alone moved that mean inside the box, and a PPO resume from the clone learnt the
steep, fast nose_low corner (63 % -> 97 %). Cloning the elevator of the oracle's flights hurt
every time: they ride the load-factor limit, and the copy's errors cross it.
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: The policy's targets are action units in [-1, 1]; a target within this of a bound counts
#: as at the bound (the oracle's idle throttle is -0.999998: its box bound less IPOPT's margin).
BOUND_TOLERANCE = 1e-3
#: How much a mean past the action box's bound counts beyond it (see :func:`_action_error_sq`).
BEYOND_BOUND_SLOPE = 0.1


class CloneError(ValueError):
    """A bad argument or input folder, with the field and what is allowed."""


@dataclass
class Samples:
    """Normalised observations and target actions (one row each)."""

    obs: np.ndarray
    actions: np.ndarray


def _positive(name: str, value: float, whole: bool = False, zero: bool = False) -> None:
    ok = math.isfinite(value) and (value >= 0 if zero else value > 0)
    if whole:
        ok = ok and float(value).is_integer()
    if not ok:
        what = "a whole number" if whole else "a finite number"
        bound = ">= 0" if zero else "> 0"
        raise CloneError(f"clone: {name} must be {what} {bound}, got {value}")


def demonstrations(
    folders: list[str | Path],
    run: str | Path,
    normalizer,
    first_steps: int | None = None,
    scenarios: list[str] | None = None,
) -> tuple[Samples, list[dict]]:
    """(observation, oracle action) pairs of every recovered start in ``folders`` (of the
    ``scenarios`` given, as the results name them), the observations normalised by
    ``normalizer`` (``None``: raw), only the first ``first_steps`` of each flight if given;
    and one entry per start used (folder, scenario, seed, number of actions)."""
    import gymnasium as gym

    from .evaluate import with_policy_observation
    from .oracle import CUSTOM, suite_env_kwargs

    obs_rows: list[np.ndarray] = []
    act_rows: list[np.ndarray] = []
    used: list[dict] = []
    for folder in folders:
        path = Path(folder) / "oracle.json"
        if not path.is_file():
            raise CloneError(f"clone: --demos {folder} has no oracle.json (a gtm-oracle --out)")
        data = json.loads(path.read_text(encoding="utf-8"))
        suite_kw = suite_env_kwargs(data.get("command", ""))
        for r in data.get("results", []):
            if not r.get("found") or (scenarios is not None and r["scenario"] not in scenarios):
                continue
            kw = with_policy_observation(run, dict(r.get("env_kwargs") or suite_kw))
            if r["scenario"] not in (None, CUSTOM):
                kw["scenario"] = r["scenario"]
            env = gym.make(r["env_id"], **kw)
            obs, _ = env.reset(seed=int(r["seed"]))
            actions = np.asarray(r["actions"], dtype=np.float64)[:first_steps]
            for k, a in enumerate(actions):
                obs_rows.append(np.asarray(obs, dtype=np.float64))
                act_rows.append(a)
                obs, _, terminated, truncated, _ = env.step(a.astype(np.float32))
                if terminated or truncated:
                    actions = actions[: k + 1]
                    break
            env.close()
            used.append(
                {
                    "folder": str(folder),
                    "scenario": r["scenario"],
                    "seed": int(r["seed"]),
                    "n_actions": int(len(actions)),
                }
            )
    if not obs_rows:
        raise CloneError(f"clone: no recovered start in --demos {' '.join(map(str, folders))}")
    obs_all = np.stack(obs_rows)
    if normalizer is not None:
        obs_all = normalizer(obs_all)
    return Samples(obs_all.astype(np.float32), np.stack(act_rows).astype(np.float32)), used


def anchors(
    model, normalizer, env_id: str, env_kwargs: dict, n_episodes: int, seed: int
) -> Samples:
    """The policy's own deterministic flights on its training scenario: the normalised
    observation and its mean action (clipped to the action box) at every step of
    ``n_episodes`` episodes, seeds ``seed, seed + 1, ...``, flown in lockstep."""
    import gymnasium as gym

    envs = [gym.make(env_id, **env_kwargs) for _ in range(n_episodes)]
    obs = np.stack([e.reset(seed=seed + i)[0] for i, e in enumerate(envs)]).astype(np.float64)
    live = np.ones(n_episodes, dtype=bool)
    obs_rows, act_rows = [], []
    while live.any():
        idx = np.flatnonzero(live)
        x = obs[idx] if normalizer is None else normalizer(obs[idx])
        # SB3's predict already clips a Box action to the space, the env's [-1, 1]
        a, _ = model.predict(np.asarray(x, dtype=np.float32), deterministic=True)
        obs_rows.append(np.asarray(x, dtype=np.float32))
        act_rows.append(a.astype(np.float32))
        for j, i in enumerate(idx):
            o, _, terminated, truncated, _ = envs[i].step(a[j])
            obs[i] = o
            if terminated or truncated:
                live[i] = False
    for e in envs:
        e.close()
    return Samples(np.concatenate(obs_rows), np.concatenate(act_rows))


def _at_bounds(target):
    """Masks of the targets at the upper and at the lower action bound."""
    return target >= 1.0 - BOUND_TOLERANCE, target <= -1.0 + BOUND_TOLERANCE


def _action_error_sq(mean, target):
    """Mean squared error between the action the env flies (the mean clipped to the box) and
    the target, with one-sided targets at the bounds. Beyond a bound the mean still feels
    :data:`BEYOND_BOUND_SLOPE` of its distance (the clip alone has no gradient there, and a
    saturated mean would never move; at full slope a mean far past the bound, as PPO's
    throttle at 3-4, would outweigh every other error)."""
    import torch

    clipped = mean.clamp(-1.0, 1.0)
    err = (clipped - target) + BEYOND_BOUND_SLOPE * (mean - clipped)
    at_hi, at_lo = _at_bounds(target)
    err = torch.where(at_hi & (err > 0), torch.zeros_like(err), err)
    err = torch.where(at_lo & (err < 0), torch.zeros_like(err), err)
    return (err**2).mean()


def fit(
    model,
    demos: Samples,
    anchor: Samples,
    *,
    epochs: int,
    lr: float,
    anchor_weight: float,
    batch_size: int,
    seed: int,
) -> dict:
    """Train the actor of the SB3 PPO ``model`` in place; the losses and the demonstration
    statistics (``policy_mean_action_*``, ``policy_saturated_*``) before and after."""
    import torch

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    policy = model.policy
    params = list(policy.mlp_extractor.policy_net.parameters()) + list(
        policy.action_net.parameters()
    )
    opt = torch.optim.Adam(params, lr=lr)
    d_obs, d_act = torch.as_tensor(demos.obs), torch.as_tensor(demos.actions)
    a_obs, a_act = torch.as_tensor(anchor.obs), torch.as_tensor(anchor.actions)

    def mean_action(x):
        latent = policy.mlp_extractor.forward_actor(
            policy.extract_features(x, policy.pi_features_extractor)
        )
        return policy.action_net(latent)

    def snapshot() -> dict:
        """The losses and, per action over the demonstrations' states, the policy's mean
        action before the env's clip to [-1, 1] (a mean far past a bound is one PPO's noise
        never moves off it) and the share of states where that mean is past a bound the
        target is not at (the clip hides every change of the mean there): one pass."""
        with torch.no_grad():
            m = mean_action(d_obs)
            at_hi, at_lo = _at_bounds(d_act)
            past = ((m > 1.0) & ~at_hi) | ((m < -1.0) & ~at_lo)
            anchor_loss = float(_action_error_sq(mean_action(a_obs), a_act)) if len(a_obs) else None
            return {
                "demo_loss": float(_action_error_sq(m, d_act)),
                "anchor_loss": anchor_loss,
                "policy_mean_action": [round(float(v), 4) for v in m.mean(0)],
                "policy_saturated": [round(float(v), 4) for v in past.float().mean(0)],
            }

    before = snapshot()
    n_d, n_a = len(d_obs), len(a_obs)
    # one pass over the demonstrations per epoch, each batch with anchors in the same share
    n_batches = max(1, math.ceil(n_d / batch_size))
    a_batch = max(1, math.ceil(n_a / n_batches))
    policy.train()
    for _ in range(epochs):
        d_perm, a_perm = rng.permutation(n_d), rng.permutation(n_a)
        for b in range(n_batches):
            di = torch.as_tensor(d_perm[b * batch_size : (b + 1) * batch_size])
            ai = torch.as_tensor(a_perm[b * a_batch : (b + 1) * a_batch])
            loss = _action_error_sq(mean_action(d_obs[di]), d_act[di])
            if len(ai) and anchor_weight > 0:
                loss = loss + anchor_weight * _action_error_sq(mean_action(a_obs[ai]), a_act[ai])
            opt.zero_grad()
            loss.backward()
            opt.step()
    policy.eval()
    after = snapshot()
    return {
        "demo_loss_before": before["demo_loss"],
        "anchor_loss_before": before["anchor_loss"],
        "demo_loss_after": after["demo_loss"],
        "anchor_loss_after": after["anchor_loss"],
        "policy_mean_action_before": before["policy_mean_action"],
        "policy_mean_action_after": after["policy_mean_action"],
        "target_mean_action": [round(float(v), 4) for v in d_act.mean(0)],
        "policy_saturated_before": before["policy_saturated"],
        "policy_saturated_after": after["policy_saturated"],
    }


def clone(
    run: str | Path,
    demos: list[str | Path],
    out: str | Path | None,
    *,
    epochs: int = 50,
    lr: float = 1e-4,
    anchor_weight: float = 1.0,
    anchor_episodes: int = 200,
    anchor_seed: int = 50000,
    batch_size: int = 256,
    seed: int = 0,
    actions: list[str] | None = None,
    first_steps: int | None = None,
    scenarios: list[str] | None = None,
    command: str = "",
) -> dict:
    """Clone the oracle's demonstrations into RUN's PPO policy, writing the result to ``out``
    (see the module docstring); returns what ``clone.json`` holds."""
    import torch

    from gtm_gym.policies import load_policy, model_path, run_config

    from .evaluate import ACTION_NAMES, atomic_write_text
    from .train import save_model

    for name, value, whole, zero in (
        ("--epochs", epochs, True, False),
        ("--lr", lr, False, False),
        ("--anchor-weight", anchor_weight, False, True),
        ("--anchor-episodes", anchor_episodes, True, True),
        ("--batch-size", batch_size, True, False),
        ("--first-steps", 1 if first_steps is None else first_steps, True, False),
    ):
        _positive(name, float(value), whole, zero)
    run = Path(run)
    if out is None:  # --report: the statistics before any fit; nothing fitted or written
        epochs, anchor_episodes = 0, 0
    else:
        out = Path(out)
    if not run.is_dir():
        raise CloneError(f"clone: RUN {run} is not a run or policy folder")
    if out is not None and out.exists():
        raise CloneError(f"clone: --out {out} exists (choose a new folder)")
    earlier = run / "clone.json"  # read before the work, so a bad one stops it first
    try:
        prev = json.loads(earlier.read_text(encoding="utf-8")) if earlier.is_file() else None
    except ValueError as e:
        raise CloneError(f"clone: RUN {run} has an unreadable clone.json ({e})") from None
    cfg = run_config(model_path(run))
    if cfg.get("algo", "ppo") != "ppo":
        raise CloneError(f"clone: RUN {run} is a {cfg.get('algo')} run; only ppo is supported")
    loaded = load_policy(run, training=True)  # its model is saved and trained on
    model = loaded.model
    env_id = cfg.get("env_id")
    if not isinstance(env_id, str):
        raise CloneError(f"clone: RUN {run} has no env_id in its config.yaml")
    torch.set_num_threads(1)  # the same clone on any machine (and a small network)
    demo, used = demonstrations(demos, run, loaded.normalizer, first_steps, scenarios)
    if demo.obs.shape[1:] != model.observation_space.shape:
        raise CloneError(
            f"clone: the demonstrations' observations have shape {demo.obs.shape[1:]}, "
            f"RUN's policy takes {model.observation_space.shape}"
        )
    names = ACTION_NAMES[demo.actions.shape[1]]
    cloned = list(names) if actions is None else list(actions)
    for name in cloned:
        if name not in names:
            raise CloneError(f"clone: --actions {name!r} is not one of {', '.join(names)}")
    keep = [k for k, name in enumerate(names) if name not in cloned]
    if keep:  # those actions keep the policy's own at the demonstrations' states
        own, _ = model.predict(demo.obs, deterministic=True)
        demo.actions[:, keep] = np.clip(own[:, keep], -1.0, 1.0)
    kw = dict(cfg.get("env_kwargs") or {})
    anchor = (
        anchors(model, loaded.normalizer, env_id, kw, anchor_episodes, anchor_seed)
        if anchor_episodes
        else Samples(
            np.zeros((0,) + demo.obs.shape[1:], np.float32),
            np.zeros((0,) + demo.actions.shape[1:], np.float32),
        )
    )
    stats = fit(
        model,
        demo,
        anchor,
        epochs=epochs,
        lr=lr,
        anchor_weight=anchor_weight,
        batch_size=batch_size,
        seed=seed,
    )
    record = {
        "command": command,
        "run": str(run),
        "demos": [str(d) for d in demos],
        "actions_cloned": cloned,
        "first_steps": first_steps,
        "scenarios": scenarios,
        "n_demo_samples": int(len(demo.obs)),
        "n_anchor_samples": int(len(anchor.obs)),
        "starts": used,
        **stats,
    }
    if out is None:
        return record
    if prev is not None:
        record["earlier_clones"] = [*prev.pop("earlier_clones", []), prev]
    tmp = out.with_name(out.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    shutil.copytree(
        run, tmp, ignore=shutil.ignore_patterns("best_*", ".lock", "*.tmp", "clone.json")
    )
    save_model(model, tmp / "model.zip")
    atomic_write_text(tmp / "clone.json", json.dumps(record, indent=1))
    tmp.rename(out)
    return record


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "run", help="PPO run or policy folder (config.yaml, model.zip, vecnormalize.pkl)"
    )
    ap.add_argument("--demos", nargs="+", required=True, help="gtm-oracle --out folders")
    ap.add_argument("--out", help="new folder for the cloned policy")
    ap.add_argument(
        "--report",
        action="store_true",
        help="only print the policy's loss and saturation on the demonstrations (no fit, "
        "nothing written, no --out)",
    )
    ap.add_argument("--epochs", type=int, default=50, help="passes over the demonstrations")
    ap.add_argument("--lr", type=float, default=1e-4, help="Adam's learning rate")
    ap.add_argument(
        "--anchor-weight", type=float, default=1.0, help="weight of the anchors' loss (0: none)"
    )
    ap.add_argument(
        "--anchor-episodes", type=int, default=200, help="own-policy episodes for the anchors"
    )
    ap.add_argument("--anchor-seed", type=int, default=50000, help="first anchor episode's seed")
    ap.add_argument("--batch-size", type=int, default=256, help="demonstrations per step")
    ap.add_argument("--seed", type=int, default=0, help="shuffling and torch seed")
    ap.add_argument(
        "--scenarios",
        help="comma-separated scenarios whose demonstrations are cloned, as the oracle's "
        "results name them (default: all)",
    )
    ap.add_argument(
        "--first-steps",
        type=int,
        help="clone only the first N steps of each demonstration (default: all): where the "
        "policy's flight still is the oracle's",
    )
    ap.add_argument(
        "--actions",
        help="comma-separated actions to clone (default: all); the others keep the "
        "policy's own at the demonstrations' states",
    )
    args = ap.parse_args(argv)
    if (args.out is None) != args.report:
        ap.error("give --out (to clone) or --report (to only measure), not both or neither")
    from gtm_gym.policies import PolicyLoadError

    command = "python -m agents.clone " + shlex.join(sys.argv[1:] if argv is None else argv)
    try:
        rec = clone(
            args.run,
            args.demos,
            args.out,
            epochs=args.epochs,
            lr=args.lr,
            anchor_weight=args.anchor_weight,
            anchor_episodes=args.anchor_episodes,
            anchor_seed=args.anchor_seed,
            batch_size=args.batch_size,
            seed=args.seed,
            actions=None if args.actions is None else args.actions.split(","),
            first_steps=args.first_steps,
            scenarios=None if args.scenarios is None else args.scenarios.split(","),
            command=command,
        )
    except (CloneError, PolicyLoadError) as e:
        print(e, file=sys.stderr)
        return 2
    if args.report:
        from .evaluate import ACTION_NAMES

        names = ACTION_NAMES[len(rec["policy_saturated_before"])]
        print(
            f"{rec['n_demo_samples']} demonstration steps from {len(rec['starts'])} starts; "
            f"demo loss {rec['demo_loss_before']:.4g}; per action: policy mean / target mean, "
            "share of states with the mean past a bound the target is not at"
        )
        for k, name in enumerate(names):
            print(
                f"  {name:9s} {rec['policy_mean_action_before'][k]:7.3f} / "
                f"{rec['target_mean_action'][k]:7.3f}   {rec['policy_saturated_before'][k]:.1%}"
            )
        return 0
    anchors_said = (
        f", anchor loss {rec['anchor_loss_before']:.4g} -> {rec['anchor_loss_after']:.4g}"
        if rec["n_anchor_samples"]
        else ""
    )
    print(
        f"{rec['n_demo_samples']} demonstration steps from {len(rec['starts'])} starts, "
        f"{rec['n_anchor_samples']} anchor steps; demo loss {rec['demo_loss_before']:.4g} -> "
        f"{rec['demo_loss_after']:.4g}{anchors_said}; saturated share per action "
        f"{rec['policy_saturated_before']} -> {rec['policy_saturated_after']}; wrote {args.out}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
