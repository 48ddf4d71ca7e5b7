"""SHOT352 (Signature of Histograms of OrienTations) in numpy, following PCL's ``SHOTEstimation``.

Tombari, Salti & Di Stefano, "Unique signatures of histograms for local surface description",
ECCV 2010, as implemented in the Point Cloud Library 1.13 (``features/impl/shot.hpp`` and
``features/impl/shot_lrf.hpp``); thesis §4 uses SHOT on the ASUS Xtion clouds (docs/design.md §4.12).
The thesis does not give its SHOT parameters (thesis: not available; our choice: PCL's
defaults — local reference frame radius = support radius, 11 cosine bins, 32 volumes — because
the thesis's 3D pipeline probably followed PCL's correspondence-grouping tutorial, which uses
SHOT352 with only a descriptor radius of 0.02 m; docs/thesis.md §4.2.2 marks this as inferred, not
stated. The tutorial's ``rf_rad`` of 0.015 m is for the BOARD frames of its Hough grouping, not
for SHOT).

What is computed, per keypoint ``p`` with support radius ``R`` (all pairs (keypoint, neighbour)
are processed at once as flat arrays; the neighbourhoods come from Open3D's batched fixed-radius
search, the accumulation from :func:`numpy.bincount`):

1. **Local reference frame** (``SHOTLocalReferenceFrameEstimation``), over the neighbours ``q``
   within ``lrf_radius`` that are not equal to ``p``: covariance ``Σ w (q − p)(q − p)ᵀ / Σ w``
   with ``w = lrf_radius − |q − p|``; x = eigenvector of the largest eigenvalue, z = of the
   smallest; the sign of x (and of z) is the one that the majority of ``(q − p)`` agree with
   (``≥ 0`` counts as agreeing); on a tie, the 5 neighbours around the median distance decide
   (strictly ``> 0``); y = z × x. Fewer than 5 such neighbours → the frame is invalid (NaN).
2. **Descriptor** over the neighbours within ``R`` (``interpolateSingleChannel``): 32 volumes
   (8 azimuth sectors × 2 elevations × 2 radial shells split at R/2) × 11 bins of
   ``cos θ = n_q · z``. Each neighbour votes into its bin with PCL's interpolation, which adds the
   four linear weights (cosine, radial, elevation, azimuth) rather than multiplying them, and
   which sends the cosine neighbour of bin 9 to bin 0 (``(step + 1) % 10``) — we reproduce both
   quirks, because the goal is to match PCL. Neighbours at distance 0 (the keypoint itself) and
   neighbours with a non-finite normal are skipped. Finally the histogram is divided by its L2
   norm.
3. **Validity**, as in ``SHOTEstimation::computeFeature``: an invalid frame or no neighbour
   within ``R`` → descriptor and frame NaN; fewer than 5 points within ``R`` (the keypoint and
   neighbours with non-finite normals included) → descriptor NaN, frame kept.

Numerics follow PCL where it matters for agreement: neighbourhoods use FLANN's test (float32
squared distance strictly below float32(R²)), differences and local coordinates are float32 as
in PCL, sign ties are broken in FLANN's (distance, index) order. What cannot be reproduced is
the last bit of the eigenvectors (LAPACK here, Eigen in PCL): on exactly symmetric samplings
(a perfect lattice) a sign vote or a bin boundary can then go the other way; on a 40 × 40
lattice we measured mean cosine 0.995 with 4 of 229 keypoints below 0.99, on sampled meshes
and depth images ≥ 0.9999999.

Checked against PCL 1.13's ``SHOTEstimationOMP`` (Debian 12's ``libpcl-features1.13``, which
includes the interpolation fix of PCL PR #1859, merged in 2017; we follow the 1.13 source and agree with its output to ~1e-6 per bin, NaN rows identical), built by
``tools/pcl_shot_reference/build.sh``: see ``tests/test_shot.py`` and
``benchmarks/bench_shot.py``.

References
----------
.. [Tombari2010] F. Tombari, S. Salti, L. Di Stefano, "Unique signatures of histograms for
   local surface description", ECCV 2010, LNCS 6313, 356–369.
.. [Salti2014] S. Salti, F. Tombari, L. Di Stefano, "SHOT: unique signatures of histograms for
   surface and texture description", Computer Vision and Image Understanding 125, 251–264,
   2014.
"""

