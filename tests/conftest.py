"""Shared fixtures: a headless matplotlib, the colour frame, a synthetic observations table.

The observations table is made from known sRGB colours with seeded noise, so that the expected
behaviour is clear: a noisier camera is less reliable, and fusion can be checked against a
direct, per-trial combination with nao_fusion.core.belief. 360 balls (nine colours), three
cameras, odd trials in the test split, about 5 % of views missed (NaN colour), a
``temperature_K`` condition.
"""

from functools import lru_cache

import matplotlib

matplotlib.use("Agg")  # before pyplot is imported anywhere: tests never open a window

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from hypothesis import settings

from nao_fusion.core import colours, masses
from nao_fusion.studies.colour_observations import add_fuzzy_outputs

# The property tests draw the same examples on every run (hypothesis seeds each test from its
# name): the verdict depends on the code, never on the draw. Loaded before the test modules
# build their settings, which inherit it.
settings.register_profile("deterministic", derandomize=True)
settings.load_profile("deterministic")

#: Colour noise (sRGB standard deviation) of each synthetic camera: ip < nao < web.
CAMERA_NOISE = {"nao": 0.08, "ip": 0.05, "web": 0.12}


@lru_cache(maxsize=1)
def _observations() -> pd.DataFrame:
    rng = np.random.default_rng(0)
    rows = []
    for trial in range(360):
        truth = colours.COLOURS[trial % 9]
        for camera, sd in CAMERA_NOISE.items():
            rgb = np.clip(np.array(colours.DISPLAY_RGB[truth]) + rng.normal(0, sd, 3), 0, 1)
            seen = rng.random() > 0.05
            h, s, v = colours.to_hsv(rgb) if seen else (np.nan,) * 3
            L, a, b = colours.to_lab(rgb) if seen else (np.nan,) * 3
            rows.append(
                dict(
                    trial=trial,
                    camera=camera,
                    split="test" if trial % 2 else "calibration",
                    truth=truth,
                    h=h,
                    s=s,
                    v=v,
                    L=L,
                    a=a,
                    b=b,
                    temperature_K=2700 if trial % 3 == 0 else 6500,
                )
            )
    return add_fuzzy_outputs(pd.DataFrame(rows))


@pytest.fixture(scope="module")
def obs() -> pd.DataFrame:
    """A copy of the synthetic observations table, one per test module."""
    return _observations().copy()


@pytest.fixture
def camera_noise() -> dict[str, float]:
    """The colour noise of each synthetic camera of :func:`obs`."""
    return dict(CAMERA_NOISE)


@pytest.fixture
def colour_frame():
    """The nine-colour frame of chapters 2–3 (:func:`nao_fusion.core.masses.colour_frame`)."""
    return masses.colour_frame()


@pytest.fixture(autouse=True)
def _close_figures():
    """Every test starts and ends without open figures."""
    yield
    plt.close("all")
