"""SHOT352 (nao_fusion.vision.shot): properties, a scalar transliteration of PCL, and PCL itself.

The PCL comparison needs the reference binary (``tools/pcl_shot_reference/build.sh``, or the
environment variable NAO_FUSION_PCL_SHOT); without it that test is skipped, everything else runs.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from nao_fusion.vision.shot import (
    PCL_SHOT_ENV,
    SHOT_LENGTH,
    find_pcl_reference,
    pcl_shot352,
    shot352,
)

RADIUS = 0.25


def height_field(n: int = 3000, seed: int = 0):
    """Random samples of z = 0.3 sin(2x) cos(3y) + 0.2 xy on [-1, 1]², analytic unit normals."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-1, 1, size=(n, 2))
    x, y = xy.T
    z = 0.3 * np.sin(2 * x) * np.cos(3 * y) + 0.2 * x * y
    fx = 0.6 * np.cos(2 * x) * np.cos(3 * y) + 0.2 * y
    fy = -0.9 * np.sin(2 * x) * np.sin(3 * y) + 0.2 * x
    normals = np.stack([-fx, -fy, np.ones_like(x)], axis=1)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return np.stack([x, y, z], axis=1), normals


@pytest.fixture(scope="module")
def cloud():
    points, normals = height_field()
    # keypoints away from the border of the patch, so that neighbourhoods are full
    inner = np.flatnonzero(np.abs(points[:, :2]).max(1) < 1 - RADIUS)
    keypoints = np.random.default_rng(1).choice(inner, 80, replace=False)
    return points, normals, keypoints


@pytest.fixture(scope="module")
def result(cloud):
    points, normals, keypoints = cloud
    return shot352(points, normals, keypoints, RADIUS)


def random_rotation(seed: int) -> np.ndarray:
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    q *= np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    return q


def cosine(a, b):
    return np.einsum("ij,ij->i", a, b) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1)


# ----------------------------------------------------------------------------- properties


def test_shapes_and_unit_norm(result, cloud):
    desc, lrfs = result
    assert desc.shape == (len(cloud[2]), SHOT_LENGTH) == (80, 352)
    assert lrfs.shape == (80, 3, 3)
    assert np.isfinite(desc).all()
    np.testing.assert_allclose(np.linalg.norm(desc, axis=1), 1.0, rtol=1e-12)
    assert (desc >= 0).all()


