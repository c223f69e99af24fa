"""Closed-form task-priority inverse kinematics (eq. 15, 31, 32) for k levels.

Everything is computed in the W-scaled velocity u = W^(1/2) zeta, where the weighted
pseudoinverse of the case study becomes the ordinary one:

    J^#_W = W^-1 J^T (J W^-1 J^T + lambda^2 I)^-1 = W^(-1/2) (J W^(-1/2))^#.

Levels are stacked with the augmented projector (Siciliano & Slotine), the standard
generalisation of eq. 15 to k levels that makes priorities strict::

    u_k = u_(k-1) + (J_k P_(k-1))^#_lambda (e_k - J_k u_(k-1)),
    P_k = P_(k-1) - (J_k P_(k-1))^+ (J_k P_(k-1)),         P_0 = I,

where e_k = x_dot_k,d + Lambda_k (x_k,d - x_k) from the actual state (Section 3.3).  With no
damping this is the W-minimum-norm lexicographic least-squares solution, the same point a
hierarchical QP finds.  ``projection="paper"`` instead uses the literal form of eq. 15,
u_k = u_(k-1) + P_(k-1) J_k^# e_k (no correction of e_k by the higher levels' motion).

The projectors are kept as orthonormal bases Z_k of their ranges (P_k = Z_k Z_k^T), updated
from the SVD of J_k Z_(k-1): singular values then carry the SVD's accuracy, eps sigma_max,
so that a direction already taken by a higher level (sigma ~ 1e-16) is reliably dropped;
forming J J^T, or subtracting projectors, would square or accumulate those errors.

Damping (damped least squares) is applied to the level being solved only; the projector
handed to lower levels is the undamped one, so damping never lets a lower level disturb a
higher one.  The damping is variable: lambda^2 = damping^2 + damping_max^2 (1 -
(sigma_min / singular_threshold)^2) when the smallest non-zero singular value sigma_min of
the (projected, scaled) level Jacobian drops below ``singular_threshold``; this bounds
joint rates at and near the arm's singularity (q_2 = 0 for the paper's arm).

Range tasks (Section 3.7) enter as equality rows weighted by their activation a(x) in
[0, 1]: rows with a = 1 are included, a = 0 left out, and rows in their transition band
are blended, zeta = sum over on/off choices of (prod a or 1 - a) zeta(choice), so zeta_d
is continuous in the state (at most ``max_branches`` blended solutions per solve).

``manipulator_primary=True`` is eq. 32: the first level is solved by the arm alone
(vehicle columns set to zero), the lower levels by the whole system in the null space of
the full primary Jacobian.  Eq. 31 (out of contact) is the per-axis velocity override of
:class:`~uvms_pin.ik.FramePositionTask` (``set_hybrid_selection``).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError, InfeasibleTaskError
from .result import IkResult, LevelResult
from .solver import IkSolver, SolveTrace, fixed_scaling
from .stack import TaskStack, weights_vector
from .status import LevelStatus, SolvePath

_OK, _RELAXED, _INACTIVE = LevelStatus.OK, LevelStatus.RELAXED, LevelStatus.INACTIVE
_CLOSED_FORM = SolvePath.CLOSED_FORM


class Damping:
    """Variable damping for damped least squares.

    lambda^2 = damping^2 + damping_max^2 (1 - (sigma_min / threshold)^2) if sigma_min <
    threshold, where sigma_min is the smallest singular value above the rank tolerance:
    singular values below ``rank_tol * max(1, sigma_max)`` count as zero (the direction
    is dropped, as in the Moore-Penrose pseudoinverse).

    Raises:
        ConfigError: negative damping or non-positive threshold.
    """

    __slots__ = ("damping", "damping_max", "rank_tol", "rank_tol2", "threshold")

    def __init__(self, damping: float = 0.0, damping_max: float = 0.05,
                 threshold: float = 0.05, rank_tol: float = 1e-10) -> None:
        for name, val in (("damping", damping), ("damping_max", damping_max)):
            if not (math.isfinite(val) and val >= 0.0):
                raise ConfigError(f"{name} must be finite and >= 0; got {val}.")
        if not (math.isfinite(threshold) and threshold > 0.0):
            raise ConfigError(f"singular_threshold must be positive; got {threshold}.")
        if not (math.isfinite(rank_tol) and 0.0 < rank_tol < 1.0):
            raise ConfigError(f"rank_tol must be in (0, 1); got {rank_tol}.")
        self.damping = float(damping)
        self.damping_max = float(damping_max)
        self.threshold = float(threshold)
        self.rank_tol = float(rank_tol)
        self.rank_tol2 = self.rank_tol * self.rank_tol

    def lambda2(self, sigma2_min: float) -> float:
        """lambda^2 for the smallest non-zero squared singular value."""
        lam2 = self.damping * self.damping
        t2 = self.threshold * self.threshold
        if self.damping_max > 0.0 and sigma2_min < t2:
            lam2 += self.damping_max * self.damping_max * (1.0 - sigma2_min / t2)
        return lam2


def level_step(Jz: np.ndarray, r: np.ndarray, damping: Damping, need_null: bool = True
               ) -> tuple[np.ndarray, np.ndarray | None]:
    """Damped solution and remaining null space of one level, by SVD.

    Args:
        Jz: the level's scaled Jacobian restricted to the free directions, J_k Z (m x r),
            Z an orthonormal basis of the null space of the levels above.
        r: right-hand side (m,).
        damping: the damping law.
        need_null: False skips N (for the last level).

    Returns:
        (y, N): y = (J_k Z)^#_lambda r (r,), and N (r x r') an orthonormal basis of the
        null space of J_k Z (None when the level removes no direction); the next basis is
        Z N.  Singular values are as accurate as the SVD (eps sigma_max), which keeps rank
        decisions sound where forming J J^T would square the condition number.
    """
    m, k = Jz.shape
    if k == 0:
        return np.zeros(0), None
    if m == 1:  # one row: its norm is its singular value; a Householder reflector gives N
        g = Jz[0]
        s = math.sqrt(float(g @ g))
        if s <= damping.rank_tol * max(1.0, s):
            return np.zeros(k), None
        y = g * (float(r[0]) / (s * s + damping.lambda2(s * s)))
        if not need_null:
            return y, None
        h = g / s
        i = int(np.argmax(np.abs(h)))
        h[i] += math.copysign(1.0, h[i])
        H = np.eye(k) - np.outer(h, h * (2.0 / float(h @ h)))
        return y, H[:, [j for j in range(k) if j != i]]
    U, sv, Vt = np.linalg.svd(Jz, full_matrices=True)
    tol = damping.rank_tol * max(1.0, float(sv[0]) if sv.size else 0.0)
    rank = int(np.count_nonzero(sv > tol))
    if rank == 0:
        return np.zeros(k), None
    sk = sv[:rank]
    lam2 = damping.lambda2(float(sk[-1]) ** 2)
    y = Vt[:rank].T @ ((U[:, :rank].T @ r) * (sk / (sk * sk + lam2)))
    return y, (Vt[rank:].T if need_null else None)


def lexicographic_ls(levels: list[tuple[np.ndarray, np.ndarray]], n: int,
                     damping: Damping) -> np.ndarray:
    """Minimum-norm lexicographic least squares of equality levels [(J_k, e_k), ...].

    The augmented-projector recursion of this module (exact with zero damping).
    """
    u = np.zeros(n)
    Z = None  # identity
    for J, e in levels:
        if not len(J):
            continue
        Jz = J if Z is None else J @ Z
        y, N = level_step(Jz, e - J @ u, damping)
        u = u + (y if Z is None else Z @ y)
        if N is not None:
            Z = N if Z is None else Z @ N
        if Z is not None and Z.shape[1] == 0:
            break
    return u


def dls(J: np.ndarray, r: np.ndarray, damping: Damping) -> np.ndarray:
    """J^#_lambda r, the (variably) damped least-squares solution (rank-truncated)."""
    return level_step(J, r, damping)[0]


