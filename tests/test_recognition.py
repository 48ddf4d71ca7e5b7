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
    labels = FRAME.labels
    for w in (0.0, 2.0):  # W pseudo-votes for Ω (the default is the configuration's 2)
        m = rec.sensor_masses([votes], prior_weight=w)
        d = m[0].to_dict()
        assert d[frozenset({labels[0]})] == pytest.approx(2 / (6 + w))
        assert d[frozenset({labels[0], labels[3]})] == pytest.approx(2 / (6 + w))
        assert d[frozenset(labels)] == pytest.approx((1 + w) / (6 + w))
        assert d[frozenset({labels[5]})] == pytest.approx(1 / (6 + w))
        acc = rec.accumulated_votes(votes, prior_weight=w).set_index("hypothesis")
        assert acc.votes.tolist() == [2, 2, 1, 1] and acc.mass.sum() == pytest.approx(1)
        assert acc.loc["Ω", "votes"] == 1 and acc.loc["Ω", "mass"] == pytest.approx(
            (1 + w) / (6 + w)
        )
    assert (
        rec.sensor_masses([votes])[0].to_dict()
        == rec.sensor_masses([votes], prior_weight=2.0)[0].to_dict()
    )
    # no Ω vote, yet Ω has the prior's mass: listed with 0 votes
    acc = rec.accumulated_votes(np.array([[1, 1], [1, 1]]), prior_weight=2.0)
    assert acc.hypothesis.tolist() == [f"{{{labels[1]}}}", "Ω"] and acc.votes.tolist() == [2, 0]
    np.testing.assert_allclose(acc.mass, [0.5, 0.5])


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
    # one certain point each (no prior weight): the two cameras contradict each other
    a = rec.sensor_masses([np.array([[0, 0]])], prior_weight=0.0)
    b = rec.sensor_masses([np.array([[1, 1]])], prior_weight=0.0)
    dec = rec.fuse_and_decide({"nao": a, "ip": b, "xtion": a}, {"nao+ip": ("nao", "ip")})
    demp = dec[dec.rule == "dempster"]
    # total conflict: Dempster gives the vacuous mass, a tie, so no decision
    assert demp.decision.iloc[0] == -1 and demp.conflict.iloc[0] == pytest.approx(1.0)
    # Yager sends the conflict to Ω: vacuous, a tie, no decision either
    assert dec[dec.rule == "yager"].decision.iloc[0] == -1
    with pytest.raises(ValueError, match="sensor: no masses for camera"):
        rec.fuse_and_decide({"nao": a}, {"nao+ip": ("nao", "ip")})


def test_prior_weight_never_moves_a_single_cameras_decision():
    # BetP_W = N / (N + W) · BetP_0 + W / ((N + W) |Ω|): the same ranking for every W
    rng = np.random.default_rng(5)
    votes = [_random_votes(rng, n, FRAME.n, 0.3, bias=n % FRAME.n) for n in range(0, 60, 3)]
    votes += [np.array([[k % FRAME.n, (k + 1) % FRAME.n]]) for k in range(5)]  # one pair vote
    base = rec.sensor_masses(votes, prior_weight=0.0)
    ref = rec.fuse_and_decide({"nao": base}, {"nao": ("nao",)}).decision.to_numpy()
    for w in (0.5, 2.0, 10.0):
        m = rec.sensor_masses(votes, prior_weight=w)
        n = np.array([len(v) for v in votes], float)[:, None]
        expected = np.where(n > 0, n / (n + w) * base.pignistic() + w / (n + w) / FRAME.n, 0.1)
        np.testing.assert_allclose(m.pignistic(), expected, atol=1e-12)
        got = rec.fuse_and_decide({"nao": m}, {"nao": ("nao",)}).decision.to_numpy()
        np.testing.assert_array_equal(got, ref)


