"""Trim, equilibria and linearisation of the GTM models (numpy only).

Everything here works through the models' own :meth:`derivatives`, batched:
no equation of motion is written twice. Three tools:

- :func:`trim_level`: wings-level steady flight at a given airspeed and
  flight-path angle; unknowns (alpha, eta, thrust).
- :func:`equilibria`: every symmetric equilibrium (q = 0) for a fixed elevator
  and thrust over the aero model's alpha envelope; unknowns (alpha, V, gamma).
- :func:`linearize` / :func:`eigenvalues`: central finite differences of the
  derivatives at any state.

Trim states use ideal-actuator semantics: the actuator slots of the state hold
the trim deflection and the settled engine (``model.state(..., eta=eta,
thrust_n=T)``) and the controls command the same values, so the trim is an
equilibrium of the actuator states too, with the lags on or off.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np

from gtm_gym.dynamics import frames
from gtm_gym.dynamics.frames import euler_from_quaternion_scalar, quaternion_from_euler
from gtm_gym.dynamics.kernels import FS, LS
from gtm_gym.dynamics.models import FullModel, LongitudinalModel
from gtm_gym.dynamics.parameters import P

Model = FullModel | LongitudinalModel

#: Newton stops at this max-abs of the equations (m/s^2, rad/s^2).
NEWTON_TOL = 1e-13
#: Required residual of every returned trim or equilibrium (m/s^2, rad/s^2), at least; the
#: tolerance grows with the dynamic pressure (see :func:`residual_tolerance`).
RESIDUAL_TOL = 1e-9
#: Coefficient-level tolerance: tables carry terms a symmetric trim cannot cancel (an imported
#: GTMpw 2018 listing has ~1e-11 constants in its lateral blocks, 7e-9 rad/s^2 of roll at 35 m/s).
COEFFICIENT_TOL = 1e-10
_MAX_ITER = 60
_V_REF = 30.0  # m/s, reference speed of the equilibrium scan (the result does not depend on it)

# derivative slots that vanish at a steady symmetric state (all but the position rates)
_FULL_STEADY = np.array([i for i in range(FS.N) if i not in (FS.NORTH, FS.EAST, FS.ALT)])
_LONG_STEADY = np.array([i for i in range(LS.N) if i not in (LS.ALT, LS.X)])


class TrimError(RuntimeError):
    """Newton did not converge to a trim or equilibrium."""


@dataclass(frozen=True, eq=False)
class TrimResult:
    """A steady symmetric flight condition of a model (SI units, radians).

    Attributes:
        alpha: angle of attack (rad).
        eta: elevator deflection (rad), negative nose-up.
        thrust_n: total thrust (N).
        V: airspeed (m/s).
        gamma: flight-path angle (rad), in (-pi, pi].
        state: the model's state vector at the condition (actuator slots at
            ``eta`` and the settled engine at ``thrust_n``; q = 0, theta = alpha + gamma).
        controls: the model's controls vector commanding ``eta`` and ``thrust_n``.
        residual: max abs of the derivatives that must vanish (every state
            derivative but the position rates), m/s^2 or rad/s^2 or rad/s,
            evaluated with the control limits lifted (see ``feasible``).
        feasible: thrust within [thrust_idle_n, thrust_max_n] and eta within
            [eta_min_rad, eta_max_rad]. The solvers do not enforce the limits:
            an infeasible result is an equilibrium of the equations with the
            limits lifted, but not of the model, which clips its controls.
        limits_exceeded: which of ``"thrust"`` and ``"eta"`` lie outside their limits
            (empty exactly when ``feasible``).
    """

    alpha: float
    eta: float
    thrust_n: float
    V: float
    gamma: float
    state: np.ndarray
    controls: np.ndarray
    residual: float
    feasible: bool
    limits_exceeded: tuple[str, ...] = ()

    @property
    def alpha_deg(self) -> float:
        return math.degrees(self.alpha)

    @property
    def eta_deg(self) -> float:
        return math.degrees(self.eta)

    @property
    def gamma_deg(self) -> float:
        return math.degrees(self.gamma)

    @property
    def theta(self) -> float:
        """Pitch angle alpha + gamma (rad)."""
        return self.alpha + self.gamma


# ------------------------------------------------------------------ symmetric flight
class _Symmetric:
    """Wings-level, q = 0 flight of either model, with the control limits lifted.

    ``equations`` returns (V', V gamma', q') in m/s^2, m/s^2, rad/s^2: for the
    longitudinal model straight from its derivatives, for the full model the
    body-axis (u', w') rotated into the air path (with q = 0, gamma' = -alpha').
    """

    def __init__(self, model: Model) -> None:
        if isinstance(model, FullModel):
            self.full = True
        elif isinstance(model, LongitudinalModel):
            self.full = False
        else:
            raise TypeError(
                f"model must be a FullModel or a LongitudinalModel, got {type(model).__name__}"
            )
        self.model = model
        # the same model with its limits lifted: thrust and elevator enter unclipped
        free = copy.copy(model)
        free.par = model.par.copy()
        for lo, hi in ((P.T_IDLE, P.T_MAX), (P.ETA_MIN, P.ETA_MAX)):
            free.par[lo], free.par[hi] = -np.inf, np.inf
        self.free = free
        self.steady = _FULL_STEADY if self.full else _LONG_STEADY

    def state_controls(self, alpha, V, gamma, eta, thrust, altitude=1000.0):
        m = self.model
        if self.full:
            x = m.state(
                V, alpha, theta=np.add(alpha, gamma), eta=eta, thrust_n=thrust, altitude=altitude
            )
            u = m.controls(eta=eta, thrust_n=thrust)
        else:
            x = m.state(V, alpha, gamma, eta=eta, thrust_n=thrust, altitude=altitude)
            u = m.controls(eta=eta, thrust_n=thrust)
        return x, u

    def equations(self, alpha, V, gamma, eta, thrust) -> np.ndarray:
        x, u = self.state_controls(alpha, V, gamma, eta, thrust)
        xd = self.free.derivatives(x, u)
        if not self.full:
            return np.stack(
                [xd[..., LS.V], x[..., LS.V] * xd[..., LS.GAMMA], xd[..., LS.Q]], axis=-1
            )
        ca, sa = np.cos(alpha), np.sin(alpha)
        ud, wd = xd[..., FS.U], xd[..., FS.W]
        return np.stack([ca * ud + sa * wd, sa * ud - ca * wd, xd[..., FS.Q]], axis=-1)

    def residual(self, x: np.ndarray, u: np.ndarray) -> float:
        return float(np.max(np.abs(self.free.derivatives(x, u)[self.steady])))

    def tolerance(self, V: float) -> float:
        return residual_tolerance(self.model.params, V)

    def result(self, alpha, V, gamma, eta, thrust, altitude=1000.0) -> TrimResult:
        x, u = self.state_controls(alpha, V, gamma, eta, thrust, altitude)
        p = self.model.params
        exceeded = tuple(
            name
            for name, inside in (
                ("thrust", p.thrust_idle_n <= thrust <= p.thrust_max_n),
                ("eta", p.eta_min_rad <= eta <= p.eta_max_rad),
            )
            if not inside
        )
        gamma = math.remainder(float(gamma), 2.0 * math.pi)
        return TrimResult(
            alpha=float(alpha),
            eta=float(eta),
            thrust_n=float(thrust),
            V=float(V),
            gamma=gamma,
            state=x,
            controls=u,
            residual=self.residual(x, u),
            feasible=not exceeded,
            limits_exceeded=exceeded,
        )


def residual_tolerance(params, V: float) -> float:
    """Residual a trim at speed ``V`` must reach (m/s^2, rad/s^2).

    The larger of :data:`RESIDUAL_TOL` and the acceleration that a coefficient error of
    :data:`COEFFICIENT_TOL` gives at this dynamic pressure (force over mass, moments over the
    smallest inertia), so the test scales with the problem instead of being absolute.
    """
    p = params
    qbar_s = 0.5 * p.rho * float(V) ** 2 * p.S
    per_coefficient = max(
        qbar_s / p.m, qbar_s * p.b / p.I_x, qbar_s * p.c_A / p.I_y, qbar_s * p.b / p.I_z
    )
    return max(RESIDUAL_TOL, COEFFICIENT_TOL * per_coefficient)


def _newton(fun, z0, h, max_step, what: str, tol: float = RESIDUAL_TOL) -> np.ndarray:
    """Damped Newton on ``fun((k, 3)) -> (k, 3)`` with a central-difference Jacobian.

    ``h`` are the difference steps and ``max_step`` caps each component of a
    step (the whole step is scaled down to keep its direction). Backtracks
    until the max-abs norm decreases. Raises :class:`TrimError` on failure.
    """
    z = np.asarray(z0, dtype=np.float64).copy()
    n = z.size
    eye = np.diag(h)
    f = fun(z[None])[0]
    norm = float(np.max(np.abs(f)))
    for _ in range(_MAX_ITER):
        if not np.isfinite(norm):
            break
        if norm <= NEWTON_TOL:
            return z
        F = fun(np.concatenate([z + eye, z - eye]))
        J = ((F[:n] - F[n:]) / (2.0 * h)[:, None]).T
        try:
            d = -np.linalg.solve(J, f)
        except np.linalg.LinAlgError:
            break
        if not np.all(np.isfinite(d)):
            break
        d *= min(1.0, float(np.min(max_step / np.maximum(np.abs(d), 1e-300))))
        lam = 1.0
        for _ in range(40):
            zn = z + lam * d
            fn = fun(zn[None])[0]
            nn = float(np.max(np.abs(fn)))
            if nn < norm:
                break
            lam *= 0.5
        else:  # no decrease along the Newton direction: at the rounding floor or stuck
            break
        z, f, norm = zn, fn, nn
    if norm <= tol:
        return z
    raise TrimError(
        f"{what}: Newton did not converge (max |equation| = {norm:.3g} after the last "
        f"iteration, at {np.array2string(z, precision=6)})"
    )


def _finite(name: str, value: float, what: str) -> float:
    """``value`` as a float, or a ValueError saying ``name must be <what>``."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {what}, got {value!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} must be {what}, got {value!r}")
    return x


