"""Aerodynamic models: a coefficient table, its packed kernel form, and its envelope."""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from functools import cached_property
from importlib import resources
from pathlib import Path

import numpy as np

from gtm_gym.aero import kernel
from gtm_gym.aero.table import (
    FULL_OUTPUTS,
    FULL_VARIABLES,
    LONGITUDINAL_OUTPUTS,
    LONGITUDINAL_VARIABLES,
    CoefficientTable,
    read_csv,
)

RATE_VARIABLES = ("phat", "qhat", "rhat")
# (rate, coefficient) pairs of AeroModel.rate_derivative_kernel, in output order
RATE_JACOBIAN_LAYOUT = (
    ("qhat", "X"),
    ("qhat", "Z"),
    ("qhat", "m"),
    ("phat", "Y"),
    ("phat", "l"),
    ("phat", "n"),
    ("rhat", "Y"),
    ("rhat", "l"),
    ("rhat", "n"),
)
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")


@dataclass(frozen=True)
class Envelope:
    """Ranges covered by the wind-tunnel data behind the fit (MODEL_NOTES §6).

    Outside them the polynomials extrapolate; the cubic rate terms grow very fast.
    """

    alpha_min_rad: float = math.radians(-5.0)
    alpha_max_rad: float = math.radians(85.0)
    beta_max_rad: float = math.radians(45.0)
    phat_max: float = 0.107
    qhat_max: float = 0.0075
    rhat_max: float = 0.112

    def violation(
        self,
        alpha: float,
        beta: float = 0.0,
        phat: float = 0.0,
        qhat: float = 0.0,
        rhat: float = 0.0,
    ) -> str | None:
        """Name of the first quantity outside the envelope, or None if inside."""
        if not self.alpha_min_rad <= alpha <= self.alpha_max_rad:
            return "alpha"
        if not abs(beta) <= self.beta_max_rad:
            return "beta"
        if not abs(phat) <= self.phat_max:
            return "phat"
        if not abs(qhat) <= self.qhat_max:
            return "qhat"
        if not abs(rhat) <= self.rhat_max:
            return "rhat"
        return None

    def as_array(self) -> np.ndarray:
        """(alpha_min, alpha_max, beta_max, phat_max, qhat_max, rhat_max) for compiled code."""
        return np.array(
            [
                self.alpha_min_rad,
                self.alpha_max_rad,
                self.beta_max_rad,
                self.phat_max,
                self.qhat_max,
                self.rhat_max,
            ]
        )


def _check_blend(blend_width_rad: float) -> float:
    w = float(blend_width_rad)
    if not (math.isfinite(w) and 0.0 <= w <= math.radians(10.0)):
        raise ValueError(f"blend_width_rad must be in [0, {math.radians(10.0):.4f}] rad, got {w}")
    return w


class _PiecewiseModel:
    """Shared machinery: a table, its packed form, piece selection and broadcasting."""

    variables: tuple[str, ...]

    def __init__(
        self,
        table: CoefficientTable,
        name: str = "custom",
        blend_width_rad: float = 0.0,
        envelope: Envelope | None = None,
        params_name: str = "seed",
    ) -> None:
        if table.variables != self.variables:
            raise ValueError(f"table variables {table.variables} != {self.variables}")
        self.table = table
        self.name = name
        self.blend_width_rad = _check_blend(blend_width_rad)
        self.envelope = envelope if envelope is not None else Envelope()
        # the parameter set (gtm_gym.dynamics.Parameters preset) the fit is meant for
        self.params_name = params_name
        self.ints, self.vals = kernel.pack(table)
        self._n_out = kernel.n_outputs(self.ints)
        self._alpha0 = table.alpha0_rad

    @property
    def alpha0(self) -> float:
        """Boundary angle of attack (rad): the pre-stall piece applies for alpha <= alpha0."""
        return self.table.alpha0_rad

    def with_blend(self, blend_width_rad: float):
        """The same model with a smooth (C1) blend of the pieces over this width around alpha0."""
        return type(self)(
            self.table, self.name, blend_width_rad, self.envelope, params_name=self.params_name
        )

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(name={self.name!r}, terms={self.table.n_terms}, "
            f"alpha0={math.degrees(self.alpha0):.3f} deg, blend_width_rad={self.blend_width_rad})"
        )

    def _evaluate(self, piece: int, args: tuple) -> np.ndarray:
        arrays = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in args))
        shape = arrays[0].shape
        xs = np.stack([a.ravel() for a in arrays], axis=-1)
        out = np.empty((xs.shape[0], self._n_out))
        kernel.eval_batch(self.ints, self.vals, xs, piece, self.alpha0, self.blend_width_rad, out)
        return out.reshape(shape + (out.shape[1],))


