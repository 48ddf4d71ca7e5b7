"""A rule base calibrated on the balls' calibration split, and its held-out test.

Thesis §2.4.1: the Lab membership functions "were chosen after experiments with the coloured
balls". The shipped rule bases are tuned on human colour naming (xkcd);
:func:`calibrate_rule_base` re-fits their consequents on the camera images of the calibration
split, and :func:`calibration_held_out` checks that such a calibration carries over to a
lighting (or distance) it never saw.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from nao_fusion.core import colours, rulebases
from nao_fusion.core.fuzzy import SugenoSystem, parse_rule
from nao_fusion.core.scalars import is_whole_number
from nao_fusion.studies.colour_fusion import compare_camera_sets, recognition_table, set_label
from nao_fusion.studies.colour_observations import (
    SPACE_COLUMNS,
    add_fuzzy_outputs,
    check_observations,
    check_space,
    discount_reliability,
)

__all__ = [
    "calibrate_rule_base",
    "calibration_held_out",
    "cross_fitted_discount_reliability",
    "cross_fitted_outputs",
]


def calibrate_rule_base(
    obs: pd.DataFrame,
    space: str,
    *,
    base: SugenoSystem | None = None,
    min_support: float = 1.0,
) -> SugenoSystem:
    """A rule base whose consequents are re-fitted on the balls' **calibration** split.

    Thesis §2.4.1: the Lab membership functions "were chosen after experiments with the
    coloured balls" — the thesis tuned its detector on its own camera images. The shipped
    rule bases are tuned on human colour naming (xkcd), where a dimly lit cyan or yellow
    ball, seen as dark cyan or olive, is named blue or brown. Our extension: keep the
    shipped membership functions, re-choose each cell's colour by the class-balanced
    Wang–Mendel vote of :func:`nao_fusion.core.rulebases.fit_consequents` on the calibration
    observations of every camera (never the test split), and keep the shipped rule of each
    cell the calibration data do not reach (vote below ``min_support``).

    Parameters
    ----------
    obs : DataFrame
        Observations table (module docstring).
    space : {"hsv", "lab"}
    base : SugenoSystem, optional
        Rule base to start from (default the shipped one).
    min_support : float
        Minimum calibration vote for a cell to be re-fitted.

    Returns
    -------
    SugenoSystem
        Named ``"<space>-balls"``.
    """
    check_observations(obs)
    base = base or rulebases.load(check_space(space))
    calib = obs[obs["split"] == "calibration"]
    x = calib[list(SPACE_COLUMNS[space])].to_numpy(dtype=float)
    seen = np.isfinite(x).all(axis=1)
    if not seen.any():
        raise ValueError("obs: no detected ball in the calibration split")
    truth = np.array([colours.colour_index(t) for t in calib["truth"].to_numpy()[seen]])
    fitted = rulebases.fit_consequents(
        base.variables, x[seen], truth, min_support=min_support, weights="purity"
    )
    rules = {frozenset(r.premise): r for r in base.rules}
    for line in fitted:
        rule = parse_rule(line)
        rules[frozenset(rule.premise)] = rule
    system = base.with_rules(list(rules.values()))
    system.name = f"{space}-balls"
    return system


def cross_fitted_outputs(
    obs: pd.DataFrame,
    space: str,
    *,
    folds: int = 2,
    seed: int = 0,
    min_support: float = 1.0,
) -> pd.DataFrame:
    """The calibration observations, each scored by a rule base fitted on the other folds.

    The calibration trials are dealt into ``folds`` groups (a seeded permutation of the trial
    ids); each group gets the output ``y_<space>`` of a rule base fitted
    (:func:`calibrate_rule_base`) on the other groups only. The test split is never used.
    The input of :func:`cross_fitted_discount_reliability`, at any ε.

    Parameters
    ----------
    obs : DataFrame
        Observations table with ``split`` and the colour columns.
    space : {"hsv", "lab"}
    folds : int
        Number of groups, ≥ 2.
    seed : int
        Seed of the permutation of the calibration trials.
    min_support : float
        As in :func:`calibrate_rule_base`.

    Returns
    -------
    DataFrame
        The calibration rows of ``obs``, fold by fold, with ``y_<space>`` cross-fitted.
    """
    check_observations(obs)
    check_space(space)
    if not is_whole_number(folds) or folds < 2:
        raise ValueError(f"folds: expected an integer ≥ 2, got {folds!r}")
    calib = obs[obs["split"] == "calibration"]
    trial_ids = np.sort(calib["trial"].unique())
    if trial_ids.size < folds:
        raise ValueError(f"obs: {trial_ids.size} calibration trials, fewer than folds={folds}")
    order = np.random.default_rng(seed).permutation(trial_ids)
    group = pd.Series(np.arange(order.size) % folds, index=order)
    scored_parts = []
    for g in range(folds):
        held = calib["trial"].map(group).to_numpy() == g
        system = calibrate_rule_base(calib[~held], space, min_support=min_support)
        scored_parts.append(add_fuzzy_outputs(calib[held], [space], systems={space: system}))
    return pd.concat(scored_parts)


def cross_fitted_discount_reliability(
    obs: pd.DataFrame,
    space: str,
    eps: float,
    *,
    folds: int = 2,
    seed: int = 0,
    min_support: float = 1.0,
) -> pd.Series:
    """Camera reliabilities of the calibrated rule base, from balls its fit never saw.

    :func:`calibrate_rule_base` is fitted on the calibration split; the discount
    reliabilities measured on that same split would be optimistic (the rule base was chosen
    to name those very balls). Cross-fitting (:func:`cross_fitted_outputs`): each group of
    calibration trials is scored by a rule base fitted on the other groups only, and each
    camera's reliability is its reliable detection rate over all calibration trials so
    scored. The test split is never used. Thesis: not available (§3.3.1 gives no values); our
    choice (docs/design.md §4.14).

    Parameters
    ----------
    obs : DataFrame
        Observations table with ``split`` and the colour columns.
    space : {"hsv", "lab"}
    eps : float
        Threshold ε of the reliable detection rate.
    folds, seed, min_support
        As in :func:`cross_fitted_outputs`.

    Returns
    -------
    Series
        Camera → discount reliability r in [0, 1], named ``"r"``.
    """
    scored = cross_fitted_outputs(obs, space, folds=folds, seed=seed, min_support=min_support)
    return discount_reliability(scored, space, eps)


def calibration_held_out(
    obs: pd.DataFrame,
    space: str,
    eps: float,
    *,
    by: str = "lighting",
    two: Sequence[str] = ("nao", "ip"),
    three: Sequence[str] = ("nao", "ip", "webcam"),
    rule: str = "dempster",
) -> pd.DataFrame:
    """:func:`calibrate_rule_base` tested on a condition its calibration never saw.

    For each value of ``by`` (e.g. each lighting): re-fit the rule base and the camera
    reliabilities on the calibration balls of the *other* values only, then measure every
    single camera and the two- and three-camera fusions on the test balls of the held-out
    value. This answers whether a rule base calibrated on camera images generalises to a
    light (or distance) it was not calibrated under, which pooled calibration cannot show.

    Returns
    -------
    DataFrame
        One row per held-out value: ``space``, ``held_out`` (the value), ``n`` (test balls),
        and the overall recognition rate of each camera and of ``<set>/<rule>``.
    """
    check_observations(obs)
    if by not in obs.columns:
        raise ValueError(f"by: no column {by!r} in obs")
    methods = [
        *dict.fromkeys([*two, *three]),
        f"{set_label(two)}/{rule}",
        f"{set_label(three)}/{rule}",
    ]
    rows = []
    for value in sorted(obs[by].unique()):
        seen = obs[obs[by] != value]
        system = calibrate_rule_base(seen, space)
        scored = add_fuzzy_outputs(obs, [space], systems={space: system})
        reliability = discount_reliability(scored[scored[by] != value], space, eps)
        trials = compare_camera_sets(
            scored[scored[by] == value],
            [two, three],
            space,
            eps,
            rules=[rule],
            reliability=reliability,
        )
        acc = recognition_table(trials, methods, n_boot=0)
        rate = acc[acc["colour"] == "all"].set_index("method")["rate"]
        rows.append({"space": space, "held_out": value, "n": len(trials), **rate.to_dict()})
    return pd.DataFrame(rows)
