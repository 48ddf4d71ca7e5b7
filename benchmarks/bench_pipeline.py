"""One three-camera frame end to end: three 640×480 images → balls → colours → masses → fusion.

Target (docs/design.md §6.2): ≤ 15 ms per frame on one core (30 fps with room to spare; the
first target was 33 ms, the NAO camera's 30 fps). The frame is a
real test frame of the ``balls_quick`` set (NAO, IP and web camera at the same moment);
the ball is the one nearest to where the first ball of the scene truly is in each image
(:func:`nao_fusion.studies.frame_pipeline.recognise_frame`). Rows: each stage alone and the
whole chain, per frame: CPU seconds of this process, best of several repeats, one thread
(OpenCV's thread pool set to 1), so that other processes on a shared machine do not inflate
them. The Hough transform (OpenCV ``HOUGH_GRADIENT_ALT``) is most of the time: with a hint
the pipeline runs it in a window around the hint
(:func:`nao_fusion.vision.hough_window.find_ball_near`, the whole image's circle,
docs/design.md §4.40; ``window_share``: the windows' mean share of the image), and the
whole-image transform is timed beside it. The colour stages (mean colour, Sugeno on the
balls' mean colours) are about a millisecond together, so a per-pixel colour map (even the
exact 2 ms one) would only add time here; Sugeno and the masses are evaluated for the three
cameras in one call each (the same numbers as one call per camera). Two rows for reference:
the whole frame with the Hough transform on the whole images (``window=False``, the pipeline
before the window), and the exact colour map of one image — ``bench_colour``'s exact row,
timed again here, so that runs on a faster or slower moment of a shared machine can be
compared.

The cameras' steps can run in a thread pool (``recognise_frame(..., workers=3)``,
docs/design.md §4.40): CPU time cannot show that, so the whole frame is also timed by the
wall clock, the sequential path and the pool alternating within one loop (the same load on
both), best of the repeats; ``speedup`` is sequential / pooled wall time of this run. On a
machine shared with other processes, wall times are "under load".
"""

from __future__ import annotations

import time

import cv2
import numpy as np
import pandas as pd

TARGET_MS = 15.0


def _best_ms(fn, repeat: int) -> float:
    fn()
    best = np.inf
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best * 1e3


def main(quick: bool = False) -> pd.DataFrame:
    from nao_fusion.data import registry as datasets
    from nao_fusion.studies.colour_observations import load_observations

    cv2.setNumThreads(1)
    repeat = 3 if quick else 30
    table = datasets.load_table("balls_quick")
    obs = load_observations("balls_quick")
    first = table[(table["split"] == "test") & (table["ball"] == 0)]
    scene = first["scene_id"].iloc[0]
    rows = first[first["scene_id"] == scene].set_index("camera")
    cams = ["nao", "ip", "webcam"]
    images = {c: datasets.load_image("balls_quick", rows.loc[c, "image"]) for c in cams}
    near = {c: (rows.loc[c, "true_x"], rows.loc[c, "true_y"]) for c in cams}
    out = []
    for space in ("hsv", "lab"):
        out += _time_space(space, images, near, rows, cams, obs, repeat)
    return pd.DataFrame(out)


def _best_wall_ms(fns: dict, repeat: int) -> dict:
    """Best wall-clock time (ms) of each function, the functions alternating in one loop."""
    for fn in fns.values():
        fn()
    best = dict.fromkeys(fns, np.inf)
    for _ in range(repeat):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            best[name] = min(best[name], time.perf_counter() - t0)
    return {name: v * 1e3 for name, v in best.items()}


def _time_space(space, images, near, rows, cams, obs, repeat) -> list[dict]:
    """Stage and whole-chain timings of one colour space on one frame."""
    from nao_fusion.core import belief, masses, rulebases
    from nao_fusion.core.fuzzy import colour_map
    from nao_fusion.studies.colour_observations import discount_reliability
    from nao_fusion.studies.frame_pipeline import recognise_frame
    from nao_fusion.vision import balls as vb
    from nao_fusion.vision.hough_window import find_ball_near

    system = rulebases.load(space)
    rel = discount_reliability(obs, space, 0.25).to_dict()
    frame = masses.colour_frame()
    found = {c: vb.find_balls(images[c]) for c in cams}
    ball = {c: found[c][0] for c in cams}
    colour = np.array([vb.mean_colour(images[c], ball[c], space) for c in cams])
    ys = system.evaluate(colour)
    ms = [masses.from_fuzzy_output(y, 0.25, frame) for y in ys]
    stages = {
        "find_balls x3 (Hough, whole image)": lambda: [vb.find_balls(images[c]) for c in cams],
        "find_ball_near x3 (Hough in a window)": lambda: [
            find_ball_near(images[c], near[c]) for c in cams
        ],
        "mean_colour x3": lambda: [vb.mean_colour(images[c], ball[c], space) for c in cams],
        "Sugeno (3 cameras, one call)": lambda: system.evaluate(colour),
        "masses (3 cameras, one call)": lambda: masses.from_fuzzy_output(ys, 0.25, frame),
        "discount + Dempster + BetP": lambda: belief.decide(
            belief.combine(belief.discount(ms, [rel[c] for c in cams]), rule="dempster"),
            "pignistic",
            ties="reject",
        ),
        "whole frame (recognise_frame)": lambda: recognise_frame(
            images, space, 0.25, rel, system=system, near=near
        ),
        "whole frame, Hough on the whole images (window=False)": lambda: recognise_frame(
            images, space, 0.25, rel, system=system, near=near, window=False
        ),
        # the machine's speed in this run: the same measurement as bench_colour's exact row
        "reference: colour_map exact of one image": lambda: colour_map(images["nao"], system),
    }
    windows = [find_ball_near(images[c], near[c]).window for c in cams]
    if any(w is None for w in windows):
        raise AssertionError(f"the benchmark frame's Hough fell back to the whole image: {windows}")
    share = float(np.mean([(w[2] - w[0]) * (w[3] - w[1]) for w in windows])) / (640 * 480)
    decision = recognise_frame(images, space, 0.25, rel, system=system, near=near)
    pooled = recognise_frame(images, space, 0.25, rel, system=system, near=near, workers=3)
    if pooled["decision"] != decision["decision"] or pooled["y"] != decision["y"]:
        raise AssertionError("the thread pool changed the result")  # tested, checked again
    out = []
    truth = rows.loc["nao", "colour"]

    def row(name, t, clock, whole, speedup=np.nan):
        return {
            "space": space,
            "stage": name,
            "clock": clock,
            "ms_per_frame": round(t, 3),
            "share_of_target": round(t / TARGET_MS, 3),
            "meets_15ms": bool(t <= TARGET_MS) if whole else None,
            "speedup": round(speedup, 3) if np.isfinite(speedup) else np.nan,
            "window_share": round(share, 3) if name.startswith("find_ball_near") else np.nan,
            "decision": decision["decision"] if whole else "",
            "truth": truth if whole else "",
        }

    for name, fn in stages.items():
        out.append(row(name, _best_ms(fn, repeat), "cpu", name.startswith("whole")))
    wall = _best_wall_ms(
        {
            "sequential": lambda: recognise_frame(
                images, space, 0.25, rel, system=system, near=near
            ),
            "pool": lambda: recognise_frame(
                images, space, 0.25, rel, system=system, near=near, workers=3
            ),
        },
        repeat,
    )
    seq, pool = wall["sequential"], wall["pool"]
    out.append(row("whole frame, sequential", seq, "wall", True))
    out.append(row("whole frame, 3 threads (workers=3)", pool, "wall", True, seq / pool))
    return out
