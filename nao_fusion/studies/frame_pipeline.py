"""The whole chapter-3 chain on one multi-camera frame: images → one fused colour.

Thesis §3.3–3.4 on a single frame: per camera the Hough ball detection, its mean colour, the
Sugeno output and its mass; then Shafer discounting, combination and the max-pignistic
decision — the same steps :func:`nao_fusion.studies.colour_fusion.fuse` runs on a whole
observations table, here from the images themselves.
"""

from __future__ import annotations

import numpy as np

from nao_fusion.core import belief, colours, masses, rulebases
from nao_fusion.core.fuzzy import SugenoSystem
from nao_fusion.studies.colour_fusion import combine_sources
from nao_fusion.studies.colour_observations import check_space
from nao_fusion.vision import balls as vision_balls

__all__ = ["recognise_frame"]


def recognise_frame(
    images: dict,
    space: str,
    eps: float,
    reliability: dict,
    *,
    rule: str = "dempster",
    system: SugenoSystem | None = None,
    near: dict | None = None,
) -> dict:
    """The whole chapter-3 chain on one frame of every camera: images → one fused colour.

    Per camera: :func:`nao_fusion.vision.balls.find_balls` → the ball → mean colour
    (:func:`~nao_fusion.vision.balls.mean_colour`) → Sugeno y → mass
    (:func:`nao_fusion.core.masses.from_fuzzy_output`); then Shafer discounting by
    ``reliability``, combination by ``rule`` and the max-pignistic decision.

    Which detection is "the ball": the one nearest to ``near[camera]`` (a pixel position,
    e.g. where the robot is looking), else the largest circle. Thesis: the scenes of chapter 3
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

    Returns
    -------
    dict
        ``y`` (camera → Sugeno output, NaN if no ball), ``decision`` (colour term or
        ``None``), ``betp`` (ndarray (9,)), ``conflict``.
    """
    system = system or rulebases.load(check_space(space))
    frame = masses.colour_frame()
    y, per_camera = {}, []
    for cam, image in images.items():
        found = vision_balls.find_balls(image)
        yc = np.nan
        if len(found):
            centres, radii = found.centres, found.radii
            if near is not None and cam in near:
                k = int(np.argmin(np.sum((centres - np.asarray(near[cam])) ** 2, axis=1)))
            else:
                k = int(np.argmax(radii))
            colour = vision_balls.mean_colour(image, found[k], space)
            if np.all(np.isfinite(colour)):
                yc = float(system.evaluate(colour))
        y[cam] = yc
        per_camera.append(masses.from_fuzzy_output(yc, eps, frame))
    discounted = belief.discount(per_camera, [float(reliability[c]) for c in images])
    fused = combine_sources(discounted, rule)
    choice = int(belief.decide(fused, "pignistic", ties="reject"))
    return {
        "y": y,
        "decision": colours.COLOURS[choice] if choice >= 0 else None,
        "betp": fused.pignistic(),
        "conflict": float(belief.conflict(discounted)),
    }
