"""The BlueROV2 Heavy + Alpha 5 hover with a thruster lost at 10 s (issue 28), run to the
config's 30 s: with an allocation that knows (fault_knowledge: ideal), losing any one of the
eight T200s keeps the vehicle within 10 cm and 5 deg; without it, a vertical one is lost
with the vehicle rolled far out of that band, and the goals say so."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from uvms_pin.analysis.goals import evaluate_goals
from uvms_pin.physics.thruster_models import ThrusterBank
from uvms_pin.runner import build_simulator

from ..conftest import CONFIGS

EXAMPLE = CONFIGS / "bluerov2_alpha5_hover_thruster_lost.yaml"
THRUSTERS = ("t1", "t2", "t3", "t4", "t5", "t6", "t7", "t8")


def _run(tmp_path, thruster: str, knowledge: str):
    raw = {"extends": str(EXAMPLE), "name": f"lost_{thruster}_{knowledge}",
           "system": {"actuators": {"fault_knowledge": knowledge}},
           "faults": [{"component": "thruster", "name": thruster, "kind": "off",
                       "start": 10.0}]}
    path = tmp_path / f"{thruster}_{knowledge}.yaml"
    path.write_text(yaml.safe_dump(raw))
    sim = build_simulator(path)
    return sim, sim.run()


def _excursion(result) -> tuple[float, float]:
    """Largest distance from the start [m] and largest attitude change [deg], whole run."""
    eta = result.eta
    return (float(np.linalg.norm(eta[:, :3] - eta[0, :3], axis=1).max()),
            float(np.degrees(np.abs(eta[:, 3:] - eta[0, 3:]).max())))


@pytest.mark.parametrize("thruster", THRUSTERS)
def test_losing_any_thruster_with_ideal_knowledge_keeps_the_station(tmp_path, thruster):
    _, result = _run(tmp_path, thruster, "ideal")
    distance, attitude = _excursion(result)
    assert distance <= 0.10 and attitude <= 5.0, (distance, attitude)
    # and it settles again: the last 5 s at rest (the config's settles goal)
    late = result.t >= 25.0
    assert float(np.linalg.norm(result.nu[late, :3], axis=1).mean()) <= 1e-3


def test_the_shipped_example_meets_its_goals(tmp_path):
    sim, result = _run(tmp_path, "t3", "ideal")
    outcomes = evaluate_goals(sim.system.config.goals, result)
    assert outcomes and all(o.passed for o in outcomes), [o.line() for o in outcomes]


def test_without_knowledge_losing_a_vertical_thruster_is_reported(tmp_path):
    """The allocation keeps asking t5 for thrust it cannot give: the vehicle rolls tens of
    degrees (66 deg when this test was written) and its station goal fails."""
    sim, result = _run(tmp_path, "t5", "none")
    _, attitude = _excursion(result)
    assert attitude > 20.0
    failed = [o.name for o in evaluate_goals(sim.system.config.goals, result) if not o.passed]
    assert any(name.startswith("station") for name in failed), failed


@pytest.mark.parametrize("thruster", ["t3", "t5"])
def test_a_detected_loss_is_declared_and_the_station_kept(tmp_path, thruster):
    """Detected (issue 28): the current residual declares the lost thruster within 0.5 s,
    the allocation then asks nothing of it, and the vehicle stays within 10 cm and comes
    back to rest; its attitude change, larger than with ideal knowledge while the detector
    waits, is reported in docs/faults.md."""
    sim, result = _run(tmp_path, thruster, "detected")
    i = THRUSTERS.index(thruster)
    declared = result.arrays["thruster_detected"]
    assert not declared[result.t < 10.0].any()
    first = float(result.t[np.argmax(declared[:, i] > 0)])
    assert 10.0 < first <= 10.5 and declared[-1].tolist() == [float(k == i) for k in range(8)]
    neutral = ThrusterBank.from_configs(sim.system.config.system.actuators.thrusters
                                        ).models[i].neutral      # its PWM at zero thrust
    assert np.all(result.thruster_command[result.t > first + 0.01, i] == neutral)
    distance, _ = _excursion(result)
    assert distance <= 0.10
    late = result.t >= 25.0
    assert float(np.linalg.norm(result.nu[late, :3], axis=1).mean()) <= 1e-3


def test_the_detector_declares_nothing_in_a_healthy_hover(tmp_path):
    raw = {"extends": str(CONFIGS / "bluerov2_alpha5_hover.yaml"), "name": "healthy",
           "system": {"actuators": {"fault_knowledge": "detected"}}}
    path = tmp_path / "healthy.yaml"
    path.write_text(yaml.safe_dump(raw))
    result = build_simulator(path).run()
    assert not result.arrays["thruster_detected"].any()
