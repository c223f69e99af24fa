"""``uvms-pin run`` of several configs: one worker process per core, every check before
the first run, and the terminal output of each run in the configs' order.

Each worker (a spawned process, one BLAS thread) loads its configs and makes every check
a run makes before it simulates (:func:`prepare_run`); only when every worker has
prepared all of its configs does any run start (a refused config refuses them all, and
nothing is simulated).  Then each worker runs its configs one after the other and sends
back what each run prints (:class:`RunReport`), which the command prints in the configs'
order.  One config, or ``--jobs 1``, runs in the command's own process, the same way.
"""

from __future__ import annotations

import contextlib
import io
import os
import signal
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

from .console import print_summary, print_warning, read_summary
from .errors import UvmsError

#: how long an interrupted worker may take to clean its staging folder and end [s]
WORKER_EXIT_TIMEOUT_S = 5.0


@dataclass(frozen=True)
class RunReport:
    """What one run leaves for the terminal.

    Attributes:
        name: the config's name.
        warnings: the warnings raised while it ran, in order.
        text: what it prints on stdout: the written paths, its headline numbers and its
            goals (quiet: only the goals missed).
        goals_missed: whether a goal of the config was missed.
    """

    name: str
    warnings: tuple[str, ...]
    text: str
    goals_missed: bool


# ------------------------------------------------------- what a worker sends the command
class Ready(NamedTuple):
    """Every config of the worker passed its checks; the warnings they raised."""

    warnings: list[str]


class Refused(NamedTuple):
    """Config ``index`` was refused (``message``); the warnings raised until then."""

    index: int
    message: str
    warnings: list[str]


class Done(NamedTuple):
    """Config ``index`` ran."""

    index: int
    report: RunReport


class Failed(NamedTuple):
    """The run of config ``index`` failed (``message``); the worker runs nothing more."""

    index: int
    message: str


def prepare_run(config: str, folder: Path):
    """The Simulator of ``config``, after every check a run makes before it simulates:
    its output folder, the system and its controller, and whether the actuators can hold
    it (uvms_pin.analysis.feasibility).

    Raises:
        UvmsError: a refusal (bad config, output folder, infeasible system).
    """
    from .analysis.feasibility import check_feasibility
    from .outputs.run_folder import check_output_folder
    from .runner import build_simulator

    check_output_folder(folder.resolve())
    simulator = build_simulator(config)
    check_feasibility(simulator.system)
    return simulator


def run_and_report(simulator, folder: Path, quiet: bool, position: int = 0) -> RunReport:
    """Run ``simulator`` into ``folder`` (uvms_pin.runner.run_config) and the report of
    what it printed; the progress bar, unless quiet, on line ``position``."""
    import warnings

    from .analysis.goals import GoalOutcome
    from .runner import run_config

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        written = run_config(simulator, folder, progress=not quiet, check=False,
                             bar_position=position)
    summary = read_summary(folder / "summary.json")
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        if not quiet:
            for path in written:
                print(f"wrote {path}")
            if summary is not None:
                print_summary(summary, simulator.system.config)
        goals = (summary or {}).get("goals", [])
        for goal in goals:
            if not quiet or not goal["passed"]:
                print("  " + GoalOutcome(**goal).line())
    return RunReport(simulator.system.config.name, tuple(str(w.message) for w in caught),
                     out.getvalue(), any(not g["passed"] for g in goals))


def run_here(targets: Sequence[tuple[str, Path]], quiet: bool
             ) -> Iterator[tuple[list[str], RunReport]]:
    """Run the configs of ``targets`` (config, folder) in this process, every check before
    the first run; yield as :func:`run_in_workers` does (the preparation's warnings are
    shown as they are raised)."""
    simulators = [prepare_run(config, folder) for config, folder in targets]
    for simulator, (_, folder) in zip(simulators, targets, strict=True):
        yield [], run_and_report(simulator, folder, quiet)


def worker_count(jobs: int | None, n_configs: int) -> int:
    """The workers for ``n_configs`` configs: ``jobs``, or one per core, at most one per
    config (1: the command's own process)."""
    if jobs is not None and jobs < 1:
        raise UvmsError(f"--jobs {jobs}: expected at least 1 worker process.")
    return max(1, min(jobs or os.cpu_count() or 1, n_configs))


