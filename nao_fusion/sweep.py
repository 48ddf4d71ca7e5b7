"""``nao-fusion sweep``: a grid of chapter-3 fusion settings, computed on Dask, written to a folder.

The grid (:mod:`nao_fusion.studies.sweep`) crosses ε × colour space × rule × camera set ×
rule base × condition; its tasks run on :mod:`nao_fusion.data.engine` — a local Dask cluster
of one process per core by default, ``workers`` processes, or an existing cluster at
``scheduler``. The observations are loaded and precomputed once, here, and sent to every
worker; every interval is seeded from its configuration, so the outputs are byte-identical
whatever the number of workers or the cluster. :func:`run_sweep` writes into ``out``:

* ``sweep.parquet`` — the tidy table, one row per configuration, split and metric, with its
  95 % bootstrap interval (:data:`nao_fusion.studies.sweep.COLUMNS`);
* ``sweep_summary.csv`` — per rule base, space, camera set and rule: the ε chosen on the
  calibration split and its test rate (:func:`nao_fusion.studies.sweep.summarise`);
* ``sweep_heatmap.png`` and ``.svg`` — the test recognition rate over ε
  (:func:`nao_fusion.plotting.sweep.plot_sweep_heatmap`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import matplotlib as mpl

from nao_fusion.data import engine
from nao_fusion.studies import fusion_settings, sweep
from nao_fusion.studies.colour_observations import load_observations

__all__ = ["SweepError", "SweepOutputs", "run_sweep", "write_outputs"]


class SweepError(ValueError):
    """The sweep cannot run as asked (the message says why)."""


@dataclass(frozen=True)
class SweepOutputs:
    """What :func:`run_sweep` wrote, and how much it computed."""

    parquet: Path
    summary: Path
    figures: tuple[Path, ...]
    n_configurations: int
    n_tasks: int
    seconds: float


def _out_dir(out) -> Path:
    if out is None:
        raise SweepError("out: a directory is required (--out DIR)")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise SweepError(f"out: {out} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    return out


def write_outputs(table, summary, out: Path) -> tuple[Path, Path, tuple[Path, ...]]:
    """Write the sweep's files into ``out`` (module docstring), byte-deterministically."""
    import matplotlib.pyplot as plt
    import pyarrow as pa
    import pyarrow.parquet as pq

    from nao_fusion.plotting.style import use_style
    from nao_fusion.plotting.sweep import plot_sweep_heatmap

    out = Path(out)
    parquet = out / "sweep.parquet"
    pq.write_table(pa.Table.from_pandas(table, preserve_index=False), parquet, compression="zstd")
    csv = out / "sweep_summary.csv"
    summary.to_csv(csv, index=False, float_format="%.6g", lineterminator="\n")
    with mpl.rc_context():
        use_style()
        fig = plot_sweep_heatmap(table, chosen=summary)
        figures = (out / "sweep_heatmap.png", out / "sweep_heatmap.svg")
        fig.savefig(figures[0], metadata={"Software": None}, bbox_inches="tight")
        fig.savefig(figures[1], metadata={"Date": None, "Creator": None}, bbox_inches="tight")
        plt.close(fig)
    return parquet, csv, figures


def run_sweep(
    out,
    *,
    quick: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    grid: sweep.SweepGrid | None = None,
    dataset: str | None = None,
    progress: bool = True,
    client=None,
) -> SweepOutputs:
    """Run the sweep and write its outputs into ``out``.

    Parameters
    ----------
    out : path
        Output directory (created if needed).
    quick : bool
        :func:`~nao_fusion.studies.sweep.quick_grid` on ``balls_quick`` (default: the full grid
        on ``balls``).
    workers : int, optional
        Processes of the local Dask cluster (default one per core; 1: in this process).
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://HOST:PORT``) instead of a local cluster.
    grid : SweepGrid, optional
        Another grid.
    dataset : str, optional
        Another balls dataset.
    progress : bool
        A progress bar over the tasks.
    client : distributed.Client, optional
        An open client to run on (``workers`` and ``scheduler`` are then ignored).

    Raises
    ------
    SweepError
        ``out`` is not a directory, or ``workers`` and ``scheduler`` are both given.
    nao_fusion.data.engine.EngineError
        The scheduler is unreachable, or a task failed.
    """
    if workers is not None and scheduler is not None:
        raise SweepError(
            "workers, scheduler: give one or the other (a cluster sets its own workers)"
        )
    engine.check_workers(workers)
    engine.check_scheduler(scheduler)
    out = _out_dir(out)
    grid = grid or (sweep.quick_grid() if quick else sweep.full_grid())
    began = time.perf_counter()
    obs = load_observations(dataset or ("balls_quick" if quick else "balls"), spaces=grid.spaces)
    data = fusion_settings.prepare(obs, spaces=grid.spaces, rule_bases=grid.rule_bases)
    missing = sorted({c for s in grid.camera_sets for c in s} - set(data.cameras))
    if missing:
        raise SweepError(f"grid: camera(s) {missing} not in the data (have {data.cameras})")
    tasks = sweep.sweep_tasks(grid)
    parts = engine.map_tasks(
        sweep.run_task,
        tasks,
        shared=data,
        workers=workers,
        scheduler=scheduler,
        progress=progress,
        desc="sweep",
        unit="task",
        client=client,
    )
    table = sweep.tidy(parts)
    summary = sweep.summarise(table)
    parquet, csv, figures = write_outputs(table, summary, out)
    n_conf = len(table) // (len(fusion_settings.METRICS) * 2)  # two splits per configuration
    return SweepOutputs(parquet, csv, figures, n_conf, len(tasks), time.perf_counter() - began)
