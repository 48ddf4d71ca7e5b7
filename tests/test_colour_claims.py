"""nao_fusion.studies.colour_claims: the ε trade-off and the chapter 2–3 claims."""

import pandas as pd
import pytest

from nao_fusion.core import threshold
from nao_fusion.evaluation import claims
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
    assert row["value"] == pytest.approx(ref["value"]) and row["holds"] == (ref["ci_low"] > 0)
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
