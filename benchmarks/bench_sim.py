"""Rendering and ball-detection timings: our pipeline against the bare library calls.

Rows: pybullet's bare ``getCameraImage`` (TinyRenderer, 640×480, the floor of any pybullet
pipeline) against our :func:`nao_fusion.sim.scenes.raster` and full :func:`render` (sensor
pipeline included); ``cv2.HoughCircles`` with the textbook recipe (HOUGH_GRADIENT on the grey
image, OpenCV tutorial parameters) against our :func:`find_balls` (HOUGH_GRADIENT_ALT on
saturation), with the recall of each on the same rendered frames; and :func:`mean_colour`.
"""

from __future__ import annotations

import time

import cv2
import numpy as np
import pandas as pd


def _time(fn, repeat: int) -> float:
    fn()
    t0 = time.perf_counter()
    for _ in range(repeat):
        fn()
    return (time.perf_counter() - t0) / repeat


def main(quick: bool = False) -> pd.DataFrame:
    import pybullet as p

    from nao_fusion.core import colours
    from nao_fusion.sim import cameras, lighting, scenes
    from nao_fusion.vision import balls as vb

    repeat = 2 if quick else 5
    n_scenes = 2 if quick else 6
    rng = np.random.default_rng(0)
    scene_list = [
        scenes.ball_scene(rng, colours.COLOURS, lighting.LIGHTINGS[name], 1.4 + 0.4 * (k % 3))
        for k, name in enumerate(["daylight", "tungsten", "tungsten_dim"] * (n_scenes // 3 + 1))
    ][:n_scenes]
    cam = cameras.NAO_TOP.looking_at(scenes.scene_centroid(scene_list[0]))
    scene = scene_list[0]
    client, _ = scenes._WORLD.ensure(scene)
    k = cam.intrinsics

    def bare():
        client.getCameraImage(
            k.width,
            k.height,
            cam.view_matrix(),
            cam.projection_matrix(),
            renderer=p.ER_TINY_RENDERER,
        )

    rows = []
    t_bare = _time(bare, repeat)
    rows.append(("pybullet getCameraImage (TinyRenderer, 640×480)", t_bare, np.nan))
    rows.append(
        (
            "scenes.raster (radiance, depth m, segmentation)",
            _time(lambda: scenes.raster(scene, cam), repeat),
            np.nan,
        )
    )
    rows.append(
        (
            "scenes.render (NAO sensor pipeline)",
            _time(lambda: scenes.render(scene, cam, 0), repeat),
            np.nan,
        )
    )

    frames = [
        scenes.render(s, cameras.NAO_TOP.looking_at(scenes.scene_centroid(s)), i)
        for i, s in enumerate(scene_list)
    ]

    def textbook(img):
        grey = cv2.medianBlur(cv2.cvtColor(img, cv2.COLOR_RGB2GRAY), 5)
        c = cv2.HoughCircles(
            grey, cv2.HOUGH_GRADIENT, 1, 20, param1=50, param2=30, minRadius=0, maxRadius=0
        )
        c = np.zeros((0, 3)) if c is None else c[0]
        return vb.Detections(c[:, :2].astype(float), c[:, 2].astype(float))

    for label, fn in (
        ("cv2.HoughCircles textbook (grey, HOUGH_GRADIENT)", textbook),
        ("vision.find_balls (saturation, HOUGH_GRADIENT_ALT)", vb.find_balls),
    ):
        t = np.mean([_time(lambda f=f, fn=fn: fn(f.image), max(1, repeat // 2)) for f in frames])
        tp = n = 0
        for f in frames:
            vis = f.truth[f.truth["visible"]]
            m = vb.match_detections(fn(f.image), vis[["centre_x", "centre_y"]], vis["radius_px"])
            tp += int((m >= 0).sum())
            n += len(vis)
        rows.append((label, t, tp / n))
    f0 = frames[0]
    ball = tuple(f0.truth[["centre_x", "centre_y", "radius_px"]].iloc[0])
    rows.append(
        (
            "vision.mean_colour (one ball, HSV)",
            _time(lambda: vb.mean_colour(f0.image, ball, "hsv"), repeat * 10),
            np.nan,
        )
    )
    table = pd.DataFrame(rows, columns=["step", "seconds", "recall"])
    table["ratio_vs_bare_render"] = table["seconds"] / t_bare
    return table


if __name__ == "__main__":
    print(main(quick=True).to_string(index=False))
