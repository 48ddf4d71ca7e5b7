"""nao_fusion.vision.pointcloud: depth → points, background removal, thinning, normals, keypoints."""

from __future__ import annotations

import numpy as np
import open3d as o3d
import pytest

from nao_fusion.vision import pointcloud as pc
from nao_fusion.vision.shot import shot352

FX, FY, CX, CY = 80.0, 82.0, 39.5, 29.5  # a small 80 x 60 pinhole camera
H, W = 60, 80
TABLE_Z = 1.5
BALL_C = np.array([0.05, -0.02, TABLE_Z - 0.15])
BALL_R = 0.15


def tabletop_depth(noise: float = 0.0, seed: int = 0) -> np.ndarray:
    """Analytic depth image: a table plane z = 1.5 m and a ball resting on it, a few holes."""
    v, u = np.mgrid[0:H, 0:W].astype(np.float64)
    rays = np.stack([(u - CX) / FX, (v - CY) / FY, np.ones_like(u)], axis=-1)  # z = 1 rays
    depth = np.full((H, W), TABLE_Z)
    # ray-sphere intersection: |t r - c|^2 = R^2, smallest t > 0; depth = t (since r_z = 1)
    a = (rays**2).sum(-1)
    b = -2 * rays @ BALL_C
    c = BALL_C @ BALL_C - BALL_R**2
    disc = b**2 - 4 * a * c
    hit = disc >= 0
    t = (-b - np.sqrt(np.where(hit, disc, 0))) / (2 * a)
    depth[hit] = np.minimum(depth[hit], t[hit])
    rng = np.random.default_rng(seed)
    depth += rng.normal(0, noise, depth.shape) if noise else 0
    depth[rng.random(depth.shape) < 0.03] = 0.0  # holes
    depth[rng.random(depth.shape) < 0.02] = np.nan
    return depth


# ------------------------------------------------------------------------------ depth


def test_depth_to_points_matches_open3d():
    depth = tabletop_depth()
    points, pixels = pc.depth_to_points(depth, FX, FY, CX, CY, return_pixels=True)
    img = o3d.geometry.Image(np.nan_to_num(depth, nan=0.0).astype(np.float32))
    intr = o3d.camera.PinholeCameraIntrinsic(W, H, FX, FY, CX, CY)
    ref = np.asarray(
        o3d.geometry.PointCloud.create_from_depth_image(
            img, intr, depth_scale=1.0, depth_trunc=1e6
        ).points
    )
    valid = np.isfinite(depth) & (depth > 0)
    assert len(points) == valid.sum() == len(ref)
    np.testing.assert_allclose(np.sort(points, axis=0), np.sort(ref, axis=0), atol=1e-5)
    np.testing.assert_array_equal(depth[pixels[:, 0], pixels[:, 1]], points[:, 2])


def test_depth_to_points_range_and_empty():
    depth = tabletop_depth()
    near = pc.depth_to_points(depth, FX, FY, CX, CY, max_depth=TABLE_Z - 0.01)
    assert len(near) > 0 and (near[:, 2] <= TABLE_Z - 0.01).all()
    far = pc.depth_to_points(depth, FX, FY, CX, CY, min_depth=TABLE_Z - 0.01)
    assert (far[:, 2] >= TABLE_Z - 0.01).all()
    assert len(near) + len(far) == len(pc.depth_to_points(depth, FX, FY, CX, CY))
    assert pc.depth_to_points(np.zeros((4, 5)), FX, FY, CX, CY).shape == (0, 3)


def test_depth_to_points_principal_point_on_axis():
    depth = np.zeros((3, 3))
    depth[1, 2] = 2.0
    (p,) = pc.depth_to_points(depth, 10.0, 20.0, 2.0, 1.0)
    np.testing.assert_allclose(p, [0.0, 0.0, 2.0])


@pytest.mark.parametrize(
    ("args", "kwargs", "exc", "match"),
    [
        (
            (np.zeros((2, 2, 3)), 1.0, 1.0, 0, 0),
            {},
            ValueError,
            r"depth_m must have shape \(H, W\), got \(2, 2, 3\)",
        ),
        (
            (np.full((2, 2), -1.0), 1.0, 1.0, 0, 0),
            {},
            ValueError,
            r"depth_m must be >= 0 and finite",
        ),
        (
            (np.full((2, 2), np.inf), 1.0, 1.0, 0, 0),
            {},
            ValueError,
            r"depth_m must be >= 0 and finite",
        ),
        (
            (np.zeros((2, 2), bool), 1.0, 1.0, 0, 0),
            {},
            TypeError,
            r"depth_m must be a numeric array",
        ),
        (
            (np.ones((2, 2)), 0.0, 1.0, 0, 0),
            {},
            ValueError,
            r"fx must be a finite number > 0, got 0.0",
        ),
        ((np.ones((2, 2)), 1.0, "1", 0, 0), {}, TypeError, r"fy must be a real number, got str"),
        ((np.ones((2, 2)), 1.0, 1.0, np.nan, 0), {}, TypeError, r"cx must be a finite real number"),
        (
            (np.ones((2, 2)), 1.0, 1.0, 0, 0),
            {"min_depth": 2.0, "max_depth": 1.0},
            ValueError,
            r"min_depth must be <= max_depth",
        ),
    ],
)
def test_depth_to_points_bad_input(args, kwargs, exc, match):
    with pytest.raises(exc, match=match):
        pc.depth_to_points(*args, **kwargs)


