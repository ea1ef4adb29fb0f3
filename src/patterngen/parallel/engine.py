"""The Dask engine of sweeps and robustness studies: one map over independent tasks.

:func:`open_engine` gives an :class:`Engine` whose :meth:`Engine.map` runs a module-level
function on every item and returns the results in the items' order:

* default: a ``distributed.LocalCluster`` on this machine with ``workers`` processes of
  one thread each (``workers=None``: ``min(4, cores)``), BLAS limited to one thread in
  every worker (``OPENBLAS_NUM_THREADS=1`` etc. at process start, and
  ``threadpoolctl.threadpool_limits(1)`` inside every task), no dashboard (its HTTP
  server on a free loopback port, so parallel runs never collide on 8787), scheduler on
  127.0.0.1; the cluster is closed, and its processes joined, when the ``with`` block ends;
* ``scheduler="tcp://host:8786"``: the same code on a running cluster (connection
  timeout ``timeout`` seconds → :class:`SchedulerError`);
* ``client=``: a ``distributed.Client`` of the caller's (left open);
* ``workers=0``, or dask.distributed not installed: serially in this process (the
  latter with a :class:`SerialFallbackWarning`).

A task that raises, or whose worker dies, never loses the others: its slot in the result
list holds a :class:`TaskFailure` with a one-line message.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass

from ..errors import MissingDependencyError, SchedulerError, SerialFallbackWarning

__all__ = ["Engine", "TaskFailure", "dask_available", "default_workers", "open_engine"]

#: Seconds to wait for a remote scheduler before giving up.
CONNECT_TIMEOUT = 10.0
#: Environment of every LocalCluster worker process: one BLAS/OpenMP thread.
SINGLE_THREAD_ENV = {
    k: "1"
    for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS")
}


@dataclass(frozen=True)
class TaskFailure:
    """A task that raised (or whose worker died): ``message`` is one line."""

    message: str


def dask_available() -> bool:
    """Whether ``dask.distributed`` can be imported."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        return False
    return True


def default_workers() -> int:
    """``min(4, cores)``: the LocalCluster size when ``workers`` is not given."""
    return max(1, min(4, os.cpu_count() or 1))


def one_line(e: BaseException) -> str:
    """``"TypeName: message"`` on one line (what a refused point's ``error`` holds)."""
    return f"{type(e).__name__}: {' '.join(str(e).split())}"


def run_limited(fn: Callable, item):
    """``fn(item)`` with BLAS limited to one thread; an exception becomes a TaskFailure."""
    from threadpoolctl import threadpool_limits

    try:
        with threadpool_limits(1):
            return fn(item)
    except Exception as e:  # a failed task never loses the others
        return TaskFailure(one_line(e))


@dataclass(frozen=True, eq=False)
class Engine:
    """Where the tasks run; made by :func:`open_engine`.

    Attributes
    ----------
    kind : str
        ``"local-cluster"``, ``"scheduler"``, ``"client"`` or ``"serial"``.
    description : str
        One line for the user, e.g. ``"Dask LocalCluster, 2 workers"``.
    client : distributed.Client or None
    """

    kind: str
    description: str
    client: object = None

    def map(
        self,
        fn: Callable,
        items: Sequence,
        progress: Callable[[int, int], None] | None = None,
    ) -> list:
        """``[fn(item) for item in items]``, in order; a failed task gives a TaskFailure.

        ``fn`` must be a module-level function (it is pickled to the workers);
        ``progress(done, total)`` is called in this process after each task completes.
        """
        total = len(items)
        if self.client is None:
            out = []
            for k, item in enumerate(items):
                out.append(run_limited(fn, item))
                if progress is not None:
                    progress(k + 1, total)
            return out
        from distributed import as_completed

        futures = self.client.map(run_limited, [fn] * total, items, pure=False)
        index = {f.key: k for k, f in enumerate(futures)}
        out: list = [None] * total
        done = 0
        for future in as_completed(futures, loop=self.client.loop):
            k = index[future.key]
            try:
                out[k] = future.result()
            except Exception as e:  # the worker died, or the task was lost
                out[k] = TaskFailure(f"the Dask task failed: {one_line(e)}")
            done += 1
            if progress is not None:
                progress(done, total)
        return out


