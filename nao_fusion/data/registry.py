"""The dataset registry: manifests, build, verify, list, load — the same for every dataset kind.

A manifest ``data_manifests/<name>.toml`` names a generator, its parameters, a seed, the split
and — written by ``nao-fusion data build``, never typed — the SHA-256 of every output file
(``docs/design.md``). Outputs go to ``nao_fusion.config.data_dir() / <name>/``.

Dataset kinds
-------------
Each manifest ``generator`` is a module of :mod:`nao_fusion.data` (:data:`GENERATORS`),
imported when a manifest of that kind is first used; it provides

* ``TABLES`` — the CSV tables it writes, the first one being the default of :func:`load_table`;
* ``check(manifest)`` — validate ``[parameters]`` and ``[split]`` (types, ranges, non-empty
  grids), raising :class:`ManifestError` naming the key; written with this module's
  ``manifest_*`` checkers;
* ``count(manifest) -> int`` — the scenes (or views) the manifest asks for;
* ``generate(manifest, out_dir, jobs, progress) -> list of str`` — write every output file
  into ``out_dir`` and return their paths relative to it.

:mod:`nao_fusion.data.balls` (chapters 2–3) and :mod:`nao_fusion.data.objects` (chapter 4)
are the two kinds. They write their files with this module's :func:`encode_png` and
:func:`write_csv`, and render in parallel with :func:`run_jobs`.

Rules
-----
* **Deterministic**: same manifest → same bytes. Every scene or view gets its own seeds
  derived from the manifest seed, so the result does not depend on the number of worker
  processes or on their scheduling; PNGs are written by ``cv2.imencode`` at a fixed
  compression level and tables as CSV with a fixed float format (:data:`FLOAT_FORMAT`).
* **Validated first**: :func:`read_manifest` checks every key of a manifest (types, ranges,
  non-empty grids, seed) before anything is created; each problem is one
  :class:`ManifestError` naming the file and the key (docs/design.md §4.23).
* **Parallel**: :func:`run_jobs` renders on Dask (:mod:`nao_fusion.data.engine`): a local
  cluster of ``jobs`` processes (default: all cores), or an existing cluster when
  :func:`build` is given a ``scheduler`` address; with a tqdm progress bar; Ctrl-C (or any
  error) cancels the tasks and closes the local cluster, so no worker goes on writing.
* **Transactional** (docs/design.md §4.22): one build at a time per dataset — a second build
  waits for the first one's lock (or refuses after ``wait`` seconds) and then finds the
  dataset built. A build writes into ``<name>.partial/``, checks that every file the
  generator reports is there and nothing else, and only then records checksums (for a new
  manifest, or with ``record=True``) and installs the directory by renaming it; a build that
  fails or is interrupted removes its ``.partial`` and installs nothing.
* **Never silently rebuilt over**: :func:`verify` names each missing, corrupted or unexpected
  file and every leftover of an unfinished build; :func:`build` of a dataset whose files do
  not verify refuses unless ``force=True``. A build whose fresh files differ from the
  recorded checksums raises, leaving them in ``<name>.partial/`` for inspection; the message
  advises ``record=True`` only once two builds gave the same fresh files.
* **Verified before use**: :func:`load_table` verifies every file before returning a table.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import importlib
import math
import os
import re
import shutil
import sys
import time
import tomllib
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from types import ModuleType

import numpy as np
import pandas as pd

from nao_fusion import config
from nao_fusion.core.scalars import is_real_number, is_whole_number
from nao_fusion.data import engine

__all__ = [
    "FLOAT_FORMAT",
    "GENERATORS",
    "DatasetBusyError",
    "DatasetError",
    "ManifestError",
    "build",
    "check_jobs",
    "dataset_dir",
    "encode_png",
    "leftovers",
    "list_datasets",
    "load_image",
    "load_table",
    "manifest_int",
    "manifest_keys",
    "manifest_list",
    "manifest_number",
    "manifest_path",
    "manifest_str",
    "manifest_table",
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

#: Keys a generated dataset's manifest may have (``outputs`` is written by :func:`build`).
MANIFEST_KEYS = (
    "name",
    "description",
    "generator",
    "generator_version",
    "seed",
    "parameters",
    "split",
    "outputs",
)
_REQUIRED_KEYS = ("name", "generator", "seed", "parameters", "split")
_DIGEST = re.compile(r"sha256:[0-9a-f]{64}")


class DatasetError(RuntimeError):
    """A dataset cannot be built, verified or loaded as asked (the message says why)."""


class ManifestError(DatasetError, ValueError):
    """A manifest is malformed: the message names the file and the key, and what was expected.

    A :class:`DatasetError` (the registry's error) and a ``ValueError`` (bad input), so that
    either ``except`` catches it.
    """


class DatasetBusyError(DatasetError):
    """Another process is building the dataset and did not finish within the wait asked for."""


def _kind(manifest: dict) -> ModuleType:
    """The module generating the manifest's kind (``read_manifest`` checked the name)."""
    return importlib.import_module(GENERATORS[manifest["generator"]])


# --------------------------------------------------------------------------------------------
# Manifest schema: the checkers every kind's ``check`` uses
# --------------------------------------------------------------------------------------------

_MISSING = object()


def _got(value) -> str:
    return f"{value!r} ({type(value).__name__})"


def manifest_table(value, key: str) -> dict:
    """``value`` if it is a TOML table, else :class:`ManifestError` naming ``key``."""
    if not isinstance(value, dict):
        raise ManifestError(f"{key}: expected a table, got {_got(value)}")
    return value


def manifest_keys(table: dict, key: str, allowed: Iterable[str], required: Iterable[str] = ()):
    """Refuse keys of ``table`` that are not ``allowed`` and missing ``required`` ones."""
    allowed = tuple(allowed)
    prefix = f"{key}." if key else ""
    for k in required:
        if k not in table:
            raise ManifestError(f"{prefix}{k}: missing (required)")
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        where = key or "manifest"
        raise ManifestError(f"{where}: unknown keys {unknown} (known: {list(allowed)})")


def manifest_int(value, key: str, *, minimum: int | None = None, maximum: int | None = None):
    """``value`` as an int within [minimum, maximum] (a bool is not an int)."""
    if not is_whole_number(value):
        raise ManifestError(f"{key}: expected an integer, got {_got(value)}")
    if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
        lo = "-∞" if minimum is None else minimum
        hi = "∞" if maximum is None else maximum
        raise ManifestError(f"{key}: expected an integer in [{lo}, {hi}], got {value}")
    return value


def manifest_number(
    value,
    key: str,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    positive: bool = False,
) -> float:
    """``value`` as a finite float within [minimum, maximum] (and > 0 if ``positive``)."""
    if not is_real_number(value):
        raise ManifestError(f"{key}: expected a number, got {_got(value)}")
    v = float(value)
    bad = (
        not math.isfinite(v)
        or (positive and v <= 0)
        or (minimum is not None and v < minimum)
        or (maximum is not None and v > maximum)
    )
    if bad:
        lo = ("(0" if positive else "[-∞") if minimum is None else f"[{minimum:g}"
        hi = "∞)" if maximum is None else f"{maximum:g}]"
        raise ManifestError(f"{key}: expected a finite number in {lo}, {hi}, got {value!r}")
    return v


def manifest_str(value, key: str, choices: Iterable[str] | None = None) -> str:
    """``value`` as a non-empty string (one of ``choices`` when given)."""
    if not isinstance(value, str) or not value:
        raise ManifestError(f"{key}: expected a non-empty string, got {_got(value)}")
    if choices is not None and value not in set(choices):
        raise ManifestError(f"{key}: expected one of {sorted(choices)}, got {value!r}")
    return value


def manifest_list(
    value,
    key: str,
    item: Callable,
    *,
    length: int | None = None,
    unique: bool = False,
) -> list:
    """``value`` as a non-empty list whose entries pass ``item(entry, f"{key}[i]")``.

    ``length``: the exact number of entries; ``unique``: refuse repeated entries.
    """
    if not isinstance(value, list):
        raise ManifestError(f"{key}: expected a list, got {_got(value)}")
    if not value:
        raise ManifestError(f"{key}: expected a non-empty list, got [] (the grid would be empty)")
    if length is not None and len(value) != length:
        raise ManifestError(f"{key}: expected {length} entries, got {len(value)}: {value!r}")
    out = [item(v, f"{key}[{i}]") for i, v in enumerate(value)]
    if unique and len(set(out)) != len(out):
        dupes = sorted({v for v in out if out.count(v) > 1})
        raise ManifestError(f"{key}: repeated entries {dupes}")
    return out


def _check_common(manifest: dict, stem: str) -> None:
    """The keys every generated dataset's manifest shares (the kind checks the rest)."""
    manifest_keys(manifest, "", manifest.keys(), _REQUIRED_KEYS)  # missing keys first
    name = manifest_str(manifest["name"], "name")
    if name != stem:
        raise ManifestError(f"name: expected {stem!r} (the file's name), got {name!r}")
    if "description" in manifest and not isinstance(manifest["description"], str):
        raise ManifestError(f"description: expected a string, got {_got(manifest['description'])}")
    manifest_str(manifest["generator"], "generator")
    if manifest["generator"] not in GENERATORS:
        raise ManifestError(
            f"generator must be one of {sorted(GENERATORS)}, got {manifest['generator']!r}"
        )
    if "generator_version" in manifest:
        manifest_int(manifest["generator_version"], "generator_version", minimum=0)
    manifest_int(manifest["seed"], "seed", minimum=0, maximum=2**63 - 1)
    manifest_table(manifest["parameters"], "parameters")
    manifest_table(manifest["split"], "split")
    outputs = manifest_table(manifest.get("outputs", {}), "outputs")
    for rel, digest in outputs.items():
        parts = rel.split("/")
        if rel.startswith("/") or "\\" in rel or any(p in ("", ".", "..") for p in parts):
            raise ManifestError(f"outputs: {rel!r} is not a relative path inside the dataset")
        if not isinstance(digest, str) or not _DIGEST.fullmatch(digest):
            raise ManifestError(
                f"outputs.{rel!r}: expected 'sha256:' and 64 hex digits, got {_got(digest)}"
            )
    manifest_keys(manifest, "", MANIFEST_KEYS)  # unknown keys last: the types named first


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


def _load_toml(path: Path) -> dict:
    """The parsed TOML file; :class:`ManifestError` naming the file when it cannot be read."""
    where = config.display_path(path)
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ManifestError(f"{where}: not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise ManifestError(f"{where}: not UTF-8 text: {exc}") from None
    except OSError as exc:
        raise ManifestError(f"{where}: cannot be read: {exc.strerror or exc}") from None


def _verify_external(name: str, manifest_dir: Path | None = None) -> list[str]:
    module, func = EXTERNAL[name]
    path = manifest_path(name, manifest_dir=manifest_dir)
    try:
        return list(getattr(importlib.import_module(module), func)(path))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, OSError) as exc:
        return [f"{config.display_path(path)}: cannot be read as TOML: {exc}"]


def read_manifest(name: str, *, manifest_dir: Path | None = None) -> dict:
    """The parsed and validated manifest of a generated dataset ``name``.

    Every key is checked before the caller creates anything: the shared keys here (name =
    file name, a known generator, a non-negative integer seed, tables ``parameters`` and
    ``split``, well-formed ``outputs``), the kind's parameters by its ``check``, and a plan
    of at least one scene.

    Raises
    ------
    ValueError
        No such manifest (:func:`manifest_path`).
    ManifestError
        (a :class:`DatasetError` and a ``ValueError``) The file is not valid TOML, or a key
        is missing, unknown, of the wrong type or out of range; the message names the file
        and the key.
    DatasetError
        ``name`` is derived in memory (:data:`EXTERNAL`) rather than built from files.
    """
    if name in EXTERNAL:
        module = EXTERNAL[name][0]
        raise DatasetError(
            f"name: '{name}' is derived in memory by {module}, not built from files; "
            f"use {module} to load it"
        )
    path = manifest_path(name, manifest_dir=manifest_dir)
    manifest = _load_toml(path)
    try:
        _check_common(manifest, path.stem)
        kind = _kind(manifest)
        kind.check(manifest)
        n = kind.count(manifest)
    except ManifestError as exc:
        raise ManifestError(f"{config.display_path(path)}: {exc}") from None
    except (DatasetError, ValueError, TypeError) as exc:  # the plan refused a combination
        msg = str(exc)
        if not msg.startswith(("parameters", "split")):
            msg = f"parameters.{msg}"
        raise ManifestError(f"{config.display_path(path)}: {msg}") from None
    if n < 1:
        raise ManifestError(f"{config.display_path(path)}: parameters: the plan has no scene")
    return manifest


def _write_manifest(name: str, manifest: dict, *, manifest_dir: Path | None = None) -> None:
    import tomli_w

    header = (
        f"# Dataset manifest '{name}'. The [outputs] table (SHA-256 of every file) is written by\n"
        f"# `nao-fusion data build {name}` — never edit it by hand.\n"
    )
    path = manifest_path(name, manifest_dir=manifest_dir)
    text = header + tomli_w.dumps(manifest)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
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
    if 0 in image.shape[:2]:
        raise ValueError(f"image: expected at least one pixel, got shape {image.shape}")
    if not is_whole_number(compression) or not 0 <= compression <= 9:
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


def check_jobs(jobs) -> int:
    """Worker processes from a ``jobs`` argument: None → every core, else an int ≥ 1.

    Raises
    ------
    ValueError
        0, a negative number, a bool or a non-integer (0 never means "all cores").
    """
    if jobs is None:
        return os.cpu_count() or 1
    if not is_whole_number(jobs) or jobs < 1:
        raise ValueError(
            f"jobs: expected a positive number of processes or None (all cores), got {jobs!r}"
        )
    return int(jobs)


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
        Worker processes of the local cluster; None: all cores; 1: in this process (0 is
        refused, see :func:`check_jobs`). Ignored inside
        :func:`nao_fusion.data.engine.using_scheduler` (:func:`build` with a ``scheduler``),
        where the tasks run on that cluster.
    progress : bool
        Show a tqdm bar labelled ``desc``, counting ``unit``.

    Raises
    ------
    Whatever ``func`` raised first (a note names the item), or ``KeyboardInterrupt``. In both cases
    the items not yet started are cancelled and the workers terminated before the exception
    leaves, so no worker goes on writing (docs/design.md §4.22).

    Notes
    -----
    Workers are separate processes (each opens its own pybullet client), and every item
    carries its own seeds, so the results do not depend on ``jobs`` or on the cluster
    (:func:`nao_fusion.data.engine.map_tasks`).
    """
    jobs = check_jobs(jobs)
    try:
        return engine.map_tasks(func, items, workers=jobs, progress=progress, desc=desc, unit=unit)
    except engine.EngineError as error:
        task_error = error.__cause__
        if not isinstance(task_error, Exception):
            raise  # the engine itself failed (e.g. an unreachable scheduler)
        # the task's own exception, as in one process, with the item that raised it
        task_error.add_note(str(error))
        raise task_error from None


# --------------------------------------------------------------------------------------------
# One build at a time: the lock of a dataset, its unfinished builds
# --------------------------------------------------------------------------------------------


def _lock_path(root: Path) -> Path:
    return root.with_name(f".{root.name}.lock")


def _partial_path(root: Path) -> Path:
    return root.with_name(root.name + ".partial")


def _old_path(root: Path) -> Path:
    return root.with_name(root.name + ".old")


def _mismatch_path(root: Path) -> Path:
    return root.with_name(root.name + ".mismatch.toml")


def _lock_holder(path: Path) -> str:
    try:
        text = path.read_text(encoding="utf-8").strip()
    except OSError:
        text = ""
    return text or "a process"


def _lock_is_held(path: Path) -> bool:
    """True when a build holds ``path`` now (never creates the file)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)  # also releases the shared lock just taken
    return False


