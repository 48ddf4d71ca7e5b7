"""Colour constancy, an option: the balls' colours white-balanced per camera and image.

The white balance: docs/design.md §4.38; the protocol: §4.39. Thesis: not available (the
thesis feeds the cameras' colours to the Sugeno system as they come, §2.4). Each camera's image gets its own
white balance (:mod:`nao_fusion.vision.white_balance`) before the ball's mean colour is
converted to HSV or Lab; the Hough detection is left as it is, so that a white balance
changes colours only and every trial keeps its ball (the comparison is paired ball by ball).

Methods (:data:`METHODS`):

* ``"none"`` — the colours as the camera delivers them (every committed table);
* ``"grey_world"`` — :func:`~nao_fusion.vision.white_balance.grey_world` over the whole
  image;
* ``"floor"`` — :func:`~nao_fusion.vision.white_balance.reference_white` on the floor: the
  bottom :data:`FLOOR_ROWS` of the rows, minus the balls found there, whose mean linear
  reflectance is the room's ``floor_tint`` (:class:`nao_fusion.sim.scenes.Room`) — a
  reference of known colour that every simulated scene already holds, so no dataset changes.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from nao_fusion.core import threshold
from nao_fusion.data import registry
from nao_fusion.evaluation.statistics import paired_difference
from nao_fusion.evaluation.tables import interval_text
from nao_fusion.studies import colour_fusion
from nao_fusion.studies.colour_observations import (
    add_fuzzy_outputs,
    check_space,
    observations_from_balls,
)
from nao_fusion.vision import balls as vision_balls
from nao_fusion.vision import white_balance as wb

__all__ = [
    "CHANCE_EXCLUSIONS",
    "EACH_LIGHT",
    "EFFECT_METRICS",
    "FLOOR_ROWS",
    "FUSED",
    "FUSED_CAMERAS",
    "METHODS",
    "check_method",
    "effect_text",
    "effects_text",
    "estimate_white_balance",
    "largest_effects",
    "leaning_lights",
    "lights_text",
    "verdict_counts",
    "white_balance_effect",
    "white_balance_verdicts",
    "white_balanced_observations",
]

#: White balances of the ball pipeline; ``"none"`` is the default everywhere.
METHODS = ("none", "grey_world", "floor")

#: Share of the image's rows, at the bottom, taken as floor by the ``"floor"`` method. Our
#: choice: every camera of the rig looks down at balls on the floor (docs/design.md §4.38).
FLOOR_ROWS = 0.15

#: Metrics of :func:`white_balance_effect` and the sign of a change that helps.
EFFECT_METRICS: dict[str, int] = {"reliable": +1, "no_decision": -1, "error": -1}


def check_method(method: str) -> str:
    """``method`` if it is one of :data:`METHODS`, else a ValueError naming it."""
    if not isinstance(method, str) or method not in METHODS:
        raise ValueError(f"white_balance: expected one of {METHODS}, got {method!r}")
    return method


def _floor_albedo() -> tuple[float, float, float]:
    from nao_fusion.sim.scenes import Room

    return Room().floor_tint


def estimate_white_balance(image, method: str, circles=None) -> wb.WhiteBalance | None:
    """The white balance ``method`` estimates on one camera image (None for ``"none"``).

    Parameters
    ----------
    image : ndarray (H, W, 3) uint8
    method : {"none", "grey_world", "floor"}
    circles : Detections or array (N, 3), optional
        The balls found in the image, left out of the floor reference.

    Returns
    -------
    WhiteBalance or None

    Raises
    ------
    ValueError
        Unknown method; an image the estimate cannot use (see
        :mod:`nao_fusion.vision.white_balance`).
    """
    if check_method(method) == "none":
        return None
    if method == "grey_world":
        return wb.grey_world(image)
    mask = wb.bottom_strip(np.shape(image), FLOOR_ROWS, circles)
    return wb.reference_white(image, mask, _floor_albedo())


def white_balanced_observations(
    name: str,
    methods: Sequence[str] = METHODS,
    spaces: Sequence[str] = ("hsv", "lab"),
    *,
    jobs: int | None = None,
    progress: bool = False,
) -> dict[str, pd.DataFrame]:
    """The observations of a balls dataset with every ball's colour measured after each method.

    Every image is loaded once, its balls found again
    (:func:`~nao_fusion.vision.balls.find_balls` with the dataset's Hough parameters: the
    same circles as when the dataset was built), each method's white balance estimated
    (:func:`estimate_white_balance`, the found circles left out of the floor), and each
    found ball's mean colour measured inside the dataset's detected circle with that white
    balance applied. With ``"none"`` this re-measures the dataset's own colours (equal to
    ``balls.csv`` at its printed precision, ``tests/test_white_balance.py``).

    Parameters
    ----------
    name : str
        A ``balls`` dataset.
    methods : sequence of {"none", "grey_world", "floor"}
    spaces : sequence of {"hsv", "lab"}
        Sugeno outputs to add.
    jobs : int or None
        Worker processes over the images (None: all cores; 1: in this process); each image
        is measured on its own, so the result does not depend on it.
    progress : bool
        Show a progress bar over the images.

    Returns
    -------
    dict
        Method → :func:`nao_fusion.studies.colour_observations.observations_from_balls`'s
        table with the colour columns re-measured, Sugeno outputs added, and a
        ``white_balance`` column (the method).
    """
    methods = [check_method(m) for m in methods]
    spaces = [check_space(s) for s in spaces]
    table = registry.load_table(name)
    columns = ["hsv_h", "hsv_s", "hsv_v", "lab_l", "lab_a", "lab_b"]
    values = {m: table[columns].to_numpy(dtype=float, copy=True) for m in methods}
    found = table["found"].astype(bool).to_numpy()
    hough = _hough(name)
    groups = list(table[found].groupby("image", sort=True))
    items = [
        (name, image, rows[["det_x", "det_y", "det_r"]].to_numpy(dtype=float), methods, hough)
        for image, rows in groups
    ]
    measured = registry.run_jobs(
        _measure_image, items, jobs=jobs, progress=progress, desc="white balances", unit="image"
    )
    for (_, rows), colours_of_image in zip(groups, measured, strict=True):
        where = table.index.get_indexer(rows.index)
        for method, block in zip(methods, colours_of_image, strict=True):
            values[method][where] = block
    out = {}
    for method in methods:
        obs = observations_from_balls(
            table.assign(**dict(zip(columns, values[method].T, strict=True)))
        )
        out[method] = add_fuzzy_outputs(obs, spaces).assign(white_balance=method)
    return out


def _measure_image(item: tuple) -> np.ndarray:
    """One image of :func:`white_balanced_observations`: ``(dataset, image, circles (n, 3) px,
    methods, hough)`` → the mean colours (methods, n, 6): HSV then Lab, per found ball."""
    name, image_name, circles, methods, hough = item
    image = registry.load_image(name, image_name)
    detections = vision_balls.find_balls(image, **hough)
    out = np.empty((len(methods), len(circles), 6))
    for m, method in enumerate(methods):
        balance = estimate_white_balance(image, method, detections)
        for i, circle in enumerate(circles):
            for space, part in (("hsv", slice(0, 3)), ("lab", slice(3, 6))):
                out[m, i, part] = vision_balls.mean_colour(
                    image, circle, space, white_balance=balance
                )
    return out


def _hough(name: str) -> dict:
    """The Hough parameters the dataset was built with (its manifest's ``parameters.hough``)."""
    manifest = registry.read_manifest(name)
    return dict(manifest["parameters"].get("hough", {}))


def _indicators(y: np.ndarray, truth, eps: float) -> dict[str, np.ndarray]:
    out = threshold.outcomes(y, truth, eps)
    return {
        "reliable": out["reliable"].to_numpy(),
        "no_decision": 1.0 - out["coverage"].to_numpy(),
        "error": out["error"].to_numpy(),
    }


def _decision_indicators(decision: np.ndarray, truth: np.ndarray) -> dict[str, np.ndarray]:
    """Indicators of colour decisions (indices, −1 = none) against true colour indices."""
    decided = decision >= 0
    return {
        "reliable": (decision == truth).astype(float),
        "no_decision": (~decided).astype(float),
        "error": (decided & (decision != truth)).astype(float),
    }


#: The camera set fused by :func:`white_balance_effect` (the chapter-3 rig) and its label.
FUSED_CAMERAS = ("nao", "ip", "webcam")
FUSED = "fused"


def _arms(
    plain: pd.DataFrame,
    other: pd.DataFrame,
    method: str,
    space: str,
    eps: float,
    split: str,
    fused: Sequence[str] | None,
    rule: str,
):
    """(camera, lighting per row, indicators without, indicators with), each camera and fusion.

    Single cameras: the ε decision of chapter 2 on ``y_<space>``, ball by ball. Fusion: the
    chapter-3 decision (:func:`nao_fusion.studies.colour_fusion.fuse`: masses, discounting by
    reliabilities estimated on each arm's own calibration split, ``rule``, maximum
    pignistic probability), trial by trial.
    """
    key = ["trial", "camera"]
    col = f"y_{space}"
    base = plain[plain["split"] == split].sort_values(key, kind="stable").reset_index(drop=True)
    arm = other[other["split"] == split].sort_values(key, kind="stable").reset_index(drop=True)
    if not base[[*key, "truth"]].equals(arm[[*key, "truth"]]):
        raise ValueError(f"balanced[{method!r}]: not the same trials as plain")
    if col not in base.columns or col not in arm.columns:
        raise ValueError(f"plain, balanced: missing column {col!r}")
    off = _indicators(base[col].to_numpy(float), base["truth"], eps)
    on = _indicators(arm[col].to_numpy(float), arm["truth"], eps)
    for camera in sorted(base["camera"].unique()):
        cam = (base["camera"] == camera).to_numpy()
        yield (
            camera,
            base.loc[cam, "lighting"].to_numpy(),
            {m: v[cam] for m, v in off.items()},
            {m: v[cam] for m, v in on.items()},
        )
    if fused:
        runs = []
        for table in (plain, other):
            trials = colour_fusion.fuse(table, fused, space, eps, rules=[rule], split=split)
            runs.append(trials.sort_values("trial", kind="stable").reset_index(drop=True))
        a, b = runs
        if not a[["trial", "truth"]].equals(b[["trial", "truth"]]):
            raise ValueError(f"balanced[{method!r}]: not the same fused trials as plain")
        truth = a["truth"].to_numpy()
        yield (
            FUSED,
            a["lighting"].to_numpy(),
            _decision_indicators(a[rule].to_numpy(), truth),
            _decision_indicators(b[rule].to_numpy(), truth),
        )


def white_balance_effect(
    plain: pd.DataFrame,
    balanced: dict[str, pd.DataFrame],
    eps: float,
    *,
    spaces: Sequence[str] = ("hsv", "lab"),
    split: str = "test",
    fused: Sequence[str] | None = FUSED_CAMERAS,
    rule: str = "dempster",
    n_boot: int = 2000,
    seed: int = 0,
) -> pd.DataFrame:
    """Rates with and without each white balance, per camera × lighting, paired differences.

    Parameters
    ----------
    plain : DataFrame
        Observations without white balance (``white_balanced_observations(name)["none"]``).
    balanced : dict
        Method → observations of the same trials with that white balance.
    eps : float
        The ε of the decision.
    spaces, split
        Colour spaces; the split scored (the test split: nothing here is tuned).
    fused : sequence of str or None
        Cameras fused into the extra camera ``"fused"`` (default :data:`FUSED_CAMERAS`; None:
        single cameras only). The discount reliabilities of each arm are estimated on that
        arm's own calibration split — the white balance is part of the pipeline whose
        reliability is measured (docs/design.md §4.39).
    rule : str
        Combination rule of the fusion (:func:`nao_fusion.studies.colour_fusion.fuse`).
    n_boot, seed
        Paired bootstrap (:func:`nao_fusion.evaluation.statistics.paired_difference`): the
        same resample of balls for both arms.

    Returns
    -------
    DataFrame
        One row per method × space × camera (single cameras: the chapter-2 ε decision of each
        ball; ``"fused"``: the chapter-3 fused decision of each trial) × lighting (and
        lighting ``"all"``) × metric (:data:`EFFECT_METRICS`: ``reliable``; ``no_decision``
        = hesitation, tie or no colour; ``error``): ``n``, ``without``, ``with``,
        ``difference`` (with − without), ``ci_low``, ``ci_high`` and ``effect`` —
        ``"helps"`` / ``"hurts"`` when the interval excludes 0 (in the metric's good / bad
        direction), else ``"inconclusive"``.

    Raises
    ------
    ValueError
        Tables whose trials, cameras or truths differ, a missing ``y_<space>`` column.
    """
    spaces = [check_space(s) for s in spaces]
    rows = []
    for method, other in balanced.items():
        check_method(method)
        for space in spaces:
            for camera, lighting, off, on in _arms(
                plain, other, method, space, eps, split, fused, rule
            ):
                for light in ["all", *sorted(set(lighting))]:
                    sel = np.ones(len(lighting), bool) if light == "all" else lighting == light
                    for metric, sign in EFFECT_METRICS.items():
                        d = paired_difference(
                            on[metric][sel], off[metric][sel], n_boot=n_boot, seed=seed
                        )
                        effect = "inconclusive"
                        if d.ci_low > 0 or d.ci_high < 0:
                            effect = "helps" if sign * d.value > 0 else "hurts"
                        rows.append(
                            {
                                "method": method,
                                "space": space,
                                "camera": camera,
                                "lighting": light,
                                "metric": metric,
                                "n": d.n,
                                "without": d.rate_b,
                                "with": d.rate_a,
                                "difference": d.value,
                                "ci_low": d.ci_low,
                                "ci_high": d.ci_high,
                                "effect": effect,
                            }
                        )
    return pd.DataFrame(rows)


#: Share of 95 % intervals expected to exclude 0 by chance alone in cells where a white
#: balance changes nothing.
CHANCE_EXCLUSIONS = 0.05

#: The lighting label of :func:`white_balance_verdicts`' rows that count every single light.
EACH_LIGHT = "each light"


def white_balance_verdicts(effect: pd.DataFrame) -> pd.DataFrame:
    """How many cells a white balance helps, hurts or leaves inconclusive, per light.

    Parameters
    ----------
    effect : DataFrame
        :func:`white_balance_effect`.

    Returns
    -------
    DataFrame
        One row per method × metric × lighting — each light, ``"all"`` (the lights pooled)
        and :data:`EACH_LIGHT` (the sum over the single lights) — with the number of
        camera × space cells (the fused cameras count as a camera) where the paired interval
        lies on the good side of 0 (``helps``), on the bad side (``hurts``) or holds 0
        (``inconclusive``), ``cells``, and ``chance`` = :data:`CHANCE_EXCLUSIONS` × cells:
        about how many intervals would exclude 0 (either way) if the white balance changed
        nothing (cells are not independent: a guide, not a test).

    Raises
    ------
    ValueError
        ``effect`` lacks a column of :func:`white_balance_effect`'s.
    """
    need = {"method", "metric", "lighting", "effect"}
    if not isinstance(effect, pd.DataFrame) or not need <= set(effect.columns):
        raise ValueError(f"effect: expected white_balance_effect's table with columns {need}")
    single = effect[effect["lighting"] != "all"].assign(lighting=EACH_LIGHT)
    rows = pd.concat([effect, single], ignore_index=True)
    lights = [*sorted(set(effect["lighting"]) - {"all"}), "all", EACH_LIGHT]
    counts = (
        rows.groupby(["method", "metric", "lighting"], sort=False)["effect"]
        .value_counts()
        .unstack(fill_value=0)
        .reindex(columns=["helps", "hurts", "inconclusive"], fill_value=0)
        .reset_index()
    )
    counts["cells"] = counts[["helps", "hurts", "inconclusive"]].sum(axis=1)
    counts["chance"] = CHANCE_EXCLUSIONS * counts["cells"]
    order = {
        "method": {m: i for i, m in enumerate(dict.fromkeys(effect["method"]))},
        "metric": {m: i for i, m in enumerate(EFFECT_METRICS)},
        "lighting": {m: i for i, m in enumerate(lights)},
    }
    counts = counts.sort_values(
        ["method", "metric", "lighting"], key=lambda col: col.map(order[col.name]), kind="stable"
    )
    counts.columns.name = None
    return counts.reset_index(drop=True)


_SIDES = ("helps", "hurts")


def _check_side(side: str) -> str:
    if side not in _SIDES:
        raise ValueError(f"side: expected one of {_SIDES}, got {side!r}")
    return side


def verdict_counts(verdicts: pd.DataFrame, method: str, metric: str, lighting: str) -> pd.Series:
    """The row of :func:`white_balance_verdicts` for one method, metric and lighting.

    Raises
    ------
    KeyError
        No such row (the message names the three keys).
    """
    pick = (
        (verdicts["method"] == method)
        & (verdicts["metric"] == metric)
        & (verdicts["lighting"] == lighting)
    )
    if not pick.any():
        raise KeyError(
            f"no verdict for method {method!r}, metric {metric!r}, lighting {lighting!r}"
        )
    return verdicts[pick].iloc[0]


def leaning_lights(verdicts: pd.DataFrame, method: str, metric: str, side: str) -> pd.DataFrame:
    """The single lights where the cells on ``side`` outnumber those on the other side.

    Parameters
    ----------
    verdicts : DataFrame
        :func:`white_balance_verdicts`.
    method, metric : str
    side : {"helps", "hurts"}

    Returns
    -------
    DataFrame
        ``lighting``, ``count`` (cells on ``side``), ``cells``; in the lights' order.
    """
    other = _SIDES[1 - _SIDES.index(_check_side(side))]
    single = verdicts[
        (verdicts["method"] == method)
        & (verdicts["metric"] == metric)
        & ~verdicts["lighting"].isin(["all", EACH_LIGHT])
    ]
    lean = single[single[side] > single[other]]
    out = lean[["lighting", side, "cells"]].rename(columns={side: "count"})
    return out.reset_index(drop=True)


def largest_effects(
    effect: pd.DataFrame,
    method: str,
    metric: str,
    side: str,
    *,
    pooled: bool = False,
    top: int | None = None,
) -> pd.DataFrame:
    """The cells where a white balance helps (or hurts), the largest change first.

    Parameters
    ----------
    effect : DataFrame
        :func:`white_balance_effect`.
    method, metric : str
    side : {"helps", "hurts"}
        The verdict of the cells kept.
    pooled : bool
        The rates with every light pooled (``lighting == "all"``) instead of the single lights.
    top : int, optional
        At most this many rows.

    Returns
    -------
    DataFrame
        The rows of ``effect``, sorted by |difference| (largest first, ties in table order).
    """
    _check_side(side)
    sub = effect[
        (effect["method"] == method) & (effect["metric"] == metric) & (effect["effect"] == side)
    ]
    sub = sub[(sub["lighting"] == "all") == pooled]
    sub = sub.sort_values("difference", key=abs, ascending=False, kind="stable")
    return (sub if top is None else sub.head(top)).reset_index(drop=True)


def effect_text(row) -> str:
    """One cell of :func:`white_balance_effect` as notebook 03's prose prints it:
    ``"nao · HSV, tungsten 0.41 → 0.52 (+0.11 [+0.03, +0.20])"`` (no light for pooled rows)."""
    where = f"{row['camera']} · {row['space'].upper() if row['space'] == 'hsv' else 'Lab'}"
    light = "" if row["lighting"] == "all" else f", {row['lighting']}"
    return (
        f"{where}{light} {row['without']:.2f} → {row['with']:.2f} "
        f"({interval_text(row['difference'], row['ci_low'], row['ci_high'], signed=True)})"
    )


def effects_text(
    effect: pd.DataFrame,
    method: str,
    metric: str,
    side: str,
    *,
    pooled: bool = False,
    top: int | None = None,
) -> str:
    """The cells of :func:`largest_effects` in prose (:func:`effect_text`, joined by "; "),
    at most ``top`` of them and then "and N more"; ``"none"`` when there is none."""
    cells = largest_effects(effect, method, metric, side, pooled=pooled)
    listed = [effect_text(r) for _, r in cells.head(top).iterrows()]
    if not listed:
        return "none"
    more = len(cells) - len(listed)
    return "; ".join(listed) + (f"; and {more} more" if more > 0 else "")


def lights_text(verdicts: pd.DataFrame, method: str, metric: str, side: str) -> str:
    """The lights of :func:`leaning_lights` in prose, ``"tungsten (3 of 4), led (2 of 4)"``;
    ``"none of the lights"`` when there is none."""
    lean = leaning_lights(verdicts, method, metric, side)
    named = [f"{light} ({n} of {cells})" for light, n, cells in lean.itertuples(index=False)]
    return ", ".join(named) or "none of the lights"
