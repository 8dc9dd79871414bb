"""The equations of motion and the integrator step as CasADi expressions (optional: casadi).

The same coefficient tables, parameters and arithmetic as :mod:`gtm_gym.dynamics.kernels`,
written over CasADi ``SX`` symbols so that an optimiser can differentiate them (the
recovery oracle, :mod:`agents.oracle`). Nothing here is used by the environments.

- :func:`aero_coefficients`: a packed table (:func:`gtm_gym.aero.kernel.pack`) at symbolic
  inputs, monomial by monomial as the compiled kernel sums them; piecewise at alpha0
  (``if_else``), or the C1 blend.
- :class:`SymbolicModel`: ``rhs(x, u)`` equals ``FullModel.derivatives`` /
  ``LongitudinalModel.derivatives``; ``step(x, u, n_sub)`` equals ``model.step`` (RK4 or
  the ROS2 step with the same approximate Jacobian); ``outputs(x, u)`` the flight quantities
  the environment tests (V, alpha, gamma, theta, phi, rates, normalised rates, nz, thrust).

Switches turn the actuators' clips into smooth expressions for an optimiser:
``rate_limit=False`` drops the servo rate limit (a first-order servo toward the command;
the optimiser imposes the limit as a constraint instead), and ``engine_clip_width_n=w`` (a
float or an ``SX`` symbol) replaces the engine's idle/maximum clip of the lagged thrust by
:func:`smooth_clip` of width ``w`` (within ``w / 2``
of the clip everywhere, the clip itself at ``w = 0``). With the defaults the expressions
are exactly the simulator's.
"""

from __future__ import annotations

import numpy as np

try:
    import casadi as ca
except ImportError as e:  # pragma: no cover - exercised only without the extra
    raise ImportError(
        "gtm_gym.dynamics.symbolic needs casadi: pip install 'gtm-gym[oracle]'"
    ) from e

from gtm_gym.aero import kernel
from gtm_gym.dynamics.frames import dcm_terms, euler_terms
from gtm_gym.dynamics.kernels import _GAMMA_ROS2, FC, FS, LC, LS, ROS2
from gtm_gym.dynamics.models import FullModel, LongitudinalModel
from gtm_gym.dynamics.parameters import P

_H = kernel.HEADER_SIZE


def clip(x, lo: float, hi: float):
    """``lo if x < lo else (hi if x > hi else x)`` (the kernels' clip) for SX or floats."""
    return ca.fmax(lo, ca.fmin(x, hi))


def smooth_clip(x, lo: float, hi: float, width):
    """The clip ``max(lo, min(x, hi))`` with each kink rounded by a hyperbola of width ``width``.

    ``min(x, hi) ~ (x + hi - sqrt((x - hi)^2 + width^2)) / 2``, then the same for the max
    with ``lo``: smooth (C-infinity) for ``width > 0``, within ``width / 2`` of the clip
    (the largest error is at a kink; ``width^2 / (4 d)`` at a distance ``d`` from it),
    and the clip itself for ``width = 0``. For SX or floats; ``width`` may be a symbol.
    """
    w2 = width * width
    m = 0.5 * (x + hi - ca.sqrt((x - hi) * (x - hi) + w2))
    return 0.5 * (m + lo + ca.sqrt((m - lo) * (m - lo) + w2))


def _piece(ints: np.ndarray, vals: np.ndarray, pw: list, piece: int) -> list:
    """Outputs of one piece from the symbolic power table ``pw`` (flat, as the kernel's)."""
    j0, j1 = int(ints[kernel.MONO_START + piece]), int(ints[kernel.MONO_START + piece + 1])
    n_cols, n_out = int(ints[kernel.N_COLS]), int(ints[kernel.N_OUT])
    out = [ca.SX(0.0) for _ in range(n_out)]
    started = [False] * n_out
    for j in range(j0, j1):
        f = _H + 3 * j
        m = pw[int(ints[f])] * pw[int(ints[f + 1])] * pw[int(ints[f + 2])]
        r = j * n_cols
        for k in range(n_out):
            v = float(vals[r + k])
            if v == 0.0:
                continue  # adds 0 * m: the same value for a finite monomial
            out[k] = out[k] + v * m if started[k] else v * m
            started[k] = True
    return out


