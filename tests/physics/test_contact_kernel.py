"""The compiled contact planes (eq. 10-12) against the formula written out here: the
penetration delta = n^T (x - x_e), f = (k delta + c n^T x_dot) n when delta > 0 and that is
positive (a plane never pulls), and the robot's generalized force -J_pos^T f, with x, x_dot
and J_pos from Pinocchio's own per-frame calls.

Tolerance: each number is a sum of at most ~30 products of order-1 numbers (times k = 1e4),
so rounding is ~1e-14 of its scale; rtol 1e-12 has margin, a sign error is order 1.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from uvms_pin.config.schema import PlaneConfig
from uvms_pin.physics import contact_kernel
from uvms_pin.physics.contact import ContactEvaluator, ContactModel

from ..conftest import random_state

RTOL = 1e-12


def _reference(model, data, v, planes, frame_ids):
    """delta, f (n, 3) and -sum J_pos^T f, from Pinocchio's per-frame Jacobians."""
    delta, forces, generalized = np.zeros(len(planes)), np.zeros((len(planes), 3)), 0.0
    for i, (plane, fid) in enumerate(zip(planes, frame_ids, strict=True)):
        n = np.asarray(plane.normal) / np.linalg.norm(plane.normal)
        x = data.oMf[fid].translation
        J_pos = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
        delta[i] = n @ (x - np.asarray(plane.point))
        push = plane.stiffness * delta[i] + plane.damping * n @ (J_pos @ v)
        if delta[i] > 0 and push > 0:
            forces[i] = push * n
            generalized = generalized - J_pos.T @ forces[i]
    return delta, forces, generalized


def _planes_near(data, frame_ids, rng):
    """Planes through points near the frames (penetrations of +-5 cm), random normals,
    some damped hard enough to pull (which they must not)."""
    planes = []
    for i, fid in enumerate(frame_ids):
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        point = data.oMf[fid].translation - rng.uniform(-0.05, 0.05) * n
        planes.append(PlaneConfig(f"p{i}", tuple(point), tuple(n), rng.uniform(1e3, 1e4),
                                  float(rng.choice([0.0, rng.uniform(0.0, 1e5)]))))
    return planes


def test_evaluator_is_the_formula_on_the_paper_system(paper_system, rng):
    s = paper_system
    model = s.model
    # three planes on the end effector, two on another body: two contact frames
    other = int(s.hydro.frame_ids[1])
    frame_ids = [s.end_effector_frame] * 3 + [other] * 2
    seen = {"apart": 0, "pushing": 0, "would pull": 0}
    for _ in range(40):
        st = random_state(s, rng, speed=1.0, max_angle=0.5)
        data = model.createData()
        pin.forwardKinematics(model, data, st.q_pin, st.v)
        pin.updateFramePlacements(model, data)
        pin.computeJointJacobians(model, data, st.q_pin)
        planes = _planes_near(data, frame_ids, rng)
        contacts = ContactModel(planes, frame_ids)
        evaluator = ContactEvaluator(contacts, model, data, contacts.new_state())
        start = rng.normal(size=model.nv)
        generalized = start.copy()
        evaluator.evaluate(generalized)
        delta, forces, minus_JTf = _reference(model, data, st.v, planes, frame_ids)
        np.testing.assert_allclose(evaluator.penetrations, delta, rtol=RTOL, atol=1e-15)
        scale = max(1.0, np.abs(forces).max())
        np.testing.assert_allclose(evaluator.forces, forces, rtol=RTOL, atol=RTOL * scale)
        np.testing.assert_allclose(generalized - start, minus_JTf, rtol=RTOL,
                                   atol=RTOL * scale)
        # without a generalized vector (the output probe): the same forces
        evaluator.forces[:] = np.nan
        evaluator.evaluate()
        np.testing.assert_allclose(evaluator.forces, forces, rtol=RTOL, atol=RTOL * scale)
        seen["apart"] += int(np.sum(delta <= 0))
        seen["pushing"] += int(np.sum(forces.any(axis=1)))
        seen["would pull"] += int(np.sum((delta > 0) & ~forces.any(axis=1)))
    assert min(seen.values()) >= 5, seen           # every case is exercised


