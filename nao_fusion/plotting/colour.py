"""Plot helpers for the colour notebooks (01 colour spaces, 02 Sugeno colour detection).

Every function draws on a matplotlib Axes (created when not given) and returns it, or a
Figure for multi-panel plots; data come from :mod:`nao_fusion.core.fuzzy`,
:mod:`nao_fusion.core.threshold` and :mod:`nao_fusion.data.naming`.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from nao_fusion.core import colours, threshold
from nao_fusion.core.fuzzy import LinguisticVariable, SugenoSystem
from nao_fusion.plotting.style import new_axes, require_columns

__all__ = [
    "decision_rgb",
    "plot_ab_plane",
    "plot_decision_surface",
    "plot_hue_circle",
    "plot_memberships",
    "plot_risk_coverage",
    "plot_system_memberships",
    "plot_white_balance_effect",
    "scale_legend",
]

#: "no colour" (no rule fired) is drawn dark: every hesitation mix is pale (each channel ≥ 0.45),
#: so the two can never be confused.
NO_COLOUR_RGB = (0.2, 0.2, 0.2)
#: the hatch drawn over hesitations in the decision surfaces and in their legend
HESITATION_HATCH = "////"


def _check_system(system) -> None:
    if not isinstance(system, SugenoSystem):
        raise TypeError(f"system: expected a SugenoSystem, got {type(system).__name__}")


def plot_memberships(variable: LinguisticVariable, ax=None, n: int = 721):
    """Membership functions of one input variable (like thesis Figs 2.13 and 2.14)."""
    if not isinstance(variable, LinguisticVariable):
        raise TypeError(f"variable: expected a LinguisticVariable, got {type(variable).__name__}")
    ax = new_axes(ax)
    lo, hi = variable.range
    x = np.linspace(lo, hi, n)
    mu = variable.memberships(x)
    for k, label in enumerate(variable.labels):
        colour = colours.DISPLAY_RGB.get(label, None)
        if label == "magenta":
            colour = (0.85, 0.2, 0.75)
        ax.plot(x, mu[:, k], label=label, color=colour, lw=2)
    ax.set_xlim(lo, hi)
    ax.set_ylim(-0.02, 1.05)
    unit = f" ({variable.unit})" if variable.unit and variable.unit != "1" else ""
    ax.set_xlabel(f"{variable.name}{unit}")
    ax.set_ylabel("membership μ")
    ax.legend(
        fontsize=8,
        ncol=min(4, len(variable.labels)),
        loc="upper center",
        bbox_to_anchor=(0.5, 1.22),
        frameon=False,
    )
    return ax


def plot_system_memberships(system: SugenoSystem, *, title: str | None = None):
    """One panel per input variable of a Sugeno system; returns the Figure."""
    _check_system(system)
    n = system.n_inputs
    fig, axes = plt.subplots(n, 1, figsize=(7.0, 2.4 * n), constrained_layout=True)
    for ax, var in zip(np.atleast_1d(axes), system.variables, strict=True):
        plot_memberships(var, ax)
    if title:
        fig.suptitle(title)
    return fig


def decision_rgb(lower, upper, certain) -> np.ndarray:
    """Display colour of ε decisions.

    Parameters
    ----------
    lower, upper, certain : array_like
        The ε decision of :func:`nao_fusion.core.threshold.decide`.

    Returns
    -------
    ndarray, shape (..., 3), float in [0, 1]
        The colour itself for a certain decision; a pale mix of the two colours for a
        hesitation (every channel ≥ 0.45); dark grey :data:`NO_COLOUR_RGB` for no colour.
    """
    lower = np.asarray(lower)
    upper = np.asarray(upper)
    palette = np.array([colours.DISPLAY_RGB[c] for c in colours.COLOURS])
    lo = palette[np.clip(lower, 0, None)]
    up = palette[np.clip(upper, 0, None)]
    mix = 0.5 * (lo + up) * 0.55 + 0.45  # paler: hesitation
    out = np.where(np.asarray(certain)[..., None], lo, mix)
    return np.where((lower == threshold.NO_COLOUR)[..., None], NO_COLOUR_RGB, out)


def scale_legend(
    ax, *, hesitation: bool = True, hatched: bool = False, loc: str = "upper left", **kw
):
    """Legend patches for the nine colours, hesitation and no colour.

    Parameters
    ----------
    ax : matplotlib Axes
    hesitation : bool
        Add the hesitation patch (a pale mix, here of red and brown).
    hatched : bool
        Draw the hesitation patch hatched, as :func:`plot_decision_surface` draws hesitations.
    loc, **kw
        Passed to ``ax.legend``.
    """
    from matplotlib.patches import Patch

    handles = [
        Patch(color=colours.DISPLAY_RGB[c], label=f"{colours.SCALE[c]} {c}")
        for c in colours.COLOURS
    ]
    if hesitation:
        red, brown = colours.COLOURS.index("red"), colours.COLOURS.index("brown")
        pale = decision_rgb(np.array(red), np.array(brown), np.array(False))
        handles.append(
            Patch(
                facecolor=pale,
                edgecolor="0.35" if hatched else pale,
                hatch=HESITATION_HATCH if hatched else None,
                label="hesitation {k, k′}: pale mix\nof the two (e.g. red | brown)",
            )
        )
    handles.append(Patch(color=NO_COLOUR_RGB, label="no colour (no rule fired)"))
    ax.legend(handles=handles, loc=loc, fontsize=7, **kw)
    return ax


def plot_decision_surface(
    system: SugenoSystem, *, s: float = 0.9, eps: float = 0.25, ax=None, n: int = 361
):
    """Decided colour over hue × value at fixed saturation (HSV rule base).

    Parameters
    ----------
    system : SugenoSystem with inputs (H, S, V)
    s : float
        Saturation of the slice.
    eps : float
        ε of the decision: certain colours solid, hesitations a pale mix of the two colours
        and hatched, no colour dark grey (legend: :func:`scale_legend` with ``hatched=True``).
    """
    _check_system(system)
    if system.input_names != ("H", "S", "V"):
        raise ValueError(f"system: expected inputs (H, S, V), got {system.input_names}")
    ax = new_axes(ax)
    h = np.linspace(0, 360, n)
    v = np.linspace(0, 1, 201)
    hh, vv = np.meshgrid(h, v)
    x = np.stack([np.mod(hh, 360), np.full_like(hh, s), vv], axis=-1)
    y = system.evaluate(x)
    lower, upper, certain = threshold.decide(y, eps)
    img = decision_rgb(lower, upper, certain)
    ax.imshow(img, origin="lower", extent=(0, 360, 0, 1), aspect="auto", interpolation="nearest")
    hesitating = (~np.asarray(certain) & (np.asarray(lower) != threshold.NO_COLOUR)).astype(float)
    if hesitating.any():
        with plt.rc_context({"hatch.color": "0.35", "hatch.linewidth": 0.6}):
            ax.contourf(
                hh, vv, hesitating, levels=[0.5, 1.5], colors="none", hatches=[HESITATION_HATCH]
            )
    ax.set_xlabel("H (degree)")
    ax.set_ylabel("V")
    ax.set_title(f"S = {s:g}, ε = {eps:g}")
    ax.grid(False)
    return ax


def plot_hue_circle(h_deg, s, rgb, ax=None, *, size: float = 14, title: str | None = None):
    """Points on the HSV hue circle: angle = H, radius = S, drawn in their own colour."""
    if ax is None:
        _, ax = plt.subplots(subplot_kw={"projection": "polar"})
    ax.scatter(
        np.deg2rad(np.asarray(h_deg)),
        np.asarray(s),
        c=np.asarray(rgb),
        s=size,
        edgecolors="0.3",
        linewidths=0.2,
    )
    ax.set_ylim(0, 1.02)
    ax.set_xticks(np.deg2rad(np.arange(0, 360, 30)))
    if title:
        ax.set_title(title)
    return ax


def plot_ab_plane(a, b, rgb, ax=None, *, size: float = 14, title: str | None = None):
    """Points in the CIE a*b* plane, drawn in their own colour."""
    ax = new_axes(ax)
    ax.scatter(
        np.asarray(a), np.asarray(b), c=np.asarray(rgb), s=size, edgecolors="0.3", linewidths=0.2
    )
    ax.axhline(0, color="0.5", lw=0.6)
    ax.axvline(0, color="0.5", lw=0.6)
    ax.set_xlabel("a* (green − / red +)")
    ax.set_ylabel("b* (blue − / yellow +)")
    ax.set_aspect("equal")
    if title:
        ax.set_title(title)
    return ax


def plot_risk_coverage(curves: dict[str, pd.DataFrame], ax=None):
    """Selective risk against coverage (one curve per system), ε marked along each curve."""
    if not isinstance(curves, dict) or not curves:
        raise ValueError("curves: expected a non-empty dict {system name: risk_coverage table}")
    for name, df in curves.items():
        require_columns(df, ("eps", "coverage", "selective_risk"), f"curves[{name!r}]")
        if df.empty:
            raise ValueError(f"curves[{name!r}]: expected rows, got an empty table")
    ax = new_axes(ax)
    for name, df in curves.items():
        (line,) = ax.plot(df["coverage"], df["selective_risk"], marker=".", label=name)
        for e in (0.1, 0.2, 0.3, 0.4, 0.5):
            row = df.iloc[int(np.argmin(np.abs(df["eps"].to_numpy() - e)))]
            ax.annotate(
                f"ε={e:g}",
                (row["coverage"], row["selective_risk"]),
                fontsize=7,
                color=line.get_color(),
                xytext=(3, -9),
                textcoords="offset points",
            )
    ax.set_xlabel("coverage = P(certain decision)")
    ax.set_ylabel("selective risk = P(wrong | certain)")
    ax.legend()
    return ax


#: Marker colours of the white balances (a colourblind-safe pair) in
#: :func:`plot_white_balance_effect`.
WHITE_BALANCE_COLOURS = {"grey_world": "#2166ac", "floor": "#e08214"}


def plot_white_balance_effect(effect: pd.DataFrame, metric: str = "reliable", *, title=None):
    """Paired differences of a rate with − without white balance, per camera and lighting.

    One panel per colour space (rows) × camera (columns, the fused cameras last); in each,
    one line per lighting (``"all"`` on top) and one marker per white balance with its paired
    bootstrap interval. A filled marker is an interval that excludes 0 (the table's
    ``effect`` is ``"helps"`` or ``"hurts"``), an open one an inconclusive difference.
    docs/design.md §4.39.

    Parameters
    ----------
    effect : DataFrame
        :func:`nao_fusion.studies.colour_constancy.white_balance_effect`.
    metric : str
        One of its metrics (``"reliable"``, ``"no_decision"``, ``"error"``).
    title : str, optional

    Returns
    -------
    Figure
    """
    need = ["method", "space", "camera", "lighting", "metric", "difference", "ci_low", "ci_high"]
    require_columns(effect, need, "effect")
    sub = effect[effect["metric"] == metric]
    if sub.empty:
        have = sorted(effect["metric"].unique())
        raise ValueError(f"metric: expected one of {have}, got {metric!r}")
    spaces = list(dict.fromkeys(sub["space"]))
    rig = ("nao", "ip", "webcam")  # the chapter-3 rig's order, other cameras after, fused last
    cameras = sorted(
        sub["camera"].unique(), key=lambda c: (c == "fused", rig.index(c) if c in rig else 3, c)
    )
    lightings = ["all", *sorted(set(sub["lighting"]) - {"all"})]
    methods = list(dict.fromkeys(sub["method"]))
    fig, axes = plt.subplots(
        len(spaces),
        len(cameras),
        figsize=(3.1 * len(cameras) + 1.2, 0.32 * len(lightings) * len(spaces) + 1.6),
        sharex=True,
        sharey=True,
        squeeze=False,
    )
    rows = np.arange(len(lightings))[::-1].astype(float)
    offsets = np.linspace(-0.18, 0.18, len(methods)) if len(methods) > 1 else [0.0]
    for i, space in enumerate(spaces):
        for j, camera in enumerate(cameras):
            ax = axes[i, j]
            cell = sub[(sub["space"] == space) & (sub["camera"] == camera)]
            cell = cell.set_index(["method", "lighting"])
            for method, off in zip(methods, offsets, strict=True):
                colour = WHITE_BALANCE_COLOURS.get(method, "0.3")
                part = cell.loc[method].reindex(lightings)
                lo, hi = part["ci_low"].to_numpy(float), part["ci_high"].to_numpy(float)
                value = part["difference"].to_numpy(float)
                sure = (lo > 0) | (hi < 0)
                y = rows + off
                ax.hlines(y, lo, hi, color=colour, lw=1.6)
                ax.plot(value[sure], y[sure], "o", color=colour, ms=5.5)
                ax.plot(value[~sure], y[~sure], "o", color=colour, mfc="white", ms=5.5)
            ax.axvline(0, color="0.2", lw=0.8)
            ax.set_yticks(rows, lightings)
            ax.grid(axis="y", visible=False)
            ax.set_title(f"{camera} · {space.upper() if space == 'hsv' else 'Lab'}", fontsize=10)
            if i == len(spaces) - 1:
                ax.set_xlabel(f"Δ {metric} rate (with − without)")
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color=WHITE_BALANCE_COLOURS.get(m, "0.3"), marker="o", label=m)
        for m in methods
    ]
    handles.append(Line2D([], [], color="0.4", marker="o", mfc="white", label="interval holds 0"))
    fig.legend(handles=handles, loc="upper right", title="white balance", frameon=False)
    if title:
        fig.suptitle(title)
    fig.tight_layout(rect=(0, 0, 0.9, 1))
    return fig
