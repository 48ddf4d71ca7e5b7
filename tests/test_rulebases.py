"""Tests of the shipped rule bases: loading, errors naming lines, simpful oracle, colour sense."""

import contextlib
import io

import numpy as np
import pytest
import simpful as sf
from hypothesis import given, settings
from hypothesis import strategies as st

from nao_fusion.core import colours, rulebases
from nao_fusion.core.fuzzy import Rule, SugenoSystem, to_simpful
from nao_fusion.data import naming


@pytest.fixture(scope="module", params=["hsv", "lab"])
def fis(request):
    return rulebases.load(request.param)


def test_load_both_and_from_path(tmp_path):
    hsv, lab = rulebases.load("hsv"), rulebases.load("lab")
    assert hsv.input_names == ("H", "S", "V") and hsv.space == "hsv"
    assert lab.input_names == ("L", "a", "b") and lab.space == "lab"
    assert hsv.variable("H").circular
    from importlib import resources

    text = resources.files("nao_fusion.core.rulebases").joinpath("hsv.toml").read_text()
    path = tmp_path / "copy.toml"
    path.write_text(text)
    again = rulebases.load(path)
    x = np.random.default_rng(0).random((50, 3)) * [360, 1, 1]
    np.testing.assert_array_equal(again.evaluate(x), hsv.evaluate(x))


def test_header_says_thesis_tables_are_not_available():
    from importlib import resources

    for name in ("hsv", "lab"):
        text = resources.files("nao_fusion.core.rulebases").joinpath(f"{name}.toml").read_text()
        assert "not available" in text and "CALIBRATION" in text and "EVALUATION" in text


BAD = """\
[system]
name = "bad"
space = "hsv"

[[variables]]
name = "H"
range = [0, 360]
terms.red = ["circular_trapezoid", 330, 345, 5, 15]

[rules]
lines = [
  "H is red -> red",
  "H is orange -> brown",
]
"""


def test_unknown_label_names_the_line():
    with pytest.raises(ValueError, match=r"rule 2 \(line 13 of bad.toml\): unknown label 'orange'"):
        rulebases.loads(BAD, source="bad.toml")


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ('"H is orange -> brown"', '"V is low -> brown"', r"line 13 .*unknown variable 'V'"),
        ('"H is orange -> brown"', '"H is red -> magenta"', r"line 13 .*unknown colour"),
        ('"circular_trapezoid", 330', '"gauss", 330', r"variable 'H': label 'red'"),
        ("[rules]", "[rulez]", r"needs a \[rules\] table"),
        ("lines = [", "lines = [[", "not valid TOML"),
    ],
)
def test_malformed_files(old, new, match):
    with pytest.raises(ValueError, match=match):
        rulebases.loads(BAD.replace(old, new), source="bad.toml")


def test_load_unknown_name():
    with pytest.raises(ValueError, match="expected one of"):
        rulebases.load("rgb")


# ------------------------------------------------------------------ simpful oracle
def _simpful(fis: SugenoSystem, *, weighted: bool = False) -> sf.FuzzySystem:
    """The same rule base in simpful (:func:`nao_fusion.core.fuzzy.to_simpful`)."""
    return to_simpful(fis, weighted=weighted)


def _random_inputs(fis, n, seed):
    rng = np.random.default_rng(seed)
    if fis.space == "hsv":
        return np.column_stack([rng.uniform(0, 360, n), rng.random(n), rng.random(n)])
    return colours.to_lab(rng.random((n, 3)))  # real Lab colours, not the empty corners


def _unit_weights(fis):
    return fis.with_rules([Rule(r.premise, r.colour, 1.0) for r in fis.rules])


def test_agrees_with_simpful_away_from_the_seam(fis):
    """Same rule base (unit weights: simpful's weights mean something else, see below)."""
    fis = _unit_weights(fis)
    fs = _simpful(fis)
    x = _random_inputs(fis, 300, seed=7)
    ours = fis.evaluate(x)
    w = fis.firing_strengths(x)
    z = fis.constants
    compared = 0
    for i in range(len(x)):
        for name, v in zip(fis.input_names, x[i], strict=True):
            fs.set_variable(name, float(v))
        with contextlib.redirect_stdout(io.StringIO()) as out:
            ref = fs.Sugeno_inference(["colour"])["colour"]
        fired = w[i] > 0
        if not fired.any():
            assert np.isnan(ours[i])
            assert ref == 0.0 and "WARNING" in out.getvalue()  # simpful's silent 0
            continue
        straddles = np.any(np.abs(z[fired] - z[np.argmax(w[i])]) > 4.5)
        if straddles:
            continue
        compared += 1
        assert ours[i] == pytest.approx(ref, abs=1e-9), (x[i], fis.explain(x[i]))
    assert compared > 150


