"""Reproduction outputs: the claims table and the gallery of ``figures/``.

Each chapter notebook writes its own claims file (``claims_ch2_3.csv``, ``claims_ch4.csv``)
with :func:`claim`; ``nao-fusion reproduce`` then merges them into ``claims.csv``
(:func:`merge_claims`) and writes ``figures/README.md`` (:func:`write_gallery`).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

__all__ = ["CLAIM_COLUMNS", "claim", "merge_claims", "write_gallery"]

#: Columns of ``claims.csv``, one row per claim of the thesis put to the test.
CLAIM_COLUMNS = (
    "claim_id",
    "chapter",
    "thesis_claim",
    "thesis_source",
    "condition",
    "metric",
    "measured",
    "value",
    "ci_low",
    "ci_high",
    "n",
    "holds",
)


def claim(
    claim_id: str,
    chapter: int,
    thesis_claim: str,
    thesis_source: str,
    metric: str,
    value: float,
    ci_low: float,
    ci_high: float,
    n: int,
    *,
    condition: str = "",
    measured: str = "",
    holds: bool | None = None,
) -> dict:
    """One row of the claims table.

    ``holds`` defaults to "the whole bootstrap interval of ``value`` lies above 0", the
    reading for a claim stated as a difference (method − baseline) that should be positive.
    """
    if holds is None:
        holds = bool(ci_low > 0)
    return {
        "claim_id": claim_id,
        "chapter": int(chapter),
        "thesis_claim": thesis_claim,
        "thesis_source": thesis_source,
        "condition": condition,
        "metric": metric,
        "measured": measured,
        "value": float(value),
        "ci_low": float(ci_low),
        "ci_high": float(ci_high),
        "n": int(n),
        "holds": bool(holds),
    }


def merge_claims(figures: Path) -> Path | None:
    """Concatenate ``figures/claims_*.csv`` (sorted by name) into ``figures/claims.csv``."""
    figures = Path(figures)
    parts = sorted(p for p in figures.glob("claims_*.csv"))
    if not parts:
        return None
    table = pd.concat([pd.read_csv(p) for p in parts], ignore_index=True)
    ordered = [c for c in CLAIM_COLUMNS if c in table.columns]
    table = table[ordered + [c for c in table.columns if c not in ordered]]
    out = figures / "claims.csv"
    table.to_csv(out, index=False, float_format="%.6g", lineterminator="\n")
    return out


def write_gallery(figures: Path) -> Path:
    """Write ``figures/README.md``: every figure (PNG, with its SVG) and every table, by notebook."""
    figures = Path(figures)
    lines = [
        "# Reproduction outputs",
        "",
        "Written by `make reproduce` (`nao-fusion reproduce`); do not edit by hand. Figures are",
        "named after the notebook that draws them (`NN_…`), tables after the thesis table they",
        "stand for (`table_2_5_hsv.csv` …). The thesis's own numbers are not available: every",
        "value here was measured by this repository on simulated scenes and real colour-naming",
        "data. `claims.csv` says, claim by claim, whether the thesis's claims hold on our data.",
        "",
    ]
    pngs = sorted(figures.glob("*.png"))
    groups: dict[str, list[Path]] = {}
    for p in pngs:
        groups.setdefault(p.name[:2] if p.name[:2].isdigit() else "other", []).append(p)
    for key, paths in groups.items():
        lines += [f"## Notebook {key}", ""]
        for p in paths:
            svg = p.with_suffix(".svg")
            extra = f" ([SVG]({svg.name}))" if svg.exists() else ""
            lines += [f"### {p.stem}{extra}", "", f"![{p.stem}]({p.name})", ""]
    tables = sorted(figures.glob("*.csv"))
    if tables:
        lines += ["## Tables", ""]
        for t in tables:
            n_rows = sum(1 for _ in t.open()) - 1
            lines.append(f"- [{t.name}]({t.name}) — {n_rows} rows")
        lines.append("")
    out = figures / "README.md"
    out.write_text("\n".join(lines), encoding="utf-8")
    return out
