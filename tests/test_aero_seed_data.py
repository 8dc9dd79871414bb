"""Checks of the aerodynamic seed data files against the printed report.

The data files transcribe Cunis, Burlion, Condomines (2018), "Piecewise Polynomial Model of the
Aerodynamic Coefficients of the Generic Transport Model and its Equations of Motion",
hal-01808649v1: eqs. 5-76 (6-DoF model) into gtm_gym/aero/data/seed.csv and eqs. 96-101
(longitudinal model) into gtm_gym/aero/data/seed_longitudinal.csv, with the errata of
MODEL_NOTES.md section 1 applied.

Every expected number below was read off the printed report by hand, so a reviewer can check
each one against the PDF. This module deliberately imports nothing from gtm_gym.
"""

import csv
import math
import re
from collections import Counter
from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parents[1] / "gtm_gym" / "aero" / "data"
SEED = DATA / "seed.csv"
SEED_LONG = DATA / "seed_longitudinal.csv"

VARS6 = ("alpha", "beta", "xi", "eta", "zeta", "phat", "qhat", "rhat")
VARS2 = ("alpha", "eta")
HEADER6 = ["output", "piece", "block", *VARS6, "value", "equation"]
HEADER2 = ["output", "piece", "block", *VARS2, "value", "equation"]


def _read(path):
    with open(path, newline="", encoding="utf-8") as f:
        lines = f.read().splitlines()
    comments = [ln for ln in lines if ln.startswith("#")]
    body = [ln for ln in lines if not ln.startswith("#")]
    reader = csv.reader(body)
    header = next(reader)
    rows = [dict(zip(header, r, strict=True)) for r in reader]
    return comments, header, rows


COMMENTS6, HEAD6, ROWS6 = _read(SEED)
COMMENTS2, HEAD2, ROWS2 = _read(SEED_LONG)


def _exps(row, names):
    return tuple(int(row[v]) for v in names)


def _eq_rows(rows, eq, piece=None):
    return [r for r in rows if int(r["equation"]) == eq and (piece is None or r["piece"] == piece)]


def _eval(rows, names, point):
    total = 0.0
    for r in rows:
        term = float(r["value"])
        for v, e in zip(names, _exps(r, names), strict=True):
            term *= point[v] ** e
        total += term
    return total


# --------------------------------------------------------------------------------------------
# File format
# --------------------------------------------------------------------------------------------


def test_headers_and_comments():
    assert HEAD6 == HEADER6
    assert HEAD2 == HEADER2
    assert "# alpha0_deg: 16.111" in COMMENTS6  # eq. 2
    assert "# alpha0_deg: 16.634" in COMMENTS2  # eqs. 96, 98, 100
    assert any("hal-01808649v1" in c for c in COMMENTS6)
    assert any("hal-01808649v1" in c for c in COMMENTS2)


def test_no_blank_or_malformed_rows():
    for r in ROWS6:
        assert r["output"] in {"X", "Y", "Z", "l", "m", "n"}
        assert r["piece"] in {"pre", "post"}
        assert r["block"] in VARS6
        assert all(int(r[v]) >= 0 for v in VARS6)
        assert 5 <= int(r["equation"]) <= 76
    for r in ROWS2:
        assert r["output"] in {"L", "D", "m"}
        assert r["piece"] in {"pre", "post", "all"}
        assert r["block"] in VARS2
        assert all(int(r[v]) >= 0 for v in VARS2)
        assert 96 <= int(r["equation"]) <= 101


def test_value_format_as_printed():
    # The report prints every decimal with exactly 3 decimals; integers (errata, eqs. 68-76) plain.
    pat = re.compile(r"-?(0|[1-9]\d*)(\.\d{3})?")
    for r in ROWS6 + ROWS2:
        if r["value"] == "0.0":  # eq. 97's printed -0.000
            assert int(r["equation"]) == 97
            continue
        assert pat.fullmatch(r["value"]), r
        assert float(r["value"]) != 0.0, r


def test_no_duplicate_monomials_within_an_equation():
    seen = Counter((r["equation"], r["piece"], _exps(r, VARS6)) for r in ROWS6)
    assert max(seen.values()) == 1
    seen2 = Counter((r["equation"], r["piece"], _exps(r, VARS2)) for r in ROWS2)
    assert max(seen2.values()) == 1


