"""Dynamics (eq. 6-12) checked against the mathematics and against Fossen's equations."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import uvms_pin
from uvms_pin.config import SimulationConfig
from uvms_pin.errors import ConfigError, SimulationDiverged, StateError
from uvms_pin.sim.simulator import Simulator

from ..bodies import body_config, body_urdf, random_spd
from ..conftest import random_state

RHO, G = 1025.0, 9.81


def _random_state(system, rng, speed=0.5):
    return random_state(system, rng, speed=speed, max_angle=0.8)


def test_mass_matrix_is_spd_and_includes_added_mass(paper_system, rng):
    for _ in range(10):
        state = _random_state(paper_system, rng)
        M = paper_system.mass_matrix(state)
        assert M.shape == (9, 9)
        np.testing.assert_array_equal(M, M.T)
        rigid = pin.crba(paper_system.model, paper_system.model.createData(), state.q_pin)
        rigid = np.triu(rigid) + np.triu(rigid, 1).T
        added = M - rigid
        # the added part is sum_b J_b^T M_A,b J_b: symmetric positive semidefinite, non-zero
        assert np.linalg.eigvalsh(added).min() > -1e-9 * np.abs(added).max()
        assert np.abs(added).max() > 100.0
        assert np.linalg.eigvalsh(M).min() > 0.0


def _no_damping(cfg_system):
    return {"terms": {"linear_damping": False, "quadratic_damping": False}}


@pytest.fixture(scope="module")
def undamped_paper():
    return uvms_pin.load_system({"name": "undamped", "system": {
        "vehicle": {"urdf": str(__import__("tests.conftest", fromlist=["ROOT"]).ROOT
                                / "urdf" / "uvms_paper.urdf")},
        "hydrodynamics": {"terms": {"linear_damping": False, "quadratic_damping": False}}}})


def test_Mdot_minus_2C_is_skew(undamped_paper, rng):
    """zeta^T (Mdot - 2C) zeta = 0 (Section 2.2), with C zeta = bias - g at no damping."""
    system = undamped_paper
    h = 1e-6
    for _ in range(10):
        state = _random_state(system, rng, speed=1.0)
        zeta = state.v
        qp = pin.integrate(system.model, state.q_pin, h * zeta)
        qm = pin.integrate(system.model, state.q_pin, -h * zeta)
        Mdot = (system.mass_matrix(system.state_from_pin(qp, zeta))
                - system.mass_matrix(system.state_from_pin(qm, zeta))) / (2 * h)
        C_zeta = system.bias_forces(state) - system.restoring_forces(state)
        lhs = zeta @ Mdot @ zeta
        rhs = 2 * zeta @ C_zeta
        # central differences: relative error O(h^2) plus round-off eps |M| / h
        scale = np.abs(Mdot).max() * (zeta @ zeta)
        assert abs(lhs - rhs) <= 1e-6 * scale


def test_C_of_zero_velocity_is_zero(paper_system, rng):
    for _ in range(5):
        state = _random_state(paper_system, rng, speed=0.0)
        np.testing.assert_allclose(paper_system.bias_forces(state),
                                   paper_system.restoring_forces(state), atol=1e-9)


def test_energy_balance(paper_system, rng, tmp_path):
    """With no input, no current and no contact, E(t) - E(0) = int damping power dt."""
    system = paper_system
    state = system.state(np.array([0, 0, 0, 0.3, -0.2, 0.1]), np.array([0.5, -1.0, 0.4]),
                         nu=np.array([0.3, -0.2, 0.1, 0.2, -0.1, 0.3]),
                         qdot=np.array([0.5, -0.4, 0.6]))
    sim = Simulator(system, config=SimulationConfig(dt=1e-3, integrator="rk4",
                                                    record_rate_hz=1000.0))
    result = sim.run(state, duration=2.0)
    dyn = system.new_dynamics()
    energy = np.array([dyn.energy(q, v) for q, v in zip(result.q_pin, result.v, strict=True)])
    power = np.array([dyn.damping_power(q, v) for q, v in zip(result.q_pin, result.v,
                                                               strict=True)])
    dissipated = np.trapezoid(power, result.t)
    # trapezoid error on 1 kHz samples: dt^2/12 * T * max|P''|, estimated from the samples
    p2 = np.abs(np.diff(power, 2)).max() / 1e-6
    quad_err = 1e-6 / 12 * 2.0 * p2
    assert dissipated < -1.0  # damping really acts
    assert abs((energy[-1] - energy[0]) - dissipated) <= 2 * quad_err + 1e-6 * abs(energy[0])


def test_energy_conserved_without_damping(undamped_paper):
    system = undamped_paper
    state = system.state(np.array([0, 0, 0, 0.3, -0.2, 0.1]), np.array([0.5, -1.0, 0.4]),
                         nu=np.array([0.3, -0.2, 0.1, 0.2, -0.1, 0.3]),
                         qdot=np.array([0.5, -0.4, 0.6]))
    sim = Simulator(system, config=SimulationConfig(dt=1e-3, integrator="rk4"))
    result = sim.run(state, duration=2.0)
    dyn = system.new_dynamics()
    e0 = dyn.energy(result.q_pin[0], result.v[0])
    e1 = dyn.energy(result.q_pin[-1], result.v[-1])
    kinetic = 0.5 * state.v @ system.mass_matrix(state) @ state.v
    # RK4 at 1 ms: relative energy error O((omega dt)^4) with omega ~ 10 rad/s
    assert abs(e1 - e0) <= 1e-6 * kinetic


# ------------------------------------------------------------------ single body vs Fossen

def _S(x):
    return np.array([[0, -x[2], x[1]], [x[2], 0, -x[0]], [-x[1], x[0], 0]])


def _fossen_reference(m, r_g, I_c, M_A, D_l, d_q, V, r_b, eta, nu, tau, v_c):
    """Fossen (2011): eq. 3.44 (M_RB), 3.57 (C_RB), 6.43 (C_A), 4.6 (g), 10.? (current)."""
    R = pin.rpy.rpyToMatrix(*eta[3:])
    I_o = I_c - m * _S(r_g) @ _S(r_g)
    M_RB = np.block([[m * np.eye(3), -m * _S(r_g)], [m * _S(r_g), I_o]])
    nu2 = nu[3:]
    C_RB = np.block([[m * _S(nu2), -m * _S(nu2) @ _S(r_g)],
                     [m * _S(r_g) @ _S(nu2), -_S(I_o @ nu2)]])
    nu_c = np.concatenate([R.T @ v_c, np.zeros(3)])
    nu_r = nu - nu_c
    A11, A12, A21, A22 = M_A[:3, :3], M_A[:3, 3:], M_A[3:, :3], M_A[3:, 3:]
    a = A11 @ nu_r[:3] + A12 @ nu_r[3:]
    b = A21 @ nu_r[:3] + A22 @ nu_r[3:]
    C_A = np.block([[np.zeros((3, 3)), -_S(a)], [-_S(a), -_S(b)]])
    D = D_l @ nu_r + d_q * np.abs(nu_r) * nu_r
    f_g = m * G * R.T @ [0, 0, 1]
    f_b = -RHO * G * V * R.T @ [0, 0, 1]
    g = -np.concatenate([f_g + f_b, np.cross(r_g, f_g) + np.cross(r_b, f_b)])
    nu_c_dot = np.concatenate([-np.cross(nu2, R.T @ v_c), np.zeros(3)])
    rhs = tau - C_RB @ nu - C_A @ nu_r - D - g + M_A @ nu_c_dot
    return np.linalg.solve(M_RB + M_A, rhs)


def test_single_body_matches_independent_fossen(tmp_path, rng):
    m, r_g = 150.0, np.array([0.05, -0.02, 0.1])
    I_c = np.array([[20.0, 1.0, -0.5], [1.0, 25.0, 0.8], [-0.5, 0.8, 30.0]])
    urdf = body_urdf(tmp_path / "b.urdf", m, r_g, (20, 25, 30, 1.0, -0.5, 0.8))
    M_A = random_spd(rng, 6, 40.0)
    D_l = random_spd(rng, 6, 15.0)
    d_q = rng.uniform(5, 50, 6)
    V, r_b = 0.14, np.array([0.01, 0.03, -0.05])
    v_c = np.array([0.2, -0.1, 0.05])
    system = uvms_pin.load_system(body_config(urdf, {
        "volume": V, "center_of_buoyancy": r_b.tolist(), "added_mass": M_A.ravel().tolist(),
        "linear_damping": D_l.ravel().tolist(), "quadratic_damping": d_q.tolist()},
        current={"velocity": v_c.tolist()}))
    for _ in range(10):
        eta = np.concatenate([rng.normal(size=3), rng.uniform(-1, 1, 3)])
        nu = rng.normal(0, 0.7, 6)
        tau = rng.normal(0, 100, 6)
        got = system.forward_dynamics(system.state(eta, nu=nu), tau)
        want = _fossen_reference(m, r_g, I_c, M_A, D_l, d_q, V, r_b, eta, nu, tau, v_c)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)


# ------------------------------------------------------------------ analytic cases

def _neutral_box(tmp_path, hydro, **system):
    """A 1 m^3 box, neutrally buoyant, CB = CG at the origin."""
    m = RHO * 1.0
    urdf = body_urdf(tmp_path / "box.urdf", m, (0, 0, 0), (m / 6, m / 6, m / 6, 0, 0, 0))
    base = {"volume": 1.0, "center_of_buoyancy": [0, 0, 0]}
    base.update(hydro)
    return uvms_pin.load_system(body_config(urdf, base, **system)), m


def test_terminal_velocity_under_constant_thrust(tmp_path):
    d_l, d_q, F = 80.0, 300.0, 400.0
    system, _ = _neutral_box(tmp_path, {"added_mass": [200, 0, 0, 0, 0, 0],
                                        "linear_damping": [d_l, 0, 0, 0, 0, 0],
                                        "quadratic_damping": [d_q, 0, 0, 0, 0, 0]},
                             open_loop={"vehicle_wrench": [F, 0, 0, 0, 0, 0]})
    result = Simulator(system).run(duration=60.0)
    u_terminal = (-d_l + np.sqrt(d_l ** 2 + 4 * d_q * F)) / (2 * d_q)
    assert result.nu[-1, 0] == pytest.approx(u_terminal, rel=0.005)
    np.testing.assert_allclose(result.nu[-1, 1:], 0.0, atol=1e-9)


def test_initial_acceleration_is_F_over_m_plus_added(tmp_path):
    system, m = _neutral_box(tmp_path, {"added_mass": [321.0, 0, 0, 0, 0, 0]})
    zeta_dot = system.forward_dynamics(system.state(np.zeros(6)), [500.0, 0, 0, 0, 0, 0])
    assert zeta_dot[0] == pytest.approx(500.0 / (m + 321.0), rel=1e-12)
    np.testing.assert_allclose(zeta_dot[1:], 0.0, atol=1e-12)


def test_neutral_body_with_cb_above_cg_stays_at_rest(tmp_path):
    m = RHO * 0.5
    urdf = body_urdf(tmp_path / "b.urdf", m, (0, 0, 0.1), (40, 40, 40, 0, 0, 0))
    system = uvms_pin.load_system(body_config(urdf, {
        "volume": 0.5, "center_of_buoyancy": [0, 0, -0.1], "added_mass": [50] * 6,
        "linear_damping": [10] * 6, "quadratic_damping": [10] * 6}))
    state = system.state(np.array([1.0, 2.0, 30.0, 0, 0, 0.7]))
    np.testing.assert_allclose(system.forward_dynamics(state, np.zeros(6)), 0.0, atol=1e-12)
    result = Simulator(system).run(state, duration=5.0)
    np.testing.assert_allclose(result.v, 0.0, atol=1e-12)


def test_small_roll_oscillation_period(tmp_path):
    m, bg, Ixx, A44 = RHO * 0.5, 0.08, 40.0, 12.0
    urdf = body_urdf(tmp_path / "b.urdf", m, (0, 0, 0), (Ixx, 50, 60, 0, 0, 0))
    system = uvms_pin.load_system(body_config(urdf, {
        "volume": 0.5, "center_of_buoyancy": [0, 0, -bg],
        "added_mass": [100, 100, 100, A44, 20, 20]}))
    state = system.state(np.array([0, 0, 0, np.radians(2.0), 0, 0]))
    sim = Simulator(system, config=SimulationConfig(dt=1e-3, integrator="rk4",
                                                    record_rate_hz=1000.0))
    result = sim.run(state, duration=20.0)
    roll = result.eta[:, 3]
    crossings = result.t[1:][(roll[:-1] > 0) & (roll[1:] <= 0)]
    period = np.mean(np.diff(crossings))
    expected = 2 * np.pi * np.sqrt((Ixx + A44) / (m * G * bg))
    # 1 ms sampling of a crossing: +-0.5 ms per crossing; amplitude correction phi0^2/16
    assert period == pytest.approx(expected, rel=2e-3)


def test_light_body_with_large_added_mass_is_stable(tmp_path):
    m = 2.0
    urdf = body_urdf(tmp_path / "b.urdf", m, (0, 0, 0), (0.1, 0.1, 0.1, 0, 0, 0),
                     box=(0.2, 0.2, 0.05))
    V = m / RHO
    system = uvms_pin.load_system(body_config(urdf, {
        "volume": V, "center_of_buoyancy": [0, 0, 0], "added_mass": [40, 40, 40, 2, 2, 2],
        "linear_damping": [5] * 6, "quadratic_damping": [20] * 6},
        open_loop={"vehicle_wrench": [0, 0, 50.0, 0, 0, 0]}))
    assert system.forward_dynamics(system.state(np.zeros(6)), [0, 0, 50, 0, 0, 0])[2] == \
        pytest.approx(50.0 / (m + 40.0), rel=1e-12)
    result = Simulator(system).run(duration=10.0)  # semi-implicit Euler, 1 ms
    w_terminal = (-5 + np.sqrt(25 + 4 * 20 * 50)) / (2 * 20)
    assert np.all(np.isfinite(result.nu))
    assert result.nu[-1, 2] == pytest.approx(w_terminal, rel=0.005)
    assert np.abs(result.nu[:, 2]).max() <= w_terminal * 1.001


def test_static_contact_force_equals_weight_minus_buoyancy(tmp_path):
    m, V = 300.0, 0.2
    urdf = body_urdf(tmp_path / "b.urdf", m, (0, 0, 0), (10, 10, 10, 0, 0, 0))
    system = uvms_pin.load_system(body_config(urdf, {
        "volume": V, "center_of_buoyancy": [0, 0, 0], "added_mass": [100] * 6,
        "linear_damping": [200] * 6, "quadratic_damping": [100] * 6},
        contacts=[{"name": "floor", "point": [0, 0, 1.0], "normal": [0, 0, 1],
                   "stiffness": 1e4, "damping": 500.0}]))
    result = Simulator(system).run(system.state(np.array([0, 0, 0.9, 0, 0, 0])),
                                   duration=20.0)
    np.testing.assert_allclose(result.f_contact[-1], [0, 0, (m - RHO * V) * G], rtol=1e-6)
    assert result.penetration[-1, 0] == pytest.approx((m - RHO * V) * G / 1e4, rel=1e-6)


def test_plane_never_pulls_and_is_zero_out_of_contact(tmp_path):
    m, V = 300.0, 0.2
    urdf = body_urdf(tmp_path / "b.urdf", m, (0, 0, 0), (10, 10, 10, 0, 0, 0))
    system = uvms_pin.load_system(body_config(urdf, {
        "volume": V, "center_of_buoyancy": [0, 0, 0]},
        contacts=[{"name": "floor", "point": [0, 0, 1.0], "normal": [0, 0, 1],
                   "stiffness": 1e4, "damping": 5000.0}]))
    # moving out of the plane fast: damping would pull, the plane must not
    state = system.state(np.array([0, 0, 1.001, 0, 0, 0]), nu=[0, 0, -1.0, 0, 0, 0])
    np.testing.assert_array_equal(system.contact_forces(state), 0.0)
    state = system.state(np.array([0, 0, 0.99, 0, 0, 0]))
    np.testing.assert_array_equal(system.contact_forces(state), 0.0)


def test_free_body_drifts_with_the_current(tmp_path):
    v_c = np.array([0.3, -0.2, 0.1])
    system, _ = _neutral_box(tmp_path, {"added_mass": [300] * 3 + [50] * 3,
                                        "linear_damping": [200] * 6,
                                        "quadratic_damping": [300] * 6},
                             current={"velocity": v_c.tolist()})
    result = Simulator(system).run(duration=60.0)
    R = pin.rpy.rpyToMatrix(*result.eta[-1, 3:])
    np.testing.assert_allclose(R @ result.nu[-1, :3], v_c, atol=1e-4)


def test_reruns_are_bitwise_identical(tmp_path):
    cfg = {"name": "noisy", "system": {
        "vehicle": {"urdf": str(__import__("tests.conftest", fromlist=["ROOT"]).ROOT
                                / "urdf" / "uvms_paper.urdf")},
        "current": {"velocity": [0.1, 0, 0], "seed": 7,
                    "gauss_markov": {"mu": 0.1, "sigma": 0.05, "max_speed": 0.5}},
        "contacts": [{"name": "floor", "point": [0, 0, 1.0], "normal": [0, 0, 1]}],
        "sensors": {"force": {"noise_std": 1.0, "cutoff_hz": 20.0}}}}
    runs = [Simulator(uvms_pin.load_system(cfg)).run(duration=1.0) for _ in range(2)]
    for name in runs[0].arrays:
        np.testing.assert_array_equal(runs[0].arrays[name], runs[1].arrays[name])


# ------------------------------------------------------------------ bad input

def test_negative_damping_is_rejected(tmp_path):
    urdf = body_urdf(tmp_path / "b.urdf", 10.0)
    with pytest.raises(ConfigError, match=r"'body'.*linear_damping.*fossen"):
        uvms_pin.load_system(body_config(urdf, {"linear_damping": [-1, 0, 0, 0, 0, 0]}))


def test_fossen_block_is_read_with_fossen_signs(tmp_path):
    urdf = body_urdf(tmp_path / "b.urdf", 10.0)
    system = uvms_pin.load_system(body_config(urdf, {"fossen": {
        "volume": 0.01, "linear_damping": [-74.82, -69.48, -728.4, -268.8, -309.77, -105],
        "quadratic_damping": [-748.22, -992.53, -1821.01, -672, -774.44, -523.27],
        "added_mass": np.diag([779.79, 1222, 3659.9, 534.9, 842.69, 224.32]).ravel().tolist()}}))
    body = system.hydro.bodies[0]
    np.testing.assert_allclose(np.diag(body.linear_damping)[0], 74.82)
    np.testing.assert_allclose(body.quadratic_damping[2], 1821.01)
    assert body.volume == 0.01


def test_unknown_hydro_link(paper_system):
    with pytest.raises(ConfigError, match=r"links.link4.*'link1'"):
        uvms_pin.load_system({"name": "x", "system": {
            "vehicle": {"urdf": paper_system.config.system.vehicle.urdf},
            "hydrodynamics": {"links": {"link4": {"volume": 1.0}}}}})


def test_nan_input(paper_system):
    with pytest.raises(StateError, match="tau"):
        paper_system.forward_dynamics(paper_system.initial_state(), [np.nan] * 9)


def test_divergence_names_time_and_dof(tmp_path):
    """Beyond divergence_speed the run stops, naming the time and the dof.  (A 1e12 N/m
    floor at 5 ms, the old way to get there, is now refused before the run:
    tests/bad_input/rows_api.py.)"""
    system, _ = _neutral_box(tmp_path, {})
    sim = Simulator(system, config=SimulationConfig(dt=5e-3, divergence_speed=0.5))
    with pytest.raises(SimulationDiverged, match=r"t = .* s: zeta\[2\]") as info:
        sim.run(system.state(np.array([0, 0, 0.49, 0, 0, 0]), nu=[0, 0, 1.0, 0, 0, 0]),
                duration=1.0)
    assert info.value.dof == 2 and info.value.time > 0


def test_sphere_estimate_is_exact():
    from uvms_pin.model.hydro_estimates import ellipsoid_added_mass

    np.testing.assert_allclose(ellipsoid_added_mass(0.3, 0.3, 0.3, RHO)[:3],
                               0.5 * RHO * 4 / 3 * np.pi * 0.3 ** 3, rtol=1e-10)


@pytest.mark.parametrize("config", ["paper_release.yaml", "bravo7_on_paper_box.yaml",
                                    "bluerov2_alpha5_push.yaml"])
def test_views_of_pinocchio_data_match_its_per_frame_calls(config, rng):
    """The evaluation reads the joints' Jacobians, velocities and bias accelerations (strided
    views of data.v and data.a) and maps them to each body's link frame, Ad(fMi), when the
    link is not its joint's frame (the Bravo 7's merged links; the Alpha 5's base housing on
    the vehicle and its locked jaws, three bodies on one joint), and writes the wrenches into
    fext: nu_b and a_b must equal Pinocchio's per-frame getFrameVelocity and
    getFrameAcceleration, rnea's fext term must equal -sum_b J_b^T w_b, and the added mass
    folded onto the joints must equal sum_b J_b^T M_A,b J_b, with J_b from getFrameJacobian
    (exact up to rounding)."""
    from ..conftest import ROOT

    _check_views(uvms_pin.load_system(ROOT / "configs" / config), rng)


@pytest.mark.parametrize("links", [("vehicle", "link2"), ("vehicle", "link1", "link3")])
def test_views_of_joints_that_are_not_one_block(links, rng):
    """Bodies on joints 1 and 3 only (fext's view strided, not one flat block) and on 1, 2
    and 4 (no common stride: per-joint copies): the same checks as above."""
    import copy

    import yaml

    from ..conftest import CONFIGS, ROOT

    cfg = copy.deepcopy(yaml.safe_load((CONFIGS / "paper_case_study.yaml").read_text()))
    cfg["system"]["vehicle"]["urdf"] = str(ROOT / "urdf" / "uvms_paper.urdf")
    body = {"volume": 0.2, "added_mass": [50, 60, 70, 5, 6, 7],
            "linear_damping": [10, 20, 30, 1, 2, 3], "quadratic_damping": [5, 6, 7, 1, 1, 1],
            "center_of_buoyancy": [0.1, 0.0, -0.05]}
    cfg["system"].setdefault("hydrodynamics", {}).update(
        {"estimate_missing": False, "links": {name: body for name in links}})
    system = uvms_pin.load_system(cfg)
    _check_views(system, rng)
    dyn = system.new_dynamics()
    assert dyn._fext_flat is None    # the path under test: not the one flat block


def _check_views(system, rng):
    dyn = Simulator(system).start().data.integrator.dynamics.workspace
    for _ in range(3):
        state = _random_state(system, rng, speed=1.0)
        dyn.evaluate(state.q_pin, state.v, np.zeros(system.nv), np.array([0.2, -0.1, 0.05]))
        expected = np.array([pin.getFrameAcceleration(dyn.model, dyn.data, f, pin.LOCAL).vector
                             for f in dyn.frame_ids])
        scale = np.abs(expected).max()
        np.testing.assert_allclose(dyn.a_bias, expected, rtol=0, atol=1e-12 * scale)
        twists = np.array([pin.getFrameVelocity(dyn.model, dyn.data, f, pin.LOCAL).vector
                           for f in dyn.frame_ids])
        np.testing.assert_allclose(dyn.nu_b, twists, rtol=0, atol=1e-13 * np.abs(twists).max())
        J_b = [pin.getFrameJacobian(dyn.model, dyn.data, f, pin.LOCAL) for f in dyn.frame_ids]
        wrenches = dyn.w_total.copy()
        zero = np.zeros(system.nv)
        with_fext = pin.rnea(dyn.model, dyn.data, state.q_pin, state.v, zero, dyn.fext)
        without = pin.rnea(dyn.model, dyn.data, state.q_pin, state.v, zero)
        mapped = sum(J.T @ w for J, w in zip(J_b, wrenches, strict=True))
        np.testing.assert_allclose(with_fext - without, -mapped, rtol=0,
                                   atol=1e-12 * np.abs(mapped).max())
        added = sum(J.T @ M_A @ J for J, M_A in zip(J_b, system.hydro.M_A, strict=True))
        rigid = pin.crba(dyn.model, dyn.model.createData(), state.q_pin)
        rigid = np.triu(rigid) + np.triu(rigid, 1).T
        np.testing.assert_allclose(dyn.mass_matrix(state.q_pin) - rigid, added, rtol=0,
                                   atol=1e-12 * np.abs(added).max())


def test_still_water_shortcut_equals_a_zero_current(paper_system, rng):
    """current=None (the simulator's still-water path) gives exactly what a zero current
    gives, also right after a non-zero current (no left-over current axes)."""
    from uvms_pin.physics.dynamics import Dynamics

    shortcut = Dynamics(paper_system.model, paper_system.hydro, paper_system.contacts)
    explicit = Dynamics(paper_system.model, paper_system.hydro, paper_system.contacts)
    tau = rng.normal(size=paper_system.nv) * 50.0
    for current in (None, np.array([0.3, -0.2, 0.1]), None):
        state = _random_state(paper_system, rng, speed=1.0)
        given = np.zeros(3) if current is None else current
        a = shortcut.evaluate(state.q_pin, state.v, tau, current).copy()
        b = explicit.evaluate(state.q_pin, state.v, tau, given)
        np.testing.assert_array_equal(a, b)
