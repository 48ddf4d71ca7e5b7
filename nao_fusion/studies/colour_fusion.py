"""Chapter 2–3 experiments as tidy DataFrames (no plotting): single cameras, ε, fusion.

Thesis §2.6 (Tables 2.5, 2.6: gross and reliable detection rates with different ε, HSV and
Lab), §3.3 (masses, discounting, combination, decision) and §3.4 (Tables 3.11–3.14: two
and three cameras, HSV and Lab). The thesis's numbers and protocol are not available
(thesis_facts.md §2.9–2.10, §3.8); what is computed here, and how, is our design
(DESIGN.md §4.4–4.9), run on scenes rendered by the simulator (``nao_fusion.sim``).

The input of every function is an **observations** table: one row per (trial, camera),
where a trial is one ball in one scene seen at the same moment by every camera of the rig.
Columns (see :data:`OBSERVATION_COLUMNS`): ``trial``, ``camera``, ``split``
(``"calibration"`` / ``"test"``), ``truth`` (colour term), the mean colour of the detected
ball ``h, s, v`` (degrees, [0, 1], [0, 1]) and ``L, a, b`` (CIE), NaN where the camera did
not find the ball, and any condition columns (lighting, distance …) passed through.

Protocol (DESIGN.md §4.7): each camera's reliability is its reliable detection rate on the
**calibration** split; every reported rate is on the **test** split only. Like is compared
with like: a single camera's decision is the maximum pignistic probability of its own mass,
the fused decision the maximum pignistic probability of the fused mass; a camera that did
not see the ball contributes the vacuous mass and, alone, makes no decision.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from nao_fusion.core import belief, colours, masses, rulebases, threshold
from nao_fusion.evaluation import rates, statistics

__all__ = [
    "CLAIMS_CH2_3",
    "OBSERVATION_COLUMNS",
    "SPACE_COLUMNS",
    "accuracy_table",
    "add_fuzzy_outputs",
    "calibrate_rule_base",
    "calibration_held_out",
    "camera_reliability",
    "claims_chapter2_3",
    "combine_sources",
    "compare_camera_sets",
    "condition_accuracy",
    "condition_table",
    "decoy_camera",
    "eps_tradeoff",
    "fuse",
    "load_observations",
    "observations_from_balls",
    "paired_difference",
    "pignistic_decision",
    "recognise_frame",
    "set_label",
    "single_camera_rates",
    "worked_example",
]

#: The colour-space columns of an observations table.
SPACE_COLUMNS: dict[str, tuple[str, str, str]] = {"hsv": ("h", "s", "v"), "lab": ("L", "a", "b")}

#: Columns every observations table must have.
OBSERVATION_COLUMNS: tuple[str, ...] = (
    "trial",
    "camera",
    "split",
    "truth",
    *SPACE_COLUMNS["hsv"],
    *SPACE_COLUMNS["lab"],
)

SPLITS = ("calibration", "test")


#: Columns of a ``balls`` dataset table (``nao_fusion.data.balls``) → observation columns.
_BALLS_COLOUR_COLUMNS = {
    "h": "hsv_h",
    "s": "hsv_s",
    "v": "hsv_v",
    "L": "lab_l",
    "a": "lab_a",
    "b": "lab_b",
}
_BALLS_CONDITIONS = ("lighting", "temperature_k", "strength", "distance_m", "true_distance_m")


def observations_from_balls(table: pd.DataFrame) -> pd.DataFrame:
    """Observations table from a ``balls`` dataset table (one row per camera × scene × ball).

    A trial is one ball of one scene (``"<scene_id>:<ball>"``); the mean colour is kept only
    where the camera's Hough detection found the ball (``found``), NaN otherwise, so that a
    missed ball is a camera that saw nothing, not a colour.
    """
    needed = ["scene_id", "ball", "camera", "split", "colour", "found"]
    needed += list(_BALLS_COLOUR_COLUMNS.values())
    missing = [c for c in needed if c not in table.columns]
    if missing:
        raise ValueError(f"table: not a balls dataset table, missing column(s) {missing}")
    found = table["found"].astype(bool).to_numpy()
    obs = pd.DataFrame(
        {
            "trial": table["scene_id"].astype(str) + ":" + table["ball"].astype(str),
            "camera": table["camera"].astype(str),
            "split": table["split"].astype(str),
            "truth": table["colour"].astype(str),
        }
    )
    for ours, theirs in _BALLS_COLOUR_COLUMNS.items():
        obs[ours] = np.where(found, table[theirs].to_numpy(dtype=float), np.nan)
    for c in _BALLS_CONDITIONS:
        if c in table.columns:
            obs[c] = table[c].to_numpy()
    return obs


def load_observations(name: str = "balls", spaces: Sequence[str] = ("hsv", "lab")) -> pd.DataFrame:
    """Observations of a built (or, if missing, freshly built) balls dataset, with y columns."""
    from nao_fusion.data import registry as datasets

    return add_fuzzy_outputs(observations_from_balls(datasets.load_table(name)), spaces)


def _check_observations(obs: pd.DataFrame, need_y: str | None = None) -> None:
    if not isinstance(obs, pd.DataFrame):
        raise TypeError(f"obs: expected a pandas DataFrame, got {type(obs).__name__}")
    required = list(OBSERVATION_COLUMNS) + ([need_y] if need_y else [])
    missing = [c for c in required if c not in obs.columns]
    if missing:
        hint = " (call add_fuzzy_outputs first)" if need_y in missing else ""
        raise ValueError(f"obs: missing column(s) {missing}{hint}")
    bad_split = set(obs["split"].unique()) - set(SPLITS)
    if bad_split:
        raise ValueError(f"obs: split must be one of {SPLITS}, got {sorted(bad_split)}")
    bad_truth = set(obs["truth"].unique()) - set(colours.COLOURS)
    if bad_truth:
        raise ValueError(f"obs: truth must be colour terms {colours.COLOURS}, got {bad_truth}")
    if obs.duplicated(["trial", "camera"]).any():
        raise ValueError("obs: a (trial, camera) pair appears twice")


def _check_space(space: str) -> str:
    if space not in SPACE_COLUMNS:
        raise ValueError(f"space: expected one of {tuple(SPACE_COLUMNS)}, got {space!r}")
    return space


def _check_split(split: str) -> str:
    if split not in SPLITS:
        raise ValueError(f"split: expected one of {SPLITS}, got {split!r}")
    return split


def add_fuzzy_outputs(
    obs: pd.DataFrame, spaces: Sequence[str] = ("hsv", "lab"), systems: dict | None = None
) -> pd.DataFrame:
    """Add the Sugeno output ``y_<space>`` of every observation (NaN: not seen / no rule).

    Parameters
    ----------
    obs : DataFrame
        Observations table (module docstring).
    spaces : sequence of {"hsv", "lab"}
    systems : dict, optional
        ``space -> SugenoSystem``; default the shipped rule bases (``rulebases.load``).

    Returns
    -------
    DataFrame
        A copy of ``obs`` with one ``y_<space>`` column per space.
    """
    _check_observations(obs)
    out = obs.copy()
    for space in spaces:
        fis = (systems or {}).get(space) or rulebases.load(_check_space(space))
        x = out[list(SPACE_COLUMNS[space])].to_numpy(dtype=float)
        seen = np.isfinite(x).all(axis=1)
        y = np.full(len(out), np.nan)
        if seen.any():
            y[seen] = fis.evaluate(x[seen])
        out[f"y_{space}"] = y
    return out


def single_camera_rates(
    obs: pd.DataFrame,
    space: str,
    eps: float | Sequence[float],
    *,
    split: str = "test",
    n_boot: int = 1000,
    seed: int = 0,
) -> pd.DataFrame:
    """Gross / reliable detection rates of each camera alone versus ε (Tables 2.5, 2.6).

    Returns :func:`nao_fusion.evaluation.rates.detection_rates` with ``group`` renamed ``camera``
    and a ``space`` column.
    """
    ycol = f"y_{_check_space(space)}"
    _check_observations(obs, ycol)
    sub = obs[obs["split"] == _check_split(split)]
    table = rates.detection_rates(
        sub[ycol].to_numpy(),
        sub["truth"].to_numpy(),
        eps,
        by=sub["camera"].to_numpy(),
        n_boot=n_boot,
        seed=seed,
    )
    return table.rename(columns={"group": "camera"}).assign(space=space)


def camera_reliability(
    obs: pd.DataFrame, space: str, eps: float, *, split: str = "calibration"
) -> pd.Series:
    """Reliability of each camera: its reliable detection rate on the calibration split.

    Thesis §3.3.1 "Discounting Factor and the Reliability of Sources": the values and how
    they were obtained are not available. Our choice (DESIGN.md §4.7): the share of
    calibration trials in which the camera's ε decision is the single true colour, because
    it measures exactly what the discounted mass claims — a certain, correct colour.

    Returns
    -------
    Series
        Indexed by camera, values in [0, 1].
    """
    ycol = f"y_{_check_space(space)}"
    _check_observations(obs, ycol)
    sub = obs[obs["split"] == _check_split(split)]
    if sub.empty:
        raise ValueError(f"obs: no rows in the {split!r} split")
    out = threshold.outcomes(sub[ycol].to_numpy(), sub["truth"].to_numpy(), eps)
    return out["reliable"].groupby(sub["camera"].to_numpy()).mean().rename("reliability")


def pignistic_decision(m: belief.MassFunction) -> np.ndarray:
    """Index of the label of maximum pignistic probability; -1 when the maximum is tied.

    The thesis decides by maximum pignistic probability (§3.3.1). A tie — the vacuous mass
    of a camera that saw nothing, or a pair with equal halves — is "no decision" here rather
    than the first label, because picking the first label would credit blind guesses.
    """
    return np.asarray(belief.decide(m, "pignistic", ties="reject"))


def combine_sources(sources: Sequence[belief.MassFunction], rule: str) -> belief.MassFunction:
    """:func:`nao_fusion.core.belief.combine` as the experiments use it.

    Dempster's rule on total conflict gives the vacuous mass (a trial with no decision)
    instead of raising, so that one totally conflicting trial does not stop a batch.
    """
    options = {"on_total_conflict": "vacuous"} if rule == "dempster" else {}
    return belief.combine(list(sources), rule=rule, **options)


def _trial_matrix(
    obs: pd.DataFrame, cameras: Sequence[str], ycol: str
) -> tuple[pd.DataFrame, np.ndarray]:
    """One row per trial and the outputs y of shape (T, C) of the cameras, in order.

    Condition columns (everything that is not an observation column) are taken from the
    first camera of ``cameras`` — the reference camera (NAO in the thesis's rigs), so that a
    camera-specific condition such as distance means "seen from the reference camera".
    """
    sub = obs[obs["camera"].isin(cameras)]
    y = sub.pivot(index="trial", columns="camera", values=ycol).reindex(columns=list(cameras))
    skip = {"camera", *SPACE_COLUMNS["hsv"], *SPACE_COLUMNS["lab"]}
    columns = [c for c in obs.columns if c not in skip and not c.startswith("y_")]
    first = sub.drop_duplicates("trial").set_index("trial")
    ref = sub[sub["camera"] == cameras[0]].set_index("trial").reindex(y.index)
    trials = ref[[c for c in columns if c != "trial"]].copy()
    for c in ("split", "truth"):
        trials[c] = first.loc[y.index, c]
    return trials.reset_index(), y.to_numpy(dtype=float)


def fuse(
    obs: pd.DataFrame,
    cameras: Sequence[str],
    space: str,
    eps: float,
    *,
    rules: Sequence[str] = ("dempster", "yager", "florea"),
    reliability: pd.Series | dict | None = None,
    split: str = "test",
) -> pd.DataFrame:
    """Masses → discounting → combination → max pignistic, for every trial of a split.

    Parameters
    ----------
    obs : DataFrame
        Observations with ``y_<space>`` (:func:`add_fuzzy_outputs`).
    cameras : sequence of str
        The camera set, e.g. ``("nao", "ip")`` or ``("nao", "ip", "web")``.
    space : {"hsv", "lab"}
    eps : float
        Threshold ε of the mass construction (:func:`nao_fusion.core.masses.from_fuzzy_output`).
    rules : sequence of str
        Combination rules of :func:`nao_fusion.core.belief.combine`. Dempster on total conflict
        falls back to the vacuous mass (``on_total_conflict="vacuous"``): no decision.
    reliability : Series or dict, optional
        Camera → reliability in [0, 1]; default :func:`camera_reliability` on the
        calibration split with the same ε.
    split : str
        Split to evaluate (default ``"test"``).

    Returns
    -------
    DataFrame
        One row per trial: ``trial``, ``truth`` (index into COLOURS), condition columns,
        ``conflict`` (conjunctive mass on ∅ of the discounted masses), and one decision
        column per method — ``<camera>`` for each camera alone and ``<rule>`` for each
        fusion — holding colour indices, −1 = no decision.
    """
    ycol = f"y_{_check_space(space)}"
    _check_observations(obs, ycol)
    cameras = list(cameras)
    if len(cameras) < 2:
        raise ValueError(f"cameras: expected at least two cameras to fuse, got {cameras}")
    have = sorted(obs["camera"].unique())
    if set(cameras) - set(have):
        raise ValueError(f"cameras: {sorted(set(cameras) - set(have))} not in obs (have {have})")
    if reliability is None:
        reliability = camera_reliability(obs, space, eps)
    reliability = pd.Series(reliability, dtype=float)
    missing = [c for c in cameras if c not in reliability.index]
    if missing:
        raise ValueError(f"reliability: no value for camera(s) {missing}")
    sub = obs[obs["split"] == _check_split(split)]
    if sub.empty:
        raise ValueError(f"obs: no rows in the {split!r} split")
    trials, y = _trial_matrix(sub, cameras, ycol)
    frame = masses.colour_frame()
    per_camera = [masses.from_fuzzy_output(y[:, j], eps, frame) for j in range(len(cameras))]
    out = trials.copy()
    out["truth"] = [colours.colour_index(t) for t in out["truth"]]
    for cam, m in zip(cameras, per_camera, strict=True):
        out[cam] = pignistic_decision(m)
    discounted = belief.discount(per_camera, [float(reliability[c]) for c in cameras])
    out["conflict"] = belief.conflict(discounted)
    for rule in rules:
        out[rule] = pignistic_decision(combine_sources(discounted, rule))
    return out


def _indicators(trials: pd.DataFrame, methods: Sequence[str]) -> np.ndarray:
    truth = trials["truth"].to_numpy()
    return np.stack([(trials[m].to_numpy() == truth).astype(float) for m in methods], axis=1)


def accuracy_table(
    trials: pd.DataFrame,
    methods: Sequence[str],
    *,
    n_boot: int = 1000,
    seed: int = 0,
    ci: float = 0.95,
) -> pd.DataFrame:
    """Recognition rate (max-pignistic decision = true colour) per colour and overall.

    The analogue of Tables 3.11–3.14: each single camera beside each fusion rule.

    Returns
    -------
    DataFrame (tidy)
        ``method``, ``colour`` (a term or ``"all"``), ``rate``, ``ci_low``, ``ci_high``
        (percentile bootstrap over trials), ``n``.
    """
    methods = list(methods)
    missing = [m for m in methods if m not in trials.columns]
    if missing:
        raise ValueError(f"methods: no decision column(s) {missing} in trials")
    rng = np.random.default_rng(seed)
    ind = _indicators(trials, methods)
    truth = trials["truth"].to_numpy()
    rows = []
    subsets = [("all", np.ones(len(trials), bool))]
    subsets += [(c, truth == k) for k, c in enumerate(colours.COLOURS)]
    for name, mask in subsets:
        n = int(mask.sum())
        if n == 0:
            continue
        value = ind[mask].mean(axis=0)
        lo, hi = (
            statistics.bootstrap_interval(ind[mask], n_boot=n_boot, seed=rng, level=ci)
            if n_boot
            else (value * np.nan,) * 2
        )
        for j, method in enumerate(methods):
            rows.append(
                {
                    "method": method,
                    "colour": name,
                    "rate": value[j],
                    "ci_low": lo[j],
                    "ci_high": hi[j],
                    "n": n,
                }
            )
    return pd.DataFrame(rows)


def condition_table(trials: pd.DataFrame, methods: Sequence[str], by: str) -> pd.DataFrame:
    """Recognition rate of every method per value of a condition column (lighting, distance).

    Returns a wide DataFrame: one row per value of ``by``, one column per method, plus ``n``.
    """
    if by not in trials.columns:
        raise ValueError(f"by: no column {by!r} in trials (have {list(trials.columns)})")
    ind = pd.DataFrame(_indicators(trials, methods), columns=list(methods))
    ind[by] = trials[by].to_numpy()
    table = ind.groupby(by).mean()
    table["n"] = ind.groupby(by).size()
    return table.reset_index()


def paired_difference(
    trials: pd.DataFrame,
    better: str,
    baseline: str,
    *,
    n_boot: int = 2000,
    seed: int = 0,
    ci: float = 0.95,
) -> dict:
    """Rate(better) − rate(baseline) on the same trials, with a paired bootstrap interval.

    Returns
    -------
    dict
        ``value``, ``ci_low``, ``ci_high``, ``n``, ``better_rate``, ``baseline_rate``.
    """
    ind = _indicators(trials, [better, baseline])
    diff = ind[:, :1] - ind[:, 1:]
    rng = np.random.default_rng(seed)
    lo, hi = statistics.bootstrap_interval(diff, n_boot=n_boot, seed=rng, level=ci)
    return {
        "value": float(diff.mean()),
        "ci_low": float(lo[0]),
        "ci_high": float(hi[0]),
        "n": len(trials),
        "better_rate": float(ind[:, 0].mean()),
        "baseline_rate": float(ind[:, 1].mean()),
    }


def worked_example(
    y: dict[str, float],
    eps: float,
    reliability: dict[str, float],
    rules: Sequence[str] = ("dempster", "yager", "florea"),
) -> dict[str, pd.DataFrame]:
    """Every step of one fusion, as the thesis's Tables 3.1–3.5 (two cameras) and 3.6–3.10.

    Parameters
    ----------
    y : dict
        Camera → Sugeno output of that camera for the same ball.
    eps : float
        Threshold ε.
    reliability : dict
        Camera → reliability used for discounting.
    rules : sequence of str

    Returns
    -------
    dict of DataFrame
        ``"masses"`` (focal set × camera), ``"discounted"``, ``"combined"`` (focal set × rule,
        plus ``conflict`` of the discounted sources), ``"decisions"`` (per camera and per rule:
        BetP of every colour and the decision).
    """
    from nao_fusion.evaluation.tables import mass_table

    frame = masses.colour_frame()
    raw = {c: masses.from_fuzzy_output(v, eps, frame) for c, v in y.items()}
    disc = dict(
        zip(raw, belief.discount(list(raw.values()), [reliability[c] for c in raw]), strict=True)
    )
    fused = {}
    for rule in rules:
        fused[rule] = combine_sources(disc.values(), rule)
    decisions = []
    for name, m in [*raw.items(), *fused.items()]:
        betp = m.pignistic()
        choice = int(pignistic_decision(m))
        decisions.append(
            {
                "source": name,
                **dict(zip(colours.COLOURS, betp, strict=True)),
                "decision": colours.COLOURS[choice] if choice >= 0 else "none",
            }
        )
    return {
        "masses": mass_table(raw, digits=12).reset_index(),
        "discounted": mass_table(disc, digits=12).reset_index(),
        "combined": mass_table(fused, digits=12).reset_index(),
        "conflict": pd.DataFrame({"conflict": [float(belief.conflict(list(disc.values())))]}),
        "decisions": pd.DataFrame(decisions),
    }


# --------------------------------------------------------------------------------------------
# Chapter 2–3 reproduction helpers (camera sets side by side, conditions, ε trade-off, claims)
# --------------------------------------------------------------------------------------------


def set_label(cameras: Sequence[str]) -> str:
    """Name of a camera set in the tables: ``("nao", "ip")`` → ``"nao+ip"``."""
    return "+".join(cameras)


def compare_camera_sets(
    obs: pd.DataFrame,
    camera_sets: Sequence[Sequence[str]],
    space: str,
    eps: float,
    *,
    rules: Sequence[str] = ("dempster", "yager", "florea"),
    reliability: pd.Series | dict | None = None,
    split: str = "test",
) -> pd.DataFrame:
    """Decisions of several camera sets on the **same** trials, in one table.

    :func:`fuse` for each set; the columns of the single cameras are kept once
    (``"nao"``, ``"ip"`` …) and each fused decision is named ``"<set>/<rule>"``
    (e.g. ``"nao+ip/dempster"``), so that two sets can be compared trial by trial with
    :func:`paired_difference` (thesis §3.3.3, "On the Choice for the Number of Sources").

    Parameters
    ----------
    obs : DataFrame
        Observations with ``y_<space>``.
    camera_sets : sequence of sequence of str
        E.g. ``[("nao", "ip"), ("nao", "ip", "webcam")]``; the first camera of the first set
        is the reference camera of the condition columns (see :func:`fuse`).
    space, eps, rules, reliability, split
        As in :func:`fuse`; the same reliabilities are used for every set.

    Returns
    -------
    DataFrame
        One row per trial of ``split``: ``trial``, ``truth`` (colour index), the condition
        columns, one column per camera and one per (set, rule); ``conflict_<set>``.
    """
    sets = [list(s) for s in camera_sets]
    if not sets:
        raise ValueError("camera_sets: expected at least one camera set")
    if reliability is None:
        reliability = camera_reliability(obs, space, eps)
    out = None
    for cams in sets:
        trials = fuse(obs, cams, space, eps, rules=rules, reliability=reliability, split=split)
        label = set_label(cams)
        renamed = {r: f"{label}/{r}" for r in rules} | {"conflict": f"conflict_{label}"}
        trials = trials.rename(columns=renamed)
        if out is None:
            out = trials
            continue
        new = ["trial", *[c for c in cams if c not in out.columns], *renamed.values()]
        merged = out.merge(trials[new], on="trial", how="inner", validate="one_to_one")
        if len(merged) != len(out):
            raise ValueError(f"camera_sets: set {cams} does not cover the same trials as {sets[0]}")
        out = merged
    return out


def condition_accuracy(
    trials: pd.DataFrame,
    methods: Sequence[str],
    by: str,
    *,
    n_boot: int = 1000,
    seed: int = 0,
    ci: float = 0.95,
) -> pd.DataFrame:
    """Recognition rate of each method per value of a condition, with bootstrap CIs.

    The tidy, interval-carrying twin of :func:`condition_table` (which it agrees with on
    ``rate``): for each value of ``by`` (lighting, colour temperature, strength, distance)
    the overall row of :func:`accuracy_table` on that value's trials.

    Returns
    -------
    DataFrame (tidy)
        ``<by>``, ``method``, ``rate``, ``ci_low``, ``ci_high``, ``n``, sorted by ``by``.
    """
    if by not in trials.columns:
        raise ValueError(f"by: no column {by!r} in trials (have {list(trials.columns)})")
    parts = []
    for value, group in trials.groupby(by, sort=True):
        table = accuracy_table(group, methods, n_boot=n_boot, seed=seed, ci=ci)
        parts.append(table[table["colour"] == "all"].drop(columns="colour").assign(**{by: value}))
    out = pd.concat(parts, ignore_index=True)
    return out[[by, "method", "rate", "ci_low", "ci_high", "n"]]


def eps_tradeoff(
    obs: pd.DataFrame,
    space: str,
    camera: str,
    eps_low: float,
    eps_high: float,
    *,
    metrics: Sequence[str] = ("coverage", "gross", "reliable", "error"),
    split: str = "test",
    n_boot: int = 2000,
    seed: int = 0,
    ci: float = 0.95,
) -> pd.DataFrame:
    """How the rates of one camera move from ``eps_low`` to ``eps_high`` on the same trials.

    Thesis §2.5.1: ε trades certainty for reliability (thesis_facts.md §2.7); the values of
    ε tested are not available. Each trial is scored at both thresholds
    (:func:`nao_fusion.core.threshold.outcomes`) and the change ``rate(eps_high) − rate(eps_low)``
    gets a paired percentile bootstrap interval over trials.

    Returns
    -------
    DataFrame
        One row per metric: ``metric``, ``eps_low``, ``eps_high``, ``rate_low``,
        ``rate_high``, ``change``, ``ci_low``, ``ci_high``, ``n``.
    """
    ycol = f"y_{_check_space(space)}"
    _check_observations(obs, ycol)
    if not eps_low < eps_high:
        raise ValueError(
            f"eps_low, eps_high: expected eps_low < eps_high, got {eps_low}, {eps_high}"
        )
    bad = [m for m in metrics if m not in threshold.METRICS or m == "selective_risk"]
    if bad:
        allowed = [m for m in threshold.METRICS if m != "selective_risk"]
        raise ValueError(f"metrics: expected per-trial rates among {allowed}, got {bad}")
    sub = obs[(obs["split"] == _check_split(split)) & (obs["camera"] == camera)]
    if sub.empty:
        raise ValueError(f"camera: no {split!r} rows for camera {camera!r}")
    y, truth = sub[ycol].to_numpy(), sub["truth"].to_numpy()
    low = threshold.outcomes(y, truth, eps_low)[list(metrics)].to_numpy()
    high = threshold.outcomes(y, truth, eps_high)[list(metrics)].to_numpy()
    diff = high - low
    lo, hi = statistics.bootstrap_interval(diff, n_boot=n_boot, seed=seed, level=ci)
    return pd.DataFrame(
        {
            "metric": list(metrics),
            "eps_low": float(eps_low),
            "eps_high": float(eps_high),
            "rate_low": low.mean(axis=0),
            "rate_high": high.mean(axis=0),
            "change": diff.mean(axis=0),
            "ci_low": lo,
            "ci_high": hi,
            "n": len(sub),
        }
    )


def decoy_camera(
    obs: pd.DataFrame, source: str, name: str = "decoy", *, seed: int = 0
) -> pd.DataFrame:
    """Add a camera that sees *another* ball: ``source``'s colours shuffled across trials.

    A control for §3.3.3 ("does each extra source help?"): a source whose colour
    distribution is realistic (it is a real camera's) but carries no information about the
    ball in front of it. Shuffling is within each split, seeded. Not a camera of the thesis.

    Returns
    -------
    DataFrame
        ``obs`` with the decoy's rows appended (same trials, camera ``name``).
    """
    _check_observations(obs)
    if source not in set(obs["camera"]):
        raise ValueError(
            f"source: camera {source!r} not in obs (have {sorted(set(obs['camera']))})"
        )
    if name in set(obs["camera"]):
        raise ValueError(f"name: camera {name!r} already in obs")
    rng = np.random.default_rng(seed)
    rows = obs[obs["camera"] == source].copy()
    colour_cols = [*SPACE_COLUMNS["hsv"], *SPACE_COLUMNS["lab"]]
    colour_cols += [c for c in rows.columns if c.startswith("y_")]
    for split in SPLITS:
        idx = np.flatnonzero((rows["split"] == split).to_numpy())
        perm = rng.permutation(idx)
        rows.iloc[idx, [rows.columns.get_loc(c) for c in colour_cols]] = rows.iloc[
            perm, [rows.columns.get_loc(c) for c in colour_cols]
        ].to_numpy()
    rows["camera"] = name
    return pd.concat([obs, rows], ignore_index=True)


#: Thesis claims of chapters 2–3 tested by :func:`claims_chapter2_3` (thesis_facts.md §2.7,
#: §3.8): id stem → (claim, thesis source).
CLAIMS_CH2_3 = {
    "single_unreliable": (
        "With a single camera the robot sometimes names a wrong colour or hesitates",
        "§1.3, §2.5-2.6 (Tables 2.5-2.6)",
    ),
    "eps_certainty": (
        "A larger threshold eps makes the decisions more certain",
        "§2.5.1 (Figs 2.16-2.19, Table 2.4)",
    ),
    "eps_reliability": (
        "... and more certain decisions are less reliable",
        "§2.5.1 (Figs 2.16-2.19, Table 2.4)",
    ),
    "two_beat_single": (
        "Fusing two cameras beats each single camera on average",
        "§1.3, §3.4.2 (Tables 3.11-3.12)",
    ),
    "three_beat_single": (
        "Fusing three cameras beats each single camera on average",
        "§1.3, §3.4.2 (Tables 3.13-3.14)",
    ),
    "three_beat_two": (
        "Three cameras do better than two",
        "§3.3.3, §3.4.2 (Tables 3.11-3.14)",
    ),
}


def _claim_row(
    rows,
    space,
    cond,
    key,
    metric,
    value,
    lo,
    hi,
    n,
    measured,
    *,
    condition=None,
    holds=None,
    suffix="",
):
    """Append one :func:`nao_fusion.evaluation.claims.claim` row of :data:`CLAIMS_CH2_3` to ``rows``."""
    from nao_fusion.evaluation import claims as reporting

    text, source = CLAIMS_CH2_3[key]
    chapter = 2 if key.startswith(("single", "eps")) else 3
    rows.append(
        reporting.claim(
            f"ch{chapter}_{key}{suffix}_{space}",
            chapter,
            text,
            source,
            metric,
            value,
            lo,
            hi,
            n,
            condition=cond if condition is None else condition,
            measured=measured,
            holds=holds,
        )
    )


def claims_chapter2_3(
    obs: pd.DataFrame,
    eps: float = 0.25,
    *,
    eps_range: tuple[float, float] = (0.1, 0.4),
    two: Sequence[str] = ("nao", "ip"),
    three: Sequence[str] = ("nao", "ip", "webcam"),
    rule: str = "dempster",
    spaces: Sequence[str] = ("hsv", "lab"),
    unreliable_above: float = 0.1,
    n_boot: int = 2000,
    seed: int = 0,
    variant: str = "",
    variant_note: str = "",
) -> list[dict]:
    """The claims of chapters 2–3 put to the test on the test split (rows of ``claims.csv``).

    ``variant`` (e.g. ``"balls_rulebase"``) is appended to every claim id and
    ``variant_note`` to every condition, to test the same claims under another set-up
    (such as :func:`calibrate_rule_base`) in the same ``claims.csv``.

    Per colour space:

    * ``single_unreliable``: 1 − reliable detection rate of the reference camera
      (``two[0]``, the NAO camera) at ``eps``; holds if the lower bound of its bootstrap
      interval exceeds ``unreliable_above``. Thesis: no number; our choice of 0.1 ("more
      than one trial in ten is not a certain, correct colour"), because "sometimes wrong or
      hesitating" needs a stated floor to be testable.
    * ``eps_certainty`` / ``eps_reliability``: from ``eps_range[0]`` to ``eps_range[1]``
      coverage (certain decisions) must rise and gross detection (true colour inside the
      decision) must fall, paired over trials (:func:`eps_tradeoff`). Thesis: ε values not
      available; our choice 0.1 → 0.4, well inside [0, 0.5].
    * ``two_beat_single``: ``rule`` on ``two`` minus each of its cameras alone (one row per
      camera); ``three_beat_single`` the same for ``three``; ``three_beat_two``: ``three``
      minus ``two``. Recognition rate = max-pignistic decision equals the truth
      (DESIGN.md §4.7), paired bootstrap (:func:`paired_difference`).

    A difference claim holds when its whole interval lies above 0 (:func:`reporting.claim`).

    Returns
    -------
    list of dict
        Rows of :func:`nao_fusion.evaluation.claims.claim`.
    """
    from functools import partial

    rows: list[dict] = []
    ref = two[0]
    for space in spaces:
        cond = f"{space.upper()}, eps={eps:g}, test split"

        row = partial(_claim_row, rows, space, cond)

        one = single_camera_rates(obs, space, eps, n_boot=n_boot, seed=seed)
        r = one[(one["camera"] == ref) & (one["colour"] == "all") & (one["metric"] == "reliable")]
        r = r.iloc[0]
        row(
            "single_unreliable",
            f"1 - reliable detection rate ({ref} camera)",
            1 - r["value"],
            1 - r["ci_high"],
            1 - r["ci_low"],
            r["n"],
            f"reliable={r['value']:.3f}; holds if CI low > {unreliable_above:g}",
            condition=f"{cond}, {ref} camera",
            holds=bool(1 - r["ci_high"] > unreliable_above),
        )

        lo_eps, hi_eps = eps_range
        trade = eps_tradeoff(obs, space, ref, lo_eps, hi_eps, n_boot=n_boot, seed=seed)
        trade = trade.set_index("metric")
        tcond = f"{space.upper()}, {ref} camera, eps {lo_eps:g} -> {hi_eps:g}, test split"
        c = trade.loc["coverage"]
        row(
            "eps_certainty",
            f"coverage(eps={hi_eps:g}) - coverage(eps={lo_eps:g})",
            c["change"],
            c["ci_low"],
            c["ci_high"],
            c["n"],
            f"coverage {c['rate_low']:.3f} -> {c['rate_high']:.3f}",
            condition=tcond,
        )
        g = trade.loc["gross"]
        row(
            "eps_reliability",
            f"gross(eps={lo_eps:g}) - gross(eps={hi_eps:g})",
            0.0 - g["change"],  # 0.0 - x: no "-0" in the CSV
            0.0 - g["ci_high"],
            0.0 - g["ci_low"],
            g["n"],
            f"gross detection {g['rate_low']:.3f} -> {g['rate_high']:.3f}",
            condition=tcond,
        )

        trials = compare_camera_sets(obs, [list(two), list(three)], space, eps, rules=[rule])
        fused2, fused3 = f"{set_label(two)}/{rule}", f"{set_label(three)}/{rule}"
        for key, fused, cams in (
            ("two_beat_single", fused2, two),
            ("three_beat_single", fused3, three),
        ):
            for cam in cams:
                d = paired_difference(trials, fused, cam, n_boot=n_boot, seed=seed)
                row(
                    key,
                    f"rate({fused}) - rate({cam})",
                    d["value"],
                    d["ci_low"],
                    d["ci_high"],
                    d["n"],
                    f"{fused}={d['better_rate']:.3f}, {cam}={d['baseline_rate']:.3f}",
                    suffix=f"_{cam}",
                )
        d = paired_difference(trials, fused3, fused2, n_boot=n_boot, seed=seed)
        row(
            "three_beat_two",
            f"rate({fused3}) - rate({fused2})",
            d["value"],
            d["ci_low"],
            d["ci_high"],
            d["n"],
            f"{fused3}={d['better_rate']:.3f}, {fused2}={d['baseline_rate']:.3f}",
        )
    for r in rows:
        if variant:
            r["claim_id"] = f"{r['claim_id']}_{variant}"
        if variant_note:
            r["condition"] = f"{r['condition']}; {variant_note}"
    return rows


def calibrate_rule_base(
    obs: pd.DataFrame,
    space: str,
    *,
    base=None,
    min_support: float = 1.0,
):
    """A rule base whose consequents are re-fitted on the balls' **calibration** split.

    Thesis §2.4.1: the Lab membership functions "were chosen after experiments with the
    coloured balls" — the thesis tuned its detector on its own camera images. The shipped
    rule bases are tuned on human colour naming (xkcd), where a dimly lit cyan or yellow
    ball, seen as dark cyan or olive, is named blue or brown. Our extension: keep the
    shipped membership functions, re-choose each cell's colour by the class-balanced
    Wang–Mendel vote of :func:`nao_fusion.core.rulebases.fit_consequents` on the calibration
    observations of every camera (never the test split), and keep the shipped rule of each
    cell the calibration data do not reach (vote below ``min_support``).

    Parameters
    ----------
    obs : DataFrame
        Observations table (module docstring).
    space : {"hsv", "lab"}
    base : SugenoSystem, optional
        Rule base to start from (default the shipped one).
    min_support : float
        Minimum calibration vote for a cell to be re-fitted.

    Returns
    -------
    SugenoSystem
        Named ``"<space>-balls"``.
    """
    from nao_fusion.core.fuzzy import parse_rule

    _check_observations(obs)
    base = base or rulebases.load(_check_space(space))
    calib = obs[obs["split"] == "calibration"]
    x = calib[list(SPACE_COLUMNS[space])].to_numpy(dtype=float)
    seen = np.isfinite(x).all(axis=1)
    if not seen.any():
        raise ValueError("obs: no detected ball in the calibration split")
    truth = np.array([colours.colour_index(t) for t in calib["truth"].to_numpy()[seen]])
    fitted = rulebases.fit_consequents(
        base.variables, x[seen], truth, min_support=min_support, weights="purity"
    )
    rules = {frozenset(r.premise): r for r in base.rules}
    for line in fitted:
        rule = parse_rule(line)
        rules[frozenset(rule.premise)] = rule
    system = base.with_rules(list(rules.values()))
    system.name = f"{space}-balls"
    return system


def recognise_frame(
    images: dict,
    space: str,
    eps: float,
    reliability: dict,
    *,
    rule: str = "dempster",
    system=None,
    near: dict | None = None,
) -> dict:
    """The whole chapter-3 chain on one frame of every camera: images → one fused colour.

    Per camera: :func:`nao_fusion.vision.balls.find_balls` → the ball → mean colour
    (:func:`~nao_fusion.vision.balls.mean_colour`) → Sugeno y → mass
    (:func:`nao_fusion.core.masses.from_fuzzy_output`); then Shafer discounting by
    ``reliability``, combination by ``rule`` and the max-pignistic decision.

    Which detection is "the ball": the one nearest to ``near[camera]`` (a pixel position,
    e.g. where the robot is looking), else the largest circle. Thesis: the scenes of chapter 3
    hold the ball the robot was asked for; how detections are associated across cameras is
    not available; our choice for a single frame: one ball per camera, chosen as above. A
    camera that finds no ball contributes the vacuous mass.

    Parameters
    ----------
    images : dict
        Camera → RGB uint8 image (H, W, 3).
    space : {"hsv", "lab"}
    eps : float
    reliability : dict
        Camera → reliability in [0, 1].
    rule : str
        Combination rule of :func:`nao_fusion.core.belief.combine`.
    system : SugenoSystem, optional
        Default the shipped rule base of ``space``.
    near : dict, optional
        Camera → (x, y) pixel hint.

    Returns
    -------
    dict
        ``y`` (camera → Sugeno output, NaN if no ball), ``decision`` (colour term or
        ``None``), ``betp`` (ndarray (9,)), ``conflict``.
    """
    from nao_fusion.vision import balls as vision_balls

    system = system or rulebases.load(_check_space(space))
    frame = masses.colour_frame()
    y, per_camera = {}, []
    for cam, image in images.items():
        found = vision_balls.find_balls(image)
        yc = np.nan
        if len(found):
            centres, radii = found.centres, found.radii
            if near is not None and cam in near:
                k = int(np.argmin(np.sum((centres - np.asarray(near[cam])) ** 2, axis=1)))
            else:
                k = int(np.argmax(radii))
            colour = vision_balls.mean_colour(image, found[k], space)
            if np.all(np.isfinite(colour)):
                yc = float(system.evaluate(colour))
        y[cam] = yc
        per_camera.append(masses.from_fuzzy_output(yc, eps, frame))
    discounted = belief.discount(per_camera, [float(reliability[c]) for c in images])
    fused = combine_sources(discounted, rule)
    choice = int(pignistic_decision(fused))
    return {
        "y": y,
        "decision": colours.COLOURS[choice] if choice >= 0 else None,
        "betp": fused.pignistic(),
        "conflict": float(belief.conflict(discounted)),
    }


def calibration_held_out(
    obs: pd.DataFrame,
    space: str,
    eps: float,
    *,
    by: str = "lighting",
    two: Sequence[str] = ("nao", "ip"),
    three: Sequence[str] = ("nao", "ip", "webcam"),
    rule: str = "dempster",
) -> pd.DataFrame:
    """:func:`calibrate_rule_base` tested on a condition its calibration never saw.

    For each value of ``by`` (e.g. each lighting): re-fit the rule base and the camera
    reliabilities on the calibration balls of the *other* values only, then measure every
    single camera and the two- and three-camera fusions on the test balls of the held-out
    value. This answers whether a rule base calibrated on camera images generalises to a
    light (or distance) it was not calibrated under, which pooled calibration cannot show.

    Returns
    -------
    DataFrame
        One row per held-out value: ``space``, ``held_out`` (the value), ``n`` (test balls),
        and the overall recognition rate of each camera and of ``<set>/<rule>``.
    """
    _check_observations(obs)
    if by not in obs.columns:
        raise ValueError(f"by: no column {by!r} in obs")
    methods = [
        *dict.fromkeys([*two, *three]),
        f"{set_label(two)}/{rule}",
        f"{set_label(three)}/{rule}",
    ]
    rows = []
    for value in sorted(obs[by].unique()):
        seen = obs[obs[by] != value]
        system = calibrate_rule_base(seen, space)
        scored = add_fuzzy_outputs(obs, [space], systems={space: system})
        reliability = camera_reliability(scored[scored[by] != value], space, eps)
        trials = compare_camera_sets(
            scored[scored[by] == value],
            [two, three],
            space,
            eps,
            rules=[rule],
            reliability=reliability,
        )
        acc = accuracy_table(trials, methods, n_boot=0)
        rates = acc[acc["colour"] == "all"].set_index("method")["rate"]
        rows.append({"space": space, "held_out": value, "n": len(trials), **rates.to_dict()})
    return pd.DataFrame(rows)
