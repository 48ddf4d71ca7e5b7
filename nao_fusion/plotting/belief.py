"""Bar charts of mass functions, for the belief-function notebooks.

Presentation only: every number comes from :mod:`nao_fusion.core.belief` (masses, bel, pl,
BetP); the tables beside them are :mod:`nao_fusion.evaluation.tables`.
"""

from __future__ import annotations

from collections.abc import Mapping

import matplotlib.pyplot as plt
import numpy as np

from nao_fusion.core.belief import MassFunction
from nao_fusion.evaluation.tables import mass_table, single_mass

__all__ = ["bar_bel_pl_betp", "bar_rule_masses"]


def bar_bel_pl_betp(m: MassFunction, ax: plt.Axes | None = None, title: str | None = None):
    """Grouped bars of bel({x}) ≤ BetP(x) ≤ pl({x}) for every label x of the frame."""
    m = single_mass(m, "m")
    frame = m.frame
    if ax is None:
        _, ax = plt.subplots(figsize=(7.5, 3.2))
    x = np.arange(frame.n)
    bel = np.array([m.belief(1 << i) for i in range(frame.n)])
    pl = np.array([m.plausibility(1 << i) for i in range(frame.n)])
    betp = m.pignistic(if_empty="nan")
    w = 0.27
    ax.bar(x - w, bel, w, label="bel({x})", color="#4c72b0")
    ax.bar(x, betp, w, label="BetP(x)", color="#dd8452")
    ax.bar(x + w, pl, w, label="pl({x})", color="#55a868")
    ax.set_xticks(x, frame.labels, rotation=30, ha="right")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("value")
    ax.legend(ncol=3, loc="upper right", fontsize=8)
    if title:
        ax.set_title(title)
    return ax


def bar_rule_masses(
    results: Mapping[str, MassFunction],
    ax: plt.Axes | None = None,
    title: str | None = None,
    min_mass: float = 1e-3,
):
    """Grouped bars: mass of each focal set (rows of :func:`mass_table`) per rule.

    Focal sets whose mass is below ``min_mass`` under every rule are left out.
    """
    table = mass_table(results, digits=12)
    table = table[(table >= min_mass).any(axis=1)]
    if ax is None:
        _, ax = plt.subplots(figsize=(8, 3.4))
    n_sets, n_rules = table.shape
    x = np.arange(n_sets)
    width = 0.8 / n_rules
    for j, name in enumerate(table.columns):
        ax.bar(x + (j - (n_rules - 1) / 2) * width, table[name], width, label=name)
    ax.set_xticks(x, table.index, rotation=25, ha="right")
    ax.set_ylabel("mass")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=8, ncol=min(n_rules, 4))
    if title:
        ax.set_title(title)
    return ax
