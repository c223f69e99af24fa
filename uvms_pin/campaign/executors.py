"""Where the runs of a campaign execute: in this process, in local processes, or on a Dask
distributed cluster.  Every executor runs the same top-level :func:`run_task` on the same
task dicts and yields the records in the order the runs finish.

A run that raises (a :class:`~uvms_pin.errors.SimulationDiverged` or any other
exception) comes back as a record with status ``failed`` and the error, and the campaign
goes on.
"""

from __future__ import annotations

import contextlib
import os
import time
import uuid
import warnings
from collections.abc import Iterator, Mapping
from typing import Any

from ..errors import SimulationDiverged, UvmsError

#: environment of worker processes: one BLAS/OpenMP thread each (one run per core)
_SINGLE_THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                      "MKL_NUM_THREADS": "1"}


def run_task(task: Mapping[str, Any]) -> dict[str, Any]:
    """Simulate one run and summarise it: ``{"run", "status", "error", "metrics",
    "warnings", "wall_time_s"}``.  Top level, so that spawned processes and Dask workers
    can unpickle it; it never raises an ``Exception`` (a failure is in the record)."""
    from ..analysis.metrics import summarize
    from ..runner import build_simulator

    t0 = time.perf_counter()
    record: dict[str, Any] = {"run": int(task["run"])}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            result = build_simulator(task["config"]).run(progress=False)
            record.update(status="ok", error=None, metrics=_plain(summarize(result)))
        except Exception as exc:
            record.update(status="failed", error=f"{type(exc).__name__}: {exc}", metrics=None)
            if isinstance(exc, SimulationDiverged):
                record["diverged_at_s"] = exc.time
    record["warnings"] = sorted({f"{w.category.__name__}: {w.message}" for w in caught})
    record["wall_time_s"] = time.perf_counter() - t0
    return record


def _plain(value: Any) -> Any:
    """Numpy scalars and arrays inside a summary as plain Python (JSON) values."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if hasattr(value, "tolist"):  # numpy scalar or array
        return value.tolist()
    return value


def _failed(task: Mapping[str, Any], exc: BaseException) -> dict[str, Any]:
    """The record of a run whose worker died (Dask gives up after its retries)."""
    return {"run": int(task["run"]), "status": "failed", "metrics": None, "warnings": [],
            "error": f"{type(exc).__name__}: {exc}", "wall_time_s": None}


class SerialExecutor:
    """Every run in this process, one after the other."""

    description = "serial"

    def __enter__(self) -> SerialExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def map_unordered(self, tasks: list[dict]) -> Iterator[dict]:
        """Yield each task's record as it finishes."""
        for task in tasks:
            yield run_task(task)


class ProcessExecutor:
    """Local worker processes (``spawn``), one BLAS thread each."""

    def __init__(self, jobs: int | None = None) -> None:
        self.jobs = max(1, jobs or os.cpu_count() or 1)
        self.description = f"{self.jobs} local processes"

    def __enter__(self) -> ProcessExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def map_unordered(self, tasks: list[dict]) -> Iterator[dict]:
        """Yield each task's record as it finishes."""
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed
        from concurrent.futures.process import BrokenProcessPool

        if not tasks:
            return
        pool = ProcessPoolExecutor(max_workers=min(self.jobs, len(tasks)),
                                   mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_worker_init, initargs=(os.getpid(),))
        try:
            # spawned children inherit the environment when the first submit starts them
            with single_threaded_children():
                futures = [pool.submit(run_task, t) for t in tasks]
            for future in as_completed(futures):
                try:
                    yield future.result()
                except BrokenProcessPool as exc:
                    raise UvmsError("a campaign worker process died (out of memory or "
                                    "killed?); the finished runs are saved: run again with "
                                    "--resume.") from exc
        except BaseException:       # Ctrl-C, an error, or the caller stopped reading
            _terminate_workers(pool)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


#: how often a worker checks that the campaign process is still alive [s]
WATCHDOG_PERIOD_S = 0.5


