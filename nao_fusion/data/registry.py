"""The dataset registry: manifests, build, verify, list, load — the same for every dataset kind.

A manifest ``data_manifests/<name>.toml`` names a generator, its parameters, a seed, the split
and — written by ``nao-fusion data build``, never typed — the SHA-256 of every output file
(``docs/design.md``). Outputs go to ``nao_fusion.config.data_dir() / <name>/``.

Dataset kinds
-------------
Each manifest ``generator`` is a module of :mod:`nao_fusion.data` (:data:`GENERATORS`),
imported when a manifest of that kind is first used; it provides

* ``TABLES`` — the CSV tables it writes, the first one being the default of :func:`load_table`;
* ``count(manifest) -> int`` — the scenes (or views) the manifest asks for;
* ``generate(manifest, out_dir, jobs, progress)`` — write every output file into ``out_dir``.

:mod:`nao_fusion.data.balls` (chapters 2–3) and :mod:`nao_fusion.data.objects` (chapter 4)
are the two kinds. They write their files with this module's :func:`encode_png` and
:func:`write_csv`, and render in parallel with :func:`run_jobs`.

Rules
-----
* **Deterministic**: same manifest → same bytes. Every scene or view gets its own seeds
  derived from the manifest seed, so the result does not depend on the number of worker
  processes or on their scheduling; PNGs are written by ``cv2.imencode`` at a fixed
  compression level and tables as CSV with a fixed float format (:data:`FLOAT_FORMAT`).
* **Parallel**: :func:`run_jobs` renders on Dask (:mod:`nao_fusion.data.engine`): a local
  cluster of ``jobs`` processes (default: all cores), or an existing cluster when
  :func:`build` is given a ``scheduler`` address; with a tqdm progress bar.
* **Never silently rebuilt over**: :func:`verify` names each missing, corrupted or unexpected
  file; :func:`build` of a dataset whose files do not match refuses unless ``force=True``.
  A build whose fresh files differ from the recorded checksums raises, leaving the fresh
  files in ``<name>.partial/`` for inspection; ``record=True`` (re)writes the checksums.
* **Verified before use**: :func:`load_table` verifies every file before returning a table.
"""

from __future__ import annotations

import hashlib
import importlib
import os
import shutil
import tomllib
from collections.abc import Callable, Iterable
from pathlib import Path
from types import ModuleType

import numpy as np
import pandas as pd

from nao_fusion import config
from nao_fusion.data import engine

__all__ = [
    "FLOAT_FORMAT",
    "GENERATORS",
    "DatasetError",
    "build",
    "dataset_dir",
    "encode_png",
    "list_datasets",
    "load_image",
    "load_table",
    "manifest_path",
    "read_manifest",
    "read_png",
    "run_jobs",
    "verify",
    "write_csv",
]

#: Float format of every CSV table of every dataset (part of the recorded bytes).
FLOAT_FORMAT = "%.6g"

#: Dataset kinds by manifest ``generator`` name → the module of :mod:`nao_fusion.data` that
#: generates them (see the module docstring for what it provides). Imported on first use,
#: because the kind modules build on this one.
GENERATORS: dict[str, str] = {
    "balls": "nao_fusion.data.balls",
    "objects": "nao_fusion.data.objects",
}

#: Manifests of data derived in memory by another module (nothing to build): name →
#: (module, verifier returning a list of problems).
EXTERNAL = {"xkcd_names": ("nao_fusion.data.naming", "verify_manifest")}


class DatasetError(RuntimeError):
    """A dataset cannot be built, verified or loaded as asked (the message says why)."""


def _kind(manifest: dict) -> ModuleType:
    """The module generating the manifest's kind (``read_manifest`` checked the name)."""
    return importlib.import_module(GENERATORS[manifest["generator"]])


# --------------------------------------------------------------------------------------------
# Manifests and locations
# --------------------------------------------------------------------------------------------


