"""Figures of the simulated rig for notebook 01 (thesis Figs 3.12 and 3.15 in spirit).

* :func:`rig_layout_figure` — the rig seen from above: cameras, their fields of view, balls.
* :func:`rig_figure` — the same ball seen at the same moment by every camera of the rig under
  two lightings, with the Hough circle and the mean HSV / Lab written under each view.
* :func:`colour_spread_figure` — how the mean HSV and Lab of one ball colour spread across
  cameras and lightings in a dataset table (the uncertainty the thesis fights);
  :func:`colour_spread_table` gives the same spread as numbers.

Call :func:`nao_fusion.plotting.style.use_style` first; every function returns the figure.
"""

from __future__ import annotations

from dataclasses import replace

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.patches import Circle, Polygon

from nao_fusion.core import colours
from nao_fusion.sim import cameras as _cameras
from nao_fusion.sim import scenes as _scenes
from nao_fusion.sim.lighting import LIGHTINGS

__all__ = [
    "colour_spread_figure",
    "colour_spread_table",
    "rig_figure",
    "rig_layout_figure",
    "rig_scene",
]

_MARKERS = {"nao": "o", "ip": "s", "webcam": "^", "xtion": "D"}


def rig_scene(colour: str = "red", distance_m: float = 1.6, seed: int = 0) -> _scenes.Scene:
    """A scene for the rig figures: a ``colour`` ball in the middle, two other balls beside it.

    The neighbours are blue and yellow (or purple and green when ``colour`` is one of those).
    """
    colours.colour_index(colour)
    others = [c for c in ("blue", "yellow", "purple", "green") if c != colour][:2]
    rng = np.random.default_rng(seed)
    scene = _scenes.ball_scene(
        rng, (others[0], colour, others[1]), LIGHTINGS["daylight"], distance_m, jitter_m=0.0
    )
    balls = list(scene.balls)
    # put the chosen colour in the middle slot, deterministically
    xs = sorted(balls, key=lambda b: b.position[1])
    middle = next(b for b in balls if b.colour == colour)
    if middle is not xs[1]:
        a, b = middle.position, xs[1].position
        balls = [
            replace(x, position=b) if x is middle else replace(x, position=a) if x is xs[1] else x
            for x in balls
        ]
    return replace(scene, balls=tuple(balls), scene_id=f"rig_{colour}")


def rig_layout_figure(
    rig: _cameras.Rig | None = None, scene: _scenes.Scene | None = None, *, ax=None
):
    """Top view of a rig: camera positions, horizontal fields of view, balls, distractors.

    Parameters
    ----------
    rig : Rig, default :func:`~nao_fusion.sim.cameras.rig_chapter3` aimed at the balls
    scene : Scene, default :func:`rig_scene`
    ax : matplotlib Axes, optional
    """
    scene = rig_scene() if scene is None else scene
    if not isinstance(scene, _scenes.Scene):
        raise TypeError(f"scene: expected a Scene, got {type(scene).__name__}")
    if rig is None:
        rig = _cameras.rig_chapter3().aimed_at(_scenes.scene_centroid(scene))
    if not isinstance(rig, _cameras.Rig):
        raise TypeError(f"rig: expected a Rig, got {type(rig).__name__}")
    if ax is None:
        fig, ax = plt.subplots(figsize=(6.0, 4.2))
    else:
        fig = ax.figure
    reach = 3.2
    for k, cam in enumerate(rig.cameras):
        pos = np.asarray(cam.pose.position)
        fwd = np.subtract(cam.pose.target, pos)[:2]
        yaw = np.arctan2(fwd[1], fwd[0])
        half = np.radians(cam.intrinsics.hfov_deg / 2)
        wedge = [pos[:2]] + [
            pos[:2] + reach * np.array([np.cos(yaw + s * half), np.sin(yaw + s * half)])
            for s in (-1, 1)
        ]
        col = f"C{k}"
        ax.add_patch(Polygon(wedge, closed=True, alpha=0.12, color=col))
        ax.plot(
            *pos[:2],
            _MARKERS.get(cam.name, "o"),
            color=col,
            ms=9,
            label=f"{cam.name} (h = {pos[2]:.2f} m, {cam.intrinsics.hfov_deg:.0f}° H-FOV)",
        )
    for ball in scene.balls:
        ax.add_patch(Circle(ball.position, ball.radius * 1.6, color=ball.albedo, ec="k", lw=0.5))
    for box in scene.distractors:
        ax.add_patch(
            Circle(
                box.position,
                max(box.size[:2]) / 2,
                color=box.albedo_srgb,
                alpha=0.6,
                ec="k",
                lw=0.5,
            )
        )
    ax.set_aspect("equal")
    ax.set_xlim(-0.6, max(b.position[0] for b in scene.balls) + 1.6)
    ax.set_ylim(-1.6, 1.6)
    ax.set_xlabel("x (m), forward from the robot")
    ax.set_ylabel("y (m), robot's left")
    ax.set_title(f"Rig '{rig.name}' seen from above (balls drawn ×1.6)")
    ax.legend(loc="lower right", fontsize=8)
    return fig


