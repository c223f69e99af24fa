"""Actuators (eq. 7), sensors, results and the run command."""

from __future__ import annotations

import numpy as np
import pytest

import uvms_pin
from uvms_pin.cli import main
from uvms_pin.config import ActuatorsConfig, ForceSensorConfig, ThrusterConfig
from uvms_pin.errors import ConfigError, SensorError, UvmsError
from uvms_pin.physics.actuators import Actuators, allocation_matrix
from uvms_pin.physics.sensors import ForceSensor
from uvms_pin.sim.results import Result, load_result

from ..conftest import CONFIGS


def _thrusters(limit=100.0, lag=0.0):
    cfg = uvms_pin.load_config(CONFIGS / "paper_release.yaml")
    return [ThrusterConfig(t.name, t.position, t.direction, limit, lag)
            for t in cfg.system.actuators.thrusters]


def test_allocation_reproduces_the_wrench():
    act = Actuators(ActuatorsConfig(thrusters=tuple(_thrusters(1e6))), 9)
    tau = np.array([100.0, -50.0, 30.0, 10.0, -20.0, 5.0, 1.0, 2.0, 3.0])
    act.set_command(tau)
    np.testing.assert_allclose(act.applied, tau, atol=1e-9)


def test_qp_allocation_is_the_least_thrust_within_limits_and_bounded_beyond():
    """allocation: qp.  Within the limits the answer is B^+ w (exact, least thrust);
    beyond, each thruster stays within its own forward and reverse limit, and the QP does
    better than scaling B^+ w down (it reproduces more of the wrench)."""
    thrusters = tuple(ThrusterConfig(t.name, t.position, t.direction, 100.0, 0.0, 60.0)
                      for t in _thrusters())
    act = Actuators(ActuatorsConfig(thrusters=thrusters, allocation="qp"), 9)
    small = np.array([50.0, -20.0, 10.0, 5.0, -5.0, 2.0, 0.0, 0.0, 0.0])
    act.set_command(small)
    np.testing.assert_array_equal(act.thrust, act.B_pinv @ small[:6])
    assert not act.saturated
    big = np.array([0.0, 900.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])   # sway: two reverse
    act.set_command(big)
    assert np.all(act.thrust <= 100.0 + 1e-6) and np.all(act.thrust >= -60.0 - 1e-6)
    scaled = Actuators(ActuatorsConfig(thrusters=thrusters), 9)
    scaled.set_command(big)
    assert scaled.saturated
    assert (np.linalg.norm(act.applied[:6] - big[:6])
            < np.linalg.norm(scaled.applied[:6] - big[:6]) - 1.0)


def test_saturation_keeps_the_wrench_direction():
    act = Actuators(ActuatorsConfig(thrusters=tuple(_thrusters(100.0))), 9)
    tau = np.array([5000.0, -3000.0, 1000.0, 0, 0, 200.0, 0, 0, 0])
    act.set_command(tau)
    assert act.saturated
    assert np.abs(act.thrust).max() == pytest.approx(100.0)
    applied = act.applied[:6]
    cos = applied @ tau[:6] / np.linalg.norm(applied) / np.linalg.norm(tau[:6])
    assert cos == pytest.approx(1.0, abs=1e-12)


def test_a_repeated_command_changes_nothing_and_a_new_one_is_taken():
    """A held command is skipped (the version stays, so the integrator keeps its input);
    a changed command, a command after reset and one edited in place are all taken."""
    act = Actuators(ActuatorsConfig(thrusters=tuple(_thrusters(1e6))), 9)
    tau = np.array([100.0, -50.0, 30.0, 10.0, -20.0, 5.0, 1.0, 2.0, 3.0])
    act.set_command(tau)
    version = act.version
    act.set_command(tau.copy())
    assert act.version == version
    tau[0] = 120.0                      # the same buffer, edited in place (a ControlLoop)
    act.set_command(tau)
    assert act.version > version
    np.testing.assert_allclose(act.applied, tau, atol=1e-9)
    act.reset()
    np.testing.assert_array_equal(act.applied, 0.0)
    act.set_command(tau)
    np.testing.assert_allclose(act.applied, tau, atol=1e-9)


