"""The aerodynamic models: the seed against the GTMpw v1 listing, the switch at alpha0, the
optional blend, broadcasting and input types, non-finite inputs, names and the envelope.

The GTMpw listings (GPL v3) are read at run time from ``shared/reference/gtmpw`` beside the
checkout; tests that need them skip when that folder is absent. Run with ``-s`` to see the
measured figures (they are also in the assertion messages).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from gtmpw_util import reference

from gtm_gym import aero
from gtm_gym.aero import AeroModel, Envelope, from_gtmpw
from gtm_gym.aero.table import FULL_OUTPUTS, FULL_VARIABLES, PIECES

DATA = Path(__file__).resolve().parents[1] / "gtm_gym" / "aero" / "data"
D = math.radians

# The sampled envelope: alpha and beta of MODEL_NOTES §6, surfaces within the limits of §5,
# rates well inside §6 (the brief's ranges).
ENVELOPE = {
    "alpha": (D(-5.0), D(85.0)),
    "beta": (D(-45.0), D(45.0)),
    "xi": (D(-20.0), D(20.0)),
    "eta": (D(-30.0), D(20.0)),
    "zeta": (D(-30.0), D(30.0)),
    "phat": (-0.05, 0.05),
    "qhat": (-0.005, 0.005),
    "rhat": (-0.05, 0.05),
}
# The report prints 3 decimals: a printed term is the reference rounded to 0.0005, and a term
# with |c| < 0.01 is left out (MODEL_NOTES §1).
PRINTED_HALF_UNIT = 0.0005
OMITTED_BELOW = 0.01
# Absolute cap on |seed - v1| per coefficient over ENVELOPE. The brief asked for 0.012, but the
# report's own rounding allows more at high alpha: the omitted C_X post beta-block alpha^3 term
# (|c| < 0.01) alone is worth 0.016 at alpha = 85 deg, and the measured maximum over a 5^8 grid
# of the envelope is 0.022 (C_X post; C_Z pre 0.018, C_m pre 0.014, the others <= 0.009).
# The exact check is the per-state rounding bound in test_seed_matches_v1_within_rounding.
ABS_CAP = 0.025


@pytest.fixture(scope="module")
def seed() -> AeroModel:
    return aero.load()


@pytest.fixture(scope="module")
def v1() -> AeroModel:
    return from_gtmpw(reference("v1"), name="v1")


def envelope_sample(n: int = 20000, seed: int = 7) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    x = [rng.uniform(lo, hi, n) for lo, hi in ENVELOPE.values()]
    # the corners of the envelope, where the cubic terms are largest
    corners = np.array(np.meshgrid(*[np.array(r) for r in ENVELOPE.values()])).reshape(8, -1)
    return tuple(np.concatenate([a, c]) for a, c in zip(x, corners, strict=True))


def block_terms(table) -> dict[tuple, float]:
    """{(output, piece, block, exponents): coefficient} (the report prints blocks apart)."""
    out: dict[tuple, float] = {}
    for o, p, b, e, v in zip(
        table.output, table.piece, table.block, table.exponents, table.value, strict=True
    ):
        key = (FULL_OUTPUTS[o], PIECES[p], b, tuple(int(k) for k in e))
        assert key not in out, f"repeated term {key}"
        out[key] = float(v)
    return out


# ------------------------------------------------------------- seed against GTMpw v1
def test_seed_terms_are_v1_rounded_to_the_printed_digits(seed, v1):
    """Every seed term is the v1 term of its block rounded to 3 decimals; every v1 term the seed
    lacks has |c| < 0.01 (so the report omitted it)."""
    assert v1.alpha0 == pytest.approx(seed.alpha0, abs=D(0.0005))  # printed 16.111 deg
    s, r = block_terms(seed.table), block_terms(v1.table)
    assert not set(s) - set(r), f"seed monomials not in v1: {sorted(set(s) - set(r))[:5]}"
    worst = max(abs(s[k] - r[k]) for k in s)
    assert worst <= PRINTED_HALF_UNIT + 1e-12, worst
    omitted = {k: v for k, v in r.items() if k not in s}
    largest = max(abs(v) for v in omitted.values())
    print(
        f"\nseed vs v1: {len(s)} terms, max |rounding| {worst:.6f}; "
        f"{len(omitted)} omitted, largest |c| {largest:.5f}"
    )
    assert largest < OMITTED_BELOW


def test_seed_matches_v1_within_rounding(seed, v1):
    """|seed - v1| per state is within what the report's rounding allows, and below ABS_CAP."""
    x = envelope_sample()
    # per-state rounding bound: 0.0005 |m| per printed term, 0.01 |m| per omitted one
    s, r = block_terms(seed.table), block_terms(v1.table)
    keys = sorted(r)
    exps = np.array([k[3] for k in keys])
    absm = np.ones((len(keys), len(x[0])))
    for j, xv in enumerate(x):
        absm *= np.abs(xv)[None, :] ** exps[:, j : j + 1]
    half_unit = np.array([PRINTED_HALF_UNIT if k in s else OMITTED_BELOW for k in keys])
    maxima = {}
    for method, piece in (("coefficients_pre", "pre"), ("coefficients_post", "post")):
        got = getattr(seed, method)(*x)
        want = getattr(v1, method)(*x)
        err = np.abs(got - want)
        used = []
        for o, name in enumerate(FULL_OUTPUTS):
            rows = np.array([k[0] == name and k[1] == piece for k in keys])
            bound = (half_unit[rows, None] * absm[rows]).sum(axis=0)
            excess = err[:, o] - (bound + 1e-12 * np.maximum(1.0, np.abs(want[:, o])))
            assert excess.max() <= 0.0, f"C_{name} {piece}: exceeds the rounding bound"
            used.append(np.max(err[:, o] / bound))
        maxima[piece] = err.max(axis=0)
        maxima[f"{piece} (fraction of bound)"] = np.array(used)
    maxima["piecewise"] = np.abs(seed.coefficients(*x) - v1.coefficients(*x)).max(axis=0)
    report = "max |seed - v1| over the envelope sample:\n" + "\n".join(
        f"  {k:>24}: " + " ".join(f"C_{n}={e:.4f}" for n, e in zip(FULL_OUTPUTS, v, strict=True))
        for k, v in maxima.items()
    )
    print("\n" + report)
    for piece in ("pre", "post", "piecewise"):
        assert maxima[piece].max() <= ABS_CAP, report


