"""gtm-replay is gtm-gym replay under its own name."""

from __future__ import annotations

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
