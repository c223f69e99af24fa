"""Campaigns (``uvms-pin sweep``): the same table on every executor, resume after a kill,
failed runs recorded, bad campaign files refused before any run, sampling."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from uvms_pin.campaign import add_sweep_command, load_campaign, make_plan, read_csv, run_campaign
from uvms_pin.campaign import executors as executors_mod
from uvms_pin.campaign.config_paths import parse_path
from uvms_pin.campaign.criteria import parse_criterion
from uvms_pin.campaign.executors import run_task
from uvms_pin.campaign.plan import _lhs
from uvms_pin.errors import ConfigError, UvmsError

ROOT = Path(__file__).resolve().parents[2]
BASE = ROOT / "configs" / "paper_scheme2.yaml"
STIFF = 1.0e12  # [N/m]: unstable at dt = 5 ms (its limit is 16 us): refused before it runs

#: 8 runs of 3 s: two floor stiffnesses that work and one that diverges (grid) x LHS
CAMPAIGN = {
    "name": "test8",
    "base": str(BASE),
    "samples": 2,
    "seed": 7,
    "sampling": "lhs",
    "overrides": {"simulation.duration": 3.0},
    "parameters": [
        {"name": "floor_k", "path": "system.contacts[0].stiffness", "distribution": "grid",
         "values": [5.0e3, 1.0e4, 2.0e4, STIFF]},
        {"name": "factors", "path": "control.motion_controller.params.initial_factors",
         "distribution": "relative_uniform", "error": 0.1, "nominal": 1.0, "size": 16},
        {"name": "current", "path": "system.current.velocity", "distribution": "horizontal",
         "low": 0.0, "high": 0.2},
        {"name": "wall_k", "path": "system.contacts[1].stiffness",
         "distribution": "log_uniform", "low": 3.0e3, "high": 3.0e4},
        {"name": "z0", "path": "initial_state.position[2]", "distribution": "normal",
         "mean": -0.01, "std": 0.002},
        {"name": "noise_seed", "path": "system.sensors.force.seed", "distribution": "seed"},
    ],
    "criteria": {"force": "steady_force_error_max_n.z < 50",
                 "wall": "abs(steady_force_error_n.x) <= 5"},
}


def write_campaign(folder: Path, data: dict, name: str = "campaign.yaml") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def deterministic_rows(out: Path) -> list[list[str]]:
    """The table's rows as text, sorted by run, without the wall time."""
    header, rows = read_csv(out / "results.csv")
    keep = [k for k, c in enumerate(header) if c != "wall_time_s"]
    return [[header[k] for k in keep],
            *sorted(([r[k] for k in keep] for r in rows), key=lambda r: int(r[0]))]


@pytest.fixture(scope="module")
def campaign_file(tmp_path_factory) -> Path:
    return write_campaign(tmp_path_factory.mktemp("campaign"), CAMPAIGN)


@pytest.fixture(scope="module")
def serial_out(campaign_file: Path) -> Path:
    out = campaign_file.parent / "serial"
    outcome = run_campaign(campaign_file, out, serial=True, progress=False)
    assert (outcome.n_runs, outcome.n_finished, outcome.n_executed) == (8, 8, 8)
    return out


# ----------------------------------------------------------------------------- executors


