"""Reference Sugeno evaluation for the fuzzy tests: the definition, one rule at a time.

Nothing here is fast on purpose. :func:`evaluate` applies docs/design.md §4.2–4.3 literally:
every membership through :class:`nao_fusion.core.fuzzy.MembershipFunction`'s own ``__call__``,
the firing strength of every rule as weight × the product of its premise memberships, the
strongest rule's constant as the reference, every constant unwrapped within ±period/2 of it,
the weighted average wrapped into [0.5, 9.5), NaN where no rule fires. It is the oracle of the
blocked evaluation of :meth:`nao_fusion.core.fuzzy.SugenoSystem.evaluate` (which skips the
rules that cannot fire in a block of inputs) and of the 24-bit colour table built from it.
"""

from __future__ import annotations

import numpy as np


def firing(system, x) -> np.ndarray:
    """wᵢ = weightᵢ · Πⱼ μ_{ij}(xⱼ) for every rule, shape (N, R), from the definition."""
    x = np.asarray(x, dtype=np.float64).reshape(-1, system.n_inputs)
    names = system.input_names
    w = np.empty((x.shape[0], len(system.rules)))
    for i, rule in enumerate(system.rules):
        wi = np.full(x.shape[0], float(rule.weight))
        for var, label in rule.premise:
            j = names.index(var)
            wi = wi * system.variables[j].terms[label](x[:, j])
        w[:, i] = wi
    return w


def evaluate(system, x) -> np.ndarray:
    """Sugeno output y of every input row, shape ``x.shape[:-1]``, from the definition."""
    arr = np.asarray(x, dtype=np.float64)
    w = firing(system, arr)
    z = np.array([system.scale[r.colour] for r in system.rules])
    period = system.period
    total = w.sum(axis=1)
    ref = z[np.argmax(w, axis=1)]
    unwrapped = z[None, :] + np.round((ref[:, None] - z[None, :]) / period) * period
    with np.errstate(invalid="ignore", divide="ignore"):
        y = (w * unwrapped).sum(axis=1) / total
    lo = min(system.scale.values()) - 0.5
    y = np.mod(y - lo, period) + lo
    return np.where(total > 0, y, np.nan).reshape(arr.shape[:-1])