def manifest_path(name: str, *, manifest_dir: Path | None = None) -> Path:
    """``data_manifests/<name>.toml`` (or ``manifest_dir/<name>.toml``); ``ValueError`` if unknown.

    ``manifest_dir`` and, below, ``data_root`` let a test keep its manifest and data
    elsewhere (e.g. a temporary directory) with the same machinery.
    """
    if not isinstance(name, str) or not name or "/" in name or name.startswith("."):
        raise ValueError(f"name: expected a manifest name such as 'balls', got {name!r}")
    folder = config.MANIFEST_DIR if manifest_dir is None else Path(manifest_dir)
    path = folder / f"{name}.toml"
    if not path.exists():
        known = sorted(p.stem for p in folder.glob("*.toml"))
        raise ValueError(f"name: no manifest {path.name} in {folder} (known: {known})")
    return path


def _verify_external(name: str) -> list[str]:
    module, func = EXTERNAL[name]
    return list(getattr(importlib.import_module(module), func)(manifest_path(name)))


def read_manifest(name: str, *, manifest_dir: Path | None = None) -> dict:
    """The parsed manifest of a generated dataset ``name``.

    Raises
    ------
    ValueError
        No such manifest (:func:`manifest_path`).
    DatasetError
        A required key is missing, the generator is unknown, or ``name`` is derived in
        memory (:data:`EXTERNAL`) rather than built from files.
    """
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
    """Where dataset ``name`` is (or would be) built: ``config.data_dir() / name``
    (``data_root / name`` when given)."""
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
# Writing and reading files, rendering in parallel (shared by the dataset kinds)
# --------------------------------------------------------------------------------------------


def encode_png(image: np.ndarray, compression: int) -> bytes:
    """PNG bytes of an RGB (H, W, 3) uint8 image or of a single-channel (H, W) uint8/uint16
    image, with ``cv2.imencode`` at zlib level ``compression`` (0–9).

    The level is part of the recorded bytes of a dataset, so each kind fixes its own.
    """
    import cv2

    image = np.asarray(image)
    if image.ndim not in (2, 3) or (image.ndim == 3 and image.shape[2] != 3):
        raise ValueError(f"image: expected (H, W) or (H, W, 3), got shape {image.shape}")
    if image.dtype not in (np.uint8, np.uint16):
        raise ValueError(f"image: expected uint8 or uint16, got {image.dtype}")
    if not isinstance(compression, int) or not 0 <= compression <= 9:
        raise ValueError(f"compression: expected an int in [0, 9], got {compression!r}")
    bgr = image[..., ::-1] if image.ndim == 3 else image  # OpenCV writes BGR
    ok, buf = cv2.imencode(
        ".png", np.ascontiguousarray(bgr), [cv2.IMWRITE_PNG_COMPRESSION, compression]
    )
    if not ok:  # pragma: no cover - OpenCV failure
        raise DatasetError("PNG encoding failed")
    return buf.tobytes()


def read_png(path: Path) -> np.ndarray:
    """Read a PNG written by :func:`encode_png`: RGB uint8 (H, W, 3), or the (H, W) single
    channel as stored (uint8 mask, uint16 millimetres)."""
    import cv2

    path = Path(path)
    if not path.exists():
        raise DatasetError(f"{path}: missing (is the dataset built?)")
    arr = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if arr is None:
        raise DatasetError(f"{path}: not a readable image")
    return np.ascontiguousarray(arr[..., ::-1]) if arr.ndim == 3 else arr


def write_csv(table: pd.DataFrame, path: Path) -> None:
    """Write a dataset table: no index, :data:`FLOAT_FORMAT`, ``\\n`` line ends."""
    table.to_csv(path, index=False, float_format=FLOAT_FORMAT, lineterminator="\n")


def run_jobs(
    func: Callable,
    items: Iterable,
    *,
    jobs: int | None,
    progress: bool,
    desc: str,
    unit: str,
) -> list:
    """``[func(item) for item in items]``, in order, on the Dask engine.

    Parameters
    ----------
    func : callable
        A picklable (module-level) function of one item.
    items : iterable
        Picklable items.
    jobs : int or None
        Worker processes of the local cluster; None: all cores; 1: in this process. Ignored
        inside :func:`nao_fusion.data.engine.using_scheduler` (:func:`build` with a
        ``scheduler``), where the tasks run on that cluster.
    progress : bool
        Show a tqdm bar labelled ``desc``, counting ``unit``.

    Notes
    -----
    Workers are separate processes (each opens its own pybullet client), and every item
    carries its own seeds, so the results do not depend on ``jobs`` or on the cluster
    (:func:`nao_fusion.data.engine.map_tasks`).
    """
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1):
        raise ValueError(f"jobs: expected a positive number of processes or None, got {jobs!r}")
    return engine.map_tasks(func, items, workers=jobs, progress=progress, desc=desc, unit=unit)


