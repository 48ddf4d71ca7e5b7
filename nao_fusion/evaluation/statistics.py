"""Intervals for rates: one percentile bootstrap, and its paired difference.

Every interval this project reports comes from :func:`bootstrap_interval`, and every
comparison of two systems on the same trials from :func:`paired_difference`. Both resample the
trials (rows) with replacement, the same draw for every column, so that systems scored on the
same trials keep their pairing.

References
----------
.. [1] B. Efron and R. J. Tibshirani, *An Introduction to the Bootstrap*, Chapman & Hall,
   1993, ch. 13 (percentile intervals).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from nao_fusion.core.scalars import is_real_number, is_whole_number

__all__ = [
    "PRACTICAL_MARGIN",
    "VERDICTS",
    "PairedDifference",
    "bootstrap_function",
    "bootstrap_interval",
    "bootstrap_statistic",
    "conditional_difference",
    "interval_side",
    "minimum_detectable_difference",
    "nanmean_columns",
    "paired_difference",
    "verdict",
]

#: Resampled values held in memory at once (rows × resamples); bounds the peak memory.
_BLOCK_VALUES = 4_000_000


def _check_level(level) -> float:
    if not is_real_number(level):
        raise TypeError(f"level: expected a number in (0, 1), got {type(level).__name__}")
    if not 0 < level < 1:
        raise ValueError(f"level: expected a number in (0, 1), got {level}")
    return float(level)


def _check_n_boot(n_boot) -> int:
    if not is_whole_number(n_boot) or n_boot < 0:
        raise ValueError(f"n_boot: expected an integer ≥ 0, got {n_boot!r}")
    return int(n_boot)


def _generator(seed) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    if not is_whole_number(seed):
        raise TypeError(f"seed: expected an int or a numpy Generator, got {type(seed).__name__}")
    return np.random.default_rng(int(seed))


def _paired_arrays(a, b) -> tuple[np.ndarray, np.ndarray]:
    """Two per-trial arrays of one trial set, as float64; a clear error otherwise."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    if a.ndim != 1 or a.shape != b.shape or a.size == 0:
        raise ValueError(
            f"a, b: expected two non-empty 1-D arrays of one length, got {a.shape}, {b.shape}"
        )
    return a, b


def nanmean_columns(indicators: np.ndarray) -> np.ndarray:
    """Column means ignoring NaN; NaN for a column with no counted row (and no warning).

    Parameters
    ----------
    indicators : ndarray, shape (n, M)

    Returns
    -------
    ndarray, shape (M,)
    """
    ind = np.asarray(indicators, dtype=np.float64)
    valid = ~np.isnan(ind)
    den = valid.sum(axis=0)
    num = np.where(valid, ind, 0.0).sum(axis=0)
    return np.where(den > 0, num / np.maximum(den, 1), np.nan)


def bootstrap_interval(
    indicators,
    *,
    n_boot: int = 2000,
    seed: int | np.random.Generator = 0,
    level: float = 0.95,
) -> tuple[np.ndarray, np.ndarray]:
    """Percentile bootstrap interval of the column means of ``indicators``, NaN-aware.

    Parameters
    ----------
    indicators : array_like, shape (n, M)
        Per-trial values, one column per rate (1 = counted success, 0 = counted failure,
        NaN = not counted, e.g. the selective risk of a trial without a certain decision).
    n_boot : int
        Number of resamples; 0 gives NaN intervals.
    seed : int or numpy Generator
        The resampling draws; the same seed gives the same interval.
    level : float
        Confidence level; the interval is the [(1 − level)/2, (1 + level)/2] quantile range.

    Returns
    -------
    (low, high) : two ndarrays of shape (M,)
        NaN for a column with no counted trial.
    """
    ind = np.asarray(indicators, dtype=np.float64)
    if ind.ndim != 2:
        raise ValueError(f"indicators: expected shape (n, M), got {ind.shape}")
    n_boot = _check_n_boot(n_boot)
    alpha = 1.0 - _check_level(level)
    rng = _generator(seed)
    n_columns = ind.shape[1]
    low = np.full(n_columns, np.nan)
    high = np.full(n_columns, np.nan)
    if ind.shape[0] == 0 or n_boot == 0:
        return low, high
    return _percentiles(_resampled_means(ind, n_boot, rng), alpha)


