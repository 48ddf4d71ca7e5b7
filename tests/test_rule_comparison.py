"""nao_fusion.studies.rule_comparison on the synthetic observations (tests/conftest.py)."""

import numpy as np
import pandas as pd
import pytest

from nao_fusion.core import belief
from nao_fusion.studies import colour_fusion, rule_comparison

SETS = [("nao", "ip"), ("nao", "ip", "web")]


@pytest.fixture(scope="module")
def fusions(obs):
    return rule_comparison.fuse_camera_sets(obs, SETS, ["hsv"], 0.25)


def test_fused_masses_give_fuse_decisions(obs, fusions):
    trials = colour_fusion.fuse(obs, SETS[0], "hsv", 0.25)
    fused = fusions[("hsv", "nao+ip")]
    for rule, m in fused.fused.items():
        decision, confidence = rule_comparison.decision_confidence(m)
        np.testing.assert_array_equal(decision, trials[rule].to_numpy())
        top = m.pignistic().max(axis=-1)
        np.testing.assert_allclose(confidence[decision >= 0], top[decision >= 0])
        assert (confidence[decision < 0] == -1).all()


def test_dempster_and_yager_agree_at_tau_zero_and_differ_with_rejection(fusions):
    rc = rule_comparison.risk_coverage_by_rule(fusions, taus=[0.0, 0.6, 0.9])
    assert set(rc.columns) >= {"space", "cameras", "rule", "tau", "coverage", "risk"}
    two = rc[rc.cameras == "nao+ip"].set_index(["rule", "tau"])
    # same decisions (a theorem), so the same coverage and risk without rejection …
    assert two.loc[("dempster", 0.0), "coverage"] == two.loc[("yager", 0.0), "coverage"]
    assert two.loc[("dempster", 0.0), "risk"] == two.loc[("yager", 0.0), "risk"]
    # … but Yager's BetP is shrunk towards 1/9 by the conflict: it decides less at τ > 0
    assert two.loc[("yager", 0.9), "coverage"] <= two.loc[("dempster", 0.9), "coverage"]
    assert (
        rc.groupby(["space", "cameras", "rule"]).coverage.apply(lambda c: c.is_monotonic_decreasing)
    ).all()


def test_calibration_summary_matches_its_bins(fusions):
    summary, bins = rule_comparison.calibration_by_rule(fusions, n_bins=5)
    assert len(summary) == len(SETS) * len(rule_comparison.RULES)
    for _, row in summary.iterrows():
        b = bins[(bins.cameras == row.cameras) & (bins.rule == row.rule)]
        assert b.n.sum() == row.n
        ece = (b.n / b.n.sum() * (b.accuracy - b.confidence).abs()).sum()
        assert row.ece == pytest.approx(ece)
        assert 0 <= row.ece <= 1


def test_conflict_warning_counts_wrong_decisions(fusions):
    warn = rule_comparison.conflict_warning(fusions)
    assert ((warn.auroc >= 0) & (warn.auroc <= 1)).all()
    assert (warn.n_wrong <= warn.n).all()


def test_set_rates_read_fused_sets_and_single_cameras_alike(obs, fusions):
    t = rule_comparison.set_rates_by_rule(fusions, obs, 0.25, n_boot=50)
    wide = t.pivot_table(index=["cameras", "rule"], columns="metric", values="value")
    parts = wide[["coverage", "hesitation", "ignorance", "no_decision"]].sum(axis=1)
    np.testing.assert_allclose(parts.to_numpy(), 1.0)  # every trial is exactly one case
    assert (wide.loc[("nao+ip", "alone:nao"), "ignorance"]) == 0
    assert (wide["reliable"] <= wide["gross"] + 1e-12).all()
    # a certain fused decision is the max-BetP colour: reliable ≤ the max-BetP rate
    trials = colour_fusion.fuse(obs, SETS[0], "hsv", 0.25)
    rate = (trials["dempster"] == trials["truth"]).mean()
    assert wide.loc[("nao+ip", "dempster"), "reliable"] <= rate + 1e-12
    with pytest.raises(ValueError, match="eps"):
        rule_comparison.set_rates_by_rule(fusions, obs, 0.7)


def test_decide_set_of_a_certain_mass_is_its_colour(colour_frame):
    m = colour_frame.mass({("red",): 0.9, colour_frame.labels: 0.1})
    assert colour_frame.to_labels(int(belief.decide_set(m))) == ("red",)