def _check_speed(V: float) -> float:
    V = _finite("V", V, "a finite airspeed > 0 m/s")
    if not V > 0.0:
        raise ValueError(f"V must be a finite airspeed > 0 m/s, got {V!r}")
    return V


def _check_angle(name: str, value: float, limit: float | None = None) -> float:
    value = _finite(name, value, "a finite angle in rad")
    if limit is not None and not abs(value) < limit:
        raise ValueError(f"{name} must satisfy |{name}| < {limit:.6g} rad, got {value!r}")
    return value


def _check_altitude(altitude: float) -> float:
    return _finite("altitude", altitude, "a finite height in m")


# ------------------------------------------------------------------ level trim
def trim_level(
    model: Model, V: float, gamma: float = 0.0, *, altitude: float = 1000.0
) -> TrimResult:
    """Wings-level steady flight at airspeed ``V`` (m/s) and flight-path angle ``gamma`` (rad).

    Solves for (alpha, eta, thrust) with theta = alpha + gamma, q = 0 (and for
    the full model beta = phi = p = r = 0, xi = zeta = 0) so that the
    derivatives of (u, w, q) (:class:`FullModel`) or (V, gamma, q)
    (:class:`LongitudinalModel`) vanish; the others then vanish by symmetry.
    Damped Newton with a central-difference Jacobian, started on the pre-stall
    branch: alpha from the lift balance with eta = 0 on alpha <= alpha0, thrust
    from the drag. The result has ``residual`` below :func:`residual_tolerance`. Near and below the
    1-g stall speed Newton may end on the post-stall branch (alpha > alpha0;
    for the seed FullModel at 25 m/s, alpha = 24.4 deg): check ``alpha``, or
    use :func:`equilibria` for every branch.

    The control limits are not imposed: a trim needing thrust below idle (a
    steep descent) or above the maximum, or an elevator beyond its stops, is
    returned with ``feasible=False``; it is an equilibrium only of the
    equations with the limits lifted, since the model clips its controls.

    Raises:
        TypeError: ``model`` is neither model class.
        ValueError: ``V`` not finite and > 0, or ``gamma`` not finite with
            |gamma| < 90 deg.
        TrimError: Newton did not converge (e.g. ``V`` below the stall speed).
    """
    sym = _Symmetric(model)
    V = _check_speed(V)
    gamma = _check_angle("gamma", gamma, math.pi / 2.0)
    altitude = _check_altitude(altitude)
    p = model.params
    env = model.aero.envelope
    # pre-stall guess: the lift balance with eta = 0 and no thrust
    grid = np.linspace(env.alpha_min_rad, model.aero.alpha0, 200)
    e = sym.equations(grid, V, gamma, 0.0, 0.0)
    lift = e[:, 1]  # V gamma' without thrust: increases with alpha before stall
    up = np.nonzero((lift[:-1] < 0.0) & (lift[1:] >= 0.0))[0]
    if up.size:
        i = up[0]
        alpha0 = grid[i] - lift[i] * (grid[i + 1] - grid[i]) / (lift[i + 1] - lift[i])
    else:
        alpha0 = grid[int(np.argmax(lift))]
    e0 = sym.equations(alpha0, V, gamma, 0.0, 0.0)
    thrust0 = max(-p.m * e0[0] / math.cos(alpha0), 0.0)

    def fun(z):
        return sym.equations(z[:, 0], V, gamma, z[:, 1], z[:, 2])

    z = _newton(
        fun,
        [alpha0, 0.0, thrust0],
        h=np.array([1e-6, 1e-6, 1e-4]),
        max_step=np.array([math.radians(3.0), math.radians(10.0), 50.0]),
        what=f"trim_level(V={V}, gamma={gamma})",
        tol=sym.tolerance(V),
    )
    res = sym.result(z[0], V, gamma, z[1], z[2], altitude)
    if not res.residual < sym.tolerance(V):
        raise TrimError(f"trim_level(V={V}, gamma={gamma}): residual {res.residual:.3g}")
    return res


