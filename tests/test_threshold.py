"""Tests of nao_fusion.core.threshold: the ε decision, the rates and their bootstrap CIs."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nao_fusion.core import colours, threshold
from nao_fusion.core.fuzzy import LinguisticVariable, MembershipFunction, SugenoSystem
from nao_fusion.core.threshold import NO_COLOUR, decide, outcomes
from nao_fusion.evaluation.rates import detection_rates, risk_coverage
from nao_fusion.evaluation.statistics import bootstrap_interval

BLUE, PURPLE, PINK, RED, BROWN, ORANGE = 0, 1, 2, 3, 4, 5
CYAN = 8


def test_certain_and_hesitation_zones():
    lo, up, ok = decide([4.0, 4.2, 4.3, 4.5, 3.8, 1.0], 0.25)
    assert ok.tolist() == [True, True, False, False, True, True]
    assert lo.tolist() == [RED, RED, RED, RED, RED, BLUE]
    assert up.tolist() == [RED, RED, BROWN, BROWN, RED, BLUE]
    lo, up, ok = decide(3.6, 0.25)  # between pink (3) and red (4)
    assert (int(lo), int(up), bool(ok)) == (PINK, RED, False)


def test_cyan_blue_seam_hesitation():
    lo, up, ok = decide([9.4, 0.6, 9.5, 0.5, 9.1], 0.2)
    assert lo.tolist() == [CYAN, CYAN, CYAN, CYAN, CYAN]
    assert up.tolist() == [BLUE, BLUE, BLUE, BLUE, CYAN]
    assert ok.tolist() == [False, False, False, False, True]


def test_a_constant_up_to_rounding_is_certain_at_eps_zero():
    # one ulp either side of red, as Σwz/Σw gives when every fired rule concludes red
    y = np.array([4.0, np.nextafter(4.0, 5.0), np.nextafter(4.0, 3.0), 4.0 + 4 * 2.0**-50])
    assert decide(y, 0.0)[2].all()
    assert not decide([4.0 + 1e-6, 4.0 - 1e-6], 0.0)[2].any()
    assert decide(4.25 + 1e-12, 0.25)[2] and not decide(4.25 + 1e-6, 0.25)[2]
    a = LinguisticVariable(
        "a",
        {
            "low": MembershipFunction("trapezoid", (-np.inf, -np.inf, 0.0, 1.0)),
            "high": MembershipFunction("trapezoid", (0.0, 1.0, np.inf, np.inf)),
        },
        "unit",
        (0.0, 1.0),
    )
    fis = SugenoSystem([a], ["a is low -> brown (weight 0.3)", "a is high -> brown (weight 0.7)"])
    y = fis.evaluate(np.linspace(0, 1, 1001)[:, None])
    assert (y != 5.0).any()  # the sum rounds off brown's 5 for some inputs ...
    assert decide(y, 0.0)[2].all()  # ... and brown is certain everywhere all the same


def test_nan_is_no_colour_and_shape_kept():
    y = np.array([[np.nan, 2.0], [7.0, np.nan]])
    lo, up, ok = decide(y, 0.3)
    assert lo.shape == y.shape
    assert lo[0, 0] == up[0, 0] == NO_COLOUR and not ok[0, 0]
    assert lo[0, 1] == PURPLE and ok[1, 0]


def test_eps_limits():
    y = np.linspace(0.5, 9.49, 200)
    assert decide(y, 0.5)[2].all()
    ok0 = decide(y, 0.0)[2]
    assert ok0.sum() == np.isin(y, np.arange(1, 10)).sum()


@pytest.mark.parametrize(
    ("eps", "exc", "match"),
    [
        (0.6, ValueError, r"eps: expected a number in \[0, 0.5\], got 0.6"),
        (-0.1, ValueError, "eps"),
        ("0.2", TypeError, "eps"),
        (True, TypeError, "eps"),
    ],
)
def test_bad_eps(eps, exc, match):
    with pytest.raises(exc, match=match):
        decide([4.0], eps)


def test_bad_y():
    with pytest.raises(ValueError, match="infinite"):
        decide([np.inf], 0.2)
    with pytest.raises(TypeError, match="numeric"):
        decide(["a"], 0.2)


@settings(max_examples=80, deadline=None)
@given(st.floats(0.5, 9.499), st.floats(0, 0.5))
def test_property_decision_brackets_y(y, eps):
    lo, up, ok = decide(y, eps)
    c = np.array([colours.SCALE[k] for k in colours.COLOURS], float)
    d_lo = colours.circular_scale_distance(y, c[lo])
    d_up = colours.circular_scale_distance(y, c[up])
    if ok:
        assert lo == up and d_lo <= eps + 1e-12
    else:
        assert lo != up and d_lo + d_up == pytest.approx(1.0)  # the two constants around y
        assert min(d_lo, d_up) > eps


def test_outcomes_by_hand():
    y = np.array([4.0, 4.4, 5.0, np.nan, 3.6])
    truth = np.array([RED, BROWN, RED, RED, RED])
    o = outcomes(y, truth, 0.25)
    assert o["reliable"].tolist() == [1, 0, 0, 0, 0]
    assert o["gross"].tolist() == [1, 1, 0, 0, 1]
    assert o["error"].tolist() == [0, 0, 1, 0, 0]
    assert o["coverage"].tolist() == [1, 0, 1, 0, 0]
    assert o["hesitation"].tolist() == [0, 1, 0, 0, 1]
    assert o["no_colour"].tolist() == [0, 0, 0, 1, 0]
    np.testing.assert_array_equal(o["selective_risk"], [0, np.nan, 1, np.nan, np.nan])


def test_detection_rates_table():
    rng = np.random.default_rng(0)
    truth = rng.integers(0, 9, 400)
    y = np.mod(truth + 1 + rng.normal(0, 0.25, 400) - 0.5, 9) + 0.5
    df = detection_rates(y, truth, [0.1, 0.3], n_boot=200, seed=1)
    assert set(df.columns) == {"eps", "colour", "metric", "value", "ci_low", "ci_high", "n"}
    assert set(df["colour"]) == {"all", *colours.COLOURS}
    overall = df[(df.colour == "all") & (df.eps == 0.3)].set_index("metric")["value"]
    o = outcomes(y, truth, 0.3)
    assert overall["reliable"] == pytest.approx(o["reliable"].mean())
    assert overall["gross"] >= overall["reliable"]
    assert overall["coverage"] == pytest.approx(overall["reliable"] + overall["error"])
    row = df[(df.colour == "all") & (df.eps == 0.3) & (df.metric == "reliable")].iloc[0]
    assert row.ci_low <= row.value <= row.ci_high and row.ci_high - row.ci_low < 0.15
    # larger eps: more coverage, same or more error
    a = df[(df.colour == "all") & (df.metric == "coverage")].set_index("eps")["value"]
    assert a[0.3] >= a[0.1]
    # seeded
    again = detection_rates(y, truth, [0.1, 0.3], n_boot=200, seed=1)
    pd.testing.assert_frame_equal(df, again)


def test_detection_rates_names_and_groups():
    y = np.array([1.0, 2.0, 4.0, 4.0, np.nan, 9.0])
    truth = ["blue", "purple", "red", "red", "red", "cyan"]
    df = detection_rates(y, truth, 0.2, by=["a", "a", "a", "b", "b", "b"], n_boot=0)
    assert "group" in df.columns and set(df["group"]) == {"a", "b"}
    rb = df[(df.group == "b") & (df.colour == "red") & (df.metric == "reliable")].iloc[0]
    assert rb.value == 0.5 and rb.n == 2 and np.isnan(rb.ci_low)


def test_bootstrap_ci_covers_binomial_truth():
    rng = np.random.default_rng(5)
    truth = np.full(300, RED)
    y = np.where(rng.random(300) < 0.7, 4.0, 6.0)
    df = detection_rates(y, truth, 0.2, n_boot=500, seed=2)
    r = df[(df.colour == "all") & (df.metric == "reliable")].iloc[0]
    se = np.sqrt(r.value * (1 - r.value) / 300)
    assert r.ci_low == pytest.approx(r.value - 1.96 * se, abs=0.015)
    assert r.ci_high == pytest.approx(r.value + 1.96 * se, abs=0.015)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"truth": [0, 1]}, r"truth: expected shape \(3,\)"),
        ({"truth": [0, 1, 9]}, "indices must lie"),
        ({"truth": ["red", "red", "teal"]}, "expected one of"),
        ({"eps": []}, "at least one"),
        ({"n_boot": -1}, "n_boot"),
        ({"by": [1, 2]}, "by: expected shape"),
    ],
)
def test_detection_rates_errors(kwargs, match):
    args = {"y": [1.0, 2.0, 3.0], "truth": [0, 1, 2], "eps": 0.2} | kwargs
    with pytest.raises(ValueError, match=match):
        detection_rates(**args)


def test_risk_coverage_monotone():
    rng = np.random.default_rng(3)
    truth = rng.integers(0, 9, 300)
    y = np.mod(truth + 1 + rng.normal(0, 0.3, 300) - 0.5, 9) + 0.5
    rc = risk_coverage(y, truth)
    assert rc.shape[0] == 51 and rc["eps"].iloc[-1] == 0.5
    assert np.all(np.diff(rc["coverage"]) >= 0)
    assert rc["coverage"].iloc[-1] == 1.0
    assert np.all(np.diff(rc["gross"]) <= 1e-12)  # hesitating pairs contain the truth more often
    with pytest.raises(ValueError, match="eps"):
        risk_coverage(y, truth, [0.7])
    assert threshold.METRICS[0] == "gross"


def test_bootstrap_ci_shapes_nan_columns_and_seed():
    rng = np.random.default_rng(0)
    ind = np.column_stack([rng.random(50) < 0.3, np.full(50, np.nan)]).astype(float)
    lo, hi = bootstrap_interval(ind, n_boot=300, seed=np.random.default_rng(1))
    assert lo.shape == hi.shape == (2,)
    assert lo[0] < ind[:, 0].mean() < hi[0] and np.isnan(lo[1]) and np.isnan(hi[1])
    again = bootstrap_interval(ind, n_boot=300, seed=np.random.default_rng(1))
    np.testing.assert_array_equal(lo, again[0])
    # many samples: resampled in blocks, same result as the documented quantiles of means
    big = (rng.random((20000, 1)) < 0.5).astype(float)
    lo_b, hi_b = bootstrap_interval(big, n_boot=400, seed=2)
    assert hi_b[0] - lo_b[0] == pytest.approx(2 * 1.96 * np.sqrt(0.25 / 20000), rel=0.2)
    with pytest.raises(ValueError, match=r"indicators: expected shape \(n, M\)"):
        bootstrap_interval(np.zeros(3), n_boot=10)


def test_decision_rgb_colours():
    from nao_fusion.plotting import colour as plotting_colour

    lo, up, ok = decide(np.array([4.0, 4.5, np.nan]), 0.25)
    rgb = plotting_colour.decision_rgb(lo, up, ok)
    assert rgb.shape == (3, 3)
    np.testing.assert_allclose(rgb[0], colours.DISPLAY_RGB["red"])
    np.testing.assert_allclose(rgb[2], plotting_colour.NO_COLOUR_RGB)
    assert not np.allclose(rgb[1], colours.DISPLAY_RGB["red"])
    # every hesitation mix is pale, "no colour" is dark: the two can never look the same
    n = len(colours.COLOURS)
    lo_all, up_all = np.meshgrid(np.arange(n), np.arange(n))
    mixes = plotting_colour.decision_rgb(lo_all, up_all, np.zeros_like(lo_all, dtype=bool))
    assert mixes.min() - max(plotting_colour.NO_COLOUR_RGB) > 0.2


def test_decision_labels():
    labels = threshold.decision_labels(*decide([4.0, 4.5, np.nan, 9.5], 0.25))
    assert labels.tolist() == ["red", "red|brown", "no colour", "cyan|blue"]
    with pytest.raises(ValueError, match="one shape"):
        threshold.decision_labels([0], [0, 1], [True])
