"""masses.from_fuzzy_output (ch. 3) and masses.from_votes (ch. 4)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nao_fusion.core import colours, masses
from nao_fusion.core.belief import Frame, combine, discount

FRAME = masses.colour_frame()


def _pairs_are_neighbours(m):
    """Every focal set of size 2 is two neighbours on the colour circle (Cyan–Blue too)."""
    idx = {1 << FRAME.index(c): k for k, c in enumerate(colours.COLOURS)}
    for mask, value in zip(m.focal.ravel(), m.mass.ravel(), strict=True):
        bits = [b for b in idx if mask & b]
        if value > 0 and len(bits) == 2:
            k1, k2 = sorted(idx[b] for b in bits)
            assert (k2 - k1) in (1, 8), f"non-adjacent pair {k1}, {k2}"


def test_certain_zone_worked_example():
    # y = 4.1, eps = 0.2: nearest constant red (4), d = 0.1 <= eps
    # mu_red = 1 - 0.1 = 0.9 -> m({red}) = 0.9, m(Ω) = 0.1
    d = masses.from_fuzzy_output(4.1, 0.2).to_dict()
    assert d[frozenset({"red"})] == pytest.approx(0.9)
    assert d[frozenset(colours.COLOURS)] == pytest.approx(0.1)


def test_hesitation_zone_worked_example():
    # y = 4.35, eps = 0.2: d = 0.35 > eps -> hesitation red (4) / brown (5)
    # mu_red = 0.65, mu_brown = 0.35: m({red, brown}) = 1 - 0.3 = 0.7, m({red}) = 0.3
    d = masses.from_fuzzy_output(4.35, 0.2).to_dict()
    assert d[frozenset({"red", "brown"})] == pytest.approx(0.7)
    assert d[frozenset({"red"})] == pytest.approx(0.3)
    assert sum(d.values()) == pytest.approx(1.0)


def test_cyan_blue_seam_pair():
    # y = 9.45 lies between cyan (9) and blue (1 ≡ 10) on the circle
    d = masses.from_fuzzy_output(9.45, 0.1).to_dict()
    assert d[frozenset({"cyan", "blue"})] == pytest.approx(0.9)
    assert d[frozenset({"cyan"})] == pytest.approx(0.1)


def test_nan_is_vacuous_and_batch_shape_kept():
    y = np.array([[np.nan, 3.0], [7.2, 8.6]])
    m = masses.from_fuzzy_output(y, 0.25)
    assert m.batch_shape == (2, 2)
    assert m[0, 0].to_dict() == {frozenset(colours.COLOURS): 1.0}
    np.testing.assert_allclose(m.mass.sum(-1), 1.0)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(0.5, 9.49999), min_size=1, max_size=30),
    st.floats(0.0, 0.5),
)
def test_properties(ys, eps):
    m = masses.from_fuzzy_output(np.array(ys), eps)
    np.testing.assert_allclose(m.mass.sum(-1), 1.0, atol=1e-12)
    assert (m.mass >= 0).all()
    _pairs_are_neighbours(m)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.5, 9.49999), min_size=1, max_size=30))
def test_eps_half_gives_only_singletons_and_omega(ys):
    m = masses.from_fuzzy_output(np.array(ys), 0.5)
    sizes = np.array([bin(int(f)).count("1") for f in m.focal[m.mass > 0]])
    assert set(sizes.tolist()) <= {1, 9}


def test_eps_zero_gives_pairs_off_the_constants():
    m = masses.from_fuzzy_output(np.array([1.3, 5.5, 8.9]), 0.0)
    assert all(bin(int(f)).count("1") == 2 for f in m.focal[..., 0])


@pytest.mark.parametrize(
    ("y", "eps", "message"),
    [(4.0, 0.6, r"eps: expected a number in \[0, 0.5\]"), (np.inf, 0.2, "infinite")],
)
def test_fuzzy_bad_input(y, eps, message):
    with pytest.raises(ValueError, match=message):
        masses.from_fuzzy_output(y, eps)


def test_wrong_frame_is_refused():
    with pytest.raises(ValueError, match="nine colour labels"):
        masses.from_fuzzy_output(4.0, 0.2, Frame(["red", "blue"]))


# -- votes (chapter 4) ----------------------------------------------------------------------
OBJECTS = Frame(["duck", "teddy", "cube"])


def test_votes_worked_example():
    # 5 points: (duck, duck) -> {duck}; (duck, teddy) -> {duck, teddy} twice;
    # (cube, -1) -> Ω; (teddy, teddy) -> {teddy}; masses = counts / 5
    votes = np.array([[0, 0], [0, 1], [1, 0], [2, -1], [1, 1]])
    d = masses.from_votes(votes, OBJECTS).to_dict()
    assert d == pytest.approx(
        {
            frozenset({"duck"}): 0.2,
            frozenset({"duck", "teddy"}): 0.4,
            frozenset({"duck", "teddy", "cube"}): 0.2,
            frozenset({"teddy"}): 0.2,
        }
    )


def test_votes_batch_and_empty():
    votes = np.array([[[0, 0], [0, 0]], [[2, 2], [1, 2]]])
    m = masses.from_votes(votes, OBJECTS)
    assert m.batch_shape == (2,)
    assert m[0].to_dict() == {frozenset({"duck"}): 1.0}
    empty = masses.from_votes(np.zeros((0, 2), dtype=int), OBJECTS)
    assert empty.to_dict() == {frozenset(OBJECTS.labels): 1.0}


def test_votes_prior_weight_is_josang_elouedi_evidence_mapping_and_a_discount():
    # Jøsang & Elouedi (2007): evidence r over N points, prior weight W -> m = r / (W + N),
    # m(Ω) = W / (W + N); the same as Shafer discounting with reliability N / (N + W)
    votes = np.array([[0, 0], [0, 1], [1, 0], [2, -1], [1, 1]])
    for w in (0.5, 2.0, 7.0):
        d = masses.from_votes(votes, OBJECTS, prior_weight=w).to_dict()
        total = 5 + w
        assert d == pytest.approx(
            {
                frozenset({"duck"}): 1 / total,
                frozenset({"duck", "teddy"}): 2 / total,
                frozenset(OBJECTS.labels): (1 + w) / total,
                frozenset({"teddy"}): 1 / total,
            }
        )
        plain = masses.from_votes(votes, OBJECTS)
        ref = discount(plain, 5 / total).to_dict()
        assert d.keys() == ref.keys()
        assert [d[k] for k in ref] == pytest.approx(list(ref.values()), abs=1e-15)
    assert masses.from_votes(votes, OBJECTS, prior_weight=0.0).to_dict() == pytest.approx(
        masses.from_votes(votes, OBJECTS).to_dict()
    )


def test_few_votes_give_near_ignorance_and_none_the_vacuous_mass():
    # a textureless object: one feature point is not a certain answer when W > 0
    one = masses.from_votes(np.array([[2, 2]]), OBJECTS, prior_weight=2)
    assert one.to_dict() == pytest.approx(
        {frozenset({"cube"}): 1 / 3, frozenset(OBJECTS.labels): 2 / 3}
    )
    assert masses.from_votes(np.array([[2, 2]]), OBJECTS).to_dict() == {frozenset({"cube"}): 1.0}
    # the uncertainty W / (N + W) falls towards 0 as the points pile up
    omega = frozenset(OBJECTS.labels)
    u = [
        masses.from_votes(np.full((n, 2), 1), OBJECTS, 2.0).to_dict()[omega]
        for n in (1, 3, 10, 100)
    ]
    np.testing.assert_allclose(u, [2 / 3, 2 / 5, 2 / 12, 2 / 102])
    # no point at all: the vacuous mass for any W, in a batch too, never NaN
    for w in (0.0, 2.0):
        empty = masses.from_votes(np.zeros((3, 0, 2), dtype=int), OBJECTS, prior_weight=w)
        assert empty.batch_shape == (3,)
        for i in range(3):
            assert empty[i].to_dict() == {frozenset(OBJECTS.labels): 1.0}
        betp = empty.pignistic()
        assert np.isfinite(betp).all()
        np.testing.assert_allclose(betp, 1 / 3)
    batch = masses.from_votes(np.array([[[0, 0], [0, 0]], [[2, 2], [-1, -1]]]), OBJECTS, 2.0)
    assert batch[0].to_dict() == pytest.approx(
        {frozenset({"duck"}): 0.5, frozenset(OBJECTS.labels): 0.5}
    )
    assert batch[1].to_dict() == pytest.approx(
        {frozenset({"cube"}): 0.25, frozenset(OBJECTS.labels): 0.75}
    )


@pytest.mark.parametrize(
    ("weight", "error", "message"),
    [
        (-1.0, ValueError, "prior_weight: expected a finite number ≥ 0"),
        (float("nan"), ValueError, "prior_weight: expected a finite number ≥ 0"),
        (float("inf"), ValueError, "prior_weight: expected a finite number ≥ 0"),
        ("2", TypeError, "prior_weight: expected a number"),
        (True, TypeError, "prior_weight: expected a number"),
    ],
)
def test_votes_bad_prior_weight(weight, error, message):
    with pytest.raises(error, match=message):
        masses.from_votes(np.array([[0, 0]]), OBJECTS, prior_weight=weight)


def test_votes_fuse_with_dempster():
    # sensor 1: {duck} 0.5, {duck, teddy} 0.5; sensor 2: {teddy} 0.5, Ω 0.5
    # conjunctive: {duck} .25 + .25(duck∩teddy=∅ -> conflict .25), {duck,teddy}∩{teddy}={teddy} .25,
    # {duck,teddy} .25; conflict .25 -> Dempster divides by .75
    s1 = masses.from_votes(np.array([[0, 0], [0, 1]]), OBJECTS)
    s2 = masses.from_votes(np.array([[1, 1], [2, -1]]), OBJECTS)
    d = combine([s1, s2], rule="dempster").to_dict()
    assert d[frozenset({"duck"})] == pytest.approx(0.25 / 0.75)
    assert d[frozenset({"teddy"})] == pytest.approx(0.25 / 0.75)
    assert d[frozenset({"duck", "teddy"})] == pytest.approx(0.25 / 0.75)


@pytest.mark.parametrize(
    ("votes", "error", "message"),
    [
        (np.array([0, 1]), ValueError, r"shape \(\.\.\., N, 2\)"),
        (np.array([[0, 3]]), ValueError, r"in \[-1, 2\]"),
        (np.array([[0.0, 1.0]]), TypeError, "integer class indices"),
    ],
)
def test_votes_bad_input(votes, error, message):
    with pytest.raises(error, match=message):
        masses.from_votes(votes, OBJECTS)
