"""gtm-eval / gtm-train: arguments checked before any episode or run folder (issue 12)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from agents import evaluate as ev

ROOT = Path(__file__).resolve().parents[1]
LONG = "GTMStallRecoveryLongitudinal-v0"
SMOKE = ROOT / "configs" / "smoke.yaml"


def _suite(tmp_path: Path, env_id: str = LONG, scenarios: str = "stall: {seeds: [0]}") -> Path:
    p = tmp_path / "suite.yaml"
    p.write_text(f"env_id: {env_id}\nscenarios:\n  {scenarios}\n")
    return p


def _one_line_error(capsys, *needles: str) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    for n in needles:
        assert n in err, err
    return err


# --------------------------------------------------------------------------- --env-kwargs
def test_parse_env_kwargs_reads_yaml_values_and_dotted_keys():
    got = ev.parse_env_kwargs(["aero=seed", "failure.nz_max=3", "success={hold_s: 2}",
                               "scenario=stall", "reward_weights={}"])  # fmt: skip
    assert got == {"aero": "seed", "failure": {"nz_max": 3}, "success": {"hold_s": 2},
                   "scenario": "stall", "reward_weights": {}}  # fmt: skip
    assert ev.merge_env_kwargs({"failure": {"nz_min": -1.0}, "aero": "x"}, got)["failure"] == {
        "nz_min": -1.0, "nz_max": 3}  # fmt: skip
    for bad in ("noequals", "=3", "a=[1"):
        with pytest.raises(ev.EnvArgumentError, match="env-kwargs"):
            ev.parse_env_kwargs([bad])


def test_gtm_eval_env_kwargs_are_used_and_recorded(tmp_path):
    out = tmp_path / "out"
    args = ["--policy", "baseline", "--suite", str(_suite(tmp_path)), "--out", str(out),
            "--no-plots", "--record", "0", "--env-kwargs", "failure.nz_max=3.0",
            "max_episode_seconds=5"]  # fmt: skip
    assert ev.main(args) == 0
    res = json.loads((out / "results.json").read_text())
    assert res["env_kwargs"] == {"failure": {"nz_max": 3.0}, "max_episode_seconds": 5}
    assert res["episodes"]["stall"][0]["duration_s"] <= 5.0 + 1e-9
    assert "nz_max" in (out / "results.md").read_text()


@pytest.mark.parametrize(("item", "needle"), [
    ("bogus=1", "bogus"), ("failure.nz_max=100", "failure.nz_max"), ("aero=nope", "nope"),
    ("agent_hz=fast", "agent_hz"),
])  # fmt: skip
def test_gtm_eval_bad_env_kwargs_fail_before_any_episode(tmp_path, capsys, item, needle):
    out = tmp_path / "out"
    args = ["--policy", "baseline", "--suite", str(_suite(tmp_path)), "--out", str(out),
            "--no-plots", "--record", "0", "--env-kwargs", item]  # fmt: skip
    assert ev.main(args) == 2
    _one_line_error(capsys, needle)
    assert not out.exists()


def test_gtm_train_bad_env_kwargs_leave_no_run_folder(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    from agents import train

    with pytest.raises(SystemExit) as e:
        train.main(["--config", str(SMOKE), "--out", str(tmp_path), "--env-kwargs", "bogus=1"])
    assert e.value.code == 2
    _one_line_error(capsys, "bogus")
    assert list(tmp_path.iterdir()) == []


def test_gtm_train_env_kwargs_recorded_in_run_config(tmp_path):
    pytest.importorskip("stable_baselines3")
    from agents import train

    args = ["--config", str(SMOKE), "--out", str(tmp_path), "--set", "n_timesteps=32",
            "--set", "hyperparams.n_steps=8", "--set", "hyperparams.batch_size=16",
            "--set", "eval.freq=100000", "--set", "eval.record=0",
            "--env-kwargs", "scenario=stall", "failure.nz_max=3.0"]  # fmt: skip
    assert train.main(args) == 0
    (run,) = tmp_path.glob("smoke-*")
    cfg = yaml.safe_load((run / "config.yaml").read_text())
    assert cfg["env_kwargs"] == {"scenario": "stall", "failure": {"nz_max": 3.0}}
