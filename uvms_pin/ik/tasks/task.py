"""The equality task base (pink's ``tasks/task.py``): J zeta = x_dot_d + Lambda (x_d - x).

Every task maps the system velocity zeta = [nu_1 nu_2 qdot] (eq. 1, Pinocchio's ``v``)
to a task velocity through a Jacobian, and asks for the desired task velocity

    x_dot_d + Lambda (x_d - x)                                    (the bracket of eq. 15)

computed from the *actual* motion variables x of the given state (Section 3.3: under force
control, integrating the IK output would drift from the real motion).  The set-based
tasks of Section 3.7 are in :mod:`.range_task`, the shared parameter checks in
:mod:`.task_params`.

Like pink's tasks, a subclass implements only :meth:`Task.compute_error` (x_d - x) and
:meth:`Task.compute_jacobian`; the base class applies the gain, the feed-forward velocity,
the selection of axes and the per-axis velocity overrides of eq. 31.  Kinematics are read
from a :class:`~uvms_pin.ik.frame_cache.Kinematics` cache that calls Pinocchio's
``computeJointJacobians`` once per solve.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ...errors import ConfigError
from ..frame_cache import Kinematics
from ..status import TaskKind
from .task_params import (
    check_references,
    finite_vector,
    params_keywords,
    positive_vector,
    select_axes,
)

if TYPE_CHECKING:
    from ...physics.state import State
    from ...sim.system import System


# ============================================================================ tasks
class Task(ABC):
    """Base class of an equality task: J zeta = x_dot_d + Lambda (x_d - x) (eq. 15).

    Subclasses implement :meth:`compute_error` (x_d - x, full dimension) and
    :meth:`compute_jacobian` (full dimension x nv); everything else is done here.

    **Two ways to build a task, one unit convention each.**  The constructor is the Python
    API and takes SI units: angles in radians (as in the rest of :mod:`uvms_pin`).  A config
    builds a task by its registered name (:func:`~uvms_pin.ik.register_task`,
    :func:`~uvms_pin.ik.make_task`): its ``params`` mapping is validated into the class's
    ``Params``, a frozen dataclass whose fields are exactly the keys a config may use
    (:func:`uvms_pin.config.from_dict`: an unknown key raises ConfigError naming its path
    and listing the known keys).  ``Params`` mirrors the constructor's keywords in config
    units: an angle is declared once, in degrees, with the suffix ``_deg`` (the project's
    convention, "a config key that takes degrees ends in _deg"), e.g. ``limit_deg`` for the
    constructor's ``limit``.  :meth:`from_params` converts with :func:`params_keywords`,
    the only place where degrees become radians, and calls the constructor.  A task whose
    constructor needs more (the system, as :class:`~uvms_pin.ik.JointLimitsTask`)
    overrides :meth:`from_params`.

    The register decorator sets the class attribute ``task_type`` to the registry name
    (the config's ``task:``); the instance attribute ``name`` is the label of this task in
    results.

    Args:
        dim: full task dimension.
        gain: Lambda, a positive scalar or a positive vector (a diagonal matrix) [1/s].
        axes: rows to keep (indices or labels); None keeps all.  This is the selection of
            eq. 31 (H); rows left out are not constrained at all.
        name: label used in results.
        labels: names of the axes, for ``axes`` and messages.

    Raises:
        ConfigError: non-positive or non-finite gain, bad axes.
    """

    kind: TaskKind = TaskKind.EQUALITY
    labels: tuple[str, ...] = ()
    #: registry name, set by :func:`~uvms_pin.ik.register_task`
    task_type: str = ""

    @dataclass(frozen=True)
    class Params:
        """No parameters."""

    def __init__(self, dim: int, gain: Any = 1.0, *, axes: Sequence[int | str] | None = None,
                 name: str | None = None, labels: Sequence[str] | None = None) -> None:
        self.dim = int(dim)
        if labels is not None:
            self.labels = tuple(labels)
        elif len(self.labels) != self.dim:
            self.labels = tuple(str(i) for i in range(self.dim))
        self.name = name or type(self).__name__
        self.gain = gain
        self._axes = select_axes(axes, self.dim, self.labels)
        self.size = self.dim if self._axes is None else int(self._axes.size)
        self._rows_sel = list(range(self.dim)) if self._axes is None else self._axes.tolist()
        # row selector: None (all), a slice (contiguous axes: a view) or an index array
        sel = self._rows_sel
        self._sel = (None if self._axes is None else
                     slice(sel[0], sel[-1] + 1) if sel == list(range(sel[0], sel[-1] + 1))
                     else self._axes)
        self.feedforward = np.zeros(self.dim)
        self._override = np.full(self.dim, np.nan)
        self._override_axes = np.zeros(self.dim, dtype=bool)
        self._has_override = False
        self._plain = True  # no feed-forward, no override: fast path
        self._own_kin: Kinematics | None = None

    @classmethod
    def from_params(cls, system: System, params: Any) -> Task:
        """Build from validated ``Params`` (``<name>_deg`` fields in degrees, see above).

        Raises:
            ConfigError: a ``joint`` or ``frame`` parameter that the system does not have.
        """
        check_references(system, params)
        return cls(**params_keywords(params))

    # ---------------------------------------------------------------- abstract
    @abstractmethod
    def compute_error(self, kin: Kinematics) -> np.ndarray:
        """x_d - x in task coordinates, shape (dim,), from the actual state."""

    @abstractmethod
    def compute_jacobian(self, kin: Kinematics) -> np.ndarray:
        """Task Jacobian in terms of zeta, shape (dim, nv)."""

    # ---------------------------------------------------------------- settings
    @property
    def gain(self) -> np.ndarray:
        """Lambda (diagonal), shape (dim,) [1/s]."""
        return self._gain

    @gain.setter
    def gain(self, value: Any) -> None:
        self._gain = positive_vector(f"{self.name} gain", value, self.dim)
        self._gain.flags.writeable = False
        self._gain_list = self._gain.tolist()

    @property
    def axes(self) -> tuple[int, ...]:
        """Selected rows (indices into the full task)."""
        return tuple(range(self.dim)) if self._axes is None else tuple(self._axes.tolist())

    def set_feedforward(self, velocity: Any) -> None:
        """Set x_dot_d (full dimension).

        Raises:
            StateError: non-finite entry.
        """
        self.feedforward = finite_vector(f"{self.name} feed-forward", velocity, self.dim)
        self._refresh()

    def set_velocity_override(self, values: Mapping | Sequence) -> None:
        """Per-axis desired velocity that replaces x_dot_d + Lambda (x_d - x) (eq. 31).

        ``values`` is a mapping {axis: velocity} or a sequence of ``dim`` entries where
        None/NaN means "not overridden".  For the approach phase of eq. 31 give the force
        direction the approach velocity x_l; in contact give it 0 so that the IK servoes no
        set-point along the force direction (or build the task without that axis).

        Raises:
            ConfigError: unknown axis or infinite velocity.
        """
        out = np.full(self.dim, np.nan)
        if isinstance(values, Mapping):
            for a, v in values.items():
                idx = select_axes([a], self.dim, self.labels)
                i = int(a) if idx is None else int(idx[0])
                if v is not None:
                    out[i] = float(v)
        else:
            vals = list(values)
            if len(vals) != self.dim:
                raise ConfigError(f"{self.name}: velocity override needs {self.dim} entries; got "
                                  f"{len(vals)}.")
            for i, v in enumerate(vals):
                if v is not None:
                    out[i] = float(v)
        if np.any(np.isinf(out)):
            raise ConfigError(f"{self.name}: velocity override must be finite; got "
                              f"{out.tolist()}.")
        self._override = out
        self._refresh()

    def clear_velocity_override(self) -> None:
        """Remove every override: all axes servo x_d again."""
        self._override = np.full(self.dim, np.nan)
        self._refresh()

    def _refresh(self) -> None:
        self._override_axes = ~np.isnan(self._override)
        self._has_override = bool(self._override_axes.any())
        self._plain = not self._has_override and not np.any(self.feedforward)

    # ---------------------------------------------------------------- evaluation
    def reference(self, kin: Kinematics) -> np.ndarray:
        """Selected x_dot_d + Lambda (x_d - x), with overrides; shape (size,)."""
        e = self.gain * self.compute_error(kin)
        if not self._plain:
            e += self.feedforward
            if self._has_override:
                np.copyto(e, self._override, where=self._override_axes)
        return e if self._sel is None else e[self._sel]

    def selected_jacobian(self, kin: Kinematics) -> np.ndarray:
        """Selected rows of the Jacobian, shape (size, nv)."""
        J = self.compute_jacobian(kin)
        return J if self._sel is None else J[self._sel]

    def fill_rows(self, kin: Kinematics, A: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                  ref: np.ndarray, act: np.ndarray) -> None:
        """Write this task's rows into buffer views (the solvers' fast path).

        Equality rows: the Jacobian rows and ``ref`` = the reference (activation 1).  Their
        bounds ``lower = upper = ref`` are the stack's to write
        (:meth:`~uvms_pin.ik.stack.TaskStack.fill`, one copy for all equality rows).
        """
        J = self.compute_jacobian(kin)
        A[:] = J if self._sel is None else J[self._sel]
        ref[:] = self.reference(kin)

    def _kin(self, system: System, state: State) -> Kinematics:
        if self._own_kin is None or self._own_kin.system is not system:
            self._own_kin = Kinematics(system)
        return self._own_kin.update(state)

    def error(self, system: System, state: State) -> np.ndarray:
        """x_dot_d + Lambda (x_d - x) at ``state`` (selected axes, overrides applied)."""
        return np.array(self.reference(self._kin(system, state)))

    def jacobian(self, system: System, state: State) -> np.ndarray:
        """Task Jacobian at ``state`` in terms of zeta (selected axes), (size, nv)."""
        return np.array(self.selected_jacobian(self._kin(system, state)))

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, size={self.size})"


