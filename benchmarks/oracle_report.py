"""Oracle vs policy: the results-table columns and trajectory plots from stored oracle results.

    python benchmarks/oracle_report.py benchmarks/results/oracle_longitudinal \\
        --policy agents/pretrained/longitudinal --plots 3
    python benchmarks/oracle_report.py benchmarks/results/oracle_full_cunis2019 \\
        --policy agents/pretrained/full_cunis2019 --plots 0 --table stall:0

``--table SCENARIO:SEED`` also prints the oracle's and the policy's flight from that start
every 0.25 s (altitude, alpha, load factor, bank and the actions), to see how they fly. Per
scenario it prints the mean altitude loss of both over the starts both recover.

Reads ``oracle.json`` (written by ``gtm-oracle``), replays each stored oracle action
sequence through the env (a second, independent check of the stored data), runs the policy
(``gtm-eval``'s loader: ``model.zip`` with its ``vecnormalize.pkl``; or ``baseline``) and
the baseline on the same starts, prints the three table columns per scenario
(:func:`agents.oracle.compare`) and writes ``oracle_vs_<policy>_<scenario>_seed<N>.png``
plots (altitude, alpha, load factor, elevator) into the results folder.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

from gtm_gym.policies import PolicyLoadError

try:  # a checkout (PYTHONPATH=.): its own agents/ first, not an older installed copy
    from agents import oracle
    from agents.evaluate import (
        ACTION_NAMES,
        atomic_write,
        resolve_policy,
        with_policy_observation,
    )
except ImportError:  # installed: the repository's agents/ folder is the package gtm_gym_agents
    from gtm_gym_agents import oracle
    from gtm_gym_agents.evaluate import (
        ACTION_NAMES,
        atomic_write,
        resolve_policy,
        with_policy_observation,
    )


def flight_table(runs: dict[str, dict], action_names: list[str], every: int = 5) -> str:
    """Markdown: each run's flight every ``every`` agent steps (state after the step, and
    the actions of that step); a run is :func:`agents.oracle.fly_policy`'s or
    :func:`agents.oracle.replay`'s result."""
    head = "| run | t (s) | altitude (m) | alpha (deg) | nz (g) | bank (deg) | "
    head += " | ".join(action_names) + " |"
    lines = [head, "|---" * (6 + len(action_names)) + "|"]
    for label, run in runs.items():
        tr, acts = run["trajectory"], run["actions"]
        for k in range(0, len(acts), every):
            cells = [f"{tr[key][k + 1]:.2f}" for key in ("t", "altitude_m", "alpha_deg", "nz")]
            cells.append(f"{tr['phi_deg'][k + 1]:.1f}")
            cells += [f"{x:+.2f}" for x in acts[k]]
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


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
    ap.add_argument(
        "--table",
        action="append",
        default=[],
        metavar="SCENARIO:SEED",
        help="print the oracle's and the policy's flight from this start (repeatable)",
    )
    args = ap.parse_args(argv)
    tables = set()
    for item in args.table:
        sc, sep, seed = item.partition(":")
        if not sep or not seed.isdigit():
            ap.error(f"--table expects SCENARIO:SEED, got {item!r}")
        tables.add((sc, int(seed)))
    folder = Path(args.results)
    try:
        data = oracle.read_folder(folder)
    except ValueError as e:
        print(f"oracle_report: cannot read {e}", file=sys.stderr)
        return 2
    rows = data["results"]
    if not rows:
        print("no results", file=sys.stderr)
        return 1
    env_id = rows[0]["env_id"]
    suite_kw = oracle.suite_env_kwargs(data.get("command", ""))
    # the policy flies with its training run's observation arguments (the physics is the
    # start's either way)
    policy_kw = with_policy_observation(args.policy, suite_kw)
    extra = {k: v for k, v in policy_kw.items() if k not in suite_kw}
    try:
        predict, norm, desc = resolve_policy(args.policy, env_id, policy_kw)
    except PolicyLoadError as e:
        print(f"oracle_report: --policy {args.policy}: {e}", file=sys.stderr)
        return 2
    bpredict, _, _ = resolve_policy("baseline", env_id, suite_kw)
    n_act = gym.make(env_id, **suite_kw).action_space.shape[0]
    action_names = ACTION_NAMES[n_act]
    policy_eps: dict[str, list] = {}
    base_eps: dict[str, list] = {}
    n_plots: dict[str, int] = {}
    both: dict[str, list] = {}  # (oracle, policy) altitude loss where both recover
    for r in rows:
        sc, seed = r["scenario"], int(r["seed"])
        kw = dict(r.get("env_kwargs") or suite_kw)
        pol = oracle.fly_policy(predict, norm, env_id, sc, seed, {**kw, **extra})
        base = oracle.fly_policy(bpredict, None, env_id, sc, seed, kw)
        policy_eps.setdefault(sc, []).append(dict(pol["metrics"], seed=seed))
        base_eps.setdefault(sc, []).append(dict(base["metrics"], seed=seed))
        if r["found"]:
            rp = oracle.replay(env_id, sc, seed, np.array(r["actions"]), kw)
            same = rp["metrics"]["altitude_loss_m"] == r["replay_altitude_loss_m"]
            if rp["metrics"]["recovered"] and pol["metrics"]["recovered"]:
                both.setdefault(sc, []).append(
                    (rp["metrics"]["altitude_loss_m"], pol["metrics"]["altitude_loss_m"])
                )
            print(
                f"{sc} seed {seed}: stored replay loss {r['replay_altitude_loss_m']:.4f} m, "
                f"re-replayed {rp['metrics']['altitude_loss_m']:.4f} m "
                f"({'identical' if same else 'DIFFERENT'}); policy "
                f"{pol['metrics']['altitude_loss_m']:.1f} m "
                f"({pol['metrics']['termination_reason']}), baseline "
                f"{base['metrics']['altitude_loss_m']:.1f} m "
                f"({base['metrics']['termination_reason']})"
            )
            if (sc, seed) in tables:
                print(flight_table({"oracle": rp, "policy": pol}, action_names))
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
    for sc, pairs in both.items():
        o, q = np.mean(pairs, axis=0)
        print(
            f"{sc}: mean altitude loss over the {len(pairs)} starts both recover: oracle "
            f"{o:.1f} m, policy {q:.1f} m"
        )
    for label, eps in (("policy " + desc, policy_eps), ("baseline", base_eps)):
        print(f"\n{label}")
        print(oracle.comparison_markdown(oracle.compare(rows, eps)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