def test_simpful_weights_scale_the_constant_not_the_firing(fis):
    """simpful 2.12: y = Σ wᵢ·qᵢ·zᵢ / Σ wᵢ (q = rule weight); ours: Σ qᵢwᵢzᵢ / Σ qᵢwᵢ."""
    base = _unit_weights(fis)
    fs = _simpful(fis, weighted=True)
    x = _random_inputs(fis, 40, seed=3)
    w = base.firing_strengths(x)
    q = fis.weights
    z = fis.constants
    checked = 0
    for i in range(len(x)):
        if w[i].sum() == 0 or np.any(np.abs(z[w[i] > 0] - z[np.argmax(w[i])]) > 4.5):
            continue
        for name, v in zip(fis.input_names, x[i], strict=True):
            fs.set_variable(name, float(v))
        ref = fs.Sugeno_inference(["colour"])["colour"]
        assert ref == pytest.approx((w[i] * q * z).sum() / w[i].sum(), abs=1e-9)
        ours = fis.evaluate(x[i])
        assert ours == pytest.approx((w[i] * q * z).sum() / (w[i] * q).sum(), abs=1e-9)
        checked += 1
    assert checked > 10


def test_simpful_membership_oracle_for_circular_hue():
    hsv = rulebases.load("hsv")
    fs = _simpful(hsv)
    h = np.linspace(0, 359.5, 720)
    red = hsv.variable("H").terms["red"]
    lv = fs._lvs["H"]
    ref = [
        max(lv.get_values(float(v)).get("redxa", 0), lv.get_values(float(v)).get("redxb", 0))
        for v in h
    ]
    np.testing.assert_allclose(red(h), ref, atol=1e-12)


# ------------------------------------------------------------------ colour sense
FOCAL = {  # the sRGB primaries/secondaries and textbook browns/pinks
    "blue": [0, 0, 255],
    "purple": [128, 0, 128],
    "pink": [255, 105, 180],
    "red": [255, 0, 0],
    "brown": [139, 69, 19],
    "orange": [255, 140, 0],
    "yellow": [255, 255, 0],
    "green": [0, 160, 0],
    "cyan": [0, 255, 255],
}


def test_focal_colours_are_named_right(fis):
    rgb = np.array(list(FOCAL.values()), dtype=np.uint8)
    y = fis.evaluate_rgb(rgb)
    k = np.mod(np.round(y) - 1, 9).astype(int)
    assert [colours.COLOURS[i] for i in k] == list(FOCAL)


def test_achromatic_gives_no_colour(fis):
    grey = np.array([[0, 0, 0], [128, 128, 128], [255, 255, 255], [20, 20, 20]], dtype=np.uint8)
    assert np.all(np.isnan(fis.evaluate_rgb(grey)))
    # xkcd achromatic names (grey, white, black heads) are often tinted ("battleship grey",
    # S ≈ 0.2): only a part gets "no colour"; the notebook reports the share.
    ach = naming.xkcd_achromatic()
    assert np.mean(np.isnan(fis.evaluate_rgb(naming.rgb_array(ach)))) > 0.2


def test_held_out_agreement_is_reasonable(fis):
    _, evaluation = naming.split()
    y = fis.evaluate_rgb(naming.rgb_array(evaluation))
    k = np.where(np.isnan(y), -1, np.mod(np.round(y) - 1, 9))
    assert np.mean(k == evaluation["truth"].to_numpy()) > 0.7


def test_consequents_reproduce_from_calibration_except_overrides(fis):
    """The documented procedure on the calibration split gives the shipped rules (bar overrides)."""
    from importlib import resources

    text = resources.files("nao_fusion.core.rulebases").joinpath(f"{fis.space}.toml").read_text()
    n_override = text.count("# override")
    calibration, _ = naming.split()
    x = fis.inputs_from_rgb(naming.rgb_array(calibration))
    if fis.space == "hsv":
        skip, support = (lambda c: c["S"] == "low" or c["V"] == "dark"), 0.5
    else:
        skip, support = (lambda c: c["a"] == "zero" and c["b"] == "zero"), 0.3
    lines = rulebases.fit_consequents(
        fis.variables,
        x,
        calibration["truth"].to_numpy(),
        skip=skip,
        weights="purity",
        balance=True,
        min_support=support,
    )
    shipped = [str(r) for r in fis.rules]
    filled = [line.split('"')[1] for line in _after_comment(text, "# filled")]
    shipped = [r for r in shipped if r not in filled]
    assert len(filled) == text.count("# filled")
    assert len(lines) == len(shipped)
    differ = [(a, b) for a, b in zip(lines, shipped, strict=True) if a != b]
    assert len(differ) == n_override
    assert all(a.split(" -> ")[0] == b.split(" -> ")[0] for a, b in differ)


