"""The ε slider of chapter 2 (notebook 03): one camera's ε decision on example balls and on a split.

Thesis §2.5.1 (Figs 2.16–2.19): ε turns a Sugeno output y into a certain decision or a
hesitation. The view shows one ball of each colour — the one whose y lies farthest from its own
colour constant, so that moving ε changes something — and the rates of the whole split (every
ball of the camera, the ones without a colour included, as in the Table 2.4 analogue).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from nao_fusion.core import colours
from nao_fusion.evaluation.rates import detection_rates
from nao_fusion.studies.colour_observations import check_observations, check_space

__all__ = ["camera_rows", "hardest_examples", "threshold_rates"]


def camera_rows(obs: pd.DataFrame, camera: str, space: str) -> pd.DataFrame:
    """The rows of one camera (every ball, with or without a y), checked."""
    check_observations(obs, f"y_{check_space(space)}")
    rows = obs[obs["camera"] == camera]
    if rows.empty:
        have = sorted(obs["camera"].unique())
        raise ValueError(f"camera: no observations of {camera!r} (have {have})")
    return rows


def hardest_examples(obs: pd.DataFrame, camera: str, space: str) -> pd.DataFrame:
    """One ball of each colour: the one whose y is farthest from its own colour constant.

    Parameters
    ----------
    obs : DataFrame
        Observations of one split (e.g. the test split), with ``y_<space>``.
    camera : str
    space : {"hsv", "lab"}

    Returns
    -------
    DataFrame
        The chosen rows in colour-scale order (colours without a ball with a y left out), with
        a ``row`` label ``"<colour> ball · <lighting> · <distance> m"`` when the condition
        columns are there; ties broken by trial id.
    """
    ycol = f"y_{space}"
    with_y = camera_rows(obs, camera, space).dropna(subset=[ycol])
    dist = colours.circular_scale_distance(
        with_y[ycol].to_numpy(), with_y["truth"].map(colours.SCALE).to_numpy()
    )
    examples = (
        with_y.assign(dist=np.round(dist, 9))
        .sort_values(["dist", "trial"], ascending=[False, True])
        .drop_duplicates("truth")
        .set_index("truth")
        .reindex(list(colours.COLOURS))
        .dropna(subset=[ycol])
        .reset_index()
    )
    if {"lighting", "distance_m"} <= set(examples.columns):
        examples["row"] = [
            f"{t} ball · {light} · {d:g} m"
            for t, light, d in zip(
                examples["truth"], examples["lighting"], examples["distance_m"], strict=True
            )
        ]
    else:
        examples["row"] = [
            f"{t} ball · {trial}"
            for t, trial in zip(examples["truth"], examples["trial"], strict=True)
        ]
    return examples


def threshold_rates(obs: pd.DataFrame, camera: str, space: str, eps: float) -> dict[str, float]:
    """Overall rates of one camera's ε decision on every ball of ``obs`` (no colour counts).

    Returns
    -------
    dict
        Metric of :data:`nao_fusion.core.threshold.METRICS` → its value (``gross``,
        ``reliable``, ``coverage``, ``error`` …), as the Table 2.4 analogue computes them.
    """
    rows = camera_rows(obs, camera, space)
    r = detection_rates(rows[f"y_{space}"], rows["truth"], eps, n_boot=0)
    return r[r["colour"] == "all"].set_index("metric")["value"].to_dict()
