"""The batched cautious rule against Dempster's rule on the same batch, and against evtools-dst.

The thesis workload of ``bench_belief.py`` (on the 9-colour frame each camera's mass has a
singleton {k}, an adjacent pair {k, k±1} and Ω, Dirichlet masses — nondogmatic, as the
cautious rule needs): 2 or 3 cameras combined per trial, a batch of ``n`` trials in one call.
Our cautious rule (``combine(..., rule="cautious")``, docs/design.md §4.28) is timed against our
own Dempster rule on the **same** batch, interleaved, best of ``repeat`` runs each; the target is
a throughput ratio cautious / Dempster of at least 1/5. evtools-dst's ``combinations.cautious``
(pairwise, dense 2**9 vectors, one mass at a time) is timed on a sample of the same masses;
``max_abs_diff`` compares its result with ours there.
"""

from __future__ import annotations

import importlib.util
import time
from pathlib import Path

import numpy as np
import pandas as pd

from nao_fusion.core.belief import Frame, combine


def _bench_belief():
    """``bench_belief.py`` beside this file (the same workload; benchmarks/ is no package)."""
    path = Path(__file__).with_name("bench_belief.py")
    spec = importlib.util.spec_from_file_location("bench_belief", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


_WORKLOAD = _bench_belief()
COLOURS, thesis_workload = _WORKLOAD.COLOURS, _WORKLOAD.thesis_workload

#: Throughput of the cautious rule relative to Dempster's on the same batch (design.md §6.2).
TARGET_RATIO = 0.2


def _interleaved_best(fns: dict, repeat: int) -> dict[str, float]:
    """Best time of each function, the functions run in turn (load hits them alike)."""
    best = dict.fromkeys(fns, np.inf)
    for _ in range(repeat):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            best[name] = min(best[name], time.perf_counter() - t0)
    return best


def _evtools_cautious(sample: list[list[dict]]) -> list[dict]:
    from evtools.combinations import cautious
    from evtools.dsvector import DSVector

    vectors = [[DSVector.from_sparse(list(COLOURS), d) for d in s] for s in sample]
    out = []
    for ms in zip(*vectors, strict=True):
        acc = ms[0]
        for m in ms[1:]:
            acc = cautious(acc, m)
        out.append({k: v for k, v in acc.sparse.items() if abs(v) > 1e-15})
    return out


def main(quick: bool = False) -> pd.DataFrame:
    """Time cautious against Dempster (ours) and evtools; one row per camera count."""
    n = 50_000 if quick else 500_000
    n_peer = 100 if quick else 500
    repeat = 3 if quick else 5
    rng = np.random.default_rng(2008)
    frame = Frame(COLOURS)
    cams = [thesis_workload(n, rng, frame) for _ in range(3)]
    rows = []
    for s in (2, 3):
        sources = cams[:s]
        combine([c[:100] for c in sources], rule="cautious")  # warm-up
        best = _interleaved_best(
            {
                "dempster": lambda sources=sources: combine(sources, rule="dempster"),
                "cautious": lambda sources=sources: combine(sources, rule="cautious"),
                "normalized_cautious": lambda sources=sources: combine(
                    sources, rule="normalized_cautious"
                ),
            },
            repeat,
        )
        sample = [[c[i].to_dict() for i in range(n_peer)] for c in sources]
        _evtools_cautious([s[:2] for s in sample])  # warm-up (imports, first allocations)
        t0 = time.perf_counter()
        theirs = _evtools_cautious(sample)
        t_peer = (time.perf_counter() - t0) / n_peer
        ours = combine([c[:n_peer] for c in sources], rule="cautious")
        diff = 0.0
        for i, d in enumerate(theirs):
            mine = ours[i].to_dict()
            diff = max(diff, *(abs(mine.get(k, 0.0) - d.get(k, 0.0)) for k in set(mine) | set(d)))
        per = {k: v / n for k, v in best.items()}
        rows.append(
            {
                "cameras": s,
                "n": n,
                "dempster_us": per["dempster"] * 1e6,
                "cautious_us": per["cautious"] * 1e6,
                "normalized_cautious_us": per["normalized_cautious"] * 1e6,
                "ratio_vs_dempster": per["dempster"] / per["cautious"],
                "target": TARGET_RATIO,
                "meets_target": per["dempster"] / per["cautious"] >= TARGET_RATIO,
                "evtools_us": t_peer * 1e6,
                "speedup_vs_evtools": t_peer / per["cautious"],
                "max_abs_diff": diff,
            }
        )
    table = pd.DataFrame(rows)
    return table.round(
        {
            "dempster_us": 3,
            "cautious_us": 3,
            "normalized_cautious_us": 3,
            "ratio_vs_dempster": 3,
            "evtools_us": 1,
            "speedup_vs_evtools": 0,
        }
    )


if __name__ == "__main__":
    pd.set_option("display.width", 160)
    print(main(quick=False).to_string(index=False))
