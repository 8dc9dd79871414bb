"""The recovery oracle: its symbolic model equals the simulator's, and its solutions replay.

Needs the ``oracle`` extra (casadi); skipped with a reason without it. The solves that
take minutes run only with ``GTM_GYM_SLOW=1``; a fast subset runs in CI.
"""

from __future__ import annotations

import json
import math
import os

import gymnasium as gym
import numpy as np
import pytest

import gtm_gym  # noqa: F401  (registers the environments)

ca = pytest.importorskip("casadi", reason="the oracle needs casadi: pip install 'gtm-gym[oracle]'")

from gtm_gym.dynamics import symbolic  # noqa: E402

LONG = "GTMStallRecoveryLongitudinal-v0"
FULL = "GTMStallRecovery-v0"


def _visited(env_id: str, n_episodes: int, n_steps: int, seed: int, **kwargs):
    """(model, states, commands): states an env visits under random actions, and random
    commands inside the control limits (the states the oracle's model is evaluated at)."""
    env = gym.make(env_id, **kwargs).unwrapped
    model = env._setup.model
    p = model.params
    rng = np.random.default_rng(seed)
    lo = [p.eta_min_rad, p.thrust_idle_n]
    hi = [p.eta_max_rad, p.thrust_max_n]
    if env_id == FULL:
        lo = [p.xi_min_rad, p.eta_min_rad, p.zeta_min_rad, p.thrust_idle_n]
        hi = [p.xi_max_rad, p.eta_max_rad, p.zeta_max_rad, p.thrust_max_n]
    states, commands = [], []
    for ep in range(n_episodes):
        env.reset(seed=seed + ep)
        for _ in range(n_steps):
            states.append(env._X[0].copy())
            # a little outside the limits too: the clips are part of the model
            commands.append(rng.uniform(np.array(lo) * 1.1, np.array(hi) * 1.1))
            _, _, term, trunc, _ = env.step(rng.uniform(-1, 1, env.action_space.shape))
            if term or trunc:
                break
    return model, np.array(states), np.array(commands)


CASES = [
    (LONG, {}),  # the 6-DoF table in symmetric flight (with its pitch-rate terms)
    (LONG, {"aero": "report-longitudinal"}),  # the Section III fit
    (LONG, {"blend_width_deg": 4.0, "params": "gtm_design"}),
    (LONG, {"integrator": "rk4", "surface_lag": False, "engine_lag": False}),
    (FULL, {}),
    (FULL, {"blend_width_deg": 4.0, "surface_lag": False}),
    (LONG, {"aero": "cunis2019"}),  # the corrected fit, with its own parameters and step
    (FULL, {"aero": "cunis2019"}),
]


@pytest.mark.parametrize(("env_id", "kwargs"), CASES)
def test_symbolic_derivatives_equal_the_model(env_id, kwargs):
    """rhs(x, u) = model.derivatives(x, u) to 1e-10 relative (measured: ~1e-14; the same
    monomials summed in the same order, so only libm differences remain)."""
    model, X, U = _visited(env_id, 4, 25, seed=3, **kwargs)
    f = symbolic.functions(model, 1)["rhs"]
    for x, u in zip(X, U, strict=True):
        want = model.derivatives(x, u)
        got = np.array(f(x, u)).ravel()
        scale = np.maximum(np.abs(want), 1e-12 * np.abs(want).max())
        assert np.all(np.abs(got - want) <= 1e-10 * scale), (x, u, got - want)


@pytest.mark.parametrize(("env_id", "kwargs"), CASES)
def test_symbolic_interval_equals_the_model_step(env_id, kwargs):
    """One 20 Hz interval (ten 5 ms steps on the 2018 fit; servo rate limits, clips and
    engine lag as the kernels do them) equals ``model.step(x, u, n_sub)``. Tolerance per entry,
    relative to max(|x|, 1): 1e-12 longitudinal (measured 3e-17), 1e-10 6-DoF (measured
    3e-12: the stiff rate dynamics of the 2018 fit amplify rounding differences)."""
    model, X, U = _visited(env_id, 3, 30, seed=5, **kwargs)
    env = gym.make(env_id, **kwargs).unwrapped
    n_sub = env._setup.n_sub
    f = symbolic.functions(model, n_sub)["step"]
    tol = 1e-10 if env_id == FULL else 1e-12
    for x, u in zip(X, U, strict=True):
        want = model.step(x, u, n_sub=n_sub)
        got = np.array(f(x, u)).ravel()
        assert np.all(np.abs(got - want) <= tol * np.maximum(np.abs(want), 1.0)), got - want


