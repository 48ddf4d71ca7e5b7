"""White balance before the fuzzy system: grey-world, or a reference of known colour.

Thesis: not available (the thesis feeds the camera's colours to the Sugeno system as they
come, §2.4; a correction of the light is not discussed). Our choice (docs/design.md §4.38):
an optional, per-camera, per-image **von Kries chromatic adaptation** that maps the white
of the estimated illuminant onto D65, the white of sRGB and of the CIE L*a*b* the rule
bases use. Two ways to estimate the illuminant are offered:

* :func:`grey_world` — the scene averages to grey: the illuminant's colour is the mean
  linear RGB of the image (clipped pixels left out);
* :func:`reference_white` — a region of known reflectance (its *albedo*, linear RGB, any
  scale): the illuminant's colour is the region's per-channel median linear RGB divided by
  the albedo. A white patch is the case albedo = (1, 1, 1); the studies use the floor of
  the simulated room, whose mean linear reflectance is known (docs/design.md §4.38).

Either returns a :class:`WhiteBalance`: a 3 × 3 matrix acting on linear sRGB, built by
colour-science (``colour.adaptation.matrix_chromatic_adaptation_VonKries``) in the cone
space of the chosen transform ("Von Kries" by default: the Hunt–Pointer–Estévez cones).
The estimated white is scaled to the luminance of D65 (Y = 1) first, so the adaptation
changes chromaticity, not brightness: a dim ball stays dim. :meth:`WhiteBalance.apply`
decodes sRGB, multiplies, clips to [0, 1] and encodes back, vectorised over any (..., 3)
array; ``nao_fusion.vision.balls.mean_colour`` applies it to a ball's selected pixels.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from nao_fusion.core.scalars import is_real_number

__all__ = [
    "TRANSFORMS",
    "WhiteBalance",
    "adaptation",
    "bottom_strip",
    "grey_world",
    "reference_white",
    "srgb_to_linear",
    "xyz_luminance",
]

#: Chromatic adaptation transforms (cone spaces) of colour-science offered here.
TRANSFORMS = ("Von Kries", "Bradford", "CAT02", "CAT16", "XYZ Scaling")

#: A pixel with a channel at this value (uint8) or above is clipped: it says nothing of the
#: light's colour.
_CLIPPED = 255


@functools.cache
def _srgb() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """sRGB's RGB → XYZ matrix, its inverse, and the XYZ of its white (D65, Y = 1)."""
    import colour

    space = colour.RGB_COLOURSPACES["sRGB"]
    to_xyz = np.asarray(space.matrix_RGB_to_XYZ, dtype=np.float64)
    return to_xyz, np.asarray(space.matrix_XYZ_to_RGB, dtype=np.float64), to_xyz.sum(axis=1)


@functools.cache
def _decode_lut() -> np.ndarray:
    """Linear value of every uint8 sRGB code (colour-science's sRGB EOTF), float64 (256,)."""
    import colour

    lut = np.asarray(colour.cctf_decoding(np.arange(256) / 255.0, "sRGB"), dtype=np.float64)
    lut.setflags(write=False)
    return lut


def _check_rgb(rgb, argument: str) -> np.ndarray:
    """(..., 3) uint8, or float in [0, 1], as an array; a typed error naming ``argument``."""
    arr = np.asarray(rgb)
    if arr.ndim < 1 or arr.shape[-1] != 3:
        raise ValueError(f"{argument}: expected an array of shape (..., 3), got {arr.shape}")
    if arr.dtype == np.uint8:
        return arr
    if arr.dtype.kind != "f":
        raise TypeError(f"{argument}: expected uint8 or float sRGB, got dtype {arr.dtype}")
    if arr.size and not (np.isfinite(arr).all() and arr.min() >= 0 and arr.max() <= 1):
        raise ValueError(f"{argument}: expected float sRGB in [0, 1] without NaN")
    return arr