def _check_wait(wait) -> float | None:
    if wait is None:
        return None
    if not is_real_number(wait) or not wait >= 0:
        raise ValueError(
            f"wait: expected seconds ≥ 0 or None (wait as long as needed), got {wait!r}"
        )
    return float(wait)


@contextlib.contextmanager
def _build_lock(root: Path, name: str, wait: float | None) -> Iterator[None]:
    """Hold the dataset's lock ``.<name>.lock`` beside it for the duration of the block.

    ``fcntl.flock`` on a file that stays in place (docs/design.md §4.22): the kernel releases
    it when the holder exits, however it exits, so there is never a stale lock to clean up.
    A second build waits (with one message) up to ``wait`` seconds — None: as long as it
    takes — then raises :class:`DatasetBusyError`.
    """
    path = _lock_path(root)
    root.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        start = time.monotonic()
        told = False
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                holder = _lock_holder(path)
                if wait is not None and time.monotonic() - start >= wait:
                    why = f"gave up after waiting {wait:g} s" if wait else "not waiting (wait=0)"
                    raise DatasetBusyError(
                        f"build: '{name}' is being built by another build ({holder}, lock "
                        f"{config.display_path(path)}); {why}. Let it finish and run the "
                        "build again: it will find the dataset built and verified."
                    ) from None
                if not told:
                    print(
                        f"build: '{name}' is being built by another build ({holder}); waiting "
                        f"for it to finish (lock {config.display_path(path)}) …",
                        file=sys.stderr,
                        flush=True,
                    )
                    told = True
                time.sleep(0.1)
        os.ftruncate(fd, 0)
        os.write(fd, f"process {os.getpid()}\n".encode())
        yield
    finally:
        os.close(fd)  # releases the lock


