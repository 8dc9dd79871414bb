"""The GTMpw listing reader: agreement with an independent evaluation, layouts, bad files."""

from __future__ import annotations

import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from gtmpw_util import (
    FILES,
    HEADER,
    LETTER_OUTPUT,
    OUTPUT_ORDER,
    SUMS,
    assert_tables_equal,
    copy_listing,
    oracle_coefficients,
    read_oracle,
    reference,
    write_listing,
)

from gtm_gym.aero import AeroModel, TableFormatError, from_gtmpw
from gtm_gym.aero.gtmpw import GtmpwWarning, parse_gtmpw
from gtm_gym.aero.table import FULL_OUTPUTS, FULL_VARIABLES

VERSIONS = ("v1", "v2")
# Rates up to 1.5x the wind-tunnel envelope of MODEL_NOTES §6.
RATE_MAX = {"phat": 1.5 * 0.107, "qhat": 1.5 * 0.0075, "rhat": 1.5 * 0.112}
# Tolerance of the model-vs-oracle comparison, relative to S = sum_i |c_i prod x^e| (the
# sum of the absolute values of the terms). Both sides add the same <= 130 terms per
# coefficient in float64 but in a different order and with different powers (numpy
# ``**`` vs repeated multiplication), so each has a rounding error of at most about
# (n_terms + degree) * eps * S ~ 140 * 1.1e-16 * S = 1.6e-14 * S. 1e-12 * max(1, S) is
# ~60x that bound, while a wrong or missing term changes the result by about
# |c| prod x^e, i.e. by >= 1e-5 relative to the term (5 printed digits); the exact
# term-by-term test below covers terms too small to show up in an evaluation.
RTOL = 1e-12


def sample(alpha0: float, n: int = 20000, seed: int = 1):
    """Random states over a wide range (beyond the envelope), plus alpha0 and its neighbours."""
    rng = np.random.default_rng(seed)
    d = math.radians
    alpha = rng.uniform(d(-10), d(90), n)
    alpha[:3] = [alpha0, np.nextafter(alpha0, -1.0), np.nextafter(alpha0, 1.0)]
    x = [alpha, rng.uniform(d(-50), d(50), n)]
    x += [rng.uniform(d(-35), d(35), n) for _ in ("xi", "eta", "zeta")]
    x += [rng.uniform(-RATE_MAX[v], RATE_MAX[v], n) for v in ("phat", "qhat", "rhat")]
    return tuple(x)


def relative_error(got: np.ndarray, want: np.ndarray, scale: np.ndarray) -> float:
    return float(np.max(np.abs(got - want) / np.maximum(1.0, scale)))


# ------------------------------------------------------------------ reference files
@pytest.fixture(scope="module", params=VERSIONS)
def ref(request):
    folder = reference(request.param)
    alpha0, polys = read_oracle(folder)
    return folder, alpha0, polys, from_gtmpw(folder)


def test_reference_holds_exactly_the_summed_blocks(ref):
    # The README's sums use 36 of the 48 (output, block) combinations; the files hold
    # exactly those (no Cx.phat & co.), each with a pre and a post piece.
    _, _, polys, _ = ref
    want = {(o, b, k) for o, blocks in SUMS.items() for b in blocks for k in (1, 2)}
    assert set(polys) == want


def test_alpha0(ref):
    _, alpha0, _, model = ref
    assert model.alpha0 == alpha0
    assert math.degrees(model.alpha0) == pytest.approx(16.111, abs=1e-3)


def test_table_equals_listing_term_by_term(ref):
    _, _, polys, model = ref
    table = model.table
    n = 0
    for (letter, block, k), poly in polys.items():
        rows = np.flatnonzero(np.array([s == poly["line"] for s in table.source]))
        assert len(rows) == len(poly["terms"]), poly["line"]
        for row, (value, exps) in zip(rows, poly["terms"], strict=True):
            assert table.outputs[table.output[row]] == LETTER_OUTPUT[letter]
            assert table.piece[row] == k - 1
            assert table.block[row] == block
            assert table.value[row] == value  # exact: same decimal text, same float
            assert tuple(table.exponents[row]) == exps
        n += len(rows)
    assert n == table.n_terms


@pytest.mark.parametrize("method, k", [("coefficients_pre", 1), ("coefficients_post", 2)])
def test_pieces_agree_with_independent_evaluation(ref, method, k):
    _, alpha0, polys, model = ref
    x = sample(alpha0)
    want, scale = oracle_coefficients(polys, x, k)
    got = getattr(model, method)(*x)
    err = relative_error(got, want, scale)
    assert err <= RTOL, f"max relative error {err:.3g}"


