"""Tests of nao_fusion.studies.object_recognition: votes → masses → fusion → decision, tables, claims, and the
chapter-4 pipeline end to end on the quick objects dataset."""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
import pytest

from nao_fusion.core.belief import combine
from nao_fusion.studies import object_recognition as rec

FRAME = rec.object_frame()


def _random_votes(rng, n_points, n_classes=8, p_omega=0.2, bias=None):
    """Votes (N, 2): mostly around ``bias`` class, some pairs, some -1 (ratio test failed)."""
    c1 = rng.integers(0, n_classes, n_points)
    if bias is not None:
        c1 = np.where(rng.random(n_points) < 0.5, bias, c1)
    c2 = np.where(rng.random(n_points) < 0.5, c1, rng.integers(0, n_classes, n_points))
    v = np.stack([c1, c2], 1)
    v[rng.random(n_points) < p_omega] = -1
    return v


def _brute_dempster(dicts):
    """Dempster's rule by enumeration of focal-set tuples (dicts frozenset -> mass)."""
    out = {}
    for combo in itertools.product(*[d.items() for d in dicts]):
        inter = frozenset.intersection(*[s for s, _ in combo])
        p = np.prod([m for _, m in combo])
        out[inter] = out.get(inter, 0.0) + p
    k = out.pop(frozenset(), 0.0)
    return {s: m / (1 - k) for s, m in out.items()}, k


def _brute_betp(d):
    bet = np.zeros(FRAME.n)
    for s, m in d.items():
        for label in s:
            bet[FRAME.index(label)] += m / len(s)
    return bet


def test_sensor_masses_are_normalised_vote_counts():
    votes = np.array([[0, 0], [0, 0], [0, 3], [3, 0], [-1, -1], [5, 5]])
    m = rec.sensor_masses([votes])
    d = m[0].to_dict()
    labels = FRAME.labels
    assert d[frozenset({labels[0]})] == pytest.approx(2 / 6)
    assert d[frozenset({labels[0], labels[3]})] == pytest.approx(2 / 6)
    assert d[frozenset(labels)] == pytest.approx(1 / 6)
    assert d[frozenset({labels[5]})] == pytest.approx(1 / 6)
    acc = rec.accumulated_votes(votes)
    assert acc.votes.tolist() == [2, 2, 1, 1] and acc.mass.sum() == pytest.approx(1)
    assert "Ω" in acc.hypothesis.tolist()


def test_dempster_fusion_equals_brute_force_on_vote_masses():
    rng = np.random.default_rng(7)
    sensor = {}
    for cam, n in (("nao", 40), ("ip", 25), ("xtion", 60)):
        votes = [_random_votes(rng, n, bias=k % 8) for k in range(6)]
        sensor[cam] = rec.sensor_masses(votes)
    decisions = rec.fuse_and_decide(sensor, rules=("dempster",))
    for combo in ("nao+ip", "ip+xtion", "nao+ip+xtion"):
        cams = rec.COMBINATIONS[combo]
        fused = combine([sensor[c] for c in cams], rule="dempster")
        d = decisions[(decisions.combination == combo) & (decisions.rule == "dempster")]
        for v in range(6):
            ref, k = _brute_dempster([sensor[c][v].to_dict() for c in cams])
            got = fused[v].to_dict()
            assert set(got) == {s for s, m in ref.items() if m > 1e-15}
            for s, m in ref.items():
                assert got.get(s, 0.0) == pytest.approx(m, abs=1e-12)
            assert d.conflict.iloc[v] == pytest.approx(k, abs=1e-12)
            assert d.decision.iloc[v] == int(np.argmax(_brute_betp(ref)))


def test_decide_pignistic_ties_and_total_conflict_are_no_decision():
    vac = FRAME.vacuous(3)
    assert (rec.decide_pignistic(vac) == -1).all()
    pair = FRAME.mass({(FRAME.labels[1], FRAME.labels[2]): 1.0})
    assert rec.decide_pignistic(pair) == -1
    one = FRAME.mass({(FRAME.labels[4],): 0.6, FRAME.labels: 0.4})
    assert rec.decide_pignistic(one) == 4
    a = rec.sensor_masses([np.array([[0, 0]])])
    b = rec.sensor_masses([np.array([[1, 1]])])
    dec = rec.fuse_and_decide({"nao": a, "ip": b, "xtion": a}, {"nao+ip": ("nao", "ip")})
    demp = dec[dec.rule == "dempster"]
    assert demp.decision.iloc[0] == -1 and demp.conflict.iloc[0] == pytest.approx(1.0)
    # Yager sends the conflict to Ω: vacuous, a tie, no decision either
    assert dec[dec.rule == "yager"].decision.iloc[0] == -1


def test_recognition_table_and_confusion():
    truth = np.array([0, 0, 1, 1, 2])
    decisions = pd.concat(
        [
            pd.DataFrame(
                {
                    "combination": "nao",
                    "rule": "none",
                    "view": range(5),
                    "decision": [0, 1, 1, 1, -1],
                    "conflict": 0.0,
                }
            ),
            pd.DataFrame(
                {
                    "combination": "ip",
                    "rule": "none",
                    "view": range(5),
                    "decision": [0, 0, 0, 1, 2],
                    "conflict": 0.0,
                }
            ),
            pd.DataFrame(
                {
                    "combination": "nao+ip",
                    "rule": "dempster",
                    "view": range(5),
                    "decision": [0, 0, 1, 1, 2],
                    "conflict": 0.1,
                }
            ),
        ]
    )
    tab = rec.recognition_table(decisions, truth, ("nao", "ip"), rules=("dempster",))
    row = tab.set_index("object")
    assert row.loc[FRAME.labels[0], "nao"] == 0.5 and row.loc[FRAME.labels[1], "ip"] == 0.5
    assert row.loc["overall", "nao"] == pytest.approx(3 / 5)
    assert row.loc["overall", "nao+ip (dempster)"] == 1.0
    assert np.isnan(row.loc[FRAME.labels[7], "nao"]) and row.loc[FRAME.labels[7], "n"] == 0
    cm = rec.confusion_matrix(np.array([0, 1, 1, 1, -1]), truth)
    assert cm.values.sum() == 5 and cm.loc[FRAME.labels[2], "none"] == 1
    assert cm.loc[FRAME.labels[0], FRAME.labels[1]] == 1


