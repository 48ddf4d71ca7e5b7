"""Detection rates of the ε decision, with bootstrap intervals, and the risk–coverage curve.

Thesis §2.5.1 (Figs 2.16–2.19) and §2.5.3 (Tables 2.5–2.6: gross and reliable detection
rates). The per-trial outcomes are :func:`nao_fusion.core.threshold.outcomes`; this module
averages them per colour and group and gives each rate its interval
(:func:`nao_fusion.evaluation.statistics.bootstrap_interval`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from nao_fusion.core import colours, threshold
from nao_fusion.core.scalars import is_whole_number
from nao_fusion.evaluation.statistics import bootstrap_interval, nanmean_columns

__all__ = ["SET_METRICS", "detection_rates", "risk_coverage", "set_outcomes"]


def detection_rates(
    y,
    truth,
    eps: float | Sequence[float],
    *,
    by=None,
    n_boot: int = 1000,
    seed: int | np.random.Generator = 0,
    ci: float = 0.95,
) -> pd.DataFrame:
    """Gross / reliable detection, error, coverage … per colour and overall, with bootstrap CIs.

    Parameters
    ----------
    y : array_like, shape (N,)
        Sugeno outputs (NaN = no colour).
    truth : array_like, shape (N,)
        True colours: indices into :data:`nao_fusion.core.colours.COLOURS` or their names.
    eps : float or sequence of float
        Threshold(s) in [0, 0.5]; one block of rows per value.
    by : array_like, shape (N,), optional
        Extra grouping (e.g. camera, lighting): rates per group × colour and per group overall.
    n_boot : int
        Bootstrap resamples (0 = no CIs). Resampling is within each row's subset of samples.
    seed : int or numpy Generator
    ci : float
        Confidence level of the percentile interval.

    Returns
    -------
    DataFrame (tidy)
        Columns ``eps``, [``group``], ``colour`` (a term or ``"all"``), ``metric`` (one of
        :data:`nao_fusion.core.threshold.METRICS`), ``value``, ``ci_low``, ``ci_high``, ``n`` (samples in the subset;
        for ``selective_risk`` the value is over the certain ones only).
    """
    arr = threshold.check_outputs(y)
    if arr.ndim != 1:
        raise ValueError(f"y: expected a 1-D array of outputs, got shape {arr.shape}")
    t = threshold.check_truth(truth, arr.shape)
    eps_list = [eps] if np.ndim(eps) == 0 else list(eps)
    if not eps_list:
        raise ValueError("eps: expected at least one threshold")
    eps_list = [threshold.check_eps(e) for e in eps_list]
    if not is_whole_number(n_boot) or n_boot < 0:
        raise ValueError(f"n_boot: expected an integer ≥ 0, got {n_boot!r}")
    if not 0 < ci < 1:
        raise ValueError(f"ci: expected a number in (0, 1), got {ci}")
    groups = None
    if by is not None:
        groups = np.asarray(by)
        if groups.shape != arr.shape:
            raise ValueError(f"by: expected shape {arr.shape} (the shape of y), got {groups.shape}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    rows = []
    group_values = [None] if groups is None else list(pd.unique(groups))
    for e in eps_list:
        ind_all = threshold.outcomes(arr, t, e)[list(threshold.METRICS)].to_numpy()
        for g in group_values:
            gmask = np.ones(arr.shape, bool) if g is None else groups == g
            subsets = [("all", gmask)]
            subsets += [(name, gmask & (t == k)) for k, name in enumerate(colours.COLOURS)]
            for name, mask in subsets:
                n = int(mask.sum())
                if n == 0:
                    continue
                ind = ind_all[mask]
                value = nanmean_columns(ind)
                if n_boot:
                    lo, hi = bootstrap_interval(ind, n_boot=int(n_boot), seed=rng, level=ci)
                else:
                    lo = hi = np.full(len(threshold.METRICS), np.nan)
                for m, metric in enumerate(threshold.METRICS):
                    row = {"eps": e}
                    if groups is not None:
                        row["group"] = g
                    row.update(
                        colour=name,
                        metric=metric,
                        value=value[m],
                        ci_low=lo[m],
                        ci_high=hi[m],
                        n=n if metric != "selective_risk" else int(np.sum(~np.isnan(ind[:, m]))),
                    )
                    rows.append(row)
    return pd.DataFrame(rows)


def risk_coverage(y, truth, eps_grid=None) -> pd.DataFrame:
    """The certainty/reliability compromise over ε (thesis Figs 2.17–2.19, Table 2.4).

    Parameters
    ----------
    y, truth : see :func:`detection_rates`
    eps_grid : sequence of float, optional
        Thresholds in [0, 0.5] (default 51 values from 0 to 0.5).

    Returns
    -------
    DataFrame
        One row per ε: ``eps``, ``coverage``, ``selective_risk``, ``reliable``, ``gross``,
        ``error``, ``hesitation``, ``no_colour`` (overall rates, no CIs).
    """
    arr = threshold.check_outputs(y)
    t = threshold.check_truth(truth, arr.shape)
    grid = np.linspace(0.0, 0.5, 51) if eps_grid is None else np.asarray(eps_grid, dtype=float)
    if grid.ndim != 1 or grid.size == 0:
        raise ValueError(f"eps_grid: expected a non-empty 1-D sequence, got shape {grid.shape}")
    rows = []
    for e in grid:
        means = nanmean_columns(
            threshold.outcomes(arr, t, float(e))[list(threshold.METRICS)].to_numpy()
        )
        rows.append(
            {
                "eps": float(e),
                **{m: float(v) for m, v in zip(threshold.METRICS, means, strict=True)},
            }
        )
    cols = ["eps", "coverage", "selective_risk", "reliable", "gross", "error", "hesitation"]
    return pd.DataFrame(rows)[[*cols, "no_colour"]]


#: Per-trial indicators of a set-valued decision, in table order (:func:`set_outcomes`).
SET_METRICS: tuple[str, ...] = (
    "gross",
    "reliable",
    "error",
    "coverage",
    "hesitation",
    "ignorance",
    "no_decision",
    "selective_risk",
)


def set_outcomes(sets, truth, n_labels: int) -> pd.DataFrame:
    """Per-trial outcomes of set-valued decisions, as the ε decision's :func:`outcomes`.

    The set-valued decision of a fused mass (e.g. :func:`nao_fusion.core.belief.decide_set`)
    read as one camera's ε decision is read (docs/glossary.md): *certain* when it is one
    label, *hesitation* between two labels, *ignorance* for three or more, *no decision*
    for the empty set.

    Parameters
    ----------
    sets : array_like of int, shape (n,)
        Bitmasks of the decided labels (bit i = label i).
    truth : array_like of int, shape (n,)
        Index of the true label of each trial, in ``0 … n_labels − 1``.
    n_labels : int
        Size of the frame.

    Returns
    -------
    DataFrame, shape (n, len(SET_METRICS))
        0/1 indicators: ``gross`` (truth ∈ set), ``reliable`` (set = {truth}), ``error``
        (certain and wrong), ``coverage`` (certain), ``hesitation``, ``ignorance``,
        ``no_decision``; ``selective_risk`` is NaN where the decision is not certain.
    """
    s = np.asarray(sets)
    t = np.asarray(truth)
    if s.ndim != 1 or not np.issubdtype(s.dtype, np.integer):
        raise TypeError(f"sets: expected a 1-D integer array of bitmasks, got {s.dtype} {s.shape}")
    if t.shape != s.shape or not np.issubdtype(t.dtype, np.integer):
        raise ValueError(
            f"truth: expected integer indices of shape {s.shape}, got {t.dtype} {t.shape}"
        )
    if not is_whole_number(n_labels) or not 1 <= n_labels <= 20:
        raise ValueError(f"n_labels: expected an integer in 1…20, got {n_labels!r}")
    if t.size and (t.min() < 0 or t.max() >= n_labels):
        raise ValueError(f"truth: indices must lie in 0…{n_labels - 1}")
    s = s.astype(np.uint64)
    if s.size and int(s.max()) >= 1 << n_labels:
        raise ValueError(f"sets: bitmasks must lie below 2**{n_labels}")
    size = np.zeros(s.shape, dtype=np.int64)
    for i in range(n_labels):  # one vectorised pass per label, not per trial
        size += ((s >> np.uint64(i)) & np.uint64(1)).astype(np.int64)
    contains = ((s >> t.astype(np.uint64)) & np.uint64(1)).astype(bool)
    certain = size == 1
    reliable = certain & contains
    wrong = certain & ~contains
    return pd.DataFrame(
        {
            "gross": contains.astype(float),
            "reliable": reliable.astype(float),
            "error": wrong.astype(float),
            "coverage": certain.astype(float),
            "hesitation": (size == 2).astype(float),
            "ignorance": (size >= 3).astype(float),
            "no_decision": (size == 0).astype(float),
            "selective_risk": np.where(certain, wrong, np.nan).astype(float),
        }
    )
