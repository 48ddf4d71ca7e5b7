"""Lights of a scene: direction, strength, colour temperature and ambient level.

Thesis §2.1 and §1.3: the robot works "in an uncontrolled environment" where the lighting
varies; the thesis gives no lighting conditions (docs/thesis.md §2.6: not available).
Our choice: one lamp per scene described by :class:`Lighting`, spanning 2700 K (tungsten) to
6500 K (daylight) and a 10:1 range of strength, because those are the two things that change
the colour a camera reports for the same ball (chromatic cast and noise/exposure).

Colour of a light
-----------------
:func:`light_rgb` gives the linear-sRGB colour of a Planckian (black-body) radiator of the
requested correlated colour temperature, computed with colour-science: CCT → CIE 1931 xy by
Kang et al. (2002) (valid 1667–25000 K), xy with Y = 1 → XYZ → linear sRGB (D65 white, no
transfer function). The result has unit luminance (Y = 1), so ``strength`` alone sets the
brightness and ``temperature_k`` alone sets the chromaticity. 6500 K maps to about
(1.04, 0.98, 1.04); 2700 K to about (1.93, 0.81, 0.19): red-orange, as tungsten is.

How it enters the renderer
--------------------------
pybullet's TinyRenderer multiplies only the direct (diffuse + specular) term by its
``lightColor``, not the ambient term. In a room lit by one lamp the ambient light has the
lamp's colour too, so we render with a white light and multiply the whole linear radiance by
:func:`light_rgb` × ``strength`` afterwards (:func:`nao_fusion.sim.scenes.raster`). Direction,
ambient, diffuse and specular coefficients and shadows are passed to ``getCameraImage``.

References
----------
.. [Kang2002] B. Kang, O. Moon, C. Hong, H. Lee, B. Cho, Y. Kim, "Design of advanced color
   temperature control system for HDTV applications", Journal of the Korean Physical Society
   41(6), 865–871, 2002.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

__all__ = ["LIGHTINGS", "Lighting", "light_rgb"]

#: Valid colour temperatures of :class:`Lighting` (K): tungsten to daylight, with margin.
TEMPERATURE_RANGE_K = (2000.0, 10000.0)


@lru_cache(maxsize=256)
def _light_rgb_cached(temperature_k: float) -> tuple[float, float, float]:
    import colour

    x, y = colour.temperature.CCT_to_xy_Kang2002(temperature_k)
    xyz = np.array([x / y, 1.0, (1.0 - x - y) / y])
    rgb = colour.XYZ_to_RGB(xyz, colour.RGB_COLOURSPACES["sRGB"], apply_cctf_encoding=False)
    return tuple(float(v) for v in rgb)


def light_rgb(temperature_k: float) -> np.ndarray:
    """Linear-sRGB colour of a black-body light of unit luminance.

    Parameters
    ----------
    temperature_k : float
        Correlated colour temperature in kelvin, in [2000, 10000].

    Returns
    -------
    ndarray, shape (3,)
        Linear sRGB (D65 white = (1, 1, 1) would be a 6504 K daylight; a Planckian 6500 K
        radiator is very slightly greenish against it). Luminance Y = 1.

    Raises
    ------
    ValueError
        If ``temperature_k`` is not a finite number in range.

    Examples
    --------
    >>> rgb = light_rgb(2700.0)
    >>> bool(rgb[0] > rgb[1] > rgb[2])
    True
    """
    t = _check_temperature(temperature_k)
    return np.array(_light_rgb_cached(t))


def _check_temperature(temperature_k) -> float:
    try:
        t = float(temperature_k)
    except (TypeError, ValueError):
        raise TypeError(
            f"temperature_k: expected a number of kelvin, got {type(temperature_k).__name__}"
        ) from None
    lo, hi = TEMPERATURE_RANGE_K
    if not np.isfinite(t) or not lo <= t <= hi:
        raise ValueError(f"temperature_k: expected kelvin in [{lo:g}, {hi:g}], got {t!r}")
    return t


@dataclass(frozen=True)
class Lighting:
    """One lamp lighting a scene.

    Parameters
    ----------
    name : str
        A short label used in dataset tables (e.g. ``"tungsten_dim"``).
    temperature_k : float
        Correlated colour temperature (K), 2700 K tungsten … 6500 K daylight.
    strength : float
        Illuminance relative to a well-lit office (1.0). It scales the number of photons
        each camera collects, so a dim scene (0.2) forces longer exposure / more gain and
        gives noisier images (see :mod:`nao_fusion.sim.cameras`). Must be > 0.
    direction : tuple of 3 floats
        Vector from the scene towards the lamp (world frame, z up); need not be unit.
    ambient, diffuse, specular : float
        TinyRenderer's ``lightAmbientCoeff``, ``lightDiffuseCoeff``, ``lightSpecularCoeff``.
    shadow : bool
        Cast shadows (TinyRenderer shadow map).
    """

    name: str = "daylight"
    temperature_k: float = 6500.0
    strength: float = 1.0
    direction: tuple[float, float, float] = (-0.4, 0.3, 1.0)
    ambient: float = 0.45
    diffuse: float = 0.6
    specular: float = 0.25
    shadow: bool = True

    def __post_init__(self) -> None:
        _check_temperature(self.temperature_k)
        if not (np.isfinite(self.strength) and self.strength > 0):
            raise ValueError(f"strength: expected a positive number, got {self.strength!r}")
        d = np.asarray(self.direction, dtype=float)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) == 0:
            raise ValueError(f"direction: expected a non-zero 3-vector, got {self.direction!r}")
        for field in ("ambient", "diffuse", "specular"):
            value = getattr(self, field)
            if not (np.isfinite(value) and 0 <= value <= 2):
                raise ValueError(f"{field}: expected a coefficient in [0, 2], got {value!r}")
        object.__setattr__(self, "direction", tuple(float(v) for v in d))
        object.__setattr__(self, "temperature_k", float(self.temperature_k))
        object.__setattr__(self, "strength", float(self.strength))

    @property
    def rgb(self) -> np.ndarray:
        """Linear-sRGB multiplier of the scene radiance: ``light_rgb(T) * strength``."""
        return light_rgb(self.temperature_k) * self.strength

    def pybullet_kwargs(self) -> dict:
        """Keyword arguments for ``getCameraImage`` (white ``lightColor``; see module notes)."""
        return {
            "lightDirection": list(self.direction),
            "lightColor": [1.0, 1.0, 1.0],
            "lightAmbientCoeff": self.ambient,
            "lightDiffuseCoeff": self.diffuse,
            "lightSpecularCoeff": self.specular,
            "shadow": int(self.shadow),
        }


#: Named lightings used by the dataset manifests (our choice; thesis: not available).
#: Strength 1 is a bright office; 0.25 a dim room lit by one bulb.
LIGHTINGS: dict[str, Lighting] = {
    "daylight": Lighting("daylight", 6500.0, 1.0, (-0.4, 0.3, 1.0)),
    "overcast": Lighting("overcast", 5500.0, 0.55, (0.2, 0.8, 1.0), ambient=0.6, diffuse=0.4),
    "fluorescent": Lighting("fluorescent", 4000.0, 0.8, (0.0, 0.0, 1.0), ambient=0.55),
    "halogen": Lighting("halogen", 3200.0, 0.7, (0.6, -0.5, 0.8)),
    "tungsten": Lighting("tungsten", 2700.0, 0.5, (-0.6, -0.4, 0.9)),
    "tungsten_dim": Lighting("tungsten_dim", 2700.0, 0.2, (0.3, 0.6, 0.7), ambient=0.35),
}
