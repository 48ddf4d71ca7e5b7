"""One chapter-3 fusion setting, end to end and fast: the engine of the explorer and the sweep.

A **setting** (:class:`Setting`) is every choice a reader of chapter 3 can make: the camera set,
the colour space, the combination rule, ε for all cameras or one per camera, Shafer
discounting on or off, the rule base (the shipped one, fitted on human colour naming, or the
one calibrated on the balls, docs/design.md §4.14) and the decision (maximum BetP, thesis
§3.3.1, or maximum BetP with a rejection threshold τ on the decided colour's BetP, §4.20).

What does not depend on the setting is computed once (:func:`prepare`, a
:class:`SettingData`): the Sugeno output of every camera for every trial, per colour space and
rule base, on both splits, and the calibration outputs the discount reliabilities r are read
from. A setting then costs only the vectorised masses → discounting → combination → decision
of :func:`fused_decision` (a few milliseconds on the full balls set), and every view of the
explorer is a function of its result:

* :func:`setting_rates` — recognition, coverage, error, selective risk and no-decision rates
  with bootstrap intervals;
* :func:`colour_rates` — the same per true colour;
* :func:`setting_confusion` — the confusion matrix of the decision;
* :func:`risk_coverage_point` — the risk–coverage curve over τ and where the setting sits on it;
* :func:`example_masses` — a few balls with each camera's mass, the fused mass and the decision;
* :func:`explore` — all of them at once (:class:`ExplorerView`), what the explorer widget
  (:mod:`nao_fusion.plotting.explorer`) draws after every change.

The protocol is the chapter-3 one (:mod:`nao_fusion.studies.colour_fusion`): the masses of
docs/design.md §4.6, each camera discounted by its reliable detection rate on the
**calibration** split at its own ε (cross-fitted for the balls-calibrated rule base, §4.14),
ties and total conflict are no decision (§4.13, §4.9), and every rate is on the split asked
(the test split by default). A setting of one camera is that camera alone: its own mass,
discounted, decided by maximum BetP (the rule is not used).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from nao_fusion.core import belief, colours, masses, rulebases, threshold
from nao_fusion.core.scalars import is_real_number, is_whole_number
from nao_fusion.evaluation import calibration, statistics, tables
from nao_fusion.studies._names import checked_names
from nao_fusion.studies.colour_fusion import combine_sources, set_label
from nao_fusion.studies.colour_observations import (
    SPLITS,
    add_fuzzy_outputs,
    check_observations,
    check_space,
    check_split,
)
from nao_fusion.studies.rule_base_calibration import calibrate_rule_base, cross_fitted_outputs

__all__ = [
    "METRICS",
    "RULES",
    "RULE_BASES",
    "ExplorerView",
    "FusedDecision",
    "Setting",
    "SettingData",
    "colour_rates",
    "default_examples",
    "example_masses",
    "explore",
    "fused_decision",
    "prepare",
    "risk_coverage_point",
    "setting_confusion",
    "setting_indicators",
    "setting_rates",
]

#: The rule bases a setting can use: the shipped one (fitted on human colour naming) or the
#: one re-fitted on the balls' calibration split (docs/design.md §4.14).
RULE_BASES: tuple[str, ...] = ("shipped", "balls")

#: The combination rules offered (:func:`nao_fusion.core.belief.combine`).
RULES: tuple[str, ...] = ("dempster", "yager", "florea", "dubois_prade", "pcr6", "mean")

#: Rates of :func:`setting_rates`, in table order: recognition = P(decision = truth);
#: coverage = P(a colour is decided); error = P(decided and wrong); selective_risk =
#: P(wrong | decided); no_decision = 1 − coverage.
METRICS: tuple[str, ...] = ("recognition", "coverage", "error", "selective_risk", "no_decision")


def _check_eps_value(value, what: str) -> float:
    if not is_real_number(value):
        raise TypeError(f"{what}: expected a number in [0, 0.5], got {value!r}")
    return threshold.check_eps(float(value))


@dataclass(frozen=True)
class Setting:
    """Every choice of one chapter-3 fusion (module docstring).

    Parameters
    ----------
    cameras : tuple of str
        The camera set, e.g. ``("nao", "ip")``; one camera is that camera alone.
    space : {"hsv", "lab"}
    rule : str
        Combination rule (:data:`RULES`); unused for one camera.
    eps : float or tuple of float
        ε of every camera, or one ε per camera of ``cameras``, in its order (each in [0, 0.5]).
    discount : bool
        Shafer-discount each camera by its reliability r before combining (False: r = 1).
    rule_base : {"shipped", "balls"}
        :data:`RULE_BASES`.
    tau : float or None
        None: the maximum-BetP decision; a number in [0, 1]: decide only where the decided
        colour's BetP is at least τ (otherwise no decision).
    """

    cameras: tuple[str, ...] = ("nao", "ip")
    space: str = "hsv"
    rule: str = "dempster"
    eps: float | tuple[float, ...] = 0.25
    discount: bool = True
    rule_base: str = "shipped"
    tau: float | None = None

    def __post_init__(self):
        cams = self.cameras
        if isinstance(cams, str) or not isinstance(cams, Sequence) or not cams:
            raise TypeError(f"cameras: expected a non-empty tuple of camera names, got {cams!r}")
        object.__setattr__(self, "cameras", checked_names(cams, "cameras", distinct=True))
        check_space(self.space)
        if self.rule not in RULES:
            raise ValueError(f"rule: expected one of {RULES}, got {self.rule!r}")
        if isinstance(self.eps, Sequence) and not isinstance(self.eps, str):
            if len(self.eps) != len(self.cameras):
                raise ValueError(
                    f"eps: expected one ε per camera of {self.cameras}, got {tuple(self.eps)}"
                )
            eps = tuple(_check_eps_value(e, "eps") for e in self.eps)
            object.__setattr__(self, "eps", eps[0] if len(set(eps)) == 1 else eps)
        else:
            object.__setattr__(self, "eps", _check_eps_value(self.eps, "eps"))
        if not isinstance(self.discount, bool | np.bool_):
            raise TypeError(f"discount: expected True or False, got {self.discount!r}")
        if self.rule_base not in RULE_BASES:
            raise ValueError(f"rule_base: expected one of {RULE_BASES}, got {self.rule_base!r}")
        if self.tau is not None:
            if not is_real_number(self.tau):
                raise TypeError(f"tau: expected a number in [0, 1] or None, got {self.tau!r}")
            if not 0.0 <= float(self.tau) <= 1.0:
                raise ValueError(f"tau: expected a threshold in [0, 1], got {self.tau!r}")
            object.__setattr__(self, "tau", float(self.tau))

    def camera_eps(self) -> dict[str, float]:
        """Camera → its ε."""
        if isinstance(self.eps, tuple):
            return dict(zip(self.cameras, self.eps, strict=True))
        return dict.fromkeys(self.cameras, self.eps)

    def label(self) -> str:
        """A one-line description, e.g. ``"nao+ip · HSV · dempster · ε 0.25 · discounted"``."""
        eps = (
            f"ε {self.eps:g}"
            if not isinstance(self.eps, tuple)
            else "ε " + "/".join(f"{c} {e:g}" for c, e in self.camera_eps().items())
        )
        parts = [set_label(self.cameras), self.space.upper()]
        if len(self.cameras) > 1:
            parts.append(self.rule)
        parts += [
            eps,
            "discounted" if self.discount else "not discounted",
            f"{self.rule_base} rule base",
            "max BetP" if self.tau is None else f"max BetP, reject below τ {self.tau:g}",
        ]
        return " · ".join(parts)


@dataclass(frozen=True)
class _Outputs:
    """One (space, rule base): trials and y per camera of each split; the calibration y."""

    trials: dict[str, pd.DataFrame]  # split → one row per trial (truth as an index)
    y: dict[str, dict[str, np.ndarray]]  # split → camera → y (T,)
    reliability_y: dict[str, np.ndarray]  # camera → y of its calibration rows
    reliability_truth: dict[str, np.ndarray]  # camera → truth indices of those rows


@dataclass
class SettingData:
    """What no setting changes, computed once by :func:`prepare`.

    Attributes
    ----------
    cameras : tuple of str
        The cameras of the observations.
    spaces, rule_bases : tuple of str
        What was prepared.
    outputs : dict
        ``(space, rule_base)`` → the precomputed outputs (internal).
    """

    cameras: tuple[str, ...]
    spaces: tuple[str, ...]
    rule_bases: tuple[str, ...]
    outputs: dict[tuple[str, str], _Outputs]
    _reliability: dict = field(default_factory=dict, repr=False)

    def _outputs(self, setting: Setting) -> _Outputs:
        key = (setting.space, setting.rule_base)
        if key not in self.outputs:
            raise ValueError(
                f"setting: space {setting.space!r} with the {setting.rule_base!r} rule base was "
                f"not prepared (prepared: spaces {self.spaces}, rule bases {self.rule_bases})"
            )
        missing = [c for c in setting.cameras if c not in self.cameras]
        if missing:
            raise ValueError(f"cameras: {missing} not in the data (have {self.cameras})")
        return self.outputs[key]

    def reliability(self, space: str, rule_base: str, camera: str, eps: float) -> float:
        """Camera's discount reliability r at ε: its reliable detection rate on the calibration
        split (cross-fitted outputs for the balls-calibrated rule base, docs/design.md §4.14)."""
        key = (space, rule_base, camera, float(eps))
        if key not in self._reliability:
            out = self.outputs[(space, rule_base)]
            o = threshold.outcomes(out.reliability_y[camera], out.reliability_truth[camera], eps)
            self._reliability[key] = float(np.mean(o["reliable"]))
        return self._reliability[key]

    def n_trials(self, split: str = "test") -> int:
        """Number of trials of a split."""
        return len(next(iter(self.outputs.values())).trials[check_split(split)])


def _trials_and_y(obs: pd.DataFrame, ycol: str, cameras: Sequence[str]):
    y = obs.pivot(index="trial", columns="camera", values=ycol).reindex(columns=list(cameras))
    ref = obs[obs["camera"] == cameras[0]].set_index("trial").reindex(y.index)
    keep = [
        c
        for c in ("lighting", "temperature_k", "strength", "distance_m")
        if c in ref.columns and ref[c].notna().all()
    ]
    trials = ref[["truth", *keep]].reset_index()
    trials["truth"] = [colours.colour_index(t) for t in trials["truth"]]
    return trials, {c: y[c].to_numpy(dtype=float) for c in cameras}


def prepare(
    obs: pd.DataFrame,
    *,
    spaces: Sequence[str] = ("hsv", "lab"),
    rule_bases: Sequence[str] = RULE_BASES,
) -> SettingData:
    """Precompute everything a :class:`Setting` does not change (module docstring).

    Parameters
    ----------
    obs : DataFrame
        Observations (:func:`nao_fusion.studies.colour_observations.load_observations`); the
        shipped rule base's ``y_<space>`` columns are recomputed, the balls-calibrated one is
        fitted on the calibration split (:func:`calibrate_rule_base`).
    spaces : sequence of {"hsv", "lab"}
    rule_bases : sequence of {"shipped", "balls"}

    Returns
    -------
    SettingData
    """
    check_observations(obs)
    spaces = tuple(check_space(s) for s in spaces)
    bad = [r for r in rule_bases if r not in RULE_BASES]
    if bad or not rule_bases:
        raise ValueError(f"rule_bases: expected a non-empty subset of {RULE_BASES}, got {bad}")
    if not spaces:
        raise ValueError("spaces: expected at least one colour space")
    cameras = tuple(sorted(obs["camera"].unique(), key=lambda c: (c != "nao", c)))
    outputs = {}
    for space in spaces:
        ycol = f"y_{space}"
        for rule_base in rule_bases:
            if rule_base == "shipped":
                scored = add_fuzzy_outputs(obs, [space], systems={space: rulebases.load(space)})
                calib = scored[scored["split"] == "calibration"]
            else:
                system = calibrate_rule_base(obs, space)
                scored = add_fuzzy_outputs(obs, [space], systems={space: system})
                calib = cross_fitted_outputs(obs, space)
            trials, y = {}, {}
            for split in SPLITS:
                part = scored[scored["split"] == split]
                if part.empty:
                    raise ValueError(f"obs: no rows in the {split!r} split")
                trials[split], y[split] = _trials_and_y(part, ycol, cameras)
            rel_y, rel_truth = {}, {}
            for cam in cameras:
                rows = calib[calib["camera"] == cam]
                rel_y[cam] = rows[ycol].to_numpy(dtype=float)
                rel_truth[cam] = np.array([colours.colour_index(t) for t in rows["truth"]])
            outputs[(space, rule_base)] = _Outputs(trials, y, rel_y, rel_truth)
    return SettingData(cameras, spaces, tuple(rule_bases), outputs)


@dataclass(frozen=True)
class FusedDecision:
    """The result of one setting on one split, trial by trial.

    Attributes
    ----------
    setting : Setting
    split : str
    trials : DataFrame
        ``trial``, ``truth`` (colour index) and the condition columns.
    y : dict
        Camera → its Sugeno outputs, shape (T,) (NaN: not seen or no rule fired).
    reliability : dict
        Camera → the r used (1 when not discounting).
    per_camera : dict
        Camera → its mass from y and its ε, batch shape (T,), before discounting.
    fused : MassFunction
        The combined discounted masses (one camera: its discounted mass), batch shape (T,).
    point : ndarray of int, shape (T,)
        The maximum-BetP decision (−1: tie or nothing, docs/design.md §4.13).
    confidence : ndarray, shape (T,)
        BetP of that decision (−1 where there is none).
    decision : ndarray of int, shape (T,)
        The setting's decision: ``point``, with −1 where BetP < τ.
    conflict : ndarray, shape (T,)
        Conjunctive mass on ∅ of the discounted masses (0 for one camera).
    """

    setting: Setting
    split: str
    trials: pd.DataFrame
    y: dict[str, np.ndarray]
    reliability: dict[str, float]
    per_camera: dict[str, belief.MassFunction]
    fused: belief.MassFunction
    point: np.ndarray
    confidence: np.ndarray
    decision: np.ndarray
    conflict: np.ndarray

    @property
    def truth(self) -> np.ndarray:
        """True colour indices, shape (T,)."""
        return self.trials["truth"].to_numpy()


def fused_decision(data: SettingData, setting: Setting, *, split: str = "test") -> FusedDecision:
    """Masses → discounting → combination → decision for every trial of a split.

    Parameters
    ----------
    data : SettingData
        From :func:`prepare`.
    setting : Setting
    split : {"test", "calibration"}

    Returns
    -------
    FusedDecision
    """
    if not isinstance(setting, Setting):
        raise TypeError(f"setting: expected a Setting, got {type(setting).__name__}")
    out = data._outputs(setting)
    split = check_split(split)
    frame = masses.colour_frame()
    eps = setting.camera_eps()
    per_camera = {c: masses.from_fuzzy_output(out.y[split][c], eps[c], frame) for c in eps}
    reliability = {
        c: data.reliability(setting.space, setting.rule_base, c, e) if setting.discount else 1.0
        for c, e in eps.items()
    }
    discounted = [belief.discount(per_camera[c], reliability[c]) for c in setting.cameras]
    if len(discounted) == 1:
        fused = discounted[0]
        conflict = np.zeros(fused.batch_shape)
    else:
        fused = combine_sources(discounted, setting.rule)
        conflict = np.asarray(belief.conflict(discounted), dtype=float)
    point = np.asarray(belief.decide(fused, "pignistic", ties="reject"))
    betp = fused.pignistic(if_empty="uniform")
    top = np.take_along_axis(betp, np.maximum(point, 0)[..., None], axis=-1)[..., 0]
    confidence = np.where(point >= 0, top, -1.0)
    decision = point if setting.tau is None else np.where(confidence >= setting.tau, point, -1)
    return FusedDecision(
        setting=setting,
        split=split,
        trials=out.trials[split],
        y={c: out.y[split][c] for c in setting.cameras},
        reliability=reliability,
        per_camera=per_camera,
        fused=fused,
        point=point,
        confidence=confidence,
        decision=decision,
        conflict=conflict,
    )


def setting_indicators(decision, truth) -> np.ndarray:
    """Per-trial 0/1 indicators of :data:`METRICS` (NaN: selective risk of an undecided trial).

    Parameters
    ----------
    decision, truth : array_like of int, shape (T,)
        Decided colour index (−1: none) and true colour index.

    Returns
    -------
    ndarray, shape (T, len(METRICS))
    """
    d = np.asarray(decision)
    t = np.asarray(truth)
    if d.shape != t.shape or d.ndim != 1:
        raise ValueError(f"decision, truth: expected equal 1-D shapes, got {d.shape}, {t.shape}")
    decided = d >= 0
    right = decided & (d == t)
    wrong = decided & (d != t)
    return np.column_stack(
        [right, decided, wrong, np.where(decided, wrong, np.nan), ~decided]
    ).astype(float)


def _rate_rows(ind: np.ndarray, n_boot: int, seed, level: float, key: dict) -> list[dict]:
    value = statistics.nanmean_columns(ind)
    low, high = statistics.bootstrap_interval(ind, n_boot=n_boot, seed=seed, level=level)
    counted = (~np.isnan(ind)).sum(axis=0)
    return [
        {
            **key,
            "metric": m,
            "value": float(value[j]),
            "ci_low": float(low[j]),
            "ci_high": float(high[j]),
            "n": int(counted[j]),
        }
        for j, m in enumerate(METRICS)
    ]


def setting_rates(
    result: FusedDecision, *, n_boot: int = 1000, seed: int = 0, level: float = 0.95
) -> pd.DataFrame:
    """The rates of a setting's decision, with percentile bootstrap intervals over trials.

    Returns
    -------
    DataFrame
        ``metric`` (:data:`METRICS`), ``value``, ``ci_low``, ``ci_high``, ``n`` (trials
        counted: the decided ones for ``selective_risk``).
    """
    ind = setting_indicators(result.decision, result.truth)
    return pd.DataFrame(_rate_rows(ind, n_boot, seed, level, {}))


def colour_rates(
    result: FusedDecision, *, n_boot: int = 1000, seed: int = 0, level: float = 0.95
) -> pd.DataFrame:
    """:func:`setting_rates` per true colour (and ``"all"``), one generator for every colour.

    Returns
    -------
    DataFrame (tidy)
        ``colour``, ``metric``, ``value``, ``ci_low``, ``ci_high``, ``n``; colours without
        trials left out.
    """
    ind = setting_indicators(result.decision, result.truth)
    rng = np.random.default_rng(seed)
    rows = _rate_rows(ind, n_boot, rng, level, {"colour": "all"})
    for k, name in enumerate(colours.COLOURS):
        mask = result.truth == k
        if mask.any():
            rows += _rate_rows(ind[mask], n_boot, rng, level, {"colour": name})
    return pd.DataFrame(rows)


def setting_confusion(result: FusedDecision) -> pd.DataFrame:
    """Confusion matrix of the decision: rows true colour, columns decided colour and ``none``."""
    return tables.confusion_matrix(result.decision, result.truth, colours.COLOURS)


#: τ values of the risk–coverage curve of :func:`risk_coverage_point`.
TAUS: tuple[float, ...] = tuple(np.round(np.linspace(0.0, 1.0, 41), 10))


def risk_coverage_point(
    result: FusedDecision, taus: Sequence[float] = TAUS
) -> tuple[pd.DataFrame, dict]:
    """The setting's risk–coverage curve over τ, and the point its own decision sits at.

    The curve rejects the maximum-BetP decision where its BetP is below τ
    (:func:`nao_fusion.evaluation.calibration.risk_coverage`); the point is the setting's own
    decision (τ, or no rejection for the maximum-BetP decision).

    Returns
    -------
    (curve, point)
        ``curve``: ``tau``, ``coverage``, ``risk``, ``n_decided``, ``n``. ``point``:
        ``{"tau", "coverage", "risk"}`` (risk NaN when nothing is decided).
    """
    correct = result.point == result.truth
    curve = calibration.risk_coverage(result.confidence, correct, list(taus))
    decided = result.decision >= 0
    wrong = decided & (result.decision != result.truth)
    point = {
        "tau": 0.0 if result.setting.tau is None else result.setting.tau,
        "coverage": float(decided.mean()),
        "risk": float(wrong.sum() / decided.sum()) if decided.any() else float("nan"),
    }
    return curve, point


def default_examples(data: SettingData, n: int = 4, *, split: str = "test") -> list:
    """``n`` test balls to show, the same for every setting: seen by every camera, spread over
    the colours (colours in scale order, every second one first), the first trial id of each."""
    if not is_whole_number(n) or n < 1:
        raise ValueError(f"n: expected a positive integer, got {n!r}")
    out = data.outputs[next(iter(data.outputs))]
    trials = out.trials[check_split(split)]
    seen = np.all([np.isfinite(out.y[split][c]) for c in data.cameras], axis=0)
    order = [*range(0, len(colours.COLOURS), 2), *range(1, len(colours.COLOURS), 2)]
    chosen = []
    for k in order:
        ids = np.sort(trials.loc[seen & (trials["truth"].to_numpy() == k), "trial"].to_numpy())
        if ids.size:
            chosen.append(ids[0].item() if isinstance(ids[0], np.generic) else ids[0])
        if len(chosen) == n:
            break
    return chosen


def example_masses(result: FusedDecision, trials: Sequence, digits: int = 2) -> pd.DataFrame:
    """A few balls of a setting: each camera's mass, the fused mass, the decision.

    Parameters
    ----------
    result : FusedDecision
    trials : sequence
        Trial ids of ``result.trials`` (e.g. :func:`default_examples`).
    digits : int
        Decimals of the masses.

    Returns
    -------
    DataFrame
        One row per (trial, source): ``trial``, ``truth`` (term), ``source`` (a camera, or
        ``"fused"``), ``y`` (the camera's Sugeno output; NaN for the fused row), ``r``,
        ``masses`` (in words, e.g. ``"m({red}) = 0.62, m(Ω) = 0.38"``), ``decision`` (term,
        or ``"none"``) and ``betp`` (BetP of the decided colour).
    """
    index = pd.Index(result.trials["trial"])
    missing = [t for t in trials if t not in index]
    if missing:
        raise ValueError(f"trials: {missing} are not trials of the {result.split} split")
    out = result.trials
    rows = []
    for trial in trials:
        i = int(index.get_loc(trial))
        truth = colours.COLOURS[int(out["truth"].iloc[i])]
        sources = {c: m[i] for c, m in result.per_camera.items()}
        sources["fused"] = result.fused[i]
        table = tables.mass_table(sources, digits=12)
        for name, m in sources.items():
            if name == "fused":
                choice, betp = int(result.decision[i]), float(result.confidence[i])
                y, r = float("nan"), float("nan")
            else:
                choice = int(belief.decide(m, "pignistic", ties="reject"))
                betp = float(m.pignistic(if_empty="uniform")[choice]) if choice >= 0 else -1.0
                y = float(result.y[name][i])
                r = result.reliability[name]
            rows.append(
                {
                    "trial": trial,
                    "truth": truth,
                    "source": name,
                    "y": y,
                    "r": r,
                    "masses": tables.describe_masses(table[name], digits=digits),
                    "decision": colours.COLOURS[choice] if choice >= 0 else "none",
                    "betp": betp if choice >= 0 else float("nan"),
                }
            )
    return pd.DataFrame(rows)


@dataclass(frozen=True)
class ExplorerView:
    """Every view of the explorer for one setting (:func:`explore`).

    Attributes
    ----------
    setting : Setting
    rates : DataFrame
        :func:`setting_rates`.
    colours : DataFrame
        :func:`colour_rates`.
    confusion : DataFrame
        :func:`setting_confusion`.
    curve : DataFrame
        The risk–coverage curve of :func:`risk_coverage_point`.
    point : dict
        Where the setting sits on it.
    examples : DataFrame
        :func:`example_masses`.
    reliability : dict
        Camera → the discount reliability r used.
    n : int
        Trials of the split.
    """

    setting: Setting
    rates: pd.DataFrame
    colours: pd.DataFrame
    confusion: pd.DataFrame
    curve: pd.DataFrame
    point: dict
    examples: pd.DataFrame
    reliability: dict[str, float]
    n: int


def explore(
    data: SettingData,
    setting: Setting,
    *,
    examples: Sequence | None = None,
    split: str = "test",
    n_boot: int = 500,
    seed: int = 0,
) -> ExplorerView:
    """Every view of one setting: the single function the explorer widget calls per change.

    Parameters
    ----------
    data : SettingData
    setting : Setting
    examples : sequence, optional
        Trial ids of the example balls (default :func:`default_examples`).
    split : {"test", "calibration"}
    n_boot, seed
        Bootstrap resamples of every interval and their seed (the same setting always gets
        the same intervals).

    Returns
    -------
    ExplorerView
    """
    result = fused_decision(data, setting, split=split)
    curve, point = risk_coverage_point(result)
    chosen = default_examples(data, split=split) if examples is None else list(examples)
    return ExplorerView(
        setting=setting,
        rates=setting_rates(result, n_boot=n_boot, seed=seed),
        colours=colour_rates(result, n_boot=n_boot, seed=seed),
        confusion=setting_confusion(result),
        curve=curve,
        point=point,
        examples=example_masses(result, chosen),
        reliability=result.reliability,
        n=len(result.truth),
    )
