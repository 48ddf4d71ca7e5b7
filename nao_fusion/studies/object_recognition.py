"""Chapter 4: heterogeneous 2D + 3D object recognition by feature votes and belief fusion.

Thesis chapter 4 (§4.2–4.4): the NAO camera and an IP camera (2D, SURF in the thesis) and an
ASUS Xtion (3D, SHOT) see the object; each camera matches every feature point of the object
against its **learning base**, each point **votes** from its two best correspondences for one
hypothesis of the power set, the normalised votes are the camera's **mass function**, the
cameras' masses are combined by **Dempster's rule** and the object is the **maximum of the
pignistic probability**. Tables 4.6–4.8 report recognition rates of NAO + IP, IP + Xtion and
NAO + IP + Xtion. The thesis's numbers (Tables 4.2–4.8) are not available
(thesis_facts.md §4.6–4.7: captions only) — everything computed here is ours.

Pipeline (each step a plain function, batched over views and parallel over processes):

1. :func:`extract_view` — per camera of one view: 2D → SIFT (:mod:`nao_fusion.vision.features2d`)
   inside the object's region; 3D → Xtion depth → points (:func:`~nao_fusion.vision.pointcloud.
   depth_to_points`) in the object's box → voxel thinning → floor removed with the
   Xtion's calibrated pose (RANSAC, :func:`~nao_fusion.vision.pointcloud.remove_background`,
   when no pose is given) → normals → uniform keypoints → SHOT352
   (:func:`nao_fusion.vision.shot.shot352`; FPFH as an option), NaN rows dropped.
2. :func:`learning_base` — the descriptors of every learning view, labelled by object.
3. :func:`camera_votes` — two best matches per query point with the class-aware ratio test
   (:func:`~nao_fusion.vision.features2d.match_to_classes`) → votes (N, 2).
4. :func:`sensor_masses` — :func:`nao_fusion.core.masses.from_votes` per view (DESIGN.md §4.10).
5. :func:`fuse_and_decide` — :func:`nao_fusion.core.belief.combine` (Dempster; Yager and Florea as
   extra rows) and maximum pignistic probability.
6. :func:`recognition_table`, :func:`confusion_matrix`, :func:`claims` — tables like 4.6–4.8
   and the chapter's claims with paired bootstrap intervals.

Object segmentation (thesis: not available; the thesis's set-up places one object in front of
the robot): our choice — the object's region is given by the renderer's segmentation
(2D: the mask dilated by ``mask_dilate_px``; 3D: its bounding box enlarged by
``box_margin_px``, the floor inside the box then removed from the depth with the camera's
pose). Recognition, not detection, is the subject of the chapter.

Parameters were fixed beforehand and checked only on the learning views
(:func:`learning_cross_validation`, leave-one-yaw-out); the test split is used once, for the
tables and claims.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

import cv2
import numpy as np
import pandas as pd

from nao_fusion import config
from nao_fusion.core import masses as masses_mod
from nao_fusion.core.belief import Frame, MassFunction, combine, conflict
from nao_fusion.sim import objects as objects_mod
from nao_fusion.vision import features2d, pointcloud, shot

__all__ = [
    "CAMERAS",
    "COMBINATIONS",
    "RULES",
    "RecognitionConfig",
    "RecognitionResult",
    "accumulated_votes",
    "bootstrap_difference",
    "camera_votes",
    "claims",
    "confusion_matrix",
    "decide_pignistic",
    "error_breakdown",
    "extract_all",
    "extract_view",
    "features_2d",
    "features_3d",
    "fuse_and_decide",
    "learning_base",
    "learning_cross_validation",
    "object_frame",
    "rates_by_condition",
    "recognition_table",
    "run",
    "sensor_masses",
    "worked_example",
]

#: The cameras of chapter 4's rig and their modality.
CAMERAS: dict[str, str] = {"nao": "2d", "ip": "2d", "xtion": "3d"}

#: Sensor sets reported: each camera alone, the thesis's three fusions (Tables 4.6, 4.7,
#: 4.8) and NAO + Xtion as an extra heterogeneous pair.
COMBINATIONS: dict[str, tuple[str, ...]] = {
    "nao": ("nao",),
    "ip": ("ip",),
    "xtion": ("xtion",),
    "nao+ip": ("nao", "ip"),
    "ip+xtion": ("ip", "xtion"),
    "nao+xtion": ("nao", "xtion"),
    "nao+ip+xtion": ("nao", "ip", "xtion"),
}

#: Combination rules: Dempster (the thesis's), Yager and Florea (extra rows).
RULES = ("dempster", "yager", "florea")


def object_frame() -> Frame:
    """Frame of discernment of chapter 4: the objects of :data:`nao_fusion.sim.objects.OBJECTS`."""
    return Frame([o.name for o in objects_mod.OBJECTS])


@dataclass(frozen=True)
class RecognitionConfig:
    """Parameters of the feature pipeline (thesis: not available; our choices, stated).

    Attributes
    ----------
    method_2d : str
        ``"sift"`` (default; the thesis's SURF is not in our OpenCV, DESIGN.md §4.11) or ``"orb"``.
    max_features_2d : int or None
        Strongest 2D points kept per image (None: all).
    ratio_2d, ratio_3d : float or None
        Class-aware Lowe ratio (DESIGN.md §4.10; None disables). 0.8 is Lowe's value for SIFT;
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

    def __post_init__(self) -> None:
        if self.descriptor_3d not in ("shot", "fpfh"):
            raise ValueError(
                f"descriptor_3d: expected 'shot' or 'fpfh', got {self.descriptor_3d!r}"
            )
        if self.method_2d not in features2d.METHODS:
            raise ValueError(
                f"method_2d: expected one of {features2d.METHODS}, got {self.method_2d!r}"
            )


# --------------------------------------------------------------------------------------------
# Features of one view
# --------------------------------------------------------------------------------------------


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
    v = objects_mod.ObjectView(**{k: view[k] for k in objects_mod._VIEW_FIELDS})
    return {c.name: c for c in objects_mod.view_rig(v).cameras}


def view_features(root, view: dict, camera: str, cfg: RecognitionConfig):
    """Features of one camera of one view: :class:`~nao_fusion.vision.features2d.Features`
    (2D cameras) or :class:`Features3D` (Xtion)."""
    img = objects_mod.read_view(root, view["view_id"], camera)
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

    Returns
    -------
    dict
        view_id → camera → descriptors; the result does not depend on ``workers``.
    """
    cfg = cfg or RecognitionConfig()
    jobs = [(str(root), row, cfg) for row in views.to_dict("records")]
    if workers > 1:
        from multiprocessing import get_context

        # spawn, not fork: Open3D's OpenMP pool is not fork-safe once the parent used it
        with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
            it = pool.map(_extract_job, jobs, chunksize=2)
            results = list(_progress(it, len(jobs), progress, "features"))
    else:
        results = list(_progress(map(_extract_job, jobs), len(jobs), progress, "features"))
    return dict(results)


def _progress(iterable, total, enabled, desc):
    if not enabled or not config.progress_enabled():
        return iterable
    from tqdm.auto import tqdm

    return tqdm(iterable, total=total, desc=desc, unit="view")


# --------------------------------------------------------------------------------------------
# Learning base, votes, masses
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LearningBase:
    """One camera's learning base: descriptors of all learning views and their classes."""

    descriptors: np.ndarray
    labels: np.ndarray
    norm: str


def learning_base(
    features: dict, views: pd.DataFrame, camera: str, cfg: RecognitionConfig | None = None
) -> LearningBase:
    """Stack the descriptors of the learning views of ``camera`` with their object labels."""
    cfg = cfg or RecognitionConfig()
    frame = object_frame()
    learn = views[views.split == "learn"]
    if learn.empty:
        raise ValueError("views: no row with split == 'learn'")
    desc = [features[v][camera] for v in learn.view_id]
    labels = [np.full(len(d), frame.index(o)) for d, o in zip(desc, learn.object, strict=True)]
    norm = "l2" if CAMERAS[camera] == "3d" else features2d.NORMS[cfg.method_2d]
    return LearningBase(np.concatenate(desc), np.concatenate(labels).astype(np.int64), norm)


def camera_votes(
    query: np.ndarray, base: LearningBase, camera: str, cfg: RecognitionConfig | None = None
) -> features2d.ClassMatches:
    """Two best matches of each query descriptor in the camera's learning base + ratio test."""
    cfg = cfg or RecognitionConfig()
    ratio = cfg.ratio_3d if CAMERAS[camera] == "3d" else cfg.ratio_2d
    return features2d.match_to_classes(
        query, base.descriptors, base.labels, object_frame().n, base.norm, ratio
    )


def sensor_masses(votes: list[np.ndarray], frame: Frame | None = None) -> MassFunction:
    """Mass functions (batch (V,)) of one sensor from the votes (N_v, 2) of V views.

    :func:`nao_fusion.core.masses.from_votes` per view (the views have different numbers of
    points), stacked into one batch.
    """
    frame = frame or object_frame()
    return frame.stack([masses_mod.from_votes(v, frame) for v in votes])


def accumulated_votes(votes: np.ndarray, frame: Frame | None = None) -> pd.DataFrame:
    """Votes per hypothesis of one view (thesis Table 4.4 "Accumulated vote for each
    hypothesis"): ``hypothesis``, ``votes``, ``mass`` (= votes / N), sorted by votes."""
    frame = frame or object_frame()
    m = masses_mod.from_votes(votes, frame)
    n = len(votes)
    rows = [
        ("{" + ", ".join(sorted(s)) + "}" if len(s) < frame.n else "Ω", round(v * n), v)
        for s, v in m.to_dict().items()
    ]
    df = pd.DataFrame(rows, columns=["hypothesis", "votes", "mass"])
    return df.sort_values(["votes", "hypothesis"], ascending=[False, True]).reset_index(drop=True)


# --------------------------------------------------------------------------------------------
# Fusion and decision
# --------------------------------------------------------------------------------------------


def decide_pignistic(m: MassFunction) -> np.ndarray:
    """Maximum pignistic probability (thesis §4.2.5); −1 where the maximum is tied.

    A tie (e.g. a camera that saw no feature point: vacuous mass, uniform BetP) is *no
    decision* — counted as a failure — rather than the first label (our choice). Total
    conflict (m(∅) = 1) also gives −1.
    """
    bet = m.pignistic(if_empty="nan")
    top = np.nanmax(np.where(np.isnan(bet), -np.inf, bet), axis=-1)
    is_top = np.isclose(bet, top[..., None], rtol=0, atol=1e-12)
    best = np.argmax(is_top, axis=-1)
    undecided = (is_top.sum(axis=-1) != 1) | np.isnan(bet).any(axis=-1)
    return np.where(undecided, -1, best)


def fuse_and_decide(
    sensor: dict[str, MassFunction],
    combinations: dict[str, tuple[str, ...]] | None = None,
    rules: tuple[str, ...] = RULES,
) -> pd.DataFrame:
    """Combine the sensors' masses for every sensor set and rule; decide by max BetP.

    Parameters
    ----------
    sensor : dict
        camera → MassFunction of batch shape (V,) (one per test view, same order).
    combinations : dict, optional
        name → cameras (default :data:`COMBINATIONS`). Single cameras are not combined.
    rules : tuple of str
        Rules of :func:`nao_fusion.core.belief.combine`.

    Returns
    -------
    DataFrame
        Long table: ``combination``, ``rule`` ("none" for one camera), ``view`` (0…V−1),
        ``decision`` (class index, −1 = none), ``conflict`` (conjunctive mass on ∅).
        Dempster with total conflict gives decision −1.
    """
    combinations = combinations or COMBINATIONS
    out = []
    for name, cams in combinations.items():
        ms = [sensor[c] for c in cams]
        v = ms[0].batch_shape[0]
        if len(ms) == 1:
            out.append(
                pd.DataFrame(
                    {
                        "combination": name,
                        "rule": "none",
                        "view": np.arange(v),
                        "decision": decide_pignistic(ms[0]),
                        "conflict": 0.0,
                    }
                )
            )
            continue
        k = np.asarray(conflict(ms), dtype=float)
        for rule in rules:
            opts = {"on_total_conflict": "vacuous"} if rule == "dempster" else {}
            fused = combine(ms, rule=rule, **opts)
            dec = decide_pignistic(fused)
            if rule == "dempster":
                dec = np.where(k >= 1 - 1e-12, -1, dec)
            out.append(
                pd.DataFrame(
                    {
                        "combination": name,
                        "rule": rule,
                        "view": np.arange(v),
                        "decision": dec,
                        "conflict": k,
                    }
                )
            )
    return pd.concat(out, ignore_index=True)


# --------------------------------------------------------------------------------------------
# Tables, confusion, bootstrap, claims
# --------------------------------------------------------------------------------------------


def recognition_table(
    decisions: pd.DataFrame,
    truth: np.ndarray,
    sensors: tuple[str, ...],
    rules: tuple[str, ...] = RULES,
) -> pd.DataFrame:
    """Recognition rate per object and overall (thesis Tables 4.6–4.8).

    Columns: ``object``, ``n``, one column per camera of ``sensors`` alone, one per rule of
    the fused set (``<set> (<rule>)``). The last row is ``overall``.

    Parameters
    ----------
    decisions : DataFrame
        From :func:`fuse_and_decide`.
    truth : ndarray (V,)
        True class index of each test view.
    sensors : tuple of str
        e.g. ``("nao", "ip")`` for Table 4.6.
    """
    frame = object_frame()
    fused = "+".join(sensors)
    cols = {
        c: decisions[(decisions.combination == c) & (decisions.rule == "none")] for c in sensors
    }
    for rule in rules:
        cols[f"{fused} ({rule})"] = decisions[
            (decisions.combination == fused) & (decisions.rule == rule)
        ]
    truth = np.asarray(truth)
    rows = []
    for k, label in enumerate(frame.labels):
        sel = truth == k
        row = {"object": label, "n": int(sel.sum())}
        for name, d in cols.items():
            row[name] = float((d.decision.to_numpy()[sel] == k).mean()) if sel.any() else np.nan
        rows.append(row)
    row = {"object": "overall", "n": len(truth)}
    for name, d in cols.items():
        row[name] = float((d.decision.to_numpy() == truth).mean())
    rows.append(row)
    return pd.DataFrame(rows)


def confusion_matrix(decision: np.ndarray, truth: np.ndarray) -> pd.DataFrame:
    """Counts: rows = true object, columns = decided object (+ ``none`` for no decision)."""
    frame = object_frame()
    n = frame.n
    d = np.where(np.asarray(decision) < 0, n, decision)
    counts = np.zeros((n, n + 1), dtype=int)
    np.add.at(counts, (np.asarray(truth), d), 1)
    return pd.DataFrame(
        counts,
        index=pd.Index(frame.labels, name="true"),
        columns=pd.Index([*frame.labels, "none"], name="decided"),
    )


def bootstrap_difference(
    correct_a: np.ndarray,
    correct_b: np.ndarray,
    n_boot: int = 5000,
    seed: int = 0,
    level: float = 0.95,
) -> tuple[float, float, float]:
    """Paired bootstrap of the difference of recognition rates ``mean(a) − mean(b)``.

    The test views are resampled with replacement (the same resample for both systems, as
    they decide on the same views); percentile interval.

    Returns
    -------
    (difference, low, high)
    """
    a = np.asarray(correct_a, dtype=float)
    b = np.asarray(correct_b, dtype=float)
    if a.shape != b.shape or a.ndim != 1 or a.size == 0:
        raise ValueError(
            f"correct_a, correct_b: expected equal 1-D shapes, got {a.shape}, {b.shape}"
        )
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, a.size, (n_boot, a.size))
    diff = a[idx].mean(axis=1) - b[idx].mean(axis=1)
    alpha = (1 - level) / 2
    lo, hi = np.quantile(diff, [alpha, 1 - alpha])
    return float(a.mean() - b.mean()), float(lo), float(hi)