# ------------------------------------------------------------- the switch at alpha0
def read_csv_rows(path: Path, variables: tuple[str, ...]):
    """(alpha0_rad, rows) of a seed CSV, read without the package; piece 'all' is both."""
    alpha0 = None
    rows = []
    with open(path, newline="", encoding="utf-8") as f:
        lines = f.read().splitlines()
    for line in lines:
        if line.startswith("# alpha0_deg:"):
            alpha0 = math.radians(float(line.split(":")[1]))
    body = [ln for ln in lines if ln.strip() and not ln.startswith("#")]
    for r in csv.DictReader(body):
        pieces = ("pre", "post") if r["piece"] == "all" else (r["piece"],)
        for p in pieces:
            rows.append((r["output"], p, tuple(int(r[v]) for v in variables), float(r["value"])))
    assert alpha0 is not None
    return alpha0, rows


def csv_eval(rows, outputs, piece: str, point: dict[str, float], variables) -> np.ndarray:
    out = np.zeros(len(outputs))
    for o, p, e, v in rows:
        if p == piece:
            out[outputs.index(o)] += v * math.prod(
                point[n] ** k for n, k in zip(variables, e, strict=True)
            )
    return out


SWITCH_CASES = {
    "full": (aero.load, "seed.csv", FULL_VARIABLES, FULL_OUTPUTS, 16.111),
    "longitudinal": (
        aero.load_longitudinal,
        "seed_longitudinal.csv",
        ("alpha", "eta"),
        ("L", "D", "m"),
        16.634,
    ),
}
STATES = {
    "full": [
        {},
        {
            "beta": 0.2,
            "xi": -0.1,
            "eta": -0.3,
            "zeta": 0.15,
            "phat": 0.03,
            "qhat": -0.004,
            "rhat": 0.02,
        },
    ],
    "longitudinal": [{}, {"eta": -0.3}, {"eta": 0.2}],
}


