"""Integration-step study: RK4 and ROS2 at 20 .. 1 ms against a fine reference, upset cases.

Six representative upset initial conditions, 30 s each, with ``FullModel()`` (seed aero,
actuator lags on) and fixed controls per case. Each case is integrated with ROS2 and RK4 at
dt = 20, 10, 5, 2.5, 1 ms and compared, every 20 ms, with a reference: ROS2 at 0.05 ms. The
reference is checked against ROS2 at half its step (0.025 ms) and against RK4 at 0.01 ms (an
independent method). Reported per case and method/dt: divergence (a non-finite state, or
leaving a sane range), the largest error over time in V, alpha, theta, phi (wrapped angle
differences), altitude and the attitude (rotation angle between the two quaternions, free of
the Euler singularity at theta = +-90 deg, where phi is meaningless), and the wall time of
the compiled integration of that one aircraft. Where the reference leaves the wind-tunnel
envelope (MODEL_NOTES §6), the model extrapolates; the envelope table says when and how far.

With the seed (2018) fit some cases blow up in finite time whatever the integrator (the
reference, its half step and RK4 at 0.01 ms agree on the time): the q_hat^2 terms of C_Z make
the aerodynamic force push the aircraft along its velocity at high alpha. For those cases the
errors are taken over the time up to ``BLOWUP_MARGIN_S`` before the reference leaves the sane
range. The study is repeated with the built-in corrected fit (cunis2019, with the NASA design
parameters it is meant for); its results set that model's default physics rate (100 Hz).

All cases run together as one batch through ``kernels.full_step_batch`` in chunks of one
record interval; wall times are measured separately per case (one aircraft, one compiled
call of all steps, no recording). Run: ``.venv/bin/python benchmarks/integration.py``;
writes ``benchmarks/results/integration.md``.
"""

from __future__ import annotations

import math
import os
import platform
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gtm_gym.aero import Envelope
from gtm_gym.dynamics import FO, FS, FullModel
from gtm_gym.dynamics import kernels as K

DURATION_S = 30.0
RECORD_US = 20_000  # record every 20 ms: a multiple of every dt below
DTS_US = (20_000, 10_000, 5_000, 2_500, 1_000)
REF_US = 50  # reference step (ROS2)
HALF_REF_US = 25
RK4_CHECK_US = 10
ENVELOPE_RECORD_US = 1_000  # the reference is also checked against the envelope every 1 ms
# "sane": outside this the run counts as diverged
V_RANGE = (0.5, 200.0)  # m/s
RATE_MAX = 50.0  # rad/s
BLOWUP_MARGIN_S = 0.5  # errors are compared up to this long before the reference blows up
RESULTS = Path(__file__).resolve().parent / "results" / "integration.md"
V1 = Path(__file__).resolve().parents[2] / "shared" / "reference" / "gtmpw" / "v1"
D = math.radians


@dataclass(frozen=True)
class Case:
    name: str
    state: dict
    controls: dict  # xi, eta, zeta (deg), thrust_n

    def describe(self) -> str:
        s = ", ".join(
            f"{k} {v:g}{'' if k in ('V', 'p', 'q', 'r', 'thrust_n') else ' deg'}"
            for k, v in self.state.items()
        )
        c = ", ".join(f"{k} {v:g}" for k, v in self.controls.items())
        return f"{s}; controls {c}"


THRUST = 30.0
ETA = -3.0
CASES = (
    Case(
        "deep stall",
        dict(V=20.0, alpha=40.0, theta=10.0, eta=-30.0, thrust_n=7.8),
        dict(eta=-30.0, thrust_n=7.8),
    ),
    Case(
        "nose high",
        dict(V=25.0, alpha=8.0, theta=50.0, eta=ETA, thrust_n=THRUST),
        dict(eta=ETA, thrust_n=THRUST),
    ),
    Case(
        "nose low",
        dict(V=45.0, alpha=3.0, theta=-50.0, eta=ETA, thrust_n=THRUST),
        dict(eta=ETA, thrust_n=THRUST),
    ),
    Case(
        "high bank",
        dict(V=35.0, alpha=5.0, phi=120.0, theta=0.0, eta=ETA, thrust_n=THRUST),
        dict(eta=ETA, thrust_n=THRUST),
    ),
    Case(
        "steep spiral",
        dict(
            V=40.0, alpha=6.0, phi=60.0, theta=-40.0, p=0.5, q=0.9, r=0.5, eta=ETA, thrust_n=THRUST
        ),
        dict(eta=ETA, thrust_n=THRUST),
    ),
    Case(
        "high rates",
        dict(V=35.0, alpha=6.0, theta=6.0, p=2.0, q=1.0, r=1.0, eta=ETA, thrust_n=THRUST),
        dict(eta=ETA, thrust_n=THRUST),
    ),
)
ANGLES = ("alpha", "beta", "phi", "theta", "psi", "xi", "eta", "zeta")


