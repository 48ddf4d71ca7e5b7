"""The nine colour terms, the colour scale, and colour-space conversion with stated units.

Thesis §2.2 (colour spaces) and §2.4.3 (Table 2.1, the numbers assigned to the colours).

Units used everywhere in ``nao_fusion``:

============  =======================  ==========================================
space         channel                  unit / range
============  =======================  ==========================================
RGB           R, G, B                  sRGB, float in [0, 1] (or uint8 0–255 input)
HSV           H                        degrees, [0, 360)
HSV           S, V                     [0, 1]
CIE L*a*b*    L*                       [0, 100]
CIE L*a*b*    a*, b*                   CIE units (about −128 … +128), D65, 2°
============  =======================  ==========================================

Traps guarded here (see docs/design.md §7.2): OpenCV's uint8 HSV stores H/2 in
[0, 180); OpenCV's float ``RGB2Lab`` expects [0, 1] input and silently clips 0–255 input,
and approximates the sRGB curve (differences up to 0.3 L*a*b* units against the CIE
formulas). We therefore convert with scikit-image (exact CIE formulas, float64) and reject
a float image whose values lie outside [0, 1] instead of guessing its scale.
"""

from __future__ import annotations

import numpy as np
from skimage import color as _skcolor

#: The nine colour terms, in the thesis's order (§2.1; Table 2.1).
COLOURS: tuple[str, ...] = (
    "blue",
    "purple",
    "pink",
    "red",
    "brown",
    "orange",
    "yellow",
    "green",
    "cyan",
)

#: Colour scale: term -> constant of the Sugeno rule conclusions.
#: Thesis: Blue = 1 (Table 2.3 caption); the other values are not available. Our choice
#: (docs/design.md §4.1): 1…9 in the thesis's list order, because that order follows the hue
#: circle. (The French summary's "orange = 5" contradicts the list order; the list wins.)
SCALE: dict[str, int] = {name: k + 1 for k, name in enumerate(COLOURS)}

#: Length of the colour scale seen as a circle: Cyan (9) is next to Blue (1) (docs/design.md §4.2).
SCALE_PERIOD: int = len(COLOURS)

#: A representative sRGB colour per term, for drawing only (not used by any algorithm).
DISPLAY_RGB: dict[str, tuple[float, float, float]] = {
    "blue": (0.12, 0.25, 0.85),
    "purple": (0.50, 0.18, 0.65),
    "pink": (0.98, 0.45, 0.70),
    "red": (0.85, 0.10, 0.10),
    "brown": (0.50, 0.30, 0.12),
    "orange": (1.00, 0.55, 0.05),
    "yellow": (0.98, 0.88, 0.10),
    "green": (0.15, 0.65, 0.20),
    "cyan": (0.10, 0.80, 0.85),
}


def colour_index(name: str) -> int:
    """Index of a colour term in :data:`COLOURS` (0 = blue … 8 = cyan).

    Raises
    ------
    ValueError
        If ``name`` is not one of the nine terms.
    """
    try:
        return COLOURS.index(name)
    except ValueError:
        raise ValueError(f"colour: expected one of {COLOURS}, got {name!r}") from None


def circular_scale_distance(y, c):
    """Distance between points of the colour scale seen as a circle of period 9.

    Parameters
    ----------
    y, c : array_like
        Positions on the scale (broadcastable).

    Returns
    -------
    ndarray
        ``min(|y − c| mod 9, 9 − |y − c| mod 9)``, in [0, 4.5].
    """
    d = np.mod(np.abs(np.asarray(y, dtype=float) - np.asarray(c, dtype=float)), SCALE_PERIOD)
    return np.minimum(d, SCALE_PERIOD - d)