def test_lrf_orthonormal_right_handed(result):
    _, lrfs = result
    eye = np.einsum("kij,klj->kil", lrfs, lrfs)
    np.testing.assert_allclose(eye, np.broadcast_to(np.eye(3), eye.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(lrfs), 1.0, atol=1e-12)


def test_lrf_z_axis_follows_the_surface_normal(result, cloud):
    # on a smooth, gently curved patch the smallest-variance axis is the normal (up to sign)
    _, normals, keypoints = cloud
    _, lrfs = result
    assert np.median(np.abs(np.einsum("ij,ij->i", lrfs[:, 2], normals[keypoints]))) > 0.98


def test_rotation_and_translation_invariance(result, cloud):
    points, normals, keypoints = cloud
    rot = random_rotation(3)
    shift = np.array([0.3, -2.0, 5.0])
    desc2, lrfs2 = shot352(points @ rot.T + shift, normals @ rot.T, keypoints, RADIUS)
    desc, lrfs = result
    cos = cosine(desc, desc2)
    assert cos.mean() > 0.99999 and np.median(cos) > 1 - 1e-9
    # the frames turn with the cloud: rows of the new frame = rot @ rows of the old one
    close = np.abs(lrfs2 - lrfs @ rot.T).max(axis=(1, 2)) < 1e-6
    assert close.mean() > 0.95


def test_indices_and_coordinates_are_equivalent(result, cloud):
    points, normals, keypoints = cloud
    desc, lrfs = shot352(points, normals, points[keypoints], RADIUS)
    np.testing.assert_array_equal(desc, result[0])
    np.testing.assert_array_equal(lrfs, result[1])


def test_lists_are_accepted_and_empty_keypoints(cloud):
    points, normals, keypoints = cloud
    desc, lrfs = shot352(points.tolist(), normals.tolist(), keypoints[:3].tolist(), RADIUS)
    assert desc.shape == (3, 352)
    desc, lrfs = shot352(points, normals, [], RADIUS)
    assert desc.shape == (0, 352) and lrfs.shape == (0, 3, 3)


def test_nan_for_isolated_and_sparse_keypoints(cloud):
    points, normals, _ = cloud
    far = np.array([[10.0, 10.0, 10.0]])
    # four points around a lonely spot: < 5 neighbours -> invalid frame (PCL's minimum is 5)
    lonely = np.array([5.0, 0.0, 0.0]) + 0.05 * np.eye(4, 3)
    pts = np.vstack([points, lonely])
    nrm = np.vstack([normals, np.tile([0.0, 0.0, 1.0], (4, 1))])
    kp = np.vstack([far, [[5.0, 0.0, 0.0]], points[:1]])
    desc, lrfs = shot352(pts, nrm, kp, RADIUS)
    assert np.isnan(desc[:2]).all() and np.isnan(lrfs[:2]).all()
    assert np.isfinite(desc[2]).all() and np.isfinite(lrfs[2]).all()


def test_larger_lrf_radius_keeps_the_frame_but_not_the_descriptor():
    # 3 points within the support radius, many more within the LRF radius: PCL keeps the frame
    # and aborts the description (fewer than 5 neighbours)
    rng = np.random.default_rng(4)
    ring = rng.uniform(-1, 1, size=(200, 2))
    ring = ring[np.linalg.norm(ring, axis=1) > 0.5]
    core = np.array([[0.0, 0.0], [0.1, 0.0], [0.0, 0.1]])
    xy = np.vstack([core, ring])
    pts = np.column_stack([xy, 0.05 * xy[:, 0] ** 2])
    nrm = np.tile([0.0, 0.0, 1.0], (len(pts), 1))
    desc, lrfs = shot352(pts, nrm, [0], radius=0.3, lrf_radius=1.0)
    assert np.isnan(desc).all() and np.isfinite(lrfs).all()
    desc, lrfs = shot352(pts, nrm, [0], radius=0.3)
    assert np.isnan(desc).all() and np.isnan(lrfs).all()


def test_nan_normals_are_skipped(cloud):
    points, normals, keypoints = cloud
    nrm = normals.copy()
    nrm[::7] = np.nan
    desc, lrfs = shot352(points, nrm, keypoints, RADIUS)
    assert np.isfinite(desc).all()
    np.testing.assert_allclose(np.linalg.norm(desc, axis=1), 1.0)
    # the frame does not use normals
    np.testing.assert_array_equal(lrfs, shot352(points, normals, keypoints, RADIUS)[1])


def test_deterministic(result, cloud):
    desc, _ = shot352(*cloud, RADIUS)
    np.testing.assert_array_equal(desc, result[0])


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        (
            {"points": np.zeros((10, 2))},
            ValueError,
            r"points must have shape \(N, 3\), got \(10, 2\)",
        ),
        ({"points": np.zeros((0, 3))}, ValueError, r"points must hold at least one point"),
        ({"points": "abc"}, TypeError, r"points must be a numeric array"),
        (
            {"normals": np.zeros((9, 3))},
            ValueError,
            r"normals must have shape \(10, 3\) like points",
        ),
        ({"normals": np.full((10, 3), np.inf)}, ValueError, r"normals must be finite or NaN"),
        ({"radius": 0.0}, ValueError, r"radius must be a finite number > 0, got 0.0"),
        ({"radius": "1"}, TypeError, r"radius must be a real number, got str"),
        ({"radius": True}, TypeError, r"radius must be a real number, got bool"),
        ({"lrf_radius": -1.0}, ValueError, r"lrf_radius must be a finite number > 0"),
        (
            {"keypoints": [0, 10]},
            ValueError,
            r"keypoints indices must lie in \[0, 10\), got min 0 and max 10",
        ),
        ({"keypoints": [-1]}, ValueError, r"keypoints indices must lie in \[0, 10\)"),
        ({"keypoints": np.array([True, False])}, TypeError, r"keypoints must be integer indices"),
        (
            {"keypoints": np.zeros((2, 2))},
            ValueError,
            r"keypoints must be integer indices of shape \(K,\) or coordinates of shape \(K, 3\), got shape \(2, 2\)",
        ),
        ({"keypoints": np.array([0.0, 1.0])}, ValueError, r"got shape \(2,\) and dtype float64"),
        (
            {"keypoints": np.array([[np.nan, 0, 0]])},
            ValueError,
            r"keypoints coordinates must be finite",
        ),
    ],
)
def test_bad_input(kwargs, exc, match):
    args = {
        "points": np.random.default_rng(0).random((10, 3)),
        "normals": np.tile([0.0, 0.0, 1.0], (10, 1)),
        "keypoints": [0],
        "radius": 0.5,
        "lrf_radius": None,
    }
    args.update(kwargs)
    with pytest.raises(exc, match=match):
        shot352(**args)