@pytest.mark.parametrize("kind", SWITCH_CASES)
def test_switch_at_alpha0(kind):
    loader, file, variables, outputs, alpha0_deg = SWITCH_CASES[kind]
    model = loader()
    csv_alpha0, rows = read_csv_rows(DATA / file, variables)
    assert model.alpha0 == csv_alpha0 == math.radians(alpha0_deg)
    a0 = model.alpha0
    above = np.nextafter(a0, np.inf)
    for extra in STATES[kind]:
        args = {v: extra.get(v, 0.0) for v in variables[1:]}
        pre = model.coefficients_pre(a0, **args)
        post = model.coefficients_post(a0, **args)
        np.testing.assert_array_equal(model.coefficients(a0, **args), pre)
        np.testing.assert_array_equal(
            model.coefficients(above, **args), model.coefficients_post(above, **args)
        )
        if kind == "full":  # the Python-float fast path
            floats = [float(args[v]) for v in variables[1:]]
            np.testing.assert_array_equal(model.coefficients(float(a0), *floats), pre)
            np.testing.assert_array_equal(
                model.coefficients(float(above), *floats), model.coefficients_post(above, **args)
            )
        # the jump, independently from the CSV rows
        point = {"alpha": a0, **args}
        want = csv_eval(rows, outputs, "post", point, variables) - csv_eval(
            rows, outputs, "pre", point, variables
        )
        scale = sum(
            abs(v) * math.prod(abs(point[n]) ** k for n, k in zip(variables, e, strict=True))
            for _, _, e, v in rows
        )
        jump = post - pre
        print(
            f"\n{kind} jump post - pre at alpha0 = {alpha0_deg} deg, {args}: "
            + ", ".join(f"C_{o} {j:+.6f}" for o, j in zip(outputs, jump, strict=True))
        )
        np.testing.assert_allclose(jump, want, rtol=0, atol=1e-13 * max(1.0, scale))
        # the pieces differ there (else the exact-equality checks would test nothing); the
        # longitudinal fit nearly meets at its boundary (|jump| < 1e-3)
        assert np.max(np.abs(jump)) > 1e-5, jump
        assert np.any(model.coefficients(above, **args) != model.coefficients_pre(above, **args))


BLEND_W = D(2.0)