def _correct(
    decisions: pd.DataFrame, truth: np.ndarray, combination: str, rule: str = "dempster"
) -> np.ndarray:
    rule = "none" if "+" not in combination else rule
    d = decisions[(decisions.combination == combination) & (decisions.rule == rule)]
    return d.decision.to_numpy() == np.asarray(truth)


def claims(
    decisions: pd.DataFrame,
    truth: np.ndarray,
    n_boot: int = 5000,
    seed: int = 0,
    condition: str = "",
) -> pd.DataFrame:
    """Chapter 4's claims, tested on the test views (Dempster, max BetP).

    Thesis (§4.4.2, Résumé): "fusion of heterogeneous sensors raises the recognition rate".
    Each row compares a fused system with a baseline on the same test views: ``value`` is the
    difference of recognition rates (system − baseline) with a paired bootstrap 95 %
    interval (:func:`bootstrap_difference`) and ``holds`` = the interval lies above 0 (rows
    of :func:`nao_fusion.evaluation.claims.claim`, plus ``system``, ``baseline``, ``system_rate``,
    ``baseline_rate``).
    """
    from nao_fusion.evaluation import claims as reporting

    source = "§4.4.2 and Résumé: fusing heterogeneous sensors raises the recognition rate"
    tests = [
        (
            "ch4_hetero_beats_nao",
            "nao+ip+xtion",
            "nao",
            "NAO + IP + Xtion fusion beats the NAO camera alone",
        ),
        (
            "ch4_hetero_beats_ip",
            "nao+ip+xtion",
            "ip",
            "NAO + IP + Xtion fusion beats the IP camera alone",
        ),
        (
            "ch4_hetero_beats_xtion",
            "nao+ip+xtion",
            "xtion",
            "NAO + IP + Xtion fusion beats the Xtion alone",
        ),
        (
            "ch4_ip_xtion_beats_ip",
            "ip+xtion",
            "ip",
            "IP + Xtion (2D + 3D) fusion beats the IP camera alone",
        ),
        (
            "ch4_ip_xtion_beats_xtion",
            "ip+xtion",
            "xtion",
            "IP + Xtion (2D + 3D) fusion beats the Xtion alone",
        ),
        (
            "ch4_hetero_beats_homo",
            "ip+xtion",
            "nao+ip",
            "heterogeneous 2D + 3D (IP + Xtion) beats homogeneous 2D + 2D (NAO + IP)",
        ),
        (
            "ch4_all_beats_homo",
            "nao+ip+xtion",
            "nao+ip",
            "adding the 3D camera to NAO + IP raises the recognition rate",
        ),
    ]
    rows = []
    for cid, system, base, text in tests:
        a = _correct(decisions, truth, system)
        b = _correct(decisions, truth, base)
        diff, lo, hi = bootstrap_difference(a, b, n_boot, seed)
        row = reporting.claim(
            cid,
            4,
            text,
            source,
            "recognition rate difference (system − baseline), max BetP, Dempster",
            diff,
            lo,
            hi,
            int(a.size),
            condition=f"{system} vs {base}" + (f"; {condition}" if condition else ""),
            measured=f"{system} {a.mean():.3f} vs {base} {b.mean():.3f}",
        )
        row.update(
            {
                "system": system,
                "baseline": base,
                "system_rate": float(a.mean()),
                "baseline_rate": float(b.mean()),
            }
        )
        rows.append(row)
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------------------------
# Worked example (thesis Tables 4.2–4.5)
# --------------------------------------------------------------------------------------------


