"""Set-based range tasks (Section 3.7): keep a variable x in [lo, hi].

As velocity bounds  Lambda (lo + m - x) <= J zeta <= Lambda (hi - m - x)  (used by
:mod:`uvms_pin.ik.hqp`), or, for the closed form of :mod:`uvms_pin.ik.nullspace`, as an
equality row switched in by a smooth activation when x comes within ``band`` of
``[lo + m, hi - m]``.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ...errors import ConfigError
from ..frame_cache import Kinematics
from ..status import TaskKind
from .task import Task
from .task_params import INF, positive_vector

if TYPE_CHECKING:
    from ...physics.state import State
    from ...sim.system import System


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

    def _rows(self, x: list[float], lower: np.ndarray, upper: np.ndarray, ref: np.ndarray,
              act: np.ndarray) -> None:
        """Per selected row k: the velocity bounds, the equality-form reference and the
        activation, written into row k of the buffers.

        Scalar math on purpose: these vectors have 1 to n entries, where NumPy's per-call
        overhead would dominate the solve.
        """
        lo, hi = self.current_range(x)
        gain, margin, band = self._gain_list, self._margin_list, self._band_list
        big = 0.5 * INF
        for k, j in enumerate(self._rows_sel):
            xj, g, b = x[j], gain[j], band[j]
            a = lo[j] + margin[j]
            c = hi[j] - margin[j]
            finite_lo, finite_hi = abs(a) < big, abs(c) < big
            lower[k] = g * (a - xj) if finite_lo else -INF
            upper[k] = g * (c - xj) if finite_hi else INF
            ref[k] = g * ((a if xj < a else c if xj > c else xj) - xj)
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
            act[k] = up if up > dn else dn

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
        self._rows(self.value_list(kin), lower, upper, ref, act)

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
