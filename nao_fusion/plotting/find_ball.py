"""Figures of the find-the-ball episodes (thesis Appendix B): the animation and the metrics.

The animation (:func:`episode_frames`, :func:`save_gif`) shows, view by view, NAO's image and
the IP camera's image with their detections (circles in the colour the Sugeno system named),
a map of the room seen from above with the head's field of view and the tracks, and the
fused BetP of the requested colour of every track against τ. Frames are drawn by matplotlib
(Agg, fixed size and dpi) and written by Pillow with one adaptive palette per frame and no
timestamps, so the same episode gives the same GIF bytes.
"""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.patches import Circle, Wedge

from nao_fusion.core import colours
from nao_fusion.plotting.style import require_columns

__all__ = [
    "episode_frames",
    "fit_figure",
    "fit_groups",
    "metrics_figure",
    "paired_figure",
    "recognition_figure",
    "save_gif",
    "tau_sweep_figure",
]


def _colour_of(y: float):
    if not np.isfinite(y):
        return (0.5, 0.5, 0.5)
    k = int(np.round(y) - 1) % len(colours.COLOURS)
    return colours.DISPLAY_RGB[colours.COLOURS[k]]


def _draw_image(ax, image, detections, title: str) -> None:
    ax.imshow(image, interpolation="nearest")
    for d in detections:
        ax.add_patch(Circle((d.u, d.v), d.r, fill=False, lw=1.6, ec=_colour_of(d.y_sugeno)))
        ax.add_patch(Circle((d.u, d.v), d.r + 1.5, fill=False, lw=0.6, ec="white"))
    ax.set_title(title, fontsize=8)
    ax.set_xticks([])
    ax.set_yticks([])


def _draw_map(ax, result, trace, k: int, yaw: float, answer_xy=None) -> None:
    scene = result.setup.scene
    for b in scene.balls:
        ax.add_patch(Circle(b.position, 0.07, color=colours.DISPLAY_RGB[b.colour], zorder=3))
        if b.colour == result.setup.requested:
            ax.add_patch(Circle(b.position, 0.14, fill=False, ec="black", lw=1.0, zorder=3))
    for box in scene.distractors:
        ax.add_patch(
            plt.Rectangle(
                (box.position[0] - box.size[0] / 2, box.position[1] - box.size[1] / 2),
                box.size[0],
                box.size[1],
                color=(0.6, 0.6, 0.6),
                zorder=2,
            )
        )
    ax.add_patch(Wedge((0, 0), 3.0, yaw - 30.45, yaw + 30.45, color=(0.3, 0.5, 0.9), alpha=0.2))
    ax.plot([0], [0], marker="^", color="black", ms=7, zorder=4)
    ax.plot([-0.4], [0.9], marker="s", color="dimgray", ms=6, zorder=4)
    ax.text(-0.4, 1.05, "IP", fontsize=6, ha="center")
    if k < len(trace.positions):
        for pos in trace.positions[k]:
            ax.plot(*pos, marker="x", color="black", ms=5, mew=1.0, zorder=5)
    if answer_xy is not None:
        ax.plot(*answer_xy, marker="o", mfc="none", mec="red", ms=14, mew=1.5, zorder=6)
    ax.set_xlim(-0.8, 3.2)
    ax.set_ylim(-2.8, 2.8)
    ax.invert_xaxis()  # seen from above with the robot looking up the page: +y to the left
    ax.set_aspect("equal")
    ax.set_title("room from above (x: tracks)", fontsize=8)
    ax.tick_params(labelsize=6)


def _draw_bars(ax, result, trace, k: int, tau: float) -> None:
    req = colours.colour_index(result.setup.requested)
    betp = trace.betp[k] if k < len(trace.betp) else np.zeros((0, 9))
    values = betp[:, req] if betp.shape[0] else np.zeros(0)
    names = [colours.COLOURS[int(np.argmax(b))] for b in betp]
    x = np.arange(len(values))
    ax.bar(x, values, color=[colours.DISPLAY_RGB[n] for n in names], edgecolor="black", lw=0.5)
    ax.axhline(tau, color="black", ls="--", lw=0.8)
    ax.text(
        len(values) - 0.5 if len(values) else 0.5,
        tau + 0.02,
        f"τ = {tau:g}",
        fontsize=6,
        ha="right",
    )
    ax.set_ylim(0, 1)
    ax.set_xlim(-0.6, max(len(values), 1) - 0.4)
    ax.set_xticks(x)
    ax.set_xticklabels([f"{i}" for i in x], fontsize=6)
    ax.set_xlabel("track (bar colour: its most probable colour)", fontsize=7)
    ax.set_ylabel(f"fused BetP({result.setup.requested})", fontsize=7)
    ax.tick_params(labelsize=6)


