"""The simulator core: per-run data, integrators as objects (and their orders), outputs
recorded at their own state, and one control period."""

from __future__ import annotations

import copy
import math

import numpy as np
import pinocchio as pin
import pytest

import uvms_pin
from uvms_pin.config import SimulationConfig
from uvms_pin.errors import ConfigError
from uvms_pin.physics.integrators import Integrator, integrators, register_integrator
from uvms_pin.runner import build_simulator
from uvms_pin.sim.simulator import Controller, Simulator

from ..conftest import CONFIGS


def _config(name: str) -> dict:
    """A config file's mapping (``extends`` resolved), to edit; load it with _load."""
    return copy.deepcopy(dict(uvms_pin.load_config(CONFIGS / name).raw))


def _load(cfg: dict) -> uvms_pin.System:
    return uvms_pin.load_system(uvms_pin.load_config(cfg, base_dir=CONFIGS))


def _smooth_system() -> uvms_pin.System:
    """The paper's UVMS released, no contact, every hydrodynamic term on, in a current."""
    cfg = _config("paper_release.yaml")
    cfg["system"]["current"] = {"velocity": [0.2, 0.1, 0.0]}
    cfg.pop("open_loop")
    return _load(cfg)


# ----------------------------------------------------------------------------- integrators


def test_the_built_in_integrators_declare_their_orders():
    declared = {name: (cls.order, cls.evaluations) for name, cls in integrators().items()}
    assert declared == {"semi_implicit_euler": (1, 1), "verlet": (2, 1), "rk2": (2, 2),
                        "rk4": (4, 4)}


@pytest.mark.parametrize("name", sorted(integrators()))
def test_measured_order_of_convergence(name):
    """Errors against RK4 at 0.1 ms after 0.2 s: each halving of dt divides the error by
    2^order.  Over 0.2 s no component of nu_r crosses zero, so |nu_r| nu_r (only C^1
    there) stays smooth; over 1 s such crossings pull the measured order of RK4 below 4.
    All four schemes converge to the same reference, so it is not one scheme's artefact."""
    system = _smooth_system()
    start = system.initial_state()
    state = system.state(start.eta, start.q, nu=[0.3, -0.2, 0.1, 0.2, -0.1, 0.3],
                         qdot=[0.5, -0.4, 0.6])
    duration = 0.2

    def final(integrator: str, dt: float) -> tuple[np.ndarray, np.ndarray]:
        cfg = SimulationConfig(duration=duration, dt=dt, integrator=integrator,
                               control_rate_hz=1.0 / dt, record_rate_hz=1.0 / duration)
        result = Simulator(system, config=cfg).run(state)
        assert result.t[-1] == pytest.approx(duration)
        return result.q_pin[-1], result.v[-1]

    q_ref, v_ref = final("rk4", 1e-4)
    order = integrators()[name].order
    dts = (2e-2, 1e-2, 5e-3) if order >= 4 else (4e-3, 2e-3, 1e-3)
    errors = []
    for dt in dts:
        q, v = final(name, dt)
        errors.append(np.linalg.norm(np.concatenate([pin.difference(system.model, q_ref, q),
                                                     v - v_ref])))
    measured = [math.log2(errors[i] / errors[i + 1]) for i in range(len(dts) - 1)]
    assert all(abs(m - order) <= 0.3 for m in measured), (errors, measured)


def test_a_new_integrator_is_a_class_and_a_name():
    """Registering a scheme is enough for the Simulator to run it (no edit to Simulator)."""

    @register_integrator("test_explicit_euler")
    class ExplicitEuler(Integrator):
        order = 1
        evaluations = 1

        def step(self, q, v, dt):
            a = self.dynamics.acceleration(q, v)
            return pin.integrate(self.model, q, v * dt), v + dt * a

    try:
        system = _smooth_system()
        cfg = SimulationConfig(duration=0.05, dt=1e-3, integrator="test_explicit_euler",
                               control_rate_hz=1000.0, record_rate_hz=1000.0)
        result = Simulator(system, config=cfg).run()
        assert result.meta["integrator"] == "test_explicit_euler"
        assert not np.array_equal(result.v[-1], result.v[0])
    finally:
        from uvms_pin.physics import integrators as module

        module._INTEGRATORS.pop("test_explicit_euler")


def test_an_unknown_integrator_lists_the_known_ones():
    system = _smooth_system()
    with pytest.raises(ConfigError, match=r"simulation.integrator: unknown integrator "
                                          r"'rk5'.*'rk4'"):
        Simulator(system, config=SimulationConfig(integrator="rk5"))


