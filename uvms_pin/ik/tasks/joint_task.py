"""Joint tasks: a joint position (equality), a joint range, a joint kept away from a value
(the paper's tertiary task x_t: q_2 away from its singularity) and the joint limits.

Joints are named or 0-based indices (the paper's q_2 is index 1).  In configs their
angles are in degrees (``*_deg`` keys), like ``initial_state.joints_deg``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ...errors import ConfigError
from ..frame_cache import Kinematics
from .range_task import RangeTask
from .task import Task
from .task_params import INF, PerAxis, finite_vector, params_keywords, positive_vector
from .task_registry import register_task

if TYPE_CHECKING:
    from ...sim.system import System


def _unit_row(J: np.ndarray | None, kin: Kinematics, joint: str | int) -> np.ndarray:
    """The 1 x nv Jacobian of q_i (``J`` if it is already built for this nv)."""
    if J is None or J.shape[1] != kin.nv:
        J = np.zeros((1, kin.nv))
        J[0, 6 + kin.joint_index(joint)] = 1.0
    return J


@register_task("joint")
class JointTask(Task):
    """One joint position q_i (equality); ``joint`` is a name or a 0-based index."""

    @dataclass(frozen=True)
    class Params:
        joint: int | str                     # name or 0-based index (paper's q_2: 1)
        target_deg: float = 0.0              # q_i,d [deg]
        gain: float = 1.0                    # [1/s]
        name: str | None = None              # label in results

    def __init__(self, joint: str | int, target: float = 0.0, gain: Any = 1.0, *,
                 name: str | None = None) -> None:
        super().__init__(1, gain, name=name or f"joint[{joint}]")
        self.joint = joint
        self.target = float(finite_vector("joint target", [target], 1)[0])
        self._J: np.ndarray | None = None

    def compute_error(self, kin: Kinematics) -> np.ndarray:
        return np.array([self.target - kin.q_pin[7 + kin.joint_index(self.joint)]])

    def compute_jacobian(self, kin: Kinematics) -> np.ndarray:
        self._J = _unit_row(self._J, kin, self.joint)
        return self._J


@register_task("joint_range")
class JointRangeTask(RangeTask):
    """Keep joint q_i in [lo, hi] (``joint``: name or 0-based index)."""

    @dataclass(frozen=True)
    class Params:
        joint: int | str                     # name or 0-based index (paper's q_2: 1)
        lo_deg: float                        # [deg]
        hi_deg: float                        # [deg]
        gain: float = 1.0                    # [1/s]
        margin_deg: float = 0.0              # [deg] outside q returns to [lo + m, hi - m]
        band_deg: float = 0.0                # [deg] closed form's activation band
        name: str | None = None              # label in results

    def __init__(self, joint: str | int, lo: float, hi: float, gain: Any = 1.0, *,
                 margin: Any = 0.0, band: Any = 0.0, name: str | None = None) -> None:
        super().__init__(1, lo, hi, gain, margin=margin, band=band,
                         name=name or f"joint_range[{joint}]")
        self.joint = joint
        self._J: np.ndarray | None = None

    def compute_value(self, kin: Kinematics) -> np.ndarray:
        return np.array(self.value_list(kin))

    def value_list(self, kin: Kinematics) -> list[float]:
        return [float(kin.q_pin[7 + kin.joint_index(self.joint)])]

    def compute_jacobian(self, kin: Kinematics) -> np.ndarray:
        self._J = _unit_row(self._J, kin, self.joint)
        return self._J


@register_task("joint_avoid")
class JointAvoidTask(JointRangeTask):
    """Keep |q_i - value| >= distance: x_t = q_2 away from its singularity q_2 = 0 (eq. 34).

    The admissible set is not convex; the side of ``value`` the joint is on is taken at
    every evaluation (x >= value: [value + distance, inf), else (-inf, value - distance]).
    """

    @dataclass(frozen=True)
    class Params:
        joint: int | str                     # name or 0-based index (paper's q_2: 1)
        distance_deg: float                  # minimum |q_i - value| [deg]
        value_deg: float = 0.0               # the value avoided [deg] (q_2's singularity: 0)
        gain: float = 1.0                    # [1/s]
        margin_deg: float = 0.0              # [deg] a closer q returns to distance + m
        band_deg: float = 0.0                # [deg] closed form's activation band
        name: str | None = None              # label in results

    def __init__(self, joint: str | int, distance: float, value: float = 0.0,
                 gain: Any = 1.0, *, margin: Any = 0.0, band: Any = 0.0,
                 name: str | None = None) -> None:
        if not (math.isfinite(distance) and distance > 0.0):
            raise ConfigError(f"JointAvoidTask distance must be positive; got {distance}.")
        # the whole line: current_range picks the side at every evaluation
        super().__init__(joint, -math.inf, math.inf, gain, margin=margin, band=band,
                         name=name or f"joint_avoid[{joint}]")
        self.value_avoided = float(value)
        self.distance = float(distance)

    def current_range(self, x: Sequence[float]) -> tuple[Sequence[float], Sequence[float]]:
        if x[0] >= self.value_avoided:
            return (self.value_avoided + self.distance,), (math.inf,)
        return (-math.inf,), (self.value_avoided - self.distance,)


@register_task("joint_limits")
class JointLimitsTask(RangeTask):
    """Joint position and velocity limits as bounds on qdot.

        max(-qdot_max, Lambda (q_min + m - q)) <= qdot <= min(qdot_max, Lambda (q_max - m - q))

    :class:`~uvms_pin.ik.hqp.HqpIK` takes it as hard bounds (``limits=``); as a level it is a
    range task on every joint.  Defaults come from the model (URDF limits).
    """

    @dataclass(frozen=True)
    class Params:
        gain: PerAxis = 10.0                 # [1/s], scalar or per joint
        lower_deg: PerAxis | None = None     # q_min [deg]; None: the URDF's
        upper_deg: PerAxis | None = None     # q_max [deg]; None: the URDF's
        velocity_deg: PerAxis | None = None  # qdot_max [deg/s]; None: the URDF's
        margin_deg: PerAxis = 0.0            # [deg]
        band_deg: PerAxis = 0.0              # [deg] closed form's activation band
        name: str | None = None              # label in results

    def __init__(self, system: System, gain: Any = 10.0, *, lower: Any = None,
                 upper: Any = None, velocity: Any = None, margin: Any = 0.0,
                 band: Any = 0.0, name: str | None = None) -> None:
        n = system.n_joints
        model = system.model
        lo = model.lowerPositionLimit[7:] if lower is None else lower
        hi = model.upperPositionLimit[7:] if upper is None else upper
        vel = model.velocityLimit[6:] if velocity is None else velocity
        super().__init__(n, lo, hi, gain, margin=margin, band=band,
                         name=name or "joint_limits", labels=list(system.uvms.joint_names))
        self.velocity = positive_vector("joint velocity limit", vel, n)
        self._J = np.zeros((n, system.nv))
        self._J[:, 6:] = np.eye(n)

    @classmethod
    def from_params(cls, system: System, params: Any) -> JointLimitsTask:
        """Build from validated ``Params``; the limits' defaults come from ``system``."""
        return cls(system, **params_keywords(params))

    def compute_value(self, kin: Kinematics) -> np.ndarray:
        return np.asarray(kin.q_pin[7:])

    def compute_jacobian(self, kin: Kinematics) -> np.ndarray:
        return self._J

    def _rows(self, x: list[float], lower: np.ndarray, upper: np.ndarray, ref: np.ndarray,
              act: np.ndarray) -> None:
        super()._rows(x, lower, upper, ref, act)
        vel = self.velocity.tolist()
        for i, j in enumerate(self._rows_sel):
            v = vel[j]
            up = min(float(upper[i]), v)
            upper[i] = up
            # beyond a limit by more than v / Lambda: keep the box non-empty, return at v
            lower[i] = min(max(float(lower[i]), -v), up)
            ref[i] = min(max(float(ref[i]), -v), v)

    def joint_bounds(self, kin: Kinematics) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) on zeta (vehicle entries +-INF), shape (nv,) each."""
        _, lower, upper, _, _ = self.evaluate(kin)
        lb = np.full(kin.nv, -INF)
        ub = np.full(kin.nv, INF)
        idx = 6 + np.asarray(self.axes)
        lb[idx] = lower
        ub[idx] = upper
        return lb, ub