def initial(model: FullModel) -> tuple[np.ndarray, np.ndarray]:
    xs, us = [], []
    for c in CASES:
        st = {k: (D(v) if k in ANGLES else v) for k, v in c.state.items()}
        xs.append(model.state(**st))
        ct = {k: (D(v) if k in ANGLES else v) for k, v in c.controls.items()}
        us.append(model.controls(**ct))
    return np.array(xs), np.array(us)


class Runner:
    def __init__(self, model: FullModel) -> None:
        self.model = model
        m = self.model
        si, ei = m._flags
        a = m.aero
        self.common = (m.par, a.ints, a.vals, m.dints, m.dvals, a.alpha0, a.blend_width_rad)
        self.flags = (si, ei)
        self.X0, self.U = initial(m)

    def step(self, X, U, dt_s: float, n_sub: int, method: int) -> None:
        K.full_step_batch(X, U, *self.common, *self.flags, dt_s, n_sub, method)

    def outputs(self, X, U) -> np.ndarray:
        m = self.model
        out = np.empty((X.shape[0], FO.N))
        a = m.aero
        K.full_outputs_batch(
            X, U, m.par, a.ints, a.vals, a.alpha0, a.blend_width_rad, *self.flags, out
        )
        return out

    def run(self, method: int, dt_us: int, record_us: int = RECORD_US):
        """All cases: (states (n_rec, n_cases, 18), outputs (n_rec, n_cases, FO.N), seconds)."""
        n_sub = record_us // dt_us
        assert n_sub * dt_us == record_us
        n_rec = int(round(DURATION_S * 1e6 / record_us))
        X = self.X0.copy()
        states = np.empty((n_rec + 1,) + X.shape)
        outs = np.empty((n_rec + 1, X.shape[0], FO.N))
        states[0], outs[0] = X, self.outputs(X, self.U)
        t0 = time.perf_counter()
        with np.errstate(all="ignore"):
            for k in range(n_rec):
                self.step(X, self.U, dt_us * 1e-6, n_sub, method)
                states[k + 1] = X
                outs[k + 1] = self.outputs(X, self.U)
        return states, outs, time.perf_counter() - t0

    def wall(self, method: int, dt_us: int, case: int, repeats: int = 3) -> float:
        """Seconds for 30 s of one case: one compiled call of all steps, no recording."""
        n = int(round(DURATION_S * 1e6 / dt_us))
        best = math.inf
        for _ in range(repeats):
            X = self.X0[case : case + 1].copy()
            U = self.U[case : case + 1]
            t0 = time.perf_counter()
            with np.errstate(all="ignore"):
                self.step(X, U, dt_us * 1e-6, n, method)
            best = min(best, time.perf_counter() - t0)
        return best


def wrap_deg(a: np.ndarray) -> np.ndarray:
    """Angle difference (rad) wrapped into [-180, 180) deg."""
    return np.degrees((a + np.pi) % (2 * np.pi) - np.pi)


def diverged_at(states: np.ndarray, outs: np.ndarray) -> np.ndarray:
    """(n_rec, n_cases) True from the first record where the run is not sane (also catches
    a state frozen by the kernels' bail-out, which stops at rates of 50 rad/s)."""
    with np.errstate(invalid="ignore"):
        bad = ~np.all(np.isfinite(states), axis=-1)
        v = outs[..., FO.V]
        bad |= ~((v > V_RANGE[0]) & (v < V_RANGE[1]))
        bad |= np.any(np.abs(states[..., FS.P : FS.R + 1]) > RATE_MAX, axis=-1)
    return np.logical_or.accumulate(bad, axis=0)


