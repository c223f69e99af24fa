"""The compiled kernels of the virtual-decomposition law (uvms_pin.control.motion.vd_kernel)
against eq. 21-27 written out here in NumPy, and the controller built on them against a
NumPy implementation of the whole step (eq. 21-30) kept in this file.

Tolerances: every kernel output is a short chain (at most ~20 flops) of products and sums
of O(1)-scaled inputs, so its rounding error is a few ulp (~1e-15) of the inputs' scale;
rtol = 1e-12 (with atol = 1e-12 times that scale, for components near 0) leaves three
orders of margin and still fails at any sign, transposition or missing-term error, which
moves a result by O(1) of its scale.  The random inputs keep every checked component
away from 0 (asserted) so that a flipped sign cannot hide under the tolerance.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from uvms_pin.control import MotionReference, make_motion_controller
from uvms_pin.control.motion import attitude_error
from uvms_pin.control.motion.vd_kernel import (
    body_errors,
    estimate_update,
    restoring_forces,
)
from uvms_pin.sim.measurement import Measurement

RTOL = 1e-12   # see the module docstring
DT = 0.005


def _close(actual, expected, scale=1.0):
    np.testing.assert_allclose(actual, expected, rtol=RTOL, atol=RTOL * scale)


def _rotations(rng, k):
    return np.array([pin.exp3(rng.normal(size=3)) for _ in range(k)])


def _quaternion(R):
    """[x y z w] of a rotation matrix (unit, any hemisphere)."""
    return np.array(pin.Quaternion(R).normalized().coeffs())


def _hamilton(a, b):
    """a * b of quaternions [x y z w]."""
    av, aw, bv, bw = a[:3], a[3], b[:3], b[3]
    return np.concatenate([aw * bv + bw * av + np.cross(av, bv), [aw * bw - av @ bv]])


def _attitude(R, R_d):
    """(eps~, eta~) of eq. 22: the quaternion Q^-1 * Q_d of the two attitudes taken apart
    (not of R^T R_d), in the hemisphere eta~ >= 0."""
    q, q_d = _quaternion(R), _quaternion(R_d)
    err = _hamilton(np.concatenate([-q[:3], [q[3]]]), q_d)
    sign = -1.0 if err[3] < 0.0 else 1.0
    return sign * err[:3], sign * err[3]


def _skew(a):
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _errors_case(rng, nb, near_pi=()):
    """Random poses and twists of nb bodies; the bodies in ``near_pi`` are turned by
    pi - d (d >= 1e-3) from their reference, where the trace formula hands over."""
    R, R_d = _rotations(rng, nb), _rotations(rng, nb)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    for b, d in near_pi:
        R_d[b] = R[b] @ pin.exp3((np.pi - d) * axis)
    p, p_d = rng.uniform(-2, 2, (nb, 3)), rng.uniform(-2, 2, (nb, 3))
    v, v_d = rng.normal(0, 0.5, (nb, 6)), rng.normal(0, 0.5, (nb, 6))
    lam = rng.uniform(0.2, 3.0, (nb, 6))
    return R, p, v, R_d, p_d, v_d, lam


def _run_errors(R, p, v, R_d, p_d, v_d, lam):
    nb = R.shape[0]
    out = dict(Rt=np.zeros((nb, 3, 3)), dp=np.zeros((nb, 3)), e=np.zeros((nb, 6)),
               eta=np.zeros(nb), s=np.zeros((nb, 6)), e_norm=np.zeros((nb, 2)))
    body_errors(R, p, v, R_d, p_d, v_d, lam, out["Rt"], out["dp"], out["e"], out["eta"],
                out["s"], out["e_norm"])
    return out


@pytest.mark.parametrize("near_pi", [(), ((2, 0.4),), ((0, 1e-3), (3, 0.6))],
                         ids=["regular", "one body near pi", "two bodies near pi"])
def test_body_errors_are_eq_21_to_23(rng, near_pi):
    """e_i = [R_i^T (p_d,i - p_i); eps~_i] (eq. 22) and s_i = v_d,i - v_i + Lambda_i e_i
    (eq. 21, 23); eps~, eta~ from the quaternions of R_i and R_d,i (not from R^T R_d)."""
    for _ in range(20):
        case = _errors_case(rng, 5, near_pi)
        R, p, v, R_d, p_d, v_d, lam = case
        out = _run_errors(*case)
        for b in range(5):
            e_pos = R[b].T @ (p_d[b] - p[b])
            eps, eta = _attitude(R[b], R_d[b])
            e = np.concatenate([e_pos, eps])
            _close(out["Rt"][b], R[b].T @ R_d[b])
            _close(out["dp"][b], p_d[b] - p[b], 2.0)
            _close(out["e"][b], e, 2.0)
            _close(out["eta"][b], eta)
            assert out["eta"][b] >= 0.0
            _close(out["s"][b], v_d[b] - v[b] + lam[b] * e, 2.0)
            _close(out["e_norm"][b], [np.linalg.norm(e_pos), np.linalg.norm(eps)], 2.0)
        # the checks could see a flipped sign: no component is within the tolerance of 0
        assert np.abs(out["e"]).min() > 1e-6 and np.abs(out["s"]).min() > 1e-6


def test_body_errors_take_the_attitude_modules_branch_and_hemisphere(rng):
    """eps~, eta~ as attitude.AttitudeError computes them (its trace formula, its hand-over
    to the robust extraction when any body is beyond ~150 deg, its eta~ >= 0), to 1e-12."""
    for near_pi in [(), ((1, 0.5),), ((0, 1e-3),)]:
        for _ in range(10):
            case = _errors_case(rng, 4, near_pi)
            out = _run_errors(*case)
            R, R_d = case[0], case[3]
            eps, eta = attitude_error(np.matmul(R.transpose(0, 2, 1), R_d))
            _close(out["e"][:, 3:], eps)
            _close(out["eta"], eta)


def test_body_errors_read_strided_column_major_views(rng):
    """Pinocchio's rotations are column-major strided views: the same results."""
    case = list(_errors_case(rng, 4))
    expected = _run_errors(*case)
    for k in (0, 3):
        store = np.zeros((4, 4, 3, 3))
        store[:, 1] = case[k].transpose(0, 2, 1)
        case[k] = store[:, 1].transpose(0, 2, 1)   # strides (288, 8, 24)
    assert not case[0].flags.c_contiguous
    got = _run_errors(*case)
    for key, value in expected.items():
        np.testing.assert_array_equal(got[key], value)


