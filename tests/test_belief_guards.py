"""Size guards of the rules that enumerate every product (docs/design.md §4.25).

Dubois–Prade and PCR6 with many sources used to exhaust memory or hang; they now estimate
the products first and refuse with CombinationSizeError, and combinations within the guard
finish. The associative rules and the conflict fold the sources one by one, so many sources
stay cheap.
"""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from nao_fusion.core import belief, masses


def _colour_sources(n: int, seed: int, *, reliability: float | None = 0.8, rows: int = 3):
    """``n`` cameras' masses for ``rows`` trials: 2 focal slots each, 3 once discounted."""
    rng = np.random.default_rng(seed)
    out = [masses.from_fuzzy_output(rng.uniform(0.6, 9.4, rows), 0.3) for _ in range(n)]
    return out if reliability is None else [belief.discount(m, reliability) for m in out]


@pytest.mark.parametrize(("rule", "n"), [("pcr6", 16), ("dubois_prade", 18)])
def test_enumerating_rules_refuse_before_allocating(rule, n):
    sources = _colour_sources(n, 0)
    tracemalloc.start()
    try:
        with pytest.raises(belief.CombinationSizeError) as err:
            belief.combine(sources, rule=rule)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    message = str(err.value)
    assert isinstance(err.value, ValueError)
    assert f"{rule}: {n} sources" in message and str(belief.MAX_TERMS_PER_ROW) in message
    assert "fewer sources" in message and "associative rule" in message
    assert peak < 1 << 20  # refused from the estimate: no product array was allocated


def test_a_huge_count_is_still_reported():
    sources = _colour_sources(700, 1, rows=1)  # 3**700 products: beyond any float
    with pytest.raises(belief.CombinationSizeError, match=r"about 10\^\d+ products"):
        belief.combine(sources, rule="dubois_prade")


def test_combinations_at_the_guard_finish_and_sum_to_one():
    # 22 undiscounted cameras, 2 focal slots each: 2**22 products, exactly the limit
    sources = _colour_sources(22, 2, reliability=None, rows=1)
    out = belief.combine(sources, rule="dubois_prade")
    assert np.isclose(out.mass.sum(), 1.0) and np.isfinite(out.mass).all()
    out = belief.combine(_colour_sources(10, 3, rows=2), rule="pcr6")  # 3**10 · 11 terms
    assert np.allclose(out.mass.sum(axis=-1), 1.0)


def test_simplify_drops_padding_that_would_trip_the_guard():
    # 10 sources padded with 2 empty slots: ≥ 4**10 · 11 products, ≤ 3**10 · 11 after simplify
    rng = np.random.default_rng(4)
    frame = masses.colour_frame()
    sources = []
    for _ in range(10):
        m = _colour_sources(1, int(rng.integers(1000)), rows=1)[0]
        focal = np.concatenate([m.focal, np.zeros((1, 2), np.uint32)], axis=1)
        mass = np.concatenate([m.mass, np.zeros((1, 2))], axis=1)
        sources.append(belief.MassFunction(frame, focal, mass))
    with pytest.raises(belief.CombinationSizeError, match="simplify"):
        belief.combine(sources, rule="pcr6")
    plain = belief.combine([s.simplify() for s in sources], rule="pcr6")
    assert np.isclose(plain.mass.sum(), 1.0)


def test_associative_rules_and_the_conflict_fold_many_sources():
    sources = _colour_sources(40, 5)
    k = belief.conflict(sources)
    conjunctive = belief.combine(sources, rule="conjunctive")
    np.testing.assert_allclose(k, conjunctive.empty_mass(), atol=1e-12)
    for rule in ("dempster", "yager", "florea", "disjunctive"):
        opts = {"on_total_conflict": "vacuous"} if rule == "dempster" else {}
        out = belief.combine(sources, rule=rule, **opts)
        assert np.allclose(out.mass.sum(axis=-1), 1.0)


@pytest.mark.parametrize("rule", belief.RULES)
def test_combine_of_empty_batches_is_an_empty_batch(rule):
    # A filter that keeps no trial must give an empty result, not a reshape error deep in numpy.
    frame = belief.Frame(("a", "b", "c"))
    empty = belief.MassFunction(frame, np.tile(np.array([1, 2, 7]), (0, 1)), np.zeros((0, 3)))
    out = belief.combine([empty, empty], rule=rule)
    assert out.batch_shape == (0,)
    assert out.frame == frame
    assert belief.decide(out).shape == (0,)
