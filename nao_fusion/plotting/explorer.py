"""The explorers: widgets that wire controls to the package's computations, and their drawings.

* :class:`Explorer` (notebook 10) — every choice of a chapter-3 fusion setting
  (:class:`nao_fusion.studies.fusion_settings.Setting`): camera set, colour space, rule,
  decision (maximum BetP or rejection τ), ε for all cameras or per camera, discounting, rule
  base. Each change calls :func:`nao_fusion.studies.fusion_settings.explore` (the computation,
  tested there) and redraws :func:`plot_explorer` and the example masses
  (:func:`examples_table`).
* :func:`threshold_explorer` (notebook 03) — one camera's ε decision on example balls
  (thesis Fig. 2.16), with the rates of the whole split
  (:mod:`nao_fusion.studies.threshold_view`).

and the figures of fusion against ε (:func:`plot_fused_rates_vs_eps`,
:func:`plot_camera_eps_surface`, from :mod:`nao_fusion.studies.eps_selection`).

Both explorers draw their view once, statically, when no one is at a front end
(:func:`nao_fusion.config.batch_run`), so that an executed notebook keeps a rendering a reader
without a kernel can see.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from itertools import combinations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from nao_fusion import config
from nao_fusion.core import colours
from nao_fusion.plotting.fusion import plot_eps_decisions
from nao_fusion.plotting.recognition import annotate_confusion, confusion_shares, plot_confusion
from nao_fusion.studies import fusion_settings, threshold_view
from nao_fusion.studies.colour_fusion import set_label
from nao_fusion.studies.fusion_settings import ExplorerView, Setting, SettingData

__all__ = [
    "CAMERA_NAMES",
    "SPACE_NAMES",
    "Explorer",
    "ExplorerFigure",
    "camera_sets",
    "examples_table",
    "explorer",
    "plot_camera_eps_surface",
    "plot_explorer",
    "plot_fused_rates_vs_eps",
    "plot_threshold_view",
    "show_view",
    "threshold_explorer",
    "view_png",
]

#: How the views name the cameras and the colour spaces.
CAMERA_NAMES: dict[str, str] = {"nao": "NAO", "ip": "IP camera", "webcam": "web camera"}
SPACE_NAMES: dict[str, str] = {"hsv": "HSV", "lab": "Lab"}

_METRIC_NAMES = {
    "recognition": "recognition (decision = truth)",
    "coverage": "coverage (a colour decided)",
    "error": "error (decided, wrong)",
    "selective_risk": "selective risk (wrong | decided)",
    "no_decision": "no decision",
}


def camera_sets(cameras: Sequence[str]) -> list[tuple[str, ...]]:
    """Every camera set of ``cameras``: the fused sets (two cameras, then three …), then each
    camera alone."""
    cams = list(cameras)
    sets = [s for k in range(2, len(cams) + 1) for s in combinations(cams, k)]
    return [*sets, *((c,) for c in cams)]


def _error_bars(table: pd.DataFrame) -> np.ndarray:
    return np.vstack(
        [
            np.maximum(table["value"] - table["ci_low"], 0),
            np.maximum(table["ci_high"] - table["value"], 0),
        ]
    )


def _move_bars(bars, error_bars, at: np.ndarray, table: pd.DataFrame, *, horizontal: bool):
    """Resize ``bars`` to ``table["value"]`` and move their ``errorbar(fmt="none")`` container
    ``error_bars`` (segments and caps) to its interval; ``at``: the bars' positions."""
    values, errors = table["value"].to_numpy(float), _error_bars(table)
    for bar, v in zip(bars, values, strict=True):
        (bar.set_width if horizontal else bar.set_height)(v)
    low, high = values - errors[0], values + errors[1]
    caps, (lines,) = error_bars.lines[1], error_bars.lines[2]
    if horizontal:
        lines.set_segments(np.stack([np.c_[low, at], np.c_[high, at]], axis=1))
        caps[0].set_data(low, at)
        caps[1].set_data(high, at)
    else:
        lines.set_segments(np.stack([np.c_[at, low], np.c_[at, high]], axis=1))
        caps[0].set_data(at, low)
        caps[1].set_data(at, high)


