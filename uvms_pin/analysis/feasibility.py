"""Can the actuators hold the system?  The static check of ``uvms-pin check`` (issue 23).

At rest (zeta = 0, zeta_dot = 0) eq. 9-10 with the contact force of eq. 11 reduce to

    tau = g(q, R) + [C_A(nu_r) nu_r + D(nu_r) nu_r]_{nu = 0} + J_pos^T f_d,

the generalized force (6+n: body-frame vehicle wrench, then joint torques) that holds the
system still.  g is weight minus buoyancy (Fossen 2011, eq. 4.6); the bracket is the steady
current's load at zero body velocity, nu_r = -[R^T v_c; 0] (Fossen 2011, Sec. 10.3: drag and
the Munk moment of the added mass; the current's acceleration term -M_A [w x R^T v_c; 0]
vanishes at w = 0; the current is ``system.current.velocity``, the constant part a
Gauss-Markov speed varies around); f_d is the force the end-effector exerts on the
environment (eq. 11), so the robot receives -f_d and the actuators must add +J_pos^T f_d
(eq. 10).

The vehicle wrench must lie in the thrusters' reachable set (eq. 7)

    P = {B u : -rev_i <= u_i <= fwd_i},

a zonotope (each thruster a segment, B u their Minkowski sum).  Its support function is

    h(d) = max_{u in box} d . B u = sum_i max(fwd_i c_i, -rev_i c_i),  c = B^T d,

exact and directional (a downward force is limited by the reverse thrust of thrusters
pointing up).  A zonotope in R^6 is the intersection of the half-spaces d . x <= h(d) over
the normals d of the hyperplanes spanned by 5 of its generators (McMullen 1971; Ziegler,
Lectures on Polytopes, Sec. 7.3), so with those normals the check is exact and needs no
solver: the wrench w needs the fraction

    gamma(w) = max_d (d . w) / h(d)

of the thrusters' capacity in its own direction (the gauge of P: w / gamma lies on the
boundary), w is reachable if and only if gamma <= 1, and the maximising d is the
direction short.  ``gamma`` is this module's *utilisation*; per axis it also reports
|w_k| over the capacity h(+-e_k) along that axis (never above gamma).  Joint torques are
held against ``actuators.joint_torque_limit``.  With no thrusters the vehicle is an ideal
actuator (no limit, as :class:`~uvms_pin.physics.actuators.Actuators` treats it).

:func:`check_feasibility` evaluates this at the initial state and at the mission's targets,
raises :class:`~uvms_pin.errors.FeasibilityError` when a closed-loop config cannot be held,
warns (:class:`FeasibilityWarning`) above 80 % of the capacity, and warns
(:class:`BuoyancyWarning`) about links whose estimated buoyancy is implausible.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..config import config_label
from ..errors import FeasibilityError
from ..physics.actuators import Actuators
from .buoyancy import BuoyancyWarning, check_buoyancy
from .mission_targets import mission_target_state
from .thrust_envelope import ThrusterEnvelope

if TYPE_CHECKING:
    from ..physics.state import State
    from ..sim.system import System

#: numerical slack of the reachability test (relative, on gamma)
_TOL = 1e-9
#: utilisation (gauge) above which the check warns
WARN_UTILISATION = 0.8

#: the vehicle's axes (NED body frame), for each sign
_AXES = (("surge (+x, forward)", "surge (-x, aft)"),
         ("sway (+y, starboard)", "sway (-y, port)"),
         ("heave (+z, down)", "heave (-z, up)"),
         ("roll (+, starboard down)", "roll (-, port down)"),
         ("pitch (+, bow up)", "pitch (-, bow down)"),
         ("yaw (+, bow to starboard)", "yaw (-, bow to port)"))
_UNITS = ("N", "N", "N", "N m", "N m", "N m")


class FeasibilityWarning(UserWarning):
    """The actuators can hold the system, but above 80 % of their capacity somewhere."""


# ----------------------------------------------------------------------------- report
@dataclass
class HoldCheck:
    """The generalized force that holds one state still, set against the actuators.

    Attributes:
        label: "initial state", "mission target", or "initial state (also the mission
            target)" when the two are one state with no desired force.
        state: the state (at rest).
        restoring: g(q, R) (6+n,), eq. 6.
        current: the steady current's load at zero velocity (6+n,).
        contact: J_pos^T f_d (6+n,), eq. 10-11 (zeros without a desired force).
        force: f_d applied here [N], inertial (3,) (zeros: none).
        capacity: h(+e_k), h(-e_k) per vehicle axis (2, 6) [N, N m]; inf: ideal actuator.
        axis_utilisation: |w_k| / h(sign(w_k) e_k) per vehicle axis (6,).
        utilisation: gamma(w), the gauge of the vehicle wrench (0 for an ideal actuator).
        direction: the facet normal d of gamma (6,), None for an ideal actuator.
        joint_utilisation: |tau_j| / joint_torque_limit (n,), None without a limit.
    """

    label: str
    state: State
    restoring: np.ndarray
    current: np.ndarray
    contact: np.ndarray
    force: np.ndarray
    capacity: np.ndarray
    axis_utilisation: np.ndarray
    utilisation: float
    direction: np.ndarray | None
    joint_utilisation: np.ndarray | None

    @property
    def needed(self) -> np.ndarray:
        """tau (6+n,): the whole generalized force that holds the state."""
        return self.restoring + self.current + self.contact

    @property
    def wrench(self) -> np.ndarray:
        """The vehicle part of :attr:`needed`, body frame [N, N m] (6,)."""
        return self.needed[:6]

    @property
    def thrusters_ok(self) -> bool:
        return self.utilisation <= 1.0 + _TOL

    @property
    def joints_ok(self) -> bool:
        return self.joint_utilisation is None or bool(
            np.all(self.joint_utilisation <= 1.0 + _TOL))


@dataclass
class FeasibilityReport:
    """What :func:`check_feasibility` found.

    Attributes:
        config: the config's label (its file, or ``<dict 'name'>``).
        checks: one :class:`HoldCheck` per state judged (initial state, mission target).
        judged: False for a config without ``control`` (open loop): reported, not judged.
        max_force: the largest |f_d| along the mission's force direction that the
            actuators hold at the mission target [N] (None: no force); inf: no limit.
        max_force_limit: what stops it: an axis description, "joint <name>", or "".
        warnings: the warning messages (also issued with :func:`warnings.warn`).
        errors: the refusal messages (raised as one FeasibilityError when any).
    """

    config: str
    checks: list[HoldCheck]
    judged: bool
    max_force: float | None = None
    max_force_limit: str = ""
    warnings: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)

    @property
    def feasible(self) -> bool:
        return not self.errors

    def lines(self) -> list[str]:
        """Lines to print under ``uvms-pin check``: per state, the force needed and its
        utilisation; the largest desired force; the warnings; the verdict."""
        out = []
        for c in self.checks:
            force = f", f_d [{_vec(c.force)}] N" if np.any(c.force) else ""
            joints = f", joints [{_vec(c.needed[6:])}] N m" if c.needed.size > 6 else ""
            out.append(f"hold at the {c.label}{force}: vehicle [{_vec(c.wrench)}] N, N m "
                       f"(body axes){joints}")
            if c.direction is None:
                out.append("  thrusters: none configured (an ideal 6-dof actuator)")
            else:
                k = int(np.argmax(c.axis_utilisation))
                out.append(f"  thrusters: {100 * c.utilisation:.0f} % of their capacity "
                           f"along the wrench (most: "
                           f"{describe_direction(c.direction, c.wrench)}); "
                           f"per axis at most {100 * c.axis_utilisation[k]:.0f} %, "
                           f"{_axis(k, c.wrench[k])}")
            if c.joint_utilisation is not None and c.joint_utilisation.size:
                j = int(np.argmax(c.joint_utilisation))
                out.append(f"  joints: at most {100 * c.joint_utilisation[j]:.0f} % of "
                           f"joint_torque_limit (joint {j})")
        if self.max_force is not None:
            why = f", then {self.max_force_limit} runs out" if self.max_force_limit else ""
            value = "no limit" if math.isinf(self.max_force) else f"{self.max_force:.1f} N"
            out.append(f"largest desired force along f_d: {value}{why}")
        if not self.judged:
            out.append("open loop (no control section): reported, not judged")
        out += [f"warning: {m}" for m in self.warnings]
        out += [f"refused: {m}" for m in self.errors]
        out.append("feasible" if self.feasible else "infeasible")
        return out

    def as_dict(self) -> dict:
        """The numbers, JSON-ready (lists and floats)."""
        def per_state(c: HoldCheck) -> dict:
            joints = None if c.joint_utilisation is None else c.joint_utilisation.tolist()
            return {"state": c.label, "needed": c.needed.tolist(), "force_n": c.force.tolist(),
                    "utilisation": c.utilisation,
                    "axis_utilisation": c.axis_utilisation.tolist(),
                    "capacity": None if c.direction is None else c.capacity.tolist(),
                    "joint_utilisation": joints}
        return {"config": self.config, "feasible": self.feasible, "judged": self.judged,
                "states": [per_state(c) for c in self.checks],
                "max_force_n": self.max_force, "warnings": list(self.warnings),
                "errors": list(self.errors)}


def _vec(v: np.ndarray) -> str:
    return ", ".join(f"{round(float(x), 2) + 0.0:.2f}" for x in v)  # + 0.0: no "-0.00"


def _axis(k: int, sign: float) -> str:
    return _AXES[k][0 if sign >= 0 else 1]


def describe_direction(d: np.ndarray, w: np.ndarray | None = None) -> str:
    """A facet normal d in words, e.g. "heave (+z, down)" or "pitch (-, bow down) with heave
    (+z, down)": its axes weighted by what each contributes to d . w (to |d| without w),
    one axis when it gives >= 90 %, else the two largest."""
    return _describe(d, _weights(d, w))


def _weights(d: np.ndarray, w: np.ndarray | None) -> np.ndarray:
    """Each axis's share of d . w (its positive parts), or |d_k| when w is None or gives
    nothing along d; unit-free, unlike |d_k| alone, which mixes N and N m."""
    if w is not None:
        parts = np.maximum(d * w, 0.0)
        if parts.sum() > 0:
            return parts
    return np.abs(d)


def _describe(d: np.ndarray, weights: np.ndarray) -> str:
    order = np.argsort(-weights)
    first, second = int(order[0]), int(order[1])
    if weights[first] >= 0.9 * weights.sum():
        return _axis(first, d[first])
    return f"{_axis(first, d[first])} with {_axis(second, d[second])}"


def _hold(system: System, state: State, force: np.ndarray, label: str,
          envelope: ThrusterEnvelope | None, limit: float | None) -> HoldCheck:
    """The parts of tau (module docstring) at ``state`` and their utilisation."""
    g = system.restoring_forces(state)
    current = system.bias_forces(state) - g          # zeta = 0: drag and Munk moment only
    contact = system.end_effector_jacobian(state).T @ force
    n = system.n_joints
    check = HoldCheck(label, state, g, current, contact, force.copy(),
                      np.full((2, 6), math.inf), np.zeros(6), 0.0, None, None)
    w = check.wrench
    if envelope is not None:
        check.capacity = envelope.axis_capacity()
        cap = np.where(w >= 0, check.capacity[0], check.capacity[1])
        check.axis_utilisation = np.abs(w) / cap
        check.utilisation, check.direction = envelope.gauge(w)
    if limit is not None and n:
        check.joint_utilisation = np.abs(check.needed[6:]) / limit
    return check


def _refusal(check: HoldCheck, envelope: ThrusterEnvelope | None,
             joint_names: list[str]) -> str:
    """Needed, available and the direction short, for a state that cannot be held."""
    parts = []
    if not check.thrusters_ok and envelope is not None:
        d, w = check.direction, check.wrench
        k = int(np.argmax(_weights(d, w)))
        dn = d / abs(d[k])                 # its main component +-1: in that axis's units
        needed, available = float(dn @ w), float(envelope.support(dn))
        over = [f"{_axis(i, w[i])} needs {abs(w[i]):.1f} of at most "
                f"{check.capacity[0 if w[i] >= 0 else 1][i]:.1f} {_UNITS[i]}"
                for i in range(6) if check.axis_utilisation[i] > 1.0 + _TOL]
        alone = ("; beyond an axis's own capacity: " + ", ".join(over) if over else
                 "; no axis alone is beyond its capacity, their combination is")
        parts.append(
            f"the thrusters are short along {describe_direction(d, w)}: the hold needs "
            f"{needed:.1f} {_UNITS[k]} along it, they give at most {available:.1f} "
            f"{_UNITS[k]} ({100 * check.utilisation:.0f} % of their capacity; direction "
            f"[{_vec(dn)}] on [surge, sway, heave, roll, pitch, yaw]){alone}. Wrench needed "
            f"[{_vec(w)}] N/N m = restoring [{_vec(check.restoring[:6])}] + current "
            f"[{_vec(check.current[:6])}] + contact [{_vec(check.contact[:6])}]")
    if not check.joints_ok:
        j = int(np.argmax(check.joint_utilisation))
        tau_j = check.needed[6 + j]
        parts.append(f"joint {j} ({joint_names[j]}) needs {tau_j:.1f} N m, beyond key "
                     f"'system.actuators.joint_torque_limit' = "
                     f"{abs(tau_j) / check.joint_utilisation[j]:g} N m")
    return f"at the {check.label}: " + "; ".join(parts)


def _max_force(system: System, check: HoldCheck, envelope: ThrusterEnvelope | None,
               limit: float | None) -> tuple[float, str]:
    """The largest s >= 0 with the hold at f = s f_d / |f_d| feasible, and what stops it."""
    f = check.force
    unit = f / np.linalg.norm(f)
    a = system.end_effector_jacobian(check.state).T @ unit
    base = check.restoring + check.current
    best, why = math.inf, ""
    if envelope is not None:
        s, d = envelope.largest_scale(base[:6], a[:6])
        if s < best:
            best, why = s, "" if d is None else f"thrusters, {describe_direction(d, a[:6])}"
    if limit is not None:
        names = list(system.uvms.joint_names)
        for j in range(system.n_joints):
            aj, bj = a[6 + j], base[6 + j]
            if abs(aj) > 1e-12:
                s = ((limit if aj > 0 else -limit) - bj) / aj
                if s < best:
                    best, why = s, f"joint {names[j]}"
    return max(best, 0.0), why


def check_feasibility(system: System, *, warn: bool = True,
                      raise_on_error: bool = True) -> FeasibilityReport:
    """Judge whether the actuators can hold ``system`` still (module docstring).

    At the initial state (no contact force) and at the mission target
    (:func:`mission_target_state`, with ``control.mission.force`` when it is not zero).

    Args:
        warn: issue the report's warnings with :func:`warnings.warn` (FeasibilityWarning,
            BuoyancyWarning).
        raise_on_error: False: return an infeasible report (``report.errors``, its
            ``lines()`` end in "infeasible") instead of raising.

    Returns:
        The report; print :meth:`FeasibilityReport.lines`.

    Raises:
        FeasibilityError: a closed-loop config whose hold lies outside the thrusters'
            reachable set or beyond ``joint_torque_limit``: needed, available, the
            direction short, which state, and the largest desired force that fits;
            the report is its ``report`` attribute.
    """
    cfg = system.config
    label = config_label(cfg)
    acfg = cfg.system.actuators
    envelope = ThrusterEnvelope.from_actuators(Actuators(acfg, system.nv))
    limit = acfg.joint_torque_limit
    force = np.zeros(3)
    if cfg.control is not None:
        force = np.asarray(cfg.control.mission.force, dtype=float)
    start = system.initial_state()
    checks = [_hold(system, start, np.zeros(3), "initial state", envelope, limit)]
    if cfg.control is not None:
        target = mission_target_state(system)
        if np.any(force) or not np.allclose(target.q_pin, start.q_pin, rtol=0, atol=1e-12):
            checks.append(_hold(system, target, force, "mission target", envelope, limit))
        else:                                       # one state: judge it once
            checks[0].label = "initial state (also the mission target)"
    report = FeasibilityReport(label, checks, judged=cfg.control is not None)
    names = list(system.uvms.joint_names)
    if np.any(force):
        report.max_force, report.max_force_limit = _max_force(system, checks[-1], envelope,
                                                              limit)
    buoyancy = check_buoyancy(system)
    if report.judged:
        for c in checks:
            if not (c.thrusters_ok and c.joints_ok):
                report.errors.append(_refusal(c, envelope, names))
                continue
            if envelope is not None and c.utilisation > WARN_UTILISATION:
                report.warnings.append(
                    f"{label}: at the {c.label} the hold takes {100 * c.utilisation:.0f} % "
                    f"of the thrusters' capacity along "
                    f"{describe_direction(c.direction, c.wrench)} "
                    f"(wrench [{_vec(c.wrench)}] N/N m; per axis "
                    f"{_vec(100 * c.axis_utilisation)} %): little is left for control")
            if c.joint_utilisation is not None and np.any(
                    c.joint_utilisation > WARN_UTILISATION):
                j = int(np.argmax(c.joint_utilisation))
                report.warnings.append(
                    f"{label}: at the {c.label} joint {j} ({names[j]}) needs "
                    f"{c.needed[6 + j]:.1f} N m, "
                    f"{100 * c.joint_utilisation[j]:.0f} % of actuators.joint_torque_limit "
                    f"= {limit:g} N m")
    if warn:
        for m in report.warnings:
            warnings.warn(m, FeasibilityWarning, stacklevel=2)
        for m in buoyancy:
            warnings.warn(m, BuoyancyWarning, stacklevel=2)
    report.warnings += buoyancy
    if report.errors and raise_on_error:
        todo = "add thrust, trim the system (system.ballast) or change the mission"
        if report.max_force is not None:
            todo = (f"the actuators hold at most {report.max_force:.1f} N along "
                    f"key 'control.mission.force' = {list(cfg.control.mission.force)} "
                    f"(|f_d| = {np.linalg.norm(force):.1f} N): lower it, or " + todo)
        error = FeasibilityError(f"{label}: the actuators cannot hold the system still "
                                 f"{'; and '.join(report.errors)}. To do: {todo}.")
        error.report = report
        raise error
    return report
