"""Output integrity (issue 15): a run replaces its folder as a whole, a kill -9 at any
moment leaves one whole run, no staging folder piles up, two configs never share a
folder, ``view`` never overwrites its input, and a campaign leaves no worker behind."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from uvms_pin import runner
from uvms_pin.cli import main
from uvms_pin.errors import OutputError
from uvms_pin.outputs import run_folder
from uvms_pin.sim.results import load_result

from ..bad_input.rows_cli import campaign, fake_result, short_config

CLI = [sys.executable, "-m", "uvms_pin.cli"]


def _files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


#: what an open-loop run writes: its results, the figures that apply, summary, replay
OPEN_LOOP_FILES = ["fig_configuration.png", "fig_force_errors.png", "fig_inputs.png",
                   "replay.html", "results.npz", "summary.json"]


def _hidden_leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def _wait_for(predicate, timeout: float = 60.0, what: str = "") -> None:
    t0 = time.monotonic()
    while not predicate():
        if time.monotonic() - t0 > timeout:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.02)


def test_a_run_replaces_the_folder_as_a_whole(tmp_path):
    """scheme 2 into X, then an open-loop run into X: nothing of scheme 2 is left."""
    s2 = short_config(tmp_path / "cfg", "s2", "paper_scheme2.yaml")
    release = short_config(tmp_path / "cfg", "release", "paper_release.yaml")
    out = tmp_path / "X"
    assert main(["run", str(s2), "--out", str(out), "--quiet"]) == 0
    assert {"results.npz", "summary.json", "replay.html"} <= set(_files(out))
    assert main(["run", str(release), "--out", str(out), "--quiet"]) == 0
    assert sorted(_files(out)) == OPEN_LOOP_FILES
    assert load_result(out / "results.npz").config["name"] == "release"
    assert _hidden_leftovers(tmp_path) == []


def test_the_summary_is_the_second_runs(tmp_path, capsys):
    s2 = short_config(tmp_path / "cfg", "s2", "paper_scheme2.yaml")
    s1 = short_config(tmp_path / "cfg", "s1", "paper_scheme1.yaml", duration=1.0)
    out = tmp_path / "X"
    assert main(["run", str(s2), "--out", str(out), "--quiet"]) == 0
    first = (out / "summary.json").read_text()
    assert main(["run", str(s1), "--out", str(out)]) == 0
    assert (out / "summary.json").read_text() != first
    assert json.loads((out / "summary.json").read_text())["duration_s"] == pytest.approx(1.0)
    assert load_result(out / "results.npz").config["name"] == "s1"
    printed = capsys.readouterr()
    assert "first at " in printed.out or "first never" in printed.out
    assert "never s" not in printed.out
    assert "s1" in printed.err                       # the progress bar names the config


@pytest.mark.parametrize("atomic", [True, False], ids=["exchange", "rename-aside"])
def test_both_swaps_leave_the_new_run_and_no_hidden_folder(tmp_path, monkeypatch, atomic):
    if not atomic:
        monkeypatch.setattr(run_folder, "_exchange", lambda a, b: False)
    config = short_config(tmp_path / "cfg", "rel", "paper_release.yaml", duration=0.2)
    out = tmp_path / "X"
    for _ in range(2):
        runner.run_config(config, out, progress=False)
        assert sorted(_files(out)) == OPEN_LOOP_FILES
        assert _hidden_leftovers(tmp_path) == []


def test_recovery_after_a_kill_between_the_two_renames(tmp_path):
    """Killed after the old run was moved aside, before the new one came in: the next
    run's check puts the old run back; after the new run came in: the old is removed."""
    out = tmp_path / "X"
    old = tmp_path / ".X.uvms-old"
    staging = tmp_path / ".X.uvms-staging"
    fake_result(old / "results.npz")
    fake_result(staging / "results.npz")                    # the whole new run, unswapped
    run_folder.check_output_folder(out)
    assert sorted(_files(out)) == ["results.npz"] and not old.exists()
    assert not staging.exists()
    fake_result(old / "results.npz")                        # new in place, old not removed
    run_folder.check_output_folder(out)
    assert out.is_dir() and not old.exists()


