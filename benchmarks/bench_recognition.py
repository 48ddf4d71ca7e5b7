"""Chapter-4 recognition: our choices against their alternatives, timed and scored in one run.

Rows (``objects_quick`` with ``--quick``, else ``objects``; built first if needed):

* **2D detector**: SIFT (our default; SURF is absent from the OpenCV wheels) against ORB,
  per NAO image (object region): time per image, keypoints, and the NAO camera's recognition
  rate on the test views with each.
* **3D descriptor**: SHOT352 (numpy on Open3D, :mod:`nao_fusion.vision.shot`) against
  Open3D's FPFH on the same keypoints and radius: time per Xtion view (whole 3D pipeline),
  and the Xtion's recognition rate with each (exact and shape-level).
* **Matching**: our exact per-class two-NN (``cv2.batchDistance``, arrays) against
  ``cv2.BFMatcher.knnMatch`` per class with the ``DMatch`` lists turned into arrays — same
  results, time per test view.

Times are wall-clock medians over views in this process (single thread of Python; OpenCV
and Open3D may use their own threads). Recognition rates come from
:func:`nao_fusion.studies.object_recognition.run` with the alternative configuration; nothing
is asserted.
"""

from __future__ import annotations

import time

import cv2
import numpy as np
import pandas as pd

from nao_fusion.data import registry
from nao_fusion.studies import object_features as of
from nao_fusion.studies import object_recognition as rec
from nao_fusion.studies import object_results as rr
from nao_fusion.vision import features2d


def _median_time(fn, items) -> tuple[float, list]:
    out, times = [], []
    for it in items:
        t = time.perf_counter()
        out.append(fn(it))
        times.append(time.perf_counter() - t)
    return float(np.median(times)), out


def _bf_per_class(query, train, labels, n_classes):
    """The peer: cv2.BFMatcher knnMatch per class, DMatch lists → (N, C, 2) distances."""
    bf = cv2.BFMatcher(cv2.NORM_L2)
    out = np.full((len(query), n_classes, 2), np.inf)
    for c in range(n_classes):
        t = train[labels == c]
        if len(t) < 2 or len(query) == 0:
            continue
        for i, pair in enumerate(bf.knnMatch(query, t, k=2)):
            out[i, c, : len(pair)] = [m.distance for m in pair]
    return out


def _rates(res: rec.RecognitionResult, camera: str) -> tuple[float, float]:
    d = res.decisions[res.decisions.combination == camera].sort_values("view").decision
    exact = float((d.to_numpy() == res.truth).mean())
    shape = float(rr.shape_correct(d.to_numpy(), res.truth).mean())
    return exact, shape


