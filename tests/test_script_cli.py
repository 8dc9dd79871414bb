"""Every benchmark script refuses an argument it does not know, before it runs anything.

A script that ignored its arguments ran its whole (minutes-long) study on ``--help`` or a
mistyped option; argparse now answers with its usage and exit status 2.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted((ROOT / "benchmarks").glob("*.py"))


def test_every_benchmark_script_refuses_an_unknown_argument():
    env = dict(os.environ, PYTHONPATH=str(ROOT), NUMBA_NUM_THREADS="1")
    # all at once: each only imports its modules before argparse stops it
    procs = {
        s.name: subprocess.Popen(
            [sys.executable, str(s), "--no-such-option"],
            cwd=ROOT,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for s in SCRIPTS
    }
    bad = {}
    for name, p in procs.items():
        out, err = p.communicate(timeout=300)
        refused = p.returncode == 2 and (
            "unrecognized arguments: --no-such-option" in err or "arguments are required" in err
        )
        # without its optional extra a script says which one it needs (exit 1)
        needs_extra = p.returncode == 1 and "needs gtm-gym[" in err
        if not (refused or needs_extra):
            bad[name] = (p.returncode, (err or out).strip().splitlines()[-1:])
    assert not bad, bad
    assert len(procs) >= 30  # the glob found the scripts
