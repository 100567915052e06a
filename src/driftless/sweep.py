"""Independent tasks of a sweep, run in this process, on a local Dask cluster, or on a Dask scheduler
(docs/distributed.md).

A sweep is a module-level function and a list of argument tuples, fixed by the study alone (its
size, its seed, a fixed chunk size), never by the engine. Tasks carry plain, picklable parameters
(robot parameters, gait parameters, configs, fitted polynomials, drawn seeds); a worker builds the
compiled functions it needs itself, once per process (``memo``), loading them from the compiled-
library cache. So the results are the same bits whatever the worker count or scheduler: each task
computes exactly what it would compute in this process.

``Engine.open(workers, scheduler)`` gives a context manager:

- ``workers = 1`` and no scheduler: tasks run here, one after another (the default);
- ``workers = N > 1``: a ``distributed.LocalCluster`` of N single-threaded worker processes
  (started with ``spawn``, so nothing of this process is inherited but its environment);
- ``scheduler = "tcp://host:port"``: a running cluster (``dask scheduler`` / ``dask worker``,
  or dask-jobqueue on SLURM or PBS).
"""

from __future__ import annotations

import contextlib
import logging
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator, Sequence

from .errors import ConfigError, DriftlessError
from tqdm.auto import tqdm

MAX_WORKERS = 256
CONNECT_TIMEOUT_S = 5.0  # seconds to wait for a scheduler before giving up

_MEMO: dict = {}


def memo(key, build: Callable[[], Any]):
    """The object ``build()`` made for ``key`` in this process, built on first use (workers keep
    their compiled functions between tasks).

    Args:
        key: a hashable key naming the object (e.g. content hashes of robot and gaits).
        build: makes the object.
    Returns:
        The object.
    """
    if key not in _MEMO:
        _MEMO[key] = build()
    return _MEMO[key]


def check_engine_options(workers, scheduler) -> tuple[int, str | None]:
    """Validate ``--workers`` and ``--scheduler``.

    Args:
        workers: worker processes (int >= 1) or None (1).
        scheduler: a Dask scheduler address or None.
    Returns:
        (workers, scheduler).
    Raises:
        ConfigError: a bad count, an empty address, or both given.
    """
    if workers is None:
        workers = 1
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= MAX_WORKERS:
        raise ConfigError(f"workers: expected an integer in 1..{MAX_WORKERS}, got {workers!r}", "workers", workers)
    if scheduler is not None:
        if not isinstance(scheduler, str) or not scheduler.strip():
            raise ConfigError(f"scheduler: expected an address such as tcp://host:8786, got {scheduler!r}",
                              "scheduler", scheduler)
        if workers != 1:
            raise ConfigError("give --workers N (a local cluster) or --scheduler ADDRESS (an existing one), "
                              "not both", "scheduler", scheduler)
    return workers, scheduler