from __future__ import annotations

import numpy as np

from nao_fusion.core.scalars import is_whole_number
from nao_fusion.vision.pointcloud import _points, _positive

__all__ = ["N_BINS", "N_VOLUMES", "SHOT_LENGTH", "find_pcl_reference", "pcl_shot352", "shot352"]

N_BINS = 10  # PCL's nr_shape_bins_: the cosine axis has N_BINS + 1 = 11 cells per volume
N_VOLUMES = 32  # 8 azimuth sectors x 2 elevations x 2 radial shells
SHOT_LENGTH = N_VOLUMES * (N_BINS + 1)  # 352
MIN_NEIGHBOURS = 5  # PCL: fewer than 5 neighbours -> invalid frame / NaN descriptor
# (keypoint, neighbour) pairs per chunk: bounds the memory and keeps the temporaries in cache
# (50 000 pairs: ~30 % faster than one big batch of 750 000)
_PAIR_CHUNK = 50_000


#: How far from 1 the length of a normal may be (float32 normals are within ~1e-7).
NORMAL_TOLERANCE = 1e-3


def _check_unit(normals: np.ndarray) -> None:
    """Refuse normals that are not unit vectors: cos θ = n · z would be silently scaled
    (× 1000 normals fill the last cosine bin, zero normals the middle one)."""
    finite = np.isfinite(normals).all(axis=1)
    with np.errstate(over="ignore"):  # a length of 1e308 overflows to inf: refused below
        length = np.linalg.norm(normals[finite], axis=1)
    bad = np.abs(length - 1.0) > NORMAL_TOLERANCE
    if bad.any():
        row = int(np.flatnonzero(finite)[np.argmax(bad)])
        raise ValueError(
            f"normals must be unit vectors (a row of NaN means no normal); row {row} has "
            f"length {float(length[np.argmax(bad)]):g}"
        )


def _keypoint_coords(points: np.ndarray, keypoints) -> np.ndarray:
    kp = np.asarray(keypoints)
    if kp.dtype == bool:
        raise TypeError(
            "keypoints must be integer indices (K,) or coordinates (K, 3), got dtype bool"
        )
    if kp.ndim == 1 and (np.issubdtype(kp.dtype, np.integer) or kp.size == 0):
        kp = kp.astype(np.int64)
        n = len(points)
        if kp.size and (kp.min() < 0 or kp.max() >= n):
            raise ValueError(
                f"keypoints indices must lie in [0, {n}), got min {kp.min()} and max {kp.max()}"
            )
        return points[kp] if kp.size else np.zeros((0, 3))
    if kp.ndim == 2 and kp.shape[1] == 3 and np.issubdtype(kp.dtype, np.number):
        kp = kp.astype(np.float64)
        if not np.isfinite(kp).all():
            raise ValueError("keypoints coordinates must be finite")
        return kp
    raise ValueError(
        "keypoints must be integer indices of shape (K,) or coordinates of shape (K, 3), "
        f"got shape {kp.shape} and dtype {kp.dtype}"
    )


# Open3D searches a little beyond the radius; the float32 test below then decides, as FLANN does
_SEARCH_PAD = 1 + 1e-5


def _radius_neighbours(index, points: np.ndarray, queries: np.ndarray, radius: float):
    """PCL's radius search for every query, as flat pair arrays grouped by query.

    PCL's KD-tree (FLANN, ``L2_Simple<float>``) keeps a neighbour when its float32 squared
    distance ``((dx² + dy²) + dz²)`` is strictly below ``float32(radius²)``, and hands that
    float32 value on as the squared distance. We search with Open3D a little beyond the radius
    and apply the same float32 test, so that neighbourhoods (and boundary points) agree with PCL
    for float32-representable inputs.

    Returns
    -------
    owner, nbr : int64 (P,)
        Query index and neighbour index of every pair (grouped by owner, in no particular order).
    delta : float32 (P, 3)
        ``points[nbr] − queries[owner]`` rounded to float32, as PCL subtracts its float points.
    d2 : float64 (P,)
        PCL's float32 squared distance.
    counts : int64 (Q,)
        Neighbours per query.
    """
    import open3d as o3d

    idx, _, splits = index.fixed_radius_search(
        o3d.core.Tensor(np.ascontiguousarray(queries)), radius * _SEARCH_PAD, sort=False
    )
    nbr = idx.numpy().astype(np.int64)
    owner = np.repeat(np.arange(len(queries)), np.diff(splits.numpy()))
    delta = (points[nbr] - queries[owner]).astype(np.float32)
    d2 = delta[:, 0] * delta[:, 0] + delta[:, 1] * delta[:, 1] + delta[:, 2] * delta[:, 2]
    inside = d2 < np.float32(radius * radius)
    if not inside.all():
        owner, nbr, delta, d2 = owner[inside], nbr[inside], delta[inside], d2[inside]
    counts = np.bincount(owner, minlength=len(queries))
    return owner, nbr, delta, d2.astype(np.float64), counts


