"""Tests of nao_fusion.core.fuzzy: membership functions, the circular Sugeno system, the LUT."""

import _fuzzy_reference as _reference
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nao_fusion.core import colours, rulebases
from nao_fusion.core.fuzzy import (
    ColourLUT,
    LinguisticVariable,
    MembershipFunction,
    Rule,
    SugenoSystem,
    _pairwise_sum,
    circular_trapezoid,
    colour_map,
    parse_rule,
    trapezoid,
    triangle,
)

INF = np.inf


# ------------------------------------------------------------------ membership functions
def test_trapezoid_values_and_shape():
    x = np.array([[-1.0, 0.0, 0.5], [1.0, 2.5, 4.0]])
    mu = trapezoid(x, 0, 1, 2, 4)
    np.testing.assert_allclose(mu, [[0, 0, 0.5], [1, 0.75, 0]])
    assert mu.shape == x.shape


def test_trapezoid_vertical_edges_and_open_shoulders():
    np.testing.assert_allclose(trapezoid([0.0, 0.1, 0.3], 0, 0, 0.1, 0.2), [1, 1, 0])
    np.testing.assert_allclose(trapezoid([-5.0, 0.15, 9.0], -INF, -INF, 0.1, 0.2), [1, 0.5, 0])
    np.testing.assert_allclose(trapezoid([-5.0, 0.15, 9.0], 0.1, 0.2, INF, INF), [0, 0.5, 1])


def test_triangle():
    np.testing.assert_allclose(triangle([0.0, 0.5, 1.0, 1.5, 2.0], 0, 1, 2), [0, 0.5, 1, 0.5, 0])


def test_circular_trapezoid_wraps_at_360():
    h = np.array([330.0, 342.5, 355.0, 0.0, 5.0, 15.0, 20.0, 180.0, 720.0 - 5.0])
    mu = circular_trapezoid(h, 335, 350, 10, 20)
    np.testing.assert_allclose(mu, [0, 0.5, 1, 1, 1, 0.5, 0, 0, 1])


def test_circular_equals_plain_when_not_wrapping():
    h = np.linspace(0, 359.9, 500)
    np.testing.assert_allclose(
        circular_trapezoid(h, 200, 220, 260, 290), trapezoid(h, 200, 220, 260, 290)
    )


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: trapezoid(0.0, 1, 0, 2, 3), "non-decreasing"),
        (lambda: trapezoid(0.0, -INF, 0, 2, 3), "open left shoulder"),
        (lambda: trapezoid(0.0, 1, 1, 1, 1), "positive length"),
        (lambda: MembershipFunction("triangle", (0, 1)), "expected 3 breakpoints"),
        (lambda: MembershipFunction("gauss", (0, 1)), "expected one of"),
        (lambda: MembershipFunction("circular_trapezoid", (10, 10, 10, 10)), "less than one turn"),
        (lambda: circular_trapezoid(0.0, 0, 200, 100, 300), "less than one turn"),
        (lambda: circular_trapezoid(0.0, 335, 350, 10, 20, period=0), "period"),
        (lambda: circular_trapezoid(0.0, 335, 350, 10, 20, period="360"), "period"),
    ],
)
def test_bad_membership_parameters(call, match):
    with pytest.raises(ValueError, match=match):
        call()


@pytest.mark.parametrize("function", [trapezoid, circular_trapezoid])
def test_membership_of_something_not_a_number_names_x(function):
    with pytest.raises(TypeError, match="x: expected numbers"):
        function("red", 0, 10, 20, 30)
    with pytest.raises(TypeError, match="x: expected numbers"):
        triangle(None, 0, 10, 20)


# ------------------------------------------------------------------ rules
def test_parse_rule_and_weight():
    r = parse_rule("H is orange and S is high and V is low -> brown")
    assert r.premise == (("H", "orange"), ("S", "high"), ("V", "low")) and r.colour == "brown"
    assert r.weight == 1.0
    assert parse_rule("IF x is a THEN red (weight 0.25)").weight == 0.25
    assert parse_rule("x is a → red").colour == "red"


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("H is orange", "cannot parse"),
        ("H orange -> red", "cannot parse clause"),
        ("H is a and H is b -> red", "appears twice"),
    ],
)
def test_parse_rule_errors(text, match):
    with pytest.raises(ValueError, match=match):
        parse_rule(text, where="rule 3")