def manipulator_primary(Au0: np.ndarray, e0: np.ndarray, damping: Damping
                        ) -> tuple[np.ndarray, np.ndarray | None]:
    """Eq. 32's first term and the null space of the full primary Jacobian (scaled u).

    Returns:
        (u0, Z): u0 = [0; J_p,man^# e_p] (scaled), Z an orthonormal basis of N(J_p) of the
        *full* J_p (None if J_p is zero).
    """
    Jm = Au0.copy()
    Jm[:, :6] = 0.0
    u0 = dls(Jm, e0, damping)
    _, Z = level_step(Au0, e0, damping)
    return u0, Z


class NullspaceIK(IkSolver):
    """Closed-form task-priority IK: eq. 15 generalised to k levels (augmented projectors).

    Args:
        system: the :class:`~uvms_pin.System`.
        levels: highest priority first; each a task or a sequence of tasks sharing a level.
        weights: W (diagonal; vector or matrix), e.g. :func:`~uvms_pin.ik.stack.paper_weights`;
            None is the identity.
        damping, damping_max, singular_threshold, rank_tol: see :class:`Damping`.  Set
            ``damping=0, damping_max=0`` for the exact (undamped) weighted pseudoinverse.
        manipulator_primary: eq. 32 (first level by the arm alone).
        projection: "augmented" (strict priority) or "paper" (literal eq. 15).
        feasibility_tol: a level whose residual exceeds it is reported "relaxed".
        allow_relaxation: if False, a relaxed level raises InfeasibleTaskError.
        max_branches: cap on blended solutions for range rows in transition.

    Raises:
        ConfigError: bad weights, damping or stack (eq. 32 needs an equality first level).
    """

    name = "closed-form"

    def __init__(self, system, levels, *, weights=None, damping: float = 0.0,
                 damping_max: float = 0.05, singular_threshold: float = 0.05,
                 rank_tol: float = 1e-10, manipulator_primary: bool = False,
                 projection: str = "augmented", feasibility_tol: float = 1e-6,
                 allow_relaxation: bool = True, max_branches: int = 16) -> None:
        self.system = system
        self.stack = TaskStack(system, levels)
        self.weights = weights_vector(system, weights)
        self._winv_sqrt = 1.0 / np.sqrt(self.weights)
        self.damping = Damping(damping, damping_max, singular_threshold, rank_tol)
        if projection not in ("augmented", "paper"):
            raise ConfigError(f"projection must be 'augmented' or 'paper'; got {projection!r}.")
        self.projection = projection
        self.manipulator_primary = bool(manipulator_primary)
        if self.manipulator_primary and not self.stack.is_eq[self.stack.level_slices[0]].all():
            raise ConfigError("manipulator_primary (eq. 32) needs a first level of equality "
                              "tasks (the end-effector task).")
        if not feasibility_tol > 0.0:
            raise ConfigError(f"feasibility_tol must be positive; got {feasibility_tol}.")
        self.feasibility_tol = float(feasibility_tol)
        self.allow_relaxation = bool(allow_relaxation)
        self.max_branches = max(1, int(max_branches))
        n = system.nv
        self._Au = np.zeros((self.stack.m, n))
        self._eye = np.eye(n)
        self.last_branches = 1
        self.last_trace: SolveTrace | None = None
        st = self.stack
        self._starts = np.array([sl.start for sl in st.level_slices])
        self._any_range = bool(np.any(~st.is_eq))
        self._range_only = [st.level_has_range[k] and not st.is_eq[sl].any()
                            for k, sl in enumerate(st.level_slices)]

    def fix_joints(self, joints) -> None:
        self.fixed_joints = tuple(int(j) for j in joints)
        self._winv_sqrt = fixed_scaling(self.weights, self.fixed_joints)

    # ---------------------------------------------------------------- solve
    def solve(self, state) -> IkResult:
        """zeta_d at ``state`` (a :class:`~uvms_pin.State`, actual motion variables).

        Raises:
            StateError: non-finite state or task rows.
            InfeasibleTaskError: a level is relaxed and ``allow_relaxation`` is False.
        """
        st = self.stack
        st.fill(state)
        Au = np.multiply(st.A, self._winv_sqrt, out=self._Au)
        first = 0
        if self.manipulator_primary:
            sl = st.level_slices[0]
            u, P = manipulator_primary(Au[sl], st.ref[sl], self.damping)
            if P is None:
                P = self._eye
            first = 1
        else:
            u = P = None  # 0 and the identity basis
        self.last_branches = 0
        # the lowest level with an active row: below it no null space is needed
        self._last_active = max([k for k, sl in enumerate(st.level_slices)
                                 if not st.level_has_range[k] or st.act[sl].any()],
                                default=-1)
        u = self._descend(first, u, P, self.max_branches)
        zeta = u * self._winv_sqrt
        self.last_trace = SolveTrace(_CLOSED_FORM, branches=self.last_branches)
        return self._result(zeta)

    def _rows(self, k: int) -> tuple[object, list[int], list[float]]:
        """Level k rows: always-on selection, transitional row indices and activations."""
        st = self.stack
        sl = st.level_slices[k]
        if not st.level_has_range[k]:
            return sl, [], []
        on, mid, act = [], [], []
        for i, a in enumerate(st.act[sl].tolist(), sl.start):
            if a >= 1.0 - 1e-12:
                on.append(i)
            elif a > 1e-12:
                mid.append(i)
                act.append(a)
        if len(on) == sl.stop - sl.start:
            return sl, [], []
        if on and not mid and on[-1] - on[0] == len(on) - 1:  # contiguous: a view
            return slice(on[0], on[-1] + 1), [], []
        return on, mid, act

    def _level(self, rows, u: np.ndarray | None, Z: np.ndarray | None, last: bool = False
               ) -> tuple[np.ndarray, np.ndarray | None]:
        """One level of the recursion; u None means 0 and Z None the identity basis.

        ``last``: no level below needs the null space, skip computing it.
        """
        J = self._Au[rows]
        e = self.stack.ref[rows]
        if Z is not None and Z.shape[1] == 0:  # no freedom left
            return (np.zeros(self.stack.nv) if u is None else u), Z
        Jz = J if Z is None else J @ Z
        if self.projection == "augmented":
            y, N = level_step(Jz, e if u is None else e - J @ u, self.damping, not last)
            du = y if Z is None else Z @ y
        else:  # literal eq. 15: P J^# e, P = Z Z^T the projector of the levels above
            du = dls(J, e, self.damping)
            if Z is not None:
                du = Z @ (Z.T @ du)
            N = None if last else level_step(Jz, e, self.damping)[1]
        u = du if u is None else u + du
        if N is not None:
            Z = N if Z is None else Z @ N
        return u, Z

    def _descend(self, k: int, u: np.ndarray | None, P: np.ndarray | None,
                 budget: int) -> np.ndarray:
        """Levels k.. from (u, basis P); blends transitional range rows."""
        L = len(self.stack.levels)
        while k < L:
            rows, mid, act = self._rows(k)
            if mid and 2 ** len(mid) <= budget:
                out = np.zeros(self.stack.nv)
                nb = 2 ** len(mid)
                for mask in range(nb):
                    w = 1.0
                    chosen = list(rows)
                    for i, (r, a) in enumerate(zip(mid, act, strict=True)):
                        if mask >> i & 1:
                            w *= a
                            chosen.append(r)
                        else:
                            w *= 1.0 - a
                    u2, P2 = self._level(sorted(chosen), u, P) if chosen else (u, P)
                    out += w * self._descend(k + 1, u2, P2, budget // nb)
                return out
            if mid:  # over budget: round the activations
                rows = sorted(list(rows) + [r for r, a in zip(mid, act, strict=True) if a >= 0.5])
            if isinstance(rows, slice) or rows:
                u, P = self._level(rows, u, P, last=k >= self._last_active)
            k += 1
        self.last_branches += 1
        return np.zeros(self.stack.nv) if u is None else u

    # ---------------------------------------------------------------- report
    def _result(self, zeta: np.ndarray) -> IkResult:
        st = self.stack
        d = st.A @ zeta - st.ref
        # equality rows: J zeta - ref; range rows weighted by their activation, as the
        # closed form enforces them only through it
        if self._any_range:
            d *= st.act
        res2 = np.add.reduceat(d * d, self._starts).tolist()
        out = []
        tol = self.feasibility_tol
        for k in range(len(res2)):
            res = math.sqrt(res2[k])
            if res > tol:
                status = _RELAXED
            elif self._range_only[k] and not st.act[st.level_slices[k]].any():
                status = _INACTIVE
            else:
                status = _OK
            out.append(LevelResult(k, st.level_names[k], res, res, status))
        result = IkResult(zeta, tuple(out), self.name)
        if not self.allow_relaxation and result.relaxed_levels:
            k = result.relaxed_levels[0]
            raise InfeasibleTaskError(f"level {k} {st.level_names[k]} cannot be met (residual "
                                      f"{out[k].residual:.3g} > {tol:g}) and relaxation is off.")
        return result
