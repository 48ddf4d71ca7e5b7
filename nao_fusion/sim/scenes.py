"""Scenes rendered by pybullet: a textured room, coloured balls, distractors, textured meshes.

The thesis's images are not public (docs/thesis.md, What we have), so every experiment runs on scenes
rendered by pybullet in DIRECT mode with the CPU TinyRenderer (docs/design.md §5).

A scene is *data*: a frozen :class:`Scene` dataclass (balls, distractor boxes, textured mesh
objects, a room and one :class:`~nao_fusion.sim.lighting.Lighting`). :func:`build_bodies` turns
it into pybullet bodies; :func:`render` renders it through one camera model, and
:func:`render_rig` through every camera of a rig *at the same moment* (same scene, same
lighting, different poses and sensors), as in thesis Figs 3.12 and 3.15. Rendering is a pure
function of ``(scene, camera, seed)``: the same arguments give the same bytes.

Images everywhere in ``nao_fusion.sim`` are **RGB** ``uint8`` arrays of shape (H, W, 3)
(pybullet's order; convert with ``image[..., ::-1]`` for OpenCV's BGR functions).

Radiometry (our choice, documented because the renderer is not physically based): the
rasteriser works on *linear* reflectances in [0, 1] — ball albedos given in sRGB
(:data:`BALL_ALBEDO_SRGB`) are decoded to linear before they are handed to pybullet, and the
procedural textures are written as linear reflectance × 255. The 8-bit linear raster ×
``lighting.rgb`` is the scene radiance passed to the camera's sensor pipeline
(:mod:`nao_fusion.sim.cameras`), which adds exposure, noise, white balance, gamma and JPEG.
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import hashlib
import os
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import pandas as pd

from nao_fusion import config
from nao_fusion.core import colours
from nao_fusion.core.scalars import is_real_number, is_whole_number
from nao_fusion.sim.cameras import Camera, Rig, apply_depth_sensor, apply_sensor
from nao_fusion.sim.lighting import Lighting

__all__ = [
    "BALL_ALBEDO_SRGB",
    "Ball",
    "Box",
    "Frame",
    "MeshObject",
    "Raster",
    "Room",
    "Scene",
    "add_mesh_body",
    "ball_scene",
    "ball_truth",
    "build_bodies",
    "cache_dir",
    "cached_file",
    "motion_blur",
    "raster",
    "render",
    "render_rig",
    "scene_centroid",
    "srgb_to_linear",
]

#: Version of the geometry/texture generators; part of every cache file name.
GENERATOR_VERSION = "1"

#: Diffuse albedo of each ball colour, sRGB in [0, 1]. Thesis: not available (the balls are
#: only called "plain single colour", §2.1). Our choice: plausible saturated toy-ball
#: plastics (picked by eye, not measured), each checked (tests/test_sim.py) to fall in the
#: hue band of the published nine-colour partition cited in
#: docs/design.md §9 (D9) (hues: blue 224°, purple 281°, pink 328°, red 0°,
#: brown 25°, orange 33°, yellow 52°, green 138°, cyan 190°). Blue is deliberately a *dark*
#: royal blue (V = 0.62): the hard case for a grey-level Hough transform (docs/design.md §7.2).
BALL_ALBEDO_SRGB: dict[str, tuple[float, float, float]] = {
    "blue": (0.08, 0.22, 0.62),
    "purple": (0.45, 0.18, 0.58),
    "pink": (0.95, 0.42, 0.70),
    "red": (0.80, 0.08, 0.08),
    "brown": (0.46, 0.26, 0.12),
    "orange": (0.98, 0.56, 0.05),
    "yellow": (0.95, 0.84, 0.10),
    "green": (0.12, 0.56, 0.25),
    "cyan": (0.08, 0.68, 0.80),
}

#: Specular reflectance of the glossy plastic balls (grey, so highlights take the lamp colour).
BALL_SPECULAR = 0.35


def srgb_to_linear(rgb) -> np.ndarray:
    """sRGB-encoded values in [0, 1] → linear values (IEC 61966-2-1 EOTF, via colour-science)."""
    import colour

    return np.asarray(colour.cctf_decoding(np.asarray(rgb, dtype=float), "sRGB"))


# --------------------------------------------------------------------------------------------
# Scene description
# --------------------------------------------------------------------------------------------


def _vec(value, n: int, argument: str) -> tuple[float, ...]:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{argument}: expected {n} finite numbers, got {value!r}")
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class Ball:
    """A plain-coloured ball resting on the floor.

    Parameters
    ----------
    colour : str
        One of :data:`nao_fusion.core.colours.COLOURS`; its albedo is ``BALL_ALBEDO_SRGB[colour]``
        unless ``albedo_srgb`` is given.
    position : (x, y)
        Floor position of the ball's centre (m, world frame: x forward from the robot,
        y to its left, z up). The ball rests on the floor: its centre is at z = radius.
    radius : float
        Metres (default 0.05 m: a 10 cm toy ball; thesis: size not available).
    albedo_srgb : (r, g, b) or None
        Override of the diffuse albedo, sRGB in [0, 1].
    """

    colour: str
    position: tuple[float, float]
    radius: float = 0.05
    albedo_srgb: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        colours.colour_index(self.colour)
        object.__setattr__(self, "position", _vec(self.position, 2, "position"))
        if not (np.isfinite(self.radius) and 0.005 <= self.radius <= 1.0):
            raise ValueError(f"radius: expected metres in [0.005, 1], got {self.radius!r}")
        if self.albedo_srgb is not None:
            alb = _vec(self.albedo_srgb, 3, "albedo_srgb")
            if min(alb) < 0 or max(alb) > 1:
                raise ValueError(f"albedo_srgb: expected values in [0, 1], got {alb}")
            object.__setattr__(self, "albedo_srgb", alb)

    @property
    def centre(self) -> np.ndarray:
        """World position of the centre (m), shape (3,)."""
        return np.array([self.position[0], self.position[1], self.radius])

    @property
    def albedo(self) -> tuple[float, float, float]:
        """Diffuse albedo, sRGB in [0, 1]."""
        return self.albedo_srgb or BALL_ALBEDO_SRGB[self.colour]


@dataclass(frozen=True)
class Box:
    """A distractor box standing on the floor (a piece of furniture, a carton…).

    Parameters
    ----------
    position : (x, y)
        Floor position of the box centre (m).
    size : (sx, sy, sz)
        Edge lengths (m).
    yaw : float
        Rotation about z (rad).
    albedo_srgb : (r, g, b)
        Diffuse albedo, sRGB in [0, 1].
    """

    position: tuple[float, float]
    size: tuple[float, float, float] = (0.3, 0.3, 0.3)
    yaw: float = 0.0
    albedo_srgb: tuple[float, float, float] = (0.55, 0.5, 0.45)

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _vec(self.position, 2, "position"))
        size = _vec(self.size, 3, "size")
        if min(size) <= 0:
            raise ValueError(f"size: expected positive edge lengths, got {size}")
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "albedo_srgb", _vec(self.albedo_srgb, 3, "albedo_srgb"))


@dataclass(frozen=True)
class MeshObject:
    """A textured mesh body, e.g. a model shipped in ``pybullet_data`` (chapter 4 objects).

    Parameters
    ----------
    path : str
        A ``.urdf`` or ``.obj`` file; a relative path is looked up in
        ``pybullet_data.getDataPath()`` (e.g. ``"duck_vhacd.urdf"``, ``"teddy_vhacd.urdf"``,
        ``"soccerball.obj"``).
    position : (x, y, z)
        Base position (m).
    orientation : (roll, pitch, yaw)
        Euler angles (rad), pybullet's convention.
    scale : float
        Global scaling of the mesh.
    texture : str or None
        Optional PNG/JPG texture (relative paths looked up in ``pybullet_data`` too).
    rgba : (r, g, b, a) or None
        Optional colour multiplier (linear, [0, 1]); None keeps the model's own.
    label : str
        Name used in segmentation ground truth.
    """

    path: str
    position: tuple[float, float, float] = (1.5, 0.0, 0.0)
    orientation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale: float = 1.0
    texture: str | None = None
    rgba: tuple[float, float, float, float] | None = None
    label: str = "object"

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _vec(self.position, 3, "position"))
        object.__setattr__(self, "orientation", _vec(self.orientation, 3, "orientation"))
        if not self.path.endswith((".urdf", ".obj")):
            raise ValueError(f"path: expected a .urdf or .obj file, got {self.path!r}")
        if not (np.isfinite(self.scale) and self.scale > 0):
            raise ValueError(f"scale: expected a positive number, got {self.scale!r}")
        if self.rgba is not None:
            object.__setattr__(self, "rgba", _vec(self.rgba, 4, "rgba"))


@dataclass(frozen=True)
class Room:
    """A rectangular room with a textured floor and four textured walls.

    Parameters
    ----------
    x_range, y_range : (min, max)
        Floor extent (m); the robot stands near the origin looking along +x.
    height : float
        Wall height (m).
    floor : {"parquet", "tiles", "carpet"}
        Procedural floor texture.
    floor_tint, wall_tint : (r, g, b)
        Mean linear reflectance of floor and walls (neutral-ish, so that the balls are
        the only saturated things in the room unless distractors say otherwise).
    texture_seed : int
        Seed of the procedural textures.
    """

    x_range: tuple[float, float] = (-1.5, 5.0)
    y_range: tuple[float, float] = (-3.0, 3.0)
    height: float = 2.5
    floor: str = "parquet"
    floor_tint: tuple[float, float, float] = (0.30, 0.25, 0.19)
    wall_tint: tuple[float, float, float] = (0.62, 0.60, 0.56)
    texture_seed: int = 0

    def __post_init__(self) -> None:
        if self.floor not in _FLOOR_KINDS:
            raise ValueError(f"floor: expected one of {_FLOOR_KINDS}, got {self.floor!r}")
        for name in ("x_range", "y_range"):
            lo, hi = _vec(getattr(self, name), 2, name)
            if not lo < hi:
                raise ValueError(f"{name}: expected (min, max) with min < max, got {(lo, hi)}")
            object.__setattr__(self, name, (lo, hi))
        object.__setattr__(self, "floor_tint", _vec(self.floor_tint, 3, "floor_tint"))
        object.__setattr__(self, "wall_tint", _vec(self.wall_tint, 3, "wall_tint"))


@dataclass(frozen=True)
class Scene:
    """Everything a rig sees at one moment.

    Parameters
    ----------
    balls : tuple of Ball
    lighting : Lighting
    room : Room
    distractors : tuple of Box
    objects : tuple of MeshObject
    scene_id : str
        Free label carried into dataset tables.
    """

    balls: tuple[Ball, ...] = ()
    lighting: Lighting = field(default_factory=Lighting)
    room: Room = field(default_factory=Room)
    distractors: tuple[Box, ...] = ()
    objects: tuple[MeshObject, ...] = ()
    scene_id: str = ""

    def __post_init__(self) -> None:
        for name, kind in (("balls", Ball), ("distractors", Box), ("objects", MeshObject)):
            items = tuple(getattr(self, name))
            bad = [type(x).__name__ for x in items if not isinstance(x, kind)]
            if bad:
                raise TypeError(f"{name}: expected {kind.__name__} items, got {bad}")
            object.__setattr__(self, name, items)
        if not isinstance(self.lighting, Lighting):
            raise TypeError(f"lighting: expected Lighting, got {type(self.lighting).__name__}")
        if not isinstance(self.room, Room):
            raise TypeError(f"room: expected Room, got {type(self.room).__name__}")


# --------------------------------------------------------------------------------------------
# Deterministic meshes and textures in a cache directory
# --------------------------------------------------------------------------------------------

_FLOOR_KINDS = ("parquet", "tiles", "carpet")


#: Environment variable that moves the simulator cache (default: :func:`cache_dir`).
CACHE_ENV = "NAO_FUSION_SIM_CACHE"


def cache_dir() -> Path:
    """Directory of generated meshes and textures: ``$NAO_FUSION_SIM_CACHE``, else the
    per-user cache directory (``platformdirs.user_cache_dir("nao-fusion") / "sim"``, e.g.
    ``~/.cache/nao-fusion/sim`` on Linux).

    Every file in it is a deterministic function of its name, so it can be deleted at any
    time; :func:`cached_file` checks each one against its checksum before use. Our choice
    (docs/design.md §4.24): a folder of the user's own, never a predictable name in the
    shared ``/tmp``, where another local user could create it first and plant files.

    Raises
    ------
    PermissionError
        The directory belongs to another user or others may write into it (the message says
        how to fix it).
    """
    env = os.environ.get(CACHE_ENV)
    if env:
        path = Path(env).expanduser()
    else:
        import platformdirs

        path = Path(platformdirs.user_cache_dir("nao-fusion", appauthor=False)) / "sim"
    return config.private_dir(path, what="the simulator cache", env=CACHE_ENV)


def _write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a private temporary file and a rename."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def cached_file(name: str, make) -> Path:
    """``cache_dir() / name``, checked before use; (re)made by ``make()`` when needed.

    The SHA-256 of the bytes ``make()`` returned is kept beside the file (``<name>.sha256``).
    On every call the file is hashed and compared with it: a file that is missing,
    truncated, altered or without its checksum is made again (same bytes: every cached file
    is a deterministic function of its name), so one damaged file never breaks a build.

    Parameters
    ----------
    name : str
        File name inside the cache (it carries the generator version and parameters).
    make : callable
        ``make() -> bytes``, the file's content.

    Returns
    -------
    Path
        The verified file.
    """
    folder = cache_dir()
    path = folder / name
    digest_path = folder / f"{name}.sha256"
    with contextlib.suppress(OSError, UnicodeDecodeError):
        expected = digest_path.read_text(encoding="ascii").strip()
        if path.is_file() and hashlib.sha256(path.read_bytes()).hexdigest() == expected:
            return path
    data = make()
    _write_atomic(path, data)
    _write_atomic(digest_path, (hashlib.sha256(data).hexdigest() + "\n").encode("ascii"))
    return path


def sphere_obj(n_lat: int = 32, n_lon: int = 64) -> Path:
    """A unit UV sphere OBJ with per-vertex normals (smooth shading) and UVs.

    ``n_lat × n_lon`` = 32 × 64 gives 3 968 triangles; pybullet's default sphere has 10 facets
    around, which shows as a polygon outline and facetted shading at 30 px radius.
    """
    return cached_file(
        f"sphere_v{GENERATOR_VERSION}_{n_lat}x{n_lon}.obj", lambda: _sphere_bytes(n_lat, n_lon)
    )


def _sphere_bytes(n_lat: int, n_lon: int) -> bytes:
    theta = np.pi * np.arange(n_lat + 1) / n_lat
    phi = 2 * np.pi * np.arange(n_lon + 1) / n_lon
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    xyz = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1)
    uv = np.stack(
        np.meshgrid(np.arange(n_lat + 1) / n_lat, np.arange(n_lon + 1) / n_lon, indexing="ij")[
            ::-1
        ],
        -1,
    )
    uv[..., 1] = 1.0 - uv[..., 1]
    w = n_lon + 1
    i, j = np.meshgrid(np.arange(n_lat), np.arange(n_lon), indexing="ij")
    a = (i * w + j + 1).ravel()
    b, c, d = a + 1, a + w, a + w + 1
    top = (i > 0).ravel()
    bottom = (i < n_lat - 1).ravel()
    faces = np.concatenate([np.stack([a, c, b], 1)[top], np.stack([b, c, d], 1)[bottom]])
    lines = [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in xyz.reshape(-1, 3)]
    lines += [f"vt {u:.6f} {v:.6f}" for u, v in uv.reshape(-1, 2)]
    lines += [f"vn {x:.6f} {y:.6f} {z:.6f}" for x, y, z in xyz.reshape(-1, 3)]
    lines += [f"f {p}/{p}/{p} {q}/{q}/{q} {r}/{r}/{r}" for p, q, r in faces]
    return ("\n".join(lines) + "\n").encode()


def quad_obj(repeat_u: float, repeat_v: float) -> Path:
    """A unit square in the xy plane (normal +z) with UVs tiled ``repeat_u × repeat_v`` times."""
    text = (
        "v -0.5 -0.5 0\nv 0.5 -0.5 0\nv 0.5 0.5 0\nv -0.5 0.5 0\n"
        f"vt 0 0\nvt {repeat_u:.3f} 0\nvt {repeat_u:.3f} {repeat_v:.3f}\nvt 0 {repeat_v:.3f}\n"
        "vn 0 0 1\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n"
    )
    return cached_file(
        f"quad_v{GENERATOR_VERSION}_{repeat_u:.3f}x{repeat_v:.3f}.obj", lambda: text.encode()
    )


def _smooth_noise(rng: np.random.Generator, size: int, cells: int) -> np.ndarray:
    """Tileable value noise in [−1, 1]: random grid of ``cells²`` values, bicubic upsampled."""
    grid = rng.uniform(-1, 1, (cells, cells)).astype(np.float32)
    tiled = np.tile(grid, (3, 3))
    up = cv2.resize(tiled, (3 * size, 3 * size), interpolation=cv2.INTER_CUBIC)
    return up[size : 2 * size, size : 2 * size]


def procedural_texture(kind: str, tint, seed: int, size: int = 512) -> np.ndarray:
    """A tileable procedural texture, RGB uint8 = linear reflectance × 255.

    Parameters
    ----------
    kind : {"parquet", "tiles", "carpet", "plaster"}
    tint : (r, g, b)
        Mean linear reflectance.
    seed : int
    size : int
        Side in pixels.
    """
    rng = np.random.default_rng([seed, _FLOOR_KINDS.index(kind) if kind in _FLOOR_KINDS else 9])
    tint = np.asarray(tint, dtype=np.float32)
    yy, xx = np.mgrid[0:size, 0:size].astype(np.float32) / size
    grain = 0.03 * rng.standard_normal((size, size)).astype(np.float32)
    if kind == "parquet":
        n_planks = 8
        plank = np.floor(yy * n_planks).astype(int)
        offset = rng.uniform(0, 1, n_planks)[plank]
        shade = rng.uniform(-0.18, 0.18, (n_planks, 4))
        seg = np.floor((xx + offset) * 4).astype(int) % 4
        base = shade[plank, seg]
        rings = 0.08 * np.sin(2 * np.pi * (yy * n_planks * 6 + 3 * _smooth_noise(rng, size, 8)))
        lum = 1 + base + rings + grain
        edge = (np.abs((yy * n_planks) % 1 - 0.5) > 0.47) | (np.abs((xx + offset) * 4 % 1) < 0.01)
        lum = np.where(edge, 0.55, lum)
    elif kind == "tiles":
        tile = np.floor(xx * 4) + np.floor(yy * 4)
        lum = 1 + 0.06 * (tile % 2) + 0.08 * _smooth_noise(rng, size, 16) + grain
        grout = (np.abs(xx * 4 % 1 - 0.5) > 0.48) | (np.abs(yy * 4 % 1 - 0.5) > 0.48)
        lum = np.where(grout, 0.6, lum)
    elif kind == "carpet":
        lum = 1 + 0.12 * _smooth_noise(rng, size, 32) + 2.5 * grain
    elif kind == "plaster":
        lum = 1 + 0.05 * _smooth_noise(rng, size, 6) + 0.04 * _smooth_noise(rng, size, 48)
        lum = lum + 0.5 * grain
    else:
        raise ValueError(f"kind: expected one of {(*_FLOOR_KINDS, 'plaster')}, got {kind!r}")
    rgb = np.clip(lum[..., None] * tint, 0, 1)
    return np.round(rgb * 255).astype(np.uint8)


def texture_png(kind: str, tint, seed: int) -> Path:
    """Write (once) :func:`procedural_texture` as PNG in :func:`cache_dir`; the checked path."""
    key = hashlib.sha256(repr((kind, tuple(np.round(tint, 4)), seed)).encode()).hexdigest()[:12]
    name = f"tex_v{GENERATOR_VERSION}_{kind}_{key}.png"

    def make() -> bytes:
        rgb = procedural_texture(kind, tint, seed)
        ok, buf = cv2.imencode(".png", rgb[..., ::-1])
        if not ok:  # pragma: no cover - OpenCV failure
            raise RuntimeError(f"could not encode texture {name}")
        return buf.tobytes()

    return cached_file(name, make)


# --------------------------------------------------------------------------------------------
# Scene → pybullet bodies
# --------------------------------------------------------------------------------------------

#: Lines pybullet's C code prints on import ("pybullet build time: …") and on connect
#: ("argv[0]=…"): banners, not diagnostics.
_PYBULLET_BANNERS = ("pybullet build time:", "argv[0]=")


@contextlib.contextmanager
def _pybullet_banners_filtered():
    """Drop pybullet's banner lines, written by C code straight to file descriptors 1 and 2.

    Python's ``sys.stdout`` never sees them (so ``contextlib.redirect_stdout`` cannot), hence
    descriptors 1 and 2 point at a temporary file for the duration of the block and are
    restored afterwards. Any other line written meanwhile is a real message: it is written
    to ``sys.stderr`` once the descriptors are restored.
    """
    libc = ctypes.CDLL(None)
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    libc.fflush(None)  # C's stdout is block-buffered on pipes: flush what came before
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    try:
        with tempfile.TemporaryFile() as sink:
            for fd in saved:
                os.dup2(sink.fileno(), fd)
            try:
                yield
            finally:
                libc.fflush(None)  # the banners still sit in C's buffer until flushed
                for fd, copy in saved.items():
                    os.dup2(copy, fd)
                sink.seek(0)
                text = sink.read().decode("utf-8", errors="replace")
                kept = [
                    line
                    for line in text.splitlines(keepends=True)
                    if not line.startswith(_PYBULLET_BANNERS)
                ]
                if kept:
                    sys.stderr.write("".join(kept))
                    sys.stderr.flush()
    finally:
        for copy in saved.values():
            os.close(copy)


def _pybullet():
    """The ``pybullet`` module, imported (the first time) without its build-time banner."""
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    with _pybullet_banners_filtered():
        import pybullet
    return pybullet


def _data_path(path: str) -> str:
    p = Path(path)
    if p.is_absolute():
        return str(p)
    import pybullet_data

    full = Path(pybullet_data.getDataPath()) / p
    if not full.exists():
        raise FileNotFoundError(f"path: {path!r} is neither absolute nor in pybullet_data")
    return str(full)


def add_mesh_body(client, obj: MeshObject) -> int:
    """Add a :class:`MeshObject` to a pybullet client and return its body id.

    ``.urdf`` files are loaded with ``loadURDF`` (fixed base, ``globalScaling``), ``.obj``
    files become a visual-only multibody; an optional texture replaces the model's own.
    """
    p = _pybullet()

    path = _data_path(obj.path)
    quat = client.getQuaternionFromEuler(obj.orientation)
    if path.endswith(".urdf"):
        body = client.loadURDF(path, obj.position, quat, useFixedBase=True, globalScaling=obj.scale)
    else:
        vis = client.createVisualShape(p.GEOM_MESH, fileName=path, meshScale=[obj.scale] * 3)
        body = client.createMultiBody(0, -1, vis, basePosition=obj.position, baseOrientation=quat)
    kwargs = {}
    if obj.texture is not None:
        kwargs["textureUniqueId"] = client.loadTexture(_data_path(obj.texture))
    if obj.rgba is not None:
        kwargs["rgbaColor"] = list(obj.rgba)
    if kwargs:
        client.changeVisualShape(body, -1, **kwargs)
    return body


def _add_quad(client, size_uv, position, euler, texture_id: int, tile_m: float) -> int:
    p = _pybullet()

    su, sv = size_uv
    mesh = quad_obj(round(su / tile_m, 3), round(sv / tile_m, 3))
    vis = client.createVisualShape(p.GEOM_MESH, fileName=str(mesh), meshScale=[su, sv, 1.0])
    body = client.createMultiBody(
        0, -1, vis, basePosition=position, baseOrientation=client.getQuaternionFromEuler(euler)
    )
    client.changeVisualShape(body, -1, textureUniqueId=texture_id, rgbaColor=[1, 1, 1, 1])
    return body


def build_bodies(scene: Scene, client) -> dict[int, tuple[str, int]]:
    """Create the pybullet bodies of ``scene`` in ``client`` (after ``resetSimulation``).

    Returns
    -------
    dict
        body id → (kind, index): kind in {"floor", "wall", "ball", "distractor", "object"},
        index into the scene's tuple of that kind (0 for the floor, 0–3 for walls).
    """
    p = _pybullet()

    room = scene.room
    bodies: dict[int, tuple[str, int]] = {}
    (x0, x1), (y0, y1), h = room.x_range, room.y_range, room.height
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    floor_tex = client.loadTexture(str(texture_png(room.floor, room.floor_tint, room.texture_seed)))
    wall_tex = client.loadTexture(str(texture_png("plaster", room.wall_tint, room.texture_seed)))
    floor = _add_quad(client, (x1 - x0, y1 - y0), (cx, cy, 0.0), (0, 0, 0), floor_tex, 1.2)
    bodies[floor] = ("floor", 0)
    walls = [  # (size along quad u, v), centre, euler: the quad normal (+z) must face inwards
        ((h, y1 - y0), (x1, cy, h / 2), (0, -np.pi / 2, 0)),
        ((h, y1 - y0), (x0, cy, h / 2), (0, np.pi / 2, 0)),
        ((x1 - x0, h), (cx, y1, h / 2), (np.pi / 2, 0, 0)),
        ((x1 - x0, h), (cx, y0, h / 2), (-np.pi / 2, 0, 0)),
    ]
    for k, (size, pos, euler) in enumerate(walls):
        bodies[_add_quad(client, size, pos, euler, wall_tex, 1.5)] = ("wall", k)

    sphere = str(sphere_obj())
    for k, ball in enumerate(scene.balls):
        albedo = srgb_to_linear(ball.albedo)
        vis = client.createVisualShape(
            p.GEOM_MESH,
            fileName=sphere,
            meshScale=[ball.radius] * 3,
            rgbaColor=[*albedo, 1.0],
            specularColor=[BALL_SPECULAR] * 3,
        )
        bodies[client.createMultiBody(0, -1, vis, basePosition=ball.centre.tolist())] = ("ball", k)
    for k, box in enumerate(scene.distractors):
        half = [s / 2 for s in box.size]
        vis = client.createVisualShape(
            p.GEOM_BOX,
            halfExtents=half,
            rgbaColor=[*srgb_to_linear(box.albedo_srgb), 1.0],
            specularColor=[0.05] * 3,
        )
        body = client.createMultiBody(
            0,
            -1,
            vis,
            basePosition=[box.position[0], box.position[1], half[2]],
            baseOrientation=client.getQuaternionFromEuler((0, 0, box.yaw)),
        )
        bodies[body] = ("distractor", k)
    for k, obj in enumerate(scene.objects):
        bodies[add_mesh_body(client, obj)] = ("object", k)
    return bodies


class _World:
    """The one pybullet DIRECT client of this process, holding the last scene built."""

    def __init__(self) -> None:
        self.pid: int | None = None
        self.client = None
        self.scene: tuple | None = None  # the geometry of the scene last built
        self.bodies: dict[int, tuple[str, int]] = {}

    def ensure(self, scene: Scene):
        p = _pybullet()
        from pybullet_utils import bullet_client

        if self.pid != os.getpid():  # first use, or a forked child: never share a client
            with _pybullet_banners_filtered():
                self.client = bullet_client.BulletClient(connection_mode=p.DIRECT)
            self.pid = os.getpid()
            self.scene = None
            atexit.register(self.close)
        key = (scene.balls, scene.room, scene.distractors, scene.objects)  # not the lighting
        if self.scene != key:
            self.client.resetSimulation()
            self.bodies = build_bodies(scene, self.client)
            self.scene = key
        return self.client, self.bodies

    def close(self) -> None:
        """Disconnect this process's client before interpreter shutdown.

        Left to ``BulletClient.__del__``, the disconnect runs while pybullet is half torn
        down and prints "TypeError: catching classes that do not inherit from BaseException".
        """
        p = _pybullet()

        client = self.client
        if client is not None and self.pid == os.getpid() and client._client >= 0:
            p.disconnect(physicsClientId=client._client)
            client._client = -1  # nothing left for __del__ to do
        self.client, self.pid, self.scene, self.bodies = None, None, None, {}


_WORLD = _World()


# --------------------------------------------------------------------------------------------
# Rendering
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Raster:
    """What the renderer sees through a camera's optics, before any sensor.

    Attributes
    ----------
    radiance : ndarray (H, W, 3) float32
        Linear scene radiance (8-bit linear raster / 255 × ``lighting.rgb``).
    depth_m : ndarray (H, W) float32
        True z-depth along the optical axis (m), from pybullet's depth buffer.
    segmentation : ndarray (H, W) int32
        pybullet body id per pixel (−1 = nothing).
    bodies : dict
        body id → (kind, index), see :func:`build_bodies`.
    """

    radiance: np.ndarray
    depth_m: np.ndarray
    segmentation: np.ndarray
    bodies: dict


def depth_buffer_to_metres(zbuffer: np.ndarray, near: float, far: float) -> np.ndarray:
    """OpenGL depth buffer in [0, 1] → z-depth in metres: ``far·near / (far − (far − near)·z)``.

    Parameters
    ----------
    zbuffer : ndarray
        pybullet's ``getCameraImage`` depth buffer.
    near, far : float
        Clip distances of the projection (m).
    """
    z = np.asarray(zbuffer, dtype=np.float64)
    return (far * near / (far - (far - near) * z)).astype(np.float32)


def raster(scene: Scene, camera: Camera) -> Raster:
    """Render ``scene`` through ``camera``'s optics (no sensor effects): radiance, depth, labels."""
    p = _pybullet()

    if not isinstance(scene, Scene):
        raise TypeError(f"scene: expected Scene, got {type(scene).__name__}")
    if not isinstance(camera, Camera):
        raise TypeError(f"camera: expected Camera, got {type(camera).__name__}")
    client, bodies = _WORLD.ensure(scene)
    k = camera.intrinsics
    _, _, rgba, zbuf, seg = client.getCameraImage(
        k.width,
        k.height,
        viewMatrix=camera.view_matrix(),
        projectionMatrix=camera.projection_matrix(),
        renderer=p.ER_TINY_RENDERER,
        **scene.lighting.pybullet_kwargs(),
    )
    rgba = np.asarray(rgba, dtype=np.uint8).reshape(k.height, k.width, 4)
    radiance = rgba[..., :3].astype(np.float32) / 255.0 * scene.lighting.rgb.astype(np.float32)
    depth = depth_buffer_to_metres(
        np.asarray(zbuf).reshape(k.height, k.width), camera.near, camera.far
    )
    seg = np.asarray(seg, dtype=np.int32).reshape(k.height, k.width)
    return Raster(radiance, depth, seg, dict(bodies))


