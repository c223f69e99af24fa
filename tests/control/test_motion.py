"""Motion controllers (eq. 16-30) against the mathematics and in closed loop.

Closed-loop runs: the case-study UVMS from eq. 35's start to eta = 0, q = [45 -90 -45] deg
(zeta_r = 0), free space, a constant 0.1 m/s current along x_I, and the restoring
parameters of the controllers' models off by up to +-10 % (seed 0, the same draw for
every controller).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import yaml

import uvms_pin
from uvms_pin.control import MotionReference, ReferenceTracker, make_motion_controller
from uvms_pin.control.motion import (
    FULL_COLUMNS,
    FULL_GROUPS,
    RESTORING_COLUMNS,
    RESTORING_GROUPS,
    attitude_error,
    full_parameters,
    restoring_parameters,
)
from uvms_pin.physics import kinematics as kin
from uvms_pin.sim.measurement import Measurement
from uvms_pin.sim.simulator import Simulator

from ..conftest import CONFIGS, ROOT

Q_REF = kin.paper_to_pin_q(np.zeros(6), np.radians([45.0, -90.0, -45.0]))
CURRENT = 0.1      # [m/s] along x_I
DT = 0.005         # [s] 200 Hz control
K_INTEGRAL = 100.0  # [N/(m s)] VD integral gain used below (stable for the default gains)


def _system(**system) -> uvms_pin.System:
    cfg = yaml.safe_load((CONFIGS / "paper_case_study.yaml").read_text())
    cfg["system"]["vehicle"]["urdf"] = str(ROOT / "urdf" / "uvms_paper.urdf")
    cfg["system"].update(system)
    return uvms_pin.load_system(cfg)


def _system_cfg() -> dict:
    return yaml.safe_load((CONFIGS / "paper_case_study.yaml").read_text())["system"]


def _measure(q_pin, v) -> Measurement:
    return Measurement(0.0, np.asarray(q_pin, float), np.asarray(v, float), np.zeros(3))


def _random_state(system, rng, speed=0.5):
    eta = np.concatenate([rng.uniform(-2, 2, 3), rng.uniform(-0.8, 0.8, 3)])
    q = rng.uniform(-np.pi, np.pi, system.n_joints)
    v = rng.normal(0, speed, system.nv)
    return system.state(eta, q, v[:6], v[6:])


# ----------------------------------------------------------------------------- kinematics


def test_batched_attitude_error_matches_quaternion_formula(rng):
    """eps~ from R^T R_d equals kinematics.quaternion_attitude_error (eq. 18/22), including
    rotations near 180 deg where the batched formula hands over to Pinocchio."""
    R = np.array([pin.exp3(rng.normal(size=3)) for _ in range(40)])
    Rd = np.array([pin.exp3(rng.normal(size=3)) for _ in range(40)])
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    Rd[-4:] = [R[k] @ pin.exp3((np.pi - d) * axis) for k, d in zip(range(36, 40),
                                                                    (1e-3, 0.1, 0.4, 0.6),
                                                                    strict=True)]
    eps, eta = attitude_error(np.matmul(R.transpose(0, 2, 1), Rd))
    for k in range(40):
        expected = kin.quaternion_attitude_error(kin.rotation_to_quaternion_xyzw(Rd[k]),
                                                 kin.rotation_to_quaternion_xyzw(R[k]))
        np.testing.assert_allclose(eps[k], expected, atol=1e-12)
        assert eta[k] >= 0.0
        assert abs(eta[k] ** 2 + eps[k] @ eps[k] - 1.0) < 1e-12


def _error_rate(ctrl, update, model, st, st_r, h):
    """Central difference of ``ctrl.e`` along constant body velocities: ``update``
    (measurement, reference) refreshes e at the states moved by +-h."""
    e = []
    for sign in (1.0, -1.0):
        ref = MotionReference(pin.integrate(model, st_r.q_pin, sign * h * st_r.v), st_r.v,
                              np.zeros(9))
        update(_measure(pin.integrate(model, st.q_pin, sign * h * st.v), st.v), ref)
        e.append(ctrl.e.copy())
    return (e[0] - e[1]) / (2 * h)


def test_model_based_error_rate_is_the_time_derivative(paper_system, rng):
    """The analytic d/dt [R^T eta1~; eps~; q~] of the model-based law (eq. 19) equals a
    central difference along constant body velocities (error O(h^2) ~ 1e-10)."""
    ctrl = make_motion_controller(paper_system, "model_based_sliding_mode")
    model, h = paper_system.model, 1e-5
    for _ in range(5):
        st, st_r = _random_state(paper_system, rng), _random_state(paper_system, rng)
        ref = MotionReference(st_r.q_pin, st_r.v, np.zeros(9))
        ctrl._sliding(_measure(st.q_pin, st.v), ref)
        analytic = ctrl._e_dot(_measure(st.q_pin, st.v), ref).copy()
        np.testing.assert_allclose(
            analytic, _error_rate(ctrl, ctrl._sliding, model, st, st_r, h), atol=1e-7)


def test_virtual_decomposition_error_rate_is_the_time_derivative(paper_system, rng):
    """Per-body e_i_dot (used in vdot_d,i + Lambda_i e_i_dot, eq. 24-27) equals a central
    difference of e_i (eq. 22) along constant body velocities."""
    ctrl = make_motion_controller(paper_system, "virtual_decomposition", {"regressor": "full"})
    model, h = paper_system.model, 1e-5
    for _ in range(5):
        st, st_r = _random_state(paper_system, rng), _random_state(paper_system, rng)
        ctrl.compute(_measure(st.q_pin, st.v), MotionReference(st_r.q_pin, st_r.v,
                                                                np.zeros(9)), DT)
        analytic = ctrl.e_dot.copy()
        np.testing.assert_allclose(
            analytic, _error_rate(ctrl, ctrl._kinematics, model, st, st_r, h), atol=1e-7)


def test_full_rigid_regressor_block_is_pinocchios_body_regressor(paper_system, rng):
    """The batched rigid-body block of Y'_i equals pin.bodyRegressor(v_i, a_r,i - g z_i)."""
    ctrl = make_motion_controller(paper_system, "virtual_decomposition", {"regressor": "full"})
    model, data = paper_system.model, paper_system.model.createData()
    g = np.linalg.norm(model.gravity.linear)
    for _ in range(5):
        st, st_r = _random_state(paper_system, rng), _random_state(paper_system, rng)
        ctrl.compute(_measure(st.q_pin, st.v), MotionReference(st_r.q_pin, st_r.v,
                                                                rng.normal(size=9)), DT)
        pin.forwardKinematics(model, data, st.q_pin, st.v)
        for k in range(ctrl.nb):
            z = data.oMi[k + 1].rotation[2]
            a = ctrl.a_req[k] - np.concatenate([g * z, np.zeros(3)])
            expected = pin.bodyRegressor(data.v[k + 1], pin.Motion(a))
            np.testing.assert_allclose(ctrl.Y[k, :, :10], expected, atol=1e-10)


