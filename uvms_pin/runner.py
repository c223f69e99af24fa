"""Run a configuration end to end and write its outputs (``uvms-pin run``): the simulator
built from the config, the run, and its outputs written into a staging folder that is then
swapped in whole (:mod:`uvms_pin.outputs.run_folder`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from .config import Config
from .errors import ConfigError, OutputError, StateError
from .loading.system_loader import load_system
from .outputs.run_folder import (
    check_free_space,
    check_output_folder,
    os_reason,
    staging_folder,
    swap_in,
)
from .physics.state import State
from .sim.results import Result
from .sim.run_size import result_width
from .sim.simulator import Simulator
from .sim.system import System

#: figures, summary and replay of a controlled run, beyond results.npz [bytes]
REPORT_BYTES = 20e6


def build_simulator(config: str | Path | Mapping | Config | System) -> Simulator:
    """A Simulator for a config (or a loaded System): its control loop if it has one,
    else its open loop."""
    system = config if isinstance(config, System) else load_system(config)
    controller = None
    if getattr(system.config, "control", None) is not None:
        from .control.loop import ControlLoop

        controller = ControlLoop.from_config(system)
    return Simulator(system, controller)


def run_config(config: str | Path | Mapping | Config | Simulator, out_dir: str | Path,
               progress: bool = True, check: bool = True, bar_position: int = 0
               ) -> list[Path]:
    """Simulate ``config`` and write ``results.npz``, figures, ``summary.json`` (with its
    goals judged) and the replay into ``out_dir``, replacing that folder as a whole.
    Returns the written paths.  ``bar_position``: the progress bar's line (several runs
    at once).

    Raises:
        FeasibilityError: (``check``) the actuators cannot hold the system
            (uvms_pin.analysis.feasibility); raised before simulating.
        OutputError: ``out_dir`` is a file, read-only, holds files a run does not write,
            or the disk has too little free space; raised before simulating.
    """
    out_dir = Path(out_dir).resolve()   # the real folder (not a symlink to it), absolute
    simulator = config if isinstance(config, Simulator) else build_simulator(config)
    if check:
        from .analysis.feasibility import check_feasibility

        check_feasibility(simulator.system)
    check_output_folder(out_dir)
    check_free_space(out_dir, estimate_output_bytes(simulator))
    with staging_folder(out_dir) as staging:
        result = _simulate(simulator, progress, bar_position)
        names = ["results.npz"]
        _writing(out_dir, lambda: result.save(staging / "results.npz"))
        names += _writing(out_dir, lambda: write_reports(simulator, result, staging))
        swap_in(staging, out_dir)
    return [out_dir / name for name in names]


def _simulate(simulator: Simulator, progress: bool, position: int = 0):
    """Run the simulator, with a progress bar that names the config."""
    run = simulator.start()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=run.n_steps, unit="step", mininterval=0.5, leave=False,
                   desc=simulator.system.config.name, position=position)
    try:
        while not run.done:
            run.advance(1000)
            if bar is not None:
                bar.update(min(1000, run.n_steps - bar.n))
    finally:
        if bar is not None:
            bar.close()
    return run.result()


def _writing(out_dir: Path, write):
    """Call ``write()``; an OSError (disk full, permissions) as an :class:`OutputError`."""
    try:
        return write()
    except OSError as exc:
        raise OutputError(f"{out_dir}: cannot write the run's outputs: {os_reason(exc)}; "
                          "the folder was left as it was.") from exc


def write_reports(simulator: Simulator, result, folder: Path) -> list[str]:
    """Figures, summary (with the goals judged) and replay, for every run (an open-loop
    run's figures show what applies: no reference, no desired force)."""
    from .outputs.run_report import write_case_study_outputs

    return write_case_study_outputs(simulator.system, result, folder)




def estimate_output_bytes(simulator: Simulator) -> float:
    """An upper bound of the run's outputs on disk [bytes]: records x 8 bytes x the
    recorded channels (:data:`uvms_pin.sim.recorder.RUN_CHANNELS`) and the arrays derived from
    them, doubled as an allowance for the controller's telemetry (unknown before the first
    record), uncompressed; plus figures and replay."""
    cfg, system = simulator.config, simulator.system
    try:
        n_records = round(cfg.duration / cfg.dt) // simulator.record_every + 1
        channels = result_width(system) * 2
    except (AttributeError, TypeError, ValueError, ZeroDivisionError, OverflowError):
        return 0.0
    report = REPORT_BYTES if getattr(system.config, "control", None) is not None else 0.0
    return float(n_records) * channels * 8 + report


def simulate(system: System, controller=None, *, initial_state: State | None = None,
             duration: float | None = None, progress: bool = False) -> Result:
    """Run ``system`` with ``controller`` (None: the config's control loop or open loop).

    ``initial_state`` (default the config's), ``duration`` [s] (default the config's
    ``simulation.duration``) and ``progress`` go to :meth:`uvms_pin.sim.simulator.Simulator.run`.
    See :func:`uvms_pin.runner.build_simulator`.

    Raises:
        ConfigError: a ``duration`` that is not a number of seconds (a string, a bool).
        StateError: an ``initial_state`` that is not a :class:`State`.
        TypeError: ``system`` is not a System, ``controller`` not a Controller.
    """
    import numbers

    if not isinstance(system, System):
        raise TypeError(f"simulate: system is {system!r}; expected a uvms_pin.System "
                        "(uvms_pin.load_system(config)).")
    if duration is not None and (isinstance(duration, bool)
                                 or not isinstance(duration, numbers.Real)):
        raise ConfigError(f"simulate: duration is {duration!r} ({type(duration).__name__}); "
                          "expected a number of seconds, e.g. duration=1.0 (or None for the "
                          "config's simulation.duration).")
    if initial_state is not None and not isinstance(initial_state, State):
        raise StateError(f"simulate: initial_state is {initial_state!r}; expected a "
                         "uvms_pin.State, e.g. system.state(eta, q).")
    sim = build_simulator(system) if controller is None else Simulator(system, controller)
    return sim.run(initial_state=initial_state,
                   duration=None if duration is None else float(duration), progress=progress)
