"""A sweep of chapter-3 fusion settings: ε × colour space × rule × camera set × rule base × condition.

Each **configuration** is one :class:`~nao_fusion.studies.fusion_settings.Setting` (discounted,
maximum-BetP decision) scored on one split and one condition — all trials, or the trials of one
lighting or one distance. The grid is a :class:`SweepGrid`; :func:`sweep_tasks` cuts it into
independent tasks (one per rule base × space × ε × camera set, each computing its rules,
splits and conditions), :func:`run_task` computes one task from precomputed
:class:`~nao_fusion.studies.fusion_settings.SettingData`, and :func:`tidy` and
:func:`summarise` assemble the results. The tasks can run anywhere (``nao-fusion sweep`` runs
them on Dask, :mod:`nao_fusion.data.engine`): every bootstrap interval is seeded from its own
configuration (:func:`configuration_seed`), so the table is the same whatever the number of
workers or the order they finish in.

ε is chosen on the calibration split by the criterion of :mod:`nao_fusion.studies.eps_selection`
(largest recognition rate, ties to the smaller ε; docs/design.md §4.21) and scored on the
test split (:func:`summarise`).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np
import pandas as pd

from nao_fusion.core import threshold
from nao_fusion.core.scalars import is_whole_number
from nao_fusion.evaluation import statistics
from nao_fusion.studies.colour_fusion import set_label
from nao_fusion.studies.colour_observations import SPLITS, check_space
from nao_fusion.studies.fusion_settings import (
    METRICS,
    RULE_BASES,
    RULES,
    Setting,
    SettingData,
    fused_decision,
    setting_indicators,
)

__all__ = [
    "COLUMNS",
    "CONDITIONS",
    "SweepGrid",
    "SweepTask",
    "configuration_seed",
    "full_grid",
    "quick_grid",
    "run_task",
    "summarise",
    "sweep_tasks",
    "tidy",
]

#: Condition columns of the balls' trials a configuration can be restricted to ("all" = none).
CONDITIONS: tuple[str, ...] = ("all", "lighting", "distance_m")

#: Columns of the tidy sweep table, in order: the configuration, then the measure.
COLUMNS: tuple[str, ...] = (
    "rule_base",
    "space",
    "cameras",
    "rule",
    "eps",
    "condition",
    "condition_value",
    "split",
    "metric",
    "value",
    "ci_low",
    "ci_high",
    "n",
)


@dataclass(frozen=True)
class SweepGrid:
    """The axes of a sweep.

    Parameters
    ----------
    eps : tuple of float
        Thresholds ε (the same for every camera), in [0, 0.5].
    spaces : tuple of str
    rules : tuple of str
        Combination rules (:data:`nao_fusion.studies.fusion_settings.RULES`).
    camera_sets : tuple of tuple of str
        Fused sets (two cameras or more).
    rule_bases : tuple of str
    conditions : tuple of str
        :data:`CONDITIONS`: ``"all"`` and/or a condition column, each of whose values is a
        configuration.
    n_boot : int
        Bootstrap resamples of every interval.
    """

    eps: tuple[float, ...]
    spaces: tuple[str, ...] = ("hsv", "lab")
    rules: tuple[str, ...] = ("dempster", "yager", "florea")
    camera_sets: tuple[tuple[str, ...], ...] = (("nao", "ip"), ("nao", "ip", "webcam"))
    rule_bases: tuple[str, ...] = RULE_BASES
    conditions: tuple[str, ...] = CONDITIONS
    n_boot: int = 1000

    def __post_init__(self):
        for name in ("eps", "spaces", "rules", "camera_sets", "rule_bases", "conditions"):
            value = getattr(self, name)
            if isinstance(value, str) or not value:
                raise ValueError(f"{name}: expected a non-empty sequence, got {value!r}")
            object.__setattr__(self, name, tuple(value))
        object.__setattr__(self, "eps", tuple(threshold.check_eps(float(e)) for e in self.eps))
        bad = [r for r in self.rules if r not in RULES]
        if bad:
            raise ValueError(f"rules: {bad} are not rules of {RULES}")
        bad = [r for r in self.rule_bases if r not in RULE_BASES]
        if bad:
            raise ValueError(f"rule_bases: {bad} are not among {RULE_BASES}")
        bad = [c for c in self.conditions if c not in CONDITIONS]
        if bad:
            raise ValueError(f"conditions: {bad} are not among {CONDITIONS}")
        for space in self.spaces:
            check_space(space)
        sets = tuple(tuple(s) for s in self.camera_sets)
        if any(len(s) < 2 for s in sets):
            raise ValueError(f"camera_sets: expected sets of two cameras or more, got {sets}")
        twice = [s for s in sets if len(set(s)) != len(s)]
        if twice:  # a camera fused with itself counts its evidence twice
            raise ValueError(f"camera_sets: expected distinct cameras in a set, got {twice}")
        object.__setattr__(self, "camera_sets", sets)
        if not is_whole_number(self.n_boot) or self.n_boot < 0:
            raise ValueError(f"n_boot: expected an integer ≥ 0, got {self.n_boot!r}")


def full_grid() -> SweepGrid:
    """The full sweep: ε 0…0.5 by 0.05, both spaces, five rules, the four fused sets of the
    rig, both rule bases, all trials and each lighting and distance; 1000 resamples."""
    return SweepGrid(
        eps=tuple(np.round(np.linspace(0.0, 0.5, 11), 3)),
        rules=("dempster", "yager", "florea", "dubois_prade", "pcr6"),
        camera_sets=(("nao", "ip"), ("nao", "webcam"), ("ip", "webcam"), ("nao", "ip", "webcam")),
    )


def quick_grid() -> SweepGrid:
    """The quick sweep: ε 0…0.5 by 0.1, both spaces, the thesis's three rules, two sets, both
    rule bases, all trials and each lighting; 200 resamples."""
    return SweepGrid(
        eps=tuple(np.round(np.linspace(0.0, 0.5, 6), 3)),
        conditions=("all", "lighting"),
        n_boot=200,
    )


@dataclass(frozen=True)
class SweepTask:
    """One unit of work: every rule, split and condition of one (rule base, space, ε, set)."""

    rule_base: str
    space: str
    eps: float
    cameras: tuple[str, ...]
    rules: tuple[str, ...]
    conditions: tuple[str, ...]
    n_boot: int


def sweep_tasks(grid: SweepGrid) -> list[SweepTask]:
    """The tasks of a grid, in a fixed order (rule base, space, ε, camera set)."""
    if not isinstance(grid, SweepGrid):
        raise TypeError(f"grid: expected a SweepGrid, got {type(grid).__name__}")
    return [
        SweepTask(rb, space, eps, cams, grid.rules, grid.conditions, grid.n_boot)
        for rb in grid.rule_bases
        for space in grid.spaces
        for eps in grid.eps
        for cams in grid.camera_sets
    ]


def configuration_seed(*key) -> int:
    """A bootstrap seed that depends only on the configuration ``key`` (its text, SHA-256)."""
    text = "|".join(f"{k:.6g}" if isinstance(k, float) else str(k) for k in key)
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "little")


def _subsets(trials: pd.DataFrame, conditions) -> list[tuple[str, str, np.ndarray]]:
    out = []
    for condition in conditions:
        if condition == "all":
            out.append(("all", "all", np.ones(len(trials), bool)))
            continue
        if condition not in trials.columns:
            raise ValueError(f"conditions: the trials have no column {condition!r}")
        values = trials[condition].to_numpy()
        for value in sorted(pd.unique(values)):
            out.append(
                (
                    condition,
                    f"{value:g}" if isinstance(value, float) else str(value),
                    values == value,
                )
            )
    return out


def run_task(data: SettingData, task: SweepTask) -> pd.DataFrame:
    """Every configuration of one task, scored with seeded bootstrap intervals.

    Parameters
    ----------
    data : SettingData
        :func:`nao_fusion.studies.fusion_settings.prepare` of the observations.
    task : SweepTask

    Returns
    -------
    DataFrame
        The :data:`COLUMNS` of the tidy table, one row per configuration and metric.
    """
    if not isinstance(task, SweepTask):
        raise TypeError(f"task: expected a SweepTask, got {type(task).__name__}")
    label = set_label(task.cameras)
    rows = []
    for rule in task.rules:
        setting = Setting(task.cameras, task.space, rule, task.eps, rule_base=task.rule_base)
        for split in SPLITS:
            result = fused_decision(data, setting, split=split)
            ind = setting_indicators(result.decision, result.truth)
            for condition, value, mask in _subsets(result.trials, task.conditions):
                key = (task.rule_base, task.space, label, rule, task.eps, condition, value, split)
                part = ind[mask]
                mean = statistics.nanmean_columns(part)
                low, high = statistics.bootstrap_interval(
                    part, n_boot=task.n_boot, seed=configuration_seed(*key)
                )
                counted = (~np.isnan(part)).sum(axis=0)
                for j, metric in enumerate(METRICS):
                    rows.append(
                        (
                            *key,
                            metric,
                            float(mean[j]),
                            float(low[j]),
                            float(high[j]),
                            int(counted[j]),
                        )
                    )
    return pd.DataFrame(rows, columns=list(COLUMNS))


def tidy(parts) -> pd.DataFrame:
    """The task results as one table, in a canonical row order (whatever order they came in)."""
    parts = list(parts)
    if not parts:
        raise ValueError("parts: expected at least one task result")
    table = pd.concat(parts, ignore_index=True)
    keys = [c for c in COLUMNS if c not in ("value", "ci_low", "ci_high", "n")]
    table = table.sort_values(keys, kind="stable").reset_index(drop=True)
    return table.astype({"eps": "float64", "n": "int64"})


def summarise(table: pd.DataFrame) -> pd.DataFrame:
    """Per (rule base, space, camera set, rule): ε chosen on calibration, scored on test.

    The criterion (docs/design.md §4.21): the ε of largest recognition rate on the calibration
    split, all trials, ties to the smaller ε.

    Returns
    -------
    DataFrame
        ``rule_base``, ``space``, ``cameras``, ``rule``, ``eps`` (chosen),
        ``calibration_rate``, ``test_rate``, ``test_ci_low``, ``test_ci_high``, ``n_test``,
        and ``test_rate_at_0.25`` when ε = 0.25 is on the grid.
    """
    need = set(COLUMNS)
    if not isinstance(table, pd.DataFrame) or need - set(table.columns):
        raise ValueError(f"table: expected a sweep table (columns {list(COLUMNS)})")
    rec = table[(table["metric"] == "recognition") & (table["condition"] == "all")]
    keys = ["rule_base", "space", "cameras", "rule"]
    calib = rec[rec["split"] == "calibration"]
    if calib.empty:
        raise ValueError("table: no calibration rows to choose ε on")
    ranked = calib.assign(_r=-calib["value"].round(12)).sort_values(
        [*keys, "_r", "eps"], kind="stable"
    )
    chosen = ranked.groupby(keys, sort=False).head(1)[[*keys, "eps", "value"]]
    chosen = chosen.rename(columns={"value": "calibration_rate"})
    test = rec[rec["split"] == "test"][[*keys, "eps", "value", "ci_low", "ci_high", "n"]]
    test = test.rename(
        columns={
            "value": "test_rate",
            "ci_low": "test_ci_low",
            "ci_high": "test_ci_high",
            "n": "n_test",
        }
    )
    out = chosen.merge(test, on=[*keys, "eps"], how="left", validate="one_to_one")
    fixed = test[np.isclose(test["eps"], 0.25)]
    if not fixed.empty:
        out = out.merge(
            fixed[[*keys, "test_rate"]].rename(columns={"test_rate": "test_rate_at_0.25"}),
            on=keys,
            how="left",
        )
    return out.sort_values(keys, kind="stable").reset_index(drop=True)
