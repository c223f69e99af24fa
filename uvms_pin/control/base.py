"""Plugin protocol and registry for motion controllers and force schemes.

Two plugin families, each a small abstract base class plus a registry keyed by name:

* :class:`MotionController` (eq. 16-30): measured state + reference motion -> tau^M;
* :class:`ForceScheme` (eq. 13-14): measured force -> tau^F (scheme 1) and/or a velocity
  correction zeta_F (scheme 2).

A plugin declares its parameters as a frozen dataclass ``Params`` (every field with a
default, so that ``{}`` builds it) and is registered with a decorator::

    @register_motion_controller("my_controller")
    class MyController(MotionController):
        @dataclass(frozen=True)
        class Params:
            gain: float = 1.0     # [N s/m]
        ...

Another package adds a plugin without editing this one through a Python entry point in
the group ``uvms_pin.motion_controllers`` or ``uvms_pin.force_schemes`` (name = plugin
name, value = ``package.module:Class``).  Entry points are loaded lazily, the first time
a registry is read.  :func:`make_motion_controller` / :func:`make_force_scheme` build a
plugin from a name and a parameter mapping; an unknown name or parameter raises
:class:`~uvms_pin.errors.ConfigError` listing the known ones.

Without a package, a config's ``plugins:`` list (or ``--plugin``) imports a module or a
``.py`` file whose decorators register its classes (:mod:`uvms_pin.loading.plugins`).
docs/plugins.md is the guide: the contracts, loading, and a worked example per family.
"""

from __future__ import annotations

import warnings
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ..errors import ConfigError
from ..registry import PluginRegistry

if TYPE_CHECKING:
    from ..physics.state import State
    from ..sim.measurement import Measurement
    from ..sim.system import System

MOTION_GROUP = "uvms_pin.motion_controllers"
FORCE_GROUP = "uvms_pin.force_schemes"


# ----------------------------------------------------------------------------- data


@dataclass
class MotionReference:
    """The motion controller's reference (the loop's integrated IK output).

    Attributes:
        q_pin_r: reference configuration (eta_r, q_r) as a Pinocchio q, shape (7+n,).
        zeta_r: reference velocity [nu_1,r nu_2,r qdot_r], reference body frame, (6+n,).
        zeta_r_dot: its time derivative, (6+n,).

    The loop integrates zeta_r = zeta_d + zeta_F (eq. 14) into q_pin_r with
    ``pin.integrate``, so zeta_r is a body velocity of the *reference* configuration.
    """

    q_pin_r: np.ndarray
    zeta_r: np.ndarray
    zeta_r_dot: np.ndarray

    @classmethod
    def hold(cls, q_pin_r: np.ndarray) -> MotionReference:
        """A set-point: the configuration ``q_pin_r`` at rest (zeta_r = zeta_r_dot = 0)."""
        q = np.array(q_pin_r, dtype=float)
        nv = q.size - 1
        return cls(q, np.zeros(nv), np.zeros(nv))


@dataclass
class ForceOutput:
    """What a force scheme returns at one control instant: all the loop reads from it.

    Attributes:
        tau_F: generalized force added to tau^M (scheme 1, eq. 13), (6+n,); zeros if unused.
        zeta_F: velocity correction added to zeta_d (scheme 2, eq. 14), (6+n,); zeros if
            unused.
        in_contact: whether the scheme sees the end-effector in contact along f_d; the
            loop switches the end-effector task with it (eq. 31: out of contact the force
            directions approach at x_l, in contact they are left to the force loop).
    """

    tau_F: np.ndarray  # noqa: N815 - the paper's symbol
    zeta_F: np.ndarray  # noqa: N815 - the paper's symbol
    in_contact: bool


# ----------------------------------------------------------------------------- bases


class _Plugin:
    """What both families share: a name, a ``Params`` dataclass and telemetry."""

    #: registry name, set by the register decorator
    name: ClassVar[str] = ""

    @dataclass(frozen=True)
    class Params:
        """No parameters."""

    def __init__(self, system: System, params: Any = None) -> None:
        self.system = system
        self.params = self.Params() if params is None else params
        if not isinstance(self.params, self.Params):
            raise TypeError(f"{type(self).__name__} expects a {self.Params.__qualname__}, got "
                            f"{type(self.params).__name__}; build it with make_* or "
                            "config.from_dict.")

    def telemetry(self) -> dict[str, np.ndarray]:
        """Internal signals after the last :meth:`compute` (name -> array).

        The key set and every shape are the same at every call (the Simulator records them
        into preallocated arrays, copying them).  Returned arrays may be the plugin's own
        buffers, valid until the next call.
        """
        return {}


class MotionController(_Plugin, ABC):
    """A motion control law (Section 3.4): tau^M from the measured state and a reference.

    Subclasses implement :meth:`compute` (and usually :meth:`reset`).

    Attributes:
        integral_action: True when the law has an integral or adaptive action, which force
            scheme 1 rejects (Section 3.4); see :func:`check_compatible`.
    """

    integral_action: ClassVar[bool] = False

    @property
    def has_integral_action(self) -> bool:
        """Whether this instance (with its parameters) integrates an error."""
        return self.integral_action

    def reset(self, state: State) -> None:
        """Clear internal state (integrators, estimates) at the start of a run."""

    @abstractmethod
    def compute(self, measurement: Measurement, reference: MotionReference,
                dt: float) -> np.ndarray:
        """tau^M, shape (6+n,), for the measured state and the reference; ``dt`` [s] is the
        control period (used to integrate adaptive laws and integrators)."""


