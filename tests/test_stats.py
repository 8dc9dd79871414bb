"""Error bars: Wilson and bootstrap intervals, IQM and the rliable-style aggregate."""

from __future__ import annotations

import numpy as np
import pytest

from agents.stats import (
    aggregate_runs,
    bootstrap_ci,
    episodes_for_half_width,
    iqm,
    wilson_interval,
)


def test_wilson_textbook_values():
    # Wilson (1927) score intervals at 95 %, as tabulated e.g. by Newcombe (1998)
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert wilson_interval(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert wilson_interval(10, 10) == pytest.approx((0.7225, 1.0), abs=1e-4)
    with pytest.raises(ValueError):
        wilson_interval(11, 10)


def test_wilson_coverage_at_the_frozen_suite_size():
    """At 50 episodes the interval holds the true rate in about 95 % of samples."""
    rng = np.random.default_rng(0)
    for p in (0.1, 0.6, 0.9):
        k = rng.binomial(50, p, size=4000)
        cover = np.mean([lo <= p <= hi for lo, hi in (wilson_interval(int(x), 50) for x in k)])
        assert 0.92 <= cover <= 0.98, (p, cover)  # 4000 draws: +-0.7 % sampling error


def test_suite_size_for_five_points():
    n = episodes_for_half_width(0.05)
    assert n == 385
    lo, hi = wilson_interval(n // 2, n)
    assert (hi - lo) / 2 <= 0.05
    lo, hi = wilson_interval(25, 50)  # the frozen suites: 50 episodes per scenario
    assert (hi - lo) / 2 > 0.13


def test_bootstrap_ci_is_seeded_and_about_the_normal_interval():
    x = np.random.default_rng(1).normal(30.0, 10.0, size=200)
    a, b = bootstrap_ci(x, seed=0), bootstrap_ci(x, seed=0)
    assert a == b
    lo, hi = a
    assert lo < x.mean() < hi
    normal_half = 1.96 * x.std(ddof=1) / np.sqrt(x.size)
    assert (hi - lo) / 2 == pytest.approx(normal_half, rel=0.15)
    assert bootstrap_ci([np.nan, np.nan]) is None
    assert bootstrap_ci([np.nan, 3.0]) == (3.0, 3.0)


def test_iqm_is_the_quarter_trimmed_mean():
    assert iqm(np.arange(1, 9)) == 4.5  # 3, 4, 5, 6
    assert iqm([0.0, 1.0, 1.0, 1000.0]) == 1.0  # the outliers are cut
    assert iqm([1.0, 2.0, 3.0]) == 2.0  # int(3 / 4) = 0 cut: the plain mean


def test_aggregate_runs_intervals():
    rng = np.random.default_rng(2)
    scores = rng.uniform(0.4, 0.8, size=(5, 4))  # 5 seeds x 4 scenarios
    agg = aggregate_runs(scores, n_boot=500, seed=0)
    for key, f in (("mean", np.mean), ("median", np.median), ("iqm", iqm)):
        point, lo, hi = agg[key]
        assert point == pytest.approx(f(scores))
        assert lo <= point <= hi and hi - lo > 0
    const = aggregate_runs(np.full((3, 2), 0.5), n_boot=50)
    assert const["iqm"] == (0.5, 0.5, 0.5)
    assert aggregate_runs(scores, n_boot=500, seed=0) == agg


@pytest.mark.parametrize("name", ["longitudinal", "full"])
def test_larger_suites_give_five_points(name):
    from pathlib import Path

    from agents.evaluate import load_suite

    root = Path(__file__).resolve().parents[1] / "configs" / "benchmarks"
    big, frozen = load_suite(root / f"{name}_400.yaml"), load_suite(root / f"{name}.yaml")
    assert big["env_id"] == frozen["env_id"] and set(big["scenarios"]) == set(frozen["scenarios"])
    for scen, seeds in big["scenarios"].items():
        assert set(frozen["scenarios"][scen]) <= set(seeds)
        n = len(seeds)
        worst = max(hi - lo for lo, hi in (wilson_interval(k, n) for k in range(n + 1))) / 2
        assert worst <= 0.05, (scen, n, worst)
