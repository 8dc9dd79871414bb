"""A recovery oracle: the least-altitude-loss recovery from an upset, by trajectory optimisation.

    gtm-oracle --suite configs/benchmarks/longitudinal.yaml --out benchmarks/results/oracle

For one start (env id, scenario, seed: the start a benchmark suite uses), :func:`solve`
finds the sequence of the env's own 20 Hz actions that reaches the env's success condition
and holds it, and minimises the altitude lost, under the limits the env enforces. Method:
multiple shooting with CasADi and IPOPT on the env's discrete step, written symbolically
from the same coefficient tables (:mod:`gtm_gym.dynamics.symbolic`: ten 5 ms ROS2 steps
per agent step, servos, engine lag). The env clips the engine's output (the second-order
lag's ``b0 * e1 + b1 * e2``) to idle..max while the lag states are free, and with its zero
(``b1 < 0``) that output dips below idle whenever the throttle opens from idle and
overshoots past the maximum; the NLP's step clips it the same way, with each kink of the
clip rounded over :data:`ENGINE_CLIP_WIDTHS_N` (its thrust within half that width of the
env's, so the two step functions agree to that; IPOPT stalls on the exact clip at idle).
Decision variables: the commands of every agent step (surfaces in rad, throttle 0..1;
converted to the env's action scale exactly) and the state at every agent step.
Constraints at every agent step, as the env tests them:

- failure limits (altitude floor, load factor, overspeed) and the data's envelope (alpha,
  |beta|, |p_hat|, |q_hat|, |r_hat|), with a small margin so the env's strict tests pass;
- the servo rate limit, as a constraint on the servo's demand at the start of each step
  (where it is largest: a first-order servo closes on a held command), instead of the
  simulator's clip;
- the success condition (alpha, pitch, bank, flight path, rates, speed) on the last
  ``hold_s / dt`` steps of the horizon, so the env declares success at the horizon's end
  at the latest.

The objective is the altitude lost (the start altitude minus the lowest altitude, as the
env's ``altitude_loss_m``), plus a small penalty on command changes.

Warm starts and incumbent: the shipped policy of the same variant and fit and the baseline
are flown from the start (as they fly, and with their surface commands projected into the
servo rate limit, which makes the flight a trajectory of the NLP's own dynamics); IPOPT
starts from the best recovering projected flight. Every recovering replay is an upper
bound on the optimum, so the result is the least replayed altitude loss among IPOPT's
final iterate and those flights (``source`` says which), even when IPOPT stops at its cap.

The proof is the env: the solution's actions are replayed through ``gym.make`` with the
same seed; a start counts as recovered (``outcome == "found"``) only if the env says so,
and the reported loss of IPOPT's answer is the replay's (``altitude_loss_m`` keeps the
plan's: they differ by the rounded clip's effect, 1.5e-4 m on deep_stall where IPOPT
converged; a converged solve whose replay misses the success test is repeated once with
the clip rounded over :data:`ENGINE_CLIP_REFINE_N`).
Perturbed aircraft: under ``randomize=`` or a list of ``aero=`` models the optimiser models
the episode's drawn aircraft (``env.unwrapped.episode_model()``: its parameters, scaled aero
tables and success speed), so the answer is what that aircraft can do; the robust policy
(``agents/pretrained/full_robust``) is flown as one more warm start. Turbulence and wind are
refused (:func:`unmodelled_arguments`); sensor noise and observation delay change nothing
an open-loop action sequence does. The suites ``configs/benchmarks/*_robust_still_air.yaml``
are the robust suites without turbulence, for this.
When the optimiser finds nothing, probes try to certify that nothing exists: the least
peak airspeed with every other limit kept (above the overspeed limit: "infeasible by
probe"), and the least altitude loss with the altitude floor lifted (below the floor:
"infeasible by probe"). IPOPT is a local method, so a probe's value is a locally optimal
bound, not a proof; without a certificate the outcome is "none found" with IPOPT's status.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import csv
import io
import itertools
import json
import math
import os
import shlex
import statistics
import sys
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np

import gtm_gym  # noqa: F401  (registers the environments)
from gtm_gym.dynamics.kernels import FC, FS, LC, LS
from gtm_gym.dynamics.parameters import P
from gtm_gym.envs import core
from gtm_gym.envs.layout import CF, END

FOUND, NONE_FOUND, INFEASIBLE = "found", "none_found", "infeasible_by_probe"
OUTCOMES = (FOUND, NONE_FOUND, INFEASIBLE)
CUSTOM = "custom"  # the scenario name of a start given as an exact state
DEFAULT_HORIZONS_S = (8.0, 15.0)
# margins that make the env's strict tests pass at the optimiser's tolerance
MARGIN_RAD = 1e-4
MARGIN_MPS = 1e-3
MARGIN_G = 1e-4
MARGIN_M = 1e-3
MARGIN_QHAT = 1e-6
# the NLP's control bounds lie this far inside the env's limits (rad; throttle fraction):
# clear of the model's command clip by more than IPOPT's bound relaxation (control_bounds)
CONTROL_MARGIN = 1e-6
# command-change penalty (per step, commands in action-scale units): small next to metres
SMOOTHING = 1e-3
# the engine output's idle/maximum clip, smoothed (gtm_gym.dynamics.symbolic.smooth_clip):
# the widths (N) of the continuation, each solve from the previous answer; the last one's
# thrust is within width / 2 of the env's clipped thrust (benchmarks/results/oracle.md)
ENGINE_CLIP_WIDTHS_N = (0.05,)
# the width of one more solve when IPOPT converged but the replay missed the success test
ENGINE_CLIP_REFINE_N = 0.005


# IPOPT's return statuses of a converged solve
IPOPT_CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def _require_casadi():
    try:
        import casadi as ca
    except ImportError as e:
        raise ImportError("the oracle needs casadi: pip install 'gtm-gym[oracle]'") from e
    return ca


@dataclass
class OracleResult:
    """One start's oracle result (data; ``actions`` one row per agent step, env scale)."""

    env_id: str
    scenario: str
    seed: int
    outcome: str
    """"found" (the replay recovered), "none_found" or "infeasible_by_probe"."""
    found: bool
    status: str
    """IPOPT's return status of the last solve that decided the outcome."""
    source: str
    """What the reported recovery is: "ipopt" (the optimiser's final iterate, converged or
    not), "policy_guess", "robust_policy_guess" (perturbed envs) or "baseline_guess" (a
    controller's flight, replayed), "" if none."""
    reason: str
    actions: np.ndarray
    altitude_loss_m: float
    """The optimiser's figure (start altitude minus the lowest planned altitude) when
    ``source`` is "ipopt"; for a guess, its replay's (the guess is a flight of the env)."""
    replay_altitude_loss_m: float
    time_to_recover_s: float
    """From the replay (the env's ``time_to_recover_s``)."""
    peak_nz: float
    replay_nz_max: float
    replay_termination_reason: str
    horizon_s: float
    iterations: int
    wall_time_s: float
    cpu_time_s: float
    """This process's CPU time for the start (the wall time depends on the machine's load)."""
    probe: dict = field(default_factory=dict)
    env_kwargs: dict = field(default_factory=dict)
    state: dict | None = None
    trajectory: dict = field(default_factory=dict)
    """The replay's flight quantities per step (t, altitude_m, alpha_deg, nz, eta_deg, ...)."""

    def row(self) -> dict:
        """The scalar fields (what the CSV holds)."""
        d = asdict(self)
        for k in ("actions", "trajectory", "env_kwargs", "probe", "state"):
            d.pop(k)
        d["probe"] = ";".join(f"{k}={v}" for k, v in self.probe.items())
        d["n_actions"] = len(self.actions)
        return d


def unmodelled_arguments(env_kwargs: dict) -> str:
    """Why the optimiser cannot model an env with these arguments ("" if it can): the
    turbulence (a field the flight path samples) and the wind are not in its model;
    ``randomize=``, a list of ``aero=`` models (it solves the episode's drawn aircraft),
    ``sensor_noise`` and ``observation_delay_steps`` are (the actions are open loop)."""
    bad = [k for k in ("turbulence", "wind") if env_kwargs.get(k) is not None]
    if not bad:
        return ""
    return (
        f"{' and '.join(bad)} must be None: the optimiser does not model them (randomize, "
        "a list of aero models, sensor_noise and observation_delay_steps are fine)"
    )


