"""The claims of chapters 2–3 put to the test, and the ε trade-off they rest on.

Thesis §1.3 (quoted in docs/thesis.md) states that a single camera is unreliable ("a totally
incorrect result … or it hesitates"), that ε trades certainty against reliability ("if we want
that the decisions are more certain, we may decrease the reliability"), that fusion "reduces
the case of uncertainty and imprecision" and that multi-camera results "are better than the
results of each individual camera in average". :func:`claims_chapter2_3` measures each on the
test split with a paired bootstrap interval and a verdict that can go either way
(:func:`nao_fusion.evaluation.claims.claim`); "three cameras beat two" is our question
(§3.3.3 is a title only).

What is not a claim: that coverage rises and gross detection falls with ε. The certain
decision {k} always lies inside the hesitation pair {k, k'}, so both move that way trial by
trial, by construction (a property test, ``tests/test_threshold_properties.py``). The
thesis's "reliability" of a certain decision is tested instead as its *precision*: the share
of certain decisions that are right, which a larger ε may or may not lower.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from nao_fusion.core import belief, colours, threshold
from nao_fusion.evaluation import claims, rates, statistics
from nao_fusion.studies.colour_fusion import (
    compare_camera_sets,
    fused_masses,
    paired_difference,
    set_label,
)
from nao_fusion.studies.colour_observations import (
    check_observations,
    check_space,
    check_split,
    single_camera_rates,
)
from nao_fusion.studies.eps_selection import (
    DEFAULT_GRID,
    rates_against_eps,
    select_eps,
    trials_at_selected_eps,
)
from nao_fusion.studies.rule_comparison import camera_outputs, camera_set_outcomes

__all__ = [
    "CLAIMS_CH2_3",
    "certain_precision_change",
    "claims_at_selected_eps",
    "claims_chapter2_3",
    "eps_tradeoff",
]

#: Claims of chapters 2–3 tested by :func:`claims_chapter2_3`: id stem → (kind, statement,
#: source). A ``thesis`` claim's source is a section docs/thesis.md quotes.
CLAIMS_CH2_3 = {
    "single_unreliable": (
        "thesis",
        "With a single camera the robot sometimes names a wrong colour or hesitates",
        "§1.3",
    ),
    "eps_precision": (
        "thesis",
        "More certain decisions (a larger eps) are less reliable: fewer of them are right",
        "§1.3, Résumé",
    ),
    "fusion_less_uncertain": (
        "thesis",
        "Fusing cameras reduces the uncertain and imprecise decisions of each camera",
        "§1.1, §1.3",
    ),
    "two_beat_single": (
        "thesis",
        "Fusing two cameras beats each single camera on average",
        "§1.3",
    ),
    "three_beat_single": (
        "thesis",
        "Fusing three cameras beats each single camera on average",
        "§1.3",
    ),
    "three_beat_two": (
        "question",
        "Three cameras do better than two",
        "§3.3.3 (title only): our question",
    ),
    "two_beat_single_tuned_eps": (
        "thesis",
        "Fusing two cameras beats each single camera, the fusion at the eps chosen on the "
        "calibration split",
        "§1.3",
    ),
    "three_beat_two_tuned_eps": (
        "question",
        "Three cameras do better than two, each set at the eps chosen on the calibration split",
        "§3.3.3 (title only): our question",
    ),
}


def _camera_outputs_at_two_eps(obs, space, camera, eps_low, eps_high, split):
    """One camera's outputs y and truths on a split, for a comparison of ``eps_low < eps_high``."""
    ycol = f"y_{check_space(space)}"
    check_observations(obs, ycol)
    if not eps_low < eps_high:
        raise ValueError(
            f"eps_low, eps_high: expected eps_low < eps_high, got {eps_low}, {eps_high}"
        )
    sub = obs[(obs["split"] == check_split(split)) & (obs["camera"] == camera)]
    if sub.empty:
        raise ValueError(f"camera: no {split!r} rows for camera {camera!r}")
    return sub[ycol].to_numpy(), sub["truth"].to_numpy()


