"""Paper kinematics (eq. 1-5, 33, 35) checked against the mathematics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from uvms_pin.physics import kinematics as kin

from ..conftest import random_state

DEG = np.pi / 180


def _paper_state(system, eta_m_deg, q_deg):
    eta = np.array(eta_m_deg, dtype=float)
    eta[3:] *= DEG
    return system.state(eta, np.array(q_deg) * DEG)


def test_eq33_configuration(paper_system):
    state = _paper_state(paper_system, [0, 0, 0, 0, 0, 0], [45, -90, -45])
    x = paper_system.end_effector_position(state)
    # the paper rounds to 2 decimals: 2.41 0 1
    np.testing.assert_allclose(x, [2.41, 0.0, 1.0], atol=0.005)
    np.testing.assert_allclose(x, [1 + np.sqrt(2), 0.0, 1.0], atol=1e-12)


def test_eq35_configuration(paper_system):
    state = _paper_state(paper_system, [0, 0, -0.01, 15, 0, -4], [46, -89, -44])
    x = paper_system.end_effector_position(state)
    # paper: [2.45 -0.42 0.91]; the reconstruction gives [2.455 -0.421 0.919] (case-study.md)
    np.testing.assert_allclose(x, [2.45, -0.42, 0.91], atol=0.01)
    np.testing.assert_allclose(x, [2.455, -0.421, 0.919], atol=6e-4)


def _random_state(system, rng):
    return random_state(system, rng, speed=1.0, max_angle=1.2)


def test_J_pos_matches_finite_differences_on_manifold(paper_system, rng):
    model = paper_system.model
    h = 1e-7
    for _ in range(10):
        state = _random_state(paper_system, rng)
        J = paper_system.end_effector_jacobian(state)
        assert J.shape == (3, paper_system.nv)
        fd = np.zeros_like(J)
        for k in range(paper_system.nv):
            dv = np.zeros(paper_system.nv)
            dv[k] = h
            qp = pin.integrate(model, state.q_pin, dv)
            qm = pin.integrate(model, state.q_pin, -dv)
            xp = paper_system.end_effector_position(paper_system.state_from_pin(qp, state.v))
            xm = paper_system.end_effector_position(paper_system.state_from_pin(qm, state.v))
            fd[:, k] = (xp - xm) / (2 * h)
        # central differences: truncation O(h^2) ~ 1e-14, round-off ~ eps / h ~ 1e-9
        np.testing.assert_allclose(J, fd, atol=1e-6)


def test_J_ko_matches_finite_differences(rng):
    """nu_2 = J_k,o(eta_2) eta2_dot (eq. 2): differentiate R(eta_2(t)) on SO(3)."""
    h = 1e-6
    for _ in range(20):
        eta2 = rng.uniform(-1.3, 1.3, 3)
        rate = rng.normal(size=3)
        Rp = kin.euler_to_rotation(eta2 + h * rate)
        Rm = kin.euler_to_rotation(eta2 - h * rate)
        R = kin.euler_to_rotation(eta2)
        # body angular velocity: log(R^T R(t+h)) / h, central
        omega_body = (pin.log3(R.T @ Rp) - pin.log3(R.T @ Rm)) / (2 * h)
        np.testing.assert_allclose(kin.J_ko(eta2) @ rate, omega_body, atol=1e-6)


def test_J_k_maps_paper_rates_to_pinocchio_velocity(paper_system, rng):
    """eq. 1: zeta = J_k [eta1_dot eta2_dot qdot]; check against pin.difference."""
    model = paper_system.model
    h = 1e-6
    for _ in range(10):
        state = _random_state(paper_system, rng)
        eta, q = state.eta, state.q
        rates = rng.normal(size=paper_system.nv)
        qp = kin.paper_to_pin_q(eta + h * rates[:6], q + h * rates[6:])
        qm = kin.paper_to_pin_q(eta - h * rates[:6], q - h * rates[6:])
        zeta_fd = pin.difference(model, qm, qp) / (2 * h)
        np.testing.assert_allclose(kin.J_k(eta[3:], paper_system.n_joints) @ rates, zeta_fd,
                                   atol=1e-6)


def test_J_w_orientation_rows_match_finite_differences(paper_system, rng):
    model = paper_system.model
    fid = paper_system.end_effector_frame
    h = 1e-7
    for _ in range(5):
        state = _random_state(paper_system, rng)
        Jw = paper_system.end_effector_jacobian_w(state)
        for k in range(paper_system.nv):
            dv = np.zeros(paper_system.nv)
            dv[k] = h
            Rp = paper_system.frame_placement(
                paper_system.state_from_pin(pin.integrate(model, state.q_pin, dv), state.v),
                fid).rotation
            Rm = paper_system.frame_placement(
                paper_system.state_from_pin(pin.integrate(model, state.q_pin, -dv), state.v),
                fid).rotation
            d_euler = (kin.rotation_to_euler(Rp) - kin.rotation_to_euler(Rm)) / (2 * h)
            np.testing.assert_allclose(Jw[3:, k], d_euler, atol=1e-5)


def test_eta_round_trip(paper_system, rng):
    for _ in range(200):
        eta = np.concatenate([rng.uniform(-5, 5, 3), rng.uniform(-np.pi, np.pi, 1),
                              rng.uniform(-np.pi / 2 + 1e-3, np.pi / 2 - 1e-3, 1),
                              rng.uniform(-np.pi, np.pi, 1)])
        q = rng.uniform(-3, 3, 3)
        eta_back, q_back = kin.pin_q_to_paper(kin.paper_to_pin_q(eta, q))
        np.testing.assert_allclose(eta_back, eta, atol=1e-9)
        np.testing.assert_allclose(q_back, q, atol=0)


def test_pinocchio_round_trip(paper_system, rng):
    for _ in range(100):
        q_pin = pin.randomConfiguration(paper_system.model, -np.ones(10), np.ones(10))
        eta, q = kin.pin_q_to_paper(q_pin)
        back = kin.paper_to_pin_q(eta, q)
        # q and -q are the same rotation
        sign = np.sign(back[6] * q_pin[6]) or 1.0
        back[3:7] *= sign
        np.testing.assert_allclose(back, q_pin, atol=1e-9)


def test_nu_is_pinocchio_body_velocity(paper_system, rng):
    """zeta[:3] is nu_1 = R^T eta1_dot: the vehicle's inertial velocity is R nu_1."""
    state = _random_state(paper_system, rng)
    h = 1e-7
    q_next = pin.integrate(paper_system.model, state.q_pin, state.v * h)
    eta1_dot = (q_next[:3] - state.q_pin[:3]) / h
    np.testing.assert_allclose(eta1_dot, state.rotation @ state.v[:3], atol=1e-5)


