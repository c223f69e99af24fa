"""Bad input, round two (issue 24): the cases that need real processes or a working folder
of their own, and those that are accepted with a documented behaviour.  The refusals are
rows of tests/bad_input/rows_io2.py.

- concurrent nested outputs, both orders, with real ``uvms-pin run`` processes;
- one resolution order for config names (a file, then a shipped name), with a note when
  both match, in ``check``, ``extends:``, ``sweep`` and a campaign's ``base:``;
- a closed stdout and a Ctrl-C at start-up;
- NumPy values in dict configs, a float32 controller output, a replay that skips NaN.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

import uvms_pin
from uvms_pin.campaign.plan import make_plan
from uvms_pin.campaign.spec import campaign_from_dict, load_campaign
from uvms_pin.config.shipped import ShippedNameWarning
from uvms_pin.errors import OutputError
from uvms_pin.outputs import run_folder
from uvms_pin.sim.results import load_result

from ..conftest import CONFIGS, ROOT
from ..outputs.test_output_integrity import _wait_for
from .rows_cli import short_config
from .rows_io2 import _Returns, _system, nan_result

CLI = [sys.executable, "-m", "uvms_pin.cli"]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def _cli(*argv: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([*CLI, *argv], cwd=cwd, capture_output=True, text=True,
                          timeout=300, check=False, env=ENV)


# --- concurrent nested outputs ------------------------------------------------------------

RUN_FILES = {"results.npz", "summary.json", "replay.html"}


@pytest.mark.parametrize("order", ["outer_first", "inner_first"])
def test_concurrent_nested_outputs_lose_no_run(tmp_path, order):
    """A slow run into one folder; while it writes, a run into the folder inside it (or
    around it) is refused with the other folder named, and the slow run's outputs are
    whole: nothing lost, in either order."""
    slow = short_config(tmp_path / "cfg", "slow", "paper_scheme2.yaml", duration=20.0)
    quick = short_config(tmp_path / "cfg", "ol", "paper_release.yaml", duration=0.2)
    nest = tmp_path / "nest"
    first, second = (nest, nest / "inner") if order == "outer_first" else (nest / "inner", nest)
    proc = subprocess.Popen([*CLI, "run", str(slow), "--out", str(first), "--quiet"],
                            text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        staging = first.parent / f".{first.name}{run_folder.STAGING_SUFFIX}"
        _wait_for(lambda: staging.is_dir() or proc.poll() is not None, what="staging")
        assert proc.poll() is None, proc.communicate()
        refused = _cli("run", str(quick), "--out", str(second), "--quiet", cwd=tmp_path)
        assert proc.poll() is None, "the slow run ended before the second one was refused"
    finally:
        _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert refused.returncode == 2 and "Traceback" not in refused.stderr, refused.stderr
    lines = refused.stderr.splitlines()
    assert len(lines) == 1 and "another uvms-pin run is writing now" in lines[0], lines
    assert str(first) in lines[0] and "nothing was simulated" in lines[0]
    assert {p.name for p in first.iterdir()} >= RUN_FILES
    assert load_result(first / "results.npz").config["name"] == "slow"
    if order == "outer_first":
        assert not (nest / "inner").exists()
    assert not [p for p in tmp_path.rglob(".*") if p.name.endswith(run_folder.STAGING_SUFFIX)]


def test_nested_staging_is_refused_after_the_lock_in_both_orders(tmp_path):
    """In one process (flock conflicts between two opens of a folder): while a run holds
    its staging lock, a run inside or around its folder is refused, even when its early
    check passed before the first run's staging folder existed (the race of two runs
    started together)."""
    nest = tmp_path / "nest"
    run_folder.check_output_folder(nest / "inner")           # passes: no run holds anything
    with run_folder.staging_folder(nest):
        with pytest.raises(OutputError, match=r"is inside .*nest, which another"):
            run_folder.check_output_folder(nest / "inner")
        with pytest.raises(OutputError, match="which another uvms-pin run is writing"), \
                run_folder.staging_folder(nest / "inner"):
            pass
    with run_folder.staging_folder(nest / "inner"):
        with pytest.raises(OutputError, match=r"holds .*inner, which another"), \
                run_folder.staging_folder(nest):
            pass
        with pytest.raises(OutputError, match=r"holds .*inner"), \
                run_folder.staging_folder(tmp_path):
            pass                                          # two levels around it
    with run_folder.staging_folder(nest):                    # both ended: free again
        pass
    assert sorted(p.name for p in tmp_path.iterdir()) == ["nest"]


def test_a_stale_staging_folder_is_no_live_run(tmp_path):
    """A killed run's staging folder (no lock held) does not block a nested run."""
    (tmp_path / f".nest{run_folder.STAGING_SUFFIX}").mkdir()
    run_folder.refuse_nested_runs(tmp_path / "nest" / "inner")


# --- shipped names: one resolution order ---------------------------------------------------