def worked_example(
    matches: dict[str, features2d.ClassMatches],
    sensor: dict[str, MassFunction],
    view: int,
    cameras: tuple[str, ...] = ("nao", "ip", "xtion"),
) -> dict:
    """The numbers of one test view, laid out like thesis Tables 4.2–4.5.

    Returns
    -------
    dict with DataFrames
        ``matches`` (Table 4.2/4.3: per camera, number of points whose best / second match
        is each class, and points failing the ratio test), ``votes`` (Table 4.4: accumulated
        votes per hypothesis and camera), ``masses`` (Table 4.5: mass per focal set and
        camera) and ``fused`` (BetP of every object for each fusion and each camera).
    """
    frame = object_frame()
    match_rows, vote_rows, mass_rows = [], [], []
    for cam in cameras:
        cm = matches[cam]
        for k, label in enumerate(frame.labels):
            match_rows.append(
                {
                    "camera": cam,
                    "class": label,
                    "best_match": int((cm.classes[:, 0] == k).sum()),
                    "second_match": int((cm.classes[:, 1] == k).sum()),
                    "best_match_usable": int(((cm.classes[:, 0] == k) & cm.usable).sum()),
                }
            )
        match_rows.append(
            {
                "camera": cam,
                "class": "(ratio test failed)",
                "best_match": int((~cm.usable).sum()),
                "second_match": 0,
                "best_match_usable": 0,
            }
        )
        acc = accumulated_votes(cm.votes, frame)
        acc.insert(0, "camera", cam)
        vote_rows.append(acc)
        for s, v in sensor[cam][view].to_dict().items():
            mass_rows.append(
                {
                    "camera": cam,
                    "focal set": "{" + ", ".join(sorted(s)) + "}" if len(s) < frame.n else "Ω",
                    "mass": v,
                }
            )
    fused_rows = []
    combos = {
        c: COMBINATIONS[c] for c in ("nao", "ip", "xtion", "nao+ip", "ip+xtion", "nao+ip+xtion")
    }
    for name, cams in combos.items():
        ms = [sensor[c][view] for c in cams]
        m = ms[0] if len(ms) == 1 else combine(ms, rule="dempster", on_total_conflict="vacuous")
        bet = m.pignistic(if_empty="uniform")
        fused_rows.append(
            {
                "sensors": name,
                **dict(zip(frame.labels, bet, strict=True)),
                "decision": frame.labels[int(np.argmax(bet))],
            }
        )
    return {
        "matches": pd.DataFrame(match_rows),
        "votes": pd.concat(vote_rows, ignore_index=True),
        "masses": pd.DataFrame(mass_rows),
        "fused": pd.DataFrame(fused_rows),
    }


