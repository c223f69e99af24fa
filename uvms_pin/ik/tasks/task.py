"""Task base classes and the validators shared by every task (pink's ``tasks/task.py``).

Every task maps the system velocity zeta = [nu_1 nu_2 qdot] (eq. 1, Pinocchio's ``v``)
to a task velocity through a Jacobian, and asks for the desired task velocity

    x_dot_d + Lambda (x_d - x)                                    (the bracket of eq. 15)

computed from the *actual* motion variables x of the given state (Section 3.3: under force
control, integrating the IK output would drift from the real motion).

Two kinds of task:

* equality tasks (:class:`Task`): J zeta = x_dot_d + Lambda (x_d - x);
* set-based *range* tasks (:class:`RangeTask`, Section 3.7): keep a variable x in
  [lo, hi]; as velocity bounds  Lambda (lo + m - x) <= J zeta <= Lambda (hi - m - x)
  (used by :mod:`uvms_pin.ik.hqp`), or, for the closed form of :mod:`uvms_pin.ik.nullspace`,
  as an equality row that is switched in by a smooth activation when x comes within
  ``band`` of ``[lo + m, hi - m]`` and drives x back inside from outside.

Like pink's tasks, a subclass implements only :meth:`Task.compute_error` (x_d - x) and
:meth:`Task.compute_jacobian`; the base class applies the gain, the feed-forward velocity,
the selection of axes and the per-axis velocity overrides of eq. 31.  Kinematics are read
from a :class:`~uvms_pin.ik.frame_cache.Kinematics` cache that calls Pinocchio's
``computeJointJacobians`` once per solve.
"""

from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ...errors import ConfigError, StateError
from ..frame_cache import Kinematics
from ..status import TaskKind

if TYPE_CHECKING:
    from ...physics.state import State
    from ...sim.system import System

#: DAQP's and this package's stand-in for an infinite bound.
INF = 1.0e30
#: The case study's roll/pitch range (Section 4) and the default q_2 clearance [rad].
TEN_DEG = math.radians(10.0)
ONE_DEG = math.radians(1.0)

# Types of ``Params`` fields (config values; see :func:`uvms_pin.config.from_dict`).
#: a positive scalar or one value per axis (gains, margins, bands)
PerAxis = float | tuple[float, ...]
#: a 3-vector
Vec3 = tuple[float, float, float]
#: a 3 x 3 matrix, row by row
Matrix3 = tuple[Vec3, Vec3, Vec3]
#: a unit quaternion [x y z w]
Quaternion = tuple[float, float, float, float]
#: axis selection: indices or labels
Axes = tuple[int | str, ...]

#: Suffix of a ``Params`` field given in degrees (the project's config convention).
DEG_SUFFIX = "_deg"


# ============================================================================ validation
def positive_vector(name: str, value: Any, dim: int, allow_zero: bool = False) -> np.ndarray:
    """``value`` (a scalar or ``dim`` entries) as a positive (or non-negative) vector.

    Raises:
        ConfigError: wrong size, a non-finite or a non-positive (negative) entry.
    """
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(dim, float(arr))
    if arr.shape != (dim,):
        raise ConfigError(f"{name} must be a scalar or a vector of {dim} entries; got shape "
                          f"{arr.shape}.")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name} must be finite; got {arr.tolist()}.")
    if np.any(arr < 0.0) or (not allow_zero and np.any(arr == 0.0)):
        raise ConfigError(f"{name} must be {'non-negative' if allow_zero else 'positive'}; got "
                          f"{arr.tolist()}.")
    return arr


def finite_vector(name: str, value: Any, dim: int) -> np.ndarray:
    """``value`` as a finite vector of ``dim`` entries (a new array).

    Raises:
        ConfigError: wrong size.
        StateError: a non-finite entry.
    """
    arr = np.array(value, dtype=float).reshape(-1)
    if arr.size != dim:
        raise ConfigError(f"{name} must have {dim} entries; got {arr.size}.")
    if not np.all(np.isfinite(arr)):
        raise StateError(f"{name} holds a non-finite value: {arr.tolist()}. Expected finite "
                         "numbers.")
    return arr


def select_axes(value: Sequence[int | str] | None, dim: int,
                labels: Sequence[str]) -> np.ndarray | None:
    """Row indices of an axis selection (indices or labels); None when all rows are kept.

    Raises:
        ConfigError: unknown label, index out of range, an axis twice, or no axis.
    """
    if value is None:
        return None
    out: list[int] = []
    for a in value:
        if isinstance(a, str):
            if a not in labels:
                raise ConfigError(f"axis '{a}' is not one of {list(labels)}.")
            a = labels.index(a)
        if not isinstance(a, (int, np.integer)) or not 0 <= int(a) < dim:
            raise ConfigError(f"axis {a!r} is out of range [0, {dim}) (labels {list(labels)}).")
        if int(a) in out:
            raise ConfigError(f"axis {a!r} is selected twice.")
        out.append(int(a))
    if not out:
        raise ConfigError("axes selects no axis; leave the task out instead.")
    return None if out == list(range(dim)) else np.array(out, dtype=int)


