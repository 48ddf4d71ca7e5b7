"""The ``objects`` datasets (chapter 4): each object of the set seen by the chapter-4 rig.

Manifests ``data_manifests/objects.toml`` and ``objects_quick.toml`` (generator
``"objects"``), built and loaded through :mod:`nao_fusion.data.registry`; the objects, their
prints and the rendering of a view are the simulator's (:mod:`nao_fusion.sim.objects`).

A *learning* split (each object at a few known yaw angles, one distance, daylight) and a
*test* split (other yaws — at least ``min_yaw_gap_deg`` from every learned one — other
distances, the named lightings of :data:`nao_fusion.sim.lighting.LIGHTINGS` and, optionally,
motion blurs ``test_blur_px``), thesis
§4.4.1; the plan is :func:`nao_fusion.sim.objects.view_plan` of the manifest's seed and
``[parameters]`` (:func:`plan`). Every view has its own noise seed, so the bytes do not
depend on the number of worker processes.

Outputs: ``views.csv`` (the plan: :data:`VIEW_FIELDS` and ``yaw_gap_deg``), ``cameras.csv``
(intrinsics and position of each camera of each view) and
``views/<view_id>_<camera>_{rgb,mask[,depth]}.png`` (RGB; the object's mask 0/255 from the
renderer's segmentation; Xtion depth as uint16 millimetres, 0 = invalid). Read one view with
:func:`read_view`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from nao_fusion.data import registry
from nao_fusion.sim import objects

__all__ = [
    "PARAMETERS",
    "TABLES",
    "VIEW_FIELDS",
    "check",
    "count",
    "generate",
    "plan",
    "read_view",
    "view_from_row",
]

#: The tables of an ``objects`` dataset, in :func:`nao_fusion.data.registry.load_table` order.
TABLES = ("views", "cameras")

#: Columns of ``views.csv`` that make a :class:`~nao_fusion.sim.objects.ObjectView`.
VIEW_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(objects.ObjectView))

#: Parameters a manifest of the ``objects`` generator may set (those of
#: :func:`nao_fusion.sim.objects.view_plan`, which also gives their defaults).
PARAMETERS = (
    "n_learn_yaws",
    "n_test_per_object",
    "learn_distance_m",
    "test_distance_m",
    "test_lightings",
    "min_yaw_gap_deg",
    "objects",
    "test_blur_px",
)

#: zlib level of the PNG images (part of the recorded bytes). 3 rather than 6: the same
#: pixels, files about 5 % larger, encoding about 3 × faster (measured on the objects set).
PNG_COMPRESSION = 3


def view_from_row(row: Mapping) -> objects.ObjectView:
    """The :class:`~nao_fusion.sim.objects.ObjectView` of a ``views.csv`` row (a mapping with
    at least the :data:`VIEW_FIELDS`)."""
    missing = [k for k in VIEW_FIELDS if k not in row]
    if missing:
        raise ValueError(f"row: missing view fields {missing}")
    return objects.ObjectView(**{k: row[k] for k in VIEW_FIELDS})


def check(manifest: dict) -> None:
    """Validate an ``objects`` manifest's ``[parameters]`` and ``[split]``.

    Every key is one of :data:`PARAMETERS`, with its type and range: at least one learned yaw
    and one test view per object, distances in [0.3, 2] m (``test_distance_m`` = [min, max]),
    non-empty lists of known lightings, of known objects (no repeats) and of blurs ≥ 0 pixels,
    ``min_yaw_gap_deg`` in [0, 180). The split holds text only. The combinations
    (e.g. the yaw gap against the number of learned yaws) are checked by
    :func:`~nao_fusion.sim.objects.view_plan`.

    Raises
    ------
    ManifestError
        Naming the key (``parameters.test_lightings`` …) and what was expected.
    """
    from nao_fusion.sim import lighting

    par = registry.manifest_table(manifest["parameters"], "parameters")
    registry.manifest_keys(par, "parameters", PARAMETERS)
    for key in ("n_learn_yaws", "n_test_per_object"):
        if key in par:
            registry.manifest_int(par[key], f"parameters.{key}", minimum=1, maximum=10_000)
    if "learn_distance_m" in par:
        registry.manifest_number(
            par["learn_distance_m"], "parameters.learn_distance_m", minimum=0.3, maximum=2.0
        )
    if "test_distance_m" in par:
        registry.manifest_list(
            par["test_distance_m"],
            "parameters.test_distance_m",
            lambda v, k: registry.manifest_number(v, k, minimum=0.3, maximum=2.0),
            length=2,
        )
    if "test_lightings" in par:
        registry.manifest_list(
            par["test_lightings"],
            "parameters.test_lightings",
            lambda v, k: registry.manifest_str(v, k, lighting.LIGHTINGS),
        )
    if "min_yaw_gap_deg" in par:
        registry.manifest_number(
            par["min_yaw_gap_deg"], "parameters.min_yaw_gap_deg", minimum=0.0, maximum=179.999
        )
    if "objects" in par:
        registry.manifest_list(
            par["objects"],
            "parameters.objects",
            lambda v, k: registry.manifest_str(v, k, [o.name for o in objects.OBJECTS]),
            unique=True,
        )
    if "test_blur_px" in par:
        registry.manifest_list(
            par["test_blur_px"],
            "parameters.test_blur_px",
            lambda v, k: registry.manifest_number(v, k, minimum=0.0, maximum=100.0),
        )
    split = registry.manifest_table(manifest["split"], "split")
    for key, value in split.items():
        registry.manifest_str(value, f"split.{key}")


def plan(manifest: dict) -> pd.DataFrame:
    """:func:`~nao_fusion.sim.objects.view_plan` of a manifest's ``seed`` and ``[parameters]``.

    Raises
    ------
    ManifestError
        A parameter that is not one of :data:`PARAMETERS`, or of the wrong type or range
        (:func:`check`).
    ValueError
        A combination :func:`~nao_fusion.sim.objects.view_plan` refuses.
    """
    check(manifest)
    par = dict(manifest["parameters"])
    for key in ("test_distance_m", "test_lightings", "objects", "test_blur_px"):
        if key in par:
            par[key] = tuple(par[key])
    return objects.view_plan(seed=int(manifest["seed"]), **par)


def count(manifest: dict) -> int:
    """Number of views of an ``objects`` manifest."""
    return len(plan(manifest))


def _render_files(job: tuple[dict, str]) -> list[str]:
    """Render one view (a plan row), write its PNGs into ``out_dir/views``; their names."""
    row, out_dir = job
    view = view_from_row(row)
    written = []
    for cam, item in objects.render_view(view).items():
        base = f"views/{view.view_id}_{cam}"
        files = {"rgb": item["rgb"], "mask": item["mask"].astype(np.uint8) * 255}
        if "depth_mm" in item:
            files["depth"] = item["depth_mm"]
        for kind, image in files.items():
            rel = f"{base}_{kind}.png"
            (Path(out_dir) / rel).write_bytes(registry.encode_png(image, PNG_COMPRESSION))
            written.append(rel)
    return written


def _camera_table(views: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for row in views.to_dict("records"):
        view = view_from_row(row)
        for cam in objects.view_rig(view).cameras:
            k = cam.intrinsics
            x, y, z = cam.pose.position
            rows.append(
                {
                    "view_id": view.view_id,
                    "camera": cam.name,
                    "fx": k.fx,
                    "fy": k.fy,
                    "cx": k.cx,
                    "cy": k.cy,
                    "width": k.width,
                    "height": k.height,
                    "depth": cam.depth is not None,
                    "x_m": x,
                    "y_m": y,
                    "z_m": z,
                }
            )
    return pd.DataFrame(rows)


def generate(manifest: dict, out_dir: Path, jobs: int | None, progress: bool) -> list[str]:
    """The ``objects`` generator: render every view of a manifest into ``out_dir``.

    Writes ``views.csv``, ``cameras.csv`` and ``views/*.png`` (module docstring) and returns
    their paths relative to ``out_dir``; views are rendered by ``jobs`` spawned processes,
    each its own pybullet client. Signature of a :data:`nao_fusion.data.registry.GENERATORS`
    kind.
    """
    out = Path(out_dir)
    views = plan(manifest)
    (out / "views").mkdir(parents=True, exist_ok=True)
    registry.write_csv(views, out / "views.csv")
    registry.write_csv(_camera_table(views), out / "cameras.csv")
    for obj in objects.OBJECTS:  # write the cached meshes and prints once, before the workers
        objects.object_mesh(obj.shape)
        objects.print_png(obj.print)
    written = registry.run_jobs(
        _render_files,
        [(row, str(out)) for row in views.to_dict("records")],
        jobs=jobs,
        progress=progress,
        desc=f"building {manifest['name']}",
        unit="view",
    )
    return ["views.csv", "cameras.csv", *(rel for files in written for rel in files)]


def read_view(root: Path, view_id: str, camera: str) -> dict[str, np.ndarray]:
    """Read one camera's images of a view of a built dataset.

    Parameters
    ----------
    root : Path
        The dataset directory (:func:`nao_fusion.data.registry.dataset_dir`).
    view_id, camera : str
        A ``views.csv`` view and a camera of the chapter-4 rig (``nao``, ``ip``, ``xtion``).

    Returns
    -------
    dict
        ``"rgb"`` (H, W, 3) uint8, ``"mask"`` (H, W) bool and, for the Xtion, ``"depth_m"``
        (H, W) float32 metres, 0 = invalid.
    """
    base = Path(root) / "views" / f"{view_id}_{camera}"
    if not Path(f"{base}_rgb.png").exists():
        raise registry.DatasetError(f"view_id, camera: no image {base}_rgb.png")
    out = {"rgb": registry.read_png(Path(f"{base}_rgb.png"))}
    out["mask"] = registry.read_png(Path(f"{base}_mask.png")) > 0
    depth = Path(f"{base}_depth.png")
    if depth.exists():
        out["depth_m"] = registry.read_png(depth).astype(np.float32) / 1000
    return out
