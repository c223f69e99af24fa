"""Paper coordinates and their maps (eq. 1-5, 18, 22).

The one place where the paper's variables meet Pinocchio's:

* paper pose eta = [x y z phi theta psi] (ZYX Euler, NED) and joint angles q;
* Pinocchio configuration ``q_pin = [x y z qx qy qz qw q_1 ... q_n]``;
* paper velocity zeta = [nu_1 nu_2 qdot] is exactly Pinocchio's ``v`` for a free-flyer
  root, because Pinocchio expresses the free-flyer velocity in the body frame.

Euler singularity: at theta = +-90 deg the matrix J_k,o of eq. 2 is singular.
:func:`rotation_to_euler` is still well defined there (only phi -+ psi is determined, and
Pinocchio's ``matrixToRpy`` returns one valid split); :func:`euler_rates_from_body_rates`
raises :class:`SingularityError`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..errors import SingularityError, StateError

#: |cos theta| below which J_k,o (eq. 2) is treated as singular.
EULER_SINGULARITY_TOL = 1e-9
#: tolerance on | ||Q|| - 1 | for a quaternion to count as normalised.
QUATERNION_NORM_TOL = 1e-6


def check_finite(name: str, value: np.ndarray) -> None:
    """Raise StateError if ``value`` holds NaN or Inf."""
    if not np.all(np.isfinite(value)):
        bad = np.flatnonzero(~np.isfinite(np.asarray(value, dtype=float).ravel()))
        raise StateError(f"{name} holds a non-finite value at index {bad.tolist()}: {value!r}. "
                         "Expected finite numbers.")


def as_vector(name: str, value, size: int) -> np.ndarray:
    """Return ``value`` as a finite 1-D float vector of length ``size``, or raise StateError
    (a matrix is not flattened)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise StateError(f"{name}: expected {size} numbers, got {value!r} ({exc}).") from exc
    if arr.ndim != 1 or arr.size != size:
        raise StateError(f"{name} has shape {arr.shape}; expected a vector of {size} "
                         "entries.")
    check_finite(name, arr)
    return arr


def euler_to_rotation(eta2: np.ndarray) -> np.ndarray:
    """R_B^I from ZYX Euler angles [phi theta psi]: R = Rz(psi) Ry(theta) Rx(phi) (Fossen 2.18)."""
    return pin.rpy.rpyToMatrix(float(eta2[0]), float(eta2[1]), float(eta2[2]))


def rotation_to_euler(R: np.ndarray) -> np.ndarray:
    """ZYX Euler angles [phi theta psi] of R_B^I, with theta in [-pi/2, pi/2].

    At theta = +-pi/2 only phi -+ psi is defined; Pinocchio's ``matrixToRpy`` then
    returns one valid solution, so the map is well defined but not continuous there.
    """
    return np.asarray(pin.rpy.matrixToRpy(R))


def J_ko(eta2: np.ndarray) -> np.ndarray:
    """J_k,o(eta_2) of eq. 2: nu_2 = J_k,o eta2_dot (body angular velocity from Euler rates)."""
    phi, theta = float(eta2[0]), float(eta2[1])
    sp, cp, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    return np.array([[1.0, 0.0, -st],
                     [0.0, cp, ct * sp],
                     [0.0, -sp, ct * cp]])


def J_k(eta2: np.ndarray, n_joints: int) -> np.ndarray:
    """J_k(eta_2) of eq. 1: zeta = J_k [eta1_dot; eta2_dot; qdot], shape (6+n, 6+n)."""
    out = np.zeros((6 + n_joints, 6 + n_joints))
    out[:3, :3] = euler_to_rotation(eta2).T  # R_I^B
    out[3:6, 3:6] = J_ko(eta2)
    out[6:, 6:] = np.eye(n_joints)
    return out


def euler_rates_from_body_rates(eta2: np.ndarray, nu2: np.ndarray) -> np.ndarray:
    """eta2_dot = J_k,o^-1 nu_2 (inverse of eq. 2).

    Raises:
        SingularityError: at theta = +-90 deg, where J_k,o is singular.
    """
    if abs(np.cos(eta2[1])) < EULER_SINGULARITY_TOL:
        raise SingularityError(f"pitch theta = {np.degrees(eta2[1]):.6f} deg is at the Euler "
                               "singularity (+-90 deg): Euler rates are undefined. Use the "
                               "quaternion state (Pinocchio's q) instead.")
    return np.linalg.solve(J_ko(eta2), nu2)