def _powers(ints: np.ndarray, xs: list) -> list:
    n_vars, stride = int(ints[kernel.N_VARS]), int(ints[kernel.STRIDE])
    pw: list = []
    for v in range(n_vars):
        row = [ca.SX(1.0)]
        for _ in range(1, stride):
            row.append(row[-1] * xs[v])
        pw += row
    return pw


def table_expr(
    ints: np.ndarray, vals: np.ndarray, xs: list, alpha0: float, blend_width: float, piece: int = -1
) -> list:
    """Outputs of a packed table at symbolic inputs ``xs`` (``xs[0]`` is alpha).

    ``piece`` < 0: piecewise (pre for alpha <= alpha0, post above; the C1 blend inside
    alpha0 +- blend_width / 2 if ``blend_width`` > 0); 0 or 1 forces that piece.
    """
    pw = _powers(ints, xs)
    if piece >= 0:
        return _piece(ints, vals, pw, piece)
    pre, post = _piece(ints, vals, pw, 0), _piece(ints, vals, pw, 1)
    alpha = xs[0]
    out = [ca.if_else(alpha <= alpha0, a, b) for a, b in zip(pre, post, strict=True)]
    if blend_width > 0.0:
        s = (alpha - alpha0) / blend_width + 0.5
        w = ca.if_else(s <= 0.0, 0.0, ca.if_else(s >= 1.0, 1.0, s * s * (3.0 - 2.0 * s)))
        inside = ca.fabs(alpha - alpha0) < 0.5 * blend_width
        out = [
            ca.if_else(inside, (1.0 - w) * a + w * b, o)
            for a, b, o in zip(pre, post, out, strict=True)
        ]
    return out


def aero_coefficients(model, xs: list) -> list:
    """The aero model's piecewise coefficients at symbolic inputs (its own variable order)."""
    return table_expr(model.ints, model.vals, xs, model.alpha0, model.blend_width_rad)


