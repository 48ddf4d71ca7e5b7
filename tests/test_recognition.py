"""Tests of nao_fusion.studies.object_recognition: votes → masses → fusion → decision, the
worked example, and chapter 4 end to end on the quick objects dataset (with the tables,
claims and cross-validation of nao_fusion.studies.object_results)."""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
import pytest

from nao_fusion.core.belief import combine
from nao_fusion.sim import objects
from nao_fusion.studies import object_features as of
from nao_fusion.studies import object_recognition as rec
from nao_fusion.studies import object_results as rr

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


def test_ties_and_total_conflict_are_no_decision():
    vac = FRAME.stack([FRAME.vacuous(), FRAME.vacuous()])
    pair = FRAME.mass({(FRAME.labels[1], FRAME.labels[2]): 1.0})
    one = FRAME.mass({(FRAME.labels[4],): 0.6, FRAME.labels: 0.4})
    single = rec.fuse_and_decide(
        {"nao": vac, "ip": FRAME.stack([pair, one])}, {"nao": ("nao",), "ip": ("ip",)}
    )
    assert single.decision.tolist() == [-1, -1, -1, 4]  # vacuous, vacuous, a tie, label 4
    a = rec.sensor_masses([np.array([[0, 0]])])
    b = rec.sensor_masses([np.array([[1, 1]])])
    dec = rec.fuse_and_decide({"nao": a, "ip": b, "xtion": a}, {"nao+ip": ("nao", "ip")})
    demp = dec[dec.rule == "dempster"]
    # total conflict: Dempster gives the vacuous mass, a tie, so no decision
    assert demp.decision.iloc[0] == -1 and demp.conflict.iloc[0] == pytest.approx(1.0)
    # Yager sends the conflict to Ω: vacuous, a tie, no decision either
    assert dec[dec.rule == "yager"].decision.iloc[0] == -1
    with pytest.raises(ValueError, match="sensor: no masses for camera"):
        rec.fuse_and_decide({"nao": a}, {"nao+ip": ("nao", "ip")})


def test_yaw_gap_and_nearest_learning_view():
    gap = objects.yaw_gap(np.array([350.0, 10.0, 185.0, 90.0]), np.array([0.0, 180.0]))
    np.testing.assert_allclose(gap, [10.0, 10.0, 5.0, 90.0])
    with pytest.raises(ValueError, match="learned: expected a non-empty"):
        objects.yaw_gap(np.array([1.0]), np.array([]))
    with pytest.raises(ValueError, match="yaw: expected a 1-D"):
        objects.yaw_gap(np.zeros((2, 2)), np.array([0.0]))
    views = pd.DataFrame(
        {
            "view_id": ["l0", "l1", "l2", "m0", "t0"],
            "split": ["learn", "learn", "learn", "learn", "test"],
            "object": ["a", "a", "a", "b", "a"],
            "yaw_deg": [0.0, 120.0, 240.0, 350.0, 350.0],
        }
    )
    assert rec.nearest_learning_view(views, views.iloc[4]).view_id == "l0"  # across 0°
    assert rec.nearest_learning_view(views, {"object": "a", "yaw_deg": 200.0}).view_id == "l2"
    with pytest.raises(ValueError, match="views: no learning view of object 'c'"):
        rec.nearest_learning_view(views, {"object": "c", "yaw_deg": 0.0})


# ------------------------------------------------------------------------------ end to end


def rec_key(combination):
    return combination, "none" if "+" not in combination else "dempster"


@pytest.fixture(scope="module")
def quick():
    return rec.run("objects_quick", workers=2, progress=False)


