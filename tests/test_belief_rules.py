"""Combination rules, discounting and decisions: worked examples, brute force, pyds, evtools."""

from __future__ import annotations

import _belief_reference as ref
import numpy as np
import pytest

from nao_fusion.core.belief import (
    RULES,
    Frame,
    MassFunction,
    TotalConflictError,
    combine,
    conflict,
    decide,
    discount,
    florea_weights,
    normalize,
)

COLOURS = ("blue", "purple", "pink", "red", "brown", "orange", "yellow", "green", "cyan")
F9 = Frame(COLOURS)
ZADEH = Frame(["meningitis", "concussion", "tumour"])

#: The cautious rules need nondogmatic masses; on these tests' random (often dogmatic) inputs
#: they run with the opt-in discount. tests/test_belief_cautious.py checks them against the
#: brute force on nondogmatic masses.
CAUTIOUS = ("cautious", "normalized_cautious")


def _opts(rule: str) -> dict:
    if rule == "dempster":
        return {"on_total_conflict": "vacuous"}
    return {"on_dogmatic": "discount"} if rule in CAUTIOUS else {}


def _d(**kw) -> dict:
    return {frozenset(k.split("_")): v for k, v in kw.items()}


# -- worked examples ----------------------------------------------------------------------


@pytest.fixture
def zadeh():
    # Zadeh (1979/1984): doctor 1: meningitis 0.99, tumour 0.01; doctor 2: concussion 0.99,
    # tumour 0.01.
    m1 = ZADEH.mass({"meningitis": 0.99, "tumour": 0.01})
    m2 = ZADEH.mass({"concussion": 0.99, "tumour": 0.01})
    return m1, m2


def test_zadeh_conjunctive_and_dempster(zadeh):
    # products: M∩C = ∅ 0.99·0.99 = 0.9801; M∩T = ∅ 0.99·0.01 = 0.0099; T∩C = ∅ 0.0099;
    # T∩T = T 0.01·0.01 = 0.0001. Conflict k = 0.9801 + 0.0099 + 0.0099 = 0.9999.
    m1, m2 = zadeh
    assert conflict([m1, m2]) == pytest.approx(0.9999)
    conj = combine([m1, m2], rule="conjunctive").to_dict()
    assert conj[frozenset()] == pytest.approx(0.9999)
    assert conj[frozenset({"tumour"})] == pytest.approx(0.0001)
    # Dempster: m(T) = 0.0001 / (1 − 0.9999) = 1 — the paradox: the unlikely tumour wins
    dem = combine([m1, m2], rule="dempster").to_dict()
    assert dem == {frozenset({"tumour"}): pytest.approx(1.0)}
    assert decide(combine([m1, m2])) == 2


def test_zadeh_other_rules(zadeh):
    m1, m2 = zadeh
    M, C, T = frozenset({"meningitis"}), frozenset({"concussion"}), frozenset({"tumour"})
    omega = frozenset(ZADEH.labels)
    # Yager: conflict 0.9999 goes to Ω, m(T) = 0.0001
    yag = combine([m1, m2], rule="yager").to_dict()
    assert yag[T] == pytest.approx(0.0001) and yag[omega] == pytest.approx(0.9999)
    # Dubois–Prade: conflicting products go to the union of their focal sets
    dp = combine([m1, m2], rule="dubois_prade").to_dict()
    assert dp[M | C] == pytest.approx(0.9801)
    assert dp[M | T] == pytest.approx(0.0099) and dp[C | T] == pytest.approx(0.0099)
    assert dp[T] == pytest.approx(0.0001)
    # PCR6: (M, C) p = 0.9801 → M gets 0.9801·0.99/1.98 = 0.49005, C the same;
    # (M, T) p = 0.0099 → M gets 0.0099·0.99/1.00 = 0.009801, T gets 0.0099·0.01 = 0.000099;
    # (T, C) symmetric; T∩T: 0.0001.  M = 0.49005 + 0.009801 = 0.499851,
    # T = 0.0001 + 2·0.000099 = 0.000298.
    pcr = combine([m1, m2], rule="pcr6").to_dict()
    assert pcr[M] == pytest.approx(0.499851) and pcr[C] == pytest.approx(0.499851)
    assert pcr[T] == pytest.approx(0.000298)
    # Florea (rational): k = 0.9999, α = k/(1−k+k²), β = (1−k)/(1−k+k²);
    # m∩(T) = 0.0001, m∪ = {M∪C: 0.9801, M∪T: 0.0099, C∪T: 0.0099, T: 0.0001}
    k = 0.9999
    alpha, beta = k / (1 - k + k * k), (1 - k) / (1 - k + k * k)
    flo = combine([m1, m2], rule="florea").to_dict()
    assert flo[T] == pytest.approx(beta * 0.0001 + alpha * 0.0001)
    assert flo[M | C] == pytest.approx(alpha * 0.9801)
    assert sum(flo.values()) == pytest.approx(1.0)


