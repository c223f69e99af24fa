"""The thruster fault detector of ``fault_knowledge: detected`` (issue 28): the currents'
residual against its threshold and persistence, on the T200 model; and the checks that a
detector needs thrusters whose model gives their current."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from uvms_pin.config import FaultDetectionConfig
from uvms_pin.errors import ConfigError
from uvms_pin.loading.config_loader import load_config
from uvms_pin.physics.fault_detection import CurrentResidualDetector
from uvms_pin.physics.thruster_models import ThrusterBank

from ..conftest import CONFIGS

DT = 0.005


def _bank():
    return ThrusterBank.from_configs(load_config(CONFIGS / "bluerov2_heavy.yaml")
                                     .system.actuators.thrusters)


def _first_declared(detector, healthy, delivered, steps=200):
    """The instant [s] the detector first declares a thruster, and which, or (None, None)."""
    for k in range(steps):
        if detector.check(k * DT, healthy, delivered):
            return k * DT, np.flatnonzero(detector.declared).tolist()
    return None, None


def test_a_healthy_bank_is_never_declared():
    bank = _bank()
    detector = CurrentResidualDetector(FaultDetectionConfig(), bank)
    thrust = np.linspace(-30.0, 40.0, 8)
    assert _first_declared(detector, thrust, thrust.copy()) == (None, None)
    assert np.all(detector.residual == 0.0)


def test_an_off_thruster_is_declared_after_the_delay_and_stays_declared():
    bank = _bank()
    detector = CurrentResidualDetector(FaultDetectionConfig(delay_s=0.1), bank)
    healthy = np.full(8, 10.0)
    delivered = healthy.copy()
    delivered[2] = 0.0
    # the residual exceeds its bound from the first check (t = 0), so it is declared at
    # the first check at least delay_s later: t = 0.1 s
    t, which = _first_declared(detector, healthy, delivered)
    assert which == [2] and t == pytest.approx(0.1, abs=1e-12)
    expected = bank.current_at(healthy, np.zeros(8))[2] - bank.current_at(delivered,
                                                                           np.zeros(8))[2]
    assert detector.residual[2] == pytest.approx(expected, rel=1e-12)
    assert not detector.check(1.0, healthy, healthy.copy())      # latched: no new one
    assert detector.declared[2] == 1.0


def test_a_residual_below_its_bound_or_a_break_in_it_declares_nothing():
    bank = _bank()
    config = FaultDetectionConfig(current_tolerance_a=0.5, relative_tolerance=0.2,
                                  delay_s=0.1)
    detector = CurrentResidualDetector(config, bank)
    healthy = np.full(8, 10.0)
    current = bank.current_at(healthy, np.zeros(8))[0]
    bound = 0.5 + 0.2 * current
    # a weakened thruster whose current falls by 80 % of the bound: never declared
    weak = healthy.copy()
    for factor in np.linspace(1.0, 0.5, 2001):
        weak[0] = 10.0 * factor
        if current - bank.current_at(weak, np.zeros(8))[0] > 0.8 * bound:
            break
    assert _first_declared(detector, healthy, weak) == (None, None)
    # an off thruster every other 0.05 s: the residual never lasts 0.1 s
    off = healthy.copy()
    off[0] = 0.0
    for k in range(200):
        assert not detector.check(k * DT, healthy, off if (k // 10) % 2 == 0 else healthy)


def _config(tmp_path, raw):
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump({"extends": str(CONFIGS / "paper_scheme2.yaml"), **raw}))
    return path


def test_detection_needs_thrusters_whose_model_gives_current(tmp_path):
    path = _config(tmp_path, {"system": {"actuators": {"fault_knowledge": "detected"}}})
    with pytest.raises(ConfigError, match=r"fault_knowledge' is 'detected'.*model: t200.*"
                                          r"has model 'ideal'"):
        load_config(path)


def test_a_bad_detector_setting_is_named(tmp_path):
    raw = {"extends": str(CONFIGS / "bluerov2_alpha5_hover.yaml"),
           "system": {"actuators": {"fault_knowledge": "detected",
                                    "fault_detection": {"delay_s": -1.0}}}}
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError, match=r"fault_detection\.delay_s' is -1\.0"):
        load_config(path)



def test_an_off_thruster_draws_no_current_in_the_records(tmp_path):
    from uvms_pin.runner import build_simulator

    path = tmp_path / "off.yaml"
    path.write_text(yaml.safe_dump({
        "extends": str(CONFIGS / "bluerov2_alpha5_hover_thruster_lost.yaml"),
        "simulation": {"duration": 11.0}}))
    result = build_simulator(path).run()
    i = result.meta["thrusters"].index("t3")
    after = result.t >= 10.0 + 0.01
    assert np.all(result.thruster_current[after, i] == 0.0)
    assert np.any(result.thruster_current[~after, i] > 0.0)
    others = [k for k in range(8) if k != i]
    assert np.any(result.thruster_current[after][:, others] > 0.0)
