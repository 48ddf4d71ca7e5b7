"""Point clouds from depth images, background removal, down-sampling, normals, keypoints, FPFH.

Thesis chapter 4: the ASUS Xtion's depth image becomes a point cloud; the object is separated
from the table and the room, the cloud is thinned, normals are estimated, keypoints are chosen
and described (SHOT, :mod:`nao_fusion.vision.shot`). The thesis does not give the parameters of
these steps (thesis: not available; our choices are stated in each docstring). Everything here is
a thin, validated layer over Open3D (Zhou, Park & Koltun, "Open3D: a modern library for 3D data
processing", 2018), except :func:`depth_to_points` (one vectorised pinhole back-projection,
checked against Open3D's ``create_from_depth_image`` in the tests) and :func:`uniform_keypoints`
(PCL's ``UniformSampling`` rule: in every voxel, the point nearest to the voxel centre).

Conventions: camera frame of OpenCV / Open3D — x to the right, y down, z forward (the optical
axis), metres; a pixel (row v, column u) with depth z maps to ``((u − cx) z / fx, (v − cy) z /
fy, z)``. Arrays are float64 ``(N, 3)``.

References
----------
.. [Zhou2018] Q.-Y. Zhou, J. Park, V. Koltun, "Open3D: a modern library for 3D data
   processing", arXiv:1801.09847, 2018.
.. [Rusu2009] R. B. Rusu, N. Blodow, M. Beetz, "Fast point feature histograms (FPFH) for 3D
   registration", ICRA 2009, 3212–3217.
.. [Zhong2009] Y. Zhong, "Intrinsic shape signatures: a shape descriptor for 3D object
   recognition", ICCV Workshops 2009, 689–696.
"""

from __future__ import annotations

import os

import numpy as np

from nao_fusion.core.scalars import is_real_number, is_whole_number

# Imported inside a Jupyter kernel, Open3D announces ("Enabling Open3D WebVisualizer", "WebRTC
# GUI backend enabled") and starts the browser visualizer, which nothing here uses; this is
# Open3D's own switch, and setdefault leaves a user's explicit choice alone. shot.py, the other
# Open3D user, imports this module first.
os.environ.setdefault("OPEN3D_DISABLE_WEB_VISUALIZER", "true")

__all__ = [
    "depth_to_points",
    "estimate_normals",
    "fpfh",
    "iss_keypoints",
    "remove_background",
    "uniform_keypoints",
    "voxel_down_sample",
]


# ------------------------------------------------------------------------------ validation


def _points(
    name: str, value, n: int | None = None, *, allow_nan: bool = False, allow_empty: bool = True
) -> np.ndarray:
    """Validate an (N, 3) numeric array (points or normals) and return it as float64.

    ``n``: required number of rows (e.g. normals like points); ``allow_nan``: NaN rows are
    allowed (a missing normal), ±inf never; ``allow_empty``: whether N = 0 is accepted.
    Shared by :mod:`nao_fusion.vision.shot`.
    """
    try:
        arr = np.asarray(value)
    except Exception as exc:  # ragged lists and the like
        raise TypeError(
            f"{name} must be an array of shape (N, 3), got {type(value).__name__}"
        ) from exc
    if arr.dtype == bool or not np.issubdtype(arr.dtype, np.number):
        raise TypeError(f"{name} must be a numeric array of shape (N, 3), got dtype {arr.dtype}")
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3), got {arr.shape}")
    if not allow_empty and n is None and arr.shape[0] == 0:
        raise ValueError(f"{name} must hold at least one point, got shape {arr.shape}")
    if n is not None and arr.shape[0] != n:
        raise ValueError(f"{name} must have shape ({n}, 3) like points, got {arr.shape}")
    arr = arr.astype(np.float64, copy=False)
    if allow_nan:
        if np.isinf(arr).any():
            raise ValueError(f"{name} must be finite or NaN (NaN = no normal), got ±inf")
    elif not np.isfinite(arr).all():
        raise ValueError(
            f"{name} must be finite, got {int((~np.isfinite(arr)).any(1).sum())} rows with NaN/inf"
        )
    return arr


