"""Oracles: random masses combined by nao_fusion.core.belief, by pyds and by evtools-dst.

pyds (py-dempster-shafer 0.7) implements the conjunctive (normalised or not) and
disjunctive rules, bel/pl/q and the pignistic transform; evtools-dst implements CRC,
Dempster, DRC, Shafer discounting, the dense FMT conversions and BetP. The rules neither
has (Yager, Dubois–Prade, Florea, PCR6, mean) are checked against the brute-force
reference in ``tests/_belief_reference.py`` (test_belief_rules.py).
"""

from __future__ import annotations

import _belief_reference as ref
import numpy as np
import pytest

from nao_fusion.core.belief import Frame, combine, discount

pyds = pytest.importorskip("pyds")
evtools_comb = pytest.importorskip("evtools.combinations")
from evtools.conversions import mtobel, mtopl, mtoq  # noqa: E402
from evtools.corrections import discount as ev_discount  # noqa: E402
from evtools.dsvector import DSVector  # noqa: E402


def _random_sources(seed, n_sources, n_labels, n_focal, batch=3, allow_empty=False):
    return ref.random_sources(seed, n_sources, n_labels, n_focal, batch, allow_empty)


def _pyds(d: dict) -> pyds.MassFunction:
    # keys are frozensets of whole labels: pyds never sees a bare string to split
    return pyds.MassFunction({k: v for k, v in d.items()})


def _from_pyds(m) -> dict:
    return {frozenset(k): v for k, v in m.items() if v != 0.0}


@pytest.mark.parametrize("n_sources", [2, 3])
def test_oracle_pyds_combinations(n_sources):
    _frame, dicts, masses = _random_sources(51 + n_sources, n_sources, 5, 4, batch=8)
    dem = combine(masses, rule="dempster", on_total_conflict="vacuous")
    conj = combine(masses, rule="conjunctive")
    disj = combine(masses, rule="disjunctive")
    for i in range(8):
        first, *rest = [_pyds(d[i]) for d in dicts]
        assert ref.close(
            conj[i].to_dict(), _from_pyds(first.combine_conjunctive(rest, normalization=False))
        )
        assert ref.close(disj[i].to_dict(), _from_pyds(first.combine_disjunctive(rest)))
        expected = first.combine_conjunctive(rest)
        if expected:  # pyds returns an empty mass function at total conflict
            assert ref.close(dem[i].to_dict(), _from_pyds(expected))


def test_oracle_pyds_transforms():
    frame, dicts, masses = _random_sources(61, 1, 5, 6, batch=6)
    m = masses[0]
    for i in range(6):
        p = _pyds(dicts[0][i])
        betp = p.pignistic()
        np.testing.assert_allclose(
            m[i].pignistic(), [betp[frozenset({x})] for x in frame], atol=1e-12
        )
        for a in [frozenset(frame[:2]), frozenset(frame[1:4]), frozenset({frame[4]})]:
            assert m[i].belief(a) == pytest.approx(p.bel(a))
            assert m[i].plausibility(a) == pytest.approx(p.pl(a))
            assert m[i].commonality(a) == pytest.approx(p.q(a))


def _ev(frame, d: dict) -> DSVector:
    return DSVector.from_sparse(list(frame), d)


def _from_ev(v: DSVector) -> dict:
    return {k: val for k, val in v.sparse.items() if abs(val) > 0.0}


def test_oracle_evtools_combinations_and_discount():
    frame, dicts, masses = _random_sources(71, 2, 5, 4, batch=8)
    dem = combine(masses, rule="dempster", on_total_conflict="vacuous")
    conj = combine(masses, rule="conjunctive")
    disj = combine(masses, rule="disjunctive")
    disc = discount(masses[0], 0.7)
    for i in range(8):
        a, b = _ev(frame, dicts[0][i]), _ev(frame, dicts[1][i])
        assert ref.close(conj[i].to_dict(), _from_ev(evtools_comb.crc(a, b)))
        assert ref.close(disj[i].to_dict(), _from_ev(evtools_comb.drc(a, b)))
        if conj[i].empty_mass() < 1 - 1e-9:
            assert ref.close(dem[i].to_dict(), _from_ev(evtools_comb.dempster(a, b)))
        assert ref.close(disc[i].to_dict(), _from_ev(ev_discount(a, 0.7)))


def test_oracle_evtools_dense_transforms():
    frame, dicts, masses = _random_sources(81, 1, 5, 6, batch=4, allow_empty=True)
    m = masses[0]
    dense = m.to_dense()
    for i in range(4):
        np.testing.assert_allclose(m[i].to_dense("belief"), mtobel(dense[i]), atol=1e-12)
        np.testing.assert_allclose(m[i].to_dense("plausibility"), mtopl(dense[i]), atol=1e-12)
        np.testing.assert_allclose(m[i].to_dense("commonality"), mtoq(dense[i]), atol=1e-12)
        np.testing.assert_allclose(m[i].pignistic(), _ev(frame, dicts[0][i]).to_betp(), atol=1e-12)


def test_pyds_string_trap_and_ours():
    # pyds turns the string "red" into the set of its letters; our Frame never does
    trap = pyds.MassFunction({"red": 1.0})
    assert set(trap.keys()) == {frozenset({"r", "e", "d"})}
    ours = Frame(["red", "r", "e", "d"]).mass({"red": 1.0})
    assert ours.to_dict() == {frozenset({"red"}): 1.0}