def _local_reference_frames(k, owner, nbr, v, d2, radius):
    """PCL's SHOT LRF for k centres from the pairs (owner, neighbour index, v = neighbour −
    centre, squared distance) grouped by owner; returns (frames (k, 3, 3) with rows x, y, z;
    valid (k,))."""
    keep = np.any(v != 0.0, axis=1)  # PCL skips points equal to the centre
    if not keep.all():
        owner, nbr, v, d2 = owner[keep], nbr[keep], v[keep], d2[keep]
    v = v.astype(np.float64)  # PCL: float difference, then double
    w = radius - np.sqrt(d2)
    count = np.bincount(owner, minlength=k)
    wsum = np.bincount(owner, weights=w, minlength=k)
    cov = np.empty((k, 3, 3))
    for a, b in ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)):
        cov[:, a, b] = cov[:, b, a] = np.bincount(
            owner, weights=w * (v[:, a] * v[:, b]), minlength=k
        )
    valid = (count >= MIN_NEIGHBOURS) & (wsum > 0)
    cov[valid] /= wsum[valid, None, None]
    cov[~valid] = np.eye(3)
    _, vecs = np.linalg.eigh(cov)  # ascending eigenvalues, like Eigen's SelfAdjointEigenSolver
    start = np.concatenate(([0], np.cumsum(count)[:-1]))

    def disambiguate(axis):
        ax = axis[owner]
        dots = (v[:, 0] * ax[:, 0] + v[:, 1] * ax[:, 1]) + v[:, 2] * ax[:, 2]  # Eigen's order
        plus = 2 * np.bincount(owner, weights=dots >= 0, minlength=k) - count
        flip = plus < 0
        # an exact tie (rare: symmetric samplings such as lattices): PCL looks at the 5
        # neighbours around the median of its distance-sorted list (FLANN sorts by float32
        # squared distance, then by index) and keeps the sign if at least 3 agree strictly
        for t in np.flatnonzero((plus == 0) & valid):
            seg = slice(start[t], start[t] + count[t])
            order = np.lexsort((nbr[seg], d2[seg]))
            mid = count[t] // 2
            flip[t] = (dots[seg][order[mid - 2 : mid + 3]] > 0).sum() < 3
        return np.where(flip[:, None], -axis, axis)

    x = disambiguate(vecs[:, :, 2])
    z = disambiguate(vecs[:, :, 0])
    y = np.cross(z, x)
    frames = np.stack([x, y, z], axis=1)
    frames[~valid] = np.nan
    return frames, valid