def test_all_polynomials_are_at_most_cubic():
    assert all(sum(_exps(r, VARS6)) <= 3 for r in ROWS6)
    assert all(sum(_exps(r, VARS2)) <= 3 for r in ROWS2)


# --------------------------------------------------------------------------------------------
# Row counts (counted by hand in the printed report)
# --------------------------------------------------------------------------------------------


def test_total_row_count():
    # MODEL_NOTES section 1: 505 printed terms in eqs. 5-76 (492 + 13 garbled/typo).
    assert len(ROWS6) == 505
    assert Counter(r["piece"] for r in ROWS6) == {"pre": 252, "post": 253}
    # eqs. 96-101: 3 x (4 + 4) alpha terms + 3 x 10 eta terms.
    assert len(ROWS2) == 54


HAND_COUNTS6 = {
    5: 4,  # C_X,alpha^pre
    8: 7,  # C_X,beta^pre
    14: 5,  # C_X,xi^pre
    22: 15,  # C_Z,eta^pre
    24: 16,  # C_m,eta^pre (longest)
    29: 9,  # C_l,zeta^pre
    33: 6,  # C_l,p^pre
    37: 10,  # C_m,q^pre
    43: 4,  # C_m,alpha^post
    47: 3,  # C_l,beta^post
    58: 14,  # C_Z,eta^post
    60: 12,  # C_m,eta^post
    67: 9,  # C_n,zeta^post
    73: 10,  # C_m,q^post
    75: 6,  # C_l,r^post
}


@pytest.mark.parametrize("eq,count", sorted(HAND_COUNTS6.items()))
def test_row_count_per_equation(eq, count):
    assert len(_eq_rows(ROWS6, eq)) == count


def test_every_equation_present():
    assert {int(r["equation"]) for r in ROWS6} == set(range(5, 77))
    assert {int(r["equation"]) for r in ROWS2} == set(range(96, 102))


@pytest.mark.parametrize(
    "eq,piece,count",
    [
        (96, "pre", 4),
        (96, "post", 4),
        (97, "all", 10),
        (98, "pre", 4),
        (98, "post", 4),
        (99, "all", 10),
        (100, "pre", 4),
        (100, "post", 4),
        (101, "all", 10),
    ],
)
def test_longitudinal_row_counts(eq, piece, count):
    rows = _eq_rows(ROWS2, eq)
    assert {r["piece"] for r in rows} == ({"all"} if piece == "all" else {"pre", "post"})
    assert len(_eq_rows(ROWS2, eq, piece)) == count


# --------------------------------------------------------------------------------------------
# Structure: equation numbering and function signatures (eqs. 3, 4)
# --------------------------------------------------------------------------------------------

# Printed order of the pre-stall equations 5-40; the post-stall ones 41-76 repeat it (+36).
PRINTED_ORDER = (
    [(o, "alpha") for o in "XZm"]
    + [(o, "beta") for o in "XYZlmn"]
    + [(o, "xi") for o in "XYZlmn"]
    + [(o, "eta") for o in "XYZlmn"]
    + [(o, "zeta") for o in "XYZlmn"]
    + [(o, "phat") for o in "Yln"]
    + [(o, "qhat") for o in "XZm"]
    + [(o, "rhat") for o in "Yln"]
)


def test_equation_numbers_map_to_output_piece_block():
    assert len(PRINTED_ORDER) == 36
    expected = {}
    for i, (out, blk) in enumerate(PRINTED_ORDER):
        expected[5 + i] = (out, "pre", blk)
        expected[41 + i] = (out, "post", blk)
    for r in ROWS6:
        assert (r["output"], r["piece"], r["block"]) == expected[int(r["equation"])], r


def test_blocks_zero_by_definition_are_absent():
    present = {(r["output"], r["block"]) for r in ROWS6}
    for out in "Yln":
        assert (out, "alpha") not in present  # zero by definition
        assert (out, "qhat") not in present  # no GTM data
    for out in "XZm":
        assert (out, "phat") not in present
        assert (out, "rhat") not in present