def test_symbolic_outputs_equal_the_env_flight_quantities():
    """The quantities the success and failure tests read (alpha, gamma, nz, qhat, ...) equal
    the env's ``info["flight"]`` at the same state (1e-12 relative)."""
    env = gym.make(LONG, scenario="nose_low").unwrapped
    f = symbolic.functions(env._setup.model, 10)["outputs"]
    names = {
        "V": "V_mps",
        "alpha": "alpha_rad",
        "gamma": "gamma_rad",
        "theta": "theta_rad",
        "q": "q_rad_s",
        "qhat": "qhat",
        "nz": "nz_g",
        "thrust_n": "thrust_n",
        "altitude": "altitude_m",
    }
    rng = np.random.default_rng(0)
    _, info = env.reset(seed=0)
    for _ in range(40):
        _, _, term, trunc, info = env.step(rng.uniform(-1, 1, 2))
        out = np.array(f(env._X[0], env._U[0])).ravel()
        for k, g in names.items():
            got = out[symbolic.OUTPUT_NAMES.index(k)]
            assert math.isclose(got, info["flight"][g], rel_tol=1e-12, abs_tol=1e-12), k
        if term or trunc:
            break


# ----------------------------------------------------------------- solves and replays
from agents import oracle  # noqa: E402

SLOW = pytest.mark.skipif(
    not os.environ.get("GTM_GYM_SLOW"), reason="slow (minutes per solve): set GTM_GYM_SLOW=1"
)

# a mild upset: 10 deg nose-down flight path at 36 m/s, recovered in about a second
MILD = {
    "V": 36.0,
    "alpha": math.radians(4.0),
    "theta": math.radians(-6.0),
    "altitude": 1000.0,
    "throttle": 0.3,
}


def _check_replay(r: oracle.OracleResult) -> None:
    """The oracle's claim, checked against the env itself (an independent replay)."""
    assert r.outcome == oracle.FOUND and r.found, (r.status, r.reason)
    rp = oracle.replay(r.env_id, r.scenario, r.seed, r.actions, r.env_kwargs, r.state)
    m = rp["metrics"]
    assert m["recovered"] and m["termination_reason"] == "success"
    # every action was used: the episode ended on the plan's last action, not on a held one
    assert len(rp["actions"]) == len(r.actions)
    assert np.all(np.abs(r.actions) <= 1.0)
    # optimiser and replay agree: the servo clip the plan avoids by a constraint stays
    # inactive, and the plan's engine clip is the env's within 0.025 N (its rounding), so the
    # two differ by that (measured 1.5e-4 m on deep_stall); 0.05 m is "a fraction of a metre"
    assert abs(m["altitude_loss_m"] - r.replay_altitude_loss_m) == 0.0
    assert r.replay_altitude_loss_m <= r.altitude_loss_m + 0.05
    assert r.replay_nz_max <= 2.5 and m["nz_min"] >= -1.0


def test_oracle_recovers_a_mild_upset_and_the_env_agrees():
    r = oracle.solve(LONG, "custom", 0, time_limit_s=4.5, state=MILD)
    _check_replay(r)
    assert abs(r.replay_altitude_loss_m - r.altitude_loss_m) < 0.05


