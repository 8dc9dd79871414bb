"""Test helpers for the GTMpw reader: the reference listings and synthetic listings.

The reference listings (GTMpw, GPL v3) are read at run time from the shared folder beside
the checkout; nothing of them is copied into the repository.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

REFERENCE = Path(__file__).resolve().parents[2] / "shared" / "reference" / "gtmpw"
FILES = ("fullenvelope_xzm.m", "fullenvelope_yln.m")
VARIABLES = ("alpha", "beta", "xi", "eta", "zeta", "phat", "qhat", "rhat")
HEADER = "@(alpha,beta,xi,eta,zeta,phat,qhat,rhat,varargin)"
LETTER_OUTPUT = {"x": "X", "y": "Y", "z": "Z", "l": "l", "m": "m", "n": "n"}
OUTPUT_ORDER = ("x", "y", "z", "l", "m", "n")  # = C_X, C_Y, C_Z, C_l, C_m, C_n
# The block sums of the reference README (and of GTMpw's fullenvelope.m).
SUMS = {
    "x": ("alpha", "beta", "xi", "eta", "zeta", "qhat"),
    "z": ("alpha", "beta", "xi", "eta", "zeta", "qhat"),
    "m": ("alpha", "beta", "xi", "eta", "zeta", "qhat"),
    "y": ("beta", "xi", "eta", "zeta", "phat", "rhat"),
    "l": ("beta", "xi", "eta", "zeta", "phat", "rhat"),
    "n": ("beta", "xi", "eta", "zeta", "phat", "rhat"),
}


def reference(version: str) -> Path:
    """The folder of one reference listing, or skip the test."""
    folder = REFERENCE / version
    if not all((folder / f).is_file() for f in FILES):
        pytest.skip(
            f"GTMpw reference listings not found in {folder} (they live in shared/reference/ "
            "beside the checkout in CI, and are not part of the repository)"
        )
    return folder


def copy_listing(src: Path, dst: Path) -> Path:
    dst.mkdir(parents=True, exist_ok=True)
    for f in FILES:
        shutil.copyfile(src / f, dst / f)
    return dst


def write_listing(
    folder: Path,
    polys: dict[str, str] | None = None,
    alpha0: str = "2.5000e-01",
    extra: dict[str, list[str]] | None = None,
) -> Path:
    """A synthetic listing in the GTMpw format: every required polynomial, constant by default.

    ``polys`` maps e.g. ``"Cx.alpha1"`` to the terms text; ``extra`` adds raw lines per file.
    """
    polys = dict(polys or {})
    folder.mkdir(parents=True, exist_ok=True)
    for file, letters in zip(FILES, ("xzm", "yln"), strict=True):
        lines = ["% synthetic listing in the GTMpw format", "%%", "", f"alpha0 = {alpha0};", ""]
        for letter in letters:
            for block in SUMS[letter]:
                for k in (1, 2):
                    name = f"C{letter}.{block}{k}"
                    default = f"{0.001 * (1 + OUTPUT_ORDER.index(letter)) * k:.4e}"
                    lines.append(f"{name} = {HEADER} {polys.pop(name, default)} ;")
        lines += (extra or {}).get(file, [])
        (folder / file).write_text("\n".join(lines) + "\n")
    assert not polys, f"unknown polynomials {polys}"
    return folder


# ------------------------------------------------------------- independent oracle
_POLY_RE = re.compile(r"^C([xyzlmn])\.([a-z]+)([12]) = @\(([a-z,]+)\) (.*) ;$")
_ALPHA0_RE = re.compile(r"^alpha0 = (\S+);$")


def read_oracle(folder: Path):
    """Read a listing independently of the package (for comparisons only).

    Returns (alpha0, polys) with polys[(letter, block, k)] = dict(f=..., scale=..., terms=...,
    line=...). ``f`` is the MATLAB expression turned into a Python lambda ('.*' -> '*',
    '.^' -> '**'); ``scale`` is the same expression with every sign '+' and evaluated at
    |x|, i.e. sum_i |c_i| prod |x|^e; ``terms`` is a list of (value, exponents) read by
    splitting the text on spaces.
    """
    alpha0 = None
    polys = {}
    for file in FILES:
        for lineno, line in enumerate((folder / file).read_text().splitlines(), start=1):
            if m := _ALPHA0_RE.match(line):
                alpha0 = float(m[1])
                continue
            m = _POLY_RE.match(line)
            if m is None:
                assert line == "" or line.startswith("%"), f"oracle cannot read {file}:{lineno}"
                continue
            letter, block, k, params, expr = m.groups()
            assert params == "alpha,beta,xi,eta,zeta,phat,qhat,rhat,varargin"
            py = expr.replace(".^", "**").replace(".*", "*")
            args = params.replace("varargin", "*varargin")
            env = {"__builtins__": {}}
            key = (letter, block, int(k))
            assert key not in polys
            polys[key] = dict(
                f=eval(f"lambda {args}: {py}", env),
                scale=eval(f"lambda {args}: {py.replace('- ', '+ ')}", env),
                terms=_split_terms(expr),
                line=f"{file}:{lineno}",
            )
    assert alpha0 is not None
    return alpha0, polys


def _split_terms(expr: str) -> list[tuple[float, tuple[int, ...]]]:
    words = expr.split(" ")
    if words[0] not in "+-":
        words.insert(0, "+")
    assert len(words) % 2 == 0, expr
    out = []
    for sign, term in zip(words[::2], words[1::2], strict=True):
        assert sign in ("+", "-"), expr
        coef, *factors = term.split(".*")
        exps = [0] * len(VARIABLES)
        for fac in factors:
            name, _, power = fac.partition(".^")
            exps[VARIABLES.index(name)] += int(power or 1)
        out.append((float(sign + coef), tuple(exps)))
    return out


def oracle_coefficients(polys, x: tuple[np.ndarray, ...], k: int) -> tuple[np.ndarray, ...]:
    """(value, scale) arrays (n, 6) of one piece: the block sums of the README."""
    zero = np.zeros(np.broadcast(*x).shape)
    value = np.stack(
        [sum(polys[(o, b, k)]["f"](*x) + zero for b in SUMS[o]) for o in OUTPUT_ORDER], -1
    )
    ax = tuple(np.abs(v) for v in x)
    scale = np.stack(
        [sum(polys[(o, b, k)]["scale"](*ax) + zero for b in SUMS[o]) for o in OUTPUT_ORDER], -1
    )
    return value, scale


def assert_tables_equal(a, b, sources: bool = True) -> None:
    assert a.variables == b.variables
    assert a.outputs == b.outputs
    assert a.alpha0_rad == b.alpha0_rad
    np.testing.assert_array_equal(a.output, b.output)
    np.testing.assert_array_equal(a.piece, b.piece)
    np.testing.assert_array_equal(a.exponents, b.exponents)
    np.testing.assert_array_equal(a.value, b.value)
    assert a.block == b.block
    if sources:
        assert a.source == b.source