@dataclass(frozen=True)
class Frame:
    """One camera's view of a scene.

    Attributes
    ----------
    camera : Camera
    image : ndarray (H, W, 3) uint8
        RGB image after the camera's sensor pipeline.
    depth_m : ndarray (H, W) float32 or None
        Sensor depth (m, 0 = invalid) for depth cameras (``camera.depth`` set), else None.
    true_depth_m : ndarray (H, W) float32
        Noise-free z-depth (m).
    segmentation : ndarray (H, W) int32
        pybullet body id per pixel.
    truth : pandas.DataFrame
        One row per ball, see :func:`ball_truth`.
    bodies : dict
        body id → (kind, index).
    """

    camera: Camera
    image: np.ndarray
    depth_m: np.ndarray | None
    true_depth_m: np.ndarray
    segmentation: np.ndarray
    truth: pd.DataFrame
    bodies: dict

    def ball_mask(self, index: int) -> np.ndarray:
        """Boolean (H, W) mask of ball ``index`` from the segmentation buffer."""
        ids = [b for b, (kind, k) in self.bodies.items() if kind == "ball" and k == index]
        if not ids:
            raise ValueError(f"index: no ball {index} in this frame's scene")
        return self.segmentation == ids[0]


def ball_truth(
    scene: Scene, camera: Camera, segmentation: np.ndarray, bodies: dict
) -> pd.DataFrame:
    """Ground truth of every ball as seen by ``camera``.

    Columns: ``ball`` (index), ``colour``, ``x_m``, ``y_m`` (floor position), ``radius_m``,
    ``distance_m`` (camera centre → ball centre), ``z_m`` (depth of the centre along the
    optical axis), ``centre_x``, ``centre_y`` (projected centre, pixels, OpenCV convention:
    pixel (0, 0)'s centre is (0, 0)), ``radius_px`` (apparent radius f·R/√(d² − R²), using
    the mean of fx, fy), ``visible_px`` (segmentation pixels), ``visible_fraction``
    (visible_px / π radius_px², ~1 for an unoccluded ball), ``visible`` (centre in the image,
    in front of the camera and visible_fraction ≥ 0.5: the balls a detector should find).
    """
    k = camera.intrinsics
    rows = []
    counts = np.bincount(segmentation.ravel() + 1)
    for body, (kind, idx) in sorted(bodies.items()):
        if kind != "ball":
            continue
        ball = scene.balls[idx]
        pc = camera.world_to_camera(ball.centre[None, :])[0]
        dist = float(np.linalg.norm(pc))
        if pc[2] > ball.radius:
            u = k.fx * pc[0] / pc[2] + k.cx
            v = k.fy * pc[1] / pc[2] + k.cy
            r_px = 0.5 * (k.fx + k.fy) * ball.radius / np.sqrt(max(dist**2 - ball.radius**2, 1e-12))
        else:
            u = v = r_px = np.nan
        n_vis = int(counts[body + 1]) if body + 1 < counts.size else 0
        frac = n_vis / (np.pi * r_px**2) if np.isfinite(r_px) else 0.0
        inside = bool(np.isfinite(u) and 0 <= u < k.width and 0 <= v < k.height)
        rows.append(
            {
                "ball": idx,
                "colour": ball.colour,
                "x_m": ball.position[0],
                "y_m": ball.position[1],
                "radius_m": ball.radius,
                "distance_m": dist,
                "z_m": float(pc[2]),
                "centre_x": u,
                "centre_y": v,
                "radius_px": r_px,
                "visible_px": n_vis,
                "visible_fraction": frac,
                "visible": inside and frac >= 0.5,
            }
        )
    cols = [
        "ball",
        "colour",
        "x_m",
        "y_m",
        "radius_m",
        "distance_m",
        "z_m",
        "centre_x",
        "centre_y",
        "radius_px",
        "visible_px",
        "visible_fraction",
        "visible",
    ]
    return pd.DataFrame(rows, columns=cols)