def _describe(normals, normal_ok, k, frames, owner, nbr, d2, delta, radius):
    """PCL's interpolateSingleChannel for all (keypoint, neighbour) pairs; unnormalised (K, 352).

    ``delta`` (float32) = neighbour − keypoint for every pair; ``frames`` are PCL's float32
    frames. Pairs at distance 0 (PCL: ``areEquals(distance, 0)``) and neighbours without a
    finite normal are skipped. The local coordinates and cos θ are float32 dot products in
    Eigen's SSE order ``(a0 b0 + a2 b2) + a1 b1``, as PCL computes them; the rest is float64.
    """
    nb = N_BINS
    use = (d2 >= 1e-30) & normal_ok[nbr]
    owner, nbr, d2, delta = owner[use], nbr[use], d2[use], delta[use]
    dist = np.sqrt(d2)

    def dot(a, b):
        return ((a[:, 0] * b[:, 0] + a[:, 2] * b[:, 2]) + a[:, 1] * b[:, 1]).astype(np.float64)

    zaxis = frames[:, 2][owner]
    cos_desc = dot(normals[nbr], zaxis)
    x = dot(delta, frames[:, 0][owner])
    y = dot(delta, frames[:, 1][owner])
    z = dot(delta, zaxis)
    for coord in (x, y, z):
        coord[np.abs(coord) < 1e-30] = 0.0

    # volume index: 8 azimuth sectors (bits 4, 3, 2) x 2 radial (bit 1) x 2 elevation (bit 0)
    bit4 = (y > 0) | ((y == 0) & (x < 0))
    bit3 = np.where((x > 0) | ((x == 0) & (y > 0)), ~bit4, bit4)
    vol = (bit4.astype(np.int64) << 4) + (bit3.astype(np.int64) << 3)
    ax, ay = np.abs(x), np.abs(y)
    same_sign = (x * y > 0) | (x == 0)
    vol += np.where(same_sign, np.where(ax >= ay, 0, 4), np.where(ax > ay, 4, 0))
    vol += z > 0
    r12, r14, r34 = radius / 2, radius / 4, radius * 3 / 4
    outer = dist > r12
    vol += np.where(outer, 2, 0)

    # cosine axis
    bin_dist = (1.0 + np.clip(cos_desc, -1.0, 1.0)) * nb / 2
    step = np.floor(bin_dist + 0.5).astype(np.int64)
    frac = bin_dist - step
    weight = 1.0 - np.abs(frac)
    cos_bin = np.where(frac > 0, (step + 1) % nb, (step - 1 + nb) % nb)
    cos_w = np.abs(frac)

    # radial axis (two shells). PCL's four branches all reduce to: own volume 1 - |d|, the
    # adjacent shell |d| unless the neighbour lies beyond the shell centre (R/4 or 3R/4).
    rd = (dist - np.where(outer, r34, r14)) / r12
    weight += 1.0 - np.abs(rd)
    rad_vol = np.where(outer, vol - 2, vol + 2)
    rad_w = np.where(np.where(outer, dist > r34, dist < r14), 0.0, np.abs(rd))

    # elevation axis (two hemispheres), the same reduction around 45 and 135 degrees
    incl = np.arccos(np.clip(z / dist, -1.0, 1.0))
    lower = (incl > np.pi / 2) | ((np.abs(incl - np.pi / 2) < 1e-30) & (z <= 0))
    idist = (incl - np.where(lower, 3 * np.pi / 4, np.pi / 4)) / (np.pi / 2)
    weight += 1.0 - np.abs(idist)
    inc_vol = np.where(lower, vol + 1, vol - 1)
    inc_w = np.where(np.where(lower, incl > 3 * np.pi / 4, incl < np.pi / 4), 0.0, np.abs(idist))

    # azimuth axis (8 sectors, circular); skipped on the z axis (x = y = 0)
    has_az = (x != 0) | (y != 0)
    azimuth = np.arctan2(y, x)
    sector_centre = -7 * np.pi / 8 + (np.pi / 4) * (vol >> 2)
    azd = np.clip((azimuth - sector_centre) / (np.pi / 4), -0.5, 0.5)
    az_w = np.where(has_az, np.abs(azd), 0.0)
    weight += np.where(has_az, 1.0 - az_w, 0.0)
    az_vol = np.where(azd > 0, (vol + 4) % N_VOLUMES, (vol - 4 + N_VOLUMES) % N_VOLUMES)

    base = owner * SHOT_LENGTH
    cells = N_BINS + 1
    size = k * SHOT_LENGTH
    own = base + vol * cells
    hist = np.zeros(size)
    for index, w in (
        (own + step, weight),
        (own + cos_bin, cos_w),
        (base + rad_vol * cells + step, rad_w),
        (base + inc_vol * cells + step, inc_w),
        (base + az_vol * cells + step, az_w),
    ):
        hist += np.bincount(index, weights=w, minlength=size)
    return hist.reshape(k, SHOT_LENGTH)