def test_thruster_lag_is_first_order():
    act = Actuators(ActuatorsConfig(thrusters=tuple(_thrusters(1e6, lag=0.2))), 9)
    act.set_command(np.array([100.0, 0, 0, 0, 0, 0, 0, 0, 0]))
    for _ in range(100):
        act.step(0.002)  # 0.2 s = one time constant
    np.testing.assert_allclose(act.applied[0], 100.0 * (1 - np.exp(-1.0)), rtol=1e-12)


def test_rank_deficient_thrusters_are_rejected():
    t = ThrusterConfig("only", (0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    with pytest.raises(ConfigError, match="rank 1"):
        Actuators(ActuatorsConfig(thrusters=(t,)), 6)
    assert allocation_matrix([t]).shape == (6, 1)


def test_joint_torque_limit():
    act = Actuators(ActuatorsConfig(joint_torque_limit=50.0), 9)
    act.set_command(np.array([0, 0, 0, 0, 0, 0, 80.0, -80.0, 10.0]))
    np.testing.assert_array_equal(act.applied[6:], [50.0, -50.0, 10.0])


def test_force_sensor_filter_rate_and_nan():
    sensor = ForceSensor(ForceSensorConfig(rate_hz=100.0, cutoff_hz=5.0, bias=(1.0, 0, 0)))
    f = np.array([0.0, 0.0, 200.0])
    for k in range(1000):  # 1 kHz calls, 100 Hz samples
        sensor.update(k * 1e-3, f)
    # after 10 s >> 1 / (2 pi 5 Hz) the first-order filter has converged
    np.testing.assert_allclose(sensor.reading, f + np.array([1.0, 0, 0]), rtol=1e-9)
    with pytest.raises(SensorError, match="nan"):
        sensor.update(10.0, np.array([np.nan, 0, 0]))


def test_force_sensor_noise_is_seeded():
    cfg = ForceSensorConfig(noise_std=2.0, seed=3)
    a, b = ForceSensor(cfg), ForceSensor(cfg)
    for k in range(50):
        a.update(k * 1e-3, np.zeros(3))
        b.update(k * 1e-3, np.zeros(3))
    np.testing.assert_array_equal(a.reading, b.reading)
    assert np.abs(a.reading).max() > 0


def test_result_round_trip_and_atomic_write(tmp_path):
    result = Result({"t": np.arange(3.0), "x": np.ones((3, 2))}, {"name": "r"}, {"k": 1})
    path = result.save(tmp_path / "r.npz")
    back = load_result(path)
    np.testing.assert_array_equal(back.x, result.x)
    assert back.config == {"name": "r"} and back.meta == {"k": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.npz"]  # no temporary left
    with pytest.raises(UvmsError, match="not found"):
        load_result(tmp_path / "missing.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(UvmsError, match="not a uvms_pin result"):
        load_result(tmp_path / "junk.npz")


def test_run_command_writes_results(tmp_path):
    cfg = CONFIGS / "paper_release.yaml"
    out = tmp_path / "run"
    assert main(["run", str(cfg), "--out", str(out), "--quiet"]) == 0
    result = load_result(out / "results.npz")
    for name in ("t", "eta", "q", "nu", "qdot", "x_ee", "f_contact", "tau"):
        assert name in result
    assert result.t[-1] == pytest.approx(20.0)
    assert result.config["name"] == "paper_release"
    # open-loop thrust between 10 and 15 s: surge speed grows only then
    t, u = result.t, result.nu[:, 0]
    assert abs(u[(t > 9.0) & (t < 10.0)]).max() < 0.05
    assert u[(t > 14.0) & (t < 15.0)].min() > 0.1


def test_check_command_reports_bad_config(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nsystem:\n  vehicle: {urdf: nope.urdf}\n")
    assert main(["check", str(bad)]) == 2
    assert "nope.urdf" in capsys.readouterr().err


def test_check_command_summary(capsys):
    assert main(["check", str(CONFIGS / "paper_case_study.yaml")]) == 0
    out = capsys.readouterr().out
    assert "dofs: 9" in out and "weight minus buoyancy" in out and "buoyancy" in out


def test_view_rebuilds_the_system_from_the_saved_config(tmp_path, monkeypatch):
    out = tmp_path / "run"
    assert main(["run", str(CONFIGS / "paper_release.yaml"), "--out", str(out), "--quiet"]) == 0
    monkeypatch.chdir(tmp_path)  # relative URDF paths must not depend on the working dir
    assert main(["view", str(out / "results.npz"), "--no-open"]) == 0
    assert (out / "results.html").stat().st_size > 10_000
