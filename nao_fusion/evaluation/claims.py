"""Reproduction outputs: the claims table and the README results block.

Each chapter notebook writes its own claims file (``claims_ch2_3.csv``, ``claims_ch4.csv``,
and notebook 09's ``claims_non_distinct.csv``, whose ids start with :data:`NON_DISTINCT`)
with :func:`claim`; ``nao-fusion reproduce`` then merges them into ``claims.csv``
(:func:`merge_claims`); the figures gallery is written by :mod:`nao_fusion.reproduce`.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from nao_fusion.core.scalars import is_real_number
from nao_fusion.evaluation import statistics
from nao_fusion.evaluation.tables import interval_text

__all__ = [
    "CLAIM_COLUMNS",
    "KINDS",
    "NON_DISTINCT",
    "RESULTS_BEGIN",
    "RESULTS_END",
    "claim",
    "merge_claims",
    "results_markdown",
    "update_results_block",
]

#: Markers of the block of README that :func:`update_results_block` rewrites.
RESULTS_BEGIN = "<!-- results:begin -->"
RESULTS_END = "<!-- results:end -->"

#: Prefix of the claim ids of notebook 09 (cameras that are not distinct sources): they get a
#: table of their own in the results block.
NON_DISTINCT = "nd_"

#: Kinds of claim: ``thesis`` when docs/thesis.md quotes the section that states it,
#: ``question`` when it is our question (e.g. three cameras against two).
KINDS = ("thesis", "question")

#: Columns of ``claims.csv``, one row per claim put to the test.
CLAIM_COLUMNS = (
    "claim_id",
    "chapter",
    "kind",
    "statement",
    "source",
    "condition",
    "metric",
    "measured",
    "value",
    "ci_low",
    "ci_high",
    "n",
    "floor",
    "mdd",
    "verdict",
)


def _number(value, what: str) -> float:
    if not is_real_number(value):
        raise TypeError(f"{what}: expected a number, got {type(value).__name__}")
    return float(value)


def claim(
    claim_id: str,
    chapter: int,
    kind: str,
    statement: str,
    source: str,
    metric: str,
    value: float,
    ci_low: float,
    ci_high: float,
    n: int,
    *,
    condition: str = "",
    measured: str = "",
    floor: float = 0.0,
    margin: float = statistics.PRACTICAL_MARGIN,
) -> dict:
    """One row of the claims table: a claim, its measured value and interval, and a verdict.

    The claim is stated as "``metric`` exceeds ``floor``" (a difference system − baseline
    exceeds 0, by default). The verdict is :func:`nao_fusion.evaluation.statistics.verdict`
    of the interval shifted by ``floor``: ``holds`` (interval above the floor), ``does not
    hold`` (below it, or within ± ``margin`` of it) or ``inconclusive`` (too wide to tell at
    this n); ``mdd`` is the interval's half-width, the minimum detectable difference at this n.

    Parameters
    ----------
    claim_id : str
        Unique id, e.g. ``"ch3_two_beat_single_nao_hsv"``.
    chapter : int
    kind : {"thesis", "question"}
        ``thesis``: docs/thesis.md quotes ``source`` stating it; ``question``: ours.
    statement : str
        The claim in words.
    source : str
        Thesis section(s) (``"§1.3"``) for a thesis claim; where the question comes from for
        ours (``"§3.3.3 (title only)"``).
    metric : str
        What ``value`` measures.
    value, ci_low, ci_high : float
        The measurement and its interval.
    n : int
        Trials it was measured on.
    condition, measured : str
        Set-up (space, ε, split) and a readable summary of the rates behind ``value``.
    floor : float
        The value the claim must exceed (0 for a difference).
    margin : float
        The smallest difference that matters (equivalence margin of the verdict).
    """
    if kind not in KINDS:
        raise ValueError(f"kind: expected one of {KINDS}, got {kind!r}")
    if kind == "thesis" and "§" not in source and "Résumé" not in source:
        raise ValueError(f"source: a thesis claim names its section (§…), got {source!r}")
    value = _number(value, "value")
    low = _number(ci_low, "ci_low")
    high = _number(ci_high, "ci_high")
    floor = _number(floor, "floor")
    return {
        "claim_id": claim_id,
        "chapter": int(chapter),
        "kind": kind,
        "statement": statement,
        "source": source,
        "condition": condition,
        "metric": metric,
        "measured": measured,
        "value": value,
        "ci_low": low,
        "ci_high": high,
        "n": int(n),
        "floor": floor,
        "mdd": statistics.minimum_detectable_difference(low, high),
        "verdict": statistics.verdict(low - floor, high - floor, margin),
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


_SPACES = {"hsv": "HSV", "lab": "Lab"}


def _cell(row) -> str:
    return f"{interval_text(row.value, row.ci_low, row.ci_high, 3, signed=True)} **{row.verdict}**"


def _split_id(claim_id: str) -> tuple[str, str, str]:
    """(stem, space, variant) of a claim id such as ``ch3_two_beat_single_nao_hsv_balls_rulebase``."""
    for space in _SPACES:
        for variant in ("", "_balls_rulebase"):
            tail = f"_{space}{variant}"
            if claim_id.endswith(tail):
                return claim_id[: -len(tail)], space, variant.lstrip("_")
    return claim_id, "", ""


def results_markdown(table: pd.DataFrame) -> str:
    """README's results block, written from ``claims.csv`` (every number from the table).

    Parameters
    ----------
    table : DataFrame
        The merged claims (columns of :data:`CLAIM_COLUMNS`).

    Returns
    -------
    str
        Markdown: a count of verdicts, then one table per chapter and rule base, a row per
        claim, its kind and source, and per colour space ``value [interval] verdict``.
    """
    missing = [c for c in ("claim_id", "kind", "statement", "source", "verdict") if c not in table]
    if missing:
        raise ValueError(f"table: missing claims column(s) {missing}")
    counts = table["verdict"].value_counts()
    lines = [
        f"{len(table)} claims measured on the test splits, 95 % paired bootstrap intervals: "
        + ", ".join(f"{int(counts.get(v, 0))} {v}" for v in statistics.VERDICTS)
        + f" (holds: the whole interval lies above 0; does not hold: it lies below 0, or"
        f" within ±{statistics.PRACTICAL_MARGIN:g} of 0, a difference too small to matter;"
        " inconclusive: it holds 0 and reaches past that margin;"
        " `mdd` in `figures/claims.csv` gives the smallest difference each could detect).",
        "",
    ]
    stem, space, variant = zip(*table["claim_id"].map(_split_id), strict=True)
    parts = table.assign(stem=stem, space=space, variant=variant)
    titles = {
        (2, ""): "Chapters 2–3, shipped rule bases (fitted on human colour naming)",
        (
            2,
            "balls_rulebase",
        ): "Chapters 2–3, rule base re-fitted on the balls' calibration split (our extension)",
        (4, ""): "Chapter 4, NAO + IP + Xtion (Dempster, max BetP)",
        (9, ""): "Beyond the thesis: cameras that are not distinct sources (notebook 09)",
    }
    parts["group"] = [
        (9, v) if str(i).startswith(NON_DISTINCT) else (4 if c == 4 else 2, v)
        for i, c, v in zip(parts["claim_id"], parts["chapter"], parts["variant"], strict=True)
    ]
    for group, title in titles.items():
        sub = parts[parts["group"] == group]
        if sub.empty:
            continue
        spaces = [s for s in _SPACES if s in set(sub["space"])]
        header = (
            ["claim", "kind", "source", *(_SPACES[s] for s in spaces)]
            if spaces
            else ["claim", "kind", "source", "difference [interval] verdict"]
        )
        lines += [f"**{title}**", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        for _, rows in sub.groupby("stem", sort=False):
            first = rows.iloc[0]
            statement = first.statement + (f" ({first.metric})" if spaces else "")
            cells = (
                [
                    _cell(rows[rows.space == s].iloc[0]) if (rows.space == s).any() else ""
                    for s in spaces
                ]
                if spaces
                else [_cell(first)]
            )
            lines.append("| " + " | ".join([statement, first.kind, first.source, *cells]) + " |")
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def update_results_block(readme: Path, claims_csv: Path) -> bool:
    """Rewrite README's block between :data:`RESULTS_BEGIN` and :data:`RESULTS_END`.

    Returns
    -------
    bool
        True when the file changed.
    """
    readme, claims_csv = Path(readme), Path(claims_csv)
    text = readme.read_text()
    if RESULTS_BEGIN not in text or RESULTS_END not in text:
        raise ValueError(f"{readme.name}: no {RESULTS_BEGIN} … {RESULTS_END} block to rewrite")
    head, rest = text.split(RESULTS_BEGIN, 1)
    _, tail = rest.split(RESULTS_END, 1)
    block = results_markdown(pd.read_csv(claims_csv))
    new = f"{head}{RESULTS_BEGIN}\n{block}{RESULTS_END}{tail}"
    if new == text:
        return False
    readme.write_text(new)
    return True
