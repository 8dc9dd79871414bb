"""Python front ends of the compiled equations of motion: FullModel and LongitudinalModel.

Both are thin: they hold the aero tables, the parameter array and the
actuator/integrator settings, and call :mod:`gtm_gym.dynamics.kernels` on
batches (leading axes are flattened and restored). Nothing here validates in
a hot path; environments call the kernels directly.
"""

from __future__ import annotations

import copy
import math
from typing import TypeVar

import numpy as np

from gtm_gym import aero as aero_pkg
from gtm_gym.aero.model import AeroModel, LongitudinalAeroModel
from gtm_gym.dynamics import frames
from gtm_gym.dynamics import kernels as K
from gtm_gym.dynamics.frames import dcm_from_quaternion, quaternion_from_euler
from gtm_gym.dynamics.kernels import FC, FO, FO_NAMES, FS, LC, LO, LO_NAMES, LS, QUAT, RATES, VEL
from gtm_gym.dynamics.parameters import Parameters

METHODS = {"rk4": K.RK4, "ros2": K.ROS2}
DEFAULT_DT_S = 0.005  # physics step, chosen in benchmarks/integration.py (see README)
DEFAULT_METHOD = "ros2"


class NonFiniteStateError(FloatingPointError):
    """The integrator produced a non-finite state (raised by ``step(..., check=True)``)."""


def _batch(a: np.ndarray, n: int) -> tuple[np.ndarray, tuple[int, ...]]:
    a = np.ascontiguousarray(a, dtype=np.float64)  # no copy if already so
    if a.shape[-1] != n:
        raise ValueError(f"last axis must have {n} entries, got shape {a.shape}")
    lead = a.shape[:-1]
    return a.reshape(-1, n), lead


def _controls(controls, lead: tuple[int, ...], n: int) -> np.ndarray:
    """Controls as a contiguous (m, n) array matching the state batch (broadcast if needed)."""
    u = np.asarray(controls, dtype=np.float64)
    if u.shape != lead + (n,):  # np.broadcast_to costs ~7 us: only when needed
        u = np.broadcast_to(u, lead + (n,))
    return np.ascontiguousarray(u).reshape(-1, n)


def _method(method: str) -> int:
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    return METHODS[method]


def _check_step(dt: float, n_sub: int) -> None:
    if type(n_sub) is int and n_sub >= 1 and 0.0 < dt <= 0.1:
        return  # the common case, without the checks below (~1 us)
    if not (math.isfinite(dt) and 0.0 < dt <= 0.1):
        raise ValueError(f"dt must be in (0, 0.1] s, got {dt}")
    if int(n_sub) != n_sub or n_sub < 1:
        raise ValueError(f"n_sub must be an integer >= 1, got {n_sub}")


_M = TypeVar("_M", bound="_Model")