def eps_tradeoff(
    obs: pd.DataFrame,
    space: str,
    camera: str,
    eps_low: float,
    eps_high: float,
    *,
    metrics: Sequence[str] = ("coverage", "gross", "reliable", "error"),
    split: str = "test",
    n_boot: int = 2000,
    seed: int = 0,
    ci: float = 0.95,
) -> pd.DataFrame:
    """How the rates of one camera move from ``eps_low`` to ``eps_high`` on the same trials.

    Thesis §2.5.1: ε trades certainty for reliability (docs/thesis.md); the values of
    ε tested are not available. Each trial is scored at both thresholds
    (:func:`nao_fusion.core.threshold.outcomes`) and the change ``rate(eps_high) − rate(eps_low)``
    gets a paired percentile bootstrap interval over trials.

    Returns
    -------
    DataFrame
        One row per metric: ``metric``, ``eps_low``, ``eps_high``, ``rate_low``,
        ``rate_high``, ``change``, ``ci_low``, ``ci_high``, ``n``.
    """
    bad = [m for m in metrics if m not in threshold.METRICS or m == "selective_risk"]
    if bad:
        allowed = [m for m in threshold.METRICS if m != "selective_risk"]
        raise ValueError(f"metrics: expected per-trial rates among {allowed}, got {bad}")
    y, truth = _camera_outputs_at_two_eps(obs, space, camera, eps_low, eps_high, split)
    low = threshold.outcomes(y, truth, eps_low)[list(metrics)].to_numpy()
    high = threshold.outcomes(y, truth, eps_high)[list(metrics)].to_numpy()
    diff = high - low
    lo, hi = statistics.bootstrap_interval(diff, n_boot=n_boot, seed=seed, level=ci)
    return pd.DataFrame(
        {
            "metric": list(metrics),
            "eps_low": float(eps_low),
            "eps_high": float(eps_high),
            "rate_low": low.mean(axis=0),
            "rate_high": high.mean(axis=0),
            "change": diff.mean(axis=0),
            "ci_low": lo,
            "ci_high": hi,
            "n": len(y),
        }
    )


def certain_precision_change(
    obs: pd.DataFrame,
    space: str,
    camera: str,
    eps_low: float,
    eps_high: float,
    *,
    split: str = "test",
    n_boot: int = 2000,
    seed: int = 0,
) -> statistics.PairedDifference:
    """Precision of certain decisions at ``eps_low`` minus at ``eps_high``, one camera.

    Precision = the share of certain decisions that name the true colour (1 − selective
    risk). Each trial counts at a threshold where its decision is certain; the trials are
    resampled together (:func:`nao_fusion.evaluation.statistics.conditional_difference`).
    Positive: the decisions that a larger ε makes certain are less often right — the thesis's
    "more certain, less reliable".
    """
    y, truth = _camera_outputs_at_two_eps(obs, space, camera, eps_low, eps_high, split)
    precision = [
        1.0 - threshold.outcomes(y, truth, e)["selective_risk"].to_numpy()
        for e in (eps_low, eps_high)
    ]
    return statistics.conditional_difference(*precision, n_boot=n_boot, seed=seed)


def _estimate(d: statistics.PairedDifference) -> tuple[float, float, float, int]:
    return d.value, d.ci_low, d.ci_high, d.n


def _uncertainty_difference(obs, cameras, space, eps, rule, n_boot, seed, reliability=None):
    """Per camera of the set: P(not certain | camera alone) − P(not certain | fused set)."""
    fused = fused_masses(obs, cameras, space, eps, rules=[rule], reliability=reliability)
    truth = fused.trials["truth"].to_numpy()
    sets = np.atleast_1d(np.asarray(belief.decide_set(fused.fused[rule])))
    fused_certain = rates.set_outcomes(sets, truth, len(colours.COLOURS))["coverage"]
    fused_uncertain = 1.0 - fused_certain.to_numpy()
    out = {}
    for cam in cameras:
        y = camera_outputs(obs, cam, space, fused.trials["trial"])
        alone_uncertain = 1.0 - camera_set_outcomes(y, truth, eps)["coverage"].to_numpy()
        out[cam] = statistics.paired_difference(
            alone_uncertain, fused_uncertain, n_boot=n_boot, seed=seed
        )
    return out


def _claim_row(key, space, metric, estimate, measured, *, condition, suffix="", floor=0.0):
    """One row of :data:`CLAIMS_CH2_3` claim ``key``; ``estimate``: (value, ci_low, ci_high, n)."""
    kind, text, source = CLAIMS_CH2_3[key]
    chapter = 2 if key.startswith(("single", "eps")) else 3
    value, low, high, n = estimate
    return claims.claim(
        f"ch{chapter}_{key}{suffix}_{space}",
        chapter,
        kind,
        text,
        source,
        metric,
        value,
        low,
        high,
        n,
        condition=condition,
        measured=measured,
        floor=floor,
    )


