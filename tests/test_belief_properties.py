"""Property tests (hypothesis) of the belief algebra on random batches of mass functions."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nao_fusion.core.belief import (
    RULES,
    DogmaticMassError,
    Frame,
    MassFunction,
    combine,
    conflict,
    discount,
)

SETTINGS = settings(max_examples=30, deadline=None)


def _random_batch(rng: np.random.Generator, frame: Frame, batch: int, n_focal: int, empty: bool):
    lo = 0 if empty else 1
    focal = rng.integers(lo, frame.omega + 1, size=(batch, n_focal)).astype(np.uint32)
    alpha = rng.choice([0.3, 1.0, 3.0])
    mass = rng.dirichlet(np.full(n_focal, alpha), size=batch)
    if n_focal > 1 and rng.random() < 0.3:  # some exact zeros (padding) in the arrays
        mass[:, -1] = 0.0
        mass /= mass.sum(axis=1, keepdims=True)
    return MassFunction(frame, focal, mass)


@st.composite
def sources(draw, min_sources=1, max_sources=3, empty=False):
    """(frame, list of MassFunction batches of shape (B,)) from a drawn seed and sizes."""
    seed = draw(st.integers(0, 2**32 - 1))
    n_labels = draw(st.integers(1, 6))
    n_sources = draw(st.integers(min_sources, max_sources))
    batch = draw(st.integers(1, 5))
    rng = np.random.default_rng(seed)
    frame = Frame([f"c{i}" for i in range(n_labels)])
    out = [
        _random_batch(rng, frame, batch, int(rng.integers(1, 5)), empty) for _ in range(n_sources)
    ]
    return frame, out


def _opts(rule):
    if rule == "dempster":
        return {"on_total_conflict": "vacuous"}
    # the cautious rules need m(Ω) > 0: random inputs use the opt-in discount
    return {"on_dogmatic": "discount"} if rule in ("cautious", "normalized_cautious") else {}


@SETTINGS
@given(sources(empty=True), st.sampled_from(RULES))
def test_every_rule_sums_to_one(src, rule):
    _, masses = src
    out = combine(masses, rule=rule, **_opts(rule))
    np.testing.assert_allclose(out.mass.sum(axis=-1), 1.0, atol=1e-12)
    assert (out.mass >= 0).all()
    assert out.batch_shape == masses[0].batch_shape


@SETTINGS
@given(sources(min_sources=2), st.sampled_from(RULES))
def test_every_rule_is_commutative(src, rule):
    _, masses = src
    a = combine(masses, rule=rule, **_opts(rule))
    b = combine(masses[::-1], rule=rule, **_opts(rule))
    assert a.allclose(b, atol=1e-12)


@SETTINGS
@given(
    sources(min_sources=3, max_sources=3),
    st.sampled_from(["dempster", "conjunctive", "disjunctive"]),
)
def test_associative_rules(src, rule):
    _, (m1, m2, m3) = src
    opts = _opts(rule)
    # skip batch elements where some pair is totally conflicting (the vacuous fallback is
    # not associative)
    ok = (conflict([m1, m2]) < 1 - 1e-12) & (conflict([m1, m2, m3]) < 1 - 1e-12)
    ok &= conflict([m2, m3]) < 1 - 1e-12
    if not ok.any():
        return
    m1, m2, m3 = m1[ok], m2[ok], m3[ok]
    at_once = combine([m1, m2, m3], rule=rule, **opts)
    left = combine([combine([m1, m2], rule=rule, **opts), m3], rule=rule, **opts)
    right = combine([m1, combine([m2, m3], rule=rule, **opts)], rule=rule, **opts)
    assert at_once.allclose(left, atol=1e-10) and at_once.allclose(right, atol=1e-10)


@SETTINGS
@given(sources(max_sources=1, empty=True))
def test_vacuous_is_neutral(src):
    frame, (m,) = src
    v = frame.vacuous(m.batch_shape)
    assert combine([m, v], rule="conjunctive").allclose(m, atol=1e-12)
    normal = m.empty_mass() < 1 - 1e-12
    if normal.any():
        mm = m[normal]
        assert combine([mm, frame.vacuous()], rule="dempster").allclose(mm.normalize())


@SETTINGS
@given(sources(max_sources=1, empty=True), st.floats(0, 1))
def test_discount_limits_and_formula(src, r):
    frame, (m,) = src
    same = discount(m, 1.0)  # r = 1 is the identity, bit for bit
    np.testing.assert_array_equal(same.mass, m.mass)
    np.testing.assert_array_equal(same.focal, m.focal)
    assert discount(m, 0.0).allclose(frame.vacuous(m.batch_shape), atol=1e-15)
    d = discount(m, r)
    np.testing.assert_allclose(d.mass.sum(axis=-1), 1.0, atol=1e-12)
    # pl(A) is never decreased by discounting when A ≠ ∅ (mass moves towards Ω)
    for a in range(1, frame.omega + 1):
        assert np.all(d.plausibility(a) >= m.plausibility(a) - 1e-12)
    np.testing.assert_allclose(d.mass_of(frame.omega), r * m.mass_of(frame.omega) + 1 - r)


@SETTINGS
@given(sources(min_sources=2, max_sources=3), st.sampled_from(["rational", "log"]))
def test_florea_limits(src, family):
    _frame, masses = src
    k = conflict(masses)
    flo = combine(masses, rule="florea", florea_weights=family)
    dem = combine(masses, rule="dempster", on_total_conflict="vacuous")
    disj = combine(masses, rule="disjunctive")
    no_conflict = k == 0
    if no_conflict.any():  # k = 0: Florea = conjunctive (already normalised) = Dempster
        assert flo[no_conflict].allclose(dem[no_conflict], atol=1e-12)
    total = k == 1
    if total.any():  # k = 1: Florea = disjunctive
        assert flo[total].allclose(disj[total], atol=1e-12)


def test_florea_limits_on_constructed_cases():
    f = Frame(["a", "b", "c"])
    # no conflict: nested focal sets
    m1, m2 = f.mass({"a": 0.4, ("a", "b"): 0.6}), f.mass({("a", "b"): 0.5, f.labels: 0.5})
    assert conflict([m1, m2]) == 0
    assert combine([m1, m2], rule="florea").allclose(combine([m1, m2], rule="dempster"))
    # total conflict: disjoint
    m3, m4 = f.mass({"a": 0.3, "b": 0.7}), f.mass({"c": 1.0})
    assert conflict([m3, m4]) == 1
    for fam in ("rational", "log"):
        out = combine([m3, m4], rule="florea", florea_weights=fam)
        assert out.allclose(combine([m3, m4], rule="disjunctive"))


@SETTINGS
@given(sources(max_sources=1))
def test_pignistic_is_a_probability_between_bel_and_pl(src):
    frame, (m,) = src
    p = m.pignistic()
    np.testing.assert_allclose(p.sum(axis=-1), 1.0, atol=1e-12)
    for i in range(frame.n):
        single = 1 << i
        assert np.all(m.belief(single) <= p[..., i] + 1e-12)
        assert np.all(p[..., i] <= m.plausibility(single) + 1e-12)


@SETTINGS
@given(sources(max_sources=1, empty=True))
def test_bel_pl_duality_and_dense_agreement(src):
    frame, (m,) = src
    total = m.mass.sum(axis=-1)
    dense_bel, dense_pl = m.to_dense("belief"), m.to_dense("plausibility")
    for a in range(frame.omega + 1):
        comp = frame.omega ^ a
        # pl(A) = Σm − m(∅) − bel(Ā)
        np.testing.assert_allclose(
            m.plausibility(a), total - m.empty_mass() - m.belief(comp), atol=1e-12
        )
        np.testing.assert_allclose(m.belief(a), dense_bel[..., a], atol=1e-12)
        np.testing.assert_allclose(m.plausibility(a), dense_pl[..., a], atol=1e-12)


@SETTINGS
@given(
    sources(min_sources=2),
    st.sampled_from(["conjunctive", "dempster", "disjunctive", "yager", "florea", "mean"]),
)
def test_sparse_and_dense_combination_agree(src, rule):
    _, masses = src
    a = combine(masses, rule=rule, **_opts(rule))
    b = combine(masses, rule=rule, method="dense", **_opts(rule))
    assert a.allclose(b, atol=1e-12)


@SETTINGS
@given(sources(min_sources=2, max_sources=3))
def test_conflict_matches_conjunctive_empty_mass(src):
    _, masses = src
    np.testing.assert_allclose(
        conflict(masses), combine(masses, rule="conjunctive").empty_mass(), atol=1e-12
    )


@pytest.mark.parametrize("rule", RULES)
def test_idempotent_categorical_inputs(rule):
    # a categorical mass combined with itself stays itself for every rule (the cautious rules
    # refuse it: a categorical mass other than Ω is dogmatic)
    f = Frame(["a", "b", "c"])
    c = f.categorical(("a", "b"))
    if rule in ("cautious", "normalized_cautious"):
        with pytest.raises(DogmaticMassError):
            combine([c, c, c], rule=rule)
        return
    assert combine([c, c, c], rule=rule).allclose(c)