def test_points_with_nan_rejected():
    pts = np.random.default_rng(0).random((10, 3))
    pts[3, 1] = np.nan
    with pytest.raises(ValueError, match=r"points must be finite, got 1 rows with NaN/inf"):
        shot352(pts, np.ones((10, 3)), [0], 0.5)


# ---------------------------------------------- scalar transliteration of PCL 1.13 (oracle)


def _pcl_scalar(points, normals, centre, radius):
    """One keypoint, neighbour by neighbour, as in PCL's shot_lrf.hpp and shot.hpp."""
    # FLANN's test: float32 squared distance strictly below float32(radius²); sorted by it
    d32 = (points - centre).astype(np.float32)
    d2 = d32[:, 0] * d32[:, 0] + d32[:, 1] * d32[:, 1] + d32[:, 2] * d32[:, 2]
    d = np.sqrt(d2.astype(np.float64))
    order = np.lexsort((np.arange(len(points)), d2))
    order = order[d2[order] < np.float32(radius * radius)]
    # --- frame
    vij, cov, wsum = [], np.zeros((3, 3)), 0.0
    for i in order:
        if np.all(points[i] == centre):
            continue
        v = points[i] - centre
        w = radius - d[i]
        cov += w * np.outer(v, v)
        wsum += w
        vij.append(v)
    if len(vij) < 5:
        return None, None
    vij = np.array(vij)
    _, vecs = np.linalg.eigh(cov / wsum)
    axes = []
    for axis in (vecs[:, 2], vecs[:, 0]):
        plus = 2 * sum(v @ axis >= 0 for v in vij) - len(vij)
        if plus == 0:
            mid = len(vij) // 2
            plus = sum(vij[mid - i] @ axis > 0 for i in range(-2, 3))
            axis = -axis if plus < 3 else axis
        elif plus < 0:
            axis = -axis
        axes.append(axis)
    xa, za = axes
    frame = np.array([xa, np.cross(za, xa), za])
    # --- histogram
    shot = np.zeros(352)
    r12, r14, r34 = radius / 2, radius / 4, 3 * radius / 4
    for i in order:
        dist = d[i]
        if dist == 0:
            continue
        cos_d = min(1.0, max(-1.0, normals[i] @ za))
        bd = (1 + cos_d) * 10 / 2
        x, y, z = frame @ (points[i] - centre)
        bit4 = 1 if (y > 0 or (y == 0 and x < 0)) else 0
        bit3 = (1 - bit4) if (x > 0 or (x == 0 and y > 0)) else bit4
        di = ((bit4 << 3) + (bit3 << 2)) << 1
        if x * y > 0 or x == 0:
            di += 0 if abs(x) >= abs(y) else 4
        else:
            di += 4 if abs(x) > abs(y) else 0
        di += 1 if z > 0 else 0
        di += 2 if dist > r12 else 0
        step = math.floor(bd + 0.5)
        vol = di * 11
        bd -= step
        w = 1 - abs(bd)
        if bd > 0:
            shot[vol + (step + 1) % 10] += bd
        else:
            shot[vol + (step - 1 + 10) % 10] -= bd
        if dist > r12:
            rd = (dist - r34) / r12
            if dist > r34:
                w += 1 - rd
            else:
                w += 1 + rd
                shot[(di - 2) * 11 + step] -= rd
        else:
            rd = (dist - r14) / r12
            if dist < r14:
                w += 1 + rd
            else:
                w += 1 - rd
                shot[(di + 2) * 11 + step] += rd
        inc = math.acos(min(1.0, max(-1.0, z / dist)))
        if inc > math.pi / 2 or (inc == math.pi / 2 and z <= 0):
            idist = (inc - 3 * math.pi / 4) / (math.pi / 2)
            if inc > 3 * math.pi / 4:
                w += 1 - idist
            else:
                w += 1 + idist
                shot[(di + 1) * 11 + step] -= idist
        else:
            idist = (inc - math.pi / 4) / (math.pi / 2)
            if inc < math.pi / 4:
                w += 1 + idist
            else:
                w += 1 - idist
                shot[(di - 1) * 11 + step] += idist
        if x != 0 or y != 0:
            azd = (math.atan2(y, x) - (-7 * math.pi / 8 + math.pi / 4 * (di >> 2))) / (math.pi / 4)
            azd = max(-0.5, min(azd, 0.5))
            if azd > 0:
                w += 1 - azd
                shot[((di + 4) % 32) * 11 + step] += azd
            else:
                w += 1 + azd
                shot[((di - 4 + 32) % 32) * 11 + step] -= azd
        shot[vol + step] += w
    return shot / np.linalg.norm(shot), frame


