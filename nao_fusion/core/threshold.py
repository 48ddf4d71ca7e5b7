"""The ε decision on the Sugeno output, detection rates and the risk–coverage curve.

Thesis §2.5.1 ("The Influence of the Detection Threshold", Figs 2.16–2.19) and §2.5.3 /
Tables 2.5–2.6 (gross and reliable detection rates). What the thesis says: ε is a threshold
on the fuzzy output trading *certainty* against *reliability*; an output between two
constants leaves the robot hesitating (thesis_facts.md §2.7). The exact rule, the rate
definitions and the ε values are not available; ours (DESIGN.md §4.4–4.5):

* d = circular distance (period 9) from y to the nearest constant c_k. If d ≤ ε the decision
  is the certain {k}; otherwise the hesitation {k, k'} between the two constants around y.
  ε ∈ [0, 0.5]: ε = 0.5 always decides, ε = 0 (almost) always hesitates.
* y = NaN (no rule fired) → "no colour", coded :data:`NO_COLOUR` = −1 in ``lower``/``upper``.
* gross detection rate = P(true ∈ decision); reliable detection rate = P(decision = {true});
  error rate = P(certain and wrong); coverage = P(certain); selective risk = P(wrong | certain);
  hesitation and no-colour rates. Percentile bootstrap CIs, seeded.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from nao_fusion.core import colours

__all__ = [
    "METRICS",
    "NO_COLOUR",
    "bootstrap_ci",
    "decide",
    "decision_labels",
    "detection_rates",
    "outcomes",
    "risk_coverage",
]

#: Code of the "no colour" decision (y is NaN: no rule fired).
NO_COLOUR: int = -1

#: The per-sample indicators averaged into rates, in table order.
METRICS: tuple[str, ...] = (
    "gross",
    "reliable",
    "error",
    "coverage",
    "hesitation",
    "no_colour",
    "selective_risk",
)


def _constants():
    c = np.array([colours.SCALE[k] for k in colours.COLOURS], dtype=np.float64)
    return c, float(colours.SCALE_PERIOD)


def _check_eps(eps) -> float:
    if isinstance(eps, bool) or not isinstance(eps, int | float | np.integer | np.floating):
        raise TypeError(f"eps: expected a number in [0, 0.5], got {type(eps).__name__}")
    eps = float(eps)
    if not (0.0 <= eps <= 0.5):
        raise ValueError(f"eps: expected a number in [0, 0.5], got {eps}")
    return eps


def _check_y(y) -> np.ndarray:
    arr = np.asarray(y)
    if not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise TypeError(f"y: expected a numeric array, got dtype {arr.dtype}")
    arr = arr.astype(np.float64, copy=False)
    if np.any(np.isinf(arr)):
        raise ValueError("y: contains infinite values (NaN is allowed and means no colour)")
    return arr


def decide(y, eps: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The ε decision for every Sugeno output.

    Parameters
    ----------
    y : array_like, any shape
        Sugeno outputs on the colour scale (NaN = no rule fired).
    eps : float
        Certainty threshold in [0, 0.5] (scale units).

    Returns
    -------
    lower, upper : ndarray of int, shape of ``y``
        Indices into :data:`nao_fusion.core.colours.COLOURS`. Certain: ``lower == upper == k``.
        Hesitation: ``lower`` is the constant just below y going round the circle and
        ``upper`` the one just above (y = 9.3 → lower = cyan, upper = blue). No colour: both
        :data:`NO_COLOUR` (−1).
    certain : ndarray of bool
        True for a certain decision (False for hesitation and for no colour).

    Examples
    --------
    >>> lo, up, ok = decide([4.1, 4.5, float("nan")], 0.25)
    >>> lo.tolist(), up.tolist(), ok.tolist()
    ([3, 3, -1], [3, 4, -1], [True, False, False])
    """
    eps = _check_eps(eps)
    arr = _check_y(y)
    c, period = _constants()
    nan = np.isnan(arr)
    yy = np.where(nan, c[0], arr)
    signed = np.mod(yy[..., None] - c + period / 2, period) - period / 2  # y − c_k in [−4.5, 4.5)
    dist = np.abs(signed)
    k = np.argmin(dist, axis=-1)
    d = np.take_along_axis(dist, k[..., None], -1)[..., 0]
    s = np.take_along_axis(signed, k[..., None], -1)[..., 0]
    certain = (d <= eps) & ~nan
    # neighbours on the circle, by position of the constants around it
    order = np.argsort(np.mod(c - c[0], period), kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    nxt = order[(rank + 1) % order.size]
    prv = order[(rank - 1) % order.size]
    lower = np.where(s >= 0, k, prv[k])
    upper = np.where(s >= 0, nxt[k], k)
    lower = np.where(certain, k, lower)
    upper = np.where(certain, k, upper)
    lower = np.where(nan, NO_COLOUR, lower).astype(np.intp)
    upper = np.where(nan, NO_COLOUR, upper).astype(np.intp)
    return lower, upper, certain


def decision_labels(lower, upper, certain) -> np.ndarray:
    """Readable labels of ε decisions: "red", "red|brown" (hesitation), "no colour".

    Parameters
    ----------
    lower, upper, certain : arrays as returned by :func:`decide`

    Returns
    -------
    ndarray of str, same shape.
    """
    lower = np.asarray(lower)
    upper = np.asarray(upper)
    certain = np.asarray(certain, dtype=bool)
    if not (lower.shape == upper.shape == certain.shape):
        raise ValueError(
            f"lower, upper, certain: expected one shape, got {lower.shape}, {upper.shape}, "
            f"{certain.shape}"
        )
    names = np.array([*colours.COLOURS, "no colour"], dtype=object)
    lo = names[np.where(lower == NO_COLOUR, len(colours.COLOURS), lower)]
    up = names[np.where(upper == NO_COLOUR, len(colours.COLOURS), upper)]
    pair = np.char.add(np.char.add(lo.astype(str), "|"), up.astype(str))
    return np.where(certain | (lower == NO_COLOUR), lo.astype(str), pair)


def _check_truth(truth, shape) -> np.ndarray:
    t = np.asarray(truth)
    if t.dtype.kind in "UO":
        t = np.array([colours.colour_index(str(v)) for v in t.ravel()]).reshape(t.shape)
    if not np.issubdtype(t.dtype, np.integer):
        raise TypeError(f"truth: expected colour indices or names, got dtype {t.dtype}")
    if t.shape != shape:
        raise ValueError(f"truth: expected shape {shape} (the shape of y), got {t.shape}")
    if t.size and (t.min() < 0 or t.max() >= len(colours.COLOURS)):
        raise ValueError(f"truth: indices must lie in 0…{len(colours.COLOURS) - 1}")
    return t.astype(np.intp)


def outcomes(y, truth, eps: float) -> pd.DataFrame:
    """Per-sample outcome indicators of the ε decision (the columns of :data:`METRICS`, 0/1).

    ``selective_risk`` is NaN where the decision is not certain (it is a conditional rate).
    """
    arr = _check_y(y).ravel()
    t = _check_truth(truth, np.shape(y)).ravel()
    lower, upper, certain = decide(arr, eps)
    contains = (lower == t) | (upper == t)
    reliable = certain & (lower == t)
    nan = np.isnan(arr)
    wrong = certain & ~reliable
    return pd.DataFrame(
        {
            "gross": contains.astype(float),
            "reliable": reliable.astype(float),
            "error": wrong.astype(float),
            "coverage": certain.astype(float),
            "hesitation": (~certain & ~nan).astype(float),
            "no_colour": nan.astype(float),
            "selective_risk": np.where(certain, wrong, np.nan).astype(float),
        }
    )


def _nanmean(ind: np.ndarray) -> np.ndarray:
    """Column means ignoring NaN; NaN for an all-NaN column (no warning)."""
    valid = ~np.isnan(ind)
    den = valid.sum(axis=0)
    num = np.where(valid, ind, 0.0).sum(axis=0)
    return np.where(den > 0, num / np.maximum(den, 1), np.nan)


def bootstrap_ci(
    ind: np.ndarray, n_boot: int, rng: np.random.Generator, alpha: float
) -> tuple[np.ndarray, np.ndarray]:
    """Percentile bootstrap interval of the column means of ``ind``, NaN-aware, vectorised.

    Parameters
    ----------
    ind : ndarray, shape (n, M)
        Per-sample indicators (NaN = not counted, e.g. selective risk of an uncertain sample).
    n_boot : int
        Number of resamples (rows drawn with replacement, the same draws for every column).
    rng : numpy Generator
    alpha : float
        1 − confidence level; the interval is the [α/2, 1 − α/2] quantile range.

    Returns
    -------
    (low, high) : two ndarrays of shape (M,); NaN for a column with no counted sample.
    """
    ind = np.asarray(ind, dtype=np.float64)
    if ind.ndim != 2:
        raise ValueError(f"ind: expected shape (n, M), got {ind.shape}")
    n, n_metrics = ind.shape
    lo = np.full(n_metrics, np.nan)
    hi = np.full(n_metrics, np.nan)
    if n == 0 or n_boot <= 0:
        return lo, hi
    valid = ~np.isnan(ind)
    values = np.where(valid, ind, 0.0)
    num = np.zeros((n_boot, n_metrics))
    den = np.zeros((n_boot, n_metrics))
    chunk = max(1, int(4_000_000 // max(n, 1)))  # resamples per block: bounded memory
    for start in range(0, n_boot, chunk):
        b = min(chunk, n_boot - start)
        idx = rng.integers(0, n, size=(b, n))
        for m in range(n_metrics):  # per metric column, not per sample
            num[start : start + b, m] = values[idx, m].sum(axis=1)
            den[start : start + b, m] = valid[idx, m].sum(axis=1)
    means = np.where(den > 0, num / np.maximum(den, 1), np.nan)
    for m in range(n_metrics):
        col = means[:, m]
        col = col[~np.isnan(col)]
        if col.size:
            lo[m], hi[m] = np.quantile(col, [alpha / 2, 1 - alpha / 2])
    return lo, hi


#: Former private name, kept because ``nao_fusion.studies.colour_fusion`` calls it.
_boot = bootstrap_ci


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
        :data:`METRICS`), ``value``, ``ci_low``, ``ci_high``, ``n`` (samples in the subset;
        for ``selective_risk`` the value is over the certain ones only).
    """
    arr = _check_y(y)
    if arr.ndim != 1:
        raise ValueError(f"y: expected a 1-D array of outputs, got shape {arr.shape}")
    t = _check_truth(truth, arr.shape)
    eps_list = [eps] if np.ndim(eps) == 0 else list(eps)
    if not eps_list:
        raise ValueError("eps: expected at least one threshold")
    eps_list = [_check_eps(e) for e in eps_list]
    if not isinstance(n_boot, int | np.integer) or n_boot < 0:
        raise ValueError(f"n_boot: expected an integer ≥ 0, got {n_boot!r}")
    if not 0 < ci < 1:
        raise ValueError(f"ci: expected a number in (0, 1), got {ci}")
    groups = None
    if by is not None:
        groups = np.asarray(by)
        if groups.shape != arr.shape:
            raise ValueError(f"by: expected shape {arr.shape} (the shape of y), got {groups.shape}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    alpha = 1.0 - ci
    rows = []
    group_values = [None] if groups is None else list(pd.unique(groups))
    for e in eps_list:
        ind_all = outcomes(arr, t, e)[list(METRICS)].to_numpy()
        for g in group_values:
            gmask = np.ones(arr.shape, bool) if g is None else groups == g
            subsets = [("all", gmask)]
            subsets += [(name, gmask & (t == k)) for k, name in enumerate(colours.COLOURS)]
            for name, mask in subsets:
                n = int(mask.sum())
                if n == 0:
                    continue
                ind = ind_all[mask]
                value = _nanmean(ind)
                if n_boot:
                    lo, hi = bootstrap_ci(ind, int(n_boot), rng, alpha)
                else:
                    lo = hi = np.full(len(METRICS), np.nan)
                for m, metric in enumerate(METRICS):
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
    arr = _check_y(y)
    t = _check_truth(truth, arr.shape)
    grid = np.linspace(0.0, 0.5, 51) if eps_grid is None else np.asarray(eps_grid, dtype=float)
    if grid.ndim != 1 or grid.size == 0:
        raise ValueError(f"eps_grid: expected a non-empty 1-D sequence, got shape {grid.shape}")
    rows = []
    for e in grid:
        means = _nanmean(outcomes(arr, t, float(e))[list(METRICS)].to_numpy())
        rows.append({"eps": float(e), **{m: float(v) for m, v in zip(METRICS, means, strict=True)}})
    cols = ["eps", "coverage", "selective_risk", "reliable", "gross", "error", "hesitation"]
    return pd.DataFrame(rows)[[*cols, "no_colour"]]
