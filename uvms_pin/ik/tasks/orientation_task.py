"""Orientation tasks: a frame's orientation, and the vehicle's attitude (Euler angles; roll
and pitch, the paper's secondary task x_s; yaw), as equality and as range tasks."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import ConfigError
from ...physics import kinematics as kin_mod
from ..frame_cache import Kinematics
from .range_task import RangeTask
from .task import Task
from .task_params import (
    TEN_DEG,
    Axes,
    Matrix3,
    PerAxis,
    Quaternion,
    Vec3,
    finite_vector,
    wrap_angle,
)
from .task_registry import register_task


@register_task("frame_orientation")
class FrameOrientationTask(Task):
    """Orientation of a frame, with the quaternion error of eq. 18 / 22.

    error = R eps~ with eps~ the vector part of Q^-1 Q_d (body axes), rotated to inertial
    axes to match the angular rows of the LOCAL_WORLD_ALIGNED frame Jacobian.  For small
    errors eps~ is half the rotation vector, so the error decays at the rate Lambda / 2.
    """

    labels = ("wx", "wy", "wz")

    @dataclass(frozen=True)
    class Params:
        frame: int | str | None = None       # frame name or id; None: the end effector
        target: Quaternion | Matrix3 | None = None  # unit quaternion [x y z w] or 3 x 3
                                             # rotation, inertial; None: identity
        gain: PerAxis = 1.0                  # Lambda [1/s], scalar or per axis
        axes: Axes | None = None             # rows kept; None: all
        name: str | None = None              # label in results

    def __init__(self, frame: str | int | None = None, target: Any = None, gain: Any = 1.0,
                 *, axes: Sequence[int | str] | None = None, name: str | None = None) -> None:
        super().__init__(3, gain, axes=axes, name=name or "orientation")
        self.frame = frame
        self.set_target(np.array([0.0, 0.0, 0.0, 1.0]) if target is None else target)

    def set_target(self, target: Any) -> None:
        """Target as a 3 x 3 rotation or a unit quaternion [x y z w]."""
        arr = np.asarray(target, dtype=float)
        if arr.shape == (3, 3):
            arr = kin_mod.rotation_to_quaternion_xyzw(arr)
        arr = finite_vector("orientation target", arr, 4)
        if abs(np.linalg.norm(arr) - 1.0) > kin_mod.QUATERNION_NORM_TOL:
            raise ConfigError(f"orientation target quaternion {arr.tolist()} is not unit norm.")
        self._target = tuple(arr.tolist())

    @property
    def target_quat(self) -> np.ndarray:
        """The target as a unit quaternion [x y z w] (set with :meth:`set_target`)."""
        return np.array(self._target)

    def _fid(self, kin: Kinematics) -> int:
        if self.frame is None:
            return int(kin.system.end_effector_frame)
        return kin.frame_id(self.frame)

    def compute_error(self, kin: Kinematics) -> np.ndarray:
        return kin_mod.attitude_error_inertial(self._target, kin.frame_placement(self._fid(kin)))

    def compute_jacobian(self, kin: Kinematics) -> np.ndarray:
        return kin.frame_jacobian(self._fid(kin))[3:]


@register_task("vehicle_attitude")
class VehicleAttitudeTask(Task):
    """Vehicle Euler angles [phi theta psi] (equality); roll and pitch with ``axes=(0, 1)``.

    Jacobian: the rows of J_k,o^-1 (inverse of eq. 2) acting on nu_2.  Errors are wrapped
    to [-pi, pi).
    """

    labels = ("roll", "pitch", "yaw")

    @dataclass(frozen=True)
    class Params:
        target_deg: Vec3 = (0.0, 0.0, 0.0)   # [phi theta psi]_d [deg]
        gain: PerAxis = 1.0                  # [1/s], scalar or per axis
        axes: Axes | None = None             # rows kept ("roll", "pitch", "yaw"); None: all
        name: str | None = None              # label in results

    def __init__(self, target: Any = (0.0, 0.0, 0.0), gain: Any = 1.0, *,
                 axes: Sequence[int | str] | None = None, name: str | None = None) -> None:
        super().__init__(3, gain, axes=axes, name=name or "vehicle_attitude")
        self.target = finite_vector("attitude target", target, 3)

    def set_target(self, euler: Any, velocity: Any = None) -> None:
        """Target [phi theta psi] [rad] and optionally their rates."""
        self.target = finite_vector("attitude target", euler, 3)
        if velocity is not None:
            self.set_feedforward(velocity)

    def compute_error(self, kin: Kinematics) -> np.ndarray:
        return wrap_angle(self.target - np.array(kin.rpy))

    def compute_jacobian(self, kin: Kinematics) -> np.ndarray:
        return kin.euler_jacobian()


@register_task("roll_pitch")
class RollPitchTask(VehicleAttitudeTask):
    """x_s = [phi theta] of eq. 34 as an equality task (see :class:`RollPitchRangeTask`)."""

    @dataclass(frozen=True)
    class Params:
        target_deg: tuple[float, float] = (0.0, 0.0)  # [phi theta]_d [deg]
        gain: PerAxis = 1.0                  # [1/s], scalar or per axis (of the three)
        name: str | None = None              # label in results

    def __init__(self, target: Any = (0.0, 0.0), gain: Any = 1.0, *,
                 name: str | None = None) -> None:
        t = finite_vector("roll/pitch target", target, 2)
        super().__init__((t[0], t[1], 0.0), gain, axes=(0, 1), name=name or "roll_pitch")


@register_task("vehicle_yaw")
class VehicleYawTask(VehicleAttitudeTask):
    """Vehicle yaw psi (equality)."""

    @dataclass(frozen=True)
    class Params:
        target_deg: float = 0.0              # psi_d [deg]
        gain: PerAxis = 1.0                  # [1/s]
        name: str | None = None              # label in results

    def __init__(self, target: float = 0.0, gain: Any = 1.0, *,
                 name: str | None = None) -> None:
        super().__init__((0.0, 0.0, float(target)), gain, axes=(2,), name=name or "yaw")


@register_task("vehicle_attitude_range")
class VehicleAttitudeRangeTask(RangeTask):
    """Keep vehicle Euler angles in [lo, hi]; default roll and pitch in +-10 deg (Sec. 4).

    Jacobian: rows of J_k,o^-1 (inverse of eq. 2) mapping nu_2 to [phi_dot theta_dot].
    """

    labels = ("roll", "pitch", "yaw")

    @dataclass(frozen=True)
    class Params:
        lo_deg: PerAxis = -10.0              # [deg], scalar or [phi theta psi]
        hi_deg: PerAxis = 10.0               # [deg], scalar or [phi theta psi]
        gain: PerAxis = 1.0                  # [1/s], scalar or per axis
        margin_deg: PerAxis = 0.0            # [deg] outside x returns to [lo + m, hi - m]
        band_deg: PerAxis = 0.0              # [deg] closed form's activation band
        axes: Axes | None = ("roll", "pitch")  # rows kept; None: all three
        name: str | None = None              # label in results

    def __init__(self, lo: Any = -TEN_DEG, hi: Any = TEN_DEG, gain: Any = 1.0, *,
                 margin: Any = 0.0, band: Any = 0.0,
                 axes: Sequence[int | str] | None = ("roll", "pitch"),
                 name: str | None = None) -> None:
        super().__init__(3, lo, hi, gain, margin=margin, band=band, axes=axes,
                         name=name or "vehicle_attitude_range")

    def compute_value(self, kin: Kinematics) -> np.ndarray:
        return np.array(kin.rpy)

    def value_list(self, kin: Kinematics) -> list[float]:
        return list(kin.rpy)

    def compute_jacobian(self, kin: Kinematics) -> np.ndarray:
        return kin.euler_jacobian()


@register_task("roll_pitch_range")
class RollPitchRangeTask(VehicleAttitudeRangeTask):
    """x_s = [phi theta] of eq. 34 kept in [lo, hi] (the paper: +-10 deg)."""

    @dataclass(frozen=True)
    class Params:
        limit_deg: float = 10.0              # |phi|, |theta| <= limit [deg] (paper: 10)
        gain: PerAxis = 1.0                  # [1/s], scalar or per axis
        margin_deg: PerAxis = 0.0            # [deg] outside x returns to +-(limit - m)
        band_deg: PerAxis = 0.0              # [deg] closed form's activation band
        name: str | None = None              # label in results

    def __init__(self, limit: float = TEN_DEG, gain: Any = 1.0, *, margin: Any = 0.0,
                 band: Any = 0.0, name: str | None = None) -> None:
        super().__init__(-limit, limit, gain, margin=margin, band=band, axes=("roll", "pitch"),
                         name=name or "roll_pitch_range")