def test_piecewise_agrees_with_independent_evaluation(ref):
    _, alpha0, polys, model = ref
    x = sample(alpha0, seed=2)
    pre, scale_pre = oracle_coefficients(polys, x, 1)
    post, scale_post = oracle_coefficients(polys, x, 2)
    is_pre = (x[0] <= alpha0)[:, None]  # GTMpw: ift(alpha <= alpha0, C1, C2)
    want = np.where(is_pre, pre, post)
    scale = np.where(is_pre, scale_pre, scale_post)
    got = model.coefficients(*x)
    err = relative_error(got, want, scale)
    assert err <= RTOL, f"max relative error {err:.3g}"
    # the boundary itself: alpha0 and the float below are pre, the next float up is post
    edge = tuple(v[:3] for v in x)
    want_edge = np.where(
        [[True], [True], [False]],
        *(f(*edge) for f in (model.coefficients_pre, model.coefficients_post)),
    )
    np.testing.assert_array_equal(got[:3], want_edge)
    # scalar fast path
    one = model.coefficients(*(float(v[5]) for v in x))
    assert relative_error(one, want[5], scale[5]) <= RTOL


def test_degrees(ref):
    folder, _, _, model = ref
    assert model.table.max_degree == {"v1": 3, "v2": 4}[folder.name]


# ---------------------------------------------------------------------- layouts
@pytest.mark.parametrize("version", VERSIONS)
def test_layouts_parse_equal(tmp_path, version):
    src = reference(version)
    want = parse_gtmpw(src)
    copy_listing(src, tmp_path / "gtmpw2018" / "private")
    copy_listing(src, tmp_path / "gtmpw2019" / "+aero" / "+pkg" / "private")
    copy_listing(src, tmp_path / "flat")
    for root in ("gtmpw2018", "gtmpw2019", "flat"):
        assert_tables_equal(parse_gtmpw(tmp_path / root), want)
    assert_tables_equal(parse_gtmpw(str(tmp_path / "flat" / FILES[1])), want)  # a file: its folder


def test_ambiguous_layout(tmp_path):
    write_listing(tmp_path / "private")
    write_listing(tmp_path / "+aero" / "+pkg" / "private")
    with pytest.raises(TableFormatError, match="ambiguous"):
        parse_gtmpw(tmp_path)


def test_missing_file(tmp_path):
    write_listing(tmp_path / "private")
    (tmp_path / "private" / FILES[1]).unlink()
    with pytest.raises(TableFormatError, match=r"private/fullenvelope_yln\.m: missing"):
        parse_gtmpw(tmp_path)
    (tmp_path / "empty").mkdir()
    with pytest.raises(TableFormatError) as e:
        parse_gtmpw(tmp_path / "empty")
    assert f"{FILES[0]} and {FILES[1]}" in str(e.value)
    assert "+aero/+pkg/private (GTMpw 2019 layout)" in str(e.value)
    with pytest.raises(TableFormatError, match="no such file"):
        parse_gtmpw(tmp_path / "does-not-exist")


# -------------------------------------------------------------- synthetic listings
def poly_line(folder: Path, name: str, file: str = FILES[0]) -> int:
    lines = (folder / file).read_text().splitlines()
    return next(i for i, line in enumerate(lines, start=1) if line.startswith(f"{name} = "))


def test_synthetic_any_degree_and_sums(tmp_path):
    write_listing(
        tmp_path,
        {
            "Cx.alpha1": "- 1.5000e+00 + 2.0000e+00.*alpha.^7.*beta",
            "Cx.qhat1": "3.0000e+00.*qhat.^2",
            "Cn.rhat2": "- 4.0000e+00.*alpha.*rhat.^3",
        },
    )
    model = from_gtmpw(tmp_path)
    assert model.table.max_degree == 8
    assert model.alpha0 == 0.25
    a, b, q, r = 0.2, 0.3, 0.01, 0.05
    c = model.coefficients_pre(a, b, 0.0, 0.0, 0.0, 0.0, q, 0.0)
    # C_X = Cx.alpha1 + beta1 + xi1 + eta1 + zeta1 (0.001 each) + qhat1
    assert c[0] == pytest.approx(-1.5 + 2 * a**7 * b + 4 * 0.001 + 3 * q**2, rel=1e-14)
    c = model.coefficients_post(a, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, r)
    assert c[5] == pytest.approx(5 * 0.006 * 2 - 4 * a * r**3, rel=1e-14)


