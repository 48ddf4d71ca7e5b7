"""Tables and bar charts of mass functions, for the belief-function notebooks.

Presentation only: every number comes from :mod:`nao_fusion.core.belief` (masses, bel, pl,
BetP, decisions); these helpers lay them out as pandas tables and matplotlib bars.
"""

from __future__ import annotations

from collections.abc import Mapping

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from nao_fusion.core.belief import MassFunction, decide

__all__ = [
    "bar_bel_pl_betp",
    "bar_rule_masses",
    "decision_table",
    "focal_set_name",
    "mass_table",
]


def focal_set_name(frame, mask: int) -> str:
    """``"∅"``, ``"Ω"`` or ``"{pink, red}"`` (labels in frame order) for a bitmask."""
    if mask == 0:
        return "∅"
    if mask == frame.omega:
        return "Ω"
    return "{" + ", ".join(frame.to_labels(mask)) + "}"


def _single(m: MassFunction, what: str) -> MassFunction:
    if not isinstance(m, MassFunction):
        raise TypeError(f"{what}: expected a MassFunction, got {type(m).__name__}")
    if m.batch_shape != ():
        raise ValueError(f"{what}: expected batch shape (), got {m.batch_shape}")
    return m.simplify()


def _check_results(results: Mapping[str, MassFunction]) -> dict[str, MassFunction]:
    if not isinstance(results, Mapping) or not results:
        raise ValueError("results: expected a non-empty dict {name: MassFunction}")
    out = {name: _single(m, f"results[{name!r}]") for name, m in results.items()}
    frames = {m.frame for m in out.values()}
    if len(frames) != 1:
        raise ValueError("results: all mass functions must share one frame")
    return out


def mass_table(results: Mapping[str, MassFunction], digits: int = 4) -> pd.DataFrame:
    """Masses of several mass functions side by side.

    Parameters
    ----------
    results : dict {name: MassFunction of batch shape ()}
        e.g. ``{"camera 1": m1, "Dempster": combine([m1, m2]), ...}``.
    digits : int
        Rounding of the table.

    Returns
    -------
    DataFrame
        One row per focal set appearing in any of them (ordered by cardinality, then
        bitmask; Ω last), one column per name; 0 where a set is not focal.
    """
    res = _check_results(results)
    frame = next(iter(res.values())).frame
    masks = sorted(
        {int(k) for m in res.values() for k, v in zip(m.focal, m.mass, strict=True) if v != 0},
        key=lambda k: (k == frame.omega, bin(k).count("1"), k),
    )
    data = {name: [float(m.mass_of(k)) for k in masks] for name, m in res.items()}
    table = pd.DataFrame(data, index=[focal_set_name(frame, k) for k in masks])
    table.index.name = "focal set"
    return table.round(digits)


def decision_table(
    results: Mapping[str, MassFunction], criterion: str = "pignistic", digits: int = 4
) -> pd.DataFrame:
    """For each mass function: decided label, its bel / BetP / pl, and m(∅), m(Ω).

    The decision is :func:`nao_fusion.core.belief.decide` with ``criterion`` (the thesis decides
    by maximum pignistic probability, §3.3.1).
    """
    res = _check_results(results)
    rows = []
    for name, m in res.items():
        k = int(decide(m, criterion=criterion))
        label = m.frame.labels[k] if k >= 0 else "(none)"
        p = m.pignistic(if_empty="nan")
        rows.append(
            {
                "rule": name,
                "decision": label,
                "bel": float(m.belief(1 << k)) if k >= 0 else np.nan,
                "BetP": float(p[k]) if k >= 0 else np.nan,
                "pl": float(m.plausibility(1 << k)) if k >= 0 else np.nan,
                "m(∅)": float(m.empty_mass()),
                "m(Ω)": float(m.mass_of(m.frame.omega)),
            }
        )
    return pd.DataFrame(rows).round(digits)


def bar_bel_pl_betp(m: MassFunction, ax: plt.Axes | None = None, title: str | None = None):
    """Grouped bars of bel({x}) ≤ BetP(x) ≤ pl({x}) for every label x of the frame."""
    m = _single(m, "m")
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
