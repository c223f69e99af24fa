"""The size of a run, checked before it starts: its physics steps and the bytes of its
records (the channel table of :mod:`uvms_pin.sim.recorder`), refused when absurd.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from ..config import SimulationConfig, config_label
from ..errors import ConfigError
from .recorder import record_bytes, record_width

if TYPE_CHECKING:
    from .system import System

#: the largest run accepted: physics steps, and bytes of records
MAX_STEPS, MAX_RECORD_BYTES = 100_000_000, 4 * 2**30


def run_size(system: System, cfg: SimulationConfig, record_every: int, duration: float
             ) -> tuple[int, int]:
    """(steps, records) of a run of ``duration`` at ``cfg.dt``, one record every
    ``record_every`` steps, refused when absurd or too big.

    Raises:
        ConfigError: a duration that is negative or not finite; a run beyond MAX_STEPS
            steps or MAX_RECORD_BYTES of records, with what it would cost.
    """
    name = config_label(system.config)
    if not (math.isfinite(duration) and duration >= 0):
        raise ConfigError(f"{name}: run duration {duration!r}; expected a finite number of "
                          "seconds >= 0.")
    n_steps = round(duration / cfg.dt)
    if n_steps > MAX_STEPS:
        raise ConfigError(
            f"{name}: simulation.duration = {duration:g} s at simulation.dt = {cfg.dt:g} s is "
            f"{n_steps:.3g} steps, about {n_steps * 4e-5 / 3600:.3g} h at 40 us a step; the "
            f"limit is {MAX_STEPS:.0e} steps. Use a larger dt or a shorter duration.")
    n_records = n_steps // record_every + 1
    check_record_bytes(system, cfg, duration, n_records, record_bytes(system, n_records))
    return n_steps, n_records


def check_record_bytes(system: System, cfg: SimulationConfig, duration: float,
                       n_records: int, nbytes: int, what: str = "") -> None:
    """Raises ConfigError when ``nbytes`` of records exceed MAX_RECORD_BYTES."""
    if nbytes <= MAX_RECORD_BYTES:
        return
    raise ConfigError(
        f"{config_label(system.config)}: simulation.duration = {duration:g} s "
        f"recorded at simulation.record_rate_hz = {cfg.record_rate_hz:g} is {n_records:.3g} "
        f"records{what}, about {nbytes / 2**30:.3g} GiB (limit "
        f"{MAX_RECORD_BYTES / 2**30:g} GiB). Record less often or simulate less.")


def result_width(system: System) -> int:
    """Floats per record in a Result: the recorded channels and time
    (:func:`~uvms_pin.sim.recorder.record_width`) and the arrays
    :func:`~uvms_pin.sim.results.result_from_records` derives from them (eta 6, q n, nu 6,
    qdot n), telemetry aside."""
    return record_width(system) + 6 + (system.model.nq - 7) + 6 + (system.nv - 6)
