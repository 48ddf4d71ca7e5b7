"""Batched Dempster–Shafer combination: nao_fusion.core.belief against pyds and evtools-dst.

The thesis workload (docs/design.md §4.6): on the 9-colour frame each camera's mass function has a
singleton {k}, an adjacent pair {k, k±1} (the colour scale is a circle) and Ω, with random
masses; we combine 2 or 3 cameras per pixel / trial. Ours runs on a batch of ``n`` pixels
in one call; the peers (pure-Python dict loops) are timed on a smaller sample of the same
masses and reported per item. ``speedup`` = peer time per item / our time per item.
``max_abs_diff`` compares our result with the peer's on the peer sample.

Florea's rule exists in neither peer; its baseline is what a pyds user would write: pyds's
unnormalised conjunctive and its disjunctive combination, mixed with the rational weights
in Python.
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd

from nao_fusion.core.belief import Frame, MassFunction, combine, florea_weights

COLOURS = ("blue", "purple", "pink", "red", "brown", "orange", "yellow", "green", "cyan")


def thesis_workload(n: int, rng: np.random.Generator, frame: Frame) -> MassFunction:
    """n random sparse colour masses: {k}, {k, k±1} and Ω with Dirichlet(1, 1, 1) masses."""
    k = rng.integers(0, frame.n, n)
    j = (k + rng.choice([-1, 1], n)) % frame.n
    focal = np.stack([1 << k, (1 << k) | (1 << j), np.full(n, frame.omega)], axis=-1)
    return MassFunction(frame, focal.astype(np.uint32), rng.dirichlet(np.ones(3), n))


def _best_time(fn, repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _dicts(m: MassFunction, count: int) -> list[dict]:
    return [m[i].to_dict() for i in range(count)]


def _max_diff(ours: MassFunction, theirs: list[dict]) -> float:
    worst = 0.0
    for i, d in enumerate(theirs):
        mine = ours[i].to_dict()
        for key in set(mine) | set(d):
            worst = max(worst, abs(mine.get(key, 0.0) - d.get(key, 0.0)))
    return worst


# -- peers ----------------------------------------------------------------------------------


def _pyds_dempster(sources: list[list]) -> list[dict]:
    out = []
    for ms in zip(*sources, strict=True):
        out.append(ms[0].combine_conjunctive(list(ms[1:])))
    return out


def _pyds_florea(sources: list[list]) -> list[dict]:
    out = []
    for ms in zip(*sources, strict=True):
        conj = ms[0].combine_conjunctive(list(ms[1:]), normalization=False)
        disj = ms[0].combine_disjunctive(list(ms[1:]))
        k = conj[frozenset()]
        alpha, beta = florea_weights(k)
        res: dict = {}
        for a, v in conj.items():
            if a:
                res[a] = res.get(a, 0.0) + beta * v
        for a, v in disj.items():
            res[a] = res.get(a, 0.0) + alpha * v
        out.append(res)
    return out


def _evtools_dempster(sources: list[list]) -> list:
    from evtools.combinations import dempster

    out = []
    for ms in zip(*sources, strict=True):
        acc = ms[0]
        for m in ms[1:]:
            acc = dempster(acc, m)
        out.append(acc)
    return out


def main(quick: bool = False) -> pd.DataFrame:
    """Time ours and the peers; return one row per (case, peer)."""
    import pyds
    from evtools.dsvector import DSVector

    n = 100_000 if quick else 1_000_000
    n_peer = 300 if quick else 2_000
    repeat = 2 if quick else 3
    rng = np.random.default_rng(2017)
    frame = Frame(COLOURS)
    cams = [thesis_workload(n, rng, frame) for _ in range(3)]
    sample = [_dicts(c, n_peer) for c in cams]
    ours_sample = [c[:n_peer] for c in cams]
    pyds_src = [[pyds.MassFunction(d) for d in s] for s in sample]
    ev_src = [[DSVector.from_sparse(list(COLOURS), d) for d in s] for s in sample]

    rows = []
    cases = [
        ("dempster, 2 cameras", "dempster", 2),
        ("dempster, 3 cameras", "dempster", 3),
        ("florea, 3 cameras", "florea", 3),
    ]
    for label, rule, s in cases:
        t_ours = _best_time(lambda rule=rule, s=s: combine(cams[:s], rule=rule), repeat) / n
        ours_small = combine(ours_sample[:s], rule=rule)
        peers = []
        if rule == "dempster":
            peers.append(("pyds", _pyds_dempster, pyds_src))
            peers.append(("evtools", _evtools_dempster, ev_src))
        else:
            peers.append(("pyds (conj + disj in Python)", _pyds_florea, pyds_src))
        for name, fn, src in peers:
            result = None

            def run(fn=fn, src=src, s=s):
                nonlocal result
                result = fn(src[:s])

            t_peer = _best_time(run, repeat) / n_peer
            if name == "evtools":
                theirs = [dict(v.sparse) for v in result]
            else:
                theirs = [{frozenset(k): v for k, v in r.items()} for r in result]
            rows.append(
                {
                    "case": label,
                    "n_ours": n,
                    "ours_us_per_item": t_ours * 1e6,
                    "ours_items_per_s": 1.0 / t_ours,
                    "peer": name,
                    "n_peer": n_peer,
                    "peer_us_per_item": t_peer * 1e6,
                    "speedup": t_peer / t_ours,
                    "max_abs_diff": _max_diff(ours_small, theirs),
                }
            )
    table = pd.DataFrame(rows)
    return table.round(
        {"ours_us_per_item": 3, "ours_items_per_s": 0, "peer_us_per_item": 2, "speedup": 1}
    )


if __name__ == "__main__":
    pd.set_option("display.width", 160)
    print(main(quick=False).to_string(index=False))