def smoothstep(alpha: np.ndarray, a0: float, w: float) -> np.ndarray:
    s = np.clip((alpha - a0) / w + 0.5, 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


@pytest.mark.parametrize("kind", SWITCH_CASES)
@pytest.mark.parametrize("how", ["load", "with_blend"])
def test_blend(kind, how):
    loader, _, variables, _, _ = SWITCH_CASES[kind]
    plain = loader()
    model = loader(blend_width_rad=BLEND_W) if how == "load" else plain.with_blend(BLEND_W)
    assert model.blend_width_rad == BLEND_W
    assert plain.with_blend(0.0).blend_width_rad == 0.0
    a0 = model.alpha0
    for extra in STATES[kind]:
        args = {v: extra.get(v, 0.0) for v in variables[1:]}
        # continuous across alpha0 (where the pure pieces jump) and at the band edges
        for centre in (a0, a0 - BLEND_W / 2, a0 + BLEND_W / 2):
            h = 1e-9
            gap = np.abs(
                model.coefficients(centre + h, **args) - model.coefficients(centre - h, **args)
            )
            assert gap.max() < 1e-6, (centre, gap)
        # inside: the smoothstep mix of the pieces; at alpha0 their mean
        alpha = np.linspace(a0 - 0.49 * BLEND_W, a0 + 0.49 * BLEND_W, 101)
        pre = plain.coefficients_pre(alpha, **args)
        post = plain.coefficients_post(alpha, **args)
        w = smoothstep(alpha, a0, BLEND_W)[:, None]
        np.testing.assert_allclose(
            model.coefficients(alpha, **args), (1 - w) * pre + w * post, rtol=1e-12, atol=1e-12
        )
        np.testing.assert_allclose(
            model.coefficients(a0, **args),
            0.5 * (plain.coefficients_pre(a0, **args) + plain.coefficients_post(a0, **args)),
            rtol=1e-12,
            atol=1e-12,
        )
        # outside the band: exactly the pure pieces
        rng = np.random.default_rng(3)
        lo = rng.uniform(D(-5), a0 - 0.5 * BLEND_W * (1 + 1e-9), 200)
        hi = rng.uniform(a0 + 0.5 * BLEND_W * (1 + 1e-9), D(85), 200)
        lo[0], hi[0] = a0 - 0.5 * BLEND_W * (1 + 1e-9), a0 + 0.5 * BLEND_W * (1 + 1e-9)
        np.testing.assert_array_equal(
            model.coefficients(lo, **args), plain.coefficients_pre(lo, **args)
        )
        np.testing.assert_array_equal(
            model.coefficients(hi, **args), plain.coefficients_post(hi, **args)
        )
        np.testing.assert_array_equal(
            model.coefficients(hi, **args), plain.coefficients(hi, **args)
        )


@pytest.mark.parametrize("width", [-1e-3, math.nan, math.inf, -math.inf, D(10.5), 1.0])
def test_bad_blend_width(seed, width):
    with pytest.raises(ValueError, match="blend_width_rad"):
        aero.load(blend_width_rad=width)
    with pytest.raises(ValueError, match="blend_width_rad"):
        aero.load_longitudinal(blend_width_rad=width)
    with pytest.raises(ValueError, match="blend_width_rad"):
        seed.with_blend(width)
    with pytest.raises(ValueError, match="blend_width_rad"):
        AeroModel(seed.table, blend_width_rad=width)


# ------------------------------------------------------------- shapes and input types
def test_shapes(seed):
    assert seed.coefficients(0.1).shape == (6,)
    assert seed.coefficients(0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0).shape == (6,)
    alpha = np.linspace(-0.05, 1.4, 7)
    assert seed.coefficients(alpha).shape == (7, 6)
    assert seed.coefficients(alpha, beta=0.1).shape == (7, 6)
    beta = np.linspace(-0.5, 0.5, 4)
    full = seed.coefficients(alpha[:3, None], beta)
    assert full.shape == (3, 4, 6)
    for i in range(3):
        for j in range(4):
            want = seed.coefficients(float(alpha[i]), float(beta[j]))
            np.testing.assert_array_equal(full[i, j], want)
    assert seed.coefficients(np.zeros((2, 3, 5)), qhat=np.zeros(5)).shape == (2, 3, 5, 6)
    assert seed.coefficients(np.zeros(0)).shape == (0, 6)
    for method in ("coefficients_pre", "coefficients_post"):
        assert getattr(seed, method)(0.1).shape == (6,)
        assert getattr(seed, method)(alpha[:3, None], beta).shape == (3, 4, 6)
    lon = aero.load_longitudinal()
    assert lon.coefficients(0.1).shape == (3,)
    assert lon.coefficients(alpha).shape == (7, 3)
    assert lon.coefficients(alpha[:3, None], eta=beta).shape == (3, 4, 3)
    assert lon.coefficients_pre(alpha).shape == (7, 3)
    assert lon.coefficients_post(0.5, -0.1).shape == (3,)


STATE = (0.3, -0.2, 0.1, -0.25, 0.05, 0.01, -0.002, 0.02)


@pytest.mark.parametrize("alpha", [0.1, 0.4])  # either side of alpha0
def test_input_types_agree(seed, alpha):
    state = (alpha, *STATE[1:])
    ref = seed.coefficients(*state)  # all Python floats: the fast scalar path
    assert type(ref) is np.ndarray and ref.dtype == np.float64
    variants = {
        "numpy float64": tuple(np.float64(v) for v in state),
        "0-d arrays": tuple(np.array(v) for v in state),
        "1-element lists": tuple([v] for v in state),
        "mixed": (np.float64(alpha), *state[1:4], np.array(state[4]), *state[5:]),
    }
    for name, args in variants.items():
        got = seed.coefficients(*args)
        np.testing.assert_array_equal(got.reshape(6), ref, err_msg=name)
    # keywords, and defaults for the rest
    np.testing.assert_array_equal(
        seed.coefficients(alpha, beta=0.0), seed.coefficients(np.float64(alpha))
    )
    # numpy float32: the same as its exact float64 value
    f32 = tuple(np.float32(v) for v in state)
    np.testing.assert_array_equal(seed.coefficients(*f32), seed.coefficients(*map(float, f32)))
    # ints (Python and numpy) mean the same number as a float
    np.testing.assert_array_equal(seed.coefficients(0), seed.coefficients(0.0))
    np.testing.assert_array_equal(seed.coefficients(1, 0, 0, 0), seed.coefficients(1.0))
    np.testing.assert_array_equal(seed.coefficients(np.int64(1)), seed.coefficients(1.0))
    np.testing.assert_array_equal(
        seed.coefficients(np.arange(2)), seed.coefficients(np.array([0.0, 1.0]))
    )
    # bools are ints too
    np.testing.assert_array_equal(seed.coefficients(True), seed.coefficients(1.0))
    lon = aero.load_longitudinal()
    np.testing.assert_array_equal(lon.coefficients(0, 0), lon.coefficients(0.0, 0.0))
    np.testing.assert_array_equal(
        lon.coefficients(np.float64(alpha), np.float32(-0.25)),
        lon.coefficients(alpha, float(np.float32(-0.25))),
    )


def test_scalar_path_equals_batch(seed):
    """The Python-float fast path and the array path are the same evaluation."""
    x = envelope_sample(n=300, seed=11)
    batch = seed.coefficients(*x)
    for i in range(0, len(x[0]), 7):
        np.testing.assert_array_equal(seed.coefficients(*(float(v[i]) for v in x)), batch[i])
    blended = seed.with_blend(BLEND_W)
    a0 = seed.alpha0
    alpha = np.linspace(a0 - BLEND_W, a0 + BLEND_W, 41)
    batch = blended.coefficients(alpha, 0.1, 0.0, -0.2)
    for i, a in enumerate(alpha):
        np.testing.assert_array_equal(blended.coefficients(float(a), 0.1, 0.0, -0.2), batch[i])


# ------------------------------------------------------------- non-finite inputs
BAD = [math.nan, math.inf, -math.inf]


def depends(model, piece: int) -> np.ndarray:
    """(n_vars, n_out) True where an output of a piece has a nonzero term using a variable."""
    t = model.table
    out = np.zeros((len(t.variables), len(t.outputs)), dtype=bool)
    summed = {}
    for o, p, e, v in zip(t.output, t.piece, t.exponents, t.value, strict=True):
        if p == piece:
            key = (int(o), tuple(int(k) for k in e))
            summed[key] = summed.get(key, 0.0) + float(v)
    for (o, e), v in summed.items():
        if v != 0.0:
            for j, k in enumerate(e):
                out[j, o] |= k > 0
    return out


@pytest.mark.parametrize("bad", BAD)
@pytest.mark.parametrize("kind", ["full", "longitudinal", "full-blended"])
def test_non_finite_alpha(kind, bad):
    model = aero.load_longitudinal() if kind == "longitudinal" else aero.load()
    if kind == "full-blended":
        model = model.with_blend(BLEND_W)
    n = len(model.variables)
    for out in (
        model.coefficients(bad),
        model.coefficients(*([bad] + [0.1] * (n - 1))),
        model.coefficients(np.array([bad, 0.1]))[0],
        model.coefficients_pre(bad),
        model.coefficients_post(bad),
    ):
        assert not np.any(np.isfinite(out)), out
        if math.isnan(bad):
            assert np.all(np.isnan(out)), out
    if n == 8:  # the Python-float fast path
        assert np.all(np.isnan(model.coefficients(bad, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)))
    # a NaN row leaves the other rows alone
    ok = model.coefficients(np.array([0.1, 0.5]))
    np.testing.assert_array_equal(model.coefficients(np.array([0.1, bad, 0.5]))[[0, 2]], ok)


@pytest.mark.parametrize("bad", BAD)
@pytest.mark.parametrize("kind", ["full", "longitudinal"])
def test_non_finite_other_inputs(kind, bad):
    """A non-finite input makes every output that uses it non-finite, never a number."""
    model = aero.load_longitudinal() if kind == "longitudinal" else aero.load()
    n = len(model.variables)
    for alpha, piece in ((0.1, 0), (0.6, 1)):
        dep = depends(model, piece)
        base = [alpha] + [0.1] * (n - 1)
        clean = model.coefficients(*base)
        for j in range(1, n):
            x = list(base)
            x[j] = bad
            for args in (x, [float(v) for v in x], [np.array([v]) for v in x]):
                out = np.asarray(model.coefficients(*args)).reshape(-1)
                name = model.variables[j]
                assert dep[j].any(), f"no output depends on {name}"
                assert not np.any(np.isfinite(out[dep[j]])), (name, out)
                # an output that does not use it is unchanged or non-finite: the kernel
                # computes a monomial once for all outputs, so 0 * NaN may reach it
                other = out[~dep[j]]
                same = (other == clean[~dep[j]]) | ~np.isfinite(other)
                assert np.all(same), (name, other, clean[~dep[j]])
    if kind == "full":
        out = model.coefficients(0.1, beta=math.nan)
        assert not np.any(np.isfinite(out)), "every 6-DoF coefficient depends on beta"


# ------------------------------------------------------------- names and the envelope
@pytest.fixture
def data_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("GTM_GYM_DATA_DIR", str(tmp_path / "data"))
    return tmp_path / "data"


def test_unknown_name_lists_available(data_dir, seed):
    with pytest.raises(ValueError, match="nonexistent") as e:
        aero.load("nonexistent")
    assert "available are cunis2018, cunis2019, seed" in str(e.value)
    assert aero.available() == ["cunis2018", "cunis2019", "seed"]
    seed.table.save(data_dir / "aero" / "mine.csv")
    assert aero.available() == ["cunis2018", "cunis2019", "seed", "mine"]
    with pytest.raises(ValueError, match="nonexistent") as e:
        aero.load("nonexistent")
    assert "seed" in str(e.value) and "mine" in str(e.value)
    mine = aero.load("mine")
    assert mine.name == "mine"
    np.testing.assert_array_equal(mine.coefficients(0.3, 0.1), seed.coefficients(0.3, 0.1))
    with pytest.raises(ValueError, match="nonexistent"):
        aero.load_longitudinal("nonexistent")


@pytest.mark.parametrize(
    "name",
    ["../seed", "a/b", "a\\b", "", " seed", "seed ", ".hidden", "x" * 65, "é", "a b", "mine\n"],
)
def test_bad_names_rejected(data_dir, name):
    with pytest.raises(ValueError, match="aero model name"):
        aero.load(name)


@pytest.mark.parametrize(
    "quantity, value",
    [
        ("alpha", D(-5.5)),
        ("alpha", D(86.0)),
        ("beta", D(46.0)),
        ("beta", -D(46.0)),
        ("phat", 0.11),
        ("qhat", -0.008),
        ("rhat", 0.12),
        ("alpha", math.nan),
        ("qhat", math.inf),
    ],
)
def test_envelope_violation_names_quantity(quantity, value):
    env = Envelope()
    state = {"alpha": 0.1, "beta": 0.0, "phat": 0.0, "qhat": 0.0, "rhat": 0.0}
    assert env.violation(**state) is None
    state[quantity] = value
    assert env.violation(**state) == quantity
    edges = {"alpha": D(85.0), "beta": D(45.0), "phat": 0.107, "qhat": 0.0075, "rhat": 0.112}
    assert env.violation(**edges) is None
    assert env.violation(D(-5.0), -D(45.0), -0.107, -0.0075, -0.112) is None
    np.testing.assert_array_equal(env.as_array(), [D(-5.0), D(85.0), D(45.0), 0.107, 0.0075, 0.112])