def test_bootstrap_difference():
    a = np.array([1, 1, 1, 0] * 10, bool)
    diff, lo, hi = rec.bootstrap_difference(a, a)
    assert diff == lo == hi == 0
    b = np.array([0, 0, 1, 0] * 10, bool)
    diff, lo, hi = rec.bootstrap_difference(a, b, seed=1)
    assert diff == pytest.approx(0.5) and 0 < lo < 0.5 < hi
    assert rec.bootstrap_difference(a, b, seed=1) == (diff, lo, hi)
    with pytest.raises(ValueError, match="correct_a, correct_b: expected equal 1-D"):
        rec.bootstrap_difference(a, b[:3])


def test_features_errors():
    cfg = rec.RecognitionConfig()
    with pytest.raises(ValueError, match="mask: expected shape"):
        rec.features_2d(np.zeros((40, 40, 3), np.uint8), np.zeros((4, 4), bool), cfg)
    with pytest.raises(ValueError, match="mask: expected shape"):
        rec.features_3d(np.zeros((40, 40)), np.zeros((4, 4), bool), {}, cfg)
    empty = rec.features_3d(np.zeros((40, 40)), np.zeros((40, 40), bool), {}, cfg)
    assert empty.descriptors.shape == (0, 352)


# ------------------------------------------------------------------------------ end to end


@pytest.fixture(scope="module")
def quick():
    return rec.run("objects_quick", workers=2, progress=False)


@pytest.mark.slow
def test_end_to_end_on_the_quick_set(quick):
    n = len(quick.truth)
    assert n == 16 and set(quick.truth) == set(range(8))
    rates = quick.rates().set_index(["combination", "rule"]).recognition_rate
    chance = 1 / 8
    for combo in ("nao", "ip", "nao+ip+xtion"):
        rule = "none" if "+" not in combo else "dempster"
        assert rates[(combo, rule)] > 3 * chance, combo
    # every test view's 3D description is non-empty and finite
    for v in quick.test.view_id:
        d = quick.features[v]["xtion"]
        assert len(d) > 20 and np.isfinite(d).all()
    # the learning base holds every object for every camera
    for cam in rec.CAMERAS:
        assert set(np.unique(quick.bases[cam].labels)) == set(range(8))
    # tables and claims have the documented shape
    tab = quick.table(("nao", "ip", "xtion"))
    assert tab.object.tolist()[-1] == "overall" and len(tab) == 9
    cl = rec.claims(quick.decisions, quick.truth, n_boot=500)
    from nao_fusion.evaluation.claims import CLAIM_COLUMNS

    assert set(cl.columns) >= set(CLAIM_COLUMNS) | {"system_rate", "baseline_rate"}
    assert (cl.ci_low <= cl.value).all() and (cl.value <= cl.ci_high).all()
    np.testing.assert_allclose(cl.value, cl.system_rate - cl.baseline_rate)
    assert (cl.holds == (cl.ci_low > 0)).all()
    ex = rec.worked_example({c: quick.matches[c][0] for c in rec.CAMERAS}, quick.sensor, 0)
    assert set(ex) == {"matches", "votes", "masses", "fused"}
    for cam in rec.CAMERAS:
        assert ex["masses"][ex["masses"].camera == cam]["mass"].sum() == pytest.approx(1)


@pytest.mark.slow
def test_leave_one_yaw_out_on_learning_views(quick):
    cv = rec.learning_cross_validation(quick.features, quick.views, "nao")
    assert len(cv) == 24 and cv.yaw_deg.nunique() == 3
    assert cv.correct.mean() > 2 / 8  # well above chance (1/8)
    cv3 = rec.learning_cross_validation(quick.features, quick.views, "xtion")
    assert (cv3.correct | cv3.same_shape).mean() > 0.5  # 3D finds the shape
    one = quick.views[quick.views.yaw_deg == 0]
    with pytest.raises(ValueError, match="at least 2 learned yaws"):
        rec.learning_cross_validation(quick.features, one, "nao")


@pytest.mark.slow
def test_features_are_deterministic(quick):
    view = quick.test.iloc[3].to_dict()
    cfg = rec.RecognitionConfig()
    for cam in rec.CAMERAS:
        a = rec.view_features(quick.root, view, cam, cfg).descriptors
        b = rec.view_features(quick.root, view, cam, cfg).descriptors
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, quick.features[view["view_id"]][cam])  # = the pool's


def test_config_errors():
    with pytest.raises(ValueError, match="descriptor_3d: expected 'shot' or 'fpfh'"):
        rec.RecognitionConfig(descriptor_3d="spin")
    with pytest.raises(ValueError, match="method_2d: expected one of"):
        rec.RecognitionConfig(method_2d="akaze")
    with pytest.raises(ValueError, match="by: expected a column"):
        rec.rates_by_condition(
            rec.RecognitionResult(
                pd.DataFrame(),
                pd.DataFrame({"a": []}),
                np.zeros(0),
                {},
                {},
                {},
                {},
                pd.DataFrame(),
                rec.RecognitionConfig(),
                None,
            ),
            "lighting",
        )