def _rng(seed) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, np.random.SeedSequence) or is_whole_number(seed):
        return np.random.default_rng(seed)
    raise TypeError(
        f"seed: expected an int, numpy SeedSequence or Generator, got {type(seed).__name__}"
    )


def motion_blur(radiance: np.ndarray, length_px: float) -> np.ndarray:
    """Horizontal motion blur of a linear radiance image (a camera panning during exposure).

    The image is convolved with a normalised horizontal line of ``length_px`` pixels (the
    two end pixels weighted by the fractional part, so the blur grows continuously with
    ``length_px``), edges replicated. Applied to the *radiance*, before the sensor's noise
    and tone curve, as a real exposure integrates light. Our choice (thesis: not available):
    a pan of the robot's head or a moving object, the commonest blur on a walking robot.

    Parameters
    ----------
    radiance : ndarray, shape (H, W, 3), float
        Linear radiance (:func:`raster`).
    length_px : float
        Length of the blur (pixels, ≥ 0); ≤ 1 returns the image unchanged.

    Returns
    -------
    ndarray, shape (H, W, 3), float32
    """
    if not np.isfinite(length_px) or length_px < 0:
        raise ValueError(f"length_px: expected a finite length ≥ 0 pixels, got {length_px}")
    img = np.asarray(radiance, dtype=np.float32)
    if length_px <= 1:
        return img
    half = int(np.ceil((length_px + 1) / 2))
    x = np.arange(-half, half + 1, dtype=np.float64)
    # weight 1 for |x| ≤ (L − 1)/2, a fractional weight on the two end pixels: total L
    w = np.clip((length_px + 1) / 2 - np.abs(x), 0.0, 1.0)
    kernel = (w / w.sum()).astype(np.float32)[None, :]
    return cv2.filter2D(img, -1, kernel, borderType=cv2.BORDER_REPLICATE)


