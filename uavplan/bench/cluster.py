"""Benchmark runs on a Dask distributed cluster (the optional extra ``uavplan[cluster]``).

``--scheduler tcp://host:8786`` connects to a running ``dask scheduler``; ``local:N`` starts a
``LocalCluster`` of N single-threaded worker processes on this machine for the benchmark's
length. Either way the runs are the runner's tasks, submitted in the runner's interleaved
order, and each Dask worker executes them through the same :class:`WorkerPayload` and
:meth:`WorkerContext.execute` as the local process pool: it builds the worlds (sent as data,
not paths, so a worker needs only uavplan installed) and warms each planner up on each world
once, before its first run, then keeps that context for every later run of the benchmark.

A worker that dies loses only the runs it held: the scheduler sends them to another worker
(Dask's ``allowed-failures``, 3 by default, bounds how often one run may be lost so), and
:meth:`DaskRuns.retried` counts the runs that were sent again.
"""

from __future__ import annotations

import logging
import multiprocessing
import threading
import uuid
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any

import dask
from distributed import Client, LocalCluster, WorkerPlugin, as_completed, get_worker

from uavplan.bench.runner import RunRecord, RunTask, WorkerContext, WorkerPayload
from uavplan.errors import InputError, LinkError

LOCAL_PREFIX = "local:"
CONNECT_TIMEOUT_S = 10.0

# The workers of ``local:N``:
# - forked where the system can, not spawned: a spawned worker imports Python's libraries,
#   numpy, scipy and uavplan again, which took 6-7 s of a loaded 2-core machine before the first
#   run, against 0.5 s for forked ones (the same fork the local process pool makes);
# - without Dask's statistical profiler, which samples every worker's stack every 10 ms: runs
#   are timed, and should be timed as in a local worker;
# - not daemons, so that they may start processes of their own (a planner that runs each solve
#   in a forked child needs that).
LOCAL_CLUSTER_CONFIG: dict[str, Any] = {
    "distributed.worker.multiprocessing-method": (
        "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    ),
    "distributed.worker.profile.enabled": False,
    "distributed.worker.daemon": False,
}


def parse_scheduler(text: str) -> tuple[str, int | None]:
    """``("local", N)`` for ``local:N``, else ``(address, None)`` for a scheduler's address."""
    text = text.strip()
    if text.startswith(LOCAL_PREFIX):
        count = text[len(LOCAL_PREFIX) :]
        if not count.isdigit() or int(count) < 1:
            raise InputError(f"--scheduler: local:N needs a worker count N >= 1, got {text!r}")
        return ("local", int(count))
    if not text or any(c.isspace() for c in text):
        raise InputError(
            f"--scheduler: not a scheduler address: {text!r} (tcp://host:8786 or local:N)"
        )
    return (text, None)


@contextmanager
def dask_runs(scheduler: str) -> Iterator[DaskRuns]:
    """A :class:`DaskRuns` on the cluster ``scheduler`` names (see :func:`parse_scheduler`),
    closed again (a LocalCluster stopped) on leaving."""
    address, local_workers = parse_scheduler(scheduler)
    if local_workers is not None:
        with (
            dask.config.set(LOCAL_CLUSTER_CONFIG),
            LocalCluster(
                n_workers=local_workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
            ) as cluster,
            Client(cluster) as client,
        ):
            noun = "worker" if local_workers == 1 else "workers"
            yield DaskRuns(client, f"{local_workers} {noun} of a Dask LocalCluster")
        return
    try:
        client = Client(address, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as error:
        raise LinkError(
            f"--scheduler: cannot reach the Dask scheduler at {address}: {error}"
        ) from None
    with client:
        yield DaskRuns(client, f"the Dask cluster at {address}")


class DaskRuns:
    """Runs benchmark tasks on the cluster a ``distributed.Client`` is connected to."""

    def __init__(self, client: Client, description: str = "a Dask cluster") -> None:
        self._client = client
        self._description = description
        self._retried = 0

    def run(self, payload: WorkerPayload, tasks: Sequence[RunTask]) -> Iterator[RunRecord]:
        """Submit every task (in order: earlier ones run first) and yield each record as it
        arrives."""
        client = self._client
        # Letters only (g-v), so that Dask takes the whole name as the tasks' key prefix: the
        # scheduler's per-prefix count of runs lost with a worker is then this benchmark's.
        name = "uavplan-bench-" + "".join(chr(ord("g") + int(c, 16)) for c in uuid.uuid4().hex)
        # A worker plugin, not a scattered value: the scheduler also installs it on workers
        # that join later, such as one a nanny restarts after its worker died.
        try:
            client.register_plugin(_BenchPlugin(payload), name=name)
        except Exception as error:  # e.g. a worker without uavplan cannot unpickle it
            raise LinkError(
                f"--scheduler: a worker cannot take the benchmark ({type(error).__name__}: "
                f"{error}); is uavplan[cluster] installed on every worker?"
            ) from None
        futures = [
            client.submit(_run_on_worker, name, task, key=f"{name}-{i}", pure=False)
            for i, task in enumerate(tasks)
        ]
        try:
            for batch in as_completed(futures).batches():
                try:
                    records = client.gather(batch)
                except Exception as error:  # a run lost on too many workers, a broken worker
                    raise LinkError(f"--scheduler: {type(error).__name__}: {error}") from None
                for future in batch:
                    future.release()
                yield from records
            self._retried += _count_sent_again(client, name)
        finally:
            for future in futures:
                future.cancel()
            client.unregister_worker_plugin(name)

    def retried(self) -> int:
        return self._retried

    def describe(self) -> str:
        return self._description


def _count_sent_again(client: Client, prefix: str) -> int:
    """How often a worker died while it held one of the runs whose keys start with ``prefix``
    (each such run is sent to another worker: one more run)."""

    # Defined here, so that it travels to the scheduler by value: the scheduler's machine
    # needs no uavplan.
    def suspicious(prefix: str, dask_scheduler: Any = None) -> int:
        found = dask_scheduler.task_prefixes.get(prefix)
        return 0 if found is None else found.suspicious

    return int(client.run_on_scheduler(suspicious, prefix))


class _BenchPlugin(WorkerPlugin):
    """One benchmark's payload on a worker, and the context built from it on first use."""

    def __init__(self, payload: WorkerPayload) -> None:
        self.payload = payload

    def setup(self, worker: Any) -> None:
        self._lock = threading.Lock()
        self._context: WorkerContext | None = None

    def context(self) -> WorkerContext:
        # Built in the worker's task thread (not its event loop) on the first run, before the
        # run's clock starts; a worker with several threads builds it once.
        with self._lock:
            if self._context is None:
                self._context = self.payload.build()
            return self._context


def _run_on_worker(plugin_name: str, task: RunTask) -> RunRecord:
    plugin = get_worker().plugins[plugin_name]
    return plugin.context().execute(task)
