"""nao_fusion.studies.non_distinct on the synthetic observations of conftest.py."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from nao_fusion.core import belief, colours
from nao_fusion.evaluation import statistics
from nao_fusion.evaluation.claims import CLAIM_COLUMNS, KINDS
from nao_fusion.studies import colour_fusion
from nao_fusion.studies import non_distinct as nd

CAMS = ["nao", "ip", "web"]
SPACE, EPS = "hsv", 0.25


def test_copy_camera_duplicates_the_rows(obs):
    doubled = nd.copy_camera(obs, "ip")
    copy = doubled[doubled["camera"] == "ip_copy"].reset_index(drop=True)
    original = obs[obs["camera"] == "ip"].reset_index(drop=True)
    pd.testing.assert_frame_equal(copy.drop(columns="camera"), original.drop(columns="camera"))
    with pytest.raises(ValueError, match="not in obs"):
        nd.copy_camera(obs, "xtion")
    with pytest.raises(ValueError, match="already in obs"):
        nd.copy_camera(doubled, "ip")


def test_discounts_are_learned_on_the_calibration_split_only(obs):
    learned = nd.learn_discounts(obs, SPACE, EPS)
    shuffled = obs.copy()
    test = shuffled["split"] == "test"
    shuffled.loc[test, "y_hsv"] = np.random.default_rng(0).permutation(
        shuffled.loc[test, "y_hsv"].to_numpy()
    )
    again = nd.learn_discounts(shuffled, SPACE, EPS)
    pd.testing.assert_frame_equal(learned.contextual, again.contextual)
    pd.testing.assert_series_equal(learned.plain, again.plain)
    pd.testing.assert_series_equal(learned.reliable_rate, again.reliable_rate)
    table = learned.table()
    assert set(table["discounting"]) == {"reliable-rate", "plain", "contextual"}
    assert (table["reliability"].between(0, 1)).all()
    assert (table["n"] == (obs["split"] == "calibration").sum() // len(CAMS)).all()


def test_learned_contextual_reliabilities_match_evtools_fit_cd(obs):
    learning = pytest.importorskip("evtools.learning")
    from evtools.dsvector import DSVector

    from nao_fusion.core import masses

    learned = nd.learn_discounts(obs, SPACE, EPS)
    labels = list(colours.COLOURS)
    for cam in CAMS:
        rows = obs[(obs["camera"] == cam) & (obs["split"] == "calibration")]
        m = masses.from_fuzzy_output(rows["y_hsv"].to_numpy(), EPS)
        predictions = [DSVector.from_sparse(labels, m[i].to_dict()) for i in range(m.size)]
        theirs = learning.fit_cd(predictions, list(rows["truth"]))
        np.testing.assert_allclose(
            learned.contextual.loc[cam].to_numpy(),
            [theirs[frozenset({c})] for c in labels],
            atol=1e-12,
        )


def test_reliable_rate_fusion_is_the_chapter_3_pipeline(obs):
    fusions = nd.fuse_discounted(obs, [CAMS[:2], CAMS], SPACE, EPS, rules=["dempster", "yager"])
    table = nd.decision_table(fusions, SPACE)
    reference = colour_fusion.compare_camera_sets(
        obs, [CAMS[:2], CAMS], SPACE, EPS, rules=["dempster", "yager"]
    )
    for column in ["nao", "ip", "web", "nao+ip/dempster", "nao+ip+web/yager"]:
        np.testing.assert_array_equal(table[column], reference[column])


def test_contextual_fusion_and_its_dogmatic_inputs(obs):
    learned = nd.learn_discounts(obs, SPACE, EPS)
    fusions = nd.fuse_discounted(obs, [CAMS], SPACE, EPS, learned=learned, discounting="contextual")
    fused = fusions[(SPACE, "nao+ip+web")]
    for cam, m, d in zip(fused.cameras, fused.per_camera, fused.discounted, strict=True):
        expected = belief.contextual_discount(m, learned.contextual.loc[cam].to_numpy())
        assert d.allclose(expected)
    # Dempster by the dense transforms equals the sparse rule on the same masses
    sparse = belief.combine(fused.discounted, "dempster", on_total_conflict="vacuous")
    assert fused.fused["dempster"].allclose(sparse, atol=1e-10)
    counts = nd.dogmatic_counts(fusions)
    for cam, m in zip(fused.cameras, fused.discounted, strict=True):
        n = int((np.asarray(m.mass_of(m.frame.omega)) <= 0).sum())
        assert counts.set_index("camera").loc[cam, "dogmatic"] == n
    reliable = nd.dogmatic_counts(nd.fuse_discounted(obs, [CAMS], SPACE, EPS, learned=learned))
    assert (reliable["dogmatic"] == 0).all()
    with pytest.raises(ValueError, match="discounting"):
        nd.fuse_discounted(obs, [CAMS], SPACE, EPS, learned=learned, discounting="heavy")
    with pytest.raises(ValueError, match="not of 'lab'"):
        nd.fuse_discounted(obs, [CAMS], "lab", EPS, learned=learned)


def test_the_copy_changes_dempster_but_not_the_cautious_rule(obs):
    table = nd.copy_test(obs, SPACE, EPS, base=["nao", "ip"], copy_of="ip", n_boot=50).set_index(
        "rule"
    )
    cautious = table.loc["normalized_cautious"]
    assert cautious["n_changed"] == 0 and cautious["max_change"] <= 1e-10
    assert cautious["value"] == 0.0 and cautious["brier_change"] == pytest.approx(0, abs=1e-12)
    dempster = table.loc["dempster"]
    assert dempster["max_change"] > 0.01
    assert dempster["confidence_with"] > dempster["confidence_without"]  # counted twice
    assert set(table.index) == set(nd.COMPARED_RULES)
    with pytest.raises(ValueError, match="copy_of"):
        nd.copy_test(obs, SPACE, EPS, base=["nao", "ip"], copy_of="web")


def _pair_trials(cells: dict[tuple[bool, bool], int], wrong_alike: int = 0) -> pd.DataFrame:
    """A trials table of two cameras with the given (a right, b right) counts."""
    rows = []
    for (a_right, b_right), count in cells.items():
        for _ in range(count):
            rows.append({"truth": 0, "a": 0 if a_right else 1, "b": 0 if b_right else 2})
    table = pd.DataFrame(rows)
    both = table.index[(table["a"] != 0) & (table["b"] != 0)][:wrong_alike]
    table.loc[both, "b"] = 1  # the same wrong colour as camera a
    return table.assign(lighting="daylight")


def test_distinctness_measures_on_a_known_table():
    t = _pair_trials(
        {(True, True): 40, (True, False): 10, (False, True): 10, (False, False): 40}, 20
    )
    d = nd.distinctness(t, ["a", "b"], by=["lighting"], n_boot=100).iloc[0]
    assert d["yule_q"] == pytest.approx((40 * 40 - 10 * 10) / (40 * 40 + 10 * 10))
    assert d["error_a"] == pytest.approx(0.5) and d["both_wrong"] == pytest.approx(0.4)
    assert d["independent"] == pytest.approx(0.25)
    assert d["shared_wrong"] == pytest.approx(20 / 60)  # same wrong colour / at least one wrong
    assert d["q_low"] < d["yule_q"] < d["q_high"]
    independent = _pair_trials(
        {(True, True): 25, (True, False): 25, (False, True): 25, (False, False): 25}
    )
    assert nd.distinctness(independent, ["a", "b"], by=["lighting"], n_boot=0).iloc[0][
        "yule_q"
    ] == pytest.approx(0.0)


def test_distinctness_groups_and_undefined_q(obs):
    trials = nd.decision_table(nd.fuse_discounted(obs, [CAMS], SPACE, EPS), SPACE)
    d = nd.distinctness(trials, CAMS, by=["colour", "temperature_K"], n_boot=20)
    assert set(d["pair"]) == {"nao–ip", "nao–web", "ip–web"}
    colour_groups = d.loc[d["by"] == "colour", "group"].unique().tolist()
    assert colour_groups[0] == "all" and colour_groups[1:] == [
        c for c in colours.COLOURS if c in colour_groups
    ]
    assert d["yule_q"].dropna().between(-1, 1).all()
    np.testing.assert_allclose(nd.yule_q(np.array([[5, 0, 0, 0.0]])), [np.nan])
    with pytest.raises(ValueError, match=r"cells: expected rows .* shape \(\.\.\., 4\)"):
        nd.yule_q(np.array([1, 2, 3]))
    with pytest.raises(ValueError, match="counts or proportions ≥ 0"):
        nd.yule_q(np.array([1, -2, 3, 4]))
    with pytest.raises(ValueError, match="missing"):
        nd.distinctness(trials, ["nao", "xtion"])


def test_gain_scores_and_confident_decisions(obs):
    fusions = nd.fuse_discounted(obs, [CAMS], SPACE, EPS)
    trials = nd.decision_table(fusions, SPACE)
    distinct = nd.distinctness(trials, CAMS, by=["colour"], n_boot=20)
    gain = nd.gain_by_group(
        trials, "nao+ip+web/normalized_cautious", "nao+ip+web/dempster", distinct, CAMS, n_boot=20
    )
    assert gain["group"].iloc[0] == "all"
    whole = colour_fusion.paired_difference(
        trials, "nao+ip+web/normalized_cautious", "nao+ip+web/dempster", n_boot=20
    )
    assert gain["value"].iloc[0] == pytest.approx(whole["value"])
    scores = nd.score_table(fusions)
    assert set(scores["rule"]) == set(nd.COMPARED_RULES)
    assert scores["brier"].between(0, 2).all() and scores["ece"].between(0, 1).all()
    confident = nd.confident_decisions(fusions)
    assert (confident["unanimous_wrong"] <= confident[["wrong", "unanimous"]].min(axis=1)).all()
    fused = fusions[(SPACE, "nao+ip+web")]
    risk = nd.risk_difference(fused, "dempster", "normalized_cautious", n_boot=50)
    assert risk.value == pytest.approx(risk.rate_a - risk.rate_b)
    assert risk.ci_low <= risk.ci_high


def test_claims_are_questions_with_verdicts(obs):
    rows = pd.DataFrame(
        nd.claims(obs, EPS, spaces=["hsv"], two=["nao", "ip"], three=CAMS, n_boot=50)
    )
    assert list(rows.columns) == list(CLAIM_COLUMNS)
    assert rows["claim_id"].is_unique and rows["claim_id"].str.endswith("_hsv").all()
    assert set(rows["kind"]) <= set(KINDS) and (rows["kind"] == "question").all()
    assert set(rows["verdict"]) <= set(statistics.VERDICTS)
    assert (rows["ci_low"] <= rows["ci_high"]).all()
