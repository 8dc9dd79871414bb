"""Coefficient tables: polynomial terms as data.

A :class:`CoefficientTable` is a list of monomial terms, each
``value * prod(x_i ** e_i)`` contributing to one output (a force or moment
coefficient) on one side of the angle-of-attack boundary ``alpha0``. The
6-DoF model has variables (alpha, beta, xi, eta, zeta, phat, qhat, rhat) and
outputs (X, Y, Z, l, m, n); the longitudinal model has (alpha, eta) and
(L, D, m). Tables are read from and written to a small CSV format::

    # alpha0_deg: 16.111
    output,piece,block,alpha,beta,...,value,equation
    X,pre,alpha,0,0,0,0,0,0,0,0,-0.039,5

``piece`` is ``pre`` (alpha <= alpha0), ``post`` or ``all`` (both sides).
``equation`` is free text saying where the term comes from (a report
equation number, or ``file:line`` of an imported listing).
"""

from __future__ import annotations

import csv
import hashlib
import io
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gtm_gym._atomic import write_atomic

FULL_VARIABLES = ("alpha", "beta", "xi", "eta", "zeta", "phat", "qhat", "rhat")
FULL_OUTPUTS = ("X", "Y", "Z", "l", "m", "n")
LONGITUDINAL_VARIABLES = ("alpha", "eta")
LONGITUDINAL_OUTPUTS = ("L", "D", "m")
PIECES = ("pre", "post")


class TableFormatError(ValueError):
    """A coefficient file that cannot be read; the message names file and line."""