def _to_rgb(fig) -> np.ndarray:
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


def episode_frames(result, method_label: str, *, answer: dict | None = None) -> list[np.ndarray]:
    """The frames of an episode's animation, RGB uint8, one per view (plus the answer).

    Parameters
    ----------
    result : nao_fusion.studies.find_ball.EpisodeResult
        With images kept (``keep_images=True``).
    method_label : str
        The method whose tracks and BetP are drawn (e.g. ``"nao+ip/dempster"``).
    answer : dict, optional
        ``centre_on``'s output plus ``"text"``: a last frame with the centred view.

    Returns
    -------
    list of ndarray (H, W, 3) uint8
    """
    if method_label not in result.traces:
        raise ValueError(
            f"method_label: expected one of {sorted(result.traces)}, got {method_label!r}"
        )
    trace = result.traces[method_label]
    if not result.views or "nao" not in result.views[0].images:
        raise ValueError("result: expected views with images (run_episode(..., keep_images=True))")
    frames = []
    last = trace.stop_view
    for view in result.views[: last + 1]:
        fig = plt.figure(figsize=(8.0, 5.0), dpi=80)
        grid = fig.add_gridspec(2, 3, height_ratios=[1.0, 0.8])
        nao = [d for d in view.detections if d.camera == "nao"]
        _draw_image(
            fig.add_subplot(grid[0, 0]),
            view.images["nao"],
            nao,
            f"NAO, head yaw {view.yaw_deg:+.0f}°, pitch {view.pitch_deg:.0f}°",
        )
        if "ip" in view.images and "ip" in trace.method.cameras:
            ip = [d for d in view.detections if d.camera == "ip"]
            _draw_image(fig.add_subplot(grid[0, 1]), view.images["ip"], ip, "IP camera")
        else:
            ax = fig.add_subplot(grid[0, 1])
            ax.axis("off")
            ax.text(0.5, 0.5, "IP camera not used", ha="center", va="center", fontsize=8)
        _draw_map(fig.add_subplot(grid[0, 2]), result, trace, view.index, view.yaw_deg)
        _draw_bars(fig.add_subplot(grid[1, :]), result, trace, view.index, result.tau)
        status = f"view {view.index + 1}, t = {view.time_s:.1f} s"
        if view.index == last:
            status += " — " + ("found" if trace.found else "scan ended")
        fig.suptitle(
            f"“find the {result.setup.requested} ball” — {method_label} — {status}", fontsize=9
        )
        fig.subplots_adjust(left=0.06, right=0.98, top=0.9, bottom=0.1, wspace=0.15, hspace=0.35)
        frames.append(_to_rgb(fig))
        plt.close(fig)
    if answer is not None:
        fig = plt.figure(figsize=(8.0, 5.0), dpi=80)
        grid = fig.add_gridspec(1, 2, width_ratios=[1.3, 1.0])
        ax = fig.add_subplot(grid[0, 0])
        dets = [answer["detection"]] if answer.get("detection") is not None else []
        _draw_image(
            ax,
            answer["image"],
            dets,
            f"head turned to the ball: yaw {answer['yaw_deg']:+.0f}°, pitch {answer['pitch_deg']:.0f}°",
        )
        _draw_map(
            fig.add_subplot(grid[0, 1]),
            result,
            trace,
            last,
            answer["yaw_deg"],
            answer_xy=answer.get("position_m"),
        )
        fig.suptitle(answer.get("text", ""), fontsize=10)
        fig.subplots_adjust(left=0.04, right=0.98, top=0.88, bottom=0.08, wspace=0.1)
        frames.append(_to_rgb(fig))
        plt.close(fig)
    return frames