class ExplorerFigure:
    """The explorer's four panels, built once and then updated in place.

    Rates with their bootstrap intervals; recognition rate per true colour (bars in the
    colour, the coverage as a white diamond); the risk–coverage curve of the maximum-BetP
    decision over τ with the setting's own point; the confusion matrix (rows normalised).

    The figure is a plain :class:`matplotlib.figure.Figure`, outside pyplot, so that a widget
    can keep it: :meth:`update` moves the existing artists to another view of the same data
    (building the axes, bars and colour bar is about half the cost of a fresh figure), and
    :meth:`png` draws it. A view whose per-colour or confusion labels differ from the first
    one's cannot be drawn in place (:meth:`fits`).

    Parameters
    ----------
    view : ExplorerView
        :func:`nao_fusion.studies.fusion_settings.explore` of the first setting.
    """

    def __init__(self, view: ExplorerView):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.figure = fig = Figure(figsize=(12, 7.6))
        FigureCanvasAgg(fig)  # drawn by Agg whatever pyplot's backend
        axes = fig.subplots(2, 2, gridspec_kw={"width_ratios": [1, 1.1]})
        self._rates_ax, self._colour_ax, self._curve_ax, self._confusion_ax = axes.ravel()
        self._layout = self._layout_of(view)
        self._draw_rates(view)
        self._draw_colours(view)
        self._draw_curve(view)
        self._draw_confusion(view)
        self._title = fig.suptitle(self._title_of(view), fontsize=10)
        # fixed margins: tight_layout would cost a fifth of the update time
        fig.subplots_adjust(left=0.17, right=0.97, bottom=0.09, top=0.88, wspace=0.3, hspace=0.42)

    @staticmethod
    def _layout_of(view: ExplorerView) -> tuple:
        per = view.colours[view.colours["colour"] != "all"]
        present = set(per.loc[per["metric"] == "recognition", "colour"])
        names = tuple(c for c in colours.COLOURS if c in present)
        return names, tuple(view.confusion.index), tuple(view.confusion.columns)

    def fits(self, view: ExplorerView) -> bool:
        """Whether ``view`` has the colours and confusion labels this figure was built for."""
        return self._layout_of(view) == self._layout

    def update(self, view: ExplorerView) -> ExplorerFigure:
        """Show ``view`` instead (same drawing as a new figure of it); returns self.

        Raises
        ------
        ValueError
            If ``view`` does not :meth:`fit <fits>` this figure.
        """
        if not self.fits(view):
            raise ValueError(
                "view: its colours or confusion labels differ from this figure's; build a new "
                "ExplorerFigure for it"
            )
        rates = self._rates_of(view)
        _move_bars(self._rate_bars, self._rate_errors, self._rate_y, rates, horizontal=True)
        for text, y, v in zip(self._rate_texts, self._rate_y, rates["value"], strict=True):
            text.set_position((min(v, 1) + 0.02, y + 0.22))
            text.set_text(f"{v:.2f}")
        self._rates_ax.set_xlabel(self._rates_label(view))

        rec, cov = self._colours_of(view)
        _move_bars(self._colour_bars, self._colour_errors, self._colour_x, rec, horizontal=False)
        self._coverage.set_offsets(np.c_[self._colour_x, cov.to_numpy(float)])

        curve, point = self._curve_of(view)
        self._curve_line.set_data(curve["coverage"], curve["risk"])
        self._curve_dots.set_offsets(np.c_[curve["coverage"], curve["risk"]])
        self._point.set_offsets([[point["coverage"], point["risk"]]])
        self._point.set_label(self._point_label(point))
        self._curve_legend.get_texts()[0].set_text(self._point_label(point))
        self._curve_ax.set_ylim(0, self._risk_top(curve))

        counts, shares = confusion_shares(view.confusion)
        self._image.set_data(shares)
        for text in self._cell_texts:
            text.remove()
        self._cell_texts = annotate_confusion(self._confusion_ax, counts, shares)
        self._title.set_text(self._title_of(view))
        return self

    def png(self) -> bytes:
        """The figure as PNG bytes at the screen resolution (``figure.dpi``), drawn once."""
        import io

        out = io.BytesIO()
        self.figure.savefig(out, format="png", dpi=self.figure.dpi, metadata={"Software": None})
        return out.getvalue()

    # the panels: first drawing, and what an update reads from a view

    @staticmethod
    def _rates_of(view: ExplorerView) -> pd.DataFrame:
        return view.rates.set_index("metric").loc[list(fusion_settings.METRICS)].reset_index()

    @staticmethod
    def _rates_label(view: ExplorerView) -> str:
        return f"rate over the {view.n} test balls (95 % bootstrap interval)"

    def _draw_rates(self, view: ExplorerView) -> None:
        ax, rates = self._rates_ax, self._rates_of(view)
        self._rate_y = ypos = np.arange(len(rates), dtype=float)[::-1]
        self._rate_bars = ax.barh(ypos, rates["value"], color="0.55")
        self._rate_errors = ax.errorbar(
            rates["value"], ypos, xerr=_error_bars(rates), fmt="none", ecolor="k", capsize=3
        )
        self._rate_texts = [
            ax.text(min(v, 1) + 0.02, y + 0.22, f"{v:.2f}", fontsize=8)
            for y, v in zip(ypos, rates["value"], strict=True)
        ]
        ax.set_yticks(ypos, [_METRIC_NAMES[m] for m in rates["metric"]], fontsize=8)
        ax.set_xlim(0, 1.12)
        ax.set_xlabel(self._rates_label(view))
        ax.set_title("rates", fontsize=10)

    def _colours_of(self, view: ExplorerView) -> tuple[pd.DataFrame, pd.Series]:
        per = view.colours[view.colours["colour"] != "all"]
        names = list(self._layout[0])
        rec = per[per["metric"] == "recognition"].set_index("colour").loc[names]
        cov = per[per["metric"] == "coverage"].set_index("colour")["value"].loc[names]
        return rec, cov

    def _draw_colours(self, view: ExplorerView) -> None:
        ax, names = self._colour_ax, list(self._layout[0])
        rec, cov = self._colours_of(view)
        self._colour_x = x = np.arange(len(names), dtype=float)
        self._colour_bars = ax.bar(
            x, rec["value"], color=[colours.DISPLAY_RGB[c] for c in names], edgecolor="0.2"
        )
        self._colour_errors = ax.errorbar(
            x, rec["value"], yerr=_error_bars(rec), fmt="none", ecolor="k", capsize=3
        )
        self._coverage = ax.scatter(
            x, cov, marker="D", s=28, color="white", edgecolors="k", zorder=3, label="coverage"
        )
        ax.set_xticks(x, names, rotation=30, fontsize=8)
        ax.set_ylim(0, 1.05)
        ax.set_ylabel("recognition rate")
        ax.legend(loc="lower left", fontsize=7)
        ax.set_title("per true colour", fontsize=10)

    @staticmethod
    def _curve_of(view: ExplorerView) -> tuple[pd.DataFrame, dict]:
        return view.curve.dropna(subset=["risk"]), view.point

    @staticmethod
    def _point_label(point) -> str:
        return f"this setting (τ = {point['tau']:g})"

    @staticmethod
    def _risk_top(curve: pd.DataFrame) -> float:
        return max(0.05, float(np.nanmax(curve["risk"])) * 1.15) if len(curve) else 1

    def _draw_curve(self, view: ExplorerView) -> None:
        ax = self._curve_ax
        curve, point = self._curve_of(view)
        (self._curve_line,) = ax.plot(curve["coverage"], curve["risk"], "-", color="0.4", lw=1.2)
        self._curve_dots = ax.scatter(curve["coverage"], curve["risk"], s=8, color="0.4")
        self._point = ax.scatter(
            [point["coverage"]],
            [point["risk"]],
            s=120,
            marker="*",
            color="crimson",
            zorder=4,
            label=self._point_label(point),
        )
        ax.set_xlim(0, 1.02)
        ax.set_ylim(0, self._risk_top(curve))
        ax.set_xlabel("coverage (share decided)")
        ax.set_ylabel("selective risk (wrong | decided)")
        self._curve_legend = ax.legend(loc="upper left", fontsize=7)
        ax.set_title("risk–coverage: reject where the decided BetP < τ", fontsize=10)

    def _draw_confusion(self, view: ExplorerView) -> None:
        ax = self._confusion_ax
        self._image = plot_confusion(
            ax, view.confusion, title="confusion (counts; shade: row share)", colorbar=False
        )
        # plot_confusion's cell texts, so that an update can replace them
        self._cell_texts = list(ax.texts)
        bar = self.figure.colorbar(self._image, ax=ax, fraction=0.046, pad=0.04)
        bar.set_label("share of the true colour's balls", fontsize=7)
        bar.ax.tick_params(labelsize=7)
        ax.set_xlabel("decided colour (none = no decision)", fontsize=8)
        ax.set_ylabel("true colour", fontsize=8)

    @staticmethod
    def _title_of(view: ExplorerView) -> str:
        r = ", ".join(f"{c} {v:.2f}" for c, v in view.reliability.items())
        return f"{view.setting.label()}\ndiscount reliability r: {r}"


