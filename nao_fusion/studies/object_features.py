"""Chapter 4's feature pipeline: the 2D feature points and 3D SHOT descriptors of every view.

Thesis chapter 4 (§4.2.1–4.2.3): the NAO camera and an IP camera (2D, SURF in the thesis)
and an ASUS Xtion (3D, SHOT) see the object; each camera describes it by feature points
whose descriptors are later matched against the camera's learning base
(:mod:`nao_fusion.studies.object_recognition`).

Per camera of one view (:func:`view_features`): 2D → SIFT
(:mod:`nao_fusion.vision.features2d`) inside the object's region (:func:`features_2d`); 3D →
Xtion depth → points (:func:`~nao_fusion.vision.pointcloud.depth_to_points`) in the object's
box → voxel thinning → floor removed with the Xtion's calibrated pose (RANSAC,
:func:`~nao_fusion.vision.pointcloud.remove_background`, when no pose is given) → normals →
uniform keypoints → SHOT352 (:func:`nao_fusion.vision.shot.shot352`; FPFH as an option), NaN
rows dropped (:func:`features_3d`). :func:`extract_all` runs every view, in parallel
processes.

Object segmentation (thesis: not available; the thesis's set-up places one object in front of
the robot): our choice — the object's region is given by the renderer's segmentation
(2D: the mask dilated by ``mask_dilate_px``; 3D: its bounding box enlarged by
``box_margin_px``, the floor inside the box then removed from the depth with the camera's
pose). Recognition, not detection, is the subject of the chapter.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from multiprocessing import get_context

import cv2
import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from nao_fusion import config
from nao_fusion.core.scalars import is_real_number, is_whole_number
from nao_fusion.data import objects as objects_data
from nao_fusion.sim import objects as objects_mod
from nao_fusion.vision import features2d, pointcloud, shot

__all__ = [
    "CAMERAS",
    "Features3D",
    "RecognitionConfig",
    "config_table",
    "extract_all",
    "extract_view",
    "features_2d",
    "features_3d",
    "view_cameras",
    "view_features",
]

#: The cameras of chapter 4's rig and their modality.
CAMERAS: dict[str, str] = {"nao": "2d", "ip": "2d", "xtion": "3d"}


@dataclass(frozen=True)
class RecognitionConfig:
    """Parameters of the feature pipeline (thesis: not available; our choices, stated).

    Attributes
    ----------
    method_2d : str
        ``"sift"`` (default; the thesis's SURF is not in our OpenCV, docs/design.md §4.11) or ``"orb"``.
    max_features_2d : int or None
        Strongest 2D points kept per image (None: all).
    ratio_2d, ratio_3d : float or None
        Class-aware Lowe ratio (docs/design.md §4.10; None disables). 0.8 is Lowe's value for SIFT;
        SHOT's 352-bin histograms of noisy depth are less distinctive, so the 3D threshold is
        looser (0.9).
    mask_dilate_px : int
        Dilation of the object's mask for 2D detection (pixels), so the silhouette's edge
        keypoints are kept.
    box_margin_px : int
        Margin around the object's bounding box for the 3D crop (pixels).
    voxel_m : float
        Voxel size of the cloud thinning (m): 4 mm, about 2.5 Xtion pixels at 0.9 m.
    normal_radius_m : float
        Normal estimation radius (m).
    keypoint_voxel_m : float
        Uniform-sampling keypoint voxel (m), PCL tutorial style.
    shot_radius_m : float
        SHOT support radius (m): 4 cm, a third of our objects' size (PCL tutorial: 2 cm for
        its smaller models).
    plane_threshold_m : float
        Height above the floor below which points are dropped (m); also the RANSAC inlier
        distance when no camera pose is given.
    descriptor_3d : {"shot", "fpfh"}
        SHOT352 (the thesis's; default) or Open3D's FPFH (33 bins, same radius and
        keypoints) as the comparison descriptor.
    vote_prior_weight : float ≥ 0
        W of :func:`nao_fusion.core.masses.from_votes`: the camera's N votes are normalised
        by N + W and Ω keeps W / (N + W), so a camera that found only a handful of points (a
        textureless object in 2D) is close to ignorance instead of certain
        (docs/design.md §4.10). 2 is Jøsang & Elouedi's non-informative prior weight, fixed
        beforehand, not tuned; 0 is the plain normalisation.
    """

    method_2d: str = "sift"
    max_features_2d: int | None = None
    ratio_2d: float | None = 0.8
    ratio_3d: float | None = 0.9
    mask_dilate_px: int = 5
    box_margin_px: int = 15
    voxel_m: float = 0.004
    normal_radius_m: float = 0.012
    keypoint_voxel_m: float = 0.012
    shot_radius_m: float = 0.04
    plane_threshold_m: float = 0.008
    descriptor_3d: str = "shot"
    vote_prior_weight: float = 2.0

    def __post_init__(self) -> None:
        if self.descriptor_3d not in ("shot", "fpfh"):
            raise ValueError(
                f"descriptor_3d: expected 'shot' or 'fpfh', got {self.descriptor_3d!r}"
            )
        w = self.vote_prior_weight
        if not (is_real_number(w) and np.isfinite(w) and w >= 0):
            raise ValueError(f"vote_prior_weight: expected a finite number ≥ 0, got {w!r}")
        if self.method_2d not in features2d.METHODS:
            raise ValueError(
                f"method_2d: expected one of {features2d.METHODS}, got {self.method_2d!r}"
            )
        m = self.max_features_2d
        if m is not None and (not is_whole_number(m) or m < 1):
            raise ValueError(f"max_features_2d: expected a positive integer or None, got {m!r}")
        for name in ("ratio_2d", "ratio_3d"):
            r = getattr(self, name)
            if r is not None and not (is_real_number(r) and 0.0 < r <= 1.0):
                raise ValueError(f"{name}: expected a ratio in (0, 1] or None, got {r!r}")
        for name in ("mask_dilate_px", "box_margin_px"):
            v = getattr(self, name)
            if not is_whole_number(v) or v < 0:
                raise ValueError(f"{name}: expected a whole number of pixels ≥ 0, got {v!r}")
        for name in (
            "voxel_m",
            "normal_radius_m",
            "keypoint_voxel_m",
            "shot_radius_m",
            "plane_threshold_m",
        ):
            v = getattr(self, name)
            if not (is_real_number(v) and 0.0 < v <= 1.0):
                raise ValueError(f"{name}: expected metres in (0, 1], got {v!r}")


def config_table(cfg: RecognitionConfig) -> pd.DataFrame:
    """The configuration as a two-column table (``parameter``, ``value``) for the notebook."""
    return pd.DataFrame(list(asdict(cfg).items()), columns=["parameter", "value"])


def features_2d(rgb: np.ndarray, mask: np.ndarray, cfg: RecognitionConfig) -> features2d.Features:
    """2D feature points of the object: ``features2d.detect`` inside the dilated mask."""
    if mask.shape != rgb.shape[:2]:
        raise ValueError(f"mask: expected shape {rgb.shape[:2]} like rgb, got {mask.shape}")
    k = 2 * cfg.mask_dilate_px + 1
    roi = cv2.dilate(mask.astype(np.uint8), np.ones((k, k), np.uint8)) if k > 1 else mask
    return features2d.detect(rgb, cfg.method_2d, mask=roi, max_features=cfg.max_features_2d)


@dataclass(frozen=True)
class Features3D:
    """SHOT description of the object's point cloud.

    Attributes
    ----------
    points : ndarray (P, 3)
        Thinned object cloud (camera frame, m).
    normals : ndarray (P, 3)
    keypoints : ndarray (K, 3)
        Keypoints whose SHOT is valid.
    descriptors : ndarray (K, 352)
        Finite SHOT352 rows (NaN rows dropped).
    """

    points: np.ndarray
    normals: np.ndarray
    keypoints: np.ndarray
    descriptors: np.ndarray


def features_3d(
    depth_m: np.ndarray,
    mask: np.ndarray,
    intrinsics: dict,
    cfg: RecognitionConfig,
    camera_to_world: np.ndarray | None = None,
) -> Features3D:
    """3D description of the object seen by the Xtion.

    Depth inside the object's bounding box (+ ``box_margin_px``) → camera-frame points →
    voxel thinning → floor removed → normals oriented to the camera → uniform keypoints →
    SHOT352 with the full thinned cloud as support; rows with an invalid frame are dropped.

    Floor removal: with ``camera_to_world`` (the Xtion's calibrated pose), points less than
    ``plane_threshold_m`` above the floor z = 0 are dropped — deterministic. Without it, the
    dominant plane is found by RANSAC (:func:`~nao_fusion.vision.pointcloud.remove_background`);
    we measured that Open3D's multi-threaded RANSAC gives slightly different inlier sets from
    run to run despite its seed, so the dataset runs use the calibrated pose.

    Parameters
    ----------
    depth_m : ndarray (H, W) float
        Xtion depth (m, 0 = invalid).
    mask : ndarray (H, W) bool
        The object's pixels (its bounding box is used).
    intrinsics : dict
        ``fx, fy, cx, cy`` (pixels).
    cfg : RecognitionConfig
    camera_to_world : ndarray (4, 4), optional
        Pose of the camera (OpenCV camera frame → world, z up, floor at z = 0).
    """
    if depth_m.shape != mask.shape:
        raise ValueError(f"mask: expected shape {depth_m.shape} like depth_m, got {mask.shape}")
    dim = 33 if cfg.descriptor_3d == "fpfh" else shot.SHOT_LENGTH
    empty = Features3D(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, dim)))

    rows, cols = np.nonzero(mask)
    if rows.size == 0:
        return empty
    m = cfg.box_margin_px
    h, w = depth_m.shape
    r0, r1 = max(rows.min() - m, 0), min(rows.max() + m + 1, h)
    c0, c1 = max(cols.min() - m, 0), min(cols.max() + m + 1, w)
    box = np.zeros_like(depth_m)
    box[r0:r1, c0:c1] = depth_m[r0:r1, c0:c1]
    pts = pointcloud.depth_to_points(
        box, intrinsics["fx"], intrinsics["fy"], intrinsics["cx"], intrinsics["cy"]
    )
    if len(pts) < 50:
        return empty
    pts = pointcloud.voxel_down_sample(pts, cfg.voxel_m)
    if camera_to_world is not None:
        t = np.asarray(camera_to_world, dtype=float)
        if t.shape != (4, 4):
            raise ValueError(f"camera_to_world: expected a 4×4 matrix, got shape {t.shape}")
        keep = pts @ t[2, :3] + t[2, 3] > cfg.plane_threshold_m
    else:
        keep, _ = pointcloud.remove_background(
            pts, distance_threshold=cfg.plane_threshold_m, min_plane_fraction=0.15
        )
    pts = pts[keep]
    if len(pts) < 50:
        return empty
    normals = pointcloud.estimate_normals(pts, cfg.normal_radius_m)
    kp = pointcloud.uniform_keypoints(pts, cfg.keypoint_voxel_m)
    if cfg.descriptor_3d == "fpfh":
        desc = pointcloud.fpfh(pts, normals, cfg.shot_radius_m, indices=kp)
        # a point without neighbours has an all-zero FPFH: unusable, like a NaN SHOT
        desc = np.where(desc.sum(axis=1, keepdims=True) > 0, desc, np.nan)
    else:
        desc, _ = shot.shot352(pts, normals, kp, cfg.shot_radius_m)
    ok = np.isfinite(desc).all(axis=1)
    return Features3D(pts, normals, pts[kp[ok]], desc[ok])


def view_cameras(view: dict) -> dict:
    """Camera name → :class:`~nao_fusion.sim.cameras.Camera` of a view (a ``views.csv`` row)."""
    return {c.name: c for c in objects_mod.view_rig(objects_data.view_from_row(view)).cameras}


def view_features(root, view: dict, camera: str, cfg: RecognitionConfig):
    """Features of one camera of one view: :class:`~nao_fusion.vision.features2d.Features`
    (2D cameras) or :class:`Features3D` (Xtion)."""
    img = objects_data.read_view(root, view["view_id"], camera)
    if CAMERAS[camera] == "2d":
        return features_2d(img["rgb"], img["mask"], cfg)
    cam = view_cameras(view)[camera]
    k = cam.intrinsics
    intr = {"fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy}
    return features_3d(img["depth_m"], img["mask"], intr, cfg, cam.camera_to_world())


def extract_view(root, view: dict, cfg: RecognitionConfig) -> dict[str, np.ndarray]:
    """Descriptors of every camera of one view (a ``views.csv`` row): camera → (K, D)."""
    return {cam: view_features(root, view, cam, cfg).descriptors for cam in CAMERAS}


def _extract_job(args):
    root, view, cfg = args
    return view["view_id"], extract_view(root, view, cfg)


def extract_all(
    views: pd.DataFrame,
    root,
    cfg: RecognitionConfig | None = None,
    workers: int = 2,
    progress: bool = True,
) -> dict[str, dict[str, np.ndarray]]:
    """:func:`extract_view` for every row of ``views``, in ``workers`` processes (tqdm bar).

    Parameters
    ----------
    views : DataFrame
        Rows of ``views.csv`` (at least the view fields and ``view_id``).
    root : path
        The dataset's folder.
    cfg : RecognitionConfig, optional
    workers : int
        Processes (1: in this process).
    progress : bool
        Show a tqdm bar.

    Returns
    -------
    dict
        view_id → camera → descriptors (K, D); the result does not depend on ``workers``.
    """
    if not is_whole_number(workers) or workers < 1:
        raise ValueError(f"workers: expected an integer ≥ 1, got {workers!r}")
    cfg = cfg or RecognitionConfig()
    jobs = [(str(root), row, cfg) for row in views.to_dict("records")]
    bar = {"total": len(jobs), "desc": "features", "unit": "view"}
    bar["disable"] = not (progress and config.progress_enabled())
    if workers == 1:
        return dict(tqdm(map(_extract_job, jobs), **bar))
    # spawn, not fork: Open3D's OpenMP pool is not fork-safe once the parent used it
    with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
        return dict(tqdm(pool.map(_extract_job, jobs, chunksize=2), **bar))
