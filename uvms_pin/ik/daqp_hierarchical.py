"""The DAQP hierarchical back end of :class:`~uvms_pin.ik.HqpIK` (the default).

One call of DAQP's native hierarchical mode (``break_points``, soft rows) on the W-scaled
u = W^(1/2) zeta.  DAQP's exit flag is not a feasibility test (docs/ik.md, *DAQP's exit
flags*), so the levels' violations are measured at DAQP's point: all met (to
:data:`DAQP_MET_TOL`) -> DAQP's answer as it is; a violated level is polished by exact
lexicographic least squares on DAQP's active set, or, if that is rejected, answered by
DAQP's cascade.  Exit flag -6 (dependent rows) and -1 from zero rows whose bounds exclude 0
are answered by DAQP again on repaired rows; any other failure falls back to the cascade.
"""

from __future__ import annotations

import daqp
import numpy as np

from ..errors import InfeasibleTaskError
from .nullspace import lexicographic_ls
from .status import SolvePath
from .tasks import INF

#: DAQP settings for the hierarchical mode: a soft-constraint weight of 1e-8 and a primal
#: tolerance of 1e-9 give ~1e-9 agreement with exact lexicographic least squares (smaller
#: rho_soft makes DAQP fail on some stacks).
DAQP_HIERARCHICAL_SETTINGS = {"rho_soft": 1e-8, "primal_tol": 1e-9}
#: DAQP's exit flags (DAQP's constants; docs/ik.md says what they mean for a hierarchy).
DAQP_EXIT_FLAGS = {2: "soft optimal", 1: "optimal", -1: "infeasible", -2: "cycling",
                   -3: "unbounded", -4: "iteration limit", -5: "non-convex",
                   -6: "over-determined initial active set"}
#: A row counts as met by DAQP's hierarchical answer within this violation (DAQP meets
#: rows to its primal_tol, 1e-9, per normalised row; margin for row norms up to ~10).
DAQP_MET_TOL = 1e-8