SIGNATURE = {  # eq. 3
    "alpha": {"alpha"},
    "beta": {"alpha", "beta"},
    "xi": {"alpha", "beta", "xi"},
    "eta": {"alpha", "beta", "eta"},
    "zeta": {"alpha", "beta", "zeta"},
    "phat": {"alpha", "phat"},
    "qhat": {"alpha", "qhat"},
    "rhat": {"alpha", "rhat"},
}


def test_blocks_use_only_their_signature_variables():
    for r in ROWS6:
        used = {v for v in VARS6 if int(r[v]) > 0}
        assert used <= SIGNATURE[r["block"]], r
    for r in ROWS2:
        used = {v for v in VARS2 if int(r[v]) > 0}
        assert used <= ({"alpha"} if r["block"] == "alpha" else {"alpha", "eta"}), r


def test_rate_blocks_p_r_always_contain_their_rate():
    # Every printed term of eqs. 32-34, 38-40, 68-70, 74-76 contains p_hat (resp. r_hat).
    for r in ROWS6:
        if r["block"] in ("phat", "rhat"):
            assert int(r[r["block"]]) >= 1, r


def test_q_blocks_alpha_only_terms():
    # The q blocks (eqs. 35-37, 71-73) also print alpha-only terms (as C_q(alpha, q) allows);
    # every other term contains q_hat. Counted by hand:
    alpha_only = {35: 2, 36: 3, 37: 4, 71: 4, 72: 4, 73: 4}
    for eq, n in alpha_only.items():
        rows = _eq_rows(ROWS6, eq)
        assert sum(int(r["qhat"]) == 0 for r in rows) == n
        for r in rows:
            if int(r["qhat"]) == 0:
                assert _exps(r, VARS6)[1:] == (0,) * 7


# The eta blocks of C_Y, C_l, C_n (eqs. 21, 23, 25, 57, 59, 61) print no eta term at all: each is
# the exact negative of the beta-only terms of the xi block of the same output and piece
# (eqs. 15, 17, 19, 51, 53, 55), so those terms cancel in the sum of eq. 3 / eq. 4.
ETA_WITHOUT_ETA = {21: 15, 23: 17, 25: 19, 57: 51, 59: 53, 61: 55}


def test_every_block_contains_its_own_variable_somewhere():
    for eq in range(5, 77):
        rows = _eq_rows(ROWS6, eq)
        blk = rows[0]["block"]
        if blk == "alpha":
            continue
        has_own = any(int(r[blk]) >= 1 for r in rows)
        assert has_own == (eq not in ETA_WITHOUT_ETA), eq
    for r in ROWS2:
        if r["block"] == "alpha":
            assert int(r["eta"]) == 0


@pytest.mark.parametrize("eta_eq,xi_eq", sorted(ETA_WITHOUT_ETA.items()))
def test_eta_blocks_without_eta_cancel_xi_beta_terms(eta_eq, xi_eq):
    eta_terms = {_exps(r, VARS6): r["value"] for r in _eq_rows(ROWS6, eta_eq)}
    xi_beta_terms = {
        _exps(r, VARS6): r["value"] for r in _eq_rows(ROWS6, xi_eq) if int(r["xi"]) == 0
    }
    assert set(eta_terms) == set(xi_beta_terms)
    for k, v in eta_terms.items():
        assert float(v) == -float(xi_beta_terms[k])


def test_longitudinal_eta_blocks_have_own_variable_somewhere():
    for eq in (97, 99, 101):
        assert any(int(r["eta"]) >= 1 for r in _eq_rows(ROWS2, eq))


# --------------------------------------------------------------------------------------------
# Errata (MODEL_NOTES section 1)
# --------------------------------------------------------------------------------------------