def test_serial_table_and_report(serial_out: Path) -> None:
    header, rows = read_csv(serial_out / "results.csv")
    assert len(rows) == 8 and [int(r[0]) for r in rows] == list(range(8))
    for column in ("run", "status", "pass", "pass.force", "pass.wall", "floor_k", "factors[15]",
                   "factors.rms_rel_error", "current.speed", "current.direction_deg",
                   "wall_k", "z0", "noise_seed", "steady_force_error_max_n.z",
                   "contacts.floor.losses", "error", "wall_time_s"):
        assert column in header, column
    assert "real_time_factor" not in header           # a timing, not a result
    records = sorted((serial_out / "runs").glob("run_*.json"))
    assert [p.name for p in records] == [f"run_{i:05d}.json" for i in range(8)]
    assert not list((serial_out / "runs").glob("*.tmp"))
    report = (serial_out / "report.md").read_text()
    assert "| force | `steady_force_error_max_n.z < 50` |" in report
    for png in ("report_histograms.png", "report_scatter.png"):
        assert (serial_out / png).stat().st_size > 10_000
    pq = pytest.importorskip("pyarrow.parquet")
    table = pq.read_table(serial_out / "results.parquet").to_pydict()
    assert table["run"] == list(range(8))
    by_csv = {int(r[0]): r[header.index("peak_force_n")] for r in rows}
    for i, value in zip(table["run"], table["peak_force_n"], strict=True):
        assert (value is None) == (by_csv[i] == "") and (value is None or repr(value)
                                                          == by_csv[i])


def test_same_table_on_local_processes_and_dask(campaign_file: Path, serial_out: Path) -> None:
    expected = deterministic_rows(serial_out)
    out = campaign_file.parent / "processes"
    run_campaign(campaign_file, out, jobs=2, progress=False)
    assert deterministic_rows(out) == expected
    pytest.importorskip("distributed")
    out = campaign_file.parent / "dask"
    run_campaign(campaign_file, out, workers=2, progress=False)
    assert deterministic_rows(out) == expected


def test_failed_run_is_a_row_and_the_others_complete(serial_out: Path) -> None:
    header, rows = read_csv(serial_out / "results.csv")
    col = {c: k for k, c in enumerate(header)}
    stiff = [r for r in rows if float(r[col["floor_k"]]) == STIFF]
    fine = [r for r in rows if float(r[col["floor_k"]]) != STIFF]
    assert len(stiff) == 2 and len(fine) == 6
    for r in stiff:
        assert r[col["status"]] == "failed" and r[col["pass"]] == "False"
        assert r[col["error"]].startswith("ConfigError") and "sqrt(m/k)" in r[col["error"]]
        assert r[col["steady_force_error_max_n.z"]] == ""
    for r in fine:
        assert r[col["status"]] == "ok" and r[col["error"]] == ""
        assert float(r[col["steady_force_error_max_n.z"]]) >= 0.0
    record = json.loads((serial_out / "runs" / f"run_{int(stiff[0][0]):05d}.json").read_text())
    assert record["status"] == "failed" and record["metrics"] is None
    assert "diverged_at_s" not in record
    assert "failed runs" in (serial_out / "report.md").read_text().lower()


def test_a_diverged_run_records_when() -> None:
    """A run that diverges while running (here beyond a 0.05 m/s divergence speed) is a
    failed record with the time of the divergence."""
    import uvms_pin

    config = dict(uvms_pin.load_config(BASE).raw)
    config = {**config, "simulation": {**config["simulation"], "duration": 1.0,
                                       "divergence_speed": 0.05}}
    loaded = uvms_pin.load_config(config, base_dir=BASE.parent)
    record = run_task({"run": 3, "config": loaded})
    assert record["status"] == "failed" and record["error"].startswith("SimulationDiverged")
    assert 0.0 < record["diverged_at_s"] < 1.0


# ----------------------------------------------------------------------------- resume


def test_resume_after_a_partial_run(campaign_file: Path, serial_out: Path) -> None:
    out = campaign_file.parent / "partial"
    first = run_campaign(campaign_file, out, serial=True, max_runs=3, progress=False)
    assert (first.n_finished, first.n_executed) == (3, 3)
    assert len(read_csv(out / "results.csv")[1]) == 3
    with pytest.raises(UvmsError, match="--resume"):
        run_campaign(campaign_file, out, serial=True, progress=False)
    (out / "runs" / "run_00004.json").write_text('{"run": 4, "sta')   # a torn file: rerun
    second = run_campaign(campaign_file, out, jobs=2, resume=True, progress=False)
    assert (second.n_finished, second.n_executed) == (8, 5)
    assert deterministic_rows(out) == deterministic_rows(serial_out)
    again = run_campaign(campaign_file, out, serial=True, resume=True, progress=False)
    assert again.n_executed == 0                                  # nothing left to run
    retried = run_campaign(campaign_file, out, serial=True, resume=True, retry_failed=True,
                           progress=False)
    assert retried.n_executed == 2                                # the two diverging runs
    assert deterministic_rows(out) == deterministic_rows(serial_out)