def plot_explorer(view: ExplorerView):
    """The explorer's four panels for one setting (:class:`ExplorerFigure`'s figure)."""
    return ExplorerFigure(view).figure


def examples_table(view: ExplorerView) -> pd.DataFrame:
    """The example balls of a view as a display table: one row per (ball, source)."""
    t = view.examples
    ball = [f"{trial} ({truth})" for trial, truth in zip(t["trial"], t["truth"], strict=True)]
    out = pd.DataFrame(
        {
            "ball (true colour)": ball,
            "source": t["source"],
            "y": t["y"].round(2),
            "r": t["r"].round(2),
            "masses": t["masses"],
            "decision": t["decision"],
            "BetP": t["betp"].round(2),
        }
    )
    return out.set_index(["ball (true colour)", "source"])


def view_png(view: ExplorerView) -> bytes:
    """:func:`plot_explorer` of ``view`` as PNG bytes, at the screen resolution (``figure.dpi``).

    The figure's margins are fixed, so the PNG is drawn once; the inline backend's
    ``bbox_inches="tight"`` would draw it twice, which is most of an update's time.
    """
    return ExplorerFigure(view).png()


def show_view(view: ExplorerView, png: bytes | None = None) -> None:
    """Display a view in a notebook: its figure (``png``, default :func:`view_png`), then the
    example balls."""
    from IPython.display import Image, display

    display(Image(data=view_png(view) if png is None else png, format="png"))
    display(examples_table(view))