def wrap_angle(angle: np.ndarray | float) -> np.ndarray:
    """Wrap angles to [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def params_keywords(params: Any) -> dict[str, Any]:
    """Constructor keywords from a task's ``Params``: the one place degrees become radians.

    A field ``<name>_deg`` becomes the keyword ``<name>`` in radians (a sequence entry by
    entry; None stays None); every other field is passed as it is.
    """
    out: dict[str, Any] = {}
    for field in dataclasses.fields(params):
        value = getattr(params, field.name)
        key = field.name
        if key.endswith(DEG_SUFFIX):
            key = key[:-len(DEG_SUFFIX)]
            if isinstance(value, (list, tuple)):
                value = np.radians(value).tolist()
            elif value is not None:
                value = math.radians(value)
        out[key] = value
    return out


def check_references(system: System, params: Any) -> None:
    """Check a task's ``joint`` and ``frame`` parameters against ``system``.

    Raises:
        ConfigError: a joint index out of range or an unknown joint name; a frame id out
            of range or an unknown frame name (the message names the parameter and lists
            the valid ones).
    """
    from ...errors import close_matches

    joint = getattr(params, "joint", None)
    if joint is not None:
        names = list(system.uvms.joint_names)
        n = len(names)
        if isinstance(joint, bool) or not isinstance(joint, (int, str)):
            raise ConfigError(f"parameter 'joint' is {joint!r}; expected a joint name or a "
                              f"0-based index in [0, {n}).")
        if isinstance(joint, int) and not 0 <= joint < n:
            raise ConfigError(f"parameter 'joint' is {joint}, out of range: expected a 0-based "
                              f"index in [0, {n}) (the paper's q_2 is index 1) or a joint "
                              f"name {names}.")
        if isinstance(joint, str) and joint not in names:
            raise ConfigError(f"parameter 'joint' is {joint!r}, which is not a manipulator "
                              f"joint; joints are {names}.{close_matches(joint, names)}")
    if hasattr(params, "frame"):
        frame = params.frame
        frames = [f.name for f in system.model.frames]
        if isinstance(frame, bool):
            raise ConfigError(f"parameter 'frame' is {frame!r}; expected a frame name or id.")
        if isinstance(frame, int) and not 0 <= frame < len(frames):
            raise ConfigError(f"parameter 'frame' is {frame}, out of range: expected a frame "
                              f"id in [0, {len(frames)}) or a frame name {frames}.")
        if isinstance(frame, str) and frame not in frames:
            raise ConfigError(f"parameter 'frame' is {frame!r}, which is not a frame of the "
                              f"model.{close_matches(frame, frames)} Frames: {frames}.")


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
        self._has_override = bool(np.any(~np.isnan(self._override)))
        self._plain = not self._has_override and not np.any(self.feedforward)

    # ---------------------------------------------------------------- evaluation
    def reference(self, kin: Kinematics) -> np.ndarray:
        """Selected x_dot_d + Lambda (x_d - x), with overrides; shape (size,)."""
        e = self.gain * self.compute_error(kin)
        if not self._plain:
            e += self.feedforward
            if self._has_override:
                e = np.where(np.isnan(self._override), e, self._override)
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


# ============================================================================ range tasks
class RangeTask(Task):
    """Set-based task: keep x in [lo, hi] (Section 3.7: "activate the secondary tasks only
    when the relevant variables are out of a desired range").

    With m = ``margin`` and the inner range [lo + m, hi - m]:

    * velocity bounds (HQP): Lambda (lo + m - x) <= J zeta <= Lambda (hi - m - x).  Inside
      the inner range zeta = 0 satisfies them (the task is inactive unless the motion
      heads for the boundary faster than Lambda times the distance); from outside they
      drive x back to the inner range; an infinite bound gives no row bound;
    * equality form (closed form): desired velocity Lambda (clip(x, lo + m, hi - m) - x),
      switched in with an activation (the ``act`` rows of :meth:`fill_rows`): 0 farther
      than ``band`` inside the inner range, 1 outside it, a smoothstep in between
      (``band = 0``: a step).

    Subclasses implement :meth:`compute_value` and :meth:`compute_jacobian`, and pass
    their range to this constructor (one-sided tasks: +-inf, or override
    :meth:`current_range`).

    Raises:
        ConfigError: NaN bound, empty inner range, negative margin or band, bad gain.
    """

    kind: TaskKind = TaskKind.RANGE

    def __init__(self, dim: int, lo: Any, hi: Any, gain: Any = 1.0, *, margin: Any = 0.0,
                 band: Any = 0.0, axes: Sequence[int | str] | None = None,
                 name: str | None = None, labels: Sequence[str] | None = None) -> None:
        super().__init__(dim, gain, axes=axes, name=name, labels=labels)
        self.set_range(lo, hi, margin)
        self.band = band

    @property
    def margin(self) -> np.ndarray:
        """m: an outside x is returned to [lo + m, hi - m], shape (dim,)."""
        return self._margin

    @margin.setter
    def margin(self, value: Any) -> None:
        self.set_range(self.lo, self.hi, value)

    @property
    def band(self) -> np.ndarray:
        """Width of the closed form's activation band inside [lo + m, hi - m], (dim,)."""
        return self._band

    @band.setter
    def band(self, value: Any) -> None:
        self._band = positive_vector(f"{self.name} band", value, self.dim, allow_zero=True)
        self._band.flags.writeable = False
        self._band_list = self._band.tolist()

    def set_range(self, lo: Any, hi: Any, margin: Any = None) -> None:
        """Set [lo, hi] (entries may be +-inf for a one-sided range) and, unless None, the
        margin m.

        Raises:
            ConfigError: NaN bound, negative margin, or lo + m >= hi - m.
        """
        m = (self._margin if margin is None else
             positive_vector(f"{self.name} margin", margin, self.dim, allow_zero=True))
        lo = np.broadcast_to(np.asarray(lo, dtype=float), (self.dim,)).copy()
        hi = np.broadcast_to(np.asarray(hi, dtype=float), (self.dim,)).copy()
        if np.any(np.isnan(lo)) or np.any(np.isnan(hi)):
            raise ConfigError(f"{self.name}: range bounds must not be NaN.")
        if np.any(lo + m >= hi - m):
            raise ConfigError(f"{self.name}: range [{lo.tolist()}, {hi.tolist()}] with margin "
                              f"{m.tolist()} is empty; need lo + margin < hi - margin.")
        m.flags.writeable = False
        self._margin, self._margin_list = m, m.tolist()
        self.lo, self.hi = lo, hi
        self._lo_list, self._hi_list = lo.tolist(), hi.tolist()

    @abstractmethod
    def compute_value(self, kin: Kinematics) -> np.ndarray:
        """The ranged variable x, shape (dim,)."""

    def current_range(self, x: Sequence[float]) -> tuple[Sequence[float], Sequence[float]]:
        """[lo, hi] that applies at x (overridden by one-sided tasks that pick a side)."""
        return self._lo_list, self._hi_list

    def _rows(self, x: list[float]) -> tuple[list[float], ...]:
        """Per selected row: (lower, upper, ref, activation), as Python floats.

        Scalar math on purpose: these vectors have 1 to n entries, where NumPy's per-call
        overhead would dominate the solve.
        """
        lo, hi = self.current_range(x)
        gain, margin, band = self._gain_list, self._margin_list, self._band_list
        lower, upper, ref, act = [], [], [], []
        big = 0.5 * INF
        for j in self._rows_sel:
            xj, g, b = x[j], gain[j], band[j]
            a = lo[j] + margin[j]
            c = hi[j] - margin[j]
            finite_lo, finite_hi = abs(a) < big, abs(c) < big
            lower.append(g * (a - xj) if finite_lo else -INF)
            upper.append(g * (c - xj) if finite_hi else INF)
            ref.append(g * ((a if xj < a else c if xj > c else xj) - xj))
            up = dn = 0.0
            if finite_hi:
                if b > 0.0:
                    t = min(1.0, max(0.0, (xj - c + b) / b))
                    up = t * t * (3.0 - 2.0 * t)
                else:
                    up = 1.0 if xj >= c else 0.0
            if finite_lo:
                if b > 0.0:
                    t = min(1.0, max(0.0, (a + b - xj) / b))
                    dn = t * t * (3.0 - 2.0 * t)
                else:
                    dn = 1.0 if xj <= a else 0.0
            act.append(up if up > dn else dn)
        return lower, upper, ref, act

    def compute_error(self, kin: Kinematics) -> np.ndarray:
        x = self.compute_value(kin)
        lo, hi = self.current_range(x.tolist())
        lo = np.asarray(lo, dtype=float) + self.margin
        hi = np.asarray(hi, dtype=float) - self.margin
        return np.clip(x, lo, hi) - x

    def value_list(self, kin: Kinematics) -> list[float]:
        """x as a list of floats (override for speed)."""
        return self.compute_value(kin).tolist()

    def fill_rows(self, kin: Kinematics, A: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                  ref: np.ndarray, act: np.ndarray) -> None:
        """Write this task's rows into buffer views (the solvers' fast path)."""
        J = self.compute_jacobian(kin)
        A[:] = J if self._sel is None else J[self._sel]
        lower[:], upper[:], ref[:], act[:] = self._rows(self.value_list(kin))

    def evaluate(self, kin: Kinematics) -> tuple[np.ndarray, ...]:
        """Selected (J, lower velocity, upper velocity, equality reference, activation)."""
        m = self.size
        A = np.zeros((m, kin.nv))
        lower, upper, ref, act = (np.zeros(m) for _ in range(4))
        self.fill_rows(kin, A, lower, upper, ref, act)
        return A, lower, upper, ref, act

    def bounds(self, system: System, state: State) -> tuple[np.ndarray, np.ndarray]:
        """Velocity bounds (lower, upper) on J zeta at ``state`` (selected axes)."""
        _, lower, upper, _, _ = self.evaluate(self._kin(system, state))
        return np.array(lower), np.array(upper)

    def value(self, system: System, state: State) -> np.ndarray:
        """x at ``state`` (full dimension)."""
        return np.array(self.compute_value(self._kin(system, state)))
