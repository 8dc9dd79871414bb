"""Random-action episodes on the native vector env: endings by reason and peak metrics.

Run: ``.venv/bin/python benchmarks/fuzz.py [--episodes 2000] [--num-envs 256]
[--actions uniform,bang,held] [--ids full,longitudinal] [--scenarios all]``.

For every id, scenario and action kind it runs at least ``--episodes`` whole episodes
(SAME_STEP autoresets, seeded) and prints one row: episodes, the share of each
termination reason (``non_finite`` in its own column, with its count), and the extremes
over all episodes of the episode metrics (nz_min, nz_max, peak alpha) and of the terminal
observation (largest absolute entry). Action kinds: ``uniform`` (independent uniform
draws in [-1, 1] each step), ``bang`` (each entry -1 or +1, redrawn each step) and
``held`` (one uniform draw per episode, held). Not a speed benchmark.
"""

from __future__ import annotations

import argparse
import collections
import math
import time

import gymnasium as gym
import numpy as np

import gtm_gym  # noqa: F401  (registers the ids)
from gtm_gym.envs import scenarios
from gtm_gym.envs.layout import END_NAMES

IDS = {"full": "GTMStallRecovery-v0", "longitudinal": "GTMStallRecoveryLongitudinal-v0"}


def run(
    env_id: str, variant: str, scenario: str, kind: str, episodes: int, num_envs: int, seed: int
) -> dict:
    """Endings and extremes of at least ``episodes`` episodes."""
    venv = gym.make_vec(
        env_id,
        num_envs=num_envs,
        vectorization_mode="vector_entry_point",
        scenario=scenario,
        parallel=False,
        autoreset_mode="same_step",
    )
    rng = np.random.default_rng(seed)
    venv.reset(seed=seed)
    shape = venv.action_space.shape
    held = rng.uniform(-1.0, 1.0, shape)
    reasons: collections.Counter = collections.Counter()
    peaks = {
        "nz_min": math.inf,
        "nz_max": -math.inf,
        "peak_alpha_deg": -math.inf,
        "final_obs_abs": 0.0,
        "reward_min": math.inf,
    }
    n = 0
    while n < episodes:
        if kind == "uniform":
            a = rng.uniform(-1.0, 1.0, shape)
        elif kind == "bang":
            a = np.where(rng.random(shape) < 0.5, -1.0, 1.0)
        else:
            a = held
        _, rew, term, trunc, info = venv.step(a)
        if not np.all(np.isfinite(rew)):
            raise AssertionError(f"{env_id} {scenario} {kind}: non-finite reward")
        peaks["reward_min"] = min(peaks["reward_min"], float(rew.min()))
        done = np.flatnonzero(term | trunc)
        if done.size:
            m = info["final_info"]["episode_metrics"]
            for i in done:
                reasons[m["termination_reason"][i]] += 1
                peaks["nz_min"] = min(peaks["nz_min"], m["nz_min"][i])
                peaks["nz_max"] = max(peaks["nz_max"], m["nz_max"][i])
                peaks["peak_alpha_deg"] = max(peaks["peak_alpha_deg"], m["peak_alpha_deg"][i])
            fo = info["final_obs"][done]
            peaks["final_obs_abs"] = max(peaks["final_obs_abs"], float(np.abs(fo).max()))
            n += done.size
            if kind == "held":
                held[done] = rng.uniform(-1.0, 1.0, (done.size, shape[1]))
    venv.close()
    return {"episodes": n, "reasons": reasons, **peaks}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=2000, help="per id, scenario and kind")
    ap.add_argument("--num-envs", type=int, default=256)
    ap.add_argument("--actions", default="uniform,bang,held")
    ap.add_argument("--ids", default="full,longitudinal")
    ap.add_argument("--scenarios", default="all")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    t0 = time.perf_counter()
    print(
        "| id | scenario | actions | episodes | non_finite | endings (share) "
        "| nz min | nz max | peak alpha deg | max abs final obs | min reward |"
    )
    print("|---|---|---|---:|---:|---|---:|---:|---:|---:|---:|")
    total = collections.Counter()
    n_total = 0
    for variant in args.ids.split(","):
        for name in scenarios.available():
            if args.scenarios != "all" and name not in args.scenarios.split(","):
                continue
            if variant not in scenarios.load(name).variants:
                continue
            for kind in args.actions.split(","):
                r = run(IDS[variant], variant, name, kind, args.episodes, args.num_envs, args.seed)
                n = r["episodes"]
                n_total += n
                total.update(r["reasons"])
                ends = ", ".join(
                    f"{k} {v / n:.1%}" for k, v in r["reasons"].most_common() if k != "non_finite"
                )
                nf = r["reasons"].get("non_finite", 0)
                print(
                    f"| {variant} | {name} | {kind} | {n} | {nf} ({nf / n:.2%}) | {ends} "
                    f"| {r['nz_min']:.3g} | {r['nz_max']:.3g} | {r['peak_alpha_deg']:.3g} "
                    f"| {r['final_obs_abs']:.3g} | {r['reward_min']:.3g} |",
                    flush=True,
                )
    nf = total.get("non_finite", 0)
    print(
        f"\n{n_total} episodes in {time.perf_counter() - t0:.0f} s; non_finite {nf} "
        f"({nf / max(n_total, 1):.3%}); by reason: "
        + ", ".join(f"{k} {v}" for k, v in total.most_common())
    )
    assert set(total) <= set(END_NAMES)


if __name__ == "__main__":
    main()
