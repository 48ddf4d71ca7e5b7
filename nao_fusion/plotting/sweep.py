"""The sweep's heat map: recognition rate on the test split over ε, per camera set and rule.

Presentation only: the numbers are :mod:`nao_fusion.studies.sweep`'s tidy table.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from nao_fusion.plotting.style import require_columns
from nao_fusion.studies.sweep import COLUMNS

__all__ = ["plot_sweep_heatmap"]

_SPACE = {"hsv": "HSV", "lab": "Lab"}


def plot_sweep_heatmap(
    table: pd.DataFrame,
    *,
    metric: str = "recognition",
    split: str = "test",
    chosen: pd.DataFrame | None = None,
) -> plt.Figure:
    """One panel per (rule base, space): rows camera set × rule, columns ε, colour = the rate.

    Parameters
    ----------
    table : DataFrame
        The tidy sweep table (:func:`nao_fusion.studies.sweep.tidy`); all-trials rows are drawn.
    metric, split : str
        What is drawn.
    chosen : DataFrame, optional
        :func:`nao_fusion.studies.sweep.summarise`: the ε chosen on the calibration split is
        outlined in each row.
    """
    require_columns(table, COLUMNS, "table")
    sub = table[(table["metric"] == metric) & (table["split"] == split)]
    sub = sub[sub["condition"] == "all"]
    if sub.empty:
        raise ValueError(f"table: no all-trials rows of {metric!r} on the {split!r} split")
    panels = list(dict.fromkeys(zip(sub["rule_base"], sub["space"], strict=True)))
    ncol = min(2, len(panels))
    nrow = int(np.ceil(len(panels) / ncol))
    rows_per_panel = sub.groupby(["cameras", "rule"]).ngroups
    fig, axes = plt.subplots(
        nrow,
        ncol,
        figsize=(7.4 * ncol, 0.3 * rows_per_panel * nrow + 1.4 * nrow + 0.6),
        squeeze=False,
        layout="constrained",
    )
    image = None
    for ax, (rule_base, space) in zip(axes.ravel(), panels, strict=False):
        part = sub[(sub["rule_base"] == rule_base) & (sub["space"] == space)]
        grid = part.pivot_table(index=["cameras", "rule"], columns="eps", values="value")
        image = ax.imshow(grid.to_numpy(), vmin=0, vmax=1, cmap="viridis", aspect="auto")
        for (i, j), v in np.ndenumerate(grid.to_numpy()):
            ax.text(
                j,
                i,
                f"{v:.2f}",
                ha="center",
                va="center",
                fontsize=6,
                color="white" if v < 0.6 else "black",
            )
        if chosen is not None:
            pick = chosen[(chosen["rule_base"] == rule_base) & (chosen["space"] == space)]
            for i, (cams, rule) in enumerate(grid.index):
                hit = pick[(pick["cameras"] == cams) & (pick["rule"] == rule)]
                if not hit.empty:
                    j = int(np.argmin(np.abs(grid.columns.to_numpy() - hit["eps"].iloc[0])))
                    ax.add_patch(
                        plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, ec="red", lw=1.5)
                    )
        ax.set_xticks(range(grid.shape[1]), [f"{e:g}" for e in grid.columns], fontsize=7)
        ax.set_yticks(range(grid.shape[0]), [f"{c} · {r}" for c, r in grid.index], fontsize=7)
        ax.set_xlabel("ε")
        ax.set_title(f"{_SPACE.get(space, space)}, {rule_base} rule base", fontsize=9)
        ax.grid(False)
    for ax in axes.ravel()[len(panels) :]:
        ax.set_visible(False)
    bar = fig.colorbar(image, ax=axes.ravel().tolist(), fraction=0.03, pad=0.01)
    bar.set_label(f"{metric} rate, {split} split (all trials)")
    if chosen is not None:
        fig.suptitle("red outline: the ε chosen on the calibration split", fontsize=9)
    return fig
