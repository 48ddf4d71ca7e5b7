"""Frame, MassFunction construction and validation, transforms, dense conversion."""

from __future__ import annotations

import itertools

import _belief_reference as ref
import numpy as np
import pytest

from nao_fusion.core.belief import (
    Frame,
    MassFunction,
    subset_mobius,
    subset_sum,
    superset_mobius,
    superset_sum,
)

COLOURS = ("blue", "purple", "pink", "red", "brown", "orange", "yellow", "green", "cyan")


@pytest.fixture
def f9() -> Frame:
    return Frame(COLOURS)


# -- Frame ---------------------------------------------------------------------------------


def test_frame_labels_and_masks(f9):
    assert f9.labels == COLOURS
    assert len(f9) == 9 and f9.n == 9 and f9.omega == 511
    assert f9.to_mask("red") == 1 << 3  # a string is one label, never letters
    assert f9.to_mask(("red", "pink")) == (1 << 3) | (1 << 2)
    assert f9.to_mask(frozenset({"pink", "red"})) == 12
    assert f9.to_mask(()) == 0
    assert f9.to_mask(f9.labels) == 511
    assert f9.to_mask(12) == 12
    assert f9.to_labels(12) == ("pink", "red")  # frame order
    assert f9.to_labels(0) == ()
    assert f9.to_masks(["red", ("blue", "cyan")]).tolist() == [8, 257]
    assert f9.singletons().tolist() == [1 << i for i in range(9)]
    assert f9 == Frame(list(COLOURS)) and hash(f9) == hash(Frame(COLOURS))
    assert f9 != Frame(COLOURS[::-1])
    assert "red" in f9 and "r" not in f9


def test_frame_of_words_with_shared_letters():
    # pyds's trap: 'red' would become {'r','e','d'}; here 'red' and 'dre' are two labels
    f = Frame(["red", "dre", "e"])
    m = f.mass({"red": 0.5, ("dre", "e"): 0.5})
    assert m.to_dict() == {frozenset({"red"}): 0.5, frozenset({"dre", "e"}): 0.5}


@pytest.mark.parametrize(
    ("labels", "error", "match"),
    [
        ([], ValueError, "frame is empty"),
        (["a", "b", "a"], ValueError, r"duplicate labels \['a'\]"),
        ([f"c{i}" for i in range(21)], ValueError, "at most 20 labels are supported, got 21"),
        ("abc", TypeError, "single string 'abc'"),
        (["a", 3], TypeError, "expected strings, got 3"),
        (5, TypeError, "expected a sequence of strings, got int"),
    ],
)
def test_frame_rejects_bad_labels(labels, error, match):
    with pytest.raises(error, match=match):
        Frame(labels)


def test_frame_twenty_labels_is_allowed():
    f = Frame([f"c{i}" for i in range(20)])
    assert f.omega == (1 << 20) - 1
    m = f.mass({f.labels: 0.5, ("c19",): 0.5})
    assert m.belief("c19") == 0.5


def test_unknown_label_and_bad_subset(f9):
    with pytest.raises(ValueError, match="unknown label 'purpel'"):
        f9.to_mask(("red", "purpel"))
    with pytest.raises(ValueError, match="unknown label 'rouge'"):
        f9.mass({"rouge": 1.0})
    with pytest.raises(ValueError, match=r"bitmask 512 is outside a frame of 9 labels"):
        f9.to_mask(512)
    with pytest.raises(TypeError, match="expected labels"):
        f9.to_mask([("red",)])
    with pytest.raises(TypeError, match="got float"):
        f9.to_mask(1.5)


# -- construction and validation -------------------------------------------------------------


def test_mass_from_dict_sums_equal_keys(f9):
    m = f9.mass({("red", "pink"): 0.2, ("pink", "red"): 0.3, f9.labels: 0.5})
    assert m.batch_shape == ()
    assert m.to_dict() == {frozenset({"red", "pink"}): 0.5, frozenset(COLOURS): 0.5}


@pytest.mark.parametrize(
    ("masses", "match"),
    [
        ({"red": -0.1, "pink": 1.1}, "negative value -0.1"),
        ({"red": float("nan"), "pink": 1.0}, "NaN or infinite"),
        ({"red": 0.5, "pink": 0.4}, r"masses sum to 0.9 at batch index \(\), expected 1"),
        ({"red": 0.5, "pink": 0.5 + 2e-9}, "masses sum to 1.000000002"),
    ],
)
def test_mass_validation_messages(f9, masses, match):
    with pytest.raises(ValueError, match=match):
        f9.mass(masses)


def test_mass_sum_tolerance_is_1e_9(f9):
    f9.mass({"red": 0.5, "pink": 0.5 + 5e-10})  # within 1e-9: accepted


