"""Chapter 4's object set, its printed textures and the recognition views (scene, rig, render).

Thesis §4.1 and §4.4.1: NAO recognises an object placed in front of it, seen at the same
moment by its own camera and by an IP camera (2D) and an ASUS Xtion (3D) on its two sides;
the objects were *chosen similar* and are *turned to orientations different from the learned
ones* (Fig. 4.15 "Tested objects"); Figs 4.5/4.6 show why each modality covers the other's
weakness. The thesis's objects, their number and the learning views are not available
(docs/thesis.md §4.1, §4.4.1: not available). Our choice, built to be confusable on purpose:

* two **grids of 2 shapes × 2 prints** — {cube, ball} × {letters, dots} and
  {duck, brick} × {stars, digits} — so every object has a **same-shape partner** (identical
  mesh, different print: only 2D can tell them apart, thesis Fig. 4.6 "2D advantage") and a
  **same-appearance partner** (identical print at the same physical scale on a different
  mesh: 2D features of the print match both, only 3D can tell them apart, Fig. 4.5
  "3D advantage");
* a **plain pair** — cube and duck painted one uniform matte colour, no print (thesis: not
  available, the thesis says nothing of textureless objects; our choice, docs/design.md
  §4.15): the 2D cameras find almost no feature point on them, so only 3D can tell the two
  apart (the same paint on both) and nothing but the *absence* of a print separates each
  from its printed same-shape objects — the condition where 2D recognition fails by
  construction rather than by light or blur;
* meshes from ``pybullet_data`` (``cube.obj``, ``sphere_smooth.obj``, ``duck.obj``,
  ``jenga/jenga.obj``), re-scaled to object sizes of 13–20 cm, stood on the floor and given
  UV repeats so that a print has the same physical motif size on every shape;
* prints are procedural "wrapping papers" (numpy + OpenCV drawing, seeded), written once as
  PNG into :func:`nao_fusion.sim.scenes.cache_dir` like the room's textures.

Rendering uses the simulator's machinery unchanged: a :class:`~nao_fusion.sim.scenes.Scene`
with one :class:`~nao_fusion.sim.scenes.MeshObject`, seen by
:func:`~nao_fusion.sim.cameras.rig_chapter4` (NAO camera, IP camera, Xtion) through
:func:`~nao_fusion.sim.scenes.render_rig`.

The views of a dataset are planned by :func:`view_plan` (learning views at known yaws, test
views turned away from them); the dataset itself — its manifest, files and loading — is
:mod:`nao_fusion.data.objects`.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import pandas as pd

from nao_fusion.sim import cameras, lighting, scenes

__all__ = [
    "GRIDS",
    "OBJECTS",
    "PLAIN",
    "PLAIN_PAIR",
    "PRINTS",
    "SHAPES",
    "ObjectSpec",
    "ObjectView",
    "ShapeSpec",
    "object_mesh",
    "object_scene",
    "object_table",
    "print_png",
    "print_texture",
    "render_view",
    "view_plan",
    "view_rig",
    "yaw_gap",
]

#: Version of the meshes/prints generators; part of every cache file name.
OBJECTS_VERSION = "4"


# --------------------------------------------------------------------------------------------
# Shapes
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ShapeSpec:
    """A mesh of ``pybullet_data`` re-scaled into an object standing on the floor.

    Attributes
    ----------
    source : str
        OBJ file relative to ``pybullet_data.getDataPath()``.
    up_x_deg : float
        Rotation about x applied first (deg) so that the model's "up" becomes +z.
    size_m : (sx, sy, sz)
        Extent of the object after scaling (m), x along the robot's line of sight at yaw 0.
    uv_repeat : (ru, rv)
        Multiplier of the texture coordinates: a print tile of :data:`PRINT_TILE_M` metres then
        has about the same physical size on every shape.
    description : str
    """

    source: str
    up_x_deg: float
    size_m: tuple[float, float, float]
    uv_repeat: tuple[float, float]
    description: str


#: Physical side of one print tile (m): the 512-pixel print (2 × 2 motifs) covers 6 cm of
#: the surface, so a motif is 3 cm wide on every shape.
PRINT_TILE_M = 0.06

SHAPES: dict[str, ShapeSpec] = {
    "cube": ShapeSpec(
        "cube.obj",
        0.0,
        (0.13, 0.13, 0.13),
        (0.13 / PRINT_TILE_M,) * 2,
        "13 cm cube (pybullet_data cube.obj; the whole texture on each face)",
    ),
    "ball": ShapeSpec(
        "sphere_smooth.obj",
        90.0,
        (0.14, 0.14, 0.14),
        (np.pi * 0.14 / PRINT_TILE_M, np.pi * 0.07 / PRINT_TILE_M),
        "14 cm ball (pybullet_data sphere_smooth.obj, poles on z; equirectangular UVs)",
    ),
    "duck": ShapeSpec(
        "duck.obj",
        90.0,
        (0.17, 0.12, 0.16),
        (8.0, 8.0),
        "17 cm rubber duck (pybullet_data duck.obj, its own UV atlas)",
    ),
    "brick": ShapeSpec(
        "jenga/jenga.obj",
        0.0,
        (0.20, 0.06, 0.09),
        (2.5, 2.5),
        "20 × 6 × 9 cm block standing on its long side (pybullet_data jenga.obj stretched)",
    ),
}


def _read_obj(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
    v, vt, vn, faces = [], [], [], []
    for line in path.read_text().splitlines():
        if line.startswith("v "):
            v.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("vt "):
            vt.append([float(x) for x in line.split()[1:3]])
        elif line.startswith("vn "):
            vn.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            faces.append(line)
    return (
        np.array(v).reshape(-1, 3),
        np.array(vt).reshape(-1, 2),
        np.array(vn).reshape(-1, 3),
        faces,
    )


def object_mesh(shape: str) -> Path:
    """Write (once) the derived OBJ of ``shape`` into the cache and return its path.

    The source mesh is rotated by ``up_x_deg`` about x, scaled per axis to ``size_m``,
    centred in x and y with its lowest point at z = 0 (it stands on the floor at the body's
    origin); normals get the inverse-transpose of the scaling; UVs are multiplied by
    ``uv_repeat``. Material lines are dropped (the print is set as the body's texture).
    """
    if shape not in SHAPES:
        raise ValueError(f"shape: expected one of {tuple(SHAPES)}, got {shape!r}")
    spec = SHAPES[shape]
    key = hashlib.sha256(repr(spec).encode()).hexdigest()[:10]
    return scenes.cached_file(
        f"object_v{OBJECTS_VERSION}_{shape}_{key}.obj", lambda: _object_mesh_bytes(shape)
    )


def _object_mesh_bytes(shape: str) -> bytes:
    spec = SHAPES[shape]
    import pybullet_data

    v, vt, vn, faces = _read_obj(Path(pybullet_data.getDataPath()) / spec.source)
    a = np.deg2rad(spec.up_x_deg)
    rot = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    v = v @ rot.T
    lo, hi = v.min(0), v.max(0)
    s = np.asarray(spec.size_m) / (hi - lo)
    v = (v - np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2]])) * s
    lines = [f"# {shape}: derived from pybullet_data/{spec.source} by nao_fusion.sim.objects"]
    lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in v]
    lines += [f"vt {x:.6f} {y:.6f}" for x, y in vt * np.asarray(spec.uv_repeat)]
    if len(vn):
        n = (vn @ rot.T) / s
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        lines += [f"vn {x:.6f} {y:.6f} {z:.6f}" for x, y, z in n]
    lines += faces
    return ("\n".join(lines) + "\n").encode()


# --------------------------------------------------------------------------------------------
# Prints (procedural textures)
# --------------------------------------------------------------------------------------------

#: The print of the textureless objects: one uniform matte paint, no motif.
PLAIN = "plain"

#: The prints: background sRGB, motif colours (sRGB), motif kind, description. The
#: ``plain`` paint is a mid-light blue-grey, away from the floor's browns and the walls'
#: off-white, so that the object's shading (not its silhouette against a look-alike
#: background) is all a 2D detector can find on it.
PRINTS: dict[str, dict] = {
    "letters": {
        "background": (0.93, 0.89, 0.78),
        "colours": ((0.10, 0.10, 0.12), (0.75, 0.10, 0.10), (0.10, 0.25, 0.60)),
        "kind": "letters",
        "description": "capital letters A–Z in black, red and blue on cream paper",
    },
    "dots": {
        "background": (0.96, 0.96, 0.96),
        "colours": ((0.05, 0.30, 0.70), (0.90, 0.55, 0.05), (0.10, 0.55, 0.25)),
        "kind": "dots",
        "description": "discs, rings and bull's-eyes in blue, orange and green on white",
    },
    "stars": {
        "background": (0.95, 0.85, 0.20),
        "colours": ((0.10, 0.35, 0.15), (0.55, 0.10, 0.45), (0.05, 0.05, 0.05)),
        "kind": "polygons",
        "description": "stars, triangles and squares in green, purple and black on yellow",
    },
    "digits": {
        "background": (0.80, 0.84, 0.90),
        "colours": ((0.45, 0.10, 0.55), (0.05, 0.05, 0.05), (0.80, 0.20, 0.05)),
        "kind": "digits",
        "description": "digits 0–9 and hash marks in purple, black and red on pale blue",
    },
    PLAIN: {
        "background": (0.55, 0.62, 0.70),
        "colours": (),
        "kind": "plain",
        "description": "no print: one uniform matte blue-grey paint (textureless)",
    },
}

_PRINT_SEEDS = {"letters": 11, "dots": 12, "stars": 13, "digits": 14}


def _star(cx: float, cy: float, r: float, n: int, angle: float) -> np.ndarray:
    k = np.arange(2 * n)
    rad = np.where(k % 2 == 0, r, 0.45 * r)
    t = angle + np.pi * k / n
    return np.stack([cx + rad * np.cos(t), cy + rad * np.sin(t)], 1)


def print_texture(name: str, size: int = 512) -> np.ndarray:
    """A tileable printed texture, RGB uint8 = **linear** reflectance × 255 (the simulator's
    texture convention, :mod:`nao_fusion.sim.scenes`).

    A 2 × 2 grid of cells, each holding one motif (kind of :data:`PRINTS`) of random size,
    rotation, position jitter and colour drawn from a generator seeded per print; a motif
    never crosses its cell, so the texture tiles seamlessly. The unit is small on purpose:
    every object with this print shows the same four motifs over and over, whatever its
    shape, so 2D features of the print cannot tell the shapes apart (thesis Fig. 4.5).
    Drawn in sRGB with anti-aliased OpenCV primitives, on paper with a faint grain, then
    decoded to linear. The :data:`PLAIN` paint is the background colour alone: no motif and
    no grain (a matte paint has none), every pixel equal.

    Parameters
    ----------
    name : str
        A key of :data:`PRINTS`.
    size : int
        Side in pixels (a multiple of 6 is not needed).
    """
    if name not in PRINTS:
        raise ValueError(f"name: expected one of {tuple(PRINTS)}, got {name!r}")
    spec = PRINTS[name]
    if spec["kind"] == "plain":
        lin = scenes.srgb_to_linear(np.asarray(spec["background"], np.float32))
        pixel = np.round(np.clip(lin, 0, 1) * 255).astype(np.uint8)
        return np.broadcast_to(pixel, (size, size, 3)).copy()
    rng = np.random.default_rng(_PRINT_SEEDS[name])
    ss = 2  # supersampling for clean edges
    big = size * ss
    img = np.empty((big, big, 3), np.float32)
    img[:] = np.asarray(spec["background"], np.float32)
    img += rng.normal(0, 0.012, (big, big, 1)).astype(np.float32)  # paper grain
    n_cells = 2
    cell = big / n_cells
    font = cv2.FONT_HERSHEY_DUPLEX
    for i in range(n_cells):
        for j in range(n_cells):
            colour = tuple(float(c) for c in spec["colours"][rng.integers(len(spec["colours"]))])
            scale = rng.uniform(0.55, 0.85)
            cx = (j + 0.5 + rng.uniform(-0.12, 0.12)) * cell
            cy = (i + 0.5 + rng.uniform(-0.12, 0.12)) * cell
            r = 0.5 * scale * cell * 0.8
            angle = rng.uniform(0, 2 * np.pi)
            kind = spec["kind"]
            if kind in ("letters", "digits"):
                chars = "ABCDEFGHJKLMNPQRSTUVWXYZ" if kind == "letters" else "0123456789#"
                text = chars[rng.integers(len(chars))]
                glyph = np.zeros((int(cell), int(cell)), np.uint8)
                fs = cell / 32.0 * scale
                thick = max(2, int(fs * 2.2))
                (tw, th), _ = cv2.getTextSize(text, font, fs, thick)
                org = (int(cell / 2 - tw / 2), int(cell / 2 + th / 2))
                cv2.putText(glyph, text, org, font, fs, 255, thick, cv2.LINE_AA)
                m = cv2.getRotationMatrix2D((cell / 2, cell / 2), np.rad2deg(angle) * 0.3, 1.0)
                glyph = cv2.warpAffine(glyph, m, glyph.shape[::-1])
                y0, x0 = int(cy - cell / 2), int(cx - cell / 2)
                y0 = int(np.clip(y0, i * cell, (i + 1) * cell - glyph.shape[0]))
                x0 = int(np.clip(x0, j * cell, (j + 1) * cell - glyph.shape[1]))
                alpha = glyph.astype(np.float32)[..., None] / 255.0
                sl = img[y0 : y0 + glyph.shape[0], x0 : x0 + glyph.shape[1]]
                sl[:] = sl * (1 - alpha) + alpha * np.asarray(colour, np.float32)
                continue
            centre = (int(cx * 16), int(cy * 16))
            if kind == "dots":
                style = rng.integers(3)
                rr = int(r * 16)
                if style == 0:
                    cv2.circle(img, centre, rr, colour, -1, cv2.LINE_AA, 4)
                elif style == 1:
                    cv2.circle(img, centre, rr, colour, max(4, int(r * 0.3)), cv2.LINE_AA, 4)
                else:
                    cv2.circle(img, centre, rr, colour, -1, cv2.LINE_AA, 4)
                    cv2.circle(img, centre, rr // 2, spec["background"], -1, cv2.LINE_AA, 4)
                    cv2.circle(img, centre, rr // 5, colour, -1, cv2.LINE_AA, 4)
            else:  # polygons
                style = rng.integers(3)
                if style == 0:
                    pts = _star(cx, cy, r, 5, angle)
                elif style == 1:
                    t = angle + 2 * np.pi * np.arange(3) / 3
                    pts = np.stack([cx + r * np.cos(t), cy + r * np.sin(t)], 1)
                else:
                    t = angle + np.pi / 4 + np.pi / 2 * np.arange(4)
                    pts = np.stack([cx + 0.8 * r * np.cos(t), cy + 0.8 * r * np.sin(t)], 1)
                cv2.fillPoly(img, [np.round(pts * 16).astype(np.int32)], colour, cv2.LINE_AA, 4)
    img = cv2.resize(np.clip(img, 0, 1), (size, size), interpolation=cv2.INTER_AREA)
    lin = scenes.srgb_to_linear(img)
    return np.round(np.clip(lin, 0, 1) * 255).astype(np.uint8)


def print_png(name: str) -> Path:
    """Write (once) :func:`print_texture` as PNG into the cache directory; the checked path."""
    if name not in PRINTS:
        raise ValueError(f"name: expected one of {tuple(PRINTS)}, got {name!r}")

    def make() -> bytes:
        ok, buf = cv2.imencode(".png", print_texture(name)[..., ::-1])
        if not ok:  # pragma: no cover - OpenCV failure
            raise RuntimeError(f"could not encode print {name}")
        return buf.tobytes()

    return scenes.cached_file(f"print_v{OBJECTS_VERSION}_{name}.png", make)


# --------------------------------------------------------------------------------------------
# The object set
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ObjectSpec:
    """One object of the set: a shape of :data:`SHAPES` with a print of :data:`PRINTS`."""

    name: str
    shape: str
    print: str


#: The two 2 × 2 grids (shapes × prints).
GRIDS = ((("cube", "ball"), ("letters", "dots")), (("duck", "brick"), ("stars", "digits")))

#: The plain pair: two shapes, one from each grid, in the :data:`PLAIN` paint. Cube and duck:
#: the most different meshes of the set (flat faces and straight edges against a free-form
#: curved body), neither turning into itself under a yaw (a plain ball would look the same
#: at every yaw) nor as thin as the brick; each has printed same-shape objects in its grid.
PLAIN_PAIR = (("cube", "duck"), PLAIN)

#: The ten objects, in class order (the frame of discernment of chapter 4): the two grids,
#: then the plain pair.
OBJECTS: tuple[ObjectSpec, ...] = tuple(
    ObjectSpec(f"{shape}_{prt}", shape, prt)
    for shapes, prints in GRIDS
    for shape in shapes
    for prt in prints
) + tuple(ObjectSpec(f"{shape}_{PLAIN_PAIR[1]}", shape, PLAIN_PAIR[1]) for shape in PLAIN_PAIR[0])


def _object(name: str) -> ObjectSpec:
    for obj in OBJECTS:
        if obj.name == name:
            return obj
    raise ValueError(f"object: expected one of {[o.name for o in OBJECTS]}, got {name!r}")


def object_table() -> pd.DataFrame:
    """One row per object of :data:`OBJECTS`, in class order.

    Columns: ``object``, ``shape``, ``print``, ``surface`` (``"plain"`` for the
    :data:`PLAIN` paint, else ``"textured"``), ``group`` (``"grid 1"``, ``"grid 2"`` or
    ``"plain pair"``), the two descriptions, and the object's confusable partners, each a
    ``", "``-joined list of names in class order: ``same_shape`` (the same mesh: only 2D
    separates them; two names for a cube or a duck, whose plain twin joins the grid's
    pair) and ``same_print`` (the same print or paint on another mesh: only 3D separates
    them; one name).
    """
    groups = {(s, p): f"grid {g + 1}" for g, (ss, ps) in enumerate(GRIDS) for s in ss for p in ps}
    rows = []
    for obj in OBJECTS:
        same_shape = [o.name for o in OBJECTS if o.shape == obj.shape and o is not obj]
        same_print = [o.name for o in OBJECTS if o.print == obj.print and o is not obj]
        rows.append(
            {
                "object": obj.name,
                "shape": obj.shape,
                "print": obj.print,
                "surface": "plain" if obj.print == PLAIN else "textured",
                "group": groups.get((obj.shape, obj.print), "plain pair"),
                "shape_description": SHAPES[obj.shape].description,
                "print_description": PRINTS[obj.print]["description"],
                "same_shape": ", ".join(same_shape),
                "same_print": ", ".join(same_print),
            }
        )
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------------------------
# Views and scenes
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ObjectView:
    """One capture: an object at a yaw and distance under a lighting, seen by the rig.

    Attributes
    ----------
    view_id : str
    split : {"learn", "test"}
    object : str
    yaw_deg : float
        Rotation of the object about the vertical (deg).
    distance_m : float
        Floor distance x from the robot to the object's centre (m).
    lighting : str
        A key of :data:`nao_fusion.sim.lighting.LIGHTINGS`.
    seed : int
        Seed of the sensors' noise for this view.
    blur_px : float
        Horizontal motion blur of every colour image (pixels at each camera's resolution,
        :func:`nao_fusion.sim.scenes.motion_blur`); 0 = sharp. The Xtion's depth is never
        blurred.
    """

    view_id: str
    split: str
    object: str
    yaw_deg: float
    distance_m: float
    lighting: str
    seed: int
    blur_px: float = 0.0


def object_scene(view: ObjectView) -> scenes.Scene:
    """The :class:`~nao_fusion.sim.scenes.Scene` of a view: the room, one textured object."""
    obj = _object(view.object)
    if view.lighting not in lighting.LIGHTINGS:
        raise ValueError(
            f"lighting: expected one of {tuple(lighting.LIGHTINGS)}, got {view.lighting!r}"
        )
    mesh = scenes.MeshObject(
        path=str(object_mesh(obj.shape)),
        position=(view.distance_m, 0.0, 0.0),
        orientation=(0.0, 0.0, float(np.deg2rad(view.yaw_deg))),
        texture=str(print_png(obj.print)),
        rgba=(1.0, 1.0, 1.0, 1.0),
        label=obj.name,
    )
    return scenes.Scene(
        objects=(mesh,), lighting=lighting.LIGHTINGS[view.lighting], scene_id=view.view_id
    )


def view_rig(view: ObjectView) -> cameras.Rig:
    """Chapter 4's rig (NAO, IP camera, Xtion) aimed at the object's centre."""
    h = SHAPES[_object(view.object).shape].size_m[2]
    return cameras.rig_chapter4(target=(view.distance_m, 0.0, h / 2))


def render_view(view: ObjectView) -> dict[str, dict[str, np.ndarray]]:
    """Render a view through the chapter-4 rig.

    Returns
    -------
    dict
        camera name → {"rgb": (H, W, 3) uint8, "mask": (H, W) bool (the object's pixels,
        from the renderer's segmentation), "depth_mm": (H, W) uint16 (Xtion only; 0 =
        invalid, OpenNI's millimetres)}.
    """
    frames = scenes.render_rig(
        object_scene(view), view_rig(view), view.seed, motion_blur_px=float(view.blur_px)
    )
    out = {}
    for name, fr in frames.items():
        ids = [b for b, (kind, _) in fr.bodies.items() if kind == "object"]
        item = {"rgb": fr.image, "mask": np.isin(fr.segmentation, ids)}
        if fr.depth_m is not None:
            item["depth_mm"] = np.round(fr.depth_m * 1000).astype(np.uint16)
        out[name] = item
    return out


def yaw_gap(yaw, learned) -> np.ndarray:
    """Angular distance of each yaw to the nearest of the ``learned`` yaws (degrees, 0–180).

    Thesis §4.4.1: the test objects are turned to orientations different from the learned
    ones; this is how far (the ``yaw_gap_deg`` of :func:`view_plan`).

    Parameters
    ----------
    yaw : array_like of float, shape (n,)
        Yaws (degrees, any turn: 350° is 10° from 0°).
    learned : array_like of float, shape (m,), m ≥ 1
        The learned yaws (degrees).

    Returns
    -------
    ndarray of float, shape (n,)
    """
    yaw = np.asarray(yaw, dtype=float)
    learned = np.asarray(learned, dtype=float)
    if yaw.ndim != 1:
        raise ValueError(f"yaw: expected a 1-D array of degrees, got shape {yaw.shape}")
    if learned.ndim != 1 or learned.size == 0:
        raise ValueError(f"learned: expected a non-empty 1-D array of degrees, got {learned.shape}")
    d = np.abs((yaw[:, None] - learned[None, :] + 180) % 360 - 180)
    return d.min(axis=1)


def view_plan(
    n_learn_yaws: int = 6,
    n_test_per_object: int = 10,
    learn_distance_m: float = 0.7,
    test_distance_m: tuple[float, float] = (0.6, 0.85),
    test_lightings: tuple[str, ...] = tuple(lighting.LIGHTINGS),
    min_yaw_gap_deg: float = 12.0,
    seed: int = 0,
    objects: tuple[str, ...] | None = None,
    test_blur_px: tuple[float, ...] = (0.0,),
) -> pd.DataFrame:
    """The views of the dataset: learning views at known yaws, test views elsewhere.

    Learning: yaws ``0, 360/n, …`` at ``learn_distance_m`` under daylight, sharp. Test
    (thesis §4.4.1: objects turned away from the learned orientations): yaw uniform on the
    circle but at least ``min_yaw_gap_deg`` from every learned yaw, distance uniform in
    ``test_distance_m``, lighting drawn from ``test_lightings``, motion blur drawn from
    ``test_blur_px`` (pixels; repeat a value to draw it more often). Drawn from
    ``numpy.random.default_rng(seed)``; the blurs from a second stream
    (``default_rng([seed, 1])``), so adding blur does not move the other draws; every view
    gets its own noise seed.

    Returns
    -------
    DataFrame
        One row per view, the fields of :class:`ObjectView` plus ``yaw_gap_deg`` (angular
        distance to the nearest learned yaw).
    """
    if n_learn_yaws < 1 or n_test_per_object < 1:
        raise ValueError(
            f"n_learn_yaws, n_test_per_object: expected ≥ 1, got {n_learn_yaws}, "
            f"{n_test_per_object}"
        )
    if not 0 <= min_yaw_gap_deg < 180 / n_learn_yaws:
        raise ValueError(
            f"min_yaw_gap_deg: expected in [0, {180 / n_learn_yaws:g}) for {n_learn_yaws} "
            f"learned yaws, got {min_yaw_gap_deg}"
        )
    lo, hi = test_distance_m
    if not 0.3 <= lo <= hi <= 2.0:
        raise ValueError(f"test_distance_m: expected 0.3 ≤ min ≤ max ≤ 2 m, got {test_distance_m}")
    for name in test_lightings:
        if name not in lighting.LIGHTINGS:
            raise ValueError(f"test_lightings: unknown lighting {name!r}")
    blurs = np.asarray(test_blur_px, dtype=float)
    if blurs.ndim != 1 or blurs.size == 0 or not np.all(np.isfinite(blurs) & (blurs >= 0)):
        raise ValueError(
            f"test_blur_px: expected a non-empty list of blur lengths ≥ 0 pixels, got {test_blur_px}"
        )
    names = [o.name for o in OBJECTS] if objects is None else list(objects)
    for name in names:
        _object(name)
    rng = np.random.default_rng(seed)
    rng_blur = np.random.default_rng([seed, 1])
    learned = 360.0 * np.arange(n_learn_yaws) / n_learn_yaws
    rows = []
    for k, name in enumerate(names):
        for i, yaw in enumerate(learned):
            rows.append(("learn", name, float(yaw), float(learn_distance_m), "daylight", 0.0, k, i))
        yaws = np.empty(0)
        while yaws.size < n_test_per_object:  # rejection sampling, vectorised per batch
            cand = rng.uniform(0, 360, 4 * n_test_per_object)
            yaws = np.concatenate([yaws, cand[yaw_gap(cand, learned) >= min_yaw_gap_deg]])
        yaws = yaws[:n_test_per_object]
        dists = rng.uniform(lo, hi, n_test_per_object)
        lights = rng.choice(np.array(test_lightings), n_test_per_object)
        blur = rng_blur.choice(blurs, n_test_per_object)
        for i in range(n_test_per_object):
            rows.append(
                (
                    "test",
                    name,
                    float(yaws[i]),
                    float(dists[i]),
                    str(lights[i]),
                    float(blur[i]),
                    k,
                    i,
                )
            )
    df = pd.DataFrame(
        rows,
        columns=["split", "object", "yaw_deg", "distance_m", "lighting", "blur_px", "k", "i"],
    )
    df["yaw_deg"] = df["yaw_deg"].round(2)
    df["distance_m"] = df["distance_m"].round(3)
    df["view_id"] = [f"{s}_{o}_{i:02d}" for s, o, i in zip(df.split, df.object, df.i, strict=True)]
    base = np.random.SeedSequence(seed)
    df["seed"] = [
        int(
            np.random.SeedSequence(base.entropy, spawn_key=(k, i, s == "test")).generate_state(1)[0]
        )
        for k, i, s in zip(df.k, df.i, df.split, strict=True)
    ]
    df["yaw_gap_deg"] = yaw_gap(df["yaw_deg"].to_numpy(), learned).round(2)
    columns = ["view_id", "split", "object", "yaw_deg", "distance_m", "lighting", "seed"]
    return df[[*columns, "blur_px", "yaw_gap_deg"]].reset_index(drop=True)
