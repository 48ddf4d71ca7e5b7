"""Chapters 2–3 observations: one row per (ball, camera), the Sugeno output, camera rates.

Thesis §2.6 (Tables 2.5, 2.6: gross and reliable detection rates of one camera with different
ε, HSV and Lab) and §3.3.1 (the reliability of a source). The thesis's numbers and protocol are
not available (docs/thesis.md); what is computed here, and how, is our design
(docs/design.md), run on scenes rendered by the simulator (``nao_fusion.sim``).

An **observations** table has one row per (trial, camera), where a trial is one ball in one
scene seen at the same moment by every camera of the rig. Columns (see
:data:`OBSERVATION_COLUMNS`): ``trial``, ``camera``, ``split`` (``"calibration"`` /
``"test"``), ``truth`` (colour term), the mean colour of the detected ball ``h, s, v``
(degrees, [0, 1], [0, 1]) and ``L, a, b`` (CIE), NaN where the camera did not find the ball,
and any condition columns (lighting, distance …) passed through. :func:`add_fuzzy_outputs`
adds the Sugeno output ``y_<space>`` of each row.

Protocol: each camera's reliability is its reliable detection rate on the **calibration**
split (:func:`discount_reliability`); every reported rate is on the **test** split only.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from nao_fusion.core import colours, rulebases, threshold
from nao_fusion.data import registry
from nao_fusion.evaluation import rates
from nao_fusion.evaluation.tables import interval_text

__all__ = [
    "OBSERVATION_COLUMNS",
    "SPACE_COLUMNS",
    "SPLITS",
    "add_fuzzy_outputs",
    "check_observations",
    "check_space",
    "check_split",
    "discount_reliability",
    "load_observations",
    "observations_from_balls",
    "single_camera_rates",
    "wide_rates",
]

#: The colour-space columns of an observations table.
SPACE_COLUMNS: dict[str, tuple[str, str, str]] = {"hsv": ("h", "s", "v"), "lab": ("L", "a", "b")}

#: Columns every observations table must have.
OBSERVATION_COLUMNS: tuple[str, ...] = (
    "trial",
    "camera",
    "split",
    "truth",
    *SPACE_COLUMNS["hsv"],
    *SPACE_COLUMNS["lab"],
)

SPLITS = ("calibration", "test")


#: Columns of a ``balls`` dataset table (``nao_fusion.data.balls``) → observation columns.
_BALLS_COLOUR_COLUMNS = {
    "h": "hsv_h",
    "s": "hsv_s",
    "v": "hsv_v",
    "L": "lab_l",
    "a": "lab_a",
    "b": "lab_b",
}

_BALLS_CONDITIONS = ("lighting", "temperature_k", "strength", "distance_m", "true_distance_m")


def observations_from_balls(table: pd.DataFrame) -> pd.DataFrame:
    """Observations table from a ``balls`` dataset table (one row per camera × scene × ball).

    A trial is one ball of one scene (``"<scene_id>:<ball>"``); the mean colour is kept only
    where the camera's Hough detection found the ball (``found``), NaN otherwise, so that a
    missed ball is a camera that saw nothing, not a colour.
    """
    needed = ["scene_id", "ball", "camera", "split", "colour", "found"]
    needed += list(_BALLS_COLOUR_COLUMNS.values())
    missing = [c for c in needed if c not in table.columns]
    if missing:
        raise ValueError(f"table: not a balls dataset table, missing column(s) {missing}")
    found = table["found"].astype(bool).to_numpy()
    obs = pd.DataFrame(
        {
            "trial": table["scene_id"].astype(str) + ":" + table["ball"].astype(str),
            "camera": table["camera"].astype(str),
            "split": table["split"].astype(str),
            "truth": table["colour"].astype(str),
        }
    )
    for ours, theirs in _BALLS_COLOUR_COLUMNS.items():
        obs[ours] = np.where(found, table[theirs].to_numpy(dtype=float), np.nan)
    for c in _BALLS_CONDITIONS:
        if c in table.columns:
            obs[c] = table[c].to_numpy()
    return obs


def load_observations(name: str = "balls", spaces: Sequence[str] = ("hsv", "lab")) -> pd.DataFrame:
    """Observations of a built (or, if missing, freshly built) balls dataset, with y columns.

    Parameters
    ----------
    name : str
        Dataset name of :mod:`nao_fusion.data.registry` (``"balls"``, ``"balls_quick"``).
    spaces : sequence of {"hsv", "lab"}
        Sugeno outputs to add (:func:`add_fuzzy_outputs`).
    """
    return add_fuzzy_outputs(observations_from_balls(registry.load_table(name)), spaces)


def check_observations(obs: pd.DataFrame, need_y: str | None = None) -> None:
    """Raise a clear error unless ``obs`` is an observations table (module docstring).

    Parameters
    ----------
    obs : DataFrame
        The table to check.
    need_y : str, optional
        A Sugeno output column (``"y_hsv"``) that must be present too.
    """
    if not isinstance(obs, pd.DataFrame):
        raise TypeError(f"obs: expected a pandas DataFrame, got {type(obs).__name__}")
    required = list(OBSERVATION_COLUMNS) + ([need_y] if need_y else [])
    missing = [c for c in required if c not in obs.columns]
    if missing:
        hint = " (call add_fuzzy_outputs first)" if need_y in missing else ""
        raise ValueError(f"obs: missing column(s) {missing}{hint}")
    bad_split = set(obs["split"].unique()) - set(SPLITS)
    if bad_split:
        raise ValueError(f"obs: split must be one of {SPLITS}, got {sorted(bad_split)}")
    bad_truth = set(obs["truth"].unique()) - set(colours.COLOURS)
    if bad_truth:
        raise ValueError(f"obs: truth must be colour terms {colours.COLOURS}, got {bad_truth}")
    if obs.duplicated(["trial", "camera"]).any():
        raise ValueError("obs: a (trial, camera) pair appears twice")


def check_space(space: str) -> str:
    """``space`` if it is ``"hsv"`` or ``"lab"``, else a ValueError naming it."""
    if space not in SPACE_COLUMNS:
        raise ValueError(f"space: expected one of {tuple(SPACE_COLUMNS)}, got {space!r}")
    return space


def check_split(split: str) -> str:
    """``split`` if it is ``"calibration"`` or ``"test"``, else a ValueError naming it."""
    if split not in SPLITS:
        raise ValueError(f"split: expected one of {SPLITS}, got {split!r}")
    return split


def add_fuzzy_outputs(
    obs: pd.DataFrame, spaces: Sequence[str] = ("hsv", "lab"), systems: dict | None = None
) -> pd.DataFrame:
    """Add the Sugeno output ``y_<space>`` of every observation (NaN: not seen / no rule).

    Parameters
    ----------
    obs : DataFrame
        Observations table (module docstring).
    spaces : sequence of {"hsv", "lab"}
    systems : dict, optional
        ``space -> SugenoSystem``; default the shipped rule bases (``rulebases.load``).

    Returns
    -------
    DataFrame
        A copy of ``obs`` with one ``y_<space>`` column per space.
    """
    check_observations(obs)
    out = obs.copy()
    for space in spaces:
        fis = (systems or {}).get(space) or rulebases.load(check_space(space))
        x = out[list(SPACE_COLUMNS[space])].to_numpy(dtype=float)
        seen = np.isfinite(x).all(axis=1)
        y = np.full(len(out), np.nan)
        if seen.any():
            y[seen] = fis.evaluate(x[seen])
        out[f"y_{space}"] = y
    return out


def single_camera_rates(
    obs: pd.DataFrame,
    space: str,
    eps: float | Sequence[float],
    *,
    split: str = "test",
    n_boot: int = 1000,
    seed: int = 0,
) -> pd.DataFrame:
    """Gross / reliable detection rates of each camera alone versus ε (Tables 2.5, 2.6).

    Returns :func:`nao_fusion.evaluation.rates.detection_rates` with ``group`` renamed ``camera``
    and a ``space`` column.
    """
    ycol = f"y_{check_space(space)}"
    check_observations(obs, ycol)
    sub = obs[obs["split"] == check_split(split)]
    table = rates.detection_rates(
        sub[ycol].to_numpy(),
        sub["truth"].to_numpy(),
        eps,
        by=sub["camera"].to_numpy(),
        n_boot=n_boot,
        seed=seed,
    )
    return table.rename(columns={"group": "camera"}).assign(space=space)


def discount_reliability(
    obs: pd.DataFrame, space: str, eps: float, *, split: str = "calibration"
) -> pd.Series:
    """The discount reliability r of each camera: its reliable detection rate on a split.

    Three things are called "reliability" here (docs/glossary.md): this is the factor r of
    Shafer discounting, whose value we set to the camera's *reliable detection rate* on the
    calibration split; it is not the thesis's "reliability" of a decision system.

    Thesis §3.3.1 "Discounting Factor and the Reliability of Sources": the values and how
    they were obtained are not available. Our choice (docs/design.md): the share of
    calibration trials in which the camera's ε decision is the single true colour, because
    it measures exactly what the discounted mass claims — a certain, correct colour.

    Returns
    -------
    Series
        ``r``, indexed by camera, values in [0, 1].
    """
    ycol = f"y_{check_space(space)}"
    check_observations(obs, ycol)
    sub = obs[obs["split"] == check_split(split)]
    if sub.empty:
        raise ValueError(f"obs: no rows in the {split!r} split")
    out = threshold.outcomes(sub[ycol].to_numpy(), sub["truth"].to_numpy(), eps)
    return out["reliable"].groupby(sub["camera"].to_numpy()).mean().rename("r")


def wide_rates(tidy: pd.DataFrame) -> pd.DataFrame:
    """Tidy rates with intervals (:func:`single_camera_rates`' ``colour``, ``metric``, ``eps``,
    ``value``, ``ci_low``, ``ci_high``) as the thesis lays out Tables 2.5–2.6: one row per
    colour ("all" first), one column per (metric, ε), each cell ``"0.65 [0.61, 0.69]"``."""
    cell = tidy.assign(
        text=[
            interval_text(v, lo, hi)
            for v, lo, hi in zip(tidy["value"], tidy["ci_low"], tidy["ci_high"], strict=True)
        ]
    )
    table = cell.pivot(index="colour", columns=["metric", "eps"], values="text")
    return table.reindex(["all", *colours.COLOURS]).sort_index(axis=1, level=[0, 1])
