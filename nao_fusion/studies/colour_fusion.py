"""Chapter 3 colour fusion: masses → discounting → combination → max pignistic, per ball.

Thesis §3.3 (masses from the Sugeno output, Shafer discounting by the reliability of each
camera, Dempster / Yager / Florea combination, decision by maximum pignistic probability) and
§3.4 (Tables 3.1–3.10: one fusion step by step; Tables 3.11–3.14: recognition rates of two and
three cameras, HSV and Lab). The input is an observations table with Sugeno outputs
(:mod:`nao_fusion.studies.colour_observations`); the output is a **trials** table, one row per
ball of a split, one decision column per method (a camera alone, or a camera set fused by a
rule), colour indices with −1 = no decision.

Like is compared with like: a single camera's decision is the maximum pignistic probability of
its own mass, the fused decision the maximum pignistic probability of the fused mass
(:func:`nao_fusion.core.belief.decide` with ``ties="reject"``: a tie — the vacuous mass of a
camera that saw nothing, a pair with equal halves — is no decision rather than the first
label, so blind guesses are not credited). Rates and intervals come from
:mod:`nao_fusion.evaluation.tables` and :mod:`nao_fusion.evaluation.statistics`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from nao_fusion.core import belief, colours, masses
from nao_fusion.evaluation import statistics, tables
from nao_fusion.studies._names import checked_names
from nao_fusion.studies.colour_observations import (
    SPACE_COLUMNS,
    check_observations,
    check_space,
    check_split,
    discount_reliability,
)

__all__ = [
    "FusedTrials",
    "combine_sources",
    "compare_camera_sets",
    "correct_table",
    "fuse",
    "fused_masses",
    "paired_difference",
    "rates_by_condition",
    "recognition_table",
    "set_label",
    "worked_example",
]


def combine_sources(sources: Sequence[belief.MassFunction], rule: str) -> belief.MassFunction:
    """:func:`nao_fusion.core.belief.combine` as the chapter-3 studies use it (the one place).

    Dempster's rule on total conflict gives the vacuous mass (a trial with no decision)
    instead of raising, so that one totally conflicting trial does not stop a batch.

    Parameters
    ----------
    sources : sequence of MassFunction
        Discounted masses of the cameras, one batch shape.
    rule : str
        A rule of :func:`nao_fusion.core.belief.combine`.

    Returns
    -------
    MassFunction
    """
    options = {"on_total_conflict": "vacuous"} if rule == "dempster" else {}
    return belief.combine(list(sources), rule=rule, **options)


def _trial_matrix(
    obs: pd.DataFrame, cameras: Sequence[str], ycol: str
) -> tuple[pd.DataFrame, np.ndarray]:
    """One row per trial and the outputs y of shape (T, C) of the cameras, in order.

    Condition columns (everything that is not an observation column) are taken from the
    first camera of ``cameras`` — the reference camera (NAO in the thesis's rigs), so that a
    camera-specific condition such as distance means "seen from the reference camera".
    """
    sub = obs[obs["camera"].isin(cameras)]
    y = sub.pivot(index="trial", columns="camera", values=ycol).reindex(columns=list(cameras))
    skip = {"camera", *SPACE_COLUMNS["hsv"], *SPACE_COLUMNS["lab"]}
    columns = [c for c in obs.columns if c not in skip and not c.startswith("y_")]
    first = sub.drop_duplicates("trial").set_index("trial")
    ref = sub[sub["camera"] == cameras[0]].set_index("trial").reindex(y.index)
    trials = ref[[c for c in columns if c != "trial"]].copy()
    for c in ("split", "truth"):
        trials[c] = first.loc[y.index, c]
    return trials.reset_index(), y.to_numpy(dtype=float)


@dataclass(frozen=True)
class FusedTrials:
    """Every mass of one camera set's fusion, trial by trial (the input of the rule comparisons).

    Attributes
    ----------
    trials : DataFrame
        One row per trial: ``trial``, ``truth`` (index into COLOURS), condition columns.
    cameras : tuple of str
        The camera set, in order.
    per_camera : list of MassFunction
        Each camera's mass from y and ε, batch shape (T,), before discounting.
    discounted : list of MassFunction
        The same, discounted by each camera's reliability.
    fused : dict of str to MassFunction
        Rule → the combined mass of the discounted masses, batch shape (T,).
    conflict : ndarray, shape (T,)
        Conjunctive mass on ∅ of the discounted masses (the same for every rule).
    """

    trials: pd.DataFrame
    cameras: tuple[str, ...]
    per_camera: list[belief.MassFunction]
    discounted: list[belief.MassFunction]
    fused: dict[str, belief.MassFunction]
    conflict: np.ndarray


def fused_masses(
    obs: pd.DataFrame,
    cameras: Sequence[str],
    space: str,
    eps: float,
    *,
    rules: Sequence[str] = ("dempster", "yager", "florea"),
    reliability: pd.Series | dict | None = None,
    split: str = "test",
) -> FusedTrials:
    """Masses → discounting → combination for every trial of a split (thesis §3.3).

    Parameters
    ----------
    obs : DataFrame
        Observations with ``y_<space>``
        (:func:`nao_fusion.studies.colour_observations.add_fuzzy_outputs`).
    cameras : sequence of str
        The camera set, e.g. ``("nao", "ip")`` or ``("nao", "ip", "web")``.
    space : {"hsv", "lab"}
    eps : float
        Threshold ε of the mass construction (:func:`nao_fusion.core.masses.from_fuzzy_output`).
    rules : sequence of str
        Combination rules of :func:`nao_fusion.core.belief.combine` (:func:`combine_sources`:
        Dempster on total conflict gives the vacuous mass).
    reliability : Series or dict, optional
        Camera → discount reliability r in [0, 1]; default
        :func:`~nao_fusion.studies.colour_observations.discount_reliability` on the calibration
        split with the same ε.
    split : str
        Split to evaluate (default ``"test"``).

    Returns
    -------
    FusedTrials
    """
    ycol = f"y_{check_space(space)}"
    check_observations(obs, ycol)
    # a camera fused with itself would count its evidence twice
    cameras = list(checked_names(cameras, "cameras", distinct=True))
    if len(cameras) < 2:
        raise ValueError(f"cameras: expected at least two cameras to fuse, got {cameras}")
    rules = checked_names(rules, "rules", empty_ok=True)  # (): the masses without a fusion
    have = sorted(obs["camera"].unique())
    if set(cameras) - set(have):
        raise ValueError(f"cameras: {sorted(set(cameras) - set(have))} not in obs (have {have})")
    if reliability is None:
        reliability = discount_reliability(obs, space, eps)
    reliability = pd.Series(reliability, dtype=float)
    missing = [c for c in cameras if c not in reliability.index]
    if missing:
        raise ValueError(f"reliability: no value for camera(s) {missing}")
    sub = obs[obs["split"] == check_split(split)]
    if sub.empty:
        raise ValueError(f"obs: no rows in the {split!r} split")
    trials, y = _trial_matrix(sub, cameras, ycol)
    trials["truth"] = [colours.colour_index(t) for t in trials["truth"]]
    frame = masses.colour_frame()
    per_camera = [masses.from_fuzzy_output(y[:, j], eps, frame) for j in range(len(cameras))]
    discounted = belief.discount(per_camera, [float(reliability[c]) for c in cameras])
    return FusedTrials(
        trials=trials,
        cameras=tuple(cameras),
        per_camera=per_camera,
        discounted=list(discounted),
        fused={rule: combine_sources(discounted, rule) for rule in rules},
        conflict=np.asarray(belief.conflict(discounted)),
    )


def fuse(
    obs: pd.DataFrame,
    cameras: Sequence[str],
    space: str,
    eps: float,
    *,
    rules: Sequence[str] = ("dempster", "yager", "florea"),
    reliability: pd.Series | dict | None = None,
    split: str = "test",
) -> pd.DataFrame:
    """Masses → discounting → combination → max pignistic, for every trial of a split.

    The parameters are those of :func:`fused_masses`.

    Returns
    -------
    DataFrame
        One row per trial: ``trial``, ``truth`` (index into COLOURS), condition columns,
        ``conflict`` (conjunctive mass on ∅ of the discounted masses), and one decision
        column per method — ``<camera>`` for each camera alone and ``<rule>`` for each
        fusion — holding colour indices, −1 = no decision.
    """
    result = fused_masses(
        obs, cameras, space, eps, rules=rules, reliability=reliability, split=split
    )
    out = result.trials.copy()
    for cam, m in zip(result.cameras, result.per_camera, strict=True):
        out[cam] = belief.decide(m, "pignistic", ties="reject")
    out["conflict"] = result.conflict
    for rule, m in result.fused.items():
        out[rule] = belief.decide(m, "pignistic", ties="reject")
    return out


def set_label(cameras: Sequence[str]) -> str:
    """Name of a camera set in the tables: ``("nao", "ip")`` → ``"nao+ip"``."""
    return "+".join(checked_names(cameras, "cameras"))


def compare_camera_sets(
    obs: pd.DataFrame,
    camera_sets: Sequence[Sequence[str]],
    space: str,
    eps: float,
    *,
    rules: Sequence[str] = ("dempster", "yager", "florea"),
    reliability: pd.Series | dict | None = None,
    split: str = "test",
) -> pd.DataFrame:
    """Decisions of several camera sets on the **same** trials, in one table.

    :func:`fuse` for each set; the columns of the single cameras are kept once
    (``"nao"``, ``"ip"`` …) and each fused decision is named ``"<set>/<rule>"``
    (e.g. ``"nao+ip/dempster"``), so that two sets can be compared trial by trial with
    :func:`paired_difference` (thesis §3.3.3, "On the Choice for the Number of Sources").

    Parameters
    ----------
    obs : DataFrame
        Observations with ``y_<space>``.
    camera_sets : sequence of sequence of str
        E.g. ``[("nao", "ip"), ("nao", "ip", "webcam")]``; the first camera of the first set
        is the reference camera of the condition columns (see :func:`fuse`).
    space, eps, rules, reliability, split
        As in :func:`fuse`; the same reliabilities are used for every set.

    Returns
    -------
    DataFrame
        One row per trial of ``split``: ``trial``, ``truth`` (colour index), the condition
        columns, one column per camera and one per (set, rule); ``conflict_<set>``.
    """
    sets = [list(s) for s in camera_sets]
    if not sets:
        raise ValueError("camera_sets: expected at least one camera set")
    if reliability is None:
        reliability = discount_reliability(obs, space, eps)
    out = None
    for cams in sets:
        trials = fuse(obs, cams, space, eps, rules=rules, reliability=reliability, split=split)
        label = set_label(cams)
        renamed = {r: f"{label}/{r}" for r in rules} | {"conflict": f"conflict_{label}"}
        trials = trials.rename(columns=renamed)
        if out is None:
            out = trials
            continue
        new = ["trial", *[c for c in cams if c not in out.columns], *renamed.values()]
        merged = out.merge(trials[new], on="trial", how="inner", validate="one_to_one")
        if len(merged) != len(out):
            raise ValueError(f"camera_sets: set {cams} does not cover the same trials as {sets[0]}")
        out = merged
    return out


def correct_table(trials: pd.DataFrame, methods: Sequence[str]) -> pd.DataFrame:
    """Boolean table "decision = true colour" of each method of a trials table.

    :func:`nao_fusion.evaluation.tables.correct_table` with the ``truth`` column of
    ``trials`` (a no-decision −1 is never correct).

    Returns
    -------
    DataFrame of bool, shape (n_trials, len(methods))
    """
    if "truth" not in trials.columns:
        raise ValueError(
            "trials: no truth column (expected a table of fuse or compare_camera_sets)"
        )
    return tables.correct_table(trials, trials["truth"].to_numpy(), methods)


def recognition_table(
    trials: pd.DataFrame,
    methods: Sequence[str],
    *,
    n_boot: int = 1000,
    seed: int = 0,
    ci: float = 0.95,
) -> pd.DataFrame:
    """Recognition rate (max-pignistic decision = true colour) per colour and overall.

    The analogue of Tables 3.11–3.14 (thesis §3.4.2): each single camera beside each fusion
    rule; :func:`nao_fusion.evaluation.tables.rate_table` on :func:`correct_table`.

    Parameters
    ----------
    trials : DataFrame
        From :func:`fuse` or :func:`compare_camera_sets`.
    methods : sequence of str
        Decision columns.
    n_boot, seed, ci
        Bootstrap resamples (0 = no interval), their seed, and the confidence level.

    Returns
    -------
    DataFrame (tidy)
        ``method``, ``colour`` (a term or ``"all"``), ``rate``, ``ci_low``, ``ci_high``
        (percentile bootstrap over trials, one resample for every method), ``n``.
    """
    table = tables.rate_table(
        correct_table(trials, methods),
        trials["truth"].to_numpy(),
        labels=colours.COLOURS,
        class_column="colour",
        n_boot=n_boot,
        seed=seed,
        level=ci,
    )
    return table[["method", "colour", "rate", "ci_low", "ci_high", "n"]]


def rates_by_condition(
    trials: pd.DataFrame,
    methods: Sequence[str],
    by: str,
    *,
    n_boot: int = 1000,
    seed: int = 0,
    ci: float = 0.95,
) -> pd.DataFrame:
    """Recognition rate of each method per value of a condition, with bootstrap intervals.

    :func:`nao_fusion.evaluation.tables.rates_by_condition` for a condition column of
    ``trials`` (lighting, colour temperature, strength, distance).

    Parameters
    ----------
    trials : DataFrame
        From :func:`fuse` or :func:`compare_camera_sets`.
    methods : sequence of str
        Decision columns.
    by : str
        Condition column of ``trials``.
    n_boot, seed, ci
        As in :func:`recognition_table` (``n_boot=0``: rates only).

    Returns
    -------
    DataFrame (tidy)
        ``<by>``, ``method``, ``rate``, ``ci_low``, ``ci_high``, ``n``, sorted by ``by``.
    """
    if by not in trials.columns:
        raise ValueError(f"by: no column {by!r} in trials (have {list(trials.columns)})")
    return tables.rates_by_condition(
        correct_table(trials, methods), trials[by], name=by, n_boot=n_boot, seed=seed, level=ci
    )


def paired_difference(
    trials: pd.DataFrame,
    better: str,
    baseline: str,
    *,
    n_boot: int = 2000,
    seed: int = 0,
    ci: float = 0.95,
) -> dict:
    """Rate(better) − rate(baseline) on the same trials, with a paired bootstrap interval.

    :func:`nao_fusion.evaluation.statistics.paired_difference` on the correct indicators of
    two decision columns of ``trials``.

    Returns
    -------
    dict
        ``value``, ``ci_low``, ``ci_high``, ``n``, ``rate_a`` (``better``), ``rate_b``
        (``baseline``).
    """
    ok = correct_table(trials, [better, baseline]).to_numpy()
    return statistics.paired_difference(
        ok[:, 0], ok[:, 1], n_boot=n_boot, seed=seed, level=ci
    ).as_dict()


def worked_example(
    y: dict[str, float],
    eps: float,
    reliability: dict[str, float],
    rules: Sequence[str] = ("dempster", "yager", "florea"),
) -> dict[str, pd.DataFrame]:
    """Every step of one fusion, as the thesis's Tables 3.1–3.5 (two cameras) and 3.6–3.10.

    Parameters
    ----------
    y : dict
        Camera → Sugeno output of that camera for the same ball.
    eps : float
        Threshold ε.
    reliability : dict
        Camera → reliability used for discounting.
    rules : sequence of str

    Returns
    -------
    dict of DataFrame
        ``"masses"`` (focal set × camera), ``"discounted"``, ``"combined"`` (focal set × rule,
        plus ``conflict`` of the discounted sources), ``"decisions"`` (per camera and per rule:
        BetP of every colour and the decision).
    """
    from nao_fusion.evaluation.tables import mass_table

    frame = masses.colour_frame()
    raw = {c: masses.from_fuzzy_output(v, eps, frame) for c, v in y.items()}
    disc = dict(
        zip(raw, belief.discount(list(raw.values()), [reliability[c] for c in raw]), strict=True)
    )
    fused = {}
    for rule in rules:
        fused[rule] = combine_sources(disc.values(), rule)
    decisions = []
    for name, m in [*raw.items(), *fused.items()]:
        betp = m.pignistic()
        choice = int(belief.decide(m, "pignistic", ties="reject"))
        decisions.append(
            {
                "source": name,
                **dict(zip(colours.COLOURS, betp, strict=True)),
                "decision": colours.COLOURS[choice] if choice >= 0 else "none",
            }
        )
    return {
        "masses": mass_table(raw, digits=12).reset_index(),
        "discounted": mass_table(disc, digits=12).reset_index(),
        "combined": mass_table(fused, digits=12).reset_index(),
        "conflict": pd.DataFrame({"conflict": [float(belief.conflict(list(disc.values())))]}),
        "decisions": pd.DataFrame(decisions),
    }
