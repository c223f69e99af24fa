"""The qpsolvers cascade back end of :class:`~uvms_pin.ik.HqpIK` (``solver=<qpsolvers name>``).

One QP per level (Kanoun et al.; Escande et al.) over the directions the equality rows of
the levels above leave free (a null-space basis): level i minimises ||J_e zeta - e||^2 +
||w||^2 + rho ||zeta||_W^2, with slacks w on its range rows and the range rows above kept at
their optimal slack; a final QP picks the W-minimum-norm point of what is left.  With
``solver="osqp"`` each level is OSQP's own (:mod:`~uvms_pin.ik.osqp_levels`).  A level the
chosen solver fails on is handed to DAQP (a fallback, never silent).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ..errors import InfeasibleTaskError, UvmsError
from .tasks import INF

#: Per-solver options for the cascade.
CASCADE_SOLVER_OPTIONS: dict[str, dict] = {
    "osqp": {"eps_abs": 1e-9, "eps_rel": 1e-9, "polishing": True, "max_iter": 20000,
             "verbose": False, "warm_starting": True, "polish_refine_iter": 5},
    "proxqp": {"eps_abs": 1e-10, "eps_rel": 0.0},
    "daqp": {"primal_tol": 1e-10},
}

_HALF_INF = 0.5 * INF


class QpCascade:
    """The cascade of one QP per level (a part of :class:`HqpIK`)."""

    def _qp(self, P, q, G, h, solver: str | None = None) -> np.ndarray:
        import qpsolvers  # loaded on the first cascade (hqp.available_solvers)

        name = solver or self.solver
        opts = self.solver_options if solver is None else CASCADE_SOLVER_OPTIONS.get(name, {})
        if name in qpsolvers.sparse_solvers and name not in qpsolvers.dense_solvers:
            import scipy.sparse as sp

            P = sp.csc_matrix(P)
            G = sp.csc_matrix(G) if G is not None else None
        why = "no solution"
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                x = qpsolvers.solve_qp(P, q, G, h, solver=name, **opts)
            except Exception as exc:  # e.g. quadprog's ValueError on degenerate rows
                x, why = None, f"{type(exc).__name__}: {exc}"
        if x is None or not np.all(np.isfinite(x)):
            if name != "daqp":  # e.g. quadprog with parallel active rows: DAQP copes
                self._fallback(name, "daqp", why)
                return self._qp(np.asarray(P.todense()) if hasattr(P, "todense") else P, q,
                                np.asarray(G.todense()) if hasattr(G, "todense") else G, h,
                                "daqp")
            raise UvmsError(f"QP solver {name!r} failed on an IK level.")
        return np.asarray(x)


    def _solve_cascade(self, Au, lower, upper, lb_u, ub_u, solver: str | None = None):
        st = self.stack
        n = st.nv
        rho = self.regularization
        use_osqp = (solver or self.solver) == "osqp"
        margin = 1e-9 if use_osqp else 0.0  # OSQP meets the rows above to ~its eps
        up = np.zeros(n)
        Z = np.eye(n)
        G_acc: list[np.ndarray] = []
        h_acc: list[np.ndarray] = []
        if lb_u is not None:
            if np.any(lb_u > ub_u + 1e-12):
                raise InfeasibleTaskError(f"joint bounds are empty: lower {lb_u.tolist()} > "
                                          f"upper {ub_u.tolist()}.")
            E = np.zeros((len(self._joint_idx), n))
            E[np.arange(len(self._joint_idx)), self._joint_idx] = 1.0
            fin_u, fin_l = ub_u < _HALF_INF, lb_u > -_HALF_INF
            G_acc += [E[fin_u], -E[fin_l]]
            h_acc += [ub_u[fin_u], -lb_u[fin_l]]
        slacks = []
        for k, sl in enumerate(st.level_slices):
            r = Z.shape[1]
            eq = st.is_eq[sl]
            Je, e = Au[sl][eq], lower[sl][eq]
            Ji, li, hi = Au[sl][~eq], lower[sl][~eq], upper[sl][~eq]
            fu, fl = hi < _HALF_INF, li > -_HALF_INF
            Ju, Jl = Ji[fu], Ji[fl]
            mu, ml = len(Ju), len(Jl)
            mi = len(Ji)
            if r == 0:
                slacks.append(float("nan"))
                continue
            JeZ = Je @ Z
            re = e - Je @ up
            Ga = np.vstack(G_acc) if G_acc else None
            x = None
            if use_osqp:
                out = self._osqp_level(
                    k, r, JeZ if len(Je) else None, re,
                    None if Ga is None else Ga @ Z,
                    None if Ga is None else np.concatenate(h_acc) - Ga @ up,
                    Ji @ Z if mi else None,
                    np.where(fl, li - Ji @ up, -np.inf) if mi else None,
                    np.where(fu, hi - Ji @ up, np.inf) if mi else None)
                if out is None:
                    self._fallback("osqp", "daqp", f"no solution on level {k}")
                else:
                    x = np.concatenate([out[0], out[2]])
            if x is None:
                P = np.zeros((r + mi, r + mi))
                P[:r, :r] = JeZ.T @ JeZ + rho * np.eye(r)
                P[r:, r:] = np.eye(mi)
                q = np.zeros(r + mi)
                q[:r] = -JeZ.T @ re
                Gs, hs = [], []
                if Ga is not None:
                    Gs.append(np.hstack([Ga @ Z, np.zeros((len(Ga), mi))]))
                    hs.append(np.concatenate(h_acc) - Ga @ up)
                if mi:
                    Wm = np.eye(mi)
                    if mu:
                        Gs.append(np.hstack([Ju @ Z, -Wm[fu]]))
                        hs.append(hi[fu] - Ju @ up)
                    if ml:
                        Gs.append(np.hstack([-Jl @ Z, Wm[fl]]))
                        hs.append(-(li[fl] - Jl @ up))
                G = np.vstack(Gs) if Gs else None
                h = np.concatenate(hs) if hs else None
                x = self._qp(P, q, G, h, "daqp" if use_osqp else solver)
            y, w = x[:r], x[r:]
            res_e = JeZ @ y - re
            slacks.append(math.sqrt(float(res_e @ res_e + w @ w)))
            up = up + Z @ y
            if mi:  # range rows stay at their optimal slack
                if mu:
                    G_acc.append(Ju)
                    h_acc.append(hi[fu] + w[fu] + margin)
                if ml:
                    G_acc.append(-Jl)
                    h_acc.append(-(li[fl] + w[fl]) + margin)
            if len(Je):
                _, sv, Vt = np.linalg.svd(JeZ, full_matrices=True)
                rank = int(np.sum(sv > 1e-10 * max(1.0, sv[0] if sv.size else 0.0)))
                Z = Z @ Vt[rank:].T
        # final level: W-minimum norm on what is left
        r = Z.shape[1]
        if r:
            if G_acc:
                Ga = np.vstack(G_acc)
                GaZ, hrhs = Ga @ Z, np.concatenate(h_acc) - Ga @ up
                y = None
                if use_osqp:
                    out = self._osqp_level(len(st.level_slices), r, None, None, GaZ, hrhs,
                                           None, None, None, final_q=Z.T @ up)
                    if out is None:
                        self._fallback("osqp", "daqp", "no solution on the final level")
                    else:
                        y = out[0]
                if y is None:
                    y = self._qp(np.eye(r), Z.T @ up, GaZ, hrhs, "daqp" if use_osqp else solver)
            else:
                y = -Z.T @ up
            up = up + Z @ y
        return up, slacks

