"""One figure style and one saver for every notebook.

``save_figure`` and ``save_table`` write only when :func:`nao_fusion.config.figures_dir`
names a directory (``make reproduce`` sets it); in tests and quick runs they return without
writing, so the committed reproduction outputs are never overwritten by a small-sample run.
Outputs are byte-stable: SVG without a date, with a fixed hash salt and with its clip-path
ids numbered (:func:`stable_svg_ids`), PNG without metadata, CSV with a fixed float format.
"""

from __future__ import annotations

import io
import re
from collections.abc import Sequence
from pathlib import Path

import matplotlib as mpl
import matplotlib.pyplot as plt
import pandas as pd

from nao_fusion import config

STYLE = {
    "figure.dpi": 100,
    "savefig.dpi": 110,
    "figure.figsize": (7.0, 4.2),
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "font.size": 10,
    "svg.hashsalt": "nao-fusion",
    "svg.fonttype": "path",
    "image.cmap": "viridis",
}


def use_style() -> None:
    """Apply the project's matplotlib style (call once at the top of a notebook)."""
    mpl.rcParams.update(STYLE)


def save_figure(fig: plt.Figure, name: str) -> list[Path]:
    """Write ``fig`` as ``<figures_dir>/<name>.png`` and ``.svg``.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    name : str
        File stem, prefixed by the notebook number, e.g. ``"04_bel_pl_betp"``.

    Returns
    -------
    list of Path
        The files written; empty when no figures directory is configured.
    """
    _check_name(name)
    out = config.figures_dir()
    if out is None:
        return []
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{name}.png", out / f"{name}.svg"]
    with mpl.rc_context({"svg.hashsalt": "nao-fusion"}):
        fig.savefig(paths[0], metadata={"Software": None}, bbox_inches="tight")
        svg = io.StringIO()
        fig.savefig(
            svg, format="svg", metadata={"Date": None, "Creator": None}, bbox_inches="tight"
        )
    paths[1].write_text(stable_svg_ids(svg.getvalue()), encoding="utf-8")
    return paths


# matplotlib names a clip path by a hash of its rectangle's float bounds: a last-bit
# difference (numpy's SIMD maths differs between CPUs) renames it, though nothing drawn moves
_CLIP_ID = re.compile(r'(?<=id=")p[0-9a-f]{10}(?=")|(?<=url\(#)p[0-9a-f]{10}(?=\))')


def stable_svg_ids(svg: str) -> str:
    """Rename the clip-path ids of a matplotlib SVG ``clip0``, ``clip1``… in order of first
    appearance, so that the file does not depend on the last bits of the clip rectangles.

    Examples
    --------
    >>> stable_svg_ids('<clipPath id="pa66c1a0d23"/><g clip-path="url(#pa66c1a0d23)"/>')
    '<clipPath id="clip0"/><g clip-path="url(#clip0)"/>'
    """
    names: dict[str, str] = {}
    return _CLIP_ID.sub(lambda m: names.setdefault(m.group(), f"clip{len(names)}"), svg)


def save_table(table: pd.DataFrame, name: str, *, float_format: str = "%.6g") -> Path | None:
    """Write ``table`` as ``<figures_dir>/<name>.csv`` (no index), or do nothing.

    The float format is fixed so that two runs give byte-identical files.
    """
    _check_name(name)
    out = config.figures_dir()
    if out is None:
        return None
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{name}.csv"
    table.to_csv(path, index=False, float_format=float_format, lineterminator="\n")
    return path


def _check_name(name: str) -> None:
    if not isinstance(name, str) or not name or "/" in name or name.startswith("."):
        raise ValueError(f"name: expected a plain file stem such as '04_primer', got {name!r}")


def is_dark(colour) -> bool:
    """True for a colour dark enough to need white text or edges on it (luma < 0.5)."""
    from matplotlib.colors import to_rgb

    r, g, b = to_rgb(colour)
    return 0.299 * r + 0.587 * g + 0.114 * b < 0.5


def new_axes(ax, **kw):
    """``ax``, or a new Axes (``plt.subplots(**kw)``) when ``ax`` is None."""
    if ax is None:
        _, ax = plt.subplots(**kw)
    return ax


def require_columns(df: pd.DataFrame, columns: Sequence[str], what: str) -> None:
    """A clear error when ``df`` (named ``what``) is not a DataFrame holding ``columns``."""
    if not isinstance(df, pd.DataFrame):
        raise TypeError(f"{what}: expected a pandas DataFrame, got {type(df).__name__}")
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise ValueError(f"{what}: missing column(s) {missing} (have {list(df.columns)})")