def _remove(path: Path) -> None:
    if path.is_symlink() or path.is_file():
        path.unlink()
    elif path.exists():
        shutil.rmtree(path)


def leftovers(
    name: str, *, manifest_dir: Path | None = None, data_root: Path | None = None
) -> list[str]:
    """What unfinished builds of ``name`` left beside its directory, one line each.

    ``<name>.partial/`` (an interrupted or failed build, or the fresh files of a build that
    did not reproduce the recorded checksums), ``<name>.old`` (the previous copy, when an
    install was interrupted) and ``<name>.mismatch.toml`` (the fresh checksums of that
    build). While a build holds the lock, they are reported as a build in progress.
    Nothing is created or removed.
    """
    root = dataset_dir(name, manifest_dir=manifest_dir, data_root=data_root)
    lock = _lock_path(root)
    busy = _lock_is_held(lock)
    partial, old, note = _partial_path(root), _old_path(root), _mismatch_path(root)
    found = [p for p in (partial, old, note) if p.exists() or p.is_symlink()]
    if busy:
        return [f"{p}: a build of '{name}' is in progress ({_lock_holder(lock)})" for p in found]
    problems = []
    fix = f"`nao-fusion data build {name}` removes it, or delete it"
    if partial in found and note in found:
        problems.append(
            f"{partial}: fresh files of a build that did not reproduce the recorded checksums "
            f"(kept for inspection, never installed; their checksums are in {note.name}); {fix}"
        )
    elif partial in found:
        problems.append(
            f"{partial}: left by a build that was interrupted or failed (never installed); {fix}"
        )
    elif note in found:
        problems.append(f"{note}: the checksums of a build that did not reproduce the manifest")
    if old in found:
        problems.append(
            f"{old}: the previous copy of a dataset whose install was interrupted; {fix}"
        )
    return problems


