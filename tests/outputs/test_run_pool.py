"""``uvms-pin run`` of several configs on worker processes (uvms_pin.run_pool): the same
results as one after the other, the terminal output in the configs' order, every check
before the first run, and a Ctrl-C that leaves every output folder as it was."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from uvms_pin.cli import main
from uvms_pin.errors import UvmsError
from uvms_pin.run_pool import worker_count
from uvms_pin.sim.results import load_result

from ..bad_input.rows_cli import short_config

CLI = [sys.executable, "-m", "uvms_pin.cli"]


def test_workers_give_the_same_results_and_output_in_order(tmp_path, capsys):
    cfg = tmp_path / "cfg"
    a = short_config(cfg, "a", "paper_scheme2.yaml", duration=0.3)
    b = short_config(cfg, "b", "paper_scheme1.yaml", duration=0.3)
    assert main(["run", str(a), str(b), "--out", str(tmp_path / "one"), "--jobs", "1"]) == 0
    alone = capsys.readouterr().out
    assert main(["run", str(a), str(b), "--out", str(tmp_path / "two"), "--jobs", "2"]) == 0
    together = capsys.readouterr().out
    assert together.replace("/two/", "/one/") == _without_speed(alone, together)
    assert together.index("two/a/results.npz") < together.index("two/b/results.npz")
    for name in ("a", "b"):
        one = load_result(tmp_path / "one" / name / "results.npz").arrays
        two = load_result(tmp_path / "two" / name / "results.npz").arrays
        assert sorted(one) == sorted(two)
        for key in one:
            np.testing.assert_array_equal(one[key], two[key], err_msg=key)


def _without_speed(alone: str, together: str) -> str:
    """``alone`` with each real-time factor line as ``together`` has it (machine speed)."""
    speed = [line for line in together.replace("/two/", "/one/").splitlines()
             if "real-time factor" in line]
    lines = alone.splitlines()
    k = 0
    for i, line in enumerate(lines):
        if "real-time factor" in line:
            lines[i] = speed[k]
            k += 1
    return "\n".join(lines) + "\n"


def test_a_refused_config_refuses_all_and_nothing_runs(tmp_path, capsys):
    cfg = tmp_path / "cfg"
    good = short_config(cfg, "good", "paper_release.yaml")
    bad = cfg / "bad.yaml"
    bad.write_text(good.read_text().replace("duration:", "duraton:"))
    out = tmp_path / "X"
    assert main(["run", str(good), str(bad), "--out", str(out), "--jobs", "2"]) == 2
    err = capsys.readouterr().err
    assert "bad.yaml" in err and "duraton" in err
    assert not out.exists()                       # not even the good one ran


def test_a_bad_jobs_count_is_refused():
    with pytest.raises(UvmsError, match="--jobs 0: expected at least 1"):
        worker_count(0, 2)
    assert worker_count(None, 1) == 1 and worker_count(8, 3) == 3


def test_ctrl_c_of_a_parallel_run_leaves_the_folders_as_they_were(tmp_path):
    """SIGINT to the command alone (not its process group): it interrupts its workers,
    whose runs leave no output folder and no staging folder, and ends with 130."""
    cfg = tmp_path / "cfg"
    a = short_config(cfg, "a", "paper_scheme2.yaml", duration=60.0)
    b = short_config(cfg, "b", "paper_scheme1.yaml", duration=60.0)
    out = tmp_path / "X"
    proc = subprocess.Popen([*CLI, "run", str(a), str(b), "--out", str(out), "--quiet",
                             "--jobs", "2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        t0 = time.monotonic()           # both workers simulating: their staging folders
        while len(list(out.glob(".*staging*"))) < 2 and time.monotonic() - t0 < 60:
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.05)
        assert len(list(out.glob(".*staging*"))) == 2
        os.kill(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "interrupted (Ctrl-C)" in err and "Traceback" not in err
    assert not (out / "a").exists() and not (out / "b").exists()
    assert list(out.iterdir()) == []


def test_a_run_that_fails_stops_its_worker_and_the_others_finish(tmp_path, capsys):
    """Three configs on two workers: the first diverges (a 300 m/s gust), so its worker
    runs nothing more (the third); the second finishes and is printed; exit 2 names the
    divergence."""
    import yaml

    cfg = tmp_path / "cfg"
    bad = short_config(cfg, "bad", "paper_scheme1.yaml", duration=0.5)
    raw = yaml.safe_load(bad.read_text())
    raw["faults"] = [{"component": "current", "kind": "gust", "value": [300.0, 0.0, 0.0],
                      "start": 0.1}]
    bad.write_text(yaml.safe_dump(raw))
    good = short_config(cfg, "good", "paper_release.yaml", duration=0.3)
    third = short_config(cfg, "third", "paper_release.yaml", duration=0.3)
    out = tmp_path / "X"
    assert main(["run", str(bad), str(good), str(third), "--out", str(out),
                 "--jobs", "2"]) == 2
    captured = capsys.readouterr()
    assert "diverged" in captured.err or "unstable" in captured.err, captured.err
    assert "X/good/results.npz" in captured.out
    assert (out / "good" / "results.npz").is_file()
    assert not (out / "bad").exists() and not (out / "third").exists()
