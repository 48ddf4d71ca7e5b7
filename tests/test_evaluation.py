"""evaluation.statistics and evaluation.tables: the one bootstrap and the shared rate tables."""

import numpy as np
import pandas as pd
import pytest

from nao_fusion.evaluation import statistics, tables


def test_paired_difference_matches_a_brute_force_resample():
    rng = np.random.default_rng(3)
    a = rng.random(60) < 0.8
    b = rng.random(60) < 0.6
    got = statistics.paired_difference(a, b, n_boot=300, seed=7)
    # brute force: the same draws, one resample at a time
    draws = np.random.default_rng(7).integers(0, 60, size=(300, 60))
    diffs = np.array([a[d].mean() - b[d].mean() for d in draws])
    lo, hi = np.quantile(diffs, [0.025, 0.975])
    assert got.value == pytest.approx(a.mean() - b.mean())
    assert (got.ci_low, got.ci_high) == pytest.approx((lo, hi))
    assert (got.rate_a, got.rate_b, got.n) == (pytest.approx(a.mean()), pytest.approx(b.mean()), 60)
    assert statistics.paired_difference(a, a, n_boot=50).as_dict()["ci_high"] == 0.0


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"a": [1.0, 0.0], "b": [1.0]}, ValueError, "a, b"),
        ({"a": [1.0, np.nan], "b": [1.0, 0.0]}, ValueError, "NaN"),
        ({"a": [1.0], "b": [1.0], "level": 1.5}, ValueError, "level"),
        ({"a": [1.0], "b": [1.0], "n_boot": -3}, ValueError, "n_boot"),
        ({"a": [1.0], "b": [1.0], "seed": "x"}, TypeError, "seed"),
    ],
)
def test_paired_difference_errors(kwargs, error, match):
    with pytest.raises(error, match=match):
        statistics.paired_difference(**kwargs)


def test_rate_table_per_class_and_overall():
    decisions = pd.DataFrame({"cam": [0, 1, 1, 2, -1, 0], "fused": [0, 1, 2, 2, 1, 0]})
    truth = np.array([0, 1, 2, 2, 1, 0])
    correct = tables.correct_table(decisions, truth, ["cam", "fused"])
    t = tables.rate_table(correct, truth, labels=["x", "y", "z"], class_column="obj", n_boot=0)
    got = t.set_index(["obj", "method"])["rate"]
    assert got[("all", "cam")] == pytest.approx(4 / 6)
    assert got[("all", "fused")] == 1.0
    assert got[("z", "cam")] == 0.5 and got[("y", "cam")] == 0.5
    assert list(t.columns) == ["obj", "method", "rate", "ci_low", "ci_high", "n"]
    with_ci = tables.rate_table(correct, n_boot=200, seed=1)
    assert (with_ci.ci_low <= with_ci.rate).all() and (with_ci.rate <= with_ci.ci_high).all()
    with pytest.raises(ValueError, match="labels"):
        tables.rate_table(correct, truth)
    with pytest.raises(TypeError, match="boolean"):
        tables.rate_table(decisions)
    with pytest.raises(ValueError, match="no decision column"):
        tables.correct_table(decisions, truth, ["nope"])


def test_rates_by_condition_does_not_depend_on_other_conditions():
    rng = np.random.default_rng(0)
    correct = pd.DataFrame({"m": rng.random(40) < 0.7})
    light = np.array(["day", "tungsten"] * 20)
    both = tables.rates_by_condition(correct, light, name="lighting", n_boot=100)
    alone = tables.rates_by_condition(
        correct[light == "day"], light[light == "day"], name="lighting", n_boot=100
    )
    pd.testing.assert_frame_equal(both[both.lighting == "day"], alone)
    assert both.lighting.tolist() == ["day", "tungsten"]
    with pytest.raises(ValueError, match="condition"):
        tables.rates_by_condition(correct, light[:3])


def test_confusion_matrix_counts_no_decision():
    cm = tables.confusion_matrix([0, 1, -1, 1], [0, 0, 1, 1], ["a", "b"])
    assert cm.loc["a"].tolist() == [1, 1, 0]
    assert cm.loc["b"].tolist() == [0, 1, 1]
    with pytest.raises(ValueError, match="class indices"):
        tables.confusion_matrix([0, 5], [0, 1], ["a", "b"])
