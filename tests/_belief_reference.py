"""Brute-force reference for the belief-function tests: dicts of frozensets, from the definitions.

Nothing here is fast or clever on purpose: every function enumerates focal sets (or all
subsets of Ω) with itertools and applies the textbook formula, so that it is an independent
oracle for the vectorised bitmask code of ``nao_fusion.core.belief``. A mass function is a
``dict[frozenset[str], float]``; a frame is a tuple of labels.
"""

from __future__ import annotations

import itertools
import math
from collections import defaultdict

import numpy as np

Mass = dict[frozenset, float]


def _clean(m: dict) -> Mass:
    return {k: v for k, v in m.items() if v != 0.0}


def subsets(frame: tuple[str, ...]):
    """Every subset of the frame (2**n frozensets)."""
    for r in range(len(frame) + 1):
        for c in itertools.combinations(frame, r):
            yield frozenset(c)


def _products(masses: list[Mass]):
    """(tuple of focal sets, tuple of masses) for every combination of focal sets."""
    for combo in itertools.product(*(list(m.items()) for m in masses)):
        yield tuple(c[0] for c in combo), tuple(c[1] for c in combo)


def conjunctive(masses: list[Mass]) -> Mass:
    out: dict = defaultdict(float)
    for sets, values in _products(masses):
        out[frozenset.intersection(*sets)] += math.prod(values)
    return _clean(out)


def disjunctive(masses: list[Mass]) -> Mass:
    out: dict = defaultdict(float)
    for sets, values in _products(masses):
        out[frozenset.union(*sets)] += math.prod(values)
    return _clean(out)


def dempster(masses: list[Mass]) -> Mass:
    conj = conjunctive(masses)
    k = conj.pop(frozenset(), 0.0)
    return {a: v / (1.0 - k) for a, v in conj.items()}


def yager(masses: list[Mass], frame: tuple[str, ...]) -> Mass:
    conj = conjunctive(masses)
    k = conj.pop(frozenset(), 0.0)
    omega = frozenset(frame)
    conj[omega] = conj.get(omega, 0.0) + k
    return _clean(conj)


def dubois_prade(masses: list[Mass]) -> Mass:
    out: dict = defaultdict(float)
    for sets, values in _products(masses):
        inter = frozenset.intersection(*sets)
        out[inter if inter else frozenset.union(*sets)] += math.prod(values)
    return _clean(out)


def florea_weights(k: float, family: str = "rational", x: float = 0.9) -> tuple[float, float]:
    """(alpha on the disjunctive part, beta on the conjunctive part)."""
    if family == "rational":
        return k / (1 - k + k * k), (1 - k) / (1 - k + k * k)
    denom = math.log((1 + x) / x)
    beta = math.log((1 + x) / (k + x)) / denom
    alpha = math.log((1 + x) ** k * (k + x) ** (1 - k) / x) / denom
    return alpha, beta


def florea(masses: list[Mass], family: str = "rational", x: float = 0.9) -> Mass:
    conj = conjunctive(masses)
    k = conj.pop(frozenset(), 0.0)
    alpha, beta = florea_weights(k, family, x)
    disj = disjunctive(masses)
    out: dict = defaultdict(float)
    for a, v in conj.items():
        out[a] += beta * v
    for a, v in disj.items():
        out[a] += alpha * v
    return _clean(out)


def pcr6(masses: list[Mass]) -> Mass:
    """PCR6 by enumeration: a conflicting product goes to its focal sets ∝ their masses."""
    out: dict = defaultdict(float)
    for sets, values in _products(masses):
        p = math.prod(values)
        inter = frozenset.intersection(*sets)
        if inter:
            out[inter] += p
        else:
            total = sum(values)
            for s, v in zip(sets, values, strict=True):
                out[s] += p * v / total
    return _clean(out)


def pcr6_two_sources(m1: Mass, m2: Mass) -> Mass:
    """PCR6 = PCR5 for two sources, closed form (Smarandache & Dezert, DSmT vol. 2):

    m(A) = m∩(A) + Σ_{B: A∩B=∅} [ m1(A)² m2(B) / (m1(A)+m2(B)) + m2(A)² m1(B) / (m2(A)+m1(B)) ].
    """
    out: dict = defaultdict(float, conjunctive([m1, m2]))
    out.pop(frozenset(), None)
    focal = set(m1) | set(m2)
    for a in focal:
        for b in focal:
            if a & b:
                continue
            x, y = m1.get(a, 0.0), m2.get(b, 0.0)
            if x + y > 0:
                out[a] += x * x * y / (x + y)
            x, y = m2.get(a, 0.0), m1.get(b, 0.0)
            if x + y > 0:
                out[a] += x * x * y / (x + y)
    return _clean(out)


def mean(masses: list[Mass], weights=None) -> Mass:
    w = [1.0 / len(masses)] * len(masses) if weights is None else list(weights)
    total = sum(w)
    out: dict = defaultdict(float)
    for m, wi in zip(masses, w, strict=True):
        for a, v in m.items():
            out[a] += v * wi / total
    return _clean(out)


