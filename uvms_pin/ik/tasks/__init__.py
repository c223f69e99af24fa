"""IK tasks (Section 3.3, 3.7), one module per family, registered by config name.

* :mod:`.task`: the base :class:`Task` (equality, the bracket of eq. 15);
* :mod:`.range_task`: the base :class:`RangeTask` (set-based, Section 3.7);
* :mod:`.task_params`: the parameter checks both share;
* :mod:`.position_task`: frame, end-effector (x_p, eq. 5) and vehicle position;
* :mod:`.orientation_task`: frame orientation (eq. 18/22), vehicle attitude, roll and pitch
  (x_s), yaw, and their range versions;
* :mod:`.joint_task`: a joint's position, range, avoided value (x_t) and the joint limits;
* :mod:`.manipulability_task`: the arm's manipulability;
* :mod:`.registry`: :func:`register_task`, :func:`ik_tasks`, :func:`make_task` (and the
  entry point group ``uvms_pin.ik_tasks``).
"""

from .joint_task import JointAvoidTask, JointLimitsTask, JointRangeTask, JointTask
from .manipulability_task import ManipulabilityTask
from .orientation_task import (
    FrameOrientationTask,
    RollPitchRangeTask,
    RollPitchTask,
    VehicleAttitudeRangeTask,
    VehicleAttitudeTask,
    VehicleYawTask,
)
from .position_task import EndEffectorPositionTask, FramePositionTask, VehiclePositionTask
from .range_task import RangeTask
from .task import Task
from .task_params import INF, ONE_DEG, TEN_DEG, params_keywords
from .task_registry import IK_TASK_GROUP, ik_tasks, make_task, refresh_ik_tasks, register_task

__all__ = [
    "IK_TASK_GROUP",
    "INF",
    "ONE_DEG",
    "TEN_DEG",
    "EndEffectorPositionTask",
    "FrameOrientationTask",
    "FramePositionTask",
    "JointAvoidTask",
    "JointLimitsTask",
    "JointRangeTask",
    "JointTask",
    "ManipulabilityTask",
    "RangeTask",
    "RollPitchRangeTask",
    "RollPitchTask",
    "Task",
    "VehicleAttitudeRangeTask",
    "VehicleAttitudeTask",
    "VehiclePositionTask",
    "VehicleYawTask",
    "ik_tasks",
    "make_task",
    "params_keywords",
    "refresh_ik_tasks",
    "register_task",
]
