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

Every rule and one ε per camera, on the precomputed outputs of
:mod:`nao_fusion.studies.fusion_settings` (the same rates, faster):

* :func:`fused_rates_against_eps` — every camera set and rule against a common ε, both
  splits, with bootstrap intervals;
* :func:`rates_against_camera_eps` — one camera set with its own ε per camera, over the
  product of the grid (a 2-D grid for two cameras);
* :func:`select_camera_eps` — on the calibration split, the best common ε and the best
  per-camera ε, by the same criterion;
* :func:`camera_eps_on_test` — both, and the fixed ε = 0.25, scored on the test split, with
  the paired gain of per-camera ε over a common one.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from nao_fusion.core import threshold
from nao_fusion.evaluation import statistics
from nao_fusion.studies._names import checked_names
from nao_fusion.studies.colour_fusion import compare_camera_sets, correct_table, set_label
from nao_fusion.studies.colour_observations import check_space, check_split
from nao_fusion.studies.fusion_settings import Setting, SettingData, fused_decision
from nao_fusion.studies.sweep import configuration_seed

__all__ = [
    "DEFAULT_GRID",
    "camera_eps_on_test",
    "fused_rates_against_eps",
    "rates_against_camera_eps",
    "rates_against_eps",
    "select_camera_eps",
    "select_eps",
    "trials_at_selected_eps",
]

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


# --------------------------------------------------------------------------------------------
# Every rule, and one ε per camera (on the precomputed outputs of studies.fusion_settings)
# --------------------------------------------------------------------------------------------


def fused_rates_against_eps(
    data: SettingData,
    camera_sets: Sequence[Sequence[str]],
    *,
    spaces: Sequence[str] = ("hsv", "lab"),
    rules: Sequence[str] = ("dempster", "yager", "florea"),
    grid: Sequence[float] = DEFAULT_GRID,
    rule_base: str = "shipped",
    splits: Sequence[str] = ("calibration", "test"),
    n_boot: int = 1000,
    seed: int = 0,
) -> pd.DataFrame:
    """Recognition rate of every camera set and rule against one ε common to the cameras.

    :func:`nao_fusion.studies.fusion_settings.fused_decision` (discounted, maximum BetP) at
    each ε of ``grid``, the discount reliabilities re-estimated on the calibration split at
    that ε (as :func:`rates_against_eps`, which gives the same rates).

    Returns
    -------
    DataFrame (tidy)
        ``space``, ``rule_base``, ``cameras``, ``rule``, ``split``, ``eps``, ``rate``,
        ``ci_low``, ``ci_high`` (percentile bootstrap, seeded per row), ``n``.
    """
    for name, values in (("spaces", spaces), ("rules", rules), ("splits", splits)):
        checked_names(values, name)
    if isinstance(camera_sets, str):
        raise ValueError(f"camera_sets: expected a sequence of camera sets, got {camera_sets!r}")
    for i, cams in enumerate(camera_sets):
        checked_names(cams, f"camera_sets[{i}]")
    rows = []
    for space in spaces:
        for cams in camera_sets:
            for rule in rules:
                for split in splits:
                    for eps in _check_grid(grid):
                        setting = Setting(tuple(cams), space, rule, eps, rule_base=rule_base)
                        r = fused_decision(data, setting, split=split)
                        ok = (r.decision == r.truth).astype(float)[:, None]
                        low, high = statistics.bootstrap_interval(
                            ok, n_boot=n_boot, seed=configuration_seed(seed, setting, split)
                        )
                        rows.append(
                            {
                                "space": space,
                                "rule_base": rule_base,
                                "cameras": set_label(cams),
                                "rule": rule,
                                "split": split,
                                "eps": eps,
                                "rate": float(ok.mean()),
                                "ci_low": float(low[0]),
                                "ci_high": float(high[0]),
                                "n": len(ok),
                            }
                        )
    return pd.DataFrame(rows)


def rates_against_camera_eps(
    data: SettingData,
    cameras: Sequence[str],
    *,
    space: str = "hsv",
    rules: Sequence[str] = ("dempster", "yager", "florea"),
    grid: Sequence[float] = DEFAULT_GRID,
    rule_base: str = "shipped",
    split: str = "calibration",
) -> pd.DataFrame:
    """Recognition rate of one camera set with **one ε per camera**, over the grid's product.

    Each camera's mass is built at its own ε and discounted by its reliability at that ε
    (:class:`nao_fusion.studies.fusion_settings.Setting` with a tuple ``eps``). For two
    cameras an 11 × 11 grid is cheap; for three, pass a coarser grid (e.g. steps of 0.1).

    Returns
    -------
    DataFrame
        ``space``, ``rule_base``, ``cameras``, ``rule``, ``split``, ``eps_<camera>`` for each
        camera, ``common`` (every ε equal), ``rate``, ``n_correct``, ``n``.
    """
    checked_names(cameras, "cameras")
    checked_names(rules, "rules")
    cams = tuple(cameras)
    values = _check_grid(grid)
    rows = []
    for rule in rules:
        for combo in itertools.product(values, repeat=len(cams)):
            r = fused_decision(
                data, Setting(cams, space, rule, combo, rule_base=rule_base), split=split
            )
            ok = r.decision == r.truth
            rows.append(
                {
                    "space": space,
                    "rule_base": rule_base,
                    "cameras": set_label(cams),
                    "rule": rule,
                    "split": split,
                    **{f"eps_{c}": e for c, e in zip(cams, combo, strict=True)},
                    "common": len(set(combo)) == 1,
                    "rate": float(ok.mean()),
                    "n_correct": int(ok.sum()),
                    "n": len(ok),
                }
            )
    return pd.DataFrame(rows)