# --------------------------------------------------------------------------------------------
# End to end
# --------------------------------------------------------------------------------------------


@dataclass
class RecognitionResult:
    """Everything :func:`run` computes (inputs of the notebook's tables and figures)."""

    views: pd.DataFrame
    test: pd.DataFrame
    truth: np.ndarray
    features: dict
    bases: dict
    matches: dict
    sensor: dict
    decisions: pd.DataFrame
    config: RecognitionConfig
    root: Path

    def table(self, sensors: tuple[str, ...]) -> pd.DataFrame:
        """:func:`recognition_table` for one sensor set, e.g. ``("nao", "ip")``."""
        return recognition_table(self.decisions, self.truth, sensors)

    def rates(self) -> pd.DataFrame:
        """Overall recognition rate of every combination and rule."""
        d = self.decisions.copy()
        d["correct"] = d.decision.to_numpy() == self.truth[d.view.to_numpy()]
        return (
            d.groupby(["combination", "rule"], sort=False)["correct"]
            .mean()
            .rename("recognition_rate")
            .reset_index()
        )


def run(
    name: str = "objects",
    cfg: RecognitionConfig | None = None,
    workers: int = 2,
    progress: bool = True,
    build: bool = True,
) -> RecognitionResult:
    """Chapter 4 end to end from a dataset manifest.

    Builds the dataset if needed (:func:`nao_fusion.sim.objects.build_objects_dataset`),
    extracts the features of every view (parallel), builds each camera's learning base,
    matches and votes, makes the masses, fuses and decides.
    """
    cfg = cfg or RecognitionConfig()
    views, root = objects_mod.load_objects_dataset(
        name, build=build, jobs=workers, progress=progress
    )
    feats = extract_all(views, root, cfg, workers, progress)
    frame = object_frame()
    test = views[views.split == "test"].reset_index(drop=True)
    truth = np.array([frame.index(o) for o in test.object])
    bases, matches, sensor = {}, {}, {}
    for cam in CAMERAS:
        bases[cam] = learning_base(feats, views, cam, cfg)
        matches[cam] = [camera_votes(feats[v][cam], bases[cam], cam, cfg) for v in test.view_id]
        sensor[cam] = sensor_masses([cm.votes for cm in matches[cam]], frame)
    decisions = fuse_and_decide(sensor)
    return RecognitionResult(
        views, test, truth, feats, bases, matches, sensor, decisions, cfg, Path(root)
    )