def srgb_to_linear(rgb) -> np.ndarray:
    """Linear RGB (float64, same shape) of sRGB values: uint8 codes or floats in [0, 1].

    uint8 codes are looked up in a 256-entry table of colour-science's sRGB decoding,
    floats decoded by it directly.

    Raises
    ------
    ValueError, TypeError
        Not an (..., 3) array of uint8 or of floats in [0, 1].
    """
    arr = _check_rgb(rgb, "rgb")
    if arr.dtype == np.uint8:
        return _decode_lut()[arr]
    import colour

    return np.asarray(colour.cctf_decoding(arr.astype(np.float64), "sRGB"), dtype=np.float64)


def _mix(x: np.ndarray, m: np.ndarray) -> np.ndarray:
    """``x @ m.T`` over the last axis by element-wise products (no BLAS: the same bytes on
    every CPU)."""
    return x[..., 0:1] * m[:, 0] + x[..., 1:2] * m[:, 1] + x[..., 2:3] * m[:, 2]


@dataclass(frozen=True)
class WhiteBalance:
    """A chromatic adaptation of one image: linear sRGB ↦ ``matrix`` · linear sRGB.

    Attributes
    ----------
    matrix : ndarray (3, 3) float64
        Acts on linear sRGB column vectors.
    white : ndarray (3,) float64
        The estimated illuminant's colour, linear sRGB scaled to luminance Y = 1 (D65 is
        (1, 1, 1)); ``matrix @ white`` is (1, 1, 1).
    method : str
        How ``white`` was estimated (``"grey_world"``, ``"reference"``).
    transform : str
        The cone space of the adaptation (:data:`TRANSFORMS`).
    """

    matrix: np.ndarray
    white: np.ndarray
    method: str
    transform: str

    def apply(self, rgb) -> np.ndarray:
        """The balanced colours, float sRGB in [0, 1], same shape as ``rgb``.

        Parameters
        ----------
        rgb : array_like (..., 3)
            uint8 sRGB codes, or float sRGB in [0, 1].

        Returns
        -------
        ndarray (..., 3) float64
            Decoded, adapted, clipped to [0, 1] (gains above 1 can push a channel past
            white) and encoded again with colour-science's sRGB encoding.
        """
        import colour

        linear = srgb_to_linear(rgb)
        out = np.clip(_mix(linear, self.matrix), 0.0, 1.0)
        return np.clip(np.asarray(colour.cctf_encoding(out, "sRGB"), dtype=np.float64), 0, 1)


def adaptation(white_linear, *, transform: str = "Von Kries", method: str = "given"):
    """The von Kries adaptation that maps the illuminant colour ``white_linear`` onto D65.

    Parameters
    ----------
    white_linear : array_like (3,)
        The illuminant's colour as a camera sees it, linear sRGB, any positive scale.
    transform : str
        A cone space of :data:`TRANSFORMS` (colour-science's name).
    method : str
        Recorded in the result.

    Returns
    -------
    WhiteBalance

    Raises
    ------
    ValueError
        ``white_linear`` not three finite values with a positive luminance and no negative
        channel; an unknown ``transform``.
    TypeError
        ``transform`` not a string.
    """
    from colour.adaptation import matrix_chromatic_adaptation_VonKries

    if not isinstance(transform, str):
        raise TypeError(f"transform: expected one of {TRANSFORMS}, got {transform!r}")
    if transform not in TRANSFORMS:
        raise ValueError(f"transform: expected one of {TRANSFORMS}, got {transform!r}")
    w = np.asarray(white_linear, dtype=np.float64)
    if w.shape != (3,) or not np.isfinite(w).all() or w.min() < 0:
        raise ValueError(
            f"white_linear: expected three finite non-negative linear RGB values, got {w!r}"
        )
    to_xyz, to_rgb, d65 = _srgb()
    xyz = to_xyz @ w
    if not xyz[1] > 1e-9 or not w.min() > 0:
        raise ValueError(
            f"white_linear: the estimated light {w.tolist()} has a dark channel; "
            "no adaptation can map it onto white"
        )
    xyz = xyz / xyz[1]
    cat = np.asarray(matrix_chromatic_adaptation_VonKries(xyz, d65, transform), dtype=np.float64)
    matrix = to_rgb @ cat @ to_xyz
    return WhiteBalance(matrix, w / xyz_luminance(w), method, transform)


