"""Position tasks: a frame, the end effector (the paper's primary task x_p) and the vehicle."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import ConfigError
from ..frame_cache import Kinematics
from .task import Task
from .task_params import Axes, Matrix3, PerAxis, Vec3, finite_vector
from .task_registry import register_task


@register_task("frame_position")
class FramePositionTask(Task):
    """Position of a frame in the inertial frame (eta_ee1 for the end effector, eq. 5).

    Jacobian: the linear rows of the frame Jacobian (J_pos of eq. 5 for the end effector).
    Optionally the rows are expressed in a task frame with axes ``rotation`` (columns are
    the task axes in inertial coordinates), e.g. so that one axis is the contact normal.

    Args:
        frame: frame name or id (default: the system's end effector at first use).
        target: x_d [m], inertial, shape (3,).
        gain: Lambda_p [1/s].
        axes: selection (``"x"``, ``"y"``, ``"z"`` or indices), the H matrix of eq. 31.
        rotation: optional 3 x 3 task-frame rotation (orthonormal).
    """

    labels = ("x", "y", "z")

    @dataclass(frozen=True)
    class Params:
        frame: int | str | None = None       # frame name or id; None: the end effector
        target: Vec3 = (0.0, 0.0, 0.0)       # x_d [m], inertial (or task axes)
        gain: PerAxis = 1.0                  # Lambda [1/s], scalar or per axis
        axes: Axes | None = None             # rows kept (H of eq. 31); None: all
        rotation: Matrix3 | None = None      # task-frame axes (columns), inertial
        name: str | None = None              # label in results

    def __init__(self, frame: str | int | None = None, target: Any = (0.0, 0.0, 0.0),
                 gain: Any = 1.0, *, axes: Sequence[int | str] | None = None,
                 rotation: Any = None, name: str | None = None) -> None:
        super().__init__(3, gain, axes=axes, name=name or "position")
        self.frame = frame
        self.target = finite_vector("position target", target, 3)
        self.rotation: np.ndarray | None = None
        if rotation is not None:
            R = np.asarray(rotation, dtype=float)
            if R.shape != (3, 3) or not np.allclose(R.T @ R, np.eye(3), atol=1e-9):
                raise ConfigError("rotation must be an orthonormal 3 x 3 matrix.")
            self.rotation = R

    def set_target(self, position: Any, velocity: Any = None) -> None:
        """Set x_d and optionally x_dot_d (inertial axes, or task axes with ``rotation``)."""
        self.target = finite_vector("position target", position, 3)
        if velocity is not None:
            self.set_feedforward(velocity)

    def set_hybrid_selection(self, motion_axes: Sequence[bool],
                             approach_velocity: Any = 0.0) -> None:
        """Eq. 31: H = diag(motion_axes); force axes get the velocity x_l instead.

        Args:
            motion_axes: per axis, True for a motion direction (H_ii = 1), False for a force
                direction (H_ii = 0).
            approach_velocity: x_l, a scalar or one value per axis (only force axes used);
                out of contact the safe impact velocity, in contact 0.
        """
        h = [bool(v) for v in motion_axes]
        if len(h) != 3:
            raise ConfigError("motion_axes needs 3 entries (x, y, z).")
        xl = np.broadcast_to(np.asarray(approach_velocity, dtype=float), (3,))
        self.set_velocity_override([None if h[i] else float(xl[i]) for i in range(3)])

    def _fid(self, kin: Kinematics) -> int:
        if self.frame is None:
            return int(kin.system.end_effector_frame)
        return kin.frame_id(self.frame)

    def position(self, kin: Kinematics) -> np.ndarray:
        """Actual frame position (task axes when ``rotation`` is set)."""
        p = kin.frame_placement(self._fid(kin)).translation
        return p if self.rotation is None else self.rotation.T @ p

    def compute_error(self, kin: Kinematics) -> np.ndarray:
        return self.target - self.position(kin)

    def compute_jacobian(self, kin: Kinematics) -> np.ndarray:
        J = kin.frame_jacobian(self._fid(kin))[:3]
        return J if self.rotation is None else self.rotation.T @ J

    def fill_rows(self, kin: Kinematics, A: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                  ref: np.ndarray, act: np.ndarray) -> None:
        """The base class's rows, written straight into the buffers for a task in inertial
        axes on all three rows (the primary task of the case study)."""
        if self.rotation is not None or self._sel is not None:
            super().fill_rows(kin, A, lower, upper, ref, act)
            return
        fid = self._fid(kin)
        A[:] = kin.frame_jacobian(fid)[:3]
        np.subtract(self.target, kin.frame_translation(fid), out=ref)    # x_d - x
        ref *= self.gain                                                 # Lambda (x_d - x)
        if not self._plain:
            ref += self.feedforward
            if self._has_override:
                np.copyto(ref, self._override, where=self._override_axes)


@register_task("end_effector_position")
class EndEffectorPositionTask(FramePositionTask):
    """The primary task of the paper, x_p = eta_ee1 (Section 3.3), J_p = J_pos (eq. 5).

    Its bracket of eq. 15 is x_dot_d + Lambda_p (x_d - x); eq. 31 selects its axes
    (:meth:`set_hybrid_selection`), eq. 32 solves it by the arm alone
    (``manipulator_primary=True`` of the solvers).
    """

    @dataclass(frozen=True)
    class Params:
        target: Vec3 = (0.0, 0.0, 0.0)       # x_d [m] (ControlLoop: control.mission.position)
        gain: PerAxis = 1.0                  # Lambda_p [1/s], scalar or per axis
        axes: Axes | None = None             # rows kept (H of eq. 31); None: all
        rotation: Matrix3 | None = None      # task-frame axes (columns), inertial
        name: str | None = None              # label in results

    def __init__(self, target: Any = (0.0, 0.0, 0.0), gain: Any = 1.0, *,
                 axes: Sequence[int | str] | None = None, rotation: Any = None,
                 name: str | None = None) -> None:
        super().__init__(None, target, gain, axes=axes, rotation=rotation,
                         name=name or "end_effector_position")


@register_task("vehicle_position")
class VehiclePositionTask(Task):
    """Vehicle position eta_1 (inertial); Jacobian [R_B^I 0 0] since eta1_dot = R nu_1."""

    labels = ("x", "y", "z")

    @dataclass(frozen=True)
    class Params:
        target: Vec3 = (0.0, 0.0, 0.0)       # eta_1,d [m], inertial
        gain: PerAxis = 1.0                  # [1/s], scalar or per axis
        axes: Axes | None = None             # rows kept; None: all
        name: str | None = None              # label in results

    def __init__(self, target: Any = (0.0, 0.0, 0.0), gain: Any = 1.0, *,
                 axes: Sequence[int | str] | None = None, name: str | None = None) -> None:
        super().__init__(3, gain, axes=axes, name=name or "vehicle_position")
        self.target = finite_vector("vehicle position target", target, 3)

    def set_target(self, position: Any, velocity: Any = None) -> None:
        """Set eta_1,d and optionally its rate (inertial axes)."""
        self.target = finite_vector("vehicle position target", position, 3)
        if velocity is not None:
            self.set_feedforward(velocity)

    def compute_error(self, kin: Kinematics) -> np.ndarray:
        return self.target - kin.q_pin[:3]

    def compute_jacobian(self, kin: Kinematics) -> np.ndarray:
        J = np.zeros((3, kin.nv))
        J[:, :3] = kin.vehicle_rotation()
        return J
