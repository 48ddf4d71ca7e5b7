"""Decisions that differ between rules: the Dempster–Yager identity, interval dominance."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from nao_fusion.core.belief import Frame, MassFunction, combine, conflict, decide, decide_set

SETTINGS = settings(max_examples=40, deadline=None)


@st.composite
def two_or_three_sources(draw):
    """A frame and 2–3 batches of non-empty random masses that are never in total conflict."""
    seed = draw(st.integers(0, 2**32 - 1))
    n_labels = draw(st.integers(2, 6))
    rng = np.random.default_rng(seed)
    frame = Frame([f"c{i}" for i in range(n_labels)])
    out = []
    for _ in range(draw(st.integers(2, 3))):
        n_focal = int(rng.integers(1, 5))
        focal = rng.integers(1, frame.omega + 1, size=(6, n_focal)).astype(np.uint32)
        focal[:, 0] = frame.omega  # keeps 1 − k > 0: Dempster is defined
        mass = rng.dirichlet(np.ones(n_focal), size=6)
        out.append(MassFunction(frame, focal, mass))
    return frame, out


@SETTINGS
@given(two_or_three_sources())
def test_yager_betp_is_an_affine_image_of_dempster_betp(src):
    """BetP_Yager = (1 − k)·BetP_Dempster + k/|Ω|: both rules share m∩ on non-empty sets.

    Yager moves the conflict k to Ω, Dempster divides by 1 − k, so for every label x
    BetP_Y(x) = Σ_{A∋x, A≠∅} m∩(A)/|A| + k/|Ω| = (1 − k)·BetP_D(x) + k/|Ω|: an increasing
    function of the same numbers. Hence the max-BetP decisions agree, always.
    """
    frame, masses = src
    k = np.asarray(conflict(masses))[..., None]
    betp_d = combine(masses, rule="dempster").pignistic()
    betp_y = combine(masses, rule="yager").pignistic()
    np.testing.assert_allclose(betp_y, (1 - k) * betp_d + k / frame.n, atol=1e-12)
    d = decide(combine(masses, rule="dempster"), ties="reject")
    y = decide(combine(masses, rule="yager"), ties="reject")
    np.testing.assert_array_equal(d, y)


def _brute_force_interval_dominance(frame: Frame, m: MassFunction) -> int:
    masses = dict(zip(m.focal.tolist(), m.mass.tolist(), strict=True))
    bel = [sum(v for a, v in masses.items() if a == 1 << i) for i in range(frame.n)]
    pl = [sum(v for a, v in masses.items() if a & (1 << i)) for i in range(frame.n)]
    kept = 0
    for x in range(frame.n):
        dominated = any(bel[y] > pl[x] + 1e-12 for y in range(frame.n) if y != x)
        kept |= 0 if dominated else 1 << x
    return kept


@SETTINGS
@given(two_or_three_sources())
def test_decide_set_matches_brute_force_and_contains_max_betp(src):
    frame, masses = src
    m = combine(masses, rule="dempster")
    got = np.asarray(decide_set(m))
    for b in range(m.batch_shape[0]):
        assert got[b] == _brute_force_interval_dominance(frame, m[b])
    best = np.asarray(decide(m))
    assert np.all((got >> best.astype(np.uint32)) & 1)  # max BetP is never dominated


def test_decide_set_yager_is_never_smaller_than_dempster():
    """Yager's conflict on Ω lowers bel and raises pl: fewer dominances, larger sets."""
    f = Frame(["red", "pink", "blue"])
    m1 = f.mass({("red",): 0.8, f.labels: 0.2})
    m2 = f.mass({("pink",): 0.7, f.labels: 0.3})
    d = int(decide_set(combine([m1, m2], rule="dempster")))
    y = int(decide_set(combine([m1, m2], rule="yager")))
    # k = 0.56. Dempster: bel(red) = 0.24/0.44 = 0.545 > pl(pink) = (0.14 + 0.06)/0.44 = 0.455.
    assert f.to_labels(d) == ("red",)
    # Yager: bel(red) = 0.24 < pl(pink) = 0.14 + 0.62 and pl(blue) = 0.62: nothing dominated.
    assert y == f.omega


def test_decide_set_edge_cases():
    f = Frame(["a", "b"])
    assert int(decide_set(f.vacuous())) == f.omega
    empty = MassFunction(f, np.array([0], np.uint32), np.array([1.0]))
    assert int(decide_set(empty)) == 0


@SETTINGS
@given(two_or_three_sources())
def test_max_belief_and_max_plausibility_also_agree_for_dempster_and_yager(src):
    """On singletons bel_Y = (1 − k)·bel_D and pl_Y = (1 − k)·pl_D + k: same orderings again.

    So comparing Dempster's and Yager's rules by max-bel or max-pl decisions shows nothing
    either; they differ only through thresholds (rejection τ, interval dominance, calibration).
    """
    _, masses = src
    k = np.asarray(conflict(masses))
    d = combine(masses, rule="dempster")
    y = combine(masses, rule="yager")
    for criterion in ("belief", "plausibility"):
        np.testing.assert_array_equal(
            decide(d, criterion, ties="reject"), decide(y, criterion, ties="reject")
        )
    singleton = 1 << np.arange(d.frame.n)
    for b in range(d.batch_shape[0]):
        bel_d = np.array([float(d[b].belief(int(s))) for s in singleton])
        bel_y = np.array([float(y[b].belief(int(s))) for s in singleton])
        pl_d = np.array([float(d[b].plausibility(int(s))) for s in singleton])
        pl_y = np.array([float(y[b].plausibility(int(s))) for s in singleton])
        np.testing.assert_allclose(bel_y, (1 - k[b]) * bel_d, atol=1e-12)
        np.testing.assert_allclose(pl_y, (1 - k[b]) * pl_d + k[b], atol=1e-12)
