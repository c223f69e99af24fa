"""Actuators: thrusters with allocation tau = B u (eq. 7), lag and limits; joint limits.

The vehicle's commanded wrench (6,) is allocated to thrusters by the pseudoinverse of B or
by a bounded least-squares QP (``allocation: qp``), which is solved only when B^+ w breaks
a limit: within the limits B^+ w is its answer, exact and of least thrust.  A thruster has
a forward and a reverse limit (a propeller pushes less backwards: the T200 gives 51.5 N
forward, 40.2 N reverse at 16 V).  Saturation scales the whole thrust vector, so the wrench
keeps its direction instead of each thruster being clipped on its own.  Each thruster has a
first-order lag u_dot = (u_cmd - u) / T, stepped exactly.  With no thrusters the vehicle
takes its wrench as commanded (an ideal 6-dof actuator).  A thruster fault of the config
(:mod:`uvms_pin.physics.faults`) changes what a thruster delivers, and, with
``fault_knowledge: ideal``, the matrix the allocation uses; with ``detected``, the
allocation drops a thruster once :mod:`uvms_pin.physics.fault_detection` declares it failed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..config.fault_schema import FaultConfig
from ..config.schema import ActuatorsConfig, ThrusterConfig
from ..errors import ConfigError
from .fault_detection import CurrentResidualDetector
from .faults import ThrusterFaults
from .thruster_models import ThrusterBank

#: relative |B u - w| beyond which a QP allocation counts as saturated (DAQP solves to
#: ~1e-9; a wrench it cannot reach misses by far more)
QP_WRENCH_TOL = 1e-6
#: a thruster direction's norm must lie in [1/DIRECTION_NORM_RANGE, DIRECTION_NORM_RANGE]
#: (it is normalized; a norm of 1e-300 underflows, one of 1e300 overflows)
DIRECTION_NORM_RANGE = 1e6
#: [m] the farthest a thruster may sit from the vehicle's body origin (the largest
#: work-class ROVs are a few metres long; a larger number is mm or a typo)
MAX_THRUSTER_DISTANCE = 100.0
#: the largest condition number sigma_max / sigma_min of B (SI: rows in N and N m).  The
#: shipped layouts have 2.86 (paper) and 8.34 (BlueROV2 heavy); the paper's layout with its
#: four vertical thrusters' roll levers cut to 1e-4 m (cond 1e4) delivers 8 N of a 40 N
#: heave + 1 N m roll command, to 1e-3 m (cond 1e3) all of it
MAX_CONDITION = 1e3


def _norm(v: np.ndarray) -> float:
    """|v| without overflow or underflow of the squares (1e-300 and 1e300 entries); for
    ordinary vectors exactly numpy's norm (so that results do not move in the last bit)."""
    norm = float(np.linalg.norm(v))
    if 1e-150 < norm < 1e150:
        return norm
    scale = float(np.max(np.abs(v))) if v.size else 0.0
    return 0.0 if scale == 0.0 else scale * float(np.linalg.norm(v / scale))


def _vector(values) -> str:
    return repr([float(x) for x in values])


def allocation_matrix(thrusters: Sequence[ThrusterConfig], source: str = "") -> np.ndarray:
    """B (6, p): column i is [d_i; r_i x d_i] for a thruster at r_i along unit d_i.

    Raises:
        ConfigError: a direction whose norm is 0 or outside [1e-6, 1e6], a position
            farther than :data:`MAX_THRUSTER_DISTANCE` from the body origin.
    """
    prefix = f"{source}: " if source else ""
    cols = []
    for i, t in enumerate(thrusters):
        key = f"system.actuators.thrusters[{i}]"
        d = np.asarray(t.direction, dtype=float)
        norm = _norm(d)
        if not 1.0 / DIRECTION_NORM_RANGE <= norm <= DIRECTION_NORM_RANGE:
            what = "; expected a non-zero vector" if norm == 0 else (
                f" (norm {norm:.3g}); expected a direction of norm between 1e-6 and 1e6 (it "
                "is normalized to 1)")
            raise ConfigError(f"{prefix}key '{key}.direction' is {_vector(d)}{what}, e.g. "
                              f"[0, 0, 1] (thruster {t.name}).")
        r = np.asarray(t.position, dtype=float)
        distance = _norm(r)
        if distance > MAX_THRUSTER_DISTANCE:
            raise ConfigError(f"{prefix}key '{key}.position' is {_vector(r)}, {distance:.3g} "
                              f"m from the vehicle's body origin (thruster {t.name}); expected "
                              f"a position in metres within {MAX_THRUSTER_DISTANCE:g} m of it "
                              "(millimetres? divide by 1000).")
        d = d / norm
        cols.append(np.concatenate([d, np.cross(r, d)]))
    return np.array(cols).T.reshape(6, len(cols))