# ----------------------------------------------------------------------------- exactness


def test_vd_restoring_regressor_with_exact_estimates_at_rest_is_g(paper_system, rng):
    """Restoring-only VD, exact estimates, zero motion, measured = reference: tau = g(q, R)
    (the regressor Y' theta summed by the eq. 28-30 recursion), to round-off."""
    for _ in range(5):
        st = paper_system.state(np.concatenate([rng.uniform(-2, 2, 3),
                                                rng.uniform(-0.8, 0.8, 3)]),
                                rng.uniform(-np.pi, np.pi, 3))
        ctrl = make_motion_controller(paper_system, "virtual_decomposition",
                                      {"initial_error": 0.0})
        ctrl.reset(st)
        tau = ctrl.compute(_measure(st.q_pin, st.v), MotionReference.hold(st.q_pin), DT)
        np.testing.assert_allclose(tau, paper_system.restoring_forces(st), rtol=0, atol=1e-9)
        # s = 0, so the estimates do not move
        np.testing.assert_allclose(ctrl.theta_hat, restoring_parameters(paper_system),
                                   rtol=1e-12, atol=1e-12)


ARMATURE = {"joint1": 0.5, "joint2": 2.0, "joint3": 0.05}   # kg m^2


@pytest.mark.parametrize("terms, armature", [
    ({}, {}), ({"added_mass_coriolis": False, "quadratic_damping": False, "buoyancy": False},
               {}), ({}, ARMATURE)])
