"""agents.make_results: the results cache and the oracle columns (no evaluation is run)."""

from __future__ import annotations

import json

from agents import make_results, oracle
from agents.evaluate import load_suite
from gtm_gym.policies import policy_sha256

SUITE = "configs/benchmarks/longitudinal.yaml"


def _report(suite: dict, recovered: bool, loss_m: float) -> dict:
    eps = {
        sc: [
            {"seed": sd, "recovered": recovered, "altitude_loss_m": loss_m, "scenario": sc}
            for sd in seeds
        ]
        for sc, seeds in suite["scenarios"].items()
    }
    return {"env_id": suite["env_id"], "env_kwargs": {}, "summary": {}, "episodes": eps}


CODE = "nominalfingerprint perturbedfingerprint"


def _stamp(run_dir, code=CODE):
    (run_dir / make_results.FINGERPRINT_FILE).write_text(code + "\n")


def test_load_cached_only_for_the_same_suite(tmp_path, monkeypatch):
    monkeypatch.setattr(make_results, "trajectory_fingerprints", lambda: CODE)
    suite = load_suite(make_results.ROOT / SUITE)
    rep = dict(_report(suite, True, 10.0), policy_sha256="baseline")
    (tmp_path / "results.json").write_text(json.dumps(rep))
    _stamp(tmp_path)
    assert make_results.load_cached(tmp_path, suite, "baseline") is not None
    other = dict(suite, scenarios=dict(suite["scenarios"], stall=[1, 2, 3]))
    assert make_results.load_cached(tmp_path, other, "baseline") is None  # other seeds
    kwargs = dict(suite, env_kwargs={"aero": "cunis2019"})
    assert make_results.load_cached(tmp_path, kwargs, "baseline") is None
    assert make_results.load_cached(tmp_path / "missing", suite, "baseline") is None


def test_load_cached_only_for_the_same_policy_files(tmp_path, monkeypatch):
    """A report made with other policy files (a retrained model.zip or its normalisation),
    or with no fingerprint at all (an older gtm-eval), is not reused."""
    monkeypatch.setattr(make_results, "trajectory_fingerprints", lambda: CODE)
    suite = load_suite(make_results.ROOT / SUITE)
    pol = tmp_path / "policy"
    pol.mkdir()
    (pol / "model.zip").write_bytes(b"model one")
    (pol / "vecnormalize.pkl").write_bytes(b"stats one")
    run = tmp_path / "run"
    run.mkdir()
    rep = _report(suite, True, 10.0)
    (run / "results.json").write_text(json.dumps(rep))
    _stamp(run)
    assert make_results.load_cached(run, suite, str(pol)) is None  # no fingerprint recorded
    rep["policy_sha256"] = policy_sha256(pol)
    (run / "results.json").write_text(json.dumps(rep))
    assert make_results.load_cached(run, suite, str(pol)) is not None
    assert make_results.load_cached(run, suite, "baseline") is None  # another policy
    (pol / "vecnormalize.pkl").write_bytes(b"stats two")
    assert make_results.load_cached(run, suite, str(pol)) is None
    (pol / "vecnormalize.pkl").write_bytes(b"stats one")
    (pol / "model.zip").write_bytes(b"model two")
    assert make_results.load_cached(run, suite, str(pol)) is None


def test_load_cached_only_for_the_same_numbers(tmp_path, monkeypatch):
    """A report made by code whose trajectories differ (another fingerprint), or with no
    fingerprint stamp, is not reused; the stamp is what evaluate_into writes."""
    suite = load_suite(make_results.ROOT / SUITE)
    rep = dict(_report(suite, True, 10.0), policy_sha256="baseline")
    (tmp_path / "results.json").write_text(json.dumps(rep))
    monkeypatch.setattr(make_results, "trajectory_fingerprints", lambda: CODE)
    assert make_results.load_cached(tmp_path, suite, "baseline") is None  # no stamp
    _stamp(tmp_path, "nominalfingerprint otherperturbed")
    assert make_results.load_cached(tmp_path, suite, "baseline") is None  # other numbers
    monkeypatch.setattr(make_results, "run_suite", lambda *a, **k: rep)
    make_results.evaluate_into("baseline", suite, tmp_path)
    assert make_results.load_cached(tmp_path, suite, "baseline") is not None
    monkeypatch.setattr(make_results, "trajectory_fingerprints", lambda: None)
    assert make_results.load_cached(tmp_path, suite, "baseline") is None  # cannot tell


