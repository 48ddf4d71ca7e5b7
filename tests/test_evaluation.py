"""evaluation.statistics and evaluation.tables: the one bootstrap and the shared rate tables."""

import numpy as np
import pandas as pd
import pytest

from nao_fusion.evaluation import calibration, statistics, tables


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


def test_verdict_and_minimum_detectable_difference():
    assert statistics.verdict(0.01, 0.05) == "holds"
    assert statistics.verdict(-0.05, -0.01) == "does not hold"
    assert statistics.verdict(-0.015, 0.012) == "does not hold"  # inside ±2 points
    assert statistics.verdict(-0.03, 0.09) == "inconclusive"
    assert statistics.minimum_detectable_difference(-0.03, 0.09) == pytest.approx(0.06)
    with pytest.raises(ValueError, match="interval"):
        statistics.verdict(0.1, -0.1)
    with pytest.raises(ValueError, match="margin"):
        statistics.verdict(0.0, 0.1, margin=0)


def test_risk_coverage_counts_by_hand():
    score = np.array([0.9, 0.8, 0.6, 0.4])
    correct = np.array([True, False, True, False])
    rc = calibration.risk_coverage(score, correct, [0.0, 0.5, 0.85, 0.95])
    assert rc.coverage.tolist() == [1.0, 0.75, 0.25, 0.0]
    np.testing.assert_allclose(rc.risk.to_numpy()[:3], [0.5, 1 / 3, 0.0])
    assert np.isnan(rc.risk.iloc[3])
    with pytest.raises(TypeError, match="correct"):
        calibration.risk_coverage(score, [1, 0, 1, 0])


def test_calibration_of_a_calibrated_score_is_small():
    rng = np.random.default_rng(0)
    conf = rng.uniform(0.2, 1.0, 20000)
    correct = rng.random(20000) < conf  # right with probability = confidence
    assert calibration.expected_calibration_error(conf, correct) < 0.02
    over = calibration.expected_calibration_error(np.minimum(conf + 0.2, 1.0), correct)
    assert over > 0.15
    table = calibration.calibration_table(conf, correct, n_bins=4)
    assert table.n.sum() == 20000 and table.bin_low.tolist() == [0.0, 0.25, 0.5, 0.75]
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        calibration.calibration_table([1.2], [True])


def test_auroc_matches_pairwise_count():
    rng = np.random.default_rng(1)
    score = rng.integers(0, 5, 200).astype(float)  # many ties
    positive = rng.random(200) < 0.3 + 0.1 * score
    pos, neg = score[positive], score[~positive]
    brute = ((pos[:, None] > neg[None, :]) + 0.5 * (pos[:, None] == neg[None, :])).mean()
    assert calibration.auroc(score, positive) == pytest.approx(brute)
    assert np.isnan(calibration.auroc(score, np.zeros(200, bool)))


def test_set_outcomes_by_hand():
    from nao_fusion.evaluation.rates import set_outcomes

    sets = np.array([0b001, 0b010, 0b011, 0b111, 0])
    truth = np.array([0, 0, 0, 2, 1])
    o = set_outcomes(sets, truth, 3)
    assert o.gross.tolist() == [1, 0, 1, 1, 0]
    assert o.reliable.tolist() == [1, 0, 0, 0, 0]
    assert o.error.tolist() == [0, 1, 0, 0, 0]
    assert o.hesitation.tolist() == [0, 0, 1, 0, 0]
    assert o.ignorance.tolist() == [0, 0, 0, 1, 0]
    assert o.no_decision.tolist() == [0, 0, 0, 0, 1]
    assert o.selective_risk.tolist()[:2] == [0, 1] and o.selective_risk.isna().sum() == 3
    with pytest.raises(ValueError, match="below 2"):
        set_outcomes(np.array([8]), np.array([0]), 3)


def test_describe_masses_leaves_out_negligible_sets():
    col = pd.Series({"{red}": 0.6149, "{pink, red}": 0.001, "Ω": 0.3841})
    assert tables.describe_masses(col) == "m({red}) = 0.61, m(Ω) = 0.38"
    with pytest.raises(TypeError, match="column"):
        tables.describe_masses([0.5])