def test_kill_9_while_writing_leaves_the_old_run_whole(tmp_path):
    """Start a run into a folder holding a run, kill -9 it once its staging folder
    exists: the folder is still the old run, file for file; the next run cleans up."""
    cfg = tmp_path / "cfg"
    first = short_config(cfg, "first", "paper_release.yaml", duration=0.2)
    slow = short_config(cfg, "slow", "paper_scheme2.yaml", duration=20.0)
    out = tmp_path / "X"
    assert main(["run", str(first), "--out", str(out), "--quiet"]) == 0
    before = _files(out)
    staging = tmp_path / ".X.uvms-staging"
    proc = subprocess.Popen([*CLI, "run", str(slow), "--out", str(out), "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _wait_for(lambda: staging.is_dir() or proc.poll() is not None, what="staging")
        assert proc.poll() is None, "the run ended before it could be killed"
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    assert _files(out) == before                            # one whole run: the old one
    assert staging.is_dir()                                 # the killed run's leftover
    assert main(["run", str(first), "--out", str(out), "--quiet"]) == 0
    assert sorted(_files(out)) == OPEN_LOOP_FILES
    assert _hidden_leftovers(tmp_path) == []                # recovered and cleaned


def test_kill_9_at_any_moment_leaves_one_whole_run(tmp_path):
    """kill -9 at a spread of moments of a whole run (simulation, writing, swap): every
    time the folder is either entirely the old run or entirely the new one."""
    cfg = tmp_path / "cfg"
    old_cfg = short_config(cfg, "old", "paper_release.yaml", duration=0.2)
    new_cfg = short_config(cfg, "new", "paper_scheme2.yaml", duration=0.5)
    out = tmp_path / "X"
    assert main(["run", str(old_cfg), "--out", str(out), "--quiet"]) == 0
    old = _files(out)
    t0 = time.monotonic()
    subprocess.run([*CLI, "run", str(new_cfg), "--out", str(tmp_path / "Y"), "--quiet"],
                   check=True, capture_output=True)
    full = time.monotonic() - t0
    kinds = set()
    for fraction in (0.3, 0.5, 0.7, 0.8, 0.9, 0.95):
        proc = subprocess.Popen([*CLI, "run", str(new_cfg), "--out", str(out), "--quiet"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(fraction * full)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        run_folder.recover(out)                           # what the next run does first
        now = _files(out)
        if now == old:
            kinds.add("old")
        else:
            assert {"results.npz", "summary.json", "replay.html"} <= set(now), sorted(now)
            assert load_result(out / "results.npz").config["name"] == "new"
            kinds.add("new")
            shutil.rmtree(out)
            assert main(["run", str(old_cfg), "--out", str(out), "--quiet"]) == 0
            old = _files(out)
        assert _hidden_leftovers(tmp_path) == [], _hidden_leftovers(tmp_path)
    assert kinds


def test_ctrl_c_during_run_leaves_the_old_run(tmp_path):
    cfg = tmp_path / "cfg"
    first = short_config(cfg, "first", "paper_release.yaml", duration=0.2)
    slow = short_config(cfg, "slow", "paper_scheme2.yaml", duration=20.0)
    out = tmp_path / "X"
    assert main(["run", str(first), "--out", str(out), "--quiet"]) == 0
    before = _files(out)
    proc = subprocess.Popen([*CLI, "run", str(slow), "--out", str(out)], text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)
    _wait_for(lambda: (tmp_path / ".X.uvms-staging").is_dir() or proc.poll() is not None,
              what="staging")
    time.sleep(0.5)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    errors = [ln for ln in err.splitlines() if "error:" in ln]
    assert len(errors) == 1 and "interrupted (Ctrl-C)" in errors[0], err
    assert _files(out) == before
    assert _hidden_leftovers(tmp_path) == []


def test_two_configs_of_one_name_are_refused_before_simulating(tmp_path, capsys):
    a = short_config(tmp_path / "a", "short1")
    b = short_config(tmp_path / "b", "short1")
    assert main(["run", str(a), str(b), "--out", str(tmp_path / "X"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert str(a) in err and str(b) in err
    assert not (tmp_path / "X").exists()


def test_two_configs_of_distinct_names_go_to_their_own_folders(tmp_path):
    a = short_config(tmp_path / "a", "one", duration=0.2)
    b = short_config(tmp_path / "b", "two", duration=0.2)
    assert main(["run", str(a), str(b), "--out", str(tmp_path / "X"), "--quiet"]) == 0
    assert load_result(tmp_path / "X" / "one" / "results.npz").config["name"] == "one"
    assert load_result(tmp_path / "X" / "two" / "results.npz").config["name"] == "two"


def test_view_never_overwrites_its_input(tmp_path, capsys):
    path = fake_result(tmp_path / "R.npz")
    before = path.read_bytes()
    assert main(["view", str(path), "--no-open", "--out", str(path)]) == 2
    assert "is the result file being viewed" in capsys.readouterr().err
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["R.npz"]


def test_a_full_disk_is_refused_before_simulating(tmp_path, monkeypatch):
    config = short_config(tmp_path / "cfg", "rel")
    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(run_folder.shutil, "disk_usage",
                        lambda p: usage._replace(free=1000))
    called = []
    monkeypatch.setattr(runner, "_simulate", lambda *a: called.append(a))
    with pytest.raises(OutputError, match="free"):
        runner.run_config(config, tmp_path / "X", progress=False)
    assert not called and not (tmp_path / "X").exists()
    assert _hidden_leftovers(tmp_path) == []


def test_a_write_error_leaves_the_old_run(tmp_path, monkeypatch):
    """A disk that fills up while writing: an OutputError, the old run as it was."""
    config = short_config(tmp_path / "cfg", "rel", duration=0.2)
    out = tmp_path / "X"
    runner.run_config(config, out, progress=False)
    before = _files(out)

    def full(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr("uvms_pin.sim.results.Result.save", full)
    with pytest.raises(OutputError, match="No space left on device"):
        runner.run_config(config, out, progress=False)
    assert _files(out) == before
    assert _hidden_leftovers(tmp_path) == []


def _children(pid: int) -> list[int]:
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(entry.name))
    return out


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_kill_9_of_a_sweep_leaves_no_worker(tmp_path):
    spec = campaign(tmp_path, 4).read_text().replace("simulation.duration: 0.5",
                                                     "simulation.duration: 60.0")
    (tmp_path / "camp.yaml").write_text(spec)
    proc = subprocess.Popen([*CLI, "sweep", str(tmp_path / "camp.yaml"), "--out",
                             str(tmp_path / "S"), "-j", "2", "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _wait_for(lambda: len(_children(proc.pid)) >= 2 or proc.poll() is not None,
                  what="workers")
        time.sleep(1.0)
        workers = _children(proc.pid)
        assert proc.poll() is None
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    _wait_for(lambda: not any(Path(f"/proc/{w}").exists() and
                              "zombie" not in _state(w) for w in workers),
              timeout=15, what="the workers to exit")


def _state(pid: int) -> str:
    try:
        return "zombie" if " Z " in Path(f"/proc/{pid}/stat").read_text() else "alive"
    except OSError:
        return "zombie"


def test_sweep_overwrite_removes_the_old_table_first(tmp_path):
    """A sweep --overwrite killed early: no old results.csv beside the new records."""
    spec = campaign(tmp_path, 2)
    out = tmp_path / "S"
    assert main(["sweep", str(spec), "--out", str(out), "--serial", "--quiet"]) == 0
    assert (out / "results.csv").is_file()
    slow = spec.read_text().replace("simulation.duration: 0.5", "simulation.duration: 60.0")
    spec.write_text(slow)
    proc = subprocess.Popen([*CLI, "sweep", str(spec), "--out", str(out), "--serial",
                             "--overwrite", "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _wait_for(lambda: not list((out / "runs").glob("run_*.json")) or
                  proc.poll() is not None, what="the old records to go")
        time.sleep(0.5)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    assert not (out / "results.csv").exists()
    assert not (out / "report.md").exists()
