"""The whole chapter-3 chain on one multi-camera frame: images → one fused colour.

Thesis §3.3–3.4 on a single frame: per camera the Hough ball detection, its mean colour, the
Sugeno output and its mass; then Shafer discounting, combination and the max-pignistic
decision — the same steps :func:`nao_fusion.studies.colour_fusion.fuse` runs on a whole
observations table, here from the images themselves.

The cameras' steps (Hough, mean colour: :func:`camera_colour`) are independent of one
another, so ``workers`` > 1 runs them in a thread pool (OpenCV releases the GIL in
``HoughCircles``, most of a frame's time); the rest (Sugeno and masses, one call for every
camera; discounting, combination, decision) waits for all of them and sees them in the order
of ``images``, so the result is the sequential one, bit for bit
(``tests/test_white_balance.py``; docs/design.md §4.40).
"""

from __future__ import annotations

import functools
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from nao_fusion.core import belief, colours, masses, rulebases
from nao_fusion.core.fuzzy import SugenoSystem
from nao_fusion.core.scalars import is_whole_number
from nao_fusion.studies.colour_constancy import check_method, estimate_white_balance
from nao_fusion.studies.colour_fusion import combine_sources
from nao_fusion.studies.colour_observations import check_space
from nao_fusion.vision import balls as vision_balls
from nao_fusion.vision.hough_window import find_ball_near

__all__ = ["MAX_WORKERS", "camera_colour", "recognise_frame"]


#: Most worker threads :func:`recognise_frame` accepts (one per camera is all it can use).
MAX_WORKERS = 16


@functools.cache
def _pool(workers: int) -> ThreadPoolExecutor:
    """One persistent pool per size (starting threads for every frame would cost more than
    the colour stages)."""
    return ThreadPoolExecutor(max_workers=workers, thread_name_prefix="recognise_frame")


def _check_workers(workers) -> int:
    if not is_whole_number(workers):
        raise TypeError(f"workers: expected a whole number of threads, got {workers!r}")
    if not 1 <= workers <= MAX_WORKERS:
        raise ValueError(f"workers: expected 1 … {MAX_WORKERS} threads, got {workers}")
    return int(workers)


def camera_colour(
    image, space: str, near=None, white_balance: str = "none", window: bool = True
) -> np.ndarray:
    """One camera's part of a frame before the fuzzy system: its ball's mean colour.

    The ball: the circle of :func:`nao_fusion.vision.balls.find_balls` nearest to ``near``
    (found in a window around it by :func:`nao_fusion.vision.hough_window.find_ball_near`,
    the same circle; ``window=False`` searches the whole image instead), else the largest
    circle. The ``"floor"`` white balance needs every circle (they are left out of the
    floor), so it searches the whole image.

    Returns
    -------
    ndarray (3,)
        The mean colour in ``space`` (:func:`nao_fusion.vision.balls.mean_colour`); NaN where
        no ball is found.
    """
    found = None
    if near is not None and white_balance != "floor" and window:
        ball = find_ball_near(image, near).ball
    else:
        found = vision_balls.find_balls(image)
        ball = None
        if len(found):
            centres, radii = found.centres, found.radii
            if near is not None:
                k = int(np.argmin(np.sum((centres - np.asarray(near)) ** 2, axis=1)))
            else:
                k = int(np.argmax(radii))
            ball = found[k]
    if ball is None:
        return np.full(3, np.nan)
    balance = estimate_white_balance(image, white_balance, found)
    return vision_balls.mean_colour(image, ball, space, white_balance=balance)


def _unstack(m: belief.MassFunction) -> list[belief.MassFunction]:
    """The mass functions of a batch of shape (n,), one source each."""
    return [
        belief.MassFunction(m.frame, m.focal[i], m.mass[i], validate=False)
        for i in range(m.batch_shape[0])
    ]


