"""gtm-eval records its evaluation episodes through the RerunRecorder."""

from __future__ import annotations

import json

import pytest
import yaml

pytest.importorskip("rerun", reason="rerun-sdk not installed (pip install 'gtm-gym[rerun]')")
pytest.importorskip("stable_baselines3", reason="training extra not installed")

from agents import evaluate as ev


def test_gtm_eval_writes_one_recording_per_scenario(tmp_path):
    suite = tmp_path / "suite.yaml"
    suite.write_text(
        yaml.safe_dump(
            {
                "env_id": "GTMStallRecoveryLongitudinal-v0",
                "env_kwargs": {},
                "scenarios": {"deep_stall": {"seeds": [0, 1]}, "stall": {"seeds": [2]}},
            }
        )
    )
    out = tmp_path / "out"
    rc = ev.main(
        [
            "--policy",
            "baseline",
            "--suite",
            str(suite),
            "--out",
            str(out),
            "--no-plots",
            "--map-grid",
            "0",
            "--record",
            "1",
        ]
    )
    assert rc == 0
    files = sorted(p.name for p in (out / "recordings").glob("*.rrd"))
    assert files == ["deep_stall_seed0.rrd", "stall_seed2.rrd"]  # first episode per scenario
    report = json.loads((out / "results.json").read_text())
    first = report["episodes"]["deep_stall"][0]
    assert first["rrd"].endswith("deep_stall_seed0.rrd")
    assert "rrd" not in report["episodes"]["deep_stall"][1]
    # the recording is a complete file that rerun's reader accepts, one row per step
    from rerun.chunk import RrdReader

    chunks = RrdReader(first["rrd"]).stream().to_chunks()
    paths = {c.entity_path for c in chunks}
    assert any(p.startswith("/world/aircraft") for p in paths)
    steps = round(first["duration_s"] * 20)  # 20 Hz agent steps
    alt = [c for c in chunks if c.entity_path == "/plots/altitude" and not c.is_static]
    assert sum(c.num_rows for c in alt) == steps + 1  # the reset row plus one per step


def test_a_scenario_file_records_under_its_stem(tmp_path):
    # a suite may name a scenario by its YAML path: the recording is <stem>_seed<N>.rrd in
    # recordings/, not a file in folders copied from the path
    scenario = tmp_path / "scen" / "steep.yaml"
    scenario.parent.mkdir()
    scenario.write_text(
        yaml.safe_dump(
            {
                "name": "steep",
                "variants": ["longitudinal"],
                "draw": {"V_mps": [45.0, 55.0], "theta_deg": [-60.0, -43.0]},
            }
        )
    )
    suite = tmp_path / "suite.yaml"
    suite.write_text(
        yaml.safe_dump(
            {
                "env_id": "GTMStallRecoveryLongitudinal-v0",
                "scenarios": {str(scenario): {"seeds": [3]}},
            }
        )
    )
    out = tmp_path / "out"
    argv = ["--policy", "baseline", "--suite", str(suite), "--out", str(out), "--no-plots"]
    assert ev.main([*argv, "--map-grid", "0", "--record", "1"]) == 0
    assert [p.name for p in (out / "recordings").iterdir()] == ["steep_seed3.rrd"]
    assert ev.recording_label("stall") == "stall" and ev.recording_label(None) == "default"


def test_record_needs_a_non_negative_count(tmp_path, capsys):
    rc = ev.main(
        [
            "--policy",
            "baseline",
            "--suite",
            "configs/benchmarks/longitudinal.yaml",
            "--record",
            "-1",
        ]
    )
    assert rc == 2
    assert "--record" in capsys.readouterr().err


def test_gtm_train_records_its_evaluation_episodes(tmp_path):
    from agents import train

    args = [
        "--config",
        "configs/smoke.yaml",
        "--out",
        str(tmp_path),
        "--set",
        "name=rec",
        "--set",
        "hyperparams.n_steps=32",
        "--set",
        "hyperparams.batch_size=64",
    ]
    assert train.main(args) == 0
    (run,) = tmp_path.glob("rec-*")
    # smoke.yaml validates on deep_stall from seed 10000: its first episode is recorded
    assert (run / "recordings" / "latest" / "deep_stall_seed10000.rrd").stat().st_size > 0
    assert (run / "recordings" / "best" / "deep_stall_seed10000.rrd").is_file()
