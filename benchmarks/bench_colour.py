"""Per-pixel colour map of a 640×480 frame: every path of ours and two peer engines, one run.

Target (docs/design.md §6.2): the exact colour map ≤ 10 ms per frame on one core, after a
one-time preparation ≤ 10 s; ``SugenoSystem.evaluate`` ≥ 5× faster than the evaluation it
replaced (kept in the package as ``_firing`` + ``_aggregate``, timed here as "previous").
The frame is scikit-image's ``coffee`` photo resized to 640×480 (bundled, offline).

Rows per rule base: the exact path (``colour_map`` with the system: 24-bit table lookup),
the approximate one (``ColourLUT``, 6 bits), ``SugenoSystem.evaluate`` (RGB conversion
reported beside it), the previous evaluation, simpful (scalar: timed on a sample of pixels
and extrapolated, marked ``extrapolated``) and pyfuzzylite 8 (vectorised over the frame).
pyfuzzylite is GPL-3: it is never a dependency of the package; ``make bench`` installs it
into ``.bench-gpl/`` (``benchmarks/requirements-gpl.txt``, hash-pinned) and puts that on
``PYTHONPATH`` for the benchmarks only. Without it the row says "not installed".

Agreement with direct evaluation (``system.evaluate(system.inputs_from_rgb(frame))``):
``same_colour`` = share of pixels with the same nearest colour constant, NaN ("no colour")
counting as a colour; ``max_abs_dy`` = largest |Δy| over pixels where both give a number.
simpful and pyfuzzylite average the rule constants without unwrapping them on the colour
circle (docs/design.md §4.2), so they disagree where Cyan and Blue fire together.

Times are CPU seconds of this process (one thread; median of repeats), so that other
processes on a shared machine do not inflate them; preparation is timed on a fresh cache
directory (build) and again from it (load).
"""

from __future__ import annotations

import contextlib
import functools
import io
import os
import tempfile
import time

import numpy as np
import pandas as pd

from nao_fusion.core import colour_table, fuzzy, rulebases

FRAME = (480, 640)
TARGET_MS = 10.0
TARGET_PREPARATION_S = 10.0


def frame() -> np.ndarray:
    """The benchmark frame: ``skimage.data.coffee()`` resized to 640×480, uint8 RGB."""
    import cv2
    from skimage import data

    return cv2.resize(data.coffee(), FRAME[::-1], interpolation=cv2.INTER_AREA)


def _cpu_median(fn, repeats: int) -> float:
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return float(np.median(times))


def agreement(y: np.ndarray, direct: np.ndarray) -> tuple[float, float]:
    """(share of the same nearest colour or both NaN, max |Δy| where both are numbers)."""
    y, direct = np.asarray(y, np.float64).ravel(), np.asarray(direct, np.float64).ravel()
    nan_y, nan_d = np.isnan(y), np.isnan(direct)
    same = nan_y == nan_d
    both = ~nan_y & ~nan_d
    same[both] = np.mod(np.round(y[both]) - np.round(direct[both]), 9) == 0
    dy = float(np.abs(y[both] - direct[both]).max()) if both.any() else 0.0
    return float(same.mean()), dy


def previous_evaluate(system: fuzzy.SugenoSystem, x: np.ndarray) -> np.ndarray:
    """The evaluation ``SugenoSystem.evaluate`` replaced: every rule, blocks of 4096 rows."""
    flat = x.reshape(-1, system.n_inputs)
    out = np.empty(flat.shape[0])
    for start in range(0, flat.shape[0], 4096):
        part = flat[start : start + 4096]
        out[start : start + 4096] = system._aggregate(system._firing(part))
    return out.reshape(x.shape[:-1])