def select_camera_eps(curves: pd.DataFrame) -> pd.DataFrame:
    """Per (space, rule base, camera set, rule): the best common ε and the best per-camera ε.

    Criterion (docs/design.md §4.21): the largest **calibration** rate; ties go to the
    smaller total ε, then to the smaller ε of the first camera, and so on (the masses that
    commit least to single colours).

    Parameters
    ----------
    curves : DataFrame
        :func:`rates_against_camera_eps` on the calibration split.

    Returns
    -------
    DataFrame
        ``space``, ``rule_base``, ``cameras``, ``rule``, ``choice`` (``"common"`` or
        ``"per camera"``), the ``eps_<camera>`` columns, ``rate`` (calibration), ``n``.
    """
    need = {"space", "rule_base", "cameras", "rule", "split", "common", "rate", "n"}
    if not isinstance(curves, pd.DataFrame) or need - set(curves.columns):
        raise ValueError(
            f"curves: expected a rates_against_camera_eps table (columns {sorted(need)})"
        )
    if set(curves["split"]) != {"calibration"}:
        raise ValueError(
            f"curves: expected the calibration split only, got {sorted(set(curves['split']))}"
        )
    keys = ["space", "rule_base", "cameras", "rule"]
    parts = []
    for _, group in curves.groupby(keys, sort=False):
        eps_cols = [c for c in group.columns if c.startswith("eps_") and group[c].notna().all()]
        for choice, rows in (("common", group[group["common"]]), ("per camera", group)):
            ranked = rows.assign(_r=-rows["rate"].round(12), _total=rows[eps_cols].sum(axis=1))
            best = ranked.sort_values(["_r", "_total", *eps_cols], kind="stable").head(1)
            parts.append(best.assign(choice=choice)[[*keys, "choice", *eps_cols, "rate", "n"]])
    return pd.concat(parts, ignore_index=True)


def camera_eps_on_test(
    data: SettingData,
    chosen: pd.DataFrame,
    *,
    fixed: float = 0.25,
    n_boot: int = 2000,
    seed: int = 0,
) -> pd.DataFrame:
    """The test-split rate of each camera set and rule at a fixed ε, the common ε chosen on
    calibration and the per-camera ε chosen on calibration; per-camera minus common, paired.

    Parameters
    ----------
    data : SettingData
    chosen : DataFrame
        :func:`select_camera_eps`.
    fixed : float
        The chapter-3 ε (docs/design.md §4.4).
    n_boot, seed
        Paired bootstrap of every interval (one seed per camera set and rule).

    Returns
    -------
    DataFrame
        One row per (space, rule base, camera set, rule): ``eps_fixed``, ``eps_common``,
        ``eps_per_camera`` (e.g. ``"nao 0.1 / ip 0.3"``), ``rate_fixed``, ``rate_common``,
        ``rate_per_camera`` with ``*_ci_low`` / ``*_ci_high``, ``gain`` (per camera − common)
        with ``gain_ci_low`` / ``gain_ci_high``, ``n``.
    """
    keys = ["space", "rule_base", "cameras", "rule"]
    rows = []
    for key, group in chosen.groupby(keys, sort=False):
        space, rule_base, label, rule = key
        cams = tuple(label.split("+"))
        picks = {row["choice"]: row for _, row in group.iterrows()}
        settings = {
            "fixed": Setting(cams, space, rule, fixed, rule_base=rule_base),
            "common": Setting(
                cams, space, rule, float(picks["common"][f"eps_{cams[0]}"]), rule_base=rule_base
            ),
            "per_camera": Setting(
                cams,
                space,
                rule,
                tuple(float(picks["per camera"][f"eps_{c}"]) for c in cams),
                rule_base=rule_base,
            ),
        }
        ok = {}
        for name, setting in settings.items():
            r = fused_decision(data, setting, split="test")
            ok[name] = (r.decision == r.truth).astype(float)
        matrix = np.column_stack([ok["fixed"], ok["common"], ok["per_camera"]])
        row_seed = configuration_seed(seed, *key)
        low, high = statistics.bootstrap_interval(matrix, n_boot=n_boot, seed=row_seed)
        gain = statistics.paired_difference(
            ok["per_camera"], ok["common"], n_boot=n_boot, seed=row_seed
        )
        per = settings["per_camera"].camera_eps()
        row = dict(zip(keys, key, strict=True))
        row |= {
            "eps_fixed": fixed,
            "eps_common": settings["common"].eps,
            "eps_per_camera": " / ".join(f"{c} {e:g}" for c, e in per.items()),
        }
        for j, name in enumerate(("fixed", "common", "per_camera")):
            row |= {
                f"rate_{name}": float(matrix[:, j].mean()),
                f"rate_{name}_ci_low": float(low[j]),
                f"rate_{name}_ci_high": float(high[j]),
            }
        row |= {
            "gain": gain.value,
            "gain_ci_low": gain.ci_low,
            "gain_ci_high": gain.ci_high,
            "n": len(matrix),
        }
        rows.append(row)
    return pd.DataFrame(rows)