_AXES = ("surge X", "sway Y", "heave Z", "roll K", "pitch M", "yaw N")


def check_allocation(thrusters: Sequence[ThrusterConfig], source: str = "") -> np.ndarray:
    """B of ``thrusters`` (:func:`allocation_matrix`), checked: full rank 6 (eq. 7) and a
    condition number of at most :data:`MAX_CONDITION`.

    Raises:
        ConfigError: a bad direction or position, a B of rank < 6, or an ill-conditioned B;
            the message names the weakest wrench direction and the thrust it costs.
    """
    B = allocation_matrix(thrusters, source)
    prefix = f"{source}: " if source else ""
    key = "key 'system.actuators.thrusters'"
    U, sigma, _ = np.linalg.svd(B)
    rank = int(np.sum(sigma > sigma[0] * max(B.shape) * np.finfo(float).eps))
    if rank < 6:
        raise ConfigError(f"{prefix}{key}: the {len(thrusters)} thrusters' allocation matrix "
                          f"B has rank {rank}; expected 6 (eq. 7 needs B full rank) so that "
                          "every vehicle wrench can be produced. Add or turn thrusters.")
    condition = float(sigma[0] / sigma[-1])
    if condition > MAX_CONDITION:
        weak = U[:, -1]
        axes = ", ".join(f"{a} {w:+.2f}" for a, w in zip(_AXES, weak, strict=True)
                         if abs(w) >= 0.1)
        raise ConfigError(
            f"{prefix}{key}: the allocation matrix B has rank 6 but condition number "
            f"{condition:.3g} (largest / smallest singular value, N and N m); expected at "
            f"most {MAX_CONDITION:g} (the shipped layouts: 2.9 and 8.3). Its weakest "
            f"direction ({axes}) needs {1.0 / sigma[-1]:.3g} N of thrust per N (or N m) along it, "
            "so the saturation that keeps a command's direction scales whole commands "
            "down to almost nothing. Lengthen the lever arms (positions in metres) or turn "
            "the thrusters so that they span that direction.")
    return B