def _client_description(client) -> str:
    """``"Dask, 2 workers"`` (the workers the client sees), or ``"Dask client"``."""
    try:
        workers = len(client.scheduler_info().get("workers", {}))
    except Exception:  # a client that cannot answer now: say less
        return "Dask client"
    return f"Dask, {workers} worker{'s' if workers != 1 else ''}"


@contextmanager
def open_engine(
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    client=None,
    timeout: float | None = None,
) -> Iterator[Engine]:
    """Open the engine of a sweep or robustness study (see the module docstring).

    Parameters
    ----------
    workers : int, optional
        Worker processes of the LocalCluster (default :func:`default_workers`); ``0`` runs
        serially in this process.
    scheduler : str, optional
        Address of a running Dask scheduler, e.g. ``"tcp://10.0.0.5:8786"``.
    client : distributed.Client, optional
        Use this client (it is not closed).
    timeout : float, optional
        Seconds to wait for ``scheduler`` (default :data:`CONNECT_TIMEOUT`).

    Raises
    ------
    SchedulerError
        If the scheduler cannot be reached within ``timeout``, or a LocalCluster cannot
        be started.
    MissingDependencyError
        If ``scheduler`` is given but dask.distributed is not installed.

    Examples
    --------
    >>> with open_engine(workers=0) as engine:
    ...     engine.map(abs, [-1, 2, -3]), engine.kind
    ([1, 2, 3], 'serial')
    """
    given = [name for name, v in (("workers", workers), ("scheduler", scheduler)) if v]
    if client is not None and given:
        raise ValueError(f"give a client or {' / '.join(given)}, not both")
    if workers and scheduler:
        raise ValueError("give workers (a LocalCluster) or scheduler (a running cluster), not both")
    if workers is not None and (not isinstance(workers, int) or workers < 0):
        raise ValueError(f"workers should be an integer ≥ 0, got {workers!r}")
    if client is not None:
        yield Engine("client", _client_description(client), client)
        return
    if workers == 0:
        yield Engine("serial", "serial, in this process")
        return
    if not dask_available():
        if scheduler:
            raise MissingDependencyError(
                f"--scheduler {scheduler} needs dask.distributed: pip install 'patterngen[sweep]'"
            )
        import warnings

        warnings.warn(
            "dask.distributed is not installed: running serially in this process "
            "(pip install 'patterngen[sweep]' for parallel runs)",
            SerialFallbackWarning,
            stacklevel=3,
        )
        yield Engine("serial", "serial, in this process (dask.distributed not installed)")
        return
    from distributed import Client

    timeout = CONNECT_TIMEOUT if timeout is None else float(timeout)
    if scheduler:
        try:
            c = Client(scheduler, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as e:
            raise SchedulerError(
                f"cannot reach the Dask scheduler at {scheduler} within {timeout:g} s: "
                f"{' '.join(str(e).split())}"
            ) from e
        try:
            n = len(c.scheduler_info().get("workers", {}))
            yield Engine("scheduler", f"Dask scheduler {scheduler}, {n} worker(s)", c)
        finally:
            c.close()
        return
    with _local_cluster(workers or default_workers()) as c:
        yield Engine(
            "local-cluster", f"Dask LocalCluster, {workers or default_workers()} workers", c
        )


@contextmanager
def _local_cluster(workers: int):
    import logging

    from distributed import Client, LocalCluster

    try:
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address="127.0.0.1:0",  # no fixed port: runs side by side never collide
            scheduler_kwargs={"dashboard": False},
            silence_logs=logging.ERROR,
            env=SINGLE_THREAD_ENV,
        )
    except Exception as e:
        raise SchedulerError(f"cannot start a Dask LocalCluster of {workers} workers: {e}") from e
    try:
        with Client(cluster, set_as_default=False) as c:
            yield c
    finally:
        cluster.close()