# ------------------------------------------------------------------ stall speed
def stall_speed(model: Model, n_grid: int = 4001) -> tuple[float, float]:
    """1-g stall speed (m/s) and the angle of attack of maximum lift (rad).

    From the largest lift coefficient of the attached-flow piece, alpha in
    [alpha_min, alpha0] (alpha0 the boundary of the piecewise fit), at eta = 0 and zero rates:
    ``V_s = sqrt(2 m g / (rho S C_L,max))``. The post-stall piece is left out on purpose: its
    lift rises again past 30 deg (C_L 1.18-1.21 near 34 deg on both fits), a regime no aircraft
    is flown in, and a search over 0..30 deg put the maximum on the window's edge (25.8 m/s).
    cunis2018 with the report's parameters gives 27.6 m/s, cunis2019 with the design values
    28.1 m/s; the GTM's published 1-g stall speed is about 28.6 m/s (MODEL_NOTES §8).
    """
    aero = model.aero
    alpha = np.linspace(aero.envelope.alpha_min_rad, aero.alpha0, int(n_grid))
    c = aero.coefficients_pre(alpha)
    if c.shape[-1] == 3:  # longitudinal fit: (C_L, C_D, C_m)
        cl = c[..., 0]
    else:  # body axes: C_L = C_X sin(alpha) - C_Z cos(alpha)
        cl = c[..., 0] * np.sin(alpha) - c[..., 2] * np.cos(alpha)
    i = int(np.argmax(cl))
    if not cl[i] > 0.0:
        raise TrimError(f"stall_speed: the attached-flow piece has no positive lift (max {cl[i]})")
    return model.params.stall_speed(float(cl[i])), float(alpha[i])


