"""Soak: many short campaign runs on 2 cores, a kill -9 midway, and proof nothing is lost.

    python benchmarks/soak.py --runs 1000 --jobs 2 --out out/soak --duration 1.0 --seed 28
    python benchmarks/soak.py --runs 40 --duration 0.5      # the test's size (under a minute)

Issue 28, point 5.  A campaign has one base config, so the runs are split over the
campaigns of :data:`PARTS` (:func:`part_sizes`): the paper's schemes 1 and 2 and the
BlueROV2 Heavy + Alpha 5 hover and push, shortened to ``--duration`` s and recorded at
20 Hz, with random parameters (restoring estimates, gains, added mass, currents, floor
stiffness, sensor noise, seeds) and random faults: a thruster off / stuck / efficiency /
reversed (a ``fault`` axis), a force-sensor bias and dropout, a current gust, a locked
joint with pose, encoder and velocity faults under detected knowledge (drawn values and
times).  2 % of the runs (at least 2) diverge on purpose: a 200-400 m/s current gust
at a drawn time trips the divergence checks within 0.1 s.  Each part runs as its own
``python -m uvms_pin.campaign`` (``uvms-pin sweep``) process on ``--jobs`` local worker
processes, one part after the other; every sweep's folder is ``OUT/parts/<part>/out``.

When ``--kill-at`` of all the runs have a record, the sweep running then gets SIGKILL (it
has at least one record of its part and not all); it is resumed (``--resume``), and that
part is run again, uninterrupted, into ``OUT/parts/<part>/reference``.  Checks (a failure
is a line of the report, ``OUT/soak.md``, and the exit status is 1):

* nothing lost: every planned run of every part has one record file and one row of
  ``results.csv``; every record parses and has every field (:data:`RECORD_FIELDS`), its
  run's config hash and parameters; an ``ok`` record has metrics and no error, and its row
  holds the same status, error, parameters and metrics; campaign.json and report.md are
  readable (results.parquet too, with pyarrow).  A run writes nothing else: its record is
  its output (uvms_pin.campaign.run).
* diverged: a ``SimulationDiverged`` record has ``diverged_at_s``, the time its error
  states; every run of the ``diverge`` part diverged, within :data:`DIVERGE_WITHIN_S` after
  its gust began; no run of another part failed in any other way (their configs are
  valid).
* kill and resume: the killed sweep's workers end within 5 s (their watchdog); the records
  saved before the kill are kept byte for byte and only the other runs run; the resumed
  table equals the uninterrupted one in every column but ``wall_time_s``, and the records
  in every field but ``wall_time_s`` and ``metrics.real_time_factor``: both are the run's
  wall-clock speed, which measures the machine, not the run (the table leaves
  ``real_time_factor`` out for that reason: uvms_pin.campaign.table).
* memory: every worker process of every sweep is sampled every 0.1 s
  (``/proc/<pid>/status``: VmRSS, VmHWM).  Its peak must stay under
  :data:`PEAK_RSS_BOUND_MB`, and, for a worker that made :data:`WARMUP_RUNS` +
  :data:`MIN_RUNS_FOR_GROWTH` runs or more, its growth -- the largest RSS over the last
  20 % of its runs after the warm-up minus the largest over the first 20 % -- must stay
  under :data:`RSS_GROWTH_BOUND_MB`.  Both are reported per worker, with the sweep
  process's own peak (not bounded: it holds every record and draws the report).

The bounds (measured 2026-12-22 on the 2-core x86_64 development machine, Python 3.11).
A worker peaks at 218-228 MB (Python, Pinocchio, numba kernels, one run); 512 MB is more
than twice that, so two workers and the sweep fit in 1.5 GB, and a worker that doubles
fails.  A worker's RSS steps up by up to 7 MB within its first few runs (code paths met
the first time: the push's first contact or fault kinds), then stays flat: +0.1 MB over
the 29 runs after the warm-up of a 39-run sweep.  A leak of what a run builds -- its
simulator and result kept alive -- costs 0.36-0.62 MB a run (measured by keeping them, in
one process), so between the windows of a 1000-run soak's part of 196 runs (98 a worker
on 2 workers: the windows' ends about 70 runs apart) a leak shows 25-43 MB, in its largest
(294 runs, 147 a worker, about 110 apart) 40-68 MB; its smallest (98 runs, 49 a worker,
about 30 apart) would show 11-19 MB, so there the bound may miss it, and the larger parts,
whose workers run the same code, are the ones that catch it.  16 MB lies between: twice
the warm-up step, below the leak of every part but the smallest.  The 40-run test's
workers make 1-8 runs, too few to judge growth; it checks the peaks, and the growth check
on synthetic traces (a leak of 0.5 MB a run fails).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import yaml

from uvms_pin.campaign.table import csv_cell

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = ROOT / "configs"

#: a worker's peak RSS may not exceed this [MB] (see the module docstring)
PEAK_RSS_BOUND_MB = 512.0
#: a worker's RSS may not grow by more than this from early to late in its life [MB]
RSS_GROWTH_BOUND_MB = 16.0
#: runs a worker makes before its RSS counts as "early" (imports, first-run caches and
#: code paths: measured, a worker gains ~7 MB over its first ~10 runs, then nothing)
WARMUP_RUNS = 10
#: runs a worker must make after its warm-up to be judged on growth
MIN_RUNS_FOR_GROWTH = 20
#: how often the sweep's processes are sampled [s]
SAMPLE_PERIOD_S = 0.1
#: how long the killed sweep's workers may outlive it [s] (their watchdog polls at 0.5 s)
WORKER_EXIT_TIMEOUT_S = 5.0
#: a diverging run must be recorded within this of its gust's start [s]: the speed limit
#: trips within a step, the growth check (every 10 steps of 5 ms) within two of its blocks
DIVERGE_WITHIN_S = 0.1
#: the fields every run record holds (uvms_pin.campaign.run + executors.run_task)
RECORD_FIELDS = ("run", "status", "error", "metrics", "warnings", "wall_time_s",
                 "config_hash", "parameters", "uvms_pin_version")
#: table columns and record fields left out when tables are compared: the wall time
#: measures the machine, not the run
TIMING_FIELDS = ("wall_time_s",)
#: metrics of a record left out when records are compared (the table leaves them out too:
#: uvms_pin.campaign.table.TIMING_METRICS)
TIMING_METRICS = ("real_time_factor",)
DIVERGED = "SimulationDiverged"
MARKER = "soak.json"


# ----------------------------------------------------------------------------- the campaigns


@dataclass(frozen=True)
class Part:
    """One campaign of the soak: a shipped base config, its random parameters and fault."""

    name: str
    base: str                                    # a file of configs/
    weight: float                                # share of the runs
    faults: str                                  # what goes wrong, for the report
    make: Callable[[float], tuple[dict, list[dict]]]  # duration -> (overrides, parameters)
    diverges: bool = False                       # every run must diverge


def _thrusters(duration: float, names: Iterable[str]) -> dict:
    """A fault axis: one thruster of ``names``, any kind, starting over 10-80 % of the run."""
    return {"name": "thruster_fault", "path": "faults", "distribution": "fault",
            "names": list(names), "kinds": ["off", "stuck", "efficiency", "reversed"],
            "low": 0.1 * duration, "high": 0.8 * duration, "factor": 0.5}


def _current(high: float) -> dict:
    return {"name": "current", "path": "system.current.velocity",
            "distribution": "horizontal", "low": 0.0, "high": high}


def _floor(path: str = "system.contacts[0].stiffness") -> dict:
    return {"name": "floor_k", "path": path, "distribution": "log_uniform",
            "low": 3.0e3, "high": 3.0e4}


def _start(duration: float, low: float, high: float, name: str = "fault_start") -> dict:
    return {"name": name, "path": "faults[0].start", "distribution": "uniform",
            "low": low * duration, "high": high * duration}


T200S = [f"t{i}" for i in range(1, 9)]


def _paper_sensor(d: float) -> tuple[dict, list[dict]]:
    bias = {"component": "force_sensor", "kind": "bias", "value": [0.0, 0.0, 0.0],
            "start": 0.5 * d}
    dropout = {"component": "force_sensor", "kind": "dropout", "start": 0.2 * d,
               "end": 0.6 * d}
    return {"faults": [bias, dropout]}, [
        {"name": "restoring_factors", "path": "control.motion_controller.params.initial_factors",
         "distribution": "relative_uniform", "error": 0.1, "nominal": 1.0, "size": 16},
        _current(0.2), _floor(),
        {"name": "bias", "path": "faults[0].value", "distribution": "uniform",
         "low": -20.0, "high": 20.0, "size": 3},
        _start(d, 0.0, 0.8, name="bias_start"),
        {"name": "dropout_start", "path": "faults[1].start", "distribution": "uniform",
         "low": 0.05 * d, "high": 0.45 * d},
        {"name": "dropout_end", "path": "faults[1].end", "distribution": "uniform",
         "low": 0.5 * d, "high": 0.95 * d},
        {"name": "noise_std", "path": "system.sensors.force.noise_std",
         "distribution": "uniform", "low": 0.0, "high": 2.0},
        {"name": "noise_seed", "path": "system.sensors.force.seed", "distribution": "seed"}]


def _hover_thrusters(d: float) -> tuple[dict, list[dict]]:
    return {"system.actuators.fault_knowledge": "ideal"}, [
        _thrusters(d, T200S), _current(0.3),
        {"name": "k_d", "path": "control.motion_controller.params.k_d",
         "distribution": "relative_uniform", "error": 0.3},
        {"name": "added_mass", "path": "system.hydrodynamics.links.vehicle.added_mass",
         "distribution": "relative_uniform", "error": 0.2, "nominal": "model"}]


def _push_thrusters(d: float) -> tuple[dict, list[dict]]:
    return {}, [
        _thrusters(d, T200S), _current(0.1), _floor(),
        {"name": "k_fp", "path": "control.force_scheme.params.k_fp",
         "distribution": "relative_uniform", "error": 0.2},
        {"name": "restoring_seed", "path": "control.motion_controller.params.seed",
         "distribution": "seed"}]


def _push_state_faults(d: float) -> tuple[dict, list[dict]]:
    """The push with a locked elbow, a pose dropout, biased encoders and lagging velocities,
    the faults known by detection (the detector watches the T200s' currents)."""
    faults = [{"component": "joint", "name": "alpha_axis_c", "kind": "locked",
               "start": 0.5 * d},
              {"component": "vehicle_pose", "kind": "dropout", "start": 0.2 * d,
               "end": 0.4 * d},
              {"component": "joint_encoders", "kind": "bias", "value": [0.0] * 4,
               "start": 0.3 * d},
              # 1 period: 2 (10 ms) make the push's adaptive VD loop unstable (docs/faults.md)
              {"component": "velocity", "kind": "delay", "periods": 1, "start": 0.1 * d}]
    return {"faults": faults, "system.actuators.fault_knowledge": "detected"}, [
        _start(d, 0.1, 0.9, name="lock_start"),
        {"name": "pose_dropout_start", "path": "faults[1].start", "distribution": "uniform",
         "low": 0.05 * d, "high": 0.45 * d},
        {"name": "pose_dropout_end", "path": "faults[1].end", "distribution": "uniform",
         "low": 0.5 * d, "high": 0.95 * d},
        {"name": "encoder_bias", "path": "faults[2].value", "distribution": "uniform",
         "low": -0.02, "high": 0.02, "size": 4},
        {"name": "delay_start", "path": "faults[3].start", "distribution": "uniform",
         "low": 0.0, "high": 0.8 * d},
        _current(0.1), _floor()]


def _paper_gust(d: float) -> tuple[dict, list[dict]]:
    fault = {"component": "current", "kind": "gust", "value": [0.0, 0.0, 0.0],
             "ramp_s": 0.2 * d, "start": 0.3 * d}
    return {"faults": [fault]}, [
        {"name": "gust", "path": "faults[0].value", "distribution": "horizontal",
         "low": 0.0, "high": 0.3},
        _start(d, 0.1, 0.6), _floor(),
        {"name": "z0", "path": "initial_state.position[2]", "distribution": "normal",
         "mean": -0.01, "std": 0.002}]


def _diverge(d: float) -> tuple[dict, list[dict]]:
    fault = {"component": "current", "kind": "gust", "value": [300.0, 0.0, 0.0],
             "start": 0.5 * d}
    return {"faults": [fault]}, [
        {"name": "gust", "path": "faults[0].value", "distribution": "horizontal",
         "low": 200.0, "high": 400.0},
        _start(d, 0.3, 0.7, name="gust_start")]


#: the soak's campaigns, in the order they run (the largest where the kill falls)
PARTS = (
    Part("paper_sensor", "paper_scheme2.yaml", 0.2, "force-sensor bias and dropout",
         _paper_sensor),
    Part("hover_thrusters", "bluerov2_alpha5_hover.yaml", 0.2,
         "thruster off/stuck/efficiency/reversed, ideal knowledge", _hover_thrusters),
    Part("push_thrusters", "bluerov2_alpha5_push.yaml", 0.3,
         "thruster off/stuck/efficiency/reversed, no knowledge", _push_thrusters),
    Part("push_state_faults", "bluerov2_alpha5_push.yaml", 0.1,
         "locked elbow, pose dropout, encoder bias, velocity delay; detected knowledge",
         _push_state_faults),
    Part("paper_gust", "paper_scheme1.yaml", 0.2, "current gust", _paper_gust),
    Part("diverge", "paper_scheme1.yaml", 0.0, "200-400 m/s current gust (diverges)",
         _diverge, diverges=True),
)


def part_sizes(n_runs: int, parts: tuple[Part, ...] = PARTS) -> dict[str, int]:
    """Runs per part: 2 % (at least 2) diverge, the rest by weight (largest remainders),
    at least one each.

    Raises:
        ValueError: fewer runs than parts + 1.
    """
    if n_runs < len(parts) + 1:
        raise ValueError(f"a soak needs at least {len(parts) + 1} runs, got {n_runs}.")
    n_div = max(2, round(0.02 * n_runs)) if any(p.diverges for p in parts) else 0
    rest = [p for p in parts if not p.diverges]
    total_w = sum(p.weight for p in rest)
    share = {p.name: (n_runs - n_div) * p.weight / total_w for p in rest}
    sizes = {name: max(1, math.floor(s)) for name, s in share.items()}
    by_remainder = sorted(share, key=lambda n: share[n] - math.floor(share[n]), reverse=True)
    k = 0
    while sum(sizes.values()) < n_runs - n_div:
        sizes[by_remainder[k % len(by_remainder)]] += 1
        k += 1
    while sum(sizes.values()) > n_runs - n_div:  # the max(1, ...) took from the others
        sizes[max(sizes, key=sizes.get)] -= 1
    sizes.update({p.name: n_div for p in parts if p.diverges})
    return {p.name: sizes[p.name] for p in parts}


def soak_campaign(part: Part, samples: int, duration: float, seed: int) -> dict:
    """The campaign mapping of one part: ``samples`` random runs of ``duration`` s."""
    overrides, parameters = part.make(duration)
    return {"name": f"soak_{part.name}", "description": f"soak: {part.faults}",
            "base": str(CONFIGS / part.base), "samples": samples, "seed": seed,
            "sampling": "random",
            "overrides": {"simulation.duration": duration,
                          "simulation.record_rate_hz": 20.0, **overrides},
            "parameters": parameters,
            "criteria": {"upright": "abs(final_roll_deg) < 90"}}


# ----------------------------------------------------------------------------- processes


@dataclass
class WorkerTrace:
    """RSS samples of one worker process: (time [s], VmRSS [kB], records its sweep had
    saved), its VmHWM [kB], and the number of workers of its sweep (records / workers =
    runs a worker)."""

    pid: int
    samples: list[tuple[float, int, int]] = field(default_factory=list)
    hwm_kb: int = 0
    workers: int = 1

    def summary(self) -> dict[str, Any]:
        """Peak RSS [MB]; the runs a worker made while it lived (its sweep's records over
        its workers); and, past :data:`WARMUP_RUNS` with at least
        :data:`MIN_RUNS_FOR_GROWTH` runs after them, the largest RSS over the first 20 % of
        those runs (early), over the last 20 % (late), and late - early [MB] (else None)."""
        peak = max([self.hwm_kb, *(s[1] for s in self.samples)]) / 1024
        out = {"pid": self.pid, "peak_mb": peak, "runs_seen": 0, "early_mb": None,
               "late_mb": None, "growth_mb": None}
        if len(self.samples) < 2:
            return out
        r0, r1 = self.samples[0][2], self.samples[-1][2]
        out["runs_seen"] = (r1 - r0) // self.workers
        warm = r0 + WARMUP_RUNS * self.workers
        span = r1 - warm
        if span < MIN_RUNS_FOR_GROWTH * self.workers:
            return out
        early = [s[1] for s in self.samples if warm <= s[2] <= warm + 0.2 * span]
        late = [s[1] for s in self.samples if s[2] >= r1 - 0.2 * span]
        if early and late:
            out["early_mb"], out["late_mb"] = max(early) / 1024, max(late) / 1024
            out["growth_mb"] = out["late_mb"] - out["early_mb"]
        return out


@dataclass
class SweepRun:
    """One ``uvms-pin sweep`` process: what it did and what its workers used."""

    label: str
    command: list[str]
    returncode: int | None = None
    wall_s: float = 0.0
    killed: bool = False
    records_at_kill: int | None = None
    executed: int | None = None                  # "... N run now ..." of its output
    workers: dict[int, WorkerTrace] = field(default_factory=dict)
    parent_peak_mb: float = 0.0
    alive_after_kill: list[int] = field(default_factory=list)


def _status_kb(pid: int) -> tuple[int, int] | None:
    """VmRSS and VmHWM [kB] of a process, None when it is gone."""
    try:
        text = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return None
    values = dict(re.findall(r"^(VmRSS|VmHWM):\s+(\d+) kB", text, re.M))
    if "VmRSS" not in values:
        return None                              # a zombie
    return int(values["VmRSS"]), int(values.get("VmHWM", 0))


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (from /proc/*/stat)."""
    out = []
    for entry in os.scandir("/proc"):
        if not entry.name.isdigit():
            continue
        try:
            stat = Path(entry.path, "stat").read_text()
        except OSError:
            continue
        if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
            out.append(int(entry.name))
    return out


def _is_worker(pid: int) -> bool:
    """A process pool worker (not the resource tracker) by its command line."""
    try:
        cmdline = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ")
    except OSError:
        return False
    return b"spawn_main" in cmdline and b"resource_tracker" not in cmdline


def count_records(runs_dir: Path) -> int:
    """The run records in ``runs_dir`` (run_NNNNN.json; temporary files not counted)."""
    try:
        return sum(1 for e in os.scandir(runs_dir)
                   if e.name.startswith("run_") and e.name.endswith(".json"))
    except FileNotFoundError:
        return 0


def run_sweep(label: str, command: list[str], runs_dir: Path, log: Path,
              kill_when: Callable[[int], bool] | None = None) -> SweepRun:
    """Run one sweep process to its end, sampling its workers' RSS; SIGKILL it as soon as
    ``kill_when(records saved)`` is true, then wait for its workers to end."""
    sweep = SweepRun(label, command)
    t0 = time.perf_counter()
    with open(log, "w") as out:
        proc = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT)
        try:
            while True:
                done = proc.poll() is not None
                n = count_records(runs_dir)
                now = time.perf_counter() - t0
                for pid in _children(proc.pid):
                    if pid not in sweep.workers and not _is_worker(pid):
                        continue
                    status = _status_kb(pid)
                    if status is not None:
                        trace = sweep.workers.setdefault(pid, WorkerTrace(pid))
                        trace.samples.append((now, status[0], n))
                        trace.hwm_kb = max(trace.hwm_kb, status[1])
                own = _status_kb(proc.pid)
                if own is not None:
                    sweep.parent_peak_mb = max(sweep.parent_peak_mb, own[1] / 1024)
                if done:
                    break
                if kill_when is not None and kill_when(n):
                    proc.send_signal(signal.SIGKILL)
                    proc.wait()
                    sweep.killed, sweep.records_at_kill = True, count_records(runs_dir)
                    break
                time.sleep(SAMPLE_PERIOD_S)
        finally:
            if proc.poll() is None:              # an error of ours: leave nothing running
                proc.kill()
                proc.wait()
    sweep.returncode = proc.returncode
    sweep.wall_s = time.perf_counter() - t0
    for trace in sweep.workers.values():
        trace.workers = len(sweep.workers)
    if sweep.killed:
        sweep.alive_after_kill = _wait_gone(list(sweep.workers), WORKER_EXIT_TIMEOUT_S)
    match = re.search(r"\((\d+) failed; (\d+) run now", log.read_text(errors="replace"))
    sweep.executed = int(match.group(2)) if match else None
    return sweep


def _wait_gone(pids: list[int], timeout_s: float) -> list[int]:
    """The processes of ``pids`` still running after ``timeout_s`` (those are then killed:
    the soak leaves nothing behind)."""
    deadline = time.monotonic() + timeout_s
    alive = pids
    while alive and time.monotonic() < deadline:
        time.sleep(0.1)
        alive = [p for p in alive if _status_kb(p) is not None and _is_worker(p)]
    for pid in alive:
        with contextlib.suppress(OSError):
            os.kill(pid, signal.SIGKILL)
    return alive


def sweep_command(campaign: Path, out: Path, jobs: int, resume: bool = False) -> list[str]:
    """``python -m uvms_pin.campaign CAMPAIGN --jobs N --out OUT [--resume]``."""
    cmd = [sys.executable, "-m", "uvms_pin.campaign", str(campaign), "--jobs", str(jobs),
           "--out", str(out)]
    return [*cmd, "--resume"] if resume else cmd


# ----------------------------------------------------------------------------- checks


@dataclass
class PartCheck:
    """What one part's output folder holds, and what is wrong with it."""

    name: str
    planned: int = 0
    records: int = 0
    rows: int = 0
    ok: int = 0
    diverged: int = 0
    failed: int = 0                              # failed, not diverged
    stray_tmp: int = 0                           # temporary files a kill left (harmless)
    problems: list[str] = field(default_factory=list)


def _stated_time(error: str) -> float | None:
    match = re.search(r" at t = ([0-9.eE+-]+) s", error)
    return float(match.group(1)) if match else None


def check_part(name: str, campaign: Path, out: Path, diverges: bool = False) -> PartCheck:
    """Check one part's folder against its campaign (see the module docstring): every
    planned run has one readable, complete record and one matching row."""
    from uvms_pin.campaign import load_campaign, make_plan, read_csv
    from uvms_pin.campaign.table import flatten_metrics

    check = PartCheck(name)
    bad = check.problems.append
    spec = load_campaign(campaign)
    plan = make_plan(spec, dry_run=False)
    duration = float(spec.overrides["simulation.duration"])
    check.planned = len(plan.runs)
    runs_dir = out / "runs"
    check.stray_tmp = len(list(runs_dir.glob("*.tmp")))
    records: dict[int, dict] = {}
    for run in plan.runs:
        path = runs_dir / f"run_{run.index:05d}.json"
        if not path.is_file():
            bad(f"{name}: run {run.index} lost: no record {path.name}")
            continue
        try:
            record = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            bad(f"{name}: run {run.index}: record {path.name} unreadable ({exc})")
            continue
        missing = [k for k in RECORD_FIELDS if k not in record]
        if missing:
            bad(f"{name}: run {run.index}: record lacks {missing}")
            continue
        records[run.index] = record
        if record["run"] != run.index:
            bad(f"{name}: {path.name} holds run {record['run']}")
        if record["config_hash"] != run.config_hash:
            bad(f"{name}: run {run.index}: config hash {record['config_hash']} is not the "
                f"plan's {run.config_hash}")
        if record["parameters"] != run.columns:
            bad(f"{name}: run {run.index}: parameters differ from the plan's")
        error = record["error"]
        if record["status"] == "ok":
            check.ok += 1
            if error is not None or not isinstance(record["metrics"], dict) or not record[
                    "metrics"] or not record["wall_time_s"] > 0:
                bad(f"{name}: run {run.index}: an ok record without metrics or with an error")
            if diverges:
                bad(f"{name}: run {run.index} was meant to diverge and finished")
        elif record["status"] == "failed" and isinstance(error, str) and error:
            if record["metrics"] is not None:
                bad(f"{name}: run {run.index}: a failed record with metrics")
            if error.startswith(DIVERGED):
                check.diverged += 1
                t = record.get("diverged_at_s")
                stated = _stated_time(error)
                if not isinstance(t, float) or not 0.0 <= t <= duration:
                    bad(f"{name}: run {run.index}: diverged, diverged_at_s = {t!r}")
                elif stated is None or abs(t - stated) > 5e-5:
                    bad(f"{name}: run {run.index}: diverged_at_s {t} but the error says "
                        f"{stated}")
                elif diverges:
                    start = float(run.columns["gust_start"])
                    if not start <= t <= start + DIVERGE_WITHIN_S:
                        bad(f"{name}: run {run.index}: diverged at {t} s, its gust at "
                            f"{start} s")
            else:
                check.failed += 1
                bad(f"{name}: run {run.index} failed: {error}")
            if diverges and not error.startswith(DIVERGED):
                bad(f"{name}: run {run.index} was meant to diverge: {error}")
        else:
            bad(f"{name}: run {run.index}: status {record['status']!r}, error {error!r}")
    check.records = len(records)
    _check_table(check, out, plan, records, flatten_metrics, read_csv)
    return check


def _check_table(check: PartCheck, out: Path, plan, records: Mapping[int, dict],
                 flatten_metrics, read_csv) -> None:
    """results.csv: one row per planned run, matching its record; the other outputs."""
    name, bad = check.name, check.problems.append
    try:
        manifest = json.loads((out / "campaign.json").read_text())
        if manifest["n_runs"] != len(plan.runs):
            bad(f"{name}: campaign.json says {manifest['n_runs']} runs")
    except (OSError, ValueError, KeyError) as exc:
        bad(f"{name}: campaign.json unreadable ({exc})")
    report = out / "report.md"
    if not report.is_file() or not report.read_text().strip():
        bad(f"{name}: report.md missing or empty")
    try:
        header, rows = read_csv(out / "results.csv")
    except (OSError, StopIteration, ValueError) as exc:
        bad(f"{name}: results.csv unreadable ({exc})")
        return
    col = {c: k for k, c in enumerate(header)}
    check.rows = len(rows)
    by_run: dict[int, list[str]] = {}
    for row in rows:
        if len(row) != len(header):
            bad(f"{name}: results.csv: a row of {len(row)} cells, header {len(header)}")
            continue
        index = int(row[col["run"]])
        if index in by_run:
            bad(f"{name}: results.csv: run {index} twice")
        by_run[index] = row
    planned = {r.index for r in plan.runs}
    for index in sorted(planned - set(by_run)):
        bad(f"{name}: run {index} lost: no row in results.csv")
    for index in sorted(set(by_run) - planned):
        bad(f"{name}: results.csv: a row for run {index}, which is not planned")
    for index, record in records.items():
        row = by_run.get(index)
        if row is None:
            continue
        expected = {"status": record["status"], "error": record["error"],
                    **record["parameters"]}
        if record["status"] == "ok":
            expected.update(flatten_metrics(record["metrics"]))
        for key, value in expected.items():
            if key not in col:
                bad(f"{name}: results.csv has no column {key!r}")
                break
            if row[col[key]] != csv_cell(value):
                bad(f"{name}: run {index}: results.csv {key} = {row[col[key]]!r}, the "
                    f"record's {csv_cell(value)!r}")
                break
    parquet = out / "results.parquet"
    if parquet.exists():
        try:
            import pyarrow.parquet as pq

            runs = pq.read_table(parquet).to_pydict()["run"]
            if sorted(runs) != sorted(planned):
                bad(f"{name}: results.parquet holds runs other than the plan's")
        except ImportError:
            pass
        except Exception as exc:  # any reader error is a broken output
            bad(f"{name}: results.parquet unreadable ({exc})")


def compare_outputs(resumed: Path, reference: Path) -> list[str]:
    """How a killed-and-resumed folder differs from an uninterrupted one: the tables in
    every column but :data:`TIMING_FIELDS`, the records in every field but those."""
    from uvms_pin.campaign import read_csv

    problems = []
    tables = []
    for out in (resumed, reference):
        header, rows = read_csv(out / "results.csv")
        keep = [k for k, c in enumerate(header) if c not in TIMING_FIELDS]
        tables.append(([header[k] for k in keep],
                       sorted(([r[k] for k in keep] for r in rows), key=lambda r: int(r[0]))))
    (h1, rows1), (h2, rows2) = tables
    if h1 != h2:
        problems.append(f"resumed table's columns differ: {sorted(set(h1) ^ set(h2))}")
    elif len(rows1) != len(rows2):
        problems.append(f"resumed table has {len(rows1)} rows, the reference {len(rows2)}")
    else:
        for r1, r2 in zip(rows1, rows2, strict=True):
            diff = [h1[k] for k, (a, b) in enumerate(zip(r1, r2, strict=True)) if a != b]
            if diff:
                problems.append(f"resumed table, run {r1[0]}: {diff[:5]} differ from the "
                                "reference")
    for path in sorted((reference / "runs").glob("run_*.json")):
        other = resumed / "runs" / path.name
        if not other.is_file():
            continue                             # check_part reports it
        a, b = json.loads(other.read_text()), json.loads(path.read_text())
        for record in (a, b):
            for key in TIMING_FIELDS:
                record.pop(key, None)
            for key in TIMING_METRICS:
                (record.get("metrics") or {}).pop(key, None)
        if a != b:
            problems.append(f"resumed record {path.name} differs from the reference in "
                            f"{sorted(k for k in a.keys() | b.keys() if a.get(k) != b.get(k))}")
    return problems


def check_memory(sweeps: Iterable[SweepRun], peak_bound_mb: float = PEAK_RSS_BOUND_MB,
                 growth_bound_mb: float = RSS_GROWTH_BOUND_MB) -> list[str]:
    """A line for each worker whose peak RSS or growth exceeds its bound."""
    problems = []
    n_workers = 0
    for sweep in sweeps:
        for trace in sweep.workers.values():
            n_workers += 1
            s = trace.summary()
            if s["peak_mb"] > peak_bound_mb:
                problems.append(f"{sweep.label}: worker {s['pid']} peaked at "
                                f"{s['peak_mb']:.0f} MB (bound {peak_bound_mb:g} MB)")
            if s["growth_mb"] is not None and s["growth_mb"] > growth_bound_mb:
                problems.append(f"{sweep.label}: worker {s['pid']} grew by "
                                f"{s['growth_mb']:.1f} MB over {s['runs_seen']} runs "
                                f"(bound {growth_bound_mb:g} MB)")
    if n_workers == 0:
        problems.append("no worker process was observed: RSS not measured")
    return problems


# ----------------------------------------------------------------------------- the soak


@dataclass
class SoakResult:
    """Everything a soak measured and found."""

    out: Path
    n_runs: int
    jobs: int
    duration: float
    seed: int
    kill_at: float
    wall_s: float = 0.0
    sizes: dict[str, int] = field(default_factory=dict)
    parts: list[PartCheck] = field(default_factory=list)
    sweeps: list[SweepRun] = field(default_factory=list)
    killed_part: str | None = None
    kept_before_kill: int = 0
    problems: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """Every check held."""
        return not self.problems


def prepare_out(out: Path, overwrite: bool = True) -> None:
    """Make ``out`` empty: a folder a soak wrote (its marker file) is cleared; another
    non-empty folder is refused.

    Raises:
        FileExistsError: ``out`` holds files and is not a soak's, or ``overwrite`` is off.
    """
    if out.exists() and any(out.iterdir()):
        if not (overwrite and (out / MARKER).is_file()):
            raise FileExistsError(f"{out} is not empty and not a soak's folder (no "
                                  f"{MARKER}): choose another --out.")
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)


def run_soak(out: str | Path, n_runs: int = 1000, jobs: int = 2, duration: float = 1.0,
             seed: int = 28, kill_at: float = 0.5, parts: tuple[Part, ...] = PARTS,
             overwrite: bool = True) -> SoakResult:
    """Run the soak into ``out`` and check it (see the module docstring).

    Args:
        out: the soak's folder: ``parts/<part>/{campaign.yaml, out/, reference/}``.
        n_runs: runs in all, split over ``parts``.
        jobs: worker processes of each sweep.
        duration: simulated time of each run [s].
        seed: the campaigns' seeds follow from it.
        kill_at: SIGKILL the sweep running when this fraction of the runs have a record
            (0: no kill, no reference run).
        overwrite: clear ``out`` if a soak wrote it before.
    """
    out = Path(out).resolve()
    sizes = part_sizes(n_runs, parts)
    prepare_out(out, overwrite)
    result = SoakResult(out, n_runs, jobs, duration, seed, kill_at, sizes=sizes)
    (out / MARKER).write_text(json.dumps({"n_runs": n_runs, "jobs": jobs, "duration": duration,
                                          "seed": seed, "kill_at": kill_at,
                                          "sizes": result.sizes}, indent=1) + "\n")
    t0 = time.perf_counter()
    target = math.ceil(kill_at * n_runs) if kill_at > 0 else None
    saved_before = 0
    for k, part in enumerate(parts):
        folder = out / "parts" / part.name
        folder.mkdir(parents=True)
        campaign = folder / "campaign.yaml"
        n = result.sizes[part.name]
        data = soak_campaign(part, n, duration, seed * 100 + k)
        campaign.write_text(yaml.safe_dump(data, sort_keys=False))
        runs_dir = folder / "out" / "runs"
        kill_when = None
        if target is not None and result.killed_part is None:
            def kill_when(saved: int, n=n, before=saved_before) -> bool:
                return before + saved >= target and 0 < saved < n
        sweep = run_sweep(part.name, sweep_command(campaign, folder / "out", jobs), runs_dir,
                          folder / "sweep.log", kill_when)
        result.sweeps.append(sweep)
        if sweep.killed:
            result.killed_part = part.name
            _resume_and_reference(result, part.name, campaign, folder, jobs)
        elif sweep.returncode != 0:
            result.problems.append(f"{part.name}: the sweep exited with {sweep.returncode} "
                                   f"(see {folder / 'sweep.log'})")
        saved_before += n
    result.wall_s = time.perf_counter() - t0
    for part in parts:
        folder = out / "parts" / part.name
        check = check_part(part.name, folder / "campaign.yaml", folder / "out", part.diverges)
        result.parts.append(check)
        result.problems.extend(check.problems)
    if target is not None and result.killed_part is None:
        result.problems.append("the sweep was never killed (no part was running at the "
                               "kill point)")
    result.problems.extend(check_memory(result.sweeps))
    return result


def _resume_and_reference(result: SoakResult, name: str, campaign: Path, folder: Path,
                          jobs: int) -> None:
    """After the kill: resume the part, check what it kept and ran, and run it again
    uninterrupted into ``reference/`` to compare."""
    bad = result.problems.append
    killed = result.sweeps[-1]
    if killed.alive_after_kill:
        bad(f"{name}: workers {killed.alive_after_kill} outlived the killed sweep by "
            f"{WORKER_EXIT_TIMEOUT_S:g} s")
    runs_dir = folder / "out" / "runs"
    kept = {p.name: p.read_bytes() for p in runs_dir.glob("run_*.json")}
    result.kept_before_kill = len(kept)
    if (folder / "out" / "results.csv").exists():
        bad(f"{name}: a table exists before the killed sweep finished")
    resumed = run_sweep(f"{name} (resumed)", sweep_command(campaign, folder / "out", jobs,
                                                           resume=True),
                        runs_dir, folder / "resume.log")
    result.sweeps.append(resumed)
    if resumed.returncode != 0:
        bad(f"{name}: the resumed sweep exited with {resumed.returncode}")
    n = result.sizes[name]
    if resumed.executed != n - len(kept):
        bad(f"{name}: resumed with {len(kept)} of {n} records, it ran {resumed.executed} "
            f"(expected {n - len(kept)})")
    changed = [f for f, data in kept.items() if (runs_dir / f).read_bytes() != data]
    if changed:
        bad(f"{name}: the resume rewrote records saved before the kill: {changed[:5]}")
    reference = run_sweep(f"{name} (reference)", sweep_command(campaign, folder / "reference",
                                                               jobs),
                          folder / "reference" / "runs", folder / "reference.log")
    result.sweeps.append(reference)
    if reference.returncode != 0:
        bad(f"{name}: the reference sweep exited with {reference.returncode}")
        return
    result.problems.extend(f"{name}: {p}" for p in compare_outputs(folder / "out",
                                                                   folder / "reference"))


# ----------------------------------------------------------------------------- report


def memory_summary(sweeps: Iterable[SweepRun]) -> dict[str, Any]:
    """Peak RSS over every worker, and the largest growth over the workers judged [MB]."""
    summaries = [t.summary() for s in sweeps for t in s.workers.values()]
    grown = [s for s in summaries if s["growth_mb"] is not None]
    return {"workers": len(summaries),
            "peak_mb": max((s["peak_mb"] for s in summaries), default=0.0),
            "judged": len(grown),
            "growth_mb": max((s["growth_mb"] for s in grown), default=None),
            "most_runs_seen": max((s["runs_seen"] for s in summaries), default=0)}


def report_markdown(result: SoakResult) -> str:
    """The soak's report: counts per part, the kill and resume, memory, problems."""
    lines = [f"# Soak: {result.n_runs} runs of {result.duration:g} s on {result.jobs} "
             f"processes (seed {result.seed})", "",
             f"Wall time {result.wall_s:.1f} s, {len(result.sweeps)} sweep processes.", "",
             "| part | faults | runs | records | rows | ok | diverged | failed | stray .tmp |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    faults = {p.name: p.faults for p in PARTS}
    for c in result.parts:
        lines.append(f"| {c.name} | {faults.get(c.name, '')} | {c.planned} | {c.records} | "
                     f"{c.rows} | {c.ok} | {c.diverged} | {c.failed} | {c.stray_tmp} |")
    tot = {k: sum(getattr(c, k) for c in result.parts)
           for k in ("planned", "records", "rows", "ok", "diverged", "failed", "stray_tmp")}
    lines.append(f"| **all** | | {tot['planned']} | {tot['records']} | {tot['rows']} | "
                 f"{tot['ok']} | {tot['diverged']} | {tot['failed']} | {tot['stray_tmp']} |")
    lost = [p for p in result.problems if "lost" in p or "unreadable" in p or "lacks" in p]
    lines += ["", f"Nothing lost: **{'no' if lost else 'yes'}**."]
    if result.killed_part is not None:
        killed = next(s for s in result.sweeps if s.killed)
        resumed = next((s for s in result.sweeps if s.label.endswith("(resumed)")), None)
        same = not any("resumed" in p for p in result.problems)
        lines += [f"Kill -9 of the `{result.killed_part}` sweep at {killed.records_at_kill} of "
                  f"{result.sizes[result.killed_part]} records "
                  f"({killed.wall_s:.1f} s in); resumed: kept {result.kept_before_kill}, ran "
                  f"{resumed.executed if resumed else None}; table and records equal to an "
                  f"uninterrupted run (all columns but {', '.join(TIMING_FIELDS)}): "
                  f"**{'yes' if same else 'no'}**."]
    mem = memory_summary(result.sweeps)
    growth = "n/a" if mem["growth_mb"] is None else f"{mem['growth_mb']:+.1f} MB"
    lines += ["", f"Memory: {mem['workers']} worker processes; peak RSS {mem['peak_mb']:.0f} MB "
              f"(bound {PEAK_RSS_BOUND_MB:g} MB); largest growth early -> late {growth} over "
              f"the {mem['judged']} workers that made >= {WARMUP_RUNS} + "
              f"{MIN_RUNS_FOR_GROWTH} runs (bound {RSS_GROWTH_BOUND_MB:g} MB; most runs a "
              f"worker made: {mem['most_runs_seen']}).",
              "", "| sweep | wall [s] | exit | workers | runs a worker | peak RSS [MB] | "
                  "early -> late [MB] | sweep process peak [MB] |",
              "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for s in result.sweeps:
        ws = [t.summary() for t in s.workers.values()]
        seen = "/".join(str(w["runs_seen"]) for w in ws)
        peaks = "/".join(f"{w['peak_mb']:.0f}" for w in ws)
        el = "/".join("-" if w["growth_mb"] is None else
                      f"{w['early_mb']:.0f}->{w['late_mb']:.0f}" for w in ws)
        lines.append(f"| {s.label} | {s.wall_s:.1f} | {s.returncode} | {len(ws)} | {seen} | "
                     f"{peaks} | {el} | {s.parent_peak_mb:.0f} |")
    lines += ["", "## Problems", ""]
    lines += [f"* {p}" for p in result.problems] or ["None: every check held."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """The command line; exit status 1 when a check fails."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=1000, help="runs in all (default 1000)")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--out", type=Path, default=ROOT / "out" / "soak",
                        help="the soak's folder (default out/soak)")
    parser.add_argument("--duration", type=float, default=1.0,
                        help="simulated time of each run [s] (default 1)")
    parser.add_argument("--seed", type=int, default=28)
    parser.add_argument("--kill-at", type=float, default=0.5, metavar="FRACTION",
                        help="kill -9 the sweep when this fraction of runs is saved, then "
                             "resume (default 0.5; 0: no kill)")
    args = parser.parse_args(argv)
    if not 0.0 <= args.kill_at < 1.0:
        parser.error("--kill-at must be in [0, 1)")
    try:
        result = run_soak(args.out, args.runs, args.jobs, args.duration, args.seed,
                          args.kill_at)
    except (FileExistsError, ValueError) as exc:
        parser.error(str(exc))
    text = report_markdown(result)
    (result.out / "soak.md").write_text(text)
    summary = {k: getattr(result, k) for k in (
        "n_runs", "jobs", "duration", "seed", "kill_at", "wall_s", "sizes", "killed_part",
        "kept_before_kill", "problems")}
    summary["parts"] = [asdict(c) for c in result.parts]
    summary["memory"] = memory_summary(result.sweeps)
    summary["workers"] = {s.label: [t.summary() for t in s.workers.values()]
                          for s in result.sweeps}
    (result.out / "soak_summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    traces = {s.label: {str(t.pid): t.samples for t in s.workers.values()}
              for s in result.sweeps}                # (time [s], VmRSS [kB], records)
    (result.out / "rss_traces.json").write_text(json.dumps(traces) + "\n")
    print(text, end="")
    return 0 if result.passed else 1


if __name__ == "__main__":
    raise SystemExit(main())
