"""System: the loaded UVMS with its kinematics in the paper's coordinates."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..config import Config
from ..errors import ModelError, StateError
from ..model.uvms_model import UvmsModel
from ..physics import kinematics as kin
from ..physics.contact import ContactModel
from ..physics.current import Current
from ..physics.dynamics import Dynamics, DynamicsModel
from ..physics.probe import OutputProbe
from ..physics.state import State
from .hydro_assembly import build_hydro_model, link_masses


class System:
    """A UVMS: Pinocchio model (free-flyer root, NED) plus its environment: the model side
    of the Model/Data split, read only after loading.

    What changes during a run (Pinocchio data, contact and current state, sensors, the
    integrator's cache) lives in a :class:`~uvms_pin.sim.run_data.RunData` that each
    Simulator run makes for itself.  The query methods below (mass matrix, bias forces,
    kinematics...) are pure functions of the state they are given: each makes its own data
    (or takes one, ``data=``), so threads may call them at once on one System.

    Attributes:
        config: the configuration it was built from.
        uvms: the Pinocchio model and frame bookkeeping.
        model: the Pinocchio model.
        hydro: per-body hydrodynamic parameters.
        contacts: the contact planes.
        current_velocity: the current's velocity at t = 0 [m/s], inertial axes (3,) (a
            Gauss-Markov current's runs start there).
        nv: number of dofs, 6 + n.
        n_joints: number of manipulator joints n.
        dynamics_model: the constants of the dynamics, built once and shared by every run's
            and query's :class:`~uvms_pin.physics.dynamics.Dynamics` data.
    """

    def __init__(self, config: Config, uvms: UvmsModel) -> None:
        self.config = config
        self.uvms = uvms
        self.model = uvms.model
        self.nv = self.model.nv
        self.n_joints = self.nv - 6
        self.end_effector_frame = uvms.end_effector_frame
        self.hydro = build_hydro_model(config, uvms)
        planes = config.system.contacts
        self.contacts = ContactModel(
            planes, [uvms.frame_id(p.frame) if p.frame else self.end_effector_frame
                     for p in planes], config.faults)
        self.current_velocity = Current(config.system.current).velocity.copy()
        self.current_velocity.flags.writeable = False
        self.dynamics_model = DynamicsModel(self.model, self.hydro, self.contacts,
                                            self.end_effector_frame)

    @property
    def effective_gravity(self) -> float:
        """|g| acting on the bodies' masses [m/s^2]: 0 when the ``weight`` term is off."""
        return abs(float(self.config.system.gravity)) if self.hydro.terms.weight else 0.0

    def new_dynamics(self) -> Dynamics:
        """A new evaluation workspace of this system's dynamics (eq. 9-10), its planes as at
        t = 0; whoever makes it owns it."""
        return self.dynamics_model.create_data()

    # ------------------------------------------------------------------ dynamics
    def _dynamics(self, state: State, data: Dynamics | None) -> Dynamics:
        self._check(state)
        if data is None:
            return self.dynamics_model.create_data()
        if data.dmodel is not self.dynamics_model:
            raise ValueError("data: a Dynamics of another system; expected one of "
                             "this system's (System.new_dynamics()).")
        return data

    def mass_matrix(self, state: State, data: Dynamics | None = None) -> np.ndarray:
        """M(q) of eq. 6, added mass included, symmetric positive definite (6+n, 6+n).

        ``data``: a workspace of :meth:`new_dynamics` to evaluate in (default: a new one),
        as for the other dynamics queries."""
        return self._dynamics(state, data).mass_matrix(state.q_pin)

    def bias_forces(self, state: State, data: Dynamics | None = None) -> np.ndarray:
        """C(q, zeta) zeta + D(q, zeta) zeta + g(q, R) of eq. 6, hydrodynamics and the
        current (:attr:`current_velocity`) included, shape (6+n,)."""
        return self._dynamics(state, data).bias_forces(state.q_pin, state.v,
                                                       self.current_velocity)

    def restoring_forces(self, state: State, data: Dynamics | None = None) -> np.ndarray:
        """g(q, R) of eq. 6: weight minus buoyancy, generalized, shape (6+n,)."""
        return self._dynamics(state, data).restoring_forces(state.q_pin)

    def forward_dynamics(self, state: State, tau, tip_force=None,
                         data: Dynamics | None = None) -> np.ndarray:
        """zeta_dot of eq. 9-10 for the generalized input ``tau`` (6+n).

        ``tip_force`` is an external linear force on the end-effector, inertial axes,
        applied to the robot.  Contact planes of the config act too, as at t = 0, and the
        current :attr:`current_velocity`.
        """
        dyn = self._dynamics(state, data)
        tau = kin.as_vector("tau", tau, self.nv)
        tip = None if tip_force is None else kin.as_vector("tip_force", tip_force, 3)
        zeta_dot = dyn.evaluate(state.q_pin, state.v, tau, self.current_velocity,
                                tip).copy()
        if not np.all(np.isfinite(zeta_dot)):
            raise StateError(f"forward dynamics overflow: zeta_dot = {zeta_dot.tolist()} for "
                             f"tau = {tau.tolist()}; expected inputs of a physical size "
                             "(|tau| far below 1e300).")
        return zeta_dot

    def contact_forces(self, state: State) -> np.ndarray:
        """f of every plane (eq. 11-12, on the environment, inertial axes) at the state, the
        planes as at t = 0, shape (n_planes, 3)."""
        self._check(state)
        probe = OutputProbe(self.model, self.contacts, self.end_effector_frame,
                            self.contacts.new_state())
        probe.evaluate(state.q_pin, state.v)
        return probe.contact.forces.copy()

    # ------------------------------------------------------------------ states
    def state(self, eta, q=None, nu=None, qdot=None, t: float = 0.0) -> State:
        """A state from paper coordinates, SI units and radians.

        Args:
            eta: [x y z phi theta psi] (NED position [m], ZYX Euler angles [rad]).
            q: joint positions [rad], shape (n,); zeros when None.
            nu: body-fixed vehicle velocity [nu_1 nu_2], shape (6,); zeros when None.
            qdot: joint rates, shape (n,); zeros when None.

        Raises:
            StateError: wrong size, a non-finite entry, anything but numbers (a string, a
                bool), or an angle beyond +-2 pi rad (Euler angles, revolute joints: most
                likely degrees), as the config loader checks.
        """
        from ..physics.state import check_angles, numbers, revolute_joints

        n = self.n_joints
        eta = numbers("eta", eta, 6)
        check_angles("eta", eta, (3, 4, 5))
        q = np.zeros(n) if q is None else numbers("q", q, n)
        check_angles("q", q, revolute_joints(self.model))
        nu = np.zeros(6) if nu is None else numbers("nu", nu, 6)
        qdot = np.zeros(n) if qdot is None else numbers("qdot", qdot, n)
        if not (isinstance(t, (int, float, np.integer, np.floating))
                and not isinstance(t, (bool, np.bool_))):
            raise StateError(f"t is {t!r}; expected a time in seconds (a number).")
        return State.checked(kin.paper_to_pin_q(eta, q), np.concatenate([nu, qdot]), t)

    def state_from_pin(self, q_pin, v, t: float = 0.0) -> State:
        """A state from Pinocchio's (q, v), checked (see :meth:`State.checked`)."""
        st = State.checked(q_pin, v, t)
        if st.q_pin.size != self.model.nq:
            raise StateError(f"q_pin has {st.q_pin.size} entries; this system expects "
                             f"{self.model.nq} (7 + {self.n_joints}).")
        return st

    def initial_state(self) -> State:
        """The configured initial state (``initial_state`` section)."""
        init = self.config.initial_state
        joints = np.radians(init.joints_deg) if init.joints_deg else np.zeros(self.n_joints)
        eta = np.concatenate([init.position, np.radians(init.attitude_deg)])
        return self.state(eta, joints)

    # ------------------------------------------------------------------ kinematics
    def _forward(self, state: State, data: pin.Data | None) -> pin.Data:
        self._check(state)
        data = self.model.createData() if data is None else data
        pin.forwardKinematics(self.model, data, state.q_pin)
        pin.updateFramePlacements(self.model, data)
        return data

    def _frame(self, frame: str | int) -> int:
        """A frame id from a name or an id, checked."""
        if isinstance(frame, str):
            return self.uvms.frame_id(frame)
        n = len(self.model.frames)
        if isinstance(frame, bool) or not isinstance(frame, (int, np.integer)) \
                or not 0 <= frame < n:
            raise ModelError(f"frame {frame!r}: expected a frame name or an id in [0, {n}); "
                             f"frames: {[f.name for f in self.model.frames]}.")
        return int(frame)

    def _check(self, state: State) -> None:
        if state.q_pin.size != self.model.nq or state.v.size != self.nv:
            raise StateError(f"state has q_pin={state.q_pin.size}, v={state.v.size}; this "
                             f"system expects {self.model.nq} and {self.nv}.")

    def frame_placement(self, state: State, frame: str | int,
                        data: pin.Data | None = None) -> pin.SE3:
        """Placement of a frame in the inertial (NED) frame.

        ``data``: a Pinocchio data of :attr:`model` to compute in (default: a new one), as
        for the other kinematic queries."""
        fid = self._frame(frame)
        return self._forward(state, data).oMf[fid].copy()

    def end_effector_position(self, state: State, data: pin.Data | None = None) -> np.ndarray:
        """eta_ee1: end-effector position in the inertial frame, shape (3,)."""
        return self.frame_placement(state, self.end_effector_frame, data).translation.copy()

    def frame_jacobian(self, state: State, frame: str | int,
                       data: pin.Data | None = None) -> np.ndarray:
        """6 x (6+n) Jacobian of a frame: [linear velocity (inertial axes); angular
        velocity (inertial axes)] = J zeta."""
        fid = self._frame(frame)
        self._check(state)
        data = self.model.createData() if data is None else data
        return pin.computeFrameJacobian(self.model, data, state.q_pin, fid,
                                        pin.LOCAL_WORLD_ALIGNED).copy()

    def end_effector_jacobian(self, state: State, data: pin.Data | None = None) -> np.ndarray:
        """J_pos of eq. 5: eta_ee1_dot = J_pos zeta, shape (3, 6+n)."""
        return self.frame_jacobian(state, self.end_effector_frame, data)[:3]

    def end_effector_jacobian_w(self, state: State, data: pin.Data | None = None
                                ) -> np.ndarray:
        """J_w = [J_pos; J_or] of eq. 5, with eta_ee2_dot = J_or zeta (ZYX Euler rates).

        Raises:
            SingularityError: when the end-effector's pitch is at +-90 deg (eq. 4).
        """
        self._check(state)
        fid = self.end_effector_frame
        data = self.model.createData() if data is None else data
        pin.computeJointJacobians(self.model, data, state.q_pin)  # and the kinematics
        R = pin.updateFramePlacement(self.model, data, fid).rotation
        J = pin.getFrameJacobian(self.model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        eta_ee2 = kin.rotation_to_euler(R)
        # eq. 4: nu_ee2 = J_k,o(eta_ee2) eta_ee2_dot, with nu_ee2 = R^T omega_world
        J_or = np.column_stack([kin.euler_rates_from_body_rates(eta_ee2, R.T @ J[3:, k])
                                for k in range(self.nv)])
        return np.vstack([J[:3], J_or])

    def submerged_fractions(self, state: State) -> np.ndarray:
        """Each body's submerged fraction f_b at ``state`` (ones with the free surface off),
        in the order of :attr:`hydro`'s bodies (docs/physics.md, "Free surface")."""
        dyn = self._dynamics(state, None)
        dyn.mass_matrix(state.q_pin)      # the fractions at q, as the physics
        return dyn.fraction.copy()

    def body_table(self) -> list[str]:
        """One line per hydrodynamic body: mass, volume, buoyancy, source; then W - B.

        With the free surface on, each body not fully submerged at the initial state says
        how much of it is, and a line before the totals gives the buoyancy and W - B at that
        state."""
        g = self.config.system.gravity
        rho = self.hydro.rho
        lines = []
        mass_by_link = link_masses(self.uvms)
        total_w = sum(mass_by_link.values()) * g
        total_b = 0.0
        surface = self.hydro.free_surface
        fractions = self.submerged_fractions(self.initial_state()) if surface else None
        for i, body in enumerate(self.hydro.bodies):
            b = rho * g * body.volume
            total_b += b
            wet = ("" if fractions is None or fractions[i] == 1.0 else
                   f", {100 * fractions[i]:.0f} % submerged at the start")
            lines.append(f"  body {body.link}: mass {mass_by_link.get(body.link, 0.0):.3f} kg, "
                         f"volume {body.volume:.5f} m^3, buoyancy {b:.1f} N ({body.source})"
                         f"{wet}")
        if fractions is not None:       # before the totals, which stay the last line
            start_b = float(rho * g * sum(f * body.volume for f, body in
                                          zip(fractions, self.hydro.bodies, strict=True)))
            wet = int(np.sum(fractions == 1.0))
            lines.append(f"at the start, under the free surface z = 0: buoyancy {start_b:.1f} "
                         f"N, weight minus buoyancy {total_w - start_b:+.1f} N ({wet} of "
                         f"{len(fractions)} bodies fully submerged)")
        lines.append(f"total weight {total_w:.1f} N, buoyancy {total_b:.1f} N, "
                     f"weight minus buoyancy {total_w - total_b:+.1f} N")
        return lines

    # ------------------------------------------------------------------ summary
    def summary(self) -> dict:
        """Dofs, frames and masses per body (used by ``uvms-pin check``)."""
        model = self.model
        bodies = {model.names[j]: float(model.inertias[j].mass) for j in range(1, model.njoints)}
        return {
            "nv": self.nv,
            "n_joints": self.n_joints,
            "joints": list(self.uvms.joint_names),
            "end_effector": model.frames[self.end_effector_frame].name,
            "frames": [f.name for f in model.frames],
            "body_masses_kg": bodies,
            "total_mass_kg": float(sum(bodies.values())),
        }