def test_mass_validation_of_arrays(f9):
    with pytest.raises(ValueError, match=r"batch index \(1,\)"):
        MassFunction(f9, [[1, 2], [1, 2]], [[0.5, 0.5], [0.5, 0.6]])
    with pytest.raises(ValueError, match="same shape"):
        MassFunction(f9, [[1, 2]], [[0.5, 0.25, 0.25]])
    with pytest.raises(ValueError, match=r"bitmask 1024 at batch index \(0,\) is outside"):
        MassFunction(f9, [[1, 1024]], [[0.5, 0.5]])
    with pytest.raises(TypeError, match="integer array of bitmasks"):
        MassFunction(f9, [[1.0, 2.0]], [[0.5, 0.5]])
    with pytest.raises(ValueError, match="at least one focal set"):
        MassFunction(f9, np.zeros((3, 0), int), np.zeros((3, 0)))
    with pytest.raises(TypeError, match="expected a Frame"):
        MassFunction(COLOURS, [1], [1.0])
    with pytest.raises(TypeError, match="real number"):
        f9.mass({"red": "1"})
    with pytest.raises(ValueError, match="dict is empty"):
        f9.mass({})


def test_stack_pads_and_batches(f9):
    b = f9.stack([{"red": 1.0}, {"blue": 0.5, ("blue", "cyan"): 0.25, f9.labels: 0.25}])
    assert b.batch_shape == (2,) and b.n_focal == 3
    assert b[0].to_dict() == {frozenset({"red"}): 1.0}
    assert b[1].mass_of(("blue", "cyan")) == 0.25
    with pytest.raises(ValueError, match=r"masses sum to 0.5 at batch index \(1,\)"):
        f9.stack([{"red": 1.0}, {"red": 0.5}])
    with pytest.raises(ValueError, match="at least one"):
        f9.stack([])
    assert f9.stack([f9.mass({"red": 1.0}), {"pink": 1.0}]).batch_shape == (2,)


def test_vacuous_and_categorical(f9):
    v = f9.vacuous((2, 3))
    assert v.batch_shape == (2, 3)
    np.testing.assert_array_equal(v.plausibility("red"), np.ones((2, 3)))
    np.testing.assert_array_equal(v.belief("red"), np.zeros((2, 3)))
    c = f9.categorical(("red", "pink"))
    assert c.to_dict() == {frozenset({"red", "pink"}): 1.0}


def test_batch_indexing_and_reshape(f9):
    rng = np.random.default_rng(1)
    dicts = [ref.random_mass(rng, COLOURS, 3) for _ in range(6)]
    b = f9.stack(dicts)
    r = b.reshape(2, 3)
    assert r.batch_shape == (2, 3)
    assert ref.close(r[1, 2].to_dict(), dicts[5])
    assert ref.close(r[:, 0][1].to_dict(), dicts[3])
    assert r[np.array([True, False])].batch_shape == (1, 3)
    assert [ref.close(x.to_dict(), d) for x, d in zip(b, dicts, strict=True)] == [True] * 6
    assert r.ravel().batch_shape == (6,) and len(b) == 6 and b.size == 6
    with pytest.raises(ValueError, match=r"to_dict: expected batch shape \(\), got \(6,\)"):
        b.to_dict()


def test_simplify_merges_duplicates(f9):
    m = MassFunction(f9, [[8, 12, 8, 0]], [[0.25, 0.5, 0.25, 0.0]])
    s = m.simplify()
    assert s.n_focal == 2
    assert s.focal.tolist() == [[8, 12]] and s.mass.tolist() == [[0.5, 0.5]]
    assert s.allclose(m)


# -- transforms on one subset -----------------------------------------------------------------


def test_bel_pl_q_by_hand(f9):
    # m({red}) = 0.6, m({red, pink}) = 0.3, m(Ω) = 0.1
    m = f9.mass({"red": 0.6, ("red", "pink"): 0.3, f9.labels: 0.1})
    assert m.belief("red") == pytest.approx(0.6)  # only {red} ⊆ {red}
    assert m.belief(("red", "pink")) == pytest.approx(0.9)  # 0.6 + 0.3
    assert m.plausibility("pink") == pytest.approx(0.4)  # 0.3 + 0.1
    assert m.plausibility("red") == pytest.approx(1.0)
    assert m.commonality("red") == pytest.approx(1.0)  # every focal set contains red
    assert m.commonality(("red", "pink")) == pytest.approx(0.4)  # 0.3 + 0.1
    assert m.commonality(()) == pytest.approx(1.0)
    assert m.belief(()) == 0.0 and m.plausibility(()) == 0.0
    # BetP(red) = 0.6 + 0.3/2 + 0.1/9, BetP(pink) = 0.3/2 + 0.1/9, others 0.1/9
    p = m.pignistic()
    assert p[3] == pytest.approx(0.6 + 0.15 + 0.1 / 9)
    assert p[2] == pytest.approx(0.15 + 0.1 / 9)
    assert p[0] == pytest.approx(0.1 / 9)
    assert p.sum() == pytest.approx(1.0)


def test_pignistic_with_empty_set_mass():
    # Smets: BetP(x) = Σ_{B∋x} m(B)/|B| / (1 − m(∅)); m(∅)=0.2, m({a})=0.4, m({a,b})=0.4
    f = Frame(["a", "b", "c"])
    m = f.mass({(): 0.2, "a": 0.4, ("a", "b"): 0.4})
    np.testing.assert_allclose(m.pignistic(), [(0.4 + 0.2) / 0.8, 0.2 / 0.8, 0.0])
    assert m.empty_mass() == pytest.approx(0.2)


