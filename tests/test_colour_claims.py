"""nao_fusion.studies.colour_claims: the ε trade-off and the chapter 2–3 claims."""

import pandas as pd
import pytest

from nao_fusion.core import threshold
from nao_fusion.evaluation import claims, statistics
from nao_fusion.studies import colour_claims as cc
from nao_fusion.studies import colour_fusion as cf


def test_eps_tradeoff_is_paired_and_monotone(obs):
    t = cc.eps_tradeoff(obs, "hsv", "nao", 0.1, 0.4, n_boot=200).set_index("metric")
    sub = obs[(obs.split == "test") & (obs.camera == "nao")]
    for eps, col in ((0.1, "rate_low"), (0.4, "rate_high")):
        ref = threshold.outcomes(sub["y_hsv"].to_numpy(), sub["truth"].to_numpy(), eps).mean()
        assert t.loc["coverage", col] == pytest.approx(ref["coverage"])
        assert t.loc["gross", col] == pytest.approx(ref["gross"])
    # a wider certainty zone can only add certain decisions and remove hesitations
    assert t.loc["coverage", "change"] >= 0 and t.loc["gross", "change"] <= 0
    assert (t["ci_low"] <= t["change"] + 1e-12).all() and (
        t["change"] <= t["ci_high"] + 1e-12
    ).all()
    with pytest.raises(ValueError, match="eps_low < eps_high"):
        cc.eps_tradeoff(obs, "hsv", "nao", 0.4, 0.1)
    with pytest.raises(ValueError, match="per-trial rates"):
        cc.eps_tradeoff(obs, "hsv", "nao", 0.1, 0.4, metrics=["selective_risk"])
    with pytest.raises(ValueError, match="camera: no 'test' rows for camera 'kinect'"):
        cc.eps_tradeoff(obs, "hsv", "kinect", 0.1, 0.4)


def test_claims_rows(obs):
    rows = cc.claims_chapter2_3(
        obs, two=("nao", "ip"), three=("nao", "ip", "web"), n_boot=200, spaces=("hsv",)
    )
    table = pd.DataFrame(rows)
    assert list(table.columns) == list(claims.CLAIM_COLUMNS)
    assert table["claim_id"].is_unique
    ids = set(table["claim_id"])
    assert {"ch2_single_unreliable_hsv", "ch3_three_beat_two_hsv"} <= ids
    assert {"ch3_two_beat_single_nao_hsv", "ch3_three_beat_single_web_hsv"} <= ids
    trials = cf.compare_camera_sets(obs, [("nao", "ip"), ("nao", "ip", "web")], "hsv", 0.25)
    ref = cf.paired_difference(trials, "nao+ip/dempster", "nao", n_boot=200)
    row = table.set_index("claim_id").loc["ch3_two_beat_single_nao_hsv"]
    assert row["value"] == pytest.approx(ref["value"])
    assert row["verdict"] == statistics.verdict(ref["ci_low"], ref["ci_high"])
    assert row["mdd"] == pytest.approx((ref["ci_high"] - ref["ci_low"]) / 2)
    # every thesis claim names a section; the forced eps rows are gone
    assert set(table["kind"]) == {"thesis", "question"}
    assert table.set_index("claim_id").loc["ch3_three_beat_two_hsv", "kind"] == "question"
    assert not any("eps_certainty" in i or "eps_reliability" in i for i in ids)
    assert {"ch2_eps_precision_hsv", "ch3_fusion_less_uncertain_nao_ip_nao_hsv"} <= ids
    assert set(table["verdict"]) <= set(statistics.VERDICTS)
    assert row["ci_low"] == pytest.approx(ref["ci_low"])
    # the same call twice gives the same rows (seeded bootstrap)
    again = cc.claims_chapter2_3(
        obs, two=("nao", "ip"), three=("nao", "ip", "web"), n_boot=200, spaces=("hsv",)
    )
    assert pd.DataFrame(again).equals(table)


def test_claims_variant_label(obs):
    rows = cc.claims_chapter2_3(
        obs,
        n_boot=20,
        spaces=["hsv"],
        three=("nao", "ip", "web"),
        variant="v2",
        variant_note="note",
    )
    assert all(r["claim_id"].endswith("_v2") and r["condition"].endswith("; note") for r in rows)


def test_certain_precision_change_is_a_conditional_paired_difference(obs):
    d = cc.certain_precision_change(obs, "hsv", "nao", 0.1, 0.4, n_boot=100)
    sub = obs[(obs.split == "test") & (obs.camera == "nao")]
    for eps, rate in ((0.1, d.rate_a), (0.4, d.rate_b)):
        o = threshold.outcomes(sub.y_hsv.to_numpy(), sub.truth.to_numpy(), eps)
        certain = o.coverage.to_numpy() == 1
        assert rate == pytest.approx(o.reliable.to_numpy()[certain].mean())
    assert d.ci_low <= d.value <= d.ci_high
    with pytest.raises(ValueError, match="eps_low < eps_high"):
        cc.certain_precision_change(obs, "hsv", "nao", 0.4, 0.1)


def test_fusion_uncertainty_claim_counts_not_certain_decisions(obs):
    rows = pd.DataFrame(
        cc.claims_chapter2_3(obs, three=("nao", "ip", "web"), n_boot=50, spaces=["hsv"])
    ).set_index("claim_id")
    r = rows.loc["ch3_fusion_less_uncertain_nao_ip_nao_hsv"]
    assert r["kind"] == "thesis" and "§1.3" in r["source"]
    assert -1 <= r["value"] <= 1 and r["ci_low"] <= r["value"] <= r["ci_high"]
