"""Integrators of the UVMS dynamics (eq. 9-10) on the configuration manifold.

The state is Pinocchio's (q, zeta): q holds the vehicle's position and unit quaternion and
the joint angles, zeta = [nu_1 nu_2 qdot] is a body velocity, and
zeta_dot = f(q, zeta) is :meth:`StepDynamics.acceleration` for the generalized force held
over the step (zero-order hold).  Every scheme moves q with ``pin.integrate``, so the
quaternion stays on the unit sphere.

One class per scheme, registered by name (the config's ``simulation.integrator``):

============================  =====  ===========  =========================================
name                          order  evaluations  idea
============================  =====  ===========  =========================================
``semi_implicit_euler``       1      1            zeta+ = zeta + dt f(q, zeta); q+ = q (+) dt zeta+
``verlet`` (default)          2      1            velocity Verlet, f(q+) reused next step
``rk2``                       2      2            Heun's method on the manifold
``rk4``                       4      4            classical RK4 in the chart q (+) u at q_k
============================  =====  ===========  =========================================

A new scheme is a subclass of :class:`Integrator` with ``@register_integrator("name")``;
the Simulator looks it up by name.  Integrators have no entry point group: the module that
defines one is imported through a config's ``plugins:`` list or ``--plugin`` (a ``.py``
file or a module name, :mod:`uvms_pin.loading.plugins`); docs/plugins.md has a worked example.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, ClassVar

import numpy as np
import pinocchio as pin

from ..registry import PluginRegistry

if TYPE_CHECKING:
    from .actuators import Actuators
    from .current import Current
    from .dynamics import Dynamics
    from .joint_locks import JointLocks


class StepDynamics:
    """What an integrator evaluates: zeta_dot = f(q, zeta) of eq. 9-10 for the generalized
    force that the actuators apply over the step, and the run's current.

    Args:
        workspace: an evaluation workspace that only this object's integrator uses, so
            that :meth:`solve_mass` refers to the integrator's own last evaluation.
        actuators: the run's actuators; :attr:`Actuators.applied` is held over a step and
            :attr:`Actuators.version` changes whenever it may have changed.
        current: the run's ocean current, held over a step.
        locks: the run's locked joints (:mod:`uvms_pin.physics.joint_locks`), held over a
            step; None or empty: none.
    """

    def __init__(self, workspace: Dynamics, actuators: Actuators, current: Current,
                 locks: JointLocks | None = None) -> None:
        self.workspace = workspace
        self.actuators = actuators
        self.current = current
        self.locks = locks if locks else None
        self.model = workspace.model

    @property
    def applied(self) -> np.ndarray:
        """The generalized force held over the step, (6+n,)."""
        return self.actuators.applied

    @property
    def input_version(self) -> int:
        """Changes whenever :attr:`applied` may have changed."""
        return self.actuators.version

    def acceleration(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """zeta_dot at (q, zeta); a view of the workspace's buffer, valid until the next call."""
        current = None if self.current.still_water else self.current.velocity
        a = self.workspace.evaluate(q, v, self.actuators.applied, current)
        if self.locks is not None and self.locks.dofs:   # the locked joints' brake torque
            self.locks.project(a, self.workspace.solve_mass)
        return a

    def solve_mass(self, rhs: np.ndarray) -> np.ndarray:
        """M(q)^-1 rhs at the q of the last :meth:`acceleration` call (a new array); with
        locked joints, the locked system's (their entries 0)."""
        x = self.workspace.solve_mass(rhs)
        if self.locks is not None and self.locks.dofs:
            self.locks.project(x, self.workspace.solve_mass)
        return x

    def stop_locked(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The velocity just after the locks now engaged stop their joints at q (a new
        array; :meth:`JointLocks.stop`)."""
        return self.locks.stop(v, self.workspace.mass_matrix(q))


class Integrator(ABC):
    """One integration scheme; it owns whatever it carries from one step to the next.

    One instance serves one run (a :class:`~uvms_pin.sim.run_data.RunData` makes it), and
    steps that run's state in order.

    Attributes:
        name: registry name (set by :func:`register_integrator`).
        order: global order of accuracy on a smooth problem.
        evaluations: dynamics evaluations per step.
    """

    name: ClassVar[str] = ""
    order: ClassVar[int]
    evaluations: ClassVar[int]

    def __init__(self, dynamics: StepDynamics) -> None:
        self.dynamics = dynamics
        self.model = dynamics.model

    @abstractmethod
    def step(self, q: np.ndarray, v: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """(q, zeta) after dt, as new arrays (the inputs are not modified)."""

    def restart(self) -> None:
        """Forget what was carried from the last step: the dynamics changed at this state
        (a joint locked or let go).  Schemes that carry nothing need not override it."""
        return None


#: the integrators, name -> class (the shared plugin registry; no entry point group: a
#: module that defines one is imported through ``plugins:``)
INTEGRATORS = PluginRegistry("integrator", None, Integrator, (), params=False)
_INTEGRATORS = INTEGRATORS.classes   # the dict itself (uvms_pin.loading.plugins reads it)


def register_integrator(name: str):
    """Class decorator: register an :class:`Integrator` subclass under ``name``."""

    def register(cls: type[Integrator]) -> type[Integrator]:
        return INTEGRATORS.register(name, cls)

    return register


def integrators() -> dict[str, type[Integrator]]:
    """Registered integrators, name -> class."""
    return INTEGRATORS.all()


def integrator_class(name: str, where: str = "simulation.integrator") -> type[Integrator]:
    """The integrator registered as ``name``.

    Raises:
        ConfigError: unknown name; lists the known ones, and the closest.
    """
    return INTEGRATORS.get(name, where, "")


@register_integrator("semi_implicit_euler")
class SemiImplicitEuler(Integrator):
    """zeta+ = zeta + dt f(q, zeta); q+ = q (+) dt zeta+ (symplectic Euler, first order)."""

    order = 1
    evaluations = 1

    def step(self, q: np.ndarray, v: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        v_next = v + dt * self.dynamics.acceleration(q, v)
        return pin.integrate(self.model, q, v_next * dt), v_next


@register_integrator("verlet")
class VelocityVerlet(Integrator):
    """Velocity Verlet with a predicted velocity: one evaluation per step, second order.

    q+ = q (+) (zeta dt + a dt^2 / 2); a+ = f(q+, zeta + a dt); zeta+ = zeta + (a + a+) dt / 2.

    Cache: a+ is the next step's a.  When the applied input changes between steps, the
    change is added exactly, M(q+)^-1 (tau_new - tau_old), with the factor of M(q+) that its
    own workspace kept from the evaluation of a+ (nothing else evaluates there).
    """

    order = 2
    evaluations = 1

    def __init__(self, dynamics: StepDynamics) -> None:
        super().__init__(dynamics)
        nv = self.model.nv
        self._a = np.zeros(nv)          # f at the current state, for the input _a_tau
        self._a_tau = np.zeros(nv)      # the input a was evaluated with
        self._a_version = -1            # its version
        self._a_valid = False
        self._step = np.zeros(nv)

    def restart(self) -> None:
        self._a_valid = False

    def step(self, q: np.ndarray, v: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        dynamics = self.dynamics
        applied = dynamics.applied
        a = self._a
        if not self._a_valid:
            a[:] = dynamics.acceleration(q, v)
            self._a_tau[:] = applied
            self._a_valid = True
        elif dynamics.input_version != self._a_version:
            a += dynamics.solve_mass(applied - self._a_tau)
            self._a_tau[:] = applied
        step = self._step
        np.multiply(a, 0.5 * dt * dt, out=step)
        step += dt * v
        q_next = pin.integrate(self.model, q, step)
        np.multiply(a, dt, out=step)
        step += v                                   # predicted velocity v + a dt
        a_next = dynamics.acceleration(q_next, step)
        v_next = a + a_next
        v_next *= 0.5 * dt
        v_next += v
        a[:] = a_next
        self._a_tau[:] = applied
        self._a_version = dynamics.input_version
        return q_next, v_next


@register_integrator("rk2")
class Heun(Integrator):
    """Heun's method (explicit trapezoidal RK2) with its stages on the manifold."""

    order = 2
    evaluations = 2

    def step(self, q: np.ndarray, v: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        acceleration, model = self.dynamics.acceleration, self.model
        a1 = acceleration(q, v).copy()
        v2 = v + dt * a1
        a2 = acceleration(pin.integrate(model, q, dt * v), v2)
        return pin.integrate(model, q, 0.5 * dt * (v + v2)), v + 0.5 * dt * (a1 + a2)


@register_integrator("rk4")
class RungeKutta4(Integrator):
    """Classical RK4 in the chart u -> q_k (+) u of the step's start (Munthe-Kaas).

    In the chart the configuration obeys u_dot = J_r(u)^-1 zeta, where
    J_r(u) = d(q_k (+) u)/du is Pinocchio's ``dIntegrate`` with respect to u (identity for
    revolute joints, the right Jacobian of SE(3) for the free flyer).  Stages that instead
    add body velocities of different configurations as if they lived in one tangent space
    are only second order on SE(3); this is fourth order.
    """

    order = 4
    evaluations = 4

    def _chart_rate(self, q: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.linalg.solve(pin.dIntegrate(self.model, q, u, pin.ARG1), v)

    def step(self, q: np.ndarray, v: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        acceleration, model = self.dynamics.acceleration, self.model
        du1, dv1 = v, acceleration(q, v).copy()
        u2, v2 = 0.5 * dt * du1, v + 0.5 * dt * dv1
        dv2 = acceleration(pin.integrate(model, q, u2), v2).copy()
        du2 = self._chart_rate(q, u2, v2)
        u3, v3 = 0.5 * dt * du2, v + 0.5 * dt * dv2
        dv3 = acceleration(pin.integrate(model, q, u3), v3).copy()
        du3 = self._chart_rate(q, u3, v3)
        u4, v4 = dt * du3, v + dt * dv3
        dv4 = acceleration(pin.integrate(model, q, u4), v4).copy()
        du4 = self._chart_rate(q, u4, v4)
        u = dt / 6.0 * (du1 + 2.0 * du2 + 2.0 * du3 + du4)
        return pin.integrate(model, q, u), v + dt / 6.0 * (dv1 + 2.0 * dv2 + 2.0 * dv3 + dv4)