def claims_chapter2_3(
    obs: pd.DataFrame,
    eps: float = 0.25,
    *,
    eps_range: tuple[float, float] = (0.1, 0.4),
    two: Sequence[str] = ("nao", "ip"),
    three: Sequence[str] = ("nao", "ip", "webcam"),
    rule: str = "dempster",
    spaces: Sequence[str] = ("hsv", "lab"),
    unreliable_above: float = 0.1,
    n_boot: int = 2000,
    seed: int = 0,
    variant: str = "",
    variant_note: str = "",
    reliability: dict[str, pd.Series] | None = None,
) -> list[dict]:
    """The claims of chapters 2–3 put to the test on the test split (rows of ``claims.csv``).

    ``variant`` (e.g. ``"balls_rulebase"``) is appended to every claim id and
    ``variant_note`` to every condition, to test the same claims under another set-up (such
    as :func:`nao_fusion.studies.rule_base_calibration.calibrate_rule_base`) in the same
    ``claims.csv``. ``reliability`` (space → camera → discount reliability r) replaces the
    default reliabilities (each camera's reliable detection rate on the calibration split),
    e.g. with :func:`~nao_fusion.studies.rule_base_calibration.cross_fitted_discount_reliability`
    for a rule base fitted on that split.

    Per colour space (:data:`CLAIMS_CH2_3`):

    * ``single_unreliable``: 1 − reliable detection rate of the reference camera
      (``two[0]``, the NAO camera) at ``eps`` must exceed ``unreliable_above`` (the claim's
      floor). Thesis: no number; our choice of 0.1 ("more than one trial in ten is not a
      certain, correct colour"), because "sometimes" needs a stated floor to be testable.
    * ``eps_precision``: precision of the reference camera's certain decisions at
      ``eps_range[0]`` minus at ``eps_range[1]`` (:func:`certain_precision_change`).
      Thesis: ε values not available; our choice 0.1 → 0.4, well inside [0, 0.5].
    * ``fusion_less_uncertain``: for ``two`` and ``three``, per camera of the set, the rate
      of decisions that are not certain (hesitation, no colour) of the camera alone minus
      that of the fused mass read as a set-valued decision
      (:func:`nao_fusion.core.belief.decide_set`).
    * ``two_beat_single`` / ``three_beat_single``: ``rule`` on the set minus each of its
      cameras alone (max-BetP decision = the truth), paired bootstrap
      (:func:`~nao_fusion.studies.colour_fusion.paired_difference`);
      ``three_beat_two``: ``three`` minus ``two``.

    Returns
    -------
    list of dict
        Rows of :func:`nao_fusion.evaluation.claims.claim`.
    """
    rows: list[dict] = []
    ref = two[0]

    def row(*args, **kwargs):
        rows.append(_claim_row(*args, **kwargs))

    for space in spaces:
        cond = f"{space.upper()}, eps={eps:g}, test split"
        r_space = None if reliability is None else reliability[space]
        one = single_camera_rates(obs, space, eps, n_boot=n_boot, seed=seed)
        r = one[(one["camera"] == ref) & (one["colour"] == "all") & (one["metric"] == "reliable")]
        r = r.iloc[0]
        row(
            "single_unreliable",
            space,
            f"1 - reliable detection rate ({ref} camera)",
            (1 - r["value"], 1 - r["ci_high"], 1 - r["ci_low"], int(r["n"])),
            f"reliable detection rate {r['value']:.3f}; claim: above {unreliable_above:g}",
            condition=f"{cond}, {ref} camera",
            floor=unreliable_above,
        )

        lo_eps, hi_eps = eps_range
        p = certain_precision_change(obs, space, ref, lo_eps, hi_eps, n_boot=n_boot, seed=seed)
        row(
            "eps_precision",
            space,
            f"precision of certain decisions (eps={lo_eps:g}) - (eps={hi_eps:g})",
            _estimate(p),
            f"precision {p.rate_a:.3f} -> {p.rate_b:.3f}",
            condition=f"{space.upper()}, {ref} camera, eps {lo_eps:g} -> {hi_eps:g}, test split",
        )

        for cams in (two, three):
            label = set_label(cams)
            differences = _uncertainty_difference(
                obs, cams, space, eps, rule, n_boot, seed, r_space
            )
            for cam, d in differences.items():
                row(
                    "fusion_less_uncertain",
                    space,
                    f"uncertain({cam}) - uncertain({label}/{rule} set decision)",
                    _estimate(d),
                    f"not certain: {cam}={d.rate_a:.3f}, {label}/{rule}={d.rate_b:.3f}",
                    condition=cond,
                    suffix=f"_{label.replace('+', '_')}_{cam}",
                )

        trials = compare_camera_sets(
            obs, [list(two), list(three)], space, eps, rules=[rule], reliability=r_space
        )
        fused2, fused3 = f"{set_label(two)}/{rule}", f"{set_label(three)}/{rule}"
        for key, fused, cams in (
            ("two_beat_single", fused2, two),
            ("three_beat_single", fused3, three),
        ):
            for cam in cams:
                d = statistics.PairedDifference(
                    **paired_difference(trials, fused, cam, n_boot=n_boot, seed=seed)
                )
                row(
                    key,
                    space,
                    f"rate({fused}) - rate({cam})",
                    _estimate(d),
                    f"{fused}={d.rate_a:.3f}, {cam}={d.rate_b:.3f}",
                    condition=cond,
                    suffix=f"_{cam}",
                )
        d = statistics.PairedDifference(
            **paired_difference(trials, fused3, fused2, n_boot=n_boot, seed=seed)
        )
        row(
            "three_beat_two",
            space,
            f"rate({fused3}) - rate({fused2})",
            _estimate(d),
            f"{fused3}={d.rate_a:.3f}, {fused2}={d.rate_b:.3f}",
            condition=cond,
        )
    for r in rows:
        if variant:
            r["claim_id"] = f"{r['claim_id']}_{variant}"
        if variant_note:
            r["condition"] = f"{r['condition']}; {variant_note}"
    return rows