# ------------------------------------------------------------------ a small system by hand
def _one_input_system(rules, *, extra=()):
    """x in [0, 10]; labels lo (0..4), mid (2..8), hi (6..10), plus extra labels."""
    terms = {
        "lo": MembershipFunction("trapezoid", (-INF, -INF, 2, 4)),
        "mid": MembershipFunction("triangle", (2, 5, 8)),
        "hi": MembershipFunction("trapezoid", (6, 8, INF, INF)),
    }
    terms.update(extra)
    return SugenoSystem([LinguisticVariable("x", terms, range=(0, 10))], rules)


def test_textbook_weighted_average_away_from_seam():
    fis = _one_input_system(["x is lo -> red", "x is mid -> orange", "x is hi -> yellow"])
    x = np.array([[3.0], [5.0], [7.0], [0.0]])
    y = fis.evaluate(x)
    # x = 3: lo 0.5 (red 4), mid 1/3 (orange 6) -> (0.5*4 + 6/3) / (0.5 + 1/3)
    expect3 = (0.5 * 4 + (1 / 3) * 6) / (0.5 + 1 / 3)
    np.testing.assert_allclose(y, [expect3, 6.0, (1 / 3 * 6 + 0.5 * 7) / (1 / 3 + 0.5), 4.0])
    np.testing.assert_allclose(fis.firing_strengths(x)[0], [0.5, 1 / 3, 0.0])


def test_cyan_blue_seam_is_unwrapped_not_brown():
    fis = _one_input_system(["x is lo -> cyan", "x is hi -> blue", "x is mid -> purple"])
    # lo and mid both fire at x = 3: cyan (9) and purple (2) → unwrapped around cyan: 9 and 11
    w = fis.firing_strengths([3.0])
    y = fis.evaluate([3.0])
    expect = (w[0] * 9 + w[2] * 11) / (w[0] + w[2]) - 9  # wrapped back into [0.5, 9.5)
    np.testing.assert_allclose(y, expect)
    # equal cyan and blue: textbook average would give 5 (brown); ours gives the seam, 9.5 ≡ 0.5
    fis2 = _one_input_system(["x is mid -> cyan", "x is mid -> blue"])
    assert float(fis2.evaluate([5.0])) == pytest.approx(0.5)
    assert colours.circular_scale_distance(fis2.evaluate([5.0]), 9) == pytest.approx(0.5)


def test_nan_when_no_rule_fires_and_any_shape():
    fis = _one_input_system(["x is hi -> green"])
    x = np.array([[[1.0], [9.0]], [[7.0], [3.0]]])  # shape (2, 2, 1)
    y = fis.evaluate(x)
    assert y.shape == (2, 2)
    assert np.isnan(y[0, 0]) and np.isnan(y[1, 1]) and y[0, 1] == 8.0 and y[1, 0] == 8.0
    assert fis.firing_strengths(x).shape == (2, 2, 1)


def test_rule_weight_two_equals_rule_written_twice():
    a = _one_input_system(["x is lo -> red (weight 2)", "x is mid -> orange"])
    b = _one_input_system(["x is lo -> red", "x is lo -> red", "x is mid -> orange"])
    x = np.linspace(0, 10, 41)[:, None]
    np.testing.assert_allclose(a.evaluate(x), b.evaluate(x), equal_nan=True)


def test_explain_lists_fired_rules_strongest_first():
    fis = _one_input_system(["x is lo -> red", "x is mid -> orange", "x is hi -> yellow"])
    df = fis.explain([3.0])
    assert list(df["rule"]) == [1, 2] and list(df["colour"]) == ["red", "orange"]
    assert df["share"].sum() == pytest.approx(1.0)
    assert df.attrs["y"] == pytest.approx(float(fis.evaluate([3.0])))
    assert fis.explain([10.0])["rule"].tolist() == [3]
    empty = _one_input_system(["x is hi -> red"]).explain([0.0])
    assert len(empty) == 0 and np.isnan(empty.attrs["y"])


