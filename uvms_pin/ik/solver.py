"""The contract every IK back end meets: :class:`IkSolver`, and the trace of a solve.

A solver holds a :class:`~uvms_pin.ik.stack.TaskStack` (``stack``; ``stack.levels`` are the
priority levels), the diagonal of W (``weights``, size nv) and a display ``name``;
``solve(state)`` returns an :class:`~uvms_pin.ik.IkResult` and leaves a
:class:`SolveTrace` in ``last_trace``.  :func:`uvms_pin.ik.make_ik` builds one from a
config's ``control.ik`` section.
"""

from __future__ import annotations

import warnings
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .status import SolvePath

if TYPE_CHECKING:
    from ..physics.state import State
    from .result import IkResult
    from .stack import TaskStack


@dataclass(slots=True)
class SolveTrace:
    """What one solve did (was the dict ``last_info``).

    Attributes:
        path: how the answer was found (:class:`SolvePath`); None before any solve.
        exitflag: DAQP's exit flag of its last call (hierarchical mode only), else None.
        iterations: DAQP's iterations of that call, else None.
        fallbacks: QPs another solver answered (as :attr:`IkResult.fallbacks`).
        branches: blended solutions of the closed form (range rows in transition), else None.
    """

    path: SolvePath | None = None
    exitflag: int | None = None
    iterations: int | None = None
    fallbacks: int = 0
    branches: int | None = None

    def as_dict(self) -> dict:
        """The old ``last_info`` layout: only the keys that were set."""
        out: dict = {}
        if self.exitflag is not None:
            out["exitflag"] = self.exitflag
            out["iterations"] = self.iterations
        if self.path is not None:
            out["path"] = self.path
        if self.fallbacks:
            out["fallbacks"] = self.fallbacks
        if self.branches is not None:
            out["branches"] = self.branches
        return out


class IkSolver(ABC):
    """Task-priority IK: from the actual state to zeta_d = [nu_1 nu_2 qdot].

    Attributes a back end sets in its constructor:
        stack: the :class:`~uvms_pin.ik.stack.TaskStack` (levels highest priority first).
        weights: diagonal of W, shape (nv,).
        name: the label its results carry in :attr:`IkResult.solver`.
        last_trace: the :class:`SolveTrace` of the last solve (None before one).
        fixed_joints: the joints :meth:`fix_joints` fixed (none at first).
    """

    name: str
    stack: TaskStack
    weights: np.ndarray
    last_trace: SolveTrace | None = None
    #: the joints (0 for q_1) :meth:`fix_joints` fixed
    fixed_joints: tuple[int, ...] = ()

    @abstractmethod
    def solve(self, state: State) -> IkResult:
        """zeta_d at ``state`` (actual motion variables, Section 3.3).

        Raises:
            StateError: non-finite state or task rows.
            InfeasibleTaskError: a level is relaxed and relaxation is off.
        """

    def fix_joints(self, joints: Sequence[int]) -> None:
        """Treat ``joints`` (0 for q_1) as fixed from the next solve, and the others as free:
        their columns of the task Jacobians are removed, so zeta_d gives them no rate (a
        locked joint).  Back ends that scale by W^-1/2 (both of this package's) take it as an
        infinite weight: :func:`fixed_scaling`."""
        raise NotImplementedError(f"the IK back end {type(self).__name__} cannot fix joints.")

    @property
    def last_info(self) -> dict:
        """Deprecated: the last trace as a dict; use :attr:`last_trace`."""
        warnings.warn("IkSolver.last_info is deprecated and will be removed in the next "
                      "release; use last_trace (a SolveTrace).", DeprecationWarning,
                      stacklevel=2)
        return {} if self.last_trace is None else self.last_trace.as_dict()


def fixed_scaling(weights: np.ndarray, joints: Sequence[int]) -> np.ndarray:
    """W^-1/2 of the weighted problem u = W^1/2 zeta (eq. 15), with 0 for the fixed
    ``joints``' dofs (6 + j): an infinite weight, which removes their columns from A W^-1/2
    and gives them zeta_d = 0."""
    scaling = 1.0 / np.sqrt(weights)
    scaling[[6 + int(j) for j in joints]] = 0.0
    return scaling
