"""Task-priority IK as a hierarchy of QPs: :class:`HqpIK`.

Solves lex min over zeta of (||v_1||^2, ..., ||v_k||^2, ||zeta||_W^2), v_i level i's
violations: J zeta - e on equality rows (e = x_dot_d + Lambda (x_d - x), Section 3.3) and
the distance of J zeta to [lower, upper] on range rows (Section 3.7).  Joint limits
(``limits=``) are hard bounds on qdot.  With equality levels only this is the closed
form's point (eq. 15, augmented projectors); an infeasible level is met in the
least-squares sense and reported "relaxed".  ``manipulator_primary=True`` is eq. 32.

Back ends, one a module: :mod:`~uvms_pin.ik.daqp_hierarchical` (the default,
:data:`DEFAULT_SOLVER`), :mod:`~uvms_pin.ik.cascade` (any qpsolvers name) and
:mod:`~uvms_pin.ik.osqp_levels` (``"osqp"``).  A fallback to another solver warns once,
is counted in :attr:`IkResult.fallbacks` and named in the result's label;
``allow_fallback=False`` raises :class:`SolverFallbackError`.  docs/ik.md has the details
and the measurements behind them.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ..config import IkConfig
from ..errors import ConfigError, InfeasibleTaskError, SolverFallbackError, StateError
from .cascade import CASCADE_SOLVER_OPTIONS as _CASCADE_OPTIONS
from .cascade import QpCascade
from .daqp_hierarchical import DAQP_HIERARCHICAL_SETTINGS as _DAQP_SETTINGS
from .daqp_hierarchical import DaqpHierarchical
from .nullspace import Damping, manipulator_primary
from .osqp_levels import OsqpLevels
from .result import IkResult, LevelResult
from .solver import IkSolver, SolveTrace, fixed_scaling
from .stack import TaskStack, weights_vector
from .status import LevelStatus, SolvePath
from .tasks import JointLimitsTask

#: Back end used when none is given: the config schema's default (``IkConfig.solver``),
#: the fastest exact one (docs/ik.md, benchmarks/bench_ik.py).
DEFAULT_SOLVER: str = IkConfig.__dataclass_fields__["solver"].default

_OK, _RELAXED, _INACTIVE = LevelStatus.OK, LevelStatus.RELAXED, LevelStatus.INACTIVE

#: names that moved to a back end's module: old import path -> (module, name)
_MOVED = {"DAQP_HIERARCHICAL_SETTINGS": "daqp_hierarchical", "DAQP_EXIT_FLAGS":
          "daqp_hierarchical", "DAQP_MET_TOL": "daqp_hierarchical",
          "CASCADE_SOLVER_OPTIONS": "cascade", "OSQP_REGULARIZATION": "osqp_levels"}


def __getattr__(name: str):
    if name in _MOVED:
        import importlib

        module = _MOVED[name]
        warnings.warn(f"uvms_pin.ik.hqp.{name} moved to uvms_pin.ik.{module}.{name}; the old "
                      "path goes in the next release.", DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module(f"{__package__}.{module}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def available_solvers() -> list[str]:
    """Back ends usable here: "daqp-hierarchical" and the installed qpsolvers solvers."""
    import qpsolvers  # with SciPy, a quarter of a second: only when a cascade is asked for

    return ["daqp-hierarchical", *qpsolvers.available_solvers]


def solver_available(solver: str) -> bool:
    """Whether ``solver`` is a back end here (the default without loading qpsolvers)."""
    return solver == "daqp-hierarchical" or solver in available_solvers()


class HqpIK(DaqpHierarchical, QpCascade, OsqpLevels, IkSolver):
    """Hierarchical-QP task-priority IK.

    Args:
        system: the :class:`~uvms_pin.System`.
        levels: highest priority first; each a task or a sequence of tasks (equality and
            range tasks may share a level).
        weights: W (diagonal), e.g. :func:`~uvms_pin.ik.stack.paper_weights`; None = I.
        solver: "daqp-hierarchical" or a qpsolvers name (see :func:`available_solvers`).
        limits: joint position/velocity limits as hard bounds (:class:`JointLimitsTask`).
        manipulator_primary: eq. 32 (first level by the arm alone).
        regularization: rho of the cascade's per-level term rho ||zeta||_W^2 (keeps each
            QP strictly convex; the final level makes the result independent of it up to
            O(rho)).
        feasibility_tol: a level whose residual exceeds it is reported "relaxed".
        allow_relaxation: if False, a relaxed level raises InfeasibleTaskError.
        damping, damping_max, singular_threshold: damping of eq. 32's arm-only
            pseudoinverse (:class:`~uvms_pin.ik.nullspace.Damping`).
        solver_options: extra keyword arguments for the solver.
        allow_fallback: if False, a level the chosen solver fails on raises
            :class:`SolverFallbackError` instead of being handed to another solver (which
            warns the first time and is counted in :attr:`IkResult.fallbacks`).

    Raises:
        ConfigError: unknown solver, bad weights, or eq. 32 without an equality first level.
    """

    def __init__(self, system, levels, *, weights=None, solver: str = DEFAULT_SOLVER,
                 limits: JointLimitsTask | None = None, manipulator_primary: bool = False,
                 regularization: float = 1e-10, feasibility_tol: float = 1e-6,
                 allow_relaxation: bool = True, damping: float = 0.0,
                 damping_max: float = 0.05, singular_threshold: float = 0.05,
                 solver_options: dict | None = None, allow_fallback: bool = True) -> None:
        self.system = system
        self.stack = TaskStack(system, levels)
        self.weights = weights_vector(system, weights)
        self._winv_sqrt = 1.0 / np.sqrt(self.weights)
        self._w_sqrt = np.sqrt(self.weights)
        if not solver_available(solver):
            raise ConfigError(f"IK solver {solver!r} is not available; choose one of "
                              f"{available_solvers()}.")
        self.solver = solver
        self.name = solver if solver == "daqp-hierarchical" else f"hqp/{solver}"
        if limits is not None and not isinstance(limits, JointLimitsTask):
            raise ConfigError("limits must be a JointLimitsTask (or None).")
        self.limits = limits
        self.manipulator_primary = bool(manipulator_primary)
        if self.manipulator_primary and not self.stack.is_eq[self.stack.level_slices[0]].all():
            raise ConfigError("manipulator_primary (eq. 32) needs a first level of equality "
                              "tasks (the end-effector task).")
        if not (math.isfinite(regularization) and regularization > 0.0):
            raise ConfigError(f"regularization must be positive; got {regularization}.")
        self.regularization = float(regularization)
        if not feasibility_tol > 0.0:
            raise ConfigError(f"feasibility_tol must be positive; got {feasibility_tol}.")
        self.feasibility_tol = float(feasibility_tol)
        self.allow_relaxation = bool(allow_relaxation)
        self.damping = Damping(damping, damping_max, singular_threshold)
        base = (_DAQP_SETTINGS if solver == "daqp-hierarchical"
                else _CASCADE_OPTIONS.get(solver, {}))
        self.solver_options = {**base, **(solver_options or {})}
        self.allow_fallback = bool(allow_fallback)
        self._warned_fallback = False
        self._osqp: dict[int, tuple] = {}  # level -> (shape key, OSQP workspace, index maps)

        st = self.stack
        n = st.nv
        self._joint_idx = (6 + np.asarray(limits.axes)) if limits is not None else None
        nb = 0 if limits is None else len(self._joint_idx)
        self._nb = nb
        # DAQP buffers: [bound rows (level 0, if limits); task rows]
        m = nb + st.m
        self._Ad = np.zeros((m, n))
        if nb:
            self._Ad[np.arange(nb), self._joint_idx] = 1.0
        self._bu = np.zeros(m)
        self._bl = np.zeros(m)
        self._sense = np.zeros(m, dtype=np.intc)
        ends = [sl.stop + nb for sl in st.level_slices]
        self._break_points = np.array(([nb] if nb else []) + ends, dtype=np.intc)
        self._Au = self._Ad[nb:]
        self._eq_rows = [np.flatnonzero(st.is_eq[sl]).__add__(sl.start).tolist()
                         for sl in st.level_slices]
        self._eq_levels = [k for k, rows in enumerate(self._eq_rows) if rows]
        self._bounds = [(sl.start, sl.stop) for sl in st.level_slices]
        self._level_starts = np.array(([0] if nb else []) + [sl.start + nb
                                                            for sl in st.level_slices])
        self._exact = Damping(0.0, 0.0)
        self._fallbacks = 0
        self._fallback_to = ""
        self._range_only = [st.level_has_range[k] and not self._eq_rows[k]
                            for k in range(len(st.levels))]
        self.last_trace: SolveTrace | None = None

    def fix_joints(self, joints) -> None:
        self.fixed_joints = tuple(int(j) for j in joints)
        self._winv_sqrt = fixed_scaling(self.weights, self.fixed_joints)

    # ---------------------------------------------------------------- solve
    def solve(self, state) -> IkResult:
        """zeta_d at ``state`` (a :class:`~uvms_pin.State`, actual motion variables).

        Raises:
            StateError: non-finite state or task rows.
            InfeasibleTaskError: a level is relaxed and ``allow_relaxation`` is False, or
                the hard bounds are infeasible.
            UvmsError: the QP solver failed.
        """
        st = self.stack
        kin = st.fill(state)
        Au = np.multiply(st.A, self._winv_sqrt, out=self._Au)
        lower, upper = st.lower, st.upper
        zeta0 = None
        if self.manipulator_primary:
            sl = st.level_slices[0]
            u0, _ = manipulator_primary(Au[sl], st.ref[sl], self.damping)
            shift = Au @ u0
            lower = lower - shift
            upper = upper - shift
            lower[sl] = 0.0
            upper[sl] = 0.0
            zeta0 = u0 * self._winv_sqrt
        lb_u = ub_u = None
        if self.limits is not None:
            lb, ub = self.limits.joint_bounds(kin)
            if zeta0 is not None:
                lb = lb - zeta0
                ub = ub - zeta0
            idx = self._joint_idx
            lb_u = lb[idx] * self._w_sqrt[idx]
            ub_u = ub[idx] * self._w_sqrt[idx]
        self._fallbacks = 0
        trace = self.last_trace = SolveTrace()
        if self.solver == "daqp-hierarchical":
            u, slacks = self._solve_daqp(Au, lower, upper, lb_u, ub_u)
        else:
            u, slacks = self._solve_cascade(Au, lower, upper, lb_u, ub_u)
            path = SolvePath.CASCADE
            if self.solver != "osqp" or self._fallbacks:
                # remove the O(rho) bias of the per-level regularisation: exact least
                # squares on the cascade's active set (OSQP polishes its own answer)
                self._load(lower, upper, lb_u, ub_u)
                polished = self._polish(u)
                if polished is not None:
                    u = polished
                    path = SolvePath.CASCADE_POLISH
            trace.path = path
        zeta = u * self._winv_sqrt
        if zeta0 is not None:
            zeta += zeta0
        if not math.isfinite(float(zeta @ zeta)):
            raise StateError(f"the IK produced a non-finite zeta_d {zeta.tolist()}: a task "
                             "row is not finite (check targets and custom tasks).")
        label = self.name
        if trace.path is SolvePath.DAQP_CASCADE:
            label = f"{self.name}+cascade"
        if self._fallbacks:
            label = f"{self.name}+{self._fallback_to}-fallback"
            trace.fallbacks = self._fallbacks
        return self._result(zeta, slacks, label)

    def _fallback(self, failed: str, to: str, why: str) -> None:
        """Record a hand-off from ``failed`` to ``to``: warn once, count, or raise."""
        if not self.allow_fallback:
            raise SolverFallbackError(f"IK solver {failed!r} failed ({why}) and "
                                      "allow_fallback is False.")
        if not self._warned_fallback:
            self._warned_fallback = True
            warnings.warn(f"IK solver {failed!r} failed ({why}); {to!r} answers instead "
                          "(counted in IkResult.fallbacks; this warning is shown once per "
                          "solver).", RuntimeWarning, stacklevel=4)
        self._fallbacks += 1
        self._fallback_to = to


    # ---------------------------------------------------------------- report
    def _result(self, zeta: np.ndarray, slacks, label: str) -> IkResult:
        st = self.stack
        Az = (st.A @ zeta).tolist()
        lower, upper = st.lower.tolist(), st.upper.tolist()
        tol = self.feasibility_tol
        out = []
        # scalar loop: a handful of rows, where NumPy's per-call cost would dominate
        for k, (a, b) in enumerate(self._bounds):
            r2 = 0.0
            inside = True
            for i in range(a, b):
                z, lo, hi = Az[i], lower[i], upper[i]
                if z > hi:
                    r2 += (z - hi) * (z - hi)
                elif z < lo:
                    r2 += (lo - z) * (lo - z)
                if inside and not lo + tol < z < hi - tol:
                    inside = False
            res = math.sqrt(r2)
            if res > tol:
                status = _RELAXED
            elif self._range_only[k] and inside:
                status = _INACTIVE
            else:
                status = _OK
            slack = res if slacks is None else slacks[k]
            out.append(LevelResult(k, st.level_names[k], res, slack, status))
        result = IkResult(zeta, tuple(out), label, self._fallbacks)
        if not self.allow_relaxation and result.relaxed_levels:
            k = result.relaxed_levels[0]
            raise InfeasibleTaskError(f"level {k} {st.level_names[k]} cannot be met (residual "
                                      f"{out[k].residual:.3g} > {tol:g}) and relaxation is off.")
        return result