def to_fuzzylite(system: fuzzy.SugenoSystem):
    """The same rule base as a pyfuzzylite ``Engine`` (product AND, weighted average).

    As :func:`nao_fusion.core.fuzzy.to_simpful`: a circular trapezoid that crosses the period
    is cut into two plain trapezoids OR-ed by maximum (they do not overlap, so the maximum is
    the circular membership); rule weights multiply the activation degree, as ours do.
    """
    import fuzzylite as fl

    inputs, split = [], set()
    for var in system.variables:
        terms = []
        for label, mf in var.terms.items():
            pieces = mf.plain_trapezoids()
            if len(pieces) > 1:
                split.add((var.name, label))
            terms.extend(fl.Trapezoid(label + suffix, *p) for suffix, p in pieces)
        lo, hi = var.range
        inputs.append(fl.InputVariable(name=var.name, minimum=lo, maximum=hi, terms=terms))
    output = fl.OutputVariable(
        name="colour",
        minimum=0.0,
        maximum=10.0,
        defuzzifier=fl.WeightedAverage(),
        terms=[fl.Constant(name, value) for name, value in system.scale.items()],
    )
    rules = []
    for rule in system.rules:
        clauses = [
            f"({v} is {lab}xa or {v} is {lab}xb)" if (v, lab) in split else f"{v} is {lab}"
            for v, lab in rule.premise
        ]
        text = f"if {' and '.join(clauses)} then colour is {rule.colour}"
        rules.append(fl.Rule.create(text + ("" if rule.weight == 1.0 else f" with {rule.weight}")))
    block = fl.RuleBlock(
        conjunction=fl.AlgebraicProduct(),
        disjunction=fl.Maximum(),
        implication=fl.AlgebraicProduct(),
        activation=fl.General(),
        rules=rules,
    )
    return fl.Engine(
        name=system.name, input_variables=inputs, output_variables=[output], rule_blocks=[block]
    )


def _fuzzylite_run(engine, x: np.ndarray) -> np.ndarray:
    flat = x.reshape(-1, x.shape[-1])
    for j, var in enumerate(engine.input_variables):
        var.value = flat[:, j]
    engine.process()
    return np.asarray(engine.output_variables[0].value, dtype=np.float64)


def _simpful_sample(system, flat, rng, n):
    with contextlib.redirect_stdout(io.StringIO()):
        fs = fuzzy.to_simpful(system)
    idx = rng.choice(flat.shape[0], n, replace=False)
    out = np.empty(n)
    t0 = time.process_time()
    with contextlib.redirect_stdout(io.StringIO()):
        for k, v in enumerate(flat[idx]):
            for var, value in zip(system.input_names, v, strict=True):
                fs.set_variable(var, float(value))
            out[k] = fs.Sugeno_inference(["colour"])["colour"]
    return (time.process_time() - t0) / n, idx, out


def _preparation(system) -> tuple[float, float]:
    """CPU seconds to build the exact table in a fresh cache directory, then to load it."""
    saved = os.environ.get("NAO_FUSION_CACHE")
    with tempfile.TemporaryDirectory(prefix="nao-fusion-bench-") as tmp:
        os.environ["NAO_FUSION_CACHE"] = tmp
        try:
            colour_table.forget()
            t0 = time.process_time()
            built = colour_table.colour_table(system)
            build = time.process_time() - t0
            assert built.source == "built"
            colour_table.forget()
            t0 = time.process_time()
            loaded = colour_table.colour_table(system)
            load = time.process_time() - t0
            assert loaded.source == "cache"
        finally:
            colour_table.forget()
            if saved is None:
                os.environ.pop("NAO_FUSION_CACHE", None)
            else:
                os.environ["NAO_FUSION_CACHE"] = saved
    return build, load


