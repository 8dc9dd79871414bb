"""One key scheme for start states: the quantity's name with its unit, as in ``info["flight"]``.

``reset(options={"state": {...}})``, :class:`~gtm_gym.envs.scenarios.InitialCondition` and the
reset's ``info["initial_condition"]`` use the names of :data:`START_STATE_KEYS` (SI units:
``V_mps``, ``alpha_rad``, ``q_rad_s``, ``altitude_m``, ...; ``throttle`` is the lever position
in [0, 1]), the same names ``info["flight"]`` reports. Scenario files draw in the same scheme
with degrees (``alpha_deg``, ``q_dps``). A start state may give each quantity in any one of
its units (``alpha_deg`` for ``alpha_rad``, ``q_dps`` for ``q_rad_s``); the short names of
earlier versions (``V``, ``alpha``, ``q``, ``altitude``, in SI units) stay as aliases.

>>> canonical_state({"V_mps": 40.0, "alpha_deg": 10.0, "q": 0.1})
{'V_mps': 40.0, 'alpha_rad': 0.17453292519943295, 'q_rad_s': 0.1}
>>> canonical_state({"alpha_rad": 0.1, "alpha_deg": 5.0})
Traceback (most recent call last):
...
ValueError: options['state']: alpha is given twice (alpha_deg, alpha_rad); give one of its keys
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from gtm_gym.envs.config import is_number

#: The start-state quantities, in the order of :class:`InitialCondition`'s fields, with the
#: SI unit suffix of each (the keys of ``info["initial_condition"]``).
START_STATE_KEYS = (
    "V_mps",
    "alpha_rad",
    "beta_rad",
    "phi_rad",
    "theta_rad",
    "psi_rad",
    "p_rad_s",
    "q_rad_s",
    "r_rad_s",
    "altitude_m",
    "xi_rad",
    "eta_rad",
    "zeta_rad",
    "throttle",
)

# unit suffix -> (factor to the SI suffix, the SI suffix); every quantity's SI suffix is in
# START_STATE_KEYS, and the other units of that dimension convert to it
_DEG = math.pi / 180.0
_UNITS = {
    "_rad": (1.0, "_rad"),
    "_deg": (_DEG, "_rad"),
    "_rad_s": (1.0, "_rad_s"),
    "_dps": (_DEG, "_rad_s"),
    "_mps": (1.0, "_mps"),
    "_m": (1.0, "_m"),
}


def _split(key: str) -> tuple[str, str]:
    """(quantity, SI suffix) of a canonical key: ``"q_rad_s"`` -> ``("q", "_rad_s")``."""
    for suffix in ("_rad_s", "_rad", "_mps", "_m"):
        if key.endswith(suffix):
            return key[: -len(suffix)], suffix
    return key, ""


_QUANTITY_SI = dict(_split(k) for k in START_STATE_KEYS)  # "alpha" -> "_rad", "throttle" -> ""


def _accepted() -> dict[str, tuple[str, float]]:
    """Every accepted key -> (canonical key, factor to SI)."""
    out: dict[str, tuple[str, float]] = {}
    for quantity, si in _QUANTITY_SI.items():
        canonical = quantity + si
        out[canonical] = (canonical, 1.0)
        out[quantity] = (canonical, 1.0)  # the short alias of earlier versions (SI units)
        for suffix, (factor, to) in _UNITS.items():
            if to == si and suffix != si:
                out[quantity + suffix] = (canonical, factor)
    return out


#: Every key a start state accepts -> (its canonical key, the factor to SI units).
ACCEPTED_STATE_KEYS: dict[str, tuple[str, float]] = _accepted()
#: The short names of earlier versions -> their canonical key (``"V"`` -> ``"V_mps"``).
SHORT_STATE_KEYS: dict[str, str] = {
    quantity: quantity + si for quantity, si in _QUANTITY_SI.items() if si
}


def canonical_state(state: Mapping, where: str = "options['state']") -> dict[str, float]:
    """``state`` with canonical keys and SI values, in the order given; ``ValueError`` naming
    an unknown key (with the accepted ones), a value that is not a finite number (bools are
    refused) or a quantity given under two keys. Ranges are the caller's to check."""
    if not isinstance(state, Mapping):
        raise ValueError(f"{where} must be a dict of {START_STATE_KEYS} (or their aliases)")
    unknown = [k for k in state if k not in ACCEPTED_STATE_KEYS]
    if unknown:
        raise ValueError(
            f"{where}: unknown keys {sorted(map(str, unknown))}; allowed {START_STATE_KEYS} "
            "(angles also in _deg, rates in _dps; the short names V, alpha, ... in SI units)"
        )
    out: dict[str, float] = {}
    given: dict[str, list[str]] = {}
    for key, value in state.items():
        if not is_number(value) or not math.isfinite(float(value)):
            raise ValueError(f"{where}[{key!r}] must be a finite number, got {value!r}")
        canonical, factor = ACCEPTED_STATE_KEYS[key]
        given.setdefault(canonical, []).append(key)
        out[canonical] = float(value) * factor
    twice = {c: ks for c, ks in given.items() if len(ks) > 1}
    if twice:
        c, ks = next(iter(twice.items()))
        raise ValueError(
            f"{where}: {_split(c)[0]} is given twice ({', '.join(sorted(ks))}); "
            "give one of its keys"
        )
    return out