# ------------------------------------------------------------------ equilibria
def equilibria(
    model: Model, eta: float, thrust_n: float, *, n_grid: int = 9001, altitude: float = 1000.0
) -> list[TrimResult]:
    """Every symmetric equilibrium (q = 0, wings level) for fixed elevator and thrust.

    Searches alpha over the aero model's envelope (alpha -5 .. 85 deg). At
    q = 0 the coefficients do not depend on V, so for each alpha the pitch
    moment balance l_t T + qS (c C_m + C_Z dx - C_X dz) = 0 gives the dynamic
    pressure, and the force balance (T cos alpha - D, T sin alpha + L) =
    m g (sin gamma, cos gamma) leaves one equation in alpha: |force| = m g.
    Its sign changes on a grid of ``n_grid`` angles are bisected, gamma is
    the direction of the force, and each root is refined by Newton on
    (alpha, V, gamma) with the model's own derivatives (residual below
    :func:`residual_tolerance`).
    The force and moment per unit dynamic pressure and per newton of thrust
    are read off the model's derivatives, so this works for both models and
    any aero table. With no thrust moment (T = 0 or l_t = 0) the aero moment
    itself must vanish, and the force balance gives the speed.

    Sign changes across the jump of a piecewise fit at alpha0 (no blending)
    are not equilibria and are dropped. Equilibria with gamma beyond +-90 deg
    (negative lift: inverted flight) are returned like the others. As in
    :func:`trim_level`, ``thrust_n`` and ``eta`` outside the limits are used
    as given and the results are marked ``feasible=False``.

    Returns:
        The equilibria sorted by alpha (possibly none).
    """
    sym = _Symmetric(model)
    eta = _check_angle("eta", eta)
    T = _finite("thrust_n", thrust_n, "a finite thrust in N")
    altitude = _check_altitude(altitude)
    if int(n_grid) != n_grid or n_grid < 10:
        raise ValueError(f"n_grid must be an integer >= 10, got {n_grid!r}")
    g = model.params.g
    env = model.aero.envelope

    def parts(alpha):
        """Per alpha: scaled force G = |force|/m - g, the ratio s = qS/qS_ref, gamma."""
        alpha = np.atleast_1d(alpha)
        e0 = sym.equations(alpha, _V_REF, 0.0, eta, 0.0)
        e1 = sym.equations(alpha, _V_REF, 0.0, eta, 1.0)
        A = e0 + np.array([0.0, g, 0.0])  # aero at qS_ref (gravity at gamma = 0 removed)
        B = e1 - e0  # per newton of thrust
        with np.errstate(divide="ignore", invalid="ignore"):
            if T * B[0, 2] != 0.0:
                s = -T * B[:, 2] / A[:, 2]
                f = s[:, None] * A[:, :2] + T * B[:, :2]
                G = np.hypot(f[:, 0], f[:, 1]) - g
                ok = np.isfinite(s) & (s > 0.0)
            else:  # no thrust moment: the aero moment itself must vanish
                G = A[:, 2]
                s = g / np.hypot(A[:, 0], A[:, 1])
                f = s[:, None] * A[:, :2] + T * B[:, :2]
                ok = np.isfinite(s)
        return G, s, frames.arctan2(f[:, 0], f[:, 1]), ok  # libm's, on every CPU

    grid = np.linspace(env.alpha_min_rad, env.alpha_max_rad, int(n_grid))
    G, _, _, ok = parts(grid)
    brackets = np.nonzero(ok[:-1] & ok[1:] & (np.sign(G[:-1]) * np.sign(G[1:]) <= 0.0))[0]
    roots: list[float] = []
    for i in brackets:
        a, b, ga = grid[i], grid[i + 1], G[i]
        if G[i] == 0.0 and i > 0 and i - 1 in brackets:
            continue  # the same grid root as the previous bracket
        for _ in range(200):
            mid = 0.5 * (a + b)
            if mid in (a, b):
                break
            gm = parts(mid)[0][0]
            if np.sign(gm) == np.sign(ga):
                a, ga = mid, gm
            else:
                b = mid
        r = 0.5 * (a + b)
        Gr, _, _, okr = parts(r)
        if okr[0] and abs(Gr[0]) < 1e-6 * g:  # not the jump of a piecewise fit
            roots.append(r)

    out: list[TrimResult] = []
    for r in roots:
        _, s, gam, _ = parts(r)
        V0 = _V_REF * math.sqrt(float(s[0]))

        def fun(z):
            return sym.equations(z[:, 0], z[:, 1], z[:, 2], eta, T)

        z = _newton(
            fun,
            [r, V0, float(gam[0])],
            h=np.array([1e-7, 1e-6 * V0, 1e-7]),
            max_step=np.array([math.radians(1.0), 0.1 * V0, math.radians(5.0)]),
            what=f"equilibria(eta={eta}, thrust_n={T}) at alpha={math.degrees(r):.4f} deg",
            tol=sym.tolerance(V0),
        )
        res = sym.result(z[0], z[1], z[2], eta, T, altitude)
        if not res.residual < sym.tolerance(z[1]):
            raise TrimError(f"equilibrium at alpha={r}: residual {res.residual:.3g}")
        if all(abs(res.alpha - o.alpha) > 1e-8 for o in out):
            out.append(res)
    return sorted(out, key=lambda t: t.alpha)


