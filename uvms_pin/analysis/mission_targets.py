"""The states a mission asks the system to hold: the start, and the end effector at its
first-level target (the IK stack's own tasks solved statically)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..config import config_label
from ..physics import kinematics as kin

if TYPE_CHECKING:
    from ..physics.state import State
    from ..sim.system import System


# ----------------------------------------------------------------------------- states
def mission_target_state(system: System) -> State:
    """The state the mission drives to, at rest: the vehicle at the position and attitude
    targets of its IK levels where they give them, the joints at their joint tasks'
    targets (clamped into joint and attitude ranges), everything else as it starts.

    Read: ``frame_position`` / ``frame_orientation`` of a frame fixed to the vehicle,
    ``vehicle_position``, ``vehicle_attitude`` (and ``roll_pitch``, ``vehicle_yaw``),
    ``vehicle_attitude_range`` / ``roll_pitch_range``, ``joint`` and ``joint_range``; a
    higher level wins.  ``control.mission.position`` is levels[0]'s target when set (as
    the control loop uses it).  End-effector tasks are left to the IK: the arm keeps its
    pose.  Without a ``control`` section: the initial state.
    """
    from ..ik.tasks import (
        EndEffectorPositionTask,
        FrameOrientationTask,
        FramePositionTask,
        JointRangeTask,
        JointTask,
        VehicleAttitudeRangeTask,
        VehicleAttitudeTask,
        VehiclePositionTask,
        make_task,
    )

    start = system.initial_state()
    control = system.config.control
    if control is None:
        return start
    eta, joints = kin.pin_q_to_paper(start.q_pin)
    source = config_label(system.config)
    tasks = [make_task(system, lv.task, lv.params, source=source,
                       prefix=f"control.ik.levels[{i}].params")
             for i, lv in enumerate(control.ik.levels)]
    if tasks and control.mission.position is not None \
            and isinstance(tasks[0], FramePositionTask):
        tasks[0].set_target(control.mission.position)
    model = system.model
    root = next(j for j in range(1, model.njoints)
                if model.joints[j].shortname() == "JointModelFreeFlyer")

    def on_vehicle(frame: str | int | None) -> pin.SE3 | None:
        """The frame's placement on the vehicle's joint, None when the arm moves it."""
        if frame is None:
            return None
        f = model.frames[system.uvms.frame_id(frame) if isinstance(frame, str) else frame]
        return f.placement if f.parentJoint == root else None

    # lowest priority first, so that a higher level overwrites it
    for task in reversed(tasks):                       # attitude
        if isinstance(task, FrameOrientationTask):
            offset = on_vehicle(task.frame)
            if offset is not None:
                R = kin.quaternion_to_rotation(task.target_quat) @ offset.rotation.T
                eta[3:] = kin.rotation_to_euler(R)
        elif isinstance(task, VehicleAttitudeTask):
            axes = list(task.axes)
            eta[3:][axes] = task.target[axes]
        elif isinstance(task, VehicleAttitudeRangeTask):
            axes = list(task.axes)
            lo, hi = task.lo + task.margin, task.hi - task.margin
            eta[3:][axes] = np.clip(eta[3:][axes], lo[axes], hi[axes])
    R_v = kin.euler_to_rotation(eta[3:])
    for task in reversed(tasks):                       # position, at that attitude
        if isinstance(task, EndEffectorPositionTask):
            continue
        if isinstance(task, VehiclePositionTask):
            axes = list(task.axes)
            eta[:3][axes] = task.target[axes]
        elif isinstance(task, FramePositionTask):
            offset = on_vehicle(task.frame)
            if offset is None:
                continue
            Rt = np.eye(3) if task.rotation is None else task.rotation
            axes = list(task.axes)
            p = eta[:3] + R_v @ offset.translation     # the frame, inertial
            p = p + Rt[:, axes] @ (task.target[axes] - (Rt.T @ p)[axes])
            eta[:3] = p - R_v @ offset.translation
    for task in reversed(tasks):                       # joints
        if isinstance(task, JointTask):
            joints[_joint_index(system, task.joint)] = task.target
        elif type(task) is JointRangeTask:
            i = _joint_index(system, task.joint)
            joints[i] = np.clip(joints[i], task.lo[0] + task.margin[0],
                                task.hi[0] - task.margin[0])
    return system.state(eta, joints)


def _joint_index(system: System, joint: str | int) -> int:
    names = list(system.uvms.joint_names)
    return int(joint) if not isinstance(joint, str) else names.index(joint)
