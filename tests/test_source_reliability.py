"""Discount factors learned by the contour loss (nao_fusion.core.source_reliability).

Checked against evtools-dst's ``learning.fit_cd`` (the closed form of Pichon et al.), against
SciPy's bounded least squares (an independent optimiser) and against the loss itself: no
reliability vector in [0, 1] does better than the learned one.
"""

from __future__ import annotations

import _belief_reference as ref
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import lsq_linear

from nao_fusion.core import masses
from nao_fusion.core.belief import Frame, contextual_discount, discount
from nao_fusion.core.source_reliability import (
    contour,
    contour_loss,
    discounted_contour,
    fit_contextual_discount,
    fit_discount,
)

SETTINGS = settings(max_examples=25, deadline=None)


def _camera(seed: int, n: int = 120):
    """Masses of a noisy simulated camera on the colour frame, and the true colours."""
    rng = np.random.default_rng(seed)
    truth = rng.integers(0, 9, size=n)
    y = truth + 1 + rng.normal(0, 0.6, size=n)  # scale constants 1 … 9, noisy
    y = np.where(rng.random(n) < 0.1, np.nan, np.mod(y - 0.5, 9) + 0.5)
    m = masses.from_fuzzy_output(y, 0.25)
    return m, truth


def test_contour_is_the_singleton_plausibility():
    m, _ = _camera(1, 30)
    pl = contour(m)
    for k, bit in enumerate(m.frame.singletons().tolist()):
        np.testing.assert_allclose(pl[:, k], m.plausibility(bit), atol=1e-15)


@SETTINGS
@given(st.integers(0, 2**32 - 1))
def test_discounted_contour_is_the_contour_of_the_discounted_mass(seed):
    m, _ = _camera(seed, 20)
    beta = np.random.default_rng(seed).uniform(0, 1, size=9)
    np.testing.assert_allclose(
        contour(contextual_discount(m, beta)), discounted_contour(contour(m), beta), atol=1e-12
    )
    np.testing.assert_allclose(
        contour(discount(m, 0.3)), discounted_contour(contour(m), 0.3), atol=1e-12
    )


@pytest.mark.parametrize("seed", [2, 3, 4])
def test_contextual_fit_matches_evtools_fit_cd(seed):
    learning = pytest.importorskip("evtools.learning")
    from evtools.dsvector import DSVector

    m, truth = _camera(seed)
    labels = list(m.frame.labels)
    predictions = [DSVector.from_sparse(labels, m[i].to_dict()) for i in range(m.size)]
    theirs = learning.fit_cd(predictions, [labels[t] for t in truth])
    ours = fit_contextual_discount(contour(m), truth)
    np.testing.assert_allclose(ours, [theirs[frozenset({x})] for x in labels], atol=1e-12)


@pytest.mark.parametrize("seed", [5, 6])
def test_contextual_fit_matches_bounded_least_squares(seed):
    m, truth = _camera(seed)
    pl = contour(m)
    delta = np.eye(9)[truth]
    ours = fit_contextual_discount(pl, truth)
    for k in range(9):
        # E_pl in β_k: Σ_i ((1 − δ_ik) − β_k (1 − pl_ik))², a bounded linear least squares
        rest = 1 - pl[:, k]
        if not rest.any():
            assert ours[k] == 1.0  # no information: no discount
            continue
        fit = lsq_linear(rest[:, None], 1 - delta[:, k], bounds=(0, 1))
        assert ours[k] == pytest.approx(fit.x[0], abs=1e-8)


@SETTINGS
@given(st.integers(0, 2**32 - 1))
def test_learned_reliabilities_minimise_the_loss(seed):
    m, truth = _camera(seed, 60)
    pl = contour(m)
    beta = fit_contextual_discount(pl, truth)
    best = contour_loss(discounted_contour(pl, beta), truth).sum()
    rng = np.random.default_rng(seed)
    for _ in range(20):
        other = np.clip(beta + rng.normal(0, 0.2, size=9), 0, 1)
        assert contour_loss(discounted_contour(pl, other), truth).sum() >= best - 1e-9
    r = fit_discount(pl, truth)
    grid = np.linspace(0, 1, 401)
    losses = [contour_loss(discounted_contour(pl, g), truth).sum() for g in grid]
    assert contour_loss(discounted_contour(pl, r), truth).sum() <= min(losses) + 1e-9
    # one β per colour can only fit the calibration trials better than one r for all
    assert best <= contour_loss(discounted_contour(pl, r), truth).sum() + 1e-9


def test_fits_on_a_worked_example():
    # two labels; the source says a, a, b; the truth is a, b, b: wrong once, ruling b out
    pl = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    np.testing.assert_allclose(fit_contextual_discount(pl, [0, 1, 1]), [1.0, 0.5])
    assert fit_discount(pl, [0, 1, 1]) == pytest.approx(2 / 3)
    # a source that never rules anything out carries no information: no discount
    assert fit_discount(np.ones((3, 2)), [0, 1, 1]) == 1.0
    np.testing.assert_array_equal(fit_contextual_discount(np.ones((3, 2)), [0, 1, 1]), [1, 1])


def test_contour_loss_definition():
    frame = ("a", "b", "c")
    f = Frame(frame)
    d = {frozenset("a"): 0.5, frozenset(("a", "b")): 0.3, frozenset(frame): 0.2}
    pl = contour(f.stack([d]))
    expected = sum(
        (ref.plausibility(d, frozenset({x})) - (x == "b")) ** 2 for x in frame
    )  # truth b
    assert contour_loss(pl, [1])[0] == pytest.approx(expected)


@pytest.mark.parametrize(
    ("pl", "truth", "message"),
    [
        (np.ones(3), [0], "shape"),
        (np.ones((2, 3)), [0], "2 integer label indices"),
        (np.ones((2, 3)), [0.0, 1.0], "integer"),
        (np.ones((2, 3)), [0, 3], r"\[0, 2\]"),
        (np.full((2, 3), 1.5), [0, 1], r"\[0, 1\]"),
    ],
)
def test_bad_input(pl, truth, message):
    with pytest.raises(ValueError, match=message):
        fit_contextual_discount(pl, truth)
    with pytest.raises(TypeError, match="MassFunction"):
        contour(np.ones(3))