# ----------------------------------------------------------------------------- outputs


@pytest.mark.parametrize("name", sorted(integrators()))
def test_outputs_are_recorded_at_their_own_state(name):
    """x_ee, f_contact and the force sensor's input are those of the recorded (q, zeta), for
    every integrator, with a damped floor (its force depends on zeta too)."""
    cfg = _config("paper_scheme2.yaml")
    cfg["system"]["contacts"][0]["damping"] = 300.0
    cfg["simulation"]["integrator"] = name
    cfg["simulation"]["duration"] = 1.0
    sim = build_simulator(_load(cfg))
    system = sim.system
    result = sim.run()
    in_contact = result.f_contact[:, 2] > 1.0
    assert in_contact.sum() > 50  # the floor is hit and pushed on
    planes_cfg = system.config.system.contacts
    for q, v, x_ee, f, planes in zip(result.q_pin, result.v, result.x_ee, result.f_contact,
                                     result.f_planes, strict=True):
        state = uvms_pin.State(q, v)
        x = system.end_effector_position(state)
        assert np.abs(x_ee - x).max() <= 1e-12
        x_dot = system.end_effector_jacobian(state) @ v
        expected = np.zeros((len(planes_cfg), 3))
        for i, plane in enumerate(planes_cfg):   # eq. 11-12, unilateral, with damping
            n = np.asarray(plane.normal) / np.linalg.norm(plane.normal)
            delta = n @ (x - np.asarray(plane.point))
            magnitude = plane.stiffness * delta + plane.damping * (n @ x_dot)
            if delta > 0 and magnitude > 0:
                expected[i] = magnitude * n
        assert np.abs(planes - expected).max() <= 1e-9
        assert np.abs(f - expected.sum(axis=0)).max() <= 1e-9
    # the ideal sensor samples at every record: it read exactly the recorded force
    np.testing.assert_array_equal(result.f_measured, result.f_contact)


# ----------------------------------------------------------------------------- run data


def test_two_simulators_on_one_system_do_not_see_each_other():
    """Stepped alternately, two runs on one System give bitwise what each gives alone: noisy
    sensors, a Gauss-Markov current and the integrator's cache are per run."""
    cfg = _config("paper_scheme2_noisy.yaml")
    cfg["system"]["current"] = {"velocity": [0.1, 0.05, 0.0],
                                "gauss_markov": {"mu": 0.5, "sigma": 0.05}, "seed": 3}
    system = _load(cfg)
    duration = 0.5
    other = system.state(system.initial_state().eta + np.array([0.0, 0.0, 0.02, 0.0, 0.0, 0.0]),
                         system.initial_state().q)

    def alone(initial):
        return build_simulator(system).run(initial, duration=duration)

    expected = [alone(None), alone(other)]
    runs = [build_simulator(system).start(None, duration),
            build_simulator(system).start(other, duration)]
    while not all(run.done for run in runs):
        for run in runs:
            run.advance(1)
    for run, reference in zip(runs, expected, strict=True):
        got = run.result()
        assert set(got.arrays) == set(reference.arrays)
        for key, value in reference.arrays.items():
            np.testing.assert_array_equal(got.arrays[key], value, err_msg=key)
    assert not np.array_equal(expected[0].q_pin, expected[1].q_pin)


def test_a_run_leaves_the_system_as_it_found_it(paper_system):
    state = paper_system.initial_state()
    before = (paper_system.mass_matrix(state), paper_system.bias_forces(state))
    build_simulator(CONFIGS / "paper_scheme1.yaml").run(duration=0.2)
    Simulator(paper_system).run(duration=0.2)
    after = (paper_system.mass_matrix(state), paper_system.bias_forces(state))
    for a, b in zip(before, after, strict=True):
        np.testing.assert_array_equal(a, b)


# ----------------------------------------------------------------------------- periods


@pytest.mark.parametrize(("rate", "nearest"), [(1000.0, "200 Hz"), (130.0, "200 Hz or 100 Hz"),
                                               (199.0, "200 Hz or 100 Hz")])
def test_a_control_period_that_is_not_a_multiple_of_dt_is_refused(rate, nearest):
    system = _smooth_system()
    with pytest.raises(ConfigError, match=rf"simulation.control_rate_hz: {rate:g} Hz .*"
                                          rf"simulation.dt = 5 ms.*{nearest}"):
        Simulator(system, config=SimulationConfig(control_rate_hz=rate))


