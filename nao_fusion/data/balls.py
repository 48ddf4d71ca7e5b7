"""The ``balls`` datasets (chapters 2–3): coloured balls seen by the chapter-3 rig, detected.

Manifests ``data_manifests/balls.toml`` and ``balls_quick.toml`` (generator ``"balls"``),
built and loaded through :mod:`nao_fusion.data.registry`.

For every lighting × distance × replicate, the nine colours are split at random into
scenes of ``balls_per_scene`` balls (:func:`nao_fusion.sim.scenes.ball_scene`); each scene is
rendered by every camera of the rig, aimed at the balls; each image goes through
:func:`nao_fusion.vision.balls.find_balls` and :func:`~nao_fusion.vision.balls.mean_colour`.
Replicates ``0 … calibration_replicates − 1`` form the **calibration** split (tune parameters,
estimate reliabilities), the others the **test** split. Every scene has its own seeds,
``numpy.random.SeedSequence(seed, spawn_key=(1 or 2, scene))``, so the bytes do not depend on
the number of worker processes.

Outputs: ``images/<scene>_<camera>.png`` (RGB as PNG; depth cameras also
``<scene>_<camera>_depth.png``, uint16 millimetres, 0 = invalid), ``balls.csv`` (one row per
camera × scene × ball) and ``frames.csv`` (one row per camera × scene). Columns of
``balls.csv``: scene_id, split, replicate, lighting, temperature_k, strength, distance_m
(nominal), camera, image, ball, colour (truth), true_distance_m, visible, visible_fraction,
true_x, true_y, true_r (pixels), found, det_x, det_y, det_r (NaN when not found), hsv_h,
hsv_s, hsv_v, lab_l, lab_a, lab_b (mean colour inside the *detected* circle, NaN when not
found), true_hsv_h … true_lab_b (the same inside the *true* circle). Columns of
``frames.csv``: the scene columns, camera, image, n_visible, n_detections, n_matched.

:func:`tune_detection` lives here rather than in :mod:`nao_fusion.vision.balls` because it
reads this dataset: its calibration images and the ground truth stored in ``balls.csv``.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd

from nao_fusion.core import colours
from nao_fusion.core.scalars import is_whole_number
from nao_fusion.data import registry

__all__ = [
    "PARAMETERS",
    "TABLES",
    "SceneTask",
    "check",
    "count",
    "generate",
    "plan",
    "scene_rows",
    "tune_detection",
]

#: The tables of a ``balls`` dataset, in :func:`nao_fusion.data.registry.load_table` order.
TABLES = ("balls", "frames")

#: zlib level of the PNG images (part of the recorded bytes).
PNG_COMPRESSION = 3

#: Keys of a ``balls`` manifest's ``[parameters]`` (:func:`check`).
PARAMETERS = (
    "rig",
    "colours",
    "balls_per_scene",
    "lightings",
    "distances_m",
    "replicates",
    "n_distractors",
    "ball_radius_m",
    "hough",
)

#: The rigs a manifest may name (``parameters.rig``).
RIGS = ("chapter3", "chapter4")


@dataclass(frozen=True)
class SceneTask:
    """One scene of the plan: what to place and how to seed it.

    Attributes
    ----------
    index : int
        Position in the plan (part of the scene's seeds).
    scene_id : str
        ``s0000``, ``s0001``, …
    lighting : str
        A key of :data:`nao_fusion.sim.lighting.LIGHTINGS`.
    distance_m : float
        Nominal distance of the balls from the robot (m).
    replicate : int
    split : {"calibration", "test"}
    colours : tuple of str
        The balls' colours.
    seed : int
        The manifest seed.
    parameters : dict
        The manifest's ``[parameters]``.
    """

    index: int
    scene_id: str
    lighting: str
    distance_m: float
    replicate: int
    split: str
    colours: tuple[str, ...]
    seed: int
    parameters: dict


def check(manifest: dict) -> None:
    """Validate a ``balls`` manifest's ``[parameters]`` and ``[split]``.

    Types and ranges of every key of :data:`PARAMETERS` (a non-empty list of known colours
    without repeats, ``balls_per_scene`` dividing their number, non-empty lists of known
    lightings and of distances in [0.5, 4] m, at least one replicate, the Hough parameters as
    :func:`nao_fusion.vision.balls.check_hough_params` accepts them) and
    ``split.calibration_replicates`` in [0, replicates].

    Raises
    ------
    ManifestError
        Naming the key (``parameters.lightings`` …) and what was expected.
    """
    from nao_fusion.sim.lighting import LIGHTINGS
    from nao_fusion.vision import balls as vb

    par = registry.manifest_table(manifest["parameters"], "parameters")
    required = ("balls_per_scene", "lightings", "distances_m", "replicates")
    registry.manifest_keys(par, "parameters", PARAMETERS, required)
    if "rig" in par:
        registry.manifest_str(par["rig"], "parameters.rig", RIGS)
    names = par.get("colours", list(colours.COLOURS))
    names = registry.manifest_list(
        names,
        "parameters.colours",
        lambda v, k: registry.manifest_str(v, k, colours.COLOURS),
        unique=True,
    )
    per_scene = registry.manifest_int(
        par["balls_per_scene"], "parameters.balls_per_scene", minimum=1
    )
    if len(names) % per_scene:
        raise registry.ManifestError(
            f"parameters.balls_per_scene: expected a divisor of the {len(names)} colours, "
            f"got {per_scene}"
        )
    registry.manifest_list(
        par["lightings"],
        "parameters.lightings",
        lambda v, k: registry.manifest_str(v, k, LIGHTINGS),
    )
    registry.manifest_list(
        par["distances_m"],
        "parameters.distances_m",
        lambda v, k: registry.manifest_number(v, k, minimum=0.5, maximum=4.0),
    )
    replicates = registry.manifest_int(par["replicates"], "parameters.replicates", minimum=1)
    if "n_distractors" in par:
        registry.manifest_int(
            par["n_distractors"], "parameters.n_distractors", minimum=0, maximum=20
        )
    if "ball_radius_m" in par:
        registry.manifest_number(
            par["ball_radius_m"], "parameters.ball_radius_m", minimum=0.01, maximum=0.3
        )
    if "hough" in par:
        try:
            vb.check_hough_params(registry.manifest_table(par["hough"], "parameters.hough"))
        except (TypeError, ValueError) as exc:
            raise registry.ManifestError(f"parameters.hough: {exc}") from None
    split = registry.manifest_table(manifest["split"], "split")
    registry.manifest_keys(
        split, "split", ("method", "calibration_replicates"), ("calibration_replicates",)
    )
    if "method" in split:
        registry.manifest_str(split["method"], "split.method", ("replicate",))
    registry.manifest_int(
        split["calibration_replicates"],
        "split.calibration_replicates",
        minimum=0,
        maximum=replicates,
    )


def plan(manifest: dict) -> list[SceneTask]:
    """The scenes of a ``balls`` manifest, in order (:func:`check` first: ``ManifestError``
    on bad parameters)."""
    check(manifest)
    par, split = manifest["parameters"], manifest["split"]
    names = tuple(par.get("colours", colours.COLOURS))
    per_scene = int(par["balls_per_scene"])
    n_cal = int(split["calibration_replicates"])
    rng = np.random.default_rng(np.random.SeedSequence(manifest["seed"], spawn_key=(0,)))
    tasks = []
    for light in par["lightings"]:
        for dist in par["distances_m"]:
            for rep in range(int(par["replicates"])):
                perm = rng.permutation(len(names))
                for k in range(len(names) // per_scene):
                    i = len(tasks)
                    chosen = tuple(names[j] for j in perm[k * per_scene : (k + 1) * per_scene])
                    tasks.append(
                        SceneTask(
                            i,
                            f"s{i:04d}",
                            light,
                            float(dist),
                            rep,
                            "calibration" if rep < n_cal else "test",
                            chosen,
                            int(manifest["seed"]),
                            par,
                        )
                    )
    return tasks


def count(manifest: dict) -> int:
    """Number of scenes of a ``balls`` manifest."""
    return len(plan(manifest))


def _rig(name: str):
    from nao_fusion.sim import cameras

    rigs = {"chapter3": cameras.rig_chapter3, "chapter4": cameras.rig_chapter4}
    if name not in rigs:
        raise registry.DatasetError(f"parameters.rig: expected one of {sorted(rigs)}, got {name!r}")
    return rigs[name]()


def scene_rows(task: SceneTask, out_dir: str) -> tuple[list[dict], list[dict], dict[str, str]]:
    """Render one scene through the rig, detect, measure; write its images into ``out_dir``.

    Returns
    -------
    ball_rows, frame_rows : list of dict
        Its rows of ``balls.csv`` and ``frames.csv``.
    hashes : dict
        File name (relative to ``out_dir``) → ``"sha256:<hex>"`` of each image written.
    """
    import cv2

    from nao_fusion.sim import scenes
    from nao_fusion.sim.lighting import LIGHTINGS
    from nao_fusion.vision import balls as vb

    cv2.setNumThreads(1)
    par = task.parameters
    light = LIGHTINGS[task.lighting]
    scene_rng = np.random.default_rng(np.random.SeedSequence(task.seed, spawn_key=(1, task.index)))
    scene = scenes.ball_scene(
        scene_rng,
        task.colours,
        light,
        task.distance_m,
        n_distractors=int(par.get("n_distractors", 2)),
        radius_m=float(par.get("ball_radius_m", 0.05)),
        scene_id=task.scene_id,
    )
    rig = _rig(par.get("rig", "chapter3")).aimed_at(scenes.scene_centroid(scene))
    frames = scenes.render_rig(
        scene, rig, np.random.SeedSequence(task.seed, spawn_key=(2, task.index))
    )
    hough = dict(par.get("hough", {}))
    base = {
        "scene_id": task.scene_id,
        "split": task.split,
        "replicate": task.replicate,
        "lighting": task.lighting,
        "temperature_k": light.temperature_k,
        "strength": light.strength,
        "distance_m": task.distance_m,
    }
    ball_rows, frame_rows, hashes = [], [], {}
    for cam_name, frame in frames.items():
        rel = f"images/{task.scene_id}_{cam_name}.png"
        files = {rel: registry.encode_png(frame.image, PNG_COMPRESSION)}
        if frame.depth_m is not None:
            mm = np.round(frame.depth_m * 1000.0).astype(np.uint16)
            files[f"images/{task.scene_id}_{cam_name}_depth.png"] = registry.encode_png(
                mm, PNG_COMPRESSION
            )
        for fname, data in files.items():
            path = Path(out_dir) / fname
            path.write_bytes(data)
            hashes[fname] = "sha256:" + hashlib.sha256(data).hexdigest()
        det = vb.find_balls(frame.image, **hough)
        truth = frame.truth
        vis = truth["visible"].to_numpy()
        match = vb.match_detections(det, truth[["centre_x", "centre_y"]], truth["radius_px"])
        match[~vis] = -1  # a ball the detector need not find is not counted as found
        frame_rows.append(
            {
                **base,
                "camera": cam_name,
                "image": rel,
                "n_visible": int(vis.sum()),
                "n_detections": len(det),
                "n_matched": int((match >= 0).sum()),
            }
        )
        for row, j in zip(truth.itertuples(), match, strict=True):
            rec = {
                **base,
                "camera": cam_name,
                "image": rel,
                "ball": row.ball,
                "colour": row.colour,
                "true_distance_m": row.distance_m,
                "visible": bool(row.visible),
                "visible_fraction": row.visible_fraction,
                "true_x": row.centre_x,
                "true_y": row.centre_y,
                "true_r": row.radius_px,
                "found": bool(j >= 0),
            }
            circle = det[int(j)] if j >= 0 else None
            rec.update(
                {
                    "det_x": circle.x if circle else np.nan,
                    "det_y": circle.y if circle else np.nan,
                    "det_r": circle.r if circle else np.nan,
                }
            )
            for prefix, ball in (
                ("", circle),
                ("true_", (row.centre_x, row.centre_y, row.radius_px)),
            ):
                values = np.full(6, np.nan)
                if ball is not None and np.all(np.isfinite(ball)):
                    try:
                        values[:3] = vb.mean_colour(frame.image, ball, "hsv")
                        values[3:] = vb.mean_colour(frame.image, ball, "lab")
                    except ValueError:  # circle outside the image: no colour
                        pass
                for key, v in zip(
                    ("hsv_h", "hsv_s", "hsv_v", "lab_l", "lab_a", "lab_b"), values, strict=True
                ):
                    rec[prefix + key] = v
            ball_rows.append(rec)
    return ball_rows, frame_rows, hashes


def generate(manifest: dict, out_dir: Path, jobs: int | None, progress: bool) -> list[str]:
    """The ``balls`` generator: render, detect and measure every scene into ``out_dir``.

    Writes ``images/*.png``, ``balls.csv`` and ``frames.csv`` (module docstring) and returns
    their paths relative to ``out_dir``. Signature of a
    :data:`nao_fusion.data.registry.GENERATORS` kind.
    """
    out_dir = Path(out_dir)
    (out_dir / "images").mkdir(parents=True, exist_ok=True)
    results = registry.run_jobs(
        partial(scene_rows, out_dir=str(out_dir)),
        plan(manifest),
        jobs=jobs,
        progress=progress,
        desc=f"building {manifest['name']}",
        unit="scene",
    )
    balls = pd.DataFrame([r for res in results for r in res[0]])
    frames = pd.DataFrame([r for res in results for r in res[1]])
    registry.write_csv(balls, out_dir / "balls.csv")
    registry.write_csv(frames, out_dir / "frames.csv")
    return [*(name for res in results for name in res[2]), "balls.csv", "frames.csv"]


def tune_detection(
    name: str, grid: dict, *, split: str = "calibration", scene_step: int = 1
) -> pd.DataFrame:
    """:func:`nao_fusion.vision.balls.tune_hough` on the images of one split of a dataset.

    Uses the ground truth stored in ``balls.csv`` (true centre, radius, visibility).
    Only the calibration split should ever be used to choose parameters. ``scene_step`` > 1
    keeps every ``scene_step``-th scene of the split (sorted by scene id), to save time.

    Parameters
    ----------
    name : str
        A ``balls`` dataset.
    grid : dict
        Parameter name → values, as :func:`~nao_fusion.vision.balls.tune_hough` takes.
    split : {"calibration", "test"}
    scene_step : int
        Keep every ``scene_step``-th scene.

    Returns
    -------
    DataFrame
        :func:`~nao_fusion.vision.balls.tune_hough`'s table, one row per grid point.
    """
    from nao_fusion.vision import balls as vb

    if not is_whole_number(scene_step) or scene_step < 1:
        raise ValueError(f"scene_step: expected a positive int, got {scene_step!r}")
    table = registry.load_table(name, "balls")
    table = table[table["split"] == split]
    if table.empty:
        raise ValueError(f"split: no rows with split {split!r} in dataset '{name}'")
    keep = sorted(table["scene_id"].unique())[::scene_step]
    table = table[table["scene_id"].isin(keep)]
    frames = []
    for image, rows in table.groupby("image", sort=True):
        truth = rows.rename(
            columns={"true_x": "centre_x", "true_y": "centre_y", "true_r": "radius_px"}
        )
        frames.append((registry.load_image(name, image), truth))
    return vb.tune_hough(frames, grid)