class Explorer:
    """The live explorer of chapter-3 fusion settings (ipywidgets).

    Parameters
    ----------
    data : SettingData
        :func:`nao_fusion.studies.fusion_settings.prepare` of the observations.
    setting : Setting, optional
        The initial choices (default :class:`Setting`'s).
    examples : sequence, optional
        Trial ids of the example balls (default
        :func:`~nao_fusion.studies.fusion_settings.default_examples`).
    n_boot : int
        Bootstrap resamples of every interval.
    """

    def __init__(
        self,
        data: SettingData,
        setting: Setting | None = None,
        *,
        examples: Sequence | None = None,
        n_boot: int = 500,
    ):
        import ipywidgets as w

        if not isinstance(data, SettingData):
            raise TypeError(f"data: expected a SettingData, got {type(data).__name__}")
        self.data = data
        self.examples = (
            fusion_settings.default_examples(data) if examples is None else list(examples)
        )
        self.n_boot = n_boot
        self._figure: ExplorerFigure | None = None
        s = setting or Setting()
        sets = camera_sets(data.cameras)
        if s.cameras not in sets:
            sets.append(s.cameras)
        eps = s.camera_eps()
        style = {"description_width": "110px"}
        self.cameras = w.Dropdown(
            options=[(set_label(c).replace("+", " + "), c) for c in sets],
            value=s.cameras,
            description="cameras",
            style=style,
        )
        self.space = w.ToggleButtons(
            options=[(SPACE_NAMES[p], p) for p in data.spaces],
            value=s.space,
            description="colour space",
            style=style,
        )
        self.rule = w.Dropdown(
            options=list(fusion_settings.RULES), value=s.rule, description="rule", style=style
        )
        self.rule_base = w.ToggleButtons(
            options=list(data.rule_bases),
            value=s.rule_base,
            description="rule base",
            style=style,
        )
        self.discount = w.Checkbox(value=s.discount, description="discount by r")
        self.per_camera = w.ToggleButtons(
            options=[("one ε", False), ("ε per camera", True)],
            value=isinstance(s.eps, tuple),
            description="ε",
            style=style,
        )
        first = next(iter(eps.values()))
        slider = {"min": 0.0, "max": 0.5, "step": 0.01, "continuous_update": False}
        self.eps = w.FloatSlider(value=first, description="ε (all)", style=style, **slider)
        self.camera_eps = {
            c: w.FloatSlider(value=eps.get(c, first), description=f"ε {c}", style=style, **slider)
            for c in data.cameras
        }
        self.decision = w.ToggleButtons(
            options=[("max BetP", False), ("reject below τ", True)],
            value=s.tau is not None,
            description="decision",
            style=style,
        )
        self.tau = w.FloatSlider(
            value=0.5 if s.tau is None else s.tau,
            min=0.0,
            max=1.0,
            step=0.05,
            description="τ",
            continuous_update=False,
            style=style,
        )
        self.status = w.HTML()
        self.output = w.Output()
        controls = [
            self.cameras,
            self.space,
            self.rule,
            self.rule_base,
            self.discount,
            self.per_camera,
            self.eps,
            *self.camera_eps.values(),
            self.decision,
            self.tau,
        ]
        for c in controls:
            c.observe(self._update, names="value")
        self.widget = w.VBox(
            [
                w.HBox([w.VBox(controls[:6]), w.VBox(controls[6:])]),
                self.status,
                self.output,
            ]
        )
        self._sync()

    def setting(self) -> Setting:
        """The :class:`Setting` the controls show."""
        cams = self.cameras.value
        eps = (
            tuple(self.camera_eps[c].value for c in cams)
            if self.per_camera.value
            else self.eps.value
        )
        return Setting(
            cameras=cams,
            space=self.space.value,
            rule=self.rule.value,
            eps=eps,
            discount=bool(self.discount.value),
            rule_base=self.rule_base.value,
            tau=self.tau.value if self.decision.value else None,
        )

    def view(self) -> ExplorerView:
        """:func:`~nao_fusion.studies.fusion_settings.explore` of the current setting."""
        return fusion_settings.explore(
            self.data, self.setting(), examples=self.examples, n_boot=self.n_boot
        )

    def _sync(self) -> None:
        """Show only the controls the current choices use."""
        per = self.per_camera.value
        self.eps.layout.display = "none" if per else None
        for c, slider in self.camera_eps.items():
            slider.layout.display = None if per and c in self.cameras.value else "none"
        self.tau.disabled = not self.decision.value
        self.rule.disabled = len(self.cameras.value) < 2

    def _figure_of(self, view: ExplorerView) -> ExplorerFigure:
        """The kept figure, updated in place to ``view`` (built anew when it does not fit)."""
        if self._figure is None or not self._figure.fits(view):
            self._figure = ExplorerFigure(view)
        else:
            self._figure.update(view)
        return self._figure

    def _update(self, _change=None) -> None:
        from IPython.display import clear_output

        self._sync()
        began = time.perf_counter()
        with self.output:
            clear_output(wait=True)
            try:
                view = self.view()
                show_view(view, self._figure_of(view).png())
            except (ValueError, TypeError) as error:
                print(f"error: {error}")
        self.status.value = f"<small>updated in {time.perf_counter() - began:.2f} s</small>"

    def show(self) -> None:
        """Display the widget and draw the current setting."""
        from IPython.display import display

        display(self.widget)
        self._update()


