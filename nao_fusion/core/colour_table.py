"""The exact colour map: a Sugeno system tabulated on every 24-bit sRGB colour, cached on disk.

:func:`nao_fusion.core.fuzzy.colour_map` with a :class:`~nao_fusion.core.fuzzy.SugenoSystem`
looks every pixel of a uint8 image up in the table of this module. The table holds, for each
of the 2²⁴ colours (r, g, b), ``system.evaluate(system.inputs_from_rgb([r, g, b]))`` as
float64, computed by those very functions on the whole cube in chunks. Both are elementwise:
an input's y does not depend on the other inputs of the call (``SugenoSystem.evaluate``,
Notes), and neither does its HSV or L*a*b* conversion (``tests/test_colour_table.py`` checks
both), so a lookup returns, bit for bit, what direct evaluation of the image returns, NaN in
the same places. Our choice, not the thesis's (docs/design.md §4.31).

Why float64: y lies in [0.5, 9.5); float32 keeps 24 bits, a step of 2⁻²⁰ ≈ 1e-6 near 9, a
thousand times the 1e-9 the exact path promises. The table is 2²⁴ × 8 bytes = 128 MiB.

Cache: one file per rule base, ``<key>.npy`` in ``config.cache_dir("colour-tables")``,
beside ``<key>.sha256`` (the SHA-256 of the file). The key is the SHA-256 of the rule base's
canonical content (variables, labels, breakpoints, rules in order, weights, scale, colour
space) and of the versions of the code that evaluates it (:data:`TABLE_VERSION`, nao-fusion,
numpy, scikit-image): another rule base, or another evaluation, gets another file. A file
whose size, header, checksum or spot check against direct evaluation does not match is
rebuilt, never used. Building takes a few seconds (``benchmarks/bench_colour.py`` reports it).
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import math
import os
import tempfile
from collections import OrderedDict
from pathlib import Path

import numpy as np

from nao_fusion import __version__, config
from nao_fusion.core.fuzzy import SugenoSystem

__all__ = [
    "N_COLOURS",
    "TABLE_VERSION",
    "ColourTable",
    "build_table",
    "cache_path",
    "colour_table",
    "content_key",
    "rgb_index",
]

#: Version of the table's definition; bump when evaluation or conversion changes meaning.
TABLE_VERSION = 2

#: Number of 24-bit colours.
N_COLOURS = 1 << 24

#: Colours checked against direct evaluation when a cached table is loaded.
SPOT_CHECKS = 512

_MEMORY: OrderedDict[str, ColourTable] = OrderedDict()
_MEMORY_SIZE = 4  # tables kept in memory (128 MiB each)


def _num(v: float) -> str:
    v = float(v)
    return v.hex() if math.isfinite(v) else repr(v)


def canonical_form(system: SugenoSystem) -> dict:
    """The content of a rule base that its outputs depend on, as plain JSON-able data.

    Floats are written exactly (``float.hex``); rules keep their order (it breaks ties of
    the strongest rule); labels keep theirs. Names, descriptions and line numbers, which do
    not change y, are left out.
    """
    if not isinstance(system, SugenoSystem):
        raise TypeError(f"system: expected a SugenoSystem, got {type(system).__name__}")
    import skimage

    return {
        "table_version": TABLE_VERSION,
        "nao_fusion": __version__,
        "numpy": np.__version__,
        "skimage": skimage.__version__,
        "space": system.space,
        "period": _num(system.period),
        "scale": sorted((k, _num(v)) for k, v in system.scale.items()),
        "variables": [
            {
                "name": var.name,
                "terms": [
                    [label, mf.kind, [_num(p) for p in mf.params], _num(mf.period)]
                    for label, mf in var.terms.items()
                ],
            }
            for var in system.variables
        ],
        "rules": [[list(map(list, r.premise)), r.colour, _num(r.weight)] for r in system.rules],
    }


def content_key(system: SugenoSystem) -> str:
    """SHA-256 (hex) of :func:`canonical_form`: the name of the system's cached table."""
    text = json.dumps(canonical_form(system), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def rgb_index(image) -> np.ndarray:
    """Table index r·2¹⁶ + g·2⁸ + b of every pixel of a uint8 RGB image (..., 3), as intp.

    Raises
    ------
    ValueError
        ``image`` is not uint8 or its last axis is not 3.
    """
    arr = np.asarray(image)
    if arr.dtype != np.uint8:
        raise ValueError(f"image: expected dtype uint8 (0–255) RGB, got {arr.dtype}")
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"image: expected an array of shape (..., 3), got shape {arr.shape}")
    idx = arr[..., 0].astype(np.intp)
    idx <<= 8
    idx |= arr[..., 1]
    idx <<= 8
    idx |= arr[..., 2]
    return idx


def build_table(system: SugenoSystem, levels=None, *, chunk_red: int = 4) -> np.ndarray:
    """y of every colour of the lattice ``levels``³, computed in chunks, float64.

    Parameters
    ----------
    system : SugenoSystem
        With ``space`` "hsv" or "lab".
    levels : array_like of int in 0…255, optional
        The grey levels of each channel (default all 256: the full 24-bit table). A shorter
        list builds a sub-cube the same way (tests use one).
    chunk_red : int
        Red levels per chunk (4 of 256: 2¹⁸ colours; small chunks stay in the CPU caches).

    Returns
    -------
    ndarray (L³,) float64
        Entry ``(i·L + j)·L + k`` is y of (levels[i], levels[j], levels[k]); NaN = no colour.
    """
    if not isinstance(system, SugenoSystem):
        raise TypeError(f"system: expected a SugenoSystem, got {type(system).__name__}")
    lv = np.arange(256) if levels is None else np.asarray(levels)
    if lv.ndim != 1 or lv.size == 0 or lv.min() < 0 or lv.max() > 255:
        raise ValueError(f"levels: expected a non-empty 1-D list of grey levels 0…255, got {lv}")
    lv = lv.astype(np.uint8)
    n = lv.size
    g, b = (a.ravel() for a in np.meshgrid(lv, lv, indexing="ij"))
    out = np.empty(n**3, dtype=np.float64)
    for start in range(0, n, chunk_red):
        reds = lv[start : start + chunk_red]
        rgb = np.empty((reds.size, n * n, 3), dtype=np.uint8)
        rgb[..., 0] = reds[:, None]
        rgb[..., 1] = g
        rgb[..., 2] = b
        rgb = rgb.reshape(-1, 3)
        out[start * n * n : (start + reds.size) * n * n] = system.evaluate(
            system.inputs_from_rgb(rgb)
        )
    return out


