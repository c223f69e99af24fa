"""Locked joints (issue 28): the constrained dynamics against the KKT system they solve, the
plastic stop against momentum conservation, and a run whose joint seizes: it holds its angle
exactly, lets go at its end, and the IK that is told of it fixes the joint."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import yaml

from uvms_pin.config import FaultConfig
from uvms_pin.ik import EndEffectorPositionTask
from uvms_pin.ik.hqp import HqpIK
from uvms_pin.ik.nullspace import NullspaceIK
from uvms_pin.loading.system_loader import load_system
from uvms_pin.physics.joint_locks import JointLocks
from uvms_pin.runner import build_simulator

from ..conftest import CONFIGS, random_state

NAMES = ("joint1", "joint2", "joint3")


def _spd(rng, n):
    A = rng.normal(size=(n, n))
    return A @ A.T + n * np.eye(n)


def _locks(*joints, start=0.0, end=None):
    locks = JointLocks([FaultConfig("joint", "locked", start, end, name=NAMES[j])
                        for j in joints], NAMES)
    assert locks.update(start)
    return locks


@pytest.mark.parametrize("joints", [(1,), (0, 2)])
def test_the_locked_acceleration_solves_the_kkt_system(rng, joints):
    """[M S^T; S 0] [a; -lambda] = [rhs; 0]: the acceleration of least constraint.  Both
    sides solve a 9 x 9 (or 11 x 11) system with a condition number of O(10): a few 1e-15."""
    M, rhs = _spd(rng, 9), rng.normal(size=9)
    locks = _locks(*joints)
    a = np.linalg.solve(M, rhs)
    locks.project(a, lambda b: np.linalg.solve(M, b))
    k = len(joints)
    S = np.zeros((k, 9))
    S[range(k), [6 + j for j in joints]] = 1.0
    kkt = np.block([[M, S.T], [S, np.zeros((k, k))]])
    expected = np.linalg.solve(kkt, np.concatenate([rhs, np.zeros(k)]))[:9]
    np.testing.assert_allclose(a, expected, rtol=0, atol=1e-13)
    assert all(a[6 + j] == 0.0 for j in joints)


def test_the_stop_zeroes_the_locked_rate_and_keeps_the_free_momentum(rng):
    M, v = _spd(rng, 9), rng.normal(size=9)
    locks = _locks(1)
    after = locks.stop(v, M)
    assert after[7] == 0.0
    impulse = M @ (after - v)                 # S^T Lambda: only the locked joint's entry
    free = [i for i in range(9) if i != 7]
    np.testing.assert_allclose(impulse[free], 0.0, rtol=0, atol=1e-12)
    assert 0.5 * after @ M @ after <= 0.5 * v @ M @ v   # a plastic impact loses energy


def test_locks_follow_their_events():
    locks = JointLocks([FaultConfig("joint", "locked", 1.0, 2.0, name="joint2"),
                        FaultConfig("joint", "torque_limited", 0.0, None, name="joint1",
                                    limit=5.0)], NAMES)
    assert not locks.update(0.5) and locks.dofs == ()
    assert locks.update(1.0) and locks.dofs == (7,) and locks.locked.tolist() == [0, 1, 0]
    assert not locks.update(1.5)
    assert locks.update(2.0) and locks.dofs == () and not locks.locked.any()


def _run(tmp_path, knowledge="ideal", start=1.0, end=None, base="paper_scheme2.yaml",
         joint="joint2", duration=None):
    fault = {"component": "joint", "name": joint, "kind": "locked", "start": start}
    if end is not None:
        fault["end"] = end
    raw = {"extends": str(CONFIGS / base), "name": "locked",
           "system": {"actuators": {"fault_knowledge": knowledge}}, "faults": [fault]}
    if duration is not None:
        raw["simulation"] = {"duration": duration}
    path = tmp_path / "locked.yaml"
    path.write_text(yaml.safe_dump(raw))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = build_simulator(path).run()
    return result, [str(w.message) for w in caught]


def test_a_locked_joint_holds_its_angle_and_lets_go_at_its_end(tmp_path):
    result, _ = _run(tmp_path, start=1.0, end=3.0, duration=5.0)
    t = result.t
    held = (t >= 1.0 - 1e-12) & (t < 3.0 - 1e-12)
    q2 = result.q[held, 1]
    assert np.all(q2 == q2[0]) and np.all(result.qdot[held, 1] == 0.0)
    assert np.any(result.qdot[t < 1.0, 1] != 0.0)          # it moved before ...
    assert np.any(result.qdot[t > 3.5, 1] != 0.0)          # ... and after
    locked = result.arrays["joint_locked"]
    assert np.all(locked[held] == [0, 1, 0]) and not locked[~held].any()


def test_a_reported_lock_is_fixed_in_the_ik_and_warned(tmp_path):
    result, messages = _run(tmp_path, knowledge="ideal", start=1.0, duration=4.0)
    assert any("joint 'joint2' is reported locked at t = 1.000 s" in m for m in messages)
    after = result.t > 1.0
    assert np.all(result.zeta_d[after, 7] == 0.0) and np.all(result.zeta_r[after, 7] == 0.0)
    assert np.any(result.zeta_d[result.t < 1.0, 7] != 0.0)


def test_a_lock_the_controller_is_not_told_of_is_not_fixed(tmp_path):
    result, messages = _run(tmp_path, knowledge="none", start=1.0, duration=4.0)
    assert not any("reported locked" in m for m in messages)
    assert np.any(result.zeta_d[result.t > 1.0, 7] != 0.0)


@pytest.mark.parametrize("back_end", [HqpIK, NullspaceIK])
def test_both_ik_back_ends_remove_a_fixed_joints_column(rng, back_end):
    """The fixed joint gets zeta_d = 0 exactly; the primary task (3 rows, 8 free dofs) is
    still met, to the solvers' feasibility tolerance (1e-6)."""
    system = load_system(CONFIGS / "paper_case_study.yaml")
    ik = back_end(system, [EndEffectorPositionTask((2.0, 0.1, 0.5), 1.0)])
    state = random_state(system, rng, 0.1, 0.3)
    ik.fix_joints([1])
    result = ik.solve(state)
    assert result.zeta_d[7] == 0.0 and ik.fixed_joints == (1,)
    assert result.levels[0].residual <= 1e-6
    ik.fix_joints([])
    assert ik.solve(state).zeta_d[7] != 0.0
