"""Where the runs of a Monte Carlo go: this process, local processes, or a Dask cluster.

Every task carries its own seed-derived inputs (see :mod:`ffgen.rths.runs`), so the results
do not depend on where or in which order the tasks ran; they are put back in task order.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

from ffgen.errors import RTHSError
from ffgen.progress import progress as show_bar
from ffgen.rths.runs import run_task

__all__ = ["EXECUTORS", "check_executor", "connect_dask", "map_tasks"]

EXECUTORS = ("local", "dask")
DASK_TIMEOUT_S = 5


def check_executor(executor: str, jobs) -> int:
    """The job count, after checking the executor's name and ``jobs`` (an integer >= 1)."""
    if executor not in EXECUTORS:
        raise RTHSError(f"unknown executor {executor!r}; choose local or dask")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise RTHSError(f"jobs must be an integer >= 1, got {jobs!r}")
    return jobs


def connect_dask(scheduler, jobs: int):
    """A ``dask.distributed.Client``: to ``scheduler`` (an address, a cluster object or a
    Client), or to a new local cluster of ``jobs`` worker processes when it is None.
    Returns ``(client, owned)``; ``owned`` clients are closed by the caller."""
    try:
        from dask.distributed import Client, LocalCluster  # optional extra "distributed"
    except ImportError:
        raise RTHSError(
            "the dask executor needs dask.distributed: pip install 'ffgen[distributed]'"
        ) from None
    if scheduler is None:
        cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, dashboard_address=None)
        return Client(cluster), True
    if isinstance(scheduler, Client):
        return scheduler, False
    address = getattr(scheduler, "scheduler_address", scheduler)
    if not isinstance(address, str) or not address.strip():
        raise RTHSError(
            f"Dask scheduler must be an address such as tcp://host:8786, got {scheduler!r}"
        )
    try:
        return Client(address, timeout=DASK_TIMEOUT_S), True
    except (OSError, TimeoutError, ValueError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise RTHSError(
            f"cannot reach the Dask scheduler at {address!r} within {DASK_TIMEOUT_S} s ({reason})"
        ) from None


def map_tasks(
    tasks: list, executor: str = "local", jobs: int = 1, client=None, progress: bool = False
) -> list:
    """``[run_task(t) for t in tasks]``, in task order, on the chosen executor."""
    if not tasks:
        return []
    bar = {"total": len(tasks), "desc": "rths runs", "enabled": progress, "unit": "run"}
    if executor == "dask":
        from dask.distributed import as_completed  # optional extra: only this executor

        futures = client.map(run_task, tasks, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        out = [None] * len(tasks)
        for future in show_bar(as_completed(futures), **bar):
            out[index[future.key]] = future.result()
        return out
    if jobs == 1:
        return [run_task(task) for task in show_bar(tasks, **bar)]
    # spawn: no fork of a process that may hold BLAS or Dask threads
    with ProcessPoolExecutor(
        max_workers=jobs, mp_context=multiprocessing.get_context("spawn")
    ) as pool:
        futures = [pool.submit(run_task, task) for task in tasks]
        return [future.result() for future in show_bar(futures, **bar)]