def xyz_luminance(linear) -> float:
    """Luminance Y of one linear sRGB colour (D65 white: Y = 1)."""
    return float(_srgb()[0][1] @ np.asarray(linear, dtype=np.float64))


def _check_image(image) -> np.ndarray:
    arr = np.asarray(image)
    if arr.ndim != 3 or arr.shape[2] != 3 or arr.shape[0] == 0 or arr.shape[1] == 0:
        raise ValueError(f"image: expected an (H, W, 3) colour image, got shape {arr.shape}")
    if arr.dtype != np.uint8:
        raise ValueError(f"image: expected dtype uint8, got {arr.dtype}")
    return arr


def _check_mask(mask, shape: tuple[int, int], argument: str) -> np.ndarray:
    m = np.asarray(mask)
    if m.dtype != bool:
        raise TypeError(f"{argument}: expected a boolean mask, got dtype {m.dtype}")
    if m.shape != shape:
        raise ValueError(f"{argument}: expected shape {shape} (the image's), got {m.shape}")
    return m


def _usable(image: np.ndarray, mask: np.ndarray | None, argument: str, minimum: int):
    """Pixels (M, 3) uint8 inside ``mask`` with no clipped channel; ValueError if < minimum."""
    # the channels' maximum, element-wise: the same values as image.max(axis=2), ~15× faster
    keep = np.maximum(np.maximum(image[..., 0], image[..., 1]), image[..., 2]) < _CLIPPED
    if mask is not None:
        keep &= _check_mask(mask, image.shape[:2], argument)
    # the same rows, in the same order, as image[keep], in about half the time
    px = image.reshape(-1, 3)[np.flatnonzero(keep)]
    if px.shape[0] < minimum:
        raise ValueError(
            f"{argument}: {px.shape[0]} unclipped pixels, fewer than the {minimum} "
            "needed to estimate the light"
        )
    return px


def grey_world(
    image, *, mask=None, transform: str = "Von Kries", min_pixels: int = 100
) -> WhiteBalance:
    """White balance under the grey-world assumption: the scene averages to grey.

    Parameters
    ----------
    image : ndarray (H, W, 3) uint8
        sRGB image as the camera delivers it.
    mask : ndarray (H, W) bool, optional
        Pixels that count (default all); clipped pixels (a channel at 255) never count.
    transform : str
        Cone space of the adaptation (:data:`TRANSFORMS`).
    min_pixels : int
        Fewest usable pixels.

    Returns
    -------
    WhiteBalance
        ``white`` = the mean linear RGB of the usable pixels.

    Raises
    ------
    ValueError
        Not an (H, W, 3) uint8 image, a mask of another shape, too few usable pixels, or a
        mean with a dark channel.
    TypeError
        A mask that is not boolean.

    Examples
    --------
    >>> img = np.full((20, 20, 3), (180, 150, 110), np.uint8)   # a warm light on grey
    >>> wb = grey_world(img)
    >>> np.round(wb.apply(img[0, 0]), 3).tolist()   # the grey comes out neutral
    [0.607, 0.607, 0.607]
    """
    img = _check_image(image)
    px = _usable(img, mask, "mask" if mask is not None else "image", int(min_pixels))
    white = srgb_to_linear(px).mean(axis=0)
    return adaptation(white, transform=transform, method="grey_world")