# --------------------------------------------------------------------------------------------
# Verify, build, list, load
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
    scheduler: str | None = None,
) -> Path:
    """Build dataset ``name`` from its manifest into ``config.data_dir() / name``.

    Parameters
    ----------
    name : str
        Manifest name (``"balls"``, ``"balls_quick"``, ``"objects"``, ``"objects_quick"``).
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
    manifest_dir, data_root : Path, optional
        Other locations of the manifest and of the dataset (see :func:`manifest_path`).
    scheduler : str, optional
        Render on the existing Dask cluster at this address (``tcp://HOST:PORT``) instead of
        a local one (``jobs`` is then ignored); its workers must see the same data directory.

    Returns
    -------
    Path
        The dataset directory.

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
    with engine.using_scheduler(scheduler):
        _kind(manifest).generate(manifest, partial, jobs, progress)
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
                "scenes": _kind(manifest).count(manifest),
                "images": sum(k.endswith(".png") for k in outputs),
                "recorded_files": len(outputs),
                "built": dataset_dir(path.stem).exists(),
                "path": str(dataset_dir(path.stem)),
            }
        )
    return pd.DataFrame(
        rows, columns=["name", "generator", "scenes", "images", "recorded_files", "built", "path"]
    )


def load_table(
    name: str,
    table: str | None = None,
    *,
    build_missing: bool = True,
    jobs: int | None = None,
    progress: bool = True,
    manifest_dir: Path | None = None,
    data_root: Path | None = None,
) -> pd.DataFrame:
    """Load a table of dataset ``name`` (building it first if it is missing), after verifying.

    Parameters
    ----------
    name : str
    table : str or None
        One of the kind's ``TABLES`` (None: the first). ``balls``: ``"balls"`` (one row per
        camera × scene × ball) or ``"frames"`` (one row per camera × scene), see
        :mod:`nao_fusion.data.balls`; ``objects``: ``"views"`` (one row per view) or
        ``"cameras"`` (one row per camera × view), see :mod:`nao_fusion.data.objects`.
    build_missing : bool
        Build the dataset when it is not built yet (with ``jobs`` processes).
    jobs : int or None
        Worker processes of that build (None: all cores).
    progress : bool
        Show that build's progress bar.
    manifest_dir, data_root : Path, optional
        Other locations of the manifest and of the dataset (see :func:`manifest_path`).

    Raises
    ------
    ValueError
        ``table`` is not one of the kind's tables.
    DatasetError
        The dataset is not built (and ``build_missing`` is False), or any file fails
        verification (the problems are listed; nothing is rebuilt).
    """
    where = {"manifest_dir": manifest_dir}
    tables = tuple(_kind(read_manifest(name, **where)).TABLES)
    table = tables[0] if table is None else table
    if table not in tables:
        raise ValueError(f"table: expected one of {tables} for dataset '{name}', got {table!r}")
    root = dataset_dir(name, **where, data_root=data_root)
    if not root.exists():
        if not build_missing:
            raise DatasetError(f"{root}: dataset '{name}' is not built")
        build(name, progress, jobs, **where, data_root=data_root)
    problems = verify(name, **where, data_root=data_root)
    if problems:
        raise DatasetError(
            f"dataset '{name}' does not verify ({len(problems)} problem(s)):\n  "
            + "\n  ".join(problems[:10])
        )
    return pd.read_csv(root / f"{table}.csv")


def load_image(
    name: str,
    image: str,
    *,
    manifest_dir: Path | None = None,
    data_root: Path | None = None,
) -> np.ndarray:
    """Read one image of a built dataset (``image`` relative to its folder, as in the balls
    tables' ``image`` column).

    Returns RGB uint8 (H, W, 3) for colour images and the stored single channel otherwise
    (uint16 millimetres for ``*_depth.png``, uint8 0/255 for masks), see :func:`read_png`.
    """
    return read_png(dataset_dir(name, manifest_dir=manifest_dir, data_root=data_root) / image)