def test_a_sign_flip_would_fail(paper_system, rng):
    """The generalized force and the forces are far from their sign-flipped values."""
    s = paper_system
    model, frame_ids = s.model, [s.end_effector_frame]
    st = random_state(s, rng, speed=1.0, max_angle=0.5)
    data = model.createData()
    pin.forwardKinematics(model, data, st.q_pin, st.v)
    pin.updateFramePlacements(model, data)
    pin.computeJointJacobians(model, data, st.q_pin)
    x = data.oMf[frame_ids[0]].translation
    plane = PlaneConfig("floor", tuple(x - 0.01 * np.array([0, 0, 1.0])), (0, 0, 1.0), 1e4)
    contacts = ContactModel([plane], frame_ids)
    evaluator = ContactEvaluator(contacts, model, data, contacts.new_state())
    generalized = np.zeros(model.nv)
    evaluator.evaluate(generalized)
    np.testing.assert_allclose(evaluator.penetrations, [0.01], rtol=1e-9)
    np.testing.assert_allclose(evaluator.forces, [[0, 0, 100.0]], rtol=1e-9)   # k delta n
    J_pos = pin.getFrameJacobian(model, data, frame_ids[0], pin.LOCAL_WORLD_ALIGNED)[:3]
    assert np.abs(J_pos.T @ [0, 0, 100.0]).max() > 10.0
    np.testing.assert_allclose(generalized, -J_pos.T @ [0, 0, 100.0], rtol=RTOL, atol=1e-9)


def test_kernels_on_random_arrays(rng):
    nv, n = 7, 6
    positions = rng.normal(size=(4, 3))
    frame_ids = np.array([3, 1])
    plane_frames = np.array([0, 1, 0, 1, 1, 0])
    normals = rng.normal(size=(n, 3))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    offsets = rng.normal(0.0, 0.5, n)
    delta, forces, touching = np.zeros(n), np.ones((n, 3)), np.zeros(2, dtype=np.bool_)
    any_touching = contact_kernel.penetrations(positions, frame_ids, plane_frames, normals,
                                               offsets, delta, forces, touching)
    x = positions[frame_ids[plane_frames]]
    np.testing.assert_allclose(delta, np.einsum("ij,ij->i", normals, x) - offsets, rtol=RTOL)
    assert not forces.any()
    for k in range(2):
        assert touching[k] == np.any(delta[plane_frames == k] > 0)
    assert any_touching == np.any(delta > 0)
    # one frame's planes, all penetrating, with damping that pulls on some
    delta = rng.uniform(0.001, 0.01, n)
    stiffness, damping = rng.uniform(1e3, 1e4, n), rng.uniform(0.0, 1e4, n)
    velocity, jacobian = rng.normal(size=3), rng.normal(size=(6, nv))
    planes = np.arange(n)
    generalized = rng.normal(size=nv)
    start = generalized.copy()
    forces = np.zeros((n, 3))
    contact_kernel.frame_forces(planes, delta, normals, stiffness, damping, velocity,
                                jacobian, forces, generalized, True)
    push = stiffness * delta + damping * (normals @ velocity)
    expected = np.where((push > 0)[:, None], push[:, None] * normals, 0.0)
    assert np.any(push < 0) and np.any(push > 0)
    np.testing.assert_allclose(forces, expected, rtol=RTOL, atol=RTOL * np.abs(expected).max())
    np.testing.assert_allclose(generalized - start, -jacobian[:3].T @ expected.sum(axis=0),
                               rtol=RTOL, atol=RTOL * np.abs(expected).max())
    # apart: nothing, whatever the velocity; and without add_generalized, generalized stays
    forces[:] = 0.0
    contact_kernel.frame_forces(planes, -delta, normals, stiffness, damping, -velocity,
                                jacobian, forces, generalized, True)
    assert not forces.any()
    kept = generalized.copy()
    contact_kernel.frame_forces(planes, delta, normals, stiffness, damping, velocity,
                                jacobian, forces, generalized, False)
    np.testing.assert_array_equal(generalized, kept)
    np.testing.assert_allclose(forces, expected, rtol=RTOL, atol=RTOL * np.abs(expected).max())
