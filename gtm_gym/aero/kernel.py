"""The one evaluation kernel for coefficient tables (compiled with numba).

A :class:`~gtm_gym.aero.table.CoefficientTable` is packed into two flat arrays
(``ints``, ``vals``) so that compiled code anywhere in the package (the
equations of motion, the integrator, the vector environment) can evaluate a
table without Python overhead: pass the two arrays into an ``@njit`` function
and call :func:`eval_coefficients` there.

Packing: the distinct monomials of each piece are listed once, each as three
indices into a table of powers ``pw[v * stride + e] = x_v ** e``, with a row
of coefficients (one per output), so a monomial shared by several outputs is
computed once. ``pw[v * stride] = 1`` exactly, so a
variable that does not appear never multiplies in (inf * 0 never happens):
a non-finite input makes exactly the terms that use it non-finite.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from gtm_gym.aero.table import CoefficientTable

# Layout of the header of the packed ``ints`` array.
_N_VARS, _STRIDE, _N_OUT, _N_COLS = 0, 1, 2, 3
_MONO_START = 4  # three entries: start of pre, start of post, end
_HEADER = 7
MAX_FACTORS = 3  # distinct variables per monomial; eq. 3 blocks use at most 3


def pack(table: CoefficientTable) -> tuple[np.ndarray, np.ndarray]:
    """Pack a table into (ints, vals) for :func:`eval_coefficients`.

    ``ints`` = header, then three power-table indices per distinct monomial;
    ``vals`` = for each monomial a row of its coefficient in every output,
    padded to a multiple of six columns (the kernel keeps six accumulators
    in registers, which measured 3-4x faster than a sparse term list).
    Terms with the same output, piece and monomial are summed (the report
    splits one coefficient into blocks that share monomials).
    """
    n_vars = len(table.variables)
    stride = int(table.exponents.max()) + 1 if table.n_terms else 2
    n_out = len(table.outputs)
    n_cols = 6 * ((n_out + 5) // 6)
    monos: list[dict[tuple[int, ...], np.ndarray]] = [{}, {}]
    for out, piece, exps, value in zip(
        table.output, table.piece, table.exponents, table.value, strict=False
    ):
        key = tuple(int(e) for e in exps)
        if sum(1 for e in key if e) > MAX_FACTORS:
            used = [v for v, e in zip(table.variables, key, strict=False) if e]
            raise ValueError(
                f"a monomial in {', '.join(used)} has more than {MAX_FACTORS} distinct variables"
            )
        row = monos[piece].setdefault(key, np.zeros(n_cols))
        row[int(out)] += float(value)
    factors: list[int] = []
    rows: list[np.ndarray] = []
    for piece in monos:
        for key, row in piece.items():
            f = [v * stride + e for v, e in enumerate(key) if e]
            factors += f + [0] * (MAX_FACTORS - len(f))  # index 0 is alpha**0 == 1
            rows.append(row)
    n_pre, n_post = len(monos[0]), len(monos[1])
    header = [n_vars, stride, n_out, n_cols, 0, n_pre, n_pre + n_post]
    ints = np.array(header + factors, dtype=np.int64)
    vals = np.concatenate(rows) if rows else np.zeros(0)
    return ints, vals


def n_outputs(ints: np.ndarray) -> int:
    return int(ints[_N_OUT])


@njit(cache=True, nogil=True)
def scratch_size(ints: np.ndarray) -> int:
    """Length of the ``pw`` scratch array :func:`eval_piece` needs."""
    return ints[_N_VARS] * ints[_STRIDE]


@njit(cache=True, nogil=True)
def _accumulate6(ints, vals, pw, j0, j1, n_cols, c, out, n_out):
    """Six outputs (columns c..c+5) over monomials j0..j1, in registers."""
    o0 = o1 = o2 = o3 = o4 = o5 = 0.0
    for j in range(j0, j1):
        f = _HEADER + 3 * j
        m = pw[ints[f]] * pw[ints[f + 1]] * pw[ints[f + 2]]
        r = j * n_cols + c
        o0 += vals[r] * m
        o1 += vals[r + 1] * m
        o2 += vals[r + 2] * m
        o3 += vals[r + 3] * m
        o4 += vals[r + 4] * m
        o5 += vals[r + 5] * m
    out[c] = o0
    if c + 1 < n_out:
        out[c + 1] = o1
    if c + 2 < n_out:
        out[c + 2] = o2
    if c + 3 < n_out:
        out[c + 3] = o3
    if c + 4 < n_out:
        out[c + 4] = o4
    if c + 5 < n_out:
        out[c + 5] = o5


@njit(cache=True, nogil=True, inline="always")
def eval_piece(ints, vals, x, piece, out, pw):
    """The polynomials of one piece (0 pre, 1 post) at ``x`` into ``out`` (overwritten)."""
    n_vars = ints[_N_VARS]
    stride = ints[_STRIDE]
    for v in range(n_vars):
        base = v * stride
        pw[base] = 1.0
        xv = x[v]
        for e in range(1, stride):
            pw[base + e] = pw[base + e - 1] * xv
    # pw[0] is the "1" that pads monomials of fewer than three variables; making
    # it 1 + 0 * alpha (exactly 1 for finite alpha, NaN otherwise) turns every
    # output non-finite when alpha is, since the piece choice depends on it.
    pw[0] = 1.0 + 0.0 * x[0]
    j0 = ints[_MONO_START + piece]
    j1 = ints[_MONO_START + piece + 1]
    n_cols = ints[_N_COLS]
    n_out = ints[_N_OUT]
    if n_cols == 6:  # the common case, kept free of the chunk loop (measured 30 % faster)
        _accumulate6(ints, vals, pw, j0, j1, 6, 0, out, n_out)
    else:
        for c in range(0, n_cols, 6):
            _accumulate6(ints, vals, pw, j0, j1, n_cols, c, out, n_out)


@njit(cache=True, nogil=True)
def blend_weight(alpha, alpha0, blend_width):
    """Weight of the post-stall piece in a C1 smoothstep blend of the given width (> 0)."""
    s = (alpha - alpha0) / blend_width + 0.5
    if s <= 0.0:
        return 0.0
    if s >= 1.0:
        return 1.0
    return s * s * (3.0 - 2.0 * s)  # NaN stays NaN


@njit(cache=True, nogil=True, inline="always")
def eval_coefficients(ints, vals, x, alpha0, blend_width, out, pw, tmp):
    """Piecewise table at ``x`` (``x[0]`` is alpha) into ``out`` (overwritten).

    Pre-stall piece for alpha <= alpha0, post-stall above; with
    ``blend_width`` > 0 a C1 blend inside alpha0 +- blend_width / 2. A
    non-finite alpha gives NaN in every output, never a number; another
    non-finite input makes the outputs that depend on it non-finite. ``pw`` is scratch of
    length :func:`scratch_size`; ``tmp`` has the length of ``out`` (used only
    inside a blend band).
    """
    alpha = x[0]
    if blend_width > 0.0 and abs(alpha - alpha0) < 0.5 * blend_width:
        _eval_blended(ints, vals, x, alpha0, blend_width, out, pw, tmp)
        return
    # one call site, so the piece evaluation inlines (measured 25 % faster than two)
    eval_piece(ints, vals, x, 0 if alpha <= alpha0 else 1, out, pw)


@njit(cache=True, nogil=True)
def _eval_blended(ints, vals, x, alpha0, blend_width, out, pw, tmp):
    w = blend_weight(x[0], alpha0, blend_width)
    eval_piece(ints, vals, x, 0, out, pw)
    eval_piece(ints, vals, x, 1, tmp, pw)
    for k in range(ints[_N_OUT]):
        out[k] = (1.0 - w) * out[k] + w * tmp[k]


@njit(cache=True, nogil=True)
def eval_batch(ints, vals, xs, piece, alpha0, blend_width, out):
    """Evaluate rows of ``xs`` (n, n_vars) into ``out`` (n, n_out).

    ``piece`` < 0 means piecewise (by alpha); 0 or 1 forces that piece.
    """
    pw = np.empty(scratch_size(ints))
    tmp = np.empty(ints[_N_OUT])
    if piece < 0 and blend_width > 0.0:
        for i in range(xs.shape[0]):
            eval_coefficients(ints, vals, xs[i], alpha0, blend_width, out[i], pw, tmp)
    elif piece < 0:  # the same as eval_coefficients without a blend, one call site
        for i in range(xs.shape[0]):
            x = xs[i]
            eval_piece(ints, vals, x, 0 if x[0] <= alpha0 else 1, out[i], pw)
    else:
        for i in range(xs.shape[0]):
            eval_piece(ints, vals, xs[i], piece, out[i], pw)


@njit(cache=True, nogil=True)
def eval_scalars(ints, vals, piece, alpha0, blend_width, out, x0, x1, x2, x3, x4, x5, x6, x7):
    """One state given as eight scalars (the first ``n_vars`` are used) into ``out``.

    Scalars in and a caller-made ``out`` keep a call from Python near 1.5 us
    (passing an array in and returning a new one cost about 1 us more).
    """
    x = np.empty(8)
    x[0] = x0
    x[1] = x1
    x[2] = x2
    x[3] = x3
    x[4] = x4
    x[5] = x5
    x[6] = x6
    x[7] = x7
    pw = np.empty(scratch_size(ints))
    if piece < 0:
        tmp = np.empty(ints[_N_OUT])
        eval_coefficients(ints, vals, x, alpha0, blend_width, out, pw, tmp)
    else:
        eval_piece(ints, vals, x, piece, out, pw)