def test_a_view_without_keypoints_is_ignorance_not_a_crash():
    rng = np.random.default_rng(11)
    cfg = of.RecognitionConfig()
    # a textureless image: SIFT finds nothing inside the object's mask
    grey = np.full((120, 160, 3), 128, np.uint8)
    mask = np.zeros((120, 160), bool)
    mask[30:90, 40:120] = True
    feats = of.features_2d(grey, mask, cfg)
    assert len(feats) == 0 and feats.descriptors.shape == (0, 128)
    labels = np.repeat(np.arange(FRAME.n), 4)
    base = rec.LearningBase(rng.random((len(labels), 128)).astype(np.float32), labels, "l2")
    matches = rec.camera_votes(feats.descriptors, base, "nao", cfg)
    assert matches.classes.shape == (0, 2) and matches.votes.shape == (0, 2)
    # view 0: no point in either 2D camera; view 1: one NAO point voting class 5 (a stray
    # silhouette point on a plain object), while the Xtion favours class 3 throughout
    few = np.array([[5, 5]])
    nao = rec.sensor_masses([matches.votes, few])
    ip = rec.sensor_masses([matches.votes, matches.votes])
    xtion = rec.sensor_masses([_random_votes(rng, 80, FRAME.n, 0.1, bias=3) for _ in range(2)])
    assert nao[0].to_dict() == {frozenset(FRAME.labels): 1.0}
    assert nao[1].to_dict()[frozenset(FRAME.labels)] == pytest.approx(2 / 3)  # W / (N + W)
    sensor = {"nao": nao, "ip": ip, "xtion": xtion}
    dec = rec.fuse_and_decide(sensor).set_index(["combination", "rule", "view"])
    assert np.isfinite(dec.conflict).all()
    assert dec.loc[("nao", "none", 0), "decision"] == -1  # ignorance is no decision
    alone = dec.loc[("xtion", "none", 0), "decision"]
    assert alone == 3
    for combo in ("ip+xtion", "nao+xtion", "nao+ip+xtion"):
        for rule in rec.RULES:  # the vacuous mass is neutral: fusion = the Xtion alone
            assert dec.loc[(combo, rule, 0), "decision"] == alone, (combo, rule)
            assert dec.loc[(combo, rule, 1), "decision"] == alone, (combo, rule)
    # without the prior weight, the one point is a certain answer and vetoes the Xtion
    strict = {"nao": rec.sensor_masses([matches.votes, few], prior_weight=0.0), "ip": ip}
    strict["xtion"] = xtion
    vetoed = rec.fuse_and_decide(strict, rules=("dempster",)).set_index(["combination", "view"])
    assert vetoed.loc[("nao+ip+xtion", 1), "decision"] != alone
    # the worked example of a view without points: Ω only, no vote, nothing NaN
    ex = rec.worked_example(
        {
            "nao": matches,
            "ip": matches,
            "xtion": rec.camera_votes(base.descriptors[:5], base, "xtion"),
        },
        sensor,
        0,
    )
    votes = ex["votes"][ex["votes"].camera == "nao"]
    assert votes.hypothesis.tolist() == ["Ω"] and votes.votes.tolist() == [0]
    assert votes.mass.tolist() == [1.0]
    assert ex["matches"].set_index(["camera", "class"]).loc[("nao", "(all classes)")].sum() == 0
    betp = ex["fused"].set_index("sensors")[list(FRAME.labels)]
    assert np.isfinite(betp.to_numpy()).all()
    assert ex["fused"].set_index("sensors").decision["nao"] == "none"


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
    return rec.run("objects_quick", workers=1, progress=False)  # xdist fills the other core


@pytest.mark.slow
def test_end_to_end_on_the_quick_set(quick):
    n = len(quick.truth)
    assert n == 20 and set(quick.truth) == set(range(10))
    assert quick.test.surface.value_counts().to_dict() == {"textured": 16, "plain": 4}
    rates = (
        rr.overall_rates(quick.decisions, quick.truth)
        .set_index(["combination", "rule"])
        .recognition_rate
    )
    chance = 1 / 10
    for combo in ("nao", "ip", "nao+ip+xtion"):
        rule = "none" if "+" not in combo else "dempster"
        assert rates[(combo, rule)] > 3 * chance, combo
    # every test view's 3D description is non-empty and finite
    for v in quick.test.view_id:
        d = quick.features[v]["xtion"]
        assert len(d) > 20 and np.isfinite(d).all()
    # the learning base holds every object for every camera
    for cam in of.CAMERAS:
        assert set(np.unique(quick.bases[cam].labels)) == set(range(10))
    # tables and claims have the documented shape
    tab = rr.rate_table(quick.decisions, quick.truth, ("nao", "ip", "xtion"))
    assert tab.object.tolist()[-1] == "overall" and len(tab) == 11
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
    with pytest.raises(ValueError, match="bins: 20 test views fall outside"):
        rr.condition_rates(quick, "distance_m", bins=[0.0, 0.1], n_boot=0)
    rates = rr.overall_rates(quick.decisions, quick.truth, n_boot=200)
    assert (rates.ci_low <= rates.recognition_rate).all()
    assert (rates.recognition_rate <= rates.ci_high).all()
    # the plain objects: a condition of the rates, two claims on their views only
    surf = rr.condition_rates(quick, "surface", n_boot=100)
    assert surf.value.unique().tolist() == ["plain", "textured"]
    assert (surf.groupby("method").n.sum() == n).all()
    plain_claims = cl.set_index("claim_id").loc[
        ["ch4_plain_all_beats_2d", "ch4_plain_all_beats_xtion"]
    ]
    assert (plain_claims.n == 4).all() and (plain_claims.kind == "question").all()
    prior = rr.prior_weight_sensitivity(quick, weights=(0.0, 2.0), n_boot=50)
    assert set(prior.method) == set(rr.FUSIONS) and len(prior) == 2 * 2 * len(rr.FUSIONS)
    again = prior[prior.vote_prior_weight == 2.0].drop(columns="vote_prior_weight")
    ref = rr.condition_rates(quick, "surface", combinations=rr.FUSIONS, n_boot=50)
    pd.testing.assert_frame_equal(again.reset_index(drop=True), ref)  # W = 2 is the run's own
    with pytest.raises(ValueError, match="combinations: expected fusions"):
        rr.prior_weight_sensitivity(quick, combinations=("nao",))


@pytest.mark.slow
def test_leave_one_yaw_out_on_learning_views(quick):
    cv = rr.learning_cross_validation(quick.features, quick.views, "nao")
    assert len(cv) == 30 and cv.yaw_deg.nunique() == 3
    assert cv.correct.mean() > 2 / 10  # well above chance (1/10)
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