# --------------------------------------------------------------------------------------------
# Verify, build, list, load
# --------------------------------------------------------------------------------------------


def _verify_files(root: Path, outputs: dict, manifest_file: Path, name: str) -> list[str]:
    """Problems of the built files of one dataset against its recorded checksums."""
    if not (root.exists() or root.is_symlink()):
        return [f"{root}: dataset '{name}' is not built (run `nao-fusion data build {name}`)"]
    if not root.is_dir():
        return [f"{root}: is a file, not a dataset directory (move it away, or build with force)"]
    if not outputs:
        return [f"{manifest_file}: no recorded checksums ([outputs] is empty)"]
    problems = []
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
        One dataset, or None for every dataset that is built (has a data directory) or has
        leftovers of an unfinished build.
    manifest_dir, data_root : Path, optional
        Other locations of the manifests and of the built datasets (see :func:`manifest_path`).

    Returns
    -------
    list of str
        One problem per line, each naming the file and what is wrong (missing, SHA-256
        mismatch, unexpected file, dataset not built or a plain file, no recorded checksums,
        a malformed manifest, leftovers of an unfinished build — :func:`leftovers`). Empty =
        all good.
    """
    base = config.data_dir() if data_root is None else Path(data_root)
    if name is None:
        names = []
        for p in sorted((manifest_dir or config.MANIFEST_DIR).glob("*.toml")):
            root = base / p.stem
            marks = (root, _partial_path(root), _old_path(root), _mismatch_path(root))
            if p.stem in EXTERNAL or any(m.exists() or m.is_symlink() for m in marks):
                names.append(p.stem)
    else:
        names = [name]
    where = {"manifest_dir": manifest_dir}
    problems: list[str] = []
    for n in names:
        if n in EXTERNAL:
            manifest_path(n, **where)
            problems.extend(_verify_external(n, manifest_dir))
            continue
        try:
            manifest = read_manifest(n, **where)
        except ManifestError as exc:
            problems.append(str(exc))
            continue
        root = dataset_dir(n, **where, data_root=data_root)
        outputs = manifest.get("outputs", {})
        problems.extend(_verify_files(root, outputs, manifest_path(n, **where), n))
        problems.extend(leftovers(n, **where, data_root=data_root))
    return problems


def _complete_set(name: str, partial: Path, written: Iterable[str]) -> dict[str, str]:
    """Checksums of the files of a finished build, once they are exactly what was written."""
    written = set(written or ())
    present = set(_files(partial))
    missing, extra = sorted(written - present), sorted(present - written)
    empty = sorted(rel for rel in present & written if (partial / rel).stat().st_size == 0)
    if not written or missing or extra or empty:
        raise DatasetError(
            f"build: the build of '{name}' is incomplete ({len(written)} file(s) written by the "
            f"generator; missing {missing[:5]}, unexpected {extra[:5]}, empty {empty[:5]}); "
            "nothing was recorded or installed."
        )
    return {rel: _sha256(partial / rel) for rel in sorted(present)}


def _mismatch_message(
    name: str, root: Path, fresh: dict, outputs: dict, manifest_file: Path
) -> str:
    """Why the fresh files differ and what to do; records them for the next comparison."""
    partial, note = _partial_path(root), _mismatch_path(root)
    changed = sorted(k for k in fresh.keys() & outputs.keys() if fresh[k] != outputs[k])
    unwritten = sorted(outputs.keys() - fresh.keys())
    new = sorted(fresh.keys() - outputs.keys())
    previous = None
    if note.is_file():
        with contextlib.suppress(tomllib.TOMLDecodeError, UnicodeDecodeError, OSError):
            previous = tomllib.loads(note.read_text(encoding="utf-8")).get("fresh")
    import tomli_w

    tmp = note.with_name(f".{note.name}.{os.getpid()}.tmp")
    tmp.write_text(tomli_w.dumps({"fresh": fresh}), encoding="utf-8")
    os.replace(tmp, note)
    head = (
        f"build: the fresh files of '{name}' do not reproduce the checksums recorded in "
        f"{config.display_path(manifest_file)}: {len(changed)} differ, {len(unwritten)} "
        f"recorded file(s) were not written, {len(new)} are new (e.g. "
        f"{(changed + unwritten + new)[:5]}). They are left in {partial} for inspection; "
        "nothing was installed or recorded. This build held the dataset's lock (no other "
        "build wrote into it) and checked every simulator cache file against its checksum, "
        "so neither a concurrent build nor a corrupt cache explains it."
    )
    if previous == fresh:
        return head + (
            " The previous build gave exactly the same fresh files, so the generator's output "
            "really changed: the generator's code, or a library version (compare the installed "
            "packages with environment.lock; `make venv` restores them). If the change is "
            "deliberate, bump generator_version in the manifest and rebuild with --record "
            "(record=True); otherwise keep the recorded checksums."
        )
    return head + (
        " To tell a real change of the output from a run that does not reproduce, build "
        "again: if the next build gives the same fresh files, this message will say so (their "
        f"checksums are kept in {note.name}). Do not record these checksums before that."
    )


def _install(partial: Path, root: Path) -> None:
    """Put the finished ``partial`` at ``root`` by renames (the old copy, if any, goes last)."""
    old = _old_path(root)
    _remove(old)
    if root.exists() or root.is_symlink():
        os.rename(root, old)
    os.rename(partial, root)
    _remove(old)


def build(
    name: str,
    progress: bool = False,
    jobs: int | None = None,
    *,
    force: bool = False,
    record: bool | None = None,
    wait: float | None = None,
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
        Worker processes (None: all cores; 1: in this process; 0 is refused).
    force : bool
        Rebuild an existing dataset whose files do not verify (or a plain file in its
        place); the old files are replaced only once the new build is complete.
    record : bool or None
        Write the fresh checksums into the manifest. None (default): only when the manifest
        has none yet. When checksums are recorded and ``record`` is not True, fresh files
        must reproduce them exactly.
    wait : float or None
        Seconds to wait while another process builds the same dataset (None: as long as
        it takes; 0: refuse at once). After the wait the dataset is usually built, and this
        build returns it.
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
    ManifestError
        The manifest is malformed (nothing is created).
    DatasetBusyError
        Another build of the dataset still runs after ``wait`` seconds.
    DatasetError
        Existing files that do not verify (without ``force``), an incomplete build, or a
        build that does not reproduce the recorded checksums (the fresh files stay in
        ``<name>.partial``).
    KeyboardInterrupt
        Ctrl-C: the workers are stopped, ``<name>.partial`` removed, nothing installed.

    Notes
    -----
    Transactional (docs/design.md §4.22): under the dataset's lock, the generator writes
    into ``<name>.partial/``; the files it reports are checked to be exactly those present;
    the checksums are recorded (new manifest or ``record=True``) and the directory installed
    by a rename. A failure or an interruption removes ``.partial`` and leaves any installed
    copy as it was.
    """
    where = {"manifest_dir": manifest_dir}
    jobs = check_jobs(jobs)
    wait = _check_wait(wait)
    manifest = read_manifest(name, **where)  # validated before anything is created
    root = dataset_dir(name, **where, data_root=data_root)
    manifest_file = manifest_path(name, **where)
    outputs = manifest.get("outputs", {})
    # a complete, verified dataset needs no lock: nothing is written (read-only data stays so)
    if not record and outputs and root.is_dir():
        if not _verify_files(root, outputs, manifest_file, name):
            if progress:
                print(
                    f"build: {config.display_path(root)} is already built and every file verifies."
                )
            return root
    with _build_lock(root, name, wait):
        # again under the lock: the build we may have waited for recorded and installed
        manifest = read_manifest(name, **where)
        outputs = manifest.get("outputs", {})
        if root.exists() or root.is_symlink():
            if not root.is_dir():
                problems = [f"{root}: is a file, not a dataset directory"]
            elif outputs:
                problems = _verify_files(root, outputs, manifest_file, name)
            else:
                problems = [f"{root}: exists but the manifest has no checksums"]
            if not problems and not record:
                if progress:
                    print(
                        f"build: {config.display_path(root)} is already built and every file "
                        "verifies."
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
        partial = _partial_path(root)
        _remove(partial)  # an unfinished build's: we hold the lock, so no build writes it
        partial.mkdir(parents=True)
        try:
            with engine.using_scheduler(scheduler):
                written = _kind(manifest).generate(manifest, partial, jobs, progress)
            fresh = _complete_set(name, partial, written)
        except BaseException:
            _remove(partial)
            raise
        if outputs and not record and fresh != outputs:
            raise DatasetError(_mismatch_message(name, root, fresh, outputs, manifest_file))
        _remove(_mismatch_path(root))
        if record or not outputs:
            manifest["outputs"] = fresh
            _write_manifest(name, manifest, **where)
        _install(partial, root)
    if progress:
        print(f"build: {len(fresh)} files in {config.display_path(root)}")
    return root


_LIST_COLUMNS = ["name", "generator", "scenes", "images", "recorded_files", "built", "path"]


def _list_row(path: Path) -> dict:
    if path.stem in EXTERNAL:
        outputs = _load_toml(path).get("outputs", {})
        return {
            "name": path.stem,
            "generator": EXTERNAL[path.stem][0] + " (in memory)",
            "scenes": 0,
            "images": 0,
            "recorded_files": len(outputs) if isinstance(outputs, dict) else 0,
            "built": True,
            "path": "-",
            "problem": "",
        }
    manifest = read_manifest(path.stem)
    outputs = manifest.get("outputs", {})
    return {
        "name": path.stem,
        "generator": manifest["generator"],
        "scenes": _kind(manifest).count(manifest),
        "images": sum(k.endswith(".png") for k in outputs),
        "recorded_files": len(outputs),
        "built": dataset_dir(path.stem).is_dir(),
        "path": str(dataset_dir(path.stem)),
        "problem": "",
    }


def list_datasets() -> pd.DataFrame:
    """One row per manifest: name, generator, scenes (or views), recorded PNG images, recorded
    files, built, path, problem.

    A manifest that cannot be read is listed with its ``problem`` (the :class:`ManifestError`
    message) instead of stopping the listing; ``problem`` is empty for the others.
    """
    rows = []
    for path in sorted(config.MANIFEST_DIR.glob("*.toml")):
        try:
            rows.append(_list_row(path))
        except (DatasetError, ValueError) as exc:
            rows.append(
                dict.fromkeys(_LIST_COLUMNS, "-")
                | {"name": path.stem, "scenes": 0, "images": 0, "recorded_files": 0}
                | {"built": False, "problem": str(exc)}
            )
    return pd.DataFrame(rows, columns=[*_LIST_COLUMNS, "problem"])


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
