"""The explorer's update and the sweep's scaling on Dask.

* **Explorer update** (target, docs/design.md §6.2: within a second on the full balls set):
  the time from a changed control to a drawn view — the computation
  (:func:`nao_fusion.studies.fusion_settings.explore`: masses, discounting, combination,
  decision, bootstrap intervals, confusion, risk–coverage, example masses) and the drawing
  (:meth:`nao_fusion.plotting.explorer.ExplorerFigure.update` of the figure the widget keeps,
  then its PNG) — for a few settings; the precomputation (:func:`prepare`) is done once. A new
  figure's drawing (:func:`~nao_fusion.plotting.explorer.view_png`) is timed beside it.
* **Sweep scaling** (target ≥ 0.8 at 2 workers on this 2-core machine): configurations per
  second of the sweep's tasks on a Dask local cluster of 1 and of 2 worker processes, the
  clusters started before the clock (their start-up is reported apart); scaling efficiency =
  (rate with 2 workers / rate with 1) / 2.
"""

from __future__ import annotations

import time

import matplotlib

matplotlib.use("Agg")
import pandas as pd

from nao_fusion.data import engine
from nao_fusion.plotting import explorer
from nao_fusion.plotting.style import use_style
from nao_fusion.studies import fusion_settings, sweep
from nao_fusion.studies.colour_observations import load_observations
from nao_fusion.studies.fusion_settings import Setting

SETTINGS = (
    Setting(("nao", "ip")),
    Setting(("nao", "ip", "webcam"), "lab", "florea", (0.1, 0.3, 0.4), tau=0.6),
    Setting(("ip", "webcam"), "hsv", "pcr6", 0.4, discount=False, rule_base="balls"),
)


def _explorer_rows(data) -> list[dict]:
    use_style()
    rows = []
    # the widget keeps one figure from its first view and updates it in place
    kept = explorer.ExplorerFigure(fusion_settings.explore(data, Setting()))
    kept.png()
    for setting in SETTINGS:
        fusion_settings.explore(data, setting)  # warm the reliability cache as a session would
        t0 = time.perf_counter()
        view = fusion_settings.explore(data, setting)
        t1 = time.perf_counter()
        kept.update(view).png()  # what the widget displays
        t2 = time.perf_counter()
        explorer.view_png(view)  # a new figure, for comparison
        t3 = time.perf_counter()
        rows.append(
            {
                "what": f"explorer update: {setting.label()[:60]}",
                "compute_s": round(t1 - t0, 3),
                "draw_s": round(t2 - t1, 3),
                "total_s": round(t2 - t0, 3),
                "draw_new_s": round(t3 - t2, 3),
                "target": "≤ 1 s",
            }
        )
    return rows


def _sweep_rate(data, tasks, n_configurations: int, workers: int) -> tuple[float, float]:
    t0 = time.perf_counter()
    with engine.cluster_client(workers=workers) as client:
        client.wait_for_workers(workers)
        started = time.perf_counter() - t0
        engine.map_tasks(sweep.run_task, tasks[:workers], shared=data, client=client)  # warm
        t1 = time.perf_counter()
        engine.map_tasks(sweep.run_task, tasks, shared=data, client=client)
        return n_configurations / (time.perf_counter() - t1), started


def main(quick: bool = False) -> pd.DataFrame:
    dataset = "balls_quick" if quick else "balls"
    data = fusion_settings.prepare(load_observations(dataset))
    rows = _explorer_rows(data)
    grid = sweep.quick_grid() if quick else sweep.full_grid()
    tasks = sweep.sweep_tasks(grid)
    tasks = tasks[: 16 if quick else 48]
    one = sweep.run_task(data, tasks[0])
    n_conf = len(tasks) * len(one) // (len(fusion_settings.METRICS) * 2)
    rate = {}
    for workers in (1, 2):
        rate[workers], started = _sweep_rate(data, tasks, n_conf, workers)
        rows.append(
            {
                "what": f"sweep on {dataset}, {len(tasks)} tasks, {workers} worker(s)",
                "configurations_per_s": round(rate[workers], 1),
                "cluster_start_s": round(started, 1),
            }
        )
    rows.append(
        {
            "what": "sweep scaling efficiency at 2 workers",
            "efficiency": round(rate[2] / rate[1] / 2, 2),
            "target": "≥ 0.8",
        }
    )
    return pd.DataFrame(rows)