class AeroModel(_PiecewiseModel):
    """The 6-DoF piecewise polynomial model (report eqs. 1-76).

    ``coefficients(...)`` returns (..., 6) = (C_X, C_Y, C_Z, C_l, C_m, C_n) in
    body axes. Inputs: alpha, beta, xi (aileron), eta (elevator), zeta (rudder)
    in rad; phat, qhat, rhat the normalised rates of eq. 91. Inputs broadcast
    like numpy; scalars give a (6,) array.
    """

    variables = FULL_VARIABLES

    def coefficients(
        self, alpha, beta=0.0, xi=0.0, eta=0.0, zeta=0.0, phat=0.0, qhat=0.0, rhat=0.0
    ) -> np.ndarray:
        """Piecewise coefficients: pre-stall for alpha <= alpha0 (or blended)."""
        if (
            type(alpha) is float
            and type(beta) is float
            and type(xi) is float
            and type(eta) is float
            and type(zeta) is float
            and type(phat) is float
            and type(qhat) is float
            and type(rhat) is float
        ):  # one state of Python floats: skip numpy broadcasting (about 2 us)
            out = np.empty(6)
            kernel.eval_scalars(
                self.ints,
                self.vals,
                -1,
                self._alpha0,
                self.blend_width_rad,
                out,
                alpha,
                beta,
                xi,
                eta,
                zeta,
                phat,
                qhat,
                rhat,
            )
            return out
        return self._evaluate(-1, (alpha, beta, xi, eta, zeta, phat, qhat, rhat))

    def coefficients_pre(
        self, alpha, beta=0.0, xi=0.0, eta=0.0, zeta=0.0, phat=0.0, qhat=0.0, rhat=0.0
    ) -> np.ndarray:
        """The low-angle-of-attack polynomials at any alpha."""
        return self._evaluate(0, (alpha, beta, xi, eta, zeta, phat, qhat, rhat))

    def coefficients_post(
        self, alpha, beta=0.0, xi=0.0, eta=0.0, zeta=0.0, phat=0.0, qhat=0.0, rhat=0.0
    ) -> np.ndarray:
        """The high-angle-of-attack polynomials at any alpha."""
        return self._evaluate(1, (alpha, beta, xi, eta, zeta, phat, qhat, rhat))

    @cached_property
    def rate_derivative_kernel(self) -> tuple[np.ndarray, np.ndarray]:
        """Packed table of the rate derivatives in :data:`RATE_JACOBIAN_LAYOUT` (9 outputs).

        Only the entries the report's block structure allows (eq. 3): q_hat enters
        X, Z, m and p_hat, r_hat enter Y, l, n. A table with other rate terms still
        integrates correctly: the semi-implicit step tolerates an approximate
        Jacobian (a W-method), it only loses some of its stiff-damping benefit.
        """
        parts = []
        for slot, (var, out) in enumerate(RATE_JACOBIAN_LAYOUT):
            d = self.table.derivative(var)
            keep = d.output == d.outputs.index(out)
            parts.append((d, keep, slot))
        table = CoefficientTable(
            variables=self.table.variables,
            outputs=tuple(f"d{o}/d{v}" for v, o in RATE_JACOBIAN_LAYOUT),
            alpha0_rad=self.table.alpha0_rad,
            output=np.concatenate([np.full(k.sum(), slot) for _, k, slot in parts]),
            piece=np.concatenate([d.piece[k] for d, k, _ in parts]),
            block=sum(
                (tuple(b for b, kk in zip(d.block, k, strict=True) if kk) for d, k, _ in parts), ()
            ),
            exponents=np.concatenate([d.exponents[k] for d, k, _ in parts]),
            value=np.concatenate([d.value[k] for d, k, _ in parts]),
            source=sum(
                (tuple(s for s, kk in zip(d.source, k, strict=True) if kk) for d, k, _ in parts), ()
            ),
        )
        # the coefficients' stride: the integrator reuses their power table at the same state
        return kernel.pack(table, stride=kernel.power_stride(self.ints))


class LongitudinalAeroModel(_PiecewiseModel):
    """The separate longitudinal fit of report Section III (eqs. 96-101).

    ``coefficients(alpha, eta)`` returns (..., 3) = (C_L, C_D, C_m). The fit
    has no pitch-rate terms (MODEL_NOTES §2).
    """

    variables = LONGITUDINAL_VARIABLES

    def coefficients(self, alpha, eta=0.0) -> np.ndarray:
        return self._evaluate(-1, (alpha, eta))

    def coefficients_pre(self, alpha, eta=0.0) -> np.ndarray:
        return self._evaluate(0, (alpha, eta))

    def coefficients_post(self, alpha, eta=0.0) -> np.ndarray:
        return self._evaluate(1, (alpha, eta))


# ---------------------------------------------------------------- named models
def data_dir() -> Path:
    """Where imported tables live: $GTM_GYM_DATA_DIR, else $XDG_DATA_HOME/gtm_gym."""
    explicit = os.environ.get("GTM_GYM_DATA_DIR")
    if explicit:
        return Path(explicit)
    home_share = os.path.join(os.path.expanduser("~"), ".local", "share")
    xdg = os.environ.get("XDG_DATA_HOME") or home_share
    return Path(xdg) / "gtm_gym"


def check_name(name: str) -> str:
    if not isinstance(name, str) or not _NAME_RE.fullmatch(name):
        raise ValueError(
            f"aero model name must match {_NAME_RE.pattern} (letters, digits, _ . -), got {name!r}"
        )
    return name