@pytest.fixture
def two_cameras():
    # camera 1 sees red for certain: m1({red}) = 0.8, m1(Ω) = 0.2
    # camera 2 hesitates between pink and red, closer to pink: m2({pink, red}) = 0.6,
    # m2({pink}) = 0.4
    m1 = F9.mass({"red": 0.8, COLOURS: 0.2})
    m2 = F9.mass({("pink", "red"): 0.6, "pink": 0.4})
    return m1, m2


def test_two_camera_colour_example(two_cameras):
    m1, m2 = two_cameras
    # products: {red}∩{pink,red} = {red} 0.48; {red}∩{pink} = ∅ 0.32;
    # Ω∩{pink,red} = {pink,red} 0.12; Ω∩{pink} = {pink} 0.08; k = 0.32, 1 − k = 0.68
    assert conflict([m1, m2]) == pytest.approx(0.32)
    dem = combine([m1, m2], rule="dempster")
    d = dem.to_dict()
    assert d[frozenset({"red"})] == pytest.approx(0.48 / 0.68)  # 0.70588
    assert d[frozenset({"pink", "red"})] == pytest.approx(0.12 / 0.68)  # 0.17647
    assert d[frozenset({"pink"})] == pytest.approx(0.08 / 0.68)  # 0.11765
    # BetP(red) = 0.70588 + 0.17647/2 = 0.79412, BetP(pink) = 0.11765 + 0.08824 = 0.20588
    p = dem.pignistic()
    assert p[3] == pytest.approx((0.48 + 0.06) / 0.68)
    assert p[2] == pytest.approx((0.08 + 0.06) / 0.68)
    assert COLOURS[decide(dem)] == "red"
    # Yager keeps the raw products and moves k = 0.32 to Ω
    y = combine([m1, m2], rule="yager").to_dict()
    assert y[frozenset({"red"})] == pytest.approx(0.48)
    assert y[frozenset(COLOURS)] == pytest.approx(0.32)
    # disjunctive: {red}∪{pink,red} = {pink,red} 0.48, {red}∪{pink} = {pink,red} 0.32,
    # Ω∪· = Ω 0.2  →  {pink,red} 0.8, Ω 0.2
    dis = combine([m1, m2], rule="disjunctive").to_dict()
    assert dis == {
        frozenset({"pink", "red"}): pytest.approx(0.8),
        frozenset(COLOURS): pytest.approx(0.2),
    }


def test_discount_by_hand(two_cameras):
    m1, _ = two_cameras
    # r = 0.9: m({red}) = 0.9·0.8 = 0.72, m(Ω) = 0.9·0.2 + 0.1 = 0.28
    d = discount(m1, 0.9).to_dict()
    assert d[frozenset({"red"})] == pytest.approx(0.72)
    assert d[frozenset(COLOURS)] == pytest.approx(0.28)
    # a mass without Ω gains an Ω focal set: m2 discounted by 0.5
    m2 = F9.mass({("pink", "red"): 0.6, "pink": 0.4})
    d2 = m2.discount(0.5).to_dict()
    assert d2 == {
        frozenset({"pink", "red"}): pytest.approx(0.3),
        frozenset({"pink"}): pytest.approx(0.2),
        frozenset(COLOURS): pytest.approx(0.5),
    }


