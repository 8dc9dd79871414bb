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


# --------------------------------------------------------------------------- gtm-eval
PRETRAINED = ROOT / "agents" / "pretrained"


@pytest.fixture()
def no_episodes(monkeypatch):
    """Fails the test if gtm-eval runs an episode."""
    ran: list[str] = []
    monkeypatch.setattr(ev, "run_episodes", lambda *a, **k: ran.append("episode") or [])
    return ran


@pytest.mark.parametrize(("suite_text", "extra", "needle"), [
    ("env_id: GTMStallRecovery-v9\nscenarios:\n  stall: {seeds: [0]}\n", [], "unknown env id"),
    (f"env_id: {LONG}\nscenarios:\n  nope: {{seeds: [0]}}\n", [], "nope"),
    (f"env_id: {LONG}\nscenarios:\n  spiral: {{seeds: [0]}}\n", [], "spiral"),
    (f"env_id: {LONG}\nscenarios:\n  stall: {{seeds: [-1]}}\n", [], "seeds"),
    (f"env_id: {LONG}\nscenarios:\n  stall: {{seeds: [0.5]}}\n", [], "seeds"),
    (f"env_id: {LONG}\nscenarios:\n  stall: {{seeds: 3}}\n", [], "seeds"),
    (f"env_id: {LONG}\nscenarios:\n  stall: {{n_episodes: 0}}\n", [], "n_episodes"),
    (f"env_id: {LONG}\nscenarios:\n  stall: {{n_episodes: -2}}\n", [], "n_episodes"),
    (f"env_id: {LONG}\nscenarios:\n  stall: {{seed_start: -5}}\n", [], "seed_start"),
    (f"env_id: {LONG}\nscenarios: {{}}\n", [], "scenarios"),
    (f"env_id: {LONG}\nscenarios:\n  stall: {{seeds: [0]}}\n", ["--map-grid", "-1"],
     "--map-grid"),
])  # fmt: skip
def test_gtm_eval_bad_suite_or_arguments_exit_2_before_any_episode(
    tmp_path, capsys, no_episodes, suite_text, extra, needle
):
    suite = tmp_path / "suite.yaml"
    suite.write_text(suite_text)
    out = tmp_path / "out"
    args = ["--policy", "baseline", "--suite", str(suite), "--out", str(out), "--no-plots",
            "--record", "0", *extra]  # fmt: skip
    assert ev.main(args) == 2
    _one_line_error(capsys, needle)
    assert not no_episodes and not out.exists()


def test_gtm_eval_unwritable_out_is_found_before_the_episodes(tmp_path, capsys, no_episodes):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    args = ["--policy", "baseline", "--suite", str(_suite(tmp_path)),
            "--out", str(blocker / "sub"), "--no-plots", "--record", "0"]  # fmt: skip
    assert ev.main(args) == 2
    _one_line_error(capsys, "--out", str(blocker / "sub"))
    assert not no_episodes


@pytest.fixture()
def long_policy(tmp_path):
    """A copy of the shipped longitudinal model.zip alone in a folder."""
    pytest.importorskip("stable_baselines3")
    import shutil

    if not (PRETRAINED / "longitudinal" / "model.zip").is_file():
        pytest.skip("no pretrained longitudinal policy")
    pol = tmp_path / "policy"
    pol.mkdir()
    shutil.copy(PRETRAINED / "longitudinal" / "model.zip", pol / "model.zip")
    return pol


def test_gtm_eval_refuses_a_policy_without_vecnormalize_unless_told(long_policy, tmp_path,
                                                                     capsys):  # fmt: skip
    args = ["--policy", str(long_policy), "--suite", str(_suite(tmp_path)), "--no-plots",
            "--record", "0", "--env-kwargs", "max_episode_seconds=1"]  # fmt: skip
    assert ev.main(args) == 2
    _one_line_error(capsys, "vecnormalize.pkl", "--no-normalize")
    assert ev.main([*args, "--no-normalize"]) == 0
    # a run trained without normalisation says so in its config: no flag needed
    (long_policy / "config.yaml").write_text(f"env_id: {LONG}\nalgo: ppo\nnormalize: false\n")
    assert ev.main(args) == 0


def test_gtm_eval_refuses_a_policy_of_the_other_variant(long_policy, tmp_path, capsys,
                                                         no_episodes):  # fmt: skip
    import shutil

    shutil.copy(PRETRAINED / "longitudinal" / "config.yaml", long_policy / "config.yaml")
    shutil.copy(PRETRAINED / "longitudinal" / "vecnormalize.pkl", long_policy)
    full = _suite(tmp_path, env_id="GTMStallRecovery-v0")
    args = ["--policy", str(long_policy), "--suite", str(full), "--no-plots", "--record", "0"]
    assert ev.main(args) == 2
    _one_line_error(capsys, "(11,)", "(18,)", LONG)
    if (PRETRAINED / "full" / "model.zip").is_file():  # and a 6-DoF policy on a longitudinal one
        args = ["--policy", str(PRETRAINED / "full"), "--suite", str(_suite(tmp_path)),
                "--no-plots", "--record", "0"]  # fmt: skip
        assert ev.main(args) == 2
        _one_line_error(capsys, "(18,)", "(11,)")
    assert not no_episodes


def test_gtm_eval_refuses_a_vecnormalize_of_other_shape(long_policy, tmp_path, capsys,
                                                         no_episodes):  # fmt: skip
    import shutil

    if not (PRETRAINED / "full" / "vecnormalize.pkl").is_file():
        pytest.skip("no pretrained full policy")
    shutil.copy(PRETRAINED / "full" / "vecnormalize.pkl", long_policy / "vecnormalize.pkl")
    args = ["--policy", str(long_policy), "--suite", str(_suite(tmp_path)), "--no-plots",
            "--record", "0"]  # fmt: skip
    assert ev.main(args) == 2
    _one_line_error(capsys, "vecnormalize.pkl", "(18,)", "(11,)")
    assert not no_episodes


@pytest.mark.parametrize(("config_text", "needle"), [
    ("algo: [ppo\n", "cannot be read"), ("- ppo\n", "mapping"), ("algo: dqn\n", "algo"),
    (b"algo: ppo \xff\xfe\n", "cannot be read"),
])  # fmt: skip
def test_gtm_eval_refuses_an_invalid_config_beside_the_model(long_policy, tmp_path, capsys,
                                                              no_episodes, config_text,
                                                              needle):  # fmt: skip
    cfg = long_policy / "config.yaml"
    if isinstance(config_text, bytes):
        cfg.write_bytes(config_text)
    else:
        cfg.write_text(config_text)
    args = ["--policy", str(long_policy), "--suite", str(_suite(tmp_path)), "--no-plots",
            "--record", "0", "--no-normalize"]  # fmt: skip
    assert ev.main(args) == 2
    _one_line_error(capsys, "config.yaml", needle)
    assert not no_episodes