def test_trajectory_fingerprints_are_the_scripts():
    """The stamp is the two fingerprints of benchmarks/trajectory_hash.py: on this code the
    golden ones (tests/test_golden_trajectory.py)."""
    from test_golden_trajectory import EXPECTED, EXPECTED_PERTURBED

    assert make_results.trajectory_fingerprints() == f"{EXPECTED} {EXPECTED_PERTURBED}"


def test_oracle_table_states_its_coverage(tmp_path, monkeypatch):
    """Three oracle rows of 200 starts: the table says 3 of 200 and partial, the columns are
    the policy's over the oracle's recovered starts, and a recovery that is a guess's flight
    is counted as such (nose_low seed 1: the policy's 30 m over its own 30 m = 1)."""
    rows = [
        {
            "env_id": "GTMStallRecoveryLongitudinal-v0",
            "scenario": "nose_low",
            "seed": 0,
            "outcome": oracle.FOUND,
            "found": True,
            "source": "ipopt",
            "replay_altitude_loss_m": 20.0,
            "status": "Solve_Succeeded",
        },
        {
            "env_id": "GTMStallRecoveryLongitudinal-v0",
            "scenario": "nose_low",
            "seed": 1,
            "outcome": oracle.FOUND,
            "found": True,
            "source": "policy_guess",
            "replay_altitude_loss_m": 30.0,
            "status": "Maximum_Iterations_Exceeded",
        },
        {
            "env_id": "GTMStallRecoveryLongitudinal-v0",
            "scenario": "stall",
            "seed": 3,
            "outcome": oracle.NONE_FOUND,
            "found": False,
            "source": "",
            "replay_altitude_loss_m": float("nan"),
            "status": "Maximum_Iterations_Exceeded",
        },
    ]
    oracle._write_results(tmp_path, rows, {}, "gtm-oracle --suite x --out y")
    monkeypatch.setattr(
        make_results,
        "ORACLE_DATA",
        {("longitudinal", "cunis2018"): (str(tmp_path / "oracle.csv"), SUITE)},
    )
    suite = load_suite(make_results.ROOT / SUITE)
    reports = {
        ("longitudinal", "cunis2018", "policy 2018"): _report(suite, True, 30.0),
        ("longitudinal", "cunis2018", "baseline"): _report(suite, False, 99.0),
    }
    text = "\n".join(make_results.oracle_table(reports))
    assert "3 of 200 starts" in text and "partial" in text
    # ratios 30/20 and 30/30: mean 1.25, the bootstrap's interval spans the two; Wilson for
    # 2 of 2 and 0 of 2; the mean losses over the two starts, policy / oracle
    assert (
        "| nose_low | 2 of 50 | 100% (2; 1 a guess's flight) | 100% [34%, 100%] "
        "| 1.25 [1.00, 1.50] | 30.0 / 25.0 | 0% [0%, 66%] | - |"
    ) in text
    assert "| stall | 1 of 50 | 0% (0) | - | - | - | - | - |" in text
    assert "| deep_stall | 0 of 50 |" in text


def test_oracle_rows_of_a_later_folder_replace_its_scenarios(tmp_path, monkeypatch):
    """Two oracle folders for one (variant, fit): the second's scenarios replace the first's
    rows of those scenarios (all its seeds), the other scenarios stay; a missing file is
    skipped."""
    a, b = tmp_path / "a", tmp_path / "b"

    def row(sc, seed, loss):
        return {
            "scenario": sc,
            "seed": seed,
            "outcome": oracle.FOUND,
            "found": True,
            "source": "ipopt",
            "replay_altitude_loss_m": loss,
            "status": "Solve_Succeeded",
            "env_id": "GTMStallRecovery-v0",
        }

    oracle._write_results(a, [row("stall", 0, 1.0), row("spiral", 0, 9.0)], {}, "gtm-oracle x")
    oracle._write_results(b, [row("spiral", 1, 5.0), row("spiral", 2, 6.0)], {}, "gtm-oracle y")
    monkeypatch.setattr(make_results, "ROOT", tmp_path)
    rows = make_results.oracle_rows(("a/oracle.csv", "b/oracle.csv", "missing/oracle.csv"))
    got = sorted((r["scenario"], int(r["seed"]), float(r["replay_altitude_loss_m"])) for r in rows)
    assert got == [("spiral", 1, 5.0), ("spiral", 2, 6.0), ("stall", 0, 1.0)]
    assert len(make_results.oracle_rows("a/oracle.csv")) == 2