class SymbolicModel:
    """CasADi form of a :class:`FullModel` or :class:`LongitudinalModel` (same settings).

    Attributes ``n_state``, ``n_controls``; methods return lists or column vectors of SX.
    """

    def __init__(
        self,
        model: FullModel | LongitudinalModel,
        *,
        rate_limit: bool = True,
        engine_clip_width_n=None,
    ) -> None:
        self.model = model
        self.full = isinstance(model, FullModel)
        if not self.full and not isinstance(model, LongitudinalModel):
            raise TypeError(f"model must be a FullModel or LongitudinalModel, got {type(model)}")
        self.par = np.asarray(model.par, dtype=np.float64)
        self.aero = model.aero
        self.six_dof = True if self.full else bool(model.six_dof)
        self.surf_ideal = not model.surface_lag
        self.eng_ideal = not model.engine_lag
        self.rate_limit = bool(rate_limit)
        self.engine_clip_width_n = engine_clip_width_n
        self.n_state = FS.N if self.full else LS.N
        self.n_controls = FC.N if self.full else LC.N
        self.dt = float(model.dt)
        self.method = int(model.method_id)

    # ------------------------------------------------------------ actuators
    def _p(self, i) -> float:
        return float(self.par[int(i)])

    def engine_output(self, e1, e2):
        """Thrust (N) of the engine-lag states, clipped to idle..max as the simulator does
        (or by :func:`smooth_clip` of width ``engine_clip_width_n`` if given)."""
        t = self._p(P.ENG_B0) * e1 + self._p(P.ENG_B1) * e2
        lo, hi = self._p(P.T_IDLE), self._p(P.T_MAX)
        w = self.engine_clip_width_n
        return clip(t, lo, hi) if w is None else smooth_clip(t, lo, hi, w)

    def _engine_rates(self, cmd, e1, e2):
        tc = clip(cmd, self._p(P.T_IDLE), self._p(P.T_MAX))
        return e2, tc - self._p(P.ENG_A0) * e1 - self._p(P.ENG_A1) * e2

    def _surface_rate(self, cmd, pos, lo, hi):
        d = self._p(P.SERVO_W) * (clip(cmd, self._p(lo), self._p(hi)) - pos)
        if self.rate_limit:
            r = self._p(P.SERVO_RATE)
            d = clip(d, -r, r)
        return d

    # ------------------------------------------------------------ forces
    def _long_forces(self, x, u):
        par = self._p
        V = x[LS.V]
        alpha = x[LS.THETA] - x[LS.GAMMA]
        eta = clip(u[LC.ETA], par(P.ETA_MIN), par(P.ETA_MAX)) if self.surf_ideal else x[LS.ETA]
        if self.eng_ideal:
            T = clip(u[LC.THRUST], par(P.T_IDLE), par(P.T_MAX))
        else:
            T = self.engine_output(x[LS.ENG1], x[LS.ENG2])
        c = par(P.C)
        qhat = c * x[LS.Q] / (2.0 * V)
        cal, sal = ca.cos(alpha), ca.sin(alpha)
        a = self.aero
        if self.six_dof:
            zero = ca.SX(0.0)
            C = table_expr(
                a.ints,
                a.vals,
                [alpha, zero, zero, eta, zero, zero, qhat, zero],
                a.alpha0,
                a.blend_width_rad,
            )
            CX, CZ, Cm = C[0], C[2], C[4]
            CL = CX * sal - CZ * cal
            CD = -CX * cal - CZ * sal
        else:
            C = table_expr(a.ints, a.vals, [alpha, eta], a.alpha0, a.blend_width_rad)
            CL, CD, Cm = C[0], C[1], C[2]
            CZ = -CL * cal - CD * sal
            CX = CL * sal - CD * cal
        qS = 0.5 * par(P.RHO) * V * V * par(P.S)
        dx, dz = par(P.DCG), par(P.DCG + 2)
        M = par(P.LT) * T + qS * c * Cm + qS * CZ * dx - qS * CX * dz
        return qS * CL, qS * CD, M, T, alpha, eta, qhat, CZ

    def _full_forces(self, x, u):
        par = self._p
        uu, vv, ww = x[FS.U], x[FS.V], x[FS.W]
        V = ca.sqrt(uu * uu + vv * vv + ww * ww)
        alpha = ca.atan2(ww, uu)
        beta = ca.asin(clip(vv / V, -1.0, 1.0))
        if self.surf_ideal:
            xi = clip(u[FC.XI], par(P.XI_MIN), par(P.XI_MAX))
            eta = clip(u[FC.ETA], par(P.ETA_MIN), par(P.ETA_MAX))
            zeta = clip(u[FC.ZETA], par(P.ZETA_MIN), par(P.ZETA_MAX))
        else:
            xi, eta, zeta = x[FS.XI], x[FS.ETA], x[FS.ZETA]
        if self.eng_ideal:
            T = clip(u[FC.THRUST], par(P.T_IDLE), par(P.T_MAX))
        else:
            T = self.engine_output(x[FS.ENG1], x[FS.ENG2])
        b, c = par(P.B), par(P.C)
        x8 = [
            alpha,
            beta,
            xi,
            eta,
            zeta,
            b * x[FS.P] / (2.0 * V),
            c * x[FS.Q] / (2.0 * V),
            b * x[FS.R] / (2.0 * V),
        ]
        C = aero_coefficients(self.aero, x8)
        qS = 0.5 * par(P.RHO) * V * V * par(P.S)
        FX, FY, FZ = qS * C[0], qS * C[1], qS * C[2]
        dx, dy, dz = par(P.DCG), par(P.DCG + 1), par(P.DCG + 2)
        L = qS * b * C[3] + (FY * dz - FZ * dy)
        M = qS * c * C[4] + (FZ * dx - FX * dz) + par(P.LT) * T
        N = qS * b * C[5] + (FX * dy - FY * dx)
        return FX, FY, FZ, L, M, N, T, V, alpha, beta, xi, eta, zeta, x8

    # ------------------------------------------------------------ right-hand sides
    def rhs(self, x, u) -> list:
        """Time derivative of the state (a list of SX), as ``model.derivatives``."""
        return self._full_rhs(x, u) if self.full else self._long_rhs(x, u)

    def _long_rhs(self, x, u) -> list:
        par = self._p
        lift, drag, M, T, alpha, eta, qhat, CZ = self._long_forces(x, u)
        m, g = par(P.M), par(P.G)
        V, gam = x[LS.V], x[LS.GAMMA]
        xd = [None] * LS.N
        xd[LS.V] = (T * ca.cos(alpha) - drag - m * g * ca.sin(gam)) / m
        xd[LS.GAMMA] = (T * ca.sin(alpha) + lift - m * g * ca.cos(gam)) / (m * V)
        xd[LS.Q] = M / par(P.J + 4)
        xd[LS.THETA] = x[LS.Q]
        xd[LS.ALT] = V * ca.sin(gam)
        xd[LS.X] = V * ca.cos(gam)
        zero = ca.SX(0.0)
        xd[LS.ETA] = (
            zero
            if self.surf_ideal
            else self._surface_rate(u[LC.ETA], x[LS.ETA], P.ETA_MIN, P.ETA_MAX)
        )
        if self.eng_ideal:
            xd[LS.ENG1] = xd[LS.ENG2] = zero
        else:
            xd[LS.ENG1], xd[LS.ENG2] = self._engine_rates(u[LC.THRUST], x[LS.ENG1], x[LS.ENG2])
        return xd

    def _full_rhs(self, x, u) -> list:
        return self._full_rhs_x8(x, u)[0]

    def _full_rhs_x8(self, x, u) -> tuple[list, list]:
        par = self._p
        FX, FY, FZ, L, M, N, T, *_, x8 = self._full_forces(x, u)
        m, g = par(P.M), par(P.G)
        uu, vv, ww = x[FS.U], x[FS.V], x[FS.W]
        q0, q1, q2, q3 = x[FS.Q0], x[FS.Q1], x[FS.Q2], x[FS.Q3]
        p, q, r = x[FS.P], x[FS.Q], x[FS.R]
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = dcm_terms.py_func(q0, q1, q2, q3)
        xd = [None] * FS.N
        xd[FS.NORTH] = r00 * uu + r01 * vv + r02 * ww
        xd[FS.EAST] = r10 * uu + r11 * vv + r12 * ww
        xd[FS.ALT] = -(r20 * uu + r21 * vv + r22 * ww)
        xd[FS.U] = (FX + T) / m + g * r20 - (q * ww - r * vv)
        xd[FS.V] = FY / m + g * r21 - (r * uu - p * ww)
        xd[FS.W] = FZ / m + g * r22 - (p * vv - q * uu)
        xd[FS.Q0] = -0.5 * (p * q1 + q * q2 + r * q3)
        xd[FS.Q1] = 0.5 * (p * q0 + r * q2 - q * q3)
        xd[FS.Q2] = 0.5 * (q * q0 - r * q1 + p * q3)
        xd[FS.Q3] = 0.5 * (r * q0 + q * q1 - p * q2)
        J = [par(P.J + i) for i in range(9)]
        hx = J[0] * p + J[1] * q + J[2] * r
        hy = J[3] * p + J[4] * q + J[5] * r
        hz = J[6] * p + J[7] * q + J[8] * r
        mx = L - (q * hz - r * hy)
        my = M - (r * hx - p * hz)
        mz = N - (p * hy - q * hx)
        Ji = [par(P.JINV + i) for i in range(9)]
        xd[FS.P] = Ji[0] * mx + Ji[1] * my + Ji[2] * mz
        xd[FS.Q] = Ji[3] * mx + Ji[4] * my + Ji[5] * mz
        xd[FS.R] = Ji[6] * mx + Ji[7] * my + Ji[8] * mz
        zero = ca.SX(0.0)
        if self.surf_ideal:
            xd[FS.XI] = xd[FS.ETA] = xd[FS.ZETA] = zero
        else:
            xd[FS.XI] = self._surface_rate(u[FC.XI], x[FS.XI], P.XI_MIN, P.XI_MAX)
            xd[FS.ETA] = self._surface_rate(u[FC.ETA], x[FS.ETA], P.ETA_MIN, P.ETA_MAX)
            xd[FS.ZETA] = self._surface_rate(u[FC.ZETA], x[FS.ZETA], P.ZETA_MIN, P.ZETA_MAX)
        if self.eng_ideal:
            xd[FS.ENG1] = xd[FS.ENG2] = zero
        else:
            xd[FS.ENG1], xd[FS.ENG2] = self._engine_rates(u[FC.THRUST], x[FS.ENG1], x[FS.ENG2])
        return xd, x8

    # ------------------------------------------------------------ Jacobians of the W-method
    def _rate_derivatives(self, xs: list) -> list:
        m = self.model
        return table_expr(m.dints, m.dvals, xs, self.aero.alpha0, self.aero.blend_width_rad)

    def _long_pitch_jacobian(self, x) -> list:
        if not self.six_dof:
            return [0.0, 0.0, 0.0, 1.0]
        par = self._p
        V = x[LS.V]
        alpha = x[LS.THETA] - x[LS.GAMMA]
        c, m = par(P.C), par(P.M)
        # the inputs long_forces evaluated the coefficients at (same state)
        eta = x[LS.ETA]  # with ideal surfaces step() has set it to the clipped command
        qhat = c * x[LS.Q] / (2.0 * V)
        zero = ca.SX(0.0)
        dC = self._rate_derivatives([alpha, zero, zero, eta, zero, zero, qhat, zero])
        qS = 0.5 * par(P.RHO) * V * V * par(P.S)
        scale = qS * c / (2.0 * V)
        dFX, dFZ = scale * dC[0], scale * dC[1]
        cal, sal = ca.cos(alpha), ca.sin(alpha)
        dlift = dFX * sal - dFZ * cal
        ddrag = -dFX * cal - dFZ * sal
        return [
            -ddrag / m,
            dlift / (m * V),
            (scale * c * dC[2] + dFZ * par(P.DCG) - dFX * par(P.DCG + 2)) / par(P.J + 4),
            1.0,
        ]

    def _full_rate_jacobian(self, x, x8):
        par = self._p
        uu, vv, ww = x[FS.U], x[FS.V], x[FS.W]
        V = ca.sqrt(uu * uu + vv * vv + ww * ww)
        dC = self._rate_derivatives(x8)
        qS = 0.5 * par(P.RHO) * V * V * par(P.S)
        b, c, m = par(P.B), par(P.C), par(P.M)
        dx, dy, dz = par(P.DCG), par(P.DCG + 1), par(P.DCG + 2)
        Ji = [par(P.JINV + i) for i in range(9)]
        jac = [None] * 9
        jv = [None] * 9
        for j in range(3):
            scale = qS * (c if j == 1 else b) / (2.0 * V)
            if j == 1:
                dFX, dFY, dFZ = scale * dC[0], 0.0, scale * dC[1]
                dl, dm, dn = 0.0, dC[2], 0.0
            else:
                o = 3 if j == 0 else 6
                dFX, dFY, dFZ = 0.0, scale * dC[o], 0.0
                dl, dm, dn = dC[o + 1], 0.0, dC[o + 2]
            dL = scale * b * dl + (dFY * dz - dFZ * dy)
            dM = scale * c * dm + (dFZ * dx - dFX * dz)
            dN = scale * b * dn + (dFX * dy - dFY * dx)
            for i in range(3):
                jac[3 * i + j] = Ji[3 * i] * dL + Ji[3 * i + 1] * dM + Ji[3 * i + 2] * dN
            jv[j] = dFX / m
            jv[3 + j] = dFY / m
            jv[6 + j] = dFZ / m
        jv[1] = jv[1] - ww
        jv[2] = jv[2] + vv
        jv[3] = jv[3] + ww
        jv[5] = jv[5] - uu
        jv[6] = jv[6] - vv
        jv[7] = jv[7] + uu
        return jac, jv

    # ------------------------------------------------------------ integrator
    def step(self, x, u, n_sub: int = 1, dt: float | None = None) -> list:
        """The state after ``n_sub`` integrator steps with ``u`` held, as ``model.step``.

        (Without the kernels' runaway stop, which acts only far outside the data envelope.)
        """
        dt = self.dt if dt is None else float(dt)
        x = [x[i] for i in range(self.n_state)]
        par = self._p
        if self.surf_ideal:
            if self.full:
                x[FS.XI] = clip(u[FC.XI], par(P.XI_MIN), par(P.XI_MAX))
                x[FS.ETA] = clip(u[FC.ETA], par(P.ETA_MIN), par(P.ETA_MAX))
                x[FS.ZETA] = clip(u[FC.ZETA], par(P.ZETA_MIN), par(P.ZETA_MAX))
            else:
                x[LS.ETA] = clip(u[LC.ETA], par(P.ETA_MIN), par(P.ETA_MAX))
        if self.eng_ideal:
            e1, e2 = (FS.ENG1, FS.ENG2) if self.full else (LS.ENG1, LS.ENG2)
            t = u[FC.THRUST] if self.full else u[LC.THRUST]
            x[e1] = clip(t, par(P.T_IDLE), par(P.T_MAX)) / par(P.ENG_A0)
            x[e2] = ca.SX(0.0)
        for _ in range(int(n_sub)):
            if self.method == ROS2:
                x = self._ros2(x, u, dt)
            else:
                x = self._rk4(x, u, dt)
            if self.full:
                n = ca.sqrt(x[FS.Q0] ** 2 + x[FS.Q1] ** 2 + x[FS.Q2] ** 2 + x[FS.Q3] ** 2)
                for k in range(FS.Q0, FS.Q3 + 1):
                    x[k] = x[k] / n
        return x

    def _rk4(self, x, u, dt):
        n = self.n_state
        k1 = self.rhs(x, u)
        k2 = self.rhs([x[i] + 0.5 * dt * k1[i] for i in range(n)], u)
        k3 = self.rhs([x[i] + 0.5 * dt * k2[i] for i in range(n)], u)
        k4 = self.rhs([x[i] + 1.0 * dt * k3[i] for i in range(n)], u)
        return [x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) for i in range(n)]

    def _ros2(self, x, u, dt):
        n = self.n_state
        gh = _GAMMA_ROS2 * dt
        if self.full:
            k1, x8 = self._full_rhs_x8(x, u)
            jac, jv = self._full_rate_jacobian(x, x8)
            a = [-gh * j for j in jac]
            a[0] = a[0] + 1.0
            a[4] = a[4] + 1.0
            a[8] = a[8] + 1.0
            wmat = _inv3(a)

            def solve(k):
                return _solve_w_full(x, wmat, jv, gh, k)
        else:
            k1 = self._long_rhs(x, u)
            jq = self._long_pitch_jacobian(x)
            w = 1.0 / (1.0 - gh * jq[2])

            def solve(k):
                return _solve_w_long(jq, w, gh, k)

        k1 = solve(k1)
        y = [x[i] + dt * k1[i] for i in range(n)]
        k2 = self.rhs(y, u)
        k2 = solve([k2[i] - 2.0 * k1[i] for i in range(n)])
        return [x[i] + dt * (1.5 * k1[i] + 0.5 * k2[i]) for i in range(n)]

    # ------------------------------------------------------------ outputs
    def outputs(self, x, u) -> dict:
        """Flight quantities the environment tests, by the env's names (G slots).

        V, alpha, gamma, theta, phi, p, q, r, phat, qhat, rhat, nz, thrust_n, altitude.
        """
        par = self._p
        if not self.full:
            lift, drag, M, T, alpha, eta, qhat, CZ = self._long_forces(x, u)
            qS = 0.5 * par(P.RHO) * x[LS.V] ** 2 * par(P.S)
            zero = ca.SX(0.0)
            return {
                "V": x[LS.V],
                "alpha": alpha,
                "beta": zero,
                "gamma": x[LS.GAMMA],
                "theta": x[LS.THETA],
                "phi": zero,
                "p": zero,
                "q": x[LS.Q],
                "r": zero,
                "phat": zero,
                "qhat": qhat,
                "rhat": zero,
                "nz": -qS * CZ / (par(P.M) * par(P.G)),
                "thrust_n": T,
                "altitude": x[LS.ALT],
                "eta": eta,
            }
        FX, FY, FZ, L, M, N, T, V, alpha, beta, xi, eta, zeta, x8 = self._full_forces(x, u)
        q0, q1, q2, q3 = x[FS.Q0], x[FS.Q1], x[FS.Q2], x[FS.Q3]
        cal, sal, cb, sb = ca.cos(alpha), ca.sin(alpha), ca.cos(beta), ca.sin(beta)
        xa0, xa1, xa2 = cal * cb, sb, sal * cb
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = dcm_terms.py_func(q0, q1, q2, q3)
        Xd = r20 * xa0 + r21 * xa1 + r22 * xa2
        fy, fx, st, _, _ = euler_terms.py_func(q0, q1, q2, q3)
        return {
            "V": V,
            "alpha": alpha,
            "beta": beta,
            "gamma": -ca.asin(clip(Xd, -1.0, 1.0)),
            "theta": ca.asin(clip(st, -1.0, 1.0)),
            "phi": ca.atan2(fy, fx),
            "p": x[FS.P],
            "q": x[FS.Q],
            "r": x[FS.R],
            "phat": x8[5],
            "qhat": x8[6],
            "rhat": x8[7],
            "nz": -FZ / (par(P.M) * par(P.G)),
            "thrust_n": T,
            "altitude": x[FS.ALT],
            "xi": xi,
            "eta": eta,
            "zeta": zeta,
        }