def _at_eps(method: str, eps_of: dict) -> str:
    """The ε of a method as the claims print it: a fused set's, or "any eps" for one camera."""
    return f"eps {eps_of[method]:g}" if "/" in method else "any eps"


def claims_at_selected_eps(
    obs: pd.DataFrame,
    *,
    grid: Sequence[float] = DEFAULT_GRID,
    two: Sequence[str] = ("nao", "ip"),
    three: Sequence[str] = ("nao", "ip", "webcam"),
    rule: str = "dempster",
    spaces: Sequence[str] = ("hsv", "lab"),
    n_boot: int = 2000,
    seed: int = 0,
) -> tuple[list[dict], pd.DataFrame]:
    """Claims "two beat one" and "three beat two" with each fused set at its calibrated ε.

    Each fused set's ε is chosen on the calibration split
    (:func:`nao_fusion.studies.eps_selection.select_eps`), then every method is scored on
    the test split at its own ε and compared ball by ball (paired bootstrap). A single
    camera's max-BetP decision is the colour constant nearest its output y whatever ε < 0.5
    (a property, ``tests/test_threshold_properties.py``), so only the fused sets' ε matters.

    Returns
    -------
    (rows, chosen)
        ``rows``: claims rows (:func:`nao_fusion.evaluation.claims.claim`) —
        ``two_beat_single_tuned_eps`` per camera of ``two`` and ``three_beat_two_tuned_eps``,
        per space. ``chosen``: :func:`~nao_fusion.studies.eps_selection.select_eps` for every
        space, one row per (space, method).
    """
    sets = [list(two), list(three)]
    fused2, fused3 = f"{set_label(two)}/{rule}", f"{set_label(three)}/{rule}"
    rows: list[dict] = []
    chosen_parts = []
    for space in spaces:
        chosen = select_eps(rates_against_eps(obs, space, sets, grid=grid, rules=[rule]))
        chosen_parts.append(chosen)
        eps_of = dict(zip(chosen["method"], chosen["eps"], strict=True))
        trials = trials_at_selected_eps(obs, space, sets, eps_of, rules=[rule])
        cond = (
            f"{space.upper()}, eps chosen on the calibration split "
            f"({fused2} {eps_of[fused2]:g}, {fused3} {eps_of[fused3]:g}), test split"
        )
        comparisons = [("two_beat_single_tuned_eps", fused2, cam, f"_{cam}") for cam in two]
        comparisons.append(("three_beat_two_tuned_eps", fused3, fused2, ""))
        for key, a, b, suffix in comparisons:
            d = statistics.PairedDifference(
                **paired_difference(trials, a, b, n_boot=n_boot, seed=seed)
            )
            rows.append(
                _claim_row(
                    key,
                    space,
                    f"rate({a}) - rate({b}), fused sets at their calibrated eps",
                    _estimate(d),
                    f"{a}={d.rate_a:.3f} ({_at_eps(a, eps_of)}), "
                    f"{b}={d.rate_b:.3f} ({_at_eps(b, eps_of)})",
                    condition=cond,
                    suffix=suffix,
                )
            )
    return rows, pd.concat(chosen_parts, ignore_index=True)