def config_table(cfg: RecognitionConfig) -> pd.DataFrame:
    """The configuration as a two-column table (for the notebook)."""
    return pd.DataFrame(list(asdict(cfg).items()), columns=["parameter", "value"])


def error_breakdown(decisions: pd.DataFrame, truth: np.ndarray) -> pd.DataFrame:
    """Where each sensor set goes wrong, in terms of the object set's design.

    Every test decision is one of: ``correct``; ``same_shape`` (the object with the same mesh
    and another print was chosen — a 2D failure by design); ``same_print`` (the object with
    the same print on another mesh — a 3D failure by design); ``other`` (any other object);
    ``none`` (no decision). Returns rates per ``combination`` and ``rule`` (rows sum to 1).
    """
    tab = objects_mod.object_table()
    frame = object_frame()
    same_shape = np.array([frame.index(s) for s in tab.same_shape])
    same_print = np.array([frame.index(s) for s in tab.same_print])
    truth = np.asarray(truth)
    d = decisions.copy()
    t = truth[d.view.to_numpy()]
    dec = d.decision.to_numpy()
    kind = np.select(
        [dec == t, dec < 0, dec == same_shape[t], dec == same_print[t]],
        ["correct", "none", "same_shape", "same_print"],
        "other",
    )
    d["outcome"] = kind
    out = (
        d.groupby(["combination", "rule"], sort=False)["outcome"]
        .value_counts(normalize=True)
        .unstack(fill_value=0.0)
    )
    cols = ["correct", "same_shape", "same_print", "other", "none"]
    return out.reindex(columns=cols, fill_value=0.0).reset_index()