def shot352(points, normals, keypoints, radius, lrf_radius=None):
    """SHOT352 descriptors and local reference frames at keypoints, as PCL computes them.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        The search surface, finite coordinates (metres, or any unit shared with ``radius``).
    normals : array_like, shape (N, 3)
        Unit normals of ``points`` (length within 1e-3 of 1, else ``ValueError``); a row of
        NaN means "no normal" (PCL skips such neighbours).
        The descriptor uses them as given (their orientation matters: it flips cos θ).
    keypoints : array_like
        Either integer indices into ``points``, shape (K,), or coordinates, shape (K, 3). The two
        are equivalent: like PCL (``setInputCloud(keypoints)`` + ``setSearchSurface(points)``),
        the descriptor is computed at the keypoint coordinates with the whole of ``points`` as
        the support; a point of ``points`` equal to the keypoint is left out of the frame and a
        neighbour at distance 0 is left out of the histogram.
    radius : float
        Support radius R of the descriptor (same unit as ``points``), > 0.
    lrf_radius : float, optional
        Radius of the local-reference-frame support; default ``radius`` (PCL's default when
        ``setLRFRadius`` is not called).

    Returns
    -------
    descriptors : ndarray, shape (K, 352), float64
        Unit-L2-norm histograms in PCL's bin order (volume-major, 11 cosine cells per volume);
        a row of NaN where PCL aborts the description (see the module docstring).
    lrfs : ndarray, shape (K, 3, 3), float64
        Local reference frames, rows x, y, z (PCL's ``rf`` in the same order); orthonormal and
        right-handed; NaN where the frame is invalid.

    Raises
    ------
    TypeError, ValueError
        On arrays of the wrong type, shape or values, or a non-positive radius; the message
        names the argument.

    Notes
    -----
    Tombari, Salti & Di Stefano, ECCV 2010; PCL 1.13 ``SHOTEstimation`` (checked against it with
    ``tools/pcl_shot_reference``). Thesis: the SHOT parameters are not available; see the module
    docstring for our choices.
    """
    pts = _points("points", points, allow_empty=False)
    nrm = _points("normals", normals, n=len(pts), allow_nan=True)
    _check_unit(nrm)
    r = _positive("radius", radius)
    r_lrf = r if lrf_radius is None else _positive("lrf_radius", lrf_radius)
    centres = _keypoint_coords(pts, keypoints)
    k = len(centres)
    descriptors = np.full((k, SHOT_LENGTH), np.nan)
    lrfs = np.full((k, 3, 3), np.nan)
    if k == 0:
        return descriptors, lrfs

    import open3d as o3d

    index = o3d.core.nns.NearestNeighborSearch(o3d.core.Tensor(pts))
    index.fixed_radius_index(max(r, r_lrf) * _SEARCH_PAD)

    # chunks of keypoints, sized from a first estimate of the neighbourhood size
    probe = centres[np.linspace(0, k - 1, min(k, 64)).astype(int)]
    probe_counts = _radius_neighbours(index, pts, probe, max(r, r_lrf))[-1]
    mean_count = max(1.0, float(probe_counts.mean()))
    chunk = max(1, int(_PAIR_CHUNK / mean_count))
    normal_ok = np.isfinite(nrm).all(axis=1)
    nrm32 = nrm.astype(np.float32)
    for lo in range(0, k, chunk):
        sl = slice(lo, min(k, lo + chunk))
        c = centres[sl]
        owner, nbr, delta, d2, counts = _radius_neighbours(index, pts, c, r)
        if r_lrf == r:
            frames, valid = _local_reference_frames(len(c), owner, nbr, delta, d2, r_lrf)
        else:
            lrf_pairs = _radius_neighbours(index, pts, c, r_lrf)[:4]
            frames, valid = _local_reference_frames(len(c), *lrf_pairs, r_lrf)
        described = valid & (counts > 0)
        enough = described & (counts >= MIN_NEIGHBOURS)
        if not enough.all():
            sel = enough[owner]
            owner, nbr, d2, delta = owner[sel], nbr[sel], d2[sel], delta[sel]
        # PCL stores the frame as float (y = z × x in float) and describes with it
        x32, z32 = frames[:, 0].astype(np.float32), frames[:, 2].astype(np.float32)
        frames32 = np.stack([x32, np.cross(z32, x32), z32], axis=1)
        hist = _describe(nrm32, normal_ok, len(c), frames32, owner, nbr, d2, delta, r)
        with np.errstate(invalid="ignore", divide="ignore"):
            hist /= np.sqrt(np.einsum("ij,ij->i", hist, hist))[:, None]
        hist[~enough] = np.nan
        frames[~described] = np.nan
        descriptors[sl] = hist
        lrfs[sl] = frames
    return descriptors, lrfs