# (equation, printed text, exponents (alpha, beta, xi, eta, zeta, p, q, r), corrected value)
ERRATA = [
    (33, "-988.450 p^3", (0, 0, 0, 0, 0, 3, 0, 0), -988450),
    (35, "440.640 q^2", (0, 0, 0, 0, 0, 0, 2, 0), 440640),
    (35, "2.281.300 a q^2", (1, 0, 0, 0, 0, 0, 2, 0), 2281300),
    (35, "-1.043.400 q^3", (0, 0, 0, 0, 0, 0, 3, 0), -1043400),
    (36, "4.243.400 q^2", (0, 0, 0, 0, 0, 0, 2, 0), 4243400),
    (36, "-15.335.000 a q^2", (1, 0, 0, 0, 0, 0, 2, 0), -15335000),
    (36, "-166.980 q^3", (0, 0, 0, 0, 0, 0, 3, 0), -166980),
    (37, "1.792.400 q^2", (0, 0, 0, 0, 0, 0, 2, 0), 1792400),
    (37, "7.267.100 a q^2", (1, 0, 0, 0, 0, 0, 2, 0), 7267100),
    (37, "-2.980.200.000 q^3", (0, 0, 0, 0, 0, 0, 3, 0), -2980200000),
    (38, "10.357 r^3", (0, 0, 0, 0, 0, 0, 0, 3), 10357),
    (39, "-1.593.100 r^3", (0, 0, 0, 0, 0, 0, 0, 3), -1593100),
    (73, "-298020000 q^3 (typo)", (0, 0, 0, 0, 0, 0, 3, 0), -2980200000),
]


@pytest.mark.parametrize("eq,printed,exps,value", ERRATA, ids=[f"eq{e[0]}:{e[1]}" for e in ERRATA])
def test_errata_values(eq, printed, exps, value):
    hits = [r for r in _eq_rows(ROWS6, eq) if _exps(r, VARS6) == exps]
    assert len(hits) == 1
    assert hits[0]["value"] == str(value)  # written as a plain integer
    assert int(hits[0]["value"]) == value


def test_true_decimals_in_eqs_32_to_40_kept():
    # MODEL_NOTES: every other ddd.ddd in eqs. 32-40 is a true decimal.
    expect = {
        (32, (1, 0, 0, 0, 0, 2, 0, 0)): "689.390",
        (32, (0, 0, 0, 0, 0, 3, 0, 0)): "8193.600",
        (33, (2, 0, 0, 0, 0, 1, 0, 0)): "175.810",
        (33, (1, 0, 0, 0, 0, 2, 0, 0)): "1247.500",
        (35, (1, 0, 0, 0, 0, 0, 1, 0)): "677.000",
        (37, (0, 0, 0, 0, 0, 0, 1, 0)): "-2383.500",
        (40, (0, 0, 0, 0, 0, 0, 0, 3)): "4313.400",
    }
    for (eq, exps), value in expect.items():
        hits = [r for r in _eq_rows(ROWS6, eq) if _exps(r, VARS6) == exps]
        assert [r["value"] for r in hits] == [value]


def test_only_the_listed_terms_are_large_integers():
    # No value in eqs. 5-40 beyond 10000 except the errata; eqs. 68-76 integers as printed.
    big = {(int(r["equation"]), _exps(r, VARS6)) for r in ROWS6 if abs(float(r["value"])) >= 10000}
    pre_big = {k for k in big if k[0] <= 40}
    errata_big = {(e[0], e[2]) for e in ERRATA if abs(e[3]) >= 10000 and e[0] <= 40}
    assert pre_big == errata_big


def test_printed_zero_in_eq_97_kept():
    rows = [r for r in _eq_rows(ROWS2, 97) if _exps(r, VARS2) == (0, 0)]
    assert [r["value"] for r in rows] == ["0.0"]


# --------------------------------------------------------------------------------------------
# Hand-evaluated polynomials
# --------------------------------------------------------------------------------------------

PRE = dict(alpha=0.1, beta=0.05, xi=0.03, eta=-0.05, zeta=-0.04, phat=0.01, qhat=0.002, rhat=0.008)
POST = dict(
    alpha=0.6, beta=-0.07, xi=-0.02, eta=0.04, zeta=0.06, phat=-0.02, qhat=-0.003, rhat=0.01
)


