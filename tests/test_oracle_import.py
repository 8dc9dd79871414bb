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
