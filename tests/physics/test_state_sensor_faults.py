"""Faults of the state sensors (issue 28): the vehicle pose, the joint encoders and the
velocities each drop out, take a bias, spike or lag, exactly as the fault says, and the
controller of a real run reads what the faulty sensor reads, with its valid flags."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from uvms_pin.config import FaultConfig, StateSensorConfig
from uvms_pin.errors import ConfigError
from uvms_pin.loading.config_loader import load_config
from uvms_pin.loading.system_loader import load_system
from uvms_pin.physics import kinematics as kin
from uvms_pin.physics.sensor_faults import SignalFaults
from uvms_pin.physics.sensors import StateSensor
from uvms_pin.sim.measurement import Controller
from uvms_pin.sim.simulator import Simulator

from ..conftest import CONFIGS

PERIOD = 0.1           # [s] between readings in the unit tests


def _signal(kind, start=0.3, end=0.6, length=4, **keys):
    return SignalFaults([FaultConfig("joint_encoders", kind, start, end, **keys)], length,
                        PERIOD, (2, 1))


def _readings(faults, n=10, size=4):
    """The readings of n instants of a signal whose entries all equal the instant's number."""
    out = [faults.read(PERIOD * k, np.full(size, float(k))) for k in range(n)]
    return [r.tolist() for r, _ in out], [v for _, v in out]


def test_a_dropout_holds_the_last_reading_and_is_not_valid():
    readings, valid = _readings(_signal("dropout"))
    # instants 3, 4, 5 (0.3 <= t < 0.6) hold instant 2's reading
    assert [r[0] for r in readings] == [0, 1, 2, 2, 2, 2, 6, 7, 8, 9]
    assert valid == [True] * 3 + [False] * 3 + [True] * 4


def test_a_bias_adds_its_value_while_it_lasts():
    bias = (0.5, -1.0, 2.0, 0.25)
    readings, valid = _readings(_signal("bias", value=bias))
    for k, reading in enumerate(readings):
        expected = np.full(4, float(k)) + (np.array(bias) if 3 <= k < 6 else 0.0)
        assert reading == expected.tolist()
    assert all(valid)


def test_a_delay_shifts_the_readings_by_whole_periods():
    readings, _ = _readings(_signal("delay", start=0.5, end=None, periods=3))
    # from instant 5 on, the reading of 3 instants before
    assert [r[0] for r in readings] == [0, 1, 2, 3, 4, 2, 3, 4, 5, 6]


def test_a_delayed_dropout_hands_on_its_validity_late_too():
    faults = SignalFaults([FaultConfig("velocity", "dropout", 0.3, 0.5),
                           FaultConfig("velocity", "delay", 0.0, None, periods=2)], 4,
                          PERIOD, (2, 2))
    readings, valid = _readings(faults)
    assert valid == [True] * 5 + [False] * 2 + [True] * 3
    assert [r[0] for r in readings] == [0, 0, 0, 1, 2, 2, 2, 5, 6, 7]


def test_spikes_come_at_their_rate_on_one_entry_with_their_size():
    """rate 5 /s at 10 readings a second: each reading spikes with probability 1/2, so over
    2000 readings the count is binomial (mean 1000, std 22.4); 110 is 5 std.  A spike
    changes exactly one entry by exactly +-size, each sign about half the time."""
    faults = _signal("spikes", start=0.0, end=None, rate_hz=5.0, size=0.75)
    changes = []
    for k in range(2000):
        clean = np.full(4, 1.0)
        reading, valid = faults.read(PERIOD * k, clean)
        assert valid
        changes.append(reading - clean)
    changes = np.array(changes)
    spiked = changes[np.any(changes != 0.0, axis=1)]
    assert abs(len(spiked) - 1000) < 110
    assert np.all(np.count_nonzero(spiked, axis=1) == 1)
    values = spiked[spiked != 0.0]
    assert np.all(np.abs(values) == 0.75)
    assert abs(int(np.sum(values > 0)) - len(values) / 2) < 5 * np.sqrt(len(values)) / 2


