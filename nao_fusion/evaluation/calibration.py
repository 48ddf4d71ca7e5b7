"""Is a fused score a probability, does it know when to abstain, does conflict warn of errors?

Three ways to compare combination rules beyond the accuracy of the max-BetP decision (which
cannot separate Dempster's from Yager's rule: both give the same decision by theorem):

* :func:`risk_coverage` — decide only when the top score reaches τ; coverage and selective
  risk (error among the decided) for every τ [ElYaniv2010]_;
* :func:`calibration_table` and :func:`expected_calibration_error` — is the decided label's
  score the frequency with which it is right? Reliability diagram in equal-width bins
  [Guo2017]_;
* :func:`auroc` — how well a warning score (the conflict k) ranks wrong decisions above
  right ones (the Mann–Whitney statistic, ties counted one half).

Thesis: not available (the thesis scores the max-BetP decision only); these are our choices.

References
----------
.. [ElYaniv2010] R. El-Yaniv, Y. Wiener, "On the foundations of noise-free selective
   classification", Journal of Machine Learning Research 11, 1605–1641, 2010.
.. [Guo2017] C. Guo, G. Pleiss, Y. Sun, K. Q. Weinberger, "On calibration of modern neural
   networks", ICML 2017, 1321–1330.
.. [Hanley1982] J. A. Hanley, B. J. McNeil, "The meaning and use of the area under a receiver
   operating characteristic (ROC) curve", Radiology 143(1), 29–36, 1982.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from nao_fusion.core.scalars import is_real_number, is_whole_number

__all__ = [
    "auroc",
    "brier_score",
    "calibration_table",
    "expected_calibration_error",
    "risk_coverage",
    "selective_risk",
]


def _scores_and_correct(score, correct, what: str = "score") -> tuple[np.ndarray, np.ndarray]:
    s = np.asarray(score, dtype=np.float64)
    c = np.asarray(correct)
    if s.ndim != 1 or s.size == 0:
        raise ValueError(f"{what}: expected a non-empty 1-D array, got shape {s.shape}")
    if c.shape != s.shape:
        raise ValueError(f"correct: expected shape {s.shape} (the shape of {what}), got {c.shape}")
    if c.dtype != bool:
        raise TypeError(f"correct: expected booleans, got dtype {c.dtype}")
    if not np.isfinite(s).all():
        raise ValueError(f"{what}: expected finite values (score every trial)")
    return s, c


def risk_coverage(score, correct, thresholds=None) -> pd.DataFrame:
    """Coverage and selective risk when deciding only where ``score ≥ τ``.

    Parameters
    ----------
    score : array_like, shape (n,)
        The decided label's score of each trial (e.g. its fused BetP), in [0, 1].
    correct : array_like of bool, shape (n,)
        Whether the decision (taken without rejection) is right.
    thresholds : array_like, optional
        τ values (default: 0, 0.05, …, 1).

    Returns
    -------
    DataFrame
        ``tau``, ``coverage`` (fraction decided), ``risk`` (fraction wrong among the decided;
        NaN where nothing is decided), ``n_decided``, ``n``.
    """
    s, c = _scores_and_correct(score, correct)
    taus = np.round(np.linspace(0, 1, 21), 10) if thresholds is None else np.asarray(thresholds)
    taus = np.asarray(taus, dtype=np.float64)
    if taus.ndim != 1 or taus.size == 0 or not np.isfinite(taus).all():
        raise ValueError("thresholds: expected a non-empty 1-D array of finite numbers")
    decided = s[None, :] >= taus[:, None]  # (T, n)
    n_decided = decided.sum(axis=1)
    wrong = (decided & ~c[None, :]).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        risk = np.where(n_decided > 0, wrong / np.maximum(n_decided, 1), np.nan)
    return pd.DataFrame(
        {
            "tau": taus,
            "coverage": n_decided / s.size,
            "risk": risk,
            "n_decided": n_decided,
            "n": s.size,
        }
    )


def selective_risk(score, correct, coverage: float) -> float:
    """Risk of the most confident decisions: the share wrong among the ⌈coverage·n⌉ top scores.

    Compares systems at the **same coverage** exactly (rather than at the same threshold τ,
    :func:`risk_coverage`). Equal scores are taken in trial order (our choice: deterministic).

    Parameters
    ----------
    score : array_like, shape (n,)
        The decided label's score of each trial (e.g. its fused BetP; −1 for no decision,
        which ranks last).
    correct : array_like of bool, shape (n,)
    coverage : float
        Share of the trials decided, in (0, 1].

    Examples
    --------
    >>> selective_risk([0.9, 0.8, 0.3, 0.2], [True, False, True, False], 0.5)
    0.5
    """
    s, c = _scores_and_correct(score, correct)
    if not is_real_number(coverage):
        raise TypeError(f"coverage: expected a number in (0, 1], got {coverage!r}")
    if not 0.0 < coverage <= 1.0:
        raise ValueError(f"coverage: expected a number in (0, 1], got {coverage!r}")
    k = int(np.ceil(coverage * s.size - 1e-9))
    top = np.argsort(-s, kind="stable")[:k]
    return float(1.0 - c[top].mean())


def _bins(n_bins) -> np.ndarray:
    if not is_whole_number(n_bins) or n_bins < 1:
        raise ValueError(f"n_bins: expected an integer ≥ 1, got {n_bins!r}")
    return np.linspace(0.0, 1.0, int(n_bins) + 1)


def calibration_table(confidence, correct, n_bins: int = 10) -> pd.DataFrame:
    """Reliability diagram: mean confidence and accuracy per equal-width confidence bin.

    Parameters
    ----------
    confidence : array_like, shape (n,)
        The decided label's score in [0, 1] (e.g. its fused BetP).
    correct : array_like of bool, shape (n,)
    n_bins : int
        Equal-width bins on [0, 1]; the last bin includes 1.

    Returns
    -------
    DataFrame
        One row per non-empty bin: ``bin_low``, ``bin_high``, ``confidence`` (mean),
        ``accuracy``, ``n``.
    """
    s, c = _scores_and_correct(confidence, correct, "confidence")
    if s.min() < 0 or s.max() > 1:
        raise ValueError("confidence: expected values in [0, 1]")
    edges = _bins(n_bins)
    index = np.clip(np.searchsorted(edges, s, side="right") - 1, 0, len(edges) - 2)
    n = np.bincount(index, minlength=len(edges) - 1)
    conf = np.bincount(index, weights=s, minlength=len(edges) - 1)
    acc = np.bincount(index, weights=c.astype(np.float64), minlength=len(edges) - 1)
    keep = n > 0
    return pd.DataFrame(
        {
            "bin_low": edges[:-1][keep],
            "bin_high": edges[1:][keep],
            "confidence": conf[keep] / n[keep],
            "accuracy": acc[keep] / n[keep],
            "n": n[keep],
        }
    )


def expected_calibration_error(confidence, correct, n_bins: int = 10) -> float:
    """ECE = Σ_b (n_b / n)·|accuracy_b − confidence_b| over the bins of :func:`calibration_table`.

    0 for a perfectly calibrated score; at most 1.
    """
    table = calibration_table(confidence, correct, n_bins)
    weights = table["n"].to_numpy() / table["n"].sum()
    gap = np.abs(table["accuracy"].to_numpy() - table["confidence"].to_numpy())
    return float(np.sum(weights * gap))


def auroc(score, positive) -> float:
    """Area under the ROC curve of ``score`` for detecting ``positive`` trials [Hanley1982]_.

    The probability that a random positive trial scores above a random negative one, ties
    counted one half (the Mann–Whitney U statistic divided by n₊·n₋), from average ranks.

    Parameters
    ----------
    score : array_like, shape (n,)
        The warning score (e.g. the conflict k before combination).
    positive : array_like of bool, shape (n,)
        The events to detect (e.g. "the fused decision is wrong").

    Returns
    -------
    float
        0.5 for an uninformative score, 1 for a perfect one; NaN when one class is empty.
    """
    s, p = _scores_and_correct(score, positive)
    n_pos = int(p.sum())
    n_neg = int(p.size - n_pos)
    if n_pos == 0 or n_neg == 0:
        return float("nan")
    ranks = pd.Series(s).rank(method="average").to_numpy()
    u = ranks[p].sum() - n_pos * (n_pos + 1) / 2
    return float(u / (n_pos * n_neg))


def brier_score(probability, truth) -> np.ndarray:
    """Per-trial Brier score Σ_k (p_k − δ_k)² of a probability over the labels [Brier1950]_.

    A proper score of the whole distribution (e.g. a fused BetP), not only of the decided
    label: it rewards being right *and* being as sure as the frequency of being right.

    Parameters
    ----------
    probability : array_like, shape (n, K)
        One probability vector per trial (rows sum to 1).
    truth : array_like of int, shape (n,)
        The true label's index.

    Returns
    -------
    ndarray, shape (n,)
        In [0, 2]; 0 for a certain right answer, 2 for a certain wrong one.

    References
    ----------
    .. [Brier1950] G. W. Brier, "Verification of forecasts expressed in terms of probability",
       Monthly Weather Review 78(1), 1–3, 1950.
    """
    p = np.asarray(probability, dtype=np.float64)
    t = np.asarray(truth)
    if p.ndim != 2 or p.shape[0] == 0 or not np.isfinite(p).all():
        raise ValueError(f"probability: expected finite rows of shape (n, K), got {p.shape}")
    bad = (p < 0).any(axis=1) | (p > 1).any(axis=1) | ~np.isclose(p.sum(axis=1), 1.0, atol=1e-6)
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"probability: expected rows of values in [0, 1] summing to 1, got row {row} "
            f"summing to {p[row].sum():.6g}"
        )
    if t.shape != (p.shape[0],) or not np.issubdtype(t.dtype, np.integer):
        raise ValueError(f"truth: expected {p.shape[0]} integer label indices, got {t.shape}")
    if (t < 0).any() or (t >= p.shape[1]).any():
        raise ValueError(f"truth: label indices must lie in [0, {p.shape[1] - 1}]")
    delta = np.zeros_like(p)
    delta[np.arange(t.size), t] = 1.0
    return np.sum((p - delta) ** 2, axis=1)
