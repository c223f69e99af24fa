"""Compiled kernels of the adaptive virtual-decomposition law (eq. 21-28), body by body.

The per-body arithmetic of :class:`~uvms_pin.control.motion.VirtualDecompositionController`
as plain loops over the nb bodies (vehicle 0, links 1..n), compiled by numba
(``cache=True``: the machine code is kept in ``__pycache__`` and reloaded by later runs).
Pinocchio's calls (the forward kinematics before, the RNEA backward pass of eq. 28-30
after) stay in Python.  Arrays are per body, in the body's frame, spatial vectors in
Pinocchio's order [linear; angular] (rows 0-2 and 3-5 of a 6-vector or of a regressor).

* :func:`body_errors`: e_i (eq. 22), s_i (eq. 21, 23) and the norms the telemetry reports;
* :func:`restoring_forces`: the restoring regressor Y'_i of Section 4, f_r,i (eq. 24, 26)
  and Y'_i^T s_i (eq. 25, 27);
* :func:`estimate_update`: theta_hat += dt K_theta^-1 Y'^T s (eq. 25, 27, explicit Euler)
  with the projection on [lo, hi].

Each kernel writes into the caller's buffers and returns nothing.

Kept short to compile (issue 27: a first run compiles every kernel): the robust quaternion
extraction is written into body_errors rather than called (a helper function is compiled on
its own, and its array of four it created is NumPy code to compile too), in the same
arithmetic, so the results are bit for bit the same; ``no_cfunc_wrapper``: see
:mod:`uvms_pin.physics.hydro_kernel`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .attitude import _ETA_FALLBACK as ETA_FALLBACK
from .restoring import RESTORING_COLUMNS

#: the columns of theta_i = [W - B, W r_g - B r_b] (restoring.RESTORING_GROUPS)
NET_WEIGHT = RESTORING_COLUMNS["net_weight"].start
NET_MOMENT = RESTORING_COLUMNS["net_moment"].start


@numba.njit(cache=True, error_model="numpy", no_cfunc_wrapper=True)
def body_errors(R: np.ndarray, p: np.ndarray, v: np.ndarray, R_d: np.ndarray,
                p_d: np.ndarray, v_d: np.ndarray, lam: np.ndarray, Rt: np.ndarray,
                dp: np.ndarray, e: np.ndarray, eta: np.ndarray, s: np.ndarray,
                e_norm: np.ndarray) -> None:
    """e_i (eq. 22) and s_i (eq. 21, 23) of every body, from its measured pose and twist
    (R_i, p_i world frame; v_i body frame) and its reference ones (R_d,i, p_d,i, v_d,i).

    Writes Rt (nb, 3, 3) R_i^T R_d,i; dp (nb, 3) p_d,i - p_i (world); e (nb, 6)
    [R_i^T (p_d,i - p_i); eps~_i]; eta (nb,) eta~_i; s (nb, 6) v_d,i - v_i + Lambda_i e_i
    (lam: the diagonal of Lambda_i); e_norm (nb, 2) |R_i^T (p_d,i - p_i)| and |eps~_i|.

    eps~_i, eta~_i: the quaternion of R~_i = R_i^T R_d,i (Q_i^-1 * Q_d,i, body frame) with
    eta~ >= 0 (the shortest rotation), as :class:`~.attitude.AttitudeError`:
    eta~ = sqrt(1 + tr R~) / 2, eps~ = vee(R~ - R~^T) / (4 eta~); when any body's eta~ is
    below ETA_FALLBACK (0.25, beyond ~150 deg) every body takes the robust extraction.
    """
    nb = R.shape[0]
    regular = True
    for b in range(nb):
        # R~_i = R_i^T R_d,i
        for i in range(3):
            for j in range(3):
                acc = 0.0
                for k in range(3):
                    acc += R[b, k, i] * R_d[b, k, j]
                Rt[b, i, j] = acc
        # eq. 22, position: R_i^T (p_d,i - p_i)
        for k in range(3):
            dp[b, k] = p_d[b, k] - p[b, k]
        for j in range(3):
            acc = 0.0
            for k in range(3):
                acc += dp[b, k] * R[b, k, j]
            e[b, j] = acc
        # eq. 22, attitude: eta~ from the trace, 0.5 sqrt(max(tr R~ + 1, 0))
        trace = Rt[b, 0, 0] + Rt[b, 1, 1] + Rt[b, 2, 2] + 1.0
        if trace < 0.0:  # not max(): its overload is one more function to compile
            trace = 0.0
        eta[b] = 0.5 * math.sqrt(trace)
        if not eta[b] >= ETA_FALLBACK:
            regular = False
    for b in range(nb):
        if regular:  # eps~ = vee(R~ - R~^T) / (4 eta~)
            e[b, 3] = (Rt[b, 2, 1] - Rt[b, 1, 2]) / eta[b] * 0.25
            e[b, 4] = (Rt[b, 0, 2] - Rt[b, 2, 0]) / eta[b] * 0.25
            e[b, 5] = (Rt[b, 1, 0] - Rt[b, 0, 1]) / eta[b] * 0.25
        else:  # near 180 deg: the robust extraction, in the hemisphere eta~ >= 0
            # the quaternion (x, y, z, w) of R~_i, in (e[b, 3:6], eta[b]): Eigen's
            # Quaternion(Matrix3) (Shepperd's largest-pivot method, as pin.Quaternion)
            t = Rt[b, 0, 0] + Rt[b, 1, 1] + Rt[b, 2, 2]
            if t > 0.0:
                t = math.sqrt(t + 1.0)
                eta[b] = 0.5 * t
                t = 0.5 / t
                e[b, 3] = (Rt[b, 2, 1] - Rt[b, 1, 2]) * t
                e[b, 4] = (Rt[b, 0, 2] - Rt[b, 2, 0]) * t
                e[b, 5] = (Rt[b, 1, 0] - Rt[b, 0, 1]) * t
            else:
                i = 0
                if Rt[b, 1, 1] > Rt[b, 0, 0]:
                    i = 1
                if Rt[b, 2, 2] > Rt[b, i, i]:
                    i = 2
                j = (i + 1) % 3
                k = (j + 1) % 3
                t = math.sqrt(Rt[b, i, i] - Rt[b, j, j] - Rt[b, k, k] + 1.0)
                e[b, 3 + i] = 0.5 * t
                t = 0.5 / t
                eta[b] = (Rt[b, k, j] - Rt[b, j, k]) * t
                e[b, 3 + j] = (Rt[b, j, i] + Rt[b, i, j]) * t
                e[b, 3 + k] = (Rt[b, k, i] + Rt[b, i, k]) * t
            # normalised, then turned into the hemisphere eta~ >= 0
            norm = math.sqrt(e[b, 3] * e[b, 3] + e[b, 4] * e[b, 4] + e[b, 5] * e[b, 5]
                             + eta[b] * eta[b])
            if norm > 0.0:
                for k in range(3, 6):
                    e[b, k] = e[b, k] / norm
                eta[b] = eta[b] / norm
            sign = -1.0 if eta[b] < 0.0 else 1.0
            for k in range(3, 6):
                e[b, k] = sign * e[b, k]
            eta[b] = sign * eta[b]
        # eq. 21, 23: s_i = v_d,i - v_i + Lambda_i e_i
        for k in range(6):
            s[b, k] = lam[b, k] * e[b, k] + v_d[b, k] - v[b, k]
        e_norm[b, 0] = math.sqrt(e[b, 0] * e[b, 0] + e[b, 1] * e[b, 1] + e[b, 2] * e[b, 2])
        e_norm[b, 1] = math.sqrt(e[b, 3] * e[b, 3] + e[b, 4] * e[b, 4] + e[b, 5] * e[b, 5])


@numba.njit(cache=True, error_model="numpy", no_cfunc_wrapper=True)
def restoring_forces(R: np.ndarray, e: np.ndarray, s: np.ndarray, theta_hat: np.ndarray,
                     k_v: np.ndarray, k_p: np.ndarray, ee_body: int, Y: np.ndarray,
                     f_r: np.ndarray, theta_step: np.ndarray) -> None:
    """The required force of every body with the restoring regressor (Section 4).

    Writes Y (nb, 6, 4) Y'_i = [[-z_i, 0], [0, S(z_i)]], z_i = R_i^T e_z (the third row of
    R_i), so that Y'_i theta_i = [-(W - B) z_i; z_i x (W r_g - B r_b)]; f_r (nb, 6)
    f_r,i = K_v,i s_i + Y'_i theta_hat_i (eq. 26), plus K_p e_n on the end-effector body
    ``ee_body`` (eq. 24; k_p the diagonal of K_p, k_v of K_v,i); theta_step (nb, 4)
    Y'_i^T s_i (theta_hat_i's rate over K_theta,i^-1, eq. 25, 27).
    """
    nb, n_par = theta_hat.shape
    for b in range(nb):
        # Y'_i: every entry written (the zero blocks too)
        for i in range(6):
            for j in range(n_par):
                Y[b, i, j] = 0.0
        z0, z1, z2 = R[b, 2, 0], R[b, 2, 1], R[b, 2, 2]
        Y[b, 0, NET_WEIGHT], Y[b, 1, NET_WEIGHT], Y[b, 2, NET_WEIGHT] = -z0, -z1, -z2
        m = NET_MOMENT  # S(z_i) a = z_i x a on the moment columns
        Y[b, 3, m + 1], Y[b, 3, m + 2] = -z2, z1
        Y[b, 4, m + 0], Y[b, 4, m + 2] = z2, -z0
        Y[b, 5, m + 0], Y[b, 5, m + 1] = -z1, z0
        # eq. 24, 26: f_r,i = K_v,i s_i (+ K_p e_n) + Y'_i theta_hat_i
        for i in range(6):
            f = k_v[b, i] * s[b, i]
            if b == ee_body:
                f += k_p[i] * e[b, i]
            acc = 0.0
            for j in range(n_par):
                acc += Y[b, i, j] * theta_hat[b, j]
            f_r[b, i] = f + acc
        # eq. 25, 27: Y'_i^T s_i
        for j in range(n_par):
            acc = 0.0
            for i in range(6):
                acc += Y[b, i, j] * s[b, i]
            theta_step[b, j] = acc


@numba.njit(cache=True, error_model="numpy", no_cfunc_wrapper=True)
def estimate_update(theta_hat: np.ndarray, theta_step: np.ndarray, gain: np.ndarray,
                    dt: float, lo: np.ndarray, hi: np.ndarray, saturated: np.ndarray) -> None:
    """theta_hat += dt K_theta^-1 Y'^T s (eq. 25, 27; explicit Euler over dt; gain the
    diagonal of K_theta^-1, theta_step = Y'^T s), then clipped to [lo, hi] (the projection;
    +-inf: none).  Writes saturated: 1.0 where the estimate sits on a bound, else 0.0.
    Any (k, m) arrays of estimates (the restoring or full theta_hat, the quadratic damping).
    """
    rows, cols = theta_hat.shape
    for r in range(rows):
        for c in range(cols):
            x = theta_hat[r, c] + theta_step[r, c] * gain[r, c] * dt
            if x < lo[r, c]:
                x = lo[r, c]
            elif x > hi[r, c]:
                x = hi[r, c]
            theta_hat[r, c] = x
            saturated[r, c] = 1.0 if (x <= lo[r, c] or x >= hi[r, c]) else 0.0