def reference_white(
    image, mask, albedo=(1.0, 1.0, 1.0), *, transform: str = "Von Kries", min_pixels: int = 100
) -> WhiteBalance:
    """White balance from a region of known reflectance (a white patch, a wall, a floor).

    The illuminant's colour is the region's per-channel **median** linear RGB divided by
    ``albedo``: the median, so that a ball or a shadow inside the region moves it little
    (a texture that scales one reflectance by a per-pixel brightness keeps its median's
    chromaticity).

    Parameters
    ----------
    image : ndarray (H, W, 3) uint8
    mask : ndarray (H, W) bool
        The region's pixels; clipped pixels never count.
    albedo : (3,) float
        The region's linear RGB reflectance (only its chromaticity matters); (1, 1, 1) for
        a white or grey reference.
    transform : str
        Cone space of the adaptation (:data:`TRANSFORMS`).
    min_pixels : int
        Fewest usable pixels in the region.

    Returns
    -------
    WhiteBalance

    Raises
    ------
    ValueError
        Not an (H, W, 3) uint8 image, a mask of another shape, too few usable pixels, an
        albedo that is not three positive finite numbers, or a dark channel.
    TypeError
        A mask that is not boolean.
    """
    img = _check_image(image)
    if mask is None:
        raise TypeError("mask: expected a boolean mask of the reference region, got None")
    alb = np.asarray(albedo, dtype=np.float64)
    if alb.shape != (3,) or not np.isfinite(alb).all() or not alb.min() > 0:
        raise ValueError(f"albedo: expected three positive finite reflectances, got {albedo!r}")
    px = _usable(img, mask, "mask", int(min_pixels))
    white = np.median(srgb_to_linear(px), axis=0) / alb
    return adaptation(white, transform=transform, method="reference")


def bottom_strip(shape, fraction: float = 0.15, circles=None, margin: float = 1.5) -> np.ndarray:
    """Mask of the bottom ``fraction`` of the rows, minus discs around given circles.

    Where a camera looks down at balls on a floor, these rows are floor (the reference of
    docs/design.md §4.38); the discs (radius ``margin × r``) keep the balls found there out.

    Parameters
    ----------
    shape : (H, W) or (H, W, 3)
        The image's shape.
    fraction : float
        Share of the rows, in (0, 1].
    circles : array_like (N, 3) or Detections, optional
        (x, y, r) in pixels.
    margin : float
        Radius factor of the excluded discs, ≥ 1.

    Returns
    -------
    ndarray (H, W) bool

    Raises
    ------
    ValueError
        A shape without two positive sizes, a fraction outside (0, 1], a margin below 1, or
        circles that are not finite (x, y, r > 0) triples.
    """
    dims = tuple(int(v) for v in tuple(shape)[:2])
    if len(dims) != 2 or min(dims) <= 0:
        raise ValueError(f"shape: expected (H, W) with positive sizes, got {shape!r}")
    if not is_real_number(fraction) or not 0 < fraction <= 1:
        raise ValueError(f"fraction: expected a share of the rows in (0, 1], got {fraction!r}")
    if not is_real_number(margin) or not margin >= 1:
        raise ValueError(f"margin: expected a radius factor ≥ 1, got {margin!r}")
    h, w = dims
    mask = np.zeros((h, w), bool)
    top = h - max(round(fraction * h), 1)
    mask[top:] = True
    if circles is None:
        return mask
    if hasattr(circles, "centres") and hasattr(circles, "radii"):
        c = np.column_stack([np.asarray(circles.centres, float).reshape(-1, 2), circles.radii])
    else:
        c = np.asarray(circles, dtype=np.float64)
    c = c.reshape(-1, 3) if c.size else np.zeros((0, 3))
    if not np.isfinite(c).all() or (c[:, 2] <= 0).any():
        raise ValueError("circles: expected finite (x, y, r) triples with r > 0")
    yy, xx = np.mgrid[top:h, 0:w]
    for x, y, r in c:
        mask[top:] &= (xx - x) ** 2 + (yy - y) ** 2 > (margin * r) ** 2
    return mask
