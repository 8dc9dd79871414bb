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
from numba import njit, uint64

from gtm_gym.aero.table import CoefficientTable

# Layout of the header of the packed ``ints`` array (read by compiled code here and by the
# symbolic model, gtm_gym.dynamics.symbolic): indices of its fields, then its length.
N_VARS, STRIDE, N_OUT, N_COLS = 0, 1, 2, 3
MONO_START = 4  # three entries: start of pre, start of post, end
HEADER_SIZE = 7
MAX_FACTORS = 3  # distinct variables per monomial; eq. 3 blocks use at most 3


def pack(table: CoefficientTable, stride: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Pack a table into (ints, vals) for :func:`eval_coefficients`.

    ``stride``: entries per variable in the power table (default: the highest
    exponent + 1); pass another table's stride to share its powers
    (:func:`eval_coefficients_powers`).

    ``ints`` = header, then three power-table indices per distinct monomial;
    ``vals`` = for each monomial a row of its coefficient in every output,
    padded to a multiple of six columns (the kernel keeps six accumulators
    in registers, which measured 3-4x faster than a sparse term list).
    Terms with the same output, piece and monomial are summed (the report
    splits one coefficient into blocks that share monomials).
    """
    n_vars = len(table.variables)
    needed = int(table.exponents.max()) + 1 if table.n_terms else 2
    if stride is None:
        stride = needed
    elif stride < needed:
        raise ValueError(f"stride {stride} is below the table's highest exponent + 1 ({needed})")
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
    return int(ints[N_OUT])


def power_stride(ints: np.ndarray) -> int:
    """Entries per variable in the power table of a packed table (see :func:`pack`)."""
    return int(ints[STRIDE])


@njit(cache=True, nogil=True)
def scratch_size(ints: np.ndarray) -> int:
    """Length of the ``pw`` scratch array :func:`eval_piece` needs."""
    return ints[N_VARS] * ints[STRIDE]


# Indices are cast to unsigned before indexing: numba then skips the negative-index
# wrap-around it adds to every signed index (measured 30 % faster, identical results).
_u = uint64


@njit(cache=True, nogil=True)
def _accumulate6(ints, vals, pw, j0, j1, n_cols, c, out, n_out):
    """Six outputs (columns c..c+5) over monomials j0..j1, in registers."""
    o0 = o1 = o2 = o3 = o4 = o5 = 0.0
    for j in range(j0, j1):
        f = HEADER_SIZE + 3 * j
        m = pw[_u(ints[_u(f)])] * pw[_u(ints[_u(f + 1)])] * pw[_u(ints[_u(f + 2)])]
        r = j * n_cols + c
        o0 += vals[_u(r)] * m
        o1 += vals[_u(r + 1)] * m
        o2 += vals[_u(r + 2)] * m
        o3 += vals[_u(r + 3)] * m
        o4 += vals[_u(r + 4)] * m
        o5 += vals[_u(r + 5)] * m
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


@njit(cache=True, nogil=True)
def _accumulate12(ints, vals, pw, j0, j1, out, n_out):
    """Twelve outputs over monomials j0..j1 in one pass (a table of 7-12 outputs, e.g. the
    nine rate derivatives: measured 3x faster than two passes of six)."""
    o0 = o1 = o2 = o3 = o4 = o5 = o6 = o7 = o8 = o9 = o10 = o11 = 0.0
    for j in range(j0, j1):
        f = HEADER_SIZE + 3 * j
        m = pw[_u(ints[_u(f)])] * pw[_u(ints[_u(f + 1)])] * pw[_u(ints[_u(f + 2)])]
        r = j * 12
        o0 += vals[_u(r)] * m
        o1 += vals[_u(r + 1)] * m
        o2 += vals[_u(r + 2)] * m
        o3 += vals[_u(r + 3)] * m
        o4 += vals[_u(r + 4)] * m
        o5 += vals[_u(r + 5)] * m
        o6 += vals[_u(r + 6)] * m
        o7 += vals[_u(r + 7)] * m
        o8 += vals[_u(r + 8)] * m
        o9 += vals[_u(r + 9)] * m
        o10 += vals[_u(r + 10)] * m
        o11 += vals[_u(r + 11)] * m
    out[0] = o0
    out[1] = o1
    out[2] = o2
    out[3] = o3
    out[4] = o4
    out[5] = o5
    out[6] = o6
    if n_out > 7:
        out[7] = o7
    if n_out > 8:
        out[8] = o8
    if n_out > 9:
        out[9] = o9
    if n_out > 10:
        out[10] = o10
    if n_out > 11:
        out[11] = o11


@njit(cache=True, nogil=True, inline="always")
def fill_powers(ints, x, pw):
    """The power table ``pw[v * stride + e] = x[v] ** e`` of a state, for this table's layout."""
    n_vars = ints[N_VARS]
    stride = ints[STRIDE]
    for v in range(n_vars):
        base = v * stride
        pw[_u(base)] = 1.0
        xv = x[_u(v)]
        for e in range(1, stride):
            pw[_u(base + e)] = pw[_u(base + e - 1)] * xv
    # pw[0] is the "1" that pads monomials of fewer than three variables; making
    # it 1 + 0 * alpha (exactly 1 for finite alpha, NaN otherwise) turns every
    # output non-finite when alpha is, since the piece choice depends on it.
    pw[0] = 1.0 + 0.0 * x[0]


@njit(cache=True, nogil=True, inline="always")
def eval_piece_powers(ints, vals, piece, out, pw):
    """One piece (0 pre, 1 post) from a filled power table into ``out`` (overwritten)."""
    j0 = ints[MONO_START + piece]
    j1 = ints[MONO_START + piece + 1]
    n_cols = ints[N_COLS]
    n_out = ints[N_OUT]
    if n_cols == 6:  # the common case, kept free of the chunk loop (measured 30 % faster)
        _accumulate6(ints, vals, pw, j0, j1, 6, 0, out, n_out)
    elif n_cols == 12:  # the rate-derivative tables
        _accumulate12(ints, vals, pw, j0, j1, out, n_out)
    else:
        for c in range(0, n_cols, 6):
            _accumulate6(ints, vals, pw, j0, j1, n_cols, c, out, n_out)


@njit(cache=True, nogil=True, inline="always")
def eval_piece(ints, vals, x, piece, out, pw):
    """The polynomials of one piece (0 pre, 1 post) at ``x`` into ``out`` (overwritten)."""
    fill_powers(ints, x, pw)
    eval_piece_powers(ints, vals, piece, out, pw)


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
    fill_powers(ints, x, pw)
    eval_coefficients_powers(ints, vals, x[0], alpha0, blend_width, out, pw, tmp)


@njit(cache=True, nogil=True, inline="always")
def eval_coefficients_powers(ints, vals, alpha, alpha0, blend_width, out, pw, tmp):
    """:func:`eval_coefficients` from the power table ``pw`` already filled at the state.

    For a second table at the same state (the rate derivatives after the
    coefficients): it must have the same variables and stride (``pack(...,
    stride=...)``), so the powers are shared rather than recomputed.
    """
    if blend_width > 0.0 and abs(alpha - alpha0) < 0.5 * blend_width:
        _eval_blended(ints, vals, alpha, alpha0, blend_width, out, pw, tmp)
        return
    # one call site, so the piece evaluation inlines (measured 25 % faster than two)
    eval_piece_powers(ints, vals, 0 if alpha <= alpha0 else 1, out, pw)


@njit(cache=True, nogil=True)
def _eval_blended(ints, vals, alpha, alpha0, blend_width, out, pw, tmp):
    w = blend_weight(alpha, alpha0, blend_width)
    eval_piece_powers(ints, vals, 0, out, pw)
    eval_piece_powers(ints, vals, 1, tmp, pw)
    for k in range(ints[N_OUT]):
        out[k] = (1.0 - w) * out[k] + w * tmp[k]


@njit(cache=True, nogil=True)
def eval_batch(ints, vals, xs, piece, alpha0, blend_width, out):
    """Evaluate rows of ``xs`` (n, n_vars) into ``out`` (n, n_out).

    ``piece`` < 0 means piecewise (by alpha); 0 or 1 forces that piece.
    """
    pw = np.empty(scratch_size(ints))
    tmp = np.empty(ints[N_OUT])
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
        tmp = np.empty(ints[N_OUT])
        eval_coefficients(ints, vals, x, alpha0, blend_width, out, pw, tmp)
    else:
        eval_piece(ints, vals, x, piece, out, pw)