def test_resume_after_the_process_is_killed(campaign_file: Path, serial_out: Path) -> None:
    out = campaign_file.parent / "killed"
    cmd = [sys.executable, "-m", "uvms_pin.campaign", str(campaign_file), "--serial",
           "--quiet", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    try:
        while len(list((out / "runs").glob("run_*.json"))) < 2 and proc.poll() is None:
            assert time.monotonic() < deadline, "the campaign did not start"
            time.sleep(0.02)
    finally:
        proc.kill()
        _, err = proc.communicate()
    n_saved = len(list((out / "runs").glob("run_*.json")))
    assert 2 <= n_saved < 8, (n_saved, err.decode())
    assert not (out / "results.csv").exists()
    outcome = run_campaign(campaign_file, out, serial=True, resume=True, progress=False)
    assert outcome.n_executed == 8 - n_saved
    assert deterministic_rows(out) == deterministic_rows(serial_out)


def test_changed_campaign_reruns_only_the_changed_runs(tmp_path: Path) -> None:
    data = {**CAMPAIGN, "samples": 1, "parameters": CAMPAIGN["parameters"][2:3],
            "criteria": {}}
    path = write_campaign(tmp_path, {**data, "overrides": {"simulation.duration": 0.5}})
    out = tmp_path / "out"
    assert run_campaign(path, out, serial=True, progress=False).n_executed == 1
    write_campaign(tmp_path, {**data, "overrides": {"simulation.duration": 0.6}})
    outcome = run_campaign(path, out, serial=True, resume=True, progress=False)
    assert outcome.n_executed == 1                  # its config changed: it runs again
    _, rows = read_csv(out / "results.csv")
    assert len(rows) == 1


# ----------------------------------------------------------------------------- bad files


def _bad(**changes) -> dict:
    data = json.loads(json.dumps(CAMPAIGN))
    for key, value in changes.items():
        if key.startswith("p0_"):
            data["parameters"][0][key[3:]] = value
        else:
            data[key] = value
    return data


@pytest.mark.parametrize(("data", "match"), [
    (_bad(p0_path="system.contacts[0].stifness"), r"system\.contacts\[0\]\.stifness.*"
                                                  "Did you mean 'stiffness'"),
    (_bad(p0_path="system.contacts[5].stiffness"), r"system\.contacts\[5\].*out of range"),
    (_bad(p0_path="system.curent.velocity"), r"system\.curent\.velocity.*'current'"),
    (_bad(p0_path="system.current.velocity.x"), "is a list"),
    (_bad(p0_path="system.current.seed.x"), "single value"),
    (_bad(p0_path="control.motion_controller.params.initial_factorz"), "initial_factors"),
    (_bad(p0_path="control.motion_controller.params.initial_factors[0]"), "not set"),
    (_bad(p0_path="system..x"), "not a parameter path"),
    (_bad(samples=-1), "samples.*expected >= 0"),
    (_bad(p0_distribution="lognormal"), r"distribution.*'lognormal'.*expected one of"),
    (_bad(p0_distribution="uniform"), "needs key 'low'"),
    (_bad(p0_mean=1.0), "'mean' does not apply"),
    (_bad(criteria=["steady_force_eror_max_N.z < 2"]), "unknown metric"),
    (_bad(criteria=["steady_force_error_max_n.z about 2"]), "does not parse"),
    (_bad(overrides={"simulation.durationn": 3.0}), r"simulation\.durationn"),
    (_bad(samplez=3), "unknown key 'samplez'"),
    (_bad(base="no_such_config.yaml"), "not found"),
])
def test_bad_campaign_raises_before_any_run(tmp_path: Path, monkeypatch, data: dict,
                                            match: str) -> None:
    def no_run(task):
        raise AssertionError("a run started")

    monkeypatch.setattr(executors_mod, "run_task", no_run)
    path = write_campaign(tmp_path, data)
    with pytest.raises(ConfigError, match=match):
        run_campaign(path, tmp_path / "out", serial=True, progress=False)
    assert not (tmp_path / "out").exists()


def test_absent_key_needs_a_nominal(tmp_path: Path) -> None:
    p = {"name": "f", "path": "control.motion_controller.params.initial_factors",
         "distribution": "relative_uniform", "error": 0.1}
    with pytest.raises(ConfigError, match="needs `nominal:`"):
        make_plan(load_campaign(write_campaign(tmp_path, {**_bad(), "parameters": [p]})))
    # the wrong number of factors is caught by the controller's own check, before any run
    p.update(nominal=1.0, size=15)
    with pytest.raises(ConfigError, match="initial_factors"):
        make_plan(load_campaign(write_campaign(tmp_path, {**_bad(), "parameters": [p]})))


def test_added_mass_relative_to_the_model_estimate(tmp_path: Path) -> None:
    import uvms_pin

    p = {"name": "m_a", "path": "system.hydrodynamics.links.vehicle.added_mass",
         "distribution": "relative_uniform", "error": 0.2, "nominal": "model"}
    spec = load_campaign(write_campaign(tmp_path, {**_bad(), "parameters": [p], "samples": 3,
                                                   "criteria": {}}))
    plan = make_plan(spec, dry_run=False)
    estimate = next(b.added_mass.diagonal() for b in uvms_pin.load_system(BASE).hydro.bodies
                    if b.link == "vehicle")
    values = np.array([r.values["m_a"] for r in plan.runs])
    assert values.shape == (3, 6)
    assert np.all(np.abs(values / estimate - 1.0) <= 0.2) and np.ptp(values, axis=0).min() > 0


# ----------------------------------------------------------------------------- sampling


def test_random_draws_depend_only_on_seed_and_index(tmp_path: Path) -> None:
    data = {**_bad(), "sampling": "random", "samples": 3}
    small = make_plan(load_campaign(write_campaign(tmp_path, data)), dry_run=False)
    large = make_plan(load_campaign(write_campaign(tmp_path, {**data, "samples": 5})),
                      dry_run=False)
    # run i = grid point i // samples: the first grid point's 3 runs are shared
    for i in range(3):
        assert small.runs[i].values == large.runs[i].values
    other = make_plan(load_campaign(write_campaign(tmp_path, {**data, "seed": 8})),
                      dry_run=False)
    assert other.runs[0].values != small.runs[0].values


def test_latin_hypercube_has_one_point_per_stratum() -> None:
    u = _lhs(np.random.default_rng(0), 16, 5)
    assert u.shape == (16, 5) and np.all((u >= 0) & (u < 1))
    for d in range(5):
        assert sorted(np.floor(u[:, d] * 16).astype(int)) == list(range(16))


def test_distributions_stay_in_their_ranges(tmp_path: Path) -> None:
    plan = make_plan(load_campaign(write_campaign(tmp_path, {**_bad(), "samples": 50})),
                     dry_run=False)
    v = {k: np.array([r.values[k] for r in plan.runs], dtype=float)
         for k in ("wall_k", "current", "factors", "z0")}
    assert np.all((v["wall_k"] >= 3e3) & (v["wall_k"] <= 3e4))
    speed = np.hypot(v["current"][:, 0], v["current"][:, 1])
    assert np.all(speed <= 0.2) and np.all(v["current"][:, 2] == 0.0)
    assert np.all(np.abs(v["factors"] - 1.0) <= 0.1)
    assert abs(v["z0"].mean() + 0.01) < 0.001 and 0.001 < v["z0"].std() < 0.003


def test_shipped_campaign_plans() -> None:
    plan = make_plan(load_campaign(ROOT / "configs" / "campaigns" / "scheme2_robustness.yaml"))
    assert len(plan.runs) == 64
    k = np.array([r.values["floor_stiffness"] for r in plan.runs])
    assert k.min() >= 3e3 and k.max() <= 3e4
    assert (np.floor(np.log10(k / 3e3) * 64).astype(int).tolist().count(0)) == 1  # LHS
    assert {m for c in plan.criteria for m in c.metrics} <= set(plan.metric_names)


# ----------------------------------------------------------------------------- pieces


def test_paths_and_criteria_parse() -> None:
    assert parse_path("system.contacts[1].point[0]", "t") == ("system", "contacts", 1,
                                                              "point", 0)
    for bad in ("", "a.", ".a", "a[x]", "a[-1]", "[0].a", "a..b", "a]b"):
        with pytest.raises(ConfigError):
            parse_path(bad, "t")
    c = parse_criterion("c", "abs(steady_motion_error_m.y) < 1e-2", "t")
    (only,) = c.conditions
    assert (only.metric, only.op, only.threshold, only.absolute) == (
        "steady_motion_error_m.y", "<", 0.01, True)
    assert c({"steady_motion_error_m.y": -0.005})
    assert not c({"steady_motion_error_m.y": -0.02})
    assert not c({}) and not c({"steady_motion_error_m.y": None})
    assert not c({"steady_motion_error_m.y": float("nan")})
    assert parse_criterion("l", "contacts.floor.losses == 0", "t")({"contacts.floor.losses": 0})
    both = parse_criterion("s", "a < 1 and abs(b) <= 2e-3", "t")
    assert both.metrics == ("a", "b")
    assert both({"a": 0.5, "b": -1e-3})
    assert not both({"a": 0.5, "b": 3e-3}) and not both({"a": 1.5, "b": 0.0})
    with pytest.raises(ConfigError, match="does not parse at 'b <'"):
        parse_criterion("s", "a < 1 and b <", "t")


def test_sweep_subcommand_registers() -> None:
    parser = argparse.ArgumentParser()
    add_sweep_command(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["sweep", "c.yaml", "--workers", "2", "--resume", "--quiet"])
    assert (args.campaign, args.workers, args.resume, args.quiet) == ("c.yaml", 2, True, True)
    with pytest.raises(SystemExit):
        parser.parse_args(["sweep", "c.yaml", "--serial", "--jobs", "2"])


def test_existing_dask_scheduler(campaign_file: Path, serial_out: Path) -> None:
    distributed = pytest.importorskip("distributed")
    out = campaign_file.parent / "scheduler"
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, host="127.0.0.1",
                                  dashboard_address=None, processes=True) as cluster:
        outcome = run_campaign(campaign_file, out, scheduler=cluster.scheduler_address,
                               max_runs=3, progress=False)
    assert outcome.n_executed == 3
    assert deterministic_rows(out) == deterministic_rows(serial_out)[:4]