def attitude_error_deg(q: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Rotation angle (deg) between two attitudes: of conj(ref) * q, accurate near zero."""
    w0, x0, y0, z0 = (ref[..., k] for k in range(4))
    w1, x1, y1, z1 = (q[..., k] for k in range(4))
    w = w0 * w1 + x0 * x1 + y0 * y1 + z0 * z1
    x = w0 * x1 - x0 * w1 - y0 * z1 + z0 * y1
    y = w0 * y1 + x0 * z1 - y0 * w1 - z0 * x1
    z = w0 * z1 - x0 * y1 + y0 * x1 - z0 * w1
    return np.degrees(2.0 * np.arctan2(np.sqrt(x * x + y * y + z * z), np.abs(w)))


def errors(states, outs, ref_states, ref_outs, n_win: np.ndarray) -> dict[str, np.ndarray]:
    """Max over the first ``n_win[i]`` records of each error, per case."""
    with np.errstate(invalid="ignore"):
        e = {
            "V": np.abs(outs[..., FO.V] - ref_outs[..., FO.V]),
            "alpha": np.abs(wrap_deg(outs[..., FO.ALPHA] - ref_outs[..., FO.ALPHA])),
            "theta": np.abs(wrap_deg(outs[..., FO.THETA] - ref_outs[..., FO.THETA])),
            "phi": np.abs(wrap_deg(outs[..., FO.PHI] - ref_outs[..., FO.PHI])),
            "alt": np.abs(states[..., FS.ALT] - ref_states[..., FS.ALT]),
        }
        e["att"] = attitude_error_deg(
            states[..., FS.Q0 : FS.Q3 + 1], ref_states[..., FS.Q0 : FS.Q3 + 1]
        )
    inside = np.arange(states.shape[0])[:, None] < n_win[None, :]
    return {k: np.max(np.where(inside, v, 0.0), axis=0) for k, v in e.items()}


def envelope_report(states: np.ndarray, outs: np.ndarray, record_us: int) -> list[str]:
    """Per case: where the reference trajectory is outside the wind-tunnel envelope (up to
    where it leaves the sane range)."""
    env = Envelope()
    alpha = outs[..., FO.ALPHA]
    with np.errstate(invalid="ignore"):
        lim = {
            "alpha": (alpha < env.alpha_min_rad) | (alpha > env.alpha_max_rad),
            "beta": np.abs(outs[..., FO.BETA]) > env.beta_max_rad,
            "phat": np.abs(outs[..., FO.PHAT]) > env.phat_max,
            "qhat": np.abs(outs[..., FO.QHAT]) > env.qhat_max,
            "rhat": np.abs(outs[..., FO.RHAT]) > env.rhat_max,
        }
    ratio = {
        "alpha": np.degrees(alpha),
        "beta": np.degrees(np.abs(outs[..., FO.BETA])),
        "phat": np.abs(outs[..., FO.PHAT]) / env.phat_max,
        "qhat": np.abs(outs[..., FO.QHAT]) / env.qhat_max,
        "rhat": np.abs(outs[..., FO.RHAT]) / env.rhat_max,
    }
    rows = []
    for i, c in enumerate(CASES):
        finite = ~diverged_at(states[:, i : i + 1], outs[:, i : i + 1])[:, 0]
        parts = []
        for k, mask in lim.items():
            m = mask[finite, i]
            if m.any():
                first = np.argmax(m) * record_us * 1e-6
                parts.append(f"{k} from {first:.2f} s, {100 * m.mean():.1f} % of the time")
        state = "; ".join(parts) if parts else "inside throughout"
        if not finite.all():
            state += f" (leaves the sane range at {np.argmax(~finite) * record_us * 1e-6:.2f} s)"
        a = ratio["alpha"][finite, i]
        rows.append(
            f"| {c.name} | {state} | {a.min():.1f} .. {a.max():.1f} | "
            f"{ratio['beta'][finite, i].max():.1f} | {ratio['phat'][finite, i].max():.2f} | "
            f"{ratio['qhat'][finite, i].max():.2f} | {ratio['rhat'][finite, i].max():.2f} |"
        )
    return rows


def fmt(v: float, spec: str = ".3g") -> str:
    return "—" if not np.isfinite(v) else format(v, spec)


def first_time(mask: np.ndarray) -> float:
    """Time (s) of the first True record, or NaN."""
    return np.argmax(mask) * RECORD_US * 1e-6 if mask.any() else math.nan


def study(model: FullModel, title: str) -> list[str]:
    """Run the whole study for one model; Markdown lines."""
    t_start = time.perf_counter()
    r = Runner(model)
    X = r.X0.copy()  # warm-up (numba compile)
    r.step(X, r.U, 1e-3, 1, K.RK4)
    r.step(X, r.U, 1e-3, 1, K.ROS2)
    r.outputs(X, r.U)
    n_cases = len(CASES)

    ref_1ms, ref_outs_1ms, t_ref = r.run(K.ROS2, REF_US, ENVELOPE_RECORD_US)
    keep = RECORD_US // ENVELOPE_RECORD_US
    ref_states, ref_outs = ref_1ms[::keep], ref_outs_1ms[::keep]
    ref_div = diverged_at(ref_states, ref_outs)
    n_rec = ref_states.shape[0]
    margin = int(round(BLOWUP_MARGIN_S * 1e6 / RECORD_US))
    n_win = np.array(
        [
            np.argmax(ref_div[:, i]) - margin if ref_div[:, i].any() else n_rec
            for i in range(n_cases)
        ]
    )
    half_states, half_outs, t_half = r.run(K.ROS2, HALF_REF_US)
    rk_states, rk_outs, t_rk = r.run(K.RK4, RK4_CHECK_US)
    results = {}
    for method, mname in ((K.ROS2, "ROS2"), (K.RK4, "RK4")):
        for dt_us in DTS_US:
            states, outs, _ = r.run(method, dt_us)
            walls = [r.wall(method, dt_us, i) for i in range(n_cases)]
            results[(mname, dt_us)] = (states, outs, walls)
    ref_walls = [r.wall(K.ROS2, REF_US, i, repeats=1) for i in range(n_cases)]

    lines = [
        "| case | method | dt (ms) | diverged in window | leaves sane range at (s) | "
        "max dV (m/s) | max d alpha (deg) | max d theta (deg) | max d phi (deg) | "
        "max d alt (m) | max d attitude (deg) | wall (ms) |",
        "|---|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]

    def add(i, label, dt_label, states, outs, wall):
        div = diverged_at(states, outs)[:, i]
        t_div = first_time(div)
        in_window = div[: n_win[i]].any()
        e = errors(
            states[:, i : i + 1],
            outs[:, i : i + 1],
            ref_states[:, i : i + 1],
            ref_outs[:, i : i + 1],
            n_win[i : i + 1],
        )
        keys = ("V", "alpha", "theta", "phi", "alt", "att")
        vals = [math.nan if in_window else float(e[k][0]) for k in keys]
        lines.append(
            f"| {CASES[i].name} | {label} | {dt_label} | {'**yes**' if in_window else 'no'} | "
            f"{fmt(t_div, '.2f')} | " + " | ".join(fmt(v) for v in vals) + f" | {wall} |"
        )

    for i in range(n_cases):
        t_b = first_time(ref_div[:, i])
        lines.append(
            f"| {CASES[i].name} | reference ROS2 | {REF_US / 1e3:g} | no | {fmt(t_b, '.2f')} | "
            f"0 | 0 | 0 | 0 | 0 | 0 | {ref_walls[i] * 1e3:.0f} |"
        )
        add(i, "check: ROS2 at half step", f"{HALF_REF_US / 1e3:g}", half_states, half_outs, "")
        add(i, "check: RK4", f"{RK4_CHECK_US / 1e3:g}", rk_states, rk_outs, "")
        for (mname, dt_us), (states, outs, walls) in results.items():
            add(i, mname, f"{dt_us / 1e3:g}", states, outs, f"{walls[i] * 1e3:.2f}")

    summary = [
        "| method | dt (ms) | cases diverged in window | worst dV (m/s) | worst d alpha (deg) | "
        "worst d attitude (deg) | worst d alt (m) | worst dV, d attitude after the first "
        f"{RECORD_US / 1e3:g} ms | wall, sum of 6 cases (ms) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for (mname, dt_us), (states, outs, walls) in results.items():
        div = diverged_at(states, outs)
        bad = np.array([div[: n_win[i], i].any() for i in range(n_cases)])
        e = errors(states, outs, ref_states, ref_outs, n_win)
        e1 = errors(states[:2], outs[:2], ref_states[:2], ref_outs[:2], np.minimum(n_win, 2))
        ok = ~bad
        worst = {k: (np.max(v[ok]) if ok.any() else math.nan) for k, v in e.items()}
        first = {k: (np.max(v[ok]) if ok.any() else math.nan) for k, v in e1.items()}
        summary.append(
            f"| {mname} | {dt_us / 1e3:g} | {int(bad.sum())} of {n_cases} | {fmt(worst['V'])} | "
            f"{fmt(worst['alpha'])} | {fmt(worst['att'])} | {fmt(worst['alt'])} | "
            f"{fmt(first['V'])}, {fmt(first['att'])} | {sum(walls) * 1e3:.1f} |"
        )
    windows = ", ".join(
        f"{c.name} 0..{n_win[i] * RECORD_US * 1e-6:.2f} s"
        for i, c in enumerate(CASES)
        if n_win[i] < n_rec
    )
    env_rows = [
        "| case | reference outside the envelope | alpha range (deg) | max abs beta (deg) | "
        "max abs phat / limit | max abs qhat / limit | max abs rhat / limit |",
        "|---|---|---:|---:|---:|---:|---:|",
        *envelope_report(ref_1ms, ref_outs_1ms, ENVELOPE_RECORD_US),
    ]
    return [
        f"## {title}",
        "",
        f"Reference runs (all six cases in one batch): ROS2 {REF_US / 1e3:g} ms {t_ref:.1f} s, "
        f"ROS2 {HALF_REF_US / 1e3:g} ms {t_half:.1f} s, RK4 {RK4_CHECK_US / 1e3:g} ms "
        f"{t_rk:.1f} s; this section took {time.perf_counter() - t_start:.0f} s.",
        "",
        "Comparison windows: "
        + (
            f"{windows} ({BLOWUP_MARGIN_S:g} s before the reference leaves the sane range; "
            "the model blows up there, whatever the integrator); the others 0..30 s."
            if windows
            else "0..30 s for every case."
        ),
        "",
        "### Summary over the six cases",
        "",
        "Worst errors over the cases that did not diverge in their window.",
        "",
        *summary,
        "",
        "### Where the reference leaves the wind-tunnel envelope (the model extrapolates)",
        "",
        f"Envelope of MODEL_NOTES §6 (alpha -5..85 deg, abs beta <= 45 deg, abs phat <= 0.107, "
        f"abs qhat <= 0.0075, abs rhat <= 0.112), checked every {ENVELOPE_RECORD_US / 1e3:g} ms "
        "of the reference over the whole 30 s (up to the blow-up, if any).",
        "",
        *env_rows,
        "",
        "### Per case",
        "",
        *lines,
        "",
    ]


def has_listing(folder: Path) -> bool:
    return all((folder / f).is_file() for f in ("fullenvelope_xzm.m", "fullenvelope_yln.m"))


def blowup_times(model: FullModel) -> list[float]:
    """Per case, when the ROS2 reference run leaves the sane range (NaN if never)."""
    states, outs, _ = Runner(model).run(K.ROS2, REF_US)
    div = diverged_at(states, outs)
    return [first_time(div[:, i]) for i in range(len(CASES))]


def main() -> None:
    t_start = time.perf_counter()
    seed = FullModel()
    sections = study(seed, f"Seed aero (2018 fit, the default), {seed.method.upper()} default")
    if has_listing(V1):
        from gtm_gym.aero import from_gtmpw

        times = blowup_times(FullModel(aero=from_gtmpw(V1, name="gtmpw-v1")))
        sections += [
            "The same reference run with the GTMpw v1 listing (the 2018 fit at full precision, "
            "which the seed transcribes) leaves the sane range at: "
            + ", ".join(
                f"{c.name} {'never' if math.isnan(t) else f'{t:.2f} s'}"
                for c, t in zip(CASES, times, strict=True)
            )
            + ": the blow-ups belong to the 2018 fit, not to the transcription.",
            "",
        ]
    sections += study(
        FullModel(aero="cunis2019"),
        "cunis2019 aero (the authors' corrected 2019 fit, built in; NASA design parameters)",
    )
    case_rows = ["| case | initial state; fixed controls |", "|---|---|"] + [
        f"| {c.name} | {c.describe()} |" for c in CASES
    ]
    header = [
        "# Integration-step study (generated by `benchmarks/integration.py`)",
        "",
        "`FullModel()`: actuator lags on (servos 5 Hz, rate limit 300 deg/s; engine lag), "
        f"{DURATION_S:g} s per case, altitude 1000 m, psi 0, controls held. Errors are the "
        f"maxima over time (sampled every {RECORD_US / 1e3:g} ms) against the reference, ROS2 "
        f"at {REF_US / 1e3:g} ms; angle errors are wrapped differences; 'attitude' is the "
        "rotation angle between the two attitudes (quaternions), meaningful also where theta "
        "passes +-90 deg and phi is not. Diverged: a non-finite state, V outside "
        f"{V_RANGE[0]:g}..{V_RANGE[1]:g} m/s or a body rate above {RATE_MAX:g} rad/s (its errors "
        "then shown as —). Wall: one compiled call integrating that one aircraft for 30 s "
        f"(best of 3; {platform.machine()}, {os.cpu_count()} CPUs, load "
        f"{os.getloadavg()[0]:.2f} at the start).",
        "",
        "## Cases",
        "",
        *case_rows,
        "",
    ]
    text = "\n".join(header + sections)
    text += f"\nTotal run time {time.perf_counter() - t_start:.0f} s.\n"
    print(text)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(text, encoding="utf-8")
    print(f"written to {RESULTS}")


if __name__ == "__main__":
    import argparse

    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()  # --help
    main()