def test_matlab_variants(tmp_path):
    """Continuations, CRLF, tabs, a term without coefficient, '+ -', '1.*x' parse as MATLAB."""
    plain = write_listing(
        tmp_path / "plain",
        {"Cx.alpha1": "1.0000e+00 - 2.0000e+00.*alpha - 3.0000e+00.*beta.^2 + 1.0000e+00.*xi"},
    )
    odd = write_listing(
        tmp_path / "odd",
        {"Cx.alpha1": "1. + -2e0 .* alpha ... a comment\n\t- 3.0000E+00.*beta.^2 + xi"},
    )
    xzm = odd / FILES[0]
    xzm.write_bytes(xzm.read_bytes().replace(b"\n", b"\r\n"))
    a, b = parse_gtmpw(plain), parse_gtmpw(odd)
    assert_tables_equal(a, b, sources=False)


def test_excluded_blocks_are_not_summed(tmp_path):
    # GTMpw never calls e.g. Cx.phat1 (fullenvelope.m sums fixed blocks); such a
    # polynomial must be parsed but not added to C_X.
    base = from_gtmpw(write_listing(tmp_path / "base"))
    extra = {
        FILES[0]: [f"Cx.phat1 = {HEADER} 5.0000e+00 + 1.0000e+00.*phat ;"],
        FILES[1]: [
            f"Cl.qhat2 = {HEADER} 7.0000e+00 ;",
            f"Cy.alpha1 = {HEADER} 9.0000e+00 ;",
        ],
    }
    folder = write_listing(tmp_path / "extra", extra=extra)
    with pytest.warns(GtmpwWarning) as record:
        table = parse_gtmpw(folder)
    messages = [str(w.message) for w in record]
    assert len(messages) == 3
    assert any("Cx.phat1 ignored" in m and f"{FILES[0]}:" in m for m in messages)
    assert_tables_equal(table, base.table)
    x = sample(0.25, n=200)
    np.testing.assert_array_equal(AeroModel(table).coefficients(*x), base.coefficients(*x))
    # a malformed excluded polynomial is still an error
    extra[FILES[0]] = [f"Cx.phat1 = {HEADER} 5.0000e+00 + 1.0000e+00.*phot ;"]
    folder = write_listing(tmp_path / "bad", extra=extra)
    with pytest.raises(TableFormatError, match="unknown variable 'phot'"):
        parse_gtmpw(folder)


# ---------------------------------------------------------------------- bad files
def edited(tmp_path: Path, name: str, old: str, new: str, file: str = FILES[0]) -> tuple[Path, int]:
    """A reference-free listing with the first ``old`` on polynomial ``name`` replaced."""
    folder = write_listing(
        tmp_path,
        {"Cx.beta1": "1.0000e-02 - 5.0000e-02.*alpha + 3.0000e-03.*alpha.^2.*beta"},
    )
    line = poly_line(folder, name, file)
    lines = (folder / file).read_text().split("\n")
    assert old in lines[line - 1]
    lines[line - 1] = lines[line - 1].replace(old, new, 1)
    (folder / file).write_text("\n".join(lines))
    return folder, line


BAD_TERMS = [
    (".*alpha.^2", ".*alfa.^2", "unknown variable 'alfa'"),
    (".*alpha.^2", ".*alpha.^2 # x", "unexpected character '#'"),
    (" - 5.0000e-02.*alpha", " - 5.0000e-02 alpha", "expected '.*', '+', '-' or ';', got 'alpha'"),
    (".*alpha.^2", ".*alpha.^2.5", "must be a non-negative integer, got '2.5'"),
    (".*alpha.^2", ".*alpha.^-2", "must be a non-negative integer, got '-'"),
    (".*alpha.^2", "*alpha.^2", "only element-wise"),
    (".*alpha.^2", ".*.*alpha.^2", "expected a variable, got '.*'"),
    ("3.0000e-03", "3.0x00e-03", "got 'x00e'"),
    ("3.0000e-03", "3.2000e", "malformed number"),
    ("3.0000e-03", "", "expected a coefficient or a variable, got '.*'"),
    (" ;", "", "missing ';'"),
    (" ;", " ; 1", "expected end of line after ';'"),
    ("Cx.beta1", "Cq.beta1", "unknown output 'Cq'"),
    ("Cx.beta1", "Cx.gamma1", "unknown block 'gamma'"),
    ("Cx.beta1", "Cx.beta3", "piece must be 1"),
    ("alpha,beta,xi", "alpha,xi,beta", "parameter list must be"),
]