def test_warm_start_ipopt_options_reach_the_same_optimum():
    """IPOPT from a small barrier parameter and bound push (what made the 6-DoF solves
    converge): on the mild upset it converges to the optimum IPOPT's defaults find (the
    same 0.05 m tolerance as the jit test: the paths differ), and the env agrees."""
    opts = oracle.ipopt_warm_options(1e-4, 1e-8)
    assert opts == {
        "mu_strategy": "monotone",
        "mu_init": 1e-4,
        "bound_push": 1e-8,
        "bound_frac": 1e-8,
        "slack_bound_push": 1e-8,
        "slack_bound_frac": 1e-8,
    }
    assert oracle.ipopt_warm_options() == {}
    a = oracle.solve(LONG, "custom", 0, time_limit_s=4.5, state=MILD)
    b = oracle.solve(LONG, "custom", 0, time_limit_s=4.5, state=MILD, ipopt_options=opts)
    assert b.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level"), b.status
    _check_replay(b)
    assert abs(a.replay_altitude_loss_m - b.replay_altitude_loss_m) < 0.05


def test_elastic_load_factor_reaches_the_same_optimum():
    """With elastic load-factor limits (a slack per node, penalised 100 per g and node) the
    mild upset's optimum is the hard-limit one (the penalty is exact: no slack where the
    limits can be kept; the same 0.05 m tolerance), and the env agrees with the plan."""
    a = oracle.solve(LONG, "custom", 0, time_limit_s=4.5, state=MILD)
    b = oracle.solve(LONG, "custom", 0, time_limit_s=4.5, state=MILD, elastic_nz=100.0)
    assert b.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level"), b.status
    _check_replay(b)
    assert abs(a.replay_altitude_loss_m - b.replay_altitude_loss_m) < 0.05
    assert abs(b.replay_altitude_loss_m - b.altitude_loss_m) < 0.05


def test_elastic_nz_must_be_a_non_negative_number(capsys):
    args = ["--suite", "configs/benchmarks/longitudinal.yaml", "--out", "x", "--elastic-nz"]
    assert oracle.main([*args, "-1"]) == 2
    assert "--elastic-nz must be a number >= 0, got -1.0" in capsys.readouterr().err


@SLOW
def test_full_start_converges_from_the_warm_start_options():
    """6-DoF stall seed 0 of configs/benchmarks/full_cunis2019.yaml (the corrected fit):
    with the warm-start options IPOPT converges (measured: 22 iterations, 0.939 m lost,
    below the baseline's 3.45 m and the policy's 13.81 m) and the replay agrees with the
    plan to 0.01 m (measured 6e-6 m: the engine clip's rounding)."""
    r = oracle.solve(
        FULL,
        "stall",
        0,
        {"aero": "cunis2019"},
        max_iter=150,
        ipopt_options=oracle.ipopt_warm_options(1e-4, 1e-8),
    )
    assert r.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level"), r.status
    assert r.source == "ipopt", r.reason
    _check_replay(r)
    assert abs(r.replay_altitude_loss_m - r.altitude_loss_m) < 0.01


def test_oracle_diving_at_the_floor_is_infeasible_with_a_reason():
    """Diving 60 deg nose down at 50 m/s, 25 m above the altitude floor: no pull-out within
    2.5 g can stop the descent in 25 m (it takes about 100 m at this speed)."""
    dive = {
        "V": 50.0,
        "alpha": math.radians(2.0),
        "theta": math.radians(-60.0),
        "altitude": 325.0,
        "throttle": 0.3,
    }
    r = oracle.solve(LONG, "custom", 0, time_limit_s=5.0, state=dive, max_iter=200)
    assert not r.found and r.outcome in (oracle.INFEASIBLE, oracle.NONE_FOUND)
    assert r.status and r.reason
    if r.outcome == oracle.INFEASIBLE:
        assert "altitude floor" in r.reason or "overspeed" in r.reason
    assert len(r.actions) == 0


@SLOW
@pytest.mark.parametrize("scenario", ["nose_low", "nose_high", "stall", "deep_stall"])
def test_oracle_suite_start_replays_to_a_recovery(scenario):
    """A frozen-suite start per scenario (seed 0 of configs/benchmarks/longitudinal.yaml)."""
    r = oracle.solve(LONG, scenario, 0)
    if r.outcome != oracle.FOUND:
        pytest.skip(f"{scenario} seed 0: {r.outcome} ({r.reason})")
    _check_replay(r)
    assert abs(r.replay_altitude_loss_m - r.altitude_loss_m) < 0.5