def test_restoring_forces_are_eq_24_to_27(rng):
    """Y'_i = [[-z_i, 0], [0, S(z_i)]] (Section 4), f_r,i = K_v,i s_i + Y'_i theta_hat_i
    (+ K_p e_n on the end-effector body, eq. 24, 26) and Y'_i^T s_i (eq. 25, 27), the
    products written out with cross products here."""
    nb = 4
    for ee_body in (nb - 1, 1):
        R = _rotations(rng, nb)
        e, s = rng.normal(0, 0.5, (nb, 6)), rng.normal(0, 0.5, (nb, 6))
        theta = rng.uniform(-50, 50, (nb, 4))
        k_v, k_p = rng.uniform(10, 400, (nb, 6)), rng.uniform(10, 400, 6)
        Y, f_r, step = np.zeros((nb, 6, 4)), np.zeros((nb, 6)), np.zeros((nb, 4))
        restoring_forces(R, e, s, theta, k_v, k_p, ee_body, Y, f_r, step)
        for b in range(nb):
            z = R[b].T @ np.array([0.0, 0.0, 1.0])
            Y_b = np.zeros((6, 4))
            Y_b[:3, 0], Y_b[3:, 1:] = -z, _skew(z)
            _close(Y[b], Y_b)
            # Y' theta = [-(W - B) z; z x (W r_g - B r_b)], Y'^T s = [-z . s_lin; s_ang x z]
            f = k_v[b] * s[b] + np.concatenate([-theta[b, 0] * z, np.cross(z, theta[b, 1:])])
            if b == ee_body:
                f += k_p * e[b]
            scale = np.abs(k_v[b] * s[b]).max() + np.abs(theta[b]).max()
            _close(f_r[b], f, scale)
            _close(step[b], np.concatenate([[-z @ s[b, :3]], np.cross(s[b, 3:], z)]))


def test_estimate_update_is_euler_then_the_projection(rng):
    """theta_hat += dt K_theta^-1 Y'^T s (eq. 25, 27), clipped to [lo, hi], and the flags
    of the estimates on a bound (a column with lo = hi is held at every step)."""
    theta = rng.uniform(-10, 10, (4, 4))
    step, gain = rng.normal(0, 0.3, (4, 4)), rng.uniform(0, 2000, (4, 4))
    lo, hi = theta - rng.uniform(0, 3, (4, 4)), theta + rng.uniform(0, 3, (4, 4))
    lo[:, 2] = hi[:, 2] = theta[:, 2]
    expected = np.clip(theta + DT * gain * step, lo, hi)
    held = (expected <= lo) | (expected >= hi)
    assert held.any() and not held.all()
    saturated = np.full((4, 4), 0.5)
    estimate_update(theta, step, gain, DT, lo, hi, saturated)
    _close(theta, expected, 10.0)
    np.testing.assert_array_equal(saturated, held.astype(float))


# ----------------------------------------------------------------------------- controller