def _inv3(a):
    c00 = a[4] * a[8] - a[5] * a[7]
    c01 = a[5] * a[6] - a[3] * a[8]
    c02 = a[3] * a[7] - a[4] * a[6]
    det = a[0] * c00 + a[1] * c01 + a[2] * c02
    inv = 1.0 / det
    return [
        c00 * inv,
        (a[2] * a[7] - a[1] * a[8]) * inv,
        (a[1] * a[5] - a[2] * a[4]) * inv,
        c01 * inv,
        (a[0] * a[8] - a[2] * a[6]) * inv,
        (a[2] * a[3] - a[0] * a[5]) * inv,
        c02 * inv,
        (a[1] * a[6] - a[0] * a[7]) * inv,
        (a[0] * a[4] - a[1] * a[3]) * inv,
    ]


def _solve_w_long(jq, w, gh, k):
    k = list(k)
    kq = w * k[LS.Q]
    k[LS.Q] = kq
    k[LS.V] = k[LS.V] + gh * jq[0] * kq
    k[LS.GAMMA] = k[LS.GAMMA] + gh * jq[1] * kq
    k[LS.THETA] = k[LS.THETA] + gh * jq[3] * kq
    return k


def _solve_w_full(x, wmat, jv, gh, k):
    k = list(k)
    a, b, c = k[FS.P], k[FS.Q], k[FS.R]
    kp = wmat[0] * a + wmat[1] * b + wmat[2] * c
    kq = wmat[3] * a + wmat[4] * b + wmat[5] * c
    kr = wmat[6] * a + wmat[7] * b + wmat[8] * c
    k[FS.P], k[FS.Q], k[FS.R] = kp, kq, kr
    k[FS.U] = k[FS.U] + gh * (jv[0] * kp + jv[1] * kq + jv[2] * kr)
    k[FS.V] = k[FS.V] + gh * (jv[3] * kp + jv[4] * kq + jv[5] * kr)
    k[FS.W] = k[FS.W] + gh * (jv[6] * kp + jv[7] * kq + jv[8] * kr)
    q0, q1, q2, q3 = x[FS.Q0], x[FS.Q1], x[FS.Q2], x[FS.Q3]
    h = 0.5 * gh
    k[FS.Q0] = k[FS.Q0] + h * (-q1 * kp - q2 * kq - q3 * kr)
    k[FS.Q1] = k[FS.Q1] + h * (q0 * kp - q3 * kq + q2 * kr)
    k[FS.Q2] = k[FS.Q2] + h * (q3 * kp + q0 * kq - q1 * kr)
    k[FS.Q3] = k[FS.Q3] + h * (-q2 * kp + q1 * kq + q0 * kr)
    return k


def functions(model: FullModel | LongitudinalModel, n_sub: int, **switches) -> dict:
    """CasADi Functions of a model: ``rhs(x, u)``, ``step(x, u)`` (``n_sub`` steps),
    ``outputs(x, u)`` (a vector in :data:`OUTPUT_NAMES` order)."""
    sm = SymbolicModel(model, **switches)
    x = ca.SX.sym("x", sm.n_state)
    u = ca.SX.sym("u", sm.n_controls)
    out = sm.outputs(x, u)
    return {
        "model": sm,
        "rhs": ca.Function("rhs", [x, u], [ca.vertcat(*sm.rhs(x, u))]),
        "step": ca.Function("step", [x, u], [ca.vertcat(*sm.step(x, u, n_sub))]),
        "outputs": ca.Function("outputs", [x, u], [ca.vertcat(*(out[k] for k in OUTPUT_NAMES))]),
    }


OUTPUT_NAMES = (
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
    "thrust_n",
    "altitude",
)

__all__ = [
    "OUTPUT_NAMES",
    "SymbolicModel",
    "aero_coefficients",
    "clip",
    "functions",
    "smooth_clip",
    "table_expr",
]
