"""The cautious rule, the canonical conjunctive weights and contextual discounting.

Three references for the cautious rule (Denœux 2008): the brute-force definition in
``tests/_belief_reference.py`` (weights by explicit sums over subsets, then the enumerated
conjunctive combination of the simple masses), evtools-dst's pairwise dense
``combinations.cautious``, and the paper's properties (commutative, associative, idempotent,
the simple-mass case A^0.4 ⊘ A^0.6 = A^0.4) on random batches (hypothesis). Contextual
discounting (Mercier, Quost & Denœux 2008) is checked against its definition as a disjunctive
combination and against evtools-dst's ``corrections.contextual_discount``.
"""

from __future__ import annotations

import _belief_reference as ref
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import nao_fusion.core.belief as belief
from nao_fusion.core.belief import (
    DogmaticMassError,
    Frame,
    MassFunction,
    combine,
    conjunctive_weights,
    contextual_discount,
    discount,
    from_conjunctive_weights,
    normalize,
)

CAUTIOUS = ("cautious", "normalized_cautious")
SETTINGS = settings(max_examples=30, deadline=None)


def _nondogmatic_sources(seed, n_sources, n_labels, n_focal, batch=4, allow_empty=False):
    """Random sources, each batch element Shafer-discounted by a random r < 1 (m(Ω) > 0)."""
    rng = np.random.default_rng(seed)
    frame, dicts, masses = ref.random_sources(
        seed, n_sources, n_labels, n_focal, batch, allow_empty
    )
    out_dicts, out_masses = [], []
    for d, m in zip(dicts, masses, strict=True):
        r = rng.uniform(0.3, 0.95, size=batch)
        out_dicts.append([ref.discount(di, ri, frame) for di, ri in zip(d, r, strict=True)])
        out_masses.append(discount(m, r))
    return frame, out_dicts, out_masses


@st.composite
def nondogmatic(draw, min_sources=1, max_sources=3, empty=False):
    seed = draw(st.integers(0, 2**32 - 1))
    n_labels = draw(st.integers(1, 6))
    n_sources = draw(st.integers(min_sources, max_sources))
    n_focal = draw(st.integers(1, 4))
    batch = draw(st.integers(1, 5))
    return _nondogmatic_sources(seed, n_sources, n_labels, n_focal, batch, empty)


# -- the definition ------------------------------------------------------------------------------


@pytest.mark.parametrize("rule", CAUTIOUS)
@pytest.mark.parametrize("n_sources", [1, 2, 3])
def test_cautious_matches_brute_force(rule, n_sources):
    frame, dicts, masses = _nondogmatic_sources(7 + n_sources, n_sources, 3, 4, batch=5)
    out = combine(masses, rule=rule)
    for i in range(5):
        expected = ref.cautious([d[i] for d in dicts], frame, normalized=rule != "cautious")
        assert ref.close(out[i].to_dict(), expected, atol=1e-10), (rule, i)


def test_cautious_matches_brute_force_on_subnormal_inputs():
    frame, dicts, masses = _nondogmatic_sources(17, 2, 4, 3, batch=4, allow_empty=True)
    out = combine(masses, rule="cautious")
    for i in range(4):
        assert ref.close(out[i].to_dict(), ref.cautious([d[i] for d in dicts], frame), 1e-10)


def test_weights_match_brute_force_and_round_trip():
    frame, dicts, (m,) = _nondogmatic_sources(23, 1, 4, 5, batch=6)
    f = m.frame
    w = conjunctive_weights(m)
    assert w.shape == (6, 15)
    for i in range(6):
        expected = ref.conjunctive_weights(dicts[0][i], frame)
        for a, value in expected.items():
            assert w[i, f.to_mask(a)] == pytest.approx(value, rel=1e-10)
    assert from_conjunctive_weights(f, w).allclose(m, atol=1e-12)