def _local_copy(folder: Path, name: str, new_name: str) -> Path:
    """A copy of a shipped config as ``folder/name.yaml`` with ``name: new_name`` and
    absolute URDF paths."""
    path = short_config(folder, name, f"{name}.yaml")
    raw = yaml.safe_load(path.read_text())
    raw["name"] = new_name
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def test_a_folder_does_not_shadow_a_shipped_name(tmp_path, monkeypatch):
    """After ``run paper_scheme2 --out paper_scheme2`` the name still loads the shipped
    config (a folder is not a config); the CLI checks it too."""
    (tmp_path / "paper_scheme2").mkdir()
    (tmp_path / "paper_case_study").mkdir()
    proc = _cli("check", "paper_case_study", cwd=tmp_path)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    assert "config: paper_case_study" in proc.stdout
    monkeypatch.chdir(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ShippedNameWarning)     # no note for a folder
        cfg = uvms_pin.load_config("paper_scheme2")
    assert Path(cfg.source_file) == CONFIGS / "paper_scheme2.yaml"


def test_a_local_yaml_beside_a_shipped_name_is_named_in_a_note(tmp_path):
    """``check paper_scheme1`` with a local paper_scheme1.yaml: the shipped config is used,
    and one warning line says so and how to use the local file; its path uses it."""
    _local_copy(tmp_path, "paper_scheme1", "my_scheme1")
    proc = _cli("check", "paper_scheme1", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    notes = [ln for ln in proc.stderr.splitlines() if ln.startswith("uvms-pin: warning: ")]
    assert len(notes) == 1, proc.stderr
    assert f"used the shipped config {CONFIGS / 'paper_scheme1.yaml'}" in notes[0]
    assert "not the local file ./paper_scheme1.yaml" in notes[0]
    assert "give its path: ./paper_scheme1.yaml" in notes[0]
    assert "(paper_scheme1)" in proc.stdout
    local = _cli("check", "./paper_scheme1.yaml", cwd=tmp_path)
    assert local.returncode == 0 and "(my_scheme1)" in local.stdout, local.stderr
    assert "warning" not in local.stderr


def test_extends_a_shipped_name_beside_a_local_file_says_which(tmp_path):
    """``extends: paper_scheme1`` in a folder holding a paper_scheme1.yaml: the shipped one,
    with a ShippedNameWarning naming both; a file named exactly ``paper_scheme1`` wins, also
    with a note; a local paper_scheme1.yaml that extends the shipped one by its own name is
    neither a cycle nor a note."""
    _local_copy(tmp_path, "paper_scheme1", "my_scheme1")
    (tmp_path / "mine.yaml").write_text("extends: paper_scheme1\nname: mine\n")
    with pytest.warns(ShippedNameWarning, match="give its path: paper_scheme1.yaml") as caught:
        cfg = uvms_pin.load_config(tmp_path / "mine.yaml")
    assert str(CONFIGS / "paper_scheme1.yaml") in str(caught[0].message)
    assert cfg.control.force_scheme.name == "scheme1"
    exact = tmp_path / "sub"
    exact.mkdir()
    shutil.copy(tmp_path / "paper_scheme1.yaml", exact / "paper_scheme1")
    (exact / "mine.yaml").write_text("extends: paper_scheme1\nname: mine\n")
    with pytest.warns(ShippedNameWarning, match="used the local file"):
        uvms_pin.load_config(exact / "mine.yaml")
    (tmp_path / "paper_scheme1.yaml").write_text("extends: paper_scheme1\nname: own\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error", ShippedNameWarning)
        assert uvms_pin.load_config(tmp_path / "paper_scheme1.yaml").name == "own"


def test_sweep_and_campaign_base_resolve_shipped_names(tmp_path):
    """``uvms-pin sweep scheme2_robustness`` names the shipped campaign; a campaign's
    ``base: paper_scheme2`` the shipped config (from a dict and from a file)."""
    spec = load_campaign("scheme2_robustness")
    assert Path(spec.source) == CONFIGS / "campaigns" / "scheme2_robustness.yaml"
    data = {"name": "c", "base": "paper_scheme2", "samples": 1, "seed": 1,
            "overrides": {"simulation.duration": 0.5}}
    plan = make_plan(campaign_from_dict(data, "<dict>", tmp_path))
    assert len(plan.runs) == 1 and plan.spec.base_path == CONFIGS / "paper_scheme2.yaml"
    (tmp_path / "camp.yaml").write_text(yaml.safe_dump(data))
    proc = _cli("sweep", "camp.yaml", "--dry-run", cwd=tmp_path)
    assert proc.returncode == 0 and "campaign c: 1 runs" in proc.stdout, proc.stderr


# --- the command line: a closed stdout, Ctrl-C at start-up ------------------------------------

@pytest.mark.parametrize("command", ["plugins", "configs"])
def test_a_closed_stdout_ends_quietly_with_141(tmp_path, command):
    """``uvms-pin plugins | true`` (and ``configs | true``): the reader goes away before
    the first line (the command takes ~0.5 s to start), so every write meets a closed
    pipe: no error line, exit 141.  (With ``| head -1`` a listing that fits the pipe's
    buffer may be written whole before head closes it, and then it exits 0, as any tool.)"""
    proc = subprocess.Popen([*CLI, command], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    proc.stdout.close()                                # the reader goes away
    err = proc.stderr.read()
    proc.wait(timeout=60)
    assert proc.returncode == 141, err
    assert err == "", err


def _loaded(pid: int, library: str) -> bool:
    with contextlib.suppress(OSError):
        return library in Path(f"/proc/{pid}/maps").read_text()
    return False


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="needs /proc")
@pytest.mark.parametrize("library", ["_multiarray_umath", "pinocchio"])
def test_ctrl_c_while_starting_is_one_line(library):
    """SIGINT while the package imports NumPy (or, later, Pinocchio): one line, exit 130."""
    code = "import sys, uvms_pin.cli; sys.exit(uvms_pin.cli.main())"
    proc = subprocess.Popen([sys.executable, "-c", code, "configs"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=ENV)
    _wait_for(lambda: _loaded(proc.pid, library) or proc.poll() is not None, what=library)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    if out:                                             # the import won the race
        pytest.skip(f"uvms-pin had started before SIGINT ({library})")
    assert proc.returncode == 130, err
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    assert err.startswith("uvms-pin: error: interrupted (Ctrl-C)"), err


def test_the_console_script_loads_neither_numpy_nor_pinocchio_before_main():
    """The ``uvms-pin`` script is ``uvms_pin.cli:main``; importing it (and the package)
    loads neither NumPy nor Pinocchio, so a Ctrl-C while they load falls inside main()."""
    code = ("import sys, uvms_pin.cli; assert 'numpy' not in sys.modules and "
            "'pinocchio' not in sys.modules, sorted(sys.modules)")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=ENV, timeout=60)
    assert run.returncode == 0, run.stderr


# --- the Python API: accepted values ----------------------------------------------------------

def test_numpy_values_in_a_dict_config_are_their_python_values():
    raw = dict(uvms_pin.load_config(CONFIGS / "paper_scheme2.yaml").raw)
    raw = json.loads(json.dumps(raw))
    raw["name"] = "numpy"
    raw["simulation"]["duration"] = np.float32(0.5)
    raw["simulation"]["record_rate_hz"] = np.int64(100)
    raw["system"]["hydrodynamics"]["free_surface"] = np.True_
    raw["initial_state"]["joints_deg"] = np.array([46, -89, -44])
    raw["initial_state"]["position"] = [np.float32(0.0), np.int32(0), -0.01]
    cfg = uvms_pin.load_config(raw, base_dir=CONFIGS)
    assert cfg.simulation.duration == 0.5 and type(cfg.simulation.duration) is float
    assert cfg.system.hydrodynamics.free_surface is True
    assert cfg.initial_state.joints_deg == (46.0, -89.0, -44.0)
    assert cfg.initial_state.position == (0.0, 0.0, -0.01)
    json.dumps(cfg.raw)                                 # saved with a Result as JSON
    raw["initial_state"]["attitude_deg"] = np.array([[15.0, 0.0, -4.0]])
    with pytest.raises(uvms_pin.ConfigError, match=r"attitude_deg' must have 3 entries, got "
                                                   r"1: \[\[15.0, 0.0, -4.0\]\]"):
        uvms_pin.load_config(raw, base_dir=CONFIGS)


def test_numpy_values_in_a_campaign_dict():
    data = {"name": "c", "base": str(CONFIGS / "paper_scheme2.yaml"), "samples": np.int64(2),
            "seed": np.int32(7)}
    spec = campaign_from_dict(data)
    assert (spec.samples, spec.seed) == (2, 7) and type(spec.samples) is int


def test_a_float32_or_list_controller_output_is_converted():
    result = uvms_pin.simulate(_system(), _Returns(np.zeros(9, dtype=np.float32)),
                               duration=0.02)
    assert result.tau.dtype == np.float64 and not result.tau.any()
    assert not uvms_pin.simulate(_system(), _Returns([0] * 9), duration=0.02).tau.any()


def test_view_skips_nan_samples_with_a_warning(tmp_path):
    """A results file with NaN in 5 samples of q_pin (and one of thrust): the replay is
    written from the others, one warning line names the file, the count and the times."""
    path = nan_result(tmp_path / "R.npz", q_pin=slice(10, 15), thrust=3)
    proc = _cli("view", str(path), "--no-open", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.splitlines() == [
        f"uvms-pin: warning: {path}: 6 of 21 samples hold NaN or Inf (in q_pin, thrust; "
        "t = 0.03 to 0.14 s); the replay skips them and shows the other 15."]
    assert (tmp_path / "R.html").stat().st_size > 0
    from uvms_pin.outputs.replay_page import replay_html

    run = load_result(path)
    with pytest.warns(UserWarning, match="6 of 21 samples"):
        replay_html(_system_of(run), run)


def _system_of(result):
    return uvms_pin.load_system(uvms_pin.load_config(result.config,
                                                     base_dir=result.meta["config_dir"]))
