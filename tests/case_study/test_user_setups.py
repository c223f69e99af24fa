"""A user's own UVMS through the command line (issue 23): each setup's `uvms-pin check`
refuses, warns or passes as its numbers say, and `run` judges the goals (exit 3 on a miss).
The composed-and-trimmed setups are in tests/compose/test_compose.py."""

from __future__ import annotations

import copy
from dataclasses import dataclass

import pytest
import yaml

from uvms_pin.cli import main

from ..analysis.test_feasibility import _arm_on_bluerov2, _raw
from ..conftest import CONFIGS


@dataclass(frozen=True)
class Setup:
    """A config, the exit code `uvms-pin check` must give, and what its output must say."""

    id: str
    config: dict
    check_exit: int
    says: tuple[str, ...]


def _push(force_z: float) -> dict:
    cfg = _raw("bluerov2_alpha5_push.yaml")
    cfg["name"] = f"push_{force_z:g}"
    cfg["control"]["mission"]["force"] = [0.0, 0.0, force_z]
    cfg["goals"]["force"]["target_n"] = force_z
    return cfg


SETUPS = [
    # refused: short in pitch at the zero pose (29.2 N m needed, 24.8 N m available)
    Setup("ur5_on_bluerov2", _arm_on_bluerov2("ur5", [0.0] * 6), 2,
          ("pitch", "N m", "refused")),
    # held (9 % of capacity), but its light links warned about
    Setup("bravo7_on_bluerov2", _arm_on_bluerov2("bravo7", [0, 30, 60, 0, 30, 0]), 0,
          ("warning:", "kg/m^3", "feasible")),
    # 150 N down: the pitch moment at the contact pose is beyond the thrusters (51.1 N max)
    Setup("push_150N", _push(150.0), 2, ("refused", "51.1 N")),
    Setup("push_10N", _push(10.0), 0, ("feasible", "ok")),
]


def _write(tmp_path, config: dict):
    """The config as a file of the user's, its shipped URDF paths made absolute."""
    config = copy.deepcopy(config)
    for part in ("vehicle", "arm"):
        urdf = (config["system"].get(part) or {}).get("urdf", "")
        if urdf and not urdf.startswith(("/", "package://")):
            config["system"][part]["urdf"] = str((CONFIGS / urdf).resolve())
    path = tmp_path / f"{config['name']}.yaml"
    path.write_text(yaml.safe_dump(config))
    return path


@pytest.mark.parametrize("setup", SETUPS, ids=lambda s: s.id)
def test_check_judges_what_the_actuators_can_hold(tmp_path, capsys, setup):
    code = main(["check", str(_write(tmp_path, setup.config))])
    text = capsys.readouterr()
    output = text.out + text.err
    assert code == setup.check_exit, output
    for phrase in setup.says:
        assert phrase in output, (phrase, output)
    if code:
        assert "uvms-pin: error:" in text.err and "Traceback" not in output


def test_run_refuses_before_simulating(tmp_path, capsys):
    """`run` of the 150 N push exits 2 and writes nothing."""
    out = tmp_path / "out"
    assert main(["run", str(_write(tmp_path, _push(150.0))), "--out", str(out)]) == 2
    assert "the actuators cannot hold" in capsys.readouterr().err and not out.exists()


def test_so101_composed_trimmed_checked_and_run_through_the_cli(tmp_path, capsys):
    """compose --trim, check, run: the SO-101 on the BlueROV2 Heavy holds station within
    2 cm and 2 deg (its composed goals), exit 0 at each step."""
    import json

    config = tmp_path / "so101_rov.yaml"
    assert main(["compose", "bluerov2_heavy", "so101", "--trim", "--out", str(config)]) == 0
    assert "B - W = +" in capsys.readouterr().out
    assert main(["check", str(config)]) == 0
    assert capsys.readouterr().out.rstrip().endswith("ok")
    out = tmp_path / "run"
    assert main(["run", str(config), "--out", str(out), "--quiet"]) == 0
    goals = {g["name"]: g for g in json.loads((out / "summary.json").read_text())["goals"]}
    assert goals["station position"]["target"] == 0.02 and goals["station position"]["passed"]
    assert goals["station attitude"]["target"] == 2.0 and goals["station attitude"]["passed"]