def render(scene: Scene, camera: Camera, seed, motion_blur_px: float = 0.0) -> Frame:
    """Render ``scene`` through ``camera`` (optics + sensor pipeline) with noise seeded by ``seed``.

    Parameters
    ----------
    scene : Scene
    camera : Camera
        e.g. :data:`nao_fusion.sim.cameras.NAO_TOP`.
    seed : int, numpy.random.SeedSequence or numpy.random.Generator
        Seeds the sensor noise (and JPEG is deterministic), so the result is a pure function
        of ``(scene, camera, seed)``.
    motion_blur_px : float
        Horizontal motion blur of the colour image (pixels, :func:`motion_blur`), applied to
        the radiance before the sensor; 0 (default) leaves the image sharp. The depth image
        is not blurred (our choice: a structured-light sensor matches one projected pattern
        per frame).

    Returns
    -------
    Frame
    """
    rng = _rng(seed)
    ras = raster(scene, camera)
    radiance = ras.radiance if motion_blur_px <= 1 else motion_blur(ras.radiance, motion_blur_px)
    image = apply_sensor(radiance, camera.sensor, rng)
    depth = None
    if camera.depth is not None:
        depth = apply_depth_sensor(ras.depth_m, camera.depth, camera.intrinsics, rng)
    truth = ball_truth(scene, camera, ras.segmentation, ras.bodies)
    return Frame(camera, image, depth, ras.depth_m, ras.segmentation, truth, ras.bodies)