def test_compare_columns():
    rows = [
        {
            "scenario": "a",
            "seed": 0,
            "found": True,
            "outcome": "found",
            "replay_altitude_loss_m": 50.0,
        },
        {
            "scenario": "a",
            "seed": 1,
            "found": False,
            "outcome": "infeasible_by_probe",
            "replay_altitude_loss_m": float("nan"),
        },
        {
            "scenario": "a",
            "seed": 2,
            "found": True,
            "outcome": "found",
            "replay_altitude_loss_m": 0.2,
        },
    ]
    pol = {
        "a": [
            {"seed": 0, "recovered": True, "altitude_loss_m": 75.0},
            {"seed": 1, "recovered": True, "altitude_loss_m": 10.0},
            {"seed": 2, "recovered": False, "altitude_loss_m": 90.0},
            {"seed": 3, "recovered": True, "altitude_loss_m": 1.0},
        ]
    }
    c = oracle.compare(rows, pol)["a"]
    assert c["starts"] == 3 and c["oracle_recovered"] == 2
    assert c["oracle_success"] == pytest.approx(2 / 3)
    assert c["policy_success_on_oracle_recovered"] == 0.5
    assert c["loss_ratio_mean"] == pytest.approx(1.5)
    # one ratio: its interval is the point; the losses are over the same start (seed 0)
    assert c["loss_ratio_ci"] == (pytest.approx(1.5), pytest.approx(1.5))
    assert (c["policy_loss_mean_m"], c["oracle_loss_mean_m"]) == (75.0, 50.0)
    lo, hi = c["policy_success_ci"]
    assert 0.0 < lo < 0.5 < hi < 1.0  # Wilson, 1 of 2
    assert "| a | 3 | 67% (2) | 50% [9%, 91%] | 1.50 [1.50, 1.50] | 75.0 / 50.0 |" in (
        oracle.comparison_markdown({"a": c})
    )


def test_compare_ratio_interval_brackets_the_mean_and_is_reproducible():
    """The bootstrap interval of the mean ratio lies between the smallest and largest ratio
    and around their mean, the same on every call (seeded); both losses are floored at 1 m
    for the ratio only (the mean losses are the raw ones)."""
    oracle_loss = [0.0, 2.0, 4.0, 8.0, 10.0, 5.0]
    policy_loss = [3.0, 3.0, 6.0, 8.0, 20.0, 10.0]
    rows = [
        {"scenario": "s", "seed": i, "found": True, "outcome": "found", "replay_altitude_loss_m": o}
        for i, o in enumerate(oracle_loss)
    ]
    pol = {
        "s": [
            {"seed": i, "recovered": True, "altitude_loss_m": p} for i, p in enumerate(policy_loss)
        ]
    }
    c = oracle.compare(rows, pol)["s"]
    ratios = [max(1.0, p) / max(1.0, o) for p, o in zip(policy_loss, oracle_loss, strict=True)]
    assert c["loss_ratio_mean"] == pytest.approx(sum(ratios) / len(ratios))
    lo, hi = c["loss_ratio_ci"]
    assert min(ratios) <= lo < c["loss_ratio_mean"] < hi <= max(ratios)
    assert oracle.compare(rows, pol)["s"]["loss_ratio_ci"] == (lo, hi)
    assert c["oracle_loss_mean_m"] == pytest.approx(sum(oracle_loss) / 6)
    assert c["policy_success_ci"] == (pytest.approx(0.6097, abs=1e-3), 1.0)  # Wilson, 6 of 6