def explorer(
    data: SettingData,
    setting: Setting | None = None,
    *,
    examples: Sequence | None = None,
    n_boot: int = 500,
) -> Explorer | None:
    """The explorer in a notebook: live with a front end, drawn statically in a batch run.

    In a batch run (:func:`nao_fusion.config.batch_run`) the view of ``setting`` is drawn once
    (:func:`show_view`) and None is returned; otherwise the :class:`Explorer` is displayed and
    returned.
    """
    if config.batch_run():
        chosen = setting or Setting()
        show_view(fusion_settings.explore(data, chosen, examples=examples, n_boot=n_boot))
        return None
    live = Explorer(data, setting, examples=examples, n_boot=n_boot)
    live.show()
    return live


def plot_threshold_view(
    obs: pd.DataFrame,
    camera: str,
    space: str,
    eps: float,
    *,
    examples: pd.DataFrame | None = None,
    split_name: str = "test",
):
    """One camera's ε decision on its example balls (thesis Fig. 2.16), titled with the rates
    of every ball of ``obs`` (:func:`nao_fusion.studies.threshold_view.threshold_rates`).

    Parameters
    ----------
    obs : DataFrame
        Observations of one split with ``y_<space>``.
    camera, space : str
    eps : float
    examples : DataFrame, optional
        Default :func:`nao_fusion.studies.threshold_view.hardest_examples`.
    split_name : str
        How the title names the split.
    """
    if examples is None:
        examples = threshold_view.hardest_examples(obs, camera, space)
    r = threshold_view.threshold_rates(obs, camera, space, eps)
    ax = plot_eps_decisions(examples[f"y_{space}"], examples["truth"], eps, labels=examples["row"])
    ax.set_title(
        f"ε = {eps:.2f} — {CAMERA_NAMES.get(camera, camera)}, {SPACE_NAMES[space]}, whole "
        f"{split_name} split: gross {r['gross']:.2f}, reliable {r['reliable']:.2f}, coverage "
        f"{r['coverage']:.2f}, error {r['error']:.2f}"
    )
    return ax


