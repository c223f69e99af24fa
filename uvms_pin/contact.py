"""Unilateral, frictionless, compliant contact planes (eq. 11-12).

A plane has a point x_e, a unit normal n pointing into the environment, a stiffness k and
an optional damping c.  With the penetration delta = n^T (x - x_e) of its contact frame,

    f = (k delta + c delta_dot) n   if delta > 0 and that is >= 0,   else f = 0,

which is eq. 11-12 (f = k n n^T (x - x_e)) made unilateral: a plane never pulls.  f is the
force the end-effector exerts on the environment, inertial axes (+z pushes into a floor
in NED); the robot receives -f, i.e. the generalized force -J_pos^T f (eq. 10).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from .config import PlaneConfig
from .errors import ConfigError


class ContactModel:
    """Several planes at once, each acting on a named frame.

    Attributes:
        names: plane names, in order.
        forces: (n_planes, 3) last computed forces f (on the environment), inertial axes.
        penetrations: (n_planes,) last computed penetrations delta [m].
    """

    def __init__(self, planes: Sequence[PlaneConfig], model: pin.Model,
                 frame_ids: Sequence[int]) -> None:
        self.names = [p.name for p in planes]
        if len(set(self.names)) != len(self.names):
            raise ConfigError(f"contacts: plane names must be unique, got {self.names}.")
        self.model = model
        self.points = np.array([p.point for p in planes], dtype=float).reshape(-1, 3)
        normals = np.array([p.normal for p in planes], dtype=float).reshape(-1, 3)
        norms = np.linalg.norm(normals, axis=1)
        for plane, norm in zip(planes, norms, strict=True):
            if not norm > 0:
                raise ConfigError(f"contacts.{plane.name}.normal: expected a non-zero vector.")
            if plane.stiffness <= 0 or plane.damping < 0:
                raise ConfigError(f"contacts.{plane.name}: expected stiffness > 0 and damping "
                                  f">= 0, got {plane.stiffness} and {plane.damping}.")
        self.normals = normals / norms[:, None] if len(planes) else normals
        self.stiffness = np.array([p.stiffness for p in planes], dtype=float)
        self.damping = np.array([p.damping for p in planes], dtype=float)
        self.frame_ids = list(frame_ids)
        self.n = len(planes)
        self.initial_points = self.points.copy()
        # per contact frame, the planes that act on it; plain floats for the hot loop
        self._planes_by_frame = [(fid, [i for i in range(self.n) if self.frame_ids[i] == fid])
                                 for fid in sorted(set(self.frame_ids))]
        self._offsets = [float(n @ p) for n, p in zip(self.normals, self.points, strict=True)]
        self._k = self.stiffness.tolist()
        self._c = self.damping.tolist()
        self._normal_lists = self.normals.tolist()
        self._data: pin.Data | None = None
        self.moves = [(i, p.move_time, np.asarray(p.move_offset, dtype=float))
                      for i, p in enumerate(planes) if p.move_time is not None]
        self.forces = np.zeros((self.n, 3))
        self.penetrations = np.zeros(self.n)

    def total_force(self) -> np.ndarray:
        """Sum of the planes' forces f (inertial axes), a fresh (3,) array."""
        if self.n == 1:
            return self.forces[0].copy()
        return self.forces.sum(axis=0) if self.n else np.zeros(3)

    def set_time(self, t: float) -> None:
        """Apply the planes' scheduled moves (e.g. a floor that steps down at move_time)."""
        for i, when, offset in self.moves:
            self.points[i] = self.initial_points[i] + (offset if t >= when else 0.0)
            self._offsets[i] = float(self.normals[i] @ self.points[i])

    def generalized_force(self, data: pin.Data, v: np.ndarray, out: np.ndarray) -> None:
        """Add -J_pos^T f of every plane in contact to ``out`` (nv,); needs frame placements
        and joint Jacobians in ``data``.  Updates :attr:`forces` and :attr:`penetrations`."""
        if not self.n:
            return
        if data is not self._data:  # live views of the contact frames' positions in data
            self._data = data
            self._positions = [data.oMf[fid].translation for fid, _ in self._planes_by_frame]
            self._generalized = np.zeros(out.shape[0])
        forces, normals, generalized = self.forces, self.normals, self._generalized
        forces[:] = 0.0
        for (fid, planes), position in zip(self._planes_by_frame, self._positions, strict=True):
            x = position.tolist()
            J = None
            for i in planes:
                n = self._normal_lists[i]
                delta = n[0] * x[0] + n[1] * x[1] + n[2] * x[2] - self._offsets[i]  # n^T (x - x_e)
                self.penetrations[i] = delta
                if delta <= 0.0:
                    continue
                if J is None:
                    J = pin.getFrameJacobian(self.model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
                magnitude = self._k[i] * delta
                if self._c[i] > 0.0:
                    magnitude += self._c[i] * float(normals[i] @ (J @ v))
                if magnitude <= 0.0:
                    continue  # a plane never pulls
                f = forces[i]
                np.multiply(normals[i], magnitude, out=f)
                np.matmul(f, J, out=generalized)      # J_pos^T f
                out -= generalized
