"""Multi-seed training: the aggregate over runs, and gtm-train --seeds end to end."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from agents import multiseed
from agents.stats import iqm
from agents.train import write_metrics

ROOT = Path(__file__).resolve().parents[1]


def _fake_group(tmp_path: Path, finals: list[float]) -> Path:
    for s, f in enumerate(finals):
        rows = [
            {
                "timesteps": t,
                "success_rate": f * t / 300,
                "mean_reward": -1.0,
                "mean_altitude_loss": 40.0 - 10 * f,
                "wall_s": 1.0,
            }
            for t in (100, 200, 300)
        ]
        if s == 0:
            rows.append(dict(rows[-1]))  # gtm-train's final row repeats the last step
        (tmp_path / f"seed_{s}").mkdir()
        write_metrics(tmp_path / f"seed_{s}" / "metrics.csv", rows)
    return tmp_path


def test_aggregate_over_seeds(tmp_path):
    finals = [0.2, 0.5, 0.6, 0.7, 1.0]
    agg = multiseed.aggregate(_fake_group(tmp_path, finals), n_boot=500)
    assert agg["final_timesteps"] == 300 and len(agg["curve"]) == 3
    point, lo, hi = agg["final_success"]["iqm"]
    assert point == pytest.approx(iqm(np.array(finals))) == pytest.approx(0.6)
    assert lo <= point <= hi
    assert agg["final_success"]["mean"][0] == pytest.approx(0.6)
    assert agg["final_altitude_loss_m"]["mean"][0] == pytest.approx(34.0)
    c = agg["curve"][0]  # at t = 100 every run is at a third of its final value
    assert c["success_mean"] == pytest.approx(0.2)
    assert c["success_mean_ci95"][0] <= 0.2 <= c["success_mean_ci95"][1]
    saved = json.loads((tmp_path / "aggregate.json").read_text())
    assert saved["final_success"] == {k: list(v) for k, v in agg["final_success"].items()}
    assert "| validation success | iqm | 60.0 % |" in (tmp_path / "aggregate.md").read_text()
    assert (tmp_path / "learning_curve_seeds.png").stat().st_size > 1000


@pytest.mark.recipe
def test_gtm_train_seeds_end_to_end(tmp_path):
    pytest.importorskip("stable_baselines3", reason="needs gtm-gym[train]")
    from agents import train

    argv = [
        "--config",
        str(ROOT / "configs" / "smoke.yaml"),
        "--seeds",
        "0",
        "1",
        "--jobs",
        "2",
        "--out",
        str(tmp_path),
        "--set",
        "hyperparams.n_steps=64",
    ]
    assert train.main(argv) == 0
    (group,) = tmp_path.iterdir()
    assert sorted(d.name for d in group.iterdir() if d.is_dir()) == ["seed_0", "seed_1"]
    cfgs = [(group / f"seed_{s}" / "config.yaml").read_text() for s in (0, 1)]
    assert "seed: 0" in cfgs[0] and "seed: 1" in cfgs[1]
    agg = json.loads((group / "aggregate.json").read_text())
    assert agg["runs"] == ["seed_0", "seed_1"] and agg["final_timesteps"] >= 256


def test_reaggregate_cli_names_bad_input(tmp_path, capsys):
    """`python -m agents.multiseed` answers --help with its usage, and a missing group, one
    without seeds or a metrics.csv of other columns with a one-line error (exit 2)."""
    with pytest.raises(SystemExit) as e:
        multiseed.main(["--help"])
    assert e.value.code == 0 and "group directory" in capsys.readouterr().out
    assert multiseed.main([str(tmp_path / "none")]) == 2
    assert "is not a directory" in capsys.readouterr().err
    assert multiseed.main([str(tmp_path)]) == 2
    assert "no seed_*/metrics.csv" in capsys.readouterr().err
    (tmp_path / "seed_0").mkdir()
    (tmp_path / "seed_0" / "metrics.csv").write_text("a,b\n1,2\n")
    assert multiseed.main([str(tmp_path)]) == 2
    assert "has no 'timesteps' column" in capsys.readouterr().err
    # a group gtm-train made: the table, exit 0
    (tmp_path / "g").mkdir()
    assert multiseed.main([str(_fake_group(tmp_path / "g", [0.2, 0.5]))]) == 0
    assert "| mean altitude loss | iqm |" in capsys.readouterr().out