@pytest.mark.slow
def test_end_to_end_on_the_quick_set(quick):
    n = len(quick.truth)
    assert n == 16 and set(quick.truth) == set(range(8))
    rates = (
        rr.overall_rates(quick.decisions, quick.truth)
        .set_index(["combination", "rule"])
        .recognition_rate
    )
    chance = 1 / 8
    for combo in ("nao", "ip", "nao+ip+xtion"):
        rule = "none" if "+" not in combo else "dempster"
        assert rates[(combo, rule)] > 3 * chance, combo
    # every test view's 3D description is non-empty and finite
    for v in quick.test.view_id:
        d = quick.features[v]["xtion"]
        assert len(d) > 20 and np.isfinite(d).all()
    # the learning base holds every object for every camera
    for cam in of.CAMERAS:
        assert set(np.unique(quick.bases[cam].labels)) == set(range(8))
    # tables and claims have the documented shape
    tab = rr.rate_table(quick.decisions, quick.truth, ("nao", "ip", "xtion"))
    assert tab.object.tolist()[-1] == "overall" and len(tab) == 9
    assert list(tab.columns[:5]) == ["object", "n", "nao", "ip", "xtion"]
    fused = [c for c in tab.columns[5:]]
    assert fused[0].startswith("nao+ip+xtion (dempster")
    # every rule appears once, alone or merged with the rules that decide alike
    named = [r for c in fused for r in c.split("(")[1].rstrip(")").split(" = ")]
    assert sorted(named) == sorted(rec.RULES)
    full = rr.rate_table(quick.decisions, quick.truth, ("nao", "ip", "xtion"), merge_equal=False)
    assert list(full.columns[5:]) == [f"nao+ip+xtion ({r})" for r in rec.RULES]
    cl = rr.claims(quick.decisions, quick.truth, n_boot=500)
    from nao_fusion.evaluation.claims import CLAIM_COLUMNS

    assert set(cl.columns) >= set(CLAIM_COLUMNS) | {"system_rate", "baseline_rate"}
    assert (cl.ci_low <= cl.value).all() and (cl.value <= cl.ci_high).all()
    np.testing.assert_allclose(cl.value, cl.system_rate - cl.baseline_rate)
    assert ((cl.verdict == "holds") == (cl.ci_low > 0)).all()
    assert set(cl.kind) == {"thesis", "question"}
    ex = rec.worked_example({c: quick.matches[c][0] for c in of.CAMERAS}, quick.sensor, 0)
    assert set(ex) == {"matches", "votes", "masses", "fused"}
    fused = ex["fused"].set_index("sensors").decision
    d = quick.decisions[quick.decisions.view == 0].set_index(["combination", "rule"]).decision
    for name, label in fused.items():
        k = d[rec_key(name)]
        assert label == (FRAME.labels[k] if k >= 0 else "none"), name
    light = rr.rates_by_condition(quick, "lighting")
    assert list(light.columns[:2]) == ["lighting", "n"] and light.n.sum() == n
    assert "xtion (shape)" in light.columns
    for cam in of.CAMERAS:
        assert ex["masses"][ex["masses"].camera == cam]["mass"].sum() == pytest.approx(1)
        # every point has exactly one best and one second match, usable or not
        m = ex["matches"][ex["matches"].camera == cam].set_index("class").drop(columns="camera")
        total, per_class = m.loc["(all classes)"], m.drop(index="(all classes)")
        n_points = len(quick.matches[cam][0].votes)
        assert total.best_match == total.second_match == n_points
        assert (per_class.sum() == total).all()
        assert (
            per_class.best_match_usable + per_class.best_match_failed == per_class.best_match
        ).all()
        assert total.best_match_failed == (~quick.matches[cam][0].usable).sum()
    cond = rr.condition_rates(quick, "lighting", n_boot=200)
    assert list(cond.columns) == ["condition", "value", "method", "rate", "ci_low", "ci_high", "n"]
    assert (cond.ci_low <= cond.rate).all() and (cond.rate <= cond.ci_high).all()
    wide = light.set_index("lighting")
    for row in cond.itertuples():
        assert row.rate == pytest.approx(wide.loc[row.value, row.method])
    with pytest.raises(ValueError, match="bins: 16 test views fall outside"):
        rr.condition_rates(quick, "distance_m", bins=[0.0, 0.1], n_boot=0)
    rates = rr.overall_rates(quick.decisions, quick.truth, n_boot=200)
    assert (rates.ci_low <= rates.recognition_rate).all()
    assert (rates.recognition_rate <= rates.ci_high).all()


@pytest.mark.slow
def test_leave_one_yaw_out_on_learning_views(quick):
    cv = rr.learning_cross_validation(quick.features, quick.views, "nao")
    assert len(cv) == 24 and cv.yaw_deg.nunique() == 3
    assert cv.correct.mean() > 2 / 8  # well above chance (1/8)
    cv3 = rr.learning_cross_validation(quick.features, quick.views, "xtion")
    assert (cv3.correct | cv3.same_shape).mean() > 0.5  # 3D finds the shape
    one = quick.views[quick.views.yaw_deg == 0]
    with pytest.raises(ValueError, match="at least 2 learned yaws"):
        rr.learning_cross_validation(quick.features, one, "nao")
    table = rr.learning_cross_validation_rates(quick.features, quick.views, ["nao", "xtion"])
    assert table.loc["nao", "exact"] == pytest.approx(cv.correct.mean())
    assert table.loc["xtion", "exact or same-shape partner"] == pytest.approx(
        (cv3.correct | cv3.same_shape).mean()
    )