class DaqpHierarchical:
    """DAQP's hierarchical mode and the active-set polish (a part of :class:`HqpIK`).

    Works on HqpIK's stacked buffers ``_Ad``, ``_bl``, ``_bu``, ``_sense`` and
    ``_break_points`` ([joint bound rows (level 0, if limits); task rows]).
    """

    def _daqp_call(self) -> tuple[np.ndarray, int]:
        u, _, flag, info = daqp.solve(None, None, self._Ad, self._bu.copy(), self._bl.copy(),
                                      self._sense, self._break_points, **self.solver_options)
        trace = self.last_trace
        trace.exitflag = int(flag)
        trace.iterations = int(info["iterations"])
        return u, int(flag)

    def _load(self, lower, upper, lb_u, ub_u) -> None:
        """Fill the stacked rows' bounds: [joint bounds (level 0); task rows]."""
        nb = self._nb
        if nb:
            if np.any(lb_u > ub_u + 1e-12):
                raise InfeasibleTaskError(f"joint bounds are empty: lower {lb_u.tolist()} > "
                                          f"upper {ub_u.tolist()}.")
            self._bl[:nb] = lb_u
            self._bu[:nb] = ub_u
        self._bl[nb:] = lower  # range rows already carry +-INF for missing bounds
        self._bu[nb:] = upper

    def _violations(self, u: np.ndarray) -> np.ndarray:
        """Per-level squared violations of the stacked rows at u (bound rows first)."""
        z = self._Ad @ u
        v = np.maximum(z - self._bu, 0.0) + np.minimum(z - self._bl, 0.0)
        return np.add.reduceat(v * v, self._level_starts)

    def _levels_met(self, u: np.ndarray, tol: float) -> bool:
        """Whether every level's violation at u (stacked rows, bound rows first) is within
        ``tol``: :meth:`_violations` as one scalar loop (a handful of rows, where NumPy's
        per-call cost would dominate), stopping at the first level that is not met."""
        z = (self._Ad @ u).tolist()
        lower, upper = self._bl.tolist(), self._bu.tolist()
        tol2 = tol * tol
        starts = self._level_starts.tolist()
        for start, stop in zip(starts, [*starts[1:], len(z)], strict=True):
            r2 = 0.0
            for i in range(start, stop):
                if z[i] > upper[i]:
                    r2 += (z[i] - upper[i]) * (z[i] - upper[i])
                elif z[i] < lower[i]:
                    r2 += (z[i] - lower[i]) * (z[i] - lower[i])
            if r2 > tol2:
                return False
        return True

    def _solve_daqp(self, Au, lower, upper, lb_u, ub_u):
        self._load(lower, upper, lb_u, ub_u)
        u, flag = self._daqp_call()
        self.last_trace.path = SolvePath.DAQP
        if flag == -6:  # dependent rows in a level: DAQP again on independent rows
            self._reduce_levels()
            u, flag = self._daqp_call()
            self.last_trace.path = SolvePath.DAQP_REDUCED
            self._restore_levels()
        if flag == -1 and self._open_unmeetable_zero_rows():
            u, flag = self._daqp_call()
            self.last_trace.path = SolvePath.DAQP_ZERO_ROWS
        if flag < 0:
            self._fallback("daqp-hierarchical", "hqp/daqp",
                           f"exit flag {flag}: {DAQP_EXIT_FLAGS.get(flag, 'unknown')}")
            u, slacks = self._solve_cascade(Au, lower, upper, lb_u, ub_u, solver="daqp")
            polished = self._polish(u)
            self.last_trace.path = SolvePath.CASCADE_FALLBACK
            return (u, slacks) if polished is None else (polished, slacks)
        # Exit flag 1 ("optimal") or 2 ("soft optimal": a soft row kept a slack above
        # primal_tol).  In the hierarchical mode every level but the last is soft and a
        # soft row's slack is rho_soft times its multiplier, so 2 is DAQP's usual answer on
        # a feasible stack; and 1 does not prove every level met either (a relaxed level
        # whose slack is spread over rows of small multipliers).  So the levels are
        # measured at DAQP's point: all met -> DAQP's answer as it is.
        if self._levels_met(u, DAQP_MET_TOL):
            return u, None
        # a level is really violated: DAQP's slack weight and its row normalisation bias
        # that level's least squares; polish on DAQP's active set
        polished = self._polish(u)
        if polished is not None:
            self.last_trace.path = SolvePath.DAQP_POLISH
            return polished, None
        # polishing rejected (the active set of a relaxed level was not DAQP's): the
        # cascade, still with DAQP, one level at a time (named in the result)
        u, slacks = self._solve_cascade(Au, lower, upper, lb_u, ub_u, solver="daqp")
        self._load(lower, upper, lb_u, ub_u)
        polished = self._polish(u)
        self.last_trace.path = SolvePath.DAQP_CASCADE
        return (u, slacks) if polished is None else (polished, slacks)

    def _open_unmeetable_zero_rows(self) -> bool:
        """Open the bounds of the rows that are zero and exclude 0, e.g. a task whose
        Jacobian vanishes at a singularity (manipulability at w = 0); True if there were any.

        No zeta changes such a row's violation, so the lexicographic optimum is the same
        without it; DAQP, which normalises its rows, cannot soften it and reports the stack
        infeasible (exit flag -1).  The next :meth:`_load` restores the bounds; the result
        still reports the level's violation, from the stack's own bounds.
        """
        unmeetable = ~self._Ad.any(axis=1) & ((self._bl > 0.0) | (self._bu < 0.0))
        if not unmeetable.any():
            return False
        self._bl[unmeetable] = -INF
        self._bu[unmeetable] = INF
        return True

    def _reduce_levels(self) -> None:
        """Replace each equality level's rows by independent ones with the same least
        squares (J = U S V^T: rows S V^T, right-hand side U^T e; rows of zero singular
        value become 0 = (U^T e)_i, left out).  Undone by :meth:`_restore_levels`."""
        nb = self._nb
        self._saved = (self._Ad.copy(), self._bl.copy(), self._bu.copy(), self._sense.copy())
        for k in self._eq_levels:
            rows = self._eq_rows[k]
            if len(rows) < 2:
                continue
            idx = np.array(rows) + nb
            U, sv, Vt = np.linalg.svd(self._Ad[idx], full_matrices=False)
            rank = int(np.count_nonzero(sv > 1e-10 * max(1.0, float(sv[0]))))
            e = U.T @ self._bl[idx]
            J = sv[:, None] * Vt
            J[rank:] = 0.0
            e[rank:] = 0.0
            self._Ad[idx] = J
            self._bl[idx] = e
            self._bu[idx] = e
            # a zero row with zero bounds is trivially met; make it a plain inequality
            self._sense[idx[rank:]] = 0

    def _restore_levels(self) -> None:
        self._Ad[...], self._bl[...], self._bu[...], self._sense[...] = self._saved

    def _polish(self, u: np.ndarray) -> np.ndarray | None:
        """Exact lexicographic LS on the active set of DAQP's solution ``u``, or None.

        Equality rows and inequality rows at (or beyond) a bound become equality rows at
        that bound; the result is accepted if it keeps every other row feasible and no
        level's violation grows.
        """
        Ad, bl, bu = self._Ad, self._bl, self._bu
        tol = 1e-7
        z = Ad @ u
        eq = bl == bu
        up = ~eq & (z >= bu - tol)
        lo = ~eq & ~up & (z <= bl + tol)
        active = eq | up | lo
        target = np.where(up, bu, bl)
        levels = []
        start = 0
        for end in self._break_points.tolist():
            idx = np.flatnonzero(active[start:end]) + start
            levels.append((Ad[idx], target[idx]))
            start = end
        up_ = lexicographic_ls(levels, Ad.shape[1], self._exact)
        zp = Ad @ up_
        if np.any(~active & ((zp > bu + tol) | (zp < bl - tol))):
            return None
        v0 = np.maximum(z - bu, 0.0) + np.minimum(z - bl, 0.0)
        v1 = np.maximum(zp - bu, 0.0) + np.minimum(zp - bl, 0.0)
        r0 = np.sqrt(np.add.reduceat(v0 * v0, self._level_starts))
        r1 = np.sqrt(np.add.reduceat(v1 * v1, self._level_starts))
        # accept when no level is worse, lexicographically (first differing level decides;
        # on the norms, so that a 1e-10 violation of a higher level is not a tie)
        for a, b in zip(r1.tolist(), r0.tolist(), strict=True):
            tol = 1e-12 * max(1.0, b)
            if a > b + tol:
                return None
            if a < b - tol:
                break
        return up_