@pytest.mark.parametrize("old, new, message", BAD_TERMS)
def test_bad_line(tmp_path, old, new, message):
    folder, line = edited(tmp_path, "Cx.beta1", old, new)
    with pytest.raises(TableFormatError, match=re.escape(message)) as e:
        parse_gtmpw(folder)
    assert str(e.value).startswith(f"{folder / FILES[0]}:{line}: ")


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("fraction", [0.1, 0.5, 0.93, 0.9999])
def test_truncated_in_a_line(tmp_path, version, fraction):
    folder = copy_listing(reference(version), tmp_path)
    text = (folder / FILES[1]).read_text()
    lines = text.splitlines(keepends=True)
    polys = [i for i, s in enumerate(lines) if s.startswith("C")]
    i = polys[int(fraction * (len(polys) - 1))]
    cut = sum(map(len, lines[:i])) + int(fraction * len(lines[i].rstrip(" ;\n")))
    (folder / FILES[1]).write_text(text[:cut])
    with pytest.raises(TableFormatError) as e:
        parse_gtmpw(folder)
    assert str(e.value).startswith(f"{folder / FILES[1]}:{i + 1}: "), str(e.value)


@pytest.mark.parametrize("version", VERSIONS)
def test_truncated_at_a_line_end(tmp_path, version):
    folder = copy_listing(reference(version), tmp_path)
    lines = (folder / FILES[0]).read_text().splitlines(keepends=True)
    (folder / FILES[0]).write_text("".join(lines[:-3]))  # drops Cm.qhat1 and Cm.qhat2
    with pytest.raises(TableFormatError) as e:
        parse_gtmpw(folder)
    msg = str(e.value)
    assert msg.startswith(f"{folder / FILES[0]}:{len(lines) - 3}: "), msg
    assert "missing: Cm.qhat1, Cm.qhat2" in msg


def test_missing_alpha0(tmp_path):
    folder = write_listing(tmp_path)
    path = folder / FILES[1]
    lines = path.read_text().splitlines()
    path.write_text("\n".join(s for s in lines if not s.startswith("alpha0")) + "\n")
    with pytest.raises(TableFormatError, match=r"without an 'alpha0 = <rad>;' line") as e:
        parse_gtmpw(folder)
    assert str(e.value).startswith(f"{path}:{len(lines) - 1}: ")


def test_alpha0_mismatch_and_repeat(tmp_path):
    folder = write_listing(tmp_path)
    path = folder / FILES[1]
    path.write_text(path.read_text().replace("alpha0 = 2.5000e-01", "alpha0 = 2.6000e-01"))
    with pytest.raises(TableFormatError, match=rf"{FILES[1]}:4: alpha0 = 0.26 differs"):
        parse_gtmpw(folder)
    path.write_text(
        path.read_text().replace("alpha0 = 2.6000e-01;", "alpha0 = 0.25;\n\n%\nalpha0 = 0.25;")
    )
    with pytest.raises(
        TableFormatError, match=rf"{FILES[1]}:7: alpha0 set twice \(first on line 4\)"
    ):
        parse_gtmpw(folder)


def test_duplicate_polynomial(tmp_path):
    folder = write_listing(tmp_path)
    line = poly_line(folder, "Cz.eta2")
    text = (folder / FILES[0]).read_text().splitlines()[line - 1]
    (folder / FILES[1]).write_text((folder / FILES[1]).read_text() + text + "\n")
    n = len((folder / FILES[1]).read_text().splitlines())
    with pytest.raises(TableFormatError, match="duplicate polynomial Cz.eta2") as e:
        parse_gtmpw(folder)
    assert str(e.value).startswith(f"{folder / FILES[1]}:{n}: ")
    assert f"(first at {FILES[0]}:{line})" in str(e.value)


def test_unexpected_statement(tmp_path):
    folder = write_listing(tmp_path, extra={FILES[0]: ["ift = @(c, t, e) t.*c + e.*(1-c);"]})
    n = len((folder / FILES[0]).read_text().splitlines())
    with pytest.raises(TableFormatError, match=rf"{FILES[0]}:{n}: expected 'alpha0"):
        parse_gtmpw(folder)


def test_not_utf8(tmp_path):
    folder = write_listing(tmp_path)
    path = folder / FILES[0]
    path.write_bytes(path.read_bytes().replace(b"synthetic", b"synth\xe9tic"))
    with pytest.raises(TableFormatError, match=rf"{FILES[0]}:1: not UTF-8"):
        parse_gtmpw(folder)


def test_table_round_trips_through_csv(tmp_path):
    from gtm_gym.aero.table import read_csv

    table = parse_gtmpw(write_listing(tmp_path / "l", {"Cy.beta2": "- 1.2345e-03.*beta.^3"}))
    table.save(tmp_path / "t.csv")
    assert_tables_equal(read_csv(tmp_path / "t.csv", FULL_VARIABLES, FULL_OUTPUTS), table)


def test_no_warnings_on_reference(ref):
    folder = ref[0]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parse_gtmpw(folder)


def test_output_order_matches_package():
    assert tuple(LETTER_OUTPUT[o] for o in OUTPUT_ORDER) == FULL_OUTPUTS
