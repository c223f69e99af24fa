"""Sliding-mode motion control (eq. 16-20) and its model-based variant (eq. 19)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
import pinocchio as pin

from ...physics.kinematics import quaternion_to_rotation
from ..base import MotionController, MotionReference, register_motion_controller
from .attitude import AttitudeError
from .gains import _fail, per_dof, perturbation_factors
from .restoring import RestoringModel, _check_tree

if TYPE_CHECKING:
    from ...sim.measurement import Measurement
    from ...sim.system import System



@register_motion_controller("sliding_mode")
class SlidingModeController(MotionController):
    """Sliding-mode regulator (eq. 16-20): tau^M = K_D s + g_hat + K sat(s, gamma).

    s = zeta~ + Lambda [R_I^B eta1~; eps~; q~] (eq. 18), with eta1~ = eta1_r - eta1,
    eps~ the quaternion attitude error (body frame) and q~ = q_r - q.  g_hat is the
    restoring force of :class:`RestoringModel` with parameters theta * factors, factors
    drawn uniformly in 1 +- ``restoring_error`` with ``seed`` (or given explicitly, 4 per
    body in the order of :func:`restoring_parameters`).  The sign function of eq. 16 is
    replaced by sat (eq. 20) with boundary layer ``boundary_layer``.

    Gains take 1 value, (vehicle, arm) or one per dof.  The defaults give the vehicle
    deliberately lower gains than the arm (the paper's "imperfect hovering", Section 4).
    With ``gain_scaling: inertia``, K_D and K are multiplied by the diagonal of M(q) (added
    mass included) at the start of the run, so ``k_d`` is a bandwidth [1/s] and ``k_sat`` an
    acceleration: the same numbers then suit a 30 kg paper link and a 1 kg Bravo 7 link.
    Keep k_d * dt well below 1 for the 200 Hz zero-order hold.
    """

    @dataclass(frozen=True)
    class Params:
        k_d: tuple[float, ...] = (400.0, 400.0)   # K_D [N s/m, N m s/rad] (eq. 16)
        k_sat: tuple[float, ...] = (10.0, 20.0)   # K [N, N m] (eq. 16)
        gain_scaling: Literal["absolute", "inertia"] = "absolute"  # inertia: x diag M(q0)
        lambda_s: tuple[float, ...] = (0.3, 2.0)  # Lambda [1/s] (eq. 18)
        boundary_layer: tuple[float, ...] = (0.1, 0.05)  # gamma [m/s, rad/s] (eq. 20)
        restoring_error: float = 0.1              # +- relative error of g_hat's parameters
        restoring_factors: tuple[float, ...] = ()  # explicit theta_hat / theta, 4 per body
        seed: int = 0                             # draws the factors

    def __init__(self, system: System, params: Params | None = None) -> None:
        super().__init__(system, params)
        _check_tree(system, self.name)
        p, n = self.params, system.n_joints
        self.k_d = per_dof(self.name, "k_d", p.k_d, n)
        self.k_sat = per_dof(self.name, "k_sat", p.k_sat, n, allow_zero=True)
        self._k_d_base, self._k_sat_base = self.k_d.copy(), self.k_sat.copy()
        self.lam = per_dof(self.name, "lambda_s", p.lambda_s, n)
        self.gamma = per_dof(self.name, "boundary_layer", p.boundary_layer, n)
        self.restoring = RestoringModel(system)
        theta = self.restoring.theta
        self.factors = perturbation_factors(self.name, theta.size, p.restoring_error, p.seed,
                                            p.restoring_factors, "restoring_factors",
                                            "restoring_error")
        self.theta_hat = theta * self.factors.reshape(theta.shape)
        self.model = system.model
        nv = system.nv
        self.e = np.zeros(nv)       # [R^T eta1~; eps~; q~]
        self.s = np.zeros(nv)
        self.sat = np.zeros(nv)
        self.tau = np.zeros(nv)
        self._Rt = np.zeros((1, 3, 3))
        self._att = AttitudeError(self._Rt, self.e[None, 3:6])
        self._eta = 1.0
        self._telemetry: dict[str, np.ndarray] | None = None

    def reset(self, state) -> None:
        """Scale the gains by diag M(q) at the start state when ``gain_scaling: inertia``."""
        if self.params.gain_scaling == "inertia":
            inertia = np.diag(self.system.mass_matrix(state)).copy()
            self.k_d = self._k_d_base * inertia
            self.k_sat = self._k_sat_base * inertia

    def _sliding(self, m: Measurement, ref: MotionReference) -> None:
        """e, y = Lambda e and s = zeta~ + y (eq. 18) into the buffers."""
        q, qr = m.q_pin, ref.q_pin_r
        R = quaternion_to_rotation(q[3:7])
        np.matmul(R.T, quaternion_to_rotation(qr[3:7]), out=self._Rt[0])
        e = self.e
        e[:3] = R.T @ (qr[:3] - q[:3])
        self._eta = float(self._att()[0])             # eps~ into e[3:6]
        e[6:] = pin.difference(self.model, q, qr)[6:]
        np.multiply(self.lam, e, out=self.s)
        self.s += ref.zeta_r
        self.s -= m.v

    def compute(self, measurement: Measurement, reference: MotionReference,
                dt: float) -> np.ndarray:
        """tau^M of eq. 16 with sat (eq. 20), shape (6+n,)."""
        self._sliding(measurement, reference)
        np.divide(self.s, self.gamma, out=self.sat)
        np.clip(self.sat, -1.0, 1.0, out=self.sat)
        tau = self.tau
        np.multiply(self.k_d, self.s, out=tau)
        tau += self.k_sat * self.sat
        tau += self.restoring.generalized(measurement.q_pin, self.theta_hat)
        return tau.copy()

    def telemetry(self) -> dict[str, np.ndarray]:
        """``s`` (6+n, eq. 18), ``saturated`` (6+n: 1 where |s_i| >= gamma_i, outside the
        boundary layer of eq. 20), ``theta_hat`` (4 nb: g_hat's constant parameters)."""
        tel = self._telemetry
        if tel is None:  # this controller's buffers, valid until the next call
            tel = self._telemetry = {"s": self.s, "saturated": np.zeros(self.s.size),
                                     "theta_hat": self.theta_hat.reshape(-1)}
        np.abs(self.sat, out=tel["saturated"])
        np.greater_equal(tel["saturated"], 1.0, out=tel["saturated"])
        return tel


@register_motion_controller("model_based_sliding_mode")
class ModelBasedSlidingModeController(SlidingModeController):
    """Model-based sliding mode (eq. 19):

        tau^M = K_D s + g_hat + M_hat zeta_ref_dot + (C_hat + D_hat) zeta_ref + K sat(s)

    with zeta_ref = zeta_r + y and y = Lambda [R_I^B eta1~; eps~; q~] (eq. 18), so that
    eq. 19 as printed (M_hat y_dot + (C_hat + D_hat) y) is the case zeta_r = 0.  The
    estimates scale the true model, evaluated through :class:`~uvms_pin.physics.dynamics.Dynamics`
    at the measured configuration: M_hat = ``inertia_scale`` M(q) (added mass included),
    (C_hat + D_hat) zeta_ref = ``coriolis_damping_scale`` (C + D)(q, zeta_ref) zeta_ref
    (rigid and hydrodynamic Coriolis and damping evaluated at zeta_ref; no current, which
    the controller does not know).  y_dot is analytic:

        d/dt R^T eta1~ = -nu_2 x (R^T eta1~) + R~ nu_1,r - nu_1,    R~ = R^T R_r
        d/dt eps~ = 1/2 (eta~ I + S(eps~)) (nu_2,r - R~^T nu_2),      d/dt q~ = qdot~.
    """

    @dataclass(frozen=True)
    class Params(SlidingModeController.Params):
        inertia_scale: float = 0.9           # M_hat = inertia_scale * M
        coriolis_damping_scale: float = 0.9  # (C_hat + D_hat) = scale * (C + D)

    def __init__(self, system: System, params: Params | None = None) -> None:
        super().__init__(system, params)
        p = self.params
        for key in ("inertia_scale", "coriolis_damping_scale"):
            val = getattr(p, key)
            if not (math.isfinite(val) and val >= 0.0):
                raise _fail(self.name, key, f"{val}; expected a finite scale >= 0.")
        self.dynamics = system.new_dynamics()       # on the System's shared constants
        nv = system.nv
        self.e_dot = np.zeros(nv)
        self.zeta_ref = np.zeros(nv)
        self.zeta_ref_dot = np.zeros(nv)
        self._no_current = np.zeros(3)

    def _e_dot(self, m: Measurement, ref: MotionReference) -> np.ndarray:
        """d/dt [R^T eta1~; eps~; q~] (analytic, see the class docstring)."""
        v, zr = m.v, ref.zeta_r
        Rt = self._Rt[0]
        e, ed = self.e, self.e_dot
        ed[:3] = Rt @ zr[:3] - v[:3] - np.cross(v[3:6], e[:3])
        w = zr[3:6] - Rt.T @ v[3:6]
        ed[3:6] = 0.5 * (self._eta * w + np.cross(e[3:6], w))
        ed[6:] = zr[6:] - v[6:]
        return ed

    def compute(self, measurement: Measurement, reference: MotionReference,
                dt: float) -> np.ndarray:
        """tau^M of eq. 19 (with sat, eq. 20), shape (6+n,)."""
        tau_sm = super().compute(measurement, reference, dt)
        q = measurement.q_pin
        np.multiply(self.lam, self.e, out=self.zeta_ref)
        self.zeta_ref += reference.zeta_r
        np.multiply(self.lam, self._e_dot(measurement, reference), out=self.zeta_ref_dot)
        self.zeta_ref_dot += reference.zeta_r_dot
        p, dyn = self.params, self.dynamics
        g = dyn.restoring_forces(q)
        cd = dyn.bias_forces(q, self.zeta_ref, self._no_current) - g
        M = dyn.mass_matrix(q)
        tau = tau_sm + p.inertia_scale * (M @ self.zeta_ref_dot) + p.coriolis_damping_scale * cd
        self.tau[:] = tau
        return tau


# ----------------------------------------------------------------------------- VD