def _positive(name: str, value, allow_none: bool = False) -> float | None:
    if value is None and allow_none:
        return None
    if not is_real_number(value):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__}")
    value = float(value)
    if not np.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value}")
    return value


def _count(name: str, value, minimum: int = 1) -> int:
    if not is_whole_number(value):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__}")
    if value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value}")
    return int(value)


def _o3d_cloud(points: np.ndarray, normals: np.ndarray | None = None):
    import open3d as o3d

    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    if normals is not None:
        pcd.normals = o3d.utility.Vector3dVector(normals)
    return pcd


# ------------------------------------------------------------------------------ depth


def depth_to_points(
    depth_m, fx, fy, cx, cy, *, min_depth=None, max_depth=None, return_pixels: bool = False
):
    """Back-project a depth image into a point cloud in the camera frame (pinhole model).

    Parameters
    ----------
    depth_m : array_like, shape (H, W)
        Depth along the optical axis in metres (the z coordinate, not the ray length, as the
        Xtion and pybullet's linearised depth buffer give it). 0 and NaN mark invalid pixels
        (holes) and are left out; negative or infinite values are refused.
    fx, fy, cx, cy : float
        Intrinsics in pixels (focal lengths > 0; principal point, column cx and row cy). The
        camera presets live in ``nao_fusion.sim.cameras``; this function takes plain numbers.
    min_depth, max_depth : float, optional
        Keep only ``min_depth <= z <= max_depth`` (e.g. the Xtion's 0.8–3.5 m range).
    return_pixels : bool
        Also return the (row, column) of every point, e.g. to look up its colour.

    Returns
    -------
    points : ndarray, shape (M, 3)
        In row-major pixel order.
    pixels : ndarray, shape (M, 2), int64
        Only with ``return_pixels=True``.
    """
    depth = np.asarray(depth_m)
    if depth.dtype == bool or not np.issubdtype(depth.dtype, np.number):
        raise TypeError(f"depth_m must be a numeric array of shape (H, W), got dtype {depth.dtype}")
    if depth.ndim != 2:
        raise ValueError(f"depth_m must have shape (H, W), got {depth.shape}")
    depth = depth.astype(np.float64, copy=False)
    if np.isinf(depth).any() or (depth < 0).any():
        raise ValueError(
            "depth_m must be >= 0 and finite (0 or NaN = invalid pixel), got negative or inf values"
        )
    fx, fy = _positive("fx", fx), _positive("fy", fy)
    for name, value in (("cx", cx), ("cy", cy)):
        if not is_real_number(value) or not np.isfinite(value):
            raise TypeError(f"{name} must be a finite real number, got {value!r}")
    lo = _positive("min_depth", min_depth, allow_none=True)
    hi = _positive("max_depth", max_depth, allow_none=True)
    if lo is not None and hi is not None and lo > hi:
        raise ValueError(f"min_depth must be <= max_depth, got {lo} > {hi}")
    valid = np.nan_to_num(depth, nan=0.0) > 0
    if lo is not None:
        valid &= depth >= lo
    if hi is not None:
        valid &= depth <= hi
    rows, cols = np.nonzero(valid)
    z = depth[rows, cols]
    points = np.column_stack([(cols - float(cx)) * z / fx, (rows - float(cy)) * z / fy, z])
    if return_pixels:
        return points, np.column_stack([rows, cols]).astype(np.int64)
    return points


# ------------------------------------------------------------------------------ background