def user_table_path(name: str) -> Path:
    return data_dir() / "aero" / f"{check_name(name)}.csv"


# Built-in tables: name -> (file in aero/data, the parameter set the fit is meant for).
BUILTIN = {
    "cunis2018": ("seed.csv", "seed"),
    "cunis2019": ("cunis2019.csv", "gtm_design"),
}
ALIASES = {"seed": "cunis2018"}
DEFAULT_MODEL = "cunis2018"
CUNIS2019_PROVENANCE = (
    "cunis2019: the authors' corrected fit of the GTM aerodynamic model (2019).",
    "Generated by tools/generate_cunis2019.py with the project's importer",
    "(gtm_gym.aero.gtmpw.parse_gtmpw); do not edit by hand.",
    "",
    "Source: GTMpw, https://github.com/pwpfit/GTMpw, commit",
    "a91f8b62882b06362d309d7330270fce0ac3e6ec (October 2019), files",
    "+aero/+pkg/private/fullenvelope_xzm.m and +aero/+pkg/private/fullenvelope_yln.m.",
    "Authors: Torbjoern Cunis, Laurent Burlion, Jean-Philippe Condomines (ONERA / ENAC).",
    "Licence: GNU GPL v3 (GTMpw); this data file is distributed under the same licence.",
    "Cite: T. Cunis, L. Burlion, J.-P. Condomines, Piecewise Polynomial Model of the",
    "Aerodynamic Coefficients of the Generic Transport Model and its Equations of Motion,",
    "technical report, ONERA / ENAC, hal-01808649v3 (corrected version), 2019.",
    "Meant for the NASA design parameters (gtm_gym.dynamics.Parameters.gtm_design()).",
)


def canonical_name(name: str) -> str:
    """A built-in model's canonical name (``seed`` -> ``cunis2018``); other names unchanged."""
    return ALIASES.get(name, name) if isinstance(name, str) else name


def builtin_path(name: str) -> Path:
    """Path of a built-in table's data file (inside the installed package)."""
    file, _ = BUILTIN[canonical_name(name)]
    return Path(str(resources.files("gtm_gym.aero").joinpath("data").joinpath(file)))


def default_params_name(name: str) -> str:
    """The parameter set a model is meant for: the built-in's own, else the report's ('seed')."""
    entry = BUILTIN.get(canonical_name(name))
    return entry[1] if entry else "seed"


def available() -> list[str]:
    """Names ``load`` accepts: the built-in models, their aliases and every imported table."""
    folder = data_dir() / "aero"
    user = sorted(p.stem for p in folder.glob("*.csv")) if folder.is_dir() else []
    reserved = {*BUILTIN, *ALIASES}
    return [*BUILTIN, *ALIASES, *(n for n in user if n not in reserved)]


def load(name: str = DEFAULT_MODEL, blend_width_rad: float = 0.0) -> AeroModel:
    """The 6-DoF model by name, or a CSV path.

    Built-in: ``cunis2018`` (the report as printed, errata applied; alias ``seed``) and
    ``cunis2019`` (the authors' corrected fit, GTMpw v2). Any other name is a table imported with
    ``gtm-gym import-gtmpw``. The model's ``params_name`` says which parameter set it is meant
    for (``seed`` for cunis2018 and imported tables, ``gtm_design`` for cunis2019).
    """
    key = canonical_name(name)
    if key in BUILTIN:
        table = read_csv(builtin_path(key), FULL_VARIABLES, FULL_OUTPUTS)
    elif str(name).endswith(".csv"):
        table = read_csv(name, FULL_VARIABLES, FULL_OUTPUTS)
    else:
        path = user_table_path(name)
        if not path.is_file():
            raise ValueError(
                f"unknown aero model {name!r}: available are {', '.join(available())} "
                f"(import one with `gtm-gym import-gtmpw PATH --name {name}`)"
            )
        # imported tables must carry their term count and checksum (written by save)
        table = read_csv(path, FULL_VARIABLES, FULL_OUTPUTS, require_checksum=True)
    return AeroModel(
        table, name=str(key), blend_width_rad=blend_width_rad, params_name=default_params_name(key)
    )


def load_longitudinal(name: str = "seed", blend_width_rad: float = 0.0) -> LongitudinalAeroModel:
    """The Section III longitudinal model ('seed', or a CSV path in the longitudinal format)."""
    if name == "seed":
        ref = resources.files("gtm_gym.aero").joinpath("data").joinpath("seed_longitudinal.csv")
        with resources.as_file(ref) as path:
            table = read_csv(path, LONGITUDINAL_VARIABLES, LONGITUDINAL_OUTPUTS)
    elif str(name).endswith(".csv"):
        table = read_csv(name, LONGITUDINAL_VARIABLES, LONGITUDINAL_OUTPUTS)
    else:
        raise ValueError(
            f"unknown longitudinal aero model {name!r}: only 'seed' or a .csv path "
            "(GTMpw listings are 6-DoF; use load(name) for those)"
        )
    return LongitudinalAeroModel(table, name=str(name), blend_width_rad=blend_width_rad)