def threshold_explorer(
    obs: pd.DataFrame, *, eps: float, camera: str = "nao", space: str = "hsv"
) -> None:
    """The ε slider of notebook 03, with the camera and the colour space to choose.

    In a batch run the view of ``camera``, ``space`` and ``eps`` is drawn once; otherwise
    ``ipywidgets.interact`` redraws :func:`plot_threshold_view` on every change.
    """

    def show(camera=camera, space=space, eps=eps):
        plot_threshold_view(obs, camera, space, eps)
        plt.show()

    if config.batch_run():  # no one to move a slider: draw the view once
        show(camera, space, eps)
        return
    import ipywidgets as w

    cameras = sorted(obs["camera"].unique(), key=lambda c: (c != "nao", c))
    w.interact(
        show,
        camera=w.Dropdown(options=[(CAMERA_NAMES.get(c, c), c) for c in cameras], value=camera),
        space=w.ToggleButtons(options=[(v, k) for k, v in SPACE_NAMES.items()], value=space),
        eps=w.FloatSlider(value=eps, min=0.0, max=0.5, step=0.01),
    )


def plot_fused_rates_vs_eps(
    curves: pd.DataFrame, chosen: pd.DataFrame | None = None, *, split: str = "test"
) -> plt.Figure:
    """Recognition rate against a common ε: one panel per (space, camera set), a line per rule.

    Parameters
    ----------
    curves : DataFrame
        :func:`nao_fusion.studies.eps_selection.fused_rates_against_eps` (bands: its intervals).
    chosen : DataFrame, optional
        :func:`nao_fusion.studies.eps_selection.select_eps` of the calibration rows (``method``
        ``"<set>/<rule>"``): a marker where each rule's chosen ε lands on the ``split`` curve.
    split : str
        The split drawn.
    """
    sub = curves[curves["split"] == split]
    if sub.empty:
        raise ValueError(f"curves: no rows of the {split!r} split")
    spaces = list(dict.fromkeys(sub["space"]))
    sets = list(dict.fromkeys(sub["cameras"]))
    rules = list(dict.fromkeys(sub["rule"]))
    palette = plt.get_cmap("tab10")
    colour_of = {rule: palette(k) for k, rule in enumerate(rules)}
    # rules that decide alike draw the same line: thinner lines on top keep each visible
    width_of = {rule: 3.2 - 2.4 * k / max(len(rules) - 1, 1) for k, rule in enumerate(rules)}
    fig, axes = plt.subplots(
        len(spaces),
        len(sets),
        figsize=(3.6 * len(sets), 3.1 * len(spaces)),
        sharex=True,
        sharey=True,
        squeeze=False,
        layout="constrained",
    )
    for i, space in enumerate(spaces):
        for j, cams in enumerate(sets):
            ax = axes[i, j]
            part = sub[(sub["space"] == space) & (sub["cameras"] == cams)]
            for rule, g in part.groupby("rule", sort=False):
                g = g.sort_values("eps")
                colour = colour_of[rule]
                ax.plot(g["eps"], g["rate"], "-", color=colour, lw=width_of[rule], label=rule)
                if rule == rules[0]:
                    ax.fill_between(g["eps"], g["ci_low"], g["ci_high"], color=colour, alpha=0.15)
                if chosen is not None:
                    hit = chosen[
                        (chosen["space"] == space) & (chosen["method"] == f"{cams}/{rule}")
                    ]
                    if not hit.empty:
                        e = float(hit["eps"].iloc[0])
                        y = float(np.interp(e, g["eps"], g["rate"]))
                        ax.scatter([e], [y], s=40, color=colour, edgecolors="k", zorder=4)
            ax.set_title(
                f"{cams.replace('+', ' + ')} · {SPACE_NAMES.get(space, space)}", fontsize=9
            )
            if i == len(spaces) - 1:
                ax.set_xlabel("ε (every camera)")
            if j == 0:
                ax.set_ylabel(f"recognition rate ({split})")
    axes[0, -1].legend(fontsize=7, loc="lower right")
    fig.suptitle(
        f"fused recognition rate against ε (band: 95 % bootstrap interval of {rules[0]}; dots: "
        "the ε chosen on the calibration split; rules that decide alike overlap)",
        fontsize=10,
    )
    return fig


