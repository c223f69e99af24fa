"""The attitude error of eq. 18/22 (quaternion), batched over bodies."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

#: Below this scalar part of an error quaternion (rotation beyond ~150 deg) the batched
#: trace formula is replaced by Pinocchio's robust quaternion extraction.
_ETA_FALLBACK = 0.25


class AttitudeError:
    """eps~ of eq. 18/22 for k relative rotations Rt = R^T R_d, with its own buffers.

    eps~ is the vector part of the unit quaternion of Rt (Q^-1 * Q_d, body frame) with
    its scalar part eta~ >= 0 (shortest rotation), as
    :func:`uvms_pin.physics.kinematics.quaternion_attitude_error`:
    eta~ = sqrt(1 + tr Rt) / 2, eps~ = vee(Rt - Rt^T) / (4 eta~); beyond ~150 deg
    (eta~ < 0.25) Pinocchio's robust quaternion extraction is used instead.
    :func:`.vd_kernel.body_errors` computes the same, branch and hemisphere included, in
    compiled loops (tests/control/test_vd_kernel.py holds the two together).

    Args:
        Rt: the (k, 3, 3) array the rotations will be written into.
        eps: the (k, 3) array (or view) eps~ is written into.
    """

    def __init__(self, Rt: np.ndarray, eps: np.ndarray) -> None:
        self.Rt, self.eps = Rt, eps
        self.eta = np.ones(Rt.shape[0])
        self._eta_col = self.eta[:, None]
        # views made once: the diagonal, and (Rt[i, j], Rt[j, i], eps_k) of vee(Rt - Rt^T)
        self._diagonal = (Rt[:, 0, 0], Rt[:, 1, 1], Rt[:, 2, 2])
        self._vee = ((Rt[:, 2, 1], Rt[:, 1, 2], eps[:, 0]),
                     (Rt[:, 0, 2], Rt[:, 2, 0], eps[:, 1]),
                     (Rt[:, 1, 0], Rt[:, 0, 1], eps[:, 2]))

    def __call__(self) -> np.ndarray:
        """Update eps from Rt; return eta~ (k,) (a buffer)."""
        eta = self.eta
        r00, r11, r22 = self._diagonal
        np.add(r00, r11, out=eta)
        eta += r22
        eta += 1.0
        np.maximum(eta, 0.0, out=eta)
        np.sqrt(eta, out=eta)
        eta *= 0.5
        eps = self.eps
        for r_ij, r_ji, eps_k in self._vee:
            np.subtract(r_ij, r_ji, out=eps_k)
        if min(eta.tolist()) >= _ETA_FALLBACK:
            eps /= self._eta_col
            eps *= 0.25
            return eta
        Rt = self.Rt
        for k in range(Rt.shape[0]):  # near 180 deg: robust extraction, body by body
            quat = pin.Quaternion(Rt[k])
            quat.normalize()
            c = quat.coeffs()  # x y z w
            sign = -1.0 if c[3] < 0.0 else 1.0
            eps[k] = sign * c[:3]
            eta[k] = sign * c[3]
        return eta


def attitude_error(Rt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(eps~ (k, 3), eta~ (k,)) of relative rotations Rt = R^T R_d (k, 3, 3); see
    :class:`AttitudeError` (which reuses its buffers)."""
    Rt = np.ascontiguousarray(Rt, dtype=float)
    eps = np.zeros((Rt.shape[0], 3))
    eta = AttitudeError(Rt, eps)()
    return eps, eta.copy()