def test_pignistic_total_conflict_options():
    f = Frame(["a", "b"])
    b = f.stack([{"a": 1.0}, {(): 1.0}])
    with pytest.raises(ValueError, match=r"pignistic: m\(∅\) = 1 at batch index \(1,\)"):
        b.pignistic()
    np.testing.assert_allclose(b.pignistic(if_empty="uniform"), [[1, 0], [0.5, 0.5]])
    p = b.pignistic(if_empty="nan")
    assert np.isnan(p[1]).all() and p[0].tolist() == [1.0, 0.0]
    with pytest.raises(ValueError, match="if_empty"):
        b.pignistic(if_empty="zero")


def test_queries_accept_bitmask_arrays(f9):
    m = f9.stack([{"red": 0.5, f9.labels: 0.5}] * 3)
    q = np.array([8, 4, 12])
    np.testing.assert_allclose(m.belief(q), [0.5, 0.0, 0.5])
    np.testing.assert_allclose(m.plausibility(q), [1.0, 0.5, 1.0])
    with pytest.raises(ValueError, match="bitmasks must lie in 0"):
        m.belief(np.array([1024]))


# -- dense path -------------------------------------------------------------------------------


def test_fmt_transforms_by_hand():
    # frame {a, b}: index 0=∅, 1={a}, 2={b}, 3={a,b}
    m = np.array([0.1, 0.2, 0.3, 0.4])
    np.testing.assert_allclose(subset_sum(m), [0.1, 0.3, 0.4, 1.0])  # b(A) = Σ_{B⊆A}
    np.testing.assert_allclose(superset_sum(m), [1.0, 0.6, 0.7, 0.4])  # q(A) = Σ_{B⊇A}
    np.testing.assert_allclose(subset_mobius(subset_sum(m)), m)
    np.testing.assert_allclose(superset_mobius(superset_sum(m)), m)
    with pytest.raises(ValueError, match="length 2\\*\\*n, got length 3"):
        subset_sum(np.ones(3))


def test_dense_transforms_match_reference():
    rng = np.random.default_rng(7)
    frame = ("a", "b", "c", "d")
    f = Frame(frame)
    dicts = [ref.random_mass(rng, frame, 5, allow_empty=True) for _ in range(4)]
    m = f.stack(dicts)
    dense = {k: m.to_dense(k) for k in ("mass", "belief", "plausibility", "commonality")}
    for i, d in enumerate(dicts):
        for a in ref.subsets(frame):
            idx = f.to_mask(a)
            assert dense["mass"][i, idx] == pytest.approx(d.get(a, 0.0), abs=1e-12)
            assert dense["belief"][i, idx] == pytest.approx(ref.belief(d, a), abs=1e-12)
            assert dense["plausibility"][i, idx] == pytest.approx(ref.plausibility(d, a), abs=1e-12)
            assert dense["commonality"][i, idx] == pytest.approx(ref.commonality(d, a), abs=1e-12)
    # sparse queries agree with the dense transforms, for every subset at once
    masks = np.arange(16)
    for kind, fn in (
        ("belief", m.belief),
        ("plausibility", m.plausibility),
        ("commonality", m.commonality),
    ):
        sparse = fn(np.broadcast_to(masks, (4, 16)).T).T  # query array broadcast on batch
        np.testing.assert_allclose(sparse, dense[kind], atol=1e-12)


@pytest.mark.parametrize("kind", ["mass", "belief", "plausibility", "commonality", "implicability"])
def test_dense_round_trip(kind):
    rng = np.random.default_rng(3)
    frame = tuple("abcde")
    f = Frame(frame)
    m = f.stack([ref.random_mass(rng, frame, 6, allow_empty=True) for _ in range(5)])
    back = MassFunction.from_dense(f, m.to_dense(kind), kind=kind)
    assert back.allclose(m, atol=1e-12)


def test_from_dense_validates(f9):
    with pytest.raises(ValueError, match=r"expected shape \(\.\.\., 512\)"):
        f9.from_dense(np.ones(256) / 256)
    bad = np.zeros(512)
    bad[3] = 0.5
    with pytest.raises(ValueError, match=r"masses sum to 0\.5"):
        f9.from_dense(bad)
    with pytest.raises(ValueError, match="kind: expected one of"):
        f9.from_dense(bad, kind="pignistic")


def test_repr_is_readable(f9):
    assert "('red',): 0.5" in repr(f9.mass({"red": 0.5, f9.labels: 0.5}))
    assert "batch_shape=(2,)" in repr(f9.vacuous(2))
    assert repr(Frame(["a", "b"])) == "Frame(['a', 'b'])"


def test_every_subset_of_small_frame_round_trips():
    f = Frame(["x", "y", "z"])
    for r in range(4):
        for c in itertools.combinations(f.labels, r):
            assert f.to_labels(f.to_mask(c)) == c