def quaternion_to_rotation(quat_xyzw, out: np.ndarray | None = None) -> np.ndarray:
    """Rotation matrix of a unit quaternion [x y z w] (Pinocchio's order), in plain floats."""
    x, y, z, w = (float(c) for c in quat_xyzw)
    R = np.empty((3, 3)) if out is None else out
    R[:] = ((1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
            (2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
            (2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)))
    return R


def paper_to_pin_q(eta: np.ndarray, q_joints: np.ndarray) -> np.ndarray:
    """Pinocchio configuration [x y z qx qy qz qw q] from eta (ZYX Euler) and joint angles."""
    quat = pin.Quaternion(euler_to_rotation(eta[3:6]))
    quat.normalize()
    return np.concatenate([eta[:3], quat.coeffs(), q_joints])


def pin_q_to_paper(q_pin: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(eta, q_joints) from a Pinocchio configuration."""
    eta = np.concatenate([q_pin[:3], rotation_to_euler(quaternion_to_rotation(q_pin[3:7]))])
    return eta, np.array(q_pin[7:], dtype=float)


def check_quaternion(name: str, q_pin: np.ndarray) -> None:
    """Raise StateError if the free-flyer quaternion in ``q_pin`` is not unit norm."""
    norm = float(np.linalg.norm(q_pin[3:7]))
    if abs(norm - 1.0) > QUATERNION_NORM_TOL:
        raise StateError(f"{name}: the vehicle quaternion {q_pin[3:7].tolist()} has norm "
                         f"{norm:.9f}; expected a unit quaternion (|norm - 1| <= "
                         f"{QUATERNION_NORM_TOL}). Normalise it first.")


def quaternion_attitude_error(quat_desired_xyzw: np.ndarray,
                              quat_xyzw: np.ndarray) -> np.ndarray:
    """Attitude error eps~ of eq. 18 and 22, expressed in the body frame.

    eps~ = eta eps_d - eta_d eps - S(eps) eps_d, the vector part of Q^-1 * Q_d, with
    the sign chosen for the shortest rotation (scalar part >= 0).  For small errors it is
    half the rotation vector that takes the body to the desired attitude.
    """
    ex, ey, ez, ew = (float(v) for v in quat_xyzw)
    dx, dy, dz, dw = (float(v) for v in quat_desired_xyzw)
    sign = -1.0 if ew * dw + ex * dx + ey * dy + ez * dz < 0.0 else 1.0
    # eta eps_d - eta_d eps - eps x eps_d, written out (np.cross costs ~20 us)
    return sign * np.array([ew * dx - dw * ex - (ey * dz - ez * dy),
                            ew * dy - dw * ey - (ez * dx - ex * dz),
                            ew * dz - dw * ez - (ex * dy - ey * dx)])


def attitude_error_inertial(quat_desired_xyzw: Sequence[float],
                            placement: pin.SE3) -> np.ndarray:
    """R eps~: the attitude error of eq. 18 and 22 in inertial axes, for a body at
    ``placement`` (its quaternion Q from Pinocchio's ``SE3ToXYZQUAT``).

    R vec(Q^-1 * Q_d) = vec(Q_d * Q^-1) = eta eps_d - eta_d eps - eps_d x eps: eq. 18's
    product with the factors swapped, with the sign of the shortest rotation (scalar part
    eta eta_d + eps^T eps_d >= 0), as :func:`quaternion_attitude_error` followed by R.
    Written out in floats: a quarter of the cost of Pinocchio's quaternion objects here.
    """
    dx, dy, dz, dw = quat_desired_xyzw
    _, _, _, ex, ey, ez, ew = pin.SE3ToXYZQUAT(placement).tolist()
    sign = -1.0 if dw * ew + dx * ex + dy * ey + dz * ez < 0.0 else 1.0
    return np.array([sign * (ew * dx - dw * ex - (dy * ez - dz * ey)),
                     sign * (ew * dy - dw * ey - (dz * ex - dx * ez)),
                     sign * (ew * dz - dw * ez - (dx * ey - dy * ex))])


def rotation_to_quaternion_xyzw(R: np.ndarray) -> np.ndarray:
    """Unit quaternion [x y z w] of a rotation matrix."""
    quat = pin.Quaternion(R)
    quat.normalize()
    return np.array(quat.coeffs())