@dataclass(frozen=True)
class CoefficientTable:
    """Polynomial terms of a piecewise aerodynamic model.

    Attributes:
        variables: names of the polynomial variables, in exponent-column order.
        outputs: names of the outputs, in output-index order.
        alpha0_rad: boundary angle of attack; ``pre`` applies for alpha <= alpha0.
        output: (n_terms,) output index of each term.
        piece: (n_terms,) 0 for pre, 1 for post.
        block: (n_terms,) block name of each term (documentation only).
        exponents: (n_terms, n_variables) non-negative integer exponents.
        value: (n_terms,) coefficient of each term.
        source: (n_terms,) where each term comes from.
    """

    variables: tuple[str, ...]
    outputs: tuple[str, ...]
    alpha0_rad: float
    output: np.ndarray
    piece: np.ndarray
    block: tuple[str, ...]
    exponents: np.ndarray
    value: np.ndarray
    source: tuple[str, ...]

    def __post_init__(self) -> None:
        n = len(self.value)
        if self.exponents.shape != (n, len(self.variables)):
            raise ValueError(
                f"exponents has shape {self.exponents.shape}, expected ({n}, {len(self.variables)})"
            )
        for name in ("output", "piece"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"{name} has {len(getattr(self, name))} entries, expected {n}")
        if not math.isfinite(self.alpha0_rad):
            raise ValueError(f"alpha0_rad must be finite, got {self.alpha0_rad}")
        if n and (self.exponents.min() < 0):
            raise ValueError("exponents must be >= 0")
        if not np.all(np.isfinite(self.value)):
            raise ValueError("term values must be finite")

    @property
    def n_terms(self) -> int:
        return len(self.value)

    @property
    def max_degree(self) -> int:
        """Largest total degree of any term (at least 1)."""
        if self.n_terms == 0:
            return 1
        return max(1, int(self.exponents.sum(axis=1).max()))

    def terms(self, output: str, piece: str, block: str | None = None) -> np.ndarray:
        """Boolean mask of the terms of one output and piece (and block)."""
        mask = (self.output == self.outputs.index(output)) & (self.piece == PIECES.index(piece))
        if block is not None:
            mask &= np.array([b == block for b in self.block], dtype=bool)
        return mask

    def derivative(self, variable: str) -> CoefficientTable:
        """The table of d(output)/d(variable), term by term (exact)."""
        j = self.variables.index(variable)
        keep = self.exponents[:, j] > 0
        exps = self.exponents[keep].copy()
        factor = exps[:, j].astype(float)
        exps[:, j] -= 1
        return CoefficientTable(
            variables=self.variables,
            outputs=self.outputs,
            alpha0_rad=self.alpha0_rad,
            output=self.output[keep],
            piece=self.piece[keep],
            block=tuple(b for b, k in zip(self.block, keep, strict=False) if k),
            exponents=exps,
            value=self.value[keep] * factor,
            source=tuple(s for s, k in zip(self.source, keep, strict=False) if k),
        )

    def stacked(self, others: list[CoefficientTable]) -> CoefficientTable:
        """This table's outputs followed by each other table's (output indices offset)."""
        tables = [self, *others]
        outputs: list[str] = []
        parts = []
        for i, t in enumerate(tables):
            if t.variables != self.variables:
                raise ValueError("stacked tables must share variables")
            parts.append(t.output + len(outputs))
            outputs += [f"{o}#{i}" if i else o for o in t.outputs]
        return CoefficientTable(
            variables=self.variables,
            outputs=tuple(outputs),
            alpha0_rad=self.alpha0_rad,
            output=np.concatenate(parts),
            piece=np.concatenate([t.piece for t in tables]),
            block=sum((t.block for t in tables), ()),
            exponents=np.concatenate([t.exponents for t in tables]),
            value=np.concatenate([t.value for t in tables]),
            source=sum((t.source for t in tables), ()),
        )

    # ------------------------------------------------------------------ CSV I/O
    def to_csv(self) -> str:
        """The CSV text: ``# alpha0_rad``, ``# terms`` (data rows) and ``# sha256`` (of the
        header and data rows, see :func:`body_sha256`) lines, then the rows."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["output", "piece", "block", *self.variables, "value", "equation"])
        for i in range(self.n_terms):
            w.writerow(
                [
                    self.outputs[self.output[i]],
                    PIECES[self.piece[i]],
                    self.block[i],
                    *(int(e) for e in self.exponents[i]),
                    repr(float(self.value[i])),
                    self.source[i],
                ]
            )
        body = buf.getvalue()
        return (
            f"# alpha0_rad: {self.alpha0_rad!r}\n# terms: {self.n_terms}\n"
            f"# sha256: {body_sha256(body.splitlines())}\n{body}"
        )

    def save(self, path: str | os.PathLike) -> None:
        """Write the table atomically (a temporary file renamed into place)."""
        write_text_atomic(Path(path), self.to_csv())


def body_sha256(lines) -> str:
    """SHA-256 of a table's header and data rows (comments and blank lines left out, each
    row stripped, joined with newlines): what ``# sha256:`` records."""
    rows = [ln.strip() for ln in lines if ln.strip() and not ln.strip().startswith("#")]
    return hashlib.sha256("\n".join(rows).encode("utf-8")).hexdigest()


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` so that readers never see a partial file (synced to disk).

    Kept for callers of the old name: :func:`gtm_gym.write_atomic` does the work.
    """
    write_atomic(path, text, fsync=True)


def read_csv(  # noqa: C901 (one check per format error, each naming its line)
    path: str | os.PathLike,
    variables: tuple[str, ...],
    outputs: tuple[str, ...],
    require_checksum: bool = False,
) -> CoefficientTable:
    """Read a table in the CSV format above; errors name the file and line.

    ``# terms:`` and ``# sha256:`` lines (written by :meth:`CoefficientTable.save`) are
    checked when present, so a truncated or altered file is refused; with
    ``require_checksum`` (imported tables) they must be present.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise TableFormatError(f"{path}: cannot read coefficient table: {e}") from e
    n_terms_declared: int | None = None
    sha_declared: str | None = None
    n_data = 0
    alpha0_rad: float | None = None
    header: list[str] | None = None
    rows = []
    expected = ["output", "piece", "block", *variables, "value", "equation"]
    for lineno, line in enumerate(text.splitlines(), start=1):
        where = f"{path}:{lineno}"
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            key, _, val = stripped[1:].partition(":")
            key = key.strip()
            try:
                if key == "alpha0_deg":
                    alpha0_rad = math.radians(float(val))
                elif key == "alpha0_rad":
                    alpha0_rad = float(val)
                elif key == "terms":
                    n_terms_declared = int(val)
                elif key == "sha256":
                    sha_declared = val.strip()
            except ValueError as e:
                raise TableFormatError(f"{where}: bad {key} value {val.strip()!r}") from e
            continue
        fields = next(csv.reader([line]))
        if header is None:
            if [f.strip() for f in fields] != expected:
                raise TableFormatError(f"{where}: header must be {','.join(expected)}")
            header = expected
            continue
        if len(fields) != len(expected):
            raise TableFormatError(f"{where}: expected {len(expected)} fields, got {len(fields)}")
        out, piece, block = (f.strip() for f in fields[:3])
        if out not in outputs:
            raise TableFormatError(f"{where}: output {out!r} not one of {', '.join(outputs)}")
        if piece not in (*PIECES, "all"):
            raise TableFormatError(f"{where}: piece {piece!r} not one of pre, post, all")
        try:
            exps = [int(f) for f in fields[3 : 3 + len(variables)]]
            value = float(fields[3 + len(variables)])
        except ValueError as e:
            raise TableFormatError(f"{where}: {e}") from e
        if min(exps) < 0:
            raise TableFormatError(f"{where}: exponents must be >= 0")
        if not math.isfinite(value):
            raise TableFormatError(f"{where}: value must be finite")
        source = fields[-1].strip()
        n_data += 1
        for p in PIECES if piece == "all" else (piece,):
            rows.append((outputs.index(out), PIECES.index(p), block, exps, value, source))
    if header is None:
        raise TableFormatError(f"{path}: no header line")
    if alpha0_rad is None:
        raise TableFormatError(f"{path}: no '# alpha0_deg:' or '# alpha0_rad:' line")
    if require_checksum and (n_terms_declared is None or sha_declared is None):
        raise TableFormatError(
            f"{path}: no '# terms:' and '# sha256:' lines; import it again "
            "(gtm-gym import-gtmpw PATH --name NAME --force)"
        )
    if n_terms_declared is not None and n_data != n_terms_declared:
        raise TableFormatError(
            f"{path}: {n_data} terms but the header says {n_terms_declared} (truncated file?)"
        )
    if sha_declared is not None and body_sha256(text.splitlines()) != sha_declared:
        raise TableFormatError(f"{path}: checksum mismatch (the file was altered or is damaged)")
    if not rows:
        raise TableFormatError(f"{path}: no terms (a header without rows)")
    return CoefficientTable(
        variables=variables,
        outputs=outputs,
        alpha0_rad=alpha0_rad,
        output=np.array([r[0] for r in rows], dtype=np.int64),
        piece=np.array([r[1] for r in rows], dtype=np.int64),
        block=tuple(r[2] for r in rows),
        exponents=np.array([r[3] for r in rows], dtype=np.int64).reshape(len(rows), len(variables)),
        value=np.array([r[4] for r in rows], dtype=np.float64),
        source=tuple(r[5] for r in rows),
    )