def _worker_init(parent_pid: int) -> None:
    """In each worker process: Ctrl-C is the campaign process's to handle (the worker
    neither prints a traceback nor dies mid-record), and a watchdog thread ends the worker
    when the campaign process dies (kill -9 included), so that none is left behind."""
    import signal
    import threading

    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        while True:
            time.sleep(WATCHDOG_PERIOD_S)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="uvms-parent-watchdog", daemon=True).start()


def _terminate_workers(pool: Any) -> None:
    """Stop the pool's worker processes now, their runs unfinished (not waited for)."""
    processes = getattr(pool, "_processes", None) or {}
    for process in list(processes.values()):
        with contextlib.suppress(Exception):
            process.terminate()


class DaskExecutor:
    """A Dask distributed cluster: an existing one (``scheduler`` address) or a
    ``LocalCluster`` of ``workers`` single-threaded worker processes.

    Workers of an existing cluster need uvms_pin installed and the config's files (URDFs)
    at the same paths as here.
    """

    def __init__(self, scheduler: str | None = None, workers: int | None = None) -> None:
        try:
            import distributed  # noqa: F401
        except ImportError as exc:
            raise UvmsError("the Dask executor needs dask[distributed]: "
                            "pip install 'dask[distributed]'.") from exc
        self.scheduler, self.workers = scheduler, workers or os.cpu_count() or 1
        self.description = (f"Dask scheduler {scheduler}" if scheduler else
                            f"Dask LocalCluster of {self.workers} workers")
        self._stack = contextlib.ExitStack()
        self.client = None

    def __enter__(self) -> DaskExecutor:
        import logging

        from distributed import Client, LocalCluster

        try:
            if self.scheduler:
                self.client = self._stack.enter_context(Client(self.scheduler, timeout="30s"))
            else:
                cluster = self._stack.enter_context(LocalCluster(
                    n_workers=self.workers, threads_per_worker=1, host="127.0.0.1",
                    dashboard_address=None, processes=True, silence_logs=logging.WARNING))
                self.client = self._stack.enter_context(Client(cluster))
        except OSError as exc:  # includes the connection timeouts
            self._stack.close()
            raise UvmsError(f"cannot reach the Dask scheduler {self.scheduler}: {exc}") from exc
        return self

    def __exit__(self, *exc: object) -> None:
        self._stack.close()

    def map_unordered(self, tasks: list[dict]) -> Iterator[dict]:
        """Yield each task's record as it finishes."""
        from distributed import as_completed

        tag = uuid.uuid4().hex[:8]
        futures = {self.client.submit(run_task, t, key=f"uvms-run-{t['run']:05d}-{tag}",
                                      pure=False): t for t in tasks}
        try:
            for future in as_completed(futures):
                try:
                    record = future.result()
                except Exception as exc:
                    record = _failed(futures[future], exc)
                future.release()
                yield record
        finally:
            self.client.cancel(list(futures))


def make_executor(serial: bool = False, jobs: int | None = None, workers: int | None = None,
                  scheduler: str | None = None):
    """The executor the options name: serial, Dask (``workers`` or ``scheduler``), or local
    processes (the default, ``jobs`` of them, all cores when None)."""
    chosen = [serial, jobs is not None, workers is not None, scheduler is not None]
    if sum(chosen) > 1:
        raise UvmsError("choose one executor: serial, jobs, workers (Dask LocalCluster) or "
                        "scheduler (an existing Dask cluster).")
    for name, n in (("jobs", jobs), ("workers", workers)):
        if n is not None and n < 1:
            raise UvmsError(f"{name} must be >= 1, got {n}.")
    if serial:
        return SerialExecutor()
    if workers is not None or scheduler is not None:
        return DaskExecutor(scheduler, workers)
    return ProcessExecutor(jobs)


@contextlib.contextmanager
def single_threaded_children() -> Iterator[None]:
    """Within the block, processes started get one BLAS/OpenMP thread each (one run per
    core), unless the user set those variables."""
    values = _SINGLE_THREAD_ENV
    old = {k: os.environ.get(k) for k in values}
    os.environ.update({k: v for k, v in values.items() if old[k] is None})
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
