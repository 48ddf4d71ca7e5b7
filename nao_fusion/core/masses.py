"""Mass functions from the sensors' outputs: fuzzy colour output + ε (ch. 3), votes (ch. 4).

Thesis §3.3.1 "Constructing Mass Values" and §4.2.3–4.2.4 "votes". The thesis's formulas
are not available to us (docs/thesis.md §3.3.1, §4.2.4): the constructions below are our
design (docs/design.md §4.6 and §4.10), written so that they keep what the thesis does say —
masses come from each camera's fuzzy output and the threshold ε; compound focal sets are
pairs of neighbouring colours; each feature point votes for one hypothesis of the power set
from its two best matches and the normalised votes are the mass function.
"""

from __future__ import annotations

import numpy as np

from nao_fusion.core import colours, threshold
from nao_fusion.core.belief import Frame, MassFunction
from nao_fusion.core.scalars import is_real_number

__all__ = ["colour_frame", "from_fuzzy_output", "from_votes", "output_memberships"]


def colour_frame() -> Frame:
    """The frame of discernment of chapter 3: the nine colour terms, in scale order."""
    return Frame(colours.COLOURS)


def _colour_bits(frame: Frame) -> np.ndarray:
    """Bitmask, in ``frame``, of each colour of :data:`colours.COLOURS` (scale order)."""
    if not isinstance(frame, Frame):
        raise TypeError(f"frame: expected a belief.Frame, got {type(frame).__name__}")
    if set(frame.labels) != set(colours.COLOURS):
        raise ValueError(
            f"frame: expected the nine colour labels {colours.COLOURS} (any order), "
            f"got {frame.labels}"
        )
    return np.array([1 << frame.index(c) for c in colours.COLOURS], dtype=np.uint32)


def output_memberships(y) -> np.ndarray:
    """Memberships of the fuzzy output to each colour: triangles on the circular scale.

    ``mu_j(y) = max(0, 1 - d(y, c_j))`` with ``d`` the circular distance on the colour scale
    (period 9, docs/design.md §4.2) and ``c_j = j + 1``. Thesis Fig. 3.10 "Membership functions of
    Colors" shows functions on the output axis; their shape is not available — our choice:
    unit triangles centred on the constants, because adjacent triangles then sum to 1.

    Parameters
    ----------
    y : array_like, shape (...)
        Sugeno outputs in [0.5, 9.5]; NaN allowed (every membership is then 0).

    Returns
    -------
    ndarray, shape (..., 9)

    Raises
    ------
    TypeError, ValueError
        As :func:`nao_fusion.core.threshold.check_outputs` (non-numeric y, infinite or out of
        the scale's range).
    """
    y = threshold.check_outputs(y)
    constants = np.arange(1, colours.SCALE_PERIOD + 1, dtype=float)
    d = colours.circular_scale_distance(y[..., None], constants)
    return np.where(np.isnan(d), 0.0, np.maximum(0.0, 1.0 - d))


def from_fuzzy_output(y, eps: float, frame: Frame | None = None) -> MassFunction:
    """Batched mass functions from Sugeno colour outputs and the threshold ε (ch. 3).

    Thesis §3.3.1: masses are built from each camera's fuzzy output with the predefined
    threshold ε of chapter 2; the formulas are not available. Our choice (docs/design.md §4.6):
    with ``k`` the nearest constant, ``d`` the circular distance from ``y`` to ``c_k`` and
    ``mu`` the output memberships (:func:`output_memberships`),

    * certain zone (``d <= eps``): ``m({k}) = mu_k``, ``m(Ω) = 1 - mu_k``;
    * hesitation zone (``d > eps``), between neighbours ``k`` and ``k'``:
      ``m({k, k'}) = 1 - |mu_k - mu_k'|``, ``m({closer}) = |mu_k - mu_k'|``;
    * ``y`` NaN (no rule fired): the vacuous mass ``m(Ω) = 1``.

    So ε = 0.5 gives only singletons and Ω, ε = 0 gives pairs except at the constants, and
    the focal pair is always two neighbours on the colour circle (Cyan–Blue included). The
    zones are those of :func:`nao_fusion.core.threshold.decide`.

    Parameters
    ----------
    y : array_like, shape (...)
        Sugeno outputs on the colour scale (Blue 1 … Cyan 9, circular), in [0.5, 9.5];
        NaN = no colour.
    eps : float
        Threshold ε in [0, 0.5], a number (not a bool), as
        :func:`~nao_fusion.core.threshold.check_eps` checks it.
    frame : Frame, optional
        A frame whose labels are the nine colours (any order); default :func:`colour_frame`.

    Returns
    -------
    MassFunction
        Batch shape ``y.shape``, two focal slots per mass function.
    """
    frame = colour_frame() if frame is None else frame
    bits = _colour_bits(frame)
    y = threshold.check_outputs(y)
    eps = threshold.check_eps(eps)

    missing = np.isnan(y)
    y_safe = np.where(missing, 1.0, y)
    lower, upper, certain = threshold.decide(y_safe, eps)
    lower = np.asarray(lower, dtype=np.intp)
    upper = np.asarray(upper, dtype=np.intp)
    mu = output_memberships(y_safe)
    mu_lower = np.take_along_axis(mu, lower[..., None], -1)[..., 0]
    mu_upper = np.take_along_axis(mu, upper[..., None], -1)[..., 0]
    gap = np.abs(mu_lower - mu_upper)
    closer = np.where(mu_lower >= mu_upper, lower, upper)

    omega = np.uint32(frame.omega)
    focal = np.empty((*y.shape, 2), dtype=np.uint32)
    mass = np.empty((*y.shape, 2), dtype=np.float64)
    # certain: {k}, Ω   (lower == upper == k)
    focal[..., 0] = np.where(certain, bits[lower], bits[lower] | bits[upper])
    focal[..., 1] = np.where(certain, omega, bits[closer])
    mass[..., 0] = np.where(certain, mu_lower, 1.0 - gap)
    mass[..., 1] = np.where(certain, 1.0 - mu_lower, gap)
    focal[missing] = (omega, 0)
    mass[missing] = (1.0, 0.0)
    return MassFunction(frame, focal, mass, validate=False)


