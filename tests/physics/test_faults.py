"""Thruster faults (issue 28): each kind changes exactly what the thruster delivers, the
allocation that knows reallocates over the healthy ones, and a bad fault is refused."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from uvms_pin.config import FaultConfig
from uvms_pin.errors import ConfigError
from uvms_pin.loading.config_loader import load_config
from uvms_pin.physics.actuators import Actuators
from uvms_pin.physics.faults import FAULT_CODES

from ..conftest import CONFIGS

NV = 10            # BlueROV2 Heavy + Alpha 5: 6 + 4
#: a hover-sized wrench [N, N m] that eight T200s reach with margin, and another
WRENCH = np.array([4.0, -1.5, 2.0, 0.3, -0.2, 0.4])
WRENCH_2 = np.array([-2.0, 3.0, -1.0, -0.1, 0.3, -0.2])
#: the allocation is a pseudoinverse product and one B product: a few roundings of
#: O(10 N) numbers
ATOL = 1e-12


def _ideal_thrusters():
    """The BlueROV2 Heavy's eight thrusters, ideal (thrust as allocated, no lag)."""
    actuators = load_config(CONFIGS / "bluerov2_heavy.yaml").system.actuators
    return dataclasses.replace(actuators, thrusters=tuple(
        dataclasses.replace(t, model="ideal", time_constant=0.0) for t in actuators.thrusters))


def _actuators(kind, knowledge="none", factor=None, start=1.0, end=None, name="t3"):
    config = dataclasses.replace(_ideal_thrusters(), fault_knowledge=knowledge)
    fault = FaultConfig("thruster", kind, start, end, name=name, factor=factor)
    return Actuators(config, NV, (fault,))


def _command(actuators, wrench):
    actuators.set_command(np.concatenate([wrench, np.zeros(NV - 6)]))


def test_off_gives_a_zero_column():
    act = _actuators("off")
    act.set_time(0.0)
    _command(act, WRENCH)
    healthy = act.delivered.copy()
    act.set_time(1.0)
    i = act.names.index("t3")
    assert act.delivered[i] == 0.0 and act.thrust[i] == healthy[i] != 0.0
    others = [k for k in range(8) if k != i]
    np.testing.assert_allclose(act.applied[:6], act.B[:, others] @ healthy[others],
                               rtol=0, atol=ATOL)
    assert act.faults.codes.tolist() == [0, 0, FAULT_CODES["off"], 0, 0, 0, 0, 0]


def test_stuck_holds_the_thrust_it_had_when_it_stuck():
    act = _actuators("stuck")
    _command(act, WRENCH)
    i = act.names.index("t3")
    held = act.delivered[i]
    act.set_time(1.0)
    _command(act, WRENCH_2)
    assert act.thrust[i] != held                       # it is commanded elsewhere...
    assert act.delivered[i] == held                    # ...and delivers what it had
    act.set_time(2.0)
    _command(act, WRENCH)
    assert act.delivered[i] == held


def test_efficiency_scales_the_thrust():
    act = _actuators("efficiency", factor=0.4)
    act.set_time(1.0)
    _command(act, WRENCH)
    i = act.names.index("t3")
    assert act.delivered[i] == 0.4 * act.thrust[i]
    others = [k for k in range(8) if k != i]
    np.testing.assert_array_equal(act.delivered[others], act.thrust[others])


def test_reversed_delivers_the_opposite():
    act = _actuators("reversed")
    act.set_time(1.0)
    _command(act, WRENCH)
    i = act.names.index("t3")
    assert act.thrust[i] != 0.0 and act.delivered[i] == -act.thrust[i]


def test_a_fault_ends_at_its_end_and_only_then():
    act = _actuators("off", start=1.0, end=2.0)
    _command(act, WRENCH)
    i = act.names.index("t3")
    for t, off in ((0.999, False), (1.0, True), (1.999, True), (2.0, False)):
        act.set_time(t)
        assert (act.delivered[i] == 0.0) == off, t
    np.testing.assert_array_equal(act.delivered, act.thrust)


