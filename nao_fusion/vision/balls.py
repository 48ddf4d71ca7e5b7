"""Finding balls with the Hough circle transform and measuring their mean colour.

Thesis §2.1–2.2: the NAO finds the ball with a Hough transform (§2.1.2) and feeds the mean
H, S, V (or L, a, b) of the ball's pixels to the Sugeno system. Neither the Hough parameters
nor the pixel selection are available (docs/thesis.md §2.6); ours are documented below.

Which channel
-------------
A plain grey image hides dark blue balls: their luminance is close to that of a beige floor
(docs/design.md §7.2). Balls are *saturated* and rooms are not, so :func:`find_balls` runs on the
**saturation** channel S = (max − min)/max of (R, G, B) by default, after a Gaussian blur
that tames the noise of dark pixels. ``channel`` also offers ``"chroma"`` (max − min),
``"value"`` (max) and ``"grey"`` (for comparison). The default parameters
(:data:`HOUGH_DEFAULTS`) were chosen with :func:`tune_hough` on the *calibration* split of
the ``balls`` dataset only (never the test split); see that function.

Pixels that count for the mean colour
-------------------------------------
Our choice (thesis: not available): the disc of radius ``inner × r`` (``inner`` = 0.8, so a
misplaced or too large circle does not pick up floor pixels on the rim, where the shading is
also darkest), minus clipped pixels (a channel at 255) and minus specular highlights: pixels
whose V lies in the top ``highlight_quantile`` (10 %) of the disc *and* whose S is below the
disc's median S (highlights of glossy plastic are bright and desaturated).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import NamedTuple

import cv2
import numpy as np
import pandas as pd

from nao_fusion import config
from nao_fusion.core import colours
from nao_fusion.core.scalars import is_real_number, is_whole_number
from nao_fusion.vision.white_balance import WhiteBalance

__all__ = [
    "HOUGH_DEFAULTS",
    "TUNING_GRID",
    "Ball",
    "Detections",
    "check_hough_params",
    "detection_channel",
    "detection_rates",
    "find_balls",
    "hough_circles",
    "hough_input",
    "match_detections",
    "mean_colour",
    "mean_colours",
    "tune_hough",
]

CHANNELS = ("saturation", "chroma", "value", "grey")

#: The grid searched by ``nao_fusion.data.balls.tune_detection("balls", TUNING_GRID,
#: scene_step=3)`` (every third calibration scene of ``balls``: 90 images, 270 balls).
TUNING_GRID: dict = {
    "channel": ["saturation", "chroma"],
    "blur": [1.0, 1.5, 2.0],
    "param1": [60.0, 100.0, 150.0],
    "param2": [0.75, 0.85],
}

#: Parameters of :func:`find_balls` (OpenCV ``HOUGH_GRADIENT_ALT``), chosen by
#: :func:`tune_hough` over :data:`TUNING_GRID` on the calibration split of ``balls`` only:
#: best F1 = 2PR/(P+R) over all cameras and lightings (saturation, blur 2.0, param1 150,
#: param2 0.85: recall 0.933, precision 0.988, F1 0.960, ≈ 0.06 s per image; the best
#: ``chroma`` setting reached F1 0.915, recall 0.859). ``param1``: Canny high threshold;
#: ``param2``: minimum circle "perfectness" in [0, 1]; ``dp``: accumulator resolution;
#: ``min_dist``: pixels between centres; radii in pixels; ``blur``: Gaussian σ (pixels)
#: before the transform.
HOUGH_DEFAULTS: dict = {
    "channel": "saturation",
    "blur": 2.0,
    "dp": 1.0,
    "param1": 150.0,
    "param2": 0.85,
    "min_dist": 8.0,
    "min_radius": 4,
    "max_radius": 80,
}


class Ball(NamedTuple):
    """One circle: centre (x, y) and radius r, in pixels (OpenCV convention)."""

    x: float
    y: float
    r: float


@dataclass(frozen=True)
class Detections:
    """Circles found in one image.

    Attributes
    ----------
    centres : ndarray (N, 2) float
        (x, y) pixel coordinates (x = column, y = row; pixel centres at integers).
    radii : ndarray (N,) float
        Radii in pixels.

    Iterating yields :class:`Ball` tuples, in OpenCV's order (strongest first).
    """

    centres: np.ndarray
    radii: np.ndarray

    def __len__(self) -> int:
        return int(self.radii.shape[0])

    def __iter__(self):
        for (x, y), r in zip(self.centres, self.radii, strict=True):
            yield Ball(float(x), float(y), float(r))

    def __getitem__(self, i: int) -> Ball:
        return Ball(float(self.centres[i, 0]), float(self.centres[i, 1]), float(self.radii[i]))


def _check_image(image, argument: str = "image") -> np.ndarray:
    arr = np.asarray(image)
    if arr.ndim != 3 or arr.shape[2] != 3:
        raise ValueError(f"{argument}: expected an (H, W, 3) colour image, got shape {arr.shape}")
    if arr.dtype != np.uint8:
        raise ValueError(f"{argument}: expected dtype uint8, got {arr.dtype}")
    if arr.shape[0] == 0 or arr.shape[1] == 0:
        raise ValueError(f"{argument}: expected at least one pixel, got shape {arr.shape}")
    return arr


#: Largest radius (pixels) :func:`find_balls` accepts: far above any image here, far below
#: the C ``int`` OpenCV converts it to.
MAX_RADIUS_PX = 100_000

#: Largest Gaussian σ (pixels) of the blur before the transform.
MAX_BLUR_PX = 50.0


def _real(params: Mapping, key: str, low: float, high: float, *, open_low: bool) -> float:
    value = params[key]
    if not is_real_number(value):
        raise TypeError(f"{key}: expected a number, got {value!r} ({type(value).__name__})")
    v = float(value)
    if not (math.isfinite(v) and (v > low if open_low else v >= low) and v <= high):
        bracket = "(" if open_low else "["
        raise ValueError(f"{key}: expected a finite number in {bracket}{low:g}, {high:g}], got {v}")
    return v


def _pixels(params: Mapping, key: str, low: int) -> int:
    value = params[key]
    integral = is_whole_number(value) or (
        isinstance(value, float) and math.isfinite(value) and value.is_integer()
    )
    if not integral:
        raise TypeError(f"{key}: expected a whole number of pixels, got {value!r}")
    v = int(value)
    if not low <= v <= MAX_RADIUS_PX:
        raise ValueError(f"{key}: expected pixels in [{low}, {MAX_RADIUS_PX}], got {v}")
    return v


def check_hough_params(params: Mapping | None = None) -> dict:
    """:data:`HOUGH_DEFAULTS` overridden by ``params``, every value checked.

    ``channel`` one of the channels; ``blur`` σ in [0, 50] px; ``dp`` in (0, 100];
    ``param1`` (Canny high threshold) > 0; ``param2`` (circle perfectness of
    ``HOUGH_GRADIENT_ALT``) in (0, 1); ``min_dist`` > 0 px; ``min_radius`` ≥ 0 and
    ``max_radius`` ≥ 1 whole pixels, ``min_radius ≤ max_radius ≤ 100 000`` — so that OpenCV
    never sees a value it would reject with ``cv2.error`` or silently misread (a NaN blur,
    an empty radius range).

    Raises
    ------
    TypeError
        A value of the wrong type (naming the parameter).
    ValueError
        An unknown parameter, or a value out of range (naming the parameter).
    """
    params = {} if params is None else params
    if not isinstance(params, Mapping):
        raise TypeError(
            f"params: expected a mapping of Hough parameters, got {type(params).__name__}"
        )
    unknown = set(params) - set(HOUGH_DEFAULTS)
    if unknown:
        raise ValueError(
            f"params: unknown Hough parameter(s) {sorted(unknown, key=str)}; "
            f"expected {sorted(HOUGH_DEFAULTS)}"
        )
    p = {**HOUGH_DEFAULTS, **params}
    if not isinstance(p["channel"], str) or p["channel"] not in CHANNELS:
        raise ValueError(f"channel: expected one of {CHANNELS}, got {p['channel']!r}")
    out = {
        "channel": p["channel"],
        "blur": _real(p, "blur", 0.0, MAX_BLUR_PX, open_low=False),
        "dp": _real(p, "dp", 0.0, 100.0, open_low=True),
        "param1": _real(p, "param1", 0.0, 1e6, open_low=True),
        "param2": _real(p, "param2", 0.0, 1.0 - 1e-9, open_low=True),
        "min_dist": _real(p, "min_dist", 0.0, 1e6, open_low=True),
        "min_radius": _pixels(p, "min_radius", 0),
        "max_radius": _pixels(p, "max_radius", 1),
    }
    if out["min_radius"] > out["max_radius"]:
        raise ValueError(
            f"min_radius, max_radius: expected min_radius ≤ max_radius, got "
            f"{out['min_radius']} > {out['max_radius']}"
        )
    return out


def detection_channel(image, channel: str = "saturation", *, order: str = "rgb") -> np.ndarray:
    """The single-channel uint8 image the Hough transform runs on.

    Parameters
    ----------
    image : ndarray (H, W, 3) uint8
    channel : {"saturation", "chroma", "value", "grey"}
        S·255 = (max − min)/max·255, max − min, max, or luma (OpenCV's grey).
    order : {"rgb", "bgr"}
    """
    img = _check_image(image)
    if order not in ("rgb", "bgr"):
        raise ValueError(f"order: expected 'rgb' or 'bgr', got {order!r}")
    if channel == "grey":
        return cv2.cvtColor(img, cv2.COLOR_RGB2GRAY if order == "rgb" else cv2.COLOR_BGR2GRAY)
    if channel not in CHANNELS:
        raise ValueError(f"channel: expected one of {CHANNELS}, got {channel!r}")
    planes = cv2.split(img)
    mx = cv2.max(cv2.max(planes[0], planes[1]), planes[2])
    if channel == "value":
        return mx
    chroma = cv2.subtract(mx, cv2.min(cv2.min(planes[0], planes[1]), planes[2]))
    if channel == "chroma":
        return chroma
    # S·255 = round((max − min)·255 / max), 0 where max = 0: OpenCV's division gives, for
    # every (max, max − min) pair of uint8 values, exactly the float32 formula of
    # _saturation_lut (checked on all 32 896 pairs, tests/test_balls.py), 3× faster than
    # looking the table up per pixel
    return cv2.divide(chroma, mx, scale=255.0)


@functools.cache
def _saturation_lut() -> np.ndarray:
    """S·255 = round((max − min)·255 / max) for every (max, max − min) pair of uint8 values.

    The definition of the saturation channel, as a (256, 256) table of the float32 formula
    (the reference of :func:`detection_channel`'s OpenCV division).
    """
    mx, chroma = np.meshgrid(np.arange(256), np.arange(256), indexing="ij")
    s = chroma.astype(np.float32) * 255.0 / np.maximum(mx, 1).astype(np.float32)
    return np.round(s).astype(np.uint8)


def find_balls(image, *, order: str = "rgb", **params) -> Detections:
    """Find balls (circles) with OpenCV's Hough circle transform (thesis §2.1.2).

    Parameters
    ----------
    image : ndarray (H, W, 3) uint8
        Colour image.
    order : {"rgb", "bgr"}
        Channel order (``nao_fusion.sim`` images are RGB; ``cv2.imread`` gives BGR).
    **params
        Overrides of :data:`HOUGH_DEFAULTS` (``channel``, ``blur``, ``dp``, ``param1``,
        ``param2``, ``min_dist``, ``min_radius``, ``max_radius``).

    Returns
    -------
    Detections
        Possibly empty (``len(d) == 0``): "no ball" is a valid answer, not an error.

    Raises
    ------
    ValueError
        Wrong image shape/dtype or an empty image, unknown parameter or channel, a parameter
        out of range (:func:`check_hough_params`).
    TypeError
        A parameter of the wrong type.

    Examples
    --------
    >>> img = np.full((120, 160, 3), 128, np.uint8)
    >>> _ = cv2.circle(img, (80, 60), 20, (200, 30, 30), -1)
    >>> d = find_balls(img)
    >>> len(d), [round(v) for v in d[0]]
    (1, [80, 60, 20])
    """
    p = check_hough_params(params)
    return hough_circles(hough_input(image, p, order=order), p)


def hough_input(image, params: Mapping, *, order: str = "rgb") -> np.ndarray:
    """The image :func:`find_balls` gives the Hough transform: the detection channel, blurred.

    ``params`` are checked parameters (:func:`check_hough_params`). Returns (H, W) uint8.
    """
    chan = detection_channel(image, params["channel"], order=order)
    if params["blur"] > 0:
        chan = cv2.GaussianBlur(chan, (0, 0), float(params["blur"]))
    return chan


def hough_circles(chan: np.ndarray, params: Mapping, offset=(0, 0)) -> Detections:
    """OpenCV's ``HOUGH_GRADIENT_ALT`` on a prepared channel (:func:`hough_input`).

    ``params`` are checked parameters; ``offset`` (x, y) in pixels is added to the centres
    (where ``chan`` is a window of a larger image).
    """
    circles = cv2.HoughCircles(
        chan,
        cv2.HOUGH_GRADIENT_ALT,
        dp=float(params["dp"]),
        minDist=float(params["min_dist"]),
        param1=float(params["param1"]),
        param2=float(params["param2"]),
        minRadius=int(params["min_radius"]),
        maxRadius=int(params["max_radius"]),
    )
    if circles is None:
        return Detections(np.zeros((0, 2)), np.zeros(0))
    c = circles[0].astype(np.float64)
    return Detections(c[:, :2] + np.asarray(offset, dtype=np.float64), c[:, 2].copy())


#: Largest |x|, |y| or r of a ball, in pixels (OpenCV's int range; no image is larger).
_MAX_BALL_PX = 2.0**31


def _as_ball(ball) -> Ball:
    try:
        x, y, r = (float(v) for v in ball)
    except (TypeError, ValueError):
        raise TypeError(f"ball: expected (x, y, r) in pixels, got {ball!r}") from None
    if not (np.isfinite([x, y, r]).all() and r > 0):
        raise ValueError(f"ball: expected finite (x, y) and r > 0, got {(x, y, r)}")
    if max(abs(x), abs(y), r) > _MAX_BALL_PX:
        # squared distances of larger ones overflow a float (OverflowError, or inf)
        raise ValueError(f"ball: expected |x|, |y| and r at most 2**31 pixels, got {(x, y, r)}")
    return Ball(x, y, r)


def ball_pixels(
    image,
    ball,
    *,
    order: str = "rgb",
    inner: float = 0.8,
    highlight_quantile: float = 0.10,
) -> np.ndarray:
    """The pixels of ``ball`` used for its mean colour, RGB uint8, shape (M, 3).

    See the module docstring for the selection (inner disc, no clipped pixels, no highlights).
    """
    img = _check_image(image)
    b = _as_ball(ball)
    if not 0 < inner <= 1:
        raise ValueError(f"inner: expected a fraction of the radius in (0, 1], got {inner!r}")
    if not 0 <= highlight_quantile < 1:
        raise ValueError(f"highlight_quantile: expected [0, 1), got {highlight_quantile!r}")
    h, w = img.shape[:2]
    rad = inner * b.r
    x0, x1 = max(int(np.floor(b.x - rad)), 0), min(int(np.ceil(b.x + rad)) + 1, w)
    y0, y1 = max(int(np.floor(b.y - rad)), 0), min(int(np.ceil(b.y + rad)) + 1, h)
    if x0 >= x1 or y0 >= y1:
        raise ValueError(f"ball: {tuple(b)} lies outside the {w}×{h} image")
    # squared distances by broadcasting a row and a column (the same numbers as a full grid)
    dy2 = (np.arange(y0, y1)[:, None] - b.y) ** 2
    dx2 = (np.arange(x0, x1)[None, :] - b.x) ** 2
    disc = dx2 + dy2 <= max(rad, 0.5) ** 2
    px = img[y0:y1, x0:x1][disc]
    if order == "bgr":
        px = px[:, ::-1]
    elif order != "rgb":
        raise ValueError(f"order: expected 'rgb' or 'bgr', got {order!r}")
    if px.shape[0] == 0:
        raise ValueError(f"ball: {tuple(b)} covers no pixel centre of the image")
    brightest = px.max(axis=1)
    keep = brightest < 255
    if highlight_quantile > 0 and px.shape[0] >= 10:
        v = brightest.astype(np.float32)
        s = (v - px.min(axis=1)) / np.maximum(v, 1)
        keep &= ~((v >= np.quantile(v, 1 - highlight_quantile)) & (s < np.median(s)))
    return px[keep] if keep.sum() >= max(3, 0.25 * px.shape[0]) else px


def _mean_hsv(hsv: np.ndarray) -> np.ndarray:
    """Mean of HSV samples (M, 3): hue by the S-weighted circular mean, S and V arithmetic."""
    h = np.radians(hsv[:, 0])
    wgt = hsv[:, 1]
    if wgt.sum() <= 1e-12:  # achromatic: hue undefined, reported as 0 like colours.to_hsv
        hue = 0.0
    else:
        hue = np.degrees(np.arctan2((wgt * np.sin(h)).sum(), (wgt * np.cos(h)).sum())) % 360.0
    return np.array([hue, hsv[:, 1].mean(), hsv[:, 2].mean()])


def mean_colour(
    image,
    ball,
    space: str = "hsv",
    *,
    order: str = "rgb",
    white_balance: WhiteBalance | None = None,
    **selection,
) -> np.ndarray:
    """Mean colour of a ball's pixels in HSV or CIE L*a*b* (thesis §2.2, §2.4).

    Parameters
    ----------
    image : ndarray (H, W, 3) uint8
    ball : Ball or (x, y, r)
        Circle in pixels (e.g. one element of :func:`find_balls`'s result).
    space : {"hsv", "lab"}
    order : {"rgb", "bgr"}
    white_balance : WhiteBalance, optional
        A white balance of this image (:mod:`nao_fusion.vision.white_balance`), applied to
        the selected pixels before the conversion; the selection itself (clipped pixels,
        highlights) is made on the pixels as the camera delivered them. Default: none, the
        colours as they come (docs/design.md §4.38).
    **selection
        ``inner`` (fraction of the radius, default 0.8) and ``highlight_quantile``
        (default 0.1), see :func:`ball_pixels`.

    Returns
    -------
    ndarray (3,)
        HSV: H in degrees [0, 360) — the **circular** mean of the hues weighted by each
        pixel's S (a plain mean of 350° and 10° would give 180°, and grey pixels carry no
        hue) — and arithmetic means of S, V in [0, 1]. Lab: arithmetic means of L* [0, 100],
        a*, b* (CIE units, D65), by :func:`nao_fusion.core.colours.to_lab`.

    Examples
    --------
    >>> img = np.zeros((50, 50, 3), np.uint8)
    >>> img[:, :25] = (250, 0, 40)   # hue ≈ 350.4°
    >>> img[:, 25:] = (250, 40, 0)   # hue ≈ 9.6°
    >>> h, s, v = mean_colour(img, (24.5, 24.5, 20.0), "hsv", highlight_quantile=0)
    >>> bool(min(h, 360 - h) < 1.0), float(round(s, 2))
    (True, 1.0)
    """
    px = ball_pixels(image, ball, order=order, **selection)
    if white_balance is not None:
        if not isinstance(white_balance, WhiteBalance):
            raise TypeError(
                "white_balance: expected a nao_fusion.vision.white_balance.WhiteBalance, "
                f"got {type(white_balance).__name__}"
            )
        px = white_balance.apply(px)
    if space == "hsv":
        return _mean_hsv(colours.to_hsv(px))
    if space == "lab":
        return colours.to_lab(px).mean(axis=0)
    raise ValueError(f"space: expected 'hsv' or 'lab', got {space!r}")


def mean_colours(
    image,
    balls,
    space: str = "hsv",
    *,
    order: str = "rgb",
    white_balance: WhiteBalance | None = None,
    **selection,
):
    """:func:`mean_colour` of every ball of ``balls`` (Detections or (N, 3)); shape (N, 3)."""
    out = [
        mean_colour(image, b, space, order=order, white_balance=white_balance, **selection)
        for b in balls
    ]
    return np.array(out).reshape(-1, 3)


def match_detections(
    detections: Detections,
    truth_centres,
    truth_radii,
    *,
    centre_tolerance: float = 0.5,
    radius_range: tuple[float, float] = (0.5, 1.6),
) -> np.ndarray:
    """Match detected circles to true balls.

    A detection matches a true ball when its centre lies within
    ``max(centre_tolerance × r_true, 3 px)`` of the true centre and its radius within
    ``radius_range × r_true``; each detection matches at most one ball (greedy, nearest
    first). Our criterion (thesis: not available).

    Parameters
    ----------
    detections : Detections
    truth_centres : array (K, 2)
    truth_radii : array (K,)

    Returns
    -------
    ndarray (K,) int
        Index of the matching detection for each true ball, −1 if none.
    """
    tc = np.asarray(truth_centres, dtype=float).reshape(-1, 2)
    tr = np.asarray(truth_radii, dtype=float).reshape(-1)
    if tc.shape[0] != tr.shape[0]:
        raise ValueError(
            f"truth_radii: expected {tc.shape[0]} radii (one per centre), got {tr.shape[0]}"
        )
    out = np.full(tc.shape[0], -1)
    if len(detections) == 0 or tc.shape[0] == 0:
        return out
    d = np.linalg.norm(detections.centres[None, :, :] - tc[:, None, :], axis=2)  # (K, N)
    ratio = detections.radii[None, :] / tr[:, None]
    ok = (d <= np.maximum(centre_tolerance * tr, 3.0)[:, None]) & (ratio >= radius_range[0])
    ok &= ratio <= radius_range[1]
    cand = np.argwhere(ok)
    used_t, used_d = set(), set()
    for k, j in cand[np.argsort(d[ok], kind="stable")]:
        if k not in used_t and j not in used_d:
            out[k] = j
            used_t.add(k)
            used_d.add(j)
    return out


def tune_hough(frames, grid: dict, *, progress: bool = False) -> pd.DataFrame:
    """Grid-search :func:`find_balls` parameters on labelled frames (use the calibration split).

    Parameters
    ----------
    frames : iterable of (image, truth)
        ``image`` RGB uint8; ``truth`` a DataFrame with ``centre_x``, ``centre_y``,
        ``radius_px`` and ``visible`` (as :func:`nao_fusion.sim.scenes.ball_truth` gives).
    grid : dict
        Parameter name → list of values (the product is searched); others take defaults.

    Returns
    -------
    pandas.DataFrame
        One row per parameter set: the parameters, ``recall``, ``precision``, ``f1`` and
        ``seconds`` (mean time per image, detection + matching), sorted by decreasing F1
        (ties: higher recall first).
    """
    import itertools
    import time

    frames = list(frames)
    keys = sorted(grid)
    rows = []
    combos = list(itertools.product(*(grid[k] for k in keys)))
    it = combos
    if progress and config.progress_enabled():
        from tqdm.auto import tqdm

        it = tqdm(combos, desc="tune_hough")
    for values in it:
        params = dict(zip(keys, values, strict=True))
        tp = n_true = n_det = 0
        t0 = time.perf_counter()
        for image, truth in frames:
            det = find_balls(image, **params)
            vis = truth[truth["visible"]]
            match = match_detections(det, vis[["centre_x", "centre_y"]], vis["radius_px"])
            tp += int((match >= 0).sum())
            n_true += len(vis)
            n_det += len(det)
        rec = tp / n_true if n_true else np.nan
        prec = tp / n_det if n_det else np.nan
        f1 = 2 * rec * prec / (rec + prec) if rec + prec > 0 else 0.0
        secs = (time.perf_counter() - t0) / max(len(frames), 1)
        rows.append({**params, "recall": rec, "precision": prec, "f1": f1, "seconds": secs})
    table = pd.DataFrame(rows)
    return table.sort_values(["f1", "recall"], ascending=False, kind="stable").reset_index(
        drop=True
    )


def detection_rates(frames: pd.DataFrame, by=("camera", "lighting")) -> pd.DataFrame:
    """Detection recall and precision against ground truth, per group.

    Parameters
    ----------
    frames : pandas.DataFrame
        One row per image with integer columns ``n_visible`` (true balls a detector should
        find), ``n_detections`` (circles returned) and ``n_matched`` (true balls matched by
        :func:`match_detections`), plus the grouping columns — the ``frames`` table of a
        ``balls`` dataset (:func:`nao_fusion.data.registry.load_table` with ``"frames"``).
    by : sequence of str
        Grouping columns (default camera × lighting); ``()`` for one overall row.

    Returns
    -------
    pandas.DataFrame
        ``by`` columns, ``images``, ``balls``, ``detections``, ``matched``,
        ``recall`` = matched / balls, ``precision`` = matched / detections.
    """
    need = {"n_visible", "n_detections", "n_matched", *by}
    missing = need - set(frames.columns)
    if missing:
        raise ValueError(f"frames: missing column(s) {sorted(missing)}")
    agg = {
        "images": ("n_visible", "size"),
        "balls": ("n_visible", "sum"),
        "detections": ("n_detections", "sum"),
        "matched": ("n_matched", "sum"),
    }
    if by:
        out = frames.groupby(list(by), sort=True).agg(**agg).reset_index()
    else:
        out = frames.assign(_all=0).groupby("_all").agg(**agg).reset_index(drop=True)
    out["recall"] = out["matched"] / out["balls"].where(out["balls"] > 0)
    out["precision"] = out["matched"] / out["detections"].where(out["detections"] > 0)
    return out