def main(quick: bool = False) -> pd.DataFrame:
    """One row per (rule base, method): ms per frame, agreement with direct evaluation."""
    img = frame()
    n_pixels = img.shape[0] * img.shape[1]
    repeats = 3 if quick else 15
    slow_repeats = 1 if quick else 3
    n_simpful = 30 if quick else 200
    rng = np.random.default_rng(0)
    try:
        import fuzzylite  # noqa: F401  (GPL-3: benchmark-only, see the module docstring)

        have_fuzzylite = True
    except ImportError:
        have_fuzzylite = False
    rows = []
    for name in ("hsv", "lab"):
        fis = rulebases.load(name)
        x = fis.inputs_from_rgb(img)
        direct = fis.evaluate(x)
        common = {"rule_base": name, "rules": len(fis.rules)}

        def row(method, ms, y=None, note="", extrapolated=False, prep=np.nan, **kw):
            direct, common = kw.pop("direct"), kw.pop("common")
            same, dy = agreement(y, kw.pop("against", direct)) if y is not None else (np.nan,) * 2
            rows.append(
                {
                    **common,
                    "method": method,
                    "ms_per_frame": ms,
                    "preparation_s": prep,
                    "same_colour": same,
                    "max_abs_dy": dy,
                    "extrapolated": extrapolated,
                    "note": note,
                }
            )

        row = functools.partial(row, direct=direct, common=common)
        build, load = (np.nan, np.nan) if quick else _preparation(fis)
        table = colour_table.colour_table(fis)
        t = _cpu_median(lambda fis=fis: fuzzy.colour_map(img, fis), repeats)
        row(
            "colour_map exact (24-bit table)",
            1e3 * t,
            fuzzy.colour_map(img, fis),
            "preparation not timed in quick mode"
            if quick
            else f"table built in {build:.1f} s once, loaded from the cache in {load:.2f} s",
            prep=build,
        )
        lut_build = time.process_time()
        lut = fuzzy.ColourLUT(fis, bits=6)
        lut_build = time.process_time() - lut_build
        t = _cpu_median(lambda lut=lut: fuzzy.colour_map(img, lut), repeats)
        row("ColourLUT 6 bit (approximate)", 1e3 * t, lut(img), "cell centres", prep=lut_build)
        t_conv = _cpu_median(lambda fis=fis: fis.inputs_from_rgb(img), slow_repeats)
        t_eval = _cpu_median(lambda fis=fis, x=x: fis.evaluate(x), slow_repeats)
        row(
            "SugenoSystem.evaluate",
            1e3 * t_eval,
            direct,
            f"+ {1e3 * t_conv:.0f} ms RGB->{name} conversion",
        )
        t_prev = _cpu_median(lambda fis=fis, x=x: previous_evaluate(fis, x), slow_repeats)
        row(
            "previous evaluate (every rule)",
            1e3 * t_prev,
            previous_evaluate(fis, x),
            f"evaluate is {t_prev / t_eval:.1f}x faster",
        )
        per, idx, y_sf = _simpful_sample(fis, x.reshape(-1, 3), rng, n_simpful)
        row(
            "simpful 2.12 (scalar)",
            1e3 * per * n_pixels,
            y_sf,
            f"{1e3 * per:.3f} ms per pixel x {n_pixels} ({n_simpful} pixels timed and compared)",
            extrapolated=True,
            against=direct.reshape(-1)[idx],
        )
        if have_fuzzylite:
            engine = to_fuzzylite(fis)
            t = _cpu_median(lambda e=engine, x=x: _fuzzylite_run(e, x), slow_repeats)
            row(
                "pyfuzzylite 8 (vectorised)",
                1e3 * t,
                _fuzzylite_run(engine, x),
                "GPL-3, bench only",
            )
        else:
            row(
                "pyfuzzylite 8 (vectorised)", np.nan, None, "not installed (make bench installs it)"
            )
        assert table.source in ("built", "cache")
    df = pd.DataFrame(rows)
    ours = df["method"].str.startswith("colour_map exact")
    exact_ms = df[ours].set_index("rule_base")["ms_per_frame"]
    df["ratio_vs_exact"] = df["ms_per_frame"] / df["rule_base"].map(exact_ms)
    df["meets_target"] = None
    df.loc[ours, "meets_target"] = (df.loc[ours, "ms_per_frame"] <= TARGET_MS) & (
        df.loc[ours, "preparation_s"].fillna(0) <= TARGET_PREPARATION_S
    )
    df.attrs["cpu_count"] = os.cpu_count()
    return df[
        [
            "rule_base",
            "rules",
            "method",
            "ms_per_frame",
            "ratio_vs_exact",
            "preparation_s",
            "same_colour",
            "max_abs_dy",
            "meets_target",
            "extrapolated",
            "note",
        ]
    ]


if __name__ == "__main__":
    pd.set_option("display.width", 220)
    pd.set_option("display.max_colwidth", 80)
    print(main().to_string(index=False))
