"""The full regressor of the virtual-decomposition controller: rigid body, buoyancy, added mass
and damping parameters per body, and the scratch of the recursion."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .gains import group_columns

if TYPE_CHECKING:
    from ...sim.system import System



#: parameter groups of the ``full`` regressor, per body, in order (name, size)
FULL_GROUPS: tuple[tuple[str, int], ...] = (
    ("mass", 1), ("first_moment", 3), ("rotational_inertia", 6),   # pin dynamic parameters
    ("buoyancy", 1), ("buoyancy_moment", 3),                       # B, B r_b
    ("added_mass", 21), ("linear_damping", 21))                    # upper triangles, 6x6
FULL_COLUMNS = group_columns(FULL_GROUPS)
FULL_SIZE = sum(size for _, size in FULL_GROUPS)
#: Pinocchio's 10 dynamic parameters (``Inertia.toDynamicParameters``): the first 3 groups
_PIN_DYNAMIC = slice(FULL_COLUMNS["mass"].start, FULL_COLUMNS["rotational_inertia"].stop)
#: per hydrodynamic link (its own frame): the diagonal quadratic damping
QUADRATIC_GROUP = ("quadratic_damping", 6)
_SYM_K, _SYM_L = np.triu_indices(6)
_SYM_BASIS = np.zeros((_SYM_K.size, 6, 6))   # sym(M) = sum_c M_c _SYM_BASIS[c]
_SYM_BASIS[np.arange(_SYM_K.size), _SYM_K, _SYM_L] = 1.0
_SYM_BASIS[np.arange(_SYM_K.size), _SYM_L, _SYM_K] = 1.0


def full_parameters(system: System) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """True parameters of the ``full`` regressor.

    Returns:
        theta (nb, 56): per body, columns :data:`FULL_COLUMNS`: pin dynamic parameters (10,
            about the joint origin); B, B r_b (4); added mass M_A (21) and linear damping
            D_l (21), upper triangles, summed over the body's links as X^T M X (X: joint ->
            link motion transform);
        quad (nh, 6): quadratic damping of each hydrodynamic link (its frame);
        link_body (nh,): body index of each hydrodynamic link;
        X_link (nh, 6, 6): motion transform joint frame -> link frame.
    Term switches of the config (weight, buoyancy, added mass, damping) are honoured.
    """
    model, hydro = system.model, system.hydro
    columns = FULL_COLUMNS
    nb = model.njoints - 1
    theta = np.zeros((nb, FULL_SIZE))
    for j in range(1, model.njoints):
        theta[j - 1, _PIN_DYNAMIC] = model.inertias[j].toDynamicParameters()
    nh = hydro.nb
    quad = np.zeros((nh, QUADRATIC_GROUP[1]))
    link_body = np.zeros(nh, dtype=int)
    X_link = np.zeros((nh, 6, 6))
    M_A = np.zeros((nb, 6, 6))
    D_l = np.zeros((nb, 6, 6))
    for b, fid in enumerate(hydro.frame_ids):
        frame = model.frames[int(fid)]
        k = frame.parentJoint - 1
        link_body[b] = k
        X = frame.placement.inverse().toActionMatrix()
        X_link[b] = X
        if hydro.terms.buoyancy:
            theta[k, columns["buoyancy"]] += hydro.buoyancy[b]
            theta[k, columns["buoyancy_moment"]] += (hydro.buoyancy[b]
                                                     * frame.placement.act(hydro.r_b[b]))
        if hydro.terms.added_mass:
            M_A[k] += X.T @ hydro.M_A[b] @ X
        if hydro.terms.linear_damping:
            D_l[k] += X.T @ hydro.D_l[b] @ X
        if hydro.terms.quadratic_damping:
            quad[b] = hydro.d_q[b]
    theta[:, columns["added_mass"]] = M_A[:, _SYM_K, _SYM_L]
    theta[:, columns["linear_damping"]] = D_l[:, _SYM_K, _SYM_L]
    return theta, quad, link_body, X_link


@dataclass(slots=True)
class _VdScratch:
    """Buffers of :meth:`VirtualDecompositionController.compute`, and views into the
    controller's arrays made once (a NumPy view costs about as much as a small operation).
    nb bodies, n_par parameters per body (4 restoring or 56 full)."""

    dp: np.ndarray              # (nb, 3) p_d,i - p_i, world frame [m]
    e_ee: np.ndarray            # (6,) view of e on the end-effector body [m, -]
    f_r_ee: np.ndarray          # (6,) view of f_r on the end-effector body [N, N m]
    f_regressor: np.ndarray     # (nb, 6) Y'_i theta_hat_i [N, N m] (eq. 24, 26)
    theta_step: np.ndarray      # (nb, n_par) Y'_i^T s_i, scaled in place to the Euler step
    dp_vehicle_xy: np.ndarray   # (2,) view of dp[0, :2]: vehicle x, y error [m]
    xi_xy: np.ndarray           # (2,) view of xi[:2] [m s]
    f_r_vehicle_lin: np.ndarray  # (3,) view of f_r[0, :3] [N]
    R_vehicle: np.ndarray       # (3, 3) view of R[0]


@dataclass(slots=True)
class _FullScratch:
    """Buffers of :meth:`VirtualDecompositionController._full_regressor`; nb bodies, nh
    hydrodynamic links."""

    skew: np.ndarray            # (nb, 3, 3) S(x) of the vector at hand (zero diagonal)
    L: np.ndarray               # (nb, 3, 6) L(x) of the vector at hand (see _fill_L)
    motion_cross: np.ndarray    # (nb, 6, 6) v_i x* (force cross-product matrix) [1/s]
    w_err: np.ndarray           # (nb, 3) w~_i = w_d,i - R~_i^T w_i [rad/s] (eq. 22)
    cross_lhs: np.ndarray       # (3 nb, 3) left factors of the three cross products below
    cross_rhs: np.ndarray       # (3 nb, 3) their right factors
    cross_out: np.ndarray       # (3 nb, 3) the products, viewed as the next three:
    w_x_e_pos: np.ndarray       # (nb, 3) w_i x R_i^T (p_d,i - p_i) [m/s]
    eps_x_w_err: np.ndarray     # (nb, 3) eps~_i x w~_i [rad/s]
    w_x_v_lin: np.ndarray       # (nb, 3) w_i x v_lin,i [m/s^2]
    f_quad: np.ndarray          # (nh, 6) Yq_l quad_hat_l, body frame [N, N m]
    s_link: np.ndarray          # (nh, 6) s of each hydrodynamic link's body [m/s, rad/s]
    quad_step: np.ndarray       # (nh, 6) Yq_l^T s (quad_hat's rate over its gain)

    @classmethod
    def zeros(cls, nb: int, nh: int) -> _FullScratch:
        cross_out = np.zeros((3 * nb, 3))
        return cls(skew=np.zeros((nb, 3, 3)), L=np.zeros((nb, 3, 6)),
                   motion_cross=np.zeros((nb, 6, 6)), w_err=np.zeros((nb, 3)),
                   cross_lhs=np.zeros((3 * nb, 3)), cross_rhs=np.zeros((3 * nb, 3)),
                   cross_out=cross_out, w_x_e_pos=cross_out[:nb],
                   eps_x_w_err=cross_out[nb:2 * nb], w_x_v_lin=cross_out[2 * nb:],
                   f_quad=np.zeros((nh, 6)), s_link=np.zeros((nh, 6)),
                   quad_step=np.zeros((nh, 6)))
