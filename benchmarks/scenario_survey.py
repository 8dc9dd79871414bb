"""What each scenario's draw looks like on each built-in fit.

For every scenario and both built-in aero models, draws N initial states the way ``reset`` does
(rejecting draws outside the envelope or the failure limits) and prints the rejection rate and
the ranges of the accepted upsets (speed, alpha, pitch, bank, flight path, rates), plus how many
of them are upsets by the FAA/ICAO definition (pitch > 25 deg, pitch < -10 deg, |bank| > 45 deg)
or stalled (alpha above the model's attached-flow boundary alpha0). Run::

    python benchmarks/scenario_survey.py [--n 500]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

import gtm_gym
from gtm_gym.envs import GTMStallRecoveryEnv, GTMStallRecoveryLongitudinalEnv
from gtm_gym.envs.scenarios import available, load
from gtm_gym.envs.setup import MAX_DRAWS

END_RUNNING = 0


def survey(env_cls, aero: str, scenario: str, n: int) -> dict:
    env = env_cls(aero=aero, scenario=scenario)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    tried, rows = 0, []
    for _ in range(n):
        for _ in range(MAX_DRAWS):
            ic = env._sampler.sample(rng, 1.0)
            tried += 1
            if env._start(ic) == END_RUNNING:
                break
        f = dict(zip(gtm_gym.envs.layout.G_NAMES, env._G[0].tolist(), strict=True))
        rows.append(
            (
                f["V_mps"],
                f["alpha_rad"],
                f["theta_rad"],
                f["phi_rad"],
                f["gamma_rad"],
                max(abs(f["p_rad_s"]), abs(f["q_rad_s"]), abs(f["r_rad_s"])),
            )
        )
    a = np.array(rows)
    alpha0 = env._setup.model.aero.alpha0
    upset = (
        (a[:, 2] > math.radians(25))
        | (a[:, 2] < math.radians(-10))
        | (np.abs(a[:, 3]) > math.radians(45))
    )
    return {
        "reject": 1.0 - n / tried,
        "V": (a[:, 0].min(), a[:, 0].max()),
        "alpha": np.degrees((a[:, 1].min(), a[:, 1].max())),
        "theta": np.degrees((a[:, 2].min(), a[:, 2].max())),
        "phi": np.degrees((np.abs(a[:, 3]).min(), np.abs(a[:, 3]).max())),
        "gamma": np.degrees((a[:, 4].min(), a[:, 4].max())),
        "rate": np.degrees(a[:, 5].max()),
        "upset": upset.mean(),
        "stalled": (a[:, 1] > alpha0).mean(),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=500, help="accepted draws per scenario and model")
    args = ap.parse_args()
    print(
        "| variant | scenario | model | rejected | V m/s | alpha deg | pitch deg | |bank| deg "
        "| gamma deg | max rate dps | upset | stalled |"
    )
    print("|---|---|---|---:|---|---|---|---|---|---:|---:|---:|")
    for variant, cls in (
        ("longitudinal", GTMStallRecoveryLongitudinalEnv),
        ("6-DoF", GTMStallRecoveryEnv),
    ):
        key = "longitudinal" if variant == "longitudinal" else "full"
        for sc in available():
            if key not in load(sc).variants or load(sc).mixture:
                continue
            for aero in ("cunis2018", "cunis2019"):
                r = survey(cls, aero, sc, args.n)

                def rng(k, r=r):
                    return f"{r[k][0]:.1f}..{r[k][1]:.1f}"

                print(
                    f"| {variant} | {sc} | {aero} | {100 * r['reject']:.1f} % | {rng('V')} | "
                    f"{rng('alpha')} | {rng('theta')} | {rng('phi')} | {rng('gamma')} | "
                    f"{r['rate']:.0f} | {100 * r['upset']:.0f} % | {100 * r['stalled']:.0f} % |"
                )


if __name__ == "__main__":
    main()