def from_votes(best_two_classes, frame: Frame, prior_weight: float = 0.0) -> MassFunction:
    """Mass function of one sensor from the two best matches of each feature point (ch. 4).

    Thesis §4.2.3–4.2.4: each feature point votes, from its two best correspondences in the
    learning base, for one hypothesis of the power set; accumulated and normalised votes
    give the sensor's masses. The exact voting rule is not available; our choice
    (docs/design.md §4.10): both matches of class ``c`` → vote ``{c}``; classes ``c1 ≠ c2`` →
    vote ``{c1, c2}``; no usable match (``-1`` in either column, e.g. the ratio test failed)
    → vote ``Ω``. A sensor with no feature point gives the vacuous mass (no evidence).

    **Few points** (thesis: not available; our choice, docs/design.md §4.10): with
    ``prior_weight`` W > 0 the votes are normalised by N + W instead of N and Ω receives the
    remaining W / (N + W), as if W extra points had voted for Ω. This is the mapping from
    evidence counts r to a belief function of Jøsang & Elouedi (2007, "Interpreting belief
    functions as Dirichlet distributions", docs/design.md §9 D11): m = r / (W + N) and
    m(Ω) = W / (W + N), W = 2 their non-informative prior weight; it equals Shafer
    discounting of the normalised votes with reliability N / (N + W). A hundred points (a
    printed object) lose 2 % of their mass to Ω, three points (a textureless one) 40 %, and
    N → 0 tends continuously to the vacuous mass. W = 0 is our reading of the thesis's
    plain normalisation, under which a single point is a certain answer.

    Parameters
    ----------
    best_two_classes : array_like of int, shape (..., N, 2)
        Class indices (into ``frame.labels``) of the two nearest training descriptors of each
        of the ``N`` query descriptors; ``-1`` = no match. Leading dimensions are a batch
        (e.g. several test views at once, all with the same ``N``).
    frame : Frame
        The object classes.
    prior_weight : float ≥ 0
        W, the number of pseudo-votes for Ω (0: the votes normalised by N alone).

    Returns
    -------
    MassFunction
        Batch shape ``best_two_classes.shape[:-2]``.
    """
    if not isinstance(frame, Frame):
        raise TypeError(f"frame: expected a belief.Frame, got {type(frame).__name__}")
    if not is_real_number(prior_weight):
        raise TypeError(f"prior_weight: expected a number ≥ 0, got {type(prior_weight).__name__}")
    if not (np.isfinite(prior_weight) and prior_weight >= 0):
        raise ValueError(f"prior_weight: expected a finite number ≥ 0, got {prior_weight!r}")
    votes = np.asarray(best_two_classes)
    if votes.ndim < 2 or votes.shape[-1] != 2:
        raise ValueError(f"best_two_classes: expected shape (..., N, 2), got shape {votes.shape}")
    if votes.size and not np.issubdtype(votes.dtype, np.integer):
        raise TypeError(f"best_two_classes: expected integer class indices, got {votes.dtype}")
    votes = votes.astype(np.int64, copy=False)
    if votes.size and (votes.min() < -1 or votes.max() >= frame.n):
        raise ValueError(
            f"best_two_classes: class indices must lie in [-1, {frame.n - 1}] "
            f"(frame of {frame.n} labels), got range [{votes.min()}, {votes.max()}]"
        )
    n_points = votes.shape[-2]
    batch = votes.shape[:-2]
    if n_points == 0:
        return frame.vacuous(batch)
    no_match = (votes < 0).any(axis=-1)
    safe = np.where(votes < 0, 0, votes)
    masks = (np.uint32(1) << safe[..., 0].astype(np.uint32)) | (
        np.uint32(1) << safe[..., 1].astype(np.uint32)
    )
    masks = np.where(no_match, np.uint32(frame.omega), masks).astype(np.uint32)
    total = n_points + float(prior_weight)
    weights = np.full(masks.shape, 1.0 / total)
    if prior_weight > 0:  # the W pseudo-votes for Ω, one extra focal element
        masks = np.concatenate([masks, np.full((*batch, 1), frame.omega, np.uint32)], axis=-1)
        weights = np.concatenate([weights, np.full((*batch, 1), prior_weight / total)], axis=-1)
    return MassFunction(frame, masks, weights, validate=False).simplify()
