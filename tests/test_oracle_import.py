"""benchmarks/oracle_import.py's summary: the coverage figures the oracle page quotes."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_summary_counts_outcomes_per_scenario_and_wall_time():
    spec = importlib.util.spec_from_file_location(
        "oracle_import", ROOT / "benchmarks" / "oracle_import.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    rows = [
        {"scenario": "stall", "outcome": "found", "wall_time_s": 10.0},
        {"scenario": "nose_low", "outcome": "found", "wall_time_s": 2.0},
        {"scenario": "nose_low", "outcome": "infeasible_by_probe", "wall_time_s": 30.0},
    ]
    assert mod.summary(rows).splitlines() == [
        "nose_low: 1 found, 1 infeasible_by_probe",
        "stall: 1 found",
        "wall time: 42 s over 3 starts, median 10.0 s, mean 14.0 s per start",
    ]


def test_report_replays_on_the_suites_fit():
    """oracle_report.py replays each stored row with the env arguments of the suite its
    command names (the rows do not repeat them): the corrected fit's rows on cunis2019."""
    spec = importlib.util.spec_from_file_location(
        "oracle_report", ROOT / "benchmarks" / "oracle_report.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    cmd = "gtm-oracle --suite configs/benchmarks/longitudinal_cunis2019.yaml --out x --jit"
    assert mod.suite_env_kwargs(cmd, ROOT) == {"aero": "cunis2019"}
    assert mod.suite_env_kwargs(cmd.replace("_cunis2019", ""), ROOT) == {}
    assert mod.suite_env_kwargs("gtm-oracle --out x", ROOT) == {}