def test_vd_full_regressor_with_exact_estimates_is_inverse_dynamics(terms, armature, rng):
    """regressor: full, exact estimates, measured = reference: tau = M(q) zeta_r_dot +
    C zeta + D zeta + g (System API: rnea plus the hydrodynamic terms), no current; also
    with some hydrodynamic terms switched off, and with joint armatures (M holds them, the
    controller feeds I_a qddot_r forward)."""
    vehicle = {**_system_cfg()["vehicle"], "urdf": str(ROOT / "urdf" / "uvms_paper.urdf"),
               "armature": armature}
    system = _system(hydrodynamics={"terms": terms}, vehicle=vehicle)
    ctrl = make_motion_controller(system, "virtual_decomposition",
                                  {"regressor": "full", "initial_error": 0.0,
                                   "armature_feedforward": bool(armature)})
    for _ in range(5):
        st = _random_state(system, rng, speed=0.8)
        acc = rng.normal(0, 0.8, system.nv)
        tau = ctrl.compute(_measure(st.q_pin, st.v),
                           MotionReference(st.q_pin.copy(), st.v.copy(), acc), DT)
        expected = system.mass_matrix(st) @ acc + system.bias_forces(st)
        np.testing.assert_allclose(tau, expected, rtol=0, atol=1e-8)


def test_sliding_mode_exact_model_on_target_is_g(paper_system, rng):
    """s = 0 and no restoring error: eq. 16 reduces to g(q, R); with the +-10 % error, the
    difference is g evaluated with the perturbed parameters (linear in them)."""
    st = _random_state(paper_system, rng, speed=0.0)
    m, ref = _measure(st.q_pin, st.v), MotionReference.hold(st.q_pin)
    exact = make_motion_controller(paper_system, "sliding_mode", {"restoring_error": 0.0})
    np.testing.assert_allclose(exact.compute(m, ref, DT), paper_system.restoring_forces(st),
                               atol=1e-9)
    off = make_motion_controller(paper_system, "sliding_mode")
    assert np.all(np.abs(off.factors - 1.0) <= 0.1) and np.any(off.factors != 1.0)
    vd = make_motion_controller(paper_system, "virtual_decomposition")
    np.testing.assert_array_equal(vd.theta_hat, off.theta_hat)  # the same +-10 % draw


@pytest.mark.parametrize("regressor", ["restoring", "full"])
def test_parameter_columns_tile_the_regressor_in_group_order(paper_system, regressor):
    """The column slices derived from the declared groups are consecutive from 0, in the
    groups' order, and cover exactly the columns of Y'_i and of the true parameters."""
    groups, columns, truth = {
        "restoring": (RESTORING_GROUPS, RESTORING_COLUMNS, restoring_parameters(paper_system)),
        "full": (FULL_GROUPS, FULL_COLUMNS, full_parameters(paper_system)[0])}[regressor]
    assert list(columns) == [name for name, _ in groups]
    stop = 0
    for (_, size), cols in zip(groups, columns.values(), strict=True):
        assert (cols.start, cols.stop, cols.step) == (stop, stop + size, None)
        stop = cols.stop
    ctrl = make_motion_controller(paper_system, "virtual_decomposition",
                                  {"regressor": regressor})
    assert ctrl.Y.shape == (ctrl.nb, 6, stop)
    assert truth.shape == ctrl.theta_hat.shape == (ctrl.nb, stop)
    if regressor == "full":  # the first three groups are Pinocchio's dynamic parameters
        rigid = slice(columns["mass"].start, columns["rotational_inertia"].stop)
        for k in range(ctrl.nb):
            np.testing.assert_array_equal(
                truth[k, rigid], paper_system.model.inertias[k + 1].toDynamicParameters())


def test_integral_action_flags(paper_system):
    """Scheme 1 needs these (Section 3.4): sliding mode has no integral action, VD has one
    unless every adaptation gain and the integral gain are zero."""
    assert not make_motion_controller(paper_system, "sliding_mode").has_integral_action
    assert make_motion_controller(paper_system, "virtual_decomposition").has_integral_action
    frozen = make_motion_controller(paper_system, "virtual_decomposition",
                                    {"adaptation_force": [0.0], "adaptation_moment": [0.0]})
    assert not frozen.has_integral_action


# ----------------------------------------------------------------------------- closed loop


@pytest.fixture(scope="module")
def current_system() -> uvms_pin.System:
    return _system(current={"velocity": [CURRENT, 0.0, 0.0]})


def _run(system, name, params, duration):
    ctrl = make_motion_controller(system, name, params)
    result = Simulator(system, ReferenceTracker(ctrl, MotionReference.hold(Q_REF))).run(
        duration=duration)
    return ctrl, result


@pytest.fixture(scope="module")
def runs(current_system):
    """Closed-loop runs, simulated once per module (about 15 s of wall time)."""
    return {
        "sliding_mode": _run(current_system, "sliding_mode", {}, 60.0),
        "model_based_sliding_mode": _run(current_system, "model_based_sliding_mode", {}, 60.0),
        "vd": _run(current_system, "virtual_decomposition", {}, 90.0),
        "vd_integral": _run(current_system, "virtual_decomposition",
                            {"integral_gain": K_INTEGRAL}, 90.0),
        "vd_full": _run(current_system, "virtual_decomposition", {"regressor": "full"}, 30.0),
    }