def plot_camera_eps_surface(curves: pd.DataFrame, chosen: pd.DataFrame | None = None) -> plt.Figure:
    """Calibration rate of a two-camera set over (ε of one camera, ε of the other), per rule.

    Parameters
    ----------
    curves : DataFrame
        :func:`nao_fusion.studies.eps_selection.rates_against_camera_eps` of one two-camera
        set (any spaces and rules: one panel per (space, rule)).
    chosen : DataFrame, optional
        :func:`nao_fusion.studies.eps_selection.select_camera_eps`: the per-camera choice
        (star) and the common one (circle).
    """
    cams = list(dict.fromkeys(curves["cameras"]))
    if len(cams) != 1 or len(cams[0].split("+")) != 2:
        raise ValueError(f"curves: expected one two-camera set, got {cams}")
    a, b = cams[0].split("+")
    panels = list(dict.fromkeys(zip(curves["space"], curves["rule"], strict=True)))
    fig, axes = plt.subplots(1, len(panels), figsize=(3.3 * len(panels) + 0.8, 3.4), squeeze=False)
    image = None
    for ax, (space, rule) in zip(axes[0], panels, strict=True):
        part = curves[(curves["space"] == space) & (curves["rule"] == rule)]
        grid = part.pivot_table(index=f"eps_{b}", columns=f"eps_{a}", values="rate")
        xs, ys = grid.columns.to_numpy(), grid.index.to_numpy()
        image = ax.imshow(
            grid.to_numpy(),
            origin="lower",
            cmap="viridis",
            aspect="auto",
            extent=(xs[0] - 0.025, xs[-1] + 0.025, ys[0] - 0.025, ys[-1] + 0.025),
            vmin=float(curves["rate"].min()),
            vmax=float(curves["rate"].max()),
        )
        if chosen is not None:
            pick = chosen[
                (chosen["space"] == space)
                & (chosen["rule"] == rule)
                & (chosen["cameras"] == cams[0])
                & (chosen["rule_base"].isin(set(part["rule_base"])))
            ]
            for choice, marker in (("per camera", "*"), ("common", "o")):
                row = pick[pick["choice"] == choice]
                if not row.empty:
                    ax.scatter(
                        row[f"eps_{a}"],
                        row[f"eps_{b}"],
                        marker=marker,
                        s=110 if marker == "*" else 50,
                        facecolors="white" if marker == "*" else "none",
                        edgecolors="red",
                        zorder=4,
                        label=f"chosen: {choice}",
                    )
        ax.plot([0, 0.5], [0, 0.5], ":", color="white", lw=0.8)
        ax.set_xlabel(f"ε of {CAMERA_NAMES.get(a, a)}")
        if ax is axes[0, 0]:
            ax.set_ylabel(f"ε of {CAMERA_NAMES.get(b, b)}")
        ax.set_title(f"{SPACE_NAMES.get(space, space)} · {rule}", fontsize=9)
        ax.grid(False)
    axes[0, 0].legend(fontsize=6, loc="upper left")
    bar = fig.colorbar(image, ax=axes.ravel().tolist(), fraction=0.03, pad=0.01)
    bar.set_label("recognition rate, calibration split")
    fig.suptitle(f"{a} + {b}: one ε per camera (dotted: the same ε for both)", fontsize=10)
    return fig
