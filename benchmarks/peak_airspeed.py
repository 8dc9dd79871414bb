"""Peak airspeed per start: the oracle's stored recoveries replayed through ``gym.make``, and
policies flown from the same starts. How close each flies to the overspeed limit (on the 2018
longitudinal nose_low starts the oracle rides it; agents/pretrained/README.md).

Run: ``python benchmarks/peak_airspeed.py benchmarks/results/oracle_longitudinal --scenario
nose_low [--policy P [--policy Q ...]] [--seeds 0,13]``. Prints one row per start the oracle
recovers (its start airspeed and pitch, the oracle's loss and peak airspeed, then each
policy's outcome, loss and peak airspeed with its time), the count of oracle recoveries within
0.5 m/s of the limit, and for each policy after the first, over the starts both it and the
first recover: its peak airspeed minus the first's (range and median) and its loss change
(range, and the starts where it loses more).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

from gtm_gym.policies import PolicyLoadError

try:  # a checkout (PYTHONPATH=.): its own agents/ first, not an older installed copy
    from agents import oracle
    from agents.evaluate import resolve_policy, with_policy_observation
except ImportError:  # installed: the repository's agents/ folder is the package gtm_gym_agents
    from gtm_gym_agents import oracle
    from gtm_gym_agents.evaluate import resolve_policy, with_policy_observation

NEAR_LIMIT_MPS = 0.5


def _peak(flown: dict) -> dict:
    """Outcome, loss and peak airspeed (with its time) of a replay or a policy's flight."""
    tr, m = flown["trajectory"], flown["metrics"]
    i = int(np.argmax(tr["V_mps"]))
    return {
        "recovered": bool(m["recovered"]),
        "reason": m["termination_reason"],
        "loss_m": float(m["altitude_loss_m"]),
        "peak_mps": float(tr["V_mps"][i]),
        "peak_t_s": float(tr["t"][i]),
    }


def peaks(
    folder: str | Path, scenario: str, policies: list[str], seeds: set[int] | None = None
) -> tuple[float, list[dict]]:
    """The overspeed limit and, per stored oracle recovery of ``scenario`` (seed order): its
    start airspeed and pitch, the oracle's :func:`_peak` and each policy's (``policies``)."""
    stored = json.loads((Path(folder) / "oracle.json").read_text(encoding="utf-8"))
    kw = oracle.suite_env_kwargs(stored["command"])
    found = sorted(
        (
            r
            for r in stored["results"]
            if r["scenario"] == scenario
            and r["outcome"] == "found"
            and (seeds is None or int(r["seed"]) in seeds)
        ),
        key=lambda r: int(r["seed"]),
    )
    if not found:
        return float("nan"), []
    env_id = found[0]["env_id"]
    env = gym.make(env_id, **kw)
    limit = float(env.unwrapped.setup.cfg["failure"]["overspeed_mps"])
    env.close()
    flyers = []
    for p in policies:
        # each policy flies with its training run's observation arguments, as in gtm-eval
        pkw = with_policy_observation(p, kw)
        predict, norm, _ = resolve_policy(p, env_id, pkw)
        flyers.append((predict, norm, pkw))
    rows = []
    for r in found:
        seed = int(r["seed"])
        rp = oracle.replay(env_id, scenario, seed, np.asarray(r["actions"]), kw)
        rows.append(
            {
                "seed": seed,
                "start_V_mps": float(rp["trajectory"]["V_mps"][0]),
                "start_theta_deg": float(rp["trajectory"]["theta_deg"][0]),
                "oracle": _peak(rp),
                "policies": [
                    _peak(oracle.fly_policy(pr, nm, env_id, scenario, seed, pkw))
                    for pr, nm, pkw in flyers
                ],
            }
        )
    return limit, rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", help="folder with oracle.json (gtm-oracle --out)")
    ap.add_argument("--scenario", required=True)
    ap.add_argument(
        "--policy",
        action="append",
        default=[],
        help="run dir, policy dir or model.zip (repeatable)",
    )
    ap.add_argument("--seeds", help="comma-separated subset of the stored starts")
    a = ap.parse_args(argv)
    try:
        seeds = {int(s) for s in a.seeds.split(",")} if a.seeds else None
    except ValueError:
        ap.error(f"--seeds must be comma-separated integers, got {a.seeds!r}")
    try:
        limit, rows = peaks(a.results, a.scenario, a.policy, seeds)
    except (OSError, ValueError, KeyError) as e:
        print(f"peak_airspeed: error: {a.results}: {e}", file=sys.stderr)
        return 2
    except PolicyLoadError as e:
        print(f"peak_airspeed: error: --policy: {e}", file=sys.stderr)
        return 2
    if not rows:
        print(f"no stored recoveries of scenario {a.scenario!r} in {a.results}", file=sys.stderr)
        return 2
    print(f"overspeed limit {limit:.3f} m/s; {a.scenario}, {len(rows)} oracle recoveries")
    for row in rows:
        o = row["oracle"]
        line = (
            f"seed {row['seed']} (start {row['start_V_mps']:.1f} m/s, pitch "
            f"{row['start_theta_deg']:.1f} deg): oracle {o['loss_m']:.2f} m, peak "
            f"{o['peak_mps']:.3f} m/s"
        )
        for name, p in zip(a.policy, row["policies"], strict=True):
            line += (
                f"; {name}: {p['reason']} {p['loss_m']:.2f} m, peak {p['peak_mps']:.3f} m/s "
                f"at {p['peak_t_s']:.2f} s"
            )
        print(line)
    near = sum(r["oracle"]["peak_mps"] > limit - NEAR_LIMIT_MPS for r in rows)
    print(f"oracle recoveries within {NEAR_LIMIT_MPS} m/s of the limit: {near} of {len(rows)}")
    for k, name in enumerate(a.policy[1:], start=1):
        both = [r for r in rows if r["policies"][0]["recovered"] and r["policies"][k]["recovered"]]
        if not both:
            print(f"{name} against {a.policy[0]}: no start both recover")
            continue
        dv = [r["policies"][k]["peak_mps"] - r["policies"][0]["peak_mps"] for r in both]
        # relative to the first's loss, floored at 1 m (as the oracle ratios are)
        dl = [
            (r["policies"][k]["loss_m"] - r["policies"][0]["loss_m"])
            / max(r["policies"][0]["loss_m"], 1.0)
            for r in both
        ]
        more = [r["seed"] for r, d in zip(both, dl, strict=True) if d > 0]
        print(
            f"{name} against {a.policy[0]} on the {len(both)} starts both recover: peak airspeed "
            f"{min(dv):+.2f} to {max(dv):+.2f} m/s (median {statistics.median(dv):+.2f}), loss "
            f"{min(dl):+.1%} to {max(dl):+.1%}; loses more on seeds {more or 'none'}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
