"""Tables of results: rates with intervals per class and per condition, confusions, masses.

One implementation for both chapters. The input of the rate tables is a **correct** table: one
row per trial (a ball in chapters 2–3, a test view in chapter 4), one boolean column per
method (a camera alone, or a camera set fused by a rule), True where that method's decision
is the truth. Every interval is :func:`nao_fusion.evaluation.statistics.bootstrap_interval`
over the trials, the same resample for every method, so methods stay paired.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from nao_fusion.core.belief import MassFunction, decide
from nao_fusion.core.scalars import is_real_number
from nao_fusion.evaluation.statistics import bootstrap_interval

__all__ = [
    "confusion_matrix",
    "correct_table",
    "decision_table",
    "describe_masses",
    "focal_set_name",
    "interval_text",
    "markdown_table",
    "mass_table",
    "rate_table",
    "rates_by_condition",
    "single_mass",
]

#: Columns of :func:`rate_table` and :func:`rates_by_condition` after the grouping column.
RATE_COLUMNS = ("method", "rate", "ci_low", "ci_high", "n")


def correct_table(decisions: pd.DataFrame, truth, methods: Sequence[str]) -> pd.DataFrame:
    """Boolean table ``decision == truth`` for each method (a decision column of ``decisions``).

    Parameters
    ----------
    decisions : DataFrame
        One row per trial; a column per method holding its decided class (a label or an
        index; a "no decision" code never equals a truth).
    truth : array_like, shape (n,)
        The true class of each trial, coded as the decisions are.
    methods : sequence of str
        Decision columns to score.

    Returns
    -------
    DataFrame of bool, shape (n, len(methods))
    """
    methods = list(methods)
    if not methods:
        raise ValueError("methods: expected at least one decision column")
    missing = [m for m in methods if m not in decisions.columns]
    if missing:
        raise ValueError(
            f"methods: no decision column(s) {missing} (have {list(decisions.columns)})"
        )
    truth = np.asarray(truth)
    if truth.shape != (len(decisions),):
        raise ValueError(f"truth: expected shape ({len(decisions)},), got {truth.shape}")
    return pd.DataFrame(
        {m: decisions[m].to_numpy() == truth for m in methods}, index=decisions.index
    )


def _check_correct(correct: pd.DataFrame) -> np.ndarray:
    if not isinstance(correct, pd.DataFrame) or correct.shape[1] == 0:
        raise TypeError("correct: expected a DataFrame with one boolean column per method")
    values = correct.to_numpy()
    if values.dtype != bool:
        raise TypeError(f"correct: expected boolean columns, got dtype {values.dtype}")
    return values.astype(np.float64)


def _rate_rows(values, methods, n_boot, seed, level, extra: dict) -> list[dict]:
    rate = values.mean(axis=0)
    if n_boot:
        low, high = bootstrap_interval(values, n_boot=n_boot, seed=seed, level=level)
    else:
        low = high = np.full(len(methods), np.nan)
    n = len(values)
    return [
        {**extra, "method": m, "rate": rate[j], "ci_low": low[j], "ci_high": high[j], "n": n}
        for j, m in enumerate(methods)
    ]


def rate_table(
    correct: pd.DataFrame,
    classes=None,
    *,
    labels: Sequence[str] | None = None,
    class_column: str = "class",
    n_boot: int = 1000,
    seed: int | np.random.Generator = 0,
    level: float = 0.95,
) -> pd.DataFrame:
    """Rate of each method per true class and overall, with bootstrap intervals.

    Thesis Tables 3.11–3.14 (colours) and 4.6–4.8 (objects) report such rates.

    Parameters
    ----------
    correct : DataFrame of bool, shape (n, M)
        From :func:`correct_table`.
    classes : array_like of int, shape (n,), optional
        True class index of each trial; without it, only the overall row is given.
    labels : sequence of str, optional
        Class names in index order (required with ``classes``); rows follow this order.
    class_column : str
        Name of the class column of the result.
    n_boot : int
        Bootstrap resamples (0 = no intervals).
    seed : int or numpy Generator
        One generator draws the resamples of every class in turn.
    level : float
        Confidence level of the percentile interval.

    Returns
    -------
    DataFrame (tidy)
        ``<class_column>`` (a label, or ``"all"``), ``method``, ``rate``, ``ci_low``,
        ``ci_high``, ``n``; the ``"all"`` rows first, classes without trials left out.
    """
    values = _check_correct(correct)
    methods = list(correct.columns)
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    subsets = [("all", np.ones(len(values), bool))]
    if classes is not None:
        classes = np.asarray(classes)
        if classes.shape != (len(values),):
            raise ValueError(f"classes: expected shape ({len(values)},), got {classes.shape}")
        if labels is None:
            raise ValueError("labels: required with classes (the class names in index order)")
        subsets += [(name, classes == k) for k, name in enumerate(labels)]
    rows = []
    for name, mask in subsets:
        if mask.any():
            rows += _rate_rows(values[mask], methods, n_boot, rng, level, {class_column: name})
    return pd.DataFrame(rows, columns=[class_column, *RATE_COLUMNS])


def rates_by_condition(
    correct: pd.DataFrame,
    condition,
    *,
    name: str = "condition",
    n_boot: int = 1000,
    seed: int = 0,
    level: float = 0.95,
) -> pd.DataFrame:
    """Rate of each method per value of a condition (lighting, distance …), with intervals.

    Parameters
    ----------
    correct : DataFrame of bool, shape (n, M)
        From :func:`correct_table`.
    condition : array_like, shape (n,)
        The condition of each trial (values, or ``pandas.cut`` intervals).
    name : str
        Name of the condition column of the result.
    n_boot, level
        As in :func:`rate_table`.
    seed : int
        Each condition value is resampled with its own generator seeded by ``seed``, so that
        its interval does not depend on which other values are present.

    Returns
    -------
    DataFrame (tidy)
        ``<name>``, ``method``, ``rate``, ``ci_low``, ``ci_high``, ``n``, sorted by condition.
    """
    values = _check_correct(correct)
    key = pd.Series(condition).reset_index(drop=True)
    if len(key) != len(values):
        raise ValueError(
            f"condition: expected {len(values)} values (one per trial), got {len(key)}"
        )
    methods = list(correct.columns)
    rows = []
    codes, uniques = pd.factorize(key, sort=True)
    if (codes < 0).any():
        raise ValueError("condition: missing values (NaN) are not a condition")
    for k, value in enumerate(uniques):
        mask = codes == k
        rows += _rate_rows(values[mask], methods, n_boot, seed, level, {name: value})
    return pd.DataFrame(rows, columns=[name, *RATE_COLUMNS])


def confusion_matrix(decision, truth, labels: Sequence[str]) -> pd.DataFrame:
    """Counts of (true class, decided class); a negative decision is counted as ``"none"``.

    Parameters
    ----------
    decision, truth : array_like of int, shape (n,)
        Class indices into ``labels``; ``decision < 0`` is no decision.
    labels : sequence of str

    Returns
    -------
    DataFrame of int, shape (len(labels), len(labels) + 1)
        Rows ``true``, columns ``decided`` (the labels, then ``"none"``).
    """
    labels = list(labels)
    n = len(labels)
    decision = np.asarray(decision)
    truth = np.asarray(truth)
    if decision.shape != truth.shape or decision.ndim != 1:
        raise ValueError(
            f"decision, truth: expected equal 1-D shapes, got {decision.shape}, {truth.shape}"
        )
    if truth.size and (truth.min() < 0 or truth.max() >= n or decision.max() >= n):
        raise ValueError(f"decision, truth: expected class indices below {n}")
    d = np.where(decision < 0, n, decision)
    counts = np.zeros((n, n + 1), dtype=int)
    np.add.at(counts, (truth, d), 1)
    return pd.DataFrame(
        counts,
        index=pd.Index(labels, name="true"),
        columns=pd.Index([*labels, "none"], name="decided"),
    )


def focal_set_name(frame, mask: int) -> str:
    """``"∅"``, ``"Ω"`` or ``"{pink, red}"`` (labels in frame order) for a bitmask."""
    if mask == 0:
        return "∅"
    if mask == frame.omega:
        return "Ω"
    return "{" + ", ".join(frame.to_labels(mask)) + "}"


def single_mass(m: MassFunction, what: str) -> MassFunction:
    """``m`` simplified, after checking it is one mass function (batch shape ()) named ``what``."""
    if not isinstance(m, MassFunction):
        raise TypeError(f"{what}: expected a MassFunction, got {type(m).__name__}")
    if m.batch_shape != ():
        raise ValueError(f"{what}: expected batch shape (), got {m.batch_shape}")
    return m.simplify()


def _check_results(results: Mapping[str, MassFunction]) -> dict[str, MassFunction]:
    if not isinstance(results, Mapping) or not results:
        raise ValueError("results: expected a non-empty dict {name: MassFunction}")
    out = {name: single_mass(m, f"results[{name!r}]") for name, m in results.items()}
    frames = {m.frame for m in out.values()}
    if len(frames) != 1:
        raise ValueError("results: all mass functions must share one frame")
    return out


def mass_table(results: Mapping[str, MassFunction], digits: int = 4) -> pd.DataFrame:
    """Masses of several mass functions side by side.

    Parameters
    ----------
    results : dict {name: MassFunction of batch shape ()}
        e.g. ``{"camera 1": m1, "Dempster": combine([m1, m2]), ...}``.
    digits : int
        Rounding of the table.

    Returns
    -------
    DataFrame
        One row per focal set appearing in any of them (ordered by cardinality, then
        bitmask; Ω last), one column per name; 0 where a set is not focal.
    """
    res = _check_results(results)
    frame = next(iter(res.values())).frame
    masks = sorted(
        {int(k) for m in res.values() for k, v in zip(m.focal, m.mass, strict=True) if v != 0},
        key=lambda k: (k == frame.omega, bin(k).count("1"), k),
    )
    data = {name: [float(m.mass_of(k)) for k in masks] for name, m in res.items()}
    table = pd.DataFrame(data, index=[focal_set_name(frame, k) for k in masks])
    table.index.name = "focal set"
    return table.round(digits)


def describe_masses(column: pd.Series, min_mass: float = 5e-3, digits: int = 2) -> str:
    """``"m({red}) = 0.62, m(Ω) = 0.38"``: one column of :func:`mass_table`, in words.

    Focal sets whose mass is below ``min_mass`` in absolute value are left out (they would
    print as 0.00), the rest in table order with ``digits`` decimals.
    """
    if not isinstance(column, pd.Series):
        raise TypeError(f"column: expected a pandas Series, got {type(column).__name__}")
    kept = column[column.abs() > min_mass]
    return ", ".join(f"m({s}) = {v:.{digits}f}" for s, v in kept.items())


def decision_table(
    results: Mapping[str, MassFunction],
    criterion: str = "pignistic",
    digits: int = 4,
    *,
    ties: str = "first",
) -> pd.DataFrame:
    """For each mass function: decided label, its bel / BetP / pl, and m(∅), m(Ω).

    The decision is :func:`nao_fusion.core.belief.decide` with ``criterion`` and ``ties`` (the
    thesis decides by maximum pignistic probability, §3.3.1). With ``ties="reject"`` a shared
    maximum is no decision, ``"(none)"``, and its bel / BetP / pl are NaN (docs/design.md §4.13).
    """
    res = _check_results(results)
    rows = []
    for name, m in res.items():
        k = int(decide(m, criterion=criterion, ties=ties))
        label = m.frame.labels[k] if k >= 0 else "(none)"
        p = m.pignistic(if_empty="nan")
        rows.append(
            {
                "rule": name,
                "decision": label,
                "bel": float(m.belief(1 << k)) if k >= 0 else np.nan,
                "BetP": float(p[k]) if k >= 0 else np.nan,
                "pl": float(m.plausibility(1 << k)) if k >= 0 else np.nan,
                "m(∅)": float(m.empty_mass()),
                "m(Ω)": float(m.mass_of(m.frame.omega)),
            }
        )
    return pd.DataFrame(rows).round(digits)


def interval_text(value, low, high, digits: int = 2, *, signed: bool = False) -> str:
    """A value and its interval as prose prints them: ``"0.65 [0.61, 0.69]"``.

    ``signed`` puts a sign on every number (a difference: ``"+0.12 [+0.03, +0.20]"``).

    Examples
    --------
    >>> interval_text(0.6519, 0.6130, 0.6907)
    '0.65 [0.61, 0.69]'
    >>> interval_text(0.1074, 0.0481, 0.1333, 3, signed=True)
    '+0.107 [+0.048, +0.133]'

    Raises
    ------
    ValueError
        A number is NaN or infinite (a metric over no trials has no value to print; the
        caller says so in words).
    """
    for name, number in (("value", value), ("low", low), ("high", high)):
        if not is_real_number(number):
            raise TypeError(f"{name}: expected a number, got {number!r}")
        if not np.isfinite(number):  # a metric over no trials: say so in words, not "nan"
            raise ValueError(f"{name}: expected a finite number, got {number!r}")
    spec = f"{'+' if signed else ''}.{digits}f"
    return f"{value:{spec}} [{low:{spec}}, {high:{spec}}]"


def markdown_table(table: pd.DataFrame, floatfmt: str = ".3f") -> str:
    """A DataFrame as a GitHub Markdown table (no index), floats formatted with ``floatfmt``.

    Notebooks print their results through it, so that the numbers of the prose come from
    the computed tables.

    Examples
    --------
    >>> print(markdown_table(pd.DataFrame({"a": [1.23456], "b": ["x"]})))
    | a | b |
    |---|---|
    | 1.235 | x |
    """

    if not isinstance(table, pd.DataFrame):
        raise TypeError(f"table: expected a DataFrame, got {type(table).__name__}")
    if table.columns.empty:
        raise ValueError("table: expected at least one column, got none")

    def cell(value) -> str:
        if isinstance(value, float | np.floating):
            return "" if np.isnan(value) else format(float(value), floatfmt)
        return str(value).replace("|", "\\|")

    header = "| " + " | ".join(str(c) for c in table.columns) + " |"
    rule = "|" + "|".join("---" for _ in table.columns) + "|"
    body = ["| " + " | ".join(cell(v) for v in row) + " |" for row in table.itertuples(index=False)]
    return "\n".join([header, rule, *body])
