"""The kinematics cache shared by every task of one IK solve (pink's ``Configuration``).

:class:`Kinematics` calls Pinocchio's ``computeJointJacobians`` once per state; frame
Jacobians, placements and the vehicle's Euler angles are then read on demand and cached
until the next :meth:`Kinematics.update`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..errors import ConfigError, ModelError, SingularityError, StateError, close_matches
from ..physics import kinematics as kin_mod

if TYPE_CHECKING:
    from ..physics.state import State
    from ..sim.system import System

_LWA = pin.LOCAL_WORLD_ALIGNED


class Kinematics:
    """Kinematic quantities of one state, computed once and shared by every task.

    :meth:`update` calls ``pinocchio.computeJointJacobians`` (which also runs the forward
    kinematics); frame Jacobians (``getFrameJacobian``, LOCAL_WORLD_ALIGNED: linear and
    angular velocity in inertial axes) and placements are then read on demand and cached
    until the next update.

    Attributes:
        system: the :class:`~uvms_pin.System`.
        model, data: Pinocchio model and a data owned by this cache.
        nv: 6 + n.
        q_pin: configuration of the last update (read-only view).
    """

    def __init__(self, system: System) -> None:
        self.system = system
        self.model = system.model
        self.data = self.model.createData()
        self.nv = int(self.model.nv)
        self.n_joints = self.nv - 6
        self.q_pin = np.zeros(self.model.nq)
        self._jac: dict[int, np.ndarray] = {}
        self._placements: dict[int, pin.SE3] = {}
        self._translations: dict[int, np.ndarray] = {}   # live views, made once per frame
        self._frame_ids: dict[str, int] = {}
        self._rpy: tuple[float, float, float] | None = None
        self._state: State | None = None
        self._euler_J = np.zeros((3, self.nv))
        self._euler_J[0, 3] = 1.0                   # the constant entries of J_k,o^-1

    def update(self, state: State) -> Kinematics:
        """Recompute for ``state`` (a :class:`~uvms_pin.State`); nothing to do when it is the
        state of the last update and its arrays are read only, so that it cannot have
        changed since (the control loop shares one instant's kinematics this way between its
        end-effector Jacobian and the IK).

        Raises:
            StateError: wrong size or a non-finite entry in q_pin or v.
        """
        if state is self._state and not (state.q_pin.flags.writeable
                                         or state.v.flags.writeable):
            return self
        q = state.q_pin
        if q.shape[0] != self.model.nq or state.v.shape[0] != self.nv:
            raise StateError(f"state has q_pin={q.shape[0]}, v={state.v.shape[0]}; this system "
                             f"expects {self.model.nq} and {self.nv}.")
        v = state.v
        if not math.isfinite(float(q @ q) + float(v @ v)):  # one cheap test; details if bad
            kin_mod.check_finite("q_pin", q)
            kin_mod.check_finite("v (zeta)", v)
        pin.computeJointJacobians(self.model, self.data, q)
        self.q_pin = q
        self._jac.clear()
        self._placements.clear()
        self._rpy = None
        self._state = state
        return self

    # ---------------------------------------------------------------- frames
    def frame_id(self, frame: str | int) -> int:
        """Pinocchio frame id of a frame name (cached) or id.

        Raises:
            ModelError: no such frame.
        """
        if isinstance(frame, (int, np.integer)):
            if not 0 <= int(frame) < len(self.model.frames):
                raise ModelError(f"frame id {frame} is out of range [0, "
                                 f"{len(self.model.frames)}).")
            return int(frame)
        fid = self._frame_ids.get(frame)
        if fid is None:
            fid = self._frame_ids[frame] = self.system.uvms.frame_id(frame)
        return fid

    def frame_jacobian(self, fid: int) -> np.ndarray:
        """6 x nv Jacobian of frame ``fid``, inertial axes: [v; omega] = J zeta (cached)."""
        J = self._jac.get(fid)
        if J is None:
            J = self._jac[fid] = pin.getFrameJacobian(self.model, self.data, fid, _LWA)
        return J

    def frame_translation(self, fid: int) -> np.ndarray:
        """Position of frame ``fid`` in the inertial frame, (3,): a live view into this
        cache's data (valid until the next :meth:`update`; read it, do not modify it)."""
        if fid not in self._jac:
            self.frame_jacobian(fid)  # also updates data.oMf[fid]
        view = self._translations.get(fid)
        if view is None:
            view = self._translations[fid] = self.data.oMf[fid].translation
        return view

    def frame_placement(self, fid: int) -> pin.SE3:
        """Placement of frame ``fid`` in the inertial frame (cached until the next
        :meth:`update`: shared by every task, so read it, do not modify it)."""
        placement = self._placements.get(fid)
        if placement is None:
            if fid not in self._jac:
                self.frame_jacobian(fid)  # also updates data.oMf[fid]
            placement = self._placements[fid] = self.data.oMf[fid]
        return placement

    # ---------------------------------------------------------------- vehicle
    @property
    def rpy(self) -> tuple[float, float, float]:
        """Vehicle ZYX Euler angles (phi, theta, psi) from the quaternion of q_pin."""
        if self._rpy is None:
            x, y, z, w = self.q_pin[3:7].tolist()
            r20 = 2.0 * (x * z - w * y)
            phi = math.atan2(2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y))
            theta = -math.asin(max(-1.0, min(1.0, r20)))
            psi = math.atan2(2.0 * (x * y + w * z), 1.0 - 2.0 * (y * y + z * z))
            self._rpy = (phi, theta, psi)
        return self._rpy

    def vehicle_rotation(self) -> np.ndarray:
        """R_B^I of the vehicle."""
        return self.data.oMi[1].rotation

    def euler_jacobian(self) -> np.ndarray:
        """d(eta_2)/d(zeta) = [0 | J_k,o^-1 | 0], 3 x nv (inverse of eq. 2; cached until the
        next update).

        Raises:
            SingularityError: pitch at +-90 deg.
        """
        J = self._jac.get(-1)
        if J is None:
            phi, theta, _ = self.rpy
            ct = math.cos(theta)
            if abs(ct) < kin_mod.EULER_SINGULARITY_TOL:
                raise SingularityError(f"vehicle pitch {math.degrees(theta):.6f} deg is at the "
                                       "Euler singularity (+-90 deg): Euler-angle tasks are "
                                       "undefined there.")
            sp, cp, tt = math.sin(phi), math.cos(phi), math.tan(theta)
            J = self._euler_J          # one buffer: its vehicle-angular block changes
            J[0, 4], J[0, 5] = sp * tt, cp * tt      # [1, sp tt, cp tt]
            J[1, 4], J[1, 5] = cp, -sp               # [0, cp, -sp]
            J[2, 4], J[2, 5] = sp / ct, cp / ct      # [0, sp / ct, cp / ct]
            self._jac[-1] = J
        return J

    # ---------------------------------------------------------------- joints
    def joint_index(self, joint: str | int) -> int:
        """Index into q (0-based: the paper's q_2 is 1) of a joint name or index.

        Raises:
            ConfigError: unknown joint or index out of range.
        """
        n = self.n_joints
        if isinstance(joint, (int, np.integer)):
            if not 0 <= int(joint) < n:
                raise ConfigError(f"joint index {joint} is out of range [0, {n}) (0-based: the "
                                  "paper's q_2 is index 1).")
            return int(joint)
        names = list(self.system.uvms.joint_names)
        if joint not in names:
            raise ConfigError(f"joint '{joint}' is not a manipulator joint; joints are {names}."
                              f"{close_matches(joint, names)}")
        return names.index(joint)