def _prepare_rgb(image, argument: str = "rgb", order: str = "rgb") -> np.ndarray:
    """Validate an RGB/BGR image and return float64 sRGB in [0, 1], shape (..., 3), RGB order."""
    if order not in ("rgb", "bgr"):
        raise ValueError(f"order: expected 'rgb' or 'bgr', got {order!r}")
    arr = np.asarray(image)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"{argument}: expected an array of shape (..., 3), got shape {arr.shape}")
    if arr.dtype == np.uint8:
        out = arr.astype(np.float64) / 255.0
    elif np.issubdtype(arr.dtype, np.floating):
        out = arr.astype(np.float64, copy=False)
        if not np.all(np.isfinite(out)):
            raise ValueError(f"{argument}: contains NaN or infinite values")
        lo, hi = (float(out.min()), float(out.max())) if out.size else (0.0, 1.0)
        if lo < -1e-6 or hi > 1 + 1e-6:
            hint = " (looks like 0–255 values: pass uint8 or divide by 255)" if hi > 1.5 else ""
            raise ValueError(
                f"{argument}: float values must lie in [0, 1], got range [{lo:.4g}, {hi:.4g}]{hint}"
            )
        out = np.clip(out, 0.0, 1.0)
    else:
        raise ValueError(
            f"{argument}: expected dtype uint8 (0–255) or float in [0, 1], got {arr.dtype}"
        )
    if order == "bgr":
        out = out[..., ::-1]
    return out


def _apply(fn, arr: np.ndarray) -> np.ndarray:
    """Apply a scikit-image (..., 3) conversion to any shape, including 1-D and empty."""
    if arr.size == 0:
        return np.zeros(arr.shape, dtype=np.float64)
    flat = arr.reshape(-1, 1, 3)
    return fn(flat).reshape(arr.shape)


def to_hsv(image, *, order: str = "rgb") -> np.ndarray:
    """Convert sRGB (or BGR) to HSV in degrees and unit ranges.

    Parameters
    ----------
    image : array_like, shape (..., 3)
        uint8 (0–255) or float in [0, 1].
    order : {"rgb", "bgr"}
        Channel order of ``image`` (OpenCV images are BGR).

    Returns
    -------
    ndarray, shape (..., 3), float64
        H in degrees [0, 360), S in [0, 1], V in [0, 1]. Grey pixels have H = 0, S = 0.

    Raises
    ------
    ValueError
        Wrong shape, dtype, non-finite values, or float values outside [0, 1].

    Examples
    --------
    >>> to_hsv([[1.0, 0.5, 0.0]]).round(3).tolist()
    [[30.0, 1.0, 1.0]]
    """
    rgb = _prepare_rgb(image, "image", order)
    hsv = _rgb2hsv(rgb)
    hsv[..., 0] = np.mod(hsv[..., 0] * 360.0, 360.0)
    return hsv


def _rgb2hsv(rgb: np.ndarray) -> np.ndarray:
    """scikit-image's ``rgb2hsv`` (H in [0, 1)), bit for bit, without its boolean indexing.

    The same floating-point operations in the same order (V = max, Δ = max − min, S = Δ/V,
    H from the channel that holds the maximum, blue over green over red on ties, H = S = 0
    where Δ = 0), each done once over the whole array: 2–3× faster. Checked equal to
    ``skimage.color.rgb2hsv`` on every uint8 colour (``tests/test_colours.py``).
    """
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    v = np.maximum(np.maximum(r, g), b)
    delta = v - np.minimum(np.minimum(r, g), b)
    grey = delta == 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        s = delta / v
        h = np.where(
            b == v, 4.0 + (r - g) / delta, np.where(g == v, 2.0 + (b - r) / delta, (g - b) / delta)
        )
    h = np.where(grey, 0.0, np.remainder(h / 6.0, 1.0))
    return np.stack([h, np.where(grey, 0.0, s), v], axis=-1)