class _Model:
    n_state: int
    n_controls: int

    def __init__(
        self,
        aero,
        params: Parameters | None,
        surface_lag: bool,
        engine_lag: bool,
        method: str,
        dt: float,
    ) -> None:
        # no parameters given: the set the aero fit is meant for (cunis2019: NASA design values)
        if params is None:
            params = Parameters.named(getattr(aero, "params_name", "seed"))
        self.params = params
        if not isinstance(self.params, Parameters):
            raise TypeError(f"params must be a Parameters, got {type(self.params).__name__}")
        self.par = self.params.as_array()
        self.aero = aero
        self.surface_lag = bool(surface_lag)
        self.engine_lag = bool(engine_lag)
        self.method = method
        self.method_id = _method(method)
        _check_step(dt, 1)
        self.dt = float(dt)

    @property
    def _flags(self) -> tuple[bool, bool]:
        """(surfaces ideal, engine ideal) as the kernels take them."""
        return (not self.surface_lag, not self.engine_lag)

    # Set by subclasses: sizes, output names, kernels; ``_extra`` holds the arguments that
    # only one model's kernels take (the longitudinal model's six_dof flag).
    n_out: int
    out_names: tuple[str, ...]
    dints: np.ndarray
    dvals: np.ndarray
    _extra: tuple = ()

    def _bind_kernels(self, rhs_batch, outputs_batch, step_batch, step_one) -> None:
        self._rhs_batch, self._outputs_batch = rhs_batch, outputs_batch
        self._step_batch, self._step_one = step_batch, step_one
        self._pack_args()

    def _pack_args(self) -> None:
        a = self.aero
        self._aero_args = (self._par, a.ints, a.vals, a.alpha0, a.blend_width_rad)
        self._step_consts = (
            self._par,
            a.ints,
            a.vals,
            self.dints,
            self.dvals,
            a.alpha0,
            a.blend_width_rad,
        )

    @property
    def par(self) -> np.ndarray:
        """The parameter array the kernels read (``Parameters.as_array``)."""
        return self._par

    @par.setter
    def par(self, value: np.ndarray) -> None:
        # the kernel argument tuples hold the array: rebuild them (trim lifts limits this way)
        self._par = np.ascontiguousarray(value, dtype=np.float64)
        if hasattr(self, "_aero_args"):
            self._pack_args()

    def with_arrays(
        self: _M,
        par: np.ndarray,
        vals: np.ndarray | None = None,
        dvals: np.ndarray | None = None,
    ) -> _M:
        """A copy of this model that flies another parameter array (:class:`P` layout, as
        ``par``) and, if given, other values of its aero table and of its rate-derivative
        table (same monomials, ``aero.vals`` / ``dvals`` layouts): one perturbed aircraft
        (``gtm_gym.envs.perturbation``). This model is left as it is."""
        par = np.array(par, dtype=np.float64)
        if par.shape != self._par.shape:
            raise ValueError(f"par must have shape {self._par.shape}, got {par.shape}")
        m = copy.copy(self)
        if vals is not None:
            vals = np.array(vals, dtype=np.float64)
            if vals.shape != self.aero.vals.shape:
                raise ValueError(f"vals must have shape {self.aero.vals.shape}, got {vals.shape}")
            m.aero = copy.copy(self.aero)
            m.aero.vals = vals
        if dvals is not None:
            dvals = np.array(dvals, dtype=np.float64)
            if dvals.shape != self.dvals.shape:
                raise ValueError(f"dvals must have shape {self.dvals.shape}, got {dvals.shape}")
            m.dvals = dvals
        m.par = par  # rebuilds the kernel argument tuples from the new arrays
        return m

    def derivatives(self, state: np.ndarray, controls: np.ndarray) -> np.ndarray:
        """Time derivative of the state (same shape), batched over leading axes."""
        X, lead = _batch(state, self.n_state)
        U = _controls(controls, lead, self.n_controls)
        XD = np.empty_like(X)
        self._rhs_batch(X, U, *self._aero_args, *self._extra, *self._flags, XD)
        return XD.reshape(lead + (self.n_state,))

    def outputs(self, state: np.ndarray, controls: np.ndarray | None = None) -> dict:
        """Derived quantities by name (SI units, rad), batched over leading axes."""
        X, lead = _batch(state, self.n_state)
        if controls is None:
            controls = np.zeros(self.n_controls)
        U = _controls(controls, lead, self.n_controls)
        OUT = np.empty((X.shape[0], self.n_out))
        self._outputs_batch(X, U, *self._aero_args, *self._extra, *self._flags, OUT)
        out = OUT.reshape(lead + (self.n_out,))
        return {name: out[..., i] for i, name in enumerate(self.out_names)}

    def step(
        self,
        state: np.ndarray,
        controls: np.ndarray,
        dt: float | None = None,
        n_sub: int = 1,
        check: bool = False,
    ) -> np.ndarray:
        """A new state after ``n_sub`` integrator steps of ``dt`` with controls held.

        With ``check=True`` a non-finite result raises :class:`NonFiniteStateError`.
        A physics step that runs away (see ``kernels.RATE_BAIL_RAD_S``) is redone in smaller
        steps, and integration stops at the last state before the runaway; such a state is
        far outside the data envelope.
        """
        dt = self.dt if dt is None else float(dt)
        _check_step(dt, n_sub)
        tail = (*self._extra, *self._flags, dt, int(n_sub), self.method_id)
        if (
            type(state) is np.ndarray
            and state.shape == (self.n_state,)
            and state.dtype == np.float64
            and type(controls) is np.ndarray
            and controls.shape == (self.n_controls,)
            and controls.dtype == np.float64
        ):  # one aircraft: skip the batch reshaping (about 4 us of 11)
            X = state.copy()
            self._step_one(X, controls, *self._step_consts, *tail, np.empty(K.STEP_SCRATCH))
            lead: tuple[int, ...] = ()
        else:
            X, lead = _batch(np.array(state, dtype=np.float64), self.n_state)  # a copy
            U = _controls(controls, lead, self.n_controls)
            self._step_batch(X, U, *self._step_consts, *tail)
        if check and not np.all(np.isfinite(X)):
            raise NonFiniteStateError("the integrated state is not finite")
        return X.reshape(lead + (self.n_state,))

    def simulate(
        self, state: np.ndarray, controls, duration_s: float, dt: float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Integrate with constant controls (array) or ``controls(t, state)``.

        Returns (times (n+1,), states (n+1, ..., n_state)); controls are held
        over each step of ``dt`` (default: the model's physics step).
        """
        dt = self.dt if dt is None else dt
        n = int(round(duration_s / dt))
        x = np.array(state, dtype=np.float64)
        out = np.empty((n + 1,) + x.shape)
        out[0] = x
        for k in range(n):
            u = controls(k * dt, x) if callable(controls) else controls
            x = self.step(x, u, dt)
            out[k + 1] = x
        return np.arange(n + 1) * dt, out


class FullModel(_Model):
    """6-DoF rigid-body GTM: quaternion attitude, body velocity and rates, actuator states.

    State (18, :class:`~gtm_gym.dynamics.kernels.FS`): north, east, altitude (m);
    u, v, w (m/s, body); q0..q3 (body -> NED); p, q, r (rad/s); xi, eta, zeta
    actual deflections (rad); two engine-lag states. Controls (4, ``FC``):
    xi, eta, zeta (rad), thrust_n (N); with the actuator lags on they are
    commands, with them off they act directly (clipped to the limits).
    """

    n_state = FS.N
    n_controls = FC.N
    n_out = FO.N
    out_names = FO_NAMES

    def __init__(
        self,
        aero: AeroModel | str | None = None,
        params: Parameters | None = None,
        *,
        surface_lag: bool = True,
        engine_lag: bool = True,
        method: str = DEFAULT_METHOD,
        dt: float = DEFAULT_DT_S,
    ) -> None:
        if aero is None or isinstance(aero, str):
            aero = aero_pkg.load(aero or "seed")
        if not isinstance(aero, AeroModel):
            raise TypeError(f"aero must be an AeroModel or a name, got {type(aero).__name__}")
        super().__init__(aero, params, surface_lag, engine_lag, method, dt)
        self.dints, self.dvals = aero.rate_derivative_kernel
        self._bind_kernels(K.full_rhs_batch, K.full_outputs_batch, K.full_step_batch, K.full_step)

    # ---------------------------------------------------------------- states
    def state(
        self,
        V,
        alpha,
        beta=0.0,
        phi=0.0,
        theta=None,
        psi=0.0,
        p=0.0,
        q=0.0,
        r=0.0,
        altitude=1000.0,
        north=0.0,
        east=0.0,
        xi=0.0,
        eta=0.0,
        zeta=0.0,
        thrust_n=None,
    ) -> np.ndarray:
        """A state (or a broadcast batch) from airspeed, aerodynamic angles and attitude.

        ``theta`` defaults to alpha (level flight path when wings are level);
        actuators start at the given deflections, the engine settled at
        ``thrust_n`` (default idle).
        """
        if theta is None:
            theta = alpha
        if thrust_n is None:
            thrust_n = self.params.thrust_idle_n
        args = np.broadcast_arrays(
            *(
                np.asarray(a, dtype=np.float64)
                for a in (
                    V,
                    alpha,
                    beta,
                    phi,
                    theta,
                    psi,
                    p,
                    q,
                    r,
                    altitude,
                    north,
                    east,
                    xi,
                    eta,
                    zeta,
                    thrust_n,
                )
            )
        )
        V, alpha, beta, phi, theta, psi, p, q, r, alt, north, east, xi, eta, zeta, T = args
        x = np.zeros(V.shape + (FS.N,))
        x[..., FS.NORTH] = north
        x[..., FS.EAST] = east
        x[..., FS.ALT] = alt
        x[..., FS.U] = V * np.cos(alpha) * np.cos(beta)
        x[..., FS.V] = V * np.sin(beta)
        x[..., FS.W] = V * np.sin(alpha) * np.cos(beta)
        x[..., QUAT] = quaternion_from_euler(phi, theta, psi)
        x[..., FS.P] = p
        x[..., FS.Q] = q
        x[..., FS.R] = r
        x[..., FS.XI] = xi
        x[..., FS.ETA] = eta
        x[..., FS.ZETA] = zeta
        x[..., FS.ENG1] = T / self.params.engine_a0
        return x

    def controls(self, xi=0.0, eta=0.0, zeta=0.0, thrust_n=0.0) -> np.ndarray:
        b = np.broadcast_arrays(
            *(np.asarray(a, dtype=np.float64) for a in (xi, eta, zeta, thrust_n))
        )
        return np.stack(b, axis=-1)

    # ---------------------------------------------------------------- physics
    def air_path_rates(self, state: np.ndarray, controls: np.ndarray) -> dict:
        """Time derivatives of V, alpha, beta, gamma, chi, mu, phi, theta, psi, p, q, r.

        Derived exactly (no finite differences) from the rigid-body derivative.
        """
        x = np.asarray(state, dtype=np.float64)
        xd = self.derivatives(x, controls)
        o = self.outputs(x, controls)
        u, v, w = x[..., FS.U], x[..., FS.V], x[..., FS.W]
        ud, vd, wd = xd[..., FS.U], xd[..., FS.V], xd[..., FS.W]
        V = o["V"]
        Vd = (u * ud + v * vd + w * wd) / V
        alpha_d = (u * wd - w * ud) / (u * u + w * w)
        beta_d = (vd * V - v * Vd) / (V * np.sqrt(u * u + w * w))
        R = dcm_from_quaternion(x[..., QUAT])
        omega = x[..., RATES]
        omega_d = xd[..., RATES]
        # earth-frame velocity and acceleration
        vb = x[..., VEL]
        vbd = xd[..., VEL]
        ve = np.einsum("...ij,...j->...i", R, vb)
        ae = np.einsum("...ij,...j->...i", R, vbd + np.cross(omega, vb))
        gamma_d = -(ae[..., 2] * V - ve[..., 2] * Vd) / (V * V * np.cos(o["gamma"]))
        h2 = ve[..., 0] ** 2 + ve[..., 1] ** 2
        chi_d = (ve[..., 0] * ae[..., 1] - ve[..., 1] * ae[..., 0]) / h2
        # mu = atan2(y_a . e_d, z_a . e_d) with y_a, z_a the air-path axes in NED
        a, b = o["alpha"], o["beta"]
        ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
        ya = np.stack([-ca * sb, cb, -sa * sb], axis=-1)
        za = np.stack([-sa, np.zeros_like(a), ca], axis=-1)
        dya = np.stack([sa * sb, np.zeros_like(a), -ca * sb], axis=-1) * alpha_d[..., None] + (
            np.stack([-ca * cb, -sb, -sa * cb], axis=-1) * beta_d[..., None]
        )
        dza = np.stack([-ca, np.zeros_like(a), -sa], axis=-1) * alpha_d[..., None]
        Yd = np.einsum("...j,...j->...", R[..., 2, :], ya)
        Zd = np.einsum("...j,...j->...", R[..., 2, :], za)
        # d/dt (R y) = R (omega x y + dy/dt)
        Ydd = np.einsum("...j,...j->...", R[..., 2, :], np.cross(omega, ya) + dya)
        Zdd = np.einsum("...j,...j->...", R[..., 2, :], np.cross(omega, za) + dza)
        mu_d = (Zd * Ydd - Yd * Zdd) / (Yd * Yd + Zd * Zd)
        phi, theta = o["phi"], o["theta"]
        p, q, r = omega[..., 0], omega[..., 1], omega[..., 2]
        phi_d = p + (q * np.sin(phi) + r * np.cos(phi)) * frames.tan(theta)
        theta_d = q * np.cos(phi) - r * np.sin(phi)
        psi_d = (q * np.sin(phi) + r * np.cos(phi)) / np.cos(theta)
        return {
            "V": Vd,
            "alpha": alpha_d,
            "beta": beta_d,
            "gamma": gamma_d,
            "chi": chi_d,
            "mu": mu_d,
            "phi": phi_d,
            "theta": theta_d,
            "psi": psi_d,
            "p": omega_d[..., 0],
            "q": omega_d[..., 1],
            "r": omega_d[..., 2],
        }


class LongitudinalModel(_Model):
    """Longitudinal GTM of report Section III: eqs. 102-105.

    State (9, :class:`~gtm_gym.dynamics.kernels.LS`): V (m/s), gamma (rad),
    q (rad/s), theta (rad), altitude (m), horizontal distance (m), elevator
    actuator (rad), two engine-lag states. Controls (2, ``LC``): eta (rad),
    thrust_n (N). Default aero: the Section III fit (no pitch-rate terms);
    a 6-DoF :class:`AeroModel` is used in symmetric flight (beta = p = r = 0,
    xi = zeta = 0), which then equals :class:`FullModel` in symmetric flight.
    """

    n_state = LS.N
    n_controls = LC.N
    n_out = LO.N
    out_names = LO_NAMES

    def __init__(
        self,
        aero: AeroModel | LongitudinalAeroModel | str | None = None,
        params: Parameters | None = None,
        *,
        surface_lag: bool = True,
        engine_lag: bool = True,
        method: str = DEFAULT_METHOD,
        dt: float = DEFAULT_DT_S,
    ) -> None:
        if aero is None:
            aero = aero_pkg.load_longitudinal()
        elif isinstance(aero, str):
            aero = aero_pkg.load(aero)
        if isinstance(aero, AeroModel):
            self.six_dof = True
            self.dints, self.dvals = aero.rate_derivative_kernel
        elif isinstance(aero, LongitudinalAeroModel):
            self.six_dof = False
            self.dints, self.dvals = aero.ints, aero.vals  # unused: no rate terms
        else:
            raise TypeError(f"aero must be an aero model or a name, got {type(aero).__name__}")
        super().__init__(aero, params, surface_lag, engine_lag, method, dt)
        self._extra = (self.six_dof,)
        self._bind_kernels(K.long_rhs_batch, K.long_outputs_batch, K.long_step_batch, K.long_step)

    def state(
        self, V, alpha, gamma=0.0, q=0.0, altitude=1000.0, x=0.0, eta=0.0, thrust_n=None
    ) -> np.ndarray:
        """A state (or broadcast batch); theta = alpha + gamma (eq. 105)."""
        if thrust_n is None:
            thrust_n = self.params.thrust_idle_n
        V, alpha, gamma, q, alt, xx, eta, T = np.broadcast_arrays(
            *(
                np.asarray(a, dtype=np.float64)
                for a in (V, alpha, gamma, q, altitude, x, eta, thrust_n)
            )
        )
        s = np.zeros(V.shape + (LS.N,))
        s[..., LS.V] = V
        s[..., LS.GAMMA] = gamma
        s[..., LS.Q] = q
        s[..., LS.THETA] = alpha + gamma
        s[..., LS.ALT] = alt
        s[..., LS.X] = xx
        s[..., LS.ETA] = eta
        s[..., LS.ENG1] = T / self.params.engine_a0
        return s

    def controls(self, eta=0.0, thrust_n=0.0) -> np.ndarray:
        b = np.broadcast_arrays(np.asarray(eta, dtype=float), np.asarray(thrust_n, dtype=float))
        return np.stack(b, axis=-1)
