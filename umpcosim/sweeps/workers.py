"""The cases of a sweep on Dask: a LocalCluster of our own (its workers preload this module:
dask_setup) or an existing scheduler, with the faults of either (a lost worker, a lost
scheduler) told apart from a case's own failure."""
from __future__ import annotations

import contextlib
import logging
import os
import signal
import threading

from ..errors import SimulationError
from .cases import _run_task, _task_failed
from .signals import SweepStopped, _sigint_ignored


CONNECT_TIMEOUT = 5.0       # s for --scheduler to answer


def dask_setup(worker):
    """Preload of our LocalCluster's workers (Dask runs it in each worker process as it starts,
    restarts included): ignore SIGINT (and SIGHUP), so that a Ctrl-C the terminal sends to the
    whole process group (or its hang-up) stops the sweep (in the client) without a
    KeyboardInterrupt in every worker."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGHUP, signal.SIG_IGN)
    from .. import runner
    runner._CACHE_CHECKED.append(True)      # the sweep said it once, if the cache is read-only


# Our own LocalCluster's workers wake their event loop less often. A case runs in a worker
# thread and calls the FMUs through ctypes, which hands the GIL over on every call; with Dask's
# defaults (a 20-ms event-loop tick, the system monitor every 0.5 s, the memory monitor every
# 0.1 s, the statistical profiler every 10 ms) a 200-s case took 2.1-2.3 s in a worker against
# 1.74 s in-process; with these settings 1.78 s (no single one of them was enough).
# The memory monitor then checks the worker's memory limit every 10 s: a case needs < 100 MB.
QUIET_WORKERS = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "2s",
    "distributed.admin.system-monitor.interval": "10s",
    "distributed.worker.memory.monitor-interval": "10s",
}


class _SchedulerLost(Exception):
    """The client lost its scheduler (the message: its address)."""


@contextlib.contextmanager
def _quiet_dask_logs():
    """Dask's own log lines (a lost worker's, the reconnection attempts', the shutdown's) off the
    terminal during the sweep: the sweep says what happened in its own lines. Dask gives several
    of its loggers their own level and handler, so each is raised."""
    import distributed  # noqa: F401 - configures its loggers as it is imported
    del distributed
    manager = logging.Logger.manager
    loggers = [logging.getLogger(n) for n in list(manager.loggerDict)
               if n.split(".")[0] in ("distributed", "tornado")]
    old = {lg: lg.level for lg in loggers + [logging.getLogger("distributed")] if lg.level != logging.NOTSET}
    for lg in old:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for lg, level in old.items():
            lg.setLevel(level)


def _connect(address: str):
    """A Client of the scheduler at address, or SweepStopped (none answers within
    CONNECT_TIMEOUT, or what answers is no scheduler) / SimulationError (not an address)."""
    from distributed import Client
    client = Client.__new__(Client)     # kept on failure, to close it (else its __del__ waits, then prints)
    try:
        client.__init__(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
        return client
    except Exception as e:  # noqa: BLE001 - a refused or timed-out connection, or not a scheduler
        with contextlib.suppress(Exception):
            client.close(timeout=1)
        if isinstance(e, ValueError):   # an unknown scheme, no port, ...
            raise SimulationError(f"--scheduler {address!r}: {e}") from None
        cause = (f"none answered within {CONNECT_TIMEOUT:g} s" if isinstance(e, OSError)
                 else f"what answered is not a Dask scheduler: {type(e).__name__}: {str(e)[:80]}")
        raise SweepStopped(f"cannot reach a Dask scheduler at {address} ({cause}); check --scheduler") from None


def _lost(client, e: BaseException) -> bool:
    return getattr(e, "reason", None) == "scheduler-connection-lost" or getattr(client, "status", "") != "running"


def _run_dask(sweep, todo: list[dict], workers, client, dashboard, conclude):
    """The cases on Dask: on client's cluster, or (client None) on a LocalCluster of our own."""
    try:
        import dask
        from distributed import Client, LocalCluster, as_completed
    except ImportError as e:
        raise SweepStopped(f"{e.name or e} is not installed: pip install -e '.[sweep]', or run the cases here with "
                           "--workers 0") from None
    cluster = None
    pending: dict = {}
    events: list[dict] = []
    done = False
    try:
        if client is None:
            n = min(workers or os.cpu_count() or 1, len(todo))
            with dask.config.set(QUIET_WORKERS), _sigint_ignored():
                try:
                    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                           dashboard_address=dashboard or ":0",
                                           scheduler_kwargs={"dashboard": dashboard is not None},
                                           silence_logs=logging.CRITICAL + 1, preload=[__name__])
                    client = Client(cluster, set_as_default=False)
                except Exception as e:  # noqa: BLE001 - no processes, no ports, a bad --dashboard ...
                    raise sweep.stopped(SweepStopped, f"cannot start a local Dask cluster ({type(e).__name__}: "
                                        f"{e})", "not run") from None
        with contextlib.suppress(Exception):
            client.subscribe_topic("all", lambda event: events.append(event[1]))
        address = client.scheduler.address
        for spec in todo:
            key = f"umpcosim-case-{spec['name']}-{spec['sweep_id']}"
            pending[client.submit(_run_task, spec, key=key, pure=False)] = spec
        for future in as_completed(list(pending), loop=client.loop):
            spec = pending.pop(future)
            try:
                result = future.result()
            except Exception as e:  # noqa: BLE001 - the workers died, or the task could not run
                if _lost(client, e):
                    raise _SchedulerLost(address) from None
                result = _task_failed(spec, e)
            finally:
                future.release()    # a finished case is never run again, whatever its worker does next
            del future
            sweep.take(spec, result)
        conclude(client)
        done = True
    finally:
        sweep.lost_workers = [e["worker"] for e in events if isinstance(e, dict)
                              and e.get("action") == "remove-worker" and not e.get("expected")]
        with contextlib.suppress(Exception):
            client.unsubscribe_topic("all")
        if pending and client.status == "running":
            with contextlib.suppress(Exception):
                client.cancel(list(pending))    # queued cases do not start; running ones finish whole
        pending.clear()
        if cluster is not None:
            if not done:
                _kill_workers(cluster)
            with contextlib.suppress(Exception):
                client.close(timeout=None if done else 2)
            with contextlib.suppress(Exception):
                cluster.close(timeout=None if done else 2)


def _kill_workers(cluster) -> None:
    """End our LocalCluster's worker processes at once (SIGKILL) when the sweep stops: a case
    runs in a worker thread, which nothing else stops (closing the cluster waits for it, then
    leaves the process running: an exit that hangs ~10 s). Each Nanny is marked as closing first,
    so that it does not start a new worker. What a killed case leaves is its temporary folder."""
    try:
        from distributed.core import Status
        nannies = list(cluster.workers.values())
    except Exception:  # noqa: BLE001 - another Dask: cluster.close's own timeout then
        return
    for nanny in nannies:
        with contextlib.suppress(Exception):
            nanny.status = Status.closing_gracefully
            os.kill(nanny.pid, signal.SIGKILL)