def remove_background(
    points,
    *,
    distance_threshold: float = 0.01,
    n_planes: int = 1,
    min_plane_fraction: float = 0.1,
    max_range: float | None = None,
    keep_camera_side: bool = True,
    camera_location=(0.0, 0.0, 0.0),
    num_iterations: int = 1000,
    seed: int = 0,
):
    """Mask of the foreground: drop the dominant plane(s) (RANSAC) and far points.

    Up to ``n_planes`` planes (table, floor, wall) are found one after another with Open3D's
    ``segment_plane`` (RANSAC, 3-point samples, seeded through ``open3d.utility.random.seed``) on
    the points still kept; a plane is removed only if it holds at least ``min_plane_fraction`` of
    them (so a small object is not mistaken for a plane). With ``keep_camera_side``, points
    behind the *first* plane as seen from the camera (under the table) are removed too.

    Our choice (thesis: not available): 1 cm inlier threshold, one plane, the object on the
    camera side of the table — what a tabletop scene seen by an Xtion needs.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        Camera-frame points (metres).
    distance_threshold : float
        Inlier distance to a plane, metres.
    n_planes : int
        Maximum number of planes to remove (0 = none).
    min_plane_fraction : float in (0, 1]
        Smallest share of the remaining points that counts as a plane.
    max_range : float, optional
        Drop points farther than this from ``camera_location`` (metres).
    keep_camera_side : bool
        Drop points on the far side of the first plane (beyond the threshold).
    camera_location : array_like, shape (3,)
        The camera centre (origin of the camera frame by default).
    num_iterations : int
        RANSAC iterations per plane.
    seed : int
        Seed of Open3D's random generator (set before every plane search).

    Returns
    -------
    mask : ndarray of bool, shape (N,)
        True for the foreground points.
    planes : ndarray, shape (P, 4)
        The removed planes ``(a, b, c, d)`` with ``a x + b y + c z + d = 0``, unit ``(a, b, c)``
        oriented so that the camera is on the positive side; P <= n_planes.
    """
    import open3d as o3d

    pts = _points("points", points)
    thr = _positive("distance_threshold", distance_threshold)
    n_planes = _count("n_planes", n_planes, minimum=0)
    if not is_real_number(min_plane_fraction) or not 0 < min_plane_fraction <= 1:
        raise ValueError(f"min_plane_fraction must be in (0, 1], got {min_plane_fraction!r}")
    max_range = _positive("max_range", max_range, allow_none=True)
    iters = _count("num_iterations", num_iterations)
    seed = _count("seed", seed, minimum=0)
    cam = np.asarray(camera_location, dtype=np.float64)
    if cam.shape != (3,) or not np.isfinite(cam).all():
        raise ValueError(f"camera_location must be 3 finite numbers, got {camera_location!r}")

    mask = np.ones(len(pts), dtype=bool)
    if max_range is not None:
        mask &= np.linalg.norm(pts - cam, axis=1) <= max_range
    planes = []
    for _ in range(n_planes):
        idx = np.flatnonzero(mask)
        if len(idx) < 3:
            break
        o3d.utility.random.seed(seed)
        model, inliers = _o3d_cloud(pts[idx]).segment_plane(thr, 3, iters)
        if len(inliers) < min_plane_fraction * len(idx):
            break
        model = np.asarray(model, dtype=np.float64)
        model /= np.linalg.norm(model[:3])
        if model[:3] @ cam + model[3] < 0:
            model = -model
        mask[idx[np.asarray(inliers, dtype=np.int64)]] = False
        if keep_camera_side and not planes:
            mask &= pts @ model[:3] + model[3] > -thr
        planes.append(model)
    return mask, np.array(planes).reshape(-1, 4)


# ------------------------------------------------------------------------------ thinning, normals