def render_rig(scene: Scene, rig: Rig, seed, motion_blur_px: float = 0.0) -> dict[str, Frame]:
    """Render the same scene, at the same moment, through every camera of ``rig``.

    Camera ``i`` gets the ``i``-th child of ``numpy.random.SeedSequence(seed)``, so adding a
    camera at the end of a rig does not change the others' images. ``motion_blur_px`` blurs
    every camera's colour image (:func:`render`).

    Returns
    -------
    dict
        camera name → :class:`Frame`, in rig order.
    """
    if not isinstance(rig, Rig):
        raise TypeError(f"rig: expected Rig, got {type(rig).__name__}")
    if isinstance(seed, np.random.Generator):
        raise TypeError("seed: render_rig needs an int or SeedSequence, not a Generator")
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    # the children spawn() would give, built without mutating ``ss`` (so a rerun is identical)
    children = [
        np.random.SeedSequence(ss.entropy, spawn_key=(*ss.spawn_key, i))
        for i in range(len(rig.cameras))
    ]
    return {
        cam.name: render(scene, cam, child, motion_blur_px)
        for cam, child in zip(rig.cameras, children, strict=True)
    }


# --------------------------------------------------------------------------------------------
# Random ball scenes (the generator of the balls datasets)
# --------------------------------------------------------------------------------------------

