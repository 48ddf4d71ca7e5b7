"""The threshold ε chosen on the calibration split, then scored on the test split (chapter 3).

Every chapter-3 table uses one ε (0.25, our choice, docs/design.md §4.4) for every camera and
every camera set. A single camera and a fused set may each do best at a different ε, so
"fusion beats a single camera at ε = 0.25" could be an artefact of that one value. This
module asks the question fairly: each method (a camera alone, or a camera set fused by a
rule) gets **its own** ε, chosen on the calibration split only, and the methods are then
compared on the test split, each at its chosen ε.

* :func:`rates_against_eps` — recognition rate (max-BetP decision = truth) of every method
  against ε, on a split; the discount reliabilities r are re-estimated on the calibration
  split at each ε (:func:`~nao_fusion.studies.colour_observations.discount_reliability`), as
  they would be by anyone who changes ε.
* :func:`select_eps` — per method, the ε of largest calibration rate. Our criterion
  (thesis: not available): the recognition rate itself, the quantity the claims compare; ties
  go to the **smallest** ε, the mass that commits least to single colours.
* :func:`trials_at_selected_eps` — one test-split trials table in which every method's
  decision column was computed at that method's ε, so that
  :func:`~nao_fusion.studies.colour_fusion.paired_difference` compares them ball by ball.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from nao_fusion.core import threshold
from nao_fusion.studies.colour_fusion import compare_camera_sets, correct_table, set_label
from nao_fusion.studies.colour_observations import check_space, check_split

__all__ = ["DEFAULT_GRID", "rates_against_eps", "select_eps", "trials_at_selected_eps"]

#: ε values searched by default: 0 to 0.5 in steps of 0.05 (the whole range of the rule).
DEFAULT_GRID: tuple[float, ...] = tuple(np.round(np.linspace(0.0, 0.5, 11), 3))


def _methods(camera_sets: Sequence[Sequence[str]], rules: Sequence[str]) -> list[str]:
    cams = list(dict.fromkeys(c for s in camera_sets for c in s))
    return [*cams, *(f"{set_label(s)}/{r}" for s in camera_sets for r in rules)]


def _check_grid(grid: Sequence[float]) -> list[float]:
    values = [threshold.check_eps(e) for e in grid]
    if not values:
        raise ValueError("grid: expected at least one ε")
    if len(set(values)) != len(values):
        raise ValueError(f"grid: expected distinct ε values, got {list(grid)}")
    return sorted(values)


def rates_against_eps(
    obs: pd.DataFrame,
    space: str,
    camera_sets: Sequence[Sequence[str]],
    *,
    grid: Sequence[float] = DEFAULT_GRID,
    rules: Sequence[str] = ("dempster",),
    split: str = "calibration",
) -> pd.DataFrame:
    """Recognition rate of every camera and every fused set against ε, on one split.

    Parameters
    ----------
    obs : DataFrame
        Observations with ``y_<space>``
        (:func:`nao_fusion.studies.colour_observations.add_fuzzy_outputs`).
    space : {"hsv", "lab"}
    camera_sets : sequence of sequence of str
        E.g. ``[("nao", "ip"), ("nao", "ip", "webcam")]``.
    grid : sequence of float
        Thresholds ε in [0, 0.5].
    rules : sequence of str
        Combination rules (:func:`nao_fusion.core.belief.combine`).
    split : str
        The split scored (``"calibration"`` to choose ε, ``"test"`` to report).

    Returns
    -------
    DataFrame (tidy)
        ``space``, ``split``, ``eps``, ``method`` (a camera, or ``"<set>/<rule>"``),
        ``rate``, ``n_correct``, ``n``.
    """
    check_space(space)
    check_split(split)
    methods = _methods(camera_sets, rules)
    rows = []
    for eps in _check_grid(grid):
        trials = compare_camera_sets(obs, camera_sets, space, eps, rules=rules, split=split)
        ok = correct_table(trials, methods)
        for method in methods:
            rows.append(
                {
                    "space": space,
                    "split": split,
                    "eps": eps,
                    "method": method,
                    "rate": float(ok[method].mean()),
                    "n_correct": int(ok[method].sum()),
                    "n": len(ok),
                }
            )
    return pd.DataFrame(rows)


def select_eps(curves: pd.DataFrame) -> pd.DataFrame:
    """Per (space, method), the ε of the largest rate; ties go to the smallest ε.

    Parameters
    ----------
    curves : DataFrame
        :func:`rates_against_eps` on the **calibration** split (any other split is refused:
        choosing on the test split would score ε on the balls it was chosen on).

    Returns
    -------
    DataFrame
        ``space``, ``method``, ``eps`` (the chosen one), ``rate`` (its calibration rate),
        ``n``.
    """
    need = {"space", "split", "eps", "method", "rate", "n"}
    if not isinstance(curves, pd.DataFrame) or need - set(curves.columns):
        raise ValueError(f"curves: expected a rates_against_eps table (columns {sorted(need)})")
    if curves.empty:
        raise ValueError("curves: empty table")
    splits = set(curves["split"])
    if splits != {"calibration"}:
        raise ValueError(f"curves: expected the calibration split only, got {sorted(splits)}")
    # a stable sort on (-rate, eps) puts the largest rate first and, among equal rates, the
    # smallest ε; rates are rounded so that float noise cannot break a tie
    ranked = curves.assign(_r=-curves["rate"].round(12)).sort_values(
        ["space", "method", "_r", "eps"], kind="stable"
    )
    best = ranked.groupby(["space", "method"], sort=False).head(1)
    return best[["space", "method", "eps", "rate", "n"]].reset_index(drop=True)


def trials_at_selected_eps(
    obs: pd.DataFrame,
    space: str,
    camera_sets: Sequence[Sequence[str]],
    chosen: Mapping[str, float],
    *,
    rules: Sequence[str] = ("dempster",),
    split: str = "test",
) -> pd.DataFrame:
    """A trials table whose decision columns were each computed at that method's own ε.

    Parameters
    ----------
    obs, space, camera_sets, rules
        As in :func:`rates_against_eps`.
    chosen : mapping
        Method → ε, for every method of ``camera_sets`` × ``rules`` (e.g. from
        :func:`select_eps` for one space: ``dict(zip(t["method"], t["eps"]))``).
    split : str
        The split scored (default ``"test"``).

    Returns
    -------
    DataFrame
        One row per trial: ``trial``, ``truth`` (colour index), the condition columns, and one
        decision column per method (colour indices, −1 = no decision), plus ``eps_<method>``
        (the ε used).
    """
    methods = _methods(camera_sets, rules)
    missing = [m for m in methods if m not in chosen]
    if missing:
        raise ValueError(f"chosen: no ε for method(s) {missing}")
    by_eps: dict[float, list[str]] = {}
    for m in methods:
        by_eps.setdefault(threshold.check_eps(chosen[m]), []).append(m)
    out = None
    for eps, wanted in sorted(by_eps.items()):
        trials = compare_camera_sets(obs, camera_sets, space, eps, rules=rules, split=split)
        if out is None:
            keep = [c for c in trials.columns if c not in methods and not c.startswith("conflict")]
            out = trials[keep].copy()
        part = trials[["trial", *wanted]]
        out = out.merge(part, on="trial", how="inner", validate="one_to_one")
    for m in methods:
        out[f"eps_{m}"] = float(chosen[m])
    return out