def _after_comment(text, marker):
    """The line following each comment line that starts with ``marker``."""
    raw = text.splitlines()
    return [raw[i + 1] for i, line in enumerate(raw) if line.strip().startswith(marker)]


def _lab_data(n, seed):
    rng = np.random.default_rng(seed)
    x = np.column_stack([rng.uniform(0, 100, n), rng.uniform(-90, 90, n), rng.uniform(-90, 90, n)])
    return x, rng.integers(0, len(colours.COLOURS), n)


def test_merging_along_a_partition_fires_as_the_rules_it_replaces():
    lab = rulebases.load("lab")  # L is a partition: Σ μ = 1 at every lightness
    x, truth = _lab_data(400, 0)
    truth = np.where(x[:, 1] > 20, 3, truth % 4)  # blue … red only; red wherever a* is high
    plain = rulebases.fit_consequents(lab.variables, x, truth, min_support=0.0)
    merged = rulebases.fit_consequents(lab.variables, x, truth, min_support=0.0, merge_along="L")
    assert len(merged) < len(plain)
    assert any("L is" not in line and line.endswith("-> red") for line in merged)
    probe, _ = _lab_data(2000, 1)
    fis_plain = SugenoSystem(lab.variables, plain, space="lab")
    fis_merged = SugenoSystem(lab.variables, merged, space="lab")
    np.testing.assert_allclose(
        fis_merged.firing_strengths(probe).sum(-1), fis_plain.firing_strengths(probe).sum(-1)
    )
    # the constants span less than half the colour circle, so no unwrapping can differ
    np.testing.assert_allclose(fis_merged.evaluate(probe), fis_plain.evaluate(probe), atol=1e-9)


def test_merging_covers_thin_cells_but_never_a_skipped_one_nor_a_disagreement():
    lab = rulebases.load("lab")
    # names only at mid lightness: the dark and light cells are too thin for a rule
    x, truth = _lab_data(300, 2)
    x[:, 0] = 52.0
    skip = lambda c: c["a"] == "zero" and c["b"] == "zero"  # noqa: E731
    plain = rulebases.fit_consequents(lab.variables, x, truth, min_support=0.3, skip=skip)
    merged = rulebases.fit_consequents(
        lab.variables, x, truth, min_support=0.3, skip=skip, merge_along="L"
    )
    assert all("L is mid" in line for line in plain)
    assert len(merged) == len(plain) and not any("L is" in line for line in merged)
    assert not any("a is zero and b is zero" in line for line in merged)
    # a lightness that disagrees keeps its group's rules apart
    x2 = np.vstack([x, [[10.0, 100.0, 0.0]] * 20])
    truth2 = np.r_[np.where((x[:, 1] > 40) & (np.abs(x[:, 2]) < 10), 3, truth), [4] * 20]
    merged2 = rulebases.fit_consequents(
        lab.variables, x2, truth2, min_support=0.3, skip=skip, merge_along="L"
    )
    assert "L is dark and a is red3 and b is zero -> brown" in merged2
    assert "L is mid and a is red3 and b is zero -> red" in merged2
    with pytest.raises(ValueError, match="merge_along: expected one of"):
        rulebases.fit_consequents(lab.variables, x, truth, merge_along="H")


def test_fit_consequents_errors():
    hsv = rulebases.load("hsv")
    with pytest.raises(ValueError, match=r"x: expected shape \(N, 3\)"):
        rulebases.fit_consequents(hsv.variables, np.zeros((4, 2)), np.zeros(4, int))
    with pytest.raises(ValueError, match="weights"):
        rulebases.fit_consequents(hsv.variables, np.zeros((4, 3)), np.zeros(4, int), weights="x")


@settings(max_examples=40, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(0, 359.99), st.floats(0, 1), st.floats(0, 1)), min_size=1, max_size=30
    )
)
def test_property_shipped_hsv_output_on_arc_and_nan_iff_silent(points):
    fis = _HSV
    x = np.array(points)
    w = fis.firing_strengths(x)
    y = fis.evaluate(x)
    np.testing.assert_array_equal(np.isnan(y), w.sum(-1) == 0)
    z = fis.constants
    for i in np.flatnonzero(~np.isnan(y)):
        zf = z[w[i] > 0]
        s = np.mod(zf - y[i] + 4.5, 9.0) - 4.5  # signed circular offsets from y
        assert s.min() <= 1e-9 and s.max() >= -1e-9  # fired constants on both sides of y


_HSV = rulebases.load("hsv")
