"""Oracle vs policy: the results-table columns and trajectory plots from stored oracle results.

    python benchmarks/oracle_report.py benchmarks/results/oracle_longitudinal \\
        --policy agents/pretrained/longitudinal --plots 3

Reads ``oracle.json`` (written by ``gtm-oracle``), replays each stored oracle action
sequence through the env (a second, independent check of the stored data), runs the policy
(``gtm-eval``'s loader: ``model.zip`` with its ``vecnormalize.pkl``; or ``baseline``) and
the baseline on the same starts, prints the three table columns per scenario
(:func:`agents.oracle.compare`) and writes ``oracle_vs_<policy>_<scenario>_seed<N>.png``
plots (altitude, alpha, load factor, elevator) into the results folder.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

try:  # a checkout (PYTHONPATH=.): its own agents/ first, not an older installed copy
    from agents import oracle
    from agents.evaluate import atomic_write, resolve_policy
except ImportError:  # installed: the repository's agents/ folder is the package gtm_gym_agents
    from gtm_gym_agents import oracle
    from gtm_gym_agents.evaluate import atomic_write, resolve_policy


def policy_trajectory(
    predict, normalizer, env_id: str, scenario: str, seed: int, env_kwargs: dict
) -> dict:
    """One deterministic episode of a policy: metrics and per-step flight quantities."""
    env = gym.make(env_id, scenario=scenario, **env_kwargs)
    obs, info = env.reset(seed=seed)
    f = info["flight"]
    keys = ("t", "altitude_m", "alpha_deg", "nz", "eta_deg")
    tr = {k: [] for k in keys}

    def rec(t, f):
        for k, v in zip(
            keys,
            (
                t,
                f["altitude_m"],
                math.degrees(f["alpha_rad"]),
                f["nz_g"],
                math.degrees(f["eta_rad"]),
            ),
            strict=True,
        ):
            tr[k].append(v)

    rec(0.0, f)
    while True:
        o = obs[None, :]
        if normalizer is not None:
            o = normalizer(o)
        a = np.asarray(predict(o), dtype=np.float64).reshape(-1)
        obs, _, term, trunc, info = env.step(a)
        rec(info["time_s"], info["flight"])
        if term or trunc:
            break
    env.close()
    return {
        "metrics": info["episode_metrics"],
        "trajectory": {k: np.array(v) for k, v in tr.items()},
    }


def plot(path: Path, title: str, runs: dict[str, dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(4, 1, figsize=(7, 9), sharex=True)
    for (label, run), style in zip(runs.items(), ("-", "--", ":"), strict=False):
        tr, m = run["trajectory"], run["metrics"]
        end = "recovered" if m["recovered"] else m["termination_reason"]
        lab = f"{label}: {end}, loss {m['altitude_loss_m']:.1f} m"
        for ax, key in zip(axes, ("altitude_m", "alpha_deg", "nz", "eta_deg"), strict=True):
            ax.plot(tr["t"], tr[key], style, lw=1.2, label=lab if ax is axes[0] else None)
    for ax, lab in zip(
        axes,
        ("altitude (m)", "alpha (deg)", "load factor (g)", "elevator (deg, - nose up)"),
        strict=True,
    ):
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[2].axhline(2.5, color="k", lw=0.6)
    axes[-1].set_xlabel("time (s)")
    axes[0].legend(fontsize=7)
    axes[0].set_title(title, fontsize=9)
    fig.tight_layout()
    atomic_write(path, lambda f: fig.savefig(f, format="png", dpi=90), "wb")
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", help="folder with oracle.json (gtm-oracle --out)")
    ap.add_argument("--policy", default="agents/pretrained/longitudinal")
    ap.add_argument("--plots", type=int, default=2, help="plots per scenario (recovered starts)")
    args = ap.parse_args(argv)
    folder = Path(args.results)
    data = json.loads((folder / "oracle.json").read_text(encoding="utf-8"))
    rows = data["results"]
    if not rows:
        print("no results", file=sys.stderr)
        return 1
    env_id = rows[0]["env_id"]
    suite_kw = oracle.suite_env_kwargs(data.get("command", ""))
    predict, norm, desc = resolve_policy(args.policy, env_id, suite_kw)
    bpredict, _, _ = resolve_policy("baseline", env_id, suite_kw)
    policy_eps: dict[str, list] = {}
    base_eps: dict[str, list] = {}
    n_plots: dict[str, int] = {}
    for r in rows:
        sc, seed = r["scenario"], int(r["seed"])
        kw = dict(r.get("env_kwargs") or suite_kw)
        pol = policy_trajectory(predict, norm, env_id, sc, seed, kw)
        base = policy_trajectory(bpredict, None, env_id, sc, seed, kw)
        policy_eps.setdefault(sc, []).append(dict(pol["metrics"], seed=seed))
        base_eps.setdefault(sc, []).append(dict(base["metrics"], seed=seed))
        if r["found"]:
            rp = oracle.replay(env_id, sc, seed, np.array(r["actions"]), kw)
            same = rp["metrics"]["altitude_loss_m"] == r["replay_altitude_loss_m"]
            print(
                f"{sc} seed {seed}: stored replay loss {r['replay_altitude_loss_m']:.4f} m, "
                f"re-replayed {rp['metrics']['altitude_loss_m']:.4f} m "
                f"({'identical' if same else 'DIFFERENT'}); policy "
                f"{pol['metrics']['altitude_loss_m']:.1f} m "
                f"({pol['metrics']['termination_reason']}), baseline "
                f"{base['metrics']['altitude_loss_m']:.1f} m "
                f"({base['metrics']['termination_reason']})"
            )
            if n_plots.get(sc, 0) < args.plots:
                n_plots[sc] = n_plots.get(sc, 0) + 1
                plot(
                    folder / f"oracle_vs_policy_{sc}_seed{seed}.png",
                    f"{env_id} {sc} seed {seed}",
                    {
                        "oracle": {"trajectory": rp["trajectory"], "metrics": rp["metrics"]},
                        "shipped policy": pol,
                        "baseline": base,
                    },
                )
    for label, eps in (("policy " + desc, policy_eps), ("baseline", base_eps)):
        print(f"\n{label}")
        print(oracle.comparison_markdown(oracle.compare(rows, eps)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
