"""RerunRecorder's files do not pile up native memory (issue 12).

Each encoded file used to keep about 1 MiB for good (rerun's registry of recordings, and
the blueprint stream's sink); ``benchmarks/rerun_memory.py`` prints the growth over 10 000
recorded episodes."""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest

pytest.importorskip("rerun")

from gtm_gym.envs.layout import TERM_NAMES, G
from gtm_gym.rerun import encode as R


def _rss_mib() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/statm")
def test_encoding_many_files_keeps_memory_flat():
    ep = R.Episode(20, 4, 0.0, np.zeros(G.N), "stall", {}, 0, "test")
    for k in range(20):
        ep.append(0.05 * (k + 1), np.zeros(G.N), np.zeros(4), np.zeros(len(TERM_NAMES)), 0.0)
    for _ in range(30):  # warm-up: templates, rerun's own start-up
        R.encode(ep, "full", "time_limit", {}, True)
    before = _rss_mib()
    n = 200
    for _ in range(n):
        assert R.encode(ep, "full", "time_limit", {}, True)
    growth = _rss_mib() - before
    # before the fix: ~1 MiB per file (200 MiB here); allow allocator noise of 20 MiB
    assert growth < 20.0, f"RSS grew {growth:.1f} MiB over {n} files"