@pytest.mark.parametrize(
    ("rules", "match"),
    [
        (["y is lo -> red"], r"rule 1: unknown variable 'y'"),
        (["x is lo -> red", "x is low -> red"], r"rule 2: unknown label 'low' for variable 'x'"),
        (["x is lo -> magenta"], r"unknown colour 'magenta'"),
    ],
)
def test_system_errors_name_the_rule(rules, match):
    with pytest.raises(ValueError, match=match):
        _one_input_system(rules)


@pytest.mark.parametrize(
    ("x", "exc", "match"),
    [
        (np.zeros((4, 2)), ValueError, r"expected shape \(\.\.\., 1\)"),
        (np.array([[np.nan]]), ValueError, "NaN"),
        (np.array([["a"]]), TypeError, "numeric"),
    ],
)
def test_bad_inputs(x, exc, match):
    fis = _one_input_system(["x is lo -> red"])
    with pytest.raises(exc, match=match):
        fis.evaluate(x)


# ------------------------------------------------------------------ properties (hypothesis)
LABELS = ("lo", "mid", "hi")


@st.composite
def systems_and_inputs(draw):
    n_rules = draw(st.integers(1, 6))
    rules = []
    for _ in range(n_rules):
        label = draw(st.sampled_from(LABELS))
        colour = draw(st.sampled_from(colours.COLOURS))
        weight = draw(st.sampled_from([0.25, 0.5, 1.0, 2.0]))
        rules.append(Rule((("x", label),), colour, weight))
    xs = draw(st.lists(st.floats(0, 10, allow_nan=False), min_size=1, max_size=20))
    return rules, np.array(xs)[:, None]


def _signed(z, y):
    """Signed circular difference z − y in [−4.5, 4.5)."""
    return np.mod(z - y + 4.5, 9.0) - 4.5


@settings(max_examples=60, deadline=None)
@given(systems_and_inputs())
def test_property_y_on_arc_between_fired_constants(case):
    rules, x = case
    fis = _one_input_system(rules)
    w = fis.firing_strengths(x)
    y = fis.evaluate(x)
    z = fis.constants
    for i in range(len(x)):
        fired = w[i] > 0
        if not fired.any():
            continue
        zf = z[fired]
        spread = np.ptp(_signed(zf, zf[np.argmax(w[i][fired])]))
        if spread >= 4.5:  # the fired constants do not fit in a half circle: no unique arc
            continue
        s = _signed(zf, y[i])
        assert s.min() <= 1e-9 and s.max() >= -1e-9
        assert 0.5 <= y[i] < 9.5