def test_a_fault_that_starts_changes_the_inputs_version():
    """The integrators keep their acceleration while the version holds (Verlet's cache)."""
    act = _actuators("off")
    _command(act, WRENCH)
    before = act.version
    act.set_time(0.5)
    assert act.version == before                       # nothing started
    act.set_time(1.0)
    assert act.version > before


@pytest.mark.parametrize("kind, factor", [("off", None), ("stuck", None),
                                          ("efficiency", 0.3), ("reversed", None)])
def test_an_allocation_that_knows_gives_the_commanded_wrench(kind, factor):
    """fault_knowledge ideal: the pseudoinverse of B diag(g) (the failed column removed,
    a weak one scaled, a reversed one negated; a stuck one's wrench taken off first) still
    produces the command, which seven thrusters of this layout can (B keeps rank 6)."""
    known = _actuators(kind, "ideal", factor)
    blind = _actuators(kind, "none", factor)
    for act in (known, blind):
        _command(act, WRENCH_2)
        act.set_time(1.0)
        _command(act, WRENCH)
    np.testing.assert_allclose(known.applied[:6], WRENCH, rtol=0, atol=1e-9)
    assert np.max(np.abs(blind.applied[:6] - WRENCH)) > 0.1
    if kind in ("off", "stuck"):          # no thrust is asked of a thruster known failed
        assert known.command[known.names.index("t3")] == 0.0


def test_the_bounded_allocation_that_knows_asks_nothing_of_a_failed_thruster():
    """allocation: qp beyond the limits, with a thruster known off: the QP runs on B
    diag(g) with that thruster's bounds at 0 (DAQP leaves a free zero column at 0 too, so
    this holds the path, not the bounds alone): it is commanded nothing, the others stay
    within their limits."""
    config = dataclasses.replace(_ideal_thrusters(), allocation="qp", fault_knowledge="ideal")
    act = Actuators(config, NV, (FaultConfig("thruster", "off", 0.0, name="t3"),))
    act.set_time(0.0)
    _command(act, 1000.0 * WRENCH)                     # far beyond the thrusters' limits
    assert act.saturated
    assert act.command[act.names.index("t3")] == 0.0
    assert np.all(act.command <= act.max_thrust + 1e-9)
    assert np.all(act.command >= -act.max_reverse_thrust - 1e-9)


def test_a_run_records_the_faults_and_the_delivered_thrust(tmp_path):
    from uvms_pin.runner import build_simulator

    result = build_simulator(CONFIGS / "bluerov2_alpha5_hover_thruster_lost.yaml").run(
        duration=11.0)
    i = result.meta["thrusters"].index("t3")
    codes = result.arrays["thruster_fault"][:, i]
    after = result.t >= 10.0
    assert set(codes[after]) == {FAULT_CODES["off"]} and set(codes[~after]) == {0.0}
    assert np.all(result.thrust[after, i] == 0.0) and np.any(result.thrust[~after, i] != 0)
    assert result.meta["thruster_fault_codes"]["1"] == "off"
    assert result.meta["faults"][0]["name"] == "t3"


# ----------------------------------------------------------------------------- bad faults
def _config(faults, duration=5.0):
    raw = {"extends": str(CONFIGS / "bluerov2_heavy.yaml"), "faults": faults,
           "simulation": {"duration": duration}}
    return raw


@pytest.mark.parametrize("fault, message", [
    ({"name": "t33", "kind": "off", "start": 1.0}, r"faults\[0\]\.name.*Did you mean 't3'"),
    ({"name": "t3", "kind": "off", "start": 6.0}, r"faults\[0\]\.start.*0 to .* 5 s"),
    ({"name": "t3", "kind": "off", "start": 2.0, "end": 1.0}, r"faults\[0\]\.end.*after"),
    ({"name": "t3", "kind": "efficiency", "factor": 1.5, "start": 1.0},
     r"faults\[0\]\.factor.*0 to 1"),
    ({"name": "t3", "kind": "efficiency", "start": 1.0}, r"faults\[0\]\.factor.*0 to 1"),
    ({"name": "t3", "kind": "reversed", "factor": 0.5, "start": 1.0},
     r"faults\[0\]\.factor.*only an 'efficiency'"),
    ({"name": "t3", "kind": "stuk", "start": 1.0}, r"faults\[0\]\.kind.*Did you mean 'stuck'"),
    ({"name": "t3", "kind": False, "start": 1.0}, r"in quotes, e\.g\. kind: \"off\""),
    ({"name": "t3", "kind": "off", "start": 1.0, "when": 2}, r"unknown key 'faults\[0\]\.when'"),
])
def test_a_bad_fault_is_a_config_error_that_names_it(tmp_path, fault, message):
    import yaml

    path = tmp_path / "faulty.yaml"
    path.write_text(yaml.safe_dump(_config([{"component": "thruster", **fault}])))
    with pytest.raises(ConfigError, match=message):
        load_config(path)