# --------------------------------------------------------------------------------------------
# PCL reference (optional): tools/pcl_shot_reference builds a CLI wrapper of SHOTEstimationOMP.

PCL_SHOT_ENV = "NAO_FUSION_PCL_SHOT"


def find_pcl_reference():
    """Path of the PCL ``shot_reference`` binary, or None when it is not built.

    Looked up in the environment variable ``NAO_FUSION_PCL_SHOT``, then at
    ``tools/pcl_shot_reference/build/shot_reference`` in the repository (what
    ``tools/pcl_shot_reference/build.sh`` writes).
    """
    import os
    from pathlib import Path

    from nao_fusion.config import REPO_ROOT

    env = os.environ.get(PCL_SHOT_ENV)
    candidates = [Path(env)] if env else []
    candidates.append(REPO_ROOT / "tools" / "pcl_shot_reference" / "build" / "shot_reference")
    for path in candidates:
        if path.is_file() and os.access(path, os.X_OK):
            return path
    return None


def pcl_shot352(points, normals, keypoints, radius, lrf_radius=None, threads=1, binary=None):
    """Run PCL 1.13's ``SHOTEstimationOMP`` on the same inputs as :func:`shot352`.

    The arrays are written as text with 9 significant digits, so PCL sees them rounded to
    float32 (pass float32-representable values for a bit-for-bit comparable input).

    Parameters
    ----------
    points, normals, keypoints, radius, lrf_radius
        As for :func:`shot352`.
    threads : int
        OpenMP threads of ``SHOTEstimationOMP`` (1 = single thread; 0 = all cores).
    binary : path, optional
        The ``shot_reference`` executable; default :func:`find_pcl_reference`.

    Returns
    -------
    descriptors : ndarray (K, 352); lrfs : ndarray (K, 3, 3); timing : dict
        PCL's output (NaN where PCL aborts) and ``{"wall_s": ..., "cpu_s": ...}``, the wall
        and process CPU time of ``compute()`` (KD-tree build, frames and descriptors; file
        input/output excluded).

    Raises
    ------
    FileNotFoundError
        When no binary is given and none is built (see ``tools/pcl_shot_reference/build.sh``).
    RuntimeError
        When the binary fails.
    """
    import subprocess
    import tempfile
    from pathlib import Path

    pts = _points("points", points, allow_empty=False)
    nrm = _points("normals", normals, n=len(pts), allow_nan=True)
    _check_unit(nrm)
    r = _positive("radius", radius)
    centres = _keypoint_coords(pts, keypoints)
    if not is_whole_number(threads) or threads < 0:
        raise ValueError(f"threads must be an integer >= 0, got {threads!r}")
    binary = find_pcl_reference() if binary is None else Path(binary)
    if binary is None or not binary.is_file():
        raise FileNotFoundError(
            f"PCL shot_reference binary not found (set {PCL_SHOT_ENV} or run "
            "tools/pcl_shot_reference/build.sh as root)"
        )
    if len(centres) == 0:
        return np.zeros((0, SHOT_LENGTH)), np.zeros((0, 3, 3)), {"wall_s": 0.0, "cpu_s": 0.0}
    with tempfile.TemporaryDirectory(prefix="pcl_shot_") as tmp:
        tmp = Path(tmp)
        np.savetxt(tmp / "cloud.xyz", np.hstack([pts, nrm]), fmt="%.9g")
        np.savetxt(tmp / "keypoints.xyz", centres, fmt="%.9g")
        cmd = [str(binary), str(tmp / "cloud.xyz"), str(tmp / "out.csv"), f"{r:.9g}"]
        cmd += ["--keypoints", str(tmp / "keypoints.xyz"), "--threads", str(int(threads))]
        if lrf_radius is not None:
            cmd += ["--lrf-radius", f"{_positive('lrf_radius', lrf_radius):.9g}"]
        run = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if run.returncode != 0:
            raise RuntimeError(f"{binary} failed ({run.returncode}): {run.stderr.strip()[-2000:]}")
        timing = {
            key: float(run.stderr.rsplit(f"{tag}=", 1)[1].split()[0])
            for key, tag in (("wall_s", "compute_seconds"), ("cpu_s", "compute_cpu_seconds"))
        }
        out = np.loadtxt(tmp / "out.csv", delimiter=",", ndmin=2)
    return out[:, 9:], out[:, :9].reshape(-1, 3, 3), timing