def test_discount_per_element_and_per_source(two_cameras):
    m1, m2 = two_cameras
    batch = F9.stack([m1.to_dict(), m2.to_dict()])
    out = discount(batch, np.array([1.0, 0.0]))  # one reliability per batch element
    assert out[0].allclose(m1) and out[1].allclose(F9.vacuous())
    # a batch shaped (pixels, cameras) and one reliability per camera (last axis)
    grid = F9.stack([m1.to_dict(), m2.to_dict()] * 3).reshape(3, 2)
    out = discount(grid, [0.9, 0.5])
    assert out.batch_shape == (3, 2)
    assert out[2, 1].mass_of(COLOURS) == pytest.approx(0.5)
    assert out[1, 0].mass_of("red") == pytest.approx(0.72)
    # a list of sources with one reliability each
    d1, d2 = discount([m1, m2], [0.9, 0.5])
    assert d1.mass_of("red") == pytest.approx(0.72) and d2.mass_of(COLOURS) == pytest.approx(0.5)
    # a reliability map broadcast over a scalar mass makes a batch
    assert discount(m1, np.linspace(0, 1, 5)).batch_shape == (5,)


@pytest.mark.parametrize(
    ("reliability", "match"),
    [(1.5, r"reliability: expected values in \[0, 1\], got 1.5"), (np.nan, "got nan")],
)
def test_discount_rejects_bad_reliability(two_cameras, reliability, match):
    with pytest.raises(ValueError, match=match):
        discount(two_cameras[0], reliability)


def test_discount_shape_and_list_errors(two_cameras):
    batch = F9.vacuous(3)
    with pytest.raises(ValueError, match=r"shape \(2,\) does not broadcast"):
        discount(batch, [0.5, 0.5])
    with pytest.raises(ValueError, match="one entry per source"):
        discount(list(two_cameras), [0.5, 0.5, 0.5])


def test_three_cameras_red_ball():
    # NAO: certain red (0.7), IP camera: hesitates red/brown (0.6) closer to red (0.3),
    # web camera: certain orange (0.5) — a conflicting third view
    nao = F9.mass({"red": 0.7, COLOURS: 0.3})
    ip = F9.mass({("red", "brown"): 0.6, "red": 0.3, COLOURS: 0.1})
    web = F9.mass({"orange": 0.5, COLOURS: 0.5})
    # conflict: terms with {orange} against {red} or {red, brown}:
    # k = 0.5·(1 − m_nao(Ω)·m_ip(Ω)) = 0.5·(1 − 0.3·0.1) = 0.485
    assert conflict([nao, ip, web]) == pytest.approx(0.485)
    dem = combine([nao, ip, web], rule="dempster")
    # the three sources at once equal pairwise Dempster (associative)
    assert dem.allclose(combine([combine([nao, ip]), web]))
    assert COLOURS[decide(dem)] == "red"
    for rule in ("yager", "florea", "pcr6", "dubois_prade"):
        out = combine([nao, ip, web], rule=rule)
        assert out.mass.sum() == pytest.approx(1.0)
        assert ref.close(
            out.to_dict(),
            ref.combine([nao.to_dict(), ip.to_dict(), web.to_dict()], rule, COLOURS),
        )


# -- total conflict ---------------------------------------------------------------------------


def test_total_conflict_raises_typed_error():
    a, b = F9.mass({"red": 1.0}), F9.mass({"blue": 1.0})
    with pytest.raises(TotalConflictError, match=r"total conflict \(k = 1\) in 1 of 1"):
        combine([a, b], rule="dempster")
    assert issubclass(TotalConflictError, ValueError)
    v = combine([a, b], rule="dempster", on_total_conflict="vacuous")
    assert v.allclose(F9.vacuous())
    # in a batch, only the conflicting element is replaced; the message names it
    batch = F9.stack([{"red": 1.0}, {"blue": 1.0}, {"red": 0.5, COLOURS: 0.5}])
    with pytest.raises(TotalConflictError, match=r"1 of 3 batch element\(s\), first at .*\(1,\)"):
        combine([batch, a])
    out = combine([batch, a], on_total_conflict="vacuous", method="dense")
    assert out[1].allclose(F9.vacuous()) and out[0].allclose(a) and out[2].allclose(a)
    with pytest.raises(TotalConflictError):
        normalize(F9.mass({(): 1.0}))
    # the other rules are defined at total conflict
    assert combine([a, b], rule="yager").allclose(F9.vacuous())
    assert combine([a, b], rule="florea").allclose(combine([a, b], rule="disjunctive"))


