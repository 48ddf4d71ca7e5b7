"""2D feature points and their matching against a learning base (thesis chapter 4).

Thesis §4.2.2 and Appendix C: the 2D cameras (NAO, IP camera) describe an object by SURF
feature points; each point of a test image is matched against the learning base and votes
from its **two best correspondences** (§4.2.3). SURF is patented ("non-free"): it lives in
``opencv_contrib``'s ``xfeatures2d`` and is absent from the PyPI OpenCV wheels, ours included
(``cv2.xfeatures2d`` does not exist in ``opencv-python-headless`` 5.1). Our choice
(docs/design.md §4.11): **SIFT** (Lowe 2004, main OpenCV since 4.4) is the default — SURF is an
approximation of it (box filters for the Gaussian derivatives), with the same kind of
scale/rotation-invariant float descriptor; **ORB** (Rublee et al. 2011, binary, Hamming
distance) is the fast option; ``"surf"`` is accepted and used only when
:func:`surf_available` says that the installed OpenCV provides it.

Matching: exact two-nearest-neighbour search (``cv2.batchDistance`` with ``K=2``, the
vectorised core of ``cv2.BFMatcher.knnMatch``), per class of the learning base, so that the
"second-closest neighbour from a different object" of Lowe (2004, §7.1) is available for the
ratio test. The thesis does not say whether a distance test discards poor matches
(docs/thesis.md §4.2.2: not available); ours is a parameter (:func:`match_to_classes`).

Images are RGB ``uint8`` (the convention of :mod:`nao_fusion.sim`) or grey ``uint8``.

References
----------
.. [Lowe2004] D. G. Lowe, "Distinctive image features from scale-invariant keypoints",
   International Journal of Computer Vision 60(2), 91–110, 2004.
.. [Bay2008] H. Bay, A. Ess, T. Tuytelaars, L. Van Gool, "Speeded-up robust features (SURF)",
   Computer Vision and Image Understanding 110(3), 346–359, 2008.
.. [Rublee2011] E. Rublee, V. Rabaud, K. Konolige, G. Bradski, "ORB: an efficient alternative
   to SIFT or SURF", ICCV 2011, 2564–2571.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from nao_fusion.core.scalars import is_whole_number

__all__ = [
    "METHODS",
    "ClassMatches",
    "Features",
    "available_methods",
    "best_two_classes",
    "detect",
    "knn2",
    "match_to_classes",
    "surf_available",
]

#: Every method name :func:`detect` knows; :func:`available_methods` lists the usable ones.
METHODS = ("sift", "orb", "surf")

#: Descriptor norm of each method: float descriptors use L2, ORB's binary ones Hamming.
NORMS = {"sift": "l2", "surf": "l2", "orb": "hamming"}

_CV_NORM = {"l2": cv2.NORM_L2, "hamming": cv2.NORM_HAMMING}


def surf_available() -> bool:
    """True when the installed OpenCV can create a SURF detector (contrib + non-free build).

    The PyPI wheels (``opencv-python[-headless]``, ``opencv-contrib-python``) are built without
    ``OPENCV_ENABLE_NONFREE``; there ``cv2.xfeatures2d.SURF_create`` is missing or raises
    "This algorithm is patented and is excluded in this configuration".
    """
    xf = getattr(cv2, "xfeatures2d", None)
    if xf is None or not hasattr(xf, "SURF_create"):
        return False
    try:
        xf.SURF_create()
    except cv2.error:
        return False
    return True


def available_methods() -> tuple[str, ...]:
    """The methods of :data:`METHODS` usable with this OpenCV (``"surf"`` only if non-free)."""
    return ("sift", "orb", "surf") if surf_available() else ("sift", "orb")


@dataclass(frozen=True)
class Features:
    """Feature points of one image and their descriptors.

    Attributes
    ----------
    points : ndarray (K, 2) float32
        Keypoint positions (x, y) in pixels, OpenCV convention (centre of pixel (0, 0) at 0).
    sizes : ndarray (K,) float32
        Diameter of the keypoint's meaningful neighbourhood (pixels).
    angles : ndarray (K,) float32
        Orientation (degrees, OpenCV's convention; −1 if not applicable).
    responses : ndarray (K,) float32
        Detector response (strength).
    descriptors : ndarray (K, D)
        float32 (SIFT D = 128, SURF D = 64) or uint8 (ORB, D = 32 bytes = 256 bits).
    method : str
        One of :data:`METHODS`.
    """

    points: np.ndarray
    sizes: np.ndarray
    angles: np.ndarray
    responses: np.ndarray
    descriptors: np.ndarray
    method: str

    def __len__(self) -> int:
        return int(self.points.shape[0])

    @property
    def norm(self) -> str:
        """Distance of the descriptors: ``"l2"`` or ``"hamming"``."""
        return NORMS[self.method]

    def cv_keypoints(self) -> list:
        """The keypoints as ``cv2.KeyPoint`` objects (for ``cv2.drawKeypoints``)."""
        return [
            cv2.KeyPoint(float(x), float(y), float(s), float(a), float(r))
            for (x, y), s, a, r in zip(
                self.points, self.sizes, self.angles, self.responses, strict=True
            )
        ]


def _check_image(image) -> np.ndarray:
    if not isinstance(image, np.ndarray):
        raise TypeError(f"image: expected a numpy array, got {type(image).__name__}")
    if image.dtype != np.uint8:
        raise TypeError(f"image: expected dtype uint8 (RGB or grey), got {image.dtype}")
    if not (image.ndim == 2 or (image.ndim == 3 and image.shape[2] == 3)):
        raise ValueError(f"image: expected shape (H, W) or (H, W, 3), got {image.shape}")
    if min(image.shape[:2]) < 16:  # before OpenCV, which asserts on an empty image
        raise ValueError(f"image: expected at least 16×16 pixels, got {image.shape[:2]}")
    if image.ndim == 3:
        return cv2.cvtColor(np.ascontiguousarray(image), cv2.COLOR_RGB2GRAY)
    return np.ascontiguousarray(image)


def _detector(method: str, max_features: int | None):
    if method == "sift":
        # OpenCV's defaults are Lowe's (2004): 3 layers per octave, contrast 0.04, edge 10.
        return cv2.SIFT_create(nfeatures=max_features or 0)
    if method == "orb":
        return cv2.ORB_create(nfeatures=max_features or 500)
    if method == "surf":
        if not surf_available():
            raise ValueError(
                "method: 'surf' needs OpenCV built with contrib and OPENCV_ENABLE_NONFREE; "
                "the installed cv2 has no usable cv2.xfeatures2d.SURF_create — use 'sift'"
            )
        # hessianThreshold 400: middle of the 300–500 the OpenCV docs suggest.
        return cv2.xfeatures2d.SURF_create(hessianThreshold=400)
    raise ValueError(f"method: expected one of {METHODS}, got {method!r}")


def detect(image, method: str = "sift", mask=None, max_features: int | None = None) -> Features:
    """Detect feature points and compute their descriptors.

    Parameters
    ----------
    image : ndarray (H, W, 3) RGB uint8 or (H, W) grey uint8
    method : {"sift", "orb", "surf"}
        ``"sift"`` (default; the thesis's SURF is not in our OpenCV, see the module docstring),
        ``"orb"`` (fast, binary) or ``"surf"`` (only if :func:`surf_available`).
    mask : ndarray (H, W) bool or uint8, optional
        Detect only where the mask is non-zero (e.g. the object's region).
    max_features : int, optional
        Keep at most this many strongest points (SIFT default: all; ORB default: 500).

    Returns
    -------
    Features
        Possibly empty (K = 0) when the image has no texture; descriptors then have shape
        (0, D) with the method's D and dtype.
    """
    if not isinstance(method, str):
        raise TypeError(f"method: expected a string, got {type(method).__name__}")
    grey = _check_image(image)
    if max_features is not None and (not is_whole_number(max_features) or max_features < 1):
        raise ValueError(f"max_features: expected a positive integer or None, got {max_features!r}")
    cv_mask = None
    if mask is not None:
        mask = np.asarray(mask)
        if mask.shape != grey.shape:
            raise ValueError(f"mask: expected shape {grey.shape} like the image, got {mask.shape}")
        cv_mask = (mask != 0).astype(np.uint8) * 255
    det = _detector(method, None if max_features is None else int(max_features))
    kps, desc = det.detectAndCompute(grey, cv_mask)
    dims = {"sift": (128, np.float32), "surf": (64, np.float32), "orb": (32, np.uint8)}
    d, dtype = dims[method]
    if desc is None or len(kps) == 0:
        desc = np.zeros((0, d), dtype=dtype)
    pts = np.array([k.pt for k in kps], dtype=np.float32).reshape(-1, 2)
    return Features(
        points=pts,
        sizes=np.array([k.size for k in kps], dtype=np.float32),
        angles=np.array([k.angle for k in kps], dtype=np.float32),
        responses=np.array([k.response for k in kps], dtype=np.float32),
        descriptors=np.ascontiguousarray(desc, dtype=dtype),
        method=method,
    )


def _check_descriptors(name: str, desc, norm: str) -> np.ndarray:
    if norm not in _CV_NORM:
        raise ValueError(f"norm: expected 'l2' or 'hamming', got {norm!r}")
    if not isinstance(desc, np.ndarray):
        raise TypeError(f"{name}: expected a numpy array, got {type(desc).__name__}")
    if desc.ndim != 2:
        raise ValueError(f"{name}: expected shape (N, D), got {desc.shape}")
    if norm == "hamming":
        if desc.dtype != np.uint8:
            raise TypeError(f"{name}: Hamming matching needs uint8 descriptors, got {desc.dtype}")
        return np.ascontiguousarray(desc)
    if not np.issubdtype(desc.dtype, np.floating):
        raise TypeError(f"{name}: L2 matching needs float descriptors, got {desc.dtype}")
    if not np.all(np.isfinite(desc)):
        raise ValueError(
            f"{name}: contains NaN/inf rows (e.g. SHOT with an invalid reference frame); "
            "drop them before matching"
        )
    return np.ascontiguousarray(desc, dtype=np.float32)


def knn2(query, train, norm: str = "l2") -> tuple[np.ndarray, np.ndarray]:
    """Exact two nearest neighbours in ``train`` of every row of ``query``.

    ``cv2.batchDistance(..., K=2)``: brute force, the same as ``cv2.BFMatcher(norm)
    .knnMatch(query, train, k=2)`` but returned as arrays.

    Parameters
    ----------
    query : ndarray (N, D)
    train : ndarray (M, D)
        float (``norm="l2"``) or uint8 (``norm="hamming"``), same D.
    norm : {"l2", "hamming"}

    Returns
    -------
    distances : ndarray (N, 2) float64
        Ascending; ``inf`` where ``train`` has fewer than 2 rows.
    indices : ndarray (N, 2) int64
        Rows of ``train``; −1 where missing.
    """
    q = _check_descriptors("query", query, norm)
    t = _check_descriptors("train", train, norm)
    if q.shape[1] != t.shape[1]:
        raise ValueError(
            f"train: expected descriptors of dimension {q.shape[1]} like query, got {t.shape[1]}"
        )
    n = q.shape[0]
    dist = np.full((n, 2), np.inf)
    idx = np.full((n, 2), -1, dtype=np.int64)
    if n == 0 or t.shape[0] == 0:
        return dist, idx
    k = min(2, t.shape[0])
    dtype = cv2.CV_32S if norm == "hamming" else cv2.CV_32F
    d, i = cv2.batchDistance(q, t, dtype, normType=_CV_NORM[norm], K=k)
    dist[:, :k] = d.reshape(n, k)
    idx[:, :k] = i.reshape(n, k)
    return dist, idx


@dataclass(frozen=True)
class ClassMatches:
    """Two best correspondences of each query descriptor in a labelled learning base.

    Attributes
    ----------
    classes : ndarray (N, 2) int64
        Class of the nearest and of the second-nearest training descriptor.
    distances : ndarray (N, 2) float64
        Their distances.
    other_distance : ndarray (N,) float64
        Distance to the nearest training descriptor of a class other than ``classes[:, 0]``
        (Lowe 2004 §7.1's "second-closest neighbour from a different object").
    usable : ndarray (N,) bool
        The ratio test passed (all True when it is disabled).
    """

    classes: np.ndarray
    distances: np.ndarray
    other_distance: np.ndarray
    usable: np.ndarray

    @property
    def votes(self) -> np.ndarray:
        """``classes`` with both columns −1 where the match is not usable: the input of
        :func:`nao_fusion.core.masses.from_votes` (−1 → a vote for Ω)."""
        return np.where(self.usable[:, None], self.classes, -1)


def match_to_classes(
    query, train, train_labels, n_classes: int, norm: str = "l2", ratio: float | None = 0.8
) -> ClassMatches:
    """Match query descriptors against a labelled learning base: two best matches + ratio test.

    Thesis §4.2.3: each feature point votes from its two best correspondences; whether poor
    matches are discarded is not available. Our choice: Lowe's ratio test in its
    multi-object form (Lowe 2004, §7.1) — a match is *usable* when
    ``d1 < ratio · d_other``, ``d1`` the distance to the nearest training descriptor and
    ``d_other`` the distance to the nearest one of **another class**. Lowe's plain test
    (``d1 < ratio · d2``) would reject every point whose two nearest neighbours are the same
    physical point seen in two learning views of the same object, which is the most
    confident case. Unusable points vote for Ω (docs/design.md §4.10). ``ratio=None`` disables
    the test (every point votes from its two best matches, as the thesis text reads).

    Computed exactly and vectorised: the two nearest neighbours within each class
    (:func:`knn2` per class), from which the overall two nearest and ``d_other`` follow.

    Parameters
    ----------
    query : ndarray (N, D)
    train : ndarray (M, D)
        Learning-base descriptors (finite; drop NaN SHOT rows first).
    train_labels : array_like of int, shape (M,)
        Class of each training descriptor, in ``[0, n_classes)``.
    n_classes : int
    norm : {"l2", "hamming"}
    ratio : float in (0, 1] or None
        Lowe's 0.8 by default.

    Returns
    -------
    ClassMatches
    """
    q = _check_descriptors("query", query, norm)
    t = _check_descriptors("train", train, norm)
    labels = np.asarray(train_labels)
    if labels.shape != (t.shape[0],):
        raise ValueError(
            f"train_labels: expected shape ({t.shape[0]},) like train, got {labels.shape}"
        )
    if not is_whole_number(n_classes) or n_classes < 1:
        raise ValueError(f"n_classes: expected a positive integer, got {n_classes!r}")
    if labels.size and (
        not np.issubdtype(labels.dtype, np.integer) or labels.min() < 0 or labels.max() >= n_classes
    ):
        raise ValueError(f"train_labels: expected integers in [0, {n_classes}), got {labels[:5]}…")
    if t.shape[0] < 2:
        raise ValueError(f"train: expected at least 2 training descriptors, got {t.shape[0]}")
    if ratio is not None and not (0.0 < float(ratio) <= 1.0):
        raise ValueError(f"ratio: expected a number in (0, 1] or None, got {ratio!r}")
    n = q.shape[0]
    per_class = np.full((n, n_classes, 2), np.inf)
    for c in range(n_classes):  # loop over classes (≤ tens), each a vectorised search
        rows = np.flatnonzero(labels == c)
        if rows.size:
            per_class[:, c, :] = knn2(q, t[rows], norm)[0]
    rows = np.arange(n)
    best = per_class[:, :, 0]
    c1 = np.argmin(best, axis=1)
    d1 = best[rows, c1]
    others = best.copy()
    others[rows, c1] = np.inf
    c_other = np.argmin(others, axis=1)
    d_other = others[rows, c_other]
    d_same2 = per_class[rows, c1, 1]
    second_same = d_same2 <= d_other
    c2 = np.where(second_same, c1, c_other)
    d2 = np.where(second_same, d_same2, d_other)
    if ratio is None:
        usable = np.ones(n, dtype=bool)
    else:
        usable = d1 < float(ratio) * d_other
    return ClassMatches(
        classes=np.stack([c1, c2], axis=1).astype(np.int64),
        distances=np.stack([d1, d2], axis=1),
        other_distance=d_other,
        usable=usable,
    )


def best_two_classes(
    query, train, train_labels, n_classes: int, norm: str = "l2", ratio: float | None = 0.8
) -> np.ndarray:
    """Votes ``(N, 2)`` of :func:`match_to_classes` (−1 rows where the ratio test fails)."""
    return match_to_classes(query, train, train_labels, n_classes, norm, ratio).votes
