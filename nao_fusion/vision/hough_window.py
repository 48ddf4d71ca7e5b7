"""The ball nearest to a hint, found by the Hough transform in a window around the hint.

A tracker knows roughly where the ball was: :func:`find_ball_near` returns **the circle of**
:func:`nao_fusion.vision.balls.find_balls` **nearest to the hint** — the same circle, bit for
bit — while running OpenCV's ``HOUGH_GRADIENT_ALT``, most of the cost of a frame, on a window of
the frame only (about a third of a 640×480 frame; docs/design.md §4.40).
Thesis: not available (the thesis runs the Hough transform on the whole image, §2.1.2).

Why the window gives the whole frame's circle
---------------------------------------------
``HOUGH_GRADIENT_ALT`` (OpenCV ``imgproc/src/hough.cpp``) uses nothing of the image but its
Canny edges (Scharr gradients, thresholds ``param1``/2 and ``param1``, L2 norm), their
gradients and the image size; a circle with centre c depends only on

* the accumulator around c: rays cast from every edge pixel along its gradient, from
  ``min_radius`` to ``max_radius`` — edge pixels within ``max_radius`` + 3 px of the cells
  of c's local-maximum test (a dilation of ``ceil(min_dist)`` steps: ``ceil(min_dist)·√2``
  + 3 px around c);
* the edge pixels within ``max_radius`` of c, in the order of their connected components
  (each traversed depth first from its first pixel in raster order);
* the final merge of circles of similar area whose centres lie within 0.1·(r₁ + r₂) of
  each other — counted here for chains of up to :data:`MERGE_HOPS` merges from a circle of
  radius :data:`WINDOW_RADIUS_PX` (or the circle's own, if larger). This bound is assumed,
  not proved; the comparisons below back it.

Hence :func:`influence_radius` D. The frame's blurred channel and Canny edges are computed
first (their cost is paid once; the Hough transform is the rest); the window is the square of
half-side ρ = D + :data:`MAX_OFFSET_PX` around the hint, grown to hold whole every edge
component of the frame with a pixel in that square, plus a margin of 4 px. The Hough
transform runs on the window cut out of the frame's blurred channel (the same values); its
answer is used only if

* the window's own Canny edges equal the frame's on those components, on the pixels around
  them and in the square (a cut side changes Scharr's gradients in its outer row and the
  hysteresis of components it cuts, away from all three): the transform inside then saw the
  frame's edges, gradients and whole components within ρ of the hint;
* the nearest circle lies within :data:`MAX_OFFSET_PX` of the hint, its own reach fits in ρ
  (so every circle of the frame as near to the hint was computed exactly and is in the
  window's list) and no other circle is exactly as near (OpenCV's order of equal circles is
  not kept);
* ``dp`` is 1, and the window is at least 2·``max_radius`` wide and high (OpenCV caps the
  radius at half the image's smaller side);

and otherwise the whole frame's Hough transform runs (on the blurred channel already
computed). ``tests/test_hough_window.py`` compares the two on every ball of ``balls_quick``
and on random scenes, ``tools/check_hough_window.py`` on every ball of ``balls``
(docs/design.md §4.40).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import NamedTuple

import cv2
import numpy as np

from nao_fusion.vision.balls import (
    Ball,
    _check_image,
    check_hough_params,
    hough_circles,
    hough_input,
)

__all__ = [
    "MAX_OFFSET_PX",
    "MERGE_HOPS",
    "WINDOW_RADIUS_PX",
    "WindowResult",
    "canny_edges",
    "find_ball_near",
    "influence_radius",
]

#: Farthest (pixels) the circle may lie from the hint for the window's answer to be used.
MAX_OFFSET_PX = 12.0

#: Chains of circle merges (OpenCV's final merge of near-equal circles) the window allows for.
MERGE_HOPS = 3

#: Margin (pixels) between the square or a whole edge component and the window's side: more
#: than the two outer rows and columns of a cut side whose edges Scharr's 3 × 3 kernel (the
#: outer one) and non-maximum suppression (the next) see differently from the frame's.
_MARGIN = 4

#: The window is not used when it would cover more than this share of the frame.
_MAX_SHARE = 0.7


def canny_edges(chan: np.ndarray, param1: float) -> np.ndarray:
    """The Canny edges ``HOUGH_GRADIENT_ALT`` computes inside, (H, W) uint8 (255 = edge).

    Scharr derivatives (int16), thresholds ``max(param1, 1)``/2 and ``max(param1, 1)``, L2
    gradient norm — the calls of OpenCV's ``HoughCirclesAlt``.
    """
    t = max(float(param1), 1.0)
    dx = cv2.Scharr(chan, cv2.CV_16S, 1, 0)
    dy = cv2.Scharr(chan, cv2.CV_16S, 0, 1)
    return cv2.Canny(dx, dy, t / 2, t, L2gradient=True)


#: OpenCV's final merge of two circles (``HoughCirclesAlt``): centres within
#: ``sqrt(_MERGE_DIST) · (r₁ + r₂)`` and ``|r₁² − r₂²| < (r₁² + r₂² + _MERGE_AREA_OFFSET) ·
#: _MERGE_AREA_EPS``.
_MERGE_DIST = 0.01
_MERGE_AREA_OFFSET = 4000.0
_MERGE_AREA_EPS = 0.075

#: The window is drawn for circles up to this radius (pixels); a larger one found in it is
#: checked against its own, longer reach.
WINDOW_RADIUS_PX = 32.0


def _merge_reach(radius: float, max_radius: float) -> float:
    """How far :data:`MERGE_HOPS` merges can carry a circle of ``radius`` (pixels).

    Each merge joins circles of similar area (so the partner's radius is at most
    sqrt((1 + eps)·r² + eps·offset) / (1 − eps), capped at ``max_radius``) whose centres lie
    within 0.1·(r₁ + r₂).
    """
    eps, offset, step = _MERGE_AREA_EPS, _MERGE_AREA_OFFSET, math.sqrt(_MERGE_DIST)
    r, total = float(radius), 0.0
    for _ in range(MERGE_HOPS):
        partner = min(math.sqrt(((1 + eps) * r * r + eps * offset) / (1 - eps)), max_radius)
        total += step * (r + partner)
        r = partner
    return total


def influence_radius(params: Mapping, radius: float | None = None) -> float:
    """D (pixels): how far from a circle's centre the edges can change that circle.

    ``params`` are checked Hough parameters (:func:`nao_fusion.vision.balls.check_hough_params`);
    ``radius`` the circle's (default ``max_radius``, the bound for any circle). Rays reach
    ``max_radius`` + 3 px (fixed-point steps, bilinear votes); the local-maximum test looks
    ``ceil(min_dist)·√2`` + 3 px around the centre (dilation, the cell below, a short run of
    equal cells); :data:`MERGE_HOPS` merges carry it :func:`_merge_reach` further.
    """
    max_r = float(params["max_radius"])
    steps = max(math.ceil(float(params["min_dist"]) / float(params["dp"])), 1)
    r = max_r if radius is None else min(float(radius), max_r)
    return _merge_reach(r, max_r) + (max_r + 3.0) + (steps * math.sqrt(2.0) + 3.0)


class WindowResult(NamedTuple):
    """What :func:`find_ball_near` found."""

    #: The circle of the whole image's :func:`~nao_fusion.vision.balls.find_balls` nearest
    #: to the hint, or None if it finds none.
    ball: Ball | None
    #: The window (x0, y0, x1, y1) whose Hough transform gave it, or None where the whole
    #: image was searched.
    window: tuple[int, int, int, int] | None


def _nearest(detections, hint: np.ndarray) -> tuple[int | None, float, bool]:
    """(index of the nearest circle or None, its distance, whether another is as near)."""
    if not len(detections):
        return None, math.inf, False
    d2 = np.sum((detections.centres - hint) ** 2, axis=1)
    k = int(np.argmin(d2))
    return k, float(np.sqrt(d2[k])), bool(np.count_nonzero(d2 == d2[k]) > 1)


def _check_hint(near) -> np.ndarray:
    try:
        hint = np.asarray(near, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"near: expected an (x, y) pixel position, got {near!r}") from None
    if hint.shape != (2,) or not np.isfinite(hint).all():
        raise ValueError(f"near: expected a finite (x, y) pixel position, got {near!r}")
    return hint


def _square(hint: np.ndarray, rho: float) -> tuple[int, int, int, int]:
    """(x0, y0, x1, y1) of the pixels within ``rho`` of ``hint`` along each axis."""
    return (
        math.floor(hint[0] - rho),
        math.floor(hint[1] - rho),
        math.ceil(hint[0] + rho) + 1,
        math.ceil(hint[1] + rho) + 1,
    )


def _clip(box, shape) -> tuple[int, int, int, int]:
    h, w = shape
    return max(box[0], 0), max(box[1], 0), min(box[2], w), min(box[3], h)


def _components(edges: np.ndarray):
    """The edge pixels and their 8-connected components: (ys, xs, labels, count).

    Labels start at 0; OpenCV labels the box around the edge pixels only.
    """
    points = cv2.findNonZero(edges)
    if points is None:
        empty = np.zeros(0, np.int64)
        return empty, empty, empty, 0
    xy = points.reshape(-1, 2).astype(np.int64)  # (x, y), row by row
    xs, ys = xy[:, 0], xy[:, 1]
    x, y, bw, bh = cv2.boundingRect(points)
    count, labels = cv2.connectedComponents(edges[y : y + bh, x : x + bw], connectivity=8)
    return ys, xs, labels[ys - y, xs - x].astype(np.int64) - 1, int(count) - 1


def _near_components(edges: np.ndarray, square):
    """The frame's edge components with a pixel in ``square`` (whole).

    Returns
    -------
    (ys, xs) of their pixels, and their bounding box (x0, y0, x1, y1), or None if there is
    none.
    """
    ys, xs, labels, count = _components(edges)
    inside = (xs >= square[0]) & (xs < square[2]) & (ys >= square[1]) & (ys < square[3])
    if not inside.any():
        return ys[:0], xs[:0], None
    near = np.zeros(count, bool)
    near[labels[inside]] = True
    pick = near[labels]
    ys, xs = ys[pick], xs[pick]
    return ys, xs, (int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1)


def _window(square, extent, shape) -> tuple[int, int, int, int]:
    """The square, grown to hold ``extent`` (the near components' box, or None), a margin of
    :data:`_MARGIN` around both, clipped to the frame."""
    x0, y0, x1, y1 = square
    if extent is not None:
        x0, y0 = min(x0, extent[0]), min(y0, extent[1])
        x1, y1 = max(x1, extent[2]), max(y1, extent[3])
    return _clip((x0 - _MARGIN, y0 - _MARGIN, x1 + _MARGIN, y1 + _MARGIN), shape)


def _same_near_edges(window_edges: np.ndarray, frame_edges: np.ndarray, near, square, box):
    """The window's Canny edges equal the frame's on the near components, the pixels around
    them and the square: the Hough transform of the window then sees the near components
    whole, nothing attached to them, and nothing else within the square."""
    differ = window_edges != frame_edges
    x0, y0, _, _ = box
    inside = differ[
        max(square[1] - y0, 0) : max(square[3] - y0, 0),
        max(square[0] - x0, 0) : max(square[2] - x0, 0),
    ]
    if inside.any():
        return False
    around = cv2.dilate(near.view(np.uint8), np.ones((3, 3), np.uint8)).view(bool)
    return not bool((differ & around).any())


def find_ball_near(image, near, *, order: str = "rgb", **params) -> WindowResult:
    """The circle of ``find_balls(image, **params)`` nearest to ``near``, from a window.

    Parameters
    ----------
    image : ndarray (H, W, 3) uint8
    near : (x, y)
        The hint, in pixels (e.g. where the ball was in the previous frame).
    order : {"rgb", "bgr"}
    **params
        Hough parameters (:data:`nao_fusion.vision.balls.HOUGH_DEFAULTS` overridden).

    Returns
    -------
    WindowResult
        ``ball``: the nearest circle of the whole frame's :func:`find_balls` (None if it finds
        none) — its first one in OpenCV's order among equally near ones; ``window``: the
        window whose Hough transform gave it, or None where the whole frame was searched
        (see the module docstring for when).

    Raises
    ------
    ValueError, TypeError
        A bad image, hint or Hough parameter (naming the argument).

    Examples
    --------
    >>> img = np.full((480, 640, 3), 128, np.uint8)
    >>> _ = cv2.circle(img, (320, 240), 20, (200, 30, 30), -1)
    >>> found = find_ball_near(img, (322, 238))
    >>> [round(v) for v in found.ball], found.window is not None
    ([320, 240, 20], True)
    """
    img = _check_image(image)
    hint = _check_hint(near)
    p = check_hough_params(params)
    chan = hough_input(img, p, order=order)
    h, w = chan.shape
    max_r = min(float(p["max_radius"]), min(h, w) * 0.5)
    if p["dp"] == 1.0 and max_r == float(p["max_radius"]):
        edges = canny_edges(chan, p["param1"])
        rho = influence_radius(p, WINDOW_RADIUS_PX) + MAX_OFFSET_PX
        square = _square(hint, rho)
        near_ys, near_xs, extent = _near_components(edges, square)
        box = _window(square, extent, (h, w))
        x0, y0, x1, y1 = box
        wide = min(x1 - x0, y1 - y0) >= 2 * max_r
        small = (x1 - x0) * (y1 - y0) <= _MAX_SHARE * h * w
        if wide and small:
            part = np.ascontiguousarray(chan[y0:y1, x0:x1])
            near = np.zeros(part.shape, bool)
            near[near_ys - y0, near_xs - x0] = True
            same = _same_near_edges(
                canny_edges(part, p["param1"]), edges[y0:y1, x0:x1], near, square, box
            )
            if same:
                found = hough_circles(part, p, offset=(x0, y0))
                k, distance, tie = _nearest(found, hint)
                # every circle of the frame as near as this one lies where the window is exact
                reach = distance + influence_radius(p, found.radii[k]) if k is not None else 0
                if k is not None and distance <= MAX_OFFSET_PX and reach <= rho and not tie:
                    return WindowResult(found[k], box)
    found = hough_circles(chan, p)
    k, _, _ = _nearest(found, hint)
    return WindowResult(None if k is None else found[k], None)
