"""Locked joints: a joint that seizes during a run stops and holds its angle.

A config's ``locked`` joint fault (:mod:`uvms_pin.config.fault_schema`) adds, from its
start to its end, the constraint qdot_j = 0 on the locked joints L (S zeta = 0, S the rows
of the identity for L).  The dynamics M zeta_dot = rhs (eq. 9) then gains the brake's
torque S^T lambda, which Gauss's principle of least constraint fixes:

    zeta_dot = a_0 + M^-1 S^T lambda,  lambda = -(S M^-1 S^T)^-1 S a_0,  a_0 = M^-1 rhs,

so that S zeta_dot = 0 and the other dofs move as the locked joint's reaction drives them
(Featherstone, *Rigid Body Dynamics Algorithms*, 2008, Sec. 8.1; Siciliano and Khatib,
eds., *Springer Handbook of Robotics*, 2016, Sec. 3.6).  When a lock engages, the joint
stops at once: the impulse S^T Lambda of a plastic impact with
Lambda = -(S M^-1 S^T)^-1 S zeta takes its rate to zero and changes the others' by
M^-1 S^T Lambda, conserving the system's generalized momentum in every direction the
lock leaves free.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from ..config.fault_schema import FaultConfig


class JointLocks:
    """The ``locked`` joint faults of one run.

    Args:
        faults: the config's fault events (those that lock no joint are not read).
        joint_names: the model's joints, q_1..q_n.

    Attributes:
        locked: (n,): 1.0 for each joint locked now (the recorded ``joint_locked``).
        dofs: the locked joints' indices in zeta (6 + j), in order.
    """

    def __init__(self, faults: Sequence[FaultConfig], joint_names: Sequence[str]) -> None:
        index = {name: j for j, name in enumerate(joint_names)}
        self.events = tuple((index[f.name], float(f.start), f.stop)
                            for f in faults if f.component == "joint" and f.kind == "locked")
        self.locked = np.zeros(len(joint_names))
        self.reset()

    def __bool__(self) -> bool:
        return bool(self.events)

    def reset(self) -> None:
        self.locked[:] = 0.0
        self.dofs: tuple[int, ...] = ()
        self.joints: tuple[int, ...] = ()

    def update(self, t: float) -> bool:
        """Make the locks of the events active at t the locks now; True when that changed
        which joints are locked."""
        joints = tuple(sorted({j for j, start, end in self.events if start <= t < end}))
        if joints == self.joints:
            return False
        self.joints = joints
        self.dofs = tuple(6 + j for j in joints)
        self.locked[:] = 0.0
        self.locked[list(joints)] = 1.0
        return True

    def project(self, x: np.ndarray, solve_mass: Callable[[np.ndarray], np.ndarray]) -> None:
        """Turn x = M^-1 rhs, in place, into the locked system's M^-1 rhs + M^-1 S^T lambda,
        whose locked entries are 0 (module docstring); ``solve_mass`` is M^-1 at the same q."""
        dofs = list(self.dofs)
        W = self._mass_inverse_columns(solve_mass, x.size)     # M^-1 S^T
        x += W @ np.linalg.solve(W[dofs], -x[dofs])
        x[dofs] = 0.0                                             # exactly, not to round-off

    def stop(self, v: np.ndarray, mass_matrix: np.ndarray) -> np.ndarray:
        """The velocity just after the locks engage: v + M^-1 S^T Lambda, with the locked
        rates 0 (the plastic impact of the module docstring); a new array."""
        dofs = list(self.dofs)
        selection = np.zeros((v.size, len(dofs)))
        selection[dofs, range(len(dofs))] = 1.0
        W = np.linalg.solve(mass_matrix, selection)             # M^-1 S^T
        out = v + W @ np.linalg.solve(W[dofs], -v[dofs])
        out[dofs] = 0.0
        return out

    def _mass_inverse_columns(self, solve_mass: Callable[[np.ndarray], np.ndarray],
                              nv: int) -> np.ndarray:
        columns = []
        unit = np.zeros(nv)
        for d in self.dofs:
            unit[d] = 1.0
            columns.append(solve_mass(unit))
            unit[d] = 0.0
        return np.column_stack(columns)
