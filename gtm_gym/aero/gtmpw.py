"""Reader for the coefficient listings of GTMpw (github.com/pwpfit/GTMpw).

GTMpw stores its fit in two auto-generated MATLAB scripts,
``fullenvelope_xzm.m`` and ``fullenvelope_yln.m``: in ``private/`` of the
2018 layout, in ``+aero/+pkg/private/`` of the 2019 layout. Each holds an
``alpha0 = <rad>;`` line and one polynomial per line::

    Cx.beta1 = @(alpha,beta,xi,eta,zeta,phat,qhat,rhat,varargin) 1.2e-02 - 4.8e-02.*alpha.^2.*beta ;

``C<o>.<block><k>``: output ``o`` in x y z l m n, block in the eight
variables, ``k`` = 1 for the pre-stall piece (alpha <= alpha0), 2 for post.
GTMpw sums blocks into a coefficient (``fullenvelope.m``, ``GtmPreStall.m``):
C_X, C_Z, C_m = alpha + beta + xi + eta + zeta + qhat blocks and
C_Y, C_l, C_n = beta + xi + eta + zeta + phat + rhat blocks. A polynomial of
any other block (say ``Cx.phat1``) is never used by GTMpw, so it is checked
but left out of the table (with a :class:`GtmpwWarning`).

The listing is read by a small tokenizer and recursive-descent parser (no
``eval``): every character of a statement is consumed or the file is
rejected with a :class:`~gtm_gym.aero.table.TableFormatError` saying
``file:line: what is wrong``. MATLAB details that are accepted: ``%``
comments, ``...`` line continuations, blank lines, CRLF line ends, a term
without a coefficient (``alpha.^2``), repeated signs (``+ -``). Statements
must end with ``;`` (so a file cut after a complete term is still caught).
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gtm_gym.aero.table import (
    FULL_OUTPUTS,
    FULL_VARIABLES,
    CoefficientTable,
    TableFormatError,
)

FILES = ("fullenvelope_xzm.m", "fullenvelope_yln.m")
#: Sub-folders of a checkout searched for the listings, with a description.
LAYOUTS = (
    (".", "the folder itself"),
    ("+aero/+pkg/private", "GTMpw 2019 layout"),
    ("private", "GTMpw 2018 layout"),
)
#: ``C<o>`` letter -> output name of :data:`~gtm_gym.aero.table.FULL_OUTPUTS`.
OUTPUT_LETTERS = {"x": "X", "y": "Y", "z": "Z", "l": "l", "m": "m", "n": "n"}
_LONGITUDINAL_BLOCKS = ("alpha", "beta", "xi", "eta", "zeta", "qhat")
_LATERAL_BLOCKS = ("beta", "xi", "eta", "zeta", "phat", "rhat")
#: The blocks GTMpw sums into each output.
SUMMED_BLOCKS = {
    "X": _LONGITUDINAL_BLOCKS,
    "Z": _LONGITUDINAL_BLOCKS,
    "m": _LONGITUDINAL_BLOCKS,
    "Y": _LATERAL_BLOCKS,
    "l": _LATERAL_BLOCKS,
    "n": _LATERAL_BLOCKS,
}
#: The file each output's polynomials are expected in (for "missing" errors).
_HOME_FILE = {"X": 0, "Z": 0, "m": 0, "Y": 1, "l": 1, "n": 1}
_PARAMS = ", ".join(FULL_VARIABLES)


class GtmpwWarning(UserWarning):
    """A listing is readable but holds something GTMpw does not use."""


# ------------------------------------------------------------------ tokenizer
_NUM, _NAME, _OP, _EOL, _EOF = "number", "name", "operator", "end of line", "end of file"
_DIGITS = "0123456789"
_LETTERS = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
_SINGLE_OPS = "=@(),;+-*^/"
_SPACE = " \t\r\f\v"


@dataclass(frozen=True)
class _Token:
    kind: str
    text: str
    line: int
    col: int

    def describe(self) -> str:
        if self.kind in (_EOL, _EOF):
            return self.kind
        return f"{self.text!r}"


def _tokenize(text: str, where: str) -> list[_Token]:  # noqa: C901 (a branch per token kind)
    """Split MATLAB source into tokens; raises on any character outside the format."""
    tokens: list[_Token] = []
    i, n = 0, len(text)
    line, line_start = 1, 0

    def err(msg: str, at: int) -> TableFormatError:
        return TableFormatError(f"{where}:{line}: {msg} (column {at - line_start + 1})")

    while i < n:
        ch = text[i]
        col = i - line_start + 1
        if ch in _SPACE:
            i += 1
        elif ch == "\n":
            tokens.append(_Token(_EOL, "\n", line, col))
            i += 1
            line, line_start = line + 1, i
        elif ch == "%":  # comment to end of line
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("...", i):  # continuation: rest of line ignored, no line end
            j = text.find("\n", i)
            if j < 0:
                raise err("'...' continuation at end of file", i)
            i = j + 1
            line, line_start = line + 1, i
        elif ch in _DIGITS or (ch == "." and i + 1 < n and text[i + 1] in _DIGITS):
            j = i
            while j < n and text[j] in _DIGITS:
                j += 1
            # MATLAB reads "1.*x" as 1 .* x: a '.' before an operator is not a decimal point
            if j < n and text[j] == "." and not (j + 1 < n and text[j + 1] in "*/\\^'"):
                j += 1
                while j < n and text[j] in _DIGITS:
                    j += 1
            if j < n and text[j] in "eE":
                k = j + 1
                if k < n and text[k] in "+-":
                    k += 1
                if k < n and text[k] in _DIGITS:
                    while k < n and text[k] in _DIGITS:
                        k += 1
                    j = k
                else:
                    raise err(f"malformed number {text[i : k + 1]!r}", i)
            tokens.append(_Token(_NUM, text[i:j], line, col))
            i = j
        elif ch in _LETTERS:
            j = i + 1
            while j < n and (text[j] in _LETTERS or text[j] in _DIGITS or text[j] == "_"):
                j += 1
            tokens.append(_Token(_NAME, text[i:j], line, col))
            i = j
        elif ch == ".":
            op = text[i : i + 2] if text[i : i + 2] in (".*", ".^") else "."
            tokens.append(_Token(_OP, op, line, col))
            i += len(op)
        elif ch in _SINGLE_OPS:
            tokens.append(_Token(_OP, ch, line, col))
            i += 1
        else:
            raise err(f"unexpected character {ch!r}", i)
    tokens.append(_Token(_EOF, "", line, i - line_start + 1))
    return tokens


# --------------------------------------------------------------------- parser
@dataclass
class _Polynomial:
    output: str
    block: str
    piece: int
    name: str
    line: int
    values: list[float] = field(default_factory=list)
    exponents: list[list[int]] = field(default_factory=list)


class _Parser:
    """Recursive-descent parser of one listing file."""

    def __init__(self, tokens: list[_Token], where: str) -> None:
        self.tokens = tokens
        self.pos = 0
        self.where = where

    # helpers
    def peek(self) -> _Token:
        return self.tokens[self.pos]

    def advance(self) -> _Token:
        tok = self.tokens[self.pos]
        if tok.kind != _EOF:
            self.pos += 1
        return tok

    def error(self, tok: _Token, msg: str) -> TableFormatError:
        return TableFormatError(f"{self.where}:{tok.line}: {msg} (column {tok.col})")

    def is_op(self, text: str) -> bool:
        tok = self.peek()
        return tok.kind == _OP and tok.text == text

    def expect_op(self, text: str, context: str) -> _Token:
        tok = self.peek()
        if not (tok.kind == _OP and tok.text == text):
            raise self.error(tok, f"expected {text!r} {context}, got {tok.describe()}")
        return self.advance()

    def expect_name(self, context: str) -> _Token:
        tok = self.peek()
        if tok.kind != _NAME:
            raise self.error(tok, f"expected a name {context}, got {tok.describe()}")
        return self.advance()

    def end_statement(self) -> None:
        self.expect_op(";", "at the end of the statement")
        tok = self.peek()
        if tok.kind not in (_EOL, _EOF):
            raise self.error(tok, f"expected end of line after ';', got {tok.describe()}")

    # grammar
    def statements(self):
        """Yield ('alpha0', token, value) and ('poly', _Polynomial) items."""
        while True:
            tok = self.peek()
            if tok.kind == _EOF:
                return
            if tok.kind == _EOL:
                self.advance()
            elif tok.kind == _NAME and tok.text == "alpha0":
                yield ("alpha0", tok, self.alpha0())
            elif tok.kind == _NAME and tok.text.startswith("C"):
                yield ("poly", self.polynomial())
            else:
                raise self.error(
                    tok,
                    "expected 'alpha0 = <rad>;' or a polynomial "
                    f"'C<o>.<block><k> = @(...) ... ;', got {tok.describe()}",
                )

    def alpha0(self) -> float:
        self.advance()
        self.expect_op("=", "after 'alpha0'")
        sign = self.signs(required=False)
        tok = self.peek()
        if tok.kind != _NUM:
            raise self.error(tok, f"expected a number for alpha0, got {tok.describe()}")
        self.advance()
        value = sign * self.number(tok)
        self.end_statement()
        return value

    def number(self, tok: _Token) -> float:
        value = float(tok.text)
        if not math.isfinite(value):
            raise self.error(tok, f"number {tok.text} is not finite")
        return value

    def polynomial(self) -> _Polynomial:
        head = self.advance()
        letter = head.text[1:]
        if letter not in OUTPUT_LETTERS:
            raise self.error(
                head, f"unknown output {head.text!r}: expected C followed by one of x y z l m n"
            )
        output = OUTPUT_LETTERS[letter]
        self.expect_op(".", f"after {head.text!r}")
        field_tok = self.expect_name(f"after '{head.text}.'")
        block = field_tok.text.rstrip(_DIGITS)
        k = field_tok.text[len(block) :]
        name = f"{head.text}.{field_tok.text}"
        if block not in FULL_VARIABLES:
            raise self.error(
                field_tok, f"{name}: unknown block {block!r}: expected one of {_PARAMS}"
            )
        if k not in ("1", "2"):
            raise self.error(
                field_tok,
                f"{name}: piece must be 1 (pre-stall) or 2 (post-stall), got {k or 'none'!r}",
            )
        poly = _Polynomial(output, block, int(k) - 1, name, head.line)
        self.expect_op("=", f"after {name!r}")
        self.expect_op("@", f"after '{name} =' (an anonymous function)")
        self.parameters(name)
        self.terms(poly)
        self.end_statement()
        return poly

    def parameters(self, name: str) -> None:
        start = self.expect_op("(", "before the parameter list")
        params: list[str] = []
        while True:
            params.append(self.expect_name("in the parameter list").text)
            if self.is_op(")"):
                self.advance()
                break
            self.expect_op(",", "between parameters")
        if tuple(params) not in (FULL_VARIABLES, (*FULL_VARIABLES, "varargin")):
            raise self.error(
                start,
                f"{name}: parameter list must be ({_PARAMS}[, varargin]), "
                f"got ({', '.join(params)})",
            )

    def signs(self, required: bool) -> float:
        """Consume a run of '+'/'-' (at least one if required); return its sign."""
        sign, seen = 1.0, False
        while self.peek().kind == _OP and self.peek().text in "+-":
            if self.advance().text == "-":
                sign = -sign
            seen = True
        if required and not seen:
            raise self.error(self.peek(), "expected '+' or '-'")
        return sign

    def terms(self, poly: _Polynomial) -> None:
        sign = self.signs(required=False)
        while True:
            self.term(poly, sign)
            tok = self.peek()
            if tok.kind == _OP and tok.text in "+-":
                sign = self.signs(required=True)
                continue
            if tok.kind == _OP and tok.text == ";":
                return
            hint = ""
            if tok.kind == _OP and tok.text in ("*", "^", "/"):
                hint = " (only element-wise '.*' and '.^' are in the format)"
            elif tok.kind in (_EOL, _EOF):
                hint = " (missing ';': is the file truncated?)"
            raise self.error(
                tok, f"{poly.name}: expected '.*', '+', '-' or ';', got {tok.describe()}{hint}"
            )

    def term(self, poly: _Polynomial, sign: float) -> None:
        exps = [0] * len(FULL_VARIABLES)
        tok = self.peek()
        if tok.kind == _NUM:
            self.advance()
            value = sign * self.number(tok)
        elif tok.kind == _NAME:
            value = sign
            self.factor(poly, exps)
        else:
            raise self.error(
                tok, f"{poly.name}: expected a coefficient or a variable, got {tok.describe()}"
            )
        while self.is_op(".*"):
            self.advance()
            self.factor(poly, exps)
        poly.values.append(value)
        poly.exponents.append(exps)

    def factor(self, poly: _Polynomial, exps: list[int]) -> None:
        tok = self.peek()
        if tok.kind != _NAME:
            raise self.error(tok, f"{poly.name}: expected a variable, got {tok.describe()}")
        if tok.text not in FULL_VARIABLES:
            raise self.error(
                tok, f"{poly.name}: unknown variable {tok.text!r}: expected one of {_PARAMS}"
            )
        self.advance()
        power = 1
        if self.is_op(".^"):
            self.advance()
            ptok = self.peek()
            if ptok.kind != _NUM or not all(c in _DIGITS for c in ptok.text):
                raise self.error(
                    ptok,
                    f"{poly.name}: exponent of {tok.text} must be a non-negative integer, "
                    f"got {ptok.describe()}",
                )
            self.advance()
            power = int(ptok.text)
        exps[FULL_VARIABLES.index(tok.text)] += power


# ---------------------------------------------------------------- public API
def find_listings(path: str | os.PathLike) -> tuple[Path, Path]:
    """The two listing files of a GTMpw checkout (either layout) or of a folder holding them."""
    root = Path(path)
    if root.is_file() and root.name in FILES:
        root = root.parent
    if not root.exists():
        raise TableFormatError(f"{root}: no such file or directory")
    if not root.is_dir():
        raise TableFormatError(f"{root}: not a folder (expected a GTMpw checkout)")
    found: list[Path] = []
    partial: list[tuple[Path, str, str]] = []
    for sub, _ in LAYOUTS:
        folder = root if sub == "." else root / sub
        have = [(folder / f).is_file() for f in FILES]
        if all(have):
            found.append(folder)
        elif any(have):
            partial.append((folder, FILES[have.index(False)], FILES[have.index(True)]))
    if len(found) > 1:
        raise TableFormatError(
            f"{root}: ambiguous, coefficient listings in {found[0]} and {found[1]}; "
            "pass the folder that holds the ones you mean"
        )
    if found:
        return found[0] / FILES[0], found[0] / FILES[1]
    if partial:
        folder, missing, other = partial[0]
        raise TableFormatError(f"{folder / missing}: missing (found {other} beside it)")
    looked = ", ".join(f"{root if s == '.' else root / s} ({d})" for s, d in LAYOUTS)
    raise TableFormatError(
        f"{root}: no GTMpw coefficient listings {FILES[0]} and {FILES[1]}; looked in {looked}"
    )


def _read_text(path: Path) -> str:
    try:
        data = path.read_bytes()
    except OSError as e:
        raise TableFormatError(f"{path}: cannot read: {e.strerror or e}") from e
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise TableFormatError(f"{path}:{line}: not UTF-8 text") from e


def parse_gtmpw(path: str | os.PathLike) -> CoefficientTable:
    """Read GTMpw's ``fullenvelope_xzm.m`` and ``fullenvelope_yln.m`` into one table.

    ``path`` is a GTMpw checkout (2018 ``private/`` or 2019 ``+aero/+pkg/private/``
    layout) or a folder holding the two files. Every term of every summed block
    becomes one row (``source`` = ``fullenvelope_xzm.m:LINE``); exact zero
    coefficients are kept. Raises TableFormatError (``file:line: ...``) on
    anything that is not exactly the listing format.
    """
    files = find_listings(path)
    seen: dict[tuple[str, str, int], str] = {}
    alpha0: tuple[float, str] | None = None
    polys: list[tuple[str, _Polynomial]] = []
    last_line: list[int] = []
    for file in files:
        where = str(file)
        text = _read_text(file)
        last_line.append(max(1, text.count("\n") + (not text.endswith("\n"))))
        tokens = _tokenize(text, where)
        file_alpha0: tuple[float, int] | None = None
        for item in _Parser(tokens, where).statements():
            if item[0] == "alpha0":
                _, tok, value = item
                if file_alpha0 is not None:
                    raise TableFormatError(
                        f"{where}:{tok.line}: alpha0 set twice (first on line {file_alpha0[1]})"
                    )
                if alpha0 is not None and value != alpha0[0]:
                    raise TableFormatError(
                        f"{where}:{tok.line}: alpha0 = {value!r} differs from "
                        f"alpha0 = {alpha0[0]!r} in {alpha0[1]}"
                    )
                file_alpha0 = (value, tok.line)
                alpha0 = (value, f"{file.name}:{tok.line}")
                continue
            poly = item[1]
            key = (poly.output, poly.block, poly.piece)
            if key in seen:
                raise TableFormatError(
                    f"{where}:{poly.line}: duplicate polynomial {poly.name} (first at {seen[key]})"
                )
            seen[key] = f"{file.name}:{poly.line}"
            polys.append((file.name, poly))
        if file_alpha0 is None:
            raise TableFormatError(
                f"{where}:{last_line[-1]}: end of file without an 'alpha0 = <rad>;' line"
            )
    assert alpha0 is not None

    for i, file in enumerate(files):
        missing = [
            f"C{letter}.{block}{piece + 1}"
            for letter, output in OUTPUT_LETTERS.items()
            if _HOME_FILE[output] == i
            for block in SUMMED_BLOCKS[output]
            for piece in (0, 1)
            if (output, block, piece) not in seen
        ]
        if missing:
            raise TableFormatError(
                f"{file}:{last_line[i]}: end of file, but {len(missing)} polynomial(s) "
                f"missing: {', '.join(missing)} (is the file truncated?)"
            )

    rows_out: list[int] = []
    rows_piece: list[int] = []
    rows_block: list[str] = []
    rows_exps: list[list[int]] = []
    rows_value: list[float] = []
    rows_source: list[str] = []
    for file_name, poly in polys:
        if poly.block not in SUMMED_BLOCKS[poly.output]:
            warnings.warn(
                f"{file_name}:{poly.line}: {poly.name} ignored: GTMpw sums only the "
                f"{', '.join(SUMMED_BLOCKS[poly.output])} blocks into C_{poly.output}",
                GtmpwWarning,
                stacklevel=2,
            )
            continue
        n = len(poly.values)
        rows_out += [FULL_OUTPUTS.index(poly.output)] * n
        rows_piece += [poly.piece] * n
        rows_block += [poly.block] * n
        rows_exps += poly.exponents
        rows_value += poly.values
        rows_source += [f"{file_name}:{poly.line}"] * n
    return CoefficientTable(
        variables=FULL_VARIABLES,
        outputs=FULL_OUTPUTS,
        alpha0_rad=alpha0[0],
        output=np.array(rows_out, dtype=np.int64),
        piece=np.array(rows_piece, dtype=np.int64),
        block=tuple(rows_block),
        exponents=np.array(rows_exps, dtype=np.int64).reshape(len(rows_value), len(FULL_VARIABLES)),
        value=np.array(rows_value, dtype=np.float64),
        source=tuple(rows_source),
    )