def test_separable_mass_has_the_weights_it_was_built_from():
    f = Frame(["a", "b", "c", "d"])
    w = np.ones(15)
    for subset, value in [("a", 0.3), (("a", "b"), 0.5), (("b", "c", "d"), 0.8), ((), 0.9)]:
        w[f.to_mask(subset)] = value
    m = from_conjunctive_weights(f, w)
    np.testing.assert_allclose(conjunctive_weights(m), w, atol=1e-12)
    simples = [
        ref.simple(frozenset(a if isinstance(a, tuple) else (a,)), v, f.labels)
        for a, v in [("a", 0.3), (("a", "b"), 0.5), (("b", "c", "d"), 0.8), ((), 0.9)]
    ]
    assert ref.close(m.to_dict(), ref.conjunctive(simples), 1e-12)


def test_weights_outside_the_intersections_of_focal_sets_are_one():
    f = Frame(["a", "b", "c", "d", "e"])
    m = f.mass({("a", "b"): 0.3, ("b", "c"): 0.2, ("a", "b", "c", "d"): 0.1, f.labels: 0.4})
    w = conjunctive_weights(m)
    closed = {f.to_mask(s) for s in [("a", "b"), ("b", "c"), ("b",), ("a", "b", "c", "d")]}
    for mask in range(f.omega):
        if mask not in closed:
            assert w[mask] == pytest.approx(1.0, abs=1e-12), f.to_labels(mask)


def test_weights_of_a_non_separable_mass_exceed_one():
    f = Frame(["a", "b", "c"])
    m = f.mass({"a": 0.3, ("a", "b"): 0.3, ("b", "c"): 0.2, f.labels: 0.2})
    w = conjunctive_weights(m)
    assert w.max() > 1.0  # not separable: a generalised simple mass appears
    assert combine([m, m], rule="cautious").allclose(m, atol=1e-12)


# -- evtools-dst ---------------------------------------------------------------------------------

evtools_comb = pytest.importorskip("evtools.combinations")
from evtools.conversions import mtow  # noqa: E402
from evtools.corrections import contextual_discount as ev_contextual_discount  # noqa: E402
from evtools.dsvector import DSVector  # noqa: E402


@pytest.mark.parametrize("n_sources", [2, 3, 4])
def test_cautious_matches_evtools(n_sources):
    frame, dicts, masses = _nondogmatic_sources(31 + n_sources, n_sources, 5, 4, batch=6)
    out = combine(masses, rule="cautious")
    for i in range(6):
        vectors = [DSVector.from_sparse(list(frame), d[i]) for d in dicts]
        acc = vectors[0]
        for v in vectors[1:]:
            acc = evtools_comb.cautious(acc, v)
        theirs = {k: v for k, v in acc.sparse.items() if abs(v) > 1e-14}
        assert ref.close(out[i].to_dict(), theirs, atol=1e-10)


def test_weights_match_evtools():
    frame, dicts, (m,) = _nondogmatic_sources(41, 1, 4, 4, batch=4)
    w = conjunctive_weights(m)
    for i in range(4):
        # evtools' dense vectors are in binary order too, Ω last
        theirs = mtow(DSVector.from_sparse(list(frame), dicts[0][i]).dense)
        np.testing.assert_allclose(w[i], theirs[:-1], rtol=1e-10)


def test_contextual_discount_matches_evtools_and_definition():
    frame, dicts, (m,) = _nondogmatic_sources(43, 1, 4, 3, batch=5)
    rng = np.random.default_rng(1)
    beta = rng.uniform(0, 1, size=(5, 4))
    out = contextual_discount(m, beta)
    for i in range(5):
        assert ref.close(out[i].to_dict(), ref.contextual_discount(dicts[0][i], beta[i], frame))
        betas = {frozenset({x}): float(b) for x, b in zip(frame, beta[i], strict=True)}
        theirs = ev_contextual_discount(DSVector.from_sparse(list(frame), dicts[0][i]), betas)
        assert ref.close(out[i].to_dict(), {k: v for k, v in theirs.sparse.items() if v})


# -- the paper's properties ----------------------------------------------------------------------


@SETTINGS
@given(nondogmatic(), st.sampled_from(CAUTIOUS))
def test_cautious_result_is_a_mass_and_nondogmatic(src, rule):
    _, _, masses = src
    out = combine(masses, rule=rule)
    np.testing.assert_allclose(out.mass.sum(axis=-1), 1.0, atol=1e-12)
    assert (out.mass >= 0).all()
    assert np.all(out.mass_of(out.frame.omega) > 0)
    if rule == "normalized_cautious":
        np.testing.assert_array_equal(out.empty_mass(), 0.0)


