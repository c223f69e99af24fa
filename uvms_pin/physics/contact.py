"""Unilateral, frictionless, compliant contact planes (eq. 11-12).

A plane has a point x_e, a unit normal n pointing into the environment, a stiffness k and
an optional damping c.  With the penetration delta = n^T (x - x_e) of its contact frame,

    f = (k delta + c delta_dot) n   if delta > 0 and that is >= 0,   else f = 0,

which is eq. 11-12 (f = k n n^T (x - x_e)) made unilateral: a plane never pulls.  f is the
force the end-effector exerts on the environment, inertial axes (+z pushes into a floor
in NED); the robot receives -f, i.e. the generalized force -J_pos^T f (eq. 10).

Model/Data split: :class:`ContactModel` (the planes, fixed after loading) belongs to the
System; :class:`ContactState` (where the planes are now: a floor may step down) belongs
to one run; :class:`ContactEvaluator` computes the forces on one Pinocchio data and keeps
them as its output.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..config.schema import PlaneConfig
from ..errors import ConfigError


class ContactModel:
    """Several planes at once, each acting on a named frame (read-only after loading).

    Attributes:
        names: plane names, in order.
        n: number of planes.
        normals: (n, 3) unit normals, into the environment.
        points: (n, 3) points x_e of the undeformed planes at t = 0, inertial axes [m].
        stiffness, damping: (n,) k [N/m] and c [N s/m].
        frame_ids: Pinocchio frame each plane acts on.
        moves: (plane index, time [s], offset [m]) of the scheduled jumps.
    """

    def __init__(self, planes: Sequence[PlaneConfig], frame_ids: Sequence[int]) -> None:
        self.names = tuple(p.name for p in planes)
        if len(set(self.names)) != len(self.names):
            raise ConfigError(f"contacts: plane names must be unique, got {list(self.names)}.")
        points = np.array([p.point for p in planes], dtype=float).reshape(-1, 3)
        normals = np.array([p.normal for p in planes], dtype=float).reshape(-1, 3)
        norms = np.linalg.norm(normals, axis=1)
        for plane, norm in zip(planes, norms, strict=True):
            if not norm > 0:
                raise ConfigError(f"contacts.{plane.name}.normal: expected a non-zero vector.")
            if plane.stiffness <= 0 or plane.damping < 0:
                raise ConfigError(f"contacts.{plane.name}: expected stiffness > 0 and damping "
                                  f">= 0, got {plane.stiffness} and {plane.damping}.")
        self.n = len(planes)
        self.normals = _frozen(normals / norms[:, None] if self.n else normals)
        self.points = _frozen(points)
        self.stiffness = _frozen(np.array([p.stiffness for p in planes], dtype=float))
        self.damping = _frozen(np.array([p.damping for p in planes], dtype=float))
        self.frame_ids = tuple(int(f) for f in frame_ids)
        self.moves = tuple((i, float(p.move_time), _frozen(np.asarray(p.move_offset, float)))
                           for i, p in enumerate(planes) if p.move_time is not None)

    def offsets_at(self, t: float, out: np.ndarray) -> None:
        """n_i^T x_e,i(t) of every plane into ``out`` (n,), its scheduled moves applied."""
        for i in range(self.n):
            point = self.points[i]
            for plane, when, offset in self.moves:
                if plane == i and t >= when:
                    point = point + offset
            out[i] = float(self.normals[i] @ point)

    def new_state(self) -> ContactState:
        """Where the planes are at t = 0, for one run."""
        return ContactState(self)


class ContactState:
    """Where the planes are now, for one run (planes with a scheduled move change).

    Attributes:
        offsets: (n,) n_i^T x_e,i of each plane now [m].
        offset_list: the same as Python floats (the contact loop runs on scalars).
    """

    def __init__(self, contacts: ContactModel) -> None:
        self.contacts = contacts
        self.offsets = np.zeros(contacts.n)
        self.offset_list: list[float] = []
        self.set_time(0.0)

    @property
    def moves(self) -> bool:
        """Whether a plane has a scheduled move (else :meth:`set_time` is a no-op)."""
        return bool(self.contacts.moves)

    def set_time(self, t: float) -> None:
        """Apply the planes' scheduled moves (e.g. a floor that steps down at move_time)."""
        self.contacts.offsets_at(t, self.offsets)
        self.offset_list = self.offsets.tolist()


class ContactEvaluator:
    """Contact forces on one Pinocchio data, kept as its outputs.

    Attributes:
        forces: (n_planes, 3) forces f (on the environment) of the last evaluation,
            inertial axes [N].
        penetrations: (n_planes,) penetrations delta of the last evaluation [m].
    """

    def __init__(self, contacts: ContactModel, model: pin.Model, data: pin.Data,
                 state: ContactState) -> None:
        self.contacts = contacts
        self.model = model
        self.data = data
        self.state = state
        n = contacts.n
        self.forces = np.zeros((n, 3))
        self.penetrations = np.zeros(n)
        # per contact frame, the planes that act on it, and a live view of its position
        frames = sorted(set(contacts.frame_ids))
        self.frames = tuple(frames)
        self._planes_by_frame = [[i for i in range(n) if contacts.frame_ids[i] == fid]
                                 for fid in frames]
        self._positions = [data.oMf[fid].translation for fid in frames]
        # plain floats: the loop below runs on Python scalars
        self._k = contacts.stiffness.tolist()
        self._c = contacts.damping.tolist()
        self._normal_lists = contacts.normals.tolist()
        self._generalized = np.zeros(self.model.nv)

    def evaluate(self, generalized: np.ndarray | None = None) -> None:
        """Forces at the frame placements (and, for damped planes, the frame velocities) in
        :attr:`data`; with ``generalized``, also add -J_pos^T f of each plane to it (needs
        the joint Jacobians in :attr:`data`)."""
        contacts = self.contacts
        if not contacts.n:
            return
        forces, normals, offsets = self.forces, contacts.normals, self.state.offset_list
        forces[:] = 0.0
        for fid, planes, position in zip(self.frames, self._planes_by_frame, self._positions,
                                         strict=True):
            x = position.tolist()
            velocity = J = None
            for i in planes:
                n = self._normal_lists[i]
                delta = n[0] * x[0] + n[1] * x[1] + n[2] * x[2] - offsets[i]  # n^T (x - x_e)
                self.penetrations[i] = delta
                if delta <= 0.0:
                    continue
                magnitude = self._k[i] * delta
                if self._c[i] > 0.0:
                    if velocity is None:
                        velocity = pin.getFrameVelocity(self.model, self.data, fid,
                                                        pin.LOCAL_WORLD_ALIGNED).linear
                    magnitude += self._c[i] * float(normals[i] @ velocity)
                if magnitude <= 0.0:
                    continue  # a plane never pulls
                f = forces[i]
                np.multiply(normals[i], magnitude, out=f)
                if generalized is not None:
                    if J is None:
                        J = pin.getFrameJacobian(self.model, self.data, fid,
                                                 pin.LOCAL_WORLD_ALIGNED)[:3]
                    np.matmul(f, J, out=self._generalized)      # J_pos^T f
                    generalized -= self._generalized


def _frozen(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array