def recognise_frame(
    images: dict,
    space: str,
    eps: float,
    reliability: dict,
    *,
    rule: str = "dempster",
    system: SugenoSystem | None = None,
    near: dict | None = None,
    white_balance: str = "none",
    workers: int = 1,
    window: bool = True,
) -> dict:
    """The whole chapter-3 chain on one frame of every camera: images → one fused colour.

    Per camera: :func:`nao_fusion.vision.balls.find_balls` → the ball → mean colour
    (:func:`~nao_fusion.vision.balls.mean_colour`, :func:`camera_colour`) → Sugeno y → mass
    (:func:`nao_fusion.core.masses.from_fuzzy_output`); then Shafer discounting by
    ``reliability``, combination by ``rule`` and the max-pignistic decision.

    Which detection is "the ball": the one nearest to ``near[camera]`` (a pixel position,
    e.g. where the ball was in the previous frame), else the largest circle. With a hint the
    Hough transform runs in a window around it when that provably gives the same circle
    (:mod:`nao_fusion.vision.hough_window`, docs/design.md §4.40). Thesis: the scenes of chapter 3
    hold the ball the robot was asked for; how detections are associated across cameras is
    not available; our choice for a single frame: one ball per camera, chosen as above. A
    camera that finds no ball contributes the vacuous mass.

    Parameters
    ----------
    images : dict
        Camera → RGB uint8 image (H, W, 3).
    space : {"hsv", "lab"}
    eps : float
    reliability : dict
        Camera → reliability in [0, 1].
    rule : str
        Combination rule of :func:`nao_fusion.core.belief.combine`.
    system : SugenoSystem, optional
        Default the shipped rule base of ``space``.
    near : dict, optional
        Camera → (x, y) pixel hint.
    white_balance : {"none", "grey_world", "floor"}
        Each camera's white balance before the fuzzy system
        (:func:`nao_fusion.studies.colour_constancy.estimate_white_balance`, estimated on
        that camera's image, the balls found left out of the floor); detection is not
        affected. Default none: the colours as the cameras deliver them (docs/design.md
        §4.38).
    workers : int
        Threads for the cameras' steps (1: one after the other, in this thread). The result
        does not depend on it. With more than one, set ``cv2.setNumThreads(1)`` so that
        OpenCV's own threads do not compete with the pool's (the benchmark does).
    window : bool
        With a hint, run the Hough transform in a window around it (default; the same circle
        as the whole image's) or on the whole image (False: slower, for comparison).

    Returns
    -------
    dict
        ``y`` (camera → Sugeno output, NaN if no ball), ``decision`` (colour term or
        ``None``), ``betp`` (ndarray (9,)), ``conflict``.

    Raises
    ------
    ValueError, TypeError
        An unknown space or white balance, a bad number of workers (naming the argument).
    """
    system = system or rulebases.load(check_space(space))
    check_method(white_balance)
    workers = _check_workers(workers)
    frame = masses.colour_frame()
    cams = list(images)
    hints = [None if near is None else near.get(cam) for cam in cams]
    if not isinstance(window, bool):
        raise TypeError(f"window: expected True or False, got {window!r}")
    n = len(cams)
    args = ([images[c] for c in cams], [space] * n, hints, [white_balance] * n, [window] * n)
    if workers > 1 and len(cams) > 1:
        measured = list(_pool(workers).map(camera_colour, *args))
    else:
        measured = list(map(camera_colour, *args))
    # one Sugeno evaluation and one batch of masses for every camera: the same numbers as
    # one camera at a time (both are elementwise; SugenoSystem.evaluate whatever the batch)
    mean = np.array(measured, dtype=np.float64).reshape(len(cams), 3)
    seen = np.isfinite(mean).all(axis=1)
    outputs = np.full(len(cams), np.nan)
    if seen.any():
        outputs[seen] = system.evaluate(mean[seen])
    y = {c: float(v) for c, v in zip(cams, outputs, strict=True)}
    per_camera = _unstack(masses.from_fuzzy_output(outputs, eps, frame))
    discounted = belief.discount(per_camera, [float(reliability[c]) for c in cams])
    fused = combine_sources(discounted, rule)
    choice = int(belief.decide(fused, "pignistic", ties="reject"))
    return {
        "y": y,
        "decision": colours.COLOURS[choice] if choice >= 0 else None,
        "betp": fused.pignistic(),
        "conflict": float(belief.conflict(discounted)),
    }