def _views(scene, rig, lighting_names, seed):
    from nao_fusion.vision import balls as vb

    out = []
    for li, lname in enumerate(lighting_names):
        sc = replace(scene, lighting=LIGHTINGS[lname])
        frames = _scenes.render_rig(sc, rig, np.random.SeedSequence(seed, spawn_key=(li,)))
        for cam, frame in frames.items():
            det = vb.find_balls(frame.image)
            out.append((lname, cam, frame, det))
    return out


def rig_figure(
    colour: str = "red",
    lightings: tuple[str, ...] = ("daylight", "tungsten"),
    *,
    rig: _cameras.Rig | None = None,
    scene: _scenes.Scene | None = None,
    distance_m: float = 1.6,
    seed: int = 0,
    zoom: bool = True,
):
    """The same ball seen at the same moment by every camera of a rig, under several lightings.

    One row per lighting, one column per camera. With ``zoom`` each panel is a crop centred
    on the ``colour`` ball (3.5 radii around it); the Hough circle found by
    :func:`nao_fusion.vision.balls.find_balls` is drawn in white, and the mean HSV / Lab of
    the ball (:func:`~nao_fusion.vision.balls.mean_colour` inside that circle, or inside the
    true circle if the ball was missed) is written under the view.

    Parameters
    ----------
    colour : str
        The ball to look at.
    lightings : tuple of str
        Names in :data:`nao_fusion.sim.lighting.LIGHTINGS`.
    rig, scene : optional
        Defaults: :func:`rig_scene` and the chapter-3 rig aimed at the balls.
    distance_m, seed : for the default scene and the sensor noise.
    zoom : bool
        Crop around the ball (True) or show the full 640×480 image.
    """
    from nao_fusion.vision import balls as vb

    for name in lightings:
        if name not in LIGHTINGS:
            raise ValueError(f"lightings: unknown {name!r}; expected names in {sorted(LIGHTINGS)}")
    scene = scene or rig_scene(colour, distance_m, seed)
    target = [b.colour for b in scene.balls].index(colour)
    rig = rig or _cameras.rig_chapter3().aimed_at(_scenes.scene_centroid(scene))
    views = _views(scene, rig, lightings, seed)
    n_cam = len(rig.cameras)
    fig, axes = plt.subplots(
        len(lightings), n_cam, figsize=(3.3 * n_cam, 3.3 * len(lightings)), squeeze=False
    )
    for k, (lname, cam, frame, det) in enumerate(views):
        ax = axes[k // n_cam, k % n_cam]
        truth = frame.truth.iloc[target]
        tx, ty, tr = truth.centre_x, truth.centre_y, truth.radius_px
        match = vb.match_detections(det, [[tx, ty]], [tr])[0]
        circle = det[match] if match >= 0 else vb.Ball(tx, ty, tr)
        hsv = vb.mean_colour(frame.image, circle, "hsv")
        lab = vb.mean_colour(frame.image, circle, "lab")
        ax.imshow(frame.image, interpolation="nearest")
        ax.add_patch(
            Circle(
                (circle.x, circle.y),
                circle.r,
                fill=False,
                ec="w",
                ls="-" if match >= 0 else ":",
                lw=1.2,
            )
        )
        if zoom:
            half = 3.5 * tr
            ax.set_xlim(tx - half, tx + half)
            ax.set_ylim(ty + half, ty - half)
        light = LIGHTINGS[lname]
        ax.set_title(
            f"{cam} · {lname} ({light.temperature_k:.0f} K, ×{light.strength:g})", fontsize=9
        )
        ax.set_xlabel(
            f"HSV ({round(hsv[0]) % 360}°, {hsv[1]:.2f}, {hsv[2]:.2f})\n"
            f"Lab ({lab[0]:.0f}, {lab[1]:+.0f}, {lab[2]:+.0f})"
            + ("" if match >= 0 else "  [missed: true circle]"),
            fontsize=8,
        )
        ax.set_xticks([])
        ax.set_yticks([])
        ax.grid(False)
    fig.suptitle(f"A {colour} ball seen at the same moment by {n_cam} cameras", fontsize=11)
    fig.tight_layout()
    return fig


def colour_spread_figure(table: pd.DataFrame, colour: str = "red", *, measured: str = "detected"):
    """Spread of the mean HSV and Lab of one ball colour across cameras and lightings.

    Parameters
    ----------
    table : pandas.DataFrame
        A ``balls`` dataset table (:func:`nao_fusion.data.registry.load_table`).
    colour : str
        True colour of the balls shown.
    measured : {"detected", "true"}
        Mean colour inside the detected circle (``hsv_h`` …) or the true circle
        (``true_hsv_h`` …).

    Returns
    -------
    matplotlib.figure.Figure
        Left: hue (degrees, unwrapped around the circular mean) against saturation; right:
        the a*b* plane. Marker = camera, colour = lighting temperature (K).
    """
    colours.colour_index(colour)
    if measured not in ("detected", "true"):
        raise ValueError(f"measured: expected 'detected' or 'true', got {measured!r}")
    prefix = "" if measured == "detected" else "true_"
    need = {
        "colour",
        "camera",
        "temperature_k",
        *(prefix + c for c in ("hsv_h", "hsv_s", "lab_a", "lab_b")),
    }
    missing = need - set(table.columns)
    if missing:
        raise ValueError(f"table: missing column(s) {sorted(missing)}")
    rows = table[(table["colour"] == colour)].dropna(subset=[prefix + "hsv_h"])
    if rows.empty:
        raise ValueError(f"table: no measured rows for colour {colour!r}")
    h = rows[prefix + "hsv_h"].to_numpy()
    centre = (colours.circular_mean_hue(h) + 180) % 360 - 180  # in [-180, 180): red near 0°
    h_unwrapped = (h - centre + 180) % 360 - 180 + centre
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9.5, 4.0))
    norm = plt.Normalize(2700, 6500)
    cmap = plt.get_cmap("coolwarm_r")
    for cam, grp in rows.groupby("camera", sort=True):
        idx = rows.index.get_indexer(grp.index)
        m = _MARKERS.get(cam, "o")
        kw = dict(
            c=grp["temperature_k"],
            cmap=cmap,
            norm=norm,
            marker=m,
            s=22,
            alpha=0.8,
            edgecolors="k",
            linewidths=0.3,
            label=cam,
        )
        sc = a1.scatter(h_unwrapped[idx], grp[prefix + "hsv_s"], **kw)
        a2.scatter(grp[prefix + "lab_a"], grp[prefix + "lab_b"], **kw)
    a1.set_xlabel("mean hue H (degrees)")
    a1.set_ylabel("mean saturation S")
    a1.set_title(f"{colour} balls: HSV")
    a2.set_xlabel("mean a*")
    a2.set_ylabel("mean b*")
    a2.set_title(f"{colour} balls: CIE L*a*b*")
    a2.axhline(0, color="0.6", lw=0.6)
    a2.axvline(0, color="0.6", lw=0.6)
    leg = a1.legend(title="camera", fontsize=8)
    for handle in leg.legend_handles:
        handle.set_facecolor("0.7")
    fig.colorbar(sc, ax=[a1, a2], label="light colour temperature (K)", shrink=0.9)
    return fig