def test_euler_singularity_is_an_error():
    eta2 = np.array([0.1, np.pi / 2, 0.2])
    with pytest.raises(kin.SingularityError, match="singularity"):
        kin.euler_rates_from_body_rates(eta2, np.ones(3))
    # the angle map itself is well defined there: it returns a valid decomposition
    R = kin.euler_to_rotation(eta2)
    np.testing.assert_allclose(kin.euler_to_rotation(kin.rotation_to_euler(R)), R, atol=1e-9)


def test_inertial_attitude_error_is_the_body_error_rotated(rng):
    """attitude_error_inertial(Q_d, R) = R eps~ (eq. 18/22), shortest rotation included: the
    same error on both sides of a half turn, and the same for -Q_d."""
    for k in range(20):
        R = pin.exp3(rng.normal(size=3))
        # the last few: targets past a half turn away, where the sign flips
        angle = np.pi * (0.95 + 0.1 * rng.random()) if k >= 15 else rng.normal()
        axis = rng.normal(size=3)
        Rd = R @ pin.exp3(angle * axis / np.linalg.norm(axis))
        quat_d = kin.rotation_to_quaternion_xyzw(Rd)
        expected = R @ kin.quaternion_attitude_error(quat_d, kin.rotation_to_quaternion_xyzw(R))
        placement = pin.SE3(R, rng.normal(size=3))
        for q in (quat_d, -quat_d):
            got = kin.attitude_error_inertial(q.tolist(), placement)
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-14)


def test_quaternion_attitude_error():
    R = kin.euler_to_rotation(np.array([0.1, -0.2, 0.3]))
    quat = kin.rotation_to_quaternion_xyzw(R)
    assert np.allclose(kin.quaternion_attitude_error(quat, quat), 0.0)
    # small rotation delta about body axis a: error ~ a * angle / 2, in body frame
    axis = np.array([0.0, 0.6, 0.8])
    angle = 1e-3
    Rd = R @ pin.exp3(axis * angle)
    err = kin.quaternion_attitude_error(kin.rotation_to_quaternion_xyzw(Rd), quat)
    np.testing.assert_allclose(err, axis * np.sin(angle / 2), atol=1e-12)
    # shortest path: -q_d gives the same error
    err_neg = kin.quaternion_attitude_error(-kin.rotation_to_quaternion_xyzw(Rd), quat)
    np.testing.assert_allclose(err_neg, err, atol=1e-15)
