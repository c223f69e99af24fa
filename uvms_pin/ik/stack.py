"""The task stack shared by both solvers, and the case study's presets (Section 4).

:class:`TaskStack` compiles levels of tasks (highest priority first) into preallocated row
buffers; :func:`case_study_levels` and :func:`paper_weights` are the three-level stack of
eq. 34 and the weights W of the weighted pseudoinverse in eq. 15.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ConfigError, StateError
from .frame_cache import Kinematics
from .status import TaskKind
from .tasks import (
    ONE_DEG,
    TEN_DEG,
    EndEffectorPositionTask,
    FramePositionTask,
    JointAvoidTask,
    RollPitchRangeTask,
    Task,
)
from .tasks.task_params import positive_vector

if TYPE_CHECKING:
    from ..physics.state import State
    from ..sim.system import System


def paper_weights(system: System) -> np.ndarray:
    """Diagonal of W = blockdiag{10 I_6, I_n} of the case study (Section 4), the weights of
    the weighted pseudoinverse in eq. 15."""
    return np.concatenate([np.full(6, 10.0), np.ones(system.n_joints)])


def case_study_levels(system: System, target: Any = None, *, ee_gain: float = 2.0,
                      attitude_limit: float = TEN_DEG, attitude_gain: float = 1.0,
                      q2_distance: float = 2.0 * TEN_DEG, q2_gain: float = 1.0
                      ) -> list[Task]:
    """The three-level stack of the case study (eq. 34).

    1. x_p: end-effector position, target [2.21, 0, z_start] by default;
    2. x_s: roll and pitch kept in +-10 deg (returned to +-9 deg from outside, 2 deg band);
    3. x_t: q_2 kept at least ``q2_distance`` away from the singularity q_2 = 0.
    """
    if target is None:
        z0 = FramePositionTask().position(Kinematics(system).update(system.initial_state()))[2]
        target = (2.21, 0.0, float(z0))
    one = ONE_DEG
    return [
        EndEffectorPositionTask(target, ee_gain),
        RollPitchRangeTask(attitude_limit, attitude_gain, margin=one, band=2.0 * one),
        JointAvoidTask(1, q2_distance, gain=q2_gain, margin=one, band=2.0 * one, name="q2_away"),
    ]


def as_levels(levels: Sequence[Task | Sequence[Task]]) -> list[list[Task]]:
    """Normalise ``levels`` (tasks, or sequences of tasks sharing a priority) to lists.

    Raises:
        ConfigError: empty stack, empty level or a non-task entry.
    """
    out: list[list[Task]] = []
    for i, lev in enumerate(levels):
        tasks = [lev] if isinstance(lev, Task) else list(lev)
        if not tasks:
            raise ConfigError(f"level {i} holds no task.")
        for t in tasks:
            if not isinstance(t, Task):
                raise ConfigError(f"level {i} holds {t!r}, which is not an ik Task.")
        out.append(tasks)
    if not out:
        raise ConfigError("the task stack is empty.")
    return out


def weights_vector(system: System, weights: Any) -> np.ndarray:
    """Diagonal of W (positive, size nv) from None (identity), a vector or a diagonal matrix.

    Raises:
        ConfigError: wrong size, non-positive entry or a non-diagonal matrix.
    """
    nv = system.nv
    if weights is None:
        return np.ones(nv)
    arr = np.asarray(weights, dtype=float)
    if arr.ndim == 2:
        if arr.shape != (nv, nv) or np.any(arr - np.diag(np.diag(arr))):
            raise ConfigError(f"W must be diagonal {nv} x {nv} (a weight per dof); a full matrix "
                              "is not supported.")
        arr = np.diag(arr).copy()
    return positive_vector("W", arr, nv)


class TaskStack:
    """Levels of tasks compiled into preallocated row buffers (shared by both solvers).

    After :meth:`fill`, rows ``level_slices[k]`` of ``A`` hold level k's Jacobian rows
    (zeta space); equality rows have ``lower == upper == ref``; range rows hold their
    velocity bounds in ``lower``/``upper``, their equality-form reference in ``ref`` and their
    activation in ``act`` (equality rows: 1).
    """

    def __init__(self, system: System, levels: Sequence[Task | Sequence[Task]]) -> None:
        self.system = system
        self.levels = as_levels(levels)
        self.kin = Kinematics(system)
        self.nv = system.nv
        blocks = []
        start = 0
        self.level_slices: list[slice] = []
        for tasks in self.levels:
            lstart = start
            for t in tasks:
                blocks.append((t, start, start + t.size))
                start += t.size
            self.level_slices.append(slice(lstart, start))
        self.blocks = blocks
        self.m = start
        self.A = np.zeros((self.m, self.nv))
        self.lower = np.zeros(self.m)
        self.upper = np.zeros(self.m)
        self.ref = np.zeros(self.m)
        self.act = np.ones(self.m)
        self.is_eq = np.zeros(self.m, dtype=bool)
        for t, a, b in blocks:
            self.is_eq[a:b] = t.kind == TaskKind.EQUALITY
        self._views = [(t, (self.A[a:b], self.lower[a:b], self.upper[a:b], self.ref[a:b],
                            self.act[a:b])) for t, a, b in blocks]
        self._has_eq = bool(self.is_eq.any())
        self.level_has_range = [bool(np.any(~self.is_eq[s])) for s in self.level_slices]
        self.level_names = [tuple(t.name for t in tasks) for tasks in self.levels]

    def fill(self, state: State) -> Kinematics:
        """Evaluate every task at ``state`` into the buffers (one kinematics update).

        Raises:
            StateError: non-finite state, or a task produced a non-finite row.
        """
        kin = self.kin.update(state)
        for t, views in self._views:
            t.fill_rows(kin, *views)
        A, ref = self.A, self.ref
        if self._has_eq:  # equality rows: lower = upper = ref
            np.copyto(self.lower, ref, where=self.is_eq)
            np.copyto(self.upper, ref, where=self.is_eq)
        # one cheap test (NaN and Inf propagate through the sums); details only if it fails
        if not math.isfinite(float(ref @ ref) + float(A.sum())):
            bad = [t.name for t, a, b in self.blocks
                   if not (np.isfinite(A[a:b]).all() and np.isfinite(ref[a:b]).all())]
            raise StateError(f"task(s) {bad} produced non-finite Jacobian or reference rows; "
                             "check targets and the state.")
        return kin

    def violations(self, Azeta: np.ndarray) -> np.ndarray:
        """Row violations of J zeta against [lower, upper] (equality rows: J zeta - ref)."""
        return np.maximum(Azeta - self.upper, 0.0) + np.minimum(Azeta - self.lower, 0.0)
