"""Explicit force control schemes 1 and 2 (Sections 3.1, 3.2, 3.6, 3.7; eq. 13, 14, 31).

Sign convention (uvms_pin's, see docs/physics.md): f is the force the end-effector exerts
on the environment (eq. 11), so the robot receives -J_pos^T f and the term that
compensates it is **+J_pos^T f**.  Taking the paper's "-f" literally under this convention
would double the contact force instead of cancelling it.

Both schemes share:

* the force error f~ = f_d - f and its integral, **reset while out of contact** (eq. 31:
  the sensor reads no force along the desired direction);
* f_dot replaced by a term in x_dot (Section 3.7): f_dot ~ k_e (n n^T) x_dot, with k_e an
  estimate of the environment's stiffness and n the direction of f_d (or every direction,
  ``derivative_axes: all``);
* a contact detector with hysteresis that the control loop reads to switch the IK to the
  selection matrix H of eq. 31.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..errors import ConfigError
from .base import ForceOutput, ForceScheme, register_force_scheme


@dataclass(frozen=True)
class _CommonParams:
    stiffness_estimate: float = 1.0e4            # k_e [N/m]: f_dot ~ k_e n n^T x_dot
    derivative_axes: Literal["force", "all"] = "force"  # directions of the x_dot term
    contact_on: float = 2.0                      # [N] along f_d: contact starts above this
    contact_off: float = 0.5                     # [N] along f_d: contact ends below this
    reset_integrator: bool = True                # eq. 31: reset int f~ out of contact


class _ExplicitForce(ForceScheme):
    """Shared machinery: error, integral with reset, x_dot derivative, contact state."""

    def __init__(self, system, params=None) -> None:
        super().__init__(system, params)
        p = self.params
        if p.stiffness_estimate <= 0 or p.contact_off < 0 or p.contact_on < p.contact_off:
            raise ConfigError(f"force scheme '{self.name}': expected stiffness_estimate > 0 "
                              "and 0 <= contact_off <= contact_on, got "
                              f"{p.stiffness_estimate}, {p.contact_off}, {p.contact_on}.")
        for key in ("k_fp", "k_fv", "k_fi"):
            value = getattr(p, key, None)
            if value is not None and value < 0:
                raise ConfigError(f"force scheme '{self.name}', parameter '{key}' is {value!r}; "
                                  "expected a gain >= 0 (0 turns the term off; a negative "
                                  "gain reverses the force loop).")
        nv = system.nv
        self.integral = np.zeros(3)
        self.error = np.zeros(3)
        self.u_F = np.zeros(3)
        self.in_contact = False
        self.resets = 0
        self._out = ForceOutput(np.zeros(nv), np.zeros(nv), in_contact=False)
        self._fd_list: list[float] | None = None   # f_d of the last call, and its direction
        self._n_list = [0.0, 0.0, 0.0]
        self._telemetry: dict[str, np.ndarray] | None = None

    def reset(self, state) -> None:
        self.integral[:] = 0.0
        self.error[:] = 0.0
        self.u_F[:] = 0.0
        self.in_contact = False
        self.resets = 0

    def _update_contact(self, along: float) -> None:
        if self.in_contact and along < self.params.contact_off:
            self.in_contact = False
            self.resets += 1
        elif not self.in_contact and along > self.params.contact_on:
            self.in_contact = True

    def _set_direction(self, f_desired: np.ndarray) -> None:
        norm = float(np.sqrt(f_desired @ f_desired))
        direction = f_desired / norm if norm > 0 else np.zeros(3)
        self._fd_list = f_desired.tolist()
        self._n_list = direction.tolist()

    def _pid_terms(self, measurement, x_dot: np.ndarray, f_desired: np.ndarray,
                   dt: float) -> tuple[list[float], list[float], list[float]]:
        """(f~, f_dot estimate, int f~) as lists, after updating the contact state and the
        integral (frozen while the measurement is not valid: a force-sensor dropout, whose
        held reading the contact state follows).  Scalar math on purpose: these are
        3-vectors, where NumPy's per-call overhead would dominate."""
        fd = f_desired.tolist()
        if fd != self._fd_list:
            self._set_direction(f_desired)
        fx, fy, fz = measurement.force.tolist()
        nx, ny, nz = self._n_list
        self._update_contact(fx * nx + fy * ny + fz * nz)
        err = [fd[0] - fx, fd[1] - fy, fd[2] - fz]
        if not measurement.force_valid:  # a sensor dropout: the held reading is not news
            integral = self.integral.tolist()
        elif self.in_contact or not self.params.reset_integrator:
            integral = [i + e * dt for i, e in zip(self.integral.tolist(), err, strict=True)]
        else:
            integral = [0.0, 0.0, 0.0]  # eq. 31: no force along f_d -> reset the integrator
        k_e = self.params.stiffness_estimate
        vx, vy, vz = x_dot.tolist()
        if self.params.derivative_axes == "all":
            f_dot = [k_e * vx, k_e * vy, k_e * vz]
        else:
            along = k_e * (nx * vx + ny * vy + nz * vz)
            f_dot = [along * nx, along * ny, along * nz]
        self.error[:] = err
        self.integral[:] = integral
        return err, f_dot, integral

    def telemetry(self) -> dict[str, np.ndarray]:
        """This scheme's buffers (valid until the next call): f~, int f~, u_F, contact."""
        tel = self._telemetry
        if tel is None:
            tel = self._telemetry = {"force_error": self.error, "force_integral": self.integral,
                                     "u_F": self.u_F, "in_contact": np.zeros(1)}
        tel["in_contact"][0] = float(self.in_contact)
        return tel