def colour_spread_table(
    table: pd.DataFrame, by=("colour", "camera"), *, measured: str = "detected"
) -> pd.DataFrame:
    """Centre and spread of the measured mean colours, per group.

    Parameters
    ----------
    table : pandas.DataFrame
        A ``balls`` dataset table; rows without a measurement (ball not found) are dropped.
    by : sequence of str
        Grouping columns.
    measured : {"detected", "true"}
        Use the colour inside the detected circle or inside the true circle.

    Returns
    -------
    pandas.DataFrame
        ``by`` columns, ``n``, ``H_mean`` (circular mean, degrees), ``H_std`` (circular
        standard deviation √(−2 ln R), degrees), ``S_mean``, ``S_std``, ``V_mean``, ``L_mean``,
        ``a_mean``, ``b_mean``, ``ab_std`` (root mean squared distance to the mean (a*, b*)).
    """
    if measured not in ("detected", "true"):
        raise ValueError(f"measured: expected 'detected' or 'true', got {measured!r}")
    p = "" if measured == "detected" else "true_"
    cols = [p + c for c in ("hsv_h", "hsv_s", "hsv_v", "lab_l", "lab_a", "lab_b")]
    missing = ({*by, *cols}) - set(table.columns)
    if missing:
        raise ValueError(f"table: missing column(s) {sorted(missing)}")
    rows = []
    for key, grp in table.dropna(subset=cols).groupby(list(by), sort=True):
        h = grp[p + "hsv_h"].to_numpy()
        a, b = grp[p + "lab_a"].to_numpy(), grp[p + "lab_b"].to_numpy()
        rows.append(
            {
                **dict(zip(by, key if isinstance(key, tuple) else (key,), strict=True)),
                "n": len(grp),
                "H_mean": colours.circular_mean_hue(h),
                "H_std": colours.circular_std_hue(h),
                "S_mean": grp[p + "hsv_s"].mean(),
                "S_std": grp[p + "hsv_s"].std(ddof=0),
                "V_mean": grp[p + "hsv_v"].mean(),
                "L_mean": grp[p + "lab_l"].mean(),
                "a_mean": a.mean(),
                "b_mean": b.mean(),
                "ab_std": float(np.sqrt(((a - a.mean()) ** 2 + (b - b.mean()) ** 2).mean())),
            }
        )
    return pd.DataFrame(rows)