def _printed_6dof(eq, P):  # noqa: C901 (the report's printed table, case by case)
    a, b, x, e, z = P["alpha"], P["beta"], P["xi"], P["eta"], P["zeta"]
    p, q, r = P["phat"], P["qhat"], P["rhat"]
    if eq == 7:  # eq. 7: 0.119 - 1.465a + 8.130a^2 - 31.986a^3
        return 0.119 - 1.465 * a + 8.130 * a**2 - 31.986 * a**3
    if eq == 15:  # eq. 15: 0.323b - 0.020x - 0.410ab + 0.015ax + 3.141a^2b + 0.022a^2x
        #                    - 0.532b^3 - 0.703bx^2
        return (
            0.323 * b
            - 0.020 * x
            - 0.410 * a * b
            + 0.015 * a * x
            + 3.141 * a**2 * b
            + 0.022 * a**2 * x
            - 0.532 * b**3
            - 0.703 * b * x**2
        )
    if eq == 22:  # eq. 22: -0.033b - 1.087e + 0.148ab + 0.029b^2 + 0.019be + 0.020e^2
        #   - 0.120a^2b + 1.726a^2e + 0.036ab^2 - 0.055abe + 0.194ae^2 - 0.018b^3 + 0.616b^2e
        #   + 0.024be^2 + 1.518e^3
        return (
            -0.033 * b
            - 1.087 * e
            + 0.148 * a * b
            + 0.029 * b**2
            + 0.019 * b * e
            + 0.020 * e**2
            - 0.120 * a**2 * b
            + 1.726 * a**2 * e
            + 0.036 * a * b**2
            - 0.055 * a * b * e
            + 0.194 * a * e**2
            - 0.018 * b**3
            + 0.616 * b**2 * e
            + 0.024 * b * e**2
            + 1.518 * e**3
        )
    if eq == 29:  # eq. 29: -0.016b - 0.081z + 0.191ab + 0.069az - 1.012a^2b - 0.121a^2z
        #                    + 0.061b^3 + 0.042b^2z + 0.124z^3
        return (
            -0.016 * b
            - 0.081 * z
            + 0.191 * a * b
            + 0.069 * a * z
            - 1.012 * a**2 * b
            - 0.121 * a**2 * z
            + 0.061 * b**3
            + 0.042 * b**2 * z
            + 0.124 * z**3
        )
    if eq == 33:  # eq. 33: -14.046p - 13.426ap + 25.305p^2 + 175.810a^2p + 1247.500ap^2
        #                    - 988.450p^3   (erratum: -988450)
        return (
            -14.046 * p
            - 13.426 * a * p
            + 25.305 * p**2
            + 175.810 * a**2 * p
            + 1247.500 * a * p**2
            - 988450 * p**3
        )
    if eq == 37:  # eq. 37: -0.021 - 0.033a - 2383.500q + 0.496a^2 - 199.420aq + 1.792.400q^2
        #   + 0.908a^3 + 1574.400a^2q + 7.267.100aq^2 - 2.980.200.000q^3 (thousands separators)
        return (
            -0.021
            - 0.033 * a
            - 2383.500 * q
            + 0.496 * a**2
            - 199.420 * a * q
            + 1792400 * q**2
            + 0.908 * a**3
            + 1574.400 * a**2 * q
            + 7267100 * a * q**2
            - 2980200000 * q**3
        )
    if eq == 40:  # eq. 40: -9.646r - 14.456ar - 1548.100r^2 - 53.131a^2r + 3188.800ar^2
        #                    + 4313.400r^3
        return (
            -9.646 * r
            - 14.456 * a * r
            - 1548.100 * r**2
            - 53.131 * a**2 * r
            + 3188.800 * a * r**2
            + 4313.400 * r**3
        )
    if eq == 43:  # eq. 43: 0.247 - 2.847a + 2.748a^2 - 1.105a^3
        return 0.247 - 2.847 * a + 2.748 * a**2 - 1.105 * a**3
    if eq == 46:  # eq. 46: -0.219 + 0.690a + 0.018b - 0.452a^2 - 0.068ab + 0.939b^2 + 0.029a^3
        #                    + 0.055a^2b - 0.251ab^2
        return (
            -0.219
            + 0.690 * a
            + 0.018 * b
            - 0.452 * a**2
            - 0.068 * a * b
            + 0.939 * b**2
            + 0.029 * a**3
            + 0.055 * a**2 * b
            - 0.251 * a * b**2
        )
    if eq == 55:  # eq. 55: 0.130b - 0.237ab + 0.024ax + 0.187a^2b - 0.017a^2x - 0.110b^3
        #                    - 0.094bx^2 + 0.016x^3
        return (
            0.130 * b
            - 0.237 * a * b
            + 0.024 * a * x
            + 0.187 * a**2 * b
            - 0.017 * a**2 * x
            - 0.110 * b**3
            - 0.094 * b * x**2
            + 0.016 * x**3
        )
    if eq == 60:  # eq. 60: -3.589e + 2.488ae + 0.268b^2 + 0.038be + 0.148e^2 - 0.441a^2e
        #   - 0.303ab^2 + 0.622ae^2 + 0.013b^3 + 1.376b^2e + 0.221be^2 + 2.544e^3
        return (
            -3.589 * e
            + 2.488 * a * e
            + 0.268 * b**2
            + 0.038 * b * e
            + 0.148 * e**2
            - 0.441 * a**2 * e
            - 0.303 * a * b**2
            + 0.622 * a * e**2
            + 0.013 * b**3
            + 1.376 * b**2 * e
            + 0.221 * b * e**2
            + 2.544 * e**3
        )
    if eq == 67:  # eq. 67: 0.451b - 0.304z - 1.755ab + 0.791az + 1.304a^2b - 0.434a^2z
        #                    + 0.108b^3 - 0.029b^2z + 0.022bz^2
        return (
            0.451 * b
            - 0.304 * z
            - 1.755 * a * b
            + 0.791 * a * z
            + 1.304 * a**2 * b
            - 0.434 * a**2 * z
            + 0.108 * b**3
            - 0.029 * b**2 * z
            + 0.022 * b * z**2
        )
    if eq == 69:  # eq. 69: 3.365p - 33.324ap + 346.110p^2 + 26.371a^2p + 106.590ap^2
        #                    - 988450p^3
        return (
            3.365 * p
            - 33.324 * a * p
            + 346.110 * p**2
            + 26.371 * a**2 * p
            + 106.590 * a * p**2
            - 988450 * p**3
        )
    if eq == 72:  # eq. 72: 0.050 - 0.411a - 5274.900q + 0.977a^2 + 11599aq - 3051200q^2
        #   - 0.677a^3 - 9654.600a^2q + 10607000aq^2 - 166980q^3
        return (
            0.050
            - 0.411 * a
            - 5274.900 * q
            + 0.977 * a**2
            + 11599 * a * q
            - 3051200 * q**2
            - 0.677 * a**3
            - 9654.600 * a**2 * q
            + 10607000 * a * q**2
            - 166980 * q**3
        )
    if eq == 73:  # eq. 73: 0.115 - 0.412a - 662.240q + 0.431a^2 - 8186.500aq + 6062800q^2
        #   - 0.172a^3 + 8209.000a^2q - 7919900aq^2 - 298020000q^3 (erratum: -2980200000)
        return (
            0.115
            - 0.412 * a
            - 662.240 * q
            + 0.431 * a**2
            - 8186.500 * a * q
            + 6062800 * q**2
            - 0.172 * a**3
            + 8209.000 * a**2 * q
            - 7919900 * a * q**2
            - 2980200000 * q**3
        )
    if eq == 75:  # eq. 75: -7.843r + 181.470ar + 14.963r^2 - 222.030a^2r + 133.730ar^2
        #                    - 1593100r^3
        return (
            -7.843 * r
            + 181.470 * a * r
            + 14.963 * r**2
            - 222.030 * a**2 * r
            + 133.730 * a * r**2
            - 1593100 * r**3
        )
    raise KeyError(eq)