def save_gif(frames: list[np.ndarray], path, *, seconds_per_frame: float = 1.2) -> Path:
    """Write RGB frames as an animated GIF (Pillow, adaptive palette, loops forever).

    The bytes depend only on the frames: no timestamp or comment is written.
    """
    from PIL import Image

    if not frames:
        raise ValueError("frames: expected at least one frame")
    images = [
        Image.fromarray(np.asarray(f, dtype=np.uint8)).quantize(
            colors=255, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE
        )
        for f in frames
    ]
    buffer = io.BytesIO()
    images[0].save(
        buffer,
        format="GIF",
        save_all=True,
        append_images=images[1:],
        duration=round(seconds_per_frame * 1000),
        loop=0,
        optimize=False,
    )
    path = Path(path)
    path.write_bytes(buffer.getvalue())
    return path


def _metric(summary: pd.DataFrame, metric: str, tau: float) -> pd.DataFrame:
    sub = summary[(summary["metric"] == metric) & np.isclose(summary["tau"], tau)]
    return sub.set_index("method")


def metrics_figure(summary: pd.DataFrame, tau: float) -> plt.Figure:
    """Success, wrong-ball rate and views to a decision per method at ``tau``, with intervals.

    ``summary`` is :func:`nao_fusion.studies.find_ball.summary_table`'s output.
    """
    require_columns(summary, ["tau", "method", "metric", "value", "ci_low", "ci_high"], "summary")
    fig, axes = plt.subplots(1, 3, figsize=(10.5, 3.4))
    panels = (
        ("success", "success rate"),
        ("wrong_ball", "wrong-ball rate"),
        ("views_to_decision", "views to a decision"),
    )
    for ax, (metric, label) in zip(axes, panels, strict=True):
        sub = _metric(summary, metric, tau)
        y = np.arange(len(sub))
        colour = ["tab:orange" if m.startswith("nao+ip") else "tab:blue" for m in sub.index]
        ax.barh(y, sub["value"], color=colour, alpha=0.8)
        err = np.vstack([sub["value"] - sub["ci_low"], sub["ci_high"] - sub["value"]])
        ax.errorbar(sub["value"], y, xerr=np.nan_to_num(err), fmt="none", ecolor="black", lw=1)
        ax.set_yticks(y)
        ax.set_yticklabels(sub.index if ax is axes[0] else [])
        ax.set_xlabel(label)
        if metric != "views_to_decision":
            ax.set_xlim(0, 1)
    fig.suptitle(f"find the ball, τ = {tau:g} (95 % bootstrap intervals over episodes)")
    fig.tight_layout()
    return fig


def tau_sweep_figure(summary: pd.DataFrame) -> plt.Figure:
    """Success and wrong-ball rates against the stopping threshold τ, one line per method.

    ``summary`` is :func:`nao_fusion.studies.find_ball.summary_table` over every τ; every
    point carries its 95 % bootstrap interval over episodes. Methods are shifted slightly
    along τ so that equal rates (Dempster, Yager and Florea often agree) stay visible.
    """
    require_columns(summary, ["tau", "method", "metric", "value", "ci_low", "ci_high"], "summary")
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 3.8), sharex=True)
    methods = list(dict.fromkeys(summary["method"]))
    taus = np.sort(summary["tau"].unique())
    step = 0.6 * (np.min(np.diff(taus)) if taus.size > 1 else 0.1) / max(len(methods), 1)
    for ax, (metric, label) in zip(
        axes, (("success", "success rate"), ("wrong_ball", "wrong-ball rate")), strict=True
    ):
        for i, method in enumerate(methods):
            sub = summary[(summary["method"] == method) & (summary["metric"] == metric)]
            sub = sub.sort_values("tau")
            x = sub["tau"].to_numpy(float) + (i - (len(methods) - 1) / 2) * step
            y = sub["value"].to_numpy(float)
            err = np.vstack([y - sub["ci_low"], sub["ci_high"] - y])
            style = "-" if method.startswith("nao+ip") else "--"
            ax.errorbar(
                x,
                y,
                yerr=np.nan_to_num(err),
                fmt=style,
                marker="o",
                ms=3,
                lw=1,
                capsize=2,
                label=method,
            )
        ax.set_xticks(taus)
        ax.set_xlabel("stopping threshold τ (fused BetP of the requested colour)")
        ax.set_ylabel(label)
        ax.set_ylim(0, 1 if metric == "success" else None)
    axes[0].legend(fontsize=6, ncol=2)
    fig.suptitle(
        "the threshold τ trades success for wrong balls (95 % bootstrap intervals over episodes)",
        fontsize=9,
    )
    fig.tight_layout()
    return fig