def test_matches_scalar_transliteration_of_pcl(result, cloud):
    points, normals, keypoints = cloud
    desc, lrfs = result
    for j in range(0, 80, 8):
        ref, frame = _pcl_scalar(points, normals, points[keypoints[j]], RADIUS)
        # the oracle is float64 throughout; shot352 rounds differences and local coordinates
        # to float32 like PCL, hence the 1e-6 tolerance
        np.testing.assert_allclose(lrfs[j], frame, atol=1e-6)
        np.testing.assert_allclose(desc[j], ref, atol=1e-6)


# --------------------------------------------------------------------------- PCL itself


@pytest.fixture(scope="module")
def pcl_binary():
    path = find_pcl_reference()
    if path is None:
        pytest.skip(
            "PCL reference binary absent: run tools/pcl_shot_reference/build.sh as root "
            "(Debian 12, ~250 MB) or set NAO_FUSION_PCL_SHOT=/path/to/shot_reference"
        )
    return path


def bunny_with_clutter(n: int = 2500):
    """Poisson-disk samples of pybullet_data's bunny, outliers, duplicates and NaN normals."""
    import open3d as o3d
    import pybullet_data

    mesh = o3d.io.read_triangle_mesh(os.path.join(pybullet_data.getDataPath(), "bunny.obj"))
    mesh.compute_vertex_normals()
    o3d.utility.random.seed(0)
    pcd = mesh.sample_points_poisson_disk(n)
    pts, nrm = np.asarray(pcd.points), np.asarray(pcd.normals)
    nrm = nrm / np.linalg.norm(nrm, axis=1, keepdims=True)  # interpolated: not unit (≥ 0.46)
    rng = np.random.default_rng(1)
    lo, hi = pts.min(0), pts.max(0)
    outliers = rng.uniform(lo - 0.5, hi + 0.5, size=(50, 3))
    on = rng.normal(size=(50, 3))
    on /= np.linalg.norm(on, axis=1, keepdims=True)
    pts = np.vstack([pts, outliers, pts[:20]])
    nrm = np.vstack([nrm, on, nrm[:20]])
    nrm[rng.choice(n, 80, replace=False)] = np.nan
    radius = 10 * math.sqrt(mesh.get_surface_area() / n)
    kp = np.vstack(
        [pts[rng.choice(len(pts), 200, replace=False)], outliers, rng.uniform(lo, hi, (30, 3))]
    )
    # float32-representable, so that PCL (float) and we (float64) start from the same numbers
    f32 = lambda a: a.astype(np.float32).astype(np.float64)  # noqa: E731
    return f32(pts), f32(nrm), f32(kp), radius