def from_hsv(hsv, *, order: str = "rgb") -> np.ndarray:
    """Convert HSV (H degrees, S and V in [0, 1]) back to float sRGB in [0, 1].

    Parameters
    ----------
    hsv : array_like, shape (..., 3)
    order : {"rgb", "bgr"}
        Channel order of the result.
    """
    arr = np.asarray(hsv, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"hsv: expected an array of shape (..., 3), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("hsv: contains NaN or infinite values")
    sv = arr[..., 1:]
    if sv.size and (sv.min() < -1e-9 or sv.max() > 1 + 1e-9):
        raise ValueError("hsv: S and V must lie in [0, 1] (H in degrees)")
    unit = np.concatenate([np.mod(arr[..., :1], 360.0) / 360.0, np.clip(sv, 0, 1)], axis=-1)
    rgb = _apply(_skcolor.hsv2rgb, unit)
    return rgb[..., ::-1] if order == "bgr" else rgb


def to_lab(image, *, order: str = "rgb") -> np.ndarray:
    """Convert sRGB (or BGR) to CIE 1976 L*a*b* (D65 white, 2° observer).

    Parameters
    ----------
    image : array_like, shape (..., 3)
        uint8 (0–255) or float in [0, 1].
    order : {"rgb", "bgr"}

    Returns
    -------
    ndarray, shape (..., 3), float64
        L* in [0, 100]; a*, b* in CIE units (roughly −128 … +128).

    Notes
    -----
    Thesis Fig. 2.6 shows an ab plane "for L = 134", which suggests OpenCV's 8-bit Lab units
    (L·255/100, a + 128, b + 128) were used there (inferred, not stated: docs/thesis.md §2.2). We use
    CIE units throughout; :func:`lab_to_opencv8` converts for comparison.

    Examples
    --------
    >>> to_lab([[1.0, 1.0, 1.0]]).round(2).tolist()
    [[100.0, -0.0, 0.0]]
    """
    rgb = _prepare_rgb(image, "image", order)
    return _apply(_skcolor.rgb2lab, rgb)


def from_lab(lab, *, order: str = "rgb") -> np.ndarray:
    """Convert CIE L*a*b* (D65) back to float sRGB, clipped to [0, 1] (out-of-gamut clipped)."""
    arr = np.asarray(lab, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"lab: expected an array of shape (..., 3), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("lab: contains NaN or infinite values")
    rgb = np.clip(_apply(_skcolor.lab2rgb, arr), 0.0, 1.0)
    return rgb[..., ::-1] if order == "bgr" else rgb


def lab_to_opencv8(lab) -> np.ndarray:
    """CIE L*a*b* → OpenCV's 8-bit Lab units (L·255/100, a + 128, b + 128), as float."""
    arr = np.asarray(lab, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"lab: expected an array of shape (..., 3), got shape {arr.shape}")
    return np.stack([arr[..., 0] * 255.0 / 100.0, arr[..., 1] + 128.0, arr[..., 2] + 128.0], -1)


def circular_median_hue(h_deg) -> float:
    """Median of hue angles on the circle, in degrees [0, 360).

    The median of the signed differences to the circular mean, added back to that mean: a
    robust centre that, unlike a plain median, treats 359° and 1° as neighbours.

    Parameters
    ----------
    h_deg : array_like, shape (N,)
        Hues in degrees, N ≥ 1.

    Examples
    --------
    >>> round(circular_median_hue([350.0, 355.0, 5.0, 10.0, 20.0]), 6)
    5.0
    """
    mean = circular_mean_hue(h_deg)
    h = np.asarray(h_deg, dtype=float).ravel()
    return float(mean + np.median((h - mean + 180) % 360 - 180)) % 360


def _hue_resultant(h_deg) -> complex:
    h = np.asarray(h_deg, dtype=float).ravel()
    if h.size == 0 or not np.all(np.isfinite(h)):
        raise ValueError("h_deg: expected at least one finite hue in degrees")
    return complex(np.mean(np.exp(1j * np.deg2rad(h))))


def circular_mean_hue(h_deg) -> float:
    """Circular mean of hue angles, in degrees [0, 360): the direction of the mean resultant.

    Parameters
    ----------
    h_deg : array_like, shape (N,)
        Hues in degrees, N ≥ 1.

    Examples
    --------
    >>> round(circular_mean_hue([350.0, 10.0]), 6)
    0.0
    """
    return float(np.rad2deg(np.angle(_hue_resultant(h_deg))) % 360) % 360


def circular_std_hue(h_deg) -> float:
    """Circular standard deviation of hue angles, √(−2 ln R) in degrees (R: mean resultant length).

    The spread of hues that, unlike a plain standard deviation, treats 359° and 1° as
    neighbours (Mardia & Jupp, *Directional Statistics*, 2000, §2.3.4); 0 for equal hues.

    Parameters
    ----------
    h_deg : array_like, shape (N,)
        Hues in degrees, N ≥ 1.

    Examples
    --------
    >>> round(circular_std_hue([350.0, 10.0]), 3)
    10.026
    """
    r = min(abs(_hue_resultant(h_deg)), 1.0)  # rounding can put R a hair above 1
    return float(np.rad2deg(np.sqrt(0.0 - 2.0 * np.log(r)))) if r > 0 else float("inf")