def voxel_down_sample(points, voxel_size, normals=None):
    """Open3D voxel-grid down-sampling: one point per occupied voxel (the mean of its points).

    Parameters
    ----------
    points : array_like, shape (N, 3)
    voxel_size : float
        Edge of the cubic voxels (metres).
    normals : array_like, shape (N, 3), optional
        Averaged (and re-normalised) with the points.

    Returns
    -------
    points : ndarray, shape (M, 3), M <= N
    normals : ndarray, shape (M, 3)
        Only when ``normals`` is given.
    """
    pts = _points("points", points)
    size = _positive("voxel_size", voxel_size)
    nrm = None if normals is None else _points("normals", normals, n=len(pts))
    down = _o3d_cloud(pts, nrm).voxel_down_sample(size)
    out = np.asarray(down.points).copy()
    if nrm is None:
        return out
    n = np.asarray(down.normals).copy()
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    return out, np.divide(n, norm, out=np.zeros_like(n), where=norm > 0)


def estimate_normals(points, radius, max_nn: int = 30, camera_location=(0.0, 0.0, 0.0)):
    """Unit normals by local PCA (Open3D ``estimate_normals``), oriented towards the camera.

    Parameters
    ----------
    points : array_like, shape (N, 3)
    radius : float
        Neighbourhood radius (metres); Open3D's hybrid search also caps it at ``max_nn``.
    max_nn : int
        Maximum number of neighbours.
    camera_location : array_like, shape (3,)
        Every normal is flipped so that ``n · (camera − p) >= 0``.

    Returns
    -------
    normals : ndarray, shape (N, 3)
        Points with fewer than 3 neighbours get Open3D's default (0, 0, 1) before orientation.
    """
    import open3d as o3d

    pts = _points("points", points)
    r = _positive("radius", radius)
    nn = _count("max_nn", max_nn, minimum=3)
    cam = np.asarray(camera_location, dtype=np.float64)
    if cam.shape != (3,) or not np.isfinite(cam).all():
        raise ValueError(f"camera_location must be 3 finite numbers, got {camera_location!r}")
    pcd = _o3d_cloud(pts)
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=r, max_nn=nn))
    normals = np.asarray(pcd.normals).copy()
    flip = np.einsum("ij,ij->i", normals, cam - pts) < 0
    normals[flip] *= -1
    return normals


# ------------------------------------------------------------------------------ keypoints


def uniform_keypoints(points, voxel_size):
    """Indices of one point per occupied voxel: the point closest to the voxel centre.

    PCL's ``UniformSampling`` rule (the keypoint choice before SHOT in PCL's
    correspondence-grouping tutorial: 0.01 m on the model, 0.03 m on the scene; thesis: not
    available, docs/thesis.md §4.2.2 infers that the thesis followed that tutorial); unlike :func:`voxel_down_sample` it returns points of
    the cloud itself, so they can be passed as indices to :func:`~nao_fusion.vision.shot.shot352`.

    Returns
    -------
    indices : ndarray of int64, shape (M,), sorted ascending
    """
    pts = _points("points", points)
    size = _positive("voxel_size", voxel_size)
    if len(pts) == 0:
        return np.zeros(0, dtype=np.int64)
    cell = np.floor(pts / size).astype(np.int64)
    d2 = ((pts - (cell + 0.5) * size) ** 2).sum(1)
    _, voxel = np.unique(cell, axis=0, return_inverse=True)
    voxel = voxel.ravel()
    order = np.lexsort((np.arange(len(pts)), d2, voxel))  # by voxel, then distance, then index
    first = np.ones(len(order), dtype=bool)
    first[1:] = voxel[order[1:]] != voxel[order[:-1]]
    return np.sort(order[first])


