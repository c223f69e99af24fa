"""The records' layout is one table (uvms_pin.sim.recorder.RUN_CHANNELS): the Run's buffer, its
record call, the memory guard and the runner's disk estimate all read it, so the guard's
estimate is what a run records."""

from __future__ import annotations

import numpy as np
import pytest

from uvms_pin.errors import ConfigError
from uvms_pin.runner import REPORT_BYTES, build_simulator, estimate_output_bytes
from uvms_pin.sim import run_size as sim_module
from uvms_pin.sim.recorder import RUN_CHANNELS, record_bytes, run_channels
from uvms_pin.sim.run_size import result_width

#: the paper's scheme 2 (telemetry, contact planes) and the BlueROV2 push (thruster models)
CONFIGS = ("paper_scheme2", "bluerov2_alpha5_push")
DERIVED = ("eta", "q", "nu", "qdot")


@pytest.fixture(scope="module", params=CONFIGS)
def finished(request):
    simulator = build_simulator(request.param)
    run = simulator.start(duration=0.05)
    while not run.done:
        run.advance(1000)
    return request.param, simulator, run, run.result()


def test_the_guard_counts_what_a_run_records(finished):
    """Bytes of the recorded channels (the table's and the times) = the guard's estimate;
    with the telemetry, = the guard's check at the first record."""
    name, simulator, run, result = finished
    telemetry = [] if run.telemetry is None else run.telemetry.names
    table = [c.name for c, _ in run_channels(simulator.system)]
    assert set(result.arrays) == {"t", *table, *DERIVED, *telemetry}
    if name == "bluerov2_alpha5_push":
        assert {"thruster_command", "thruster_current"} <= set(table)
    if name == "paper_scheme2":
        assert telemetry
    recorded = sum(result.arrays[k].nbytes for k in ("t", *table))
    estimate = record_bytes(simulator.system, run.n_records)
    assert run.k_record == run.n_records
    assert abs(estimate - recorded) <= 0.01 * recorded
    assert estimate == recorded
    with_telemetry = recorded + sum(result.arrays[k].nbytes for k in telemetry)
    width = sum(np.size(v) for v in run.controller.telemetry().values()) if telemetry else 0
    assert estimate + run.n_records * width * 8 == with_telemetry


def test_the_disk_estimate_reads_the_same_table(finished):
    """Every array of a Result but the telemetry is in result_width, and the runner's
    estimate is that width (doubled for the telemetry) over the config's duration."""
    _, simulator, run, result = finished
    telemetry = set() if run.telemetry is None else set(run.telemetry.names)
    fixed = sum(a.nbytes for k, a in result.arrays.items() if k not in telemetry)
    assert fixed == result_width(simulator.system) * run.n_records * 8
    cfg = simulator.config
    n = round(cfg.duration / cfg.dt) // simulator.record_every + 1
    report = REPORT_BYTES if simulator.system.config.control is not None else 0.0
    assert estimate_output_bytes(simulator) == n * result_width(simulator.system) * 2 * 8 + report
    with_telemetry = sum(a.nbytes for a in result.arrays.values()) * n / run.n_records
    assert estimate_output_bytes(simulator) >= with_telemetry


def test_the_guard_refuses_a_run_just_beyond_the_limit(monkeypatch):
    """The thrust and thruster-model columns count: a limit one byte below the run's
    records refuses it."""
    simulator = build_simulator("bluerov2_alpha5_push")
    n = round(0.05 / simulator.config.dt) // simulator.record_every + 1
    need = record_bytes(simulator.system, n)
    monkeypatch.setattr(sim_module, "MAX_RECORD_BYTES", need)
    simulator.start(duration=0.05)
    monkeypatch.setattr(sim_module, "MAX_RECORD_BYTES", need - 1)
    with pytest.raises(ConfigError, match="records, about"):
        simulator.start(duration=0.05)


def test_the_table_names_are_unique_and_sourced():
    names = [c.name for c in RUN_CHANNELS]
    assert len(names) == len(set(names))
    assert all(c.source and not c.source.startswith(".") for c in RUN_CHANNELS)
