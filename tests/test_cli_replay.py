"""gtm-replay is gtm-gym replay under its own name."""

from __future__ import annotations

from pathlib import Path

import pytest

from gtm_gym import cli


def test_gtm_replay_without_display_says_how_to_view(tmp_path, monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    f = tmp_path / "x.rrd"
    f.write_bytes(b"not opened without a display")
    assert cli.replay_main([str(f)]) == 0
    assert f"rerun {f}" in capsys.readouterr().out


def test_gtm_replay_missing_file_is_an_error(tmp_path, capsys):
    assert cli.replay_main([str(tmp_path / "missing.rrd")]) == 2
    assert "missing.rrd" in capsys.readouterr().err


def _one_line_error(capsys, *needles: str) -> None:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    for n in needles:
        assert n in err, err


def test_gtm_replay_bad_policy_seed_or_scenario_are_one_line_errors(tmp_path, capsys):
    """Each is refused before the recording file is created (was a traceback for --seed -1
    and a message about a missing vecnormalize.pkl of 'bogus')."""
    out = tmp_path / "x.rrd"
    args = ["-o", str(out), "--no-view"]
    assert cli.replay_main(["--policy", "bogus", *args]) == 2
    _one_line_error(capsys, "'bogus'", "idle, baseline")
    assert cli.replay_main(["--policy", "idle", "--seed", "-1", *args]) == 2
    _one_line_error(capsys, "--seed", "-1")
    assert cli.replay_main(["--policy", "idle", "--scenario", "nope", *args]) == 2
    _one_line_error(capsys, "nope")
    assert not out.exists()


def test_gtm_replay_refuses_a_policy_of_the_other_variant(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    full = Path(__file__).resolve().parents[1] / "agents" / "pretrained" / "full"
    if not (full / "model.zip").is_file():
        pytest.skip("no pretrained full policy")
    out = tmp_path / "x.rrd"
    args = [
        "--policy",
        str(full),
        "--env",
        "GTMStallRecoveryLongitudinal-v0",
        "-o",
        str(out),
        "--no-view",
    ]
    assert cli.replay_main(args) == 2  # was a numpy broadcasting error
    _one_line_error(capsys, "(18,)", "(11,)")
    assert not out.exists()
