"""Adaptive virtual-decomposition control (eq. 21-30)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Literal

import numpy as np
import pinocchio as pin

from ...physics.hydrodynamics import cross_rows
from ...physics.pinocchio_views import Stacked
from ..base import MotionController, MotionReference, register_motion_controller
from .gains import _check_gain, _fail, per_body, skew_rows
from .regressors import (
    _SYM_BASIS,
    FULL_COLUMNS,
    _FullScratch,
    _VdScratch,
    full_parameters,
)
from .restoring import _check_tree, restoring_parameters
from .vd_estimates import adaptation_gains, estimate_bounds, initial_estimates
from .vd_kernel import body_errors, estimate_update, restoring_forces

if TYPE_CHECKING:
    from ...physics.state import State
    from ...sim.measurement import Measurement
    from ...sim.system import System



@register_motion_controller("virtual_decomposition")
class VirtualDecompositionController(MotionController):
    """Adaptive virtual-decomposition control (eq. 21-30).

    For every body i (vehicle i = 0, links 1..n), from the reference motion
    (q_pin_r, zeta_r, zeta_r_dot) and the measured state (body frames):

        e_i = [R_i^T (p_d,i - p_i); eps~_i]                    (eq. 22)
        s_i = v_d,i - v_i + Lambda_i e_i                       (eq. 21, 23)
        f_r,i = Y'_i theta_hat_i + K_v,i s_i (+ K_p e_n on the end-effector body) (eq. 24, 26)
        theta_hat_i_dot = K_theta,i^-1 Y'_i^T s_i              (eq. 25, 27), explicit Euler

    The per-body arithmetic of e, s, the restoring regressor's f_r and the estimates'
    update runs in the compiled loops of :mod:`.vd_kernel` (compiled, or loaded from
    numba's cache, when the controller is built).

    The required forces are accumulated from the tip to the base, F_i = f_r,i +
    sum_children U_c^i F_c (eq. 29), giving tau_i = z_i^T F_i + k_vq,i qdot~_i (eq. 28) and
    f_0 = F_0 (eq. 30), by Pinocchio's RNEA backward pass (zero gravity and motion,
    f_ext,i = -f_r,i): O(n).

    Regressors Y'_i: ``restoring`` (default; Section 3.7 and 4: [W - B, W r_g - B r_b] per
    body, 16 parameters for the case study) or ``full`` (rigid body, buoyancy, added mass,
    linear and quadratic damping per body; with exact estimates, the inverse dynamics).
    ``armature_feedforward`` feeds I_a,i qddot_r,i forward on joints with an armature (off
    by default); ``integral_gain`` adds a horizontal integral action on the vehicle's
    position (Section 3.7, against a constant current); ``estimate_bound`` projects the
    estimates.  The parameters, the initial estimates and the measured effects of each
    option are in docs/motion_control.md ("Virtual decomposition: options").
    """

    integral_action = True

    @dataclass(frozen=True)
    class Params:
        lambda_p: tuple[float, ...] = (0.5, 2.0)     # lambda_p,i [1/s] (eq. 23)
        lambda_o: tuple[float, ...] = (0.5, 2.0)     # lambda_o,i [1/s] (eq. 23)
        k_v_linear: tuple[float, ...] = (400.0, 200.0)   # K_v,i linear [N s/m]
        k_v_angular: tuple[float, ...] = (400.0, 200.0)  # K_v,i angular [N m s/rad]
        k_p: float = 200.0                           # K_p,n position [N/m] (eq. 24)
        k_o: float = 200.0                           # K_p,n orientation [N m] (eq. 24)
        k_vq: tuple[float, ...] = (50.0,)            # k_vq,i [N m s/rad] (eq. 28)
        regressor: Literal["restoring", "full"] = "restoring"
        adaptation_force: tuple[float, ...] = (200.0, 20.0)    # K_theta^-1, W - B [N/m]
        adaptation_moment: tuple[float, ...] = (2000.0, 20.0)  # K_theta^-1, moments [N m]
        adaptation_full: Mapping[str, float] = field(  # group -> gain (regressor: full)
            default_factory=lambda: MappingProxyType({}))
        initial_error: float = 0.1                   # +- relative error of theta_hat(0)
        initial_factors: tuple[float, ...] = ()      # explicit theta_hat(0) / theta
        seed: int = 0                                # draws the factors
        estimate_bound: float | None = 1.0           # projection (see class doc); None: off
        integral_gain: float = 0.0                   # K_I [N/(m s)], horizontal (Sec. 3.7)
        armature_feedforward: bool = False           # tau_i += I_a,i qddot_r,i (class doc)

    def __init__(self, system: System, params: Params | None = None) -> None:
        super().__init__(system, params)
        _check_tree(system, self.name)
        p, name = self.params, self.name
        model = pin.Model(system.model)
        self.gravity = system.effective_gravity
        model.gravity = pin.Motion.Zero()
        self.model = model
        self.data = model.createData()       # measured kinematics, then the backward pass
        self.data_ref = model.createData()   # reference kinematics
        nb = model.njoints - 1
        self.nb = nb
        self.nv = model.nv
        n = system.n_joints
        # --------------------------------------------------------------- gains
        self.lam = np.zeros((nb, 6))
        self.lam[:, :3] = per_body(name, "lambda_p", p.lambda_p, nb)[:, None]
        self.lam[:, 3:] = per_body(name, "lambda_o", p.lambda_o, nb)[:, None]
        self.k_v = np.zeros((nb, 6))
        self.k_v[:, :3] = per_body(name, "k_v_linear", p.k_v_linear, nb, True)[:, None]
        self.k_v[:, 3:] = per_body(name, "k_v_angular", p.k_v_angular, nb, True)[:, None]
        kp = np.array([p.k_p] * 3 + [p.k_o] * 3)
        _check_gain(name, "k_p/k_o", kp, allow_zero=True)
        self.k_pe = kp
        self.ee_body = system.model.frames[system.end_effector_frame].parentJoint - 1
        k_vq = np.asarray(p.k_vq, dtype=float).reshape(-1)
        if k_vq.size != 1 and k_vq.size != n:
            raise _fail(name, "k_vq", f"{k_vq.size} values; expected 1 or {n} (one per joint).")
        self.k_vq = np.broadcast_to(k_vq, (n,)).copy()
        _check_gain(name, "k_vq", self.k_vq, allow_zero=True)
        # I_a of the joints, fed forward (None: off, or no joint has one)
        armature = np.array(model.armature[6:])
        self.armature_ff = armature if p.armature_feedforward and armature.any() else None
        if not (math.isfinite(p.integral_gain) and p.integral_gain >= 0.0):
            raise _fail(name, "integral_gain", f"{p.integral_gain}; expected >= 0.")
        self.k_i = p.integral_gain
        # --------------------------------------------------------------- parameters
        self.full = p.regressor == "full"
        if self.full:
            theta, quad, self.link_body, self.X_link = full_parameters(system)
            self.coriolis_added = system.hydro.terms.added_mass_coriolis
        else:
            theta, quad = restoring_parameters(system), np.zeros((0, 6))
            self.link_body, self.X_link = np.zeros(0, dtype=int), np.zeros((0, 6, 6))
        self.theta_true, self.quad_true = theta, quad
        self.theta0, self.quad0 = initial_estimates(system, name, p, theta, quad, self.full)
        self.gain_theta, self.gain_quad = adaptation_gains(name, p, nb, self.full, quad.shape)
        self.lo, self.hi, self.lo_q, self.hi_q = estimate_bounds(
            name, p.estimate_bound, self.theta0, self.quad0, self.full)
        # all estimates in one buffer (the telemetry's theta_hat): theta_hat, quad_hat views
        n_th = self.theta0.size
        self.estimates = np.concatenate([self.theta0.reshape(-1), self.quad0.reshape(-1)])
        self.theta_hat = self.estimates[:n_th].reshape(self.theta0.shape)
        self.quad_hat = self.estimates[n_th:].reshape(self.quad0.shape)
        # 1.0 where an estimate sits on a projection bound (the telemetry's saturated);
        # with no projection no estimate is ever held: the update's flags go to scratch
        self.saturated = np.zeros(self.estimates.size)
        if p.estimate_bound is None:
            self._held_theta, self._held_quad = np.zeros(theta.shape), np.zeros(quad.shape)
        else:
            self._held_theta = self.saturated[:n_th].reshape(theta.shape)
            self._held_quad = self.saturated[n_th:].reshape(quad.shape)
        self._mark_held()
        # --------------------------------------------------------------- kinematics views
        bodies = range(1, model.njoints)
        d, dr = self.data, self.data_ref
        self._views = [
            Stacked(d.oMi, bodies, lambda m: m.rotation),
            Stacked(d.oMi, bodies, lambda m: m.translation),
            Stacked(d.v, bodies, lambda m: m.vector),
            Stacked(dr.oMi, bodies, lambda m: m.rotation),
            Stacked(dr.oMi, bodies, lambda m: m.translation),
            Stacked(dr.v, bodies, lambda m: m.vector),
            Stacked(dr.a, bodies, lambda m: m.vector)]
        (self.R, self.p, self.v, self.R_r, self.p_r, self.v_r, self.a_r) = (
            st.array for st in self._views)
        self._copies = [st for st in self._views if not st.direct]
        self.z = self.R[:, 2, :]                  # R_i^T e_z, a view
        self.fext = pin.StdVec_Force()
        for _ in range(model.njoints):
            self.fext.append(pin.Force.Zero())
        self._fext = Stacked(self.fext, bodies, lambda f: f.vector, writeable=True)
        # --------------------------------------------------------------- buffers
        self.Rt = np.zeros((nb, 3, 3))        # R_i^T R_d,i
        self.e = np.zeros((nb, 6))            # eq. 22
        self.eta = np.ones(nb)                # eta~_i, the scalar part of e's quaternion
        self.e_norm = np.zeros((nb, 2))       # |R_i^T (p_d,i - p_i)| [m], |eps~_i|
        self.s = np.zeros((nb, 6))            # eq. 21
        self.f_r = np.zeros((nb, 6))          # eq. 24, 26
        self.xi = np.zeros(3)                 # int (p_d,0 - p_0) dt, inertial (x, y)
        n_par = self.theta_hat.shape[1]
        self.Y = np.zeros((nb, 6, n_par))     # Y'_i (eq. 24-27)
        self.zero = np.zeros(self.nv)
        dp, f_regressor, theta_step = np.zeros((nb, 3)), np.zeros((nb, 6)), np.zeros((nb, n_par))
        self._scratch = _VdScratch(
            dp=dp, e_ee=self.e[self.ee_body],
            f_r_ee=self.f_r[self.ee_body], f_regressor=f_regressor, theta_step=theta_step,
            dp_vehicle_xy=dp[0, :2], xi_xy=self.xi[:2], f_r_vehicle_lin=self.f_r[0, :3],
            R_vehicle=self.R[0])
        if self.full:
            nh = self.quad_true.shape[0]
            self.Yq = np.zeros((nh, 6, 6))    # quadratic damping regressor of each link
            self.a_req = np.zeros((nb, 6))    # a_r,i = vdot_d,i + Lambda_i e_i_dot
            self.e_dot = np.zeros((nb, 6))    # e_i_dot (eq. 22)
            self._full_scratch = _FullScratch.zeros(nb, nh)
        # the signals of telemetry(): this controller's buffers, written by each step
        self._telemetry = {
            "s": self.s.reshape(-1), "theta_hat": self.estimates, "e_norm": self.e_norm,
            "saturated": self.saturated, "integral": self.xi}
        self._compile_kernels()

    def _compile_kernels(self) -> None:
        """Compile the kernels for this controller's array types (or load them from numba's
        cache) before the first step: one call each, on copies of what they write."""
        sc = self._scratch
        body_errors(self.R, self.p, self.v, self.R_r, self.p_r, self.v_r, self.lam,
                    self.Rt.copy(), sc.dp.copy(), self.e.copy(), self.eta.copy(),
                    self.s.copy(), self.e_norm.copy())
        if not self.full:
            restoring_forces(self.R, self.e, self.s, self.theta_hat, self.k_v, self.k_pe,
                             self.ee_body, self.Y.copy(), self.f_r.copy(),
                             sc.theta_step.copy())
        estimate_update(self.theta_hat.copy(), sc.theta_step, self.gain_theta, 0.0,
                        self.lo, self.hi, self._held_theta.copy())

    def _mark_held(self) -> None:
        """The projection flags of the estimates as they are (estimate_update keeps them
        at every step)."""
        self._held_theta[:] = (self.theta_hat <= self.lo) | (self.theta_hat >= self.hi)
        self._held_quad[:] = (self.quad_hat <= self.lo_q) | (self.quad_hat >= self.hi_q)

    # ------------------------------------------------------------------ run
    @property
    def has_integral_action(self) -> bool:
        """True unless every adaptation gain and the integral gain are zero."""
        return bool(self.k_i > 0 or np.any(self.gain_theta) or np.any(self.gain_quad))

    def reset(self, state: State | None = None) -> None:
        """Estimates back to theta_hat(0); the integrator to zero."""
        self.theta_hat[:] = self.theta0
        self.quad_hat[:] = self.quad0
        self._mark_held()
        self.xi[:] = 0.0

    def _kinematics(self, m: Measurement, ref: MotionReference) -> None:
        """Steps (i)-(ii): forward kinematics of the reference and of the measurement; e, s."""
        pin.forwardKinematics(self.model, self.data_ref, ref.q_pin_r, ref.zeta_r,
                              ref.zeta_r_dot)
        pin.forwardKinematics(self.model, self.data, m.q_pin, m.v)
        for st in self._copies:
            st.refresh()
        body_errors(self.R, self.p, self.v, self.R_r, self.p_r, self.v_r, self.lam,  # eq. 21-23
                    self.Rt, self._scratch.dp, self.e, self.eta, self.s, self.e_norm)

    def compute(self, measurement: Measurement, reference: MotionReference,
                dt: float) -> np.ndarray:
        """tau^M (6+n): steps (i)-(v) of Section 3.4.2, then the estimates' update."""
        self._kinematics(measurement, reference)
        sc, f_r = self._scratch, self.f_r
        if self.full:
            self._full_forces()
        else:  # step (iii): f_r,i (eq. 24, 26) and Y'_i^T s_i, body by body
            restoring_forces(self.R, self.e, self.s, self.theta_hat, self.k_v, self.k_pe,
                             self.ee_body, self.Y, f_r, sc.theta_step)
        if self.k_i > 0.0:  # Section 3.7: integral of the horizontal vehicle position error
            sc.xi_xy += dt * sc.dp_vehicle_xy
            sc.f_r_vehicle_lin += self.k_i * (self.xi @ sc.R_vehicle)   # R_0^T K_I xi
        # steps (iv)-(v): tip-to-base accumulation, eq. 28-30
        np.negative(f_r, out=self._fext.array)
        self._fext.flush()
        tau = pin.rnea(self.model, self.data, measurement.q_pin, self.zero, self.zero,
                       self.fext)
        tau[6:] += self.k_vq * (reference.zeta_r[6:] - measurement.v[6:])
        if self.armature_ff is not None:
            tau[6:] += self.armature_ff * reference.zeta_r_dot[6:]
        # eq. 25, 27: theta_hat_dot = K_theta^-1 Y'^T s, explicit Euler, projected
        estimate_update(self.theta_hat, sc.theta_step, self.gain_theta, dt, self.lo, self.hi,
                        self._held_theta)
        if self.full and self.quad_hat.size:
            estimate_update(self.quad_hat, self._full_scratch.quad_step, self.gain_quad, dt,
                            self.lo_q, self.hi_q, self._held_quad)
        return tau

    def _full_forces(self) -> None:
        """Step (iii) with the full regressor: Y'_i at the current state; f_r,i = K_v,i s_i
        (+ K_p e_n on the end-effector body) + Y'_i theta_hat_i (eq. 24, 26) and theta_step_i
        = Y'_i^T s_i (eq. 25, 27); also the terms of each hydrodynamic link's quadratic
        damping.

        The products are einsums, not matmuls: NumPy's own loops, so their rounding does not
        depend on which BLAS kernel the CPU selects."""
        sc, f_r, s = self._scratch, self.f_r, self.s
        np.multiply(self.k_v, s, out=f_r)                         # K_v,i s_i
        sc.f_r_ee += self.k_pe * sc.e_ee                          # K_p,n e_n (eq. 24)
        self._full_regressor(self.z)
        np.einsum("bij,bj->bi", self.Y, self.theta_hat, out=sc.f_regressor)
        f_r += sc.f_regressor
        np.einsum("bij,bi->bj", self.Y, s, out=sc.theta_step)
        # per link l of body link_body[l]: Yq_l quad_hat_l and Yq_l^T s
        fs = self._full_scratch
        np.einsum("lij,lj->li", self.Yq, self.quad_hat, out=fs.f_quad)
        np.add.at(f_r, self.link_body, fs.f_quad)
        np.take(s, self.link_body, axis=0, out=fs.s_link)
        np.einsum("lij,li->lj", self.Yq, fs.s_link, out=fs.quad_step)

    def _cross_products(self) -> None:
        """w_i x R_i^T (p_d,i - p_i), eps~_i x w~_i and w_i x v_lin,i (the full scratch's
        named views) as one row-wise cross product of stacked factors."""
        # stacked: ~7 % of a full-regressor VD step faster than three cross_rows calls
        # (benchmarks/bench_motion.py, "VD speed tricks")
        fs, nb, v, e = self._full_scratch, self.nb, self.v, self.e
        lhs, rhs = fs.cross_lhs, fs.cross_rhs
        lhs[:nb], rhs[:nb] = v[:, 3:], e[:, :3]
        lhs[nb:2 * nb], rhs[nb:2 * nb] = e[:, 3:], fs.w_err
        lhs[2 * nb:], rhs[2 * nb:] = v[:, 3:], v[:, :3]
        cross_rows(lhs, rhs, fs.cross_out)

    def _full_regressor(self, z: np.ndarray) -> None:
        """Y'_i (nb, 6, 56), columns :data:`FULL_COLUMNS`, and the quadratic-damping
        regressors (nh, 6, 6) at (R_i, v_i, a_r,i = vdot_d,i + Lambda_i e_i_dot); see the
        class docstring."""
        fs, columns = self._full_scratch, FULL_COLUMNS
        v, eta = self.v, self.eta
        lin, ang = v[:, :3], v[:, 3:]
        # e_dot (eq. 22): d/dt R^T dp = -w x e_p + R~ v_d,lin - v_lin;
        # d/dt eps~ = 1/2 (eta~ w~ + eps~ x w~), w~ = w_d - R~^T w
        w_err = fs.w_err
        np.matmul(ang[:, None, :], self.Rt, out=w_err[:, None, :])   # (R~^T w)^T = w^T R~
        np.subtract(self.v_r[:, 3:], w_err, out=w_err)
        self._cross_products()
        ed = self.e_dot
        np.matmul(self.Rt, self.v_r[:, :3, None], out=ed[:, :3, None])
        ed[:, :3] -= lin
        ed[:, :3] -= fs.w_x_e_pos
        np.multiply(w_err, eta[:, None], out=ed[:, 3:])
        ed[:, 3:] += fs.eps_x_w_err
        ed[:, 3:] *= 0.5
        a = self.a_req
        np.multiply(self.lam, ed, out=a)
        a += self.a_r
        Y, S, L = self.Y, fs.skew, fs.L
        alpha = a[:, 3:]
        mass, first = columns["mass"], columns["first_moment"]
        inertia = columns["rotational_inertia"]
        # rigid body (pin dynamic parameters): a_bar = a_lin - g z + w x v_lin
        a_bar = a[:, :3] - self.gravity * z + fs.w_x_v_lin
        Y[:, :3, mass] = a_bar[:, :, None]
        skew_rows(alpha, S)
        Y[:, :3, first] = S
        Y[:, :3, first] += ang[:, :, None] * ang[:, None, :]
        w2 = np.einsum("bi,bi->b", ang, ang)
        for k in range(3):
            Y[:, k, first.start + k] -= w2
        skew_rows(-a_bar, S)
        Y[:, 3:, first] = S
        # rotational inertia [xx xy yy xz yz zz]: L(alpha) + S(w) L(w)
        _fill_L(ang, L)
        skew_rows(ang, S)
        np.matmul(S, L, out=Y[:, 3:, inertia])
        _fill_L(alpha, L)
        Y[:, 3:, inertia] += L
        # buoyancy: required force [B z; -S(z) B r_b]
        Y[:, :3, columns["buoyancy"]] = z[:, :, None]
        skew_rows(-z, S)
        Y[:, 3:, columns["buoyancy_moment"]] = S
        # added mass: M_A a + v x* M_A v;  linear damping: D_l v
        added_mass, damping = columns["added_mass"], columns["linear_damping"]
        Bv = np.einsum("cij,bj->bic", _SYM_BASIS, v)              # (nb, 6, 21)
        np.einsum("cij,bj->bic", _SYM_BASIS, a, out=Y[:, :, added_mass])
        if self.coriolis_added:
            X = fs.motion_cross
            skew_rows(ang, S)
            X[:, :3, :3] = S
            X[:, 3:, 3:] = S
            skew_rows(lin, S)
            X[:, 3:, :3] = S
            Y[:, :, added_mass] += X @ Bv
        Y[:, :, damping] = Bv
        # quadratic damping, per hydrodynamic link (its frame): X_l^T diag(|v_l| v_l)
        if self.Yq.shape[0]:
            v_l = np.matmul(self.X_link, v[self.link_body][:, :, None])[:, :, 0]
            np.multiply(self.X_link.transpose(0, 2, 1), (np.abs(v_l) * v_l)[:, None, :],
                        out=self.Yq)

    def telemetry(self) -> dict[str, np.ndarray]:
        """``s`` (6 nb, eq. 21), ``theta_hat`` (all estimates, body by body, then the
        quadratic damping of each hydrodynamic link), ``e_norm`` (nb, 2: |R^T (p_d - p)|
        [m] and |eps~| of eq. 22), ``saturated`` (per estimate: 1 when held at a projection
        bound), ``integral`` (3: int (p_d,0 - p_0) dt, inertial x, y; z stays 0).

        The arrays are this controller's buffers, written by each step (the kernels write
        e_norm and the flags with e and theta_hat): valid until the next call."""
        return self._telemetry


def _fill_L(x: np.ndarray, out: np.ndarray) -> None:
    """L(x) (k, 3, 6) with I x = L(x) [Ixx Ixy Iyy Ixz Iyz Izz] (Pinocchio's order)."""
    out[:] = 0.0
    out[:, 0, 0] = x[:, 0]
    out[:, 0, 1] = x[:, 1]
    out[:, 0, 3] = x[:, 2]
    out[:, 1, 1] = x[:, 0]
    out[:, 1, 2] = x[:, 1]
    out[:, 1, 4] = x[:, 2]
    out[:, 2, 3] = x[:, 0]
    out[:, 2, 4] = x[:, 1]
    out[:, 2, 5] = x[:, 2]


# ----------------------------------------------------------------------------- simulator glue