def test_a_fault_axis_draws_one_event_a_run_and_the_report_counts_per_kind(tmp_path) -> None:
    """Issue 28: a ``fault`` distribution draws a part, a kind and a start per run into
    ``faults:``, its columns are in the table, and the report gives, per kind and grid
    value, the runs that meet every criterion."""
    data = {"name": "faults4", "base": str(ROOT / "configs" / "bluerov2_alpha5_push.yaml"),
            "samples": 2, "seed": 3, "sampling": "lhs",
            "overrides": {"simulation.duration": 1.0},
            "parameters": [
                {"name": "lost", "path": "faults", "distribution": "fault",
                 "names": ["t1", "t5"], "kinds": ["off", "reversed"], "low": 0.2, "high": 0.8},
                {"name": "knowledge", "path": "system.actuators.fault_knowledge",
                 "distribution": "grid", "values": ["ideal", "none"]}],
            "criteria": {"upright": "abs(final_roll_deg) < 90"}}
    path = write_campaign(tmp_path, data)
    plan = make_plan(load_campaign(path), dry_run=False)
    assert len(plan.runs) == 4
    for run in plan.runs:
        [fault] = run.config["faults"]
        assert fault["component"] == "thruster" and fault["name"] in ("t1", "t5")
        assert fault["kind"] in ("off", "reversed") and 0.2 <= fault["start"] <= 0.8
        assert run.columns["lost.start"] == fault["start"]
    outcome = run_campaign(path, tmp_path / "out", serial=True, progress=False)
    assert outcome.n_executed == 4
    report = (tmp_path / "out" / "report.md").read_text()
    assert "## Faults: `lost`" in report and "| kind | knowledge | runs |" in report
    header, rows = read_csv(tmp_path / "out" / "results.csv")
    assert {"lost.name", "lost.kind", "lost.start"} <= set(header) and len(rows) == 4


