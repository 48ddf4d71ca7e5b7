"""Chapter 3's combination rules compared where they can differ.

Dempster's and Yager's rules always take the same maximum-BetP decision: with the same
discounted masses and conflict k, BetP_Yager = (1 − k)·BetP_Dempster + k/|Ω|, an increasing
function of the same numbers (``tests/test_belief_decisions.py`` proves it as a property).
The same holds for the max-belief and max-plausibility decisions: on singletons
bel_Yager = (1 − k)·bel_Dempster and pl_Yager = (1 − k)·pl_Dempster + k.
A table of their max-BetP accuracies therefore shows one number twice. What does differ, and
what this module measures for each camera set, colour space and rule:

* :func:`risk_coverage_by_rule` — decide only when the decided colour's fused BetP reaches τ:
  coverage and selective risk per τ (Yager's BetP is pulled towards 1/|Ω| by k, so it abstains
  more at the same τ);
* :func:`calibration_by_rule` — is that BetP the frequency of being right? Expected calibration
  error and the reliability-diagram bins;
* :func:`conflict_warning` — how well the conflict k before combination ranks the fused errors
  above the right decisions (AUROC), per rule;
* :func:`set_rates_by_rule` — the fused mass read as a set-valued decision
  (:func:`nao_fusion.core.belief.decide_set`, interval dominance): certain / hesitation /
  ignorance, with gross and reliable rates and coverage, beside each camera's own ε decision —
  the ground of the thesis's §1.3 claim that fusion reduces uncertain and imprecise cases.

Thesis: not available (the thesis scores the max-BetP decision only); these comparisons are our
extension (docs/design.md §4.20).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from nao_fusion.core import belief, colours, threshold
from nao_fusion.evaluation import calibration, rates, statistics
from nao_fusion.studies.colour_fusion import FusedTrials, fused_masses, set_label

__all__ = [
    "CRITERIA",
    "RULES",
    "calibration_by_rule",
    "camera_outputs",
    "camera_set_outcomes",
    "conflict_warning",
    "decision_confidence",
    "decision_criteria_by_rule",
    "decision_differences",
    "distinct_rule_methods",
    "fuse_camera_sets",
    "risk_at_coverage",
    "risk_coverage_by_rule",
    "set_rates_by_rule",
]

#: The rules compared: the thesis's three (§3.3.1–3.3.2).
RULES: tuple[str, ...] = ("dempster", "yager", "florea")

#: Point decisions of a fused mass compared by :func:`decision_criteria_by_rule`: the thesis's
#: maximum BetP, and maximum belief / plausibility of a singleton (:func:`belief.decide`).
CRITERIA: tuple[str, ...] = ("pignistic", "belief", "plausibility")


def decision_confidence(m: belief.MassFunction) -> tuple[np.ndarray, np.ndarray]:
    """The max-BetP decision of each mass and the BetP of the decided colour.

    Returns
    -------
    (decision, confidence) : two ndarrays of shape = batch shape
        ``decision`` is a colour index, −1 where the maximum is tied (no decision, as in
        :func:`nao_fusion.studies.colour_fusion.fuse`); ``confidence`` is its BetP, −1 where
        there is no decision (so that no rejection threshold τ ≥ 0 ever decides it).
    """
    decision = np.asarray(belief.decide(m, "pignistic", ties="reject"))
    betp = m.pignistic(if_empty="uniform")
    top = np.take_along_axis(betp, np.maximum(decision, 0)[..., None], axis=-1)[..., 0]
    return decision, np.where(decision >= 0, top, -1.0)


def fuse_camera_sets(
    obs: pd.DataFrame,
    camera_sets: Sequence[Sequence[str]],
    spaces: Sequence[str],
    eps: float,
    *,
    rules: Sequence[str] = RULES,
    split: str = "test",
) -> dict[tuple[str, str], FusedTrials]:
    """:func:`~nao_fusion.studies.colour_fusion.fused_masses` for every (space, camera set).

    Reliabilities are each camera's on the calibration split, in that space, at ``eps``.

    Returns
    -------
    dict
        ``(space, set label)`` → :class:`~nao_fusion.studies.colour_fusion.FusedTrials`.
    """
    if not camera_sets:
        raise ValueError("camera_sets: expected at least one camera set")
    return {
        (space, set_label(cams)): fused_masses(obs, cams, space, eps, rules=rules, split=split)
        for space in spaces
        for cams in camera_sets
    }


def decision_differences(
    trials: pd.DataFrame,
    camera_sets: Sequence[Sequence[str]],
    rules: Sequence[str],
    *,
    reference: str = "dempster",
) -> pd.DataFrame:
    """How many max-BetP decisions each rule takes differently from ``reference``.

    Parameters
    ----------
    trials : DataFrame
        :func:`nao_fusion.studies.colour_fusion.compare_camera_sets` output (decision columns
        ``"<set>/<rule>"``).
    camera_sets : sequence of sequence of str
        The camera sets to look at.
    rules : sequence of str
        Rules to compare with ``reference`` (``reference`` itself is skipped).
    reference : str
        The rule every other is compared with (default Dempster's, the thesis's).

    Returns
    -------
    DataFrame
        ``cameras``, ``rule``, ``reference``, ``n_differ`` (trials whose decisions differ),
        ``n`` (trials), ``method`` and ``reference_method`` (the decision columns).
    """
    if not isinstance(trials, pd.DataFrame):
        raise TypeError(f"trials: expected a pandas DataFrame, got {type(trials).__name__}")
    if not camera_sets:
        raise ValueError("camera_sets: expected at least one camera set")
    rows = []
    for cams in camera_sets:
        label = set_label(cams)
        ref = f"{label}/{reference}"
        for rule in rules:
            if rule == reference:
                continue
            col = f"{label}/{rule}"
            missing = [c for c in (ref, col) if c not in trials.columns]
            if missing:
                raise ValueError(f"trials: no decision column(s) {missing}")
            n_differ = int((trials[col].to_numpy() != trials[ref].to_numpy()).sum())
            rows.append(
                {
                    "cameras": label,
                    "rule": rule,
                    "reference": reference,
                    "n_differ": n_differ,
                    "n": len(trials),
                    "method": col,
                    "reference_method": ref,
                }
            )
    return pd.DataFrame(rows)


def distinct_rule_methods(
    differences: pd.DataFrame, *, merge: Sequence[str] | None = None
) -> dict[str, str | None]:
    """Decision columns renamed so that rules taking the same decisions are shown once.

    A rule that never decides differently from the reference (Yager's with Dempster's, by
    theorem) is merged into the reference's column: ``"nao+ip/dempster"`` becomes
    ``"nao+ip/dempster = yager"`` and ``"nao+ip/yager"`` maps to None (drop it). A rule that
    differs in at least one decision keeps its own column.

    Parameters
    ----------
    differences : DataFrame
        :func:`decision_differences` output.
    merge : sequence of str, optional
        The rules whose names join the reference's when they agree (e.g. ``["yager"]``, the
        rule that agrees by theorem, so that the name is the same in every colour space);
        another rule that agrees is dropped without being named. Default: every rule that
        agrees is named.

    Returns
    -------
    dict
        Decision column → its display name, or None for a column to drop.
    """
    need = ["rule", "n_differ", "method", "reference_method"]
    if not isinstance(differences, pd.DataFrame) or set(need) - set(differences.columns):
        raise ValueError(f"differences: expected a decision_differences table (columns {need})")
    out: dict[str, str | None] = {}
    for ref, g in differences.groupby("reference_method", sort=False):
        same = g[g["n_differ"] == 0]
        named = same["rule"] if merge is None else same.loc[same["rule"].isin(merge), "rule"]
        out[ref] = " = ".join([ref, *named])
        out |= dict.fromkeys(same["method"])
        out |= {m: m for m in g.loc[g["n_differ"] > 0, "method"]}
    return out


def decision_criteria_by_rule(
    fusions: dict[tuple[str, str], FusedTrials],
    *,
    criteria: Sequence[str] = CRITERIA,
    reference: str = "dempster",
    n_boot: int = 2000,
    seed: int = 0,
    level: float = 0.95,
) -> pd.DataFrame:
    """Each rule's point decision under each criterion: its rate, and where it departs.

    Dempster's and Yager's rules agree under all three criteria by theorem (module
    docstring), so their rows are identical and say nothing new; what can differ is Florea's
    rule (its mass moves to unions that contain the disagreeing colours) and the criterion
    itself (max bel favours colours with mass on the singleton alone, max pl the colours no
    camera excluded). Ties are no decision (:func:`belief.decide`, ``ties="reject"``).
    Thesis: the max-BetP decision only (§3.3.1); the other criteria are our extension
    (docs/design.md §4.20).

    Parameters
    ----------
    fusions : dict
        From :func:`fuse_camera_sets`; must hold ``reference`` among its rules.
    criteria : sequence of str
        Criteria of :func:`nao_fusion.core.belief.decide`.
    reference : str
        The rule whose decisions the others are counted against, criterion by criterion.
    n_boot, seed, level
        Percentile bootstrap of each rate (:func:`nao_fusion.evaluation.statistics.bootstrap_interval`).

    Returns
    -------
    DataFrame
        ``space``, ``cameras``, ``rule``, ``criterion``, ``rate`` (decision = truth),
        ``ci_low``, ``ci_high``, ``no_decision`` (share of ties), ``n_differ_reference``
        (trials where the decision differs from ``reference``'s under the same criterion),
        ``n_differ_pignistic`` (differs from the same rule's max-BetP decision), ``n``.
    """
    bad = [c for c in criteria if c not in CRITERIA]
    if bad or not criteria:
        raise ValueError(f"criteria: expected a non-empty subset of {CRITERIA}, got {criteria!r}")
    rows = []
    for (space, cameras), fused in fusions.items():
        if reference not in fused.fused:
            raise ValueError(
                f"reference: rule {reference!r} not among the fused rules {sorted(fused.fused)}"
            )
        truth = fused.trials["truth"].to_numpy()
        decisions = {
            (rule, c): np.asarray(belief.decide(m, c, ties="reject"))
            for rule, m in fused.fused.items()
            for c in dict.fromkeys(("pignistic", *criteria))
        }
        names = [(rule, c) for rule in fused.fused for c in criteria]
        correct = np.column_stack([decisions[k] == truth for k in names]).astype(float)
        low, high = statistics.bootstrap_interval(correct, n_boot=n_boot, seed=seed, level=level)
        for j, (rule, c) in enumerate(names):
            d = decisions[(rule, c)]
            rows.append(
                {
                    "space": space,
                    "cameras": cameras,
                    "rule": rule,
                    "criterion": c,
                    "rate": float(correct[:, j].mean()),
                    "ci_low": float(low[j]),
                    "ci_high": float(high[j]),
                    "no_decision": float((d < 0).mean()),
                    "n_differ_reference": int((d != decisions[(reference, c)]).sum()),
                    "n_differ_pignistic": int((d != decisions[(rule, "pignistic")]).sum()),
                    "n": int(truth.size),
                }
            )
    return pd.DataFrame(rows)


def _each_rule(fusions: dict[tuple[str, str], FusedTrials]):
    for (space, cameras), fused in fusions.items():
        truth = fused.trials["truth"].to_numpy()
        for rule, m in fused.fused.items():
            decision, confidence = decision_confidence(m)
            yield space, cameras, rule, fused, truth, decision, confidence


def risk_coverage_by_rule(
    fusions: dict[tuple[str, str], FusedTrials], taus: Sequence[float] | None = None
) -> pd.DataFrame:
    """Risk–coverage of each rule: decide only where the decided colour's BetP ≥ τ.

    Parameters
    ----------
    fusions : dict
        From :func:`fuse_camera_sets`.
    taus : sequence of float, optional
        Rejection thresholds (default 0, 0.05, …, 1).

    Returns
    -------
    DataFrame
        ``space``, ``cameras``, ``rule``, ``tau``, ``coverage``, ``risk``, ``n_decided``,
        ``n``.
    """
    parts = []
    for space, cameras, rule, _, truth, decision, confidence in _each_rule(fusions):
        curve = calibration.risk_coverage(confidence, decision == truth, taus)
        parts.append(curve.assign(space=space, cameras=cameras, rule=rule))
    out = pd.concat(parts, ignore_index=True)
    return out[["space", "cameras", "rule", "tau", "coverage", "risk", "n_decided", "n"]]


def risk_at_coverage(
    curves: pd.DataFrame, space: str, cameras: str, rule: str, coverage: float = 0.5
) -> float:
    """Selective risk of one rule's curve at a given coverage, linearly interpolated.

    Compares rules at the **same coverage** rather than the same τ (Yager's BetP is pulled
    towards 1/|Ω|, so at one τ it decides less often by construction).

    Parameters
    ----------
    curves : DataFrame
        From :func:`risk_coverage_by_rule`.
    space, cameras, rule : str
        The curve.
    coverage : float
        Fraction of trials decided, in [0, 1].
    """
    if not 0.0 <= coverage <= 1.0:
        raise ValueError(f"coverage: expected a number in [0, 1], got {coverage!r}")
    g = curves[(curves["space"] == space) & (curves["cameras"] == cameras)]
    g = g[(g["rule"] == rule) & g["risk"].notna()].sort_values("coverage")
    if g.empty:
        raise ValueError(f"curves: no decided points for {space}, {cameras}, {rule}")
    return float(np.interp(coverage, g["coverage"], g["risk"]))


def calibration_by_rule(
    fusions: dict[tuple[str, str], FusedTrials], n_bins: int = 10
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Expected calibration error of each rule's decided BetP, and the diagram's bins.

    Only decided trials count (a tie has no decided colour to be calibrated).

    Returns
    -------
    (summary, bins) : two DataFrames
        ``summary``: ``space``, ``cameras``, ``rule``, ``ece``, ``accuracy``, ``confidence``
        (means over decided trials), ``n``. ``bins``: ``space``, ``cameras``, ``rule`` and the
        columns of :func:`nao_fusion.evaluation.calibration.calibration_table`.
    """
    rows, bins = [], []
    for space, cameras, rule, _, truth, decision, confidence in _each_rule(fusions):
        decided = decision >= 0
        correct = decision[decided] == truth[decided]
        conf = confidence[decided]
        key = {"space": space, "cameras": cameras, "rule": rule}
        rows.append(
            {
                **key,
                "ece": calibration.expected_calibration_error(conf, correct, n_bins),
                "accuracy": float(correct.mean()),
                "confidence": float(conf.mean()),
                "n": int(decided.sum()),
            }
        )
        bins.append(calibration.calibration_table(conf, correct, n_bins).assign(**key))
    bin_table = pd.concat(bins, ignore_index=True)
    front = ["space", "cameras", "rule"]
    return pd.DataFrame(rows), bin_table[front + [c for c in bin_table if c not in front]]


def conflict_warning(fusions: dict[tuple[str, str], FusedTrials]) -> pd.DataFrame:
    """How well the conflict k predicts a wrong fused decision (AUROC), per rule.

    A wrong decision is a decided colour that is not the truth, or no decision at all.

    Returns
    -------
    DataFrame
        ``space``, ``cameras``, ``rule``, ``auroc``, ``n_wrong``, ``n``, ``mean_conflict``.
    """
    rows = []
    for space, cameras, rule, fused, truth, decision, _ in _each_rule(fusions):
        wrong = decision != truth
        rows.append(
            {
                "space": space,
                "cameras": cameras,
                "rule": rule,
                "auroc": calibration.auroc(fused.conflict, wrong),
                "n_wrong": int(wrong.sum()),
                "n": int(wrong.size),
                "mean_conflict": float(fused.conflict.mean()),
            }
        )
    return pd.DataFrame(rows)


def _mean_rows(indicators: pd.DataFrame, key: dict, n_boot: int, seed: int, level: float):
    values = indicators.to_numpy(dtype=float)
    mean = statistics.nanmean_columns(values)
    low, high = statistics.bootstrap_interval(values, n_boot=n_boot, seed=seed, level=level)
    counted = (~np.isnan(values)).sum(axis=0)
    return [
        {
            **key,
            "metric": m,
            "value": mean[j],
            "ci_low": low[j],
            "ci_high": high[j],
            "n": int(counted[j]),
        }
        for j, m in enumerate(indicators.columns)
    ]


def camera_set_outcomes(y: np.ndarray, truth: np.ndarray, eps: float) -> pd.DataFrame:
    """One camera's ε decision read as a set-valued decision, trial by trial.

    Parameters
    ----------
    y : ndarray, shape (T,)
        The camera's Sugeno outputs (NaN = no colour).
    truth : ndarray of int, shape (T,)
        True colour indices.
    eps : float
        The threshold ε.

    Returns
    -------
    DataFrame
        The columns of :data:`nao_fusion.evaluation.rates.SET_METRICS` (0/1; selective risk
        NaN where not certain): the certain {k} or the hesitation {k, k'}, never ignorance.
    """
    o = threshold.outcomes(y, truth, eps)
    return pd.DataFrame(
        {
            "gross": o["gross"],
            "reliable": o["reliable"],
            "error": o["error"],
            "coverage": o["coverage"],
            "hesitation": o["hesitation"],
            "ignorance": 0.0,  # one camera's ε decision is at most a pair
            "no_decision": o["no_colour"],
            "selective_risk": o["selective_risk"],
        }
    )[list(rates.SET_METRICS)]


def camera_outputs(obs: pd.DataFrame, camera: str, space: str, trials) -> np.ndarray:
    """The Sugeno outputs ``y_<space>`` of one camera for the given trials, in their order."""
    ycol = f"y_{space}"
    sub = obs[obs["camera"] == camera]
    if sub.empty:
        raise ValueError(f"camera: no observations of {camera!r}")
    return sub.set_index("trial")[ycol].reindex(np.asarray(trials)).to_numpy(dtype=float)


def set_rates_by_rule(
    fusions: dict[tuple[str, str], FusedTrials],
    obs: pd.DataFrame,
    eps: float,
    *,
    n_boot: int = 1000,
    seed: int = 0,
    level: float = 0.95,
) -> pd.DataFrame:
    """Set-valued rates of each fused mass, and of each camera's own ε decision, on the same trials.

    The fused decision is the interval-dominance set of the fused mass
    (:func:`nao_fusion.core.belief.decide_set`); each camera alone is its ε decision
    (:func:`nao_fusion.core.threshold.decide`: certain {k} or the hesitation {k, k'}), so that
    both are read with one vocabulary (docs/glossary.md): gross, reliable, error, coverage
    (= certain), hesitation, ignorance, no decision, selective risk.

    Parameters
    ----------
    fusions : dict
        From :func:`fuse_camera_sets`.
    obs : DataFrame
        The observations the fusions were made from (for each camera's own y).
    eps : float
        The ε of the fusions (each camera's ε decision uses it too).
    n_boot, seed, level
        Bootstrap of every rate over the trials.

    Returns
    -------
    DataFrame (tidy)
        ``space``, ``cameras``, ``rule`` (a rule, or ``"alone:<camera>"``), ``metric``,
        ``value``, ``ci_low``, ``ci_high``, ``n``.
    """
    threshold.check_eps(eps)
    rows = []
    n_labels = len(colours.COLOURS)
    for (space, cameras), fused in fusions.items():
        truth = fused.trials["truth"].to_numpy()
        for rule, m in fused.fused.items():
            sets = np.atleast_1d(np.asarray(belief.decide_set(m)))
            outcome = rates.set_outcomes(sets, truth, n_labels)
            key = {"space": space, "cameras": cameras, "rule": rule}
            rows += _mean_rows(outcome, key, n_boot, seed, level)
        for cam in fused.cameras:
            y = camera_outputs(obs, cam, space, fused.trials["trial"])
            key = {"space": space, "cameras": cameras, "rule": f"alone:{cam}"}
            rows += _mean_rows(camera_set_outcomes(y, truth, eps), key, n_boot, seed, level)
    return pd.DataFrame(rows)
