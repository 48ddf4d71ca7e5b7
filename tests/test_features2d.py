"""Tests of nao_fusion.vision.features2d: detection, two-NN matching, ratio test, errors."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from skimage import data

from nao_fusion.vision import features2d as f2d


@pytest.fixture(scope="module")
def photo() -> np.ndarray:
    """A real RGB photograph bundled with scikit-image (offline)."""
    return np.ascontiguousarray(data.astronaut()[::2, ::2])  # 256 × 256


def _rotate(image: np.ndarray, angle: float) -> tuple[np.ndarray, np.ndarray]:
    h, w = image.shape[:2]
    m = cv2.getRotationMatrix2D((w / 2, h / 2), angle, 1.0)
    return cv2.warpAffine(image, m, (w, h), borderMode=cv2.BORDER_REFLECT), m


def test_surf_is_not_in_our_wheels_and_says_so(photo):
    assert f2d.available_methods()[:2] == ("sift", "orb")
    if not f2d.surf_available():
        assert "surf" not in f2d.available_methods()
        with pytest.raises(ValueError, match="OPENCV_ENABLE_NONFREE"):
            f2d.detect(photo, "surf")


@pytest.mark.parametrize("method, dim, dtype", [("sift", 128, np.float32), ("orb", 32, np.uint8)])
def test_detect_finds_keypoints_on_texture(photo, method, dim, dtype):
    feats = f2d.detect(photo, method)
    assert len(feats) > 100
    assert feats.descriptors.shape == (len(feats), dim)
    assert feats.descriptors.dtype == dtype
    assert feats.points.shape == (len(feats), 2)
    assert np.all((feats.points >= 0) & (feats.points < 256))
    assert len(feats.cv_keypoints()) == len(feats)
    again = f2d.detect(photo, method)  # deterministic
    np.testing.assert_array_equal(again.descriptors, feats.descriptors)


def test_flat_image_gives_empty_features_of_the_right_shape():
    flat = np.full((64, 64, 3), 128, np.uint8)
    feats = f2d.detect(flat)
    assert len(feats) == 0 and feats.descriptors.shape == (0, 128)


def test_mask_restricts_detection(photo):
    mask = np.zeros(photo.shape[:2], bool)
    mask[:, :128] = True
    feats = f2d.detect(photo, mask=mask)
    assert len(feats) > 20
    assert feats.points[:, 0].max() < 128 + 2


def test_max_features(photo):
    assert len(f2d.detect(photo, "sift", max_features=50)) <= 52  # OpenCV keeps ties


def test_knn2_equals_bfmatcher(photo):
    a = f2d.detect(photo)
    b = f2d.detect(_rotate(photo, 30)[0])
    dist, idx = f2d.knn2(a.descriptors, b.descriptors)
    ref = cv2.BFMatcher(cv2.NORM_L2).knnMatch(a.descriptors, b.descriptors, k=2)
    ref_idx = np.array([[m.trainIdx for m in pair] for pair in ref])
    ref_dist = np.array([[m.distance for m in pair] for pair in ref])
    np.testing.assert_allclose(dist, ref_dist, rtol=1e-5)
    assert (idx == ref_idx).mean() > 0.999  # ties may swap
    orb_a, orb_b = f2d.detect(photo, "orb"), f2d.detect(_rotate(photo, 30)[0], "orb")
    dist, idx = f2d.knn2(orb_a.descriptors, orb_b.descriptors, "hamming")
    ref = cv2.BFMatcher(cv2.NORM_HAMMING).knnMatch(orb_a.descriptors, orb_b.descriptors, k=2)
    np.testing.assert_array_equal(dist, [[m.distance for m in pair] for pair in ref])


def test_knn2_with_a_single_training_row():
    q = np.eye(3, dtype=np.float32)
    dist, idx = f2d.knn2(q, q[:1])
    assert np.isinf(dist[:, 1]).all() and (idx[:, 1] == -1).all()
    np.testing.assert_allclose(dist[:, 0], [0, np.sqrt(2), np.sqrt(2)])


def test_sift_matches_survive_rotation_geometrically(photo):
    """Matches that pass the ratio test land where the rotation maps the points."""
    rotated, m = _rotate(photo, 25)
    a, b = f2d.detect(photo), f2d.detect(rotated)
    dist, idx = f2d.knn2(a.descriptors, b.descriptors)
    good = dist[:, 0] < 0.7 * dist[:, 1]
    assert good.sum() > 50
    mapped = a.points[good] @ m[:, :2].T + m[:, 2]
    err = np.linalg.norm(mapped - b.points[idx[good, 0]], axis=1)
    assert np.median(err) < 1.5 and (err < 3).mean() > 0.9


def test_match_to_classes_against_brute_force():
    rng = np.random.default_rng(3)
    train = rng.normal(size=(60, 8)).astype(np.float32)
    labels = rng.integers(0, 4, 60)
    query = rng.normal(size=(25, 8)).astype(np.float32)
    res = f2d.match_to_classes(query, train, labels, 4, ratio=0.9)
    d = np.linalg.norm(query[:, None] - train[None], axis=2)
    order = np.argsort(d, axis=1)
    np.testing.assert_array_equal(res.classes, labels[order[:, :2]])
    np.testing.assert_allclose(res.distances, np.take_along_axis(d, order[:, :2], 1), rtol=1e-5)
    other = np.where(labels[None, :] == res.classes[:, :1], np.inf, d).min(axis=1)
    np.testing.assert_allclose(res.other_distance, other, rtol=1e-5)
    np.testing.assert_array_equal(res.usable, res.distances[:, 0] < 0.9 * other)
    votes = f2d.best_two_classes(query, train, labels, 4, ratio=0.9)
    assert (votes[~res.usable] == -1).all()
    np.testing.assert_array_equal(votes[res.usable], res.classes[res.usable])


def test_ratio_test_is_class_aware():
    """Two views of the same point (same class) do not make the match ambiguous (Lowe §7.1);
    equidistant points of two classes do."""
    train = np.array([[0, 0], [0.01, 0], [5, 5], [1, 0], [-1, 0]], np.float32)
    labels = np.array([0, 0, 1, 2, 3])
    query = np.array([[0.0, 0.0], [0.0, 0.3]], np.float32)
    res = f2d.match_to_classes(query, train, labels, 4, ratio=0.8)
    assert res.usable[0] and tuple(res.classes[0]) == (0, 0)
    train2 = np.array([[1, 0], [-1, 0], [9, 9]], np.float32)
    res2 = f2d.match_to_classes(np.zeros((1, 2), np.float32), train2, [0, 1, 2], 3, ratio=0.8)
    assert not res2.usable[0] and (res2.votes == -1).all()
    res3 = f2d.match_to_classes(np.zeros((1, 2), np.float32), train2, [0, 1, 2], 3, ratio=None)
    assert res3.usable[0] and sorted(res3.classes[0]) == [0, 1]


def test_errors(photo):
    with pytest.raises(TypeError, match="image: expected dtype uint8"):
        f2d.detect(photo.astype(float))
    with pytest.raises(ValueError, match=r"image: expected shape \(H, W\)"):
        f2d.detect(np.zeros((10, 10, 4), np.uint8))
    with pytest.raises(TypeError, match="image: expected a numpy array"):
        f2d.detect([[0]])
    for small in (np.zeros((0, 0, 3), np.uint8), np.zeros((8, 640), np.uint8)):
        with pytest.raises(ValueError, match="image: expected at least 16×16 pixels"):
            f2d.detect(small)
    with pytest.raises(ValueError, match="method: expected one of"):
        f2d.detect(photo, "akaze")
    with pytest.raises(ValueError, match="mask: expected shape"):
        f2d.detect(photo, mask=np.ones((3, 3), bool))
    with pytest.raises(ValueError, match="max_features"):
        f2d.detect(photo, max_features=0)
    q = np.zeros((3, 4), np.float32)
    with pytest.raises(ValueError, match="train: expected descriptors of dimension 4"):
        f2d.knn2(q, np.zeros((3, 5), np.float32))
    with pytest.raises(TypeError, match="Hamming matching needs uint8"):
        f2d.knn2(q, q, "hamming")
    with pytest.raises(ValueError, match="norm: expected"):
        f2d.knn2(q, q, "l1")
    bad = q.copy()
    bad[0, 0] = np.nan
    with pytest.raises(ValueError, match="query: contains NaN"):
        f2d.match_to_classes(bad, q, [0, 1, 2], 3)
    with pytest.raises(ValueError, match=r"train_labels: expected shape \(3,\)"):
        f2d.match_to_classes(q, q, [0, 1], 3)
    with pytest.raises(ValueError, match="train_labels: expected integers in"):
        f2d.match_to_classes(q, q, [0, 1, 5], 3)
    with pytest.raises(ValueError, match="ratio: expected"):
        f2d.match_to_classes(q, q, [0, 1, 2], 3, ratio=1.5)
    with pytest.raises(ValueError, match="train: expected at least 2"):
        f2d.match_to_classes(q, q[:1], [0], 3)