def _final_errors(result):
    """(position error [m] (3), attitude [rad] (3), joint error [rad] (3)) at the end."""
    eta, q = kin.pin_q_to_paper(result.q_pin[-1])
    return eta[:3], eta[3:], q - Q_REF[7:]


def _static_equilibrium(system, ctrl, ref):
    """Configuration at rest where tau^M(q, 0) = C + D + g at zero velocity with the current
    (the steady state of a stateless law), by Newton's method on the manifold."""
    model, nv = system.model, system.nv

    def residual(x):
        q = pin.integrate(model, ref.q_pin_r, x)
        return (ctrl.compute(_measure(q, np.zeros(nv)), ref, DT)
                - system.bias_forces(system.state_from_pin(q, np.zeros(nv))))

    x = np.zeros(nv)
    for _ in range(20):
        f = residual(x)
        if np.abs(f).max() < 1e-9:
            break
        J = np.column_stack([(residual(x + 1e-7 * np.eye(nv)[k]) - f) / 1e-7
                             for k in range(nv)])
        x = x - np.linalg.solve(J, f)
    assert np.abs(residual(x)).max() < 1e-8
    return pin.integrate(model, ref.q_pin_r, x)


@pytest.mark.parametrize("name", ["sliding_mode", "model_based_sliding_mode"])
def test_sliding_mode_settles_at_its_predicted_equilibrium(runs, current_system, name):
    """The restoring error and the current leave a steady error of the sliding-mode laws
    (no integral action); the run settles where the static balance tau^M = g + drag
    predicts.  Measured (seed 0, 60 s): sliding_mode x 67.8 mm, z 27.8 mm, pitch -3.16 deg,
    joints <= 0.11 deg; model-based x 60.5 mm, z 22.4 mm, pitch -2.86 deg; final state
    within 1.1e-5 (5.6e-6) of the prediction (bound 1e-4: the slowest mode's remaining
    transient)."""
    ctrl, result = runs[name]
    q_eq = _static_equilibrium(current_system, ctrl, MotionReference.hold(Q_REF))
    assert np.abs(pin.difference(current_system.model, q_eq, result.q_pin[-1])).max() < 1e-4
    assert np.abs(result.v[-1]).max() < 1e-4
    pos, att, joints = _final_errors(result)
    assert 0.02 < pos[0] < 0.1 and abs(pos[2]) < 0.05 and abs(pos[1]) < 1e-3
    assert np.abs(att).max() < np.radians(5.0)
    assert np.abs(joints).max() < np.radians(0.5)


def test_adaptive_vd_removes_restoring_errors_but_not_the_current_offset(runs, current_system):
    """Restoring-only adaptation (16 parameters): at steady state Y'_i^T s_i = 0 for every
    body, which for this planar arm means zero heave, roll, pitch and joint errors; the
    regressor does not depend on the vehicle's position, so the current leaves a horizontal
    offset (Section 3.7) of F_x / (sum_i k_v,i lambda_p,i + k_p): Y' theta is vertical in
    the inertial frame, so only the K_v s and K_p e terms balance the drag.
    Measured (90 s): x 6.40 mm (predicted 6.35 mm), z 0.06 mm, roll/pitch <= 0.001 deg,
    joints <= 0.0063 deg."""
    ctrl, result = runs["vd"]
    pos, att, joints = _final_errors(result)
    assert abs(pos[2]) < 5e-4 and np.abs(att).max() < np.radians(0.01)
    assert np.abs(joints).max() < np.radians(0.02)
    st = current_system.state_from_pin(Q_REF, np.zeros(current_system.nv))
    drag = current_system.bias_forces(st) - current_system.restoring_forces(st)
    stiffness = float(ctrl.k_v[:, 0] @ ctrl.lam[:, 0] + ctrl.k_pe[0])
    predicted = -drag[0] / stiffness
    assert predicted > 5e-3
    assert abs(pos[0] - predicted) < 0.05 * predicted


def test_vd_integral_action_removes_the_current_offset(runs):
    """With integral_gain, the horizontal vehicle position error goes to zero as well
    (Section 3.7).  Measured (90 s): x 0.13 mm against 6.40 mm without; joints <= 0.034
    deg (the integrator slows their convergence)."""
    pos_i = _final_errors(runs["vd_integral"][1])[0]
    pos = _final_errors(runs["vd"][1])[0]
    assert np.abs(pos_i[:2]).max() < 5e-4
    assert abs(pos_i[0]) < 0.1 * abs(pos[0])
    _, att, joints = _final_errors(runs["vd_integral"][1])
    assert np.abs(att).max() < np.radians(0.01) and np.abs(joints).max() < np.radians(0.05)