def test_decision_differences_merge_yager_into_dempster(obs):
    trials = colour_fusion.compare_camera_sets(obs, SETS, "hsv", 0.25)
    diff = rule_comparison.decision_differences(trials, SETS, rule_comparison.RULES)
    assert set(diff["rule"]) == {"yager", "florea"} and (diff["n"] == len(trials)).all()
    assert (diff.loc[diff.rule == "yager", "n_differ"] == 0).all()  # by theorem
    for _, row in diff.iterrows():
        n = (trials[row["method"]] != trials[row["reference_method"]]).sum()
        assert row["n_differ"] == n
    names = rule_comparison.distinct_rule_methods(diff)
    label = colour_fusion.set_label(SETS[0])
    assert names[f"{label}/yager"] is None
    assert names[f"{label}/dempster"].startswith(f"{label}/dempster = yager")
    # a rule that differs somewhere keeps its column
    forced = diff.assign(n_differ=[0, 3] * (len(diff) // 2))
    names = rule_comparison.distinct_rule_methods(forced)
    assert names[f"{label}/florea"] == f"{label}/florea"
    assert names[f"{label}/dempster"] == f"{label}/dempster = yager"
    both_agree = diff.assign(n_differ=0)
    names = rule_comparison.distinct_rule_methods(both_agree, merge=["yager"])
    assert names[f"{label}/dempster"] == f"{label}/dempster = yager"
    assert names[f"{label}/florea"] is None
    names = rule_comparison.distinct_rule_methods(both_agree)
    assert names[f"{label}/dempster"] == f"{label}/dempster = yager = florea"
    with pytest.raises(ValueError, match="trials: no decision column"):
        rule_comparison.decision_differences(trials, [("nao", "kinect")], ["yager"])
    with pytest.raises(ValueError, match="differences: expected"):
        rule_comparison.distinct_rule_methods(pd.DataFrame({"rule": []}))


def test_risk_at_coverage_interpolates_one_curve(fusions):
    rc = rule_comparison.risk_coverage_by_rule(fusions)
    g = rc[(rc.cameras == "nao+ip") & (rc.rule == "dempster") & rc.risk.notna()]
    g = g.sort_values("coverage")
    got = rule_comparison.risk_at_coverage(rc, "hsv", "nao+ip", "dempster", 0.5)
    assert got == pytest.approx(np.interp(0.5, g.coverage, g.risk))
    with pytest.raises(ValueError, match="no decided points"):
        rule_comparison.risk_at_coverage(rc, "lab", "nao+ip", "dempster")
    with pytest.raises(ValueError, match="coverage"):
        rule_comparison.risk_at_coverage(rc, "hsv", "nao+ip", "dempster", 1.5)


def test_decision_criteria_agree_for_dempster_and_yager_and_match_decide(fusions):
    table = rule_comparison.decision_criteria_by_rule(fusions, n_boot=50, seed=0)
    assert set(table["criterion"]) == set(rule_comparison.CRITERIA)
    # by theorem Yager decides as Dempster under every criterion
    yager = table[table["rule"] == "yager"]
    assert (yager["n_differ_reference"] == 0).all()
    pignistic = table[table["criterion"] == "pignistic"]
    assert (pignistic["n_differ_pignistic"] == 0).all()
    # each rate is the share of decide(...) == truth, inside its interval
    fused = fusions[("hsv", "nao+ip")]
    truth = fused.trials["truth"].to_numpy()
    for criterion in rule_comparison.CRITERIA:
        d = belief.decide(fused.fused["florea"], criterion, ties="reject")
        row = table[
            (table["cameras"] == "nao+ip")
            & (table["rule"] == "florea")
            & (table["criterion"] == criterion)
        ].iloc[0]
        assert row["rate"] == pytest.approx(np.mean(d == truth))
        assert row["ci_low"] <= row["rate"] <= row["ci_high"]


def test_decision_criteria_refuse_unknown_criterion_and_missing_reference(fusions):
    with pytest.raises(ValueError, match="criteria"):
        rule_comparison.decision_criteria_by_rule(fusions, criteria=["median"])
    with pytest.raises(ValueError, match="reference"):
        rule_comparison.decision_criteria_by_rule(fusions, reference="pcr6", n_boot=0)
