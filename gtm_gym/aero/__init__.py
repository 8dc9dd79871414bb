"""Aerodynamic coefficient data and its evaluation (no dynamics, no Gymnasium).

>>> from gtm_gym import aero
>>> model = aero.load()            # the report's 6-DoF model, errata applied
>>> model.coefficients(0.1).shape  # (C_X, C_Y, C_Z, C_l, C_m, C_n)
(6,)
"""

from gtm_gym.aero.model import (
    AeroModel,
    Envelope,
    LongitudinalAeroModel,
    available,
    data_dir,
    load,
    load_longitudinal,
)
from gtm_gym.aero.table import CoefficientTable, TableFormatError

__all__ = [
    "AeroModel",
    "CoefficientTable",
    "Envelope",
    "LongitudinalAeroModel",
    "TableFormatError",
    "available",
    "data_dir",
    "from_gtmpw",
    "load",
    "load_longitudinal",
]


def from_gtmpw(path, name: str = "gtmpw", blend_width_rad: float = 0.0) -> AeroModel:
    """A model with exactly the polynomials of a GTMpw checkout's coefficient listings."""
    from gtm_gym.aero.gtmpw import parse_gtmpw

    return AeroModel(parse_gtmpw(path), name=name, blend_width_rad=blend_width_rad)