@dataclass
class Engine:
    """Where a sweep's tasks run: here (``client`` None) or on a Dask cluster.

    Use ``Engine.open(...)`` as a context manager; ``Engine()`` is the serial engine.
    """

    client: Any = None
    workers: int = 1
    scheduler: str | None = None
    _cluster: Any = field(default=None, repr=False)

    @property
    def distributed(self) -> bool:
        return self.client is not None

    @classmethod
    @contextlib.contextmanager
    def open(cls, workers: int | None = 1, scheduler: str | None = None) -> Iterator["Engine"]:
        """The engine of ``--workers`` / ``--scheduler``, closed (cluster stopped) on exit.

        Args:
            workers: local worker processes; 1 runs the tasks in this process.
            scheduler: address of a running Dask scheduler (then ``workers`` must be 1).
        Yields:
            Engine.
        Raises:
            ConfigError: bad options, or no scheduler answers at the address within
                CONNECT_TIMEOUT_S.
        """
        workers, scheduler = check_engine_options(workers, scheduler)
        if workers == 1 and scheduler is None:
            yield cls()
            return
        from distributed import Client, LocalCluster
        # an interrupted call into the cluster (Ctrl-C, SIGTERM) has distributed's event loop log a
        # traceback of its own cancelled callback (``distributed.utils.sync``); the interrupt is reported
        # by the command in one line (the level before the cluster's own ``silence_logs`` is restored)
        tornado_log = logging.getLogger("tornado.application")
        level = tornado_log.level
        cluster = None
        if scheduler is None:
            try:
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                       dashboard_address=None, silence_logs=logging.ERROR)
            except Exception as exc:  # the cluster's start can fail in many ways (spawn, ports, memory)
                raise DriftlessError(f"could not start a local Dask cluster of {workers} workers "
                                     f"({type(exc).__name__}: {str(exc)[:200]})") from None
            client = Client(cluster)
        else:
            try:
                client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
            except (OSError, TimeoutError, ValueError, TypeError) as exc:
                why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
                raise ConfigError(f"scheduler: no Dask scheduler answers at {scheduler!r} within "
                                  f"{CONNECT_TIMEOUT_S:.0f} s ({why[:200]})", "scheduler", scheduler) from None
        tornado_log.setLevel(logging.CRITICAL)
        try:
            yield cls(client, workers, scheduler, cluster)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
            tornado_log.setLevel(level)

    def map(self, fn: Callable, tasks: Sequence[tuple], shared: tuple = (), desc: str = "sweep",
            progress: bool = True, sizes: Sequence[int] | None = None, unit: str = "task") -> list:
        """``[fn(*shared, *task) for task in tasks]``, in the order of ``tasks``.

        Args:
            fn: a module-level function (workers import it by name).
            tasks: the per-task argument tuples.
            shared: arguments common to every task (small plain data: sent with each task).
            desc: the progress bar's text.
            progress: show a progress bar.
            sizes: the units each task counts for in the bar (default 1 each).
            unit: the bar's unit.
        Returns:
            The results, in task order.
        Raises:
            DriftlessError: a task failed (its own error, re-raised), or a worker kept dying on a
                task, or the cluster went away.
        """
        sizes = [1] * len(tasks) if sizes is None else list(sizes)
        bar = tqdm(total=sum(sizes), desc=desc, unit=unit, disable=not progress)
        try:
            if not self.distributed:
                out = []
                for task, n in zip(tasks, sizes):
                    out.append(fn(*shared, *task))
                    bar.update(n)
                return out
            return self._map_distributed(fn, tasks, shared, sizes, bar)
        finally:
            bar.close()

    def _map_distributed(self, fn, tasks, shared, sizes, bar) -> list:
        from distributed import as_completed
        from distributed.client import FutureCancelledError
        from distributed.scheduler import KilledWorker
        try:  # the shared arguments go with every task (they are small); scattered data would die
            # with the worker holding it, and the tasks that need it with them
            rows = [(*shared, *task) for task in tasks]
            if rows and rows[0]:  # one batched submission (a task costs ~2 ms this way, ~4 ms one by one)
                futures = self.client.map(fn, *[list(col) for col in zip(*rows)], pure=False)
            else:
                futures = [self.client.submit(fn, *row, pure=False) for row in rows]
        except (OSError, TimeoutError) as exc:
            raise DriftlessError(f"the Dask cluster could not take the tasks ({exc})") from None
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for f in as_completed(futures):
                if f.status == "error":
                    f.result()  # re-raises the task's own exception
                bar.update(sizes[index[f.key]])
            return self.client.gather(futures)
        except KilledWorker as exc:
            raise DriftlessError(f"a Dask worker died on every try of one task of the sweep ({exc.args[0]}); "
                                 "nothing was written from it") from None
        except (OSError, TimeoutError, FutureCancelledError) as exc:
            raise DriftlessError(f"lost the Dask cluster during the sweep ({type(exc).__name__}: "
                                 f"{str(exc)[:200]})") from None
        finally:
            for f in futures:
                f.cancel()