def run_in_workers(targets: Sequence[tuple[str, Path]], jobs: int, quiet: bool,
                   plugins: Sequence[str] = ()) -> Iterator[tuple[list[str], RunReport]]:
    """Run the configs of ``targets`` (config, folder) on ``jobs`` worker processes; yield,
    in the configs' order, each run's preparation warnings (those of the first run hold
    every worker's) and its :class:`RunReport`.

    Raises:
        UvmsError: a config is refused (then nothing runs), or a run fails: its worker
            runs nothing more, the others finish theirs, and the first failure is raised
            after their reports.
        KeyboardInterrupt: Ctrl-C: every worker is interrupted, and its run's output folder
            left as it was.
    """
    import multiprocessing

    from .campaign.executors import single_threaded_children

    context = multiprocessing.get_context("spawn")
    shares = [list(range(w, len(targets), jobs)) for w in range(jobs)]
    workers = []
    try:
        with single_threaded_children():
            for w, share in enumerate(shares):
                mine, theirs = context.Pipe()
                process = context.Process(
                    target=_worker, name=f"uvms-pin-run-{w}", daemon=True,
                    args=(theirs, [(i, *targets[i]) for i in share], quiet, list(plugins), w))
                process.start()
                theirs.close()
                workers.append((process, mine))
        warnings_before: list[str] = []        # yielded with the first report
        refusals = []
        for _, conn in workers:                   # every check before the first run
            message: Ready | Refused = _receive(conn)
            warnings_before += message.warnings
            if isinstance(message, Refused):
                refusals.append(message)
        if refusals:
            for _, conn in workers:
                with contextlib.suppress(OSError):      # a refused worker has ended
                    conn.send("stop")
            for text in warnings_before:
                print_warning(text)
            raise UvmsError(min(refusals).message)   # the first config refused
        for _, conn in workers:
            conn.send("go")
        error = None
        stopped = set()            # workers whose run failed: they run nothing after it
        for i in range(len(targets)):
            w = i % jobs
            if w in stopped:
                continue
            outcome: Done | Failed = _receive(workers[w][1])
            if isinstance(outcome, Failed):
                error = error or outcome.message
                stopped.add(w)
                continue
            yield warnings_before, outcome.report
            warnings_before = []
        for text in warnings_before:               # no run finished to carry them
            print_warning(text)
        if error is not None:
            raise UvmsError(error)
    except BaseException:              # Ctrl-C, a refusal, a failure, or the caller stopped
        for process, _ in workers:
            if process.is_alive() and process.pid is not None:
                with contextlib.suppress(OSError):
                    os.kill(process.pid, signal.SIGINT)
        raise
    finally:
        for process, conn in workers:
            process.join(WORKER_EXIT_TIMEOUT_S)
            if process.is_alive():
                process.terminate()
            conn.close()


def _receive(conn):
    try:
        return conn.recv()
    except EOFError:
        raise UvmsError("a worker process of this command died (out of memory or killed?); "
                        "the runs it had not finished left their folders as they were.") \
            from None


def _worker(conn, items: list[tuple[int, str, Path]], quiet: bool, plugins: list[str],
            position: int) -> None:
    """A worker's life: prepare its configs, wait for every worker, run them, report."""
    import warnings

    index = items[0][0] if items else 0
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                if plugins:
                    from .loading.plugins import load_plugins

                    load_plugins(plugins, None, "the command line", key="--plugin")
                prepared = []
                for index, config, folder in items:
                    prepared.append((index, prepare_run(config, folder), folder))
            except UvmsError as exc:
                conn.send(Refused(index, str(exc), [str(w.message) for w in caught]))
                return
        conn.send(Ready([str(w.message) for w in caught]))
        if conn.recv() != "go":
            return
        for index, simulator, folder in prepared:
            try:
                report = run_and_report(simulator, folder, quiet, position)
            except UvmsError as exc:
                conn.send(Failed(index, str(exc)))
                return
            conn.send(Done(index, report))
    except KeyboardInterrupt:
        sys.exit(130)
    except (BrokenPipeError, EOFError):       # the command is gone
        sys.exit(1)