@SETTINGS
@given(nondogmatic(min_sources=2), st.sampled_from(CAUTIOUS))
def test_cautious_is_commutative(src, rule):
    _, _, masses = src
    assert combine(masses, rule=rule).allclose(combine(masses[::-1], rule=rule), atol=1e-12)


@SETTINGS
@given(nondogmatic(min_sources=3, max_sources=3), st.sampled_from(CAUTIOUS))
def test_cautious_is_associative(src, rule):
    _, _, (m1, m2, m3) = src
    at_once = combine([m1, m2, m3], rule=rule)
    left = combine([combine([m1, m2], rule=rule), m3], rule=rule)
    right = combine([m1, combine([m2, m3], rule=rule)], rule=rule)
    assert at_once.allclose(left, atol=1e-10) and at_once.allclose(right, atol=1e-10)


@SETTINGS
@given(nondogmatic(max_sources=1, empty=True))
def test_cautious_is_idempotent(src):
    _, _, (m,) = src
    assert combine([m, m], rule="cautious").allclose(m, atol=1e-12)
    assert combine([m, m, m], rule="cautious").allclose(m, atol=1e-12)
    assert combine([m, m], rule="normalized_cautious").allclose(normalize(m), atol=1e-12)


@SETTINGS
@given(nondogmatic(min_sources=2, empty=True))
def test_normalized_cautious_is_cautious_then_normalised(src):
    _, _, masses = src
    expected = normalize(combine(masses, rule="cautious"))
    assert combine(masses, rule="normalized_cautious").allclose(expected, atol=1e-12)


@SETTINGS
@given(nondogmatic(min_sources=2))
def test_cautious_is_the_weight_minimum(src):
    # w12 = min(w1, w2): the result is at least as committed as each source (w-order)
    _, _, masses = src
    out = combine(masses, rule="cautious")
    expected = np.min([conjunctive_weights(m) for m in masses], axis=0)
    np.testing.assert_allclose(conjunctive_weights(out), expected, rtol=1e-9, atol=1e-12)


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(1, 5))
def test_vacuous_is_neutral_for_separable_masses(seed, n_labels):
    # a separable mass (every weight ≤ 1) is left unchanged by the vacuous mass ...
    rng = np.random.default_rng(seed)
    f = Frame([f"c{i}" for i in range(n_labels)])
    w = np.where(rng.random((3, f.omega)) < 0.4, rng.uniform(0.05, 1, (3, f.omega)), 1.0)
    m = from_conjunctive_weights(f, w)
    assert combine([m, f.vacuous()], rule="cautious").allclose(m, atol=1e-12)


