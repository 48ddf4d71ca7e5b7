"""The compute engine: tasks on Dask (``dask.distributed``), on this machine or on a cluster.

Dataset builds (:func:`nao_fusion.data.registry.run_jobs`: rendering scenes) and parameter
sweeps (``nao-fusion sweep``) map one function over many independent items. :func:`map_tasks`
runs them

* in this process, when one worker is asked and no scheduler is given (tests, debugging);
* on a ``distributed.LocalCluster`` of ``workers`` processes (one thread each; default one per
  core), started for the call and closed after it;
* on an existing Dask cluster, when ``scheduler`` is its address (``tcp://HOST:PORT``): its
  workers must have this package installed and see the same data directory.

Results come back **in the order of the items**, whatever the number of workers or the order
in which they finish, and every item must carry its own seeds (a dataset's scene seeds, a
sweep configuration's bootstrap seed), so the results do not depend on where they ran. A
task that raises stops the map with :class:`EngineError` naming the item. Progress is a tqdm
bar over finished tasks (:func:`nao_fusion.config.progress_enabled`).

Why Dask (docs/design.md §4.26): a process pool cannot grow past one machine; a Dask
scheduler runs the same tasks on one machine or on many, with the same interface.
"""

from __future__ import annotations

import contextlib
import contextvars
import logging
import os
from collections.abc import Callable, Iterable, Iterator
from typing import Any

from nao_fusion import config
from nao_fusion.core.scalars import is_whole_number

__all__ = [
    "EngineError",
    "check_scheduler",
    "check_workers",
    "cluster_client",
    "current_scheduler",
    "map_tasks",
    "using_scheduler",
]


class EngineError(RuntimeError):
    """The engine cannot run the tasks as asked, or a task failed (the message says which)."""


_SCHEDULER: contextvars.ContextVar[str | None] = contextvars.ContextVar(
    "nao_fusion_scheduler", default=None
)


def check_workers(workers) -> int | None:
    """``workers`` if it is None or a positive integer, else a ValueError naming it."""
    if workers is None:
        return None
    if not is_whole_number(workers) or workers < 1:
        raise ValueError(
            f"workers: expected a positive number of processes or None, got {workers!r}"
        )
    return workers


def check_scheduler(scheduler) -> str | None:
    """``scheduler`` if it is None or a Dask address ``tcp://HOST:PORT``, else a ValueError."""
    if scheduler is None:
        return None
    if (
        not isinstance(scheduler, str)
        or "://" not in scheduler
        or ":" not in scheduler.split("://", 1)[1]
    ):
        raise ValueError(
            f"scheduler: expected a Dask scheduler address such as tcp://127.0.0.1:8786, "
            f"got {scheduler!r}"
        )
    return scheduler


@contextlib.contextmanager
def using_scheduler(scheduler: str | None) -> Iterator[None]:
    """Within the block, :func:`map_tasks` calls without their own ``scheduler`` use this one.

    How ``nao-fusion data build NAME --scheduler ADDRESS`` reaches the dataset generators
    without changing their signature.
    """
    token = _SCHEDULER.set(check_scheduler(scheduler))
    try:
        yield
    finally:
        _SCHEDULER.reset(token)


def current_scheduler() -> str | None:
    """The scheduler set by :func:`using_scheduler` (None: a local cluster)."""
    return _SCHEDULER.get()


@contextlib.contextmanager
def cluster_client(
    *, workers: int | None = None, scheduler: str | None = None, timeout: float = 10.0
):
    """A ``distributed.Client``: to ``scheduler``, or to a fresh local cluster of ``workers``.

    The local cluster listens on 127.0.0.1 only (its dashboard port is any free one), one thread per worker
    process, and is closed when the block ends; ``timeout`` (s) bounds the connection to
    ``scheduler``.

    Raises
    ------
    EngineError
        The scheduler cannot be reached.
    """
    from distributed import Client, LocalCluster

    workers = check_workers(workers)
    scheduler = check_scheduler(scheduler)
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=f"{timeout}s")
        except (OSError, TimeoutError) as error:
            raise EngineError(
                f"scheduler: cannot reach the Dask scheduler at {scheduler} ({error})"
            ) from None
        with client:
            yield client
        return
    n = workers or os.cpu_count() or 1
    with _worker_environment():
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=":0",  # any free port: two clusters never fight over 8787
            silence_logs=logging.CRITICAL,  # a failed task is reported once, by map_tasks
        )
    with cluster, Client(cluster) as client:
        yield client


