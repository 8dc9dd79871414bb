"""Parameters: the numbers of MODEL_NOTES.md §4-5 and the report's nomenclature, and validation."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from gtm_gym.dynamics import Parameters
from gtm_gym.dynamics.parameters import P

# MODEL_NOTES §4: inertias in kg m^2, printed to 5-6 significant digits
INERTIAS = dict(I_x=1.65545, I_y=6.31133, I_z=7.57495, I_zx=0.371494)

# report nomenclature (Section "NOMENCLATURE") and MODEL_NOTES §4 exact values
REPORT = dict(b=2.088, c_A=0.280, S=0.550, m=26.190, rho=1.200, g=9.810, l_t=0.100)
REPORT_CG = dict(x_cg=(-1.450, 0.0, -0.300), x_cg_ref=(-1.460, 0.0, -0.290))
EXACT = dict(
    b=2.087514, c_A=0.278983, S=0.548295, m=26.194954, rho=1.196584, g=9.80665, l_t=0.101681
)
EXACT_CG = dict(x_cg=(-1.447030, 0.0, -0.297515), x_cg_ref=(-1.455428, 0.0, -0.286542))


@pytest.mark.parametrize("factory", [Parameters.seed, Parameters.gtm_design])
def test_inertias_are_model_notes_values(factory):
    par = factory()
    for name, value in INERTIAS.items():
        # the notes print 6 significant digits: rounding is at most 5e-6 kg m^2
        assert abs(getattr(par, name) - value) < 1e-5, name
    assert par.I_xy == 0.0 and par.I_yz == 0.0  # symmetric aircraft (report eqs. 85-90)


def test_inertias_from_slug_ft2():
    """The notes' values are 1.221, 4.655, 5.587, 0.274 slug ft^2 (slug = 14.59390 kg)."""
    k = 14.59390 * 0.3048**2
    par = Parameters.seed()
    for name, slug_ft2 in dict(I_x=1.221, I_y=4.655, I_z=5.587, I_zx=0.274).items():
        assert math.isclose(getattr(par, name), slug_ft2 * k, rel_tol=1e-12), name


def test_seed_is_report_nomenclature():
    par = Parameters.seed()
    for name, value in REPORT.items():
        assert getattr(par, name) == value, name  # typed in as printed: exact
    for name, value in REPORT_CG.items():
        assert getattr(par, name) == value, name


def test_gtm_design_is_model_notes_table():
    par = Parameters.gtm_design()
    for name, value in EXACT.items():
        assert getattr(par, name) == value, name
    for name, value in EXACT_CG.items():
        assert getattr(par, name) == value, name
    # within the report's rounding of each value (half a unit of its last printed digit)
    for name, value in REPORT.items():
        assert abs(getattr(par, name) - value) <= 0.0055, name


def test_limits_and_actuators_are_model_notes_section5():
    for par in (Parameters.seed(), Parameters.gtm_design()):
        deg = {
            k: math.degrees(getattr(par, k))
            for k in (
                "xi_min_rad",
                "xi_max_rad",
                "eta_min_rad",
                "eta_max_rad",
                "zeta_min_rad",
                "zeta_max_rad",
                "servo_rate_max_rad_s",
            )
        }
        assert deg == pytest.approx(
            dict(
                xi_min_rad=-20,
                xi_max_rad=20,
                eta_min_rad=-30,
                eta_max_rad=20,
                zeta_min_rad=-30,
                zeta_max_rad=30,
                servo_rate_max_rad_s=300,
            ),
            abs=1e-12,
        )
        assert par.servo_omega_rad_s == pytest.approx(2 * math.pi * 5.0, rel=1e-15)
        assert (par.thrust_idle_n, par.thrust_max_n) == (7.8, 136.3)
        assert (par.engine_a1, par.engine_a0, par.engine_b1, par.engine_b0) == (
            1.336,
            0.7314,
            -0.1474,
            0.7314,
        )


def test_as_array_layout():
    par = Parameters.gtm_design().replace(I_xy=0.2, I_yz=-0.1)
    a = par.as_array()
    assert a.shape == (P.N,)
    assert (a[P.M], a[P.G], a[P.RHO], a[P.S], a[P.B], a[P.C], a[P.LT]) == (
        par.m,
        par.g,
        par.rho,
        par.S,
        par.b,
        par.c_A,
        par.l_t,
    )
    J = a[P.J : P.J + 9].reshape(3, 3)
    assert np.array_equal(J, par.inertia_tensor)
    assert np.array_equal(J, J.T)
    assert J[0, 2] == -par.I_zx and J[0, 1] == -par.I_xy and J[1, 2] == -par.I_yz
    # an inverse to rounding: condition number of J ~ 5, so 1e-14 is generous
    assert np.allclose(a[P.JINV : P.JINV + 9].reshape(3, 3) @ J, np.eye(3), rtol=0, atol=1e-14)
    assert np.array_equal(a[P.DCG : P.DCG + 3], np.subtract(par.x_cg, par.x_cg_ref))


@pytest.mark.parametrize(
    "changes,field",
    [
        (dict(m=0.0), "Parameters.m"),
        (dict(m=-26.19), "Parameters.m"),
        (dict(m=math.nan), "Parameters.m"),
        (dict(I_y=0.0), "Parameters.I_y"),
        (dict(S=-0.55), "Parameters.S"),
        (dict(rho=math.inf), "Parameters.rho"),
        # I_x I_z < I_zx^2 (or I_x I_y < I_xy^2): not positive definite
        (dict(I_zx=10.0), r"inertia tensor \(.*I_zx.*\) must be positive definite"),
        (dict(I_xy=5.0), r"inertia tensor \(.*I_xy.*\) must be positive definite"),
        (dict(I_yz=math.nan), "Parameters.I_yz"),
        (dict(x_cg=(-1.45, 0.0)), "Parameters.x_cg"),
        (dict(eta_min_rad=0.5), "Parameters.eta_min_rad"),
        (dict(xi_max_rad=-0.5), "Parameters.xi_min_rad"),
        (dict(zeta_min_rad=0.6, zeta_max_rad=0.5), "Parameters.zeta_min_rad"),
        (dict(thrust_idle_n=200.0), "Parameters.thrust_idle_n"),
        (dict(thrust_idle_n=-1.0), "Parameters.thrust_idle_n"),
        (dict(servo_omega_rad_s=0.0), "Parameters.servo_omega_rad_s"),
        (dict(engine_b0=1.0), "Parameters.engine_b0"),
    ],
)
def test_invalid_values_are_refused_naming_the_field(changes, field):
    pattern = field if "inertia" in field else field.replace(".", r"\.")
    with pytest.raises(ValueError, match=pattern):
        Parameters.seed().replace(**changes)


def test_valid_edge_values_are_accepted():
    par = Parameters.seed().replace(thrust_idle_n=0.0, I_xy=0.3, I_yz=-0.5)
    assert np.linalg.eigvalsh(par.inertia_tensor).min() > 0
    assert Parameters.seed().replace() == Parameters.seed()
    with pytest.raises(dataclasses.FrozenInstanceError):
        par.m = 1.0  # type: ignore[misc]
