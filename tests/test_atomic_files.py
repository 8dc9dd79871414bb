"""Atomically written files get ordinary permissions (mkstemp alone would make them 0600)."""

from __future__ import annotations

import os
import stat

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
