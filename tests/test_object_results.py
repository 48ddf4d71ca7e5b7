"""Tests of nao_fusion.studies.object_results: Tables 4.6–4.8, rates overall and per
condition, the shape-level rate, the error breakdown and the claims (paired bootstrap)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from nao_fusion.evaluation.claims import CLAIM_COLUMNS
from nao_fusion.evaluation.statistics import paired_difference
from nao_fusion.evaluation.tables import confusion_matrix
from nao_fusion.sim import objects
from nao_fusion.studies import object_features as of
from nao_fusion.studies import object_recognition as rec
from nao_fusion.studies import object_results as rr

FRAME = rec.object_frame()
TRUTH = np.array([0, 0, 1, 1, 2])


def _decisions(table: dict[tuple[str, str], list[int]], conflict: float = 0.0) -> pd.DataFrame:
    """Long decisions (as fuse_and_decide makes them) from {(combination, rule): decisions}."""
    return pd.concat(
        [
            pd.DataFrame(
                {
                    "combination": combo,
                    "rule": rule,
                    "view": range(len(dec)),
                    "decision": dec,
                    "conflict": 0.0 if rule == "none" else conflict,
                }
            )
            for (combo, rule), dec in table.items()
        ],
        ignore_index=True,
    )


DECISIONS = _decisions(
    {
        ("nao", "none"): [0, 1, 1, 1, -1],
        ("ip", "none"): [0, 0, 0, 1, 2],
        ("nao+ip", "dempster"): [0, 0, 1, 1, 2],
    },
    conflict=0.1,
)


def test_rate_table_is_tables_4_6_to_4_8_wide():
    tab = rr.rate_table(DECISIONS, TRUTH, ("nao", "ip"), rules=("dempster",))
    assert list(tab.columns) == ["object", "n", "nao", "ip", "nao+ip (dempster)"]
    assert tab.object.tolist() == [*FRAME.labels, "overall"]
    row = tab.set_index("object")
    assert row.loc[FRAME.labels[0], "nao"] == 0.5 and row.loc[FRAME.labels[1], "ip"] == 0.5
    assert row.loc["overall", "nao"] == pytest.approx(3 / 5)
    assert row.loc["overall", "nao+ip (dempster)"] == 1.0 and row.loc["overall", "n"] == 5
    assert np.isnan(row.loc[FRAME.labels[7], "nao"]) and row.loc[FRAME.labels[7], "n"] == 0
    with pytest.raises(ValueError, match="decisions: no rows for combination 'nao\\+ip'"):
        rr.rate_table(DECISIONS, TRUTH, ("nao", "ip"), rules=("yager",))
    with pytest.raises(ValueError, match="sensors: expected two or more cameras"):
        rr.rate_table(DECISIONS, TRUTH, ("nao",))


def test_overall_rates_and_confusion():
    rates = rr.overall_rates(DECISIONS, TRUTH)
    assert list(rates.columns) == ["combination", "rule", "recognition_rate"]
    assert rates.combination.tolist() == ["nao", "ip", "nao+ip"]
    np.testing.assert_allclose(rates.recognition_rate, [3 / 5, 4 / 5, 1.0])
    cm = confusion_matrix(np.array([0, 1, 1, 1, -1]), TRUTH, FRAME.labels)
    assert cm.values.sum() == 5 and cm.loc[FRAME.labels[2], "none"] == 1
    assert cm.loc[FRAME.labels[0], FRAME.labels[1]] == 1


def test_shape_correct_counts_the_same_mesh():
    tab = objects.object_table().set_index("object")
    truth = np.array([FRAME.index("cube_letters")] * 5)
    same_shape = tab.loc["cube_letters", "same_shape"].split(", ")
    assert same_shape == ["cube_dots", "cube_plain"]
    decided = np.array(
        [FRAME.index(o) for o in ("cube_letters", *same_shape)]
        + [FRAME.index(tab.loc["cube_letters", "same_print"]), -1]
    )
    assert rr.shape_correct(decided, truth).tolist() == [True, True, True, False, False]
    with pytest.raises(ValueError, match="decision, truth: expected equal 1-D"):
        rr.shape_correct(decided, truth[:2])


def test_error_breakdown_rows_sum_to_one():
    out = rr.error_breakdown(DECISIONS, TRUTH)
    assert list(out.columns) == [
        "combination",
        "rule",
        "correct",
        "same_shape",
        "same_print",
        "other",
        "none",
    ]
    np.testing.assert_allclose(out.iloc[:, 2:].sum(axis=1), 1.0)
    nao = out.set_index("combination").loc["nao"]
    assert nao.correct == pytest.approx(3 / 5) and nao["none"] == pytest.approx(1 / 5)


def test_error_breakdown_reads_the_plain_pair_by_shape_and_paint():
    # truth: cube_plain ×4, cube_letters ×1; decided: itself, a printed cube (same mesh), the
    # plain duck (same paint), a ball (other); the printed cube decided as the plain one
    idx = FRAME.index
    truth = np.array([idx("cube_plain")] * 4 + [idx("cube_letters")])
    dec = [idx(o) for o in ("cube_plain", "cube_dots", "duck_plain", "ball_dots", "cube_plain")]
    decisions = _decisions({("nao", "none"): dec})
    out = rr.error_breakdown(decisions, truth).iloc[0]
    assert (out.correct, out.same_shape, out.same_print, out.other) == (0.2, 0.4, 0.2, 0.2)
    plain = rr.error_breakdown(decisions, truth, views=np.arange(4)).iloc[0]
    assert (plain.correct, plain.same_shape, plain.same_print) == (0.25, 0.25, 0.25)
    with pytest.raises(ValueError, match="views: expected a non-empty 1-D array"):
        rr.error_breakdown(decisions, truth, views=np.array([9]))


def _result(test: pd.DataFrame, decisions: pd.DataFrame, truth) -> rec.RecognitionResult:
    return rec.RecognitionResult(
        test, test, np.asarray(truth), {}, {}, {}, {}, decisions, of.RecognitionConfig(), None
    )


def test_rates_by_condition_wide_and_sorted():
    test = pd.DataFrame(
        {
            "lighting": ["dim", "day", "dim", "day", "day"],
            "distance_m": [0.61, 0.7, 0.8, 0.65, 0.84],
        }
    )
    decisions = _decisions(
        {("xtion", "none"): [0, 1, 1, 1, -1], ("nao+ip", "dempster"): [0, 0, 1, 1, 2]}
    )
    res = _result(test, decisions, TRUTH)
    out = rr.rates_by_condition(res, "lighting", combinations=("xtion", "nao+ip"))
    assert list(out.columns) == ["lighting", "n", "xtion", "xtion (shape)", "nao+ip"]
    assert out.lighting.tolist() == ["day", "dim"] and out.n.tolist() == [3, 2]
    np.testing.assert_allclose(out.xtion, [1 / 3, 1.0])
    binned = rr.rates_by_condition(
        res, "distance_m", bins=[0.6, 0.75, 0.85], combinations=("xtion",), shape_level_3d=False
    )
    assert binned.n.tolist() == [3, 2] and "xtion (shape)" not in binned.columns
    with pytest.raises(ValueError, match="by: expected a column of the test views"):
        rr.rates_by_condition(res, "object")


def test_claims_are_paired_differences():
    rng = np.random.default_rng(3)
    truth = rng.integers(0, 8, 40)
    table = {}
    for combo in rec.COMBINATIONS:
        p = 0.9 if combo == "nao+ip+xtion" else 0.6
        dec = np.where(rng.random(40) < p, truth, (truth + 1) % 8)
        table[(combo, "none" if "+" not in combo else "dempster")] = dec
    decisions = _decisions(table)
    cl = rr.claims(decisions, truth, n_boot=300, seed=5, condition="synthetic")
    assert set(cl.columns) >= set(CLAIM_COLUMNS) | {"system", "baseline", "system_rate"}
    assert len(cl) == 7 and (cl.chapter == 4).all() and (cl.n == 40).all()
    row = cl.set_index("claim_id").loc["ch4_hetero_beats_nao"]
    a = table[("nao+ip+xtion", "dempster")] == truth
    b = table[("nao", "none")] == truth
    d = paired_difference(a, b, n_boot=300, seed=5)
    assert (row.value, row.ci_low, row.ci_high) == (d.value, d.ci_low, d.ci_high)
    assert row.system_rate == a.mean() and row.baseline_rate == b.mean()
    assert row.condition == "nao+ip+xtion vs nao; synthetic"
    assert ((cl.verdict == "holds") == (cl.ci_low > 0)).all()
    assert set(cl.kind) == {"thesis", "question"}


def test_plain_object_claims_use_the_plain_views_only():
    rng = np.random.default_rng(4)
    plain = [FRAME.index("cube_plain"), FRAME.index("duck_plain")]
    truth = np.concatenate([rng.integers(0, 8, 30), rng.choice(plain, 20)])
    is_plain = np.isin(truth, plain)
    table = {}
    for combo in rec.COMBINATIONS:
        # 2D fails on the plain views only; fusion with 3D does not
        p = np.where(is_plain & ("xtion" not in combo), 0.1, 0.8)
        dec = np.where(rng.random(50) < p, truth, (truth + 1) % FRAME.n)
        table[(combo, "none" if "+" not in combo else "dempster")] = dec
    cl = rr.claims(_decisions(table), truth, n_boot=300, seed=1).set_index("claim_id")
    assert len(cl) == 9
    row = cl.loc["ch4_plain_all_beats_2d"]
    a = table[("nao+ip+xtion", "dempster")][is_plain] == truth[is_plain]
    b = table[("nao+ip", "dempster")][is_plain] == truth[is_plain]
    d = paired_difference(a, b, n_boot=300, seed=1)
    assert (row.value, row.ci_low, row.ci_high, row.n) == (d.value, d.ci_low, d.ci_high, 20)
    assert row.kind == "question" and row.verdict == "holds"
    assert "plain objects only (20 views)" in row.condition
    assert cl.loc["ch4_plain_all_beats_xtion", "baseline"] == "xtion"
    assert (cl.drop(index=["ch4_plain_all_beats_2d", "ch4_plain_all_beats_xtion"]).n == 50).all()


def test_rate_table_merges_rules_that_decide_alike():
    decisions = _decisions(
        {
            ("nao", "none"): [0, 1, 1, 1, -1],
            ("ip", "none"): [0, 0, 0, 1, 2],
            ("nao+ip", "dempster"): [0, 0, 1, 1, 2],
            ("nao+ip", "yager"): [0, 0, 1, 1, 2],
            ("nao+ip", "florea"): [0, 0, 1, 0, 2],
        },
        conflict=0.1,
    )
    tab = rr.rate_table(decisions, TRUTH, ("nao", "ip"))
    assert list(tab.columns) == [
        "object", "n", "nao", "ip", "nao+ip (dempster = yager)", "nao+ip (florea)"
    ]  # fmt: skip
    full = rr.rate_table(decisions, TRUTH, ("nao", "ip"), merge_equal=False)
    assert "nao+ip (yager)" in full.columns


def test_rates_are_printed_from_their_rows_with_the_reported_rule():
    rates = pd.DataFrame(
        {
            "combination": ["nao", "nao+ip", "nao+ip"],
            "rule": ["none", "dempster", "yager"],
            "recognition_rate": [0.6519, 0.8, 0.7],
            "ci_low": [0.613, 0.75, 0.65],
            "ci_high": [0.6907, 0.85, 0.75],
        }
    )
    # a single sensor is read under "none", a fusion under the rule asked for
    assert rr.overall_rate_text(rates, "nao") == "0.652 [0.613, 0.691]"
    assert rr.overall_rate_text(rates, "nao+ip", "yager") == "0.700 [0.650, 0.750]"
    with pytest.raises(ValueError, match="combination"):
        rr.overall_rate_text(rates, "ip")
    with pytest.raises(ValueError, match="rates: expected overall_rates with n_boot > 0"):
        rr.overall_rate_text(rates.drop(columns=["ci_low"]), "nao")
    cond = pd.DataFrame(
        {
            "condition": ["blur_px", "lighting"],
            "value": ["2.0", "dim"],
            "method": ["nao", "nao"],
            "rate": [0.5, 0.25],
            "ci_low": [0.4, 0.1],
            "ci_high": [0.6, 0.4],
            "n": [40, 12],
        }
    )
    text = rr.condition_rate_text(cond, 2.0, "nao", with_n=True, condition="blur_px")
    assert text == "0.50 [0.40, 0.60] (n = 40)"
    assert rr.condition_rate_text(cond, "dim", "nao") == "0.25 [0.10, 0.40]"
    assert rr.condition_rate_text(cond, "dim", "ip") == "(no test view)"
    assert rr.condition_rate_text(cond, "dim", "nao", condition="blur_px") == ("(no test view)")


def test_the_wide_rate_table_lays_rates_out_as_tables_2_5_and_2_6():
    from nao_fusion.core import colours
    from nao_fusion.studies import colour_observations

    tidy = pd.DataFrame(
        {
            "colour": ["all", "red", "all", "red"],
            "metric": ["reliable", "reliable", "gross", "gross"],
            "eps": [0.25, 0.25, 0.25, 0.25],
            "value": [0.6519, 0.5, 0.9, 0.8],
            "ci_low": [0.613, 0.4, 0.85, 0.7],
            "ci_high": [0.6907, 0.6, 0.95, 0.9],
        }
    )
    wide = colour_observations.wide_rates(tidy)
    assert list(wide.index) == ["all", *colours.COLOURS]
    assert list(wide.columns) == [("gross", 0.25), ("reliable", 0.25)]
    assert wide.loc["all", ("reliable", 0.25)] == "0.65 [0.61, 0.69]"
    assert wide.loc["blue"].isna().all()  # a colour without balls stays empty
