"""Peak memory of every combination rule on 10⁶ two-source pairs of 9 focal sets each.

Target (docs/design.md §6.2): 10⁶ Dempster pairs of 9 focal sets each stay under 1.5 GB of
peak resident memory. The sources are two batches of ``n`` mass functions on the 9-colour
frame, each with 9 distinct non-empty focal sets (a fixed set of 9 masks XOR-ed with a random
mask per row) and Dirichlet(1, …, 1) masses: 81 products per pair, far more than the thesis
workload (2–3 focal sets per camera), so that the temporaries and the result are large.

Each rule runs in a fresh process, which reports its peak resident set size
(``getrusage(RUSAGE_SELF).ru_maxrss``: the whole process — Python, numpy, the two inputs, the
temporaries and the result). ``inputs_mb`` is the size of the two input batches, ``result_mb``
the size of the combined batch, ``peak / (inputs + result)`` how much the combination needs
beyond its unavoidable arrays. The target, Dempster's only, is in its row. Most rows are
dogmatic (no mass on Ω), which the cautious rules refuse: they run with
``on_dogmatic="discount"``, the discount included in what they measure.
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import time

import numpy as np
import pandas as pd

from nao_fusion.core.belief import RULES, Frame, MassFunction, combine

COLOURS = ("blue", "purple", "pink", "red", "brown", "orange", "yellow", "green", "cyan")
TARGET_GB = 1.5
N_FULL, N_QUICK = 1_000_000, 100_000


def sources(n: int, seed: int = 0) -> list[MassFunction]:
    """Two batches of ``n`` mass functions, 9 distinct non-empty focal sets per row."""
    frame = Frame(COLOURS)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(2):
        base = rng.choice(np.arange(1, 512, dtype=np.uint32), 9, replace=False)
        allowed = np.setdiff1d(np.arange(512, dtype=np.uint32), base)  # r ∉ base: no empty set
        focal = base[None, :] ^ rng.choice(allowed, n)[:, None]
        out.append(MassFunction(frame, focal.astype(np.uint32), rng.dirichlet(np.ones(9), n)))
    return out


def _measure(rule: str, n: int) -> dict:
    """Combine in this process; its peak RSS and the sizes (run by a fresh process)."""
    a, b = sources(n)
    inputs = sum(x.focal.nbytes + x.mass.nbytes for x in (a, b))
    options = {
        "dempster": {"on_total_conflict": "vacuous"},
        # the sources are dogmatic (m(Ω) = 0) in most rows: the cautious rules discount them
        # first, as belief.combine offers, and that discount is part of what is measured
        "cautious": {"on_dogmatic": "discount"},
        "normalized_cautious": {"on_dogmatic": "discount"},
    }.get(rule, {})
    t0 = time.perf_counter()
    out = combine([a, b], rule=rule, **options)
    seconds = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: kilobytes
    return {
        "rule": rule,
        "n": n,
        "seconds": seconds,
        "peak_gb": peak / 1e9,
        "inputs_mb": inputs / 1e6,
        "result_mb": (out.focal.nbytes + out.mass.nbytes) / 1e6,
        "result_width": out.n_focal,
    }


def main(quick: bool = False) -> pd.DataFrame:
    n = N_QUICK if quick else N_FULL
    rows = []
    for rule in RULES:
        proc = subprocess.run(
            [sys.executable, __file__, rule, str(n)],
            capture_output=True,
            text=True,
            check=True,
        )
        rows.append(json.loads(proc.stdout.strip().splitlines()[-1]))
    table = pd.DataFrame(rows)
    table["peak / (inputs + result)"] = (
        table["peak_gb"] * 1e3 / (table["inputs_mb"] + table["result_mb"])
    ).round(2)
    # the target is Dempster's (docs/design.md §6.2); the other rules are reported beside it
    targeted = (table["rule"] == "dempster") & (n == N_FULL)
    table["target_gb"] = np.where(targeted, TARGET_GB, np.nan)
    table["meets"] = [
        bool(p < TARGET_GB) if t else None for p, t in zip(table["peak_gb"], targeted, strict=True)
    ]
    return table.round({"seconds": 2, "peak_gb": 3, "inputs_mb": 1, "result_mb": 1})


if __name__ == "__main__":
    if len(sys.argv) == 3:  # one measurement, in this fresh process
        print(json.dumps(_measure(sys.argv[1], int(sys.argv[2]))))
    else:
        print(main(quick="--quick" in sys.argv).to_string(index=False))
