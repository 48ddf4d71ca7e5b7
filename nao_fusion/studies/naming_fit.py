"""Rule bases fitted to human colour naming, and the baselines they are judged against.

Thesis §2.4: the membership functions and rules were designed by hand (thesis: the tables
are not available, docs/thesis.md §2.4.2–2.4.3). The shipped rule bases
(``nao_fusion/core/rulebases/hsv.toml``, ``lab.toml``) keep hand-placed breakpoints and fit
only the rule conclusions. Here the breakpoints are fitted too, on the xkcd **calibration**
half only (:func:`nao_fusion.data.naming.split`), our choice (docs/design.md §4.32):

* every input variable keeps the labels of its shipped rule base (or of another start,
  :func:`start_variables`, e.g. a finer grid built with :func:`linear_partition`) and
  becomes a *partition*: consecutive labels meet at a crossover x_k with a half-width w_k
  (label k rises on [x_{k−1} − w_{k−1}, x_{k−1} + w_{k−1}] and falls on [x_k − w_k,
  x_k + w_k]; the end labels are open shoulders, hue's labels go round the circle).
  Parametrised by the first crossover, the positive gaps between crossovers and the
  half-widths, every trapezoid stays ordered and valid whatever the optimiser tries (where
  two ramps would cross they meet at their midpoint), and the circular hue stays circular;
* the conclusions and weights are re-chosen for each trial by the Wang–Mendel vote of
  :func:`nao_fusion.core.rulebases.fit_consequents`, the achromatic cells (HSV: S low or V
  dark; Lab: a and b both zero) keeping no rule;
* the objective is a smooth surrogate of agreement: per name, the logistic
  σ((0.5 − d)/τ) of the circular distance d from y to the name's constant (d < 0.5 is
  agreement at ε = 0.5); maximised by Powell's method (scipy.optimize), deterministic from
  the shipped breakpoints, and stopped after the number of iterations that a stratified
  5-fold cross-validation repeated 5 times inside the calibration half prefers
  (:func:`choose_iterations`);
* the vote and the surrogate are either class-balanced (each colour counts alike: the
  surrogate averaged half per name and half per colour) or per name (each name counts
  alike, as agreement does), and (Lab) with the rules that conclude one colour at every
  lightness merged into one rule without an L clause or not, whichever that
  cross-validation prefers (:func:`choose_setting`).

Baselines on the same split: the **ceiling**, k nearest neighbours in CIE Lab fitted on the
calibration names (k = 9), and the **floor**, a nine-line hue partition (each name takes the
colour of the nearest circular median hue of the calibration names).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from nao_fusion.core import colours, rulebases
from nao_fusion.core.fuzzy import LinguisticVariable, MembershipFunction, SugenoSystem
from nao_fusion.core.scalars import is_whole_number
from nao_fusion.data import naming
from nao_fusion.evaluation.statistics import bootstrap_interval

__all__ = [
    "MERGE_ALONG",
    "TAU",
    "agreement_table",
    "ball_tables",
    "choose_iterations",
    "choose_setting",
    "fit_rule_base",
    "hue_partition_predict",
    "knn_predict",
    "linear_partition",
    "partition_variables",
    "predicted_colour",
    "settings",
    "soft_agreement",
    "start_variables",
    "stratified_folds",
    "system_at",
    "to_toml",
]

#: Temperature of the logistic surrogate (scale units).
TAU = 0.15

_SKIP = {
    "hsv": lambda lab: lab["S"] == "low" or lab["V"] == "dark",
    "lab": lambda lab: lab["a"] == "zero" and lab["b"] == "zero",
}
_MIN_SUPPORT = {"hsv": 0.3, "lab": 0.3}
#: The variable whose clause a rule may drop (``merge=True``): Lab's lightness. HSV has none:
#: its achromatic cells are set by S and V, which a merged rule would cover, and no H
#: clause is ever irrelevant.
MERGE_ALONG = {"hsv": None, "lab": "L"}


def predicted_colour(y) -> np.ndarray:
    """Index of the nearest colour constant of each y (−1 for NaN, "no colour")."""
    y = np.asarray(y, dtype=np.float64)
    out = np.full(y.shape, -1, dtype=np.intp)
    ok = ~np.isnan(y)
    out[ok] = (np.round(y[ok]).astype(np.intp) - 1) % len(colours.COLOURS)
    return out


# ------------------------------------------------------------------ parametrisation
def _variable_start(var: LinguisticVariable) -> tuple[np.ndarray, np.ndarray]:
    """Crossovers and half-widths read off a shipped variable (label k's falling ramp)."""
    xs, ws = [], []
    terms = list(var.terms.values())
    n_cross = len(terms) if var.circular else len(terms) - 1
    for k in range(n_cross):
        p = terms[k].params
        c, d = (p[1], p[2]) if terms[k].kind == "triangle" else (p[2], p[3])
        if var.circular:
            d = c + (d - c) % 360.0
        xs.append((c + d) / 2)
        ws.append(max((d - c) / 2, 1e-3))
    return np.array(xs), np.array(ws)


def _variables_of(system) -> list[LinguisticVariable]:
    return list(system.variables if isinstance(system, SugenoSystem) else system)


def _theta_start(system) -> np.ndarray:
    parts = []
    for var in _variables_of(system):
        xs, ws = _variable_start(var)
        if var.circular:
            xs = np.rad2deg(np.unwrap(np.deg2rad(xs)))
        parts.append(np.r_[xs[0], np.diff(xs), ws])
    return np.concatenate(parts)


def partition_variables(system, theta) -> list[LinguisticVariable]:
    """The variables of ``system`` (a rule base or a sequence of variables) with the
    partition breakpoints ``theta`` (see module)."""
    theta = np.asarray(theta, dtype=np.float64)
    out, pos = [], 0
    for var in _variables_of(system):
        labels = var.labels
        n_cross = len(labels) if var.circular else len(labels) - 1
        first, gaps = theta[pos], np.abs(theta[pos + 1 : pos + n_cross])
        widths = np.abs(theta[pos + n_cross : pos + 2 * n_cross]) + 1e-6
        pos += 2 * n_cross
        xs = first + np.concatenate([[0.0], np.cumsum(gaps)])
        if var.circular:
            span = xs[-1] - xs[0]
            if span >= 360.0:  # keep the crossovers inside one turn
                xs = xs[0] + (xs - xs[0]) * (359.0 / span)
        terms = {}
        for k, label in enumerate(labels):
            if var.circular:
                lo, hi = k - 1, k
                x_lo = xs[lo] - 360.0 if lo < 0 else xs[lo]
                x_hi = xs[hi]
                w_lo, w_hi = widths[lo], widths[hi]
            else:
                x_lo = xs[k - 1] if k > 0 else -math.inf
                x_hi = xs[k] if k < n_cross else math.inf
                w_lo = widths[k - 1] if k > 0 else 0.0
                w_hi = widths[k] if k < n_cross else 0.0
            a, b, c, d = x_lo - w_lo, x_lo + w_lo, x_hi - w_hi, x_hi + w_hi
            if b > c:  # ramps would cross: they meet at the midpoint
                b = c = (b + c) / 2
            a, d = min(a, b), max(c, d)
            if var.circular:
                params = tuple(float(v % 360.0) for v in (a, b, c, d))
                terms[label] = MembershipFunction(
                    "circular_trapezoid", params, var.terms[label].period
                )
            else:
                terms[label] = MembershipFunction("trapezoid", (a, b, c, d))
        out.append(LinguisticVariable(var.name, terms, var.unit, var.range, var.circular))
    return out


def _merge_along(space: str, merge: bool) -> str | None:
    """The variable ``merge`` merges rules along in ``space`` (None without ``merge``)."""
    if merge and MERGE_ALONG[space] is None:
        raise ValueError(f"merge: the {space} rule base has no variable to merge along")
    return MERGE_ALONG[space] if merge else None


#: The labels the achromatic test (:data:`_SKIP`) reads, by variable: a start must have them.
_SKIP_LABELS = {"hsv": {"S": "low", "V": "dark"}, "lab": {"a": "zero", "b": "zero"}}


def start_variables(space: str, start=None) -> list[LinguisticVariable]:
    """The input variables a fit of ``space`` starts from: ``start``'s, checked, or the
    shipped base's.

    ``start`` is a sequence of :class:`~nao_fusion.core.fuzzy.LinguisticVariable` (for
    example from :func:`linear_partition`) or a rule base, of which only the variables are
    used (labels and breakpoints, never its rules). It must have the shipped base's
    variables in the same order (HSV: H, S, V; Lab: L, a, b) and the labels that mark the
    achromatic cells (HSV: S ``low``, V ``dark``; Lab: a and b ``zero``); any other labels,
    as many as wanted, may be used.
    """
    return _start(space, start)[1]


def _start(space: str, start) -> tuple[SugenoSystem, list[LinguisticVariable]]:
    """The shipped rule base of ``space`` (read once: its ``inputs_from_rgb`` gives the fit's
    inputs) and the checked variables of ``start`` (see :func:`start_variables`)."""
    if space not in _SKIP:
        raise ValueError(f"space: expected 'hsv' or 'lab', got {space!r}")
    system = rulebases.load(space)
    shipped = system.variables
    if start is None:
        return system, list(shipped)
    try:
        variables = _variables_of(start)
    except TypeError:  # not iterable
        variables = [start]
    if not all(isinstance(v, LinguisticVariable) for v in variables):
        raise TypeError("start: expected a SugenoSystem or a sequence of LinguisticVariable")
    names = [v.name for v in shipped]
    if [v.name for v in variables] != names:
        raise ValueError(
            f"start: expected the {space} variables {names}, got {[v.name for v in variables]}"
        )
    for var, ship in zip(variables, shipped, strict=True):
        if var.circular != ship.circular:
            raise ValueError(f"start: variable {var.name!r} must be circular={ship.circular}")
        label = _SKIP_LABELS[space].get(var.name)
        if label is not None and label not in var.labels:
            raise ValueError(
                f"start: variable {var.name!r} needs the label {label!r} (the achromatic "
                f"cells), got {var.labels}"
            )
    return system, variables


def linear_partition(
    name: str,
    labels,
    crossovers,
    half_widths,
    *,
    unit: str = "",
    value_range: tuple[float, float] = (0.0, 1.0),
) -> LinguisticVariable:
    """A linear variable whose labels form a partition (module docstring), for a ``start``.

    Parameters
    ----------
    name : str
        Variable name ("a").
    labels : sequence of str
        The K labels, lowest first.
    crossovers : sequence of float
        The K − 1 increasing crossovers, in the variable's unit.
    half_widths : float or sequence of float
        Ramp half-widths (one for all, or K − 1), > 0; where two ramps would cross they meet
        at their midpoint.
    """
    labels = [str(label) for label in labels]
    xs = np.asarray(crossovers, dtype=np.float64).ravel()
    if len(labels) < 2 or len(set(labels)) != len(labels) or xs.size != len(labels) - 1:
        raise ValueError(
            f"labels, crossovers: expected K ≥ 2 distinct labels and K − 1 crossovers, got "
            f"{len(labels)} labels and {xs.size} crossovers"
        )
    if not (np.isfinite(xs).all() and (np.diff(xs) > 0).all()):
        raise ValueError(f"crossovers: expected finite and increasing, got {xs.tolist()}")
    ws = np.asarray(half_widths, dtype=np.float64)
    if ws.ndim > 1 or ws.size not in (1, xs.size) or not (np.isfinite(ws).all() and (ws > 0).all()):
        raise ValueError(
            f"half_widths: expected one or {xs.size} finite values > 0, got {ws.tolist()}"
        )
    ws = np.broadcast_to(ws.ravel(), xs.shape)
    placeholder = MembershipFunction("trapezoid", (0.0, 0.0, 1.0, 1.0))
    var = LinguisticVariable(name, dict.fromkeys(labels, placeholder), unit, value_range)
    return partition_variables([var], np.r_[xs[0], np.diff(xs), ws])[0]


def _system(
    space: str, variables, x, truth, balance: bool = True, merge: bool = False
) -> SugenoSystem:
    lines = rulebases.fit_consequents(
        variables,
        x,
        truth,
        min_support=_MIN_SUPPORT[space],
        weights="purity",
        balance=balance,
        skip=_SKIP[space],
        merge_along=_merge_along(space, merge),
    )
    return SugenoSystem(variables, lines, name=f"{space}_fitted", space=space)


def soft_agreement(y, truth, tau: float = TAU, *, balance: bool = True) -> float:
    """The smooth surrogate: mean of σ((0.5 − d)/τ), half per name and half per colour
    (``balance``), or per name only (the agreement it stands for)."""
    y = np.asarray(y, dtype=np.float64)
    truth = np.asarray(truth)
    const = np.array([colours.SCALE[c] for c in colours.COLOURS], dtype=np.float64)[truth]
    d = colours.circular_scale_distance(np.where(np.isnan(y), const + 4.5, y), const)
    soft = 1.0 / (1.0 + np.exp(-(0.5 - d) / tau))
    if not balance:
        return float(soft.mean())
    per_colour = [soft[truth == k].mean() for k in np.unique(truth)]
    return 0.5 * float(soft.mean()) + 0.5 * float(np.mean(per_colour))


def fit_rule_base(
    space: str,
    calibration: pd.DataFrame | None = None,
    *,
    max_rules: int | None = None,
    maxiter: int = 20,
    balance: bool = True,
    merge: bool = False,
    start=None,
) -> tuple[SugenoSystem, dict]:
    """Fit the breakpoints and conclusions of the ``space`` rule base on calibration names.

    Parameters
    ----------
    space : {"hsv", "lab"}
        Start from the shipped rule base of that space (its labels and breakpoints), unless
        ``start`` is given.
    calibration : DataFrame, optional
        Labelled names (default the calibration half of :func:`naming.split`).
    max_rules : int, optional
        Largest rule count allowed (default 40 for HSV, 80 for Lab); a trial with more
        rules scores 0.
    maxiter : int
        Powell iterations.
    balance : bool
        Class-balanced conclusions and surrogate (each colour counts alike), or per name (each
        name counts alike, as agreement does); :func:`choose_setting` picks one.
    merge : bool
        Lab only: rules that conclude the same colour at every lightness drop their L
        clause (:data:`MERGE_ALONG`, ``rulebases.fit_consequents(merge_along=...)``); the
        rule count that ``max_rules`` bounds is that of the merged rules.
    start : sequence of LinguisticVariable or SugenoSystem, optional
        Start from these variables' labels and breakpoints instead of the shipped ones (see
        :func:`start_variables`); the fitted variables keep their labels.

    Returns
    -------
    (system, info)
        The fitted system and ``info`` (``theta``, ``surrogate_start``, ``surrogate``,
        ``evaluations``).
    """
    from scipy import optimize

    shipped, first = _start(space, start)
    _merge_along(space, merge)  # refused before the search, whose loss hides errors
    max_rules = max_rules or {"hsv": 40, "lab": 80}[space]
    cal = naming.split()[0] if calibration is None else calibration
    x = shipped.inputs_from_rgb(naming.rgb_array(cal))
    truth = cal["truth"].to_numpy()

    def loss(theta):
        try:
            fis = _system(space, partition_variables(first, theta), x, truth, balance, merge)
        except ValueError:
            return 0.0
        if len(fis.rules) > max_rules:
            return 0.0
        return -soft_agreement(fis.evaluate(x), truth, balance=balance)

    theta0 = _theta_start(first)
    history: list[np.ndarray] = []
    res = optimize.minimize(
        loss,
        theta0,
        method="Powell",
        options={"maxiter": maxiter, "xtol": 1e-3, "ftol": 1e-5},
        callback=lambda xk: history.append(np.array(xk, dtype=np.float64)),
    )
    fis = _system(space, partition_variables(first, res.x), x, truth, balance, merge)
    info = {
        "theta": res.x,
        "surrogate_start": -loss(theta0),
        "surrogate": -float(res.fun),
        "evaluations": int(res.nfev),
        "history": history,
        "iterations": len(history),
    }
    return fis, info


def system_at(
    space: str,
    theta,
    calibration: pd.DataFrame,
    *,
    balance: bool = True,
    merge: bool = False,
    start=None,
) -> SugenoSystem:
    """The rule base of breakpoints ``theta`` (on the labels of ``start``, default the
    shipped base's; :func:`start_variables`), conclusions voted on ``calibration``."""
    shipped, first = _start(space, start)
    x = shipped.inputs_from_rgb(naming.rgb_array(calibration))
    truth = calibration["truth"].to_numpy()
    return _system(space, partition_variables(first, theta), x, truth, balance, merge)


def stratified_folds(truth, folds: int, seed: int) -> np.ndarray:
    """Fold index (0 … ``folds`` − 1) of each name, stratified by colour.

    Each colour's names are shuffled (``numpy.random.default_rng(seed)``) and dealt to the
    folds in turn, the dealing carried on from one colour to the next, so fold sizes differ
    by at most one and every fold holds each colour in proportion.
    """
    truth = np.asarray(truth)
    if not (is_whole_number(folds) and 2 <= folds <= truth.size):
        raise ValueError(f"folds: expected an integer in [2, {truth.size}], got {folds!r}")
    rng = np.random.default_rng(seed)
    out = np.empty(truth.size, dtype=np.intp)
    dealt = 0
    for colour in np.unique(truth):
        members = rng.permutation(np.flatnonzero(truth == colour))
        out[members] = (dealt + np.arange(members.size)) % folds
        dealt += members.size
    return out


def _fold_scores(item: tuple) -> np.ndarray:
    """One fold of :func:`choose_iterations`: fit on the other folds, then whether each name of
    the fold is named right after each Powell iteration: ``correct[iteration, name]`` (row 0:
    the starting breakpoints)."""
    space, cal, in_fold, maxiter, balance, merge, start = item
    fit_part, score_part = cal[~in_fold], cal[in_fold]
    setting = {"balance": balance, "merge": merge, "start": start}
    _, info = fit_rule_base(space, fit_part, maxiter=maxiter, **setting)
    thetas = [_theta_start(start_variables(space, start)), *info["history"]]
    truth = score_part["truth"].to_numpy()
    rgb = naming.rgb_array(score_part)
    correct = [
        predicted_colour(system_at(space, t, fit_part, **setting).evaluate_rgb(rgb)) == truth
        for t in thetas
    ]
    return np.array(correct)


def choose_iterations(
    space: str,
    calibration: pd.DataFrame | None = None,
    *,
    maxiter: int = 10,
    seed: int = 1,
    balance: bool = True,
    merge: bool = False,
    folds: int = 5,
    repeats: int = 5,
    jobs: int | None = 1,
    start=None,
) -> pd.DataFrame:
    """Early stopping chosen inside the calibration half: agreement against Powell iterations,
    by repeated stratified k-fold cross-validation.

    The calibration names are dealt into ``folds`` stratified folds
    (:func:`stratified_folds`), ``repeats`` times with the seeds ``seed``, ``seed`` + 1, …;
    the rule base is fitted on all folds but one and scored, after every Powell iteration,
    on the fold left out. A repeat's agreement is that of its pooled out-of-fold
    predictions; the table's, the mean over repeats. Our choice (docs/design.md §4.32): five
    folds repeated five times, because with 274 names a 2-fold split fits on 137 and its
    score varies more from one split to the next than the differences it must tell apart
    (repeated k-fold: Kohavi, IJCAI 1995; Kim, Comput. Stat. Data Anal. 53, 2009).

    ``start``: the variables whose labels and breakpoints every fit starts from
    (:func:`start_variables`; default the shipped base's).

    Returns
    -------
    DataFrame
        One row per iteration count (0 = the starting breakpoints, conclusions re-voted):
        ``iterations``, ``agreement``; ``attrs["chosen"]`` is the count of largest agreement
        (the smallest on ties); ``attrs["by_repeat"]`` each repeat's agreement (a list per
        repeat, by iteration count). A fold whose fit stopped early keeps its last iterate. The
        evaluation half is never used. The result does not depend on ``jobs``.
    """
    from nao_fusion.data.registry import run_jobs

    if not (is_whole_number(repeats) and repeats >= 1):
        raise ValueError(f"repeats: expected an integer ≥ 1, got {repeats!r}")
    start_variables(space, start)  # a bad start is named here, not inside a worker
    cal = naming.split()[0] if calibration is None else calibration
    cal = cal.reset_index(drop=True)
    truth = cal["truth"].to_numpy()
    assignments = [stratified_folds(truth, folds, seed + r) for r in range(repeats)]
    items = [
        (space, cal, assignment == f, maxiter, balance, merge, start)
        for assignment in assignments
        for f in range(folds)
    ]
    results = run_jobs(_fold_scores, items, jobs=jobs, progress=False, desc="cv", unit="fold")
    n_rows = max(correct.shape[0] for correct in results)
    agreement = np.zeros((repeats, n_rows))
    for k, correct in enumerate(results):
        padded = np.vstack([correct, np.repeat(correct[-1:], n_rows - correct.shape[0], 0)])
        agreement[k // folds] += padded.sum(axis=1)
    agreement /= truth.size
    table = pd.DataFrame(
        {"iterations": np.arange(n_rows), "agreement": agreement.mean(axis=0).astype(float)}
    )
    best = table["agreement"].max()
    table.attrs["chosen"] = int(table.loc[table["agreement"] == best, "iterations"].min())
    table.attrs["by_repeat"] = agreement.tolist()  # [repeat][iterations]: the spread
    return table


def settings(space: str) -> list[dict]:
    """The fitting settings :func:`choose_setting` compares for ``space``: class-balanced or
    per-name vote and surrogate, and (Lab) rules merged along lightness or not."""
    if space not in _SKIP:
        raise ValueError(f"space: expected 'hsv' or 'lab', got {space!r}")
    merges = (False, True) if MERGE_ALONG[space] else (False,)
    return [{"balance": b, "merge": m} for b in (True, False) for m in merges]


def choose_setting(
    space: str, calibration: pd.DataFrame | None = None, **cv
) -> tuple[dict, pd.DataFrame]:
    """The fitting setting of :func:`settings`, chosen inside the calibration half.

    :func:`choose_iterations` (keyword arguments ``cv``) with each setting; the one of
    largest best cross-validated agreement is kept, ties going to the earlier in
    :func:`settings` order (balanced before per name, unmerged before merged: the earlier
    choices). Every setting sees the same folds. Returns ``(setting, table)``: the chosen
    setting (``{"balance": bool, "merge": bool}``) and its :func:`choose_iterations` table
    (``attrs["chosen"]`` its iterations; ``attrs["agreement_by_setting"]`` a list of
    ``(setting, best agreement)``). The evaluation half is never used.
    """
    candidates = settings(space)
    tables = [choose_iterations(space, calibration, **setting, **cv) for setting in candidates]
    best = [float(t["agreement"].max()) for t in tables]
    k = int(np.argmax(best))  # the first of the largest
    table = tables[k]
    table.attrs["agreement_by_setting"] = list(zip(candidates, best, strict=True))
    return candidates[k], table


# ------------------------------------------------------------------ baselines
def knn_predict(train: pd.DataFrame, test: pd.DataFrame, k: int = 9) -> np.ndarray:
    """k nearest calibration names in CIE Lab (Euclidean), majority colour; ties → nearest."""
    xa = colours.to_lab(naming.rgb_array(train))
    xb = colours.to_lab(naming.rgb_array(test))
    ta = train["truth"].to_numpy()
    d = ((xb[:, None, :] - xa[None, :, :]) ** 2).sum(-1)
    order = np.argsort(d, axis=1, kind="stable")[:, :k]
    votes = np.zeros((len(xb), len(colours.COLOURS)))
    for rank in range(k):  # a tiny tie-break towards the nearer neighbours
        np.add.at(votes, (np.arange(len(xb)), ta[order[:, rank]]), 1.0 + 1e-6 * (k - rank))
    return votes.argmax(axis=1)


def hue_partition_predict(train: pd.DataFrame, test: pd.DataFrame) -> np.ndarray:
    """Colour of the nearest circular median hue of the calibration names (the naive floor)."""
    ha = colours.to_hsv(naming.rgb_array(train))[:, 0]
    hb = colours.to_hsv(naming.rgb_array(test))[:, 0]
    ta = train["truth"].to_numpy()
    med = np.array([colours.circular_median_hue(ha[ta == k]) for k in range(len(colours.COLOURS))])
    d = np.abs((hb[:, None] - med[None, :] + 180.0) % 360.0 - 180.0)
    return d.argmin(axis=1)


def agreement_table(
    systems: dict[str, SugenoSystem],
    calibration: pd.DataFrame,
    evaluation: pd.DataFrame,
    *,
    n_boot: int = 2000,
    seed: int = 0,
) -> pd.DataFrame:
    """Held-out agreement (nearest colour = the name's colour) with bootstrap intervals.

    One row per method: the naive hue-partition floor, each system, the 9-NN ceiling;
    columns ``method``, ``agreement``, ``ci_low``, ``ci_high``, ``brown`` (agreement on the
    brown names), ``calibration`` (agreement on the calibration half), ``rules``.
    """
    truth_e = evaluation["truth"].to_numpy()
    truth_c = calibration["truth"].to_numpy()
    brown = colours.colour_index("brown")
    preds = {
        "nine-line hue partition (floor)": (
            hue_partition_predict(calibration, evaluation),
            hue_partition_predict(calibration, calibration),
            0,
        )
    }
    for name, fis in systems.items():
        preds[name] = (
            predicted_colour(fis.evaluate_rgb(naming.rgb_array(evaluation))),
            predicted_colour(fis.evaluate_rgb(naming.rgb_array(calibration))),
            len(fis.rules),
        )
    preds["9-NN in Lab (ceiling)"] = (
        knn_predict(calibration, evaluation),
        knn_predict(calibration, calibration),
        0,
    )
    rows = []
    for name, (pe, pc, n_rules) in preds.items():
        hit = (pe == truth_e).astype(float)
        lo, hi = bootstrap_interval(hit[:, None], n_boot=n_boot, seed=seed)
        rows.append(
            {
                "method": name,
                "agreement": float(hit.mean()),
                "ci_low": float(lo[0]),
                "ci_high": float(hi[0]),
                "brown": float(hit[truth_e == brown].mean()),
                "calibration": float(np.mean(pc == truth_c)),
                "rules": n_rules or None,
            }
        )
    return pd.DataFrame(rows)


def to_toml(system: SugenoSystem, header: str) -> str:
    """The TOML text of a rule base (the format of :mod:`nao_fusion.core.rulebases`)."""

    def num(v: float) -> str:
        return "inf" if v == math.inf else "-inf" if v == -math.inf else repr(round(float(v), 4))

    lines = [*(f"# {h}" if h else "#" for h in header.splitlines()), ""]
    lines += ["[system]", f'name = "{system.name}"', f'space = "{system.space}"', ""]
    for var in system.variables:
        lines += ["[[variables]]", f'name = "{var.name}"', f'unit = "{var.unit}"']
        lines.append(f"range = [{num(var.range[0])}, {num(var.range[1])}]")
        if var.circular:
            lines += ["circular = true", "period = 360"]
        for label, mf in var.terms.items():
            lines.append(f'terms.{label} = ["{mf.kind}", {", ".join(num(p) for p in mf.params)}]')
        lines.append("")
    lines += ["[rules]", "lines = ["]
    lines += [f'  "{r}",' for r in system.rules]
    lines += ["]", ""]
    return "\n".join(lines)


def ball_tables(
    obs: pd.DataFrame,
    systems: dict[str, dict[str, SugenoSystem]],
    eps: float = 0.25,
    *,
    n_boot: int = 1000,
    seed: int = 0,
) -> pd.DataFrame:
    """The balls' chapter 2–3 rates of several rule bases, on the test split.

    For each rule base (``systems[label][space]``): each camera's reliable detection rate
    at ``eps`` (Tables 2.5–2.6) and the recognition rate (max-BetP decision = the ball's
    colour) of each camera alone and of NAO + IP and NAO + IP + web camera fused by
    Dempster's rule (Tables 3.11–3.14), the discount reliabilities re-estimated on the
    calibration split for each rule base.

    Returns
    -------
    DataFrame
        ``rule_base``, ``space``, ``table`` ("2.5-2.6 reliable" or "3.11-3.14 recognition"),
        ``method``, ``rate``, ``ci_low``, ``ci_high``, ``n``.
    """
    from nao_fusion.studies.colour_fusion import compare_camera_sets, recognition_table
    from nao_fusion.studies.colour_observations import add_fuzzy_outputs, single_camera_rates

    rows = []
    for label, by_space in systems.items():
        for space, fis in by_space.items():
            o = add_fuzzy_outputs(obs, [space], {space: fis})
            single = single_camera_rates(o, space, [eps], n_boot=n_boot, seed=seed)
            rel = single[(single["colour"] == "all") & (single["metric"] == "reliable")]
            for _, r in rel.iterrows():
                rows.append(
                    {
                        "rule_base": label,
                        "space": space,
                        "table": "2.5-2.6 reliable",
                        "method": r["camera"],
                        "rate": r["value"],
                        "ci_low": r["ci_low"],
                        "ci_high": r["ci_high"],
                        "n": r["n"],
                    }
                )
            sets = [("nao", "ip"), ("nao", "ip", "webcam")]
            trials = compare_camera_sets(o, sets, space, eps, rules=("dempster",))
            methods = ["nao", "ip", "webcam", "nao+ip/dempster", "nao+ip+webcam/dempster"]
            rec = recognition_table(trials, methods, n_boot=n_boot, seed=seed)
            for _, r in rec[rec["colour"] == "all"].iterrows():
                rows.append(
                    {
                        "rule_base": label,
                        "space": space,
                        "table": "3.11-3.14 recognition",
                        "method": r["method"],
                        "rate": r["rate"],
                        "ci_low": r["ci_low"],
                        "ci_high": r["ci_high"],
                        "n": r["n"],
                    }
                )
    return pd.DataFrame(rows)
