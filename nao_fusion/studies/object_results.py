"""Chapter 4's results: recognition tables (thesis Tables 4.6–4.8), claims and analyses.

Everything here reads the decisions of :func:`nao_fusion.studies.object_recognition.run`
(the long table of :func:`~nao_fusion.studies.object_recognition.fuse_and_decide`) with the
verbs of chapters 2–3: a per-view **correct** table
(:func:`nao_fusion.evaluation.tables.correct_table`), rates per object and overall
(:func:`rate_table`, on :func:`nao_fusion.evaluation.tables.rate_table`) or per condition
(:func:`rates_by_condition`), paired comparisons
(:func:`nao_fusion.evaluation.statistics.paired_difference`) in the rows of
:func:`nao_fusion.evaluation.claims.claim` (:func:`claims`). Two analyses read the errors in
terms of the object set's design (:func:`error_breakdown`) and check the parameters on the
learning views only (:func:`learning_cross_validation`, leave-one-yaw-out); the test split is
used once, for the tables and claims.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np
import pandas as pd

from nao_fusion.core import masses as masses_mod
from nao_fusion.core.belief import decide
from nao_fusion.evaluation import tables
from nao_fusion.evaluation.claims import claim
from nao_fusion.evaluation.statistics import paired_difference
from nao_fusion.sim import objects as objects_mod
from nao_fusion.studies.object_features import CAMERAS, RecognitionConfig
from nao_fusion.studies.object_recognition import (
    COMBINATIONS,
    REPORTED,
    RULES,
    RecognitionResult,
    fuse_and_decide,
    learning_base,
    object_frame,
    sensor_masses,
)
from nao_fusion.vision import features2d

__all__ = [
    "CONDITION_METHODS",
    "FUSIONS",
    "claims",
    "condition_rate_text",
    "condition_rates",
    "error_breakdown",
    "learning_cross_validation",
    "learning_cross_validation_rates",
    "method_name",
    "overall_rate_text",
    "overall_rates",
    "prior_weight_sensitivity",
    "rate_table",
    "rates_by_condition",
    "shape_correct",
]

# --------------------------------------------------------------------------------------------
# Rates, claims
# --------------------------------------------------------------------------------------------


def method_name(combination: str, rule: str) -> str:
    """Column name of a sensor set under a rule: ``"nao"`` alone, ``"nao+ip (dempster)"``."""
    return combination if rule == "none" else f"{combination} ({rule})"


def _reported_rule(combination: str, rule: str = "dempster") -> tuple[str, str]:
    """(combination, rule) of a sensor set as the tables report it: a fusion under ``rule``."""
    return combination, "none" if "+" not in combination else rule


def _correct(
    decisions: pd.DataFrame, truth: np.ndarray, methods: Mapping[str, tuple[str, str]]
) -> pd.DataFrame:
    """:func:`nao_fusion.evaluation.tables.correct_table` of the long ``decisions``.

    ``methods`` maps a column name to its (combination, rule); one row per test view.
    """
    wide = {}
    for name, (combo, rule) in methods.items():
        d = decisions[(decisions.combination == combo) & (decisions.rule == rule)]
        if d.empty:
            raise ValueError(f"decisions: no rows for combination {combo!r} with rule {rule!r}")
        wide[name] = d.sort_values("view").decision.to_numpy()
    return tables.correct_table(pd.DataFrame(wide), truth, list(methods))


def shape_correct(decision, truth) -> np.ndarray:
    """True where the decided object has the true object's *shape* (what 3D can know here).

    Parameters
    ----------
    decision, truth : array_like of int, shape (V,)
        Object indices (into :func:`object_frame`); ``decision < 0`` is no decision (False).

    Returns
    -------
    ndarray of bool, shape (V,)
    """
    shapes = np.array([o.shape for o in objects_mod.OBJECTS])
    d, t = np.asarray(decision), np.asarray(truth)
    if d.shape != t.shape or d.ndim != 1:
        raise ValueError(f"decision, truth: expected equal 1-D shapes, got {d.shape}, {t.shape}")
    return (d >= 0) & (shapes[np.maximum(d, 0)] == shapes[t])


def rate_table(
    decisions: pd.DataFrame,
    truth: np.ndarray,
    sensors: tuple[str, ...],
    rules: tuple[str, ...] = RULES,
    *,
    merge_equal: bool = True,
) -> pd.DataFrame:
    """Recognition rate per object and overall (thesis Tables 4.6–4.8), wide layout.

    :func:`nao_fusion.evaluation.tables.rate_table` of each camera of ``sensors`` alone and
    of their fusion under each rule, pivoted to one column per method. With ``merge_equal``,
    a rule whose decisions equal the first rule's on every test view shares its column
    (``<set> (dempster = yager)``): Dempster and Yager always take the same max-BetP
    decision (BetP_Yager = (1 − k)·BetP_Dempster + k/|Ω|), so two columns would show one
    number twice.

    Parameters
    ----------
    decisions : DataFrame
        From :func:`~nao_fusion.studies.object_recognition.fuse_and_decide`.
    truth : ndarray (V,)
        True class index of each test view.
    sensors : tuple of str
        Two or more cameras, e.g. ``("nao", "ip")`` for Table 4.6.
    rules : tuple of str

    Returns
    -------
    DataFrame
        Columns ``object``, ``n``, one per camera of ``sensors``, one per rule of the fused
        set (:func:`method_name`: ``<set> (<rule>)``); one row per object (NaN rates and
        n = 0 for an object without test view), the last row ``overall``.
    """
    if len(sensors) < 2:
        raise ValueError(f"sensors: expected two or more cameras to fuse, got {sensors!r}")
    frame = object_frame()
    fused = "+".join(sensors)
    rules = list(rules)
    if merge_equal and len(rules) > 1:
        decided = {
            r: decisions[(decisions.combination == fused) & (decisions.rule == r)]
            .sort_values("view")
            .decision.to_numpy()
            for r in rules
        }
        same = [r for r in rules[1:] if np.array_equal(decided[r], decided[rules[0]])]
        kept = [rules[0], *(r for r in rules[1:] if r not in same)]
        label = {rules[0]: " = ".join([rules[0], *same])}
    else:
        kept, label = rules, {}
    methods = {c: (c, "none") for c in sensors} | {
        method_name(fused, label.get(r, r)): (fused, r) for r in kept
    }
    correct = _correct(decisions, truth, methods)
    tidy = tables.rate_table(correct, truth, labels=frame.labels, class_column="object", n_boot=0)
    order = [*frame.labels, "all"]
    wide = tidy.pivot(index="object", columns="method", values="rate")
    wide = wide.reindex(index=order, columns=list(methods))
    n = tidy.groupby("object").n.first().reindex(order).fillna(0).astype(int)
    wide.insert(0, "n", n)
    wide = wide.rename(index={"all": "overall"}).rename_axis(index="object", columns=None)
    return wide.reset_index()


def overall_rates(
    decisions: pd.DataFrame, truth: np.ndarray, n_boot: int = 0, seed: int = 0
) -> pd.DataFrame:
    """Overall recognition rate of every combination and rule of ``decisions``.

    Parameters
    ----------
    decisions : DataFrame
        From :func:`~nao_fusion.studies.object_recognition.fuse_and_decide`.
    truth : ndarray (V,)
        True class index of each test view.
    n_boot : int
        Bootstrap resamples of the test views for a 95 % percentile interval of each rate
        (:func:`nao_fusion.evaluation.tables.rate_table`); 0 = no interval.
    seed : int
        Seed of the resamples.

    Returns
    -------
    DataFrame
        ``combination``, ``rule``, ``recognition_rate`` (and ``ci_low``, ``ci_high``, ``n``
        when ``n_boot`` > 0), in the order of ``decisions``.
    """
    pairs = decisions[["combination", "rule"]].drop_duplicates()
    methods = {method_name(c, r): (c, r) for c, r in pairs.itertuples(index=False)}
    overall = tables.rate_table(_correct(decisions, truth, methods), n_boot=n_boot, seed=seed)
    out = pairs.reset_index(drop=True)
    out["recognition_rate"] = overall.rate.to_numpy()
    if n_boot > 0:
        for col in ("ci_low", "ci_high", "n"):
            out[col] = overall[col].to_numpy()
    return out


def overall_rate_text(rates: pd.DataFrame, combination: str, rule: str = "dempster") -> str:
    """A sensor set's overall rate and interval as prose prints it, ``"0.651 [0.613, 0.691]"``.

    ``rates`` is :func:`overall_rates` with ``n_boot`` > 0; a single sensor is read under rule
    ``"none"``, a fusion under ``rule``.
    """
    needed = ["combination", "rule", "recognition_rate", "ci_low", "ci_high"]
    if not isinstance(rates, pd.DataFrame) or not set(needed) <= set(rates.columns):
        raise ValueError(f"rates: expected overall_rates with n_boot > 0 (columns {needed})")
    combination, rule = _reported_rule(combination, rule)
    row = rates[(rates["combination"] == combination) & (rates["rule"] == rule)]
    if row.empty:
        raise ValueError(f"combination, rule: no rate of {combination!r} under {rule!r}")
    r = row.iloc[0]
    return tables.interval_text(r["recognition_rate"], r["ci_low"], r["ci_high"], 3)


def condition_rate_text(
    table: pd.DataFrame, value, method: str, *, with_n: bool = False, **where
) -> str:
    """One rate of :func:`condition_rates` or :func:`prior_weight_sensitivity` as prose prints
    it, ``"0.65 [0.61, 0.69]"`` (``with_n``: followed by ``" (n = 40)"``, its test views): the
    row of condition ``value`` and sensor set ``method``, and of the columns ``where`` (e.g.
    ``condition="lighting"``, ``vote_prior_weight=0.0``). ``"(no test view)"`` when no row
    matches (a quick run may have no view of a condition).
    """
    rows = table[(table["value"] == str(value)) & (table["method"] == method)]
    for column, wanted in where.items():
        rows = rows[rows[column] == wanted]
    if rows.empty:
        return "(no test view)"
    r = rows.iloc[0]
    text = tables.interval_text(r["rate"], r["ci_low"], r["ci_high"])
    return f"{text} (n = {int(r['n'])})" if with_n else text


def rates_by_condition(
    result: RecognitionResult,
    by: str,
    bins=None,
    combinations: tuple[str, ...] = REPORTED,
    shape_level_3d: bool = True,
) -> pd.DataFrame:
    """Recognition rate (Dempster for fusions) per test condition, wide layout.

    :func:`nao_fusion.evaluation.tables.rates_by_condition` pivoted to one column per
    sensor set.

    Parameters
    ----------
    result : RecognitionResult
    by : str
        A column of the test views (``"lighting"``, ``"distance_m"``, ``"yaw_gap_deg"``,
        ``"object"``).
    bins : sequence of float, optional
        Bin edges for a numeric column (``pandas.cut``; every test view must fall in a bin).
    combinations : tuple of str
    shape_level_3d : bool
        Also report ``xtion (shape)`` (:func:`shape_correct`): the Xtion's decision counted
        correct when it names an object of the right *shape* (what 3D can know, by design of
        the object set).

    Returns
    -------
    DataFrame
        ``<by>``, ``n``, one column of rates per sensor set, sorted by condition.
    """
    if by not in result.test.columns:
        raise ValueError(
            f"by: expected a column of the test views {list(result.test.columns)}, got {by!r}"
        )
    key = result.test[by]
    if bins is not None:
        key = pd.cut(key, bins)
    correct = _correct(result.decisions, result.truth, {c: _reported_rule(c) for c in combinations})
    if "xtion" in combinations and shape_level_3d:
        d = result.decisions
        x = d[(d.combination == "xtion") & (d.rule == "none")].sort_values("view").decision
        pos = correct.columns.get_loc("xtion") + 1
        correct.insert(pos, "xtion (shape)", shape_correct(x.to_numpy(), result.truth))
    tidy = tables.rates_by_condition(correct, key.to_numpy(), name=by, n_boot=0)
    order = tidy[by].drop_duplicates()
    wide = tidy.set_index([by, "method"]).rate.unstack()
    wide = wide.reindex(index=order, columns=list(correct.columns))
    wide.insert(0, "n", tidy.groupby(by, sort=False).n.first().reindex(order).to_numpy())
    return wide.rename_axis(columns=None).reset_index()


#: The sensor sets of :func:`condition_rates` (each camera alone and the three-camera fusion).
CONDITION_METHODS = ("nao", "ip", "xtion", "nao+ip+xtion")


def condition_rates(
    result: RecognitionResult,
    by: str,
    bins=None,
    combinations: tuple[str, ...] = CONDITION_METHODS,
    n_boot: int = 2000,
    seed: int = 0,
) -> pd.DataFrame:
    """Recognition rate per test condition with bootstrap intervals, tidy layout.

    The same rates as :func:`rates_by_condition` (Dempster for fusions, max BetP), one row
    per condition value and sensor set, each with a 95 % percentile interval from
    resampling the test views of that condition
    (:func:`nao_fusion.evaluation.tables.rates_by_condition`).

    Parameters
    ----------
    result : RecognitionResult
    by : str
        A column of the test views (``"lighting"``, ``"blur_px"``, ``"distance_m"``,
        ``"surface"`` — textured or plain, the object's — …).
    bins : sequence of float, optional
        Bin edges for a numeric column (``pandas.cut``); the condition is then written as
        the bin's label ``"(lo, hi]"``.
    combinations : tuple of str
        Sensor sets (single cameras are reported alone, fusions under Dempster).
    n_boot, seed : int
        Bootstrap resamples per condition value and their seed.

    Returns
    -------
    DataFrame
        ``condition`` (the name ``by``), ``value`` (str), ``method``, ``rate``, ``ci_low``,
        ``ci_high``, ``n``, sorted by condition value then in the order of ``combinations``.
    """
    if by not in result.test.columns:
        raise ValueError(
            f"by: expected a column of the test views {list(result.test.columns)}, got {by!r}"
        )
    key = result.test[by]
    if bins is not None:
        key = pd.cut(key, bins)
        if key.isna().any():
            raise ValueError(f"bins: {int(key.isna().sum())} test views fall outside {bins}")
    correct = _correct(result.decisions, result.truth, {c: _reported_rule(c) for c in combinations})
    tidy = tables.rates_by_condition(
        correct, key.to_numpy(), name="value", n_boot=n_boot, seed=seed
    )
    tidy["value"] = tidy["value"].astype(str)
    tidy.insert(0, "condition", by)
    return tidy.reset_index(drop=True)


#: The fusions of :func:`prior_weight_sensitivity` (a single camera's decision does not
#: depend on the prior weight).
FUSIONS = ("nao+ip", "ip+xtion", "nao+ip+xtion")


def prior_weight_sensitivity(
    result: RecognitionResult,
    weights=(0.0, 2.0),
    by: str = "surface",
    combinations: tuple[str, ...] = FUSIONS,
    n_boot: int = 2000,
    seed: int = 0,
) -> pd.DataFrame:
    """Fused recognition rates per condition for several vote prior weights W.

    The run's matches are turned into masses again with each W
    (:func:`~nao_fusion.studies.object_recognition.sensor_masses`; W of
    :func:`nao_fusion.core.masses.from_votes`), fused by Dempster and decided by max BetP,
    then rated per condition as :func:`condition_rates`. W only moves mass to Ω in
    proportion W / (N + W) and so adds the same pignistic probability to every object: a
    single camera's decision is the same for every W, which is why only fusions are
    reported. A sensitivity analysis of a value fixed beforehand
    (:class:`~nao_fusion.studies.object_features.RecognitionConfig`), not a choice.

    Parameters
    ----------
    result : RecognitionResult
        A run (its ``matches`` are reused; no feature is extracted again).
    weights : sequence of float ≥ 0
    by : str
        A column of the test views (default ``"surface"``: textured or plain).
    combinations : tuple of str
        Fusions (names of :data:`~nao_fusion.studies.object_recognition.COMBINATIONS`).
    n_boot, seed : int
        As :func:`condition_rates`.

    Returns
    -------
    DataFrame
        ``vote_prior_weight`` then the columns of :func:`condition_rates`.
    """
    unknown = [c for c in combinations if c not in COMBINATIONS or "+" not in c]
    if unknown:
        raise ValueError(f"combinations: expected fusions of {tuple(COMBINATIONS)}, got {unknown}")
    frame = object_frame()
    out = []
    for w in weights:
        sensor = {
            cam: sensor_masses([cm.votes for cm in result.matches[cam]], frame, w)
            for cam in CAMERAS
        }
        decided = fuse_and_decide(
            sensor, {c: COMBINATIONS[c] for c in combinations}, rules=("dempster",)
        )
        rates = condition_rates(
            dataclasses.replace(result, decisions=decided),
            by,
            combinations=combinations,
            n_boot=n_boot,
            seed=seed,
        )
        rates.insert(0, "vote_prior_weight", float(w))
        out.append(rates)
    return pd.concat(out, ignore_index=True)


def _is_plain(truth: np.ndarray) -> np.ndarray:
    """True where the true object of a test view is one of the plain (textureless) pair."""
    plain = np.array([o.print == objects_mod.PLAIN for o in objects_mod.OBJECTS])
    return plain[np.asarray(truth)]


def claims(
    decisions: pd.DataFrame,
    truth: np.ndarray,
    n_boot: int = 5000,
    seed: int = 0,
    condition: str = "",
) -> pd.DataFrame:
    """Chapter 4's claims, tested on the test views (Dempster, max BetP).

    Thesis (Résumé, docs/thesis.md; §4.4.2 has captions only): "fusion of heterogeneous
    sensors raises the recognition rate" — tested against each sensor alone (kind
    ``thesis``); heterogeneous against homogeneous and "all three against NAO + IP" are our
    questions (kind ``question``). Two more questions are asked on the test views of the
    **plain** objects only (thesis: not available; the textureless pair is ours,
    docs/design.md §4.15), where the 2D cameras find almost no feature point: does adding
    the Xtion to NAO + IP raise the rate there (``ch4_plain_all_beats_2d``), and do the
    2D cameras, near ignorance, still add anything to the Xtion (``ch4_plain_all_beats_xtion``)?
    Both can fail: a 2D camera's handful of points may outvote the Xtion, or add nothing.
    They are left out when ``truth`` holds no plain object.
    Each row compares a fused system with a baseline on the same test views: ``value`` is the
    difference of recognition rates (system − baseline) with a paired bootstrap 95 %
    interval (:func:`nao_fusion.evaluation.statistics.paired_difference`, ``n_boot``
    resamples from ``seed``), the minimum detectable difference and a verdict — holds, does
    not hold, or inconclusive when the interval is too wide at this n (rows of
    :func:`nao_fusion.evaluation.claims.claim`, plus ``system``, ``baseline``,
    ``system_rate``, ``baseline_rate``).
    """
    thesis = ("thesis", "Résumé, §4.4.2")  # "la fusion … hétérogènes améliore le taux …"
    question = ("question", "§4.4.2 (captions only): our question")
    tests = [
        ("ch4_hetero_beats_nao", "nao+ip+xtion", "nao", thesis,
         "NAO + IP + Xtion fusion beats the NAO camera alone"),
        ("ch4_hetero_beats_ip", "nao+ip+xtion", "ip", thesis,
         "NAO + IP + Xtion fusion beats the IP camera alone"),
        ("ch4_hetero_beats_xtion", "nao+ip+xtion", "xtion", thesis,
         "NAO + IP + Xtion fusion beats the Xtion alone"),
        ("ch4_ip_xtion_beats_ip", "ip+xtion", "ip", thesis,
         "IP + Xtion (2D + 3D) fusion beats the IP camera alone"),
        ("ch4_ip_xtion_beats_xtion", "ip+xtion", "xtion", thesis,
         "IP + Xtion (2D + 3D) fusion beats the Xtion alone"),
        ("ch4_hetero_beats_homo", "ip+xtion", "nao+ip", question,
         "heterogeneous 2D + 3D (IP + Xtion) beats homogeneous 2D + 2D (NAO + IP)"),
        ("ch4_all_beats_homo", "nao+ip+xtion", "nao+ip", question,
         "adding the 3D camera to NAO + IP raises the recognition rate"),
    ]  # fmt: skip
    plain_q = ("question", "thesis: not available (textureless objects): our question")
    plain_tests = [
        ("ch4_plain_all_beats_2d", "nao+ip+xtion", "nao+ip", plain_q,
         "on the plain (textureless) objects, adding the 3D camera to NAO + IP raises the "
         "recognition rate"),
        ("ch4_plain_all_beats_xtion", "nao+ip+xtion", "xtion", plain_q,
         "on the plain (textureless) objects, the two 2D cameras still add to the Xtion"),
    ]  # fmt: skip
    plain = _is_plain(truth)
    subsets = [(t, None) for t in tests]
    if plain.any():
        subsets += [(t, plain) for t in plain_tests]
    systems = sorted({s for (_, a, b, _, _), _ in subsets for s in (a, b)})
    correct = _correct(decisions, truth, {s: _reported_rule(s) for s in systems})
    rows = []
    for (cid, system, base, (kind, source), text), subset in subsets:
        c = correct if subset is None else correct[subset]
        d = paired_difference(c[system], c[base], n_boot=n_boot, seed=seed)
        where = "" if subset is None else f"; plain objects only ({int(subset.sum())} views)"
        row = claim(
            cid,
            4,
            kind,
            text,
            source,
            "recognition rate difference (system − baseline), max BetP, Dempster",
            d.value,
            d.ci_low,
            d.ci_high,
            d.n,
            condition=f"{system} vs {base}" + where + (f"; {condition}" if condition else ""),
            measured=f"{system} {d.rate_a:.3f} vs {base} {d.rate_b:.3f}",
        )
        row.update(
            {"system": system, "baseline": base, "system_rate": d.rate_a, "baseline_rate": d.rate_b}
        )
        rows.append(row)
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------------------------
# --------------------------------------------------------------------------------------------
# Analyses: errors by design of the object set, learning-view cross-validation
# --------------------------------------------------------------------------------------------


def error_breakdown(decisions: pd.DataFrame, truth: np.ndarray, views=None) -> pd.DataFrame:
    """Where each sensor set goes wrong, in terms of the object set's design.

    Every test decision is one of: ``correct``; ``same_shape`` (an object with the same mesh
    and another print or paint was chosen — a 2D failure by design); ``same_print`` (an
    object with the same print or paint on another mesh — a 3D failure by design);
    ``other`` (any other object); ``none`` (no decision). Returns rates per ``combination``
    and ``rule`` (rows sum to 1) over every test view, or over the test views ``views``
    (indices into ``truth``, e.g. those of the plain objects).
    """
    shapes = np.array([o.shape for o in objects_mod.OBJECTS])
    prints = np.array([o.print for o in objects_mod.OBJECTS])
    truth = np.asarray(truth)
    d = decisions
    if views is not None:
        views = np.asarray(views)
        if views.ndim != 1 or views.size == 0 or not np.isin(views, d.view).all():
            raise ValueError("views: expected a non-empty 1-D array of test view indices")
        d = d[d.view.isin(views)]
    d = d.copy()
    t = truth[d.view.to_numpy()]
    dec = d.decision.to_numpy()
    safe = np.maximum(dec, 0)
    kind = np.select(
        [dec == t, dec < 0, shapes[safe] == shapes[t], prints[safe] == prints[t]],
        ["correct", "none", "same_shape", "same_print"],
        "other",
    )
    d["outcome"] = kind
    out = (
        d.groupby(["combination", "rule"], sort=False)["outcome"]
        .value_counts(normalize=True)
        .unstack(fill_value=0.0)
    )
    cols = ["correct", "same_shape", "same_print", "other", "none"]
    return out.reindex(columns=cols, fill_value=0.0).reset_index()


def learning_cross_validation(
    features: dict, views: pd.DataFrame, camera: str, cfg: RecognitionConfig | None = None
) -> pd.DataFrame:
    """Leave-one-yaw-out recognition on the **learning** views of one camera.

    For each learned yaw, the views of every object at that yaw are matched against the
    learning base made of the other yaws (so no object, and in particular no same-shape
    partner, is seen at the held-out yaw — leaving out a single view would let the partner's
    identical geometry at that yaw win every 3D match); votes → mass → max BetP. The test
    split is never used, so this is where parameters may be chosen (our protocol; the thesis
    gives no tuning procedure).

    Returns
    -------
    DataFrame
        One row per learning view: ``view_id``, ``object``, ``yaw_deg``, ``decision`` (label
        or "none"), ``correct``, ``same_shape`` (decided another object of the same mesh),
        ``same_print`` (another object of the same print or paint). The masses use the
        configuration's ``vote_prior_weight``.
    """
    cfg = cfg or RecognitionConfig()
    frame = object_frame()
    tab = objects_mod.object_table().set_index("object")
    learn = views[views.split == "learn"].reset_index(drop=True)
    if learn.yaw_deg.nunique() < 2:
        raise ValueError("views: leave-one-yaw-out needs at least 2 learned yaws")
    base = learning_base(features, views, camera, cfg)
    owner_yaw = np.concatenate(
        [
            np.full(len(features[v][camera]), y)
            for v, y in zip(learn.view_id, learn.yaw_deg, strict=True)
        ]
    )
    ratio = cfg.ratio_3d if CAMERAS[camera] == "3d" else cfg.ratio_2d
    rows = []
    for vid, obj, yaw in zip(learn.view_id, learn.object, learn.yaw_deg, strict=True):
        keep = owner_yaw != yaw
        cm = features2d.match_to_classes(
            features[vid][camera],
            base.descriptors[keep],
            base.labels[keep],
            frame.n,
            base.norm,
            ratio,
        )
        m = masses_mod.from_votes(cm.votes, frame, cfg.vote_prior_weight)
        d = int(decide(m, criterion="pignistic", ties="reject"))
        label = frame.labels[d] if d >= 0 else "none"
        other = d >= 0 and label != obj
        rows.append(
            {
                "view_id": vid,
                "object": obj,
                "yaw_deg": yaw,
                "decision": label,
                "correct": label == obj,
                "same_shape": other and tab.loc[label, "shape"] == tab.loc[obj, "shape"],
                "same_print": other and tab.loc[label, "print"] == tab.loc[obj, "print"],
            }
        )
    return pd.DataFrame(rows)


def learning_cross_validation_rates(
    features: dict, views: pd.DataFrame, cameras, cfg: RecognitionConfig | None = None
) -> pd.DataFrame:
    """Leave-one-yaw-out rates per camera: exact, and counting a design partner as right.

    :func:`learning_cross_validation` summarised per camera: ``exact`` (the object itself),
    ``exact or same-shape partner`` (what 3D can know: the meshes of a pair are identical) and
    ``exact or same-print partner`` (what 2D can know: the prints of a pair are identical;
    for the plain pair, the paint).

    Returns
    -------
    DataFrame
        Indexed by camera, one column per rate.
    """
    rows = {}
    for cam in cameras:
        cv = learning_cross_validation(features, views, cam, cfg)
        rows[cam] = {
            "exact": cv.correct.mean(),
            "exact or same-shape partner": (cv.correct | cv.same_shape).mean(),
            "exact or same-print partner": (cv.correct | cv.same_print).mean(),
        }
    return pd.DataFrame(rows).T