def test_compare_counts_two_sub_metre_losses_as_equal():
    """Both losses are floored at 1 m: a start where both lose under a metre counts 1 (not 0
    or a fraction, as a floor on the oracle's alone gave), a sub-metre optimum does not blow
    the ratio up, and a policy that truly loses less than the oracle still counts below 1."""
    pairs = [(0.0, 0.0), (0.4, 0.0), (0.3, 0.9), (3.0, 0.2), (1.0, 2.0)]  # (policy, oracle) m
    rows = [
        {"scenario": "s", "seed": i, "found": True, "outcome": "found", "replay_altitude_loss_m": o}
        for i, (_, o) in enumerate(pairs)
    ]
    pol = {
        "s": [
            {"seed": i, "recovered": True, "altitude_loss_m": p} for i, (p, _) in enumerate(pairs)
        ]
    }
    assert [oracle.loss_ratio(p, o) for p, o in pairs] == [1.0, 1.0, 1.0, 3.0, 0.5]
    assert oracle.compare(rows, pol)["s"]["loss_ratio_mean"] == pytest.approx(6.5 / 5)
    # the starts that make the mean, largest first; a start the policy fails is not one
    pol["s"].append({"seed": 9, "recovered": False, "altitude_loss_m": 50.0})
    rows.append({**rows[0], "seed": 9})
    assert oracle.largest_ratios(rows, pol, 2) == {"s": [(3, 3.0, 0.2, 3.0), (0, 0.0, 0.0, 1.0)]}
    assert oracle.largest_ratios(rows, pol, 0) == {}  # none asked: no scenario listed


def test_gtm_oracle_cli_rejects_bad_arguments(tmp_path, capsys):
    assert (
        oracle.main(
            [
                "--suite",
                "configs/benchmarks/longitudinal.yaml",
                "--out",
                str(tmp_path),
                "--workers",
                "0",
            ]
        )
        == 2
    )
    assert "--workers must be >= 1" in capsys.readouterr().err
    assert (
        oracle.main(
            [
                "--suite",
                "configs/benchmarks/longitudinal.yaml",
                "--out",
                str(tmp_path),
                "--scenarios",
                "spin",
            ]
        )
        == 2
    )
    assert "not in the suite" in capsys.readouterr().err
    for opt in ("--mu-init", "--bound-push"):
        args = ["--suite", "configs/benchmarks/full.yaml", "--out", str(tmp_path), opt, "0"]
        assert oracle.main(args) == 2
        assert f"{opt} must be in (0, 1)" in capsys.readouterr().err


def test_shipped_policy_dir_matches_variant_and_fit():
    """The policy warm start comes only from a shipped policy of the same env and fit."""
    long18 = oracle.shipped_policy_dir(LONG, {})
    assert long18 is not None and long18.name == "longitudinal"
    long19 = oracle.shipped_policy_dir(LONG, {"aero": "cunis2019"})
    assert long19 is not None and long19.name == "longitudinal_cunis2019"
    assert oracle.shipped_policy_dir(FULL, {}).name == "full"
    # a fit no shipped policy was trained on: no policy guess
    assert oracle.shipped_policy_dir(LONG, {"aero": "report-longitudinal"}) is None


def test_policy_guess_flies_with_its_training_observation(tmp_path, monkeypatch):
    """A shipped policy trained with ``observation_history`` still warm-starts the oracle:
    its guess flies an env with the run's history (it used to be refused for its
    observation shape, and the oracle went on without it), and the flight is the same
    physics as the start's (the baseline's env is the start's own)."""
    pytest.importorskip("stable_baselines3")
    from policy_util import write_untrained_policy

    write_untrained_policy(tmp_path, LONG, {"observation_history": 3})
    monkeypatch.setattr(oracle, "shipped_policy_dir", lambda *a: tmp_path)
    setup = oracle._Setup(LONG, "nose_low", 0, None)
    ctrl = {c[0]: c for c in oracle._controllers(setup)}
    assert set(ctrl) == {"policy_guess", "baseline_guess"}
    _, predict, norm, pkw = ctrl["policy_guess"]
    assert pkw["observation_history"] == 3
    assert "observation_history" not in ctrl["baseline_guess"][3]
    X, U, A = oracle._rollout(setup, predict, norm, 5, env_kwargs=pkw)
    assert X.shape[0] == U.shape[0] == A.shape[0] == 5 and np.all(np.isfinite(X))
    # the same actions in the start's env fly the same states, bit for bit
    env = gym.make(LONG, **setup.env_kwargs).unwrapped
    env.reset(seed=0, options=setup.reset_options)
    for a, x in zip(A, X, strict=True):
        env.step(a)
        assert np.array_equal(env.model_state, x)