# --------------------------------------------------------------------------- the problem
class _Setup:
    """What the optimiser needs from one env: model, limits, start, action map."""

    def __init__(
        self,
        env_id: str,
        scenario: str | None,
        seed: int,
        env_kwargs: dict | None,
        state: dict | None = None,
    ) -> None:
        kw = dict(env_kwargs or {})
        if scenario not in (None, CUSTOM):
            kw["scenario"] = scenario
        self.env_kwargs = kw
        self.env_id = env_id
        self.scenario = scenario
        env = gym.make(env_id, **kw).unwrapped
        s = env.setup  # the env's resolved configuration and model
        if s.cfg["action_mode"] != "absolute":
            raise ValueError(
                "oracle: action_mode must be 'absolute' (delta actions are not supported)"
            )
        unmodelled = unmodelled_arguments(s.cfg)
        if unmodelled:
            raise ValueError(f"oracle: {unmodelled}")
        self.env = env
        self.seed = int(seed)
        self.state = dict(state) if state else None
        self.reset_options = {"state": self.state} if self.state else None
        _, info = env.reset(seed=seed, options=self.reset_options)
        self.info0 = info
        self.full = s.kind == core.FULL
        # the aircraft this episode flies (randomize= / a list of aero= models: the drawn one)
        self.model, speed_min = env.episode_model()
        self.par = self.model.par
        self.cfg = s.cfg_array.copy()  # thresholds exactly as the kernel tests them
        self.cfg[CF.S_SPEED] = speed_min
        self.perturbed = bool(s.perturbed)
        self.dt = float(s.dt_agent)
        self.n_sub = int(s.n_sub)
        self.max_steps = int(s.max_steps)
        self.x0 = env.model_state.copy()
        self.u0 = env.commands.copy()
        self.n_state = FS.N if self.full else LS.N
        self.n_ctrl = FC.N if self.full else LC.N
        hold, n = 0.0, 0
        while True:  # the env's hold counter, in its own float arithmetic
            n += 1
            hold += self.dt
            if hold >= self.cfg[CF.S_HOLD] - 1e-9:
                break
        self.n_hold = n
        p = self.par
        if self.full:
            self.surfaces = (
                (FS.XI, FC.XI, P.XI_MIN, P.XI_MAX),
                (FS.ETA, FC.ETA, P.ETA_MIN, P.ETA_MAX),
                (FS.ZETA, FC.ZETA, P.ZETA_MIN, P.ZETA_MAX),
            )
            self.eng = (FS.ENG1, FS.ENG2)
            self.alt_i = FS.ALT
            self.thr_i = FC.THRUST
        else:
            self.surfaces = ((LS.ETA, LC.ETA, P.ETA_MIN, P.ETA_MAX),)
            self.eng = (LS.ENG1, LS.ENG2)
            self.alt_i = LS.ALT
            self.thr_i = LC.THRUST
        self.t_idle, self.t_max = float(p[P.T_IDLE]), float(p[P.T_MAX])
        self.surface_lag = self.model.surface_lag
        self.engine_lag = self.model.engine_lag

    # decision controls: surfaces in rad, throttle 0..1 -> commands (rad, N) -> actions
    def commands(self, v: np.ndarray) -> np.ndarray:
        u = np.array(v, dtype=float)
        u[..., self.thr_i] = self.t_idle + u[..., self.thr_i] * (self.t_max - self.t_idle)
        return u

    def commands_of_actions(self, a: np.ndarray) -> np.ndarray:
        """One action vector -> the commands the env makes of it (core.apply_actions)."""
        u = np.array(self.u0, dtype=float)
        for _, ci, lo, hi in self.surfaces:
            ai = float(a[ci if self.full else 0])
            u[ci] = ai * self.par[hi] if ai >= 0.0 else -ai * self.par[lo]
        u[self.thr_i] = self.t_idle + 0.5 * (float(a[-1]) + 1.0) * (self.t_max - self.t_idle)
        return u

    def actions(self, u: np.ndarray) -> np.ndarray:
        """Commands -> the env's actions (the exact inverse of core.apply_actions)."""
        a = np.empty_like(u)
        for _, ci, lo, hi in self.surfaces:
            c = u[:, ci]
            a[:, ci if self.full else 0] = np.where(c >= 0, c / self.par[hi], -c / self.par[lo])
        a[:, -1] = 2.0 * (u[:, self.thr_i] - self.t_idle) / (self.t_max - self.t_idle) - 1.0
        return np.clip(a, -1.0, 1.0)


def _state_scale(setup: _Setup) -> tuple[np.ndarray, np.ndarray]:
    """(offset, scale) of the state: X = offset + scale * Z keeps the NLP well scaled."""
    off = np.zeros(setup.n_state)
    if setup.full:
        sc = np.ones(FS.N)
        sc[[FS.NORTH, FS.EAST, FS.ALT]] = 100.0
        sc[[FS.U, FS.V, FS.W]] = [20.0, 5.0, 10.0]
        sc[[FS.XI, FS.ETA, FS.ZETA]] = 0.3
        sc[[FS.ENG1, FS.ENG2]] = [100.0, 50.0]
        off[[FS.NORTH, FS.EAST, FS.ALT]] = setup.x0[[FS.NORTH, FS.EAST, FS.ALT]]
    else:
        sc = np.array([10.0, 1.0, 1.0, 1.0, 100.0, 100.0, 0.3, 100.0, 50.0])
        off[[LS.ALT, LS.X]] = setup.x0[[LS.ALT, LS.X]]
    return off, sc


OUT_LONG = ("V", "alpha", "gamma", "theta", "q", "qhat", "nz", "altitude")
OUT_FULL = (
    "V",
    "alpha",
    "beta",
    "gamma",
    "theta",
    "phi",
    "p",
    "q",
    "r",
    "phat",
    "qhat",
    "rhat",
    "nz",
    "altitude",
)


_INTERVALS: dict = {}  # the interval function per model (and jit), built once per process
# The last solver of each mode, kept alive: CasADi caches a function's derivatives only while
# something uses them, and with jit each new derivative is a gcc run (minutes, GBs of memory);
# without jit, the symbolic derivatives of the 6-DoF step are rebuilt otherwise
_LAST_SOLVERS: dict = {}
_JIT_DIR: list[str] = []


def _jit_options() -> dict:
    """CasADi's jit through gcc -O1, its temporary files in a directory of this process."""
    if not _JIT_DIR:
        import tempfile

        _JIT_DIR.append(tempfile.mkdtemp(prefix="gtm_oracle_jit_") + os.sep)
    d = _JIT_DIR[0]
    return {
        "jit": True,
        "compiler": "shell",
        "jit_cleanup": True,
        "jit_options": {"compiler": "gcc", "flags": ["-O1"], "verbose": False, "directory": d},
    }


def _interval_function(s: _Setup, jit: bool = False):
    """One agent step of the env (``n_sub`` physics steps, no rate clip, the engine output's
    idle/maximum clip smoothed) as a CasADi function ``(x, v, width) -> (x_next, outputs)``;
    ``width`` (N) is the :func:`~gtm_gym.dynamics.symbolic.smooth_clip` width (0: the env's
    clip exactly).

    It depends on the model only (not on the start), so it is built once per process and
    model; with ``jit`` it and the derivatives IPOPT asks for are compiled by gcc (-O1)
    the first time they are used (about a minute per process and model; measured faster
    per iteration: benchmarks/results/oracle.md)."""
    ca = _require_casadi()
    from gtm_gym.dynamics.symbolic import SymbolicModel

    key = (
        s.env_id,
        repr(sorted((k, repr(v)) for k, v in s.env_kwargs.items() if k != "scenario")),
        np.asarray(s.par).tobytes(),
        s.n_sub,
        s.full,
        bool(jit),
    )
    if key in _INTERVALS:
        return _INTERVALS[key]
    width = ca.SX.sym("width")  # the engine clip's smoothing width (N)
    sm = SymbolicModel(s.model, rate_limit=False, engine_clip_width_n=width)
    nx, nu = s.n_state, s.n_ctrl
    x = ca.SX.sym("x", nx)
    v = ca.SX.sym("v", nu)  # decision controls (throttle 0..1)
    u = [v[i] for i in range(nu)]
    u[s.thr_i] = s.t_idle + v[s.thr_i] * (s.t_max - s.t_idle)
    xs = sm.step([x[i] for i in range(nx)], u, s.n_sub)
    out = sm.outputs(xs, u)
    names = OUT_FULL if s.full else OUT_LONG
    F = ca.Function(
        "interval",
        [x, v, width],
        [ca.vertcat(*xs), ca.vertcat(*(out[k] for k in names))],
        _jit_options() if jit else {},
    )
    _INTERVALS[key] = F
    return F


