"""gtm_gym.dynamics.frames: the one home of the attitude maths, against independent references.

References here are built from elemental rotations (a matrix or quaternion per axis,
composed z-y-x), not from the closed forms in the module. Tolerances: 1e-14 is a few ulps
of values of order one after a dozen operations; the compiled scalar paths (the kernels'
view of the same formulas) must agree with the numpy paths to that level.
"""

from __future__ import annotations

import numpy as np
import pytest

from gtm_gym.dynamics import FullModel, frames

TOL = 1e-14


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _axis_quat(axis, a):
    q = np.zeros(4)
    q[0] = np.cos(a / 2)
    q[1 + axis] = np.sin(a / 2)
    return q


@pytest.fixture(scope="module")
def angles():
    rng = np.random.default_rng(11)
    n = 200
    return (
        rng.uniform(-np.pi, np.pi, n),
        rng.uniform(-np.pi / 2 + 1e-3, np.pi / 2 - 1e-3, n),
        rng.uniform(-np.pi, np.pi, n),
    )


def test_dcm_from_euler_is_rz_ry_rx(angles):
    phi, theta, psi = angles
    r = frames.dcm_from_euler(phi, theta, psi)
    ref = np.stack([_rz(c) @ _ry(b) @ _rx(a) for a, b, c in zip(phi, theta, psi, strict=True)])
    np.testing.assert_allclose(r, ref, rtol=0, atol=TOL)


def test_quaternion_from_euler_composes_axis_rotations(angles):
    phi, theta, psi = angles
    q = frames.quaternion_from_euler(phi, theta, psi)
    ref = np.stack(
        [
            frames.quaternion_multiply(
                _axis_quat(2, c), frames.quaternion_multiply(_axis_quat(1, b), _axis_quat(0, a))
            )
            for a, b, c in zip(phi, theta, psi, strict=True)
        ]
    )
    np.testing.assert_allclose(q, ref, rtol=0, atol=TOL)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, rtol=0, atol=TOL)


def test_dcm_of_quaternion_equals_dcm_of_euler(angles):
    q = frames.quaternion_from_euler(*angles)
    np.testing.assert_allclose(
        frames.dcm_from_quaternion(q), frames.dcm_from_euler(*angles), rtol=0, atol=TOL
    )


def test_euler_round_trip(angles):
    q = frames.quaternion_from_euler(*angles)
    # theta within 1e-3 rad of +-90 deg: phi and psi are conditioned as 1/cos(theta) ~ 1e3
    np.testing.assert_allclose(frames.euler_from_quaternion(q), np.stack(angles, -1), atol=1e-11)
    # away from the singularity the round trip is at rounding level
    ok = np.abs(angles[1]) < 1.2
    np.testing.assert_allclose(
        frames.euler_from_quaternion(q)[ok], np.stack(angles, -1)[ok], rtol=0, atol=TOL
    )


def test_euler_at_vertical_pitch_is_finite():
    """sin(theta) rounds above 1 at theta = 90 deg for some phi/psi: clipped, not NaN."""
    q = frames.quaternion_from_euler(0.3, np.pi / 2, -0.4)
    e = frames.euler_from_quaternion(q)
    assert np.all(np.isfinite(e))
    assert abs(e[1] - np.pi / 2) < 1e-7  # asin near 1 loses half the digits


def test_quaternion_product_is_matrix_product(angles):
    q = frames.quaternion_from_euler(*angles)
    a, b = q[:100], q[100:]
    np.testing.assert_allclose(
        frames.dcm_from_quaternion(frames.quaternion_multiply(a, b)),
        frames.dcm_from_quaternion(a) @ frames.dcm_from_quaternion(b),
        rtol=0,
        atol=TOL,
    )


def test_compiled_scalar_paths_equal_the_array_paths(angles):
    """The kernels' scalar functions (numba) give the numpy functions' values."""
    phi, theta, psi = angles
    q = frames.quaternion_from_euler(phi, theta, psi)
    e = frames.euler_from_quaternion(q)
    r = frames.dcm_from_quaternion(q).reshape(-1, 9)
    for i in range(len(phi)):
        qs = frames.quaternion_from_euler_scalar(phi[i], theta[i], psi[i])
        np.testing.assert_allclose(qs, q[i], rtol=0, atol=TOL)
        np.testing.assert_allclose(frames.euler_from_quaternion_scalar(*q[i]), e[i], 0, TOL)
        np.testing.assert_allclose(frames.dcm_terms(*q[i]), r[i], rtol=0, atol=TOL)


def test_model_outputs_use_the_same_attitude(angles):
    """FullModel.outputs (the compiled full_outputs kernel) reports the frames' Euler angles."""
    phi, theta, psi = (a[:20] for a in angles)
    m = FullModel()
    x = m.state(V=40.0, alpha=0.05, phi=phi, theta=theta, psi=psi, altitude=1000.0)
    u = np.zeros((len(phi), 4))
    o = m.outputs(x, u)
    ref = frames.euler_from_quaternion(x[:, 6:10])
    np.testing.assert_allclose(np.stack([o["phi"], o["theta"], o["psi"]], -1), ref, 0, TOL)


def test_array_trigonometry_is_libms_bit_for_bit():
    """frames.arctan2 / arcsin / tan give math's (libm's) numbers, whatever SIMD loops numpy
    would take on this CPU (its AVX-512 ones differ in the last bit), so trajectories that
    go through the trim and the baseline do not depend on the CPU; scalars and broadcasting
    work as with numpy."""
    import math

    rng = np.random.default_rng(3)
    y, x = rng.uniform(-4.0, 4.0, (2, 20000))
    s = rng.uniform(-1.0, 1.0, 20000)
    cases = (
        (frames.arctan2(y, x), [math.atan2(a, b) for a, b in zip(y, x, strict=True)]),
        (frames.arcsin(s), [math.asin(v) for v in s]),
        (frames.tan(x), [math.tan(v) for v in x]),
    )
    for got, want in cases:
        assert got.dtype == np.float64
        assert got.tobytes() == np.array(want).tobytes()
    assert float(frames.arctan2(1.0, -1.0)) == math.atan2(1.0, -1.0)
    assert frames.arctan2(y[:3, None], x[None, :4]).shape == (3, 4)