def test_a_record_period_that_is_not_a_multiple_of_dt_is_refused():
    with pytest.raises(ConfigError, match=r"simulation\.record_rate_hz: 300 Hz"):
        Simulator(_smooth_system(), config=SimulationConfig(record_rate_hz=300.0))


class _PeriodProbe(Controller):
    def __init__(self, nv: int) -> None:
        self.nv, self.period, self.times = nv, None, []

    def reset(self, state, period: float) -> None:
        self.period = period

    def __call__(self, measurement) -> np.ndarray:
        self.times.append(measurement.t)
        return np.zeros(self.nv)


def test_the_controller_gets_its_period_from_the_simulator():
    system = _smooth_system()
    probe = _PeriodProbe(system.nv)
    cfg = SimulationConfig(duration=0.1, dt=5e-3, control_rate_hz=50.0)
    Simulator(system, probe, config=cfg).run()
    assert probe.period == pytest.approx(0.02)
    np.testing.assert_allclose(np.diff(probe.times), 0.02, rtol=0, atol=1e-12)


def test_the_control_loop_integrates_with_the_simulators_period():
    """At 100 Hz on a 5 ms step the loop is called every 10 ms and integrates over 10 ms."""
    cfg = _config("paper_scheme2.yaml")
    cfg["simulation"].update(control_rate_hz=100.0, record_rate_hz=100.0, duration=0.5)
    sim = build_simulator(_load(cfg))
    result = sim.run()
    assert sim.controller.period == pytest.approx(0.01)
    np.testing.assert_allclose(np.diff(result.t), 0.01, rtol=0, atol=1e-12)
    # recorded after each call: q_r(t_k) = q_r(t_k-1) (+) zeta_r(t_k) T
    q_r, zeta_r = result.q_pin_r, result.zeta_r
    for k in (5, 20, 40):
        step = pin.difference(sim.system.model, q_r[k - 1], q_r[k])
        np.testing.assert_allclose(step, zeta_r[k] * 0.01, rtol=1e-9, atol=1e-13)


def test_telemetry_is_only_recorded_at_control_instants():
    cfg = _config("paper_scheme2.yaml")
    cfg["simulation"].update(control_rate_hz=100.0, record_rate_hz=200.0)
    with pytest.raises(ConfigError, match="record_rate_hz: 200 Hz records between"):
        build_simulator(_load(cfg))
    cfg["simulation"]["record_rate_hz"] = 50.0
    sim = build_simulator(_load(cfg))
    assert sim.record_every == 2 * sim.control_every


def test_an_unknown_integrator_in_a_config_is_refused_at_load():
    cfg = _config("paper_release.yaml")
    cfg["simulation"]["integrator"] = "verlett"
    with pytest.raises(ConfigError, match=r"paper_release.*: simulation.integrator: "
                                          r"unknown integrator 'verlett'.*Did you mean "
                                          r"'verlet'"):
        _load(cfg)


def test_an_instability_is_caught_below_the_divergence_speed(monkeypatch):
    """A 1e9 N/m floor at 5 ms (refused up front: its limit is 0.5 ms) run anyway: the
    impact kicks |zeta| from 0.3 to 80 m/s in one step; the run stops there, below the
    100 m/s divergence speed, instead of going on with 600 kN contact forces."""
    import uvms_pin.sim.simulator as sim_module
    from uvms_pin.errors import SimulationDiverged

    cfg = _config("paper_scheme2.yaml")
    cfg["system"]["contacts"][0]["stiffness"] = 1e9
    system = _load(cfg)
    with pytest.raises(ConfigError, match="needs dt < 2 sqrt"):
        build_simulator(system).start()
    monkeypatch.setattr(sim_module, "check_contact_stability", lambda *args: None)
    with pytest.raises(SimulationDiverged, match=r"simulation unstable at t = 0\.3") as info:
        build_simulator(system).run(duration=2.0)
    assert info.value.time < 0.35


@pytest.mark.parametrize("duration", [0.0, 0.005, 0.1])
def test_a_very_short_controlled_run_is_summarised(duration):
    """Runs shorter than the metrics' windows summarise without error (one record included)."""
    from uvms_pin.analysis.metrics import summarize

    result = build_simulator(CONFIGS / "paper_scheme2.yaml").run(duration=duration)
    summary = summarize(result)
    assert summary["tau_sign_flip_fraction_max"] == 0.0
    assert summary["duration_s"] == pytest.approx(duration)