def iss_keypoints(
    points,
    salient_radius,
    non_max_radius,
    gamma_21: float = 0.975,
    gamma_32: float = 0.975,
    min_neighbors: int = 5,
):
    """Indices of Intrinsic Shape Signature keypoints (Zhong 2009), by Open3D.

    Parameters
    ----------
    points : array_like, shape (N, 3)
    salient_radius, non_max_radius : float
        Scatter-matrix radius and non-maximum-suppression radius (metres).
    gamma_21, gamma_32 : float
        Upper bounds on the eigenvalue ratios λ2/λ1 and λ3/λ2.
    min_neighbors : int
        Minimum number of neighbours of a keypoint.

    Returns
    -------
    indices : ndarray of int64, shape (M,), sorted ascending
        Open3D returns keypoint coordinates; they are mapped back to the input points (exact
        matches, found with Open3D's batched nearest-neighbour search).
    """
    import open3d as o3d

    pts = _points("points", points)
    sr = _positive("salient_radius", salient_radius)
    nr = _positive("non_max_radius", non_max_radius)
    for name, g in (("gamma_21", gamma_21), ("gamma_32", gamma_32)):
        if not is_real_number(g) or not 0 < g <= 1:
            raise ValueError(f"{name} must be in (0, 1], got {g!r}")
    mn = _count("min_neighbors", min_neighbors)
    if len(pts) == 0:
        return np.zeros(0, dtype=np.int64)
    pcd = _o3d_cloud(pts)
    kp = o3d.geometry.keypoint.compute_iss_keypoints(pcd, sr, nr, gamma_21, gamma_32, mn)
    kp = np.asarray(kp.points)
    if len(kp) == 0:
        return np.zeros(0, dtype=np.int64)
    nns = o3d.core.nns.NearestNeighborSearch(o3d.core.Tensor(pts))
    nns.knn_index()
    idx, _ = nns.knn_search(o3d.core.Tensor(np.ascontiguousarray(kp)), 1)
    return np.unique(idx.numpy().astype(np.int64).ravel())


# ------------------------------------------------------------------------------ FPFH


def fpfh(points, normals, radius, max_nn: int = 100, indices=None):
    """Fast Point Feature Histograms (Rusu et al. 2009), Open3D's implementation: (K, 33).

    The comparison descriptor for SHOT (docs/design.md §4.12): Open3D's tensor
    ``pipelines.registration.compute_fpfh_feature`` with a hybrid search (``radius``, capped
    at ``max_nn`` neighbours).

    Parameters
    ----------
    points, normals : array_like, shape (N, 3)
        Normals as used by Open3D (unit; their sign matters).
    radius : float
        Feature radius (metres); Open3D recommends about 5 voxel sizes.
    max_nn : int
        Maximum number of neighbours.
    indices : array_like of int, shape (K,), optional
        Compute only at these points (default: all N).

    Returns
    -------
    features : ndarray, shape (K, 33), float64
        Three 11-bin histograms (Open3D's layout); each sums to the same constant (200 with
        Open3D 0.20) for a point with neighbours.
    """
    import open3d as o3d

    pts = _points("points", points)
    nrm = _points("normals", normals, n=len(pts))
    r = _positive("radius", radius)
    nn = _count("max_nn", max_nn)
    pcd = o3d.t.geometry.PointCloud(o3d.core.Tensor(pts))
    pcd.point.normals = o3d.core.Tensor(nrm)
    idx_t = inverse = None
    if indices is not None:
        idx = np.asarray(indices)
        if idx.ndim != 1 or not (np.issubdtype(idx.dtype, np.integer) or idx.size == 0):
            raise ValueError(
                f"indices must be a 1-D integer array, got shape {idx.shape} and dtype {idx.dtype}"
            )
        idx = idx.astype(np.int64)
        if idx.size and (idx.min() < 0 or idx.max() >= len(pts)):
            raise ValueError(
                f"indices must lie in [0, {len(pts)}), got min {idx.min()} and max {idx.max()}"
            )
        if idx.size == 0:
            return np.zeros((0, 33))
        # Open3D returns the rows in ascending index order: compute on the sorted unique
        # indices, then put the rows back in the order asked for
        idx, inverse = np.unique(idx, return_inverse=True)
        idx_t = o3d.core.Tensor(idx)
    feat = o3d.t.pipelines.registration.compute_fpfh_feature(
        pcd, max_nn=nn, radius=r, indices=idx_t
    )
    feat = feat.numpy().astype(np.float64)
    return feat if idx_t is None else feat[inverse.ravel()]
