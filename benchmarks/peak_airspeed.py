"""Peak airspeed per start: the oracle's stored recoveries replayed through ``gym.make``, and a
policy flown from the same starts. How close each flies to the overspeed limit (on the 2018
longitudinal nose_low starts the oracle rides it; agents/pretrained/README.md).

Run: ``python benchmarks/peak_airspeed.py benchmarks/results/oracle_longitudinal --scenario
nose_low [--policy agents/pretrained/longitudinal] [--seeds 0,13]``. Prints one row per start
the oracle recovers (oracle loss and peak airspeed, then the policy's outcome, loss and peak
airspeed with its time) and the count of oracle recoveries within 0.5 m/s of the limit.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # agents/ from a checkout

import gtm_gym  # noqa: F401  (registers the envs)
from agents.oracle import replay, suite_env_kwargs
from gtm_gym.policies import load_policy, observation_kwargs


def fly(
    policy, env_id: str, scenario: str, seed: int, env_kwargs: dict
) -> tuple[str, float, float, float]:
    """(termination reason, altitude loss m, peak airspeed m/s, its time s) of a policy's flight."""
    env = gym.make(env_id, scenario=scenario, **env_kwargs)
    obs, info = env.reset(seed=seed)
    v_peak, t_peak = info["flight"]["V_mps"], 0.0
    while True:
        obs, _, term, trunc, info = env.step(policy(obs[None])[0])
        if info["flight"]["V_mps"] > v_peak:
            v_peak, t_peak = info["flight"]["V_mps"], info["time_s"]
        if term or trunc:
            m = info["episode_metrics"]
            env.close()
            return m["termination_reason"], m["altitude_loss_m"], v_peak, t_peak


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", help="folder with oracle.json (gtm-oracle --out)")
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--policy", help="run dir, policy dir or model.zip")
    ap.add_argument("--seeds", help="comma-separated subset of the stored starts")
    a = ap.parse_args(argv)
    folder = Path(a.results)
    stored = json.loads((folder / "oracle.json").read_text(encoding="utf-8"))
    kw = suite_env_kwargs(stored["command"])
    rows = [r for r in stored["results"] if r["scenario"] == a.scenario and r["outcome"] == "found"]
    if a.seeds:
        keep = {int(s) for s in a.seeds.split(",")}
        rows = [r for r in rows if int(r["seed"]) in keep]
    if not rows:
        print(f"no stored recoveries of scenario {a.scenario!r} in {folder}", file=sys.stderr)
        return 2
    policy = load_policy(a.policy) if a.policy else None
    pol_kw = {**kw, **observation_kwargs(a.policy)} if a.policy else kw
    limit = float(gym.make(rows[0]["env_id"], **kw).unwrapped.setup.cfg["failure"]["overspeed_mps"])
    print(f"overspeed limit {limit:.3f} m/s; {a.scenario}, {len(rows)} oracle recoveries")
    near = 0
    for r in sorted(rows, key=lambda r: int(r["seed"])):
        seed = int(r["seed"])
        out = replay(r["env_id"], a.scenario, seed, np.asarray(r["actions"]), kw)
        v = out["trajectory"]["V_mps"]
        near += bool(v.max() > limit - 0.5)
        line = (
            f"seed {seed}: oracle {out['metrics']['altitude_loss_m']:.2f} m, peak {v.max():.3f} m/s"
        )
        if policy is not None:
            reason, loss, vp, tp = fly(policy, r["env_id"], a.scenario, seed, pol_kw)
            line += f"; policy {reason} {loss:.2f} m, peak {vp:.3f} m/s at {tp:.2f} s"
        print(line)
    print(f"oracle recoveries within 0.5 m/s of the limit: {near} of {len(rows)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