def test_projected_guess_is_a_trajectory_of_the_nlp_dynamics():
    """The rate-projected flight of the baseline keeps every servo demand inside the rate
    limit, so the env's clip never acts and the NLP's multiple-shooting defects vanish
    (the NLP's step has no rate clip; it equals model.step to 1e-12 where the clip is
    inactive; its engine clip is the env's at width 0). The flight as flown hits the rate
    limit on this start (the baseline pulls hard): its defects are not small. Tolerance
    1e-9 in scaled units (states of order 1)."""
    setup = oracle._Setup(LONG, "nose_low", 0, None)
    prob = oracle._Problem(setup, 60)
    g_core = ca.Function("d", [prob.w, prob.p], [prob.g_core])

    def defects(w):
        return g_core(w, 0.0)

    w_s, r = setup.par[oracle.P.SERVO_W], setup.par[oracle.P.SERVO_RATE]
    _, predict, _, _ = next(c for c in oracle._controllers(setup) if c[0] == "baseline_guess")
    out = {}
    for project in (True, False):
        X, U, _ = oracle._rollout(setup, predict, None, 60, project=project)
        v = oracle._decision_controls(setup, U)
        g = np.array(defects(prob.pack(X, v, "main"))).ravel()
        n_dyn = prob.nZ
        out[project] = (np.abs(g[:n_dyn]).max(), np.abs(g[n_dyn:]).max())
    d_proj, rate_proj = out[True]
    d_raw, rate_raw = out[False]
    assert d_proj < 1e-9 and rate_proj <= r, out
    assert rate_raw > r and d_raw > 1e-4, out  # the projection was needed
    assert np.isfinite(w_s)


def test_incumbent_from_a_guess_when_ipopt_stops_early():
    """IPOPT capped at 1 iteration cannot converge; a controller's recovering flight is
    still a recovery the env confirms: found, with IPOPT's status and the source named,
    and the reported loss equal to an independent replay's."""
    r = oracle.solve(LONG, "custom", 0, time_limit_s=4.5, state=MILD, max_iter=1)
    assert r.status == "Maximum_Iterations_Exceeded"
    assert r.found and r.outcome == oracle.FOUND and r.source in oracle.SOURCES, r.reason
    rp = oracle.replay(r.env_id, r.scenario, r.seed, r.actions, r.env_kwargs, r.state)
    assert rp["metrics"]["recovered"]
    assert rp["metrics"]["altitude_loss_m"] == r.replay_altitude_loss_m
    if r.source != "ipopt":
        assert r.altitude_loss_m == r.replay_altitude_loss_m
    row = r.row()
    assert row["source"] == r.source and "recovering:" in row["reason"]


def test_control_bounds_keep_the_model_clear_of_its_command_clip():
    """The model clips each command to the env's limits; IPOPT relaxes a bound by 1e-8. At
    a limit + 1e-8 the step's derivative with respect to that control is zero (the clip's
    flat side: the Newton model loses the control); at the NLP's bound (CONTROL_MARGIN
    inside) + 1e-8 it is the full derivative, for every surface and the throttle."""
    setup = oracle._Setup(LONG, "nose_low", 0, None)
    F = oracle._interval_function(setup)
    x, v = ca.MX.sym("x", setup.n_state), ca.MX.sym("v", setup.n_ctrl)
    jac = ca.Function("j", [x, v], [ca.jacobian(F(x, v, 0.05)[0], v)])
    lo, hi = oracle.control_bounds(setup)
    lim_lo, lim_hi = lo - oracle.CONTROL_MARGIN, hi + oracle.CONTROL_MARGIN
    relax = 1e-8  # IPOPT's bound_relax_factor (bounds of magnitude <= 1)
    assert oracle.CONTROL_MARGIN > 10 * relax
    for i in range(setup.n_ctrl):
        for side in (-1.0, 1.0):
            vm = 0.5 * (lo + hi)
            vm[i] = (hi[i] if side > 0 else lo[i]) + side * relax
            inside = np.abs(np.array(jac(setup.x0, vm))[:, i]).max()
            vm[i] = (lim_hi[i] if side > 0 else lim_lo[i]) + side * relax
            outside = np.abs(np.array(jac(setup.x0, vm))[:, i]).max()
            assert inside > 1e-4 and outside == 0.0, (i, side, inside, outside)


