"""The gtm-gym command line: import-gtmpw and list-aero."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from gtmpw_util import FILES, assert_tables_equal, copy_listing, reference, write_listing

import gtm_gym.aero.table
from gtm_gym import aero
from gtm_gym.cli import main


@pytest.fixture
def data_dir(tmp_path, monkeypatch):
    folder = tmp_path / "data"
    monkeypatch.setenv("GTM_GYM_DATA_DIR", str(folder))
    return folder


def files_in(folder):
    """Every file below ``folder`` (hidden and temporary ones included)."""
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())


def one_error_line(err: str) -> str:
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("gtm-gym: error: ")
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("version", ["v1", "v2"])
def test_import_reference_then_load(data_dir, capsys, version):
    src = reference(version)
    assert main(["import-gtmpw", str(src), "--name", f"gtmpw-{version}"]) == 0
    out = capsys.readouterr().out
    model = aero.from_gtmpw(src)
    assert f"{model.table.n_terms} terms" in out
    assert "alpha0 = 0.28119 rad (16.111 deg)" in out
    assert str(data_dir / "aero" / f"gtmpw-{version}.csv") in out
    loaded = aero.load(f"gtmpw-{version}")
    assert_tables_equal(loaded.table, model.table)
    x = np.linspace(-0.2, 1.5, 50)
    np.testing.assert_array_equal(
        loaded.coefficients(x, 0.1, qhat=0.001), model.coefficients(x, 0.1, qhat=0.001)
    )
    assert files_in(data_dir) == [f"aero/gtmpw-{version}.csv"]


def test_overwrite_needs_force(tmp_path, data_dir, capsys):
    a = write_listing(tmp_path / "a", {"Cx.alpha1": "1.0000e+00"})
    b = write_listing(tmp_path / "b", {"Cx.alpha1": "2.0000e+00"})
    assert main(["import-gtmpw", str(a), "--name", "mine"]) == 0
    stored = (data_dir / "aero" / "mine.csv").read_bytes()
    capsys.readouterr()
    assert main(["import-gtmpw", str(b), "--name", "mine"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert "already exists" in line and "--force" in line
    assert (data_dir / "aero" / "mine.csv").read_bytes() == stored
    assert main(["import-gtmpw", str(b), "--name", "mine", "--force"]) == 0
    assert_tables_equal(aero.load("mine").table, aero.from_gtmpw(b).table)
    assert files_in(data_dir) == ["aero/mine.csv"]


@pytest.mark.parametrize("name", ["seed", "Seed", "x.csv", "../escape", "", "a b"])
def test_refused_names(tmp_path, data_dir, capsys, name):
    src = write_listing(tmp_path / "l")
    assert main(["import-gtmpw", str(src), "--name", name]) == 2
    one_error_line(capsys.readouterr().err)
    assert not data_dir.exists()


def test_failed_import_leaves_nothing(tmp_path, data_dir, capsys):
    src = write_listing(tmp_path / "l")
    path = src / FILES[1]
    lines = path.read_text().splitlines()
    lines[7] = lines[7].replace(" ;", " + 1.0000e+00.*bta ;")
    path.write_text("\n".join(lines) + "\n")
    assert main(["import-gtmpw", str(src), "--name", "broken"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert f"{path}:8: " in line and "unknown variable 'bta'" in line
    assert not data_dir.exists() or files_in(data_dir) == []
    # an existing model survives a failed --force import
    assert main(["import-gtmpw", str(write_listing(tmp_path / "ok")), "--name", "broken"]) == 0
    before = (data_dir / "aero" / "broken.csv").read_bytes()
    assert main(["import-gtmpw", str(src), "--name", "broken", "--force"]) == 2
    assert (data_dir / "aero" / "broken.csv").read_bytes() == before
    assert files_in(data_dir) == ["aero/broken.csv"]


def test_failed_write_leaves_nothing(tmp_path, data_dir, capsys, monkeypatch):
    src = write_listing(tmp_path / "l")

    def fail(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(gtm_gym.aero.table.os, "replace", fail)
    assert main(["import-gtmpw", str(src), "--name", "full"]) == 2
    assert "No space left on device" in one_error_line(capsys.readouterr().err)
    assert files_in(data_dir) == []  # the temporary file was removed


def test_missing_path(tmp_path, data_dir, capsys):
    assert main(["import-gtmpw", str(tmp_path / "nope"), "--name", "x"]) == 2
    assert "no such file or directory" in one_error_line(capsys.readouterr().err)


def test_list_aero(tmp_path, data_dir, capsys):
    assert main(["list-aero"]) == 0
    assert capsys.readouterr().out.splitlines() == ["cunis2018", "cunis2019", "seed"]
    assert main(["import-gtmpw", str(write_listing(tmp_path / "l")), "--name", "zz"]) == 0
    assert main(["import-gtmpw", str(write_listing(tmp_path / "l")), "--name", "aa"]) == 0
    capsys.readouterr()
    assert main(["list-aero"]) == 0
    assert capsys.readouterr().out.splitlines() == ["cunis2018", "cunis2019", "seed", "aa", "zz"]


def test_usage_errors(capsys):
    assert main([]) == 2
    assert main(["no-such-command"]) == 2
    assert main(["import-gtmpw", "somewhere"]) == 2  # --name is required
    assert "--name" in capsys.readouterr().err
    assert main(["--help"]) == 0
    assert "import-gtmpw" in capsys.readouterr().out


def run_cli(*args: str, env: dict[str, str]) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "gtm_gym.cli", *args],
        env={**os.environ, **env},
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_subprocess(tmp_path):
    env = {"GTM_GYM_DATA_DIR": str(tmp_path / "data")}
    src = write_listing(tmp_path / "l", {"Cm.qhat2": "- 1.0000e+01.*qhat.^3"})
    done = run_cli("import-gtmpw", str(src), "--name", "sub", env=env)
    assert done.returncode == 0, done.stderr
    assert "stored aero model 'sub'" in done.stdout
    done = run_cli("list-aero", env=env)
    assert done.returncode == 0 and done.stdout.splitlines() == [
        "cunis2018",
        "cunis2019",
        "seed",
        "sub",
    ]
    done = run_cli("import-gtmpw", str(src), "--name", "sub", env=env)
    assert done.returncode == 2
    assert "already exists" in one_error_line(done.stderr)


def test_subprocess_reference_v2(tmp_path):
    src = copy_listing(reference("v2"), tmp_path / "gtmpw" / "+aero" / "+pkg" / "private")
    env = {"GTM_GYM_DATA_DIR": str(tmp_path / "data")}
    done = run_cli("import-gtmpw", str(tmp_path / "gtmpw"), "--name", "v2", env=env)
    assert done.returncode == 0, done.stderr
    table = gtm_gym.aero.table.read_csv(
        tmp_path / "data" / "aero" / "v2.csv",
        gtm_gym.aero.table.FULL_VARIABLES,
        gtm_gym.aero.table.FULL_OUTPUTS,
    )
    assert_tables_equal(table, aero.from_gtmpw(src).table)