#: Albedos (sRGB) of the neutral distractor boxes: cardboard, grey plastic, white, dark wood.
DISTRACTOR_ALBEDOS: tuple[tuple[float, float, float], ...] = (
    (0.62, 0.50, 0.36),
    (0.50, 0.50, 0.52),
    (0.85, 0.84, 0.80),
    (0.30, 0.22, 0.16),
)


def ball_scene(
    rng: np.random.Generator,
    colours_: tuple[str, ...],
    lighting: Lighting,
    distance_m: float,
    *,
    spacing_m: float = 0.35,
    row_spacing_m: float = 0.45,
    jitter_m: float = 0.08,
    n_distractors: int = 2,
    radius_m: float = 0.05,
    scene_id: str = "",
) -> Scene:
    """A random scene with balls of the given colours at about ``distance_m`` from the robot.

    The balls stand side by side in rows of at most three (``spacing_m`` apart within a row,
    rows ``row_spacing_m`` apart in depth and staggered sideways, in random order, each
    position jittered by up to ``jitter_m``), the rows centred on ground distance
    ``distance_m`` in front of the robot (+x); distractor boxes stand 0.4–1.4 m behind the
    last row (never touching a ball); the floor texture (parquet, tiles or
    carpet) and texture seed are drawn at random. Thesis: scene layout not available
    (docs/thesis.md §2.6); our choice, so that every camera of the rig sees every ball.

    Parameters
    ----------
    rng : numpy.random.Generator
    colours_ : tuple of str
        Colours of the balls (one ball each).
    lighting : Lighting
    distance_m : float
        Ground distance from the robot (m), 0.5–4.
    spacing_m, row_spacing_m, jitter_m, n_distractors, radius_m, scene_id
        See above.
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng: expected numpy.random.Generator, got {type(rng).__name__}")
    if not (is_real_number(distance_m) and 0.5 <= distance_m <= 4.0):
        raise ValueError(f"distance_m: expected metres in [0.5, 4], got {distance_m!r}")
    for name, value in (
        ("spacing_m", spacing_m),
        ("row_spacing_m", row_spacing_m),
        ("jitter_m", jitter_m),
    ):
        if not (is_real_number(value) and 0.0 <= value <= 2.0):
            raise ValueError(f"{name}: expected metres in [0, 2], got {value!r}")
    if not (is_whole_number(n_distractors) and n_distractors >= 0):
        raise ValueError(f"n_distractors: expected a count ≥ 0, got {n_distractors!r}")
    n = len(colours_)
    if n == 0:
        raise ValueError("colours_: expected at least one colour")
    per_row = min(n, 3)
    n_rows = -(-n // per_row)
    order = rng.permutation(n)
    placed = {}
    for slot, k in enumerate(order):
        row, col = divmod(slot, per_row)
        in_row = min(per_row, n - row * per_row)
        depth = (row - (n_rows - 1) / 2) * row_spacing_m
        stagger = ((row % 2) - 0.5) * spacing_m / 3 if n_rows > 1 else 0.0
        lateral = (col - (in_row - 1) / 2) * spacing_m + stagger
        dx, dy = rng.uniform(-jitter_m, jitter_m, 2)
        placed[int(k)] = Ball(colours_[k], (distance_m + depth + dx, lateral + dy), radius_m)
    balls = [placed[k] for k in range(n)]  # ball i has colour colours_[i]
    boxes = []
    back = max(b.position[0] for b in balls) + radius_m
    for _ in range(n_distractors):
        size = tuple(rng.uniform([0.2, 0.2, 0.15], [0.5, 0.5, 0.6]))
        x = back + 0.4 + float(np.hypot(*size[:2])) / 2 + rng.uniform(0.0, 1.0)
        y = rng.uniform(-1.2, 1.2)
        albedo = DISTRACTOR_ALBEDOS[rng.integers(len(DISTRACTOR_ALBEDOS))]
        boxes.append(Box((x, y), size, float(rng.uniform(0, np.pi)), albedo))
    room = Room(
        floor=_FLOOR_KINDS[rng.integers(len(_FLOOR_KINDS))],
        texture_seed=int(rng.integers(8)),  # few textures: they are cached on disk
    )
    return Scene(tuple(balls), lighting, room, tuple(boxes), (), scene_id)


def scene_centroid(scene: Scene) -> tuple[float, float, float]:
    """Mean centre of the scene's balls (m): where a rig is aimed with :meth:`Rig.aimed_at`."""
    if not scene.balls:
        raise ValueError("scene: has no balls to aim at")
    c = np.mean([b.centre for b in scene.balls], axis=0)
    return tuple(float(v) for v in c)
