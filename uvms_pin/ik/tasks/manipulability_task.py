"""Manipulability task: keep the arm away from its singularities (for the paper's planar
arm, the measure of the tertiary task x_t: |sin q_2|, Section 4)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from ...errors import ConfigError
from ..frame_cache import Kinematics
from .range_task import RangeTask
from .task_registry import register_task

_LWA = pin.LOCAL_WORLD_ALIGNED


@register_task("manipulability")
class ManipulabilityTask(RangeTask):
    """Keep the arm's manipulability w = sqrt(det(J_r J_r^T)) >= ``minimum``.

    J_r: rows ``rows`` of the arm columns of the frame Jacobian, expressed in the vehicle
    frame ([linear; angular], so rows 0-2 are position, 3-5 orientation).  The Jacobian of
    w with respect to q is analytic, from the derivative of J_r (vehicle columns are zero:
    w depends on q only).  For the paper's planar arm, whose position Jacobian has rank 2, use
    ``rows=(0, 2, 4)`` (x, z and the rotation about y in the arm's plane): then
    w = l_1 l_2 |sin q_2|, the paper's measure q_2 (Section 4).
    """

    @dataclass(frozen=True)
    class Params:
        minimum: float                       # w_min (in the units of w)
        gain: float = 1.0                    # [1/s]
        frame: int | str | None = None       # frame name or id; None: the end effector
        rows: tuple[int, ...] = (0, 1, 2)    # rows of J kept, [linear; angular]
        margin: float = 0.0                  # a lower w returns to minimum + margin
        band: float = 0.0                    # closed form's activation band (units of w)
        name: str | None = None              # label in results

    def __init__(self, minimum: float, gain: Any = 1.0, *, frame: str | int | None = None,
                 rows: Sequence[int] = (0, 1, 2), margin: Any = 0.0, band: Any = 0.0,
                 name: str | None = None) -> None:
        super().__init__(1, minimum, math.inf, gain, margin=margin, band=band,
                         name=name or "manipulability")
        self.frame = frame
        self.rows = np.array(rows, dtype=int)
        if self.rows.size == 0 or np.any((self.rows < 0) | (self.rows > 5)):
            raise ConfigError(f"rows must be indices in [0, 6); got {list(rows)}.")
        self._scratch: tuple | None = None

    def _setup(self, kin: Kinematics) -> tuple:
        if self._scratch is None or self._scratch[0] is not kin.model:
            fid = (int(kin.system.end_effector_frame) if self.frame is None
                   else kin.frame_id(self.frame))
            q0 = pin.neutral(kin.model)  # vehicle at the origin: LWA axes = vehicle axes
            self._scratch = (kin.model, kin.model.createData(), fid, q0)
        return self._scratch

    def _measure(self, model: pin.Model, data: pin.Data, fid: int, q: np.ndarray) -> float:
        pin.computeJointJacobians(model, data, q)
        J = pin.getFrameJacobian(model, data, fid, _LWA)[self.rows, 6:]
        return math.sqrt(max(0.0, float(np.linalg.det(J @ J.T))))

    def measure(self, kin: Kinematics) -> float:
        """w at the state of ``kin``."""
        model, data, fid, q0 = self._setup(kin)
        q0[7:] = kin.q_pin[7:]
        return self._measure(model, data, fid, q0)

    def compute_value(self, kin: Kinematics) -> np.ndarray:
        return np.array([self.measure(kin)])

    def compute_jacobian(self, kin: Kinematics) -> np.ndarray:
        """dw/dq = w tr((J_r J_r^T)^-1 J_r (dJ_r/dq_i)^T) per joint, with dJ/dq_i analytic
        (:func:`arm_jacobian_derivatives`); zero where the arm is singular (w = 0)."""
        model, data, fid, q0 = self._setup(kin)
        q0[7:] = kin.q_pin[7:]
        pin.computeJointJacobians(model, data, q0)
        pin.updateFramePlacement(model, data, fid)
        J_full = pin.getFrameJacobian(model, data, fid, _LWA)
        J = J_full[self.rows, 6:]
        A = J @ J.T
        out = np.zeros((1, kin.nv))
        det = float(np.linalg.det(A))
        if det <= 0.0:
            return out
        w = math.sqrt(det)
        dJ = arm_jacobian_derivatives(model, data, fid, J_full)[:, self.rows, 6:]
        weight = np.linalg.solve(A, J)                   # A^-1 J_r
        out[0, 6:] = w * np.einsum("rc,irc->i", weight, dJ)
        return out


def arm_jacobian_derivatives(model: pin.Model, data: pin.Data, fid: int,
                             J: np.ndarray) -> np.ndarray:
    """dJ/dq_i of a frame's LOCAL_WORLD_ALIGNED Jacobian ``J`` (6, nv) with respect to each
    revolute arm joint i, the vehicle held fixed, shape (n, 6, nv).

    Column j of J is [w_j x (p - p_j); w_j] (w_j the joint's axis, p_j its origin, p the
    frame's origin, world axes).  Turning joint i moves what it supports:
    dw_j = w_i x w_j, dp_j = w_i x (p_j - p_i) when i supports j, and dp = w_i x (p - p_i).
    Needs the joint placements and Jacobians of ``data`` (computeJointJacobians) and the
    frame's placement.
    """
    p = data.oMf[fid].translation
    arm = [j for j in range(1, model.njoints) if model.joints[j].idx_v >= 6]
    columns = [model.joints[j].idx_v for j in arm]
    origins = {j: data.oMi[j].translation for j in arm}
    frame_joint = model.frames[fid].parentJoint
    out = np.zeros((len(arm), 6, J.shape[1]))
    for k, i in enumerate(arm):
        w_i, p_i = J[3:, columns[k]], origins[i]
        if i not in model.supports[frame_joint]:
            continue                                   # joint i does not move the frame
        dp = np.cross(w_i, p - p_i)
        for j, c in zip(arm, columns, strict=True):
            w_j, p_j = J[3:, c], origins[j]
            if j not in model.supports[frame_joint]:
                continue                               # column j is zero
            if i in model.supports[j]:                 # i moves joint j (or is j)
                dw_j = np.cross(w_i, w_j)
                dp_j = np.cross(w_i, p_j - p_i)
            else:
                dw_j = np.zeros(3)
                dp_j = np.zeros(3)
            out[k, :3, c] = np.cross(dw_j, p - p_j) + np.cross(w_j, dp - dp_j)
            out[k, 3:, c] = dw_j
    return out