@pytest.mark.parametrize("eq", [7, 15, 22, 29, 33, 37, 40, 43, 46, 55, 60, 67, 69, 72, 73, 75])
@pytest.mark.parametrize("point", ["PRE", "POST"])
def test_hand_evaluated_6dof(eq, point):
    P = PRE if point == "PRE" else POST
    got = _eval(_eq_rows(ROWS6, eq), VARS6, P)
    want = _printed_6dof(eq, P)
    assert want != 0.0
    assert math.isclose(got, want, rel_tol=1e-12, abs_tol=0.0), (got, want)


def _printed_long(eq, piece, a, e):
    if (eq, piece) == (96, "pre"):  # eq. 96: 0.017 + 5.234a + 1.985a^2 - 30.060a^3
        return 0.017 + 5.234 * a + 1.985 * a**2 - 30.060 * a**3
    if (eq, piece) == (96, "post"):  # eq. 96: 0.279 + 3.251a - 3.235a^2 + 0.708a^3
        return 0.279 + 3.251 * a - 3.235 * a**2 + 0.708 * a**3
    if (eq, piece) == (97, "all"):  # eq. 97: -0.000 + 0.003a + 0.521e - 0.072a^2 - 0.416ae
        #   + 0.089e^2 + 0.051a^3 + 0.039a^2e - 0.293ae^2 - 0.479e^3
        return (
            -0.000
            + 0.003 * a
            + 0.521 * e
            - 0.072 * a**2
            - 0.416 * a * e
            + 0.089 * e**2
            + 0.051 * a**3
            + 0.039 * a**2 * e
            - 0.293 * a * e**2
            - 0.479 * e**3
        )
    if (eq, piece) == (98, "post"):  # eq. 98: -0.170 + 1.427a + 0.719a^2 - 0.486a^3
        return -0.170 + 1.427 * a + 0.719 * a**2 - 0.486 * a**3
    if (eq, piece) == (99, "all"):  # eq. 99: +0.008 - 0.012a + 0.112e + 0.040a^2 + 0.183ae
        #   - 0.069e^2 - 0.053a^3 - 0.043a^2e - 0.070ae^2 - 0.628e^3
        return (
            0.008
            - 0.012 * a
            + 0.112 * e
            + 0.040 * a**2
            + 0.183 * a * e
            - 0.069 * e**2
            - 0.053 * a**3
            - 0.043 * a**2 * e
            - 0.070 * a * e**2
            - 0.628 * e**3
        )
    if (eq, piece) == (100, "pre"):  # eq. 100: 0.117 - 1.475a + 8.475a^2 - 32.729a^3
        return 0.117 - 1.475 * a + 8.475 * a**2 - 32.729 * a**3
    if (eq, piece) == (101, "all"):  # eq. 101: +0.014 + 0.165a - 1.968e - 0.410a^2 + 1.365ae
        #   - 0.415e^2 + 0.186a^3 - 0.144a^2e + 0.948ae^2 + 1.356e^3
        return (
            0.014
            + 0.165 * a
            - 1.968 * e
            - 0.410 * a**2
            + 1.365 * a * e
            - 0.415 * e**2
            + 0.186 * a**3
            - 0.144 * a**2 * e
            + 0.948 * a * e**2
            + 1.356 * e**3
        )
    raise KeyError((eq, piece))


