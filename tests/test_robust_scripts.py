"""benchmarks/stochastic_recoveries.py (its recoveries are flights of the env itself) and
benchmarks/perturbation_failures.py (the drawn parameters it compares)."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

from gtm_gym.envs import perturbation as pert
from tests.script_util import ROOT, load_script

pytest.importorskip("stable_baselines3")
POLICY = ROOT / "agents" / "pretrained" / "full"


def test_best_stochastic_flight_replays_to_its_recovery(tmp_path):
    if not (POLICY / "model.zip").is_file():
        pytest.skip("no pretrained full policy")
    mod = load_script("benchmarks/stochastic_recoveries.py")
    suite = ROOT / "configs" / "benchmarks" / "full_robust_still_air.yaml"
    out = tmp_path / "r.json"
    args = ["--suite", str(suite), "--seeds", "0", "--policy", str(POLICY), "--rollouts", "3"]
    assert mod.main([*args, "--out", str(out)]) == 0
    row = json.loads(out.read_text())["starts"]["0"][str(POLICY)]
    # the policy's own (deterministic) flight recovers this start (gtm-eval on the suite)
    assert row["deterministic"] == "success"
    assert 0 <= row["recovered"] <= 3
    if not row["recovered"]:
        pytest.skip("no stochastic flight recovered seed 0 (nothing to replay)")
    # the certificate: the stored actions, flown open loop from the same start, recover
    env = gym.make(
        "GTMStallRecovery-v0", scenario="mixed", randomize="strong", sensor_noise="moderate"
    )
    env.reset(seed=0)
    for a in np.array(row["best_actions"]):
        _, _, term, trunc, info = env.step(a)
        if term or trunc:
            break
    m = info["episode_metrics"]
    assert m["recovered"]
    # the same flight (the stored loss is rounded to the millimetre)
    assert round(m["altitude_loss_m"], 3) == row["least_loss_m"]


def test_bad_seeds_refused(capsys):
    mod = load_script("benchmarks/stochastic_recoveries.py")
    args = ["--suite", "configs/benchmarks/full.yaml", "--seeds", "a", "--policy", "x"]
    assert mod.main(args) == 2
    assert "--seeds must be comma-separated integers" in capsys.readouterr().err


def test_perturbation_failures_reads_the_drawn_parameters():
    mod = load_script("benchmarks/perturbation_failures.py")
    kw = {"randomize": "strong"}
    eps = [{"seed": s, "recovered": s % 2 == 0, "scenario": "stall"} for s in range(4)]
    results = {"env_id": "GTMStallRecovery-v0", "env_kwargs": kw, "episodes": {"stall": eps}}
    keys, x, failed = mod.positions(results)
    assert failed.tolist() == [False, True, False, True]
    env = gym.make("GTMStallRecovery-v0", scenario="stall", **kw)
    _, info = env.reset(seed=3)
    lo, hi = pert.RANDOMIZE_PRESETS["strong"]["mass"]
    mass = info["perturbation"]["parameters"]["mass"]
    assert x[3, keys.index("mass")] == pytest.approx((mass - lo) / (hi - lo), rel=1e-12)
    assert np.all((x >= 0.0) & (x <= 1.0))
    with pytest.raises(ValueError, match="randomize"):
        mod.positions(dict(results, env_kwargs={}))


def _results(path, recovered: dict[int, bool], loss_m: dict[int, float] | None = None):
    eps = [{"seed": s, "recovered": ok} for s, ok in recovered.items()]
    for e in eps if loss_m else []:
        e["altitude_loss_m"] = loss_m[e["seed"]]
    path.write_text(json.dumps({"episodes": {"mixed": eps}}))
    return str(path)


def test_recovered_by_any_counts_the_union(tmp_path, capsys):
    mod = load_script("benchmarks/recovered_by_any.py")
    a = _results(tmp_path / "a.json", {0: True, 1: False, 2: False, 3: True})
    b = _results(tmp_path / "b.json", {0: False, 1: True, 2: False, 3: True})
    assert mod.main([a, b]) == 0
    out = capsys.readouterr().out
    assert "failed by all: [2]" in out
    assert "recovered by at least one: 3 of 4" in out
    assert "recovered by all" not in out  # no losses in these files
    # with losses: each file's mean over the starts both recover (3 only), not over its own
    a = _results(
        tmp_path / "a.json", {0: True, 1: False, 2: False, 3: True}, {0: 2, 1: 0, 2: 0, 3: 4}
    )
    b = _results(
        tmp_path / "b.json", {0: False, 1: True, 2: False, 3: True}, {0: 0, 1: 9, 2: 0, 3: 6}
    )
    assert mod.main([a, b]) == 0
    out = capsys.readouterr().out
    assert "recovered by all: 1; mean altitude loss over them:" in out
    assert f"{a}: 4.00 m" in out and f"{b}: 6.00 m" in out
    c = _results(tmp_path / "c.json", {0: True, 1: True})
    assert mod.main([a, c]) == 2
    assert "ran other starts" in capsys.readouterr().err


def test_gust_load_factor_is_linear_in_the_turbulence_intensity():
    """Trimmed flight held open loop: still air leaves nz at 1 g; the moderate preset (twice
    the light one's intensity, 30 against 15 kt) gives twice the nz spread, as a response
    that is linear in small gusts must (10 %: the 5 s open-loop drift and the nonlinearity)."""
    mod = load_script("benchmarks/gust_load_factor.py")
    light, moderate = (
        mod.gust_response("cunis2018", t, 40.0, 10, 5.0) for t in ("light", "moderate")
    )
    still = mod.gust_response("cunis2018", None, 40.0, 2, 5.0)
    assert still["nz_std_g"] < 1e-3 and still["nz_p99_excursion_g"] < 1e-3
    assert moderate["nz_std_g"] / light["nz_std_g"] == pytest.approx(2.0, rel=0.1)
    assert moderate["samples"] == 10 * 100  # no flight ended early


@pytest.mark.parametrize(
    "fit_file",
    [
        "stochastic_cunis2018.json",
        "stochastic_cunis2019.json",
        "stochastic_cunis2018_session16.json",
        "stochastic_cunis2019_session16.json",
    ],
)
def test_stored_turbulent_recoveries_replay(fit_file):
    """The stored turbulent-suite recoveries (benchmarks/results/robust_turbulent/, cited in
    the README) are certificates: each best flight, replayed open loop from its start in its
    suite's env (gusts, drawn aircraft, sensor noise), recovers with its stored loss."""
    import yaml

    data = json.loads((ROOT / "benchmarks/results/robust_turbulent" / fit_file).read_text())
    suite = yaml.safe_load((ROOT / data["suite"]).read_text())
    env = gym.make(suite["env_id"], scenario=data["scenario"], **suite["env_kwargs"])
    n = 0
    for seed, rows in data["starts"].items():
        for row in rows.values():
            if not row["recovered"]:
                assert row["best_actions"] is None or not row["best_actions"]
                continue
            env.reset(seed=int(seed))
            for a in np.array(row["best_actions"]):
                _, _, term, trunc, info = env.step(a)
                if term or trunc:
                    break
            m = info["episode_metrics"]
            assert m["recovered"], (seed, m["termination_reason"])
            assert round(m["altitude_loss_m"], 3) == row["least_loss_m"]
            n += 1
    assert n >= 1


def test_normal_force_pitch_rate_term_of_each_fit():
    """MODEL_NOTES 7b: C_Z,q_hat is -2196 on the 2018 fit and -37.8 on the 2019 fit at the
    35 m/s trim. The script's slopes, at high alpha too, keep those orders of magnitude, and
    on the 2018 fit a -5e-4 q_hat reverses the normal force (C_Z > 0) from 40 deg up."""
    mod = load_script("benchmarks/gust_load_factor.py")
    qhat = -5e-4
    for fit, lo, hi in (("cunis2018", 1000.0, 1e4), ("cunis2019", 10.0, 100.0)):
        for alpha, c0, cq in mod.normal_force(fit, qhat):
            assert c0 < -1.0  # lift up at every alpha without the rate
            assert lo < (cq - c0) / -qhat < hi, (fit, alpha)
            if fit == "cunis2018" and alpha >= 40:
                assert cq > 0.0
    # the slope at the 35 m/s trim: MODEL_NOTES' figures to 0.5 % (its trim is its own)
    _, slope_2018 = mod.normal_force_pitch_slope("cunis2018")
    _, slope_2019 = mod.normal_force_pitch_slope("cunis2019")
    assert slope_2018 == pytest.approx(-2196.0, rel=5e-3)
    assert slope_2019 == pytest.approx(-37.8, rel=5e-3)


def test_failure_states_groups_failures_by_reason(tmp_path, capsys):
    mod = load_script("benchmarks/failure_states.py")

    def ep(ok, reason, alpha, nz_min):
        return {
            "recovered": ok,
            "termination_reason": reason,
            "peak_alpha_deg": alpha,
            "nz_min": nz_min,
            "nz_max": 1.5,
            "duration_s": 3.0,
        }

    eps = [
        ep(True, "success", 10.0, 0.5),
        ep(False, "load_factor", 50.0, -1.1),
        ep(False, "load_factor", 60.0, -1.3),
        ep(False, "load_factor", 55.0, -1.2),
        ep(False, "overspeed", 3.0, 0.4),
    ]
    rows = mod.failure_states({"episodes": {"nose_high": eps}})["nose_high"]
    assert list(rows) == ["load_factor", "overspeed"]  # most frequent first
    assert rows["load_factor"]["count"] == 3
    assert rows["load_factor"]["peak_alpha_deg"] == (50.0, 55.0, 60.0)
    assert rows["load_factor"]["nz_min"] == (-1.3, -1.2, -1.1)
    path = tmp_path / "results.json"
    path.write_text(json.dumps({"policy": "p", "env_id": "e", "episodes": {"nose_high": eps}}))
    assert mod.main([str(path)]) == 0
    assert "nose_high: 5 episodes, 4 failures" in capsys.readouterr().out
    assert mod.main([str(tmp_path / "missing.json")]) == 2


def test_failure_states_prints_the_failed_starts(tmp_path, capsys):
    mod = load_script("benchmarks/failure_states.py")
    eps = [
        {"recovered": True, "termination_reason": "success", "seed": 0},
        {"recovered": False, "termination_reason": "load_factor", "seed": 7},
    ]
    results = {
        "env_id": "GTMStallRecoveryLongitudinal-v0",
        "env_kwargs": {"aero": "cunis2019"},
        "episodes": {"nose_low": eps},
    }
    (row,) = mod.failure_starts(results)["nose_low"]  # only the failure
    assert row["seed"] == 7 and row["reason"] == "load_factor"
    # a wings-level longitudinal start: flight path = pitch - alpha (to rounding); nose_low
    # draws a nose-down pitch and an airspeed inside the model's envelope
    assert row["gamma_deg"] == pytest.approx(row["theta_deg"] - row["alpha_deg"], abs=1e-9)
    assert row["theta_deg"] < -10.0 and 20.0 < row["V_mps"] < 70.0 and row["phi_deg"] == 0.0
    for e in eps:  # the table's other columns
        e.update(peak_alpha_deg=5.0, nz_min=0.5, nz_max=2.6, duration_s=0.2)
    path = tmp_path / "results.json"
    path.write_text(json.dumps({"policy": "p", **results}))
    assert mod.main([str(path), "--starts"]) == 0
    out = capsys.readouterr().out
    assert "nose_low: the failed episodes' starts" in out and f"{row['V_mps']:10.2f}" in out
    # every episode, recovered or not, with its altitude loss
    eps[0]["altitude_loss_m"] = 12.5
    rows = mod.failure_starts(results, every=True)["nose_low"]
    assert [(r["seed"], r["reason"]) for r in rows] == [(0, "success"), (7, "load_factor")]
    assert rows[0]["altitude_loss_m"] == 12.5 and np.isnan(rows[1]["altitude_loss_m"])
    path.write_text(json.dumps({"policy": "p", **results}))
    assert mod.main([str(path), "--all-starts"]) == 0
    out = capsys.readouterr().out
    assert "nose_low: the episodes' starts" in out and "     12.50" in out


def test_pitch_authority_of_each_fit_from_a_nose_high_start():
    """MODEL_NOTES 7b: the 2018 fit's pitch damping is 56 times the 2019 fit's at trim. From
    nose_high starts a held full push reaches a few deg/s nose down on 2018 (and ends on the
    load factor in the deep stall), tens of deg/s on 2019; a 9 deg/s pitch-up at 30 m/s adds
    more forward force than full thrust on 2018 (the q_hat terms of C_X), next to nothing on
    2019."""
    mod = load_script("benchmarks/pitch_authority.py")
    for seed in (0, 1):
        r18 = mod.push("cunis2018", seed, -1.0)
        r19 = mod.push("cunis2019", seed, -1.0)
        assert -10.0 < r18["q_min_first_s_dps"] < 0.0 and r18["end"] == "load_factor"
        assert r19["q_min_first_s_dps"] < -30.0
    env = gym.make(mod.ENV_ID)
    env.reset(seed=0)
    thrust_max_n = env.unwrapped.episode_model()[0].params.thrust_max_n  # 136.3 N
    fx18, _ = mod.pitch_up_force("cunis2018")
    fx19, _ = mod.pitch_up_force("cunis2019")
    assert fx18 > thrust_max_n
    assert abs(fx19) < 0.05 * thrust_max_n


def test_roll_authority_of_each_fit_from_level_trim(capsys):
    """MODEL_NOTES 7b: the 2018 fit's roll damping C_l,p_hat is 51 times the 2019 fit's at
    trim. Full aileron alone then rolls the 2018 aircraft at a few deg/s (10 s at 35 m/s:
    2.7 deg/s measured), the 2019 one at well over 100 deg/s; and on 2018 the pro-roll rudder
    (sideslip through the dihedral effect) rolls faster than the aileron."""
    mod = load_script("benchmarks/roll_authority.py")
    r18 = mod.roll("cunis2018", 35.0, 0.0, 10.0)
    r19 = mod.roll("cunis2019", 35.0, 0.0, 3.0)
    assert r18["end"] == "" and r18["t_s"] == pytest.approx(10.0)
    assert 1.0 < r18["rate_dps"] < 5.0
    assert r19["bank_1s_deg"] > 60.0 and r19["rate_dps"] > 100.0
    r18_rudder = max(
        (mod.roll("cunis2018", 35.0, z, 10.0) for z in (-1.0, 1.0)), key=lambda r: r["rate_dps"]
    )
    assert r18_rudder["rate_dps"] > 2.0 * r18["rate_dps"]
    assert mod.main(["--speeds", "35", "--seconds", "2"]) == 0
    assert "| cunis2018 | 35 | +0 |" in capsys.readouterr().out
    assert mod.main(["--speeds", "x"]) == 2
    assert "--speeds must be comma-separated numbers" in capsys.readouterr().err


def test_peak_airspeed_of_a_stored_oracle_recovery(capsys):
    # nose_low seed 0 of the 2018 longitudinal oracle rides the overspeed limit (75 m/s) less
    # its 1 mm/s node margin; its replay loses the stored replay altitude; the shipped policy
    # recovers the same start below the limit
    mod = load_script("benchmarks/peak_airspeed.py")
    folder = ROOT / "benchmarks/results/oracle_longitudinal"
    policy = str(ROOT / "agents/pretrained/longitudinal")
    limit, rows = mod.peaks(folder, "nose_low", [policy], {0})
    assert limit == 75.0 and [r["seed"] for r in rows] == [0]
    stored = next(
        r
        for r in json.loads((folder / "oracle.json").read_text())["results"]
        if r["scenario"] == "nose_low" and r["seed"] == 0
    )
    o, p = rows[0]["oracle"], rows[0]["policies"][0]
    assert o["loss_m"] == pytest.approx(stored["replay_altitude_loss_m"], abs=1e-9)
    assert limit - 0.01 < o["peak_mps"] <= limit
    assert p["recovered"] and p["peak_mps"] < limit
    # the printout: the near-limit count, and a policy compared with itself changes nothing
    assert mod.main([str(folder), "--scenario", "nose_low", "--seeds", "0"]) == 0
    assert "within 0.5 m/s of the limit: 1 of 1" in capsys.readouterr().out
    args = [str(folder), "--scenario", "nose_low", "--seeds", "0", "--policy", policy]
    assert mod.main([*args, "--policy", policy]) == 0
    assert "+0.00 to +0.00 m/s (median +0.00), loss +0.0% to +0.0%; loses more on seeds none" in (
        capsys.readouterr().out
    )
    assert mod.main([str(folder), "--scenario", "spiral"]) == 2  # no stored spiral starts


def test_result_scripts_name_an_unreadable_input(tmp_path, capsys):
    """The scripts that read a gtm-eval results.json, an oracle folder, a metrics.csv or a
    policy answer a missing or broken one with a one-line error naming it (exit 2), not a
    traceback (and plot_metrics writes no PNG then)."""
    bad = tmp_path / "results.json"
    bad.write_text("{")
    for script in ("recovered_by_any", "perturbation_failures"):
        mod = load_script(f"benchmarks/{script}.py")
        for path in (tmp_path / "none.json", bad):
            assert mod.main([str(path)]) == 2, (script, path)
            assert f"{script}: error: cannot read {path}" in capsys.readouterr().err
    mod = load_script("benchmarks/robust_validation.py")
    assert mod.main([str(tmp_path / "none")]) == 2
    assert "model file not found" in capsys.readouterr().err
    mod = load_script("benchmarks/peak_airspeed.py")
    assert mod.main([str(tmp_path / "none"), "--scenario", "stall"]) == 2
    assert f"peak_airspeed: error: {tmp_path / 'none'}" in capsys.readouterr().err
    folder = str(ROOT / "benchmarks/results/oracle_longitudinal")
    args = [folder, "--scenario", "nose_low", "--seeds", "0", "--policy", str(tmp_path / "p")]
    assert mod.main(args) == 2
    assert "--policy: model file not found" in capsys.readouterr().err
    from agents import plot_metrics

    assert plot_metrics.main([str(tmp_path / "none.csv"), str(tmp_path / "x.png")]) == 2
    assert "no such file" in capsys.readouterr().err
    (tmp_path / "m.csv").write_text("a,b\n1,2\n")
    assert plot_metrics.main([str(tmp_path / "m.csv"), str(tmp_path / "x.png")]) == 2
    assert "has no 'timesteps' column" in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()