@SLOW
def test_jit_gives_the_same_recovery():
    """The gcc-compiled interval function is the same arithmetic: the mild upset's optimum
    agrees with the virtual machine's to 0.05 m (IPOPT's path may differ by rounding)."""
    a = oracle.solve(LONG, "custom", 0, time_limit_s=4.5, state=MILD)
    b = oracle.solve(LONG, "custom", 0, time_limit_s=4.5, state=MILD, jit=True)
    _check_replay(b)
    assert abs(a.replay_altitude_loss_m - b.replay_altitude_loss_m) < 0.05


ENGINE_CASES = [(LONG, {}), (LONG, {"aero": "cunis2019"}), (FULL, {})]


@pytest.mark.parametrize(("env_id", "kwargs"), ENGINE_CASES)
def test_nlp_engine_clip_equals_the_env_when_the_output_leaves_idle_max(env_id, kwargs):
    """The env clips the engine lag's output b0 e1 + b1 e2 to idle..max while the lag
    states are free; with its zero (b1 < 0) the output dips below idle when the throttle
    opens from idle and overshoots the maximum. On such a throttle history (from the
    deep_stall start, at idle: 7 s full, 6.5 s idle) the oracle's interval function with
    the clip's width 0 equals ``model.step`` (1e-12 relative longitudinal, 1e-10 6-DoF, as
    the interval test above); with the oracle's width its thrust is within width / 2 of
    the kernels' (the smooth clip's bound) at every 5 ms state, and the unclipped output
    (the old formulation's thrust) is not: it is more than 1 N away."""
    from gtm_gym.dynamics.kernels import _engine_thrust

    setup = oracle._Setup(env_id, "deep_stall", 0, kwargs)
    model, par = setup.model, setup.par
    F = oracle._interval_function(setup)
    width = oracle.ENGINE_CLIP_WIDTHS_N[-1]
    sm = symbolic.SymbolicModel(model, rate_limit=False, engine_clip_width_n=width)
    e1s, e2s = ca.SX.sym("e1"), ca.SX.sym("e2")
    thrust_nlp = ca.Function("t", [e1s, e2s], [sm.engine_output(e1s, e2s)])
    i1, i2 = setup.eng
    x = setup.x0.copy()
    assert abs(_engine_thrust.py_func(x[i1], x[i2], par) - setup.t_idle) < 1e-9  # at idle
    tol = 1e-10 if setup.full else 1e-12
    raw, worst, worst_raw = [], 0.0, 0.0
    history = [1.0] * 140 + [0.0] * 130  # throttle 0..1, 20 Hz (7 s full, 6.5 s idle)
    for thr in history:
        v = np.array(setup.u0, dtype=float)  # surfaces held, in rad
        # the elevator towards 0.1 rad up (a flight that stays sane), inside the servo rate
        # limit (the NLP imposes that limit as a constraint, its step has no rate clip)
        si, ci = setup.surfaces[1 if setup.full else 0][:2]
        step = 0.9 * par[oracle.P.SERVO_RATE] / par[oracle.P.SERVO_W]
        v[ci] = x[si] + np.clip(-0.1 - x[si], -step, step)
        v[setup.thr_i] = thr
        u = setup.commands(v[None])[0]
        want = x.copy()
        for _ in range(setup.n_sub):  # the env's 5 ms steps, to see the output after each
            want = model.step(want, u, n_sub=1)
            t_env = _engine_thrust.py_func(want[i1], want[i2], par)
            r = par[oracle.P.ENG_B0] * want[i1] + par[oracle.P.ENG_B1] * want[i2]
            raw.append(r)
            worst = max(worst, abs(float(thrust_nlp(want[i1], want[i2])) - t_env))
            worst_raw = max(worst_raw, abs(r - t_env))
        got = np.array(F(x, v, 0.0)[0]).ravel()
        assert np.all(np.abs(got - want) <= tol * np.maximum(np.abs(want), 1.0)), got - want
        x = want
    raw = np.array(raw)
    assert raw.min() < setup.t_idle - 1.0 and raw.max() > setup.t_max + 1.0, (raw.min(), raw.max())
    assert worst <= width / 2 + 1e-12, worst
    assert worst_raw > 1.0, worst_raw


