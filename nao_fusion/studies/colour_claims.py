"""The claims of chapters 2–3 put to the test, and the ε trade-off they rest on.

Thesis §1.3, §2.5–2.6 and §3.3–3.4 claim that a single camera is unreliable, that a larger
threshold ε makes decisions more certain but less reliable, and that fusing two or three
cameras beats each camera alone. :func:`claims_chapter2_3` measures each claim on the test
split with a bootstrap interval (rows of ``claims.csv``,
:func:`nao_fusion.evaluation.claims.claim`); :func:`eps_tradeoff` is the paired ε comparison of
one camera.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import partial

import pandas as pd

from nao_fusion.core import threshold
from nao_fusion.evaluation import claims, statistics
from nao_fusion.studies.colour_fusion import compare_camera_sets, paired_difference, set_label
from nao_fusion.studies.colour_observations import (
    check_observations,
    check_space,
    check_split,
    single_camera_rates,
)

__all__ = ["CLAIMS_CH2_3", "claims_chapter2_3", "eps_tradeoff"]

#: Thesis claims of chapters 2–3 tested by :func:`claims_chapter2_3` (docs/thesis.md):
#: id stem → (claim, thesis source).
CLAIMS_CH2_3 = {
    "single_unreliable": (
        "With a single camera the robot sometimes names a wrong colour or hesitates",
        "§1.3, §2.5-2.6 (Tables 2.5-2.6)",
    ),
    "eps_certainty": (
        "A larger threshold eps makes the decisions more certain",
        "§2.5.1 (Figs 2.16-2.19, Table 2.4)",
    ),
    "eps_reliability": (
        "... and more certain decisions are less reliable",
        "§2.5.1 (Figs 2.16-2.19, Table 2.4)",
    ),
    "two_beat_single": (
        "Fusing two cameras beats each single camera on average",
        "§1.3, §3.4.2 (Tables 3.11-3.12)",
    ),
    "three_beat_single": (
        "Fusing three cameras beats each single camera on average",
        "§1.3, §3.4.2 (Tables 3.13-3.14)",
    ),
    "three_beat_two": (
        "Three cameras do better than two",
        "§3.3.3, §3.4.2 (Tables 3.11-3.14)",
    ),
}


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
    ycol = f"y_{check_space(space)}"
    check_observations(obs, ycol)
    if not eps_low < eps_high:
        raise ValueError(
            f"eps_low, eps_high: expected eps_low < eps_high, got {eps_low}, {eps_high}"
        )
    bad = [m for m in metrics if m not in threshold.METRICS or m == "selective_risk"]
    if bad:
        allowed = [m for m in threshold.METRICS if m != "selective_risk"]
        raise ValueError(f"metrics: expected per-trial rates among {allowed}, got {bad}")
    sub = obs[(obs["split"] == check_split(split)) & (obs["camera"] == camera)]
    if sub.empty:
        raise ValueError(f"camera: no {split!r} rows for camera {camera!r}")
    y, truth = sub[ycol].to_numpy(), sub["truth"].to_numpy()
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
            "n": len(sub),
        }
    )


def _claim_row(
    rows,
    space,
    cond,
    key,
    metric,
    value,
    lo,
    hi,
    n,
    measured,
    *,
    condition=None,
    holds=None,
    suffix="",
):
    """Append one :func:`~nao_fusion.evaluation.claims.claim` row of :data:`CLAIMS_CH2_3`."""
    text, source = CLAIMS_CH2_3[key]
    chapter = 2 if key.startswith(("single", "eps")) else 3
    rows.append(
        claims.claim(
            f"ch{chapter}_{key}{suffix}_{space}",
            chapter,
            text,
            source,
            metric,
            value,
            lo,
            hi,
            n,
            condition=cond if condition is None else condition,
            measured=measured,
            holds=holds,
        )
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
) -> list[dict]:
    """The claims of chapters 2–3 put to the test on the test split (rows of ``claims.csv``).

    ``variant`` (e.g. ``"balls_rulebase"``) is appended to every claim id and
    ``variant_note`` to every condition, to test the same claims under another set-up (such
    as :func:`nao_fusion.studies.rule_base_calibration.calibrate_rule_base`) in the same
    ``claims.csv``.

    Per colour space:

    * ``single_unreliable``: 1 − reliable detection rate of the reference camera
      (``two[0]``, the NAO camera) at ``eps``; holds if the lower bound of its bootstrap
      interval exceeds ``unreliable_above``. Thesis: no number; our choice of 0.1 ("more
      than one trial in ten is not a certain, correct colour"), because "sometimes wrong or
      hesitating" needs a stated floor to be testable.
    * ``eps_certainty`` / ``eps_reliability``: from ``eps_range[0]`` to ``eps_range[1]``
      coverage (certain decisions) must rise and gross detection (true colour inside the
      decision) must fall, paired over trials (:func:`eps_tradeoff`). Thesis: ε values not
      available; our choice 0.1 → 0.4, well inside [0, 0.5].
    * ``two_beat_single``: ``rule`` on ``two`` minus each of its cameras alone (one row per
      camera); ``three_beat_single`` the same for ``three``; ``three_beat_two``: ``three``
      minus ``two``. Recognition rate = max-pignistic decision equals the truth
      (docs/design.md), paired bootstrap (:func:`paired_difference`).

    A difference claim holds when its whole interval lies above 0
    (:func:`nao_fusion.evaluation.claims.claim`).

    Returns
    -------
    list of dict
        Rows of :func:`nao_fusion.evaluation.claims.claim`.
    """
    rows: list[dict] = []
    ref = two[0]
    for space in spaces:
        cond = f"{space.upper()}, eps={eps:g}, test split"

        row = partial(_claim_row, rows, space, cond)

        one = single_camera_rates(obs, space, eps, n_boot=n_boot, seed=seed)
        r = one[(one["camera"] == ref) & (one["colour"] == "all") & (one["metric"] == "reliable")]
        r = r.iloc[0]
        row(
            "single_unreliable",
            f"1 - reliable detection rate ({ref} camera)",
            1 - r["value"],
            1 - r["ci_high"],
            1 - r["ci_low"],
            r["n"],
            f"reliable={r['value']:.3f}; holds if CI low > {unreliable_above:g}",
            condition=f"{cond}, {ref} camera",
            holds=bool(1 - r["ci_high"] > unreliable_above),
        )

        lo_eps, hi_eps = eps_range
        trade = eps_tradeoff(obs, space, ref, lo_eps, hi_eps, n_boot=n_boot, seed=seed)
        trade = trade.set_index("metric")
        tcond = f"{space.upper()}, {ref} camera, eps {lo_eps:g} -> {hi_eps:g}, test split"
        c = trade.loc["coverage"]
        row(
            "eps_certainty",
            f"coverage(eps={hi_eps:g}) - coverage(eps={lo_eps:g})",
            c["change"],
            c["ci_low"],
            c["ci_high"],
            c["n"],
            f"coverage {c['rate_low']:.3f} -> {c['rate_high']:.3f}",
            condition=tcond,
        )
        g = trade.loc["gross"]
        row(
            "eps_reliability",
            f"gross(eps={lo_eps:g}) - gross(eps={hi_eps:g})",
            0.0 - g["change"],  # 0.0 - x: no "-0" in the CSV
            0.0 - g["ci_high"],
            0.0 - g["ci_low"],
            g["n"],
            f"gross detection {g['rate_low']:.3f} -> {g['rate_high']:.3f}",
            condition=tcond,
        )

        trials = compare_camera_sets(obs, [list(two), list(three)], space, eps, rules=[rule])
        fused2, fused3 = f"{set_label(two)}/{rule}", f"{set_label(three)}/{rule}"
        for key, fused, cams in (
            ("two_beat_single", fused2, two),
            ("three_beat_single", fused3, three),
        ):
            for cam in cams:
                d = paired_difference(trials, fused, cam, n_boot=n_boot, seed=seed)
                row(
                    key,
                    f"rate({fused}) - rate({cam})",
                    d["value"],
                    d["ci_low"],
                    d["ci_high"],
                    d["n"],
                    f"{fused}={d['rate_a']:.3f}, {cam}={d['rate_b']:.3f}",
                    suffix=f"_{cam}",
                )
        d = paired_difference(trials, fused3, fused2, n_boot=n_boot, seed=seed)
        row(
            "three_beat_two",
            f"rate({fused3}) - rate({fused2})",
            d["value"],
            d["ci_low"],
            d["ci_high"],
            d["n"],
            f"{fused3}={d['rate_a']:.3f}, {fused2}={d['rate_b']:.3f}",
        )
    for r in rows:
        if variant:
            r["claim_id"] = f"{r['claim_id']}_{variant}"
        if variant_note:
            r["condition"] = f"{r['condition']}; {variant_note}"
    return rows
