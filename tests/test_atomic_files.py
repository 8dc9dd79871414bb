"""The atomic writer: ordinary permissions (mkstemp alone would make them 0600), no partial
file, no temporary file left behind, and every writer of the project goes through it."""

from __future__ import annotations

import os
import stat

import pytest

import gtm_gym._atomic as atomic
from gtm_gym import write_atomic
from gtm_gym._atomic import temp_beside
from gtm_gym.aero.table import write_text_atomic


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_atomic_writes_have_the_permissions_of_a_plain_open(tmp_path):
    expected = 0o666 & ~_umask()
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    assert stat.S_IMODE(plain.stat().st_mode) == expected  # what users get from open()
    target = tmp_path / "table.csv"
    write_text_atomic(target, "a,b\n")
    assert target.read_text() == "a,b\n"
    assert stat.S_IMODE(target.stat().st_mode) == expected
    fd, tmp = temp_beside(tmp_path / "other.bin")
    os.close(fd)
    assert os.path.dirname(tmp) == str(tmp_path)
    assert stat.S_IMODE(os.stat(tmp).st_mode) == expected


def test_agents_atomic_write_text(tmp_path):
    from agents.evaluate import atomic_write_text

    target = tmp_path / "results.md"
    atomic_write_text(target, "ok\n")
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~_umask()
    assert [p.name for p in tmp_path.iterdir()] == ["results.md"]  # no temp file left


# ------------------------------------------------------------------ write_atomic


def test_write_atomic_kinds_of_data(tmp_path):
    assert write_atomic(tmp_path / "a" / "b" / "t.txt", "é\n") == tmp_path / "a" / "b" / "t.txt"
    assert (tmp_path / "a" / "b" / "t.txt").read_bytes() == "é\n".encode()
    write_atomic(tmp_path / "d.bin", bytearray(b"\x00\xff"))
    assert (tmp_path / "d.bin").read_bytes() == b"\x00\xff"
    write_atomic(tmp_path / "w.bin", lambda f: f.write(b"bin"))
    write_atomic(tmp_path / "w.txt", lambda f: f.write("txt"), text=True)
    assert (tmp_path / "w.bin").read_bytes() == b"bin" and (tmp_path / "w.txt").read_text() == "txt"
    with pytest.raises(TypeError, match="data_or_writer"):
        write_atomic(tmp_path / "x", 3)
    with pytest.raises(TypeError, match="text=False"):
        write_atomic(tmp_path / "x", "a str", text=False)


def test_write_atomic_failure_keeps_the_old_file(tmp_path):
    target = tmp_path / "results.json"
    write_atomic(target, "old")

    def broken(f):
        f.write(b"half")
        raise RuntimeError("disk on fire")

    with pytest.raises(RuntimeError, match="disk on fire"):
        write_atomic(target, broken)
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["results.json"]  # no temp file left


@pytest.mark.parametrize("fsync", [True, False])
def test_write_atomic_fsync_flag(tmp_path, monkeypatch, fsync):
    synced = []
    real = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: (synced.append(fd), real(fd)))
    write_atomic(tmp_path / "f.txt", "x", fsync=fsync)
    # the file, then (where the OS allows it) the directory holding the new name
    assert (len(synced) >= 1) if fsync else (synced == [])


def test_every_project_writer_uses_write_atomic(tmp_path, monkeypatch):
    """Each writer goes through the one helper (counted at its temporary file)."""
    from agents.evaluate import atomic_write, atomic_write_text
    from agents.train import write_metrics
    from gtm_gym.aero import load

    made = []
    real = atomic.temp_beside
    monkeypatch.setattr(atomic, "temp_beside", lambda p: (made.append(p.name), real(p))[1])
    load("cunis2018").table.save(tmp_path / "table.csv")
    atomic_write_text(tmp_path / "results.md", "ok\n")
    atomic_write(tmp_path / "plot.png", lambda f: f.write(b"png"), "wb")
    write_metrics(tmp_path / "metrics.csv", [])
    assert made == ["table.csv", "results.md", "plot.png", "metrics.csv"]