@pytest.mark.parametrize("lrf_factor", [None, 0.6, 2.0])
def test_matches_pcl(pcl_binary, lrf_factor):
    pts, nrm, kp, radius = bunny_with_clutter()
    lrf = None if lrf_factor is None else lrf_factor * radius
    desc, lrfs = shot352(pts, nrm, kp, radius, lrf)
    ref, ref_lrfs, _ = pcl_shot352(pts, nrm, kp, radius, lrf, binary=pcl_binary)
    # NaN exactly where PCL aborts the description / reports an invalid frame
    np.testing.assert_array_equal(np.isnan(desc), np.isnan(ref))
    np.testing.assert_array_equal(np.isnan(lrfs), np.isnan(ref_lrfs))
    ok = np.isfinite(ref).all(1)
    assert ok.sum() > 150 and (~ok).sum() > 10  # both kinds are exercised
    assert cosine(desc[ok], ref[ok]).mean() >= 0.999
    okf = np.isfinite(ref_lrfs).all((1, 2))
    np.testing.assert_allclose(lrfs[okf], ref_lrfs[okf], atol=1e-4)


def test_pcl_reference_lookup(monkeypatch, tmp_path):
    fake = tmp_path / "shot_reference"
    fake.write_text("#!/bin/sh\nexit 3\n")
    fake.chmod(0o755)
    monkeypatch.setenv(PCL_SHOT_ENV, str(fake))
    assert find_pcl_reference() == fake
    pts = np.random.default_rng(0).random((10, 3))
    with pytest.raises(RuntimeError, match=r"failed \(3\)"):
        pcl_shot352(pts, np.tile([0.0, 0.0, 1.0], (10, 1)), [0], 0.5)
    with pytest.raises(FileNotFoundError, match=r"PCL shot_reference binary not found"):
        pcl_shot352(pts, np.tile([0.0, 0.0, 1.0], (10, 1)), [0], 0.5, binary=tmp_path / "missing")
    with pytest.raises(ValueError, match=r"threads must be an integer >= 0, got -1"):
        pcl_shot352(pts, np.tile([0.0, 0.0, 1.0], (10, 1)), [0], 0.5, threads=-1)


def test_matches_pcl_on_a_depth_image(pcl_binary):
    # the real use: a single view from a depth camera (pixel-grid structure, borders, holes)
    from nao_fusion.vision import pointcloud as pc

    # 120 x 160 view of a table at 1.2 m and a ball of radius 0.12 m resting on it
    v, u = np.mgrid[0:120, 0:160].astype(np.float64)
    rays = np.stack([(u - 79.5) / 150.0, (v - 59.5) / 150.0, np.ones_like(u)], axis=-1)
    centre, r = np.array([0.0, 0.0, 1.08]), 0.12
    b = -2 * rays @ centre
    a = (rays**2).sum(-1)
    disc = b**2 - 4 * a * (centre @ centre - r**2)
    depth = np.full(u.shape, 1.2)
    hit = disc >= 0
    depth[hit] = np.minimum(1.2, (-b[hit] - np.sqrt(disc[hit])) / (2 * a[hit]))
    rng = np.random.default_rng(0)
    depth += rng.normal(0, 0.0005, depth.shape)
    depth[rng.random(depth.shape) < 0.03] = 0.0
    pts = pc.depth_to_points(depth, 150.0, 150.0, 79.5, 59.5)
    pts = pts.astype(np.float32).astype(np.float64)
    nrm = pc.estimate_normals(pts, 0.03).astype(np.float32).astype(np.float64)
    kp = pc.uniform_keypoints(pts, 0.03)
    desc, lrfs = shot352(pts, nrm, kp, 0.06)
    ref, ref_lrfs, _ = pcl_shot352(pts, nrm, kp, 0.06, binary=pcl_binary)
    np.testing.assert_array_equal(np.isnan(desc), np.isnan(ref))
    np.testing.assert_array_equal(np.isnan(lrfs), np.isnan(ref_lrfs))
    ok = np.isfinite(ref).all(1)
    assert ok.sum() > 50
    assert cosine(desc[ok], ref[ok]).mean() >= 0.999