def learning_cross_validation(
    features: dict, views: pd.DataFrame, camera: str, cfg: RecognitionConfig | None = None
) -> pd.DataFrame:
    """Leave-one-yaw-out recognition on the **learning** views of one camera.

    For each learned yaw, the views of every object at that yaw are matched against the
    learning base made of the other yaws (so no object, and in particular no same-shape
    partner, is seen at the held-out yaw — leaving out a single view would let the partner's
    identical geometry at that yaw win every 3D match); votes → mass → max BetP. The test
    split is never used, so this is where parameters may be chosen (our protocol; the thesis
    gives no tuning procedure).

    Returns
    -------
    DataFrame
        One row per learning view: ``view_id``, ``object``, ``yaw_deg``, ``decision`` (label
        or "none"), ``correct``, ``same_shape`` (decided the same-shape partner),
        ``same_print``.
    """
    cfg = cfg or RecognitionConfig()
    frame = object_frame()
    tab = objects_mod.object_table().set_index("object")
    learn = views[views.split == "learn"].reset_index(drop=True)
    if learn.yaw_deg.nunique() < 2:
        raise ValueError("views: leave-one-yaw-out needs at least 2 learned yaws")
    base = learning_base(features, views, camera, cfg)
    owner_yaw = np.concatenate(
        [
            np.full(len(features[v][camera]), y)
            for v, y in zip(learn.view_id, learn.yaw_deg, strict=True)
        ]
    )
    ratio = cfg.ratio_3d if CAMERAS[camera] == "3d" else cfg.ratio_2d
    rows = []
    for vid, obj, yaw in zip(learn.view_id, learn.object, learn.yaw_deg, strict=True):
        keep = owner_yaw != yaw
        cm = features2d.match_to_classes(
            features[vid][camera],
            base.descriptors[keep],
            base.labels[keep],
            frame.n,
            base.norm,
            ratio,
        )
        d = int(decide_pignistic(masses_mod.from_votes(cm.votes, frame)))
        label = frame.labels[d] if d >= 0 else "none"
        rows.append(
            {
                "view_id": vid,
                "object": obj,
                "yaw_deg": yaw,
                "decision": label,
                "correct": label == obj,
                "same_shape": label == tab.loc[obj, "same_shape"],
                "same_print": label == tab.loc[obj, "same_print"],
            }
        )
    return pd.DataFrame(rows)