@SETTINGS
@given(nondogmatic(max_sources=1, empty=True))
def test_vacuous_caps_the_weights_at_one(src):
    # ... a non-separable one (some w > 1) is not: the minimum caps its weights at 1
    _, _, (m,) = src
    out = combine([m, m.frame.vacuous()], rule="cautious")
    expected = np.minimum(conjunctive_weights(m), 1.0)
    np.testing.assert_allclose(conjunctive_weights(out), expected, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize(("a", "b"), [(0.4, 0.6), (0.6, 0.4), (0.1, 0.9), (0.5, 0.5)])
def test_simple_masses_keep_the_smaller_weight(a, b):
    f = Frame(["red", "pink", "blue"])
    simple_a = f.mass({"red": 1 - a, f.labels: a})  # {red}^a
    simple_b = f.mass({"red": 1 - b, f.labels: b})
    out = combine([simple_a, simple_b], rule="cautious")
    w = min(a, b)
    assert out.allclose(f.mass({"red": 1 - w, f.labels: w}), atol=1e-12)
    # Dempster's rule counts the two as independent: the weights multiply
    dem = combine([simple_a, simple_b], rule="dempster")
    assert dem.mass_of(f.labels) == pytest.approx(a * b)


def test_simple_masses_on_different_sets_combine_conjunctively():
    f = Frame(["red", "pink", "blue"])
    a = f.mass({"red": 0.6, f.labels: 0.4})
    b = f.mass({("red", "pink"): 0.3, f.labels: 0.7})
    # different focal sets: no common weight to take the minimum of; the result is a ∩ b
    assert combine([a, b], rule="cautious").allclose(combine([a, b], rule="conjunctive"))


# -- batches, chunks, errors ---------------------------------------------------------------------


def test_batch_shapes_broadcast_and_chunks_agree(monkeypatch):
    _, _, (m1, m2) = _nondogmatic_sources(51, 2, 6, 4, batch=24)
    a = m1.reshape(4, 6)
    one = m2[0]  # batch shape (): combines with every element
    whole = combine([a, one], rule="cautious")
    assert whole.batch_shape == (4, 6)
    for i in range(4):
        for j in range(6):
            assert whole[i, j].allclose(combine([a[i, j], one], rule="cautious"), atol=1e-12)
    monkeypatch.setattr(belief, "_CAUTIOUS_BUDGET", 1)  # one row per chunk
    assert combine([a, one], rule="cautious").allclose(whole, atol=1e-13)


def test_rows_of_different_sizes_in_one_batch():
    f = Frame(["a", "b", "c", "d", "e", "f", "g"])
    rows = [
        {f.labels: 1.0},
        {"a": 0.5, f.labels: 0.5},
        {("a", "b", "c"): 0.2, "d": 0.3, ("e", "f", "g"): 0.1, f.labels: 0.4},
    ]
    batch = f.stack(rows)
    other = f.stack([{"b": 0.2, f.labels: 0.8}] * 3)
    out = combine([batch, other], rule="cautious")
    for i, d in enumerate(rows):
        expected = ref.cautious(
            [
                {frozenset(k if isinstance(k, tuple) else (k,)): v for k, v in d.items()},
                {frozenset("b"): 0.2, frozenset(f.labels): 0.8},
            ],
            f.labels,
        )
        assert ref.close(out[i].to_dict(), expected, atol=1e-10)
    # the canonical form: focal sets in increasing bitmask order, no duplicates
    for i in range(3):
        valid = out.mass[i] > 0
        focal = out.focal[i][valid]
        assert np.all(np.diff(focal.astype(np.int64)) > 0)


def test_empty_batch():
    f = Frame(["a", "b"])
    m = MassFunction(f, np.zeros((0, 1), np.uint32), np.zeros((0, 1)))
    assert combine([m, m], rule="cautious").batch_shape == (0,)


def test_dogmatic_source_raises_a_typed_error():
    f = Frame(["a", "b", "c"])
    ok = f.mass({"a": 0.5, f.labels: 0.5})
    dogmatic = f.stack([{"a": 0.5, f.labels: 0.5}, {"a": 0.5, ("a", "b"): 0.5}])
    with pytest.raises(DogmaticMassError, match=r"source 1 is dogmatic .* 1 of 2 .* \(1,\)"):
        combine([ok, dogmatic], rule="cautious")
    assert issubclass(DogmaticMassError, ValueError)
    with pytest.raises(DogmaticMassError, match="conjunctive_weights"):
        conjunctive_weights(f.categorical("a"))


def test_dogmatic_discount_is_opt_in_and_only_where_dogmatic():
    f = Frame(["a", "b", "c"])
    ok = f.mass({"a": 0.5, f.labels: 0.5})
    mixed = f.stack([{"b": 0.4, f.labels: 0.6}, {"a": 0.5, ("a", "b"): 0.5}])
    out = combine([ok, mixed], rule="cautious", on_dogmatic="discount", dogmatic_discount=1e-3)
    fixed = discount(mixed, [1.0, 1 - 1e-3])  # the nondogmatic row is left as it is
    assert out.allclose(combine([ok, fixed], rule="cautious"), atol=1e-12)
    # the limit exists: a smaller discount moves the result by about as much
    a = combine([ok, mixed], rule="cautious", on_dogmatic="discount", dogmatic_discount=1e-6)
    b = combine([ok, mixed], rule="cautious", on_dogmatic="discount", dogmatic_discount=1e-8)
    assert a.allclose(b, atol=1e-5)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"on_dogmatic": "ignore"}, "on_dogmatic"),
        ({"dogmatic_discount": 0.0}, "dogmatic_discount"),
        ({"dogmatic_discount": True}, "dogmatic_discount"),
    ],
)
def test_bad_options(options, message):
    f = Frame(["a", "b"])
    m = f.mass({"a": 0.5, f.labels: 0.5})
    with pytest.raises(ValueError, match=message):
        combine([m, m], rule="cautious", **options)
    with pytest.raises(TypeError, match="unknown option"):
        combine([m, m], rule="cautious", method="dense")