# ----------------------------------------------------------------------------- force sensor
def _sensor(kind, value=None, start=1.0, end=2.0, **keys):
    from uvms_pin.config import ForceSensorConfig
    from uvms_pin.physics.sensors import ForceSensor

    config = ForceSensorConfig(rate_hz=100.0)
    return ForceSensor(config, (FaultConfig("force_sensor", kind, start, end, value=value,
                                            **keys),))


def _sample(sensor, t, force):
    sensor.update(t, np.asarray(force, dtype=float))
    return sensor.reading.copy(), float(sensor.valid[0])


def test_a_dropout_holds_the_last_value_and_is_not_valid():
    sensor = _sensor("dropout")
    reading, valid = _sample(sensor, 0.99, [0.0, 0.0, 5.0])
    assert valid == 1.0
    for t in (1.0, 1.5, 1.99):
        held, valid = _sample(sensor, t, [0.0, 0.0, 9.0])
        np.testing.assert_array_equal(held, reading)
        assert valid == 0.0
    back, valid = _sample(sensor, 2.0, [0.0, 0.0, 9.0])
    np.testing.assert_array_equal(back, [0.0, 0.0, 9.0])
    assert valid == 1.0


def test_a_bias_adds_its_value_while_it_lasts():
    sensor = _sensor("bias", value=(1.0, -2.0, 0.5))
    before, _ = _sample(sensor, 0.5, [0.0, 0.0, 10.0])
    during, valid = _sample(sensor, 1.5, [0.0, 0.0, 10.0])
    after, _ = _sample(sensor, 2.5, [0.0, 0.0, 10.0])
    np.testing.assert_array_equal(before, [0.0, 0.0, 10.0])
    np.testing.assert_array_equal(during, [1.0, -2.0, 10.5])
    np.testing.assert_array_equal(after, [0.0, 0.0, 10.0])
    assert valid == 1.0


def test_spikes_come_at_their_rate_with_their_size():
    """At 100 Hz sampling and 50 spikes a second, each sample spikes with probability 1/2:
    over 1000 samples the count is binomial (mean 500, std 15.8); 80 is 5 std."""
    sensor = _sensor("spikes", start=0.0, end=None, rate_hz=50.0, size=3.0)
    true = np.array([0.0, 0.0, 10.0])
    sizes = []
    for k in range(1000):
        reading, _ = _sample(sensor, k * 0.01, true)
        sizes.append(float(np.linalg.norm(reading - true)))
    spiked = [x for x in sizes if x > 0.0]
    assert abs(len(spiked) - 500) < 80
    np.testing.assert_allclose(spiked, 3.0, rtol=1e-14)


def test_a_delay_hands_the_controller_the_reading_of_periods_before():
    sensor = _sensor("delay", start=0.5, end=None, periods=2)
    got = []
    for k in range(8):                     # control instants every 0.1 s, force = k
        t = 0.1 * k
        _sample(sensor, t, [0.0, 0.0, float(k)])
        got.append(float(sensor.at_control(t)[0][2]))
    # before 0.5 s the latest; from 0.5 s (k = 5) the one two instants before
    assert got == [0.0, 1.0, 2.0, 3.0, 4.0, 3.0, 4.0, 5.0]