def _numpy_step(ctrl, m, ref, dt, theta, xi):
    """One step of eq. 21-30 with the restoring regressor, body by body in NumPy, from the
    controller's gains: (tau, theta_hat after, s, e_norm); theta and xi are updated.
    The tip-to-base accumulation as tau = sum_i J_i^T f_r,i (body Jacobians)."""
    model = ctrl.model
    data, data_r = model.createData(), model.createData()
    pin.forwardKinematics(model, data_r, ref.q_pin_r, ref.zeta_r, ref.zeta_r_dot)
    pin.computeJointJacobians(model, data, m.q_pin)
    pin.forwardKinematics(model, data, m.q_pin, m.v)
    tau = np.zeros(model.nv)
    s_all, e_norm, steps = [], [], []
    for b in range(ctrl.nb):
        R, p = data.oMi[b + 1].rotation, data.oMi[b + 1].translation
        R_d, p_d = data_r.oMi[b + 1].rotation, data_r.oMi[b + 1].translation
        eps, _ = _attitude(R, R_d)
        e = np.concatenate([R.T @ (p_d - p), eps])
        s = data_r.v[b + 1].vector - data.v[b + 1].vector + ctrl.lam[b] * e
        z = R[2]
        f = ctrl.k_v[b] * s + np.concatenate([-theta[b, 0] * z, np.cross(z, theta[b, 1:])])
        if b == ctrl.ee_body:
            f += ctrl.k_pe * e
        if b == 0 and ctrl.k_i > 0.0:
            xi[:2] += dt * (p_d - p)[:2]
            f[:3] += ctrl.k_i * R.T @ xi
        tau += pin.getJointJacobian(model, data, b + 1, pin.LOCAL).T @ f
        steps.append(np.concatenate([[-z @ s[:3]], np.cross(s[3:], z)]))
        s_all.append(s)
        e_norm.append([np.linalg.norm(e[:3]), np.linalg.norm(e[3:])])
    tau[6:] += ctrl.k_vq * (ref.zeta_r[6:] - m.v[6:])
    theta[:] = np.clip(theta + dt * ctrl.gain_theta * np.array(steps), ctrl.lo, ctrl.hi)
    return tau, np.array(s_all), np.array(e_norm)


@pytest.mark.parametrize("params", [{}, {"integral_gain": 100.0, "estimate_bound": 0.02}],
                         ids=["defaults", "integral, tight projection"])
def test_controller_tau_and_telemetry_equal_the_numpy_step(paper_system, rng, params):
    ctrl = make_motion_controller(paper_system, "virtual_decomposition", params)
    theta, xi = ctrl.theta_hat.copy(), np.zeros(3)
    held_once = False
    for k in range(12):
        st, st_r = (paper_system.state(np.concatenate([rng.uniform(-2, 2, 3),
                                                       rng.uniform(-0.6, 0.6, 3)]),
                                       rng.uniform(-2, 2, 3), rng.normal(0, 0.3, 6),
                                       rng.normal(0, 0.3, 3)) for _ in range(2))
        m = Measurement(k * DT, st.q_pin, st.v, np.zeros(3))
        ref = MotionReference(st_r.q_pin, st_r.v, rng.normal(0, 0.3, 9))
        tau = ctrl.compute(m, ref, DT)
        tau_np, s, e_norm = _numpy_step(ctrl, m, ref, DT, theta, xi)
        _close(tau, tau_np, np.abs(tau_np).max())
        _close(ctrl.theta_hat, theta, np.abs(theta).max())
        tel = ctrl.telemetry()
        _close(tel["s"], s.reshape(-1), 2.0)
        _close(tel["e_norm"], e_norm, 2.0)
        _close(tel["theta_hat"], theta.reshape(-1), np.abs(theta).max())
        _close(tel["integral"], xi, 1.0)
        held = ((ctrl.theta_hat <= ctrl.lo) | (ctrl.theta_hat >= ctrl.hi)).reshape(-1)
        np.testing.assert_array_equal(tel["saturated"], held)
        held_once |= held.any()
    assert held_once == ("estimate_bound" in params)


def test_kernels_are_compiled_when_the_controller_is_built(paper_system):
    """The first step compiles nothing (the warm-up in __init__ did, for these types)."""
    ctrl = make_motion_controller(paper_system, "virtual_decomposition")
    kernels = (body_errors, restoring_forces, estimate_update)
    compiled = [len(k.signatures) for k in kernels]
    assert min(compiled) >= 1
    st = paper_system.initial_state()
    ctrl.compute(Measurement(0.0, st.q_pin, st.v, np.zeros(3)),
                 MotionReference.hold(st.q_pin), DT)
    assert [len(k.signatures) for k in kernels] == compiled


def test_telemetry_flags_follow_reset_and_the_projection_switch(paper_system):
    """Before any step and after reset the flags are those of theta_hat(0); with no
    projection they stay 0; the telemetry hands out the same buffers every call."""
    held = make_motion_controller(paper_system, "virtual_decomposition",
                                  {"estimate_bound": 0.0})
    np.testing.assert_array_equal(held.telemetry()["saturated"], 1.0)
    free = make_motion_controller(paper_system, "virtual_decomposition",
                                  {"estimate_bound": None})
    st = paper_system.initial_state()
    m = Measurement(0.0, st.q_pin, st.v + 0.1, np.zeros(3))
    free.compute(m, MotionReference.hold(st.q_pin), DT)
    np.testing.assert_array_equal(free.telemetry()["saturated"], 0.0)
    tel = held.telemetry()
    held.compute(m, MotionReference.hold(st.q_pin), DT)
    held.reset()
    assert held.telemetry() is tel and tel["theta_hat"] is held.estimates
    np.testing.assert_array_equal(tel["saturated"], 1.0)
    np.testing.assert_array_equal(held.theta_hat, held.theta0)
