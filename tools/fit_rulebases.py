"""Fit the membership functions and rules of the HSV and Lab rule bases on human naming.

Writes ``nao_fusion/core/rulebases/hsv_fitted.toml`` and ``lab_fitted.toml`` with
:func:`nao_fusion.studies.naming_fit.fit_rule_base`, on the calibration half of the xkcd
names only (docs/design.md §4.32); deterministic (Powell from the shipped breakpoints).
Usage: ``.venv/bin/python tools/fit_rulebases.py [hsv] [lab]``.
"""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

from nao_fusion.core import rulebases
from nao_fusion.data import naming
from nao_fusion.studies import naming_fit

OUT = Path(rulebases.__file__).resolve().parent

HEADER = """nao-fusion {space} rule base FITTED to human colour naming (a named alternative:
rulebases.load("{space}_fitted"); the default rule base stays {space}.toml).

Written by tools/fit_rulebases.py, never by hand: nao_fusion.studies.naming_fit.fit_rule_base
fitted the breakpoints (every variable a partition of the shipped labels: crossovers and
ramp half-widths) and, for each trial, the rule conclusions and weights ({vote}
Wang-Mendel vote, achromatic cells without rules{merged}), maximising a logistic surrogate
of agreement ({vote}) by Powell's method, on the CALIBRATION half of the xkcd names only
(nao_fusion.data.naming.split(), seed 0), stopped after {n_iter} Powell iterations. The
setting and the iteration count (at most 10) are those of best agreement in a stratified
5-fold cross-validation repeated 5 times inside the calibration half
(naming_fit.choose_setting: {by_setting}). Breakpoints rounded to 4 decimals.

Agreement (nearest constant, eps = 0.5): calibration {cal:.3f}; evaluation {ev:.3f}.

Thesis: the membership functions and rules are not available (docs/thesis.md 2.4.2-2.4.3)."""


def wrapped(text: str, width: int = 98) -> str:
    """``text`` with each paragraph (paragraphs are separated by a blank line) wrapped to
    ``width`` columns: a header line, after its ``"# "``, stays within the 100 columns of the
    code."""
    return "\n\n".join(
        textwrap.fill(" ".join(p.split()), width, break_on_hyphens=False, break_long_words=False)
        for p in text.split("\n\n")
    )


def _describe(setting: dict) -> str:
    vote = "class-balanced" if setting["balance"] else "per name"
    return f"{vote}, merged along L" if setting["merge"] else vote


def main(spaces: list[str]) -> None:
    cal, ev = naming.split()
    for space in spaces:
        setting, cv = naming_fit.choose_setting(space, cal, jobs=2)
        n_iter = cv.attrs["chosen"]
        by_setting = "; ".join(
            f"{_describe(s)} {agreement:.3f}" for s, agreement in cv.attrs["agreement_by_setting"]
        )
        print(space, _describe(setting), "|", by_setting)
        print(space, "cross-validated agreement by Powell iterations:")
        print(cv.round(3).to_string(index=False), flush=True)
        if n_iter == 0:
            shipped = rulebases.load(space)
            fis = naming_fit.system_at(space, naming_fit._theta_start(shipped), cal, **setting)
            info = {"surrogate_start": float("nan"), "surrogate": float("nan")}
        else:
            fis, info = naming_fit.fit_rule_base(space, cal, maxiter=n_iter, **setting)
        path = OUT / f"{space}_fitted.toml"
        path.write_text(naming_fit.to_toml(fis, "probe"), encoding="utf-8")
        loaded = rulebases.load(path)
        table = naming_fit.agreement_table({space: loaded}, cal, ev, n_boot=0)
        row = table.set_index("method").loc[space]
        header = wrapped(
            HEADER.format(
                space=space,
                cal=row["calibration"],
                ev=row["agreement"],
                n_iter=n_iter,
                vote="class-balanced" if setting["balance"] else "per-name",
                merged=(
                    "; rules concluding one colour at every lightness merged without an L clause"
                    if setting["merge"]
                    else ""
                ),
                by_setting=by_setting,
            )
        )
        path.write_text(naming_fit.to_toml(loaded, header), encoding="utf-8")
        print(
            space,
            len(loaded.rules),
            "rules",
            info["surrogate_start"],
            "->",
            info["surrogate"],
            "calibration",
            row["calibration"],
            "evaluation",
            row["agreement"],
            flush=True,
        )


if __name__ == "__main__":
    main(sys.argv[1:] or ["hsv", "lab"])