@pytest.mark.parametrize("fault, message", [
    ({"component": "force_sensor", "kind": "bias", "start": 1.0}, r"faults\[0\]\.value"),
    ({"component": "force_sensor", "kind": "off", "start": 1.0},
     r"faults\[0\]\.kind.*a fault of a force_sensor: one of \['dropout', 'bias', "
     r"'spikes', 'delay'\]"),
    ({"component": "force_sensor", "kind": "spikes", "rate_hz": 5.0, "start": 1.0},
     r"faults\[0\]\.size.*> 0"),
    ({"component": "force_sensor", "kind": "delay", "periods": 0, "start": 1.0},
     r"faults\[0\]\.periods.*>= 1"),
    ({"component": "force_sensor", "kind": "bias", "value": [0, 0, 1], "periods": 2,
      "start": 1.0}, r"faults\[0\]\.periods.*only a 'delay'"),
    ({"component": "force_sensor", "kind": "dropout", "name": "t3", "start": 1.0},
     r"faults\[0\]\.name.*no name"),
    ({"component": "thruster", "name": "t3", "kind": "dropout", "start": 1.0},
     r"faults\[0\]\.kind.*a fault of a thruster"),
])
def test_a_bad_sensor_fault_is_a_config_error_that_names_it(tmp_path, fault, message):
    import yaml

    path = tmp_path / "faulty.yaml"
    path.write_text(yaml.safe_dump(_config([fault])))
    with pytest.raises(ConfigError, match=message):
        load_config(path)


# ----------------------------------------------------------------------------- environment
def _current(ramp=0.0, start=1.0, end=3.0, base=(0.2, 0.0, 0.0)):
    from uvms_pin.config import CurrentConfig
    from uvms_pin.physics.current import Current

    gust = FaultConfig("current", "gust", start, end, value=(0.0, 0.5, 0.0), ramp_s=ramp)
    return Current(CurrentConfig(velocity=base), (gust,))


def _velocity_at(current, k: int, dt: float) -> list[float]:
    """The current after k steps of dt (the run's instant k dt)."""
    current.reset()
    for _ in range(k):
        current.step(dt)
    return current.velocity.tolist()


def test_a_step_gust_changes_the_current_at_its_instant():
    current, dt = _current(), 0.005
    assert not current.still_water and current.time_varying
    assert _velocity_at(current, 199, dt) == [0.2, 0.0, 0.0]        # t = 0.995 s
    assert _velocity_at(current, 200, dt) == [0.2, 0.5, 0.0]        # t = 1.0 s
    assert _velocity_at(current, 599, dt) == [0.2, 0.5, 0.0]        # t = 2.995 s
    assert _velocity_at(current, 600, dt) == [0.2, 0.0, 0.0]        # t = 3.0 s: over


def test_a_ramped_gust_rises_linearly():
    current, dt = _current(ramp=1.0), 0.005
    np.testing.assert_allclose(_velocity_at(current, 300, dt), [0.2, 0.25, 0.0], atol=1e-15)
    np.testing.assert_allclose(_velocity_at(current, 400, dt), [0.2, 0.5, 0.0], atol=1e-15)


def test_a_moved_plane_shifts_at_its_start_and_back_at_its_end():
    from uvms_pin.config import PlaneConfig
    from uvms_pin.physics.contact import ContactModel

    floor = PlaneConfig(name="floor", point=(0.0, 0.0, 3.0), normal=(0.0, 0.0, 1.0))
    moved = FaultConfig("contact_plane", "moved", 2.0, 4.0, name="floor",
                        value=(0.0, 0.0, 0.05))
    model = ContactModel([floor], [0], (moved,))
    offsets = np.zeros(1)
    for t, depth in ((1.999, 3.0), (2.0, 3.05), (3.999, 3.05), (4.0, 3.0)):
        model.offsets_at(t, offsets)
        assert offsets[0] == pytest.approx(depth, abs=1e-15), t