def test_adaptive_steady_state_error_is_smaller_than_sliding_mode(runs):
    """The errors the paper says adaptation removes (restoring: heave, roll/pitch, joints)
    are more than ten times smaller under VD than under the sliding-mode regulator."""
    pos_s, att_s, q_s = _final_errors(runs["sliding_mode"][1])
    for key in ("vd", "vd_integral"):
        pos, att, q = _final_errors(runs[key][1])
        assert abs(pos[2]) < 0.1 * abs(pos_s[2])
        assert np.abs(att[:2]).max() < 0.1 * np.abs(att_s[:2]).max()
        assert np.abs(q).max() < 0.5 * np.abs(q_s).max()
    assert np.abs(_final_errors(runs["vd"][1])[2]).max() < 0.1 * np.abs(q_s).max()


def test_vd_full_regressor_regulates_with_every_parameter_off(runs):
    """regressor: full with +-10 % on all 248 parameters (restoring combination as in the
    restoring regressor, buoyancy groups adapted): bounded, small final errors.  Measured
    (30 s): x 6.95 mm, z 0.06 mm, roll 0.012 deg, joints <= 0.1 deg."""
    ctrl, result = runs["vd_full"]
    assert ctrl.theta_hat.size + ctrl.quad_hat.size == 4 * 56 + 4 * 6
    pos, att, joints = _final_errors(result)
    assert np.abs(pos).max() < 0.01 and np.abs(att).max() < np.radians(0.05)
    assert np.abs(joints).max() < np.radians(0.2)


def test_telemetry_is_recorded_in_the_result(runs):
    _, sm = runs["sliding_mode"]
    n = sm.t.size
    assert sm.arrays["motion_s"].shape == (n, 9)
    assert sm.arrays["motion_saturated"].shape == (n, 9)
    assert sm.arrays["motion_theta_hat"].shape == (n, 16)
    ctrl, vd = runs["vd"]
    n = vd.t.size
    assert vd.arrays["motion_s"].shape == (n, 24)
    assert vd.arrays["motion_theta_hat"].shape == (n, 16)
    assert vd.arrays["motion_e_norm"].shape == (n, 4, 2)
    assert vd.arrays["motion_saturated"].shape == (n, 16)
    assert vd.arrays["motion_integral"].shape == (n, 3)
    # the estimates moved, stayed inside their projection bounds, and the flags say when
    # one sits on a bound: the links' y first moments, driven by the roll transient (the
    # links share the vehicle's roll error) and not excited afterwards, end on theirs
    theta, flags = vd.arrays["motion_theta_hat"], vd.arrays["motion_saturated"]
    assert np.abs(theta[-1] - theta[0]).max() > 1.0
    lo, hi = ctrl.lo.ravel(), ctrl.hi.ravel()
    assert np.all((theta >= lo) & (theta <= hi))
    np.testing.assert_array_equal(flags, (theta <= lo) | (theta >= hi))
    np.testing.assert_array_equal(theta[-1], ctrl.theta_hat.ravel())


@pytest.mark.parametrize("config", ["paper_scheme1.yaml", "paper_scheme2.yaml"])
def test_each_record_holds_the_controllers_values_of_its_instant(config):
    """The telemetry buffers are recorded by value: the last record equals the controllers'
    state after the run, and the records differ from one another (no stale copy)."""
    from uvms_pin.runner import build_simulator

    from ..conftest import ROOT

    sim = build_simulator(ROOT / "configs" / config)
    result = sim.run(duration=0.5)
    loop, motion = sim.controller, sim.controller.motion
    np.testing.assert_array_equal(result.arrays["motion_s"][-1], motion.s.reshape(-1))
    np.testing.assert_array_equal(result.arrays["zeta_r"][-1], loop.zeta_r)
    np.testing.assert_array_equal(result.arrays["force_force_error"][-1], loop.force.error)
    if hasattr(motion, "sat"):
        np.testing.assert_array_equal(result.arrays["motion_saturated"][-1],
                                      np.abs(motion.sat) >= 1)
    else:
        np.testing.assert_allclose(result.arrays["motion_e_norm"][-1],
                                   np.linalg.norm(motion.e.reshape(-1, 2, 3), axis=2),
                                   rtol=1e-12)
    n = result.t.size
    assert len(np.unique(result.arrays["motion_s"][:, 0])) > n // 2
