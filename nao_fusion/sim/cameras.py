"""Camera models: intrinsics, pose and an explicit, seeded sensor pipeline; camera rigs.

Presets (each documented with its sources below): :data:`NAO_TOP` (the NAO v4 head camera,
thesis §2.1), :data:`IP_CAMERA` and :data:`WEBCAM` (the two external 2-D cameras of chapter 3,
thesis §3.1, Figs 3.12 and 3.15), :data:`XTION` (the ASUS Xtion RGB-D camera of chapter 4,
thesis §4.1–4.2). Rigs (:func:`rig_chapter3`, :func:`rig_chapter4`) place them around the
robot: NAO camera in the middle, external cameras beside it.

Conventions
-----------
* World frame: metres, x forward from the robot, y to its left, z up.
* Camera frame (OpenCV): x right, y down, z forward along the optical axis.
* Pixels (OpenCV): the centre of pixel (row 0, column 0) is (x, y) = (0, 0); intrinsics
  ``fx, fy, cx, cy`` in pixels, so ``u = fx·X/Z + cx``, ``v = fy·Y/Z + cy``. The same numbers
  feed :func:`nao_fusion.vision.pointcloud.depth_to_points` (``depth_m, fx, fy, cx, cy``).
* Images are RGB ``uint8`` (H, W, 3); depth images float32 metres with 0 = invalid.

Sensor pipeline (:func:`apply_sensor`), in this order, every random draw from one seeded
``numpy.random.Generator``:

1. optics blur (Gaussian, σ in pixels);
2. sensor colour response: a 3×3 matrix from scene linear sRGB to the camera's raw RGB
   (channel crosstalk / ISP saturation), our stand-in for the spectral sensitivities;
3. auto exposure: total multiplier M = target / mean luminance, split into exposure time
   t = min(M, t_max) and analogue gain g = clip(M / t, 1, g_max) — dim scenes use gain,
   which is what makes them noisy;
4. Poisson–Gaussian noise: electrons ~ Poisson(radiance·t·full_well) + N(0, read_noise²)
   (Poisson drawn exactly below 30 e⁻, by its normal approximation N(λ, λ) above),
   clipped at the full well, then × g / full_well; 10-bit ADC quantisation;
5. white balance: ``grey_world`` (gains (mean_G / mean_c)^α) or ``white_patch`` (the same
   with the 98th percentile); α < 1 is a *partial* correction, so a tungsten cast survives;
   then fixed ``wb_bias`` gains (a camera's own tint);
6. output transfer: sRGB OETF (or a power law 1/γ) through a 12-bit table, 8-bit rounding;
7. optional YUV 4:2:2 chroma subsampling (the MT9M114's output format);
8. optional JPEG compression (``cv2.imencode`` quality q) and decoding.

Depth pipeline (:func:`apply_depth_sensor`, Xtion only): the structured-light model of
Khoshelham & Elberink (2012, Sensors 12:1437): disparity d = f·b/Z, Gaussian disparity noise
σ_d, quantisation to 1/8 pixel, back to Z = f·b/d — hence σ_Z ≈ Z²·σ_d/(f·b), growing with the
square of distance; invalid (0) beyond ``max_m`` and below ``min_m``, on depth discontinuities
and at a small random dropout rate; output rounded to millimetres (OpenNI's uint16 mm).

References
----------
.. [Khoshelham2012] K. Khoshelham, S. O. Elberink, "Accuracy and resolution of Kinect depth
   data for indoor mapping applications", Sensors 12(2), 1437–1454, 2012.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import lru_cache

import cv2
import numpy as np

from nao_fusion.core.scalars import is_whole_number

__all__ = [
    "IP_CAMERA",
    "NAO_TOP",
    "WEBCAM",
    "XTION",
    "Camera",
    "DepthSensor",
    "Exposure",
    "Intrinsics",
    "Pose",
    "Rig",
    "Sensor",
    "apply_depth_sensor",
    "apply_sensor",
    "apply_sensor_noise",
    "depth_noise_sigma",
    "expose",
    "rig_chapter3",
    "rig_chapter4",
]


# --------------------------------------------------------------------------------------------
# Geometry
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics in pixels (OpenCV convention), and the image size.

    Use :meth:`from_fov` to build them from a field of view.
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            value = getattr(self, name)
            if not is_whole_number(value) or value < 8:
                raise ValueError(f"{name}: expected an integer number of pixels ≥ 8, got {value!r}")
        for name in ("fx", "fy"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(
                    f"{name}: expected a positive focal length in pixels, got {value!r}"
                )

    @classmethod
    def from_fov(cls, width: int, height: int, hfov_deg: float, vfov_deg: float) -> Intrinsics:
        """Intrinsics of a centred pinhole with the given horizontal / vertical FOV (degrees)."""
        for name, v in (("hfov_deg", hfov_deg), ("vfov_deg", vfov_deg)):
            if not (np.isfinite(v) and 0 < v < 180):
                raise ValueError(f"{name}: expected degrees in (0, 180), got {v!r}")
        fx = (width / 2) / np.tan(np.radians(hfov_deg) / 2)
        fy = (height / 2) / np.tan(np.radians(vfov_deg) / 2)
        return cls(width, height, float(fx), float(fy), (width - 1) / 2, (height - 1) / 2)

    @property
    def hfov_deg(self) -> float:
        """Horizontal field of view (degrees)."""
        return float(np.degrees(2 * np.arctan(self.width / 2 / self.fx)))

    @property
    def vfov_deg(self) -> float:
        """Vertical field of view (degrees)."""
        return float(np.degrees(2 * np.arctan(self.height / 2 / self.fy)))

    @property
    def K(self) -> np.ndarray:
        """3×3 camera matrix."""
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])


@dataclass(frozen=True)
class Pose:
    """Camera position and the point it looks at (world frame, metres); z is up."""

    position: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)

    def __post_init__(self) -> None:
        for name in ("position", "target", "up"):
            arr = np.asarray(getattr(self, name), dtype=float)
            if arr.shape != (3,) or not np.all(np.isfinite(arr)):
                raise ValueError(f"{name}: expected 3 finite numbers, got {getattr(self, name)!r}")
            object.__setattr__(self, name, tuple(float(v) for v in arr))
        f = np.subtract(self.target, self.position)
        if np.linalg.norm(f) < 1e-9:
            raise ValueError("target: must differ from position")
        if np.linalg.norm(np.cross(f, self.up)) < 1e-9 * np.linalg.norm(f):
            raise ValueError("up: must not be parallel to the viewing direction")

    def rotation(self) -> np.ndarray:
        """3×3 matrix whose rows are the camera axes (x right, y down, z forward) in world."""
        f = np.subtract(self.target, self.position)
        f = f / np.linalg.norm(f)
        r = np.cross(f, self.up)
        r = r / np.linalg.norm(r)
        d = np.cross(f, r)
        return np.stack([r, d, f])


# --------------------------------------------------------------------------------------------
# Sensors
# --------------------------------------------------------------------------------------------


def _matrix3(value, argument: str) -> tuple[tuple[float, ...], ...]:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3, 3) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{argument}: expected a finite 3×3 matrix, got shape {arr.shape}")
    return tuple(tuple(float(v) for v in row) for row in arr)


@dataclass(frozen=True)
class Sensor:
    """Parameters of the colour sensor pipeline (see the module docstring for the order).

    Parameters
    ----------
    full_well : float
        Electrons collected at saturation for exposure 1 (sets the shot-noise level).
    read_noise : float
        Read noise (electrons, Gaussian σ).
    ae_target : float
        Mean linear luminance auto exposure aims at.
    max_exposure, max_gain : float
        Upper limits of exposure time (relative to the strength-1 reference) and gain.
    colour_matrix : 3×3
        Scene linear sRGB → raw camera RGB.
    awb : {"grey_world", "white_patch", "none"}
    awb_strength : float
        α in [0, 1]: 1 = full correction, 0 = none.
    wb_bias : (r, g, b)
        Fixed gains after the AWB (a camera's own tint).
    blur_sigma : float
        Gaussian optics blur (pixels).
    gamma : float or None
        None = sRGB OETF; else the output is raw^(1/gamma).
    chroma_subsample : bool
        YUV 4:2:2 (horizontal chroma halving).
    jpeg_quality : int or None
        JPEG quality 1–100, or None for no compression.
    """

    full_well: float = 4000.0
    read_noise: float = 4.0
    ae_target: float = 0.18
    max_exposure: float = 1.5
    max_gain: float = 8.0
    colour_matrix: tuple = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    awb: str = "grey_world"
    awb_strength: float = 1.0
    wb_bias: tuple[float, float, float] = (1.0, 1.0, 1.0)
    blur_sigma: float = 0.0
    gamma: float | None = None
    chroma_subsample: bool = False
    jpeg_quality: int | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "colour_matrix", _matrix3(self.colour_matrix, "colour_matrix"))
        if self.awb not in ("grey_world", "white_patch", "none"):
            raise ValueError(
                f"awb: expected 'grey_world', 'white_patch' or 'none', got {self.awb!r}"
            )
        if not 0 <= self.awb_strength <= 1:
            raise ValueError(f"awb_strength: expected α in [0, 1], got {self.awb_strength!r}")
        for name in ("full_well", "ae_target", "max_exposure", "max_gain"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name}: expected a positive number, got {getattr(self, name)!r}")
        if self.read_noise < 0 or self.blur_sigma < 0:
            raise ValueError("read_noise, blur_sigma: expected non-negative numbers")
        if self.jpeg_quality is not None and not (
            is_whole_number(self.jpeg_quality) and 1 <= self.jpeg_quality <= 100
        ):
            raise ValueError(
                f"jpeg_quality: expected an int in 1–100 or None, got {self.jpeg_quality!r}"
            )
        object.__setattr__(self, "wb_bias", tuple(float(v) for v in self.wb_bias))


@dataclass(frozen=True)
class DepthSensor:
    """Structured-light depth model (PrimeSense: Kinect v1 / Xtion PRO LIVE).

    Parameters
    ----------
    baseline_m : float
        Projector–camera baseline (m); 0.075 m for PrimeSense devices.
    disparity_noise_px : float
        σ_d of the disparity (pixels). 0.068 px gives σ_Z ≈ 1.6 mm at 1 m and 4 cm at 5 m,
        the quadratic growth measured by Khoshelham & Elberink (2012) for the same sensor.
    disparity_step_px : float
        Disparity quantisation (PrimeSense: 1/8 pixel). The depth step is then
        Z²·step/(f·b) ≈ 7 cm at 5 m, the depth resolution Khoshelham & Elberink report.
    min_m, max_m : float
        Valid range (m); outside → 0. Xtion spec 0.8–3.5 m (docs/design.md §9, D5, commonly
        quoted, not verified); our choice min 0.5 m, because the sensors return data down to
        about 0.5 m in practice.
    edge_jump : float
        A pixel is invalid when the depth in its 3×3 neighbourhood varies by more than
        ``edge_jump × depth`` (structured-light holes at depth edges).
    dropout : float
        Fraction of randomly invalid pixels.
    """

    baseline_m: float = 0.075
    disparity_noise_px: float = 0.068
    disparity_step_px: float = 0.125
    min_m: float = 0.5
    max_m: float = 3.5
    edge_jump: float = 0.04
    dropout: float = 0.002

    def __post_init__(self) -> None:
        if not 0 < self.min_m < self.max_m:
            raise ValueError(
                f"min_m, max_m: expected 0 < min_m < max_m, got {self.min_m}, {self.max_m}"
            )
        if not 0 <= self.dropout < 1:
            raise ValueError(f"dropout: expected a fraction in [0, 1), got {self.dropout!r}")


def depth_noise_sigma(depth_m, depth: DepthSensor, fx: float) -> np.ndarray:
    """Model σ_Z (m) of :func:`apply_depth_sensor` before quantisation: Z²·σ_d / (f·b)."""
    z = np.asarray(depth_m, dtype=float)
    return z**2 * depth.disparity_noise_px / (fx * depth.baseline_m)


_LUT_SIZE = 4096


@lru_cache(maxsize=8)
def _output_lut(gamma: float | None) -> np.ndarray:
    """12-bit linear → 8-bit output table: sRGB OETF (colour-science) or power law 1/gamma."""
    import colour

    x = np.linspace(0.0, 1.0, _LUT_SIZE)
    y = colour.cctf_encoding(x, "sRGB") if gamma is None else x ** (1.0 / gamma)
    return np.round(np.clip(y, 0, 1) * 255).astype(np.uint8)


#: Below this mean (electrons) Poisson draws are exact; above, N(λ, λ) (error < 1 %).
_POISSON_EXACT_BELOW = 30.0


def _poisson(lam: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Poisson(λ) draws, exact for small λ and by the normal approximation for large λ."""
    lam = lam.astype(np.float32, copy=False)
    out = lam + np.sqrt(lam) * rng.standard_normal(lam.shape, dtype=np.float32)
    small = lam < _POISSON_EXACT_BELOW
    if small.any():
        out[small] = rng.poisson(lam[small]).astype(np.float32)
    return np.maximum(out, 0)


_LUMA = np.array([0.2126, 0.7152, 0.0722], dtype=np.float32)


def _mix(x: np.ndarray, m: np.ndarray) -> np.ndarray:
    """``x @ m.T`` over the last axis by element-wise products (no BLAS: the same bytes on
    every CPU, which dataset checksums need)."""
    return sum(x[..., j : j + 1] * m[:, j] for j in range(m.shape[1]))


@dataclass(frozen=True)
class Exposure:
    """The noise-free first half of :func:`apply_sensor`: optics, colour response, exposure.

    Attributes
    ----------
    electrons_mean : ndarray (H, W, 3) float32
        Mean photo-electrons per pixel and channel (the Poisson means, capped at 1e7).
    gain : float
        Analogue gain chosen by auto exposure.

    A fixed camera looking at a still scene has the same exposure at every frame; only the
    noise differs (:func:`expose`, :func:`apply_sensor_noise`).
    """

    electrons_mean: np.ndarray
    gain: float


def expose(radiance: np.ndarray, sensor: Sensor) -> Exposure:
    """Steps 1–3 of :func:`apply_sensor` (optics blur, colour matrix, auto exposure).

    Deterministic: ``apply_sensor(radiance, sensor, rng)`` is
    ``apply_sensor_noise(expose(radiance, sensor), sensor, rng)``, byte for byte.
    """
    if not isinstance(sensor, Sensor):
        raise TypeError(f"sensor: expected Sensor, got {type(sensor).__name__}")
    x = np.asarray(radiance, dtype=np.float32)
    if x.ndim != 3 or x.shape[2] != 3:
        raise ValueError(f"radiance: expected shape (H, W, 3), got {x.shape}")
    if not np.all(np.isfinite(x)) or x.min() < 0:
        raise ValueError("radiance: expected finite non-negative values")
    # 1. optics
    if sensor.blur_sigma > 0:
        x = cv2.GaussianBlur(x, (0, 0), sensor.blur_sigma)
    # 2. colour response
    x = np.maximum(_mix(x, np.asarray(sensor.colour_matrix, dtype=np.float32)), 0)
    # 3. auto exposure
    mean_lum = float(_mix(x, _LUMA[None, :])[..., 0].mean(dtype=np.float64))
    m = sensor.ae_target / max(mean_lum, 1e-6)
    t = min(m, sensor.max_exposure)
    gain = float(np.clip(m / t, 1.0, sensor.max_gain))
    return Exposure(np.minimum(x * t * sensor.full_well, 1e7), gain)


def apply_sensor(radiance: np.ndarray, sensor: Sensor, rng: np.random.Generator) -> np.ndarray:
    """Turn linear scene radiance into the image a camera would deliver.

    Parameters
    ----------
    radiance : ndarray (H, W, 3) float
        Linear sRGB radiance (1.0 = a white surface under the strength-1 reference light).
    sensor : Sensor
    rng : numpy.random.Generator
        Source of the shot and read noise and of nothing else.

    Returns
    -------
    ndarray (H, W, 3) uint8
        RGB image.
    """
    if not isinstance(sensor, Sensor):
        raise TypeError(f"sensor: expected Sensor, got {type(sensor).__name__}")
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng: expected numpy.random.Generator, got {type(rng).__name__}")
    return apply_sensor_noise(expose(radiance, sensor), sensor, rng)


def apply_sensor_noise(exposure: Exposure, sensor: Sensor, rng: np.random.Generator) -> np.ndarray:
    """Steps 4–8 of :func:`apply_sensor` on an :func:`expose` result: noise, ADC, white
    balance, output transfer, chroma subsampling, JPEG. Returns an (H, W, 3) uint8 image."""
    if not isinstance(exposure, Exposure):
        raise TypeError(f"exposure: expected Exposure, got {type(exposure).__name__}")
    if not isinstance(sensor, Sensor):
        raise TypeError(f"sensor: expected Sensor, got {type(sensor).__name__}")
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng: expected numpy.random.Generator, got {type(rng).__name__}")
    gain = exposure.gain
    # 4. Poisson–Gaussian noise, full-well clipping, 10-bit ADC
    electrons = _poisson(exposure.electrons_mean, rng)
    electrons += sensor.read_noise * rng.standard_normal(electrons.shape, dtype=np.float32)
    raw = np.clip(np.minimum(electrons, sensor.full_well) / sensor.full_well * gain, 0, 1)
    raw = np.round(raw * 1023) / 1023
    # 5. white balance
    if sensor.awb != "none" and sensor.awb_strength > 0:
        # the channels' maximum, element-wise: the same values as raw.max(axis=2), ~6× faster
        ok = np.maximum(np.maximum(raw[..., 0], raw[..., 1]), raw[..., 2]) < 0.98
        pix = raw[ok] if ok.sum() > 100 else raw.reshape(-1, 3)
        if sensor.awb == "grey_world":
            ref = pix.mean(axis=0, dtype=np.float64)
        else:
            ref = np.percentile(pix, 98, axis=0)
        gains = (ref[1] / np.maximum(ref, 1e-6)) ** sensor.awb_strength
        raw = raw * gains.astype(np.float32)
    raw = np.clip(raw * np.asarray(sensor.wb_bias, dtype=np.float32), 0, 1)
    # 6. output transfer
    img = _output_lut(sensor.gamma)[np.round(raw * (_LUT_SIZE - 1)).astype(np.intp)]
    # 7. YUV 4:2:2
    if sensor.chroma_subsample:
        ycc = cv2.cvtColor(img, cv2.COLOR_RGB2YCrCb)
        h, w = ycc.shape[:2]
        chroma = cv2.resize(ycc[..., 1:], (w // 2, h), interpolation=cv2.INTER_AREA)
        ycc[..., 1:] = cv2.resize(chroma, (w, h), interpolation=cv2.INTER_LINEAR)
        img = cv2.cvtColor(ycc, cv2.COLOR_YCrCb2RGB)
    # 8. JPEG
    if sensor.jpeg_quality is not None:
        ok, buf = cv2.imencode(
            ".jpg", img[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, sensor.jpeg_quality]
        )
        if not ok:  # pragma: no cover - OpenCV failure
            raise RuntimeError("JPEG encoding failed")
        img = np.ascontiguousarray(cv2.imdecode(buf, cv2.IMREAD_COLOR)[..., ::-1])
    return img


def apply_depth_sensor(
    depth_m: np.ndarray, depth: DepthSensor, intrinsics: Intrinsics, rng: np.random.Generator
) -> np.ndarray:
    """Turn true z-depth into what a structured-light sensor reports.

    Parameters
    ----------
    depth_m : ndarray (H, W)
        True z-depth (m).
    depth : DepthSensor
    intrinsics : Intrinsics
        ``fx`` sets the disparity scale f·b.
    rng : numpy.random.Generator

    Returns
    -------
    ndarray (H, W) float32
        Depth in metres, rounded to millimetres; 0 where invalid.
    """
    if not isinstance(depth, DepthSensor):
        raise TypeError(f"depth: expected DepthSensor, got {type(depth).__name__}")
    z = np.asarray(depth_m, dtype=np.float64)
    if z.ndim != 2:
        raise ValueError(f"depth_m: expected shape (H, W), got {z.shape}")
    fb = intrinsics.fx * depth.baseline_m
    disparity = fb / np.maximum(z, 1e-6)
    disparity = disparity + rng.normal(0.0, depth.disparity_noise_px, z.shape)
    step = depth.disparity_step_px
    disparity = np.maximum(np.round(disparity / step) * step, step)
    out = np.round(fb / disparity * 1000.0) / 1000.0
    z32 = z.astype(np.float32)
    kernel = np.ones((3, 3), np.uint8)
    spread = cv2.dilate(z32, kernel) - cv2.erode(z32, kernel)
    invalid = (z < depth.min_m) | (z > depth.max_m) | (spread > depth.edge_jump * z)
    invalid |= out > depth.max_m
    invalid |= rng.random(z.shape) < depth.dropout
    out[invalid] = 0.0
    return out.astype(np.float32)


# --------------------------------------------------------------------------------------------
# Cameras and rigs
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Camera:
    """A camera: intrinsics, pose, sensor pipeline (and optionally a depth sensor).

    Parameters
    ----------
    name : str
        Short name used as a key in rigs and dataset tables (``"nao"``, ``"ip"``, …).
    intrinsics : Intrinsics
    sensor : Sensor
    pose : Pose
    depth : DepthSensor or None
        Depth sensor registered to the colour image (same intrinsics, as OpenNI's
        depth-to-colour registration gives).
    near, far : float
        Clip distances of the renderer (m).
    sources : str
        Where the parameters come from.
    """

    name: str
    intrinsics: Intrinsics
    sensor: Sensor
    pose: Pose
    depth: DepthSensor | None = None
    near: float = 0.05
    far: float = 12.0
    sources: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        if not 0 < self.near < self.far:
            raise ValueError(f"near, far: expected 0 < near < far, got {self.near}, {self.far}")

    def at(self, position, target) -> Camera:
        """The same camera placed at ``position`` looking at ``target`` (world, metres)."""
        return replace(self, pose=Pose(position, target, self.pose.up))

    def looking_at(self, target) -> Camera:
        """The same camera, same position, turned towards ``target``."""
        return replace(self, pose=Pose(self.pose.position, target, self.pose.up))

    def world_to_camera(self, points) -> np.ndarray:
        """World points (N, 3) → camera-frame points (N, 3), OpenCV axes (m)."""
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"points: expected shape (N, 3), got {pts.shape}")
        return (pts - np.asarray(self.pose.position)) @ self.pose.rotation().T

    def camera_to_world(self) -> np.ndarray:
        """4×4 transform T such that ``T @ [p_cam, 1] = [p_world, 1]``."""
        t = np.eye(4)
        t[:3, :3] = self.pose.rotation().T
        t[:3, 3] = self.pose.position
        return t

    def project(self, points) -> np.ndarray:
        """World points (N, 3) → pixel coordinates (N, 2); NaN behind the camera."""
        pc = self.world_to_camera(points)
        k = self.intrinsics
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = np.stack([k.fx * pc[:, 0] / pc[:, 2] + k.cx, k.fy * pc[:, 1] / pc[:, 2] + k.cy], 1)
        uv[pc[:, 2] <= 0] = np.nan
        return uv

    def view_matrix(self) -> list[float]:
        """pybullet/OpenGL view matrix (16 floats, column-major)."""
        r = self.pose.rotation() * np.array([[1.0], [-1.0], [-1.0]])  # OpenCV → OpenGL axes
        m = np.eye(4)
        m[:3, :3] = r
        m[:3, 3] = -r @ np.asarray(self.pose.position)
        return m.T.ravel().tolist()

    def projection_matrix(self) -> list[float]:
        """OpenGL projection matrix from the intrinsics (16 floats, column-major).

        Off-centre principal points are honoured. TinyRenderer shows in pixel column i the
        point at NDC x = 2i/W − 1 and in row j the point at NDC y = 1 − 2(j + 1)/H (measured:
        with the textbook half-pixel offsets the silhouettes came out shifted by (+½, −½)
        pixel), so the matrix maps OpenCV pixel coordinates (u, v) to exactly those NDCs and
        the projected centre of a sphere falls on the centroid of its segmentation mask.
        """
        k, n, f = self.intrinsics, self.near, self.far
        m = np.zeros((4, 4))
        m[0, 0] = 2 * k.fx / k.width
        m[0, 2] = 1 - 2 * k.cx / k.width
        m[1, 1] = 2 * k.fy / k.height
        m[1, 2] = 2 * (k.cy + 1) / k.height - 1
        m[2, 2] = -(f + n) / (f - n)
        m[2, 3] = -2 * f * n / (f - n)
        m[3, 2] = -1.0
        return m.T.ravel().tolist()


@dataclass(frozen=True)
class Rig:
    """Cameras that see the same scene at the same moment from different poses."""

    name: str
    cameras: tuple[Camera, ...]

    def __post_init__(self) -> None:
        cams = tuple(self.cameras)
        if not cams or not all(isinstance(c, Camera) for c in cams):
            raise TypeError("cameras: expected a non-empty sequence of Camera")
        names = [c.name for c in cams]
        if len(set(names)) != len(names):
            raise ValueError(f"cameras: names must be unique, got {names}")
        object.__setattr__(self, "cameras", cams)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.cameras)

    def __getitem__(self, name: str) -> Camera:
        for cam in self.cameras:
            if cam.name == name:
                return cam
        raise KeyError(f"camera {name!r} not in rig {self.name!r} (cameras: {self.names})")

    def table(self):
        """One row per camera: intrinsics (pixels), FOV (degrees), position (m), sensor traits."""
        import pandas as pd

        rows = []
        for c in self.cameras:
            k, sen = c.intrinsics, c.sensor
            rows.append(
                {
                    "camera": c.name,
                    "width": k.width,
                    "height": k.height,
                    "fx": k.fx,
                    "fy": k.fy,
                    "cx": k.cx,
                    "cy": k.cy,
                    "hfov_deg": k.hfov_deg,
                    "vfov_deg": k.vfov_deg,
                    "x_m": c.pose.position[0],
                    "y_m": c.pose.position[1],
                    "z_m": c.pose.position[2],
                    "awb": f"{sen.awb} α={sen.awb_strength:g}",
                    "jpeg_quality": sen.jpeg_quality,
                    "depth": c.depth is not None,
                }
            )
        return pd.DataFrame(rows)

    def aimed_at(self, target) -> Rig:
        """Every camera keeps its position and turns towards ``target`` (the robot turning its
        head, the external cameras panned by hand)."""
        return replace(self, cameras=tuple(c.looking_at(target) for c in self.cameras))


VGA = (640, 480)

#: NAO v4 head lens height: the robot is 0.573 m tall; the top camera sits 6.4 cm above the
#: head-yaw joint (Aldebaran doc D4). Our choice: lens 0.50 m above the floor.
NAO_LENS_HEIGHT_M = 0.50

NAO_TOP = Camera(
    name="nao",
    intrinsics=Intrinsics.from_fov(*VGA, 60.9, 47.6),
    sensor=Sensor(
        full_well=2500.0,
        read_noise=6.0,
        ae_target=0.18,
        max_exposure=1.5,
        max_gain=8.0,
        colour_matrix=((0.84, 0.13, 0.03), (0.08, 0.84, 0.08), (0.03, 0.15, 0.82)),
        awb="grey_world",
        awb_strength=0.55,
        blur_sigma=0.8,
        chroma_subsample=True,
    ),
    pose=Pose((0.0, 0.0, NAO_LENS_HEIGHT_M), (1.6, 0.0, 0.05)),
    sources=(
        "MT9M114 top camera of NAO v4: 640×480 used by the thesis (§2.1), FOV 60.9°×47.6° and "
        "YUV422 output (Aldebaran doc, docs/design.md §9, D4). Noise (effective full well 2500 e⁻, "
        "read noise 6 e⁻), desaturating colour matrix, partial grey-world AWB (α = 0.55, so "
        "tungsten casts survive) and 0.8 px blur: our choice, to reproduce the thesis's "
        "'not very good cameras' (§2.1); not datasheet values."
    ),
)

IP_CAMERA = Camera(
    name="ip",
    intrinsics=Intrinsics.from_fov(*VGA, 70.0, 54.0),
    sensor=Sensor(
        full_well=6000.0,
        read_noise=5.0,
        ae_target=0.16,
        max_exposure=1.2,
        max_gain=6.0,
        colour_matrix=((1.12, -0.09, -0.03), (-0.05, 1.09, -0.04), (0.0, -0.12, 1.12)),
        awb="white_patch",
        awb_strength=0.75,
        wb_bias=(1.04, 1.0, 0.93),
        blur_sigma=0.6,
        gamma=2.2,
        jpeg_quality=55,
    ),
    pose=Pose((-0.2, 0.55, 1.05), (1.6, 0.0, 0.05)),
    sources=(
        "Thesis §3.1 names an IP camera beside the NAO (Figs 3.12, 3.15); model not available. "
        "Our choice: a consumer VGA IP camera — 70°×54° FOV, its ISP's saturating colour "
        "matrix, white-patch AWB (a different white balance from NAO's) with a warm bias, "
        "power-law gamma 2.2, JPEG quality 55 (streamed MJPEG artefacts); mounted 1.05 m high "
        "on a shelf 0.55 m to the robot's left."
    ),
)

WEBCAM = Camera(
    name="webcam",
    intrinsics=Intrinsics.from_fov(*VGA, 64.0, 50.0),
    sensor=Sensor(
        full_well=5000.0,
        read_noise=4.0,
        ae_target=0.19,
        max_exposure=1.5,
        max_gain=6.0,
        colour_matrix=((0.95, 0.05, 0.0), (0.03, 0.97, 0.0), (0.0, 0.08, 0.92)),
        awb="grey_world",
        awb_strength=0.85,
        wb_bias=(0.97, 1.0, 1.05),
        blur_sigma=0.7,
        jpeg_quality=85,
    ),
    pose=Pose((0.0, -0.5, 0.75), (1.6, 0.0, 0.05)),
    sources=(
        "Thesis §3.1 names a Web camera (Fig. 3.15); model not available. Our choice: a USB "
        "VGA webcam — 64°×50° FOV, near-full grey-world AWB (α = 0.85) with a slight cool "
        "bias, sRGB output, MJPEG quality 85; on a desk 0.75 m high, 0.5 m to the robot's right."
    ),
)

XTION = Camera(
    name="xtion",
    intrinsics=Intrinsics.from_fov(*VGA, 58.0, 45.0),
    sensor=Sensor(
        full_well=4000.0,
        read_noise=5.0,
        ae_target=0.18,
        colour_matrix=((0.9, 0.08, 0.02), (0.06, 0.9, 0.04), (0.02, 0.1, 0.88)),
        awb="grey_world",
        awb_strength=0.7,
        blur_sigma=1.0,
    ),
    depth=DepthSensor(),
    pose=Pose((0.0, -0.4, 0.6), (1.2, 0.0, 0.1)),
    near=0.1,
    sources=(
        "ASUS Xtion PRO LIVE (the thesis's 'Axus' camera, §4.1–4.2): VGA 640×480 RGB and "
        "depth, FOV 58°×45° (docs/design.md §9, D5); depth range 0.8–3.5 m commonly quoted (we cut "
        "at 0.5 m and 3.5 m). Depth noise model of Khoshelham & Elberink (2012) for the same "
        "PrimeSense sensor: baseline 7.5 cm, 1/8-pixel disparity, σ_Z ∝ Z². Depth registered "
        "to the RGB image (OpenNI registration). RGB sensor parameters: our choice."
    ),
)

#: All presets by name.
PRESETS: dict[str, Camera] = {c.name: c for c in (NAO_TOP, IP_CAMERA, WEBCAM, XTION)}


def rig_chapter3(target=(1.6, 0.0, 0.05)) -> Rig:
    """Chapter 3's rig: the NAO camera in the middle, the IP camera on its left, the web camera
    on its right, all aimed at ``target`` (thesis §3.1, Figs 3.12, 3.15; placement our choice)."""
    return Rig("chapter3", (NAO_TOP, IP_CAMERA, WEBCAM)).aimed_at(target)


def rig_chapter4(target=(1.0, 0.0, 0.1)) -> Rig:
    """Chapter 4's rig: the NAO camera in the middle, the IP camera (2-D) and the Xtion (3-D) on
    its two sides (thesis §4.1: "placed on the two sides of the NAO camera")."""
    return Rig(
        "chapter4",
        (
            NAO_TOP,
            IP_CAMERA.at((0.0, 0.45, 0.9), target),
            XTION.at((0.0, -0.4, 0.6), target),
        ),
    ).aimed_at(target)