@settings(max_examples=60, deadline=None)
@given(systems_and_inputs(), st.sampled_from(LABELS), st.sampled_from(colours.COLOURS))
def test_property_zero_weight_rules_change_nothing(case, label, colour):
    rules, x = case
    base = _one_input_system(rules).evaluate(x)
    more = _one_input_system([*rules, Rule((("x", label),), colour, 0.0)]).evaluate(x)
    np.testing.assert_array_equal(np.isnan(base), np.isnan(more))
    np.testing.assert_allclose(base, more, equal_nan=True, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(systems_and_inputs())
def test_property_nan_only_when_nothing_fires(case):
    rules, x = case
    fis = _one_input_system(rules)
    np.testing.assert_array_equal(np.isnan(fis.evaluate(x)), fis.firing_strengths(x).sum(-1) == 0)


# ------------------------------------------------------------------ lookup table
@pytest.fixture(scope="module")
def hsv_lut():
    return ColourLUT(rulebases.load("hsv"), bits=6)


def test_lut_exact_at_cell_centres(hsv_lut):
    fis = hsv_lut.system
    rng = np.random.default_rng(0)
    q = rng.integers(0, 64, (500, 3))
    centres = hsv_lut.cell_centres()[q] / 255.0
    direct = fis.evaluate(colours.to_hsv(centres))
    lut = hsv_lut.table[(q[:, 0] << 12) | (q[:, 1] << 6) | q[:, 2]]
    np.testing.assert_allclose(lut, direct.astype(np.float32), equal_nan=True, rtol=1e-6)


def test_lut_agrees_with_direct_within_quantisation(hsv_lut):
    fis = hsv_lut.system
    rng = np.random.default_rng(1)
    img = rng.integers(0, 256, (40, 50, 3), dtype=np.uint8)
    fast = colour_map(img, hsv_lut)
    slow = fis.evaluate_rgb(img)
    assert fast.shape == slow.shape == (40, 50)
    both = ~np.isnan(fast) & ~np.isnan(slow)
    # NaN (no colour) only differs for pixels next to the achromatic/black boundary
    assert np.mean(np.isnan(fast) != np.isnan(slow)) < 0.02
    d = colours.circular_scale_distance(fast[both], slow[both])
    assert np.median(d) < 0.02 and np.mean(d < 0.25) > 0.98
    # and the decided colour (nearest constant) is the same almost everywhere
    assert np.mean(np.mod(np.round(fast[both]) - np.round(slow[both]), 9) == 0) > 0.97


def test_lut_bgr_order_and_errors(hsv_lut):
    img = np.array([[[255, 0, 0], [0, 0, 255]]], dtype=np.uint8)
    np.testing.assert_array_equal(hsv_lut(img), hsv_lut(img[..., ::-1], order="bgr"))
    with pytest.raises(ValueError, match="uint8"):
        hsv_lut(img.astype(float))
    with pytest.raises(ValueError, match="bits"):
        ColourLUT(hsv_lut.system, bits=9)
    with pytest.raises(TypeError, match="SugenoSystem"):
        colour_map(img, "hsv")


def test_lab_lut_exact_at_cell_centres():
    lab = rulebases.load("lab")
    lut = ColourLUT(lab, bits=5)
    q = np.random.default_rng(4).integers(0, 32, (300, 3))
    direct = lab.evaluate(colours.to_lab(lut.cell_centres()[q] / 255.0))
    got = lut.table[(q[:, 0] << 10) | (q[:, 1] << 5) | q[:, 2]]
    np.testing.assert_allclose(got, direct.astype(np.float32), equal_nan=True, rtol=1e-6)
    img = (lut.cell_centres()[q].round().astype(np.uint8))[None]  # centres are x.5: rounding
    assert lut(img).shape == (1, 300)  # stays inside the same cell


# ------------------------------------------------------------------ blocked evaluation vs the definition
def _random_inputs(fis, n, seed):
    """Uniform inputs over 1.4 × each variable's range (outside it too), float64 (n, 3)."""
    rng = np.random.default_rng(seed)
    lo = np.array([v.range[0] for v in fis.variables])
    hi = np.array([v.range[1] for v in fis.variables])
    return lo + (hi - lo) * rng.uniform(-0.2, 1.2, (n, len(lo)))


@pytest.mark.parametrize("name", ["hsv", "lab"])
def test_evaluate_equals_the_definition_rule_by_rule(name):
    fis = rulebases.load(name)
    rng = np.random.default_rng(11)
    pixels = rng.integers(0, 256, (30_000, 3), dtype=np.uint8)
    pixels[:256] = np.arange(256, dtype=np.uint8)[:, None]  # greys: no rule fires in HSV
    for x in (fis.inputs_from_rgb(pixels), _random_inputs(fis, 30_000, 12)):
        got, want = fis.evaluate(x), _reference.evaluate(fis, x)
        np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
        assert np.nanmax(np.abs(got - want)) <= 1e-12
        # the firing strengths are the definition's, bit for bit
        np.testing.assert_array_equal(
            fis.firing_strengths(x[:500]), _reference.firing(fis, x[:500])
        )


@pytest.mark.parametrize("name", ["hsv", "lab"])
def test_evaluate_of_an_input_does_not_depend_on_the_others(name):
    fis = rulebases.load(name)
    x = fis.inputs_from_rgb(np.random.default_rng(3).integers(0, 256, (20_000, 3), np.uint8))
    y = fis.evaluate(x)
    perm = np.random.default_rng(4).permutation(len(x))
    np.testing.assert_array_equal(fis.evaluate(x[perm]), y[perm])  # another order, other blocks
    one_by_one = np.array([fis.evaluate(v) for v in x[:300]])  # blocks of one input
    np.testing.assert_array_equal(one_by_one, y[:300])
    np.testing.assert_array_equal(fis.evaluate(x[:5000].reshape(50, 100, 3)).ravel(), y[:5000])


@pytest.mark.parametrize("name", ["hsv", "lab"])
def test_blocked_evaluate_is_the_dense_formula_bit_for_bit(name):
    """Skipping the rules that cannot fire changes no bit: the dense (N, R) formula's y."""
    fis = rulebases.load(name)
    rng = np.random.default_rng(21)
    x = np.concatenate(
        [
            fis.inputs_from_rgb(rng.integers(0, 256, (20_000, 3), np.uint8)),
            _random_inputs(fis, 20_000, 22),
        ]
    )
    dense = np.concatenate([fis._aggregate(fis._firing(part)) for part in np.array_split(x, 10)])
    np.testing.assert_array_equal(fis.evaluate(x), dense)


@pytest.mark.parametrize("n", [*range(1, 20), 63, 64, 65, 127, 128, 129, 200, 300, 1000])
def test_pairwise_sum_of_sparse_rows_is_numpys_sum(n):
    rng = np.random.default_rng(n)
    full = rng.normal(size=(16, n)) * (rng.random((16, n)) < 0.4)
    positions = np.flatnonzero(np.abs(full).sum(axis=0) > 0)
    got = _pairwise_sum([full[:, p] for p in positions], positions, n)
    np.testing.assert_array_equal(np.broadcast_to(got, (16,)), full.sum(axis=1))
    dense = rng.normal(size=(3, n))
    got = _pairwise_sum(list(dense.T), np.arange(n), n)
    np.testing.assert_array_equal(got, dense.sum(axis=1))


@settings(max_examples=60, deadline=None)
@given(systems_and_inputs())
def test_property_evaluate_equals_definition_on_small_systems(case):
    rules, x = case
    fis = _one_input_system(
        rules, extra={"v": MembershipFunction("trapezoid", (4, 4, 6, 6))}
    ).with_rules([*rules, "x is v -> pink"])
    np.testing.assert_allclose(fis.evaluate(x), _reference.evaluate(fis, x), atol=1e-12)


def test_vertical_edges_and_circular_terms_match_the_definition():
    h = MembershipFunction  # vertical edges at 90 and 120; a circular term with a = b
    hue = LinguisticVariable(
        "H",
        {
            "a": h("circular_trapezoid", (350, 350, 30, 60)),
            "b": h("circular_trapezoid", (30, 60, 90, 90)),
            "c": h("trapezoid", (90, 90, 120, 120)),
            "d": h("triangle", (100, 200, 300)),
        },
        range=(0, 360),
        circular=True,
    )
    fis = SugenoSystem(
        [hue], ["H is a -> red", "H is b -> orange", "H is c -> yellow", "H is d -> blue"]
    )
    x = np.r_[np.arange(0.0, 360.0, 0.5), 350.0, 30.0, 60.0, 90.0, 120.0, -10.0, 370.0][:, None]
    np.testing.assert_array_equal(np.isnan(fis.evaluate(x)), np.isnan(_reference.evaluate(fis, x)))
    np.testing.assert_allclose(fis.evaluate(x), _reference.evaluate(fis, x), atol=1e-12)


def test_plain_trapezoids_of_a_split_circular_function_give_its_membership():
    mf = MembershipFunction("circular_trapezoid", (340, 350, 20, 40), period=360.0)
    pieces = mf.plain_trapezoids()
    assert [suffix for suffix, _ in pieces] == ["xa", "xb"]
    h = np.linspace(0, 359.5, 720)
    plain = [MembershipFunction("trapezoid", p)(h) for _, p in pieces]
    np.testing.assert_allclose(np.maximum(*plain), mf(h), atol=1e-12)
    shoulder = MembershipFunction("trapezoid", (-np.inf, -np.inf, 0.2, 0.5))
    assert shoulder.plain_trapezoids() == [("", (-1e6, -1e6, 0.2, 0.5))]
    tri = MembershipFunction("triangle", (0.1, 0.2, 0.5))
    assert tri.plain_trapezoids() == [("", (0.1, 0.2, 0.2, 0.5))]
