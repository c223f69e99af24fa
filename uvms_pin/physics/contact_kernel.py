"""The contact planes' penetrations and forces (eq. 11-12), as compiled loops (numba).

Plane i acts on a contact frame at x (inertial axes) with unit normal n_i into the
environment, offset n_i^T x_e,i, stiffness k_i and damping c_i:

    delta_i = n_i^T x - n_i^T x_e,i                          penetration (eq. 11)
    f_i     = (k_i delta_i + c_i n_i^T x_dot) n_i             if delta_i > 0 and that > 0,
            = 0                                               else (a plane never pulls)

f_i is the force on the environment (eq. 12); the robot receives -J_pos^T f_i (eq. 10),
J_pos the frame's linear Jacobian, inertial axes.  :func:`penetrations` runs over all
planes and says which frames touch; the caller asks Pinocchio for a touching frame's
Jacobian (and, for a damped plane, its velocity) and :func:`frame_forces` adds that frame's
planes.  ``cache=True`` and ``no_cfunc_wrapper``: see :mod:`uvms_pin.physics.hydro_kernel`.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, error_model="numpy", no_cfunc_wrapper=True)
def penetrations(positions: np.ndarray, frame_ids: np.ndarray, plane_frames: np.ndarray,
                 normals: np.ndarray, offsets: np.ndarray, delta: np.ndarray,
                 forces: np.ndarray, touching: np.ndarray) -> bool:
    """delta_i = n_i^T x - n_i^T x_e,i of every plane (eq. 11) into ``delta``; zero ``forces``.

    Args:
        positions: (n_frames_model, 3) frame origins, inertial axes [m].
        frame_ids: (n_contact_frames,) rows of ``positions`` of the contact frames.
        plane_frames: (n,) contact frame k (an index of ``frame_ids``) of each plane.
        normals: (n, 3) unit normals; offsets: (n,) n_i^T x_e,i [m].
        delta: (n,) out, penetrations [m].
        forces: (n, 3) out, set to zero.
        touching: (n_contact_frames,) out, whether a plane of frame k has delta > 0.

    Returns:
        Whether any plane has delta > 0.
    """
    touching[:] = False
    any_touching = False
    for i in range(normals.shape[0]):
        k = plane_frames[i]
        x = positions[frame_ids[k]]
        n = normals[i]
        delta[i] = n[0] * x[0] + n[1] * x[1] + n[2] * x[2] - offsets[i]
        forces[i, :] = 0.0
        if delta[i] > 0.0:
            touching[k] = True
            any_touching = True
    return any_touching


@numba.njit(cache=True, error_model="numpy", no_cfunc_wrapper=True)
def frame_forces(planes: np.ndarray, delta: np.ndarray, normals: np.ndarray,
                 stiffness: np.ndarray, damping: np.ndarray, velocity: np.ndarray,
                 jacobian: np.ndarray, forces: np.ndarray, generalized: np.ndarray,
                 add_generalized: bool) -> None:
    """f_i = (k_i delta_i + c_i n_i^T x_dot) n_i, never pulling (eq. 11-12), for the planes
    of one frame; with ``add_generalized``, generalized -= J_pos^T f_i (eq. 10).

    Args:
        planes: the planes i acting on the frame.
        delta: (n,) their penetrations (from :func:`penetrations`) [m].
        normals: (n, 3); stiffness, damping: (n,) k_i [N/m], c_i [N s/m].
        velocity: (3,) the frame's linear velocity x_dot, inertial axes (read only for a
            damped plane) [m/s].
        jacobian: (6, nv) the frame's Jacobian, LOCAL_WORLD_ALIGNED; rows 0-2 are J_pos
            (read only with ``add_generalized``).
        forces: (n, 3) out, f_i of these planes [N] (the others untouched).
        generalized: (nv,) in/out.
    """
    for i in planes:
        if delta[i] <= 0.0:
            continue
        n = normals[i]
        magnitude = stiffness[i] * delta[i]
        if damping[i] > 0.0:
            magnitude += damping[i] * (n[0] * velocity[0] + n[1] * velocity[1]
                                       + n[2] * velocity[2])
        if magnitude <= 0.0:
            continue                                    # a plane never pulls
        for r in range(3):
            forces[i, r] = magnitude * n[r]
        if add_generalized:
            f = forces[i]
            for j in range(generalized.shape[0]):       # -= J_pos^T f
                generalized[j] -= jacobian[0, j] * f[0] + jacobian[1, j] * f[1] \
                    + jacobian[2, j] * f[2]
