"""GTM flight dynamics: parameters, equations of motion, actuators, integration, trim.

Physics only: nothing here imports Gymnasium.
"""

from gtm_gym.dynamics import frames
from gtm_gym.dynamics.frames import quaternion_from_euler
from gtm_gym.dynamics.kernels import FC, FO, FS, LC, LO, LS
from gtm_gym.dynamics.models import (
    DEFAULT_DT_S,
    DEFAULT_METHOD,
    FullModel,
    LongitudinalModel,
    NonFiniteStateError,
)
from gtm_gym.dynamics.parameters import Parameters
from gtm_gym.dynamics.trim import (
    TrimError,
    TrimResult,
    eigenvalues,
    equilibria,
    linearize,
    stall_speed,
    trim_level,
)

__all__ = [
    "DEFAULT_DT_S",
    "DEFAULT_METHOD",
    "FC",
    "FO",
    "FS",
    "LC",
    "LO",
    "LS",
    "FullModel",
    "LongitudinalModel",
    "NonFiniteStateError",
    "Parameters",
    "TrimError",
    "TrimResult",
    "eigenvalues",
    "frames",
    "equilibria",
    "linearize",
    "quaternion_from_euler",
    "stall_speed",
    "trim_level",
]
