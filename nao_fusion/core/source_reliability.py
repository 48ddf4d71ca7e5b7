"""How reliable is a source? Discount factors learned from labelled trials.

Mercier, Quost & Denœux [Mercier2008]_ learn the reliabilities of a source's contextual
discounting by minimising the distance between the discounted plausibility contour and the
truth indicator over labelled trials:

    E_pl(β) = Σ_i Σ_k (pl'_i(ω_k) − δ_ik)²,   pl'_i(ω_k) = 1 − β_k (1 − pl_i(ω_k)),

with δ_ik = 1 when ω_k is trial i's truth (:func:`contour_loss`). The loss is a separable
quadratic: each β_k has the closed-form least-squares minimiser
Σ_i (1 − pl_ik)(1 − δ_ik) / Σ_i (1 − pl_ik)², clipped to [0, 1] — exact for the box
constraint, since each one-dimensional quadratic is convex (:func:`fit_contextual_discount`).
The plain (Shafer) discount has the same contour with one β for every label
(:func:`fit_discount`). Thesis: not available (the thesis discounts each camera by one number
whose value and origin are not given, §3.3.1); our extension (docs/design.md §4.29).

Everything here works on contours (arrays), not on mass functions: :func:`contour` reads the
contour of a :class:`~nao_fusion.core.belief.MassFunction`, and
:func:`nao_fusion.core.belief.contextual_discount` / :func:`~nao_fusion.core.belief.discount`
apply the learned reliabilities.

References
----------
.. [Mercier2008] D. Mercier, B. Quost, T. Denœux, "Refined modeling of sensor reliability in
   the belief function framework using contextual discounting", Information Fusion 9(2),
   246–258, 2008.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from nao_fusion.core.belief import MassFunction

__all__ = [
    "contour",
    "contour_loss",
    "discounted_contour",
    "fit_contextual_discount",
    "fit_discount",
]


def contour(m: MassFunction) -> np.ndarray:
    """The plausibility contour pl({ω_k}) of every label, shape ``(*batch_shape, n)``.

    Examples
    --------
    >>> from nao_fusion.core.belief import Frame
    >>> f = Frame(["a", "b", "c"])
    >>> contour(f.mass({"a": 0.5, ("a", "b"): 0.3, f.labels: 0.2})).tolist()
    [1.0, 0.5, 0.2]
    """
    if not isinstance(m, MassFunction):
        raise TypeError(f"m: expected a MassFunction, got {type(m).__name__}")
    bits = m.frame.singletons()
    hit = (m.focal[..., None, :] & bits[:, None]) != 0  # (..., n, F)
    return np.sum(np.where(hit, m.mass[..., None, :], 0.0), axis=-1)


def _check(pl: Any, truth: Any) -> tuple[np.ndarray, np.ndarray]:
    pl = np.asarray(pl, dtype=np.float64)
    if pl.ndim != 2 or pl.shape[0] == 0:
        raise ValueError(f"pl: expected a contour of shape (trials, labels), got {pl.shape}")
    if not np.all(np.isfinite(pl)) or (pl < -1e-12).any() or (pl > 1 + 1e-12).any():
        raise ValueError("pl: expected plausibilities in [0, 1]")
    t = np.asarray(truth)
    if t.shape != (pl.shape[0],) or not np.issubdtype(t.dtype, np.integer):
        raise ValueError(
            f"truth: expected {pl.shape[0]} integer label indices (one per trial), "
            f"got shape {t.shape} and dtype {t.dtype}"
        )
    if (t < 0).any() or (t >= pl.shape[1]).any():
        raise ValueError(f"truth: label indices must lie in [0, {pl.shape[1] - 1}]")
    return np.clip(pl, 0.0, 1.0), t.astype(np.intp)


def _indicator(truth: np.ndarray, n: int) -> np.ndarray:
    delta = np.zeros((truth.size, n))
    delta[np.arange(truth.size), truth] = 1.0
    return delta


def discounted_contour(pl: Any, reliability: Any) -> np.ndarray:
    """pl'(ω_k) = 1 − β_k (1 − pl(ω_k)): the contour after (contextual) discounting.

    Parameters
    ----------
    pl : array_like, shape (..., n)
    reliability : float or array_like broadcasting against ``pl`` (β per label, or one r)
    """
    return 1.0 - np.asarray(reliability, dtype=np.float64) * (1.0 - np.asarray(pl, float))


def contour_loss(pl: Any, truth: Any) -> np.ndarray:
    """Per-trial loss Σ_k (pl(ω_k) − δ_k)² of a contour against the truth indicator.

    Parameters
    ----------
    pl : array_like, shape (T, n)
        Contours, one per trial.
    truth : array_like of int, shape (T,)
        Index of each trial's true label.

    Returns
    -------
    ndarray, shape (T,)
        In [0, n]; its sum is the paper's E_pl.
    """
    pl, t = _check(pl, truth)
    return np.sum((pl - _indicator(t, pl.shape[1])) ** 2, axis=1)


def fit_contextual_discount(pl: Any, truth: Any) -> np.ndarray:
    """The β (one per label) minimising E_pl of the contextually discounted contours.

    β_k = Σ_i (1 − pl_ik)(1 − δ_ik) / Σ_i (1 − pl_ik)², clipped to [0, 1]; β_k = 1 (no
    discount) where the source never rules ω_k out (the denominator is 0: no information).

    Parameters
    ----------
    pl : array_like, shape (T, n)
        The source's undiscounted contours on labelled trials.
    truth : array_like of int, shape (T,)

    Returns
    -------
    ndarray, shape (n,)

    Examples
    --------
    >>> import numpy as np
    >>> pl = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0]])  # says a, a, b
    >>> fit_contextual_discount(pl, [0, 1, 1]).tolist()  # wrong once when the truth was b
    [1.0, 0.5]
    """
    pl, t = _check(pl, truth)
    rest = 1.0 - pl
    num = np.sum(rest * (1.0 - _indicator(t, pl.shape[1])), axis=0)
    den = np.sum(rest**2, axis=0)
    beta = np.divide(num, den, out=np.ones_like(num), where=den > 0)
    return np.clip(beta, 0.0, 1.0)


def fit_discount(pl: Any, truth: Any) -> float:
    """The one reliability r minimising E_pl of the Shafer-discounted contours.

    The same loss as :func:`fit_contextual_discount` with β_k = r for every k (Shafer
    discounting has the contour 1 − r (1 − pl)): r = Σ_ik (1 − pl)(1 − δ) / Σ_ik (1 − pl)²,
    clipped to [0, 1]; 1 when the source never rules any label out.
    """
    pl, t = _check(pl, truth)
    rest = 1.0 - pl
    num = float(np.sum(rest * (1.0 - _indicator(t, pl.shape[1]))))
    den = float(np.sum(rest**2))
    return float(np.clip(num / den, 0.0, 1.0)) if den > 0 else 1.0