class ForceScheme(_Plugin, ABC):
    """An explicit force control scheme (Section 3.1-3.2, eq. 13-14).

    Attributes:
        compatible_with_integral_motion: False for scheme 1, whose position loop closed
            around the force loop rejects a steady force action when the motion law
            integrates (Section 3.4).
    """

    compatible_with_integral_motion: ClassVar[bool] = True

    def reset(self, state: State) -> None:
        """Clear integrators and filters at the start of a run."""

    def velocity_scaling(self) -> np.ndarray | None:
        """K_dim of eq. 14 as a (6+n,) diagonal when zeta_F = K_dim J_pos^T u_F, else None.

        The loop checks it against the IK's weights W: unless K_dim is proportional to
        W^-1, zeta_F has a part in the null space of the IK's weighted inverse, which the
        reference q_r integrates for as long as u_F is not zero (docs/motion_control.md).
        """
        return None

    @abstractmethod
    def compute(self, measurement: Measurement, J_pos: np.ndarray, x_dot: np.ndarray,
                f_desired: np.ndarray, dt: float) -> ForceOutput:
        """Force control action.

        Args:
            measurement: measured state and contact force f (inertial axes).
            J_pos: end-effector position Jacobian (eq. 5), shape (3, 6+n).
            x_dot: end-effector velocity J_pos zeta (replaces f_dot, Section 3.7), (3,).
            f_desired: desired contact force f_d, inertial axes, (3,).
            dt: control period [s], the Simulator's.

        Returns:
            a :class:`ForceOutput` (it may be the scheme's own, reused at every call).
        """


def check_compatible(scheme: ForceScheme, controller: MotionController) -> None:
    """Raise ConfigError when ``scheme`` cannot run with ``controller`` (Section 3.4).

    Force scheme 1 closes the position loop around the force loop: an integral or adaptive
    motion action would reject its steady-state force action.
    """
    if not scheme.compatible_with_integral_motion and controller.has_integral_action:
        raise ConfigError(
            f"force scheme '{scheme.name}' is not compatible with motion controller "
            f"'{controller.name}', which has an integral or adaptive action (Section 3.4): "
            "use a motion law without one (e.g. 'sliding_mode') or a force scheme that "
            "acts on the velocity reference.")


def check_velocity_scaling(scheme: ForceScheme, weights: np.ndarray) -> None:
    """Warn when the scheme's K_dim (eq. 14) is not proportional to W^-1, W the IK's weights.

    At a steady state with a motion error e left along a force direction (e.g. an
    unplanned wall), J_pos zeta_r = 0 and

        zeta_r = [W^-1 J^T (J W^-1 J^T)^-1 - K_dim J^T (J K_dim J^T)^-1] e,

    which the loop integrates into q_r for ever unless K_dim = c W^-1 (the vehicle then
    drifts at constant speed; docs/motion_control.md).
    """
    scaling = scheme.velocity_scaling()
    if scaling is None:
        return
    product = np.asarray(scaling, dtype=float) * np.asarray(weights, dtype=float)
    if np.ptp(product) <= 1e-9 * np.abs(product).max():
        return
    warnings.warn(
        f"force scheme '{scheme.name}': K_dim {np.unique(scaling).tolist()} is not "
        f"proportional to the inverse of the IK weights W {np.unique(weights).tolist()}: "
        "zeta_F (eq. 14) then has a part in the null space of the IK's weighted inverse, "
        "which the reference integrates for as long as a motion error remains along a "
        "force direction (the vehicle drifts). Set control.force_scheme.params.k_dim "
        "proportional to 1 / W (docs/motion_control.md).", UserWarning, stacklevel=3)


# ----------------------------------------------------------------------------- registry


_MOTION = PluginRegistry("motion controller", MOTION_GROUP, MotionController,
                         ("uvms_pin.control.motion",))
_FORCE = PluginRegistry("force scheme", FORCE_GROUP, ForceScheme, ("uvms_pin.control.force",))


def register_motion_controller(name: str):
    """Class decorator: register a :class:`MotionController` subclass under ``name``.

    Raises:
        TypeError: not a MotionController, or ``Params`` is not a frozen dataclass.
        ValueError: the name is taken by another class.
    """
    return lambda cls: _MOTION.register(name, cls)


def register_force_scheme(name: str):
    """Class decorator: register a :class:`ForceScheme` subclass under ``name``."""
    return lambda cls: _FORCE.register(name, cls)


def motion_controllers() -> dict[str, type[MotionController]]:
    """Registered motion controllers, name -> class (built-ins and entry points)."""
    return _MOTION.all()


def force_schemes() -> dict[str, type[ForceScheme]]:
    """Registered force schemes, name -> class (built-ins and entry points)."""
    return _FORCE.all()


def refresh_plugins() -> None:
    """Read the entry points again (e.g. after installing a plugin package): motion
    controllers, force schemes and IK tasks."""
    from ..ik import refresh_ik_tasks

    _MOTION.refresh()
    _FORCE.refresh()
    refresh_ik_tasks()


def make_motion_controller(system: System, name: str, params: Mapping | None = None, *,
                           source: str = "<dict>", prefix: str = "") -> MotionController:
    """Build the motion controller ``name`` for ``system`` from a parameter mapping.

    Args:
        params: parameter name -> value; missing keys take the plugin's defaults.
        source, prefix: file and key path named in error messages.

    Raises:
        ConfigError: unknown name (lists the known ones), unknown, mistyped or invalid
            parameter (lists the known keys).
    """
    return _MOTION.make(system, name, params, source, prefix)


def make_force_scheme(system: System, name: str, params: Mapping | None = None, *,
                      source: str = "<dict>", prefix: str = "") -> ForceScheme:
    """Build the force scheme ``name`` for ``system`` (see :func:`make_motion_controller`)."""
    return _FORCE.make(system, name, params, source, prefix)
