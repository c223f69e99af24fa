"""Forward dynamics of the UVMS (eq. 6, 9, 10) on Pinocchio's C++ algorithms.

    M(q) zeta_dot + C(q, zeta) zeta + D(q, zeta) zeta + g(q, R) = tau + J_pos^T f_tip

* M(q) = crba(q) + sum_b J_b^T M_A,b J_b: rigid body plus added mass, folded in (J_b is
  the body's Jacobian in its link frame, Ad(fMi) J_i from its joint i's, so the sum is
  J^T (X^T blockdiag(M_A,b) X) J over the joints' Jacobians J, with a constant middle).
  The added-mass pattern lies inside the tree's sparsity pattern, so Pinocchio's sparse
  Cholesky factorises the sum.
* C zeta + D zeta + g = rnea(q, zeta, 0, fext) with, per body, the hydrodynamic wrench
  (buoyancy, -C_A nu_r, damping, and -M_A (Jdot_b zeta + current term)) in ``fext``,
  expressed in the parent joint's frame as Pinocchio expects.
* Contact planes add -J_pos^T f (eq. 10, f exerted on the environment).
* With the free surface on (:class:`~uvms_pin.physics.free_surface.FreeSurface`), body b's
  hydrodynamic wrench and its added mass in M are multiplied by its submerged fraction f_b
  at the evaluated q; nothing is computed while the vehicle is deep enough that every body
  is fully submerged (one scalar comparison).

:class:`DynamicsModel` holds the constants (the stacked transforms, the folded added mass,
the hydrodynamic map), built once per System and shared read only.  :class:`Dynamics` is
an evaluation workspace on them: it owns its Pinocchio data and every scratch array, so
one evaluation allocates only what Pinocchio's Python bindings return.  Nothing one
evaluation leaves in it is an input of the next, except where a method says so
(:meth:`Dynamics.solve_mass`).  Whoever evaluates with it owns it: a Simulator's
integrator has one of its own (see :mod:`uvms_pin.sim.run_data`).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .contact import ContactEvaluator, ContactModel, ContactState
from .free_surface import FreeSurface
from .hydrodynamics import HydroData, HydroModel, buoyancy_levers, hydro_wrenches
from .pinocchio_views import Stacked


class DynamicsModel:
    """The constants of a UVMS's dynamics (eq. 9-10), built once per System (the model side
    of the Model/Data split, as Pinocchio's and crocoddyl's); read only once built, so any
    number of :class:`Dynamics` data, in any threads, share it (:meth:`create_data`).

    Args:
        model: the Pinocchio model (NED, free-flyer root). It is copied, so the weight
            switch can zero gravity without touching the caller's model.
        hydro: stacked hydrodynamic parameters.
        contacts: contact planes.
        tip_frame: the end-effector frame, on which :meth:`Dynamics.evaluate`'s
            ``tip_force`` acts.

    Attributes:
        MA_blk: blockdiag(M_A,b) (6 nb, 6 nb).
        X_motion: motion transforms joint frame -> link frame, stacked (6 nb, 6 nj); None
            when every body is its joint's frame.
        X_dual: force transforms link frame -> joint frame, stacked (6 nj, 6 nb).
        MA_joints: X^T blockdiag(M_A,b) X, the added mass folded onto the joints (6 nj, 6 nj).
        buoyancy_lever: each body's buoyancy lever (nb, 6, 3) (:func:`buoyancy_levers`).
        surface: the free surface (None when off).
    """

    def __init__(self, model: pin.Model, hydro: HydroModel, contacts: ContactModel,
                 tip_frame: int | None = None) -> None:
        self.model = pin.Model(model)
        if not hydro.terms.weight:
            self.model.gravity = pin.Motion.Zero()
        self.hydro = hydro
        self.contacts = contacts
        self.tip_frame = tip_frame
        nv, nb = self.model.nv, hydro.nb
        self.nv, self.nb = nv, nb
        self.buoyancy_lever = buoyancy_levers(hydro)
        _read_only(self.buoyancy_lever)
        self.fold_added_mass = bool(hydro.terms.added_mass and nb)
        MA_blk = np.zeros((6 * nb, 6 * nb))
        for b in range(nb):
            MA_blk[6 * b:6 * b + 6, 6 * b:6 * b + 6] = hydro.M_A[b]
        self.free_flyer = next(j for j in range(1, self.model.njoints)
                               if self.model.joints[j].shortname() == "JointModelFreeFlyer")
        self.frame_ids = [int(f) for f in hydro.frame_ids]
        self.parent_joints = np.array([self.model.frames[f].parentJoint for f in self.frame_ids],
                                      dtype=int)
        # the joints that carry bodies (several bodies may share one, e.g. locked links)
        self.used_joints = sorted(set(self.parent_joints.tolist()))
        nj = len(self.used_joints)
        X_motion = np.zeros((6 * nb, 6 * nj))
        X_dual = np.zeros((6 * nj, 6 * nb))
        for b, f in enumerate(self.frame_ids):
            row = self.used_joints.index(self.parent_joints[b])
            placement = self.model.frames[f].placement
            X_motion[6 * b:6 * b + 6, 6 * row:6 * row + 6] = placement.inverse().toActionMatrix()
            X_dual[6 * row:6 * row + 6, 6 * b:6 * b + 6] = placement.toDualActionMatrix()
        # bodies that are their joints' frames, one per joint, need no transform: X = None
        bodies_are_joints = (self.parent_joints.tolist() == self.used_joints and
                             np.array_equal(X_motion, np.eye(6 * nb)))
        self.X_motion = None if bodies_are_joints else X_motion
        self.MA_blk, self.X_dual = MA_blk, X_dual
        # J_b = X_b J_i, so sum_b J_b^T M_A,b J_b = J^T (X^T blockdiag(M_A,b) X) J: the added
        # mass folded onto the joints once, a constant (6 nj, 6 nj)
        self.MA_joints = self.on_joints(MA_blk)
        # the free flyer's LOCAL Jacobian is constant, [I_6 0]; the others', per joint
        self.free_flyer_rows = [row for row, j in enumerate(self.used_joints)
                                if j == self.free_flyer]
        self.jacobian_rows = [(row, j) for row, j in enumerate(self.used_joints)
                              if j != self.free_flyer]
        self.surface = FreeSurface(self.model, hydro) if hydro.free_surface and nb else None
        _read_only(MA_blk, X_dual, self.MA_joints, *(() if self.X_motion is None
                                                       else (self.X_motion,)))

    def on_joints(self, MA: np.ndarray) -> np.ndarray:
        """X^T MA X: a block-diagonal body added mass (6 nb, 6 nb) folded onto the joints."""
        return MA if self.X_motion is None else self.X_motion.T @ MA @ self.X_motion

    def create_data(self, contact_state: ContactState | None = None) -> Dynamics:
        """A new evaluation workspace (Pinocchio data, views, buffers) on these constants;
        the planes where ``contact_state`` says (default: as at t = 0)."""
        return Dynamics.from_model(self, contact_state)


def _read_only(*arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    for a in arrays:
        a.flags.writeable = False
    return arrays


class Dynamics:
    """Evaluation of M, the bias forces and zeta_dot for one UVMS: the data side of the
    Model/Data split, on a :class:`DynamicsModel`'s constants.

    ``Dynamics(model, hydro, contacts, contact_state, tip_frame)`` builds its own
    :class:`DynamicsModel`; :meth:`DynamicsModel.create_data` shares one.

    Attributes:
        dmodel: the constants it evaluates with.
        contact: the contact forces and penetrations of the last evaluation.
    """

    def __init__(self, model: pin.Model, hydro: HydroModel, contacts: ContactModel,
                 contact_state: ContactState | None = None,
                 tip_frame: int | None = None) -> None:
        self._init_data(DynamicsModel(model, hydro, contacts, tip_frame), contact_state)

    @classmethod
    def from_model(cls, dmodel: DynamicsModel,
                   contact_state: ContactState | None = None) -> Dynamics:
        """A workspace on ``dmodel``'s constants (see :meth:`DynamicsModel.create_data`)."""
        self = cls.__new__(cls)
        self._init_data(dmodel, contact_state)
        return self

    def _init_data(self, dm: DynamicsModel, contact_state: ContactState | None) -> None:
        self.dmodel = dm
        self.model = dm.model
        self.data = self.model.createData()
        self.hydro = hydro = dm.hydro
        self.contacts = dm.contacts
        self.contact = ContactEvaluator(dm.contacts, self.model, self.data,
                                        contact_state or dm.contacts.new_state())
        self.tip_frame = dm.tip_frame
        nv, nb = dm.nv, dm.nb
        self.nv = nv
        self.zero_nv = np.zeros(nv)
        self.hdata = HydroData(hydro, dm.buoyancy_lever)
        self._fold_added_mass = dm.fold_added_mass
        self.MA_blk, self.X_motion, self.X_dual = dm.MA_blk, dm.X_motion, dm.X_dual
        self.MA_joints = dm.MA_joints
        self.free_flyer = dm.free_flyer
        self.frame_ids, self.parent_joints = dm.frame_ids, dm.parent_joints
        self.used_joints = dm.used_joints
        self._jacobian_rows = dm.jacobian_rows
        nj = len(self.used_joints)
        hd = self.hdata
        self.nu_b = hd.nu                            # body twists nu_b, link frames
        self.a_bias = hd.a_bias
        self.w_buoyancy = np.zeros((nb, 6))
        self.w_total = np.zeros((nb, 6))
        self.J_joints = np.zeros((nj, 6, nv))        # the joints' LOCAL Jacobians J_i
        self._J_stack = self.J_joints.reshape(6 * nj, nv)
        if self.X_motion is not None:
            self._a_scratch = np.zeros(6 * nb)
            self._nu_flat = self.nu_b.reshape(-1)
            if not np.shares_memory(self._nu_flat, self.nu_b):
                raise AssertionError("HydroData.nu must be one contiguous (nb, 6) array")
        for row in dm.free_flyer_rows:               # [I_6 0]: set once, never recomputed
            self.J_joints[row] = np.eye(6, nv)
        self.fext = pin.StdVec_Force()
        for _ in range(self.model.njoints):
            self.fext.append(pin.Force.Zero())
        self._views(nb)
        # compile the hydrodynamic kernel for these arrays (or load it from numba's cache)
        # now rather than in the first step; its output is discarded
        hydro_wrenches(self.hdata, self.w_total)
        self.w_total[...] = 0.0
        self.joint_wrench = np.zeros(6 * nj)
        self.rhs = np.zeros(nv)
        self.zeta_dot = np.zeros(nv)
        # the free surface: fractions f_b at the last _kinematics' q (partial: some f_b < 1),
        # the hydrodynamic kernel's own (it scales each body's wrench by its f_b)
        self.surface = dm.surface
        self.fraction = hd.fraction
        self.partial = False
        if self.surface is not None:
            self._surface_iz = self.surface.iq + 2
            self._surface_deep = self.surface.deep_depth
            self._MA_scaled = np.zeros_like(self.MA_blk)
            self._MA_blocks = self.MA_blk.reshape(nb, 6, 6 * nb)          # row blocks
            self._MA_scaled_blocks = self._MA_scaled.reshape(nb, 6, 6 * nb)
            self._MA_joints_scaled = self.MA_joints.copy()
            self._oMf_t = Stacked(self.data.oMf, range(len(self.model.frames)),
                                  lambda m: m.translation)

    def _on_joints(self, MA: np.ndarray) -> np.ndarray:
        return self.dmodel.on_joints(MA)

    def _views(self, nb: int) -> None:
        """Read the frames' rotations and the joints' velocities and bias accelerations from
        Pinocchio's data without a call per frame or joint, and write the wrenches into
        ``fext`` in one copy (straight from the hydrodynamics when each link is its joint's
        frame)."""
        self._frame_rotations = Stacked(self.data.oMf, range(len(self.model.frames)),
                                        lambda m: m.rotation)
        self._fids = np.array(self.frame_ids, dtype=int)
        # the hydrodynamic kernel reads body b's rotation at row fids[b] of all frames'
        self.hdata.rotations = self._frame_rotations.array
        self.hdata.rotation_rows = self._fids
        self._fext_direct = False
        self._fext_flat = None
        if not nb:                   # no body displaces water: fext stays zero
            return
        joints = self.used_joints
        # data.v[i], data.a[i]: joint i's spatial velocity and acceleration, local frame
        self._v_joints = Stacked(self.data.v, joints, lambda m: m.vector)
        self._a_joints = Stacked(self.data.a, joints, lambda m: m.vector)
        self._fext_joints = Stacked(self.fext, joints, lambda f: f.vector, writeable=True)
        fext = self._fext_joints
        if self.X_motion is None and fext.direct:
            self.w_total = fext.array
            self._fext_direct = True
        # the joints' wrenches go straight into fext when its view is one flat block
        self._fext_flat = (fext.array.reshape(-1) if fext.direct and
                           fext.array.flags.c_contiguous else None)

    # ------------------------------------------------------------------ stages
    def _kinematics(self, q: np.ndarray, v: np.ndarray) -> None:
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q, v, self.zero_nv)
        pin.updateFramePlacements(model, data)
        pin.computeJointJacobians(model, data)
        if not self.frame_ids:
            return
        J_joints = self.J_joints
        for row, joint in self._jacobian_rows:
            J_joints[row] = pin.getJointJacobian(model, data, joint, pin.LOCAL)
        if self.surface is not None:
            self._fractions(q)
        vel, acc = self._v_joints, self._a_joints
        vel.refresh()
        acc.refresh()
        if self.X_motion is None:
            np.copyto(self.nu_b, vel.array)
            np.copyto(self.a_bias, acc.array)
            return
        # body b on joint i: nu_b = Ad(fMi) v_i, Jdot_b zeta = Ad(fMi) a_i
        X = self.X_motion
        np.dot(X, vel.array.reshape(-1), out=self._nu_flat)
        np.dot(X, acc.array.reshape(-1), out=self._a_scratch)
        np.copyto(self.a_bias, self._a_scratch.reshape(-1, 6))

    def _fractions(self, q: np.ndarray) -> None:
        """The submerged fractions at q (after the frame placements); ``partial`` is False,
        and nothing is scaled, when every body is fully submerged."""
        if q[self._surface_iz] >= self._surface_deep:
            if self.partial:
                self.fraction.fill(1.0)
                self.partial = False
            return
        self._oMf_t.refresh()
        self._frame_rotations.refresh()
        fids = self._fids
        self.surface.fractions(self._oMf_t.array[fids, 2],
                               self._frame_rotations.array[fids, 2, :], out=self.fraction)
        self.partial = bool(self.fraction.min() < 1.0)
        if not self.partial:
            self.fraction.fill(1.0)
            return
        np.multiply(self._MA_blocks, self.fraction[:, None, None],
                    out=self._MA_scaled_blocks)
        self._MA_joints_scaled[...] = self._on_joints(self._MA_scaled)

    def _hydro_wrenches(self, current: np.ndarray | None) -> None:
        """Per-body hydrodynamic wrenches (link frames, scaled by the submerged fractions)
        into ``w_total``, from the body twists and the frame placements; see module doc."""
        self._frame_rotations.refresh()
        hydro_wrenches(self.hdata, self.w_total, current)

    def _load_fext(self, wrenches: np.ndarray) -> None:
        if not self.frame_ids or (wrenches is self.w_total and self._fext_direct):
            return  # no bodies (fext is zero), or hydro_wrenches wrote them into fext
        if self._fext_flat is not None:
            np.dot(self.X_dual, wrenches.reshape(-1), out=self._fext_flat)
            return
        np.dot(self.X_dual, wrenches.reshape(-1), out=self.joint_wrench)
        np.copyto(self._fext_joints.array, self.joint_wrench.reshape(-1, 6))
        self._fext_joints.flush()

    def _mass_matrix(self, q: np.ndarray) -> np.ndarray:
        pin.crba(self.model, self.data, q)
        M = self.data.M  # a view of Pinocchio's buffer (crba's return value is a copy)
        if self._fold_added_mass:
            MA = self._MA_joints_scaled if self.partial else self.MA_joints  # f_b M_A,b at q
            J = self._J_stack
            M += np.dot(J.T, np.dot(MA, J))
        return M

    # ------------------------------------------------------------------ public
    def evaluate(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                 current: np.ndarray | None, tip_force: np.ndarray | None = None) -> np.ndarray:
        """zeta_dot of eq. 9-10 for generalized input ``tau`` (6+n) and an inertial current
        (None: still water, the same as a zero current, a little cheaper).

        ``tip_force`` is an extra linear force *applied to* the end-effector, inertial axes.
        The contact forces of this evaluation are in :attr:`contact` after the call.
        Returns a view of an internal buffer: copy it to keep it.
        """
        self._kinematics(q, v)
        self._hydro_wrenches(current)
        self._load_fext(self.w_total)
        bias = pin.rnea(self.model, self.data, q, v, self.zero_nv, self.fext)
        np.subtract(tau, bias, out=self.rhs)
        self.contact.evaluate(self.rhs)
        if tip_force is not None:
            J = pin.getFrameJacobian(self.model, self.data, self.tip_frame,
                                     pin.LOCAL_WORLD_ALIGNED)[:3]
            self.rhs += J.T @ tip_force
        self._mass_matrix(q)  # into data.M, added mass included
        pin.cholesky.decompose(self.model, self.data)
        self.zeta_dot[:] = pin.cholesky.solve(self.model, self.data, self.rhs)
        return self.zeta_dot

    def solve_mass(self, rhs: np.ndarray) -> np.ndarray:
        """M(q)^-1 rhs, with q the configuration of this workspace's last :meth:`evaluate`
        (its factor of M is kept), a new (6+n,) array."""
        return pin.cholesky.solve(self.model, self.data, rhs)

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q), added mass included, symmetric (6+n, 6+n)."""
        self._kinematics(q, self.zero_nv)
        M = self._mass_matrix(q)
        return np.triu(M) + np.triu(M, 1).T

    def bias_forces(self, q: np.ndarray, v: np.ndarray,
                    current: np.ndarray | None) -> np.ndarray:
        """C(q, zeta) zeta + D(q, zeta) zeta + g(q, R), hydrodynamics and current included."""
        self._kinematics(q, v)
        self._hydro_wrenches(current)
        self._load_fext(self.w_total)
        return pin.rnea(self.model, self.data, q, v, self.zero_nv, self.fext).copy()

    def restoring_forces(self, q: np.ndarray) -> np.ndarray:
        """g(q, R): weight minus buoyancy, generalized (eq. 6)."""
        self._kinematics(q, self.zero_nv)
        rotations = self._frame_rotations
        rotations.refresh()
        z_body = rotations.array[self._fids, 2, :]      # R_b^T e_z: R_b's third row
        np.matmul(self.hdata.L_buoyancy, z_body[:, :, None], out=self.w_buoyancy[:, :, None])
        if self.partial:
            self.w_buoyancy *= self.fraction[:, None]
        self._load_fext(self.w_buoyancy)
        return pin.rnea(self.model, self.data, q, self.zero_nv, self.zero_nv,
                        self.fext).copy()

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic (rigid + added mass) plus potential (weight and buoyancy) energy [J].

        Buoyancy potential: rho g V z_cb per body (NED: buoyancy pushes along -z).  The free
        surface is not in it: with a body at the surface this is not the conserved energy.
        """
        M = self.mass_matrix(q)
        kinetic = 0.5 * v @ M @ v
        potential = pin.computePotentialEnergy(self.model, self.data, q)
        if self.hydro.terms.buoyancy and self.hydro.nb:
            z_cb = np.array([self.data.oMf[f].act(r)[2] for f, r in
                             zip(self.frame_ids, self.hydro.r_b, strict=True)])
            potential += float(self.hydro.buoyancy @ z_cb)
        return float(kinetic + potential)

    def damping_power(self, q: np.ndarray, v: np.ndarray) -> float:
        """Power of the damping wrenches, sum_b nu_b^T w_D,b (<= 0) [W], no current."""
        self._kinematics(q, v)
        hydro = self.hydro
        w = np.zeros((hydro.nb, 6))
        if hydro.terms.linear_damping:
            w -= np.einsum("bij,bj->bi", hydro.D_l, self.nu_b)
        if hydro.terms.quadratic_damping:
            w -= hydro.d_q * np.abs(self.nu_b) * self.nu_b
        if self.partial:
            w *= self.fraction[:, None]
        return float(np.sum(w * self.nu_b))
