"""Where the runs of a Monte Carlo go: this process, local processes, or a Dask cluster.

Every task carries its own seed-derived inputs (see :mod:`ffgen.rths.runs`), so the results
do not depend on where or in which order the tasks ran; they are put back in task order.

Local processes are a :class:`WorkerPool`: started once for all the runs of an evaluation
(every controller, every plant), so each worker imports ffgen once; each starts with the
run's ground motion and reference response, computed once in this process.
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor

from ffgen.errors import RTHSError
from ffgen.progress import progress as show_bar
from ffgen.rths.runs import prime_inputs, run_task, shared_inputs

__all__ = [
    "EXECUTORS",
    "WorkerPool",
    "check_executor",
    "connect_dask",
    "local_workers",
    "map_tasks",
]

EXECUTORS = ("local", "dask")
DASK_TIMEOUT_S = 5


def check_executor(executor: str, jobs) -> int:
    """The job count, after checking the executor's name and ``jobs`` (an integer >= 1).

    Parameters
    ----------
    executor : {"local", "dask"}
        Where the runs go.
    jobs : int
        Local processes, or the workers of a new Dask cluster.
    """
    if executor not in EXECUTORS:
        raise RTHSError(f"unknown executor {executor!r}; choose local or dask")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise RTHSError(f"jobs must be an integer >= 1, got {jobs!r}")
    return jobs


def local_workers(jobs: int, tasks: int | None = None) -> int:
    """Processes to start on this machine for ``jobs``: at most one per core and per task
    (``--jobs 10000`` started 18 processes and 2.2 GB for nothing).

    Parameters
    ----------
    jobs : int
        The parallelism asked for.
    tasks : int, optional
        The number of tasks to run (no more workers than tasks).
    """
    cap = os.cpu_count() or 1
    return max(1, min(jobs, cap, tasks if tasks is not None else jobs))


def connect_dask(scheduler, jobs: int):
    """A ``dask.distributed.Client`` and whether the caller owns (and closes) it.

    Parameters
    ----------
    scheduler : str, cluster, Client or None
        An address (``tcp://host:8786``), a cluster object or a Client; None: a new local
        cluster of ``jobs`` worker processes.
    jobs : int
        Workers of a new local cluster.

    Returns
    -------
    client, owned : Client, bool
    """
    try:
        from dask.distributed import Client, LocalCluster  # optional extra "distributed"
    except ImportError:
        raise RTHSError(
            "the dask executor needs dask.distributed: pip install 'ffgen[distributed]'"
        ) from None
    if scheduler is None:
        cluster = LocalCluster(
            n_workers=local_workers(jobs), threads_per_worker=1, dashboard_address=None
        )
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


def _start_worker(started, primes) -> None:
    """A worker's start: record its process id, take the run's shared inputs."""
    started.put(os.getpid())
    for setup, ag, xr in primes:
        prime_inputs(setup, ag, xr)


class WorkerPool:
    """Local worker processes for the runs of one evaluation, started once.

    Processes are spawned (no fork of a process that may hold BLAS or Dask threads), at most
    ``jobs`` of them; each imports ffgen once and starts with ``setups``' ground motion and
    reference response, computed here. Use it as a context manager; after it closes,
    :attr:`worker_pids` lists the process id of every worker that started.

    Parameters
    ----------
    jobs : int
        Worker processes (at most).
    setups : sequence of Setup
        The settings whose shared inputs (:func:`ffgen.rths.runs.shared_inputs`) the
        workers start with.
    """

    def __init__(self, jobs: int, setups=()):
        context = multiprocessing.get_context("spawn")
        self._started = context.SimpleQueue()
        primes = tuple((setup, *shared_inputs(setup)) for setup in setups)
        self._pool = ProcessPoolExecutor(
            max_workers=jobs,
            mp_context=context,
            initializer=_start_worker,
            initargs=(self._started, primes),
        )
        self.worker_pids: list = []

    def map(self, tasks: list, progress: bool = False) -> list:
        """``[run_task(t) for t in tasks]`` on the workers, in task order.

        Parameters
        ----------
        tasks : list of Task
            The runs.
        progress : bool
            A progress bar on stderr.
        """
        bar = {"total": len(tasks), "desc": "rths runs", "enabled": progress, "unit": "run"}
        futures = [self._pool.submit(run_task, task) for task in tasks]
        return [future.result() for future in show_bar(futures, **bar)]

    def close(self) -> None:
        """Stop the workers (after their tasks) and collect their process ids."""
        self._pool.shutdown(wait=True)
        while not self._started.empty():
            self.worker_pids.append(self._started.get())

    def __enter__(self) -> WorkerPool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def map_tasks(
    tasks: list, executor: str = "local", jobs: int = 1, client=None, progress: bool = False
) -> list:
    """``[run_task(t) for t in tasks]``, in task order, on the chosen executor.

    Parameters
    ----------
    tasks : list of Task
        The runs (of every controller: local workers start once for all of them).
    executor : {"local", "dask"}
        Local processes or a Dask cluster.
    jobs : int
        Local processes (1: this process).
    client : dask.distributed.Client, optional
        The Dask client (``executor="dask"``).
    progress : bool
        A progress bar (tqdm) on stderr.
    """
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
    setups = {task.setup.key(): task.setup for task in tasks}
    with WorkerPool(local_workers(jobs, len(tasks)), setups.values()) as pool:
        return pool.map(tasks, progress)
