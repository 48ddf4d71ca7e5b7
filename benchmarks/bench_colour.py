"""Per-pixel colour map of a 640×480 frame: our LUT and direct evaluation against simpful.

Target (docs/design.md §6.2): ≤ 10 ms per frame on one core. The frame is scikit-image's ``coffee``
photo resized to 640×480 (bundled, offline). simpful is scalar, so it is timed on ~100
pixels and extrapolated to the frame (marked ``extrapolated``). pyfuzzylite (GPL-3) is not
installed and not compared. Timings are medians of repeated runs in this process; numpy
does these operations on one thread.
"""

from __future__ import annotations

import contextlib
import io
import os
import time

import numpy as np
import pandas as pd

from nao_fusion.core import fuzzy, rulebases

FRAME = (480, 640)


def frame() -> np.ndarray:
    """The benchmark frame: ``skimage.data.coffee()`` resized to 640×480, uint8 RGB."""
    import cv2
    from skimage import data

    return cv2.resize(data.coffee(), FRAME[::-1], interpolation=cv2.INTER_AREA)


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main(quick: bool = False) -> pd.DataFrame:
    """Time the colour map of one 640×480 frame; one row per method, ratio vs the LUT."""
    img = frame()
    n_pixels = img.shape[0] * img.shape[1]
    repeats = 5 if quick else 30
    n_simpful = 30 if quick else 100
    rng = np.random.default_rng(0)
    rows = []
    for name in ("hsv", "lab"):
        fis = rulebases.load(name)
        t0 = time.perf_counter()
        lut = fuzzy.ColourLUT(fis, bits=6)
        build = time.perf_counter() - t0
        t_lut = _median_time(lambda lut=lut: fuzzy.colour_map(img, lut), repeats)
        x = fis.inputs_from_rgb(img)
        t_conv = _median_time(lambda fis=fis: fis.inputs_from_rgb(img), 1 if quick else 3)
        t_direct = _median_time(lambda fis=fis, x=x: fis.evaluate(x), 1 if quick else 3)
        flat = x.reshape(-1, 3)
        sample = flat[rng.choice(flat.shape[0], n_simpful, replace=False)]
        with contextlib.redirect_stdout(io.StringIO()):
            fs = fuzzy.to_simpful(fis)
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()):
            for v in sample:
                for var, value in zip(fis.input_names, v, strict=True):
                    fs.set_variable(var, float(value))
                fs.Sugeno_inference(["colour"])
        per_sample = (time.perf_counter() - t0) / n_simpful
        agree = fuzzy.colour_map(img, lut)
        direct = fis.evaluate(x)
        same = np.isnan(agree) == np.isnan(direct)
        both = ~np.isnan(agree) & ~np.isnan(direct)
        same[both] = np.mod(np.round(agree[both]) - np.round(direct[both]), 9) == 0
        common = {"rule_base": name, "rules": len(fis.rules)}
        rows += [
            {
                **common,
                "method": "ColourLUT 6 bit (gather)",
                "ms_per_frame": 1e3 * t_lut,
                "extrapolated": False,
                "note": f"build {build:.2f} s once; same nearest colour as direct on "
                f"{100 * same.mean():.2f}% of pixels",
            },
            {
                **common,
                "method": "SugenoSystem.evaluate (vectorised)",
                "ms_per_frame": 1e3 * t_direct,
                "extrapolated": False,
                "note": f"+ {1e3 * t_conv:.0f} ms RGB->{name} conversion",
            },
            {
                **common,
                "method": "simpful 2.12 Sugeno_inference (scalar)",
                "ms_per_frame": 1e3 * per_sample * n_pixels,
                "extrapolated": True,
                "note": f"{1e3 * per_sample:.3f} ms per sample x {n_pixels} pixels "
                f"({n_simpful} samples timed; conversion excluded)",
            },
        ]
    df = pd.DataFrame(rows)
    lut_ms = df[df["method"].str.startswith("ColourLUT")].set_index("rule_base")["ms_per_frame"]
    df["ratio_vs_lut"] = df["ms_per_frame"] / df["rule_base"].map(lut_ms)
    df["meets_10ms"] = df["ms_per_frame"] <= 10.0
    df["ms_per_frame"] = df["ms_per_frame"].round(2)
    df["ratio_vs_lut"] = df["ratio_vs_lut"].round(1)
    df.attrs["cpu_count"] = os.cpu_count()
    return df[
        [
            "rule_base",
            "rules",
            "method",
            "ms_per_frame",
            "ratio_vs_lut",
            "meets_10ms",
            "extrapolated",
            "note",
        ]
    ]


if __name__ == "__main__":
    pd.set_option("display.width", 200)
    pd.set_option("display.max_colwidth", 90)
    print(main().to_string(index=False))
