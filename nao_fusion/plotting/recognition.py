"""Plot helpers of chapter 4 (notebook 07): object gallery, keypoints, matches, point clouds,
SHOT descriptors, confusion matrices and recognition rates. Pure matplotlib / OpenCV drawing
of arrays computed by :mod:`nao_fusion.studies.object_features`,
:mod:`nao_fusion.studies.object_recognition` and :mod:`nao_fusion.studies.object_results`."""

from __future__ import annotations

import cv2
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from nao_fusion.data import objects as objects_data
from nao_fusion.sim import objects as objects_mod
from nao_fusion.vision import features2d

__all__ = [
    "annotate_confusion",
    "confusion_shares",
    "crop_to_mask",
    "draw_keypoints",
    "draw_matches",
    "plot_cloud",
    "plot_condition_rates",
    "plot_confusion",
    "plot_gallery",
    "plot_rates",
    "plot_shot",
]


def crop_to_mask(image: np.ndarray, mask: np.ndarray, size: int = 160) -> tuple[np.ndarray, tuple]:
    """A ``size`` × ``size`` crop centred on the mask's centroid (clipped to the image).

    Returns the crop and its (row, column) offset.
    """
    rows, cols = np.nonzero(mask)
    h, w = mask.shape
    cy = int(rows.mean()) if rows.size else h // 2
    cx = int(cols.mean()) if cols.size else w // 2
    r0 = int(np.clip(cy - size // 2, 0, max(h - size, 0)))
    c0 = int(np.clip(cx - size // 2, 0, max(w - size, 0)))
    return image[r0 : r0 + size, c0 : c0 + size], (r0, c0)


def plot_gallery(
    views: pd.DataFrame, root, cameras=("nao", "ip", "xtion"), yaw: float = 0.0, size: int = 150
) -> plt.Figure:
    """Objects gallery: one row per camera, one column per object (learning view at ``yaw``);
    the Xtion row shows its depth image."""
    learn = views[(views.split == "learn") & np.isclose(views.yaw_deg, yaw)]
    objs = [o.name for o in objects_mod.OBJECTS]
    fig, axes = plt.subplots(len(cameras), len(objs), figsize=(1.6 * len(objs), 1.7 * len(cameras)))
    for j, name in enumerate(objs):
        vid = learn[learn.object == name].view_id.iloc[0]
        for i, cam in enumerate(cameras):
            img = objects_data.read_view(root, vid, cam)
            ax = axes[i, j]
            if cam == "xtion" and "depth_m" in img:
                crop, _ = crop_to_mask(img["depth_m"], img["mask"], size)
                valid = crop[crop > 0]
                lo, hi = np.percentile(valid, [2, 60]) if valid.size else (0, 1)
                ax.imshow(np.where(crop > 0, crop, np.nan), cmap="viridis_r", vmin=lo, vmax=hi)
            else:
                ax.imshow(crop_to_mask(img["rgb"], img["mask"], size)[0])
            ax.set_xticks([])
            ax.set_yticks([])
            ax.grid(False)
            if i == 0:
                ax.set_title(name.replace("_", "\n"), fontsize=8)
            if j == 0:
                ax.set_ylabel(cam + (" depth" if cam == "xtion" else ""), fontsize=8)
    fig.tight_layout()
    return fig


def draw_keypoints(
    ax, rgb: np.ndarray, feats: features2d.Features, mask=None, size: int = 200
) -> None:
    """Show ``rgb`` (cropped around ``mask``) with the keypoints as circles of their scale."""
    if mask is not None:
        crop, (r0, c0) = crop_to_mask(rgb, mask, size)
    else:
        crop, (r0, c0) = rgb, (0, 0)
    ax.imshow(crop)
    pts = feats.points - np.array([c0, r0])
    inside = (
        (pts[:, 0] >= 0)
        & (pts[:, 1] >= 0)
        & (pts[:, 0] < crop.shape[1])
        & (pts[:, 1] < crop.shape[0])
    )
    for (x, y), s in zip(pts[inside], feats.sizes[inside], strict=True):
        ax.add_patch(plt.Circle((x, y), s / 2, fill=False, lw=0.7, color="yellow"))
    ax.plot(pts[inside, 0], pts[inside, 1], "r.", ms=2)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.grid(False)


def _crop_features(rgb, feats: features2d.Features, mask, size):
    if mask is None:
        return rgb, feats
    crop, (r0, c0) = crop_to_mask(rgb, mask, size)
    shifted = features2d.Features(
        feats.points - np.array([c0, r0], np.float32),
        feats.sizes,
        feats.angles,
        feats.responses,
        feats.descriptors,
        feats.method,
    )
    return crop, shifted


def draw_matches(
    query_rgb,
    query: features2d.Features,
    train_rgb,
    train: features2d.Features,
    ratio: float = 0.8,
    max_lines: int = 40,
    query_mask=None,
    train_mask=None,
    size: int = 220,
) -> np.ndarray:
    """Side-by-side image of the two-NN matches of ``query`` in ``train`` passing Lowe's
    plain ratio test (``cv2.drawMatches``); at most ``max_lines`` strongest are drawn. With
    masks, both images are cropped to ``size`` pixels around their object."""
    dist, idx = features2d.knn2(query.descriptors, train.descriptors, query.norm)
    good = np.flatnonzero(dist[:, 0] < ratio * dist[:, 1])
    good = good[np.argsort(dist[good, 0])][:max_lines]
    matches = [cv2.DMatch(int(q), int(idx[q, 0]), float(dist[q, 0])) for q in good]
    q_img, q_f = _crop_features(query_rgb, query, query_mask, size)
    t_img, t_f = _crop_features(train_rgb, train, train_mask, size)
    return cv2.drawMatches(
        np.ascontiguousarray(q_img),
        q_f.cv_keypoints(),
        np.ascontiguousarray(t_img),
        t_f.cv_keypoints(),
        matches,
        None,
        matchColor=(255, 255, 0),
        singlePointColor=None,
        flags=cv2.DrawMatchesFlags_NOT_DRAW_SINGLE_POINTS,
    )


def plot_cloud(
    ax, points: np.ndarray, keypoints: np.ndarray | None = None, max_points: int = 4000
) -> None:
    """3D scatter of an object's cloud (camera frame, z = depth), keypoints in red."""
    step = max(1, len(points) // max_points)
    p = points[::step]
    ax.scatter(p[:, 0], p[:, 2], -p[:, 1], c=p[:, 2], s=1, cmap="viridis_r")
    if keypoints is not None and len(keypoints):
        ax.scatter(keypoints[:, 0], keypoints[:, 2], -keypoints[:, 1], c="red", s=6)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("depth z (m)")
    ax.set_zlabel("−y (m)")
    span = np.ptp(points, axis=0).max() / 2 if len(points) else 0.1
    mid = points.mean(axis=0) if len(points) else np.zeros(3)
    ax.set_xlim(mid[0] - span, mid[0] + span)
    ax.set_ylim(mid[2] - span, mid[2] + span)
    ax.set_zlim(-mid[1] - span, -mid[1] + span)


def plot_shot(ax, descriptor: np.ndarray, title: str = "") -> None:
    """A SHOT352 descriptor as its 32 volumes × 11 cosine bins (PCL's layout)."""
    d = np.asarray(descriptor).reshape(32, 11)
    ax.imshow(d.T, aspect="auto", cmap="magma", origin="lower")
    ax.set_xlabel("volume (8 azimuth × 2 elevation × 2 radial)")
    ax.set_ylabel("cos θ bin")
    ax.grid(False)
    if title:
        ax.set_title(title, fontsize=9)


def confusion_shares(cm: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """The counts of a confusion matrix and their row shares (rows with no count stay 0)."""
    counts = cm.to_numpy(dtype=float)
    return counts, counts / np.maximum(counts.sum(axis=1, keepdims=True), 1)


def annotate_confusion(ax, counts: np.ndarray, rates: np.ndarray) -> list:
    """Write each non-zero count in its cell (white on the dark cells); returns the texts."""
    return [
        ax.text(
            j,
            i,
            int(c),
            ha="center",
            va="center",
            fontsize=7,
            color="white" if rates[i, j] > 0.5 else "black",
        )
        for (i, j), c in np.ndenumerate(counts)
        if c
    ]


def plot_confusion(ax, cm: pd.DataFrame, title: str = "", colorbar: bool = True):
    """Row-normalised confusion matrix (rows: true object, columns: decision, + none).

    Cells are coloured by the share of the true object's test views given that decision
    and annotated with the counts; axes are labelled and, with ``colorbar``, a colour bar
    gives the share. Returns the image (for a shared colour bar).
    """
    counts, rates = confusion_shares(cm)
    im = ax.imshow(rates, vmin=0, vmax=1, cmap="Blues")
    annotate_confusion(ax, counts, rates)
    ax.set_xticks(range(cm.shape[1]), cm.columns, rotation=90, fontsize=7)
    ax.set_yticks(range(cm.shape[0]), cm.index, fontsize=7)
    ax.set_xlabel("decided object (none = no decision)", fontsize=8)
    ax.set_ylabel("true object", fontsize=8)
    ax.grid(False)
    if colorbar:
        cb = ax.figure.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
        cb.set_label("share of the true object's test views", fontsize=7)
        cb.ax.tick_params(labelsize=7)
    if title:
        ax.set_title(title, fontsize=9)
    return im


def _error_bars(rates: pd.DataFrame, value: str) -> np.ndarray | None:
    """(2, n) distances from each rate to its interval's ends, or None without intervals."""
    if not {"ci_low", "ci_high"} <= set(rates.columns):
        return None
    v = rates[value].to_numpy(float)
    return np.stack([v - rates.ci_low.to_numpy(float), rates.ci_high.to_numpy(float) - v])


def plot_rates(ax, rates: pd.DataFrame, rule: str = "dempster") -> None:
    """Bar chart of the overall recognition rate of each sensor set (single cameras and the
    fusions under ``rule``) with its 95 % bootstrap interval when ``rates`` has one
    (``ci_low``, ``ci_high``); ``rates`` is
    :func:`nao_fusion.studies.object_results.overall_rates`."""
    sel = rates[(rates.rule == "none") | (rates.rule == rule)]
    colours = ["#4c72b0" if r == "none" else "#dd8452" for r in sel.rule]
    err = _error_bars(sel, "recognition_rate")
    ax.bar(sel.combination, sel.recognition_rate, color=colours, yerr=err, capsize=3)
    top = sel.recognition_rate.to_numpy(float) if err is None else sel.ci_high.to_numpy(float)
    for x, (v, t) in enumerate(zip(sel.recognition_rate, top, strict=True)):
        ax.text(x, t + 0.015, f"{v:.2f}", ha="center", fontsize=8)
    ax.set_ylim(0, 1.1)
    ax.set_ylabel("recognition rate (share of test views)")
    ax.set_xlabel("sensor set")
    ax.tick_params(axis="x", rotation=30)
    n = f", n = {int(sel.n.iloc[0])} test views" if "n" in sel.columns else ""
    bars = "" if err is None else "; bars: 95 % bootstrap intervals"
    ax.set_title(f"single cameras (blue) and {rule} fusions (orange){n}{bars}", fontsize=9)


def plot_condition_rates(ax, rates: pd.DataFrame, xlabel: str = "") -> None:
    """Recognition rate per condition value and sensor set, with 95 % intervals.

    ``rates`` is :func:`nao_fusion.studies.object_results.condition_rates` for one
    condition: grouped points (one group per condition value, one marker per sensor set)
    with error bars; the number of test views of each value is written under its label.
    """
    if rates.empty:
        raise ValueError("rates: expected rows of condition_rates, got an empty table")
    values = list(dict.fromkeys(rates["value"]))
    methods = list(dict.fromkeys(rates["method"]))
    width = 0.8 / len(methods)
    markers = "osD^v<>"
    for m, method in enumerate(methods):
        d = rates[rates.method == method].set_index("value").reindex(values)
        x = np.arange(len(values)) + (m - (len(methods) - 1) / 2) * width
        ax.errorbar(
            x,
            d.rate,
            yerr=_error_bars(d, "rate"),
            fmt=markers[m % len(markers)],
            ms=4,
            capsize=2,
            label=method,
        )
    n = rates.groupby("value", sort=False).n.first().reindex(values)
    ax.set_xticks(
        range(len(values)), [f"{v}\nn = {int(k)}" for v, k in zip(values, n, strict=True)]
    )
    ax.tick_params(axis="x", labelsize=7)
    ax.set_ylim(-0.02, 1.05)
    ax.set_ylabel("recognition rate")
    ax.set_xlabel(xlabel or str(rates["condition"].iloc[0]))