def combine(masses: list[Mass], rule: str, frame: tuple[str, ...], **options) -> Mass:
    if rule == "conjunctive":
        return conjunctive(masses)
    if rule == "dempster":
        return dempster(masses)
    if rule == "disjunctive":
        return disjunctive(masses)
    if rule == "yager":
        return yager(masses, frame)
    if rule == "dubois_prade":
        return dubois_prade(masses)
    if rule == "florea":
        return florea(
            masses, options.get("florea_weights", "rational"), options.get("florea_x", 0.9)
        )
    if rule == "pcr6":
        return pcr6(masses)
    if rule == "mean":
        return mean(masses, options.get("weights"))
    raise ValueError(rule)


def belief(m: Mass, a: frozenset) -> float:
    return sum(v for b, v in m.items() if b and b <= a)


def plausibility(m: Mass, a: frozenset) -> float:
    return sum(v for b, v in m.items() if b & a)


def commonality(m: Mass, a: frozenset) -> float:
    return sum(v for b, v in m.items() if b >= a)


def pignistic(m: Mass, frame: tuple[str, ...]) -> list[float]:
    empty = m.get(frozenset(), 0.0)
    return [sum(v / len(b) for b, v in m.items() if x in b) / (1.0 - empty) for x in frame]


def discount(m: Mass, r: float, frame: tuple[str, ...]) -> Mass:
    omega = frozenset(frame)
    out: dict = defaultdict(float)
    for a, v in m.items():
        out[a] += r * v
    out[omega] += 1.0 - r
    return _clean(out)


def conjunctive_weights(m: Mass, frame: tuple[str, ...]) -> dict[frozenset, float]:
    """Denœux's canonical weights by the definition, one explicit sum per subset A ⊊ Ω:
    ln w(A) = −Σ_{B ⊇ A} (−1)^{|B|−|A|} ln q(B), with q(B) = Σ_{C ⊇ B} m(C)."""
    everything = list(subsets(frame))
    log_q = {b: math.log(commonality(m, b)) for b in everything}
    omega = frozenset(frame)
    return {
        a: math.exp(-sum((-1) ** (len(b) - len(a)) * log_q[b] for b in everything if b >= a))
        for a in everything
        if a != omega
    }


def simple(a: frozenset, w: float, frame: tuple[str, ...]) -> Mass:
    """The (generalised) simple mass A^w: m(A) = 1 − w, m(Ω) = w (w > 1 allowed)."""
    omega = frozenset(frame)
    return _clean({a: 1.0 - w, omega: w}) if a != omega else {omega: 1.0}


def cautious(masses: list[Mass], frame: tuple[str, ...], normalized: bool = False) -> Mass:
    """The cautious rule by the definition: the minimum of the sources' weights, then the
    conjunctive combination (enumerated) of the simple masses A^{w(A)} whose weight is not 1."""
    weights = [conjunctive_weights(m, frame) for m in masses]
    simples = [
        simple(a, w, frame)
        for a in weights[0]
        if abs((w := min(ws[a] for ws in weights)) - 1.0) > 1e-15
    ]
    omega = frozenset(frame)
    out = conjunctive(simples) if simples else {omega: 1.0}
    out = {k: v for k, v in out.items() if abs(v) > 1e-13}
    return dempster([out]) if normalized else out


def contextual_discount(m: Mass, beta: list[float], frame: tuple[str, ...]) -> Mass:
    """Mercier et al.'s contextual discounting by the definition: m ∪ m_1 ∪ … ∪ m_n with
    m_k(∅) = β_k and m_k({ω_k}) = 1 − β_k (enumerated disjunctive rule)."""
    parts = [
        _clean({frozenset(): b, frozenset({x}): 1.0 - b}) for x, b in zip(frame, beta, strict=True)
    ]
    return disjunctive([m, *parts])


def close(a: Mass, b: Mass, atol: float = 1e-9) -> bool:
    keys = set(a) | set(b)
    return all(abs(a.get(k, 0.0) - b.get(k, 0.0)) <= atol for k in keys)


def random_mass(
    rng: np.random.Generator,
    frame: tuple[str, ...],
    n_focal: int,
    *,
    allow_empty: bool = False,
    zipf: bool = False,
) -> Mass:
    """A random mass function with up to ``n_focal`` distinct focal sets."""
    n = len(frame)
    lo = 0 if allow_empty else 1
    masks = rng.integers(lo, 1 << n, size=n_focal)
    weights = rng.dirichlet(np.full(n_focal, 0.5 if zipf else 1.0))
    out: dict = defaultdict(float)
    for mask, w in zip(masks.tolist(), weights.tolist(), strict=True):
        out[frozenset(lab for i, lab in enumerate(frame) if mask >> i & 1)] += w
    return _clean(out)


def random_sources(seed, n_sources, n_labels, n_focal, batch=3, allow_empty=False):
    """(frame labels, dicts[source][element], list of MassFunction batches of shape (batch,))."""
    from nao_fusion.core.belief import Frame

    rng = np.random.default_rng(seed)
    frame = tuple(f"l{i}" for i in range(n_labels))
    dicts = [
        [random_mass(rng, frame, n_focal, allow_empty=allow_empty) for _ in range(batch)]
        for _ in range(n_sources)
    ]
    f = Frame(frame)
    return frame, dicts, [f.stack(d) for d in dicts]
