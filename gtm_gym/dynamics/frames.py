"""Attitude maths in one place: quaternions, ZYX Euler angles, direction-cosine matrices.

Conventions (used by the whole package):

- The attitude quaternion ``q = (q0, q1, q2, q3)`` is scalar first and rotates body axes
  (x forward, y right wing, z down) into north-east-down (NED): ``v_ned = R(q) v_body``.
- Euler angles are the aerospace z-y-x sequence ``(phi, theta, psi)`` (roll, pitch, yaw, rad),
  body -> NED: ``R = Rz(psi) Ry(theta) Rx(phi)``.
- A direction-cosine matrix (DCM) ``R`` is body -> NED; its transpose maps NED into body axes.

Each formula is written once as arithmetic on its inputs, so the same function serves a
compiled kernel (scalars), numpy arrays (elementwise, any shape) and CasADi expressions
(:mod:`gtm_gym.dynamics.symbolic`): the ``*_terms`` functions are compiled with numba for the
kernels and their ``.py_func`` runs on anything with ``+``, ``-`` and ``*``. Only the
trigonometric functions differ per backend (``math`` in kernels and per-aircraft Python,
``numpy`` for arrays, ``casadi`` for expressions), and each caller keeps the one it used
before, so trajectories stay bit for bit.

Examples
--------
>>> import numpy as np
>>> q = quaternion_from_euler(0.3, -0.2, 1.0)
>>> bool(np.allclose(euler_from_quaternion(q), (0.3, -0.2, 1.0), atol=1e-14))
True
>>> bool(np.allclose(dcm_from_quaternion(q), dcm_from_euler(0.3, -0.2, 1.0), atol=1e-15))
True
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, vectorize

__all__ = [
    "arcsin",
    "arctan2",
    "dcm_from_euler",
    "dcm_from_quaternion",
    "dcm_terms",
    "euler_from_quaternion",
    "euler_from_quaternion_scalar",
    "euler_terms",
    "quaternion_from_euler",
    "quaternion_from_euler_scalar",
    "quaternion_multiply",
    "quaternion_terms",
    "tan",
]


# ----------------------------------------------------------------- shared arithmetic
@njit(cache=True, nogil=True, inline="always")
def dcm_terms(q0, q1, q2, q3):
    """The 9 entries (row-major) of the body -> NED matrix of a unit quaternion.

    Written as three rows of three so it reads as the matrix.
    """
    # The hand layout is the 3x3 matrix, one row per line:
    # fmt: off
    return (
        1.0 - 2.0 * (q2 * q2 + q3 * q3), 2.0 * (q1 * q2 - q0 * q3), 2.0 * (q1 * q3 + q0 * q2),
        2.0 * (q1 * q2 + q0 * q3), 1.0 - 2.0 * (q1 * q1 + q3 * q3), 2.0 * (q2 * q3 - q0 * q1),
        2.0 * (q1 * q3 - q0 * q2), 2.0 * (q2 * q3 + q0 * q1), 1.0 - 2.0 * (q1 * q1 + q2 * q2),
    )
    # fmt: on


@njit(cache=True, nogil=True, inline="always")
def euler_terms(q0, q1, q2, q3):
    """Arguments of the Euler angles of a unit quaternion.

    Returns ``(phi_y, phi_x, sin_theta, psi_y, psi_x)`` with ``phi = atan2(phi_y, phi_x)``,
    ``theta = asin(clip(sin_theta, -1, 1))``, ``psi = atan2(psi_y, psi_x)``.
    """
    return (
        2.0 * (q0 * q1 + q2 * q3),
        1.0 - 2.0 * (q1 * q1 + q2 * q2),
        2.0 * (q0 * q2 - q3 * q1),
        2.0 * (q0 * q3 + q1 * q2),
        1.0 - 2.0 * (q2 * q2 + q3 * q3),
    )


@njit(cache=True, nogil=True, inline="always")
def quaternion_terms(cr, sr, cp, sp, cy, sy):
    """Quaternion (q0, q1, q2, q3) of the cosines and sines of the half Euler angles."""
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


# ----------------------------------------------------------------- scalars (compiled)
@njit(cache=True, nogil=True, inline="always")
def euler_from_quaternion_scalar(q0, q1, q2, q3):
    """(phi, theta, psi) in rad of a unit quaternion, with ``math`` (kernels, one aircraft)."""
    fy, fx, st, py, px = euler_terms(q0, q1, q2, q3)
    st = -1.0 if st < -1.0 else (1.0 if st > 1.0 else st)
    return math.atan2(fy, fx), math.asin(st), math.atan2(py, px)


@njit(cache=True, nogil=True, inline="always")
def quaternion_from_euler_scalar(phi, theta, psi):
    """Unit quaternion (q0, q1, q2, q3) of Euler angles (rad), with ``math``."""
    cr, sr = math.cos(0.5 * phi), math.sin(0.5 * phi)
    cp, sp = math.cos(0.5 * theta), math.sin(0.5 * theta)
    cy, sy = math.cos(0.5 * psi), math.sin(0.5 * psi)
    return quaternion_terms(cr, sr, cp, sp, cy, sy)


# ----------------------------------------------------------------- libm's numbers on arrays
# numpy's arctan2, arcsin and tan (also exp, log, ...) run AVX-512 (SVML) loops on CPUs that
# have it and libm's everywhere else; the two differ in the last bit, so a trajectory that
# went through them would depend on the CPU. Array code whose numbers reach a trajectory
# (the trim, the env's reset, the baseline's actions) calls these instead: compiled calls
# of libm, the numbers of ``math`` and of the kernels on every x86-64 CPU
# (``tests/test_frames.py`` checks them against ``math`` bit for bit).
@vectorize(["float64(float64, float64)"], cache=True)
def arctan2(y, x):
    """Elementwise ``math.atan2(y, x)`` (rad)."""
    return math.atan2(y, x)


@vectorize(["float64(float64)"], cache=True)
def arcsin(x):
    """Elementwise ``math.asin(x)`` (rad)."""
    return math.asin(x)


@vectorize(["float64(float64)"], cache=True)
def tan(x):
    """Elementwise ``math.tan(x)``."""
    return math.tan(x)


# ----------------------------------------------------------------- arrays (numpy)
def quaternion_from_euler(phi, theta, psi) -> np.ndarray:
    """Unit quaternions ``(..., 4)`` (scalar first), body -> NED, of ZYX Euler angles (rad)."""
    cr, sr = np.cos(np.multiply(phi, 0.5)), np.sin(np.multiply(phi, 0.5))
    cp, sp = np.cos(np.multiply(theta, 0.5)), np.sin(np.multiply(theta, 0.5))
    cy, sy = np.cos(np.multiply(psi, 0.5)), np.sin(np.multiply(psi, 0.5))
    return np.stack(quaternion_terms.py_func(cr, sr, cp, sp, cy, sy), axis=-1)


def euler_from_quaternion(q) -> np.ndarray:
    """Euler angles ``(..., 3)`` = (phi, theta, psi) in rad of unit quaternions ``(..., 4)``."""
    q = np.asarray(q, dtype=np.float64)
    fy, fx, st, py, px = euler_terms.py_func(q[..., 0], q[..., 1], q[..., 2], q[..., 3])
    return np.stack([arctan2(fy, fx), arcsin(np.clip(st, -1.0, 1.0)), arctan2(py, px)], axis=-1)


def dcm_from_quaternion(q) -> np.ndarray:
    """Body -> NED matrices ``(..., 3, 3)`` of unit quaternions ``(..., 4)``."""
    q = np.asarray(q, dtype=np.float64)
    r = np.stack(dcm_terms.py_func(q[..., 0], q[..., 1], q[..., 2], q[..., 3]), axis=-1)
    return r.reshape(q.shape[:-1] + (3, 3))


def dcm_from_euler(phi, theta, psi) -> np.ndarray:
    """Body -> NED matrices ``(..., 3, 3)`` of ZYX Euler angles (rad): Rz(psi) Ry(theta) Rx(phi)."""
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    cf, sf, ct, st, cp, sp = np.broadcast_arrays(cf, sf, ct, st, cp, sp)
    r = np.empty(cf.shape + (3, 3))
    r[..., 0, 0] = ct * cp
    r[..., 0, 1] = sf * st * cp - cf * sp
    r[..., 0, 2] = cf * st * cp + sf * sp
    r[..., 1, 0] = ct * sp
    r[..., 1, 1] = sf * st * sp + cf * cp
    r[..., 1, 2] = cf * st * sp - sf * cp
    r[..., 2, 0] = -st
    r[..., 2, 1] = sf * ct
    r[..., 2, 2] = cf * ct
    return r


def quaternion_multiply(a, b) -> np.ndarray:
    """Hamilton products ``a * b`` ``(..., 4)`` of scalar-first quaternions (rotation b, then a)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    a0, a1, a2, a3 = (a[..., i] for i in range(4))
    b0, b1, b2, b3 = (b[..., i] for i in range(4))
    return np.stack(
        [
            a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
            a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
            a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
            a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
        ],
        axis=-1,
    )
