"""Chapter 4: heterogeneous 2D + 3D object recognition by feature votes and belief fusion.

Thesis chapter 4 (§4.2–4.4): the NAO camera and an IP camera (2D) and an ASUS Xtion (3D)
see the object; each camera matches every feature point of the object
(:mod:`nao_fusion.studies.object_features`) against its **learning base**, each point
**votes** from its two best correspondences for one hypothesis of the power set, the
normalised votes are the camera's **mass function**, the cameras' masses are combined by
**Dempster's rule** and the object is the **maximum of the pignistic probability**. Tables
4.6–4.8 report recognition rates of NAO + IP, IP + Xtion and NAO + IP + Xtion. The thesis's
numbers (Tables 4.2–4.8) are not available (captions only) — everything computed here is ours.

Pipeline (each step a plain function, batched over views):

1. :func:`learning_base` — the descriptors of every learning view, labelled by object.
2. :func:`camera_votes` — two best matches per query point with the class-aware ratio test
   (:func:`~nao_fusion.vision.features2d.match_to_classes`) → votes (N, 2).
3. :func:`sensor_masses` — :func:`nao_fusion.core.masses.from_votes` per view, with the
   configuration's ``vote_prior_weight`` (a camera with few points stays near ignorance).
4. :func:`fuse_and_decide` — :func:`nao_fusion.core.belief.combine` (Dempster; Yager and
   Florea as extra rows) and :func:`nao_fusion.core.belief.decide` (maximum BetP).
5. :func:`run` — all of it on a dataset; :func:`worked_example` — one test view step by
   step (our Tables 4.2–4.5).

The tables (Tables 4.6–4.8), claims and analyses of the results are in
:mod:`nao_fusion.studies.object_results`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from nao_fusion.core import masses as masses_mod
from nao_fusion.core.belief import Frame, MassFunction, combine, conflict, decide
from nao_fusion.data import registry
from nao_fusion.evaluation import tables
from nao_fusion.sim import objects as objects_mod
from nao_fusion.studies.object_features import CAMERAS, RecognitionConfig, extract_all
from nao_fusion.vision import features2d

__all__ = [
    "COMBINATIONS",
    "REPORTED",
    "RULES",
    "LearningBase",
    "RecognitionResult",
    "accumulated_votes",
    "camera_votes",
    "fuse_and_decide",
    "learning_base",
    "nearest_learning_view",
    "object_frame",
    "run",
    "sensor_masses",
    "worked_example",
]

#: Sensor sets reported: each camera alone, the thesis's three fusions (Tables 4.6, 4.7,
#: 4.8) and NAO + Xtion as an extra heterogeneous pair.
COMBINATIONS: dict[str, tuple[str, ...]] = {
    "nao": ("nao",),
    "ip": ("ip",),
    "xtion": ("xtion",),
    "nao+ip": ("nao", "ip"),
    "ip+xtion": ("ip", "xtion"),
    "nao+xtion": ("nao", "xtion"),
    "nao+ip+xtion": ("nao", "ip", "xtion"),
}

#: Combination rules: Dempster (the thesis's), Yager and Florea (extra rows).
RULES = ("dempster", "yager", "florea")

#: Sensor sets of the worked example and of the condition tables: each camera and the
#: thesis's three fusions (NAO + Xtion left out).
REPORTED = ("nao", "ip", "xtion", "nao+ip", "ip+xtion", "nao+ip+xtion")


def object_frame() -> Frame:
    """Frame of discernment of chapter 4: the objects of :data:`nao_fusion.sim.objects.OBJECTS`."""
    return Frame([o.name for o in objects_mod.OBJECTS])


# --------------------------------------------------------------------------------------------
# Learning base, votes, masses
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LearningBase:
    """One camera's learning base: descriptors of all learning views and their classes.

    Attributes
    ----------
    descriptors : ndarray (L, D)
    labels : ndarray (L,) int64
        Object index (into :func:`object_frame`) of each descriptor.
    norm : str
        Distance of the descriptors (``"l2"`` or ``"hamming"``).
    """

    descriptors: np.ndarray
    labels: np.ndarray
    norm: str


def learning_base(
    features: dict, views: pd.DataFrame, camera: str, cfg: RecognitionConfig | None = None
) -> LearningBase:
    """Stack the descriptors of the learning views of ``camera`` with their object labels."""
    cfg = cfg or RecognitionConfig()
    frame = object_frame()
    learn = views[views.split == "learn"]
    if learn.empty:
        raise ValueError("views: no row with split == 'learn'")
    desc = [features[v][camera] for v in learn.view_id]
    labels = [np.full(len(d), frame.index(o)) for d, o in zip(desc, learn.object, strict=True)]
    norm = "l2" if CAMERAS[camera] == "3d" else features2d.NORMS[cfg.method_2d]
    return LearningBase(np.concatenate(desc), np.concatenate(labels).astype(np.int64), norm)


def nearest_learning_view(views: pd.DataFrame, view: Mapping) -> pd.Series:
    """The learning view of the same object whose yaw is nearest to ``view``'s.

    Parameters
    ----------
    views : DataFrame
        Rows of ``views.csv`` (``split``, ``object``, ``yaw_deg`` …).
    view : mapping
        One view (a row as a dict or Series) with ``object`` and ``yaw_deg`` (degrees).

    Returns
    -------
    Series
        The row of ``views``; ties go to the first learning view in table order. The angular
        distance is :func:`nao_fusion.sim.objects.yaw_gap`.
    """
    same = views[(views.split == "learn") & (views.object == view["object"])]
    if same.empty:
        raise ValueError(f"views: no learning view of object {view['object']!r}")
    gap = objects_mod.yaw_gap(same.yaw_deg.to_numpy(), np.array([view["yaw_deg"]]))
    return same.iloc[int(np.argmin(gap))]


def camera_votes(
    query: np.ndarray, base: LearningBase, camera: str, cfg: RecognitionConfig | None = None
) -> features2d.ClassMatches:
    """Two best matches of each query descriptor in the camera's learning base + ratio test."""
    cfg = cfg or RecognitionConfig()
    ratio = cfg.ratio_3d if CAMERAS[camera] == "3d" else cfg.ratio_2d
    return features2d.match_to_classes(
        query, base.descriptors, base.labels, object_frame().n, base.norm, ratio
    )


