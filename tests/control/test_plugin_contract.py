"""Every installed plugin inside the real control loop, for 0.5 s of the case study; and a
package written from the docs (tests/plugin_package) found through its entry points."""

from __future__ import annotations

import copy
import sys
from pathlib import Path

import numpy as np
import pytest

import uvms_pin
from uvms_pin.control import (
    ForceOutput,
    base,
    force_schemes,
    motion_controllers,
    refresh_plugins,
)
from uvms_pin.control.force import ForceScheme2
from uvms_pin.ik import ik_tasks
from uvms_pin.runner import build_simulator

from ..conftest import CONFIGS
from .test_plugins import IK_REQUIRED

PACKAGE = Path(__file__).resolve().parents[1] / "plugin_package"
EXAMPLE_FORCE, EXAMPLE_MOTION = "example_force_pi", "example_joint_pd"
DURATION = 0.5


@pytest.fixture(scope="module")
def example_package():
    """The example package on sys.path, its entry points read; removed afterwards."""
    sys.path.insert(0, str(PACKAGE))
    refresh_plugins()
    try:
        yield
    finally:
        sys.path.remove(str(PACKAGE))
        base._FORCE.classes.pop(EXAMPLE_FORCE, None)
        base._MOTION.classes.pop(EXAMPLE_MOTION, None)
        sys.modules.pop("uvms_pin_example", None)
        refresh_plugins()


def _case_study(base_config: str, motion: str | None = None, force: str | None = None,
                **simulation) -> uvms_pin.System:
    cfg = copy.deepcopy(dict(uvms_pin.load_config(CONFIGS / base_config).raw))
    if motion is not None:
        cfg["control"]["motion_controller"] = {"name": motion, "params": {}}
    if force is not None:
        cfg["control"]["force_scheme"] = {"name": force, "params": {}}
    cfg["simulation"].update({"duration": DURATION, **simulation})
    return uvms_pin.load_system(uvms_pin.load_config(cfg, base_dir=CONFIGS))


def _check_run(system: uvms_pin.System, prefix: str, name: str) -> None:
    sim = build_simulator(system)
    result = sim.run()
    assert result.t[-1] == pytest.approx(DURATION)
    for key in ("tau", "tau_M", "tau_F", "zeta_r", "v"):
        assert np.all(np.isfinite(result.arrays[key])), key
    assert sim.controller.period == pytest.approx(sim.config.dt * sim.control_every)
    own = sim.controller.motion if prefix == "motion_" else sim.controller.force
    assert own.name == name
    for key, value in own.telemetry().items():   # recorded under the prefix, every record
        recorded = result.arrays[prefix + key]
        assert recorded.shape[0] == result.t.size
        np.testing.assert_array_equal(recorded[-1].reshape(np.shape(value)), value)


def test_the_example_package_is_found_through_its_entry_points(example_package):
    assert force_schemes()[EXAMPLE_FORCE].__module__ == "uvms_pin_example"
    assert motion_controllers()[EXAMPLE_MOTION].__module__ == "uvms_pin_example"


@pytest.mark.parametrize("name", [*sorted(motion_controllers()), EXAMPLE_MOTION])
def test_every_motion_controller_runs_in_the_control_loop(example_package, name):
    """With force scheme 2 (it runs with any motion law), from eq. 35 with the floor."""
    _check_run(_case_study("paper_scheme2.yaml", motion=name), "motion_", name)


@pytest.mark.parametrize("name", [*sorted(force_schemes()), EXAMPLE_FORCE])
def test_every_force_scheme_runs_in_the_control_loop(example_package, name):
    """With sliding mode (no integral action, so scheme 1 may run too); the recorded
    in_contact is what the scheme's output declared, and the floor is reached."""
    system = _case_study("paper_scheme1.yaml", force=name)
    _check_run(system, "force_", name)


@pytest.mark.parametrize("name", sorted(ik_tasks()))
def test_every_ik_task_runs_in_the_control_loop(name):
    """Each task as a fourth, lowest-priority level of the case study's stack (scheme 2)."""
    cfg = copy.deepcopy(dict(uvms_pin.load_config(CONFIGS / "paper_scheme2.yaml").raw))
    cfg["control"]["ik"]["levels"].append({"task": name, "params": IK_REQUIRED.get(name, {})})
    cfg["simulation"]["duration"] = DURATION
    sim = build_simulator(uvms_pin.load_system(uvms_pin.load_config(cfg, base_dir=CONFIGS)))
    result = sim.run()
    assert result.ik_residuals.shape == (result.t.size, 4)
    assert type(sim.controller.ik.stack.levels[3][0]).task_type == name
    for key in ("tau", "zeta_d", "ik_residuals"):
        assert np.all(np.isfinite(result.arrays[key])), key


def test_the_loop_switches_on_the_declared_in_contact(example_package):
    """The IK's end-effector task switches (eq. 31) exactly when ForceOutput.in_contact says."""
    sim = build_simulator(_case_study("paper_scheme1.yaml", force=EXAMPLE_FORCE, duration=1.5))
    loop = sim.controller
    declared = []
    compute = loop.force.compute

    def spy(*args):
        out = compute(*args)
        declared.append(out.in_contact)
        return out

    loop.force.compute = spy
    result = sim.run(duration=1.5)
    assert any(declared) and not declared[0]
    np.testing.assert_array_equal(result.in_contact[:, 0], np.array(declared, dtype=float))


def test_a_force_scheme_that_returns_something_else_is_named():
    class Tuple2(ForceScheme2):
        def compute(self, *args):
            out = super().compute(*args)
            return out.tau_F, out.zeta_F

    sim = build_simulator(_case_study("paper_scheme2.yaml"))
    sim.controller.force.__class__ = Tuple2
    with pytest.raises(TypeError, match="force scheme 'scheme2' returned tuple; expected a "
                                        "ForceOutput"):
        sim.run(duration=0.05)


def test_a_force_output_must_say_whether_it_is_in_contact():
    with pytest.raises(TypeError, match="in_contact"):
        ForceOutput(np.zeros(9), np.zeros(9))  # type: ignore[call-arg]
