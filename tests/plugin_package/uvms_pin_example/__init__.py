"""A package that adds a force scheme and a motion controller to uvms_pin, written only
from the docs (now docs/plugins.md, "Loading a plugin": an installed package).

It is found through its entry points (``uvms_pin_example-0.1.dist-info/entry_points.txt``,
what ``pip install`` would write from a ``[project.entry-points]`` table); the tests put
this folder on ``sys.path`` instead of installing it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from uvms_pin.control import ForceOutput, ForceScheme, MotionController


class ForcePI(ForceScheme):
    """A PI on the force error that corrects the velocity reference (like scheme 2):
    zeta_F = k_dim J_pos^T (k_p f~ + k_i int f~); +J_pos^T f compensates the contact."""

    @dataclass(frozen=True)
    class Params:
        k_p: float = 4.0e-4          # [m/s per N]
        k_i: float = 4.8e-4          # [m/s per N s]
        k_dim: float = 1.0
        contact_threshold: float = 1.0   # [N] along f_d

    def __init__(self, system, params=None) -> None:
        super().__init__(system, params)
        self.integral = np.zeros(3)
        self.in_contact = False

    def reset(self, state) -> None:
        self.integral[:] = 0.0
        self.in_contact = False

    def compute(self, measurement, J_pos, x_dot, f_desired, dt) -> ForceOutput:
        p = self.params
        norm = float(np.linalg.norm(f_desired))
        along = float(measurement.force @ f_desired) / norm if norm > 0 else 0.0
        self.in_contact = along > p.contact_threshold
        error = f_desired - measurement.force
        if self.in_contact:
            self.integral += error * dt
        else:
            self.integral[:] = 0.0
        u = p.k_p * error + p.k_i * self.integral
        return ForceOutput(tau_F=J_pos.T @ measurement.force, zeta_F=p.k_dim * (J_pos.T @ u),
                           in_contact=self.in_contact)

    def telemetry(self) -> dict[str, np.ndarray]:
        return {"integral": self.integral}


class JointPD(MotionController):
    """tau^M = K_p (q_r (-) q) + K_d (zeta_r - zeta) + g(q, R): a PD on every dof with the
    true restoring forces compensated."""

    @dataclass(frozen=True)
    class Params:
        k_p: tuple[float, float] = (2000.0, 500.0)   # vehicle [N/m], joints [N m/rad]
        k_d: tuple[float, float] = (1500.0, 200.0)   # vehicle [N s/m], joints [N m s/rad]

    def __init__(self, system, params=None) -> None:
        super().__init__(system, params)
        n = system.n_joints
        self.K_p = np.array([self.params.k_p[0]] * 6 + [self.params.k_p[1]] * n)
        self.K_d = np.array([self.params.k_d[0]] * 6 + [self.params.k_d[1]] * n)

    def compute(self, measurement, reference, dt) -> np.ndarray:
        from uvms_pin.physics.state import State

        error = pin.difference(self.system.model, measurement.q_pin, reference.q_pin_r)
        state = State(measurement.q_pin, measurement.v, measurement.t)
        return (self.K_p * error + self.K_d * (reference.zeta_r - measurement.v)
                + self.system.restoring_forces(state))
