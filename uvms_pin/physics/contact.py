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

from ..config.fault_schema import FaultConfig
from ..config.schema import PlaneConfig
from ..errors import ConfigError
from . import contact_kernel
from .pinocchio_views import Stacked


class ContactModel:
    """Several planes at once, each acting on a named frame (read-only after loading).

    Attributes:
        names: plane names, in order.
        n: number of planes.
        normals: (n, 3) unit normals, into the environment.
        points: (n, 3) points x_e of the undeformed planes at t = 0, inertial axes [m].
        stiffness, damping: (n,) k [N/m] and c [N s/m].
        frame_ids: Pinocchio frame each plane acts on.
        moves: (plane index, time [s], offset [m]) of the scheduled jumps: the planes'
            ``move_time`` and a config's ``contact_plane`` ``moved`` faults.
    """

    def __init__(self, planes: Sequence[PlaneConfig], frame_ids: Sequence[int],
                 faults: Sequence[FaultConfig] = ()) -> None:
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
        moves = [(i, float(p.move_time), _frozen(np.asarray(p.move_offset, float)))
                 for i, p in enumerate(planes) if p.move_time is not None]
        for f in faults:            # a config's contact_plane faults: a shift, and back
            if f.component == "contact_plane":
                i, shift = self.names.index(f.name), np.asarray(f.value, float)
                moves.append((i, float(f.start), _frozen(shift.copy())))
                if f.end is not None:
                    moves.append((i, float(f.end), _frozen(-shift)))
        self.moves = tuple(moves)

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
        offsets: (n,) n_i^T x_e,i of each plane now [m] (updated in place).
    """

    def __init__(self, contacts: ContactModel) -> None:
        self.contacts = contacts
        self.offsets = np.zeros(contacts.n)
        self.set_time(0.0)

    @property
    def moves(self) -> bool:
        """Whether a plane has a scheduled move (else :meth:`set_time` is a no-op)."""
        return bool(self.contacts.moves)

    def set_time(self, t: float) -> None:
        """Apply the planes' scheduled moves (e.g. a floor that steps down at move_time)."""
        self.contacts.offsets_at(t, self.offsets)


class ContactEvaluator:
    """Contact forces on one Pinocchio data, kept as its outputs.

    The planes' loop is compiled (:mod:`uvms_pin.physics.contact_kernel`); Pinocchio is
    called only for a frame that a plane penetrates: its Jacobian (with ``generalized``)
    and, for a damped plane, its velocity.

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
        # the contact frames k, the planes that act on each, and whether one of them is damped
        frames = sorted(set(contacts.frame_ids))
        self.frames = tuple(frames)
        self._frame_ids = np.array(frames, dtype=np.int64)
        self._plane_frames = np.array([frames.index(f) for f in contacts.frame_ids],
                                      dtype=np.int64)
        self._planes_by_frame = [np.flatnonzero(self._plane_frames == k)
                                 for k in range(len(frames))]
        self._damped = [bool(np.any(contacts.damping[planes] > 0.0))
                        for planes in self._planes_by_frame]
        self._touching = np.zeros(len(frames), dtype=np.bool_)
        # every frame's origin, a live view of data.oMf (read at the contact frames' rows)
        self._positions = (Stacked(data.oMf, range(len(model.frames)), lambda m: m.translation)
                           if n else None)
        # stand-ins where a frame's velocity or Jacobian is not needed
        self._no_velocity = np.zeros(3)
        self._no_jacobian = np.zeros((6, model.nv))
        self._generalized = np.zeros(model.nv)
        self._warm_up()

    def _warm_up(self) -> None:
        """Compile (or load from numba's cache) the kernels for these arrays now, not in
        the first step; no output is changed."""
        if not self.contacts.n:
            return
        planes = self._planes_by_frame[0][:0]          # no plane: nothing is written
        jacobian = pin.getFrameJacobian(self.model, self.data, self.frames[0],
                                        pin.LOCAL_WORLD_ALIGNED)
        contact_kernel.frame_forces(planes, self.penetrations, self.contacts.normals,
                                    self.contacts.stiffness, self.contacts.damping,
                                    self._no_velocity, jacobian, self.forces,
                                    self._generalized, True)
        delta, touching = self.penetrations.copy(), self._touching.copy()
        contact_kernel.penetrations(self._positions.array, self._frame_ids,
                                    self._plane_frames, self.contacts.normals,
                                    self.state.offsets, delta, self.forces.copy(), touching)

    def evaluate(self, generalized: np.ndarray | None = None) -> None:
        """Forces at the frame placements (and, for damped planes, the frame velocities) in
        :attr:`data`; with ``generalized``, also add -J_pos^T f of each plane to it (needs
        the joint Jacobians in :attr:`data`)."""
        contacts = self.contacts
        if not contacts.n:
            return
        self._positions.refresh()
        if not contact_kernel.penetrations(self._positions.array, self._frame_ids,
                                           self._plane_frames, contacts.normals,
                                           self.state.offsets, self.penetrations,
                                           self.forces, self._touching):
            return
        model, data, add = self.model, self.data, generalized is not None
        for k, fid in enumerate(self.frames):
            if not self._touching[k]:
                continue
            velocity = (pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED).linear
                        if self._damped[k] else self._no_velocity)
            jacobian = (pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
                        if add else self._no_jacobian)
            contact_kernel.frame_forces(self._planes_by_frame[k], self.penetrations,
                                        contacts.normals, contacts.stiffness,
                                        contacts.damping, velocity, jacobian, self.forces,
                                        generalized if add else self._generalized, add)


def _frozen(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array