@register_force_scheme("scheme1")
class ForceScheme1(_ExplicitForce):
    """Force control scheme 1 (eq. 13): the force error goes straight to the inputs.

    tau^F = J_pos^T (f + k_fp f~ - k_fv f_dot + k_fi int f~), added to tau^M; +f compensates
    the contact force under uvms_pin's sign convention (module docstring).  It must run
    with a motion law without integral action (Section 3.4).
    """

    compatible_with_integral_motion = False

    @dataclass(frozen=True)
    class Params(_CommonParams):
        k_fp: float = 1.2                        # paper, Section 4
        k_fv: float = 0.1                        # paper [s]; multiplies the f_dot estimate
        k_fi: float = 1.25                       # paper [1/s]

    def compute(self, measurement, J_pos, x_dot, f_desired, dt) -> ForceOutput:
        p = self.params
        err, f_dot, integral = self._pid_terms(measurement, x_dot, f_desired, dt)
        f = measurement.force.tolist()
        self.u_F[:] = [fi + p.k_fp * e - p.k_fv * d + p.k_fi * i
                       for fi, e, d, i in zip(f, err, f_dot, integral, strict=True)]
        np.matmul(J_pos.T, self.u_F, out=self._out.tau_F)
        self._out.in_contact = self.in_contact
        return self._out


@register_force_scheme("scheme2")
class ForceScheme2(_ExplicitForce):
    """Force control scheme 2 (eq. 14): the force error corrects the velocity reference.

    zeta_F = K_dim J_pos^T (k*_fp f~ - k*_fv f_dot + k*_fi int f~), and tau^F = +J_pos^T f
    compensates the contact force.  K_dim = blockdiag{k_dim1 I_3, k_dim2 I_3, k_dim3 I_n}
    turns forces, moments and torques into velocities.  Runs with any motion law.
    """

    @dataclass(frozen=True)
    class Params(_CommonParams):
        k_fp: float = 4.0e-4                     # paper, Section 4
        k_fv: float = 1.0e-5                     # paper
        k_fi: float = 4.8e-4                     # paper
        # K_dim [m/s per N, rad/s per N m, rad/s per N m]; assumed (not in the paper):
        # 3 W^-1 for the default IK weights W = blockdiag{10 I_6, I_n} (paper), so that
        # zeta_F has no part in the IK's null space (check_velocity_scaling)
        k_dim: tuple[float, float, float] = (0.3, 0.3, 3.0)
        compensate: bool = True                  # add +J_pos^T f (the paper's -J^T f loop)

    def __init__(self, system, params=None) -> None:
        super().__init__(system, params)
        k1, k2, k3 = self.params.k_dim
        for i, k in enumerate((k1, k2, k3)):
            if not k > 0:
                raise ConfigError(f"force scheme '{self.name}', parameter 'k_dim[{i}]' is "
                                  f"{k!r}; expected K_dim > 0 (eq. 14: forces, moments and "
                                  "torques into velocities; a zero or negative entry stops or "
                                  "reverses the force correction).")
        self.K_dim = np.concatenate([[k1] * 3, [k2] * 3, [k3] * system.n_joints])

    def velocity_scaling(self) -> np.ndarray:
        """K_dim of eq. 14, (6+n,)."""
        return self.K_dim

    def compute(self, measurement, J_pos, x_dot, f_desired, dt) -> ForceOutput:
        p = self.params
        err, f_dot, integral = self._pid_terms(measurement, x_dot, f_desired, dt)
        self.u_F[:] = [p.k_fp * e - p.k_fv * d + p.k_fi * i
                       for e, d, i in zip(err, f_dot, integral, strict=True)]
        np.matmul(J_pos.T, self.u_F, out=self._out.zeta_F)
        self._out.zeta_F *= self.K_dim
        if p.compensate:
            np.matmul(J_pos.T, measurement.force, out=self._out.tau_F)
        else:
            self._out.tau_F[:] = 0.0
        self._out.in_contact = self.in_contact
        return self._out