@pytest.mark.parametrize("fault, message", [
    ({"component": "current", "kind": "gust", "start": 1.0}, r"faults\[0\]\.value.*m/s"),
    ({"component": "current", "kind": "gust", "value": [0, 1, 0], "ramp_s": -1.0,
      "start": 1.0}, r"faults\[0\]\.ramp_s.*>= 0"),
    ({"component": "thruster", "name": "t3", "kind": "off", "ramp_s": 2.0, "start": 1.0},
     r"faults\[0\]\.ramp_s.*only a 'gust'"),
    ({"component": "contact_plane", "name": "flor", "kind": "moved", "value": [0, 0, 0.1],
      "start": 1.0}, r"faults\[0\]\.name.*not a contact plane.*Did you mean 'floor'"),
])
def test_a_bad_environment_fault_is_a_config_error(tmp_path, fault, message):
    import yaml

    raw = _config([fault])
    raw["system"] = {"contacts": [{"name": "floor", "point": [0, 0, 3], "normal": [0, 0, 1]}]}
    path = tmp_path / "faulty.yaml"
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError, match=message):
        load_config(path)


def test_a_run_records_the_gust_in_its_current(tmp_path):
    import yaml

    from uvms_pin.runner import build_simulator

    raw = _config([{"component": "current", "kind": "gust", "value": [0.0, 0.3, 0.0],
                    "start": 0.5}], duration=1.0)
    path = tmp_path / "gust.yaml"
    path.write_text(yaml.safe_dump(raw))
    result = build_simulator(path).run()
    gusty = result.t >= 0.5
    assert np.all(result.current[gusty, 1] == 0.3) and np.all(result.current[~gusty, 1] == 0)


# ----------------------------------------------------------------------------- joints
def test_a_torque_limited_joint_delivers_at_most_its_new_limit():
    fault = FaultConfig("joint", "torque_limited", 1.0, 2.0, name="b", limit=2.0)
    act = Actuators(_ideal_thrusters(), NV, (fault,), joint_names=("e", "d", "c", "b"))
    assert act.has_faults and act.faults is None
    tau = np.concatenate([WRENCH, [5.0, -5.0, 1.0, -7.0]])
    act.set_command(tau)
    np.testing.assert_array_equal(act.applied[6:], [5.0, -5.0, 1.0, -7.0])
    version = act.version
    act.set_time(1.0)
    np.testing.assert_array_equal(act.applied[6:], [5.0, -5.0, 1.0, -2.0])
    assert act.version > version                   # the integrator sees the new input
    act.set_time(2.0)
    np.testing.assert_array_equal(act.applied[6:], [5.0, -5.0, 1.0, -7.0])


def test_a_fault_on_a_joint_the_model_lacks_is_named_when_the_system_loads(tmp_path):
    import yaml

    from uvms_pin.loading.system_loader import load_system

    raw = _config([{"component": "joint", "name": "alpha_axis_bb", "kind": "torque_limited",
                    "limit": 1.0, "start": 1.0}])
    raw["extends"] = str(CONFIGS / "bluerov2_alpha5_hover.yaml")
    path = tmp_path / "joint.yaml"
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError, match=r"faults\[0\]\.name.*not a joint.*'alpha_axis_b'"):
        load_system(path)
    raw["faults"][0].pop("limit")
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError, match=r"faults\[0\]\.limit.*> 0 N m"):
        load_system(path)


def test_every_fault_event_has_its_own_active_channel(tmp_path):
    import yaml

    from uvms_pin.runner import build_simulator

    faults = [{"component": "thruster", "name": "t3", "kind": "off", "start": 0.2, "end": 0.4},
              {"component": "joint", "name": "alpha_axis_c", "kind": "torque_limited",
               "limit": 1.0, "start": 0.3},
              {"component": "current", "kind": "gust", "value": [0.1, 0.0, 0.0],
               "start": 0.1, "end": 0.25}]
    path = tmp_path / "faults.yaml"
    path.write_text(yaml.safe_dump({"extends": str(CONFIGS / "bluerov2_alpha5_hover.yaml"),
                                    "faults": faults, "simulation": {"duration": 0.5}}))
    result = build_simulator(path).run()
    active, t = result.arrays["fault_active"], result.t
    assert active.shape == (t.size, 3)
    for column, fault in enumerate(faults):
        end = fault.get("end", np.inf)
        expected = (t >= fault["start"] - 1e-12) & (t < end - 1e-12)
        assert np.array_equal(active[:, column] == 1.0, expected), fault