def _prior_weight(prior_weight: float | None) -> float:
    return RecognitionConfig().vote_prior_weight if prior_weight is None else prior_weight


def sensor_masses(
    votes: list[np.ndarray], frame: Frame | None = None, prior_weight: float | None = None
) -> MassFunction:
    """Mass functions (batch (V,)) of one sensor from the votes (N_v, 2) of V views.

    :func:`nao_fusion.core.masses.from_votes` per view (the views have different numbers of
    points), stacked into one batch. ``prior_weight``: W of ``from_votes`` (default: the
    :class:`~nao_fusion.studies.object_features.RecognitionConfig` default); a view with no
    point gives the vacuous mass, one with a few points a mass mostly on Ω.
    """
    frame = frame or object_frame()
    w = _prior_weight(prior_weight)
    return frame.stack([masses_mod.from_votes(v, frame, w) for v in votes])


def _focal_masses(m: MassFunction) -> list[tuple[str, float]]:
    """(focal set name, mass) of one mass function, in bitmask order, zero masses left out."""
    m = m.simplify()
    return [
        (tables.focal_set_name(m.frame, int(k)), float(v))
        for k, v in zip(m.focal, m.mass, strict=True)
        if v != 0
    ]


def accumulated_votes(
    votes: np.ndarray, frame: Frame | None = None, prior_weight: float | None = None
) -> pd.DataFrame:
    """Votes per hypothesis of one view (thesis Table 4.4 "Accumulated vote for each
    hypothesis"): ``hypothesis``, ``votes`` (the points' votes), ``mass`` (= votes / (N + W),
    plus W / (N + W) on Ω: :func:`nao_fusion.core.masses.from_votes` with ``prior_weight``
    W, default as :func:`sensor_masses`), sorted by votes; Ω is listed whenever it has mass,
    even without a vote."""
    frame = frame or object_frame()
    n = len(votes)
    counts = dict(_focal_masses(masses_mod.from_votes(votes, frame)))
    mass = dict(_focal_masses(masses_mod.from_votes(votes, frame, _prior_weight(prior_weight))))
    rows = [(name, round(counts.get(name, 0.0) * n), v) for name, v in mass.items()]
    df = pd.DataFrame(rows, columns=["hypothesis", "votes", "mass"])
    return df.sort_values(["votes", "hypothesis"], ascending=[False, True]).reset_index(drop=True)


# --------------------------------------------------------------------------------------------
# Fusion and decision
# --------------------------------------------------------------------------------------------