def _resampled_means(ind: np.ndarray, n_boot: int, rng: np.random.Generator) -> np.ndarray:
    """NaN-aware column means of ``n_boot`` row resamples: shape (n_boot, M), NaN if none."""
    n, n_columns = ind.shape
    valid = ~np.isnan(ind)
    values = np.where(valid, ind, 0.0)
    num = np.zeros((n_boot, n_columns))
    den = np.zeros((n_boot, n_columns))
    block = max(1, _BLOCK_VALUES // n)
    for start in range(0, n_boot, block):  # blocks of resamples, not trials
        b = min(block, n_boot - start)
        rows = rng.integers(0, n, size=(b, n))
        for col in range(n_columns):
            num[start : start + b, col] = values[rows, col].sum(axis=1)
            den[start : start + b, col] = valid[rows, col].sum(axis=1)
    return np.where(den > 0, num / np.maximum(den, 1), np.nan)


def bootstrap_statistic(
    indicators,
    statistic,
    *,
    n_boot: int = 2000,
    seed: int | np.random.Generator = 0,
    level: float = 0.95,
) -> tuple[float, float]:
    """Percentile bootstrap interval of a statistic of the column means of ``indicators``.

    The trials (rows) are resampled as in :func:`bootstrap_interval`; ``statistic`` maps the
    column means of each resample to one number — e.g. Yule's Q from the four cells of a
    2 × 2 table given as four indicator columns.

    Parameters
    ----------
    indicators : array_like, shape (n, M)
        Per-trial values (NaN = not counted).
    statistic : callable
        ``statistic(means)`` with ``means`` of shape (B, M), returning shape (B,); NaN where
        undefined (those resamples are left out).
    n_boot, seed, level
        As in :func:`bootstrap_interval`.

    Returns
    -------
    (low, high) : two floats
        NaN when no resample gives a defined value, or ``n_boot`` is 0.
    """
    ind = np.asarray(indicators, dtype=np.float64)
    if ind.ndim != 2:
        raise ValueError(f"indicators: expected shape (n, M), got {ind.shape}")
    if not callable(statistic):
        raise TypeError(f"statistic: expected a callable, got {type(statistic).__name__}")
    n_boot = _check_n_boot(n_boot)
    alpha = 1.0 - _check_level(level)
    if ind.shape[0] == 0 or n_boot == 0:
        return float("nan"), float("nan")
    values = np.asarray(statistic(_resampled_means(ind, n_boot, _generator(seed))), float)
    if values.shape != (n_boot,):
        raise ValueError(
            f"statistic: expected {n_boot} values (one per resample), got {values.shape}"
        )
    low, high = _percentiles(values[:, None], alpha)
    return float(low[0]), float(high[0])


def bootstrap_function(
    statistic,
    n: int,
    *,
    n_boot: int = 2000,
    seed: int | np.random.Generator = 0,
    level: float = 0.95,
) -> tuple[float, float]:
    """Percentile bootstrap interval of any statistic of the trials, by resampling their indices.

    For statistics that are not functions of column means, such as the selective risk of the
    most confident half of the decisions, or its difference between two systems scored on the
    same trials (``statistic`` then computes both on the same resample: the pairing is kept).
    Each resample draws ``n`` trial indices with replacement, as :func:`bootstrap_interval` does.

    Parameters
    ----------
    statistic : callable
        ``statistic(indices)`` → float, for an int array of ``n`` trial indices; NaN where
        undefined (left out).
    n : int
        Number of trials (> 0).
    n_boot, seed, level
        As in :func:`bootstrap_interval`.

    Returns
    -------
    (low, high) : two floats
        NaN when no resample gives a defined value, or ``n_boot`` is 0.
    """
    if not callable(statistic):
        raise TypeError(f"statistic: expected a callable, got {type(statistic).__name__}")
    if not is_whole_number(n) or n < 1:
        raise ValueError(f"n: expected a number of trials ≥ 1, got {n!r}")
    n_boot = _check_n_boot(n_boot)
    alpha = 1.0 - _check_level(level)
    if n_boot == 0:
        return float("nan"), float("nan")
    rng = _generator(seed)
    values = np.array([float(statistic(rng.integers(0, n, size=n))) for _ in range(n_boot)])
    low, high = _percentiles(values[:, None], alpha)
    return float(low[0]), float(high[0])


def _percentiles(means: np.ndarray, alpha: float) -> tuple[np.ndarray, np.ndarray]:
    low = np.full(means.shape[1], np.nan)
    high = np.full(means.shape[1], np.nan)
    for col in range(means.shape[1]):
        resampled = means[:, col]
        resampled = resampled[~np.isnan(resampled)]
        if resampled.size:
            low[col], high[col] = np.quantile(resampled, [alpha / 2, 1 - alpha / 2])
    return low, high


def conditional_difference(
    a,
    b,
    *,
    n_boot: int = 2000,
    seed: int | np.random.Generator = 0,
    level: float = 0.95,
) -> PairedDifference:
    """Paired bootstrap of ``nanmean(a) − nanmean(b)``: two rates over subsets of one trial set.

    For rates conditional on a trial-level event that differs between the two systems, e.g.
    the precision of *certain* decisions at two thresholds: ``a[i]`` is NaN where trial ``i``
    does not count for ``a``. The trials are resampled together, so the pairing is kept.

    Parameters
    ----------
    a, b : array_like, shape (n,)
        Per-trial indicators, NaN where not counted.
    n_boot, seed, level
        As in :func:`bootstrap_interval`.

    Returns
    -------
    PairedDifference
        ``rate_a``, ``rate_b`` are the two conditional rates; ``n`` the trials resampled.
    """
    a, b = _paired_arrays(a, b)
    if np.isnan(a).all() or np.isnan(b).all():
        raise ValueError("a, b: each needs at least one counted (non-NaN) trial")
    n_boot = _check_n_boot(n_boot)
    alpha = 1.0 - _check_level(level)
    means = _resampled_means(np.stack([a, b], axis=1), max(n_boot, 1), _generator(seed))
    low, high = _percentiles((means[:, :1] - means[:, 1:]), alpha)
    rate_a, rate_b = nanmean_columns(np.stack([a, b], axis=1))
    return PairedDifference(
        value=float(rate_a - rate_b),
        ci_low=float(low[0]) if n_boot else float("nan"),
        ci_high=float(high[0]) if n_boot else float("nan"),
        n=int(a.size),
        rate_a=float(rate_a),
        rate_b=float(rate_b),
    )


@dataclass(frozen=True)
class PairedDifference:
    """rate(a) − rate(b) on the same trials, with its paired bootstrap interval.

    Attributes
    ----------
    value : float
        The observed difference of the two rates.
    ci_low, ci_high : float
        Percentile bootstrap interval of the difference.
    n : int
        Number of paired trials.
    rate_a, rate_b : float
        The two rates.
    """

    value: float
    ci_low: float
    ci_high: float
    n: int
    rate_a: float
    rate_b: float

    def as_dict(self) -> dict:
        """The fields as a plain dict (one row of a table)."""
        return asdict(self)


def paired_difference(
    a,
    b,
    *,
    n_boot: int = 2000,
    seed: int | np.random.Generator = 0,
    level: float = 0.95,
) -> PairedDifference:
    """Paired bootstrap of ``mean(a) − mean(b)``: both systems decided on the same trials.

    Parameters
    ----------
    a, b : array_like, shape (n,)
        Per-trial indicators of the two systems (1 = correct, 0 = wrong), in the same trial
        order.
    n_boot, seed, level
        As in :func:`bootstrap_interval`; the resample is the same for ``a`` and ``b``.

    Returns
    -------
    PairedDifference
    """
    a, b = _paired_arrays(a, b)
    if np.isnan(a).any() or np.isnan(b).any():
        raise ValueError("a, b: expected indicators without NaN (every trial scored)")
    diff = (a - b)[:, None]
    low, high = bootstrap_interval(diff, n_boot=n_boot, seed=seed, level=level)
    return PairedDifference(
        value=float(diff.mean()),
        ci_low=float(low[0]),
        ci_high=float(high[0]),
        n=int(a.size),
        rate_a=float(a.mean()),
        rate_b=float(b.mean()),
    )


#: Verdicts of a claim stated as "a difference is positive".
VERDICTS = ("holds", "does not hold", "inconclusive")

#: Smallest difference of rates that matters (2 percentage points): a difference whose whole
#: interval lies inside ±this margin is "no effect worth the name". Our choice.
PRACTICAL_MARGIN = 0.02


def minimum_detectable_difference(ci_low: float, ci_high: float) -> float:
    """Half-width of a difference's interval: the smallest effect that would exclude 0.

    An observed difference of this size, with an interval of the same width, would have its
    lower end at 0: below it, the comparison at this n cannot tell an effect from none.
    """
    if not (np.isfinite(ci_low) and np.isfinite(ci_high)) or ci_high < ci_low:
        raise ValueError(f"ci_low, ci_high: expected a finite interval, got [{ci_low}, {ci_high}]")
    return float((ci_high - ci_low) / 2)


def interval_side(ci_low: float, ci_high: float) -> str:
    """Where an interval of a difference lies: ``"above 0"``, ``"below 0"`` or ``"across 0"``.

    Unlike :func:`verdict`, no margin: the plain reading of the interval.

    Examples
    --------
    >>> interval_side(0.01, 0.2), interval_side(-0.3, -0.1), interval_side(-0.1, 0.1)
    ('above 0', 'below 0', 'across 0')
    """
    return "above 0" if ci_low > 0 else ("below 0" if ci_high < 0 else "across 0")


def verdict(ci_low: float, ci_high: float, margin: float = PRACTICAL_MARGIN) -> str:
    """The verdict on "the difference is positive", from its interval.

    * ``"holds"`` — the whole interval lies above 0;
    * ``"does not hold"`` — the whole interval lies below 0 (the opposite is shown), or
      inside ``(−margin, margin)`` (an equivalence test: no difference that matters);
    * ``"inconclusive"`` — the interval holds 0 and reaches beyond the margin: too wide to
      tell at this n (see :func:`minimum_detectable_difference`).

    Parameters
    ----------
    ci_low, ci_high : float
        The interval of the difference (claimed direction: positive).
    margin : float
        The smallest difference that matters, > 0.
    """
    if not is_real_number(margin) or not margin > 0:
        raise ValueError(f"margin: expected a positive number, got {margin!r}")
    minimum_detectable_difference(ci_low, ci_high)  # validates the interval
    if ci_low > 0:
        return "holds"
    if ci_high < 0 or (ci_low > -margin and ci_high < margin):
        return "does not hold"
    return "inconclusive"