def test_weight_and_reliability_arguments_are_checked():
    f = Frame(["a", "b"])
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 3\)"):
        from_conjunctive_weights(f, np.ones(4))
    with pytest.raises(ValueError, match="> 0"):
        from_conjunctive_weights(f, [0.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="negative"):
        from_conjunctive_weights(f, [1.0, 3.0, 3.0])  # not the weights of a mass function
    m = f.mass({"a": 0.5, f.labels: 0.5})
    with pytest.raises(ValueError, match=r"one reliability per label"):
        contextual_discount(m, [0.5, 0.5, 0.5])
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        contextual_discount(m, [0.5, 1.5])
    with pytest.raises(TypeError, match="MassFunction"):
        contextual_discount({"a": 1.0}, [0.5, 0.5])


# -- contextual discounting ----------------------------------------------------------------------


@SETTINGS
@given(nondogmatic(max_sources=1, empty=True), st.floats(0, 1))
def test_equal_contextual_reliabilities(src, r):
    _, _, (m,) = src
    f = m.frame
    same = contextual_discount(m, np.full(f.n, r))
    shafer = discount(m, r)
    # the same contour as Shafer's discount by r (on every singleton) ...
    for bit in f.singletons().tolist():
        np.testing.assert_allclose(same.plausibility(bit), shafer.plausibility(bit), atol=1e-12)
    # ... and the limits: β = 1 leaves m as it is, β = 0 gives the vacuous mass
    assert contextual_discount(m, np.ones(f.n)).allclose(m, atol=1e-12)
    assert contextual_discount(m, np.zeros(f.n)).allclose(f.vacuous(m.batch_shape), atol=1e-12)


def test_equal_contextual_reliabilities_are_not_shafer_discounting():
    # ... but not the same mass: {a} becomes {a} ∪ C with C a random set of the other labels
    f = Frame(["a", "b", "c"])
    out = contextual_discount(f.mass({"a": 1.0}), [0.5, 0.5, 0.5])
    expected = {("a",): 0.25, ("a", "b"): 0.25, ("a", "c"): 0.25, f.labels: 0.25}
    assert out.allclose(f.mass(expected))
    assert not out.allclose(discount(f.mass({"a": 1.0}), 0.5))


@SETTINGS
@given(nondogmatic(max_sources=1), st.integers(0, 2**32 - 1))
def test_contextual_discount_contour(src, seed):
    _, _, (m,) = src
    n = m.frame.n
    beta = np.random.default_rng(seed).uniform(0, 1, size=(*m.batch_shape, n))
    out = contextual_discount(m, beta)
    for k, bit in enumerate(m.frame.singletons().tolist()):
        expected = 1 - beta[..., k] * (1 - m.plausibility(bit))
        np.testing.assert_allclose(out.plausibility(bit), expected, atol=1e-12)
    np.testing.assert_allclose(out.mass.sum(axis=-1), 1.0, atol=1e-12)
    assert (out.mass >= 0).all()


def test_contextual_discount_broadcasts_reliabilities():
    f = Frame(["a", "b", "c"])
    m = f.stack([{"a": 1.0}, {("b", "c"): 1.0}])
    beta = np.array([[0.2, 0.5, 1.0], [1.0, 1.0, 0.0]])  # (2 cameras, 3 labels)
    out = contextual_discount(m[:, None], beta[None])  # (2 trials, 2 cameras)
    assert out.batch_shape == (2, 2)
    assert out[0, 1].allclose(f.mass({("a", "c"): 1.0}))  # β_c = 0: c can never be excluded
    assert out[0, 1].allclose(contextual_discount(m[0], beta[1]))
