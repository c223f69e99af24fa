"""ControlLoop: IK, force scheme and motion controller at the control rate (Figs 2 and 3).

At each control instant (200 Hz in the paper), from the measured state and force:

1. the force scheme computes its action and its contact state (eq. 13 or 14);
2. the end-effector task switches with the contact state (eq. 31): out of contact the
   force directions get the safe approach velocity x_l (selection matrix H); in contact
   they get zero velocity, so the IK does not servo a set-point along the force
   direction and fight the force loop;
3. the task-priority IK gives zeta_d from the *actual* motion variables (Section 3.3);
4. zeta_r = zeta_d + zeta_F (scheme 2) is integrated into the reference configuration;
5. the motion controller gives tau^M; tau = tau^M + tau^F goes to the actuators.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pinocchio as pin

from .. import ik as ik_module
from ..config import ControlConfig, config_label
from ..errors import ConfigError
from ..physics.state import State
from ..sim.measurement import Controller
from .base import (
    ForceOutput,
    ForceScheme,
    MotionController,
    MotionReference,
    check_compatible,
    check_velocity_scaling,
    make_force_scheme,
    make_motion_controller,
)

_RELAXED = ik_module.LevelStatus.RELAXED


class ControlLoop(Controller):
    """The paper's control architecture as a Simulator controller.

    Args:
        system: the UVMS.
        ik: an :class:`~uvms_pin.ik.IkSolver` (e.g. from :func:`~uvms_pin.ik.make_ik`)
            whose first level holds the end-effector position task.
        ee_task: that end-effector task (its force axes are switched by eq. 31).
        motion: the motion controller plugin.
        force: the force scheme plugin, or None for pure motion control.
        x_desired: x_d [m]; f_desired: f_d [N]; approach_velocity: x_l [m/s].

    The control period is the Simulator's, given to :meth:`reset`.
    """

    def __init__(self, system, ik: ik_module.IkSolver, ee_task, motion: MotionController,
                 force: ForceScheme | None, x_desired, f_desired,
                 approach_velocity: float) -> None:
        if force is not None:
            check_compatible(force, motion)
            check_velocity_scaling(force, ik.weights)
        self.system = system
        self.ik = ik
        self.ee_task = ee_task
        self.motion = motion
        self.force = force
        self.x_desired = np.asarray(x_desired, dtype=float)
        # x_d is the end-effector's reference only when the primary task is on the end
        # effector (a station-keeping config puts the vehicle's position first)
        frame = getattr(ee_task, "frame", None)
        frame_id = system.model.getFrameId(frame) if isinstance(frame, str) else frame
        self.reference_name = ("x_ee_ref" if frame_id in (None, system.end_effector_frame)
                               else "x_primary_ref")
        self.f_desired = np.asarray(f_desired, dtype=float)
        norm = float(np.linalg.norm(self.f_desired))
        self.force_axes = np.abs(self.f_desired) > 1e-12 * max(norm, 1.0)
        self.direction = self.f_desired / norm if norm > 0 else np.zeros(3)
        self.approach_velocity = float(approach_velocity)
        self.period = math.nan                  # set by reset(), from the Simulator
        nv, nq = system.nv, system.model.nq
        self.model = system.model
        self.q_r = np.zeros(nq)
        self.zeta_r = np.zeros(nv)
        self.zeta_r_prev = np.zeros(nv)
        self.zeta_r_dot = np.zeros(nv)
        self.zeta_d = np.zeros(nv)
        self.tau = np.zeros(nv)
        self.tau_M = np.zeros(nv)
        self.tau_F = np.zeros(nv)
        self.zero_force = np.zeros(3)
        self.last_ik = None
        self._mode = None
        self._started = False
        self._telemetry: dict[str, np.ndarray] | None = None
        self._prefixed: dict = {}
        # views of the buffers above, updated in place at every control instant
        self._reference = MotionReference(self.q_r, self.zeta_r, self.zeta_r_dot)

    @classmethod
    def from_config(cls, system, control: ControlConfig | None = None) -> ControlLoop:
        """Build the loop from the config's ``control`` section.

        Raises:
            ConfigError: unknown task, solver, plugin or parameter; scheme 1 with an
                integral/adaptive motion law (Section 3.4).
        """
        cfg = system.config
        control = control or cfg.control
        source = config_label(cfg)
        if control is None:
            raise ConfigError(f"{source}: no 'control' section.")
        levels = [ik_module.make_task(system, lv.task, lv.params, source=source,
                                      prefix=f"control.ik.levels[{i}].params")
                  for i, lv in enumerate(control.ik.levels)]
        if not levels or not isinstance(levels[0], ik_module.FramePositionTask):
            raise ConfigError(f"{source}: control.ik.levels[0] must be the end-effector "
                              "position task (the primary task x_p = x, Section 3.3).")
        ee_task = levels[0]
        if control.mission.position is not None:     # else the level's own target
            ee_task.set_target(control.mission.position)
        ik = ik_module.make_ik(system, control.ik, levels)
        motion = make_motion_controller(system, control.motion_controller.name,
                                        control.motion_controller.params, source=source,
                                        prefix="control.motion_controller.params")
        force = None
        if control.force_scheme is not None:
            force = make_force_scheme(system, control.force_scheme.name,
                                      control.force_scheme.params, source=source,
                                      prefix="control.force_scheme.params")
        return cls(system, ik, ee_task, motion, force, tuple(ee_task.target),
                   control.mission.force, control.mission.approach_velocity)

    # ------------------------------------------------------------------ Controller
    def reset(self, state: State, period: float) -> None:
        """Start from ``state``; called every ``period`` seconds (the Simulator's)."""
        if not period > 0:
            raise ValueError(f"control period must be > 0 s, got {period}.")
        self.period = float(period)
        self.q_r[:] = state.q_pin
        self.zeta_r[:] = 0.0
        self.zeta_r_prev[:] = 0.0
        self.zeta_r_dot[:] = 0.0
        self._started = False
        self._mode = None
        if self.ik.fixed_joints:
            self.ik.fix_joints(())
        self.motion.reset(state)
        if self.force is not None:
            self.force.reset(state)

    def _set_mode(self, in_contact: bool) -> None:
        """Eq. 31: out of contact the force axes approach at x_l; in contact they hold."""
        if not self.force_axes.any() or self._mode == in_contact:
            return
        motion_axes = (~self.force_axes).tolist()
        xl = 0.0 if in_contact else self.approach_velocity
        self.ee_task.set_hybrid_selection(motion_axes, xl * self.direction)
        self._mode = in_contact

    def __call__(self, measurement) -> np.ndarray:
        # read-only views: a State that cannot change, so that the IK reuses the one
        # kinematics pass of this instant, read here first (eq. 14's J_pos)
        q, v = measurement.q_pin.view(), measurement.v.view()
        q.flags.writeable = v.flags.writeable = False
        state = State(q, v, measurement.t)
        kin = self.ik.stack.kin.update(state)
        J_pos = kin.frame_jacobian(self.system.end_effector_frame)[:3]
        x_dot = J_pos @ measurement.v
        if self.force is not None:
            out = self.force.compute(measurement, J_pos, x_dot, self.f_desired, self.period)
            if not isinstance(out, ForceOutput):
                raise TypeError(f"force scheme '{self.force.name}' returned "
                                f"{type(out).__name__}; expected a ForceOutput "
                                "(tau_F, zeta_F, in_contact).")
            self._set_mode(out.in_contact)
            zeta_F, tau_F = out.zeta_F, out.tau_F
        else:
            self._set_mode(False)
            zeta_F = tau_F = None
        if measurement.locked_joints != self.ik.fixed_joints:
            self._follow_locks(measurement)
        result = self.ik.solve(state)
        self.last_ik = result
        np.copyto(self.zeta_d, result.zeta_d)
        if zeta_F is not None:
            np.add(self.zeta_d, zeta_F, out=self.zeta_r)
        else:
            np.copyto(self.zeta_r, self.zeta_d)
        if self.ik.fixed_joints:        # a locked joint's reference does not move
            self.zeta_r[[6 + j for j in self.ik.fixed_joints]] = 0.0
        if self._started:
            np.subtract(self.zeta_r, self.zeta_r_prev, out=self.zeta_r_dot)
            self.zeta_r_dot /= self.period
        self._started = True
        self.zeta_r_prev[:] = self.zeta_r
        self.tau_M[:] = self.motion.compute(measurement, self._reference, self.period)
        if tau_F is not None:
            np.copyto(self.tau_F, tau_F)
            np.add(self.tau_M, tau_F, out=self.tau)
        else:
            np.copyto(self.tau, self.tau_M)
        # advance the reference for the next instant
        self.q_r[:] = pin.integrate(self.model, self.q_r, self.zeta_r * self.period)
        return self.tau

    def _follow_locks(self, measurement) -> None:
        """Joints the arm reports locked are fixed in the IK from now on (their columns
        removed, their references held where they stopped), and reported; a joint let go
        is free again."""
        newly = sorted(set(measurement.locked_joints) - set(self.ik.fixed_joints))
        self.ik.fix_joints(measurement.locked_joints)
        names = self.system.uvms.joint_names
        for j in newly:
            self.q_r[7 + j] = measurement.q_pin[7 + j]
            warnings.warn(f"{config_label(self.system.config)}: joint {names[j]!r} is reported "
                          f"locked at t = {measurement.t:.3f} s; the IK treats it as fixed "
                          "(its column removed) from now on.", UserWarning, stacklevel=3)

    def telemetry(self) -> dict[str, np.ndarray]:
        """Signals recorded with the state: references, IK residuals, plugin internals.

        The arrays are this loop's own buffers (valid until the next call); the Simulator
        copies them into its records.
        """
        out = self._telemetry
        if out is None:
            out = self._telemetry = {
                self.reference_name: self.x_desired, "f_des": self.f_desired,
                "zeta_d": self.zeta_d,
                "zeta_r": self.zeta_r, "q_pin_r": self.q_r, "tau_M": self.tau_M,
                "tau_F": self.tau_F, "in_contact": np.zeros(1),
                "ik_residuals": np.zeros(len(self.ik.stack.levels)),
                "ik_relaxed": np.zeros(len(self.ik.stack.levels)),
            }
        out["in_contact"][0] = float(bool(self._mode))
        if self.last_ik is not None:
            for k, level in enumerate(self.last_ik.levels):
                out["ik_residuals"][k] = level.residual
                out["ik_relaxed"][k] = float(level.status == _RELAXED)
        prefixed = self._prefixed
        for key, value in self.motion.telemetry().items():
            out[prefixed.get(key) or prefixed.setdefault(key, f"motion_{key}")] = value
        if self.force is not None:
            for key, value in self.force.telemetry().items():
                name = ("force", key)
                out[prefixed.get(name) or prefixed.setdefault(name, f"force_{key}")] = value
        return out
