"""SHOT352: nao_fusion (numpy on Open3D) against PCL 1.13's SHOTEstimationOMP; FPFH for reference.

Cloud: Poisson-disk samples of pybullet_data's Stanford bunny (30 000 points; quick: 5 000), the
mesh's interpolated vertex normals, 2 000 random keypoints (quick: 300) taken from the cloud,
support radius = 10 × the sampling resolution sqrt(area / N) (≈ 300 neighbours a keypoint).
Times are the best of a few interleaved runs after a warm-up, wall clock and process CPU time
(the CPU ratio is the robust one on a shared machine); PCL's are those of ``compute()`` as the
wrapper reports them (KD-tree build + frames + descriptors, file I/O excluded). The PCL rows
need ``tools/pcl_shot_reference/build.sh`` (or NAO_FUSION_PCL_SHOT); without the binary they
say "PCL binary absent". Target (docs/design.md §6.2): ours ≤ 3 × PCL single-thread, mean cosine ≥ 0.99.
"""

from __future__ import annotations

import math
import os
import time

import numpy as np
import pandas as pd

from nao_fusion.vision.pointcloud import fpfh
from nao_fusion.vision.shot import find_pcl_reference, pcl_shot352, shot352


def bunny_cloud(n_points: int, n_keypoints: int, seed: int = 0):
    import open3d as o3d
    import pybullet_data

    mesh = o3d.io.read_triangle_mesh(os.path.join(pybullet_data.getDataPath(), "bunny.obj"))
    mesh.compute_vertex_normals()
    o3d.utility.random.seed(seed)
    pcd = mesh.sample_points_poisson_disk(n_points)
    # float32-representable, so that PCL (float) and numpy (float64) see the same numbers
    pts = np.asarray(pcd.points).astype(np.float32).astype(np.float64)
    nrm = np.asarray(pcd.normals)  # interpolated vertex normals: not unit (≥ 0.45), so
    nrm = (nrm / np.linalg.norm(nrm, axis=1, keepdims=True)).astype(np.float32).astype(np.float64)
    keypoints = np.random.default_rng(seed).choice(len(pts), n_keypoints, replace=False)
    radius = float(np.float32(10 * math.sqrt(mesh.get_surface_area() / n_points)))
    return pts, nrm, keypoints, radius


def _cosines(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Mean and minimum cosine similarity over the rows valid in both."""
    ok = np.isfinite(a).all(1) & np.isfinite(b).all(1)
    if not ok.any():
        return float("nan"), float("nan")
    a, b = a[ok], b[ok]
    cos = np.einsum("ij,ij->i", a, b) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1)
    return float(cos.mean()), float(cos.min())


def main(quick: bool = False) -> pd.DataFrame:
    n_points, n_keypoints, repeats = (5_000, 300, 2) if quick else (30_000, 2_000, 5)
    pts, nrm, kp, radius = bunny_cloud(n_points, n_keypoints)
    base = {"points": len(pts), "keypoints": len(kp), "radius": radius}
    binary = find_pcl_reference()

    # interleaved runs (ours, PCL 1 thread, PCL all cores, FPFH), best of `repeats` after a
    # warm-up: the machine may be shared, interleaving exposes every candidate to the same load
    def ours():
        return shot352(pts, nrm, kp, radius)

    def pcl(threads):
        return pcl_shot352(pts, nrm, kp, radius, threads=threads, binary=binary)

    def fp():
        return fpfh(pts, nrm, radius, max_nn=100, indices=kp)

    wall = {"ours": [], "pcl1": [], "pcl0": [], "fpfh": []}
    cpu = {key: [] for key in wall}

    def timed(key, fn):
        w0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        wall[key].append(time.perf_counter() - w0)
        cpu[key].append(time.process_time() - c0)
        return out

    ours(), fp()
    ref = None
    for _ in range(repeats):
        desc, _ = timed("ours", ours)
        timed("fpfh", fp)
        if binary is not None:
            for key, threads in (("pcl1", 1), ("pcl0", 0)):
                ref, _, timing = pcl(threads)
                wall[key].append(timing["wall_s"])
                cpu[key].append(timing["cpu_s"])
    best = {key: min(v) if v else np.nan for key, v in wall.items()}
    best_cpu = {key: min(v) if v else np.nan for key, v in cpu.items()}

    def row(name, descriptor, key, cos=np.nan, agree=np.nan, cos_min=np.nan, diff=np.nan, note=""):
        return {"implementation": name, "descriptor": descriptor, **base,
                "seconds": best[key], "ratio_to_pcl_1_thread": best[key] / best["pcl1"],
                "cpu_seconds": best_cpu[key],
                "cpu_ratio_to_pcl_1_thread": best_cpu[key] / best_cpu["pcl1"],
                "mean_cosine_vs_pcl": cos, "min_cosine_vs_pcl": cos_min,
                "max_abs_diff_vs_pcl": diff, "nan_rows_agree": agree, "note": note}  # fmt: skip

    nan_rows = int(np.isnan(desc).all(1).sum())
    if binary is None:
        cos = cos_min = agree = diff = np.nan
    else:
        cos, cos_min = _cosines(desc, ref)
        both = np.isfinite(desc).all(1) & np.isfinite(ref).all(1)
        diff = float(np.abs(desc[both] - ref[both]).max()) if both.any() else np.nan
        agree = bool((np.isnan(desc).all(1) == np.isnan(ref).all(1)).all())
    rows = [row("nao_fusion shot352 (numpy + Open3D search)", "SHOT352", "ours", cos, agree,
                cos_min, diff, f"numpy single-threaded; {nan_rows} NaN rows")]  # fmt: skip
    for key, label in (("pcl1", "1 thread"), ("pcl0", "all cores")):
        note = "PCL binary absent (tools/pcl_shot_reference/build.sh)" if binary is None else (
            f"compute() of {binary.name}")  # fmt: skip
        one = np.nan if binary is None else 1.0
        zero = np.nan if binary is None else 0.0
        rows.append(row(f"PCL 1.13 SHOTEstimationOMP, {label}", "SHOT352", key, one,
                        one if binary is None else True, one, zero, note))  # fmt: skip
    rows.append(row("Open3D FPFH at the keypoints (reference)", "FPFH33", "fpfh",
                    note="o3d.t compute_fpfh_feature, same radius, max_nn=100"))  # fmt: skip
    return pd.DataFrame(rows)


if __name__ == "__main__":
    pd.set_option("display.width", 200)
    print(main(quick=os.environ.get("NAO_FUSION_QUICK", "0") == "1").to_string(index=False))