# ------------------------------------------------------------------------------ background


@pytest.fixture(scope="module")
def scene_points():
    return pc.depth_to_points(tabletop_depth(noise=0.001), FX, FY, CX, CY)


def test_remove_background_keeps_the_ball(scene_points):
    pts = scene_points
    on_ball = np.abs(np.linalg.norm(pts - BALL_C, axis=1) - BALL_R) < 0.01
    mask, planes = pc.remove_background(pts, distance_threshold=0.005)
    assert planes.shape == (1, 4)
    np.testing.assert_allclose(np.abs(planes[0]), [0, 0, 1, TABLE_Z], atol=5e-3)
    assert planes[0, 3] > 0  # the camera (origin) is on the positive side
    high = on_ball & (pts[:, 2] < TABLE_Z - 0.02)  # ball points clear of the table
    assert mask[high].all()
    assert mask[~on_ball].mean() < 0.01
    mask2, planes2 = pc.remove_background(pts, distance_threshold=0.005)
    np.testing.assert_array_equal(mask, mask2)
    np.testing.assert_array_equal(planes, planes2)


def test_remove_background_below_table_and_range(scene_points):
    below = np.array([[0.0, 0.0, TABLE_Z + 0.3], [0.1, 0.1, TABLE_Z + 0.5]])
    pts = np.vstack([scene_points, below])
    mask, _ = pc.remove_background(pts, distance_threshold=0.005)
    assert not mask[-2:].any()
    mask, planes = pc.remove_background(pts, n_planes=0, max_range=1.0)
    assert planes.shape == (0, 4)
    np.testing.assert_array_equal(mask, np.linalg.norm(pts, axis=1) <= 1.0)


def test_remove_background_no_plane_in_a_ball():
    rng = np.random.default_rng(0)
    d = rng.normal(size=(2000, 3))
    ball = d / np.linalg.norm(d, axis=1, keepdims=True) * 0.1 + [0, 0, 1]
    mask, planes = pc.remove_background(ball, min_plane_fraction=0.2)
    assert planes.shape == (0, 4) and mask.all()


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        ({"distance_threshold": 0}, ValueError, r"distance_threshold must be a finite number > 0"),
        ({"n_planes": -1}, ValueError, r"n_planes must be >= 0, got -1"),
        ({"n_planes": 1.5}, TypeError, r"n_planes must be an integer, got float"),
        ({"min_plane_fraction": 0}, ValueError, r"min_plane_fraction must be in \(0, 1\]"),
        ({"camera_location": (0, 0)}, ValueError, r"camera_location must be 3 finite numbers"),
        ({"seed": -3}, ValueError, r"seed must be >= 0"),
    ],
)
def test_remove_background_bad_input(scene_points, kwargs, exc, match):
    with pytest.raises(exc, match=match):
        pc.remove_background(scene_points, **kwargs)


def test_points_validation():
    with pytest.raises(ValueError, match=r"points must have shape \(N, 3\), got \(4,\)"):
        pc.voxel_down_sample(np.zeros(4), 0.1)
    with pytest.raises(ValueError, match=r"points must be finite, got 1 rows with NaN/inf"):
        pc.voxel_down_sample([[0, 0, np.nan], [0, 0, 0]], 0.1)
    with pytest.raises(ValueError, match=r"normals must have shape \(2, 3\) like points"):
        pc.voxel_down_sample(np.zeros((2, 3)), 0.1, normals=np.zeros((3, 3)))


# ------------------------------------------------------------------------------ thinning, normals


def sphere(n=3000, r=0.2, seed=0, centre=(0.0, 0.0, 1.0)):
    d = np.random.default_rng(seed).normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return d * r + np.asarray(centre), d


def test_voxel_down_sample_one_point_per_voxel():
    pts, d = sphere()
    size = 0.03
    out, nrm = pc.voxel_down_sample(pts, size, normals=d)
    assert 0 < len(out) < len(pts)
    # Open3D's voxel grid starts half a voxel below the minimum corner of the cloud
    origin = pts.min(0) - size / 2
    cells = np.floor((out - origin) / size).astype(int)
    assert len(np.unique(cells, axis=0)) == len(out)
    occupied = np.unique(np.floor((pts - origin) / size).astype(int), axis=0)
    assert len(out) == len(occupied)
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0)
    assert pc.voxel_down_sample(pts, size).shape == out.shape
    with pytest.raises(ValueError, match=r"voxel_size must be a finite number > 0"):
        pc.voxel_down_sample(pts, -1.0)