# -- statistics of the non-distinct study: any statistic of the means or of the trials --------


def test_bootstrap_statistic_of_a_mean_is_the_bootstrap_interval():
    rng = np.random.default_rng(4)
    x = (rng.random((80, 2)) < [0.7, 0.4]).astype(float)
    low, high = statistics.bootstrap_interval(x, n_boot=300, seed=9)
    got = statistics.bootstrap_statistic(x, lambda m: m[:, 0] - m[:, 1], n_boot=300, seed=9)
    diff = statistics.paired_difference(x[:, 0], x[:, 1], n_boot=300, seed=9)
    assert got == pytest.approx((diff.ci_low, diff.ci_high))
    first = statistics.bootstrap_statistic(x, lambda m: m[:, 0], n_boot=300, seed=9)
    assert first == pytest.approx((low[0], high[0]))
    with pytest.raises(ValueError, match="one per resample"):
        statistics.bootstrap_statistic(x, lambda m: m, n_boot=10)
    with pytest.raises(TypeError, match="callable"):
        statistics.bootstrap_statistic(x, 3)


def test_bootstrap_function_matches_a_brute_force_resample():
    rng = np.random.default_rng(5)
    x = rng.random(50)
    got = statistics.bootstrap_function(
        lambda idx: float(np.median(x[idx])), 50, n_boot=200, seed=3
    )
    draws = np.random.default_rng(3)
    values = [np.median(x[draws.integers(0, 50, size=50)]) for _ in range(200)]
    assert got == pytest.approx(tuple(np.quantile(values, [0.025, 0.975])))
    assert np.isnan(statistics.bootstrap_function(lambda idx: 0.0, 5, n_boot=0)[0])
    with pytest.raises(ValueError, match="n:"):
        statistics.bootstrap_function(lambda idx: 0.0, 0)


def test_selective_risk_and_brier_score():
    score = [0.9, 0.8, 0.8, 0.3, -1.0]
    correct = np.array([True, False, True, True, False])
    assert calibration.selective_risk(score, correct, 0.4) == pytest.approx(
        0.5
    )  # ties: trial order
    assert calibration.selective_risk(score, correct, 1.0) == pytest.approx(0.4)
    assert calibration.selective_risk(score, correct, 0.2) == 0.0
    with pytest.raises(ValueError, match="coverage"):
        calibration.selective_risk(score, correct, 0.0)
    p = np.array([[1.0, 0.0], [0.5, 0.5], [0.0, 1.0]])
    np.testing.assert_allclose(calibration.brier_score(p, [0, 0, 0]), [0.0, 0.5, 2.0])
    with pytest.raises(ValueError, match="truth"):
        calibration.brier_score(p, [0, 2, 0])
    with pytest.raises(ValueError, match=r"row 1 summing to 1\.1"):
        calibration.brier_score(np.array([[1.0, 0.0], [0.5, 0.6]]), [0, 0])
    with pytest.raises(ValueError, match="in \\[0, 1\\]"):
        calibration.brier_score(np.array([[1.5, -0.5]]), [0])


def test_prose_renderers_refuse_what_they_cannot_print():
    """interval_text refuses a NaN ("nan [nan, nan]" in prose says nothing); markdown_table
    refuses what is not a table, or a table without columns (it gave a broken table)."""
    assert tables.interval_text(0.5, 0.25, 0.75) == "0.50 [0.25, 0.75]"
    for args in ((np.nan, 0.1, 0.2), (0.1, 0.0, np.inf)):
        with pytest.raises(ValueError, match="expected a finite number"):
            tables.interval_text(*args)
    with pytest.raises(TypeError, match="value: expected a number"):
        tables.interval_text("0.5", 0.1, 0.2)
    with pytest.raises(TypeError, match="table: expected a DataFrame"):
        tables.markdown_table([[1, 2]])
    with pytest.raises(ValueError, match="at least one column"):
        tables.markdown_table(pd.DataFrame())
    assert tables.markdown_table(pd.DataFrame({"a": []})) == "| a |\n|---|"