def _fuse(ms: Sequence[MassFunction], rule: str) -> MassFunction:
    """One camera's masses as they are; several cameras combined by ``rule``.

    Dempster's rule is undefined on total conflict (k = 1): there the fused mass is the
    vacuous one, whose uniform BetP is a tie, so :func:`nao_fusion.core.belief.decide` with
    ``ties="reject"`` returns no decision — a totally conflicting view counts as an error,
    not as a guess (chapter 4's rule, our choice).
    """
    if len(ms) == 1:
        return ms[0]
    opts = {"on_total_conflict": "vacuous"} if rule == "dempster" else {}
    return combine(ms, rule=rule, **opts)


def fuse_and_decide(
    sensor: dict[str, MassFunction],
    combinations: dict[str, tuple[str, ...]] | None = None,
    rules: tuple[str, ...] = RULES,
) -> pd.DataFrame:
    """Combine the sensors' masses for every sensor set and rule; decide by max BetP.

    The decision is :func:`nao_fusion.core.belief.decide` (maximum pignistic probability,
    thesis §4.2.5) with ``ties="reject"``: a tie (e.g. a camera that saw no feature point:
    vacuous mass, uniform BetP) or a total conflict is *no decision* (−1), counted as a
    failure, rather than the first label (our choice).

    Parameters
    ----------
    sensor : dict
        camera → MassFunction of batch shape (V,) (one per test view, same order).
    combinations : dict, optional
        name → cameras (default :data:`COMBINATIONS`). Single cameras are not combined.
    rules : tuple of str
        Rules of :func:`nao_fusion.core.belief.combine`.

    Returns
    -------
    DataFrame
        Long table: ``combination``, ``rule`` ("none" for one camera), ``view`` (0…V−1),
        ``decision`` (class index, −1 = none), ``conflict`` (conjunctive mass on ∅).
    """
    combinations = combinations or COMBINATIONS
    out = []
    for name, cams in combinations.items():
        missing = [c for c in cams if c not in sensor]
        if missing:
            raise ValueError(f"sensor: no masses for camera(s) {missing} of {name!r}")
        ms = [sensor[c] for c in cams]
        views = np.arange(ms[0].batch_shape[0])
        k = 0.0 if len(ms) == 1 else np.asarray(conflict(ms), dtype=float)
        for rule in ("none",) if len(ms) == 1 else rules:
            dec = decide(_fuse(ms, rule), criterion="pignistic", ties="reject")
            out.append(
                pd.DataFrame(
                    {
                        "combination": name,
                        "rule": rule,
                        "view": views,
                        "decision": dec,
                        "conflict": k,
                    }
                )
            )
    return pd.concat(out, ignore_index=True)


# --------------------------------------------------------------------------------------------
# Worked example (thesis Tables 4.2–4.5)
# --------------------------------------------------------------------------------------------


def worked_example(
    matches: dict[str, features2d.ClassMatches],
    sensor: dict[str, MassFunction],
    view: int,
    cameras: tuple[str, ...] = ("nao", "ip", "xtion"),
    prior_weight: float | None = None,
) -> dict:
    """The numbers of one test view, laid out like thesis Tables 4.2–4.5.

    ``prior_weight`` is the W with which ``sensor`` was made (:func:`sensor_masses`), used
    for the masses of the votes table.

    Returns
    -------
    dict with DataFrames
        ``matches`` (Table 4.2/4.3: per camera and class, ``best_match`` / ``second_match``
        = number of the camera's points whose best / second-best correspondence is in that
        class, and the best matches split into ``best_match_usable`` (passed the ratio test:
        the point votes from its two matches) and ``best_match_failed`` (failed it: the point
        votes Ω); a last row ``(all classes)`` holds the column sums — every point has one
        best match, so ``best_match`` sums to the camera's number of points), ``votes`` (Table 4.4: accumulated
        votes per hypothesis and camera), ``masses`` (Table 4.5: mass per focal set and
        camera) and ``fused`` (BetP of every object for each sensor set and its decision, as
        :func:`fuse_and_decide` makes it).
    """
    frame = object_frame()
    match_rows, vote_rows, mass_rows = [], [], []
    for cam in cameras:
        cm = matches[cam]
        k = np.arange(frame.n)[:, None]
        best = cm.classes[None, :, 0] == k  # (classes, points)
        counts = {
            "best_match": best.sum(1),
            "second_match": (cm.classes[None, :, 1] == k).sum(1),
            "best_match_usable": (best & cm.usable[None, :]).sum(1),
            "best_match_failed": (best & ~cm.usable[None, :]).sum(1),
        }
        rows = [
            {"camera": cam, "class": label, **{c: int(v[i]) for c, v in counts.items()}}
            for i, label in enumerate(frame.labels)
        ]
        rows.append(
            {
                "camera": cam,
                "class": "(all classes)",
                **{c: int(v.sum()) for c, v in counts.items()},
            }
        )
        match_rows += rows
        acc = accumulated_votes(cm.votes, frame, prior_weight)
        acc.insert(0, "camera", cam)
        vote_rows.append(acc)
        mass_rows += [
            {"camera": cam, "focal set": name, "mass": v}
            for name, v in _focal_masses(sensor[cam][view])
        ]
    fused_rows = []
    for name in REPORTED:
        m = _fuse([sensor[c][view] for c in COMBINATIONS[name]], "dempster")
        d = int(decide(m, criterion="pignistic", ties="reject"))
        fused_rows.append(
            {
                "sensors": name,
                **dict(zip(frame.labels, m.pignistic(if_empty="uniform"), strict=True)),
                "decision": frame.labels[d] if d >= 0 else "none",
            }
        )
    return {
        "matches": pd.DataFrame(match_rows),
        "votes": pd.concat(vote_rows, ignore_index=True),
        "masses": pd.DataFrame(mass_rows),
        "fused": pd.DataFrame(fused_rows),
    }