def paired_figure(gain: pd.DataFrame, rules: pd.DataFrame, tau: float) -> plt.Figure:
    """The paired differences at ``tau``, with their intervals and verdicts.

    Left: NAO + IP − NAO alone per rule (:func:`nao_fusion.studies.find_ball.fusion_gain`);
    right: each rule − its reference per camera set
    (:func:`nao_fusion.studies.find_ball.rule_comparison`, several rules concatenated). One
    row per comparison, success and wrong-ball differences side by side; an interval that
    crosses 0 is drawn hollow (inconclusive).
    """
    require_columns(
        gain, ["tau", "rule", "metric", "value", "ci_low", "ci_high", "verdict"], "gain"
    )
    require_columns(
        rules,
        ["rule", "against", "tau", "cameras", "metric", "value", "ci_low", "ci_high", "verdict"],
        "rules",
    )
    g = gain[np.isclose(gain["tau"], tau)].assign(label=lambda d: "fused − NAO, " + d["rule"])
    r = rules[np.isclose(rules["tau"], tau)].assign(
        label=lambda d: d["rule"] + " − " + d["against"] + ", " + d["cameras"]
    )
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 0.45 * max(len(g), len(r)) / 2 + 2.2))
    for ax, table, title in zip(
        axes, (g, r), ("camera sets (paired)", "rules (paired)"), strict=True
    ):
        labels = list(dict.fromkeys(table["label"]))
        y = np.arange(len(labels))
        for offset, (metric, colour) in zip(
            (-0.15, 0.15), (("success", "tab:green"), ("wrong_ball", "tab:red")), strict=True
        ):
            sub = table[table["metric"] == metric].set_index("label").reindex(labels)
            crosses = (sub["ci_low"] <= 0) & (sub["ci_high"] >= 0)
            err = np.vstack([sub["value"] - sub["ci_low"], sub["ci_high"] - sub["value"]])
            ax.errorbar(
                sub["value"], y + offset, xerr=np.nan_to_num(err), fmt="none", ecolor=colour, lw=1
            )
            ax.scatter(
                sub["value"],
                y + offset,
                s=22,
                label=metric.replace("_", " "),
                facecolors=np.where(crosses, "white", colour),
                edgecolors=colour,
                zorder=3,
            )
        ax.axvline(0, color="black", lw=0.6)
        ax.set_yticks(y)
        ax.set_yticklabels(labels, fontsize=7)
        ax.invert_yaxis()
        ax.set_xlabel("paired difference of rates")
        ax.set_title(title, fontsize=9)
    axes[0].legend(fontsize=7, loc="lower right")
    fig.suptitle(
        f"find the ball, τ = {tau:g}: paired bootstrap differences (hollow: interval holds 0)",
        fontsize=9,
    )
    fig.tight_layout()
    return fig


def recognition_figure(per_colour: pd.DataFrame) -> plt.Figure:
    """Recognition rate per colour with its interval, one series per method.

    ``per_colour``: columns ``method``, ``colour``, ``rate``, ``ci_low``, ``ci_high``.
    """
    require_columns(per_colour, ["method", "colour", "rate", "ci_low", "ci_high"], "per_colour")
    fig, ax = plt.subplots(figsize=(8.0, 3.4))
    methods = list(dict.fromkeys(per_colour["method"]))
    width = 0.8 / max(len(methods), 1)
    x = np.arange(len(colours.COLOURS))
    for i, method in enumerate(methods):
        sub = (
            per_colour[per_colour["method"] == method].set_index("colour").reindex(colours.COLOURS)
        )
        err = np.vstack([sub["rate"] - sub["ci_low"], sub["ci_high"] - sub["rate"]])
        ax.bar(
            x + (i - (len(methods) - 1) / 2) * width, sub["rate"], width, label=method, alpha=0.85
        )
        ax.errorbar(
            x + (i - (len(methods) - 1) / 2) * width,
            sub["rate"],
            yerr=err,
            fmt="none",
            ecolor="black",
            lw=0.8,
        )
    ax.set_xticks(x)
    ax.set_xticklabels(colours.COLOURS)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("recognised (top-1)")
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title("spoken commands recognised, per colour (95 % Wilson intervals)", fontsize=9)
    fig.tight_layout()
    return fig