@pytest.mark.parametrize(
    "eq,piece",
    [(96, "pre"), (96, "post"), (97, "all"), (98, "post"), (99, "all"), (100, "pre"), (101, "all")],
)
@pytest.mark.parametrize("a,e", [(0.1, -0.05), (0.5, 0.08)])
def test_hand_evaluated_longitudinal(eq, piece, a, e):
    got = _eval(_eq_rows(ROWS2, eq, piece), VARS2, {"alpha": a, "eta": e})
    want = _printed_long(eq, piece, a, e)
    assert want != 0.0
    assert math.isclose(got, want, rel_tol=1e-12, abs_tol=0.0), (got, want)


def test_hand_evaluated_full_pitch_coefficient_pre():
    # Sum of all C_m^pre blocks (eqs. 7, 12, 18, 24, 30, 37) at alpha = beta = xi = eta = zeta = 0
    # and qhat = 0.002: only the constants and pure-q terms survive (eq. 37).
    P = dict.fromkeys(VARS6, 0.0)
    P["qhat"] = 0.002
    rows = [r for r in ROWS6 if r["output"] == "m" and r["piece"] == "pre"]
    q = 0.002
    want = 0.119 + (-0.021 - 2383.500 * q + 1792400 * q**2 - 2980200000 * q**3)  # eqs. 7 + 37
    assert math.isclose(_eval(rows, VARS6, P), want, rel_tol=1e-12)