# --------------------------------------------------------------------------------------------
# End to end
# --------------------------------------------------------------------------------------------


@dataclass
class RecognitionResult:
    """Everything :func:`run` computes (inputs of the notebook's tables and figures).

    Attributes
    ----------
    views : DataFrame
        Every view of the dataset (``views.csv``).
    test : DataFrame
        The test views, in the order of ``truth`` and of the masses, with the object's
        ``surface`` (``"textured"`` or ``"plain"``, :func:`nao_fusion.sim.objects.object_table`)
        added as a condition column.
    truth : ndarray (V,) int
        True object index of each test view.
    features : dict
        view_id → camera → descriptors (:func:`~nao_fusion.studies.object_features.extract_all`).
    bases : dict
        camera → :class:`LearningBase`.
    matches : dict
        camera → list of V :class:`~nao_fusion.vision.features2d.ClassMatches`.
    sensor : dict
        camera → MassFunction of batch shape (V,).
    decisions : DataFrame
        :func:`fuse_and_decide`.
    config : RecognitionConfig
    root : Path
        The dataset's folder.
    """

    views: pd.DataFrame
    test: pd.DataFrame
    truth: np.ndarray
    features: dict
    bases: dict
    matches: dict
    sensor: dict
    decisions: pd.DataFrame
    config: RecognitionConfig
    root: Path


def run(
    name: str = "objects",
    cfg: RecognitionConfig | None = None,
    workers: int = 2,
    progress: bool = True,
    build: bool = True,
) -> RecognitionResult:
    """Chapter 4 end to end from a dataset manifest.

    Builds the dataset if needed (:func:`nao_fusion.data.registry.load_table`),
    extracts the features of every view
    (:func:`nao_fusion.studies.object_features.extract_all`, ``workers`` processes), builds
    each camera's learning base, matches and votes, makes the masses, fuses and decides.
    """
    cfg = cfg or RecognitionConfig()
    views = registry.load_table(name, "views", build_missing=build, jobs=workers, progress=progress)
    root = registry.dataset_dir(name)
    feats = extract_all(views, root, cfg, workers, progress)
    frame = object_frame()
    test = views[views.split == "test"].reset_index(drop=True)
    surface = objects_mod.object_table().set_index("object").surface
    test["surface"] = test.object.map(surface).to_numpy()
    truth = np.array([frame.index(o) for o in test.object])
    bases, matches, sensor = {}, {}, {}
    w = cfg.vote_prior_weight
    for cam in CAMERAS:
        bases[cam] = learning_base(feats, views, cam, cfg)
        matches[cam] = [camera_votes(feats[v][cam], bases[cam], cam, cfg) for v in test.view_id]
        sensor[cam] = sensor_masses([cm.votes for cm in matches[cam]], frame, w)
    decisions = fuse_and_decide(sensor)
    return RecognitionResult(
        views, test, truth, feats, bases, matches, sensor, decisions, cfg, Path(root)
    )