def test_normalize_is_dempster_of_one_source():
    f = Frame(["a", "b"])
    m = f.mass({(): 0.5, "a": 0.25, ("a", "b"): 0.25})
    assert m.normalize().to_dict() == {frozenset("a"): 0.5, frozenset("ab"): 0.5}


# -- options and errors ---------------------------------------------------------------------


def test_combine_errors(two_cameras):
    m1, m2 = two_cameras
    with pytest.raises(ValueError, match="rule: expected one of"):
        combine([m1, m2], rule="murphy")
    with pytest.raises(ValueError, match="frames differ between sources: source 0 has"):
        combine([m1, ZADEH.vacuous()])
    with pytest.raises(TypeError, match="got one MassFunction"):
        combine(m1)
    with pytest.raises(ValueError, match="at least one MassFunction"):
        combine([])
    with pytest.raises(TypeError, match=r"masses\[1\]: expected a MassFunction, got dict"):
        combine([m1, {"red": 1.0}])
    with pytest.raises(ValueError, match=r"batch shapes \[\(2,\), \(3,\)\] do not broadcast"):
        combine([F9.vacuous(2), F9.vacuous(3)])
    with pytest.raises(TypeError, match=r"unknown option\(s\) \['florea_weights'\]"):
        combine([m1, m2], rule="yager", florea_weights="log")
    with pytest.raises(ValueError, match="method='dense' is available for"):
        combine([m1, m2], rule="pcr6", method="dense")
    with pytest.raises(ValueError, match="florea_x: expected a finite number > 0"):
        combine([m1, m2], rule="florea", florea_weights="log", florea_x=-1)
    with pytest.raises(ValueError, match="weights: expected 2 weights"):
        combine([m1, m2], rule="mean", weights=[1, 2, 3])
    with pytest.raises(ValueError, match="on_total_conflict: expected"):
        combine([m1, m2], on_total_conflict="ignore")


def test_mean_with_weights(two_cameras):
    m1, m2 = two_cameras
    out = combine([m1, m2], rule="mean", weights=[3, 1]).to_dict()
    assert out[frozenset({"red"})] == pytest.approx(0.75 * 0.8)
    assert out[frozenset({"pink"})] == pytest.approx(0.25 * 0.4)


def test_broadcast_scalar_source_over_batch(two_cameras):
    m1, m2 = two_cameras
    batch = F9.stack([m2.to_dict()] * 4).reshape(2, 2)
    out = combine([m1, batch])
    assert out.batch_shape == (2, 2)
    assert out[1, 1].allclose(combine([m1, m2]))


def test_chunked_batches_agree(monkeypatch):
    import nao_fusion.core.belief as belief

    rng = np.random.default_rng(5)
    frame = tuple("abcd")
    f = Frame(frame)
    a = f.stack([ref.random_mass(rng, frame, 3) for _ in range(50)])
    b = f.stack([ref.random_mass(rng, frame, 3) for _ in range(50)])
    whole = {r: combine([a, b], rule=r, **_opts(r)) for r in RULES}
    monkeypatch.setattr(belief, "_CHUNK_TERMS", 16)  # 1–2 rows per chunk
    for r in RULES:
        assert combine([a, b], rule=r, **_opts(r)).allclose(whole[r])


# -- decisions ----------------------------------------------------------------------------------


