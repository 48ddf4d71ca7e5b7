"""Chapter 3, "On the Choice for the Number of Sources": does each extra camera help?

Thesis §3.3.3 argues that more sources give better decisions and §3.4.2 (Tables 3.11–3.14)
compares two and three cameras. The protocols here put that to the test on one trials table
(:func:`nao_fusion.studies.colour_fusion.compare_camera_sets`): the recognition rate of every
camera subset (:func:`source_count_rates`), the paired gain of adding one camera to a subset
(:func:`add_one_camera`), and a control the thesis does not have — a **decoy** camera that
sees another ball (:func:`decoy_camera`), fused with and without Shafer discounting
(:func:`decoy_control`), to show what discounting protects against.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from nao_fusion.evaluation import tables
from nao_fusion.studies.colour_fusion import (
    correct_table,
    fuse,
    paired_difference,
    set_label,
)
from nao_fusion.studies.colour_observations import (
    SPACE_COLUMNS,
    SPLITS,
    check_observations,
    discount_reliability,
)

__all__ = [
    "add_one_camera",
    "decoy_camera",
    "decoy_control",
    "discounting_trials",
    "source_count_rates",
]


def _method(cameras: Sequence[str], rule: str) -> str:
    # a single camera is its own decision column; a set fused by a rule is "<set>/<rule>"
    return cameras[0] if len(cameras) == 1 else f"{set_label(cameras)}/{rule}"


def _check_sets(camera_sets) -> list[list[str]]:
    sets = [list(s) for s in camera_sets]
    if not sets or any(len(s) < 2 for s in sets):
        raise ValueError(f"camera_sets: expected sets of at least two cameras, got {sets}")
    return sets


def source_count_rates(
    trials: pd.DataFrame,
    camera_sets: Sequence[Sequence[str]],
    rules: Sequence[str],
    *,
    n_boot: int = 2000,
    seed: int = 0,
    ci: float = 0.95,
) -> pd.DataFrame:
    """Overall recognition rate of every single camera and every fused camera set.

    Parameters
    ----------
    trials : DataFrame
        From :func:`~nao_fusion.studies.colour_fusion.compare_camera_sets` over
        ``camera_sets`` with (at least) ``rules``.
    camera_sets : sequence of sequence of str
        The fused sets, e.g. ``[("nao", "ip"), ("nao", "ip", "webcam"), ...]``; the single
        cameras are the cameras of these sets, in order of first appearance.
    rules : sequence of str
        Combination rules.
    n_boot, seed, ci
        Bootstrap resamples over trials (one resample for every method), seed, level.

    Returns
    -------
    DataFrame
        One row per method: ``n_sources``, ``cameras`` (set label), ``rule`` (``"(alone)"``
        for a single camera), ``rate``, ``ci_low``, ``ci_high``, ``n``.
    """
    sets = _check_sets(camera_sets)
    singles = list(dict.fromkeys(c for s in sets for c in s))
    rules = list(rules)
    rows = [(1, c, "(alone)", c) for c in singles]
    rows += [(len(s), set_label(s), r, _method(s, r)) for s in sets for r in rules]
    table = tables.rate_table(
        correct_table(trials, [m for *_, m in rows]), n_boot=n_boot, seed=seed, level=ci
    )
    meta = pd.DataFrame(rows, columns=["n_sources", "cameras", "rule", "method"])
    out = meta.merge(table.drop(columns="class"), on="method", validate="one_to_one")
    return out[["n_sources", "cameras", "rule", "rate", "ci_low", "ci_high", "n"]]


def add_one_camera(
    trials: pd.DataFrame,
    camera_sets: Sequence[Sequence[str]],
    rule: str = "dempster",
    *,
    n_boot: int = 2000,
    seed: int = 0,
    ci: float = 0.95,
) -> pd.DataFrame:
    """Paired gain of adding one camera: rate(set) − rate(set without that camera).

    For every fused set of ``camera_sets`` (largest first) and every camera of it (last
    first), the difference to the same set without that camera — a fused subset of
    ``camera_sets`` or a single camera — when that subset's decisions are in ``trials``.

    Parameters
    ----------
    trials : DataFrame
        From :func:`~nao_fusion.studies.colour_fusion.compare_camera_sets`.
    camera_sets : sequence of sequence of str
        The fused sets of ``trials``.
    rule : str
        Combination rule of the fused decisions compared.
    n_boot, seed, ci
        As in :func:`~nao_fusion.studies.colour_fusion.paired_difference` (same seed for
        every difference).

    Returns
    -------
    DataFrame
        One row per (set, added camera): ``label`` (``"nao+ip + webcam"``), ``before``,
        ``added``, ``after`` (set labels), ``value``, ``ci_low``, ``ci_high``, ``n``,
        ``rate_a`` (after), ``rate_b`` (before).
    """
    sets = _check_sets(camera_sets)
    rows = []
    for after in sorted(sets, key=len, reverse=True):
        for added in reversed(after):
            before = [c for c in after if c != added]
            if _method(before, rule) not in trials.columns:
                continue
            d = paired_difference(
                trials, _method(after, rule), _method(before, rule), n_boot=n_boot, seed=seed, ci=ci
            )
            b, a = set_label(before), set_label(after)
            rows.append({"label": f"{b} + {added}", "before": b, "added": added, "after": a, **d})
    if not rows:
        raise ValueError("camera_sets: no set whose one-camera-less subset is in trials")
    return pd.DataFrame(rows)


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
    check_observations(obs)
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


def discounting_trials(
    obs: pd.DataFrame,
    camera_sets: Sequence[Sequence[str]],
    space: str,
    eps: float,
    *,
    rule: str = "dempster",
    reliability: pd.Series | dict | None = None,
    split: str = "test",
) -> pd.DataFrame:
    """Decisions of each camera set fused by ``rule`` with and without discounting.

    Parameters
    ----------
    obs : DataFrame
        Observations with ``y_<space>``.
    camera_sets : sequence of sequence of str
        Sets to fuse.
    space, eps, split
        As in :func:`~nao_fusion.studies.colour_fusion.fuse`.
    rule : str
        Combination rule.
    reliability : Series or dict, optional
        Discounting reliabilities; default
        :func:`~nao_fusion.studies.colour_observations.discount_reliability` (calibration split).
        "Not discounted" is reliability 1 for every camera.

    Returns
    -------
    DataFrame
        One row per trial: ``trial``, ``truth`` (colour index), and per set the decision
        columns ``"<set> disc"`` and ``"<set> raw"``.
    """
    sets = _check_sets(camera_sets)
    if reliability is None:
        reliability = discount_reliability(obs, space, eps)
    reliability = pd.Series(reliability, dtype=float)
    variants = (("disc", reliability), ("raw", pd.Series(1.0, index=reliability.index)))
    out = None
    for cams in sets:
        for tag, rel in variants:
            t = fuse(obs, cams, space, eps, rules=[rule], reliability=rel, split=split)
            t = t[["trial", "truth", rule]].rename(columns={rule: f"{set_label(cams)} {tag}"})
            out = t if out is None else out.merge(t, on=["trial", "truth"], validate="one_to_one")
    return out


def decoy_control(
    obs: pd.DataFrame,
    space: str,
    eps: float,
    camera_sets: Sequence[Sequence[str]],
    comparisons: Sequence[tuple[str, str]],
    *,
    rule: str = "dempster",
    n_boot: int = 2000,
    seed: int = 0,
    ci: float = 0.95,
) -> dict[str, pd.DataFrame]:
    """A camera set with a decoy, fused with and without discounting: rates and differences.

    Parameters
    ----------
    obs : DataFrame
        Observations with ``y_<space>`` that include the decoy (:func:`decoy_camera`).
    space, eps
        Colour space and threshold ε.
    camera_sets : sequence of sequence of str
        Sets to fuse, e.g. ``[("nao", "ip", "decoy"), ("nao", "ip", "webcam"), ("nao", "ip")]``.
    comparisons : sequence of (str, str)
        Pairs of columns of :func:`discounting_trials` (``"nao+ip+decoy disc"``,
        ``"nao+ip disc"``) whose paired difference (first − second) is wanted.
    rule : str
        Combination rule.
    n_boot, seed, ci
        As in :func:`~nao_fusion.studies.colour_fusion.paired_difference`.

    Returns
    -------
    dict of DataFrame
        ``"rates"``: ``cameras`` (set label), ``discounting`` (``"discounted"`` /
        ``"not discounted"``), ``rate``; ``"differences"``: ``label`` (``"a − b"``),
        ``value``, ``ci_low``, ``ci_high``, ``n``, ``rate_a``, ``rate_b``;
        ``"reliability"``: the calibration reliability of every camera (a Series), the
        decoy's included.
    """
    reliability = discount_reliability(obs, space, eps)
    trials = discounting_trials(obs, camera_sets, space, eps, rule=rule, reliability=reliability)
    rates = []
    for cams in _check_sets(camera_sets):
        for tag, name in (("disc", "discounted"), ("raw", "not discounted")):
            column = f"{set_label(cams)} {tag}"
            ok = correct_table(trials, [column])[column].to_numpy()
            rates.append(
                {
                    "cameras": set_label(cams),
                    "discounting": name,
                    "rate": float(ok.mean()),
                }
            )
    diffs = []
    for a, b in comparisons:
        d = paired_difference(trials, a, b, n_boot=n_boot, seed=seed, ci=ci)
        diffs.append({"label": f"{a} − {b}", **d})
    return {
        "rates": pd.DataFrame(rates),
        "differences": pd.DataFrame(diffs),
        "reliability": reliability,
    }