def fit_groups(command_fits: dict, sentences: pd.DataFrame, suffix: str = "") -> pd.DataFrame:
    """The ``fits`` of :func:`fit_figure`: the commands' fits per grid, then the sentences
    outside the grammar per grid and kind, each group named "<what>, <grid> voices<suffix>".

    Parameters
    ----------
    command_fits : dict
        Grid name → the fits (nats per frame) of its commands.
    sentences : DataFrame
        Out-of-grammar trials with ``grid``, ``kind`` and ``fit``.
    suffix : str
        Appended to every group's name (e.g. ", adapted").
    """
    require_columns(sentences, ["grid", "kind", "fit"], "sentences")
    parts = [
        pd.DataFrame({"group": f"commands, {grid.replace(' ', '-')} voices{suffix}", "fit": f})
        for grid, f in command_fits.items()
    ]
    parts += [
        pd.DataFrame({"group": f"{kind}, {grid.replace(' ', '-')} voices{suffix}", "fit": g["fit"]})
        for (grid, kind), g in sentences.groupby(["grid", "kind"], sort=False)
    ]
    return pd.concat(parts, ignore_index=True)


def fit_figure(fits: pd.DataFrame, threshold: float) -> plt.Figure:
    """How well the best registered phrase fits each utterance, by kind, against the threshold.

    Parameters
    ----------
    fits : DataFrame
        ``group`` (e.g. "commands, tuning voices", "unrelated, held-out voices") and ``fit``
        (nats per frame; −inf where no phrase could be aligned, drawn at the left edge).
    threshold : float
        The out-of-grammar fit below which an utterance is not acted on.
    """
    require_columns(fits, ["group", "fit"], "fits")
    groups = list(dict.fromkeys(fits["group"]))
    finite = fits["fit"][np.isfinite(fits["fit"])]
    left = min(float(finite.min()) if len(finite) else threshold, threshold) - 0.3
    fig, ax = plt.subplots(figsize=(8.0, 0.45 * len(groups) + 1.4))
    rng = np.random.default_rng(0)  # vertical jitter only, for legibility
    for i, group in enumerate(groups):
        f = fits.loc[fits["group"] == group, "fit"].to_numpy(float)
        x = np.where(np.isfinite(f), f, left + 0.05)
        y = len(groups) - 1 - i + rng.uniform(-0.18, 0.18, size=x.size)
        # blue, not green: passing the fit test is not being acted on (the confidence decides too)
        colour = np.where(x >= threshold, "tab:blue", "tab:red")
        ax.scatter(x, y, s=10, c=colour, alpha=0.7, linewidths=0)
    ax.axvline(threshold, color="0.2", lw=1, ls="--")
    ax.text(threshold, len(groups) - 0.45, f" threshold {threshold:g}", fontsize=7, va="bottom")
    ax.set_yticks(range(len(groups))[::-1], groups, fontsize=8)
    ax.set_xlim(left, 0.1)
    ax.set_ylim(-0.6, len(groups) - 0.2)
    ax.set_xlabel(
        "fit of the best registered phrase: its log-likelihood − a free phone loop's, "
        "per 10 ms frame (nats)",
        fontsize=8,
    )
    ax.set_title(
        "blue: fit at or above the threshold (passes this test; the confidence test still "
        "applies)\nred: below it, out of the grammar; at the left edge: no phrase aligned",
        fontsize=9,
    )
    ax.grid(axis="y", visible=False)
    fig.tight_layout()
    return fig
