"""Models and configs ship in the package (issue 16, deliverable 9): the wheel carries
urdf/ and configs/, a bare name (``paper_scheme2``) loads a shipped config, and
``uvms-pin configs`` lists them.  The wheel test builds offline and runs the installed copy
from outside the checkout."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest
import yaml

import uvms_pin
from uvms_pin.cli import main
from uvms_pin.config import shipped as data
from uvms_pin.errors import ConfigError

from ..conftest import CONFIGS, ROOT

try:
    import tomllib
except ModuleNotFoundError:              # Python 3.10
    tomllib = pytest.importorskip("tomli")

SHIPPED = sorted(p.stem for p in CONFIGS.glob("*.yaml"))


def test_checkout_is_the_data_folder():
    assert data.data_dir() == ROOT
    assert data.configs_dir() == CONFIGS and data.urdf_dir() == ROOT / "urdf"
    assert data.shipped_names() == SHIPPED


def test_pyproject_lists_every_code_package():
    """``packages`` is a hand-written list (it maps urdf/ and configs/ into the wheel):
    every folder of uvms_pin with an __init__.py must be on it, or the wheel lacks it."""
    tool = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = {p for p in tool["packages"] if not p.startswith("uvms_pin._data")}
    found = {".".join(init.parent.relative_to(ROOT).parts)
             for init in (ROOT / "uvms_pin").rglob("__init__.py")}
    assert listed == found
    assert tool["package-dir"] == {"uvms_pin._data.urdf": "urdf",
                                   "uvms_pin._data.configs": "configs",
                                   "uvms_pin._data.configs.campaigns": "configs/campaigns"}


@pytest.mark.parametrize("name", ["paper_scheme2", "paper_scheme1_noisy"])
def test_a_bare_name_loads_the_shipped_config(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                   # not the checkout: no configs/ here
    cfg = uvms_pin.load_config(name)
    assert cfg.name == name
    assert Path(cfg.source_file) == CONFIGS / f"{name}.yaml"
    assert Path(cfg.system.vehicle.urdf) == ROOT / "urdf" / "uvms_paper.urdf"
    assert uvms_pin.load_system(name).config.name == name


def test_an_unknown_bare_name_lists_the_shipped_ones(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError) as info:
        uvms_pin.load_config("paper_schem2")
    message = str(info.value)
    assert "Did you mean 'paper_scheme2'" in message
    for name in SHIPPED:
        assert name in message


def test_paths_are_still_paths(tmp_path, monkeypatch):
    """A missing .yaml, or a name with a folder, is a path, not a shipped name; a file of
    that bare name in the working folder wins over the shipped config."""
    monkeypatch.chdir(tmp_path)
    for missing in ("paper_scheme2.yaml", "sub/paper_scheme2"):
        with pytest.raises(ConfigError, match="config file not found"):
            uvms_pin.load_config(missing)
    raw = yaml.safe_load((CONFIGS / "paper_case_study.yaml").read_text())
    raw["name"] = "local"
    raw["system"]["vehicle"]["urdf"] = str(ROOT / "urdf" / "uvms_paper.urdf")
    (tmp_path / "paper_scheme2").write_text(yaml.safe_dump(raw))
    with pytest.warns(data.ShippedNameWarning, match="used the local file ./paper_scheme2"):
        assert uvms_pin.load_config("paper_scheme2").name == "local"


def test_extends_a_shipped_config_by_name(tmp_path):
    (tmp_path / "mine.yaml").write_text("extends: paper_scheme2\nname: mine\n"
                                        "simulation: {duration: 0.5}\n")
    cfg = uvms_pin.load_config(tmp_path / "mine.yaml")
    assert cfg.name == "mine" and cfg.simulation.duration == 0.5
    assert Path(cfg.system.vehicle.urdf) == ROOT / "urdf" / "uvms_paper.urdf"
    (tmp_path / "bad.yaml").write_text("extends: paper_schem2\n")
    with pytest.raises(ConfigError, match="shipped config"):
        uvms_pin.load_config(tmp_path / "bad.yaml")


def test_first_sentence():
    assert data.first_sentence("Start at eq. 35. Then   stop.") == "Start at eq. 35."
    assert data.first_sentence("a\n b (x = 2.5 m); c") == "a b (x = 2.5 m); c"


def test_configs_command_lists_every_shipped_config(capsys):
    assert main(["configs", "--full"]) == 0
    out = capsys.readouterr().out
    lines = {line.split()[0]: line for line in out.splitlines()[1:] if line.startswith("  ")}
    for name in SHIPPED:
        description = data.describe(CONFIGS / f"{name}.yaml")
        assert description, f"{name}.yaml has no description and no leading comment"
        assert lines[name].split(None, 1)[1] == description
    assert data.describe(CONFIGS / "paper_scheme2_noisy.yaml").startswith(
        "paper_scheme2 with noisy sensors")           # no description: its first comment
    assert "scheme2_robustness.yaml" in out


def test_run_and_check_take_a_bare_name(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["check", "paper_case_study"]) == 0
    assert "config: paper_case_study" in capsys.readouterr().out
    assert main(["check", "paper_schem2"]) == 2
    assert "Did you mean 'paper_scheme2'" in capsys.readouterr().err


def _copy_source(dest: Path) -> Path:
    """What a wheel is built from, copied out of the checkout (the build writes build/ and
    an egg-info beside pyproject.toml; none of that lands in the work tree)."""
    dest.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, dest / name)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")
    for name in ("uvms_pin", "urdf", "configs"):
        shutil.copytree(ROOT / name, dest / name, ignore=ignore)
    return dest


def _pip(*args: str, cwd: Path) -> None:
    done = subprocess.run([sys.executable, "-m", "pip", *args, "--no-index", "--no-deps",
                           "--disable-pip-version-check", "-q"], cwd=cwd,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, (
        f"pip {' '.join(args)} failed (the wheel is built offline, without build isolation: "
        f"the environment needs setuptools>=77, as the test extra says):\n"
        f"{done.stdout}\n{done.stderr}")


def test_the_wheel_ships_models_and_configs_and_runs_outside_the_checkout(tmp_path):
    src = _copy_source(tmp_path / "src")
    wheels = tmp_path / "wheels"
    _pip("wheel", "--no-build-isolation", "-w", str(wheels), ".", cwd=src)
    (wheel,) = wheels.glob("uvms_pin-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    shipped = [p.relative_to(ROOT) for p in [*(ROOT / "urdf").rglob("*"),
                                             *(ROOT / "configs").rglob("*.yaml"),
                                             *(ROOT / "configs").rglob("*.md")]
               if p.is_file() and not p.name.startswith(".") and "__pycache__" not in p.parts]
    assert len(shipped) >= 10
    for rel in shipped:
        assert f"uvms_pin/_data/{rel.as_posix()}" in names
    assert "uvms_pin/config/shipped.py" in names and "uvms_pin/ik/tasks/__init__.py" in names

    site = tmp_path / "site"
    _pip("install", "--target", str(site), str(wheel), cwd=tmp_path)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    script = textwrap.dedent(f"""
        import sys
        from pathlib import Path
        import numpy as np
        import uvms_pin
        from uvms_pin.runner import build_simulator
        site = Path({str(site)!r}).resolve()
        assert Path(uvms_pin.__file__).resolve().is_relative_to(site), uvms_pin.__file__
        system = uvms_pin.load_system("paper_scheme2")
        assert Path(system.config.source_file).resolve().is_relative_to(site)
        assert Path(system.config.system.vehicle.urdf).resolve().is_relative_to(site)
        result = build_simulator(system).run(duration=1.0)
        assert abs(result.t[-1] - 1.0) < 1e-9 and np.all(np.isfinite(result.v))
        from uvms_pin.cli import main
        sys.exit(main(["configs"]))
    """)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = os.pathsep.join([str(site), *filter(None, [os.environ.get(
        "PYTHONPATH")])])
    env["MPLBACKEND"] = "Agg"
    done = subprocess.run([sys.executable, "-c", script], cwd=elsewhere, env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert str(site / "uvms_pin" / "_data" / "configs") in done.stdout
    assert "paper_scheme2" in done.stdout


def test_the_notebooks_extra_installs_what_its_readme_runs():
    """notebooks/README.md runs `jupyter lab` and `jupyter execute`: the extra carries
    jupyterlab (the first) and nbclient (whose `jupyter-execute` is the second)."""
    import re

    extra = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
        "optional-dependencies"]["notebooks"]
    names = {re.split(r"[<>=\[ ]", spec)[0] for spec in extra}
    readme = (ROOT / "notebooks" / "README.md").read_text()
    needs = {"jupyter lab": "jupyterlab", "jupyter execute": "nbclient"}
    for command, package in needs.items():
        assert command in readme
        assert package in names, (command, extra)