def test_normals_follow_the_sphere_and_face_the_camera():
    pts, d = sphere()
    n = pc.estimate_normals(pts, radius=0.05, max_nn=40)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0)
    assert np.median(np.abs(np.einsum("ij,ij->i", n, d))) > 0.99
    assert (np.einsum("ij,ij->i", n, -pts) >= 0).all()  # camera at the origin
    n2 = pc.estimate_normals(pts, radius=0.05, max_nn=40, camera_location=(0, 0, 5))
    assert (np.einsum("ij,ij->i", n2, np.array([0, 0, 5]) - pts) >= 0).all()
    with pytest.raises(ValueError, match=r"max_nn must be >= 3, got 2"):
        pc.estimate_normals(pts, 0.05, max_nn=2)


# ------------------------------------------------------------------------------ keypoints


def test_uniform_keypoints_closest_to_voxel_centre():
    pts, _ = sphere(n=800)
    size = 0.05
    idx = pc.uniform_keypoints(pts, size)
    assert (np.diff(idx) > 0).all()
    cell = np.floor(pts / size).astype(int)
    cells, inv = np.unique(cell, axis=0, return_inverse=True)
    inv = inv.ravel()
    assert len(idx) == len(cells)
    # brute force: for every voxel, the point nearest to its centre
    d2 = ((pts - (cell + 0.5) * size) ** 2).sum(1)
    expect = sorted(np.flatnonzero(inv == v)[np.argmin(d2[inv == v])] for v in range(len(cells)))
    np.testing.assert_array_equal(idx, expect)


def test_iss_keypoints_are_indices_of_open3d_keypoints():
    # a box: ISS keypoints gather at the corners and edges, not on the flat faces
    rng = np.random.default_rng(2)
    pts = rng.uniform(-0.1, 0.1, size=(6000, 3))
    axis = rng.integers(0, 3, len(pts))
    pts[np.arange(len(pts)), axis] = np.where(rng.random(len(pts)) < 0.5, -0.1, 0.1)
    idx = pc.iss_keypoints(pts, salient_radius=0.03, non_max_radius=0.03)
    assert len(idx) > 0 and (np.diff(idx) > 0).all() and idx.max() < len(pts)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    ref = np.asarray(o3d.geometry.keypoint.compute_iss_keypoints(pcd, 0.03, 0.03).points)
    np.testing.assert_array_equal(
        np.sort(pts[idx], axis=0), np.sort(np.unique(ref, axis=0), axis=0)
    )
    with pytest.raises(ValueError, match=r"gamma_21 must be in \(0, 1\]"):
        pc.iss_keypoints(pts, 0.03, 0.03, gamma_21=1.5)


# ------------------------------------------------------------------------------ FPFH


def test_fpfh_matches_legacy_open3d_and_indices():
    pts, d = sphere()
    pts = pts * (1 + 0.3 * d[:, :1] ** 2)  # not a perfect sphere, so features differ
    n = pc.estimate_normals(pts, 0.05)
    feat = pc.fpfh(pts, n, radius=0.1, max_nn=60)
    assert feat.shape == (len(pts), 33)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    pcd.normals = o3d.utility.Vector3dVector(n)
    legacy = o3d.pipelines.registration.compute_fpfh_feature(
        pcd, o3d.geometry.KDTreeSearchParamHybrid(radius=0.1, max_nn=60)
    )
    np.testing.assert_allclose(feat, np.asarray(legacy.data).T, atol=1e-6)
    sums = feat.reshape(-1, 3, 11).sum(2)
    np.testing.assert_allclose(sums, sums[0, 0])
    pick = [17, 3, 900, 3]
    np.testing.assert_allclose(pc.fpfh(pts, n, 0.1, 60, indices=pick), feat[pick])
    assert pc.fpfh(pts, n, 0.1, indices=[]).shape == (0, 33)
    with pytest.raises(ValueError, match=r"indices must lie in \[0, 3000\)"):
        pc.fpfh(pts, n, 0.1, indices=[3000])
    with pytest.raises(ValueError, match=r"indices must be a 1-D integer array"):
        pc.fpfh(pts, n, 0.1, indices=[[1, 2]])


def test_fpfh_rotation_invariant():
    pts, d = sphere()
    pts = pts * (1 + 0.3 * d[:, :1] ** 2)
    n = pc.estimate_normals(pts, 0.05)
    q, _ = np.linalg.qr(np.random.default_rng(5).normal(size=(3, 3)))
    a = pc.fpfh(pts, n, 0.1)
    b = pc.fpfh(pts @ q.T, n @ q.T, 0.1)
    np.testing.assert_allclose(a, b, atol=1e-6)


# ------------------------------------------------------------------------------ end to end


def test_pipeline_depth_to_shot():
    depth = tabletop_depth(noise=0.0005)
    pts = pc.depth_to_points(depth, FX, FY, CX, CY, max_depth=3.0)
    mask, _ = pc.remove_background(pts, distance_threshold=0.005)
    obj = pts[mask]
    obj = pc.voxel_down_sample(obj, 0.005)
    normals = pc.estimate_normals(obj, radius=0.03)
    kp = pc.uniform_keypoints(obj, 0.05)
    desc, _ = shot352(obj, normals, kp, radius=0.06)
    assert len(kp) > 3
    valid = np.isfinite(desc).all(1)
    assert valid.sum() >= 3
    np.testing.assert_allclose(np.linalg.norm(desc[valid], axis=1), 1.0)