def test_decide_criteria_and_rejection():
    f = Frame(["a", "b", "c"])
    # m({a}) = 0.3, m({b, c}) = 0.7: bel favours a (0.3 vs 0), pl favours b (0.7 vs 0.3),
    # BetP: a 0.3, b 0.35, c 0.35 → b (first of the tie b/c)
    m = f.mass({"a": 0.3, ("b", "c"): 0.7})
    assert decide(m, "belief") == 0
    assert decide(m, "plausibility") == 1
    assert decide(m, "pignistic") == 1
    assert decide(m, "pignistic", reject=0.5) == -1  # 0.35 < 0.5: no decision
    assert m.decide("belief", reject=0.2) == 0
    b = f.stack([{"a": 1.0}, {f.labels: 1.0}, {(): 1.0}])
    np.testing.assert_array_equal(decide(b, reject=0.5), [0, -1, -1])
    np.testing.assert_array_equal(decide(b), [0, 0, -1])  # m(∅) = 1 → always -1
    with pytest.raises(ValueError, match="criterion: expected one of"):
        decide(m, "max")
    with pytest.raises(ValueError, match=r"reject: expected a threshold in \[0, 1\], got 2"):
        decide(m, reject=2)


# -- florea weights --------------------------------------------------------------------------


@pytest.mark.parametrize("family", ["rational", "log"])
def test_florea_weights_normalise(family):
    k = np.linspace(0, 1, 101)
    alpha, beta = florea_weights(k, family)
    np.testing.assert_allclose(alpha + beta * (1 - k), 1.0, atol=1e-12)
    assert alpha[0] == pytest.approx(0) and beta[0] == pytest.approx(1)
    assert alpha[-1] == pytest.approx(1) and beta[-1] == pytest.approx(0, abs=1e-12)
    assert np.all(np.diff(alpha) >= -1e-12)  # more conflict → more disjunctive weight


@pytest.mark.parametrize("k", [-0.1, 1.5, np.nan, [0.2, 2.0]])
def test_florea_weights_refuse_a_conflict_outside_0_1(k):
    with pytest.raises(ValueError, match=r"k: expected conflicts in \[0, 1\]"):
        florea_weights(k)
    with pytest.raises(TypeError, match="k: expected a conflict"):
        florea_weights("high")


def test_florea_log_differs_from_ibelief_pairing():
    # ibelief multiplies the *other* weight with the conjunctive part; its total
    # a·1 + b·(1 − k) is 1.063 at k = 0.2 (docs/design.md §7.1). Ours sums to 1.
    x, k = 0.9, 0.2
    big_l = np.log((1 + x) / x)
    a = np.log((1 + x) / (k + x)) / big_l
    b = np.log((1 + x) ** k * (k + x) ** (1 - k) / x) / big_l
    assert a + b * (1 - k) == pytest.approx(1.063, abs=1e-3)
    alpha, beta = florea_weights(k, "log", x)
    assert alpha == pytest.approx(b) and beta == pytest.approx(a)
    assert alpha + beta * (1 - k) == pytest.approx(1.0)


# -- brute-force reference for every rule ---------------------------------------------------


def _random_sources(seed, n_sources, n_labels, n_focal, batch=3, allow_empty=False):
    return ref.random_sources(seed, n_sources, n_labels, n_focal, batch, allow_empty)


@pytest.mark.parametrize("rule", [r for r in RULES if r not in CAUTIOUS])
@pytest.mark.parametrize("n_sources", [1, 2, 3, 4])
def test_rules_match_brute_force(rule, n_sources):
    frame, dicts, masses = _random_sources(100 * n_sources + len(rule), n_sources, 4, 4)
    opts = {"on_total_conflict": "vacuous"} if rule == "dempster" else {}
    out = combine(masses, rule=rule, **opts)
    for i in range(3):
        sources = [d[i] for d in dicts]
        conj = ref.conjunctive(sources)
        if rule == "dempster" and conj.get(frozenset(), 0.0) > 1 - 1e-12:
            continue
        expected = ref.combine(sources, rule, frame)
        assert ref.close(out[i].to_dict(), expected), (rule, i)


@pytest.mark.parametrize("family", ["rational", "log"])
def test_florea_matches_brute_force_with_options(family):
    _frame, dicts, masses = _random_sources(11, 3, 5, 3)
    out = combine(masses, rule="florea", florea_weights=family, florea_x=0.5)
    for i in range(3):
        expected = ref.florea([d[i] for d in dicts], family, 0.5)
        assert ref.close(out[i].to_dict(), expected)


