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
from dataclasses import dataclass
from typing import TYPE_CHECKING

from .status import SolvePath

if TYPE_CHECKING:
    import numpy as np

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
    """

    name: str
    stack: TaskStack
    weights: np.ndarray
    last_trace: SolveTrace | None = None

    @abstractmethod
    def solve(self, state: State) -> IkResult:
        """zeta_d at ``state`` (actual motion variables, Section 3.3).

        Raises:
            StateError: non-finite state or task rows.
            InfeasibleTaskError: a level is relaxed and relaxation is off.
        """

    @property
    def last_info(self) -> dict:
        """Deprecated: the last trace as a dict; use :attr:`last_trace`."""
        warnings.warn("IkSolver.last_info is deprecated and will be removed in the next "
                      "release; use last_trace (a SolveTrace).", DeprecationWarning,
                      stacklevel=2)
        return {} if self.last_trace is None else self.last_trace.as_dict()
