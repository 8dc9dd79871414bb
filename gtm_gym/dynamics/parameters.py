"""Aircraft parameters: a frozen dataclass in SI units, and its flat array for compiled code."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from enum import IntEnum

import numpy as np

_FT = 0.3048
_SLUG_FT2 = 14.59390 * _FT**2  # kg m^2 per slug ft^2


@dataclass(frozen=True)
class Parameters:
    """GTM T2 parameters (SI units, radians).

    Geometry and mass follow the report's nomenclature (``seed``) or the exact
    NASA GTM_DesignSim values (``gtm_design``), MODEL_NOTES §4. Positions are
    3-vectors (x, y, z) in the body axes of the report. Inertias in kg m^2;
    the tensor is [[I_x, -I_xy, -I_zx], [-I_xy, I_y, -I_yz], [-I_zx, -I_yz, I_z]].
    Control limits and actuator constants are MODEL_NOTES §5.
    """

    b: float = 2.088
    c_A: float = 0.280
    S: float = 0.550
    m: float = 26.190
    rho: float = 1.200
    g: float = 9.810
    I_x: float = 1.221 * _SLUG_FT2
    I_y: float = 4.655 * _SLUG_FT2
    I_z: float = 5.587 * _SLUG_FT2
    I_zx: float = 0.274 * _SLUG_FT2
    I_xy: float = 0.0
    I_yz: float = 0.0
    x_cg: tuple[float, float, float] = (-1.450, 0.0, -0.300)
    x_cg_ref: tuple[float, float, float] = (-1.460, 0.0, -0.290)
    l_t: float = 0.100
    # control limits (rad, N); a negative deflection gives a positive moment
    xi_min_rad: float = math.radians(-20.0)
    xi_max_rad: float = math.radians(20.0)
    eta_min_rad: float = math.radians(-30.0)
    eta_max_rad: float = math.radians(20.0)
    zeta_min_rad: float = math.radians(-30.0)
    zeta_max_rad: float = math.radians(30.0)
    thrust_idle_n: float = 7.8
    thrust_max_n: float = 136.3
    # actuators: first-order surface servos, rate-limited; engine lag
    # G(s) = (b1 s + b0) / (s^2 + a1 s + a0)
    servo_omega_rad_s: float = 2.0 * math.pi * 5.0
    servo_rate_max_rad_s: float = math.radians(300.0)
    engine_a1: float = 1.336
    engine_a0: float = 0.7314
    engine_b1: float = -0.1474
    engine_b0: float = 0.7314
    # where the coefficient data are valid (MODEL_NOTES §6) are in the aero model

    def __post_init__(self) -> None:
        for name in ("b", "c_A", "S", "m", "rho", "g", "I_x", "I_y", "I_z"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"Parameters.{name} must be finite and > 0, got {v}")
        for name in ("I_zx", "I_xy", "I_yz", "l_t"):
            v = getattr(self, name)
            if not math.isfinite(v):
                raise ValueError(f"Parameters.{name} must be finite, got {v}")
        for name in ("x_cg", "x_cg_ref"):
            v = getattr(self, name)
            if len(v) != 3 or not all(math.isfinite(c) for c in v):
                raise ValueError(f"Parameters.{name} must be 3 finite numbers (x, y, z), got {v}")
        eig = np.linalg.eigvalsh(self.inertia_tensor)
        if eig.min() <= 0.0:
            raise ValueError(
                "Parameters inertia tensor (I_x, I_y, I_z, I_zx, I_xy, I_yz) must be positive "
                f"definite; its eigenvalues are {eig}"
            )
        for lo, hi in (
            ("xi_min_rad", "xi_max_rad"),
            ("eta_min_rad", "eta_max_rad"),
            ("zeta_min_rad", "zeta_max_rad"),
            ("thrust_idle_n", "thrust_max_n"),
        ):
            a, b = getattr(self, lo), getattr(self, hi)
            if not (math.isfinite(a) and math.isfinite(b) and a < b):
                raise ValueError(f"Parameters.{lo} ({a}) must be < Parameters.{hi} ({b})")
        if self.thrust_idle_n < 0.0:
            raise ValueError(f"Parameters.thrust_idle_n must be >= 0, got {self.thrust_idle_n}")
        for name in ("servo_omega_rad_s", "servo_rate_max_rad_s", "engine_a1", "engine_a0"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"Parameters.{name} must be finite and > 0, got {v}")
        if not math.isclose(self.engine_b0, self.engine_a0, rel_tol=1e-12):
            raise ValueError("Parameters.engine_b0 must equal engine_a0 (unit DC gain)")

    @classmethod
    def seed(cls) -> Parameters:
        """The report's nomenclature values plus the inertias of MODEL_NOTES §4."""
        return cls()

    @classmethod
    def gtm_design(cls) -> Parameters:
        """The exact GTM_DesignSim T2 values (MODEL_NOTES §4)."""
        return cls(
            b=2.087514,
            c_A=0.278983,
            S=0.548295,
            m=26.194954,
            rho=1.196584,
            g=9.80665,
            l_t=0.101681,
            x_cg=(-1.447030, 0.0, -0.297515),
            x_cg_ref=(-1.455428, 0.0, -0.286542),
        )

    def replace(self, **changes) -> Parameters:
        return replace(self, **changes)

    def as_dict(self) -> dict:
        return asdict(self)

    @property
    def inertia_tensor(self) -> np.ndarray:
        return np.array(
            [
                [self.I_x, -self.I_xy, -self.I_zx],
                [-self.I_xy, self.I_y, -self.I_yz],
                [-self.I_zx, -self.I_yz, self.I_z],
            ]
        )

    @classmethod
    def named(cls, name: str) -> Parameters:
        """A preset by name: ``"seed"`` (the report's values) or ``"gtm_design"``."""
        presets = {"seed": cls.seed, "gtm_design": cls.gtm_design}
        if name not in presets:
            raise ValueError(f"params must be one of {', '.join(presets)}, got {name!r}")
        return presets[name]()

    def stall_speed(self, cl_max: float) -> float:
        """1-g stall speed (m/s) for a maximum lift coefficient."""
        return math.sqrt(2.0 * self.m * self.g / (self.rho * self.S * cl_max))

    def as_array(self) -> np.ndarray:
        """The flat float64 array the compiled kernels read (indices in :class:`P`)."""
        a = np.zeros(P.N)
        a[P.M] = self.m
        a[P.G] = self.g
        a[P.RHO] = self.rho
        a[P.S] = self.S
        a[P.B] = self.b
        a[P.C] = self.c_A
        J = self.inertia_tensor
        a[P.J : P.J + 9] = J.ravel()
        a[P.JINV : P.JINV + 9] = np.linalg.inv(J).ravel()
        a[P.DCG : P.DCG + 3] = np.subtract(self.x_cg, self.x_cg_ref)
        a[P.LT] = self.l_t
        a[P.XI_MIN], a[P.XI_MAX] = self.xi_min_rad, self.xi_max_rad
        a[P.ETA_MIN], a[P.ETA_MAX] = self.eta_min_rad, self.eta_max_rad
        a[P.ZETA_MIN], a[P.ZETA_MAX] = self.zeta_min_rad, self.zeta_max_rad
        a[P.T_IDLE], a[P.T_MAX] = self.thrust_idle_n, self.thrust_max_n
        a[P.SERVO_W] = self.servo_omega_rad_s
        a[P.SERVO_RATE] = self.servo_rate_max_rad_s
        a[P.ENG_A1], a[P.ENG_A0] = self.engine_a1, self.engine_a0
        a[P.ENG_B1], a[P.ENG_B0] = self.engine_b1, self.engine_b0
        return a


class P(IntEnum):
    """Indices into :meth:`Parameters.as_array`."""

    M, G, RHO, S, B, C = 0, 1, 2, 3, 4, 5
    J = 6  # 9 entries, row-major inertia tensor
    JINV = 15  # 9 entries, its inverse
    DCG = 24  # 3 entries, x_cg - x_cg_ref
    LT = 27
    XI_MIN, XI_MAX, ETA_MIN, ETA_MAX, ZETA_MIN, ZETA_MAX = 28, 29, 30, 31, 32, 33
    T_IDLE, T_MAX = 34, 35
    SERVO_W, SERVO_RATE = 36, 37
    ENG_A1, ENG_A0, ENG_B1, ENG_B0 = 38, 39, 40, 41
    N = 42


__all__ = ["P", "Parameters"]