# ------------------------------------------------------------------ linearisation
def _steps(x: np.ndarray, eps: float) -> np.ndarray:
    return eps * np.maximum(1.0, np.abs(x))


def linearize(
    model: Model, state: np.ndarray, controls: np.ndarray, eps: float = 1e-6
) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians A = d xdot/dx, B = d xdot/du of ``model.derivatives`` at one point.

    Central differences with the step ``eps * max(1, |x_j|)`` per column, in
    one batched call. The model is used as it is (its control limits clip:
    at a deflection on its stop the B column is one-sided). Columns across
    the jump of a piecewise aero fit at alpha0 are meaningless (blend it).

    For :class:`FullModel` the 18 states are not independent: the quaternion
    is a unit vector, and A has an eigenvalue ~0 for its norm direction
    (besides the exact zeros of north, east, altitude and the neutral
    heading, and with ideal actuators the five actuator slots). Use
    ``eigenvalues(..., reduced=True)`` for the flight modes alone.
    """
    if not isinstance(model, (FullModel, LongitudinalModel)):
        raise TypeError(
            f"model must be a FullModel or a LongitudinalModel, got {type(model).__name__}"
        )
    if not (math.isfinite(eps) and 0.0 < eps < 1e-1):
        raise ValueError(f"eps must be in (0, 0.1), got {eps!r}")
    x = np.asarray(state, dtype=np.float64)
    u = np.asarray(controls, dtype=np.float64)
    if x.shape != (model.n_state,) or u.shape != (model.n_controls,):
        raise ValueError(
            f"state must have shape ({model.n_state},) and controls ({model.n_controls},), "
            f"got {x.shape} and {u.shape}"
        )
    return _jacobians(lambda X, U: model.derivatives(X, U), x, u, eps)


def _jacobians(fun, x, u, eps):
    n, m = x.size, u.size
    hx, hu = _steps(x, eps), _steps(u, eps)
    Dx, Du = np.diag(hx), np.diag(hu)
    X = np.concatenate([x + Dx, x - Dx, np.broadcast_to(x, (2 * m, n))])
    U = np.concatenate([np.broadcast_to(u, (2 * n, m)), u + Du, u - Du])
    F = fun(X, U)
    A = ((F[:n] - F[n : 2 * n]) / (2.0 * hx)[:, None]).T
    B = ((F[2 * n : 2 * n + m] - F[2 * n + m :]) / (2.0 * hu)[:, None]).T
    return A, B


def _reduced_slots(model: Model) -> list[int]:
    """Actuator state slots that are dynamic (lags on)."""
    surf: list[int]
    eng: list[int]
    if isinstance(model, FullModel):
        surf, eng = [FS.XI, FS.ETA, FS.ZETA], [FS.ENG1, FS.ENG2]
    else:
        surf, eng = [LS.ETA], [LS.ENG1, LS.ENG2]
    return (surf if model.surface_lag else []) + (eng if model.engine_lag else [])


def _reduced_rhs(model: Model, state: np.ndarray):
    """(z0, fun(Z, U) -> Zdot) of the minimal flight-mode coordinates at ``state``.

    Full: (u, v, w, p, q, r, phi, theta) + lagged actuators (psi and position
    are neutral and dropped; Euler angles replace the quaternion locally).
    Longitudinal: (V, gamma, q, theta) + lagged actuators.
    """
    act = _reduced_slots(model)
    if isinstance(model, LongitudinalModel):
        slots = [LS.V, LS.GAMMA, LS.Q, LS.THETA, *act]
        z0 = state[slots]

        def fun(Z, U):
            X = np.broadcast_to(state, Z.shape[:-1] + state.shape).copy()
            X[..., slots] = Z
            return model.derivatives(X, U)[..., slots]

        return z0, fun
    q0, q1, q2, q3 = state[FS.Q0], state[FS.Q1], state[FS.Q2], state[FS.Q3]
    phi, theta, psi = euler_from_quaternion_scalar(q0, q1, q2, q3)
    body = [FS.U, FS.V, FS.W, FS.P, FS.Q, FS.R]
    z0 = np.concatenate([state[body], [phi, theta], state[act]])

    def fun_6dof(Z, U):
        X = np.broadcast_to(state, Z.shape[:-1] + state.shape).copy()
        X[..., body] = Z[..., :6]
        X[..., FS.Q0 : FS.Q3 + 1] = quaternion_from_euler(Z[..., 6], Z[..., 7], psi)
        X[..., act] = Z[..., 8:]
        Xd = model.derivatives(X, U)
        ph, th = Z[..., 6], Z[..., 7]
        p, q, r = Z[..., 3], Z[..., 4], Z[..., 5]
        phid = p + (q * np.sin(ph) + r * np.cos(ph)) * frames.tan(th)
        thd = q * np.cos(ph) - r * np.sin(ph)
        return np.concatenate(
            [Xd[..., body], phid[..., None], thd[..., None], Xd[..., act]], axis=-1
        )

    return z0, fun_6dof


def eigenvalues(
    model: Model,
    state: np.ndarray,
    controls: np.ndarray,
    *,
    eps: float = 1e-6,
    reduced: bool = False,
) -> np.ndarray:
    """Eigenvalues (1/s) of the linearisation at ``state``, sorted by real part, largest first.

    ``reduced=False``: of the A of :func:`linearize`, with the structural
    zeros it carries (see there). ``reduced=True``: of the flight modes alone,
    in minimal coordinates: for :class:`FullModel` (u, v, w, p, q, r, phi,
    theta) with the quaternion replaced by Euler angles at the point (valid
    away from theta = +-90 deg), for :class:`LongitudinalModel` (V, gamma, q,
    theta); plus the actuator states when their lags are on. Position and
    heading, which nothing depends on, are dropped, so every eigenvalue is a
    mode (phugoid, short period, roll, spiral, Dutch roll, actuators).
    """
    if reduced:
        if not isinstance(model, (FullModel, LongitudinalModel)):
            raise TypeError(
                f"model must be a FullModel or a LongitudinalModel, got {type(model).__name__}"
            )
        x = np.asarray(state, dtype=np.float64)
        z0, fun = _reduced_rhs(model, x)
        A, _ = _jacobians(fun, z0, np.asarray(controls, dtype=np.float64), eps)
    else:
        A, _ = linearize(model, state, controls, eps)
    ev = np.linalg.eigvals(A)
    return ev[np.lexsort((ev.imag, -ev.real))]


__all__ = [
    "NEWTON_TOL",
    "RESIDUAL_TOL",
    "TrimError",
    "TrimResult",
    "eigenvalues",
    "equilibria",
    "linearize",
    "residual_tolerance",
    "stall_speed",
    "trim_level",
]
