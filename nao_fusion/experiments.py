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

from nao_fusion import belief, colours, masses, rulebases, threshold

__all__ = [
    "OBSERVATION_COLUMNS",
    "SPACE_COLUMNS",
    "accuracy_table",
    "add_fuzzy_outputs",
    "camera_reliability",
    "condition_table",
    "fuse",
    "load_observations",
    "observations_from_balls",
    "paired_difference",
    "pignistic_decision",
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


#: Columns of a ``balls`` dataset table (``nao_fusion.datasets``) → observation columns.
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
    from nao_fusion import datasets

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

    Returns :func:`nao_fusion.threshold.detection_rates` with ``group`` renamed ``camera``
    and a ``space`` column.
    """
    ycol = f"y_{_check_space(space)}"
    _check_observations(obs, ycol)
    sub = obs[obs["split"] == _check_split(split)]
    rates = threshold.detection_rates(
        sub[ycol].to_numpy(),
        sub["truth"].to_numpy(),
        eps,
        by=sub["camera"].to_numpy(),
        n_boot=n_boot,
        seed=seed,
    )
    return rates.rename(columns={"group": "camera"}).assign(space=space)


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
    betp = m.pignistic()
    order = np.sort(betp, axis=-1)
    choice = np.argmax(betp, axis=-1)
    tied = order[..., -1] - order[..., -2] <= 1e-12
    return np.where(tied, -1, choice)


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
        Threshold ε of the mass construction (:func:`nao_fusion.masses.from_fuzzy_output`).
    rules : sequence of str
        Combination rules of :func:`nao_fusion.belief.combine`. Dempster on total conflict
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
        options = {"on_total_conflict": "vacuous"} if rule == "dempster" else {}
        fused = belief.combine(discounted, rule=rule, **options)
        out[rule] = pignistic_decision(fused)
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
            threshold._boot(ind[mask], n_boot, rng, 1 - ci) if n_boot else (value * np.nan,) * 2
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
    lo, hi = threshold._boot(diff, n_boot, rng, 1 - ci)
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
    from nao_fusion.plotting_belief import mass_table

    frame = masses.colour_frame()
    raw = {c: masses.from_fuzzy_output(v, eps, frame) for c, v in y.items()}
    disc = dict(
        zip(raw, belief.discount(list(raw.values()), [reliability[c] for c in raw]), strict=True)
    )
    fused = {}
    for rule in rules:
        options = {"on_total_conflict": "vacuous"} if rule == "dempster" else {}
        fused[rule] = belief.combine(list(disc.values()), rule=rule, **options)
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