def test_the_state_sensor_splits_pose_joints_and_velocity():
    faults = (FaultConfig("vehicle_pose", "bias", 0.0, None, value=(1, 2, 3, 0.1, 0.2, 0.3)),
              FaultConfig("joint_encoders", "dropout", 0.0, None),
              FaultConfig("velocity", "bias", 0.0, None, value=tuple(range(9))))
    sensor = StateSensor(StateSensorConfig(), 3, faults, PERIOD)
    assert sensor.has_faults
    eta_q, zeta = np.arange(9.0), np.zeros(9)
    out, v, valid = sensor.faulty(0.0, eta_q, zeta)
    assert out.tolist() == [1, 3, 5, 3.1, 4.2, 5.3, 6, 7, 8]
    assert v.tolist() == list(range(9))
    assert valid == (True, False, True) and sensor.valid.tolist() == [1.0, 0.0, 1.0]
    out, _, _ = sensor.faulty(0.1, eta_q + 1.0, zeta)
    assert out[6:].tolist() == [6, 7, 8]          # the encoders' first reading, held
    assert eta_q.tolist() == list(range(9))       # the input is not changed


class _Spy(Controller):
    """Zero input; keeps every measurement the Simulator hands it."""

    def __init__(self):
        self.seen = []

    def reset(self, state, period):
        self.seen.clear()

    def __call__(self, measurement):
        self.seen.append(measurement)
        return np.zeros(measurement.v.size)


def _faulty_run(tmp_path, faults, duration=0.3):
    raw = {"extends": str(CONFIGS / "paper_scheme2.yaml"), "name": "state_faults",
           "faults": faults, "simulation": {"duration": duration}}
    path = tmp_path / "state_faults.yaml"
    path.write_text(yaml.safe_dump(raw))
    spy = _Spy()
    result = Simulator(load_system(path), spy).run()
    return spy.seen, result


def test_the_controller_of_a_run_reads_the_faulty_pose_and_its_flag(tmp_path):
    seen, result = _faulty_run(tmp_path, [
        {"component": "vehicle_pose", "kind": "dropout", "start": 0.1, "end": 0.2},
        {"component": "joint_encoders", "kind": "bias", "start": 0.0,
         "value": [0.01, 0.02, 0.03]}])
    t = np.array([m.t for m in seen])
    out = (t >= 0.1 - 1e-12) & (t < 0.2 - 1e-12)
    assert [m.pose_valid for m in seen] == (~out).tolist()
    assert all(m.joints_valid and m.velocity_valid for m in seen)
    held = [kin.pin_q_to_paper(m.q_pin)[0] for m in np.array(seen)[out]]
    last = kin.pin_q_to_paper(seen[int(np.argmax(out)) - 1].q_pin)[0]
    for eta in held:
        np.testing.assert_allclose(eta, last, rtol=0, atol=1e-12)   # a quaternion round trip
    # the encoders read the true joints plus the bias; the records keep the truth
    k = np.searchsorted(result.t, seen[-1].t)
    np.testing.assert_allclose(seen[-1].q_pin[7:] - result.q[k], [0.01, 0.02, 0.03],
                               rtol=0, atol=1e-15)
    valid = result.arrays["state_valid"]
    assert valid.shape == (result.t.size, 3)
    dropped = (result.t >= 0.1 - 1e-12) & (result.t < 0.2 - 1e-12)
    assert np.all(valid[dropped, 0] == 0.0) and np.all(valid[~dropped, 0] == 1.0)


@pytest.mark.parametrize("fault, message", [
    ({"component": "vehicle_pose", "kind": "bias", "value": [1, 2, 3], "start": 0.1},
     r"faults\[0\]\.value.*6 finite numbers"),
    ({"component": "velocity", "kind": "off", "start": 0.1},
     r"faults\[0\]\.kind.*a fault of a velocity: one of \['dropout'"),
    ({"component": "joint_encoders", "kind": "dropout", "name": "joint1", "start": 0.1},
     r"faults\[0\]\.name.*no name"),
])
def test_a_bad_state_sensor_fault_is_a_config_error(tmp_path, fault, message):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({"extends": str(CONFIGS / "paper_scheme2.yaml"),
                                    "faults": [fault]}))
    with pytest.raises(ConfigError, match=message):
        load_config(path)


def test_a_bias_of_the_wrong_size_for_the_model_is_named_when_it_loads(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({"extends": str(CONFIGS / "paper_scheme2.yaml"),
                                    "faults": [{"component": "joint_encoders", "kind": "bias",
                                                "value": [0.1, 0.2], "start": 0.1}]}))
    with pytest.raises(ConfigError, match=r"faults\[0\]\.value' has 2 entries.*expected 3"):
        load_system(path)
