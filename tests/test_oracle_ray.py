"""gtm-oracle on Ray: with ``RAY_ADDRESS`` set, the solves run as Ray tasks (one per core of a
cluster) and give the rows a local run gives.

Needs Ray and the ``oracle`` extra (casadi); CI runs it from the RLlib environment (see
``.ci/run``), which has both. The Ray instance is a local one (``RAY_ADDRESS=local``), started
and stopped by the test.
"""

from __future__ import annotations

import pytest

pytest.importorskip("casadi", reason="the oracle needs casadi: pip install 'gtm-gym[oracle]'")
ray = pytest.importorskip("ray", reason="needs Ray: pip install 'gtm-gym[rllib]'")

from agents import oracle  # noqa: E402

LONG = "GTMStallRecoveryLongitudinal-v0"
# Row fields that depend on the machine, not on the solve.
TIMING = {"wall_time_s", "cpu_time_s"}


def test_suite_on_a_local_ray_instance_equals_local_processes(tmp_path, monkeypatch, capsys):
    """One frozen-suite start (stall seed 1, which the shipped policy recovers), IPOPT capped
    at 2 iterations (an iteration cap, unlike a wall-time cap, makes the result independent
    of the machine): the same outcome, losses and status through Ray as in this process."""
    suite = {"env_id": LONG, "env_kwargs": {}, "scenarios": {"stall": [1]}}
    kw = {"max_iter": 2, "max_wall_s": 600.0}
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    (local,) = oracle.run_suite(suite, tmp_path / "local", **kw)

    monkeypatch.setenv("RAY_ADDRESS", "local")
    if ray.is_initialized():  # (another test's Ray, e.g. RLlib's): start from RAY_ADDRESS
        ray.shutdown()
    capsys.readouterr()
    try:
        (remote,) = oracle.run_suite(suite, tmp_path / "ray", **kw)
    finally:
        ray.shutdown()
    assert "1 starts solved on ray" in capsys.readouterr().out
    assert remote["outcome"] == oracle.FOUND, remote.get("reason")
    assert {k: v for k, v in remote.items() if k not in TIMING} == {
        k: v for k, v in local.items() if k not in TIMING
    }
