"""How the combination rules are drawn, and the plots that compare them where they differ.

Rules are greys and black, told apart by marker, line style and hatch, so that no rule can be
mistaken for one of the nine colour names whose display colours fill the colour figures;
cameras keep one colour each. The comparison plots draw the tables of
:mod:`nao_fusion.studies.rule_comparison` (risk–coverage per rule, reliability diagrams,
conflict as a warning, set-valued rates).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from nao_fusion.plotting.style import is_dark, new_axes, require_columns

__all__ = [
    "METHOD_STYLE",
    "RULE_HATCH",
    "RULE_LINESTYLE",
    "RULE_MARKER",
    "method_colour",
    "method_style",
    "plot_conflict_warning",
    "plot_rule_reliability",
    "plot_rule_risk_coverage",
    "plot_set_rates",
    "rule_of",
]

#: Fixed colours of the methods, so that a camera or rule looks the same in every figure.
#: Rules are greys and black (told apart by marker, line style and hatch,
#: :data:`RULE_MARKER`, :data:`RULE_LINESTYLE`, :data:`RULE_HATCH`), so that no rule can be
#: mistaken for one of the nine colour names whose display colours fill the colour figures.
METHOD_STYLE: dict[str, str] = {
    "nao": "#4c72b0",
    "ip": "#dd8452",
    "webcam": "#55a868",
    "dempster": "#000000",
    "yager": "#4d4d4d",
    "florea": "#8c8c8c",
    "pcr6": "#262626",
    "dubois_prade": "#666666",
    "mean": "#b3b3b3",
    "disjunctive": "#a6a6a6",
    "cautious": "#595959",
    "normalized_cautious": "#595959",
}

#: Marker of each rule (and of the single cameras: squares).
RULE_MARKER: dict[str, str] = {
    "dempster": "o",
    "yager": "s",
    "florea": "^",
    "pcr6": "D",
    "dubois_prade": "v",
    "mean": "X",
    "disjunctive": "P",
    "cautious": "h",
    "normalized_cautious": "*",
}

#: Line style of each rule.
RULE_LINESTYLE: dict[str, str] = {
    "dempster": "-",
    "yager": "--",
    "florea": ":",
    "pcr6": "-.",
    "dubois_prade": (0, (5, 1, 1, 1, 1, 1)),
    "mean": (0, (1, 2)),
    "disjunctive": (0, (8, 2)),
    "cautious": (0, (3, 2, 1, 2)),
    "normalized_cautious": (0, (3, 1, 1, 1)),
}

#: Bar hatch of each rule.
RULE_HATCH: dict[str, str] = {
    "dempster": "",
    "yager": "//",
    "florea": "..",
    "pcr6": "xx",
    "dubois_prade": "--",
    "mean": "oo",
    "disjunctive": "++",
    "cautious": "||",
    "normalized_cautious": "\\\\",
}


def rule_of(method: str) -> str:
    """The rule (or camera) of a method name: ``"nao+ip/dempster = yager"`` → ``"dempster"``."""
    return method.rsplit("/", 1)[-1].split(" = ")[0].strip()


def method_colour(method: str, fallback_index: int = 0) -> str:
    """Colour of a method: a camera (``"nao"``) or a rule, also as ``"nao+ip/dempster"``.

    A fused method takes its rule's colour (a merged name such as ``"dempster = yager"``
    takes its first rule's); an unknown name takes the matplotlib cycle colour
    ``fallback_index``.
    """
    if not isinstance(method, str):
        raise TypeError(f"method: expected a str, got {type(method).__name__}")
    key = rule_of(method)
    if key in METHOD_STYLE:
        return METHOD_STYLE[key]
    return f"C{fallback_index % 10}"


def method_style(method: str, fallback_index: int = 0) -> dict:
    """Line/marker style of a method, for ``ax.plot(..., **method_style(m))``.

    Colour from :func:`method_colour`; a rule's marker and line style from
    :data:`RULE_MARKER` / :data:`RULE_LINESTYLE`; a single camera: squares, dotted thin line.
    A fused method of three or more cameras (``"nao+ip+webcam/dempster"``) has open markers
    and a dashed line, so that two camera sets fused by the same rule look different.

    Returns
    -------
    dict
        ``color``, ``marker``, ``ls``, ``lw``, ``mfc``.
    """
    colour = method_colour(method, fallback_index)
    rule = rule_of(method)
    fused = "/" in method or rule in RULE_MARKER
    if not fused:
        return {"color": colour, "marker": "s", "ls": ":", "lw": 1.0, "mfc": colour}
    n_cameras = len(method.rsplit("/", 1)[0].split("+")) if "/" in method else 2
    wide = n_cameras >= 3
    return {
        "color": colour,
        "marker": RULE_MARKER.get(rule, "o"),
        "ls": "--" if wide else RULE_LINESTYLE.get(rule, "-"),
        "lw": 1.8,
        "mfc": "white" if wide else colour,
    }


def _one_panel(table: pd.DataFrame, what: str) -> None:
    for key in ("space", "cameras"):
        if key in table.columns and table[key].nunique() > 1:
            raise ValueError(
                f"{what}: rows of several {key} values {sorted(table[key].unique())}; "
                f"select one (a panel per {key})"
            )


def plot_rule_risk_coverage(
    curves: pd.DataFrame,
    *,
    taus: Sequence[float] = (0.5,),
    ax=None,
    title: str | None = None,
):
    """Risk–coverage of each rule: decide only when the decided colour's fused BetP ≥ τ.

    Parameters
    ----------
    curves : DataFrame
        :func:`nao_fusion.studies.rule_comparison.risk_coverage_by_rule` rows of one colour
        space and camera set (``rule``, ``tau``, ``coverage``, ``risk``).
    taus : sequence of float
        τ values circled and written on each curve (default 0.5).

    The marked τ values are written along each curve; a rule with no decided trial at a τ has no
    risk there (NaN, not drawn).
    """
    require_columns(curves, ["rule", "tau", "coverage", "risk"], "curves")
    _one_panel(curves, "curves")
    if curves.empty:
        raise ValueError("curves: no rows")
    ax = new_axes(ax)
    for j, (rule, g) in enumerate(curves.groupby("rule", sort=False)):
        g = g.sort_values("tau")
        style = method_style(str(rule), j)
        ax.plot(
            g["coverage"],
            g["risk"],
            color=style["color"],
            marker=style["marker"],
            ls=style["ls"],
            lw=style["lw"],
            mfc=style["mfc"],
            ms=4,
            label=str(rule),
        )
        for tau in taus:
            row = g.iloc[int(np.argmin(np.abs(g["tau"].to_numpy() - tau)))]
            if np.isfinite(row["risk"]) and row["coverage"] > 0:
                ax.plot(
                    [row["coverage"]],
                    [row["risk"]],
                    marker=style["marker"],
                    ms=9,
                    mfc="none",
                    mec=style["color"],
                    mew=1.5,
                    ls="none",
                )
                ax.annotate(
                    f"τ={row['tau']:g}",
                    (row["coverage"], row["risk"]),
                    fontsize=7,
                    color=style["color"],
                    xytext=(6, -12 - 9 * j),
                    textcoords="offset points",
                )
    ax.set_xlim(-0.02, 1.02)
    ax.set_ylim(0, max(float(np.nanmax(curves["risk"].to_numpy(float))) * 1.1, 0.05))
    ax.set_xlabel("coverage = share of balls decided (BetP of the decision ≥ τ)")
    ax.set_ylabel("risk = P(wrong | decided)")
    ax.legend(fontsize=7, loc="upper left")
    if title:
        ax.set_title(title)
    return ax


def plot_rule_reliability(
    bins: pd.DataFrame,
    summary: pd.DataFrame | None = None,
    *,
    ax=None,
    title: str | None = None,
):
    """Reliability diagram of each rule: accuracy against the mean BetP of each bin.

    Parameters
    ----------
    bins : DataFrame
        The bin table of :func:`nao_fusion.studies.rule_comparison.calibration_by_rule` for one
        colour space and camera set (``rule``, ``confidence``, ``accuracy``, ``n``).
    summary : DataFrame, optional
        Its summary table (``rule``, ``ece``): the ECE is written in the legend.

    Marker area grows with the number of balls in the bin; the diagonal is perfect
    calibration (points below it: the rule is over-confident).
    """
    require_columns(bins, ["rule", "confidence", "accuracy", "n"], "bins")
    _one_panel(bins, "bins")
    if bins.empty:
        raise ValueError("bins: no rows")
    ece = {}
    if summary is not None:
        require_columns(summary, ["rule", "ece"], "summary")
        _one_panel(summary, "summary")
        ece = summary.set_index("rule")["ece"].to_dict()
    ax = new_axes(ax)
    ax.plot([0, 1], [0, 1], color="0.6", lw=0.8, ls="-", zorder=0, label="perfect calibration")
    total = float(bins["n"].sum())
    for j, (rule, g) in enumerate(bins.groupby("rule", sort=False)):
        g = g.sort_values("confidence")
        style = method_style(str(rule), j)
        label = str(rule) + (f" (ECE {ece[rule]:.3f})" if rule in ece else "")
        ax.plot(
            g["confidence"],
            g["accuracy"],
            color=style["color"],
            ls=style["ls"],
            lw=1.2,
            label=label,
        )
        ax.scatter(
            g["confidence"],
            g["accuracy"],
            s=12 + 600 * g["n"].to_numpy(float) / max(total, 1.0),
            marker=style["marker"],
            facecolors=style["mfc"],
            edgecolors=style["color"],
            zorder=3,
        )
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.02)
    ax.set_aspect("equal")
    ax.set_xlabel("BetP of the decided colour (bin mean)")
    ax.set_ylabel("share of those decisions that are right")
    ax.legend(fontsize=7, loc="upper left")
    if title:
        ax.set_title(title)
    return ax


def plot_conflict_warning(warning: pd.DataFrame, *, ax=None, title: str | None = None):
    """AUROC of the conflict k for a wrong fused decision: one bar per rule per panel key.

    Parameters
    ----------
    warning : DataFrame
        :func:`nao_fusion.studies.rule_comparison.conflict_warning` (``space``, ``cameras``,
        ``rule``, ``auroc``); groups on the x axis are the (space, cameras) pairs in order of
        appearance.

    A dashed line marks 0.5 (k ranks wrong and right decisions alike: no warning).
    """
    require_columns(warning, ["space", "cameras", "rule", "auroc"], "warning")
    if warning.empty:
        raise ValueError("warning: no rows")
    groups = list(dict.fromkeys(zip(warning["space"], warning["cameras"], strict=True)))
    rules = list(pd.unique(warning["rule"]))
    ax = new_axes(ax, figsize=(7, 3.6))
    x = np.arange(len(groups))
    width = 0.8 / len(rules)
    for j, rule in enumerate(rules):
        w = warning[warning["rule"] == rule].set_index(["space", "cameras"]).reindex(groups)
        c = method_colour(str(rule), j)
        ax.bar(
            x + (j - (len(rules) - 1) / 2) * width,
            w["auroc"].to_numpy(float),
            width,
            color=c,
            hatch=RULE_HATCH.get(rule_of(str(rule)), ""),
            edgecolor="white" if is_dark(c) else "0.15",
            lw=0,
            label=str(rule),
        )
    ax.axhline(0.5, color="0.3", lw=0.8, ls="--", label="no warning (AUROC 0.5)")
    ax.set_xticks(x, [f"{s.upper()} · {c}" for s, c in groups])
    ax.set_ylim(0, 1)
    ax.set_ylabel("AUROC of k for a wrong fused decision")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    ax.grid(axis="x", visible=False)
    if title:
        ax.set_title(title)
    return ax


#: Parts of a set-valued decision, in stacking order, with their fill.
_SET_PARTS: tuple[tuple[str, str, str], ...] = (
    ("certain, right", "#2166ac", ""),  # blue / orange: safe for red–green colour blindness
    ("certain, wrong", "#e08214", ""),
    ("hesitation (2 colours)", "#bdbdbd", "//"),
    ("ignorance (≥ 3 colours)", "#f0f0f0", ".."),
    ("no decision", "#ffffff", "xx"),
)


def plot_set_rates(
    rates: pd.DataFrame,
    *,
    methods: Sequence[str] | None = None,
    ax=None,
    title: str | None = None,
):
    """Set-valued decisions as stacked bars: certain right / wrong, hesitation, ignorance, none.

    Parameters
    ----------
    rates : DataFrame (tidy)
        :func:`nao_fusion.studies.rule_comparison.set_rates_by_rule` rows of one colour space
        and camera set (``rule``, ``metric``, ``value``; metrics ``reliable``, ``error``,
        ``hesitation``, ``ignorance``, ``no_decision``, ``gross``).
    methods : sequence of str, optional
        Bars and their order (values of ``rule``; default: order of appearance).

    The gross rate (true colour in the decided set) is marked by a black tick on each bar.
    """
    require_columns(rates, ["rule", "metric", "value"], "rates")
    _one_panel(rates, "rates")
    wide = rates.pivot_table(index="rule", columns="metric", values="value", sort=False)
    need = ["reliable", "error", "hesitation", "ignorance", "no_decision", "gross"]
    missing = [m for m in need if m not in wide.columns]
    if missing:
        raise ValueError(f"rates: missing metric(s) {missing}")
    methods = list(wide.index) if methods is None else list(methods)
    unknown = set(methods) - set(wide.index)
    if unknown:
        raise ValueError(f"methods: {sorted(unknown)} not in rates")
    wide = wide.reindex(methods)
    ax = new_axes(ax, figsize=(7, 0.5 * len(methods) + 1.2))
    rows = np.arange(len(methods))[::-1]
    left = np.zeros(len(methods))
    for (label, colour, hatch), metric in zip(
        _SET_PARTS, ["reliable", "error", "hesitation", "ignorance", "no_decision"], strict=True
    ):
        v = np.nan_to_num(wide[metric].to_numpy(float))
        ax.barh(rows, v, left=left, color=colour, hatch=hatch, edgecolor="0.3", lw=0.5, label=label)
        left += v
    gross = wide["gross"].to_numpy(float)
    ax.scatter(gross, rows, marker="|", s=250, color="k", lw=2, zorder=3, label="gross rate")
    ax.set_yticks(rows, methods)
    ax.set_xlim(0, 1)
    ax.set_xlabel("share of test balls")
    ax.grid(axis="y", visible=False)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    if title:
        ax.set_title(title)
    return ax
