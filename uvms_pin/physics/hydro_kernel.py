"""The hydrodynamic wrench of every body in its link frame, as one compiled loop (numba).

For body b with link rotation R (link axes to inertial axes), twist nu = [v; w] in its
link frame, Jdot_b zeta = a_bias and an inertial current v_c (Fossen 2011; signs and
switches as in :mod:`uvms_pin.physics.hydrodynamics`):

    nu_r = nu - [R^T v_c; 0] = [v_r; w]            velocity relative to the water
    p    = M_A nu_r = [p_1; p_2]
    w_b  = - M_A (a_bias + [w x R^T v_c; 0])       added mass, bias part (eq. 6.43)
           - [w x p_1; w x p_2 + v_r x p_1]        -C_A(nu_r) nu_r = -nu_r x* p (Thm 3.2, 6.43)
           - D_l nu_r                              linear damping (eq. 6.59)
           - diag(d_q) |nu_r| nu_r                 quadratic damping (eq. 6.59)
           - rho g V [z_b; r_b x z_b]              buoyancy, z_b = R^T e_z (NED, eq. 4.6)

and the body receives f_b w_b, f_b its submerged fraction (1 unless the free surface cuts
it).  The acceleration part M_A zeta_dot is in the mass matrix, not here.  With a current
constant over a step, d/dt (R^T v_c) = -w x R^T v_c, hence the [w x R^T v_c; 0] term.

Plain loops over 3- and 6-vectors: on arrays this small NumPy's cost is its per-call
overhead, which a compiled loop does not have, and the loop reads as the formula.
``cache=True`` keeps the machine code in ``__pycache__`` next to this file (numba's user
cache directory when that is read only; ``NUMBA_CACHE_DIR`` overrides both).
``no_cfunc_wrapper``: numba builds no C-callable wrapper, only the Python one the kernels
are called through, one function fewer to compile each (a fresh install compiles every
kernel in its first run: benchmarks/bench_compile.py times each).
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, error_model="numpy", no_cfunc_wrapper=True)
def _add_matvec(M: np.ndarray, x: np.ndarray, scale: float, out: np.ndarray) -> None:
    """out += scale M x (6x6 times 6)."""
    for i in range(6):
        s = 0.0
        for j in range(6):
            s += M[i, j] * x[j]
        out[i] += scale * s


@numba.njit(cache=True, error_model="numpy", no_cfunc_wrapper=True)
def _add_cross(a: np.ndarray, b: np.ndarray, scale: float, out: np.ndarray) -> None:
    """out += scale (a x b) for 3-vectors."""
    out[0] += scale * (a[1] * b[2] - a[2] * b[1])
    out[1] += scale * (a[2] * b[0] - a[0] * b[2])
    out[2] += scale * (a[0] * b[1] - a[1] * b[0])


@numba.njit(cache=True, error_model="numpy", no_cfunc_wrapper=True)
def body_wrenches(M_A: np.ndarray, D_l: np.ndarray, d_q: np.ndarray, r_b: np.ndarray,
                  weight_of_water: np.ndarray,
                  added_mass: bool, added_coriolis: bool, linear_damping: bool,
                  quadratic_damping: bool, buoyancy: bool, current: bool,
                  rotations: np.ndarray, rotation_rows: np.ndarray, nu: np.ndarray,
                  a_bias: np.ndarray, v_c: np.ndarray, fraction: np.ndarray,
                  out: np.ndarray) -> None:
    """Every body's hydrodynamic wrench f_b w_b (module docstring), link frame, into ``out``.

    Args:
        M_A, D_l: (nb, 6, 6) added mass and linear damping (positive semidefinite).
        d_q: (nb, 6) quadratic damping coefficients (>= 0).
        r_b: (nb, 3) centres of buoyancy, link frames [m].
        weight_of_water: (nb,) rho g V [N].
        added_mass: the term -M_A (a_bias + [w x R^T v_c; 0]).
        added_coriolis: the term -C_A(nu_r) nu_r.
        linear_damping, quadratic_damping, buoyancy: those terms.
        current: nu_r = nu - [R^T v_c; 0]; off: still water, nu_r = nu and no current term.
        rotations: (k, 3, 3) rotations, link axes to inertial; body b's is
            ``rotations[rotation_rows[b]]``.
        nu, a_bias: (nb, 6) body twists and Jdot_b zeta, link frames.
        v_c: (3,) the current's velocity, inertial axes [m/s].
        fraction: (nb,) submerged fractions f_b.
        out: (nb, 6) the wrenches [N, N m].
    """
    nu_c = np.zeros(3)            # R^T v_c (zero in still water)
    z_b = np.empty(3)             # R^T e_z
    nu_r = np.empty(6)            # [v_r; w]
    acc = np.empty(6)             # a_bias + [w x R^T v_c; 0]
    p = np.empty(6)               # M_A nu_r
    w = np.empty(6)               # w_b
    for b in range(nu.shape[0]):
        R = rotations[rotation_rows[b]]
        for j in range(3):        # (R^T x)_j = sum_i R_ij x_i
            if current:
                nu_c[j] = R[0, j] * v_c[0] + R[1, j] * v_c[1] + R[2, j] * v_c[2]
            z_b[j] = R[2, j]
        for k in range(6):
            nu_r[k] = nu[b, k]
            w[k] = 0.0
        for k in range(3):
            nu_r[k] -= nu_c[k]
        v_r, omega = nu_r[:3], nu_r[3:]
        if added_mass:                          # -M_A (a_bias + [w x R^T v_c; 0])
            for k in range(6):
                acc[k] = a_bias[b, k]
            _add_cross(omega, nu_c, 1.0, acc[:3])
            _add_matvec(M_A[b], acc, -1.0, w)
        if added_coriolis:                      # -[w x p_1; w x p_2 + v_r x p_1]
            for k in range(6):
                p[k] = 0.0
            _add_matvec(M_A[b], nu_r, 1.0, p)
            _add_cross(omega, p[:3], -1.0, w[:3])
            _add_cross(omega, p[3:], -1.0, w[3:])
            _add_cross(v_r, p[:3], -1.0, w[3:])
        if linear_damping:                      # -D_l nu_r
            _add_matvec(D_l[b], nu_r, -1.0, w)
        if quadratic_damping:                   # -diag(d_q) |nu_r| nu_r
            for k in range(6):
                w[k] -= d_q[b, k] * abs(nu_r[k]) * nu_r[k]
        if buoyancy:                            # -rho g V [z_b; r_b x z_b]
            for k in range(3):
                w[k] -= weight_of_water[b] * z_b[k]
            _add_cross(r_b[b], z_b, -weight_of_water[b], w[3:])
        for k in range(6):
            out[b, k] = fraction[b] * w[k]
