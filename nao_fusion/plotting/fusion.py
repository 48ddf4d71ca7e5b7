"""Plot helpers for the chapter 2–3 reproduction notebooks (03 ε trade-off, 05–06 fusion).

Presentation only: every number comes from :mod:`nao_fusion.core.threshold` and the chapter
2–3 studies (:mod:`nao_fusion.studies.colour_observations`, :mod:`~nao_fusion.studies.colour_fusion`,
:mod:`~nao_fusion.studies.number_of_sources`: tidy DataFrames); these helpers draw them. Each
function draws on a matplotlib Axes (created when not given) and returns it, or returns a
Figure for multi-panel plots. The colour-scale drawing reuses :mod:`nao_fusion.plotting.colour`
(display colours, hesitation/no-colour rendering) and the risk–coverage curve is
:func:`nao_fusion.plotting.colour.plot_risk_coverage`.
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from nao_fusion.core import colours, threshold
from nao_fusion.plotting.colour import decision_rgb
from nao_fusion.plotting.rules import (
    RULE_HATCH,
    method_colour,
    method_style,
    rule_of,
)
from nao_fusion.plotting.style import is_dark, new_axes, require_columns

__all__ = [
    "CONDITION_LABELS",
    "crop_around",
    "plot_accuracy_bars",
    "plot_ball_views",
    "plot_condition",
    "plot_eps_decisions",
    "plot_eps_grid",
    "plot_paired_differences",
    "plot_rates_vs_eps",
    "plot_selected_eps",
    "plot_worked_example",
]

#: Axis label, with its unit, of each condition column of the balls tables.
CONDITION_LABELS: dict[str, str] = {
    "temperature_k": "light colour temperature (K)",
    "strength": "light strength (relative; 1 = full)",
    "distance_m": "distance to the ball (m)",
    "lighting": "lighting",
}

_METRIC_LINE = {"gross": "-", "reliable": "--", "error": ":", "coverage": "-."}


def plot_rates_vs_eps(
    rates: pd.DataFrame,
    *,
    metrics: Sequence[str] = ("gross", "reliable"),
    hue: str | None = "camera",
    colour: str = "all",
    ax=None,
    title: str | None = None,
):
    """Rates against ε with their bootstrap confidence bands (thesis Tables 2.5–2.6, Fig. 2.19).

    Parameters
    ----------
    rates : DataFrame
        Tidy rates of :func:`nao_fusion.evaluation.rates.detection_rates` or
        :func:`nao_fusion.studies.colour_observations.single_camera_rates` (columns ``eps``, ``colour``,
        ``metric``, ``value``, ``ci_low``, ``ci_high`` and the ``hue`` column).
    metrics : sequence of str
        Metrics to draw; line style per metric (gross solid, reliable dashed, error dotted,
        coverage dash-dot).
    hue : str or None
        Column giving one colour per value (``"camera"``, ``"group"``); None for one group.
    colour : str
        Row subset: ``"all"`` (overall) or one colour term.
    """
    require_columns(rates, ["eps", "colour", "metric", "value", "ci_low", "ci_high"], "rates")
    if hue is not None:
        require_columns(rates, [hue], "rates")
    sub = rates[(rates["colour"] == colour) & rates["metric"].isin(metrics)]
    if sub.empty:
        raise ValueError(f"rates: no rows for colour {colour!r} and metrics {list(metrics)}")
    ax = new_axes(ax)
    groups = [(None, sub)] if hue is None else list(sub.groupby(hue, sort=False))
    for i, (name, g) in enumerate(groups):
        c = method_colour(str(name), i) if name is not None else "C0"
        for metric in metrics:
            m = g[g["metric"] == metric].sort_values("eps")
            if m.empty:
                continue
            label = metric if name is None else f"{name} · {metric}"
            ax.plot(m["eps"], m["value"], _METRIC_LINE.get(metric, "-"), color=c, label=label)
            ax.fill_between(m["eps"], m["ci_low"], m["ci_high"], color=c, alpha=0.15, lw=0)
    ax.set_xlabel("threshold ε (colour-scale units)")
    ax.set_ylabel("rate")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(title or ("overall" if colour == "all" else colour))
    return ax


def plot_selected_eps(
    curves: pd.DataFrame,
    chosen: pd.DataFrame,
    *,
    methods: Sequence[str] | None = None,
    ax=None,
    title: str | None = None,
):
    """Recognition rate against ε on both splits, with each method's ε chosen on calibration.

    Parameters
    ----------
    curves : DataFrame
        :func:`nao_fusion.studies.eps_selection.rates_against_eps` for one space, calibration
        and test rows together (columns ``split``, ``eps``, ``method``, ``rate``).
    chosen : DataFrame
        :func:`nao_fusion.studies.eps_selection.select_eps` for the same space.
    methods : sequence of str, optional
        Methods to draw (default: every fused method, ``"<set>/<rule>"``).

    Calibration curves are dashed, test curves solid, one grey per method; the ring marks the
    chosen ε on the test curve (the number reported).
    """
    require_columns(curves, ["split", "eps", "method", "rate"], "curves")
    require_columns(chosen, ["method", "eps"], "chosen")
    if methods is None:
        methods = [m for m in pd.unique(curves["method"]) if "/" in m]
    unknown = set(methods) - set(curves["method"]) or set(methods) - set(chosen["method"])
    if unknown:
        raise ValueError(f"methods: {sorted(unknown)} not in both curves and chosen")
    eps_of = dict(zip(chosen["method"], chosen["eps"], strict=True))
    ax = new_axes(ax, figsize=(6, 3.6))
    greys = ("0.1", "0.55", "0.35", "0.7")  # one grey per method: no clash with colour names
    for j, m in enumerate(methods):
        style = {"color": greys[j % len(greys)]}
        for split, line in (("calibration", "--"), ("test", "-")):
            g = curves[(curves["method"] == m) & (curves["split"] == split)].sort_values("eps")
            if g.empty:
                continue
            ax.plot(g["eps"], g["rate"], line, color=style["color"], label=f"{m} · {split}", lw=1.2)
            if split == "test":
                at = g[np.isclose(g["eps"], eps_of[m])]
                ax.plot(at["eps"], at["rate"], "o", mfc="none", mec=style["color"], ms=9, mew=1.5)
    ax.set_xlabel("threshold ε of the masses (colour-scale units)")
    ax.set_ylabel("recognition rate")
    ax.legend(fontsize=7, frameon=False)
    if title:
        ax.set_title(title)
    return ax


def plot_accuracy_bars(
    table: pd.DataFrame,
    *,
    methods: Sequence[str] | None = None,
    colour_order: Sequence[str] | None = None,
    ax=None,
    title: str | None = None,
    rate: str = "rate",
):
    """Grouped bars: recognition rate per colour (and overall) per method, with CI whiskers.

    Parameters
    ----------
    table : DataFrame
        :func:`nao_fusion.studies.colour_fusion.recognition_table` (``method``, ``colour``, ``rate``,
        ``ci_low``, ``ci_high``) — the analogue of thesis Tables 3.11–3.14.
    methods : sequence of str, optional
        Bars and their order (default: order of appearance).
    colour_order : sequence of str, optional
        Groups on the x axis (default ``"all"`` then the nine colours present).
    """
    require_columns(table, ["method", "colour", rate, "ci_low", "ci_high"], "table")
    methods = list(pd.unique(table["method"])) if methods is None else list(methods)
    unknown = set(methods) - set(table["method"])
    if unknown:
        raise ValueError(f"methods: {sorted(unknown)} not in table")
    present = set(table["colour"])
    if colour_order is None:
        colour_order = [c for c in ("all", *colours.COLOURS) if c in present]
    wide = table.pivot(index="colour", columns="method", values=[rate, "ci_low", "ci_high"])
    wide = wide.reindex(list(colour_order))
    ax = new_axes(ax, figsize=(10, 3.6))
    x = np.arange(len(colour_order))
    width = 0.84 / len(methods)
    used: dict[str, int] = {}
    for j, m in enumerate(methods):
        c = method_colour(m, j)
        rule = rule_of(m)
        hatch = RULE_HATCH.get(rule, "")
        if used.get(c, 0):  # same rule, another camera set
            hatch = (hatch or "") + ["", "xx", "||", "--"][used[c] % 4]
        used[c] = used.get(c, 0) + 1
        v = wide[(rate, m)].to_numpy(dtype=float)
        lo = wide[("ci_low", m)].to_numpy(dtype=float)
        hi = wide[("ci_high", m)].to_numpy(dtype=float)
        yerr = np.vstack([v - lo, hi - v])
        pos = x + (j - (len(methods) - 1) / 2) * width
        edge = "white" if is_dark(c) else "0.15"
        ax.bar(pos, v, width, label=m, color=c, hatch=hatch, edgecolor=edge, lw=0)
        ax.errorbar(pos, v, yerr=np.nan_to_num(yerr), fmt="none", ecolor="0.25", lw=0.8)
    ax.set_xticks(x, list(colour_order))
    ax.set_ylabel("recognition rate")
    ax.set_ylim(0, 1.08)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    if title:
        ax.set_title(title)
    return ax


def plot_condition(
    table: pd.DataFrame,
    by: str,
    *,
    methods: Sequence[str] | None = None,
    ax=None,
    title: str | None = None,
    order: Sequence | None = None,
    numeric: bool | None = None,
    xlabel: str | None = None,
):
    """Recognition rate per condition value per method, with CI whiskers.

    Parameters
    ----------
    table : DataFrame
        :func:`nao_fusion.studies.colour_fusion.rates_by_condition` (``<by>``, ``method``, ``rate``,
        ``ci_low``, ``ci_high``).
    by : str
        Condition column (``"lighting"``, ``"temperature_k"``, ``"strength"``,
        ``"distance_m"``).
    methods : sequence of str, optional
        Methods to draw, in order (default: order of appearance). Styles from
        :func:`method_style` (a camera: squares, dotted; a rule: its grey, marker and line;
        a three-camera fusion: open markers, dashed).
    order : sequence, optional
        Categorical values in this order at equal spacing (default: sorted).
    numeric : bool, optional
        Place the values on a numeric axis at their own positions (default: when every value
        is a number); the methods are shifted slightly apart so that whiskers do not overlap.
    xlabel : str, optional
        Axis label (default :data:`CONDITION_LABELS` of ``by``, which carries the unit).
    """
    require_columns(table, [by, "method", "rate", "ci_low", "ci_high"], "table")
    methods = list(pd.unique(table["method"])) if methods is None else list(methods)
    unknown = set(methods) - set(table["method"])
    if unknown:
        raise ValueError(f"methods: {sorted(unknown)} not in table")
    values = sorted(pd.unique(table[by])) if order is None else list(order)
    if numeric is None:
        numeric = order is None and pd.api.types.is_numeric_dtype(table[by])
    ax = new_axes(ax)
    if numeric:
        x = np.asarray(values, dtype=float)
        span = float(np.ptp(x)) if len(x) > 1 else 1.0
        gaps = np.diff(np.sort(x))
        step = float(gaps[gaps > 0].min()) if (gaps > 0).any() else span
        shift = min(0.5 * step, 0.12 * span) / max(len(methods), 1)
    else:
        x = np.arange(len(values), dtype=float)
        shift = 0.5 / max(len(methods), 1)
    for j, m in enumerate(methods):
        g = table[table["method"] == m].set_index(by).reindex(values)
        v = g["rate"].to_numpy(dtype=float)
        err = np.vstack([v - g["ci_low"].to_numpy(float), g["ci_high"].to_numpy(float) - v])
        pos = x + (j - (len(methods) - 1) / 2) * shift
        style = method_style(m, j)
        ax.errorbar(
            pos,
            v,
            yerr=np.nan_to_num(err),
            marker=style["marker"],
            ls=style["ls"],
            lw=style["lw"],
            color=style["color"],
            mfc=style["mfc"],
            mec=style["color"],
            label=m,
            capsize=2,
        )
    if numeric:
        ax.set_xticks(x, [f"{v:g}" for v in x])
        if len(x) > 5:
            ax.tick_params(axis="x", labelrotation=30)
    else:
        ax.set_xticks(x, [f"{v:g}" if isinstance(v, float) else str(v) for v in values])
    ax.set_xlabel(xlabel if xlabel is not None else CONDITION_LABELS.get(by, by))
    ax.set_ylabel("recognition rate")
    ax.set_ylim(-0.02, 1.05)
    ax.legend(fontsize=7, ncol=2)
    if title:
        ax.set_title(title)
    return ax


def plot_eps_decisions(
    y,
    truth,
    eps: float,
    *,
    labels: Sequence[str] | None = None,
    ax=None,
    title: str | None = None,
):
    """Example outputs y on the colour scale with the certainty zones of ε (thesis Fig. 2.16).

    Each constant c_k carries a coloured band [c_k − ε, c_k + ε] (certain decision {k});
    between bands the robot hesitates. Each example is a row: a marker at its y, filled in
    its true colour, and the decision of :func:`nao_fusion.core.threshold.decide` written beside it
    (✓ certain and right, ✗ certain and wrong, ? hesitation, — no colour).

    Parameters
    ----------
    y : array_like, shape (N,)
        Sugeno outputs (NaN = no colour).
    truth : array_like of str, shape (N,)
        True colour terms.
    eps : float
    labels : sequence of str, optional
        Row labels (e.g. trial ids).
    """
    y = np.asarray(y, dtype=float)
    truth = np.asarray(truth, dtype=object)
    if y.ndim != 1 or truth.shape != y.shape:
        raise ValueError(
            f"y, truth: expected two 1-D arrays of the same length, got {y.shape}, {truth.shape}"
        )
    lower, upper, certain = threshold.decide(y, eps)
    ax = new_axes(ax, figsize=(8, 0.35 * len(y) + 1.2))
    n = len(y)
    for name in colours.COLOURS:
        c = colours.SCALE[name]
        ax.axvspan(c - eps, c + eps, color=colours.DISPLAY_RGB[name], alpha=0.35, lw=0)
        ax.axvline(c, color=colours.DISPLAY_RGB[name], lw=0.8)
    rgb = decision_rgb(lower, upper, certain)
    for i in range(n):
        row = n - 1 - i
        t = str(truth[i])
        if np.isnan(y[i]):
            text = "— no colour"
        elif certain[i]:
            name = colours.COLOURS[lower[i]]
            text = f"{'✓' if name == t else '✗'} {name}"
        else:
            text = f"? {{{colours.COLOURS[lower[i]]}, {colours.COLOURS[upper[i]]}}}"
        if np.isfinite(y[i]):
            ax.scatter([y[i]], [row], s=60, color=colours.DISPLAY_RGB[t], edgecolors="k", zorder=3)
            ax.text(
                y[i] + 0.12,
                row,
                text,
                va="center",
                fontsize=7,
                color="0.1",
                bbox=dict(fc=rgb[i], ec="none", alpha=0.6, pad=1),
            )
        else:
            ax.text(0.6, row, f"{text} (true {t})", va="center", fontsize=7)
    ax.set_xlim(0.5, 10.5)
    ax.set_ylim(-0.8, n - 0.2)
    ax.set_xticks([colours.SCALE[c] for c in colours.COLOURS], list(colours.COLOURS), rotation=30)
    ax.set_yticks(
        np.arange(n)[::-1], list(labels) if labels is not None else [str(t) for t in truth]
    )
    ax.grid(False)
    ax.set_title(title or f"ε = {eps:g}")
    return ax


def plot_eps_grid(
    y,
    truth,
    eps_values: Sequence[float],
    *,
    labels: Sequence[str] | None = None,
    rates: pd.DataFrame | None = None,
):
    """Static stand-in for the ε slider: :func:`plot_eps_decisions` for a few ε side by side.

    Parameters
    ----------
    y, truth, labels : see :func:`plot_eps_decisions`
    eps_values : sequence of float
        One panel per value.
    rates : DataFrame, optional
        Overall rates per ε (``eps``, ``metric``, ``value``, e.g. from
        :func:`nao_fusion.evaluation.rates.detection_rates` with ``colour == "all"``); when given,
        the gross / reliable / coverage values are written in each panel's title.

    Returns
    -------
    Figure
    """
    eps_values = list(eps_values)
    if not eps_values:
        raise ValueError("eps_values: expected at least one threshold")
    n = len(np.atleast_1d(y))
    fig, axes = plt.subplots(
        1,
        len(eps_values),
        figsize=(3.6 * len(eps_values), 0.32 * n + 2.0),
        sharey=True,
        constrained_layout=True,
    )
    for i, (ax, e) in enumerate(zip(np.atleast_1d(axes), eps_values, strict=True)):
        title = f"ε = {e:g}"
        if rates is not None:
            require_columns(rates, ["eps", "metric", "value"], "rates")
            r = rates[np.isclose(rates["eps"], e)]
            if "colour" in r.columns:
                r = r[r["colour"] == "all"]
            v = r.groupby("metric")["value"].first()
            title += "".join(
                f"\n{m} {v[m]:.2f}" for m in ("gross", "reliable", "coverage") if m in v.index
            )
        plot_eps_decisions(y, truth, e, labels=labels, ax=ax, title=title)
        ax.set_xticks([colours.SCALE[c] for c in colours.COLOURS], list(range(1, 10)), rotation=0)
        if i:
            ax.tick_params(labelleft=False)
    return fig


def plot_worked_example(example: dict[str, pd.DataFrame], *, title: str | None = None):
    """The steps of one fusion (thesis Tables 3.1–3.5 / 3.6–3.10) as three bar panels.

    Parameters
    ----------
    example : dict of DataFrame
        :func:`nao_fusion.studies.colour_fusion.worked_example` (``masses``, ``discounted``,
        ``combined``, ``decisions``).

    Returns
    -------
    Figure
        Panels: camera masses before (solid) and after (hatched) discounting; fused masses per
        rule; pignistic probability of the colours each source or rule supports.
    """
    for key in ("masses", "discounted", "combined", "decisions"):
        if key not in example:
            raise ValueError(f"example: missing table {key!r} (expected worked_example output)")
    raw = example["masses"].set_index("focal set")
    disc = example["discounted"].set_index("focal set")
    comb = example["combined"].set_index("focal set")
    dec = example["decisions"].set_index("source")
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8), constrained_layout=True)

    sets = list(dict.fromkeys([*raw.index, *disc.index]))
    raw, disc = raw.reindex(sets).fillna(0.0), disc.reindex(sets).fillna(0.0)
    x = np.arange(len(sets))
    cams = list(raw.columns)
    w = 0.8 / (2 * len(cams))
    for j, cam in enumerate(cams):
        c = method_colour(cam, j)
        base = x + (2 * j - (2 * len(cams) - 1) / 2) * w
        axes[0].bar(base, raw[cam], w, color=c, label=cam)
        axes[0].bar(base + w, disc[cam], w, color=c, alpha=0.45, hatch="//", label=f"{cam} disc.")
    axes[0].set_xticks(x, sets, rotation=25, ha="right")
    axes[0].set_ylabel("mass")
    axes[0].set_ylim(0, 1.05)
    axes[0].legend(fontsize=7, ncol=2)
    axes[0].set_title("camera masses, raw and discounted")

    comb = comb[(comb > 1e-3).any(axis=1)]
    x = np.arange(len(comb))
    rules = list(comb.columns)
    w = 0.8 / len(rules)
    for j, r in enumerate(rules):
        pos = x + (j - (len(rules) - 1) / 2) * w
        c = method_colour(r, j)
        axes[1].bar(
            pos,
            comb[r],
            w,
            color=c,
            hatch=RULE_HATCH.get(rule_of(r), ""),
            edgecolor="white" if is_dark(c) else "0.15",
            lw=0,
            label=r,
        )
    axes[1].set_xticks(x, list(comb.index), rotation=25, ha="right")
    axes[1].set_ylim(0, 1.05)
    axes[1].legend(fontsize=7)
    axes[1].set_title("fused masses")

    betp = dec[list(colours.COLOURS)]
    keep = [c for c in colours.COLOURS if (betp[c] > 1.5 / len(colours.COLOURS) - 1e-9).any()]
    keep = keep or list(colours.COLOURS)
    x = np.arange(len(keep))
    w = 0.8 / len(betp)
    for j, src in enumerate(betp.index):
        pos = x + (j - (len(betp) - 1) / 2) * w
        label = f"{src} → {dec.loc[src, 'decision']}"
        c = method_colour(src, j)
        axes[2].bar(
            pos,
            betp.loc[src, keep],
            w,
            color=c,
            hatch=RULE_HATCH.get(rule_of(src), ""),
            edgecolor="white" if is_dark(c) else "0.15",
            lw=0,
            label=label,
        )
    axes[2].set_xticks(x, keep)
    axes[2].set_ylim(0, 1.05)
    axes[2].set_ylabel("BetP")
    axes[2].legend(fontsize=7)
    axes[2].set_title("pignistic probability and decision")
    if title:
        fig.suptitle(title)
    return fig


def plot_paired_differences(
    diffs: pd.DataFrame, *, label: str = "label", ax=None, title: str | None = None
):
    """Forest plot of paired differences (better − baseline) with their bootstrap intervals.

    Parameters
    ----------
    diffs : DataFrame
        One row per comparison: ``label`` column, ``value``, ``ci_low``, ``ci_high`` (e.g.
        :func:`nao_fusion.studies.colour_fusion.paired_difference` results, or claim rows).
        An interval entirely right of 0 is drawn filled blue (the better method wins), entirely
        left of 0 filled orange (it loses), else open grey (colourblind-safe pair).
    """
    require_columns(diffs, [label, "value", "ci_low", "ci_high"], "diffs")
    ax = new_axes(ax, figsize=(7, 0.42 * len(diffs) + 1.0))
    n = len(diffs)
    rows = np.arange(n)[::-1]
    v = diffs["value"].to_numpy(float)
    lo, hi = diffs["ci_low"].to_numpy(float), diffs["ci_high"].to_numpy(float)
    wins = lo > 0
    loses = hi < 0
    colour = np.where(wins, "#2166ac", np.where(loses, "#e08214", "0.4"))  # blue / orange: CB-safe
    for r, vi, a, b, c, w in zip(rows, v, lo, hi, colour, wins | loses, strict=True):
        ax.plot([a, b], [r, r], color=c, lw=2)
        ax.plot([vi], [r], "o", color=c, mfc=c if w else "white", ms=7)
    ax.axvline(0, color="0.2", lw=0.8)
    ax.set_yticks(rows, list(diffs[label]))
    ax.set_xlabel("difference of recognition rates (95 % paired bootstrap interval)")
    ax.grid(axis="y", visible=False)
    if title:
        ax.set_title(title)
    return ax


def crop_around(image: np.ndarray, x: float, y: float, r: float, zoom: float = 4.0) -> np.ndarray:
    """The square of half-side ``zoom · r`` pixels around a ball centred at (x, y), clipped.

    Parameters
    ----------
    image : ndarray, shape (H, W) or (H, W, C)
    x, y, r : float
        Centre column, centre row and radius of the ball (pixels; a radius below 8 px is
        taken as 8 so that far balls still get some context).
    zoom : float
        Half-side of the crop in radii.
    """
    image = np.asarray(image)
    if image.ndim not in (2, 3):
        raise ValueError(f"image: expected shape (H, W) or (H, W, C), got {image.shape}")
    if not all(np.isfinite([x, y, r])):
        raise ValueError(f"x, y, r: expected finite pixel coordinates, got {(x, y, r)}")
    half = round(zoom * max(float(r), 8.0))
    cx, cy = round(float(x)), round(float(y))
    h, w = image.shape[:2]
    if not (0 <= cx < w and 0 <= cy < h):
        raise ValueError(f"x, y: centre {(cx, cy)} outside the {w}x{h} image")
    return image[max(cy - half, 0) : cy + half, max(cx - half, 0) : cx + half]


def plot_ball_views(
    images: dict[str, np.ndarray],
    circles: dict[str, tuple[float, float, float]],
    *,
    zoom: float = 4.0,
    title: str | None = None,
):
    """One ball seen by several cameras: a crop of each camera's image around it (Figs 3.12, 3.15).

    Parameters
    ----------
    images : dict {camera: ndarray (H, W, 3)}
        Each camera's RGB image (e.g. ``datasets.load_image``).
    circles : dict {camera: (x, y, r)}
        The ball's centre and radius in that image (pixels; e.g. the ``true_x``, ``true_y``,
        ``true_r`` columns of a balls table).

    Returns
    -------
    Figure
    """
    if not images:
        raise ValueError("images: expected at least one camera image")
    missing = [c for c in images if c not in circles]
    if missing:
        raise ValueError(f"circles: no ball position for camera(s) {missing}")
    fig, axes = plt.subplots(1, len(images), figsize=(3.6 * len(images), 3.6), squeeze=False)
    for ax, (cam, img) in zip(axes[0], images.items(), strict=True):
        ax.imshow(crop_around(img, *circles[cam], zoom=zoom))
        ax.set_title(f"{cam} camera")
        ax.axis("off")
    if title:
        fig.suptitle(title)
    return fig