def test_pcr6_two_sources_closed_form():
    _frame, dicts, masses = _random_sources(21, 2, 4, 4, batch=5)
    out = combine(masses, rule="pcr6")
    for i in range(5):
        assert ref.close(out[i].to_dict(), ref.pcr6_two_sources(dicts[0][i], dicts[1][i]))


@pytest.mark.parametrize(
    "rule", ["conjunctive", "dempster", "disjunctive", "yager", "florea", "mean"]
)
def test_dense_method_agrees_with_sparse(rule):
    _, _, masses = _random_sources(31, 3, 5, 4, batch=6)
    opts = {"on_total_conflict": "vacuous"} if rule == "dempster" else {}
    sparse = combine(masses, rule=rule, **opts)
    dense = combine(masses, rule=rule, method="dense", **opts)
    assert sparse.allclose(dense, atol=1e-12)


def test_unnormalised_inputs_keep_sums():
    # inputs with m(∅) > 0 (open world): every rule still returns masses summing to 1
    _, _dicts, masses = _random_sources(41, 2, 4, 4, allow_empty=True)
    for rule in RULES:
        out = combine(masses, rule=rule, **_opts(rule))
        np.testing.assert_allclose(out.mass.sum(axis=-1), 1.0, atol=1e-12)


def test_massfunction_methods_delegate(two_cameras):
    m1, m2 = two_cameras
    assert m1.combine(m2, rule="yager").allclose(combine([m1, m2], rule="yager"))
    assert m1.discount(0.3).allclose(discount(m1, 0.3))
    assert m1.decide() == decide(m1)
    assert isinstance(m1.combine(m2), MassFunction)


@pytest.mark.parametrize("rule", ["conjunctive", "dempster", "disjunctive", "yager", "florea"])
def test_many_sources_fold_matches_brute_force(rule):
    # 5 sources × 3 focal sets = 243 products per row > _FOLD_ABOVE: the associative parts
    # are folded source by source (merging in between) and must equal the all-at-once sum
    frame, dicts, masses = _random_sources(91, 5, 4, 3, batch=4)
    out = (
        combine(masses, rule=rule, on_total_conflict="vacuous")
        if rule == "dempster"
        else (combine(masses, rule=rule))
    )
    for i in range(4):
        sources = [d[i] for d in dicts]
        if rule == "dempster" and ref.conjunctive(sources).get(frozenset(), 0) > 1 - 1e-12:
            continue
        assert ref.close(out[i].to_dict(), ref.combine(sources, rule, frame))


def test_fold_threshold_does_not_change_results(monkeypatch):
    import nao_fusion.core.belief as belief

    _, _, masses = _random_sources(93, 3, 4, 3, batch=6)
    before = {r: combine(masses, rule=r, **_opts(r)) for r in RULES}
    monkeypatch.setattr(belief, "_FOLD_ABOVE", 1)
    for r in RULES:
        assert combine(masses, rule=r, **_opts(r)).allclose(before[r], atol=1e-12)


def test_decide_ties():
    f = Frame(["a", "b", "c"])
    b = f.stack([{("b", "c"): 1.0}, {f.labels: 1.0}, {"c": 0.6, ("a", "b"): 0.4}])
    np.testing.assert_array_equal(decide(b), [1, 0, 2])  # first of the tied labels
    np.testing.assert_array_equal(decide(b, ties="reject"), [-1, -1, 2])
    assert decide(Frame(["only"]).vacuous(), ties="reject") == 0  # one label: no tie
    with pytest.raises(ValueError, match="ties: expected 'first' or 'reject'"):
        decide(b, ties="random")


def test_dempster_near_total_conflict_is_defined():
    # k = 1 − 0.003² = 0.999991 < 1: Dempster is defined and gives m({c}) = 1 exactly.
    # (evtools-dst 0.27.1 raises "total conflict" here: it tests np.isclose(k, 1).)
    f = Frame(["a", "b", "c"])
    m1 = f.mass({"a": 0.997, "c": 0.003})
    m2 = f.mass({"b": 0.997, "c": 0.003})
    assert conflict([m1, m2]) == pytest.approx(0.999991)
    assert combine([m1, m2]).to_dict() == {frozenset("c"): 1.0}
