"""The README's benchmark block, rendered from the committed results of one benchmark run.

``python benchmarks/run.py --save colour pipeline explore`` writes
``benchmarks/results/colour.csv``, ``pipeline.csv`` and ``explore.csv`` and rewrites the block
between ``<!-- bench:begin -->`` and ``<!-- bench:end -->`` in README.md with :func:`render`;
``tests/test_benchmark_results.py`` checks that the block is what the CSVs give, so no number
in it is typed by hand.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"
README = HERE.parent / "README.md"
BEGIN, END = "<!-- bench:begin -->", "<!-- bench:end -->"

#: README row label of each method of ``bench_colour`` (in this order).
COLOUR_ROWS = {
    "colour_map exact (24-bit table)": "exact: `colour_map(image, system)`, 24-bit table",
    "ColourLUT 6 bit (approximate)": "approximate: `ColourLUT`, 6 bits",
    "SugenoSystem.evaluate": "`SugenoSystem.evaluate` (the reference)",
    "previous evaluate (every rule)": "the evaluation `evaluate` replaced",
    "pyfuzzylite 8 (vectorised)": "pyfuzzylite 8, vectorised (plain average: the Cyan–Blue seam differs)",
    "simpful 2.12 (scalar)": "simpful 2.12, one pixel at a time, rule weights left out (extrapolated; 200 pixels compared)",
}


def _ms(v: float) -> str:
    if not np.isfinite(v):
        return "—"
    if v >= 10_000:
        return f"{v / 1e3:.0f} s"
    return f"{v:.3g} ms" if v < 100 else f"{v:.0f} ms"


def _share(v: float) -> str:
    if not np.isfinite(v):
        return "—"
    return "100 %" if v == 1.0 else f"{100 * v:.3f} %"


def render(results: Path = RESULTS) -> str:
    """The Markdown between the markers, from ``colour.csv`` and ``pipeline.csv``."""
    colour = pd.read_csv(results / "colour.csv")
    by = colour.set_index(["method", "rule_base"])
    lines = [
        "Written by `python benchmarks/run.py --save colour pipeline explore` from",
        "`benchmarks/results/colour.csv`, `pipeline.csv` and `explore.csv`: CPU time of one",
        "run on one core of this 2-core machine unless said otherwise; do not edit by hand.",
        "",
        "| colour map of a 640×480 photo | HSV | Lab | same nearest colour as direct evaluation, HSV / Lab |",
        "|---|---|---|---|",
    ]
    for method, label in COLOUR_ROWS.items():
        h, lab = by.loc[(method, "hsv")], by.loc[(method, "lab")]
        agree = f"{_share(h['same_colour'])} / {_share(lab['same_colour'])}"
        if method.startswith("colour_map exact"):
            agree += f" (max \\|Δy\\| {h['max_abs_dy']:.3g} / {lab['max_abs_dy']:.3g})"
        elif method.startswith("SugenoSystem"):
            agree = "—"
        lines.append(
            f"| {label} | {_ms(h['ms_per_frame'])} | {_ms(lab['ms_per_frame'])} | {agree} |"
        )
        if method.startswith("colour_map exact"):
            lines.append(
                f"| preparation of the exact table, once, then cached | "
                f"{h['preparation_s']:.1f} s | {lab['preparation_s']:.1f} s | |"
            )
    pipe = pd.read_csv(results / "pipeline.csv").set_index(["stage", "space"])
    whole = "whole frame (recognise_frame)"
    window = "find_ball_near x3 (Hough in a window)"
    hough = "find_balls x3 (Hough, whole image)"
    before = "whole frame, Hough on the whole images (window=False)"
    reference = "reference: colour_map exact of one image"
    seq, pool = "whole frame, sequential", "whole frame, 3 threads (workers=3)"

    def ms(stage, space="hsv"):
        return _ms(pipe.loc[(stage, space), "ms_per_frame"])

    share = pipe.loc[(window, "hsv"), "window_share"]
    t = {k: pipe.loc[(k, "hsv"), "ms_per_frame"] for k in (whole, before, reference)}
    exact = by.loc[("colour_map exact (24-bit table)", "hsv"), "ms_per_frame"]
    target = 15.0  # bench_pipeline.TARGET_MS
    slowest = max(
        pipe.loc[(whole, "hsv"), "ms_per_frame"], pipe.loc[(whole, "lab"), "ms_per_frame"]
    )
    verdict = "within" if slowest <= target else "above"
    lines += [
        "",
        "One three-camera frame end to end (`studies.frame_pipeline.recognise_frame`, three "
        f"640×480 images), CPU time: {ms(whole)} (HSV), {ms(whole, 'lab')} (Lab), {verdict} "
        f"the 15 ms target in this run. The three Hough transforms take {ms(window)} in "
        f"windows around the hints ({100 * share:.0f} % of the image on average; the whole "
        f"image's circle, `vision.hough_window`), {ms(hough)} on the whole images; the whole "
        f"frame with the Hough transform on the whole images takes {ms(before)} / "
        f"{ms(before, 'lab')} in the same run, so the window saves "
        f"{100 * (1 - t[whole] / t[before]):.0f} % (HSV). The exact colour map of one image "
        f"took {_ms(t[reference])} in this run and {_ms(exact)} in the colour run above (a "
        f"ratio of {t[reference] / exact:.2f}: how much slower, or faster, this run's machine "
        "was). Wall clock, the two paths "
        "alternating in one run (other processes may share the machine): sequential "
        f"{ms(seq)} / {ms(seq, 'lab')}, the cameras in a pool of 3 threads "
        f"{ms(pool)} / {ms(pool, 'lab')} (HSV / Lab; speed-up "
        f"{pipe.loc[(pool, 'hsv'), 'speedup']:.2f}× / {pipe.loc[(pool, 'lab'), 'speedup']:.2f}×,"
        " same result).",
    ]
    if (results / "explore.csv").exists():
        lines += ["", *_explore_lines(pd.read_csv(results / "explore.csv"))]
    return "\n".join(lines)


def _explore_lines(explore: pd.DataFrame) -> list[str]:
    """The explorer's update time and the sweep's scaling, from ``bench_explore``."""
    updates = explore[explore["what"].str.startswith("explorer update")]
    slowest = updates.loc[updates["total_s"].idxmax()]
    sweeps = explore[explore["what"].str.startswith("sweep on")].reset_index(drop=True)
    efficiency = explore.loc[explore["what"].str.startswith("sweep scaling"), "efficiency"]
    rates = ", ".join(
        f"{row['configurations_per_s']:g} configurations/s on {workers} worker"
        + ("s" if workers > 1 else "")
        for workers, row in zip((1, 2), sweeps.to_dict("records"), strict=True)
    )
    return [
        "The explorer on the full balls set (`benchmarks/bench_explore.py`, wall clock): the "
        f"slowest of {len(updates)} updates takes {slowest['total_s']:.2f} s "
        f"({slowest['compute_s']:.2f} s computing, {slowest['draw_s']:.2f} s drawing the kept "
        f"figure in place; a new figure took {slowest['draw_new_s']:.2f} s); the target is "
        "1 s. The sweep's tasks on a Dask local cluster: "
        f"{rates}, a scaling efficiency of {float(efficiency.iloc[0]):.2f} (target 0.8).",
    ]


def update_readme(readme: Path = README, results: Path = RESULTS) -> bool:
    """Rewrite the block in ``readme``; True if it changed."""
    text = readme.read_text(encoding="utf-8")
    start, stop = text.index(BEGIN) + len(BEGIN), text.index(END)
    new = text[:start] + "\n" + render(results) + "\n" + text[stop:]
    if new != text:
        readme.write_text(new, encoding="utf-8")
    return new != text


def readme_block(readme: Path = README) -> str:
    """The Markdown now between the markers of ``readme``."""
    text = readme.read_text(encoding="utf-8")
    return text[text.index(BEGIN) + len(BEGIN) : text.index(END)].strip("\n")