@pytest.mark.parametrize("axis, message", [
    ({"names": ["t1"], "kinds": []}, "at least one kind"),
    ({"kinds": ["off"]}, "on a thruster needs at least one name"),
    ({"component": "force_sensor", "names": ["f"], "kinds": ["dropout"]},
     "a force_sensor is the only one; expected no names"),
    ({"component": "sonar", "kinds": ["dropout"]}, "component 'sonar'; expected one of"),
    ({"component": "force_sensor", "kinds": ["dropout"], "lasts_s": 0.0},
     "lasts_s 0.0; expected a length > 0 s"),
])
def test_a_bad_fault_axis_is_refused(tmp_path, axis, message) -> None:
    data = {"name": "bad", "base": str(BASE), "samples": 1, "seed": 1,
            "parameters": [{"name": "f", "path": "faults", "distribution": "fault",
                            "low": 0.0, "high": 1.0, **axis}]}
    with pytest.raises(ConfigError, match=message):
        load_campaign(write_campaign(tmp_path, data))


def test_a_fault_axis_draws_a_sensor_fault_of_a_given_length_and_value(tmp_path) -> None:
    """An unnamed component: a force-sensor dropout of 0.2 s or a bias of its value, at a
    drawn start; the table has no name column for it, and the runs run."""
    data = {"name": "sensor", "base": str(ROOT / "configs" / "paper_scheme2.yaml"),
            "samples": 4, "seed": 5, "overrides": {"simulation.duration": 0.5},
            "parameters": [
                {"name": "sensor", "path": "faults", "distribution": "fault",
                 "component": "force_sensor", "kinds": ["dropout", "bias"],
                 "low": 0.1, "high": 0.3, "lasts_s": 0.2, "value": [0.0, 0.0, 5.0]}]}
    path = write_campaign(tmp_path, data)
    plan = make_plan(load_campaign(path), dry_run=False)
    for run in plan.runs:
        [fault] = run.config["faults"]
        assert "name" not in fault and fault["component"] == "force_sensor"
        assert fault["end"] == pytest.approx(fault["start"] + 0.2, abs=1e-12)
        assert ("value" in fault) == (fault["kind"] == "bias")
        assert "sensor.name" not in run.columns and "sensor.kind" in run.columns
    assert {run.config["faults"][0]["kind"] for run in plan.runs} == {"dropout", "bias"}
    outcome = run_campaign(path, tmp_path / "out", serial=True, progress=False)
    assert outcome.n_executed == 4 and outcome.n_failed == 0


def test_a_diverged_run_has_its_time_in_the_table():
    from uvms_pin.campaign.table import build_rows

    records = [{"run": 0, "status": "ok", "metrics": {"peak_force_n": 3.0}, "error": None,
                "wall_time_s": 1.0},
               {"run": 1, "status": "failed", "metrics": None, "diverged_at_s": 0.735,
                "error": "SimulationDiverged: simulation diverged at t = 0.7350 s",
                "wall_time_s": 0.2}]
    columns, rows = build_rows(records, [], [])
    assert "diverged_at_s" in columns
    assert [r["diverged_at_s"] for r in rows] == [None, 0.735]
    assert [r["pass"] for r in rows] == [True, False]     # no criteria: a finished run passes