def cache_path(system: SugenoSystem) -> Path:
    """Where the table of ``system`` is cached (the file may not exist yet)."""
    return config.cache_dir("colour-tables") / f"{content_key(system)}.npy"


class ColourTable:
    """The exact 24-bit table of one Sugeno system (use :func:`colour_table` to get one).

    Attributes
    ----------
    system : SugenoSystem
    key : str
        :func:`content_key` of the system.
    table : ndarray (2²⁴,) float64, read-only
        y of colour r·2¹⁶ + g·2⁸ + b.
    source : str
        "built" or "cache" (how this instance got its table).
    """

    def __init__(self, system: SugenoSystem, table: np.ndarray, key: str, source: str):
        self.system = system
        self.table = table
        self.key = key
        self.source = source

    def __call__(self, image, *, order: str = "rgb") -> np.ndarray:
        """y (float64, NaN = no colour) for each pixel of a uint8 image of shape (..., 3)."""
        if order not in ("rgb", "bgr"):
            raise ValueError(f"order: expected 'rgb' or 'bgr', got {order!r}")
        arr = np.asarray(image)
        if order == "bgr" and arr.ndim >= 1:
            arr = arr[..., ::-1]
        return self.table[rgb_index(arr)]


def colour_table(system: SugenoSystem, *, cache: bool = True) -> ColourTable:
    """The exact table of ``system``: from memory, else from the disk cache, else built.

    Parameters
    ----------
    system : SugenoSystem
    cache : bool
        Read and write the disk cache (:func:`cache_path`); False builds in memory only.

    A cached file is used only if its checksum, header and :data:`SPOT_CHECKS` colours
    evaluated directly all agree; otherwise it is rebuilt and replaced. Two processes that
    need the same table at once build it once (a lock file beside it).
    """
    key = content_key(system)
    if key in _MEMORY:
        _MEMORY.move_to_end(key)
        return _MEMORY[key]
    if not cache:
        return _remember(ColourTable(system, _readonly(build_table(system)), key, "built"))
    path = cache_path(system)
    with _lock(path):
        table = _load(path, system)
        source = "cache"
        if table is None:
            table = build_table(system)
            _save(path, table)
            source = "built"
    return _remember(ColourTable(system, _readonly(table), key, source))


def _readonly(a: np.ndarray) -> np.ndarray:
    if a.flags.writeable:
        a.flags.writeable = False
    return a


def _remember(t: ColourTable) -> ColourTable:
    _MEMORY[t.key] = t
    while len(_MEMORY) > _MEMORY_SIZE:
        _MEMORY.popitem(last=False)
    return t


def forget() -> None:
    """Drop the tables kept in memory (the disk cache stays)."""
    _MEMORY.clear()


@contextlib.contextmanager
def _lock(path: Path):
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no inter-process lock
        yield
        return
    with open(path.with_suffix(".lock"), "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _digest_path(path: Path) -> Path:
    return path.with_suffix(".sha256")


def _load(path: Path, system: SugenoSystem) -> np.ndarray | None:
    """The cached table at ``path``, or None when it is missing or does not check out."""
    digest = _digest_path(path)
    if not (path.is_file() and digest.is_file()):
        return None
    data = path.read_bytes()
    if hashlib.sha256(data).hexdigest() != digest.read_text(encoding="ascii").strip():
        return None
    try:
        buf = io.BytesIO(data)
        version = np.lib.format.read_magic(buf)
        read_header = {
            (1, 0): np.lib.format.read_array_header_1_0,
            (2, 0): np.lib.format.read_array_header_2_0,
        }.get(version)
        if read_header is None:
            return None
        shape, fortran, dtype = read_header(buf)
    except (ValueError, OSError):
        return None
    if shape != (N_COLOURS,) or fortran or dtype != np.dtype("<f8"):
        return None
    if len(data) - buf.tell() != N_COLOURS * 8:
        return None
    table = np.frombuffer(data, dtype="<f8", count=N_COLOURS, offset=buf.tell())
    rng = np.random.default_rng(int(content_key(system)[:8], 16))
    idx = rng.integers(0, N_COLOURS, SPOT_CHECKS)
    rgb = np.stack([idx >> 16, (idx >> 8) & 255, idx & 255], axis=-1).astype(np.uint8)
    direct = system.evaluate(system.inputs_from_rgb(rgb))
    if not np.array_equal(table[idx], direct, equal_nan=True):
        return None
    return table


def _save(path: Path, table: np.ndarray) -> None:
    """Write the table, then its checksum, each atomically (a temporary file, then rename)."""

    def write(target: Path, fill) -> None:
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as fh:
                fill(fh)
            os.replace(tmp, target)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise

    write(path, lambda fh: np.save(fh, table, allow_pickle=False))
    with open(path, "rb") as fh:
        digest = hashlib.file_digest(fh, "sha256").hexdigest()
    write(_digest_path(path), lambda fh: fh.write(digest.encode("ascii") + b"\n"))
