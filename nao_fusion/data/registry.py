"""Reproducible datasets built from ``data_manifests/*.toml``: build, verify, list, load.

A manifest names a generator, its parameters, a seed, the calibration/test split and — written
by ``nao-fusion data build``, never typed — the SHA-256 of every output file (DESIGN.md §5;
STYLE.md (b) 11). Outputs go to ``nao_fusion.config.data_dir() / <name>/``.

Rules
-----
* **Deterministic**: same manifest → same bytes. Every scene gets its own seeds derived from
  the manifest seed with ``numpy.random.SeedSequence(seed, spawn_key=(scene, …))``, so the
  result does not depend on the number of worker processes or on their scheduling; PNGs are
  written by ``cv2.imencode`` and tables as CSV with a fixed float format (``%.6g``).
* **Parallel**: scenes are rendered by a pool of ``jobs`` processes (default: all cores),
  with a tqdm progress bar.
* **Never silently rebuilt over**: :func:`verify` names each missing, corrupted or unexpected
  file; :func:`build` of a dataset whose files do not match refuses unless ``force=True``.
  A build whose fresh files differ from the recorded checksums raises, leaving the fresh
  files in ``<name>.partial/`` for inspection; ``record=True`` (re)writes the checksums.

The ``balls`` generator
-----------------------
For every lighting × distance × replicate, the nine colours are split at random into
scenes of ``balls_per_scene`` balls (:func:`nao_fusion.sim.scenes.ball_scene`); each scene is
rendered by every camera of the rig, aimed at the balls; each image goes through
:func:`nao_fusion.vision.balls.find_balls` and :func:`~nao_fusion.vision.balls.mean_colour`.
Replicates ``0 … calibration_replicates − 1`` form the **calibration** split (tune parameters,
estimate reliabilities), the others the **test** split.

Outputs: ``images/<scene>_<camera>.png`` (RGB as PNG; depth cameras also
``<scene>_<camera>_depth.png``, uint16 millimetres, 0 = invalid), ``balls.csv`` (one row per
camera × scene × ball) and ``frames.csv`` (one row per camera × scene). Columns of
``balls.csv``: scene_id, split, replicate, lighting, temperature_k, strength, distance_m
(nominal), camera, image, ball, colour (truth), true_distance_m, visible, visible_fraction,
true_x, true_y, true_r (pixels), found, det_x, det_y, det_r (NaN when not found), hsv_h,
hsv_s, hsv_v, lab_l, lab_a, lab_b (mean colour inside the *detected* circle, NaN when not
found), true_hsv_h … true_lab_b (the same inside the *true* circle).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tomllib
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

import numpy as np
import pandas as pd

from nao_fusion.core import colours
from nao_fusion import config

__all__ = [
    "DatasetError",
    "build",
    "dataset_dir",
    "list_datasets",
    "load_image",
    "load_table",
    "manifest_path",
    "read_manifest",
    "tune_detection",
    "verify",
]

FLOAT_FORMAT = "%.6g"

#: Generators by manifest ``generator`` name: ``"module:function"`` with the signature
#: ``f(manifest, out_dir, jobs, progress)`` writing every output file into ``out_dir``;
#: and the function counting the scenes (or views) a manifest asks for.
GENERATORS: dict[str, tuple[str, str]] = {
    "balls": ("nao_fusion.data.registry:_generate", "nao_fusion.data.registry:_count_balls"),
    "objects": ("nao_fusion.sim.objects:generate_objects", "nao_fusion.data.registry:_count_objects"),
}


def _resolve(spec: str):
    import importlib

    module, func = spec.split(":")
    return getattr(importlib.import_module(module), func)


class DatasetError(RuntimeError):
    """A dataset cannot be built, verified or loaded as asked (the message says why)."""


# --------------------------------------------------------------------------------------------
# Manifests
# --------------------------------------------------------------------------------------------


def manifest_path(name: str, *, manifest_dir: Path | None = None) -> Path:
    """``data_manifests/<name>.toml`` (or ``manifest_dir/<name>.toml``); ``ValueError`` if unknown.

    ``manifest_dir`` and, below, ``data_root`` let a generator module or a test keep its
    manifest and data elsewhere (e.g. a temporary directory) with the same machinery.
    """
    if not isinstance(name, str) or not name or "/" in name or name.startswith("."):
        raise ValueError(f"name: expected a manifest name such as 'balls', got {name!r}")
    folder = config.MANIFEST_DIR if manifest_dir is None else Path(manifest_dir)
    path = folder / f"{name}.toml"
    if not path.exists():
        known = sorted(p.stem for p in folder.glob("*.toml"))
        raise ValueError(f"name: no manifest {path.name} in data_manifests/ (known: {known})")
    return path


#: Manifests of data derived in memory by another module (nothing to build): name →
#: (module, verifier returning a list of problems).
EXTERNAL = {"xkcd_names": ("nao_fusion.data.naming", "verify_manifest")}


def _verify_external(name: str) -> list[str]:
    import importlib

    module, func = EXTERNAL[name]
    return list(getattr(importlib.import_module(module), func)(manifest_path(name)))


def read_manifest(name: str, *, manifest_dir: Path | None = None) -> dict:
    """The parsed manifest of a generated dataset ``name`` (``DatasetError`` if malformed)."""
    if name in EXTERNAL:
        module = EXTERNAL[name][0]
        raise DatasetError(
            f"name: '{name}' is derived in memory by {module}, not built from files; "
            f"use {module} to load it"
        )
    path = manifest_path(name, manifest_dir=manifest_dir)
    with open(path, "rb") as fh:
        manifest = tomllib.load(fh)
    for key in ("name", "generator", "seed", "parameters", "split"):
        if key not in manifest:
            raise DatasetError(f"{path.name}: missing key {key!r}")
    if manifest["generator"] not in GENERATORS:
        raise DatasetError(
            f"{path.name}: generator must be one of {sorted(GENERATORS)}, "
            f"got {manifest['generator']!r}"
        )
    return manifest


def _write_manifest(name: str, manifest: dict, *, manifest_dir: Path | None = None) -> None:
    import tomli_w

    header = (
        f"# Dataset manifest '{name}'. The [outputs] table (SHA-256 of every file) is written by\n"
        f"# `nao-fusion data build {name}` — never edit it by hand.\n"
    )
    path = manifest_path(name, manifest_dir=manifest_dir)
    text = header + tomli_w.dumps(manifest)
    tmp = path.with_suffix(".toml.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def dataset_dir(
    name: str, *, manifest_dir: Path | None = None, data_root: Path | None = None
) -> Path:
    """Where dataset ``name`` is (or would be) built: ``config.data_dir() / name``."""
    manifest_path(name, manifest_dir=manifest_dir)
    return (config.data_dir() if data_root is None else Path(data_root)) / name


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return "sha256:" + h.hexdigest()


def _files(root: Path) -> list[str]:
    return sorted(p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file())


# --------------------------------------------------------------------------------------------
# The balls generator
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Task:
    index: int
    scene_id: str
    lighting: str
    distance_m: float
    replicate: int
    split: str
    colours: tuple[str, ...]
    seed: int
    parameters: dict


def _plan(manifest: dict) -> list[_Task]:
    par, split = manifest["parameters"], manifest["split"]
    names = tuple(par.get("colours", colours.COLOURS))
    for c in names:
        colours.colour_index(c)
    per_scene = int(par["balls_per_scene"])
    if per_scene < 1 or len(names) % per_scene:
        raise DatasetError(
            f"parameters.balls_per_scene: expected a divisor of {len(names)} colours, "
            f"got {per_scene}"
        )
    n_cal = int(split["calibration_replicates"])
    if not 0 <= n_cal <= int(par["replicates"]):
        raise DatasetError("split.calibration_replicates: must lie in [0, parameters.replicates]")
    from nao_fusion.sim.lighting import LIGHTINGS

    for light in par["lightings"]:
        if light not in LIGHTINGS:
            raise DatasetError(
                f"parameters.lightings: unknown {light!r} (known: {sorted(LIGHTINGS)})"
            )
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
                        _Task(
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


def _count_balls(manifest: dict) -> int:
    return len(_plan(manifest))


def _count_objects(manifest: dict) -> int:
    from nao_fusion.sim import objects

    return len(objects.plan_from_manifest(manifest))


def _rig(name: str):
    from nao_fusion.sim import cameras

    rigs = {"chapter3": cameras.rig_chapter3, "chapter4": cameras.rig_chapter4}
    if name not in rigs:
        raise DatasetError(f"parameters.rig: expected one of {sorted(rigs)}, got {name!r}")
    return rigs[name]()


def _png(image: np.ndarray) -> bytes:
    import cv2

    arr = image[..., ::-1] if image.ndim == 3 else image
    ok, buf = cv2.imencode(".png", np.ascontiguousarray(arr), [cv2.IMWRITE_PNG_COMPRESSION, 3])
    if not ok:  # pragma: no cover - OpenCV failure
        raise DatasetError("PNG encoding failed")
    return buf.tobytes()


def _scene_rows(task: _Task, out_dir: str) -> tuple[list[dict], list[dict], dict[str, str]]:
    """Render one scene through the rig, detect, measure; write its images; return rows."""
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
        files = {rel: _png(frame.image)}
        if frame.depth_m is not None:
            mm = np.round(frame.depth_m * 1000.0).astype(np.uint16)
            files[f"images/{task.scene_id}_{cam_name}_depth.png"] = _png(mm)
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


def _run_tasks(tasks: list[_Task], out_dir: Path, jobs: int | None, progress: bool):
    results: dict[int, tuple] = {}
    bar = None
    if progress and config.progress_enabled():
        from tqdm.auto import tqdm

        bar = tqdm(
            total=len(tasks), desc=f"building {out_dir.name.removesuffix('.partial')}", unit="scene"
        )
    jobs = jobs or os.cpu_count() or 1
    if jobs < 1:
        raise ValueError(f"jobs: expected a positive number of processes or None, got {jobs}")
    try:
        if jobs == 1:
            for t in tasks:
                results[t.index] = _scene_rows(t, str(out_dir))
                if bar:
                    bar.update()
        else:
            with ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn")) as pool:
                futures = {pool.submit(_scene_rows, t, str(out_dir)): t.index for t in tasks}
                from concurrent.futures import as_completed

                for fut in as_completed(futures):
                    results[futures[fut]] = fut.result()
                    if bar:
                        bar.update()
    finally:
        if bar:
            bar.close()
    return [results[t.index] for t in tasks]


def _write_csv(df: pd.DataFrame, path: Path) -> None:
    df.to_csv(path, index=False, float_format=FLOAT_FORMAT, lineterminator="\n")


def _generate(manifest: dict, out_dir: Path, jobs: int | None, progress: bool) -> None:
    tasks = _plan(manifest)
    (out_dir / "images").mkdir(parents=True, exist_ok=True)
    results = _run_tasks(tasks, out_dir, jobs, progress)
    balls = pd.DataFrame([r for res in results for r in res[0]])
    frames = pd.DataFrame([r for res in results for r in res[1]])
    _write_csv(balls, out_dir / "balls.csv")
    _write_csv(frames, out_dir / "frames.csv")


# --------------------------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------------------------


def verify(
    name: str | None = None,
    *,
    manifest_dir: Path | None = None,
    data_root: Path | None = None,
) -> list[str]:
    """Check built files against the manifest checksums; never modifies anything.

    Parameters
    ----------
    name : str or None
        One dataset, or None for every dataset that is built (has a data directory).
    manifest_dir, data_root : Path, optional
        Other locations of the manifests and of the built datasets (see :func:`manifest_path`).

    Returns
    -------
    list of str
        One problem per line, each naming the file and what is wrong (missing, SHA-256
        mismatch, unexpected file, dataset not built, no recorded checksums). Empty = all good.
    """
    names = (
        [name]
        if name is not None
        else [
            p.stem
            for p in sorted((manifest_dir or config.MANIFEST_DIR).glob("*.toml"))
            if p.stem in EXTERNAL or (data_root or config.data_dir()).joinpath(p.stem).exists()
        ]
    )
    where = {"manifest_dir": manifest_dir}
    problems: list[str] = []
    for n in names:
        if n in EXTERNAL:
            manifest_path(n, **where)
            problems.extend(_verify_external(n))
            continue
        manifest = read_manifest(n, **where)
        root = dataset_dir(n, **where, data_root=data_root)
        outputs = manifest.get("outputs", {})
        if not root.exists():
            problems.append(f"{root}: dataset '{n}' is not built (run `nao-fusion data build {n}`)")
            continue
        if not outputs:
            problems.append(
                f"{manifest_path(n, **where)}: no recorded checksums ([outputs] is empty)"
            )
            continue
        present = set(_files(root))
        for rel, expected in sorted(outputs.items()):
            path = root / rel
            if rel not in present:
                problems.append(f"{path}: missing")
                continue
            got = _sha256(path)
            if got != expected:
                problems.append(
                    f"{path}: SHA-256 mismatch (manifest {expected[:19]}…, file {got[:19]}…)"
                )
        for rel in sorted(present - set(outputs)):
            problems.append(f"{root / rel}: unexpected file (not in the manifest)")
    return problems


def build(
    name: str,
    progress: bool = False,
    jobs: int | None = None,
    *,
    force: bool = False,
    record: bool | None = None,
    manifest_dir: Path | None = None,
    data_root: Path | None = None,
) -> Path:
    """Build dataset ``name`` from its manifest into ``config.data_dir() / name``.

    Parameters
    ----------
    name : str
        Manifest name (``"balls"``, ``"balls_quick"``).
    progress : bool
        Show a tqdm progress bar.
    jobs : int or None
        Worker processes (None: all cores; 1: in this process).
    force : bool
        Delete and rebuild an existing dataset whose files do not verify.
    record : bool or None
        Write the fresh checksums into the manifest. None (default): only when the manifest
        has none yet. When checksums are recorded and ``record`` is not True, fresh files
        must reproduce them exactly.

    Returns
    -------
    Path
        The dataset directory.

    manifest_dir, data_root : Path, optional
        Other locations of the manifest and of the dataset (see :func:`manifest_path`).

    Raises
    ------
    DatasetError
        Existing files that do not verify (without ``force``), or a build that does not
        reproduce the recorded checksums (the fresh files stay in ``<name>.partial``).
    """
    where = {"manifest_dir": manifest_dir}
    manifest = read_manifest(name, **where)
    root = dataset_dir(name, **where, data_root=data_root)
    outputs = manifest.get("outputs", {})
    if root.exists():
        problems = (
            verify(name, **where, data_root=data_root)
            if outputs
            else [f"{root}: exists but the manifest has no checksums"]
        )
        if not problems and not record:
            if progress:
                print(
                    f"build: {config.display_path(root)} is already built and every file verifies."
                )
            return root
        if not force and not problems:
            raise DatasetError(
                f"build: {root} exists and verifies; to rebuild it and re-record its "
                "checksums pass force=True with record=True."
            )
        if not force:
            shown = "\n  ".join(problems[:10]) + ("\n  …" if len(problems) > 10 else "")
            raise DatasetError(
                f"build: {root} exists and does not verify ({len(problems)} problem(s)):\n  "
                f"{shown}\nRefusing to build over it; inspect it, or rebuild with force=True."
            )
        shutil.rmtree(root)
    partial = root.with_name(root.name + ".partial")
    if partial.exists():
        shutil.rmtree(partial)
    partial.mkdir(parents=True)
    _resolve(GENERATORS[manifest["generator"]][0])(manifest, partial, jobs, progress)
    fresh = {rel: _sha256(partial / rel) for rel in _files(partial)}
    if outputs and not record:
        diff = sorted(k for k in set(fresh) | set(outputs) if fresh.get(k) != outputs.get(k))
        if diff:
            raise DatasetError(
                f"build: the fresh files of '{name}' do not reproduce the recorded checksums "
                f"({len(diff)} file(s), e.g. {diff[:5]}); they are left in {partial}. "
                "If the generator changed on purpose, rebuild with record=True."
            )
    if record or not outputs:
        manifest["outputs"] = fresh
        _write_manifest(name, manifest, **where)
    os.replace(partial, root)
    if progress:
        print(f"build: {len(fresh)} files in {config.display_path(root)}")
    return root


def list_datasets() -> pd.DataFrame:
    """One row per manifest: name, generator, scenes (or views), recorded PNG images, recorded
    files, built, path."""
    rows = []
    for path in sorted(config.MANIFEST_DIR.glob("*.toml")):
        if path.stem in EXTERNAL:
            with open(path, "rb") as fh:
                outputs = tomllib.load(fh).get("outputs", {})
            rows.append(
                {
                    "name": path.stem,
                    "generator": EXTERNAL[path.stem][0] + " (in memory)",
                    "scenes": 0,
                    "images": 0,
                    "recorded_files": len(outputs),
                    "built": True,
                    "path": "-",
                }
            )
            continue
        manifest = read_manifest(path.stem)
        outputs = manifest.get("outputs", {})
        rows.append(
            {
                "name": path.stem,
                "generator": manifest["generator"],
                "scenes": _resolve(GENERATORS[manifest["generator"]][1])(manifest),
                "images": sum(k.endswith(".png") for k in outputs),
                "recorded_files": len(outputs),
                "built": dataset_dir(path.stem).exists(),
                "path": str(dataset_dir(path.stem)),
            }
        )
    return pd.DataFrame(
        rows, columns=["name", "generator", "scenes", "images", "recorded_files", "built", "path"]
    )


def load_table(name: str, table: str = "balls", *, build_missing: bool = True) -> pd.DataFrame:
    """Load a table of dataset ``name`` (building it first if it is missing), after verifying.

    Parameters
    ----------
    name : str
    table : {"balls", "frames"}
        ``balls``: one row per camera × scene × ball; ``frames``: one row per camera × scene
        (see the module docstring for the columns).
    build_missing : bool
        Build the dataset when it is not built yet (with all cores and a progress bar).

    Raises
    ------
    DatasetError
        If any file fails verification (the problems are listed; nothing is rebuilt).
    """
    if table not in ("balls", "frames"):
        raise ValueError(f"table: expected 'balls' or 'frames', got {table!r}")
    root = dataset_dir(name)
    if not root.exists():
        if not build_missing:
            raise DatasetError(f"{root}: dataset '{name}' is not built")
        build(name, progress=True)
    problems = verify(name)
    if problems:
        raise DatasetError(
            f"dataset '{name}' does not verify ({len(problems)} problem(s)):\n  "
            + "\n  ".join(problems[:10])
        )
    return pd.read_csv(root / f"{table}.csv")


def load_image(name: str, image: str) -> np.ndarray:
    """Read one image of a built dataset (``image`` as in the tables' ``image`` column).

    Returns RGB uint8 (H, W, 3) for colour images and uint16 millimetres for ``*_depth.png``.
    """
    import cv2

    path = dataset_dir(name) / image
    if not path.exists():
        raise DatasetError(f"{path}: missing (is dataset '{name}' built?)")
    arr = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if arr is None:
        raise DatasetError(f"{path}: not a readable image")
    return np.ascontiguousarray(arr[..., ::-1]) if arr.ndim == 3 else arr


def tune_detection(
    name: str, grid: dict, *, split: str = "calibration", scene_step: int = 1
) -> pd.DataFrame:
    """:func:`nao_fusion.vision.balls.tune_hough` on the images of one split of a dataset.

    Uses the ground truth stored in ``balls.csv`` (true centre, radius, visibility).
    Only the calibration split should ever be used to choose parameters. ``scene_step`` > 1
    keeps every ``scene_step``-th scene of the split (sorted by scene id), to save time.
    """
    from nao_fusion.vision import balls as vb

    if not isinstance(scene_step, int) or scene_step < 1:
        raise ValueError(f"scene_step: expected a positive int, got {scene_step!r}")
    table = load_table(name)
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
        frames.append((load_image(name, image), truth))
    return vb.tune_hough(frames, grid)
