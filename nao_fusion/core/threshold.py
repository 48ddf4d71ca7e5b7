"""The ε decision on the Sugeno output and its per-trial outcomes.

Thesis §2.5.1 ("The Influence of the Detection Threshold", Figs 2.16–2.19) and §2.5.3 /
Tables 2.5–2.6 (gross and reliable detection rates). What the thesis says: ε is a threshold
on the fuzzy output trading *certainty* against *reliability*; an output between two
constants leaves the robot hesitating (docs/thesis.md §2.5.1). The exact rule, the rate
definitions and the ε values are not available; ours (docs/design.md §4.4–4.5):

* d = circular distance (period 9) from y to the nearest constant c_k. If d ≤ ε the decision
  is the certain {k}; otherwise the hesitation {k, k'} between the two constants around y.
  ε ∈ [0, 0.5]: ε = 0.5 always decides, ε = 0 (almost) always hesitates.
* y = NaN (no rule fired) → "no colour", coded :data:`NO_COLOUR` = −1 in ``lower``/``upper``.
* gross detection rate = P(true ∈ decision); reliable detection rate = P(decision = {true});
  error rate = P(certain and wrong); coverage = P(certain); selective risk = P(wrong | certain);
  hesitation and no-colour rates. :func:`outcomes` gives them per trial; the rates, with
  intervals, are :mod:`nao_fusion.evaluation.rates`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from nao_fusion.core import colours
from nao_fusion.core.scalars import is_real_number

__all__ = [
    "DECISION_TOLERANCE",
    "METRICS",
    "NO_COLOUR",
    "Y_RANGE",
    "check_eps",
    "check_outputs",
    "check_truth",
    "decide",
    "decision_labels",
    "outcomes",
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


def check_eps(eps) -> float:
    """ε as a float in [0, 0.5]; ``TypeError`` for a non-number (or a bool), else ``ValueError``."""
    if not is_real_number(eps):
        raise TypeError(f"eps: expected a number in [0, 0.5], got {type(eps).__name__}")
    eps = float(eps)
    if not (0.0 <= eps <= 0.5):
        raise ValueError(f"eps: expected a number in [0, 0.5], got {eps}")
    return eps


#: Rounding allowed in "y within ε of a constant" (scale units). A y that is a constant in
#: exact arithmetic (every rule that fired concludes the same colour) comes out of the
#: weighted average Σwz/Σw up to a few ulps away from it, and which side depends on the
#: order of the sums (likely numpy's SIMD kernels, chosen by CPU): without this, the
#: decision at ε = 0 differed between machines (docs/design.md §4.50). 1e-9 is far
#: below any ε anyone would choose and far above float64 rounding on the scale (≈ 1e-15).
DECISION_TOLERANCE: float = 1e-9


#: Range of a Sugeno output on the colour scale: the constants 1…9 ± 0.5 (the output is
#: wrapped into [0.5, 9.5), docs/design.md §4.2; 9.5 is the same point as 0.5).
Y_RANGE: tuple[float, float] = (0.5, 9.5)


def check_outputs(y) -> np.ndarray:
    """Sugeno outputs y as float64 (NaN = no colour).

    Raises
    ------
    TypeError
        Not a numeric array (strings, booleans, objects).
    ValueError
        An infinite value, or a value outside :data:`Y_RANGE` ([0.5, 9.5]): y = 42 is not a
        colour-scale output, and wrapping it round the circle would turn it silently into a
        certain colour.
    """
    if isinstance(y, str | bytes):
        raise TypeError(f"y: expected numbers on the colour scale, got the string {y!r}")
    try:
        arr = np.asarray(y)
    except (TypeError, ValueError):
        raise TypeError(f"y: expected a numeric array, got {type(y).__name__}") from None
    if arr.dtype == bool or not (
        np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)
    ):
        raise TypeError(f"y: expected a numeric array, got dtype {arr.dtype}")
    arr = arr.astype(np.float64, copy=False)
    if np.any(np.isinf(arr)):
        raise ValueError("y: contains infinite values (NaN is allowed and means no colour)")
    lo, hi = Y_RANGE
    outside = ~np.isnan(arr) & ((arr < lo) | (arr > hi))
    if outside.any():
        raise ValueError(
            f"y: expected Sugeno outputs in [{lo}, {hi}] (NaN = no colour), got "
            f"{float(arr[outside].ravel()[0])!r}"
        )
    return arr


def decide(y, eps: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The ε decision for every Sugeno output.

    Parameters
    ----------
    y : array_like, any shape
        Sugeno outputs on the colour scale (NaN = no rule fired).
    eps : float
        Certainty threshold in [0, 0.5] (scale units): certain where y lies within ε of a
        colour constant, up to :data:`DECISION_TOLERANCE` of rounding.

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
    eps = check_eps(eps)
    arr = check_outputs(y)
    c, period = _constants()
    nan = np.isnan(arr)
    yy = np.where(nan, c[0], arr)
    signed = np.mod(yy[..., None] - c + period / 2, period) - period / 2  # y − c_k in [−4.5, 4.5)
    dist = np.abs(signed)
    k = np.argmin(dist, axis=-1)
    d = np.take_along_axis(dist, k[..., None], -1)[..., 0]
    s = np.take_along_axis(signed, k[..., None], -1)[..., 0]
    certain = (d <= eps + DECISION_TOLERANCE) & ~nan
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


def check_truth(truth, shape) -> np.ndarray:
    """True colours (names or indices into ``COLOURS``) as indices of the given shape."""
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
    arr = check_outputs(y).ravel()
    t = check_truth(truth, np.shape(y)).ravel()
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
