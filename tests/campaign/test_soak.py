"""Issue 28, point 5: the soak's short version (benchmarks/soak.py), 40 runs of 0.5 s on 2
processes with a kill -9 of the sweep midway and a resume; nothing may be lost.  And the
checks can fail: a deleted or torn record, a missing row, a changed cell, a divergence
without its time, a leaking worker are each caught.  No timing is asserted."""

from __future__ import annotations

import importlib.util
import json
import shutil
import sys
from pathlib import Path

import pytest
import yaml

from uvms_pin import load_config
from uvms_pin.campaign import load_campaign, make_plan, table

ROOT = Path(__file__).resolve().parents[2]


def _load_soak():
    spec = importlib.util.spec_from_file_location("soak_benchmark",
                                                  ROOT / "benchmarks" / "soak.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module              # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


soak = _load_soak()
N_RUNS = 40


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    return soak.run_soak(tmp_path_factory.mktemp("soak"), n_runs=N_RUNS, jobs=2,
                         duration=0.5, seed=28, kill_at=0.5)


def _copy_part(result, name: str, tmp_path: Path) -> Path:
    folder = tmp_path / name
    shutil.copytree(result.out / "parts" / name, folder)
    return folder


def _check(folder: Path, name: str, diverges: bool = False):
    return soak.check_part(name, folder / "campaign.yaml", folder / "out", diverges)


# ----------------------------------------------------------------------------- the soak


def test_the_short_soak_loses_nothing(result) -> None:
    assert result.problems == [], "\n".join(result.problems)
    assert sum(result.sizes.values()) == N_RUNS
    assert [c.name for c in result.parts] == [p.name for p in soak.PARTS]
    for c in result.parts:
        assert c.planned == c.records == c.rows == result.sizes[c.name]
        assert c.ok + c.diverged == c.planned and c.failed == 0
    assert {c.name: c.diverged for c in result.parts if c.diverged} == {
        "diverge": result.sizes["diverge"]}
    text = soak.report_markdown(result)
    assert "Nothing lost: **yes**" in text and "None: every check held." in text


def test_the_sweep_was_killed_midway_and_resumed(result) -> None:
    name = result.killed_part
    assert name is not None
    killed = next(s for s in result.sweeps if s.killed)
    resumed = next(s for s in result.sweeps if s.label == f"{name} (resumed)")
    n = result.sizes[name]
    assert killed.returncode == -9 and killed.alive_after_kill == []
    assert 0 < result.kept_before_kill < n
    assert resumed.returncode == 0 and resumed.executed == n - result.kept_before_kill
    folder = result.out / "parts" / name
    assert soak.compare_outputs(folder / "out", folder / "reference") == []
    assert "kill -9" in soak.report_markdown(result).lower()


def test_every_worker_was_measured_under_the_bound(result) -> None:
    for sweep in result.sweeps:
        assert len(sweep.workers) == 2, sweep.label     # min(jobs, runs) workers
        for trace in sweep.workers.values():
            s = trace.summary()
            assert 50.0 < s["peak_mb"] < soak.PEAK_RSS_BOUND_MB, (sweep.label, s)
    assert soak.check_memory(result.sweeps) == []


def test_diverged_runs_have_their_time(result) -> None:
    runs = result.out / "parts" / "diverge" / "out" / "runs"
    for path in sorted(runs.glob("run_*.json")):
        record = json.loads(path.read_text())
        assert record["status"] == "failed" and record["error"].startswith("SimulationDiverged")
        start = record["parameters"]["gust_start"]
        assert start <= record["diverged_at_s"] <= start + soak.DIVERGE_WITHIN_S


# ----------------------------------------------------------------------------- it can fail


def test_a_deleted_record_is_lost(result, tmp_path: Path) -> None:
    folder = _copy_part(result, "paper_gust", tmp_path)
    assert _check(folder, "paper_gust").problems == []
    (folder / "out" / "runs" / "run_00003.json").unlink()
    problems = _check(folder, "paper_gust").problems
    assert problems == ["paper_gust: run 3 lost: no record run_00003.json"]


def test_a_torn_record_and_a_missing_row_are_caught(result, tmp_path: Path) -> None:
    folder = _copy_part(result, "paper_sensor", tmp_path)
    record = folder / "out" / "runs" / "run_00001.json"
    record.write_text(record.read_text()[:40])
    csv = folder / "out" / "results.csv"
    lines = csv.read_text().splitlines(keepends=True)
    csv.write_text("".join(line for line in lines if not line.startswith("5,")))
    problems = _check(folder, "paper_sensor").problems
    assert any("run 1: record run_00001.json unreadable" in p for p in problems), problems
    assert "paper_sensor: run 5 lost: no row in results.csv" in problems


def test_a_record_without_a_field_or_with_other_metrics_is_caught(result, tmp_path) -> None:
    folder = _copy_part(result, "hover_thrusters", tmp_path)
    runs = folder / "out" / "runs"
    record = json.loads((runs / "run_00002.json").read_text())
    del record["config_hash"]
    (runs / "run_00002.json").write_text(json.dumps(record))
    record = json.loads((runs / "run_00004.json").read_text())
    record["metrics"]["final_roll_deg"] += 1.0
    (runs / "run_00004.json").write_text(json.dumps(record))
    problems = _check(folder, "hover_thrusters").problems
    assert any("run 2: record lacks ['config_hash']" in p for p in problems), problems
    assert any("run 4: results.csv final_roll_deg" in p for p in problems), problems


def test_a_divergence_without_its_time_or_an_unexpected_failure_is_caught(result,
                                                                         tmp_path) -> None:
    folder = _copy_part(result, "diverge", tmp_path)
    path = folder / "out" / "runs" / "run_00000.json"
    record = json.loads(path.read_text())
    del record["diverged_at_s"]
    path.write_text(json.dumps(record))
    problems = _check(folder, "diverge", diverges=True).problems
    assert problems == ["diverge: run 0: diverged, diverged_at_s = None"]
    folder = _copy_part(result, "paper_gust", tmp_path)
    path = folder / "out" / "runs" / "run_00000.json"
    record = json.loads(path.read_text())
    record.update(status="failed", error="ValueError: boom", metrics=None)
    path.write_text(json.dumps(record))
    problems = _check(folder, "paper_gust").problems
    assert "paper_gust: run 0 failed: ValueError: boom" in problems


def test_a_changed_cell_differs_from_the_reference_but_not_the_wall_time(result,
                                                                          tmp_path) -> None:
    folder = _copy_part(result, result.killed_part, tmp_path)
    path = folder / "out" / "results.csv"
    header, rows = table.read_csv(path)

    def write(column: str, value: str) -> None:
        rows[0][header.index(column)] = value
        path.write_text(table.table_csv(header, [dict(zip(header, r, strict=True))
                                                 for r in rows]))

    write("wall_time_s", "123.0")                          # excluded: the machine's
    assert soak.compare_outputs(folder / "out", folder / "reference") == []
    write("peak_force_n", "0.5")
    assert soak.compare_outputs(folder / "out", folder / "reference") == [
        f"resumed table, run {rows[0][0]}: ['peak_force_n'] differ from the reference"]


def test_the_memory_check_catches_a_leak_and_a_peak() -> None:
    def sweep(growth_kb_per_run: float, base_kb: int = 230_000):
        trace = soak.WorkerTrace(1234)
        for k in range(200):                      # 200 runs, 2 s each ... one sample a run
            trace.samples.append((2.0 * k, int(base_kb + growth_kb_per_run * k), k))
        return soak.SweepRun("synthetic", [], workers={1234: trace})

    assert soak.check_memory([sweep(0.0)]) == []
    assert soak.check_memory([sweep(10.0)]) == []             # 1.2 MB over the windows
    leak = soak.check_memory([sweep(500.0)])                  # 0.5 MB a run: ~60 MB
    assert len(leak) == 1 and "grew by" in leak[0]
    peak = soak.check_memory([sweep(0.0, base_kb=700 * 1024)])
    assert len(peak) == 1 and "peaked at 700 MB" in peak[0]
    assert soak.check_memory([]) == ["no worker process was observed: RSS not measured"]
    few = soak.WorkerTrace(1, [(0.0, 1000, 0), (1.0, 900_000, 5)])
    assert few.summary()["growth_mb"] is None                 # too few runs to judge


# ----------------------------------------------------------------------------- pieces


def test_excluded_columns_are_the_campaigns_timing_columns() -> None:
    assert soak.TIMING_FIELDS == table.TIMING_COLUMNS
    assert soak.TIMING_METRICS == table.TIMING_METRICS


def test_part_sizes() -> None:
    for n in (7, 40, 100, 1000):
        sizes = soak.part_sizes(n)
        assert sum(sizes.values()) == n and min(sizes.values()) >= 1
        assert sizes["diverge"] == max(2, round(0.02 * n))
    assert soak.part_sizes(1000)["push_thrusters"] == 294
    with pytest.raises(ValueError, match="at least"):
        soak.part_sizes(5)


def test_a_fault_axis_gives_a_factor_to_efficiency_faults_only(tmp_path: Path) -> None:
    """The fix this soak needed in uvms_pin/campaign/plan.py: a fault axis with
    ``factor`` and several kinds gave every kind the factor, and every kind but
    ``efficiency`` was then refused when its run started (a failed run)."""
    data = soak.soak_campaign(soak.PARTS[1], 24, 1.0, 5)      # hover_thrusters: 4 kinds
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    plan = make_plan(load_campaign(path), dry_run=False)
    kinds = set()
    for run in plan.runs:
        [fault] = run.config["faults"]
        kinds.add(fault["kind"])
        assert ("factor" in fault) == (fault["kind"] == "efficiency"), fault
        load_config(run.config, base_dir=ROOT / "configs")    # the config's own checks
    assert kinds == {"off", "stuck", "efficiency", "reversed"}