def main(quick: bool = False) -> pd.DataFrame:
    name = "objects_quick" if quick else "objects"
    views = registry.load_table(name, "views", jobs=2, progress=False)
    root = registry.dataset_dir(name)
    sample = views.groupby("split").head(8 if quick else 24).to_dict("records")
    sift, orb = of.RecognitionConfig(), of.RecognitionConfig(method_2d="orb")
    shot_cfg, fpfh_cfg = sift, of.RecognitionConfig(descriptor_3d="fpfh")
    rows = []

    t_sift, f_sift = _median_time(lambda v: of.view_features(root, v, "nao", sift), sample)
    t_orb, f_orb = _median_time(lambda v: of.view_features(root, v, "nao", orb), sample)
    t_shot, f_shot = _median_time(lambda v: of.view_features(root, v, "xtion", shot_cfg), sample)
    t_fpfh, f_fpfh = _median_time(lambda v: of.view_features(root, v, "xtion", fpfh_cfg), sample)

    base_res = rec.run(name, sift, workers=2, progress=False)
    orb_res = rec.run(name, orb, workers=2, progress=False)
    fpfh_res = rec.run(name, fpfh_cfg, workers=2, progress=False)
    nao_sift, _ = _rates(base_res, "nao")
    nao_orb, _ = _rates(orb_res, "nao")
    x_shot, x_shot_shape = _rates(base_res, "xtion")
    x_fpfh, x_fpfh_shape = _rates(fpfh_res, "xtion")
    rows.append(
        {
            "component": "2D detector (NAO image)",
            "ours": "SIFT",
            "peer": "ORB",
            "ours_ms": 1e3 * t_sift,
            "peer_ms": 1e3 * t_orb,
            "time_ratio_ours/peer": t_sift / t_orb,
            "ours_points": np.mean([len(f) for f in f_sift]),
            "peer_points": np.mean([len(f) for f in f_orb]),
            "ours_rate": nao_sift,
            "peer_rate": nao_orb,
            "n_test": len(base_res.truth),
        }
    )
    rows.append(
        {
            "component": "3D descriptor (Xtion view)",
            "ours": "SHOT352",
            "peer": "FPFH (Open3D)",
            "ours_ms": 1e3 * t_shot,
            "peer_ms": 1e3 * t_fpfh,
            "time_ratio_ours/peer": t_shot / t_fpfh,
            "ours_points": np.mean([len(f.descriptors) for f in f_shot]),
            "peer_points": np.mean([len(f.descriptors) for f in f_fpfh]),
            "ours_rate": x_shot,
            "peer_rate": x_fpfh,
            "n_test": len(base_res.truth),
        }
    )
    rows.append(
        {
            "component": "3D descriptor, shape-level rate",
            "ours": "SHOT352",
            "peer": "FPFH (Open3D)",
            "ours_rate": x_shot_shape,
            "peer_rate": x_fpfh_shape,
            "n_test": len(base_res.truth),
        }
    )
    fused_orb = (
        rr.overall_rates(orb_res.decisions, orb_res.truth)
        .set_index(["combination", "rule"])
        .recognition_rate
    )
    fused_sift = (
        rr.overall_rates(base_res.decisions, base_res.truth)
        .set_index(["combination", "rule"])
        .recognition_rate
    )
    fused_fpfh = (
        rr.overall_rates(fpfh_res.decisions, fpfh_res.truth)
        .set_index(["combination", "rule"])
        .recognition_rate
    )
    rows.append(
        {
            "component": "NAO + IP + Xtion (Dempster)",
            "ours": "SIFT + SHOT",
            "peer": "ORB + SHOT",
            "ours_rate": fused_sift[("nao+ip+xtion", "dempster")],
            "peer_rate": fused_orb[("nao+ip+xtion", "dempster")],
            "n_test": len(base_res.truth),
        }
    )
    rows.append(
        {
            "component": "NAO + IP + Xtion (Dempster)",
            "ours": "SIFT + SHOT",
            "peer": "SIFT + FPFH",
            "ours_rate": fused_sift[("nao+ip+xtion", "dempster")],
            "peer_rate": fused_fpfh[("nao+ip+xtion", "dempster")],
            "n_test": len(base_res.truth),
        }
    )

    base = base_res.bases["nao"]
    test_ids = base_res.test.view_id.tolist()
    queries = [base_res.features[v]["nao"] for v in test_ids]
    n_cls = rec.object_frame().n

    def ours(q):
        return features2d.match_to_classes(q, base.descriptors, base.labels, n_cls)

    def peer(q):
        return _bf_per_class(q, base.descriptors, base.labels, n_cls)

    t_ours, r_ours = _median_time(ours, queries)
    t_peer, r_peer = _median_time(peer, queries)
    agree = np.mean(
        [
            np.array_equal(np.argmin(p[:, :, 0], axis=1), o.classes[:, 0])
            for o, p in zip(r_ours, r_peer, strict=True)
            if len(o.classes)
        ]
    )
    rows.append(
        {
            "component": "matching per test view (NAO, per-class 2-NN)",
            "ours": "cv2.batchDistance arrays",
            "peer": "BFMatcher.knnMatch + DMatch loop",
            "ours_ms": 1e3 * t_ours,
            "peer_ms": 1e3 * t_peer,
            "time_ratio_ours/peer": t_ours / t_peer,
            "ours_points": float(np.mean([len(q) for q in queries])),
            "peer_points": float(base.descriptors.shape[0]),
            "ours_rate": float(agree),
            "n_test": len(queries),
        }
    )
    table = pd.DataFrame(rows)
    table.attrs["note"] = (
        "matching row: ours_rate = share of views whose nearest classes agree "
        "with BFMatcher; peer_points = learning-base size"
    )
    return table


if __name__ == "__main__":
    pd.set_option("display.width", 200)
    print(main(quick=True).to_string(index=False))