def rates_by_condition(
    result: RecognitionResult,
    by: str,
    bins=None,
    combinations=("nao", "ip", "xtion", "nao+ip", "ip+xtion", "nao+ip+xtion"),
    shape_level_3d: bool = True,
) -> pd.DataFrame:
    """Recognition rate (Dempster for fusions) per test condition.

    Parameters
    ----------
    result : RecognitionResult
    by : str
        A column of the test views (``"lighting"``, ``"distance_m"``, ``"yaw_gap_deg"``,
        ``"object"``).
    bins : sequence of float, optional
        Bin edges for a numeric column (``pandas.cut``).
    combinations : tuple of str
    shape_level_3d : bool
        Also report ``xtion (shape)``: the Xtion's decision counted correct when it names an
        object of the right *shape* (what 3D can know, by design of the object set).
    """
    if by not in result.test.columns:
        raise ValueError(
            f"by: expected a column of the test views {list(result.test.columns)}, got {by!r}"
        )
    key = result.test[by]
    if bins is not None:
        key = pd.cut(key, bins)
    frame = object_frame()
    shapes = np.array([objects_mod.OBJECTS[k].shape for k in range(frame.n)])
    cols = {}
    for combo in combinations:
        rule = "none" if "+" not in combo else "dempster"
        d = result.decisions[
            (result.decisions.combination == combo) & (result.decisions.rule == rule)
        ].decision.to_numpy()
        cols[combo] = d == result.truth
        if combo == "xtion" and shape_level_3d:
            cols["xtion (shape)"] = (d >= 0) & (shapes[np.maximum(d, 0)] == shapes[result.truth])
    df = pd.DataFrame(cols)
    df[by] = key.to_numpy()
    out = df.groupby(by, observed=True).mean()
    out.insert(0, "n", df.groupby(by, observed=True).size())
    return out.reset_index()
