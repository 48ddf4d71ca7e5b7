"""Properties of the ε decision that hold by construction (so they are tests, not findings).

At ε the decision is {k} when d(y, c_k) ≤ ε, else the pair {k, k'} around y; a larger ε can
only turn that pair into the singleton {k} ⊂ {k, k'}. So, trial by trial, coverage can only
rise and gross detection only fall as ε grows: "a larger ε gives more certain and less
reliable decisions" is a property of the rule, not a finding about cameras.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from nao_fusion.core import belief, colours, masses, threshold

finite_y = st.floats(0.5, 9.4999, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.one_of(finite_y, st.just(float("nan"))), min_size=1, max_size=30),
    st.floats(0, 0.5),
    st.floats(0, 0.5),
    st.integers(0, 2**32 - 1),
)
def test_coverage_rises_and_gross_falls_with_eps_trial_by_trial(y, e1, e2, seed):
    small, large = sorted((e1, e2))
    y = np.array(y)
    truth = np.random.default_rng(seed).integers(0, 9, y.size)
    lo = threshold.outcomes(y, truth, small)
    hi = threshold.outcomes(y, truth, large)
    assert (hi.coverage >= lo.coverage).all()
    assert (hi.gross <= lo.gross).all()
    # and the decision at the larger ε is inside the decision at the smaller one
    lower_s, upper_s, _ = threshold.decide(y, small)
    lower_l, upper_l, _ = threshold.decide(y, large)
    inside = (
        np.isin(lower_l, [lower_s, upper_s])
        if y.size == 1
        else ((lower_l == lower_s) | (lower_l == upper_s))
        & ((upper_l == lower_s) | (upper_l == upper_s))
    )
    assert inside.all()


@settings(max_examples=200, deadline=None)
@given(finite_y, st.floats(0, 0.4999))
def test_single_camera_max_betp_decision_is_the_nearest_colour_whatever_eps(y, eps):
    """A camera alone decides the colour constant nearest its y for every ε < 0.5.

    So tuning ε cannot change a single camera's max-BetP rate: a comparison "fusion vs one
    camera, each at its own ε" only tunes the fusion's ε (``colour_claims.claims_at_selected_eps``).
    """
    d = colours.circular_scale_distance(np.full(9, y), np.arange(1, 10, dtype=float))
    nearest = np.sort(d)
    if nearest[1] - nearest[0] < 1e-6:  # a midpoint between two constants: a tie
        return
    m = masses.from_fuzzy_output(np.array([y]), eps, masses.colour_frame())
    assert int(belief.decide(m, "pignistic", ties="reject")[0]) == int(np.argmin(d))