#: Variables of Dask's ``distributed.nanny.pre-spawn-environ`` that a local cluster's workers
#: start without (None unsets one). ``MALLOC_TRIM_THRESHOLD_=65536`` makes glibc hand freed
#: memory back to the system at once; our tasks allocate and free whole images, which it then
#: maps again page by page: measuring the white-balanced observations of ``balls`` on two
#: workers took 25 and 29 s of system CPU with it, 6 and 5 s without (docs/design.md §4.53).
WORKER_ENVIRONMENT = {"MALLOC_TRIM_THRESHOLD_": None}


@contextlib.contextmanager
def _worker_environment() -> Iterator[None]:
    """Start workers with :data:`WORKER_ENVIRONMENT`, and leave this process's environment as
    it was: the nanny writes its pre-spawn variables into ``os.environ`` for good, whence
    every process started afterwards (a notebook's kernel, a later cluster) would inherit them.
    """
    import dask

    saved = dict(os.environ)
    settings = {
        f"distributed.nanny.pre-spawn-environ.{name}": value
        for name, value in WORKER_ENVIRONMENT.items()
    }
    try:
        with dask.config.set(settings):
            yield
    finally:
        for name in set(os.environ) - set(saved):
            del os.environ[name]
        for name, value in saved.items():
            if os.environ.get(name) != value:
                os.environ[name] = value


def map_tasks(
    func: Callable,
    items: Iterable,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    shared: Any = None,
    progress: bool = False,
    desc: str = "tasks",
    unit: str = "task",
    client=None,
) -> list:
    """``[func(item) for item in items]`` (or ``func(shared, item)``), in order, on Dask.

    Parameters
    ----------
    func : callable
        A module-level (picklable) function of one item, or of ``(shared, item)``.
    items : iterable
        Picklable items, each carrying its own seeds.
    workers : int or None
        Worker processes of the local cluster (None: one per core; 1 without a scheduler:
        in this process, no cluster).
    scheduler : str or None
        Address of an existing Dask scheduler (default: :func:`current_scheduler`, else a
        local cluster).
    shared : object, optional
        One object every task needs (e.g. precomputed observations): sent once to every
        worker, passed as the first argument.
    progress : bool
        A tqdm bar labelled ``desc``, counting ``unit``.
    client : distributed.Client, optional
        An open client to use (e.g. from :func:`cluster_client`, kept for several maps);
        ``workers`` and ``scheduler`` are then ignored.

    Returns
    -------
    list
        The results, in the order of ``items``.

    Raises
    ------
    EngineError
        On a cluster, a task raised (the item and the error are named), or the scheduler is
        unreachable. In this process (one worker) a task's own exception propagates as it is.
    """
    workers = check_workers(workers)
    scheduler = check_scheduler(scheduler) if scheduler is not None else current_scheduler()
    items = list(items)
    bar = None
    if progress and config.progress_enabled():
        from tqdm.auto import tqdm

        bar = tqdm(total=len(items), desc=desc, unit=unit)
    try:
        if client is not None:
            return _map_with(client, func, items, shared, bar, desc)
        if scheduler is None and workers == 1:
            results = []
            for item in items:
                results.append(_call(func, shared, item, shared is not None))
                if bar:
                    bar.update()
            return results
        return _map_on_cluster(func, items, workers, scheduler, shared, bar, desc)
    finally:
        if bar:
            bar.close()


def _call(func, shared, item, with_shared: bool):
    return func(shared, item) if with_shared else func(item)


def _map_on_cluster(func, items, workers, scheduler, shared, bar, desc) -> list:
    with cluster_client(workers=workers, scheduler=scheduler) as client:
        return _map_with(client, func, items, shared, bar, desc)


def _map_with(client, func, items, shared, bar, desc) -> list:
    from distributed import as_completed

    with_shared = shared is not None
    handle = client.scatter(shared, broadcast=True, hash=False) if with_shared else None
    futures = [client.submit(_call, func, handle, item, with_shared, pure=False) for item in items]
    index = {f.key: i for i, f in enumerate(futures)}
    for future in as_completed(futures):
        if future.status == "error":
            i = index[future.key]
            error = future.exception()
            for f in futures:
                f.cancel()
            raise EngineError(
                f"{desc}: task {i} ({items[i]!r:.200}) failed: {type(error).__name__}: {error}"
            ) from error
        if bar:
            bar.update()
    return client.gather(futures)
