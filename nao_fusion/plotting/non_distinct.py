"""Figures of notebook 09: how dependent the cameras are, learned discounts, the copy test.

They draw the tables of :mod:`nao_fusion.studies.non_distinct`. Camera pairs keep one marker
each; colour groups are drawn in the display colour of their colour name; rules keep the
greys of :mod:`nao_fusion.plotting.rules`.
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from nao_fusion.core import colours
from nao_fusion.plotting.rules import METHOD_STYLE, method_style
from nao_fusion.plotting.style import new_axes, require_columns

__all__ = [
    "plot_both_wrong",
    "plot_copy_test",
    "plot_dependence",
    "plot_gain_vs_dependence",
    "plot_learned_reliabilities",
]

_PAIR_MARKERS = ("o", "s", "^", "D", "v", "P")
_MEASURES = {
    "yule_q": ("q_low", "q_high", "Yule's Q (0 = independent)"),
    "shared_wrong": ("shared_low", "shared_high", "shared wrong decisions"),
}


def _group_colour(group: str) -> str | tuple:
    return colours.DISPLAY_RGB.get(group, "0.35")


def _ordered_groups(values) -> list[str]:
    present = [str(v) for v in pd.unique(values) if str(v) != "all"]
    ordered = [c for c in colours.COLOURS if c in present]
    return ordered + sorted(v for v in present if v not in ordered)


def plot_dependence(
    distinct: pd.DataFrame,
    *,
    by: str = "colour",
    measure: str = "yule_q",
    ax=None,
    title: str | None = None,
):
    """A dependence measure of every camera pair per group, with its bootstrap interval.

    Parameters
    ----------
    distinct : DataFrame
        :func:`nao_fusion.studies.non_distinct.distinctness` rows of one colour space.
    by : str
        The grouping drawn (``"colour"`` or a condition); the ``"all"`` value of each pair is
        the dashed line of its colour.
    measure : {"yule_q", "shared_wrong"}
    """
    if measure not in _MEASURES:
        raise ValueError(f"measure: expected one of {list(_MEASURES)}, got {measure!r}")
    low, high, label = _MEASURES[measure]
    require_columns(distinct, ["pair", "by", "group", measure, low, high], "distinct")
    d = distinct[distinct["by"] == by]
    if d.empty:
        raise ValueError(f"distinct: no rows grouped by {by!r}")
    groups = _ordered_groups(d["group"])
    pairs = list(pd.unique(d["pair"]))
    ax = new_axes(ax, figsize=(10, 3.6))
    x = np.arange(len(groups))
    for j, pair in enumerate(pairs):
        g = d[d["pair"] == pair].set_index("group")
        colour = f"C{j}"
        v = g.reindex(groups)[measure].to_numpy(float)
        lo = g.reindex(groups)[low].to_numpy(float)
        hi = g.reindex(groups)[high].to_numpy(float)
        pos = x + (j - (len(pairs) - 1) / 2) * 0.22
        ax.errorbar(
            pos,
            v,
            yerr=np.nan_to_num(np.vstack([v - lo, hi - v])),
            fmt=_PAIR_MARKERS[j % len(_PAIR_MARKERS)],
            color=colour,
            ms=5,
            lw=0.9,
            capsize=2,
            label=pair,
        )
        if "all" in g.index:
            ax.axhline(float(g.loc["all", measure]), color=colour, ls="--", lw=0.8)
    if measure == "yule_q":
        ax.axhline(0.0, color="0.2", lw=0.8)
        ax.set_ylim(-1.08, 1.08)
    else:
        ax.set_ylim(-0.04, 1.04)
    ax.set_xticks(x, groups)
    ax.set_ylabel(label)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    if title:
        ax.set_title(title)
    return ax


def plot_both_wrong(
    distinct: pd.DataFrame, *, by: str = "colour", ax=None, title: str | None = None
):
    """Both cameras wrong, observed against what independent errors would give.

    One point per (pair, group): x = error_a · error_b, y = the observed share of balls both
    get wrong; points above the diagonal are balls the cameras get wrong together more often
    than independence allows — what Dempster's rule then counts twice. Colour groups are drawn
    in their display colour, markers tell the pairs apart, the pairs' ``"all"`` values are
    large open markers.
    """
    require_columns(distinct, ["pair", "by", "group", "both_wrong", "independent"], "distinct")
    d = distinct[distinct["by"] == by]
    if d.empty:
        raise ValueError(f"distinct: no rows grouped by {by!r}")
    ax = new_axes(ax, figsize=(5, 4.6))
    ax.plot([0, 1], [0, 1], color="0.6", lw=0.8, label="independent errors")
    for j, (pair, g) in enumerate(d.groupby("pair", sort=False)):
        marker = _PAIR_MARKERS[j % len(_PAIR_MARKERS)]
        part = g[g["group"] != "all"]
        ax.scatter(
            part["independent"],
            part["both_wrong"],
            c=[_group_colour(str(v)) for v in part["group"]],
            marker=marker,
            s=28,
            edgecolors="0.2",
            linewidths=0.5,
            label=pair,
        )
        whole = g[g["group"] == "all"]
        ax.scatter(
            whole["independent"],
            whole["both_wrong"],
            marker=marker,
            s=110,
            facecolors="none",
            edgecolors="0.1",
            linewidths=1.4,
        )
    ax.set_xlim(-0.02, 1.02)
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("error_a × error_b (both wrong if independent)")
    ax.set_ylabel("both wrong (observed)")
    ax.legend(fontsize=7, loc="upper left")
    if title:
        ax.set_title(title)
    return ax


def plot_learned_reliabilities(table: pd.DataFrame, *, ax=None, title: str | None = None):
    """Each camera's learned contextual reliabilities per colour, with its one-number ones.

    Parameters
    ----------
    table : DataFrame
        :meth:`nao_fusion.studies.non_distinct.LearnedDiscounts.table` of one colour space:
        the contextual β per colour (markers), the plain r learned by the same loss (solid
        line) and the reliable-rate r (dotted line), in the camera's colour.
    """
    require_columns(table, ["camera", "discounting", "colour", "reliability"], "table")
    ax = new_axes(ax, figsize=(9, 3.6))
    x = np.arange(len(colours.COLOURS))
    cams = list(pd.unique(table["camera"]))
    for j, cam in enumerate(cams):
        g = table[table["camera"] == cam]
        colour = METHOD_STYLE.get(cam, f"C{j}")
        ctx = g[g["discounting"] == "contextual"].set_index("colour").reindex(colours.COLOURS)
        pos = x + (j - (len(cams) - 1) / 2) * 0.18
        ax.plot(pos, ctx["reliability"], marker="os^Dv"[j % 5], ls="none", color=colour, label=cam)
        for kind, ls in (("plain", "-"), ("reliable-rate", ":")):
            value = g.loc[g["discounting"] == kind, "reliability"]
            if not value.empty:
                ax.axhline(float(value.iloc[0]), color=colour, ls=ls, lw=1.0)
    ax.plot([], [], color="0.3", ls="-", label="plain r (same loss)")
    ax.plot([], [], color="0.3", ls=":", label="reliable-rate r")
    ax.set_xticks(x, colours.COLOURS)
    ax.set_ylim(-0.02, 1.04)
    ax.set_ylabel("reliability (calibration split)")
    ax.legend(fontsize=7, loc="lower left", ncols=3)
    if title:
        ax.set_title(title)
    return ax


def plot_copy_test(
    table: pd.DataFrame, *, spaces: Sequence[str] | None = None, title: str | None = None
):
    """The copy test per rule: share of decisions changed, and the decided BetP with and without.

    Parameters
    ----------
    table : DataFrame
        :func:`nao_fusion.studies.non_distinct.copy_test` rows (``space``, ``rule``,
        ``n_changed``, ``n``, ``confidence_without``, ``confidence_with``), one or more spaces.

    Returns
    -------
    matplotlib.figure.Figure
        Left: the share of balls whose fused decision changes when the copy is added. Right:
        the mean BetP of the decided colour without (open) and with (filled) the copy, beside
        the recognition rate with the copy (a cross): a BetP above the rate is over-confidence.
    """
    need = ["space", "rule", "n_changed", "n", "confidence_without", "confidence_with"]
    require_columns(table, [*need, "rate_with"], "table")
    spaces = list(pd.unique(table["space"])) if spaces is None else list(spaces)
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 3.6))
    rules = list(pd.unique(table["rule"]))
    x = np.arange(len(rules))
    width = 0.8 / len(spaces)
    for k, space in enumerate(spaces):
        g = table[table["space"] == space].set_index("rule").reindex(rules)
        pos = x + (k - (len(spaces) - 1) / 2) * width
        share = (g["n_changed"] / g["n"]).to_numpy(float)
        colours_ = [method_style(r)["color"] for r in rules]
        left.bar(pos, share, width, color=colours_, hatch=["", "//"][k % 2], edgecolor="0.85")
        for p, s in zip(pos, share, strict=True):
            left.annotate(f"{space.upper()}", (p, s), ha="center", va="bottom", fontsize=7)
        right.plot(pos, g["confidence_without"], "o", mfc="white", color="0.2", ls="none")
        right.plot(pos, g["confidence_with"], "o", color="0.2", ls="none")
        right.plot(pos, g["rate_with"], "x", color="#e08214", ls="none")
        for p, a, b in zip(pos, g["confidence_without"], g["confidence_with"], strict=True):
            right.annotate("", (p, b), (p, a), arrowprops={"arrowstyle": "->", "color": "0.4"})
            right.annotate(
                space.upper(),
                (p, min(a, b)),
                xytext=(0, -12),
                fontsize=7,
                textcoords="offset points",
                ha="center",
            )
    left.set_xticks(x, rules)
    left.set_ylabel("share of balls whose decision changes")
    left.set_title("adding an exact copy of a camera")
    right.set_xticks(x, rules)
    right.set_ylabel("mean BetP of the decided colour")
    right.plot([], [], "o", mfc="white", color="0.2", ls="none", label="without the copy")
    right.plot([], [], "o", color="0.2", ls="none", label="with the copy")
    right.plot([], [], "x", color="#e08214", ls="none", label="recognition rate with the copy")
    right.legend(fontsize=7, loc="lower left")
    right.set_title("confidence with and without the copy")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_gain_vs_dependence(gain: pd.DataFrame, *, ax=None, title: str | None = None):
    """Per group: a rule's paired gain (with its interval) against the cameras' mean Yule's Q.

    Parameters
    ----------
    gain : DataFrame
        :func:`nao_fusion.studies.non_distinct.gain_by_group` rows (``group``, ``mean_q``,
        ``value``, ``ci_low``, ``ci_high``); groups without a defined Q are left out, the
        ``"all"`` row is a large open marker.
    """
    require_columns(gain, ["group", "mean_q", "value", "ci_low", "ci_high"], "gain")
    g = gain[np.isfinite(gain["mean_q"].to_numpy(float))]
    ax = new_axes(ax, figsize=(6, 4.2))
    ax.axhline(0.0, color="0.2", lw=0.8)
    for _, row in g.iterrows():
        whole = row["group"] == "all"
        colour = "0.1" if whole else _group_colour(str(row["group"]))
        ax.errorbar(
            [row["mean_q"]],
            [row["value"]],
            yerr=[[row["value"] - row["ci_low"]], [row["ci_high"] - row["value"]]],
            fmt="o",
            ms=11 if whole else 7,
            mfc="none" if whole else colour,
            mec="0.1" if whole else "0.3",
            color="0.4",
            lw=0.9,
            capsize=2,
        )
        ax.annotate(
            str(row["group"]),
            (row["mean_q"], row["value"]),
            xytext=(6, 3),
            textcoords="offset points",
            fontsize=7,
        )
    ax.set_xlabel("mean Yule's Q of the set's camera pairs (dependence of their errors)")
    ax.set_ylabel("rate(rule) − rate(baseline), paired")
    if title:
        ax.set_title(title)
    return ax
