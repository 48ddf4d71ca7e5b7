"""Cameras that are not distinct sources: the cautious rule, learned discounts, distinctness.

Dempster's rule (thesis §3.3.1) assumes that the cameras are *distinct* sources: that their
evidence was gathered independently. Ours run one rule base on one ball under one light, and
their errors line up (every camera calls a dark cyan ball blue). The thesis does not discuss
it. This module, the algorithms of notebook 09, measures and answers it:

* :func:`distinctness` — how dependent are two cameras' errors, per colour and per lighting:
  Yule's Q of their right/wrong table, the fraction of shared wrong decisions, both-wrong
  beside what independence would give (docs/design.md §4.30);
* :func:`learn_discounts` — each camera's discount learned on the **calibration** split by
  the plausibility-contour loss of Mercier, Quost & Denœux (2008): one reliability per colour
  (contextual discounting) and one number (plain discounting), beside the reliable-rate
  reliability of docs/design.md §4.7 (§4.29);
* :func:`fuse_discounted` — discount → combine (Dempster, the normalised cautious rule of
  Denœux 2008, Yager, Florea) for every trial of a split, in the
  :class:`~nao_fusion.studies.colour_fusion.FusedTrials` form that
  :mod:`nao_fusion.studies.rule_comparison` reads (risk–coverage, calibration);
  :func:`decision_table` turns it into a trials table with one decision column per method;
* :func:`copy_test` — the decoy test on data: an exact copy of a camera added to a set
  (:func:`copy_camera`). Dempster's rule counts the same evidence twice, the cautious rule
  (idempotent) does not;
* :func:`gain_by_group` — where the cautious rule's gain over Dempster's lies, beside the
  cameras' dependence in that group;
* :func:`claims` — the notebook's questions as rows of kind ``question`` of the claims table.

Thesis: not available (no dependence between sources is discussed); everything here is our
extension (docs/design.md §4.28–4.22).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from itertools import combinations

import numpy as np
import pandas as pd

from nao_fusion.core import belief, colours, masses
from nao_fusion.core import source_reliability as reliability_fit
from nao_fusion.evaluation import calibration, statistics
from nao_fusion.evaluation.claims import claim
from nao_fusion.studies.colour_fusion import (
    FusedTrials,
    correct_table,
    fused_masses,
    paired_difference,
    set_label,
)
from nao_fusion.studies.colour_observations import (
    check_observations,
    check_space,
    check_split,
    discount_reliability,
)
from nao_fusion.studies.rule_comparison import calibration_by_rule

__all__ = [
    "COMPARED_RULES",
    "DISCOUNTINGS",
    "LearnedDiscounts",
    "brier_table",
    "camera_losses",
    "claims",
    "confident_decisions",
    "copy_camera",
    "copy_test",
    "decision_table",
    "distinctness",
    "dogmatic_counts",
    "fuse_discounted",
    "gain_by_group",
    "learn_discounts",
    "risk_difference",
    "score_table",
    "yule_q",
]

#: The rules compared: Dempster's (the thesis's), the normalised cautious rule, and the two
#: robust rules of the thesis (§3.3.2).
COMPARED_RULES: tuple[str, ...] = ("dempster", "normalized_cautious", "yager", "florea")

#: How each camera's mass is discounted before combination: by its reliable detection rate
#: (docs/design.md §4.7), by the plain r or the per-colour β learned with the contour loss
#: (§4.29), or not at all.
DISCOUNTINGS: tuple[str, ...] = ("reliable-rate", "plain", "contextual", "none")

_CAUTIOUS = ("cautious", "normalized_cautious")
_DENSE_ABOVE = 8  # a source with more focal sets is combined by the dense transforms


def copy_camera(obs: pd.DataFrame, source: str, name: str | None = None) -> pd.DataFrame:
    """Add an exact copy of a camera: the same rows (colours, outputs), another camera name.

    The limit case of non-distinct sources: a second camera that sees exactly what ``source``
    sees. Compare :func:`nao_fusion.studies.number_of_sources.decoy_camera`, a camera that
    sees *another* ball. Not a camera of the thesis.

    Parameters
    ----------
    obs : DataFrame
        Observations (:mod:`nao_fusion.studies.colour_observations`).
    source : str
        The camera copied.
    name : str, optional
        The copy's camera name (default ``"<source>_copy"``).

    Returns
    -------
    DataFrame
        ``obs`` with the copy's rows appended.
    """
    check_observations(obs)
    name = f"{source}_copy" if name is None else name
    cams = set(obs["camera"])
    if source not in cams:
        raise ValueError(f"source: camera {source!r} not in obs (have {sorted(cams)})")
    if name in cams:
        raise ValueError(f"name: camera {name!r} already in obs")
    rows = obs[obs["camera"] == source].assign(camera=name)
    return pd.concat([obs, rows], ignore_index=True)


# -- learned discounts ------------------------------------------------------------------------


@dataclass(frozen=True)
class LearnedDiscounts:
    """Each camera's discounts in one colour space, learned on the calibration split.

    Attributes
    ----------
    space : str
    eps : float
        The ε of the masses they were learned from.
    reliable_rate : Series
        Camera → r, its reliable detection rate (docs/design.md §4.7).
    plain : Series
        Camera → r minimising the contour loss of the Shafer-discounted masses.
    contextual : DataFrame
        Camera (index) × colour (columns, :data:`~nao_fusion.core.colours.COLOURS` order) → β,
        minimising the contour loss of the contextually discounted masses.
    n : Series
        Camera → calibration balls it was learned from.
    """

    space: str
    eps: float
    reliable_rate: pd.Series
    plain: pd.Series
    contextual: pd.DataFrame
    n: pd.Series

    def table(self) -> pd.DataFrame:
        """Tidy: ``space``, ``camera``, ``discounting``, ``colour`` (``"all"`` for one number),
        ``reliability``, ``n``."""
        rows = []
        for cam in self.contextual.index:
            for kind, series in (("reliable-rate", self.reliable_rate), ("plain", self.plain)):
                rows.append((cam, kind, "all", float(series[cam])))
            rows += [(cam, "contextual", c, float(b)) for c, b in self.contextual.loc[cam].items()]
        out = pd.DataFrame(rows, columns=["camera", "discounting", "colour", "reliability"])
        out["n"] = out["camera"].map(self.n).astype(int)
        return out.assign(space=self.space)[
            ["space", "camera", "discounting", "colour", "reliability", "n"]
        ]

    def discount(self, m: belief.MassFunction, camera: str, discounting: str):
        """``m`` (one camera's masses) discounted the named way (:data:`DISCOUNTINGS`)."""
        if discounting == "reliable-rate":
            return belief.discount(m, float(self.reliable_rate[camera]))
        if discounting == "plain":
            return belief.discount(m, float(self.plain[camera]))
        if discounting == "contextual":
            return belief.contextual_discount(m, self.contextual.loc[camera].to_numpy(float))
        if discounting == "none":
            return m
        raise ValueError(f"discounting: expected one of {DISCOUNTINGS}, got {discounting!r}")


def _camera_rows(obs: pd.DataFrame, camera: str, space: str, eps: float, split: str):
    ycol = f"y_{space}"
    rows = obs[(obs["camera"] == camera) & (obs["split"] == split)]
    if rows.empty:
        raise ValueError(f"obs: no {split!r} rows of camera {camera!r}")
    m = masses.from_fuzzy_output(rows[ycol].to_numpy(float), eps)
    truth = np.array([colours.colour_index(t) for t in rows["truth"]])
    return reliability_fit.contour(m), truth


def learn_discounts(
    obs: pd.DataFrame, space: str, eps: float, cameras: Sequence[str] | None = None
) -> LearnedDiscounts:
    """Learn every camera's discounts on the **calibration** split (never the test split).

    Each camera's masses from y and ε (:func:`nao_fusion.core.masses.from_fuzzy_output`) on
    its calibration balls; the contextual β and the plain r by
    :func:`nao_fusion.core.source_reliability.fit_contextual_discount` and
    :func:`~nao_fusion.core.source_reliability.fit_discount` (closed-form minimisers of the
    contour loss, docs/design.md §4.29); the reliable-rate r by
    :func:`~nao_fusion.studies.colour_observations.discount_reliability`.

    Parameters
    ----------
    obs : DataFrame
        Observations with ``y_<space>``.
    space : {"hsv", "lab"}
    eps : float
        Threshold ε of the masses.
    cameras : sequence of str, optional
        Default: every camera of ``obs``, in order of appearance.

    Returns
    -------
    LearnedDiscounts
    """
    ycol = f"y_{check_space(space)}"
    check_observations(obs, ycol)
    cams = list(dict.fromkeys(obs["camera"])) if cameras is None else list(cameras)
    beta, plain, n = {}, {}, {}
    for cam in cams:
        pl, truth = _camera_rows(obs, cam, space, eps, "calibration")
        beta[cam] = reliability_fit.fit_contextual_discount(pl, truth)
        plain[cam] = reliability_fit.fit_discount(pl, truth)
        n[cam] = truth.size
    return LearnedDiscounts(
        space=space,
        eps=float(eps),
        reliable_rate=discount_reliability(obs, space, eps).reindex(cams),
        plain=pd.Series(plain, name="plain"),
        contextual=pd.DataFrame.from_dict(beta, orient="index", columns=list(colours.COLOURS)),
        n=pd.Series(n, name="n"),
    )


def camera_losses(
    obs: pd.DataFrame,
    learned: LearnedDiscounts,
    *,
    n_boot: int = 1000,
    seed: int = 0,
    level: float = 0.95,
) -> pd.DataFrame:
    """The contour loss of every camera's discounted masses, calibration and test split.

    Parameters
    ----------
    obs : DataFrame
        The observations ``learned`` was learned from.
    learned : LearnedDiscounts
    n_boot, seed, level
        Bootstrap of the mean over balls.

    Returns
    -------
    DataFrame
        ``space``, ``camera``, ``discounting`` (:data:`DISCOUNTINGS`), ``split``, ``loss``
        (mean over balls of Σ_k (pl'(ω_k) − δ_k)², the paper's E_pl divided by the balls),
        ``ci_low``, ``ci_high``, ``n``. On the calibration split the learned discounts are
        the minimisers among their kind by construction; the test split is the check.
    """
    rows = []
    for cam in learned.contextual.index:
        for split in ("calibration", "test"):
            pl, truth = _camera_rows(obs, cam, learned.space, learned.eps, split)
            loss = {
                "reliable-rate": reliability_fit.discounted_contour(pl, learned.reliable_rate[cam]),
                "plain": reliability_fit.discounted_contour(pl, learned.plain[cam]),
                "contextual": reliability_fit.discounted_contour(
                    pl, learned.contextual.loc[cam].to_numpy(float)
                ),
                "none": pl,
            }
            per = np.stack(
                [reliability_fit.contour_loss(loss[d], truth) for d in DISCOUNTINGS], axis=1
            )
            low, high = statistics.bootstrap_interval(per, n_boot=n_boot, seed=seed, level=level)
            for j, d in enumerate(DISCOUNTINGS):
                rows.append(
                    {
                        "space": learned.space,
                        "camera": cam,
                        "discounting": d,
                        "split": split,
                        "loss": float(per[:, j].mean()),
                        "ci_low": low[j],
                        "ci_high": high[j],
                        "n": int(truth.size),
                    }
                )
    return pd.DataFrame(rows)


# -- fusion -----------------------------------------------------------------------------------


def _combine(sources: list[belief.MassFunction], rule: str) -> belief.MassFunction:
    """:func:`belief.combine` as this study uses it.

    Dempster's rule on total conflict gives the vacuous mass (no decision, as in
    :func:`nao_fusion.studies.colour_fusion.combine_sources`). The cautious rules take the
    opt-in discount of dogmatic masses (docs/design.md §4.28): a contextually discounted
    hesitation {k, k'} stays dogmatic when β = 1 for every other colour
    (:func:`dogmatic_counts` says how often). Masses with many focal sets (contextual
    discounting gives up to 2⁹) are combined by the dense transforms.
    """
    options: dict = {}
    if rule == "dempster":
        options["on_total_conflict"] = "vacuous"
    if rule in _CAUTIOUS:
        options["on_dogmatic"] = "discount"
    elif max(s.n_focal for s in sources) > _DENSE_ABOVE and rule != "pcr6":
        options["method"] = "dense"
    return belief.combine(sources, rule=rule, **options)


def _conflict(sources: list[belief.MassFunction]) -> np.ndarray:
    if max(s.n_focal for s in sources) > _DENSE_ABOVE:
        return np.asarray(belief.combine(sources, "conjunctive", method="dense").empty_mass())
    return np.asarray(belief.conflict(sources))


def fuse_discounted(
    obs: pd.DataFrame,
    camera_sets: Sequence[Sequence[str]],
    space: str,
    eps: float,
    *,
    learned: LearnedDiscounts | None = None,
    discounting: str = "reliable-rate",
    rules: Sequence[str] = COMPARED_RULES,
    split: str = "test",
) -> dict[tuple[str, str], FusedTrials]:
    """Masses → discounting → combination for every trial of a split, per camera set.

    Parameters
    ----------
    obs : DataFrame
        Observations with ``y_<space>``.
    camera_sets : sequence of sequence of str
        E.g. ``[("nao", "ip"), ("nao", "ip", "webcam")]``.
    space : {"hsv", "lab"}
    eps : float
    learned : LearnedDiscounts, optional
        Default :func:`learn_discounts` on ``obs`` (calibration split).
    discounting : str
        One of :data:`DISCOUNTINGS`.
    rules : sequence of str
        Rules of :func:`nao_fusion.core.belief.combine`.
    split : str
        The split fused (default ``"test"``).

    Returns
    -------
    dict
        ``(space, set label)`` → :class:`~nao_fusion.studies.colour_fusion.FusedTrials`
        (``per_camera``: the undiscounted masses; ``discounted``: as named).
    """
    check_split(split)
    if discounting not in DISCOUNTINGS:
        raise ValueError(f"discounting: expected one of {DISCOUNTINGS}, got {discounting!r}")
    if learned is None:
        learned = learn_discounts(obs, space, eps)
    elif learned.space != space:
        raise ValueError(f"learned: discounts of {learned.space!r}, not of {space!r}")
    out = {}
    for cams in camera_sets:
        cams = list(cams)
        raw = fused_masses(
            obs, cams, space, eps, rules=(), reliability=dict.fromkeys(cams, 1.0), split=split
        )
        disc = [
            learned.discount(m, c, discounting) for m, c in zip(raw.per_camera, cams, strict=True)
        ]
        out[(space, set_label(cams))] = FusedTrials(
            trials=raw.trials,
            cameras=raw.cameras,
            per_camera=raw.per_camera,
            discounted=disc,
            fused={rule: _combine(disc, rule) for rule in rules},
            conflict=_conflict(disc),
        )
    return out


def dogmatic_counts(fusions: dict[tuple[str, str], FusedTrials]) -> pd.DataFrame:
    """How many discounted camera masses are dogmatic (m(Ω) = 0), per camera set and camera.

    Returns
    -------
    DataFrame
        ``space``, ``cameras``, ``camera``, ``dogmatic``, ``n``.
    """
    rows = []
    for (space, label), fused in fusions.items():
        for cam, m in zip(fused.cameras, fused.discounted, strict=True):
            omega = np.asarray(m.mass_of(m.frame.omega))
            rows.append(
                {
                    "space": space,
                    "cameras": label,
                    "camera": cam,
                    "dogmatic": int((omega <= 0).sum()),
                    "n": int(omega.size),
                }
            )
    return pd.DataFrame(rows)


def decision_table(
    fusions: dict[tuple[str, str], FusedTrials], space: str, *, prefix: str = ""
) -> pd.DataFrame:
    """One row per trial: each camera's own decision and each fused decision, one space.

    Parameters
    ----------
    fusions : dict
        From :func:`fuse_discounted` (the sets of one space must cover the same trials).
    space : str
        The colour space whose sets are taken.
    prefix : str
        Put before each fused column's name (e.g. ``"contextual:"``), to merge the tables of
        several discountings.

    Returns
    -------
    DataFrame
        ``trial``, ``truth`` (colour index), the condition columns, one column per camera
        (max-BetP decision of its undiscounted mass; −1 = no decision) and one per
        ``"<prefix><set>/<rule>"``.
    """
    out = None
    for (s, label), fused in fusions.items():
        if s != space:
            continue
        t = fused.trials.copy()
        for cam, m in zip(fused.cameras, fused.per_camera, strict=True):
            t[cam] = belief.decide(m, "pignistic", ties="reject")
        for rule, m in fused.fused.items():
            t[f"{prefix}{label}/{rule}"] = belief.decide(m, "pignistic", ties="reject")
        if out is None:
            out = t
            continue
        new = ["trial", *[c for c in t.columns if c not in out.columns]]
        merged = out.merge(t[new], on="trial", how="inner", validate="one_to_one")
        if len(merged) != len(out):
            raise ValueError(f"fusions: set {label} does not cover the same trials")
        out = merged
    if out is None:
        raise ValueError(f"fusions: no camera set in space {space!r}")
    return out


def brier_table(fusions: dict[tuple[str, str], FusedTrials], *, prefix: str = "") -> pd.DataFrame:
    """Per-trial Brier score of every fused BetP (:func:`~nao_fusion.evaluation.calibration.brier_score`).

    Returns
    -------
    DataFrame
        ``space``, ``trial`` and one column per ``"<prefix><set>/<rule>"``.
    """
    parts = {}
    for (space, label), fused in fusions.items():
        truth = fused.trials["truth"].to_numpy()
        frame = pd.DataFrame({"space": space, "trial": fused.trials["trial"]})
        for rule, m in fused.fused.items():
            frame[f"{prefix}{label}/{rule}"] = calibration.brier_score(
                m.pignistic(if_empty="uniform"), truth
            )
        key = space
        parts[key] = frame if key not in parts else parts[key].merge(frame, on=["space", "trial"])
    return pd.concat(parts.values(), ignore_index=True)


def score_table(
    fusions: dict[tuple[str, str], FusedTrials], *, discounting: str = "reliable-rate"
) -> pd.DataFrame:
    """How good each fused BetP is as a probability: accuracy, ECE, confidence, Brier score.

    Parameters
    ----------
    fusions : dict
        From :func:`fuse_discounted`.
    discounting : str
        Its discounting (a label column of the result).

    Returns
    -------
    DataFrame
        ``space``, ``cameras``, ``discounting``, ``rule``, ``rate`` (recognition rate over
        every trial), ``ece``, ``accuracy`` and ``confidence`` (means over decided trials,
        :func:`nao_fusion.studies.rule_comparison.calibration_by_rule`), ``brier`` (mean
        Brier score of the BetP over every trial), ``n``.
    """
    summary, _ = calibration_by_rule(fusions)
    brier = brier_table(fusions)
    rows = []
    for (space, label), fused in fusions.items():
        truth = fused.trials["truth"].to_numpy()
        b = brier[brier["space"] == space]
        for rule, m in fused.fused.items():
            decision = np.asarray(belief.decide(m, "pignistic", ties="reject"))
            rows.append(
                {
                    "space": space,
                    "cameras": label,
                    "rule": rule,
                    "rate": float(np.mean(decision == truth)),
                    "brier": float(b[f"{label}/{rule}"].mean()),
                }
            )
    out = pd.DataFrame(rows).merge(summary, on=["space", "cameras", "rule"], validate="1:1")
    out.insert(2, "discounting", discounting)
    return out[
        [
            "space",
            "cameras",
            "discounting",
            "rule",
            "rate",
            "ece",
            "accuracy",
            "confidence",
            "brier",
            "n",
        ]
    ]


def risk_difference(
    fused: FusedTrials,
    worse: str,
    better: str,
    *,
    coverage: float = 0.5,
    n_boot: int = 2000,
    seed: int = 0,
    level: float = 0.95,
) -> statistics.PairedDifference:
    """Selective risk of ``worse`` minus that of ``better`` at the same coverage, paired.

    Each rule decides only its ⌈coverage·n⌉ most confident balls (its decided colour's fused
    BetP, :func:`~nao_fusion.evaluation.calibration.selective_risk`); the difference of the
    two risks is bootstrapped over balls, both rules on the same resample
    (:func:`~nao_fusion.evaluation.statistics.bootstrap_function`).

    Parameters
    ----------
    fused : FusedTrials
        One camera set's fusion holding both rules.
    worse, better : str
        Rules of ``fused``.
    coverage : float
        In (0, 1].

    Returns
    -------
    PairedDifference
        ``value`` = risk(worse) − risk(better); ``rate_a`` = risk(worse), ``rate_b`` =
        risk(better).
    """
    truth = fused.trials["truth"].to_numpy()
    scored = []
    for rule in (worse, better):
        decision, confidence = _decided_confidence(fused.fused[rule])
        scored.append((np.nan_to_num(confidence, nan=-1.0), decision == truth))

    def risks(idx):
        return [calibration.selective_risk(s[idx], c[idx], coverage) for s, c in scored]

    def difference(idx):
        a, b = risks(idx)
        return a - b

    a, b = risks(np.arange(truth.size))
    low, high = statistics.bootstrap_function(
        difference, truth.size, n_boot=n_boot, seed=seed, level=level
    )
    return statistics.PairedDifference(
        value=a - b, ci_low=low, ci_high=high, n=int(truth.size), rate_a=a, rate_b=b
    )


def confident_decisions(
    fusions: dict[tuple[str, str], FusedTrials],
    *,
    rules: Sequence[str] = ("dempster", "normalized_cautious"),
    coverage: float = 0.5,
) -> pd.DataFrame:
    """What each rule's most confident decisions are made of: unanimous cameras, and errors.

    For each camera set and rule, the ⌈coverage·n⌉ balls with the highest fused BetP of the
    decided colour (as in :func:`risk_difference`): how many are wrong, how many the cameras
    decided unanimously on their own (every camera's max-BetP decision the same colour), and
    how many are both — shared mistakes, which a rule for distinct sources ranks high.

    Returns
    -------
    DataFrame
        ``space``, ``cameras``, ``rule``, ``n_top``, ``wrong``, ``unanimous``,
        ``unanimous_wrong``, ``n``.
    """
    rows = []
    for (space, label), fused in fusions.items():
        truth = fused.trials["truth"].to_numpy()
        own = np.stack(
            [np.asarray(belief.decide(m, "pignistic", ties="reject")) for m in fused.per_camera]
        )
        unanimous = (own == own[:1]).all(axis=0) & (own[0] >= 0)
        k = int(np.ceil(coverage * truth.size - 1e-9))
        for rule in rules:
            decision, confidence = _decided_confidence(fused.fused[rule])
            top = np.argsort(-np.nan_to_num(confidence, nan=-1.0), kind="stable")[:k]
            wrong = decision[top] != truth[top]
            rows.append(
                {
                    "space": space,
                    "cameras": label,
                    "rule": rule,
                    "n_top": k,
                    "wrong": int(wrong.sum()),
                    "unanimous": int(unanimous[top].sum()),
                    "unanimous_wrong": int((unanimous[top] & wrong).sum()),
                    "n": int(truth.size),
                }
            )
    return pd.DataFrame(rows)


# -- the copy test ----------------------------------------------------------------------------


def _decided_confidence(m: belief.MassFunction) -> tuple[np.ndarray, np.ndarray]:
    decision = np.asarray(belief.decide(m, "pignistic", ties="reject"))
    betp = m.pignistic(if_empty="uniform")
    top = np.take_along_axis(betp, np.maximum(decision, 0)[:, None], axis=1)[:, 0]
    return decision, np.where(decision >= 0, top, np.nan)


def copy_test(
    obs: pd.DataFrame,
    space: str,
    eps: float,
    *,
    base: Sequence[str] = ("nao", "ip"),
    copy_of: str = "ip",
    rules: Sequence[str] = COMPARED_RULES,
    discounting: str = "reliable-rate",
    n_boot: int = 2000,
    seed: int = 0,
    level: float = 0.95,
) -> pd.DataFrame:
    """The decoy test on data: fuse ``base`` with and without an exact copy of ``copy_of``.

    The copy has the same masses and the same learned discount as its original. An
    idempotent rule (the cautious rules) gives the same fused mass with or without it; a rule
    for distinct sources (Dempster's) counts the copied evidence twice.

    Parameters
    ----------
    obs : DataFrame
        Observations with ``y_<space>`` (without the copy).
    space, eps
        Colour space and threshold ε.
    base : sequence of str
        The camera set the copy is added to.
    copy_of : str
        The camera copied (a camera of ``base``).
    rules, discounting
        As in :func:`fuse_discounted`.
    n_boot, seed, level
        Paired bootstrap of the rate and Brier differences (with − without the copy).

    Returns
    -------
    DataFrame
        One row per rule: ``space``, ``rule``, ``without``, ``with`` (set labels), ``n``,
        ``n_changed`` (trials whose decision changes), ``max_change`` (largest Σ_A |Δm(A)|
        over trials), ``confidence_without``, ``confidence_with`` (mean BetP of the decided
        colour over decided trials), ``rate_without``, ``rate_with``, ``value``, ``ci_low``,
        ``ci_high`` (rate with − without), ``brier_without``, ``brier_with``,
        ``brier_change``, ``brier_low``, ``brier_high`` (Brier with − without).
    """
    base = list(base)
    if copy_of not in base:
        raise ValueError(f"copy_of: {copy_of!r} is not a camera of base {base}")
    doubled = copy_camera(obs, copy_of)
    copy = f"{copy_of}_copy"
    with_copy = [*base, copy]
    learned = learn_discounts(doubled, space, eps, cameras=with_copy)
    fusions = fuse_discounted(
        doubled,
        [base, with_copy],
        space,
        eps,
        learned=learned,
        discounting=discounting,
        rules=rules,
    )
    a, b = fusions[(space, set_label(base))], fusions[(space, set_label(with_copy))]
    truth = a.trials["truth"].to_numpy()
    rows = []
    for rule in rules:
        m0, m1 = a.fused[rule], b.fused[rule]
        d0, c0 = _decided_confidence(m0)
        d1, c1 = _decided_confidence(m1)
        change = np.abs(m1.to_dense() - m0.to_dense()).sum(axis=-1)
        rate = statistics.paired_difference(
            (d1 == truth).astype(float),
            (d0 == truth).astype(float),
            n_boot=n_boot,
            seed=seed,
            level=level,
        )
        b0 = calibration.brier_score(m0.pignistic(if_empty="uniform"), truth)
        b1 = calibration.brier_score(m1.pignistic(if_empty="uniform"), truth)
        brier = statistics.paired_difference(b1, b0, n_boot=n_boot, seed=seed, level=level)
        rows.append(
            {
                "space": space,
                "rule": rule,
                "without": set_label(base),
                "with": set_label(with_copy),
                "n": int(truth.size),
                "n_changed": int((d0 != d1).sum()),
                "max_change": float(change.max(initial=0.0)),
                "confidence_without": float(np.nanmean(c0)),
                "confidence_with": float(np.nanmean(c1)),
                "rate_without": rate.rate_b,
                "rate_with": rate.rate_a,
                "value": rate.value,
                "ci_low": rate.ci_low,
                "ci_high": rate.ci_high,
                "brier_without": brier.rate_b,
                "brier_with": brier.rate_a,
                "brier_change": brier.value,
                "brier_low": brier.ci_low,
                "brier_high": brier.ci_high,
            }
        )
    return pd.DataFrame(rows)


# -- distinctness -----------------------------------------------------------------------------


def yule_q(cells: np.ndarray) -> np.ndarray:
    """Yule's Q of 2 × 2 tables given as rows (p11, p10, p01, p00) (counts or proportions).

    Q = (p11·p00 − p10·p01) / (p11·p00 + p10·p01): 0 for independent outcomes, +1 when one
    camera is wrong only when the other is, −1 when they are never wrong together; NaN when
    the denominator is 0.

    Examples
    --------
    >>> float(yule_q(np.array([40, 10, 10, 40.0])))
    0.8823529411764706
    """
    c = np.asarray(cells, dtype=np.float64)
    if c.ndim == 0 or c.shape[-1] != 4:
        raise ValueError(
            f"cells: expected rows (p11, p10, p01, p00) of shape (..., 4), got {c.shape}"
        )
    if not np.all(np.isfinite(c)) or (c < 0).any():
        raise ValueError("cells: expected finite counts or proportions ≥ 0")
    num = c[..., 0] * c[..., 3] - c[..., 1] * c[..., 2]
    den = c[..., 0] * c[..., 3] + c[..., 1] * c[..., 2]
    return np.divide(num, den, out=np.full(num.shape, np.nan), where=den > 0)


def _shared(means: np.ndarray) -> np.ndarray:
    return np.divide(
        means[:, 0], means[:, 1], out=np.full(means.shape[0], np.nan), where=means[:, 1] > 0
    )


def distinctness(
    trials: pd.DataFrame,
    cameras: Sequence[str],
    *,
    by: Sequence[str] = ("colour", "lighting"),
    n_boot: int = 1000,
    seed: int = 0,
    level: float = 0.95,
) -> pd.DataFrame:
    """How dependent the cameras' errors are: every pair, per colour and per condition.

    A camera is right when its own max-BetP decision is the true colour; a no-decision is
    wrong (docs/design.md §4.30).

    Parameters
    ----------
    trials : DataFrame
        A trials table with ``truth`` (colour index), one decision column per camera and the
        condition columns (:func:`decision_table`,
        :func:`nao_fusion.studies.colour_fusion.compare_camera_sets`).
    cameras : sequence of str
        Every pair of them is measured.
    by : sequence of str
        ``"colour"`` (the true colour) and/or condition columns of ``trials``.
    n_boot, seed, level
        Bootstrap over the balls of each group (same seed for every group).

    Returns
    -------
    DataFrame
        One row per (pair, grouping, group) — ``group`` ``"all"`` once per grouping:
        ``pair`` (``"nao–ip"``), ``by``, ``group``, ``n``, ``error_a``, ``error_b``,
        ``both_wrong``, ``independent`` (error_a · error_b, what independence would give),
        ``shared_wrong`` (same wrong colour / at least one wrong), ``shared_low``,
        ``shared_high``, ``yule_q``, ``q_low``, ``q_high``.
    """
    cams = list(cameras)
    if len(cams) < 2:
        raise ValueError(f"cameras: expected at least two cameras, got {cams}")
    need = ["truth", *cams, *[b for b in by if b != "colour"]]
    missing = [c for c in need if c not in trials.columns]
    if missing:
        raise ValueError(f"trials: missing column(s) {missing}")
    truth = trials["truth"].to_numpy()
    groups = {
        b: (
            np.array([colours.COLOURS[t] for t in truth], dtype=object)
            if b == "colour"
            else trials[b].astype(str).to_numpy(dtype=object)
        )
        for b in by
    }
    rows = []
    for a, b in combinations(cams, 2):
        da, db = trials[a].to_numpy(), trials[b].to_numpy()
        right_a, right_b = da == truth, db == truth
        same_wrong = (da == db) & ~right_a & (da >= 0)
        cells = np.stack(
            [right_a & right_b, right_a & ~right_b, ~right_a & right_b, ~right_a & ~right_b],
            axis=1,
        ).astype(float)
        shared = np.stack([same_wrong, ~(right_a & right_b)], axis=1).astype(float)
        for name, values in groups.items():
            order = ["all", *sorted(set(values), key=_group_order)]
            for g in order:
                sel = np.ones(truth.size, bool) if g == "all" else values == g
                c, s = cells[sel], shared[sel]
                p = c.mean(axis=0)
                q_low, q_high = statistics.bootstrap_statistic(
                    c, yule_q, n_boot=n_boot, seed=seed, level=level
                )
                s_low, s_high = statistics.bootstrap_statistic(
                    s, _shared, n_boot=n_boot, seed=seed, level=level
                )
                rows.append(
                    {
                        "pair": f"{a}–{b}",
                        "by": name,
                        "group": g,
                        "n": int(sel.sum()),
                        "error_a": float(p[2] + p[3]),
                        "error_b": float(p[1] + p[3]),
                        "both_wrong": float(p[3]),
                        "independent": float((p[2] + p[3]) * (p[1] + p[3])),
                        "shared_wrong": float(_shared(s.mean(axis=0)[None])[0]),
                        "shared_low": s_low,
                        "shared_high": s_high,
                        "yule_q": float(yule_q(p)),
                        "q_low": q_low,
                        "q_high": q_high,
                    }
                )
    return pd.DataFrame(rows)


def _group_order(value: str):
    """Colours in scale order, other groups as strings."""
    return (0, colours.COLOURS.index(value), "") if value in colours.COLOURS else (1, 0, value)


def gain_by_group(
    trials: pd.DataFrame,
    method: str,
    baseline: str,
    distinct: pd.DataFrame,
    cameras: Sequence[str],
    *,
    by: str = "colour",
    n_boot: int = 2000,
    seed: int = 0,
    level: float = 0.95,
) -> pd.DataFrame:
    """Rate(method) − rate(baseline) per group, beside the cameras' mean Yule's Q there.

    Parameters
    ----------
    trials : DataFrame
        A trials table holding both decision columns (:func:`decision_table`).
    method, baseline : str
        Decision columns, e.g. ``"nao+ip+webcam/normalized_cautious"`` and
        ``"nao+ip+webcam/dempster"``.
    distinct : DataFrame
        :func:`distinctness` of the same trials.
    cameras : sequence of str
        The camera set: its pairs' Q are averaged.
    by : str
        ``"colour"`` or a condition column (a grouping of ``distinct``).
    n_boot, seed, level
        Paired bootstrap per group.

    Returns
    -------
    DataFrame
        ``by``, ``group`` (``"all"`` first), ``mean_q`` (NaN where no pair's Q is defined),
        ``value``, ``ci_low``, ``ci_high``, ``n``, ``rate_a``, ``rate_b``.
    """
    pairs = {f"{a}–{b}" for a, b in combinations(list(cameras), 2)}
    d = distinct[(distinct["by"] == by) & distinct["pair"].isin(pairs)]
    if d.empty:
        raise ValueError(f"distinct: no rows for the pairs {sorted(pairs)} by {by!r}")
    mean_q = d.groupby("group", sort=False)["yule_q"].mean()
    labels = (
        np.array([colours.COLOURS[t] for t in trials["truth"]], dtype=object)
        if by == "colour"
        else trials[by].astype(str).to_numpy(dtype=object)
    )
    ok = correct_table(trials, [method, baseline]).to_numpy()
    rows = []
    for g in mean_q.index:
        sel = np.ones(len(trials), bool) if g == "all" else labels == g
        diff = statistics.paired_difference(
            ok[sel, 0], ok[sel, 1], n_boot=n_boot, seed=seed, level=level
        )
        rows.append({"by": by, "group": g, "mean_q": float(mean_q[g]), **diff.as_dict()})
    return pd.DataFrame(rows)


# -- claims -----------------------------------------------------------------------------------

_SOURCE = "§3.3.1 (Dempster's rule; dependent sources not discussed): our question"


def _rate_claim(trials, cid, statement, better, worse, condition, n_boot, seed) -> dict:
    d = paired_difference(trials, better, worse, n_boot=n_boot, seed=seed)
    return claim(
        cid,
        3,
        "question",
        statement,
        _SOURCE,
        f"rate({better}) - rate({worse})",
        d["value"],
        d["ci_low"],
        d["ci_high"],
        d["n"],
        condition=condition,
        measured=f"{better}={d['rate_a']:.3f}; {worse}={d['rate_b']:.3f}",
    )


def _brier_claim(fusions, cid, statement, cameras, condition, n_boot, seed) -> dict:
    table = brier_table(fusions)
    worse, better = f"{cameras}/dempster", f"{cameras}/normalized_cautious"
    d = statistics.paired_difference(
        table[worse].to_numpy(), table[better].to_numpy(), n_boot=n_boot, seed=seed
    )
    return claim(
        cid,
        3,
        "question",
        statement,
        _SOURCE,
        f"brier({worse}) - brier({better})",
        d.value,
        d.ci_low,
        d.ci_high,
        d.n,
        condition=condition,
        measured=f"brier {worse}={d.rate_a:.3f}; brier {better}={d.rate_b:.3f}",
    )


def claims(
    obs: pd.DataFrame,
    eps: float,
    *,
    spaces: Sequence[str] = ("hsv", "lab"),
    two: Sequence[str] = ("nao", "ip"),
    three: Sequence[str] = ("nao", "ip", "webcam"),
    n_boot: int = 2000,
    seed: int = 0,
) -> list[dict]:
    """The questions of notebook 09 as claims of kind ``question``, per colour space.

    Every value is a paired difference on the test balls with its bootstrap interval and the
    verdict of :func:`nao_fusion.evaluation.claims.claim` (docs/design.md §4.19); discounts
    learned on the calibration split only.

    * ``nd_cautious_beats_dempster`` — with the reliable-rate discount (the thesis's
      pipeline, §4.7), the normalised cautious rule recognises more balls than Dempster's,
      three cameras;
    * ``nd_cautious_three_beat_two`` — with the cautious rule, three cameras do better than
      two (§3.3.3's question, asked of a rule for dependent sources);
    * ``nd_cautious_brier`` — the cautious rule's fused BetP has a lower Brier score than
      Dempster's (reliable-rate discount, three cameras);
    * ``nd_cautious_brier_plain`` — the same with the lightly discounted masses of the
      plain discount learned by the contour loss;
    * ``nd_cautious_lower_risk`` — deciding only the most confident half of the balls, the
      cautious rule's decisions are wrong less often than Dempster's (reliable-rate discount,
      three cameras);
    * ``nd_copy_lowers_dempster`` — adding an exact copy of the IP camera to {NAO, IP}
      lowers Dempster's recognition rate;
    * ``nd_contextual_beats_plain`` — Dempster's fusion of three cameras recognises more balls
      with contextually discounted masses than with plainly discounted ones (both learned).

    Returns
    -------
    list of dict
        Rows of the claims table (:data:`nao_fusion.evaluation.claims.CLAIM_COLUMNS`).
    """
    two, three = list(two), list(three)
    s2, s3 = set_label(two), set_label(three)
    rows = []
    for space in spaces:
        learned = learn_discounts(obs, space, eps)
        fused = {
            d: fuse_discounted(obs, [two, three], space, eps, learned=learned, discounting=d)
            for d in ("reliable-rate", "plain", "contextual")
        }
        trials = decision_table(fused["reliable-rate"], space)
        for d in ("plain", "contextual"):
            extra = decision_table(fused[d], space, prefix=f"{d}:")
            keep = ["trial", *[c for c in extra.columns if c.startswith(f"{d}:")]]
            trials = trials.merge(extra[keep], on="trial", validate="one_to_one")
        where = f"{space.upper()}, ε = {eps:g}, test split, discounts from the calibration split"
        reliable = f"{where}; reliable-rate discount"
        common = {"n_boot": n_boot, "seed": seed}
        rows.append(
            _rate_claim(
                trials,
                f"nd_cautious_beats_dempster_{space}",
                "The cautious rule recognises more balls than Dempster's on the correlated cameras",
                f"{s3}/normalized_cautious",
                f"{s3}/dempster",
                reliable,
                **common,
            )
        )
        rows.append(
            _rate_claim(
                trials,
                f"nd_cautious_three_beat_two_{space}",
                "With the cautious rule, three cameras do better than two",
                f"{s3}/normalized_cautious",
                f"{s2}/normalized_cautious",
                reliable,
                **common,
            )
        )
        rows.append(
            _brier_claim(
                fused["reliable-rate"],
                f"nd_cautious_brier_{space}",
                "The cautious rule's fused BetP scores better (lower Brier score) than Dempster's",
                s3,
                reliable,
                **common,
            )
        )
        rows.append(
            _brier_claim(
                fused["plain"],
                f"nd_cautious_brier_plain_{space}",
                "With lightly discounted cameras, the cautious rule's BetP scores better than "
                "Dempster's",
                s3,
                f"{where}; plain discount learned by the contour loss",
                **common,
            )
        )
        risk = risk_difference(
            fused["reliable-rate"][(space, s3)], "dempster", "normalized_cautious", **common
        )
        rows.append(
            claim(
                f"nd_cautious_lower_risk_{space}",
                3,
                "question",
                "Deciding only its most confident half, the cautious rule is wrong less often "
                "than Dempster's",
                _SOURCE,
                f"risk({s3}/dempster) - risk({s3}/normalized_cautious) at coverage 0.5",
                risk.value,
                risk.ci_low,
                risk.ci_high,
                risk.n,
                condition=reliable,
                measured=f"risk dempster={risk.rate_a:.3f}; risk cautious={risk.rate_b:.3f}",
            )
        )
        copy = copy_test(
            obs, space, eps, base=two, copy_of="ip", rules=["dempster"], **common
        ).iloc[0]
        rows.append(
            claim(
                f"nd_copy_lowers_dempster_{space}",
                3,
                "question",
                "An exact copy of a camera lowers Dempster's recognition rate",
                _SOURCE,
                f"rate({copy['without']}/dempster) - rate({copy['with']}/dempster)",
                -copy["value"],
                -copy["ci_high"],
                -copy["ci_low"],
                copy["n"],
                condition=reliable,
                measured=f"without={copy['rate_without']:.3f}; with={copy['rate_with']:.3f}; "
                f"decisions changed={int(copy['n_changed'])}",
            )
        )
        rows.append(
            _rate_claim(
                trials,
                f"nd_contextual_beats_plain_{space}",
                "Contextual discounting beats plain discounting (both learned) under "
                "Dempster's rule",
                f"contextual:{s3}/dempster",
                f"plain:{s3}/dempster",
                f"{where}; discounts learned by the contour loss",
                **common,
            )
        )
    return rows