def test_oracle_solves_the_drawn_aircraft():
    """Under randomize= the optimiser models the episode's drawn aircraft (parameters and
    scaled aero tables, the success speed), and its plan recovers that aircraft in the env."""
    kw = {"randomize": "strong"}
    setup = oracle._Setup(LONG, "custom", 3, kw, MILD)
    assert np.array_equal(setup.par, setup.env._PAR[0])
    assert not np.array_equal(setup.par, setup.env._setup.model.par)
    r = oracle.solve(LONG, "custom", 3, env_kwargs=kw, time_limit_s=4.5, state=MILD)
    _check_replay(r)
    assert abs(r.replay_altitude_loss_m - r.altitude_loss_m) < 0.05


def test_oracle_refuses_what_it_does_not_model(tmp_path, capsys):
    for kw in ({"turbulence": "light"}, {"wind": {"speed_mps": 5.0}}):
        with pytest.raises(ValueError, match=next(iter(kw))):
            oracle.solve(LONG, "custom", 0, env_kwargs=kw, time_limit_s=4.5, state=MILD)
    args = ["--suite", "configs/benchmarks/full_robust.yaml", "--out", str(tmp_path)]
    assert oracle.main(args) == 2
    assert "turbulence must be None" in capsys.readouterr().err
    assert oracle.unmodelled_arguments({"randomize": "strong", "sensor_noise": "high"}) == ""


def test_gtm_oracle_seeds_option(tmp_path, capsys, monkeypatch):
    base = ["--suite", "configs/benchmarks/longitudinal.yaml", "--out", str(tmp_path)]
    assert oracle.main([*base, "--seeds", "1,x"]) == 2
    assert "--seeds must be comma-separated integers" in capsys.readouterr().err
    assert oracle.main([*base, "--seeds", "3,999"]) == 2
    assert "--seeds [999] not in the suite" in capsys.readouterr().err
    # only the seeds asked for, in every scenario that lists them (the tasks, not solved)
    suite = {"env_id": LONG, "env_kwargs": {}, "scenarios": {"stall": [0, 1, 2], "nose_low": [2]}}
    tasks: list = []
    monkeypatch.setattr(oracle, "_map_tasks", lambda t, w, done: tasks.extend(t) or "test")
    oracle.run_suite(suite, tmp_path, seeds=[2])
    assert [(t[1], t[2]) for t in tasks] == [("stall", 2), ("nose_low", 2)]


def test_resume_solves_errored_starts_again(tmp_path, monkeypatch):
    # a start whose solve raised is kept out of the resumed set; a found one stays solved
    suite = {"env_id": LONG, "env_kwargs": {}, "scenarios": {"stall": [0, 1]}}
    stored = [
        {"scenario": "stall", "seed": 0, "outcome": "found", "status": "Solve_Succeeded"},
        {"scenario": "stall", "seed": 1, "outcome": oracle.NONE_FOUND, "status": "error"},
    ]
    (tmp_path / "oracle.json").write_text(
        json.dumps({"command": "", "results": [dict(r, actions=[]) for r in stored]})
    )
    tasks: list = []
    monkeypatch.setattr(oracle, "_map_tasks", lambda t, w, done: tasks.extend(t) or "test")
    rows = oracle.run_suite(suite, tmp_path)
    assert [(t[1], t[2]) for t in tasks] == [("stall", 1)]
    assert [(r["seed"], r["status"]) for r in rows] == [(0, "Solve_Succeeded")]