class Actuators:
    """Maps a commanded generalized force (6+n) to the one actually applied.

    Attributes:
        applied: the generalized force applied now, (6+n,).
        thrust: the thrusts the thrusters' models produce now (p,).
        delivered: the thrusts the vehicle receives (p,): :attr:`thrust` itself without
            faults, else what :attr:`faults` leaves of it.
        faults: the run's :class:`~uvms_pin.physics.faults.ThrusterFaults`, or None.
        detector: with ``fault_knowledge: detected``, the run's
            :class:`~uvms_pin.physics.fault_detection.CurrentResidualDetector`, else None.
        saturation: (1,): 1.0 when the applied wrench is not the commanded one (scaled down
            to the limits, or the QP's nearest reachable wrench), else 0.0 (an array, so
            that the records copy it like the other channels).
    """

    def __init__(self, config: ActuatorsConfig, nv: int,
                 faults: Sequence[FaultConfig] = (), joint_names: Sequence[str] = ()) -> None:
        self.config = config
        self.nv = nv
        self.names = [t.name for t in config.thrusters]
        self.B = check_allocation(config.thrusters) if config.thrusters else np.zeros((6, 0))
        self.B_pinv = np.linalg.pinv(self.B) if config.thrusters else np.zeros((0, 6))
        # thrusters with a model of their own (uvms_pin.physics.thruster_models: a T200 table, the
        # benzon2022 polynomial and dynamics) go through its bank; ideal ones take the
        # allocated thrust with a first-order lag, below
        modelled = any(t.model != "ideal" for t in config.thrusters)
        self.bank = ThrusterBank.from_configs(config.thrusters) if modelled else None
        if self.bank is not None:
            self.max_thrust = self.bank.max_forward.copy()
            self.max_reverse_thrust = self.bank.max_reverse.copy()
        else:
            self.max_thrust = np.array([t.max_thrust for t in config.thrusters], dtype=float)
            self.max_reverse_thrust = np.array([t.reverse_limit for t in config.thrusters],
                                               dtype=float)
        if np.any(self.max_thrust <= 0) or np.any(self.max_reverse_thrust <= 0):
            raise ConfigError("actuators.thrusters: max_thrust and max_reverse_thrust must be "
                              f"> 0 for every thruster, got {self.max_thrust.tolist()} and "
                              f"{self.max_reverse_thrust.tolist()}.")
        self._inv_forward = 1.0 / self.max_thrust
        self._inv_reverse = -1.0 / self.max_reverse_thrust
        self._inv_forward_list = self._inv_forward.tolist()
        self._inv_reverse_list = self._inv_reverse.tolist()
        self.time_constants = np.array([t.time_constant for t in config.thrusters], dtype=float)
        self.command = np.zeros(len(self.names))
        self.thrust = np.zeros(len(self.names))
        self.applied = np.zeros(nv)
        self.joint_command = np.zeros(nv - 6)
        self.saturation = np.zeros(1)
        self.has_lag = (self.bank.has_dynamics if self.bank is not None
                        else bool(np.any(self.time_constants > 0)))
        #: incremented whenever :attr:`applied` may have changed
        self.version = 0
        self._last_command: list[float] | None = None
        self._n = len(self.names)
        self._qp = config.allocation == "qp"
        self._scratch = np.zeros(self._n)
        self._decay_dt = -1.0
        self._decay = np.zeros(len(self.names))
        self._current_drawn = np.zeros(len(self.names))
        self.limit = config.joint_torque_limit
        if self.limit is not None and self.limit <= 0:
            raise ConfigError(f"actuators.joint_torque_limit: expected > 0, got {self.limit}.")
        self._fault_events = tuple(faults)
        self._knows_faults = config.fault_knowledge == "ideal"
        self._detects_faults = config.fault_knowledge == "detected"
        #: (joint index, start, end, limit) of each torque_limited fault
        self._joint_faults = tuple(
            (list(joint_names).index(f.name), float(f.start),
             f.stop, float(f.limit))
            for f in faults if f.component == "joint" and f.kind == "torque_limited")
        self._tau_joints = np.zeros(nv - 6)       # the joints' last command, before limits
        self._start_faults()

    def _start_faults(self) -> None:
        """No fault yet; the allocation on the whole of B."""
        faults = ThrusterFaults(self._fault_events, self.names)
        self.faults = faults if faults else None
        self.delivered = self.thrust if self.faults is None else np.zeros(self._n)
        self._alloc_B, self._alloc_pinv = self.B, self.B_pinv
        # the QP's bounds: each thruster's limits, 0 for one known to have failed
        self._alloc_lb, self._alloc_ub = -self.max_reverse_thrust, self.max_thrust
        self._held_wrench = np.zeros(6)
        base = math.inf if self.limit is None else float(self.limit)
        self._joint_limit = [base] * (self.nv - 6)     # each joint's torque limit now
        self.detector = (CurrentResidualDetector(self.config.fault_detection, self.bank)
                         if self._detects_faults else None)
        #: whether a fault may start or be detected in this run (then the Simulator calls
        #: set_time at every instant)
        self.has_faults = (self.faults is not None or bool(self._joint_faults)
                           or self.detector is not None)

    @property
    def saturated(self) -> bool:
        """Whether the last command's wrench could not be applied as commanded."""
        return bool(self.saturation[0])

    def reset(self) -> None:
        self.version += 1
        self._last_command = None
        self.command[:] = 0.0
        self.thrust[:] = 0.0
        self.applied[:] = 0.0
        self.joint_command[:] = 0.0
        self.saturation[0] = 0.0
        if self.bank is not None:
            self.bank.reset()
        self._start_faults()

    def _allocate(self, wrench: np.ndarray) -> None:
        """Thrusts for ``wrench`` into :attr:`command`, scaled down as a whole if needed."""
        command = self.command
        if self._knows_faults and self.faults is not None:
            wrench = wrench - self._held_wrench     # what the stuck thrusters do not give
        np.matmul(self._alloc_pinv, wrench, out=command)
        ratio = self._limit_ratio()
        if self._qp and ratio > 1.0 + 1e-12:
            # B^+ w produces w exactly (B has rank 6) with the least thrust; only when it
            # breaks a limit is the bounded least-squares QP needed
            from qpsolvers import solve_ls

            u = solve_ls(self._alloc_B, wrench, lb=self._alloc_lb, ub=self._alloc_ub,
                         solver="daqp")
            if u is not None:
                command[:] = u
                # within its limits, B u is the wrench nearest to the command: saturated
                # when it is not the command itself
                miss = float(np.linalg.norm(self._alloc_B @ command - wrench))
                self.saturation[0] = 1.0 if miss > QP_WRENCH_TOL * (
                    1.0 + float(np.linalg.norm(wrench))) else 0.0
                ratio = self._limit_ratio()
                if ratio > 1.0:            # the solver's round-off past a limit
                    command /= ratio
                return
        saturated = ratio > 1.0 + 1e-12
        self.saturation[0] = 1.0 if saturated else 0.0
        if saturated:
            command /= ratio

    def _limit_ratio(self) -> float:
        """max_i of each commanded thrust over its limit in its own direction."""
        # scalar loop: a handful of thrusters, where NumPy's per-call cost would dominate
        worst = -math.inf
        for u, forward, reverse in zip(self.command.tolist(), self._inv_forward_list,
                                       self._inv_reverse_list, strict=True):
            ratio = u * (forward if u >= 0.0 else reverse)
            if not ratio <= worst:     # larger, or NaN (a NaN command is never in limits)
                worst = ratio
                if ratio != ratio:
                    break
        return worst

    def set_command(self, tau: np.ndarray) -> None:
        """Take a new commanded generalized force (called at the control rate).

        The same command as the last one (an open loop, a held zero) changes nothing.
        """
        values = tau.tolist()
        if values == self._last_command:
            return
        self._last_command = values
        self.version += 1
        applied = self.applied
        if self._n:
            self._allocate(tau[:6])
            if self.bank is not None:
                self.bank.set_thrust(self.command)
            if not self.has_lag:
                self.thrust[:] = self.command if self.bank is None else self.bank.thrust
                self._apply_thrust()
        else:
            applied[:6] = tau[:6]
        if self._joint_faults:
            self._tau_joints[:] = tau[6:]
            self._limit_joints()
        elif self.limit is None:
            applied[6:] = tau[6:]
        else:
            joints = applied[6:]    # clip by its two ufuncs, without np.clip's wrappers
            np.minimum(np.maximum(tau[6:], -self.limit, out=joints), self.limit, out=joints)
        self.joint_command[:] = applied[6:]

    def _limit_joints(self) -> None:
        """The joints' torques: their last command within each one's limit now."""
        for j, (tau, limit) in enumerate(zip(self._tau_joints.tolist(), self._joint_limit,
                                             strict=True)):
            self.applied[6 + j] = min(max(tau, -limit), limit)

    def step(self, dt: float) -> None:
        """Advance the thrusters' first-order lag by dt."""
        if not self.has_lag:
            return
        if self.bank is not None:
            self.version += 1
            self.bank.step(dt, out=self.thrust)
            self._apply_thrust()
            return
        if dt != self._decay_dt:
            with np.errstate(divide="ignore"):
                self._decay = np.where(self.time_constants > 0,
                                       np.exp(-dt / np.maximum(self.time_constants, 1e-300)), 0.0)
            self._decay_dt = dt
        # exact step of u_dot = (u_cmd - u) / T for a held command
        self.version += 1
        self.thrust -= self.command
        self.thrust *= self._decay
        self.thrust += self.command
        self._apply_thrust()

    def _apply_thrust(self) -> None:
        """The vehicle's wrench B u from the delivered thrusts (eq. 7)."""
        if self.faults is not None:
            self.faults.deliver(self.thrust, self.delivered)
        np.matmul(self.B, self.delivered, out=self.applied[:6])

    def set_time(self, t: float) -> None:
        """Start and end the faults of the events at t (called at every instant of a run
        with faults): what the thrusters deliver, and, with ``fault_knowledge: ideal``,
        the allocation, which takes the next command anew; the joints' torque limits."""
        if self._joint_faults:
            base = math.inf if self.limit is None else float(self.limit)
            limits = [base] * len(self._joint_limit)
            for j, start, end, limit in self._joint_faults:
                if start <= t < end:
                    limits[j] = min(limits[j], limit)
            if limits != self._joint_limit:
                self._joint_limit = limits
                self._limit_joints()
                self.joint_command[:] = self.applied[6:]
                self.version += 1
        changed = self.faults is not None and self.faults.update(t, self.delivered)
        if changed and self._knows_faults:
            self._reallocate(*self.faults.known_allocation(self.B))
        if self.detector is not None and self.detector.check(t, self.thrust, self.delivered):
            # what it knows: the declared thrusters deliver nothing it can count on
            self._reallocate(self.B * (1.0 - self.detector.declared), np.zeros(6))
            changed = True
        if changed:
            self._last_command = None
            self.version += 1
            self._apply_thrust()

    @property
    def current_drawn(self) -> np.ndarray:
        """[A] (p,) the current each modelled thruster draws (the recorded
        ``thruster_current``): that of its command's static thrust, or, in a run with
        thruster faults, that of the thrust it delivers (an off thruster draws none)."""
        if self.faults is None:
            return self.bank.current
        return self.bank.current_at(self.delivered, self._current_drawn)

    def _reallocate(self, B_known: np.ndarray, held_wrench: np.ndarray) -> None:
        """Allocate with ``B_known`` from the next command: the pseudoinverse over its working
        (non-zero) columns, 0 for the rest, and QP bounds of 0 for those."""
        self._alloc_B, self._held_wrench = B_known, held_wrench
        working = B_known.any(axis=0)
        self._alloc_pinv = np.zeros_like(self.B_pinv)
        self._alloc_pinv[working] = np.linalg.pinv(B_known[:, working])
        self._alloc_lb = np.where(working, -self.max_reverse_thrust, 0.0)
        self._alloc_ub = np.where(working, self.max_thrust, 0.0)