class _Problem:
    """The multiple-shooting NLP for one start and horizon (built once, solved by modes)."""

    def __init__(
        self, setup: _Setup, n_steps: int, jit: bool = False, elastic_nz: float = 0.0
    ) -> None:
        ca = _require_casadi()
        self.ca = ca
        self.s = s = setup
        self.N = N = int(n_steps)
        nx, nu = s.n_state, s.n_ctrl
        F = _interval_function(s, jit)
        self.jit = bool(jit)
        self.out_names = OUT_FULL if s.full else OUT_LONG
        Fm = F.map(N)
        off, sc = _state_scale(s)
        self.off, self.sc = off, sc
        Z = ca.MX.sym("Z", nx, N)
        V = ca.MX.sym("V", nu, N)
        e = ca.MX.sym("e", 1)  # the epigraph variable: lowest altitude or peak airspeed
        self.p = ca.MX.sym("width", 1)  # the engine clip's smoothing width (N), a parameter
        X = ca.repmat(ca.DM(off), 1, N) + ca.repmat(ca.DM(sc), 1, N) * Z
        Xprev = ca.horzcat(ca.DM(s.x0), X[:, : N - 1])
        Xn, Out = Fm(Xprev, V, self.p)
        # elastic load factor: per node a slack s >= 0 widens both nz limits, at a cost of
        # elastic_nz per g and node in the objective (an exact penalty: s = 0 wherever the
        # limits can be kept), so the iterates need not keep nz inside the limits first
        self.elastic_nz = float(elastic_nz)
        self.nS = N if self.elastic_nz > 0.0 else 0
        self.sl = ca.MX.sym("s_nz", self.nS)
        self.w = ca.vertcat(ca.vec(Z), ca.vec(V), self.sl, e)
        self.nZ, self.nV = nx * N, nu * N
        g_dyn = ca.vec((Xn - X) / ca.repmat(ca.DM(sc), 1, N))
        oi = {k: i for i, k in enumerate(self.out_names)}
        self.oi = oi
        rows = [g_dyn]
        # servo rate limit at the start of each step (the largest demand of the step)
        if s.surface_lag:
            w_s = float(s.par[P.SERVO_W])
            for si, ci, _, _ in s.surfaces:
                rows.append(ca.vec(w_s * (V[ci, :] - Xprev[si, :])).T)
        self.g_core = ca.vertcat(*[ca.vec(r) for r in rows])
        self.Out, self.X, self.V_ = Out, X, V
        self.e = e
        # smoothing: command changes in action-scale units
        scale_u = np.ones(nu)
        for _, ci, lo, hi in s.surfaces:
            scale_u[ci] = 1.0 / max(abs(s.par[lo]), abs(s.par[hi]))
        Vs = ca.repmat(ca.DM(scale_u), 1, N) * V
        v0 = np.array(s.u0, dtype=float)
        v0[s.thr_i] = (v0[s.thr_i] - s.t_idle) / (s.t_max - s.t_idle)
        dV = Vs - ca.horzcat(ca.DM(scale_u * v0), Vs[:, : N - 1])
        self.smooth = SMOOTHING * ca.sumsqr(dV)
        self.alt = X[s.alt_i, :]
        self.Vair = Out[oi["V"], :]
        # the guesses' load factor, for their slacks (elastic only)
        self._nz_fn = ca.Function("nz", [Z, V, self.p], [Out[oi["nz"], :]]) if self.nS else None

    # ---------------------------------------------------------------- bounds
    def _node_bounds(self, mode: str) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on Out (n_out x N): failure limits everywhere, success on the last steps."""
        s, c, N, oi = self.s, self.s.cfg, self.N, self.oi
        lo = np.full((len(self.out_names), N), -np.inf)
        hi = np.full((len(self.out_names), N), np.inf)
        lo[oi["alpha"]] = c[CF.E_ALPHA_MIN] + MARGIN_RAD
        hi[oi["alpha"]] = c[CF.E_ALPHA_MAX] - MARGIN_RAD
        lo[oi["qhat"]], hi[oi["qhat"]] = -c[CF.E_QHAT] + MARGIN_QHAT, c[CF.E_QHAT] - MARGIN_QHAT
        if s.full:
            lo[oi["beta"]], hi[oi["beta"]] = -c[CF.E_BETA] + MARGIN_RAD, c[CF.E_BETA] - MARGIN_RAD
            for k, ck in (("phat", CF.E_PHAT), ("rhat", CF.E_RHAT)):
                lo[oi[k]], hi[oi[k]] = -c[ck] + MARGIN_QHAT, c[ck] - MARGIN_QHAT
        if not self.nS:  # elastic: as constraints with the slacks (build)
            lo[oi["nz"]], hi[oi["nz"]] = self.nz_limits()
        if mode != "probe_speed":
            hi[oi["V"]] = c[CF.F_OVERSPEED] - MARGIN_MPS
        if mode != "probe_floor":
            lo[oi["altitude"]] = c[CF.F_ALT_FLOOR] + MARGIN_M
        # success, held over the last n_hold steps
        w = slice(max(0, N - s.n_hold), N)
        hi[oi["alpha"], w] = c[CF.S_ALPHA] - MARGIN_RAD
        hi[oi["theta"], w] = c[CF.S_PITCH] - MARGIN_RAD
        lo[oi["gamma"], w] = c[CF.S_GAMMA] + MARGIN_RAD
        lo[oi["V"], w] = c[CF.S_SPEED] + MARGIN_MPS
        rate = c[CF.S_RATE] - MARGIN_RAD
        for k in ("p", "q", "r") if s.full else ("q",):
            lo[oi[k], w], hi[oi[k], w] = -rate, rate
        if s.full:
            bank = c[CF.S_BANK] - MARGIN_RAD
            lo[oi["phi"], w], hi[oi["phi"], w] = -bank, bank
        return lo, hi

    def nz_limits(self) -> tuple[float, float]:
        """The load-factor limits the plan keeps (the env's, inside by the margin)."""
        c = self.s.cfg
        return c[CF.F_NZ_MIN] + MARGIN_G, c[CF.F_NZ_MAX] - MARGIN_G

    def build(self, mode: str):
        """(solver, lbg, ubg, lbx, ubx) of a mode: "main", "probe_speed" or "probe_floor"."""
        ca, s, N = self.ca, self.s, self.N
        lo, hi = self._node_bounds(mode)
        g = [self.g_core, ca.vec(self.Out)]
        lbg = [np.zeros(self.nZ)]
        ubg = [np.zeros(self.nZ)]
        if s.surface_lag:
            r = float(s.par[P.SERVO_RATE])
            lbg.append(np.full(N * len(s.surfaces), -r))
            ubg.append(np.full(N * len(s.surfaces), r))
        lbg.append(lo.T.ravel())  # ca.vec is column-major: node by node
        ubg.append(hi.T.ravel())
        alt0 = float(s.x0[s.alt_i])
        if mode == "probe_speed":
            # e = peak airspeed: V_k <= e
            g.append((self.Vair - self.e).T)
            lbg.append(np.full(N, -np.inf))
            ubg.append(np.zeros(N))
            f = self.e / 10.0 + self.smooth
        else:
            # e = lowest altitude (m above the start): e <= alt_k - alt0, e <= 0
            g.append(((self.e * 10.0) - (self.alt - alt0)).T / 10.0)
            lbg.append(np.full(N, -np.inf))
            ubg.append(np.zeros(N))
            f = -self.e + self.smooth
        if self.nS:
            nz = self.Out[self.oi["nz"], :].T
            nz_lo, nz_hi = self.nz_limits()
            g += [nz - self.sl, nz + self.sl]
            lbg += [np.full(N, -np.inf), np.full(N, nz_lo)]
            ubg += [np.full(N, nz_hi), np.full(N, np.inf)]
            f = f + self.elastic_nz * ca.sum1(self.sl)
        G = ca.vertcat(*g)
        nlp = {"x": self.w, "p": self.p, "f": f, "g": G}
        opts = {
            "ipopt.print_level": 0,
            "print_time": False,
            "ipopt.max_iter": self.max_iter,
            "ipopt.tol": 1e-7,
            "ipopt.acceptable_tol": 1e-5,
            "ipopt.constr_viol_tol": 1e-8,
            "ipopt.max_wall_time": self.max_wall_s,
            "ipopt.mu_strategy": "adaptive",
            "ipopt.sb": "yes",
        }
        opts.update({f"ipopt.{k}": v for k, v in self.ipopt_options.items()})
        solver = ca.nlpsol(f"oracle_{mode}", "ipopt", nlp, opts)
        _LAST_SOLVERS[mode] = solver  # after building the new one (see _LAST_SOLVERS)
        lo_v, hi_v = control_bounds(s)
        lbv = np.repeat(lo_v[:, None], N, axis=1)
        ubv = np.repeat(hi_v[:, None], N, axis=1)
        ebounds = (-np.inf, np.inf) if mode == "probe_speed" else (-np.inf, 0.0)
        lbx = np.concatenate(
            [np.full(self.nZ, -np.inf), lbv.T.ravel(), np.zeros(self.nS), [ebounds[0]]]
        )
        ubx = np.concatenate(
            [np.full(self.nZ, np.inf), ubv.T.ravel(), np.full(self.nS, np.inf), [ebounds[1]]]
        )
        return solver, np.concatenate(lbg), np.concatenate(ubg), lbx, ubx

    max_iter = 600
    max_wall_s = 3600.0
    ipopt_options: dict = {}

    # ---------------------------------------------------------------- guesses / unpacking
    def pack(self, X: np.ndarray, Vc: np.ndarray, mode: str) -> np.ndarray:
        """Decision vector from states X (N, nx) and decision controls (N, nu)."""
        Z = (X - self.off) / self.sc
        alt = X[:, self.s.alt_i] - self.s.x0[self.s.alt_i]
        if mode == "probe_speed":
            e = float(np.max(self._speeds(X)))
        else:
            e = min(0.0, float(alt.min()) / 10.0)
        return np.concatenate([Z.ravel(), Vc.ravel(), self._slacks(Z, Vc), [e]])

    def _slacks(self, Z: np.ndarray, Vc: np.ndarray) -> np.ndarray:
        """The elastic slacks of a guess: each node's load-factor excess (0 inside)."""
        if self._nz_fn is None:
            return np.zeros(0)
        nz = np.array(self._nz_fn(Z.T, Vc.T, 0.0)).ravel()
        lo, hi = self.nz_limits()
        return np.maximum(0.0, np.maximum(nz - hi, lo - nz))

    def _speeds(self, X: np.ndarray) -> np.ndarray:
        if self.s.full:
            return np.linalg.norm(X[:, [FS.U, FS.V, FS.W]], axis=1)
        return X[:, LS.V]

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        w = np.asarray(w, dtype=float).ravel()
        nx, nu, N = self.s.n_state, self.s.n_ctrl, self.N
        Z = w[: self.nZ].reshape(N, nx)
        Vc = w[self.nZ : self.nZ + self.nV].reshape(N, nu)
        return self.off + self.sc * Z, Vc, float(w[-1])

    def outputs(self, w: np.ndarray, width_n: float = 0.0) -> np.ndarray:
        """Planned node outputs (N, n_out), with the engine clip of that width (0: exact)."""
        f = self.ca.Function("o", [self.w, self.p], [self.Out])
        return np.array(f(w, width_n)).T


# --------------------------------------------------------------------------- guesses
PRETRAINED = Path(__file__).resolve().parent / "pretrained"
GUESS_SOURCES = ("policy_guess", "robust_policy_guess", "baseline_guess")
SOURCES = ("ipopt", *GUESS_SOURCES)
RATE_SHRINK = 1.0 - 1e-9  # a projected command's servo demand, as a fraction of the limit


@dataclass
class _Guess:
    """One controller's closed-loop flight from the start (``n`` steps, past the episode's
    end), the warm start it gives, and the env's verdict on its actions."""

    source: str
    projected: bool
    X: np.ndarray
    """States after each step (n, nx)."""
    U: np.ndarray
    """Commands of each step (n, nu)."""
    actions: np.ndarray
    metrics: dict | None = None
    """The replay's episode metrics (``oracle.replay`` through ``gym.make``)."""
    replay: dict | None = None


def _rollout(
    setup: _Setup,
    predict: Callable,
    normalizer,
    n_steps: int,
    project: bool = False,
    env_kwargs: dict | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """States (N, nx), commands (N, nu) and actions (N, n_act) of a policy in the env,
    continued past the episode's end (the compiled step does not care), as a warm start.

    ``project``: each surface command is moved towards the servo's position until its
    demand at the start of the step is inside the servo rate limit (the NLP's constraint),
    so the env's rate clip never acts and the flight is a trajectory of the NLP's own
    dynamics (defects only from the engine clip's rounding, ``width / 2`` in thrust): a
    feasible point for the dynamics, not just a nearby one.

    ``env_kwargs``: the env the controller flies (default the start's): a policy's own
    observation arguments (:func:`_controllers`), which leave the dynamics as they are."""
    kw = setup.env_kwargs if env_kwargs is None else env_kwargs
    env = gym.make(setup.env_id, **kw).unwrapped
    obs, _ = env.reset(seed=setup.seed, options=setup.reset_options)
    X, U, A = [], [], []
    w_s, r_max = float(setup.par[P.SERVO_W]), float(setup.par[P.SERVO_RATE])
    for _ in range(n_steps):
        o = obs[None, :]
        if normalizer is not None:
            o = normalizer(o)
        a = np.clip(np.asarray(predict(o), dtype=np.float64).reshape(-1), -1.0, 1.0)
        if project:
            c = setup.commands_of_actions(a)
            x = env.model_state
            if setup.surface_lag:
                for si, ci, _, _ in setup.surfaces:
                    lim = r_max * RATE_SHRINK / w_s
                    c[ci] = min(max(c[ci], x[si] - lim), x[si] + lim)
            # inside the NLP's control bounds (_decision_controls clips to control_bounds:
            # CONTROL_MARGIN inside the limits), so the projected flight is a point of the NLP
            c = setup.commands(_decision_controls(setup, c[None])[0])
            a = setup.actions(c[None])[0]
        obs, code = env.step_past_end(a)  # the env's own step kernel, past termination
        x = env.model_state.copy()
        if not np.all(np.isfinite(x)) or (X and code == END.NON_FINITE):
            x = X[-1].copy() if X else setup.x0.copy()
        X.append(x)
        U.append(env.commands.copy())
        A.append(a.copy())
    env.close()
    return np.array(X), np.array(U), np.array(A)


def _controllers(setup: _Setup) -> list[tuple[str, Callable, object, dict]]:
    """(source, predict, normalizer, env_kwargs): the shipped policy of this variant and fit
    (if its folder exists and its config names the same env and fit), flown with its
    training run's observation arguments (``observation``, ``observation_history``), then
    the baseline, flown in the start's env."""
    out: list[tuple[str, Callable, object, dict]] = []
    policies = [("policy_guess", shipped_policy_dir(setup.env_id, setup.env_kwargs))]
    if setup.perturbed:  # a perturbed aircraft: the robust policy too, if there is one
        policies.append(("robust_policy_guess", robust_policy_dir(setup.env_id)))
    for source, pol in policies:
        if pol is None:
            continue
        from .evaluate import resolve_policy, with_policy_observation

        try:
            kw = with_policy_observation(str(pol), setup.env_kwargs)
            predict, norm, _ = resolve_policy(str(pol), setup.env_id, kw)
        except Exception as e:  # a warm start, not a requirement: say why and go on
            print(f"oracle: no policy guess from {pol}: {type(e).__name__}: {e}", file=sys.stderr)
        else:
            out.append((source, predict, norm, kw))
    names = setup.env.observation_names
    if "alpha" in names:
        from .baseline import BaselinePolicy

        bp = BaselinePolicy(names, "full" if setup.full else "longitudinal")

        def predict_bp(o):
            return bp.predict(o, deterministic=True)[0]

        out.append(("baseline_guess", predict_bp, None, dict(setup.env_kwargs)))
    return out


def shipped_policy_dir(env_id: str, env_kwargs: dict | None = None) -> Path | None:
    """``agents/pretrained/<variant>`` (fit cunis2018) or ``<variant>_cunis2019``, if that
    folder exists and its ``config.yaml`` trains on the same env id and aero fit; else None."""
    import yaml

    kw = dict(env_kwargs or {})
    fit = kw.get("aero", "cunis2018")
    if not isinstance(fit, str) or fit not in ("cunis2018", "cunis2019"):
        return None
    variant = "longitudinal" if "Longitudinal" in env_id else "full"
    path = PRETRAINED / (variant if fit == "cunis2018" else f"{variant}_{fit}")
    cfg_path = path / "config.yaml"
    if not (path / "model.zip").is_file() or not cfg_path.is_file():
        return None
    cfg = yaml.safe_load(cfg_path.read_text(encoding="utf-8")) or {}
    trained = dict(cfg.get("env_kwargs") or {})
    if cfg.get("env_id") != env_id or trained.get("aero", "cunis2018") != fit:
        return None
    return path


def robust_policy_dir(env_id: str) -> Path | None:
    """``agents/pretrained/full_robust`` for the 6-DoF env if its model and config exist (it
    trains on both fits under randomisation), else None."""
    path = PRETRAINED / "full_robust"
    if "Longitudinal" in env_id or not (path / "model.zip").is_file():
        return None
    return path if (path / "config.yaml").is_file() else None


def _guesses(setup: _Setup, n_steps: int) -> list[_Guess]:
    """Every controller's flight, as flown and rate-projected, each replayed through the
    env (the replay is the proof: a recovering guess is an upper bound on the optimum)."""
    out = []
    for source, predict, norm, kw in _controllers(setup):
        for project in (True, False):
            X, U, A = _rollout(setup, predict, norm, n_steps, project=project, env_kwargs=kw)
            rp = replay(
                setup.env_id,
                setup.scenario,
                setup.seed,
                A,
                {k: v for k, v in setup.env_kwargs.items() if k != "scenario"},
                setup.state,
            )
            out.append(_Guess(source, project, X, U, A, rp["metrics"], rp))
    return out


def control_bounds(setup: _Setup) -> tuple[np.ndarray, np.ndarray]:
    """The NLP's bounds on the decision controls (surfaces in rad, throttle 0..1): the
    env's limits, each moved inside by :data:`CONTROL_MARGIN`. The model clips every
    command to those limits (as the env does), and IPOPT relaxes a bound by about 1e-8
    (``bound_relax_factor``): a control on a bound at exactly the limit sits on the clip's
    kink, where the model's derivative with respect to it drops to zero (a guard: the
    6-DoF nose_low solves that ride full aileron and rudder stalled with and without it,
    benchmarks/results/oracle.md)."""
    lo = np.zeros(setup.n_ctrl)
    hi = np.ones(setup.n_ctrl)
    for _, ci, lo_i, hi_i in setup.surfaces:
        lo[ci], hi[ci] = setup.par[lo_i], setup.par[hi_i]
    return lo + CONTROL_MARGIN, hi - CONTROL_MARGIN


def _decision_controls(setup: _Setup, U: np.ndarray) -> np.ndarray:
    """Commands (rad, N) -> decision controls (rad, throttle 0..1), inside the NLP's bounds."""
    v = np.array(U, dtype=float)
    v[:, setup.thr_i] = (v[:, setup.thr_i] - setup.t_idle) / (setup.t_max - setup.t_idle)
    lo, hi = control_bounds(setup)
    return np.clip(v, lo, hi)


# --------------------------------------------------------------------------- replay
# per-step flight quantities of a flown episode (replay, fly_policy), from info["flight"]
_TRAJECTORY_KEYS = (
    "t",
    "altitude_m",
    "alpha_deg",
    "nz",
    "eta_deg",
    "thrust_n",
    "V_mps",
    "theta_deg",
    "q_dps",
    "phi_deg",
)


def _record(tr: dict[str, list], t: float, f: dict) -> None:
    """Append one step's flight quantities ``f`` (an ``info["flight"]``) at time ``t``."""
    for k, v in zip(
        _TRAJECTORY_KEYS,
        (
            t,
            f["altitude_m"],
            math.degrees(f["alpha_rad"]),
            f["nz_g"],
            math.degrees(f["eta_rad"]),
            f["thrust_n"],
            f["V_mps"],
            math.degrees(f["theta_rad"]),
            math.degrees(f["q_rad_s"]),
            math.degrees(f.get("phi_rad", 0.0)),  # longitudinal: no bank
        ),
        strict=True,
    ):
        tr[k].append(v)


def _fly(env: gym.Env, seed: int, options: dict | None, act: Callable) -> dict:
    """One episode of ``env`` from ``reset(seed, options)``, ``act(k, obs)`` giving step k's
    action: the env's metrics, the trajectory (:data:`_TRAJECTORY_KEYS`) and the actions
    applied. Closes the env."""
    obs, info = env.reset(seed=seed, options=options)
    tr: dict[str, list] = {k: [] for k in _TRAJECTORY_KEYS}
    _record(tr, 0.0, info["flight"])
    used = []
    while True:
        a = np.asarray(act(len(used), obs), dtype=np.float64)
        used.append(a)
        obs, _, term, trunc, info = env.step(a)
        _record(tr, info["time_s"], info["flight"])
        if term or trunc:
            break
    env.close()
    return {
        "metrics": info["episode_metrics"],
        "trajectory": {k: np.array(v) for k, v in tr.items()},
        "actions": np.array(used),
    }


def replay(
    env_id: str,
    scenario: str | None,
    seed: int,
    actions: np.ndarray,
    env_kwargs: dict | None = None,
    state: dict | None = None,
) -> dict:
    """Step the actions through ``gym.make`` from the same seed (and ``state``, the reset
    option); the env's metrics plus the trajectory. After the last action it holds it
    until the episode ends."""
    kw = dict(env_kwargs or {})
    if scenario not in (None, CUSTOM):
        kw["scenario"] = scenario
    env = gym.make(env_id, **kw)
    hold = np.zeros(env.action_space.shape)

    def act(k: int, _obs) -> np.ndarray:
        return actions[min(k, len(actions) - 1)] if len(actions) else hold

    return _fly(env, seed, {"state": state} if state else None, act)


def fly_policy(
    predict: Callable, normalizer, env_id: str, scenario: str, seed: int, env_kwargs: dict
) -> dict:
    """One deterministic episode of a controller (``predict`` on the observation batch,
    after ``normalizer`` if any: :func:`agents.evaluate.resolve_policy`'s pair) from the
    start ``seed`` of ``scenario``: the same metrics, trajectory and actions (clipped to the
    action space, as the env applies them) as :func:`replay`."""

    def act(_k: int, obs: np.ndarray) -> np.ndarray:
        o = obs[None, :] if normalizer is None else normalizer(obs[None, :])
        return np.clip(np.asarray(predict(o), dtype=np.float64).reshape(-1), -1.0, 1.0)

    return _fly(gym.make(env_id, scenario=scenario, **env_kwargs), seed, None, act)


# --------------------------------------------------------------------------- solve
def solve(  # noqa: C901 (formulation, probe and replay in one documented sequence)
    env_id: str,
    scenario: str,
    seed: int,
    env_kwargs: dict | None = None,
    time_limit_s: float | None = None,
    *,
    max_iter: int = 600,
    max_wall_s: float = 3600.0,
    state: dict | None = None,
    guesses: bool = True,
    jit: bool = False,
    verbose: bool = False,
    ipopt_options: dict | None = None,
    elastic_nz: float = 0.0,
) -> OracleResult:
    """The least-altitude-loss recovery of one start (see the module docstring).

    ``state``: start from this exact state instead of the scenario's draw (the env's
    ``reset(options={"state": ...})`` keys). ``time_limit_s``: the horizon (at most the
    env's ``max_episode_seconds``); default: long enough for the best recovering guess
    (its recovery time + the success hold + 1 s, at least 8 s), else
    :data:`DEFAULT_HORIZONS_S` in turn (the longer one only if the shorter finds nothing).
    ``max_iter`` / ``max_wall_s``: IPOPT's caps per solve.

    Warm starts and incumbent (``guesses``): the shipped policy of this variant and fit
    (:func:`shipped_policy_dir`) and the baseline are flown from the start, as they fly and
    with their surface commands projected into the servo rate limit; each flight's actions
    are replayed through ``gym.make``. IPOPT starts from the best recovering projected
    flight (else the policy's, else the baseline's). Every recovering replay is an upper
    bound on the optimum: the result is the least replayed altitude loss among IPOPT's
    final iterate (converged or not) and the guesses, ``source`` says which; ``status``
    stays IPOPT's. A start where a guess recovers is never probed (it is feasible).
    ``jit``: compile the model's interval function with gcc (:func:`_interval_function`).
    ``ipopt_options``: extra IPOPT options (names without the ``ipopt.`` prefix) for every
    solve, e.g. :func:`ipopt_warm_options` (the setting that made the 6-DoF solves converge).
    ``elastic_nz`` > 0: the load-factor limits become elastic (a slack per node, penalised
    by this much per g and node in the objective; about 100 makes a violation cost more
    than any altitude it saves); the replay through the env still decides what recovers.
    """
    t_start = time.perf_counter()
    cpu_start = time.process_time()
    setup = _Setup(env_id, scenario, seed, env_kwargs, state)
    limit = setup.max_steps * setup.dt
    hold_s = setup.n_hold * setup.dt
    if time_limit_s is not None:
        if not (isinstance(time_limit_s, (int, float)) and 0 < time_limit_s <= limit + 1e-9):
            raise ValueError(
                f"time_limit_s must be in (0, {limit}] s (the env's limit), got {time_limit_s!r}"
            )
    log = (lambda *a: print(*a, file=sys.stderr)) if verbose else (lambda *a: None)
    flights = _guesses(setup, setup.max_steps) if guesses else []
    recovering = [g for g in flights if g.metrics and g.metrics["recovered"]]
    for g in flights:
        m = g.metrics or {}
        how = "projected" if g.projected else "as flown"
        log(
            f"  {g.source} ({how}): {m.get('termination_reason')}, "
            f"loss {m.get('altitude_loss_m', float('nan')):.2f} m"
        )
    best_guess = min(recovering, key=lambda g: float(g.metrics["altitude_loss_m"]), default=None)
    if time_limit_s is not None:
        horizons = [float(time_limit_s)]
    elif best_guess is not None:
        t_rec = float(best_guess.metrics["time_to_recover_s"])
        h = max(DEFAULT_HORIZONS_S[0], math.ceil(2.0 * (t_rec + hold_s + 1.0)) / 2.0)
        horizons = [min(h, limit)]
    else:
        horizons = sorted({min(h, limit) for h in DEFAULT_HORIZONS_S})
    # the warm start: the best recovering projected flight, else the first projected one
    projected = [g for g in flights if g.projected]
    warm = min(
        (g for g in projected if g in recovering),
        key=lambda g: float(g.metrics["altitude_loss_m"]),
        default=projected[0] if projected else None,
    )
    iters = 0
    last = None
    for h in horizons:
        N = int(round(h / setup.dt))
        if N < setup.n_hold:
            raise ValueError(f"time_limit_s {h} is shorter than the success hold time")
        prob = _Problem(setup, N, jit, elastic_nz)
        prob.max_iter, prob.max_wall_s = max_iter, max_wall_s
        prob.ipopt_options = dict(ipopt_options or {})
        if warm is None:
            Xg = np.repeat(setup.x0[None], N, axis=0)
            Vg = np.repeat(_decision_controls(setup, setup.u0[None]), N, axis=0)
        else:
            Xg, Vg = warm.X[:N], _decision_controls(setup, warm.U[:N])
        probe: dict = {}
        res = None
        if recovering:
            # feasible (a replay recovered): no probe, one solve from the warm start
            res = _attempt(prob, "main", prob.pack(Xg, Vg, "main"), log)
            iters += res["iter"]
        else:
            # a warm start that breaks the altitude floor or the overspeed limit marks a
            # start that may be beyond recovery: probe that limit first (IPOPT runs an
            # infeasible problem to its cap, a probe settles it), then solve from its answer
            floor_hit = float(Xg[:, setup.alt_i].min()) < setup.cfg[CF.F_ALT_FLOOR]
            speed_hit = float(prob._speeds(Xg).max()) > setup.cfg[CF.F_OVERSPEED]  # noqa: SLF001
            modes = ["probe_floor", "probe_speed"] if floor_hit else ["probe_speed", "probe_floor"]
            if not (floor_hit or speed_hit):
                res = _attempt(prob, "main", prob.pack(Xg, Vg, "main"), log)
                iters += res["iter"]
            if res is None or not res["ok"]:
                for mode in modes:
                    pr = _attempt(prob, mode, prob.pack(Xg, Vg, mode), log)
                    iters += pr["iter"]
                    if not pr["ok"]:
                        probe[mode] = f"not converged ({pr['status']})"
                        continue
                    X, Vc, e = prob.unpack(pr["w"])
                    if mode == "probe_speed":
                        peak = float(np.max(prob.outputs(pr["w"])[:, prob.oi["V"]]))
                        probe["least_peak_airspeed_mps"] = round(peak, 3)
                        lim = setup.cfg[CF.F_OVERSPEED]
                        if peak > lim:
                            res = dict(
                                pr,
                                certificate=f"least peak airspeed {peak:.1f} m/s > "
                                f"overspeed limit {lim:.1f} m/s",
                            )
                            break
                    else:
                        low = float(np.min(X[:, setup.alt_i]))
                        probe["least_loss_lowest_altitude_m"] = round(low, 3)
                        floor = setup.cfg[CF.F_ALT_FLOOR]
                        if low < floor:
                            res = dict(
                                pr,
                                certificate=f"least-loss recovery reaches "
                                f"{low:.1f} m, below the altitude floor "
                                f"{floor:.1f} m",
                            )
                            break
                    # feasible for the real problem up to the probed limit: warm start from it
                    again = _attempt(prob, "main", prob.pack(X, Vc, "main"), log)
                    iters += again["iter"]
                    res = again
                    if again["ok"]:
                        break
                if res is None:  # probes first, none converged: the plain solve as a last try
                    res = _attempt(prob, "main", prob.pack(Xg, Vg, "main"), log)
                    iters += res["iter"]
        cand = None if "certificate" in res else _ipopt_candidate(setup, prob, res)
        if cand is not None and not cand["recovered"] and res["ok"] and setup.engine_lag:
            # converged, but the rounded clip's thrust (within width / 2 of the env's) was
            # enough to miss the env's success test by its margins: once more, sharper
            again = _attempt(prob, res["mode"], res["w"], log, (ENGINE_CLIP_REFINE_N,))
            iters += again["iter"]
            if again["ok"]:
                res = again
                cand = _ipopt_candidate(setup, prob, res)
        last = (prob, res, probe, h, cand)
        if (cand is not None and cand["recovered"]) or "certificate" in res or recovering:
            break
    prob, res, probe, h, cand = last
    wall = (time.perf_counter() - t_start, time.process_time() - cpu_start)
    return _result(setup, res, probe, h, iters, wall, cand, recovering)


def _ipopt_candidate(setup: _Setup, prob: _Problem, res: dict) -> dict:
    """IPOPT's final iterate (converged or not) as actions, replayed through the env."""
    X, Vc, _ = prob.unpack(res["w"])
    out = prob.outputs(res["w"], res.get("width_n", 0.0))
    actions = setup.actions(setup.commands(Vc))
    alt0 = float(setup.x0[setup.alt_i])
    kw = {k: v for k, v in setup.env_kwargs.items() if k != "scenario"}
    rp = replay(setup.env_id, setup.scenario, setup.seed, actions, kw, setup.state)
    return {
        "recovered": bool(rp["metrics"]["recovered"]),
        "replay": rp,
        "loss": max(0.0, alt0 - float(X[:, setup.alt_i].min())),
        "peak_nz": float(out[:, prob.oi["nz"]].max()),
    }


def _attempt(
    prob: _Problem,
    mode: str,
    w0: np.ndarray,
    log,
    widths_n: Sequence[float] | None = None,
) -> dict:
    """Solve one mode from ``w0``: once per engine-clip width in ``widths_n`` (default
    :data:`ENGINE_CLIP_WIDTHS_N`), each from the previous answer (a continuation towards
    the env's clip); the last solve's answer, the iterations of all."""
    solver, lbg, ubg, lbx, ubx = prob.build(mode)
    widths = tuple(ENGINE_CLIP_WIDTHS_N if widths_n is None else widths_n)
    if not prob.s.engine_lag:
        widths = widths[-1:]  # no engine lag, no clip to smooth: one solve
    w, it, res = np.asarray(w0, dtype=float), 0, None
    for width in widths:
        t0 = time.perf_counter()
        sol = solver(x0=w, lbg=lbg, ubg=ubg, lbx=lbx, ubx=ubx, p=width)
        st = solver.stats()
        status = str(st.get("return_status", "?"))
        ok = bool(st.get("success", False)) or status in IPOPT_CONVERGED
        it += int(st.get("iter_count", 0))
        w = np.array(sol["x"]).ravel()
        log(
            f"  {mode} (engine clip width {width:g} N): {status} in "
            f"{int(st.get('iter_count', 0))} iterations, {time.perf_counter() - t0:.1f} s, "
            f"f = {float(sol['f']):.4f}"
        )
        res = {"ok": ok, "status": status, "iter": it, "w": w, "mode": mode, "width_n": width}
    return res


def _result(
    setup: _Setup,
    res: dict,
    probe: dict,
    horizon: float,
    iters: int,
    wall: tuple[float, float],
    cand: dict | None,
    recovering: list[_Guess],
) -> OracleResult:
    """The outcome: the least replayed altitude loss among the recovering candidates (IPOPT's
    final iterate and the guesses), else "infeasible by probe" / "none found"."""
    scenario, seed = setup.scenario, setup.seed
    base = dict(
        env_id=setup.env_id,
        scenario=scenario,
        seed=int(seed),
        status=res["status"],
        horizon_s=horizon,
        iterations=iters,
        wall_time_s=wall[0],
        cpu_time_s=wall[1],
        probe=probe,
        env_kwargs={k: v for k, v in setup.env_kwargs.items() if k != "scenario"},
        state=setup.state,
    )
    nan = float("nan")
    # (replay loss, preference, source, replay, optimiser's loss, planned peak nz)
    options = []
    if cand is not None and cand["recovered"]:
        m = cand["replay"]["metrics"]
        options.append(
            (float(m["altitude_loss_m"]), 0, "ipopt", cand["replay"], cand["loss"], cand["peak_nz"])
        )
    for g in recovering:
        lost = float(g.metrics["altitude_loss_m"])
        rank = 1 + GUESS_SOURCES.index(g.source)
        options.append((lost, rank, g.source, g.replay, lost, float(g.metrics["nz_max"])))
    if options:
        loss_rp, _, source, rp, loss, peak = min(options, key=lambda o: (o[0], o[1]))
        m = rp["metrics"]
        others = ", ".join(f"{o[2]} {o[0]:.2f} m" for o in sorted(options, key=lambda o: o[:2]))
        ipopt_note = ""
        if source != "ipopt" and cand is not None:
            end = cand["replay"]["metrics"]["termination_reason"]
            ipopt_note = f"; IPOPT's iterate {'recovered' if cand['recovered'] else end}"
        return OracleResult(
            outcome=FOUND,
            found=True,
            source=source,
            reason=f"replayed through the env: recovered ({source}; recovering: {others}"
            f"{ipopt_note})",
            actions=rp["actions"],
            altitude_loss_m=loss,
            replay_altitude_loss_m=loss_rp,
            time_to_recover_s=float(m["time_to_recover_s"]),
            peak_nz=peak,
            replay_nz_max=float(m["nz_max"]),
            replay_termination_reason=m["termination_reason"],
            trajectory=rp["trajectory"],
            **base,
        )
    empty = dict(
        actions=np.zeros((0, setup.n_ctrl)),
        altitude_loss_m=nan,
        source="",
        replay_altitude_loss_m=nan,
        time_to_recover_s=nan,
        peak_nz=nan,
        replay_nz_max=nan,
        replay_termination_reason="",
    )
    if "certificate" in res:
        return OracleResult(
            outcome=INFEASIBLE, found=False, reason=res["certificate"], **empty, **base
        )
    why = (
        f"IPOPT: {res['status']}"
        if not res["ok"]
        else f"IPOPT: {res['status']} but the replay did not recover: "
        f"{cand['replay']['metrics']['termination_reason'] if cand else '?'}"
    )
    return OracleResult(
        outcome=NONE_FOUND,
        found=False,
        reason=f"{why}; no guess recovered; probes: {probe or '-'}",
        **empty,
        **base,
    )


# --------------------------------------------------------------------------- tables
# Altitude losses below this count as this in the loss ratio, the policy's and the oracle's
# alike, so that near-zero losses (starts from which both flights climb) neither dominate a
# mean ratio nor let a sub-metre flight count as better than the oracle: two flights that
# both lose less than a metre count 1. (1 m is the floor the oracle's loss always had.)
LOSS_RATIO_FLOOR_M = 1.0


def loss_ratio(policy_loss_m: float, oracle_loss_m: float) -> float:
    """Policy over oracle altitude loss, each floored at :data:`LOSS_RATIO_FLOOR_M`."""
    return max(policy_loss_m, LOSS_RATIO_FLOOR_M) / max(oracle_loss_m, LOSS_RATIO_FLOOR_M)


def compare(oracle_rows: Sequence[dict], policy_results: dict[str, Sequence[dict]]) -> dict:
    """The three results-table columns per scenario, from oracle rows and policy episodes.

    ``oracle_rows``: rows as :meth:`OracleResult.row` (or read back from ``oracle.csv``);
    ``policy_results``: scenario -> episodes with ``seed``, ``recovered``,
    ``altitude_loss_m`` (``gtm-eval``'s ``results.json`` ``episodes``). Only starts in
    both count. Returns scenario -> ``oracle_success`` (fraction of the starts the oracle
    ran that it recovered), ``policy_success_on_oracle_recovered`` with its Wilson 95 %
    interval ``policy_success_ci``, ``loss_ratio_mean`` (mean over starts both recovered of
    policy / oracle altitude loss, both floored at 1 m by :func:`loss_ratio` so that a
    near-zero optimum does not dominate and two sub-metre losses count as equal) with its
    seeded bootstrap 95 % interval over those starts
    ``loss_ratio_ci``, the two mean losses over the same starts (``policy_loss_mean_m``,
    ``oracle_loss_mean_m``, unfloored) and the counts (``oracle_by_guess``: the oracle's
    recoveries whose ``source`` is a guess's flight).
    """
    from .stats import bootstrap_ci, wilson_interval

    out = {}
    for scenario, starts, rec, pairs in _paired_starts(oracle_rows, policy_results):
        pol_loss = [p for _, p, _ in pairs]
        ora_loss = [o for _, _, o in pairs]
        ratios = [loss_ratio(p, o) for _, p, o in pairs]
        out[scenario] = {
            "starts": len(starts),
            "oracle_recovered": len(rec),
            # recoveries that are a controller's flight (IPOPT found nothing better): the
            # loss ratio of the policy over its own flight is 1 by construction there
            "oracle_by_guess": sum(str(r.get("source", "")) in GUESS_SOURCES for r in rec),
            "oracle_infeasible_by_probe": sum(r["outcome"] == INFEASIBLE for r in starts),
            "oracle_success": len(rec) / len(starts),
            "policy_success_on_oracle_recovered": (len(pairs) / len(rec)) if rec else None,
            "policy_success_ci": wilson_interval(len(pairs), len(rec)) if rec else None,
            "loss_ratio_mean": float(np.mean(ratios)) if ratios else None,
            # over starts, not over episodes of one start: how much the figure would move
            # with another draw of the same number of starts
            "loss_ratio_ci": bootstrap_ci(ratios) if ratios else None,
            "policy_loss_mean_m": float(np.mean(pol_loss)) if pol_loss else None,
            "oracle_loss_mean_m": float(np.mean(ora_loss)) if ora_loss else None,
        }
    return out


def _paired_starts(oracle_rows: Sequence[dict], policy_results: dict[str, Sequence[dict]]):
    """Per scenario with starts in both: (scenario, the oracle rows of the starts in both by
    seed, those the oracle recovered, and (seed, policy loss m, oracle replay loss m) of those
    the policy recovers too). The start selection :func:`compare` and
    :func:`largest_ratios` share."""
    by_start = {(str(r["scenario"]), int(r["seed"])): r for r in oracle_rows}
    for scenario, episodes in policy_results.items():
        pol = {int(m["seed"]): m for m in episodes}
        seeds = sorted(seed for (sc, seed) in by_start if sc == scenario and seed in pol)
        if not seeds:
            continue
        starts = [by_start[(scenario, s)] for s in seeds]
        rec = [r for r in starts if _truthy(r["found"])]
        pairs = [
            (
                int(r["seed"]),
                float(pol[int(r["seed"])]["altitude_loss_m"]),
                float(r["replay_altitude_loss_m"]),
            )
            for r in rec
            if bool(pol[int(r["seed"])]["recovered"])
        ]
        yield scenario, starts, rec, pairs


def largest_ratios(
    oracle_rows: Sequence[dict], policy_results: dict[str, Sequence[dict]], n: int
) -> dict[str, list[tuple[int, float, float, float]]]:
    """Per scenario, the ``n`` starts both recover with the largest :func:`loss_ratio`, as
    (seed, policy loss m, oracle loss m, ratio), largest first: the starts that make a
    mean ratio of :func:`compare`."""
    out = {}
    for scenario, _, _, pairs in _paired_starts(oracle_rows, policy_results):
        ranked = sorted(((s, p, o, loss_ratio(p, o)) for s, p, o in pairs), key=lambda t: -t[3])
        if ranked and n > 0:
            out[scenario] = ranked[:n]
    return out


def _truthy(v) -> bool:
    return v is True or str(v).lower() in ("true", "1")


def _by_guess(c: dict) -> str:
    n = int(c.get("oracle_by_guess", 0))
    return f"; {n} a guess's flight" if n else ""


def comparison_markdown(columns: dict) -> str:
    """A Markdown table of :func:`compare`'s columns."""
    lines = [
        "| scenario | starts | oracle success | policy success on oracle-recovered "
        "| policy / oracle altitude loss (mean ratio [95 % CI]) | mean loss, policy / oracle (m) |",
        "|---|---|---|---|---|---|",
    ]
    for sc, c in columns.items():
        lines.append(
            f"| {sc} | {c['starts']} | {c['oracle_success']:.0%} ({c['oracle_recovered']}"
            f"{_by_guess(c)}) | {success_cell(c)} | {ratio_cell(c)} | {losses_cell(c)} |"
        )
    return "\n".join(lines) + "\n"


def success_cell(c: dict) -> str:
    """``policy_success_on_oracle_recovered`` of a :func:`compare` column with its interval."""
    ps, ci = c["policy_success_on_oracle_recovered"], c.get("policy_success_ci")
    if ps is None:
        return "-"
    return f"{ps:.0%}" + ("" if ci is None else f" [{ci[0]:.0%}, {ci[1]:.0%}]")


def ratio_cell(c: dict) -> str:
    """``loss_ratio_mean`` of a :func:`compare` column with its bootstrap interval."""
    lr, ci = c["loss_ratio_mean"], c.get("loss_ratio_ci")
    if lr is None:
        return "-"
    return f"{lr:.2f}" + ("" if ci is None else f" [{ci[0]:.2f}, {ci[1]:.2f}]")


def losses_cell(c: dict) -> str:
    """The mean altitude losses (m) of policy and oracle over the starts both recover."""
    p, o = c.get("policy_loss_mean_m"), c.get("oracle_loss_mean_m")
    return "-" if p is None or o is None else f"{p:.1f} / {o:.1f}"


# --------------------------------------------------------------------------- suites
CSV_FIELDS = (
    "env_id",
    "scenario",
    "seed",
    "outcome",
    "found",
    "source",
    "altitude_loss_m",
    "replay_altitude_loss_m",
    "time_to_recover_s",
    "peak_nz",
    "replay_nz_max",
    "replay_termination_reason",
    "status",
    "reason",
    "probe",
    "horizon_s",
    "iterations",
    "wall_time_s",
    "cpu_time_s",
    "n_actions",
)


def ipopt_warm_options(mu_init: float | None = None, bound_push: float | None = None) -> dict:
    """IPOPT options that keep the first iterates near the warm start: ``mu_init`` with the
    monotone barrier strategy (IPOPT's default is 0.1, adaptive, which moves a feasible
    warm start far off its active bounds first), and ``bound_push`` as the
    ``bound_push``/``bound_frac``/``slack_bound_push``/``slack_bound_frac`` (how far the
    start is moved inside its bounds; IPOPT's default 0.01). ``{}`` when both are None
    (IPOPT's defaults, the setting of the longitudinal passes)."""
    out: dict = {}
    if mu_init is not None:
        out.update(mu_strategy="monotone", mu_init=float(mu_init))
    if bound_push is not None:
        for k in ("bound_push", "bound_frac", "slack_bound_push", "slack_bound_frac"):
            out[k] = float(bound_push)
    return out


def _solve_task(args: tuple) -> dict:
    (
        env_id,
        scenario,
        seed,
        env_kwargs,
        time_limit_s,
        max_iter,
        max_wall_s,
        jit,
        ipopt,
        elastic_nz,
    ) = args
    try:
        r = solve(
            env_id,
            scenario,
            seed,
            env_kwargs,
            time_limit_s,
            max_iter=max_iter,
            max_wall_s=max_wall_s,
            jit=jit,
            ipopt_options=ipopt,
            elastic_nz=elastic_nz,
        )
    except Exception as e:
        return {
            "row": {
                "env_id": env_id,
                "scenario": scenario,
                "seed": seed,
                "outcome": NONE_FOUND,
                "found": False,
                "status": "error",
                "reason": f"{type(e).__name__}: {e}",
            },
            "actions": [],
        }
    return {"row": r.row(), "actions": r.actions.tolist()}


def _write_results(out: Path, rows: list[dict], actions: dict, command: str) -> None:
    from .evaluate import atomic_write_text

    rows = sorted(rows, key=lambda r: (str(r["scenario"]), int(r["seed"])))
    buf = io.StringIO()
    buf.write(f"# regenerate: {command}\n")
    w = csv.DictWriter(buf, fieldnames=CSV_FIELDS, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: _fmt_cell(r.get(k, "")) for k in CSV_FIELDS})
    atomic_write_text(out / "oracle.csv", buf.getvalue())
    data = {
        "command": command,
        "results": [
            dict(r, actions=actions.get((str(r["scenario"]), int(r["seed"])), [])) for r in rows
        ],
    }
    atomic_write_text(out / "oracle.json", json.dumps(data, indent=None, default=float))


def _fmt_cell(v):
    if isinstance(v, float):
        return "nan" if not math.isfinite(v) else repr(round(v, 6))
    return v


def coverage_summary(rows: Sequence[dict]) -> str:
    """Outcomes per scenario and the wall time per start of ``rows`` (the figures that
    ``benchmarks/results/oracle.md`` and the README quote; printed by
    ``benchmarks/oracle_import.py`` and ``benchmarks/oracle_summary.py``); where the rows
    have them, the found starts by ``source`` and how many solves IPOPT converged."""
    by_scenario: dict[str, list[dict]] = {}
    for r in rows:
        by_scenario.setdefault(str(r["scenario"]), []).append(r)
    lines = []
    for name, mine in sorted(by_scenario.items()):
        counts = Counter(str(r["outcome"]) for r in mine)
        line = f"{name}: " + ", ".join(f"{n} {k}" for k, n in sorted(counts.items()))
        found = [r for r in mine if _truthy(r.get("found"))]
        loss = [float(r["replay_altitude_loss_m"]) for r in found if "replay_altitude_loss_m" in r]
        if loss:  # the replayed loss of the recoveries (what the env confirmed)
            line += (
                f"; replayed loss of the found mean {statistics.fmean(loss):.2f} m "
                f"({min(loss):.2f}-{max(loss):.2f})"
            )
        # what each recovery is: IPOPT's answer or a controller's flight
        by = Counter(str(r["source"]) for r in found if r.get("source"))
        if by:
            line += "; found by " + ", ".join(f"{k} {n}" for k, n in sorted(by.items()))
        if any("status" in r for r in mine):
            ok = sum(str(r.get("status")) in IPOPT_CONVERGED for r in mine)
            line += f"; IPOPT converged {ok} of {len(mine)}"
        lines.append(line)
    wall = sorted(float(r["wall_time_s"]) for r in rows)
    if wall:
        lines.append(
            f"wall time: {sum(wall):.0f} s over {len(wall)} starts, median "
            f"{statistics.median(wall):.1f} s, mean {statistics.fmean(wall):.1f} s per start"
        )
    return "\n".join(lines)


def suite_env_kwargs(command: str, root: str | os.PathLike = ".") -> dict:
    """The env arguments of the suite named by a ``gtm-oracle`` command (its ``--suite``): the
    rows do not repeat them, and without them a corrected-fit row would be replayed on the
    default 2018 fit. ``{}`` when the command names no suite."""
    from .evaluate import load_suite

    args = shlex.split(command.removeprefix("gtm-oracle "))
    if "--suite" not in args or args.index("--suite") + 1 >= len(args):
        return {}
    suite = load_suite(Path(root) / args[args.index("--suite") + 1])
    return dict(suite.get("env_kwargs") or {})


#: Options of a ``gtm-oracle`` command that choose which starts it solves, where it writes
#: and on how many processes, never how one start is solved: rows made under other values of
#: these are the same rows.
SELECTION_OPTIONS = ("--out", "--scenarios", "--max-starts", "--seeds", "--workers")


def split_command(command: str) -> tuple[list[str], dict[str, str]]:
    """A ``gtm-oracle`` command's solver options (its arguments less
    :data:`SELECTION_OPTIONS`, in order) and its selection options (flag -> value)."""
    args = shlex.split(command.removeprefix("gtm-oracle "))
    chosen = {}
    for flag in SELECTION_OPTIONS:
        if flag in args:
            i = args.index(flag)
            chosen[flag] = args[i + 1] if i + 1 < len(args) else ""
            del args[i : i + 2]
    return args, chosen


def selected_starts(suite: dict, selection: dict[str, str]) -> list[tuple[str, int]]:
    """The (scenario, seed) starts of ``suite`` that a command's selection options
    (:func:`split_command`) choose, scenario by scenario in its order."""
    names = (selection.get("--scenarios") or ",".join(suite["scenarios"])).split(",")
    n = int(selection["--max-starts"]) if selection.get("--max-starts") else None
    only = {int(x) for x in selection["--seeds"].split(",")} if selection.get("--seeds") else None
    starts = []
    for name in names:
        listed = [int(x) for x in suite["scenarios"].get(name, [])]
        chosen = listed[:n] if n else listed
        starts.extend((name, seed) for seed in chosen if only is None or seed in only)
    return starts


def with_scenarios(command: str, names: Sequence[str]) -> str:
    """``command`` with ``names`` appended to its ``--scenarios`` (those it lacks)."""
    args = shlex.split(command)
    i = args.index("--scenarios") + 1
    have = args[i].split(",")
    args[i] = ",".join([*have, *(n for n in names if n not in have)])
    return " ".join(shlex.quote(a) for a in args)


def resume_command(stored: str, command: str, suite: dict) -> str:
    """The command to store for a run of ``command`` resumed into a folder made by
    ``stored``, one that regenerates every row: ``stored`` itself when it selects every start
    ``command`` does (a resume of part of it), ``stored`` with ``command``'s new scenarios
    added when the two differ only in ``--scenarios``, ``command`` when it selects every start
    ``stored`` does. Raises ValueError when their solver options differ (the rows were solved
    another way) or when neither selection holds the other's."""
    (theirs, their_sel), (mine, my_sel) = split_command(stored), split_command(command)
    if theirs != mine:
        raise ValueError(f"the folder holds rows of another command ({stored!r})")
    my_starts, their_starts = (set(selected_starts(suite, x)) for x in (my_sel, their_sel))
    if my_starts <= their_starts:
        return stored
    if all(my_sel.get(f) == their_sel.get(f) for f in ("--max-starts", "--seeds")) and all(
        "--scenarios" in x for x in (my_sel, their_sel)
    ):
        return with_scenarios(stored, my_sel["--scenarios"].split(","))
    if their_starts <= my_starts:
        return command
    raise ValueError(
        f"no one command selects both this run's starts and the folder's ({stored!r}); widen "
        "this run's selection to hold the folder's, or run it into another --out"
    )


def read_folder(folder: str | os.PathLike) -> dict:
    """A ``gtm-oracle --out`` folder's ``oracle.json`` (``command`` and ``results``). Raises
    ValueError naming the file when it is missing, not JSON or not such a result."""
    path = Path(folder) / "oracle.json"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as e:
        raise ValueError(f"{path}: {e.strerror or e}") from None
    except ValueError as e:
        raise ValueError(f"{path}: not JSON ({e})") from None
    if not isinstance(data, dict) or not isinstance(data.get("results"), list):
        raise ValueError(f"{path}: no 'results' list (not a gtm-oracle --out folder)")
    if not isinstance(data.get("command"), str):
        raise ValueError(f"{path}: no 'command' string (not a gtm-oracle --out folder)")
    return data


def read_results(path: str | os.PathLike) -> list[dict]:
    """Rows of an ``oracle.csv`` (numbers parsed; the comment line skipped)."""
    text = Path(path).read_text(encoding="utf-8")
    lines = [ln for ln in text.splitlines() if not ln.startswith("#")]
    rows = []
    for r in csv.DictReader(lines):
        for k in (
            "altitude_loss_m",
            "replay_altitude_loss_m",
            "time_to_recover_s",
            "peak_nz",
            "replay_nz_max",
            "horizon_s",
            "wall_time_s",
            "cpu_time_s",
        ):
            r[k] = float(r[k]) if r.get(k) not in (None, "") else float("nan")
        for k in ("seed", "iterations", "n_actions"):
            r[k] = int(r[k]) if r.get(k) not in (None, "") else 0
        r["found"] = _truthy(r["found"])
        rows.append(r)
    return rows


def _map_tasks(tasks: list[tuple], workers: int, done: Callable[[dict], None]) -> str:
    """Run the tasks: on Ray if RAY_ADDRESS is set and ray imports, else local processes."""
    if os.environ.get("RAY_ADDRESS"):
        try:
            import ray
        except ImportError:
            print(
                "gtm-oracle: RAY_ADDRESS is set but ray is not installed; using local processes",
                file=sys.stderr,
            )
        else:
            if not ray.is_initialized():  # a caller's own connection is used as it is
                ray.init(address=os.environ["RAY_ADDRESS"])
            remote = ray.remote(num_cpus=1)(_solve_task)
            pending = [remote.remote(t) for t in tasks]
            while pending:
                ready, pending = ray.wait(pending, num_returns=1)
                done(ray.get(ready[0]))
            return "ray"
    if workers <= 1:
        for t in tasks:
            done(_solve_task(t))
        return "1 process"
    with cf.ProcessPoolExecutor(max_workers=workers) as ex:
        for fut in cf.as_completed([ex.submit(_solve_task, t) for t in tasks]):
            done(fut.result())
    return f"{workers} processes"


def run_suite(
    suite: dict,
    out: Path,
    workers: int = 1,
    scenarios: Sequence[str] | None = None,
    max_starts: int | None = None,
    time_limit_s: float | None = None,
    max_iter: int = 600,
    max_wall_s: float = 3600.0,
    command: str = "",
    resume: bool = True,
    jit: bool = False,
    ipopt_options: dict | None = None,
    elastic_nz: float = 0.0,
    seeds: Sequence[int] | None = None,
) -> list[dict]:
    """Solve every start of a suite (or the first ``max_starts`` per scenario, or only the
    ``seeds`` listed), writing ``oracle.csv`` / ``oracle.json`` in ``out`` after each start
    (atomically). With ``resume``, the starts already in ``out`` are kept, except those whose
    solve raised (status ``error``), which are solved again. ``ipopt_options``: IPOPT options
    for every solve (:func:`ipopt_warm_options`)."""
    env_id, env_kwargs = suite["env_id"], dict(suite.get("env_kwargs") or {})
    rows: list[dict] = []
    actions: dict = {}
    if resume and (out / "oracle.json").is_file():
        for r in json.loads((out / "oracle.json").read_text(encoding="utf-8"))["results"]:
            if r.get("status") == "error":
                continue  # the solve raised (a gcc build out of memory, say): solve it again
            actions[(str(r["scenario"]), int(r["seed"]))] = r.pop("actions")
            rows.append(r)
    have = {(str(r["scenario"]), int(r["seed"])) for r in rows}
    per_scenario = []
    only = None if seeds is None else {int(x) for x in seeds}
    for name in scenarios or list(suite["scenarios"]):  # in the order asked for
        listed = suite["scenarios"][name]
        chosen = listed[:max_starts] if max_starts else listed
        if only is not None:
            chosen = [x for x in chosen if int(x) in only]
        per_scenario.append(
            [
                (
                    env_id,
                    name,
                    int(seed),
                    env_kwargs,
                    time_limit_s,
                    max_iter,
                    max_wall_s,
                    jit,
                    dict(ipopt_options or {}),
                    float(elastic_nz),
                )
                for seed in chosen
                if (name, int(seed)) not in have
            ]
        )
    # round robin over scenarios: a run stopped early still covers every scenario
    tasks = [t for group in itertools.zip_longest(*per_scenario) for t in group if t]
    out.mkdir(parents=True, exist_ok=True)

    def done(res: dict) -> None:
        r = res["row"]
        rows.append(r)
        actions[(str(r["scenario"]), int(r["seed"]))] = res["actions"]
        _write_results(out, rows, actions, command)
        print(
            f"{r['scenario']:>12} seed {r['seed']:>3}: {r['outcome']:<19} "
            f"loss {_num(r.get('altitude_loss_m'))} m (replay "
            f"{_num(r.get('replay_altitude_loss_m'))} m)  {r.get('status', '')}  "
            f"{_num(r.get('wall_time_s'))} s",
            flush=True,
        )

    print(f"gtm-oracle: {len(tasks)} starts to solve ({len(have)} already in {out})", flush=True)
    mode = _map_tasks(tasks, workers, done)
    print(f"gtm-oracle: {len(tasks)} starts solved on {mode}", flush=True)
    if tasks or not (out / "oracle.csv").is_file():
        _write_results(out, rows, actions, command)
    return rows


def _num(v) -> str:
    try:
        return f"{float(v):.2f}"
    except (TypeError, ValueError):
        return "-"


def _command_to_store(out: Path, command: str, suite: dict, no_resume: bool) -> tuple[str, str]:
    """The command a run into ``out`` stores as the folder's first line (a resume keeps one
    that regenerates every row: :func:`resume_command`), and an error ("" if none)."""
    if no_resume or not (out / "oracle.json").is_file():
        return command, ""
    try:
        return resume_command(read_folder(out)["command"], command, suite), ""
    except ValueError as e:
        return command, (
            f"cannot resume into {out}: {e}; resume it with its command's solver options, "
            "or use --no-resume or another --out"
        )


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="gtm-oracle", description=__doc__.splitlines()[0])
    ap.add_argument("--suite", required=True, help="benchmark YAML (configs/benchmarks/*.yaml)")
    ap.add_argument("--out", required=True, help="directory for oracle.csv and oracle.json")
    ap.add_argument("--workers", type=int, default=1, help="local solver processes")
    ap.add_argument("--scenarios", default=None, help="comma-separated subset of the suite's")
    ap.add_argument(
        "--max-starts", type=int, default=None, help="only the first N seeds of each scenario"
    )
    ap.add_argument(
        "--seeds",
        default=None,
        help="comma-separated seeds: only these starts of each scenario (seeds the suite lists)",
    )
    ap.add_argument(
        "--time-limit",
        type=float,
        default=None,
        help="horizon in s (default: 8 s, then 15 s if nothing is found)",
    )
    ap.add_argument("--max-iter", type=int, default=600, help="IPOPT iterations per solve")
    ap.add_argument(
        "--max-wall",
        type=float,
        default=3600.0,
        help="IPOPT wall time per solve (s): a safety net; the iteration cap "
        "keeps results independent of the machine's load",
    )
    ap.add_argument(
        "--jit",
        action="store_true",
        help="compile the model's step with gcc (longitudinal: about 3 min per process, "
        "then 6.8x faster iterations; 6-DoF: gcc ran out of 23 GB on the Hessian, "
        "benchmarks/results/oracle.md)",
    )
    ap.add_argument(
        "--mu-init",
        type=float,
        default=None,
        help="IPOPT's first barrier parameter, with the monotone strategy (default: IPOPT's "
        "0.1, adaptive); small values (1e-4) keep the first iterates near the warm start, "
        "which made the 6-DoF solves converge (benchmarks/results/oracle.md)",
    )
    ap.add_argument(
        "--bound-push",
        type=float,
        default=None,
        help="IPOPT's bound_push, bound_frac and their slack_ forms (default: IPOPT's 0.01): "
        "how far the warm start is moved inside its bounds (with --mu-init: 1e-8)",
    )
    ap.add_argument(
        "--elastic-nz",
        type=float,
        default=0.0,
        help="make the load-factor limits elastic: a slack per node, penalised by this "
        "much per g and node (0, the default: hard limits; 100: a violation costs more "
        "than the altitude it could save)",
    )
    ap.add_argument(
        "--no-resume",
        action="store_true",
        help="solve every start again (default: keep those in OUT)",
    )
    args = ap.parse_args(argv)
    for name, v, lo in (("--workers", args.workers, 1), ("--max-iter", args.max_iter, 1)):
        if v < lo:
            print(f"gtm-oracle: error: {name} must be >= {lo}, got {v}", file=sys.stderr)
            return 2
    for name, v in (("--mu-init", args.mu_init), ("--bound-push", args.bound_push)):
        if v is not None and not (0.0 < v < 1.0):
            print(f"gtm-oracle: error: {name} must be in (0, 1), got {v}", file=sys.stderr)
            return 2
    if not (math.isfinite(args.elastic_nz) and args.elastic_nz >= 0.0):
        print(
            f"gtm-oracle: error: --elastic-nz must be a number >= 0, got {args.elastic_nz}",
            file=sys.stderr,
        )
        return 2
    if args.max_starts is not None and args.max_starts < 1:
        print(
            f"gtm-oracle: error: --max-starts must be >= 1, got {args.max_starts}", file=sys.stderr
        )
        return 2
    try:
        _require_casadi()
    except ImportError as e:
        print(f"gtm-oracle: error: {e}", file=sys.stderr)
        return 2
    from .evaluate import load_suite

    try:
        suite = load_suite(args.suite)
    except (OSError, ValueError) as e:
        print(f"gtm-oracle: error: {e}", file=sys.stderr)
        return 2
    scen = args.scenarios.split(",") if args.scenarios else None
    unknown = [s for s in scen or () if s not in suite["scenarios"]]
    if unknown:
        print(
            f"gtm-oracle: error: --scenarios {unknown} not in the suite "
            f"({', '.join(suite['scenarios'])})",
            file=sys.stderr,
        )
        return 2
    seeds = None
    if args.seeds is not None:
        try:
            seeds = [int(x) for x in args.seeds.split(",")]
        except ValueError:
            print(
                f"gtm-oracle: error: --seeds must be comma-separated integers, got {args.seeds!r}",
                file=sys.stderr,
            )
            return 2
        listed = {int(x) for n in scen or suite["scenarios"] for x in suite["scenarios"][n]}
        missing = sorted(set(seeds) - listed)
        if missing:
            print(
                f"gtm-oracle: error: --seeds {missing} not in the suite's seeds of the "
                f"scenarios asked for ({min(listed)}..{max(listed)})",
                file=sys.stderr,
            )
            return 2
    command = "gtm-oracle " + " ".join(shlex.quote(a) for a in (argv or sys.argv[1:]))
    unmodelled = unmodelled_arguments(suite.get("env_kwargs") or {})
    command, error = _command_to_store(Path(args.out), command, suite, args.no_resume)
    error = unmodelled or error
    if error:
        print(f"gtm-oracle: error: {error}", file=sys.stderr)
        return 2
    run_suite(
        suite,
        Path(args.out),
        args.workers,
        scen,
        args.max_starts,
        args.time_limit,
        args.max_iter,
        args.max_wall,
        command,
        resume=not args.no_resume,
        jit=args.jit,
        ipopt_options=ipopt_warm_options(args.mu_init, args.bound_push),
        elastic_nz=args.elastic_nz,
        seeds=seeds,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())


__all__ = [
    "FOUND",
    "INFEASIBLE",
    "NONE_FOUND",
    "OracleResult",
    "compare",
    "coverage_summary",
    "comparison_markdown",
    "ipopt_warm_options",
    "read_folder",
    "read_results",
    "replay",
    "resume_command",
    "run_suite",
    "selected_starts",
    "split_command",
    "solve",
    "suite_env_kwargs",
    "unmodelled_arguments",
    "with_scenarios",
]
