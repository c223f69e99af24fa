"""Thruster models: a thruster's static thrust as a function of its own command, its limits,
and its dynamics.

One interface, :class:`ThrusterModel`, three models (``ThrusterConfig.model``):

- ``ideal`` (:class:`IdealThruster`, the default): the command is the thrust [N], its limits
  are the config's ``max_thrust`` / ``max_reverse_thrust``, with a first-order lag of
  ``time_constant``.  This is the model the package had before these.
- ``t200`` (:class:`T200`): the Blue Robotics T200 as published, "T200 Public Performance Data
  10-20V (September 2019)" (the shipped ``urdf/thrusters/t200_2019-09.csv``, its source in
  its header).  Thrust and current are functions of the PWM command (1100-1900 us) and of the
  supply voltage (10-20 V), with the table's dead band and forward / reverse asymmetry.  The
  table gives no dynamics: the config's first-order lag is kept.
- ``benzon2022`` (:class:`Benzon2022`): the thruster model of M. von Benzon, F. F. Sorensen,
  E. Uth, J. Jouffroy, J. Liniger and S. Pedersen, "An Open-Source Benchmark Simulator:
  Control of a BlueROV2 Underwater Robot", J. Mar. Sci. Eng. 10(12), 1898 (2022),
  doi:10.3390/jmse10121898: the symmetric polynomial of Eq. 18 from a normalised input, and
  the third-order dynamics of Eq. 19.  It is the model the paper identified its damping with.

A model is frozen: parameters only.  Its dynamics, the part with a state, is a separate
object, ``model.dynamics(n)``, stepped for n thrusters at once (:class:`FirstOrderLag`,
:class:`LinearLag`).  :class:`ThrusterBank` puts the thrusters of a vehicle together for
:class:`uvms_pin.physics.actuators.Actuators`: the allocator's thrusts in, each thruster's command
(recorded) and its thrust out.

The inverse ``command(thrust)`` of a model whose thrust is not monotonic in its command (the
T200 table at 10, 12, 14 and 18 V; the Eq. 18 polynomial beyond V = 0.9717) is the **first
command from neutral outwards that gives the thrust**: the inverse of the monotone envelope
(the running maximum of |thrust| outwards from neutral), taking the least |command| where
the envelope is flat.  It is exact, ``thrust(command(f)) == f`` to round-off for every
reachable f, and monotone, and it maps 0 N to neutral (1500 us, 0).
"""

from __future__ import annotations

import csv
import functools
import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

#: [m/s^2] standard gravity: kgf to N (the T200 table is in kgf)
G0 = 9.80665


# ------------------------------------------------------------------ the models' interface

class ThrusterModel(ABC):
    """A thruster's static map command -> thrust [N] along its direction, and its inverse.

    ``thrust`` and ``command`` take and return floats or arrays (elementwise); a command
    outside the model's range is clipped to it, as an ESC clips its input, and a thrust
    beyond the limits to the limit.
    """

    #: the config's name for the model
    kind: ClassVar[str]
    #: the command's unit: "N", "us" (PWM) or "1" (normalised, -1..1)
    unit: ClassVar[str]

    @abstractmethod
    def thrust(self, command):
        """[N] the static (settled) thrust of a held ``command``."""

    @abstractmethod
    def command(self, thrust):
        """The command whose static thrust is ``thrust`` (the allocator's inverse)."""

    @abstractmethod
    def max_forward(self) -> float:
        """[N] the largest thrust along +direction, > 0."""

    @abstractmethod
    def max_reverse(self) -> float:
        """[N] the largest thrust along -direction, as a positive number."""

    def current(self, command):
        """[A] the current drawn at ``command``; NaN where the model gives none."""
        return np.full(np.shape(command), np.nan)[()]

    @abstractmethod
    def dynamics(self, n: int) -> ThrusterDynamics:
        """A fresh state for n thrusters of this model, at rest."""

    @property
    def neutral(self) -> float:
        """The command of zero thrust."""
        return 0.0


# ------------------------------------------------------------------------------ dynamics

class ThrusterDynamics(ABC):
    """The thrust response of n thrusters to their static thrusts (held over each step).

    Attributes:
        thrust: [N] the thrusts now, (n,).
    """

    def __init__(self, n: int) -> None:
        self.thrust = np.zeros(n)

    @abstractmethod
    def reset(self) -> None:
        """At rest: zero thrust."""

    @abstractmethod
    def step(self, target: np.ndarray, dt: float) -> np.ndarray:
        """Advance by dt with ``target`` (n,) held (zero-order hold); returns :attr:`thrust`."""


class FirstOrderLag(ThrusterDynamics):
    """u_dot = (u_cmd - u) / T per thruster, stepped exactly for a held u_cmd; T = 0: none
    (the thrust is the command).  The same arithmetic as the package's lag before."""

    def __init__(self, time_constants: Sequence[float] | np.ndarray) -> None:
        tau = np.array(time_constants, dtype=float).reshape(-1)
        super().__init__(tau.size)
        self.time_constants = tau
        self._dt = -1.0
        self._decay = np.zeros(tau.size)

    def reset(self) -> None:
        self.thrust[:] = 0.0

    def step(self, target: np.ndarray, dt: float) -> np.ndarray:
        if dt != self._dt:
            with np.errstate(divide="ignore"):
                self._decay = np.where(self.time_constants > 0, np.exp(
                    -dt / np.maximum(self.time_constants, 1e-300)), 0.0)
            self._dt = dt
        self.thrust -= target
        self.thrust *= self._decay
        self.thrust += target
        return self.thrust


def expm(M: np.ndarray) -> np.ndarray:
    """e^M of a small square matrix: scaling and squaring with the diagonal [6/6] Pade
    approximant (Golub & Van Loan, Matrix Computations, 4th ed., section 9.3.1).

    M is scaled by 2^-j so that ||M 2^-j||_inf <= 1/2, where the [6/6] approximant's
    relative backward error is at most 2^(3-2q) (q!)^2 / ((2q)! (2q+1)!) = 3.4e-16 (q = 6),
    and the result squared j times.
    """
    M = np.asarray(M, dtype=float)
    norm = float(np.linalg.norm(M, np.inf))
    j = max(0, math.ceil(math.log2(norm)) + 1) if norm > 0 else 0
    A = M / 2.0 ** j
    q = 6
    eye = np.eye(M.shape[0])
    N, D, X, c = eye.copy(), eye.copy(), eye.copy(), 1.0
    for k in range(1, q + 1):
        c *= (q - k + 1) / ((2 * q - k + 1) * k)
        X = A @ X
        N += c * X
        D += (-1) ** k * c * X
    F = np.linalg.solve(D, N)
    for _ in range(j):
        F = F @ F
    return F


def zero_order_hold(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Ad, Bd) of x' = A x + B u with u held over dt: x+ = Ad x + Bd u, exactly.

    Both from one exponential, exp([[A, B], [0, 0]] dt) = [[Ad, Bd], [0, I]] (Van Loan 1978).
    """
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = expm(M * dt)
    return E[:n, :n], E[:n, n:]


class LinearLag(ThrusterDynamics):
    """y = K(s) u per thruster for a strictly proper K(s) = C (sI - A)^-1 B, stepped exactly
    for u held over each step (the discrete matrices computed once per dt).

    Attributes:
        state: (n, k), one row per thruster.
    """

    def __init__(self, A: np.ndarray, B: np.ndarray, C: np.ndarray, n: int) -> None:
        super().__init__(n)
        self.A, self.B, self.C = (np.asarray(a, dtype=float) for a in (A, B, C))
        self.B, self.C = self.B.reshape(-1), self.C.reshape(-1)
        self.state = np.zeros((n, self.A.shape[0]))
        self._dt = -1.0
        self._AdT = self._Bd = None

    def reset(self) -> None:
        self.state[:] = 0.0
        self.thrust[:] = 0.0

    def discrete(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """(Ad, Bd) for a step of dt."""
        Ad, Bd = zero_order_hold(self.A, self.B.reshape(-1, 1), dt)
        return Ad, Bd.reshape(-1)

    def step(self, target: np.ndarray, dt: float) -> np.ndarray:
        if dt != self._dt:
            Ad, self._Bd = self.discrete(dt)
            self._AdT = Ad.T.copy()
            self._dt = dt
        self.state = self.state @ self._AdT + np.multiply.outer(target, self._Bd)
        np.matmul(self.state, self.C, out=self.thrust)
        return self.thrust


# ----------------------------------------------------------------------- the ideal model

@dataclass(frozen=True)
class IdealThruster(ThrusterModel):
    """The command is the thrust [N], limited to [-reverse, forward], with a first-order lag
    of ``time_constant`` [s] (0: none)."""

    forward: float = 500.0
    reverse: float = 500.0
    time_constant: float = 0.0

    kind: ClassVar[str] = "ideal"
    unit: ClassVar[str] = "N"

    def thrust(self, command):
        return np.clip(command, -self.reverse, self.forward)[()]

    def command(self, thrust):
        return self.thrust(thrust)

    def max_forward(self) -> float:
        return float(self.forward)

    def max_reverse(self) -> float:
        return float(self.reverse)

    def dynamics(self, n: int) -> ThrusterDynamics:
        return FirstOrderLag([self.time_constant] * n)


# ------------------------------------------------------------------ first-crossing inverse

class _Rising:
    """The inverse of a piecewise-linear y(x) >= 0 from y(x[0]) = 0, x increasing: the least
    x at which y reaches a level (the first crossing), i.e. the inverse of the running
    maximum of y, least x where it is flat.  Exact at the breakpoints that are new maxima
    (level y[i] returns x[i]); monotone; level 0 returns x[0].

    The breakpoints that are new maxima ("records") split the levels into segments: a level
    in (y[r_{k-1}], y[r_k]] is first reached on the table segment that ends at r_k, where y
    rises from y[r_k - 1] <= y[r_{k-1}] to y[r_k].
    """

    def __init__(self, x: np.ndarray, y: np.ndarray) -> None:
        peak = np.maximum.accumulate(y)
        record = np.r_[0, np.flatnonzero(y[1:] > peak[:-1]) + 1]
        prev = np.maximum(record - 1, 0)
        self.top = float(y.max())
        self.y_end, self.x_end = y[record], x[record]
        rise = self.y_end - y[prev]
        #: dx/dy on each record's segment (0 for the first, level 0)
        self.slope = np.divide(self.x_end - x[prev], rise, out=np.zeros(rise.size),
                               where=rise > 0)

    def __call__(self, level: np.ndarray) -> np.ndarray:
        level = np.minimum(np.maximum(level, 0.0), self.top)
        k = np.searchsorted(self.y_end, level, side="left")     # first record >= level
        return self.x_end[k] - (self.y_end[k] - level) * self.slope[k]


# ------------------------------------------------------------------------- the T200 table

#: the shipped table, relative to the shipped urdf/ folder
T200_TABLE_FILE = Path("thrusters") / "t200_2019-09.csv"
#: [us] the T200's neutral PWM and half range: 1100 us full reverse, 1900 us full forward
PWM_NEUTRAL, PWM_HALF_RANGE = 1500.0, 400.0
#: the T200's command units (``ThrusterConfig.command_unit``) and their symbols
T200_COMMAND_UNITS = {"pwm": "us", "normalized": "1"}


@dataclass(frozen=True, eq=False)
class T200Curve:
    """The T200 at one supply voltage: force and current at the table's PWM points, linear in
    PWM between them.  Built by :meth:`T200Table.curve`."""

    voltage: float
    pwm: np.ndarray                     # [us] (k,), increasing, 1100..1900
    force: np.ndarray                   # [N] (k,), < 0 in reverse
    current_a: np.ndarray               # [A] (k,)
    _ahead: _Rising = field(init=False, repr=False)
    _astern: _Rising = field(init=False, repr=False)

    def __post_init__(self) -> None:
        i0 = int(np.searchsorted(self.pwm, PWM_NEUTRAL))
        if self.pwm[i0] != PWM_NEUTRAL or self.force[i0] != 0.0:
            raise ValueError("the T200 table must have a zero-thrust point at 1500 us")
        # each branch as |thrust| over the distance from neutral
        object.__setattr__(self, "_ahead", _Rising(self.pwm[i0:] - PWM_NEUTRAL,
                                                   self.force[i0:]))
        object.__setattr__(self, "_astern", _Rising(PWM_NEUTRAL - self.pwm[i0::-1],
                                                    -self.force[i0::-1]))

    def thrust(self, pwm):
        """[N] at ``pwm`` [us], clipped to 1100..1900."""
        return np.interp(pwm, self.pwm, self.force)[()]

    def current(self, pwm):
        """[A] at ``pwm`` [us], clipped to 1100..1900."""
        return np.interp(pwm, self.pwm, self.current_a)[()]

    def thrust_to_command(self, thrust):
        """[us] the first PWM from 1500 outwards giving ``thrust`` [N] (clipped to the
        limits): exact, monotone, 1500 us for 0 N (see the module's docstring)."""
        f = np.asarray(thrust, dtype=float)
        ahead = PWM_NEUTRAL + self._ahead(f)
        astern = PWM_NEUTRAL - self._astern(-f)
        return np.where(f >= 0.0, ahead, astern)[()]

    def max_forward(self) -> float:
        """[N] the largest forward thrust (at 1900 us, or 1896 us at 14 V)."""
        return float(self.force.max())

    def max_reverse(self) -> float:
        """[N] the largest reverse thrust, positive (at 1100 us, or 1104 us at 12 V)."""
        return float(-self.force.min())

    def dead_band(self) -> tuple[float, float]:
        """[us] the PWM band of zero thrust, inclusive (16 V: 1472-1528 us)."""
        zero = self.pwm[self.force == 0.0]
        return float(zero.min()), float(zero.max())


@dataclass(frozen=True, eq=False)
class T200Table:
    """Blue Robotics' T200 table: force [N] and current [A] on a grid of supply voltages x PWM.

    Between the table's voltages, force and current are linear in the voltage at each PWM
    point (then linear in PWM between points): exact at the table's points.
    """

    voltages: np.ndarray                # [V] (m,), increasing
    pwm: np.ndarray                     # [us] (k,), increasing
    force: np.ndarray                   # [N] (m, k)
    current_a: np.ndarray               # [A] (m, k)
    source: str = ""
    _curves: dict = field(default_factory=dict, init=False, repr=False)

    @classmethod
    def load(cls, path: str | Path | None = None) -> T200Table:
        """Read the table (default the shipped ``urdf/thrusters/t200_2019-09.csv``).

        Force is the published kgf times :data:`G0`; the file's rounded ``force_N`` column is
        checked against it.
        """
        if path is None:
            from ..config.shipped import urdf_dir

            path = urdf_dir() / T200_TABLE_FILE
        path = Path(path)
        with path.open(newline="") as f:
            rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
        volts = np.array([float(r["voltage_V"]) for r in rows])
        pwm = np.array([float(r["pwm_us"]) for r in rows])
        kgf = np.array([float(r["force_kgf"]) for r in rows])
        amps = np.array([float(r["current_A"]) for r in rows])
        voltages, grid = np.unique(volts), np.unique(pwm)
        shape = (voltages.size, grid.size)
        if volts.size != voltages.size * grid.size:
            raise ValueError(f"{path}: expected one row per voltage and PWM, got {volts.size} "
                             f"rows for {shape[0]} voltages x {shape[1]} PWM points")
        order = np.lexsort((pwm, volts))
        if not (np.array_equal(volts[order], np.repeat(voltages, grid.size))
                and np.array_equal(pwm[order], np.tile(grid, voltages.size))):
            raise ValueError(f"{path}: the PWM points differ between voltages")
        force = (kgf[order] * G0).reshape(shape)
        newtons = np.array([float(r["force_N"]) for r in rows])[order].reshape(shape)
        if np.abs(force - newtons).max() > 1e-4:
            raise ValueError(f"{path}: force_N is not force_kgf x {G0}")
        return cls(voltages, grid, force, amps[order].reshape(shape), source=str(path))

    def curve(self, voltage: float) -> T200Curve:
        """The table at ``voltage`` [V], within the table's voltages (no extrapolation)."""
        voltage = float(voltage)
        if voltage in self._curves:
            return self._curves[voltage]
        lo, hi = float(self.voltages[0]), float(self.voltages[-1])
        if not lo <= voltage <= hi:
            raise ValueError(f"T200 supply voltage {voltage:g} V is outside the table's "
                             f"{lo:g}-{hi:g} V")
        i = min(int(np.searchsorted(self.voltages, voltage, side="right")) - 1,
                self.voltages.size - 2)
        a = (voltage - self.voltages[i]) / (self.voltages[i + 1] - self.voltages[i])

        def mix(table: np.ndarray) -> np.ndarray:
            return table[i] if a == 0.0 else (table[i + 1] if a == 1.0 else
                                              (1.0 - a) * table[i] + a * table[i + 1])

        curve = T200Curve(voltage, self.pwm, mix(self.force), mix(self.current_a))
        self._curves[voltage] = curve
        return curve

    def thrust(self, pwm, voltage: float):
        """[N] at ``pwm`` [us] and ``voltage`` [V]."""
        return self.curve(voltage).thrust(pwm)

    def current(self, pwm, voltage: float):
        """[A] at ``pwm`` [us] and ``voltage`` [V]."""
        return self.curve(voltage).current(pwm)

    def thrust_to_command(self, thrust, voltage: float):
        """[us] the allocator's inverse, see :meth:`T200Curve.thrust_to_command`."""
        return self.curve(voltage).thrust_to_command(thrust)

    def max_forward(self, voltage: float) -> float:
        """[N] the largest forward thrust at ``voltage`` (16 V: 51.44 N at 1900 us)."""
        return self.curve(voltage).max_forward()

    def max_reverse(self, voltage: float) -> float:
        """[N] the largest reverse thrust at ``voltage`` (16 V: 39.91 N at 1100 us)."""
        return self.curve(voltage).max_reverse()


@functools.lru_cache(maxsize=1)
def t200_table() -> T200Table:
    """The shipped T200 table, read once."""
    return T200Table.load()


@dataclass(frozen=True)
class T200(ThrusterModel):
    """A Blue Robotics T200 at a fixed supply ``voltage`` [V] (10-20), commanded in PWM
    (``command_unit="pwm"``, 1100-1900 us) or normalised (``"normalized"``, -1..1 mapping
    linearly to 1100..1900 us, 0 = 1500 us); with a first-order lag of ``time_constant`` [s]
    (the table is static; 0: none).

    ``thrust``, ``current``, ``thrust_to_command``, ``max_forward`` and ``max_reverse`` take
    an optional ``voltage`` (default the model's) so the allocator can ask at another one.
    """

    voltage: float = 16.0
    command_unit: str = "pwm"
    time_constant: float = 0.0
    table: T200Table | None = field(default=None, compare=False, repr=False)

    kind: ClassVar[str] = "t200"

    def __post_init__(self) -> None:
        if self.command_unit not in T200_COMMAND_UNITS:
            raise ValueError(f"T200 command_unit {self.command_unit!r}: expected 'pwm' (us) "
                             "or 'normalized' (-1..1)")
        if self.table is None:
            object.__setattr__(self, "table", t200_table())
        self.table.curve(self.voltage)                  # checks the voltage

    @property
    def unit(self) -> str:                              # type: ignore[override]
        return T200_COMMAND_UNITS[self.command_unit]

    @property
    def neutral(self) -> float:
        return PWM_NEUTRAL if self.command_unit == "pwm" else 0.0

    def to_pwm(self, command):
        """[us] of a command in this model's unit."""
        if self.command_unit == "pwm":
            return command
        return PWM_NEUTRAL + PWM_HALF_RANGE * np.clip(command, -1.0, 1.0)

    def from_pwm(self, pwm):
        """A PWM [us] in this model's unit."""
        if self.command_unit == "pwm":
            return pwm
        return (np.asarray(pwm) - PWM_NEUTRAL) / PWM_HALF_RANGE

    def _curve(self, voltage: float | None) -> T200Curve:
        return self.table.curve(self.voltage if voltage is None else voltage)

    def thrust(self, command, voltage: float | None = None):
        return self._curve(voltage).thrust(self.to_pwm(command))

    def current(self, command, voltage: float | None = None):
        return self._curve(voltage).current(self.to_pwm(command))

    def thrust_to_command(self, thrust, voltage: float | None = None):
        """The command (this model's unit) of ``thrust`` [N]: the first from neutral outwards
        (exact, monotone; see the module's docstring)."""
        return self.from_pwm(self._curve(voltage).thrust_to_command(thrust))

    def command(self, thrust):
        return self.thrust_to_command(thrust)

    def max_forward(self, voltage: float | None = None) -> float:
        return self._curve(voltage).max_forward()

    def max_reverse(self, voltage: float | None = None) -> float:
        return self._curve(voltage).max_reverse()

    def dead_band(self, voltage: float | None = None) -> tuple[float, float]:
        """The command band of zero thrust, inclusive, in this model's unit."""
        low, high = self._curve(voltage).dead_band()
        return float(self.from_pwm(low)), float(self.from_pwm(high))

    def dynamics(self, n: int) -> ThrusterDynamics:
        return FirstOrderLag([self.time_constant] * n)


# ------------------------------------------------------------- von Benzon et al. (2022)

#: Eq. 18: F(V) = sum_k c_k V^k [N] for the normalised input V in [-1, 1] (odd powers 1..9)
BENZON2022_POLYNOMIAL = {1: 8.9, 3: 176.0, 5: -404.1, 7: 389.9, 9: -140.3}
#: Eq. 19: K(s) = (b1 s + b0) / (s^3 + a2 s^2 + a1 s + a0), unity DC gain (b0 = a0)
BENZON2022_NUMERATOR = (6136.0, 108700.0)               # b1, b0
BENZON2022_DENOMINATOR = (1.0, 89.0, 9258.0, 108700.0)  # 1, a2, a1, a0
#: Table 4: the maximum surge, sway and heave speeds [m/s] of the paper's simulator, at the
#: thruster model's full input (85, 85 and 120 N); read from public secondary copies of the
#: table (docs/research/issue25_sources.md, section 1b), the PDF itself not seen
BENZON2022_TABLE4_SPEEDS = {"surge": 0.72, "sway": 0.63, "heave": 0.71}


def _polynomial(v):
    """F(V) of Eq. 18 by Horner's rule in V^2."""
    return _polynomial_and_slope(v)[0]


def _polynomial_and_slope(v):
    """(F(V), dF/dV) of Eq. 18 by Horner's rule in V^2."""
    v = np.asarray(v, dtype=float)
    v2 = v * v
    f = d = 0.0
    for k in (9, 7, 5, 3, 1):
        f = f * v2 + BENZON2022_POLYNOMIAL[k]
        d = d * v2 + k * BENZON2022_POLYNOMIAL[k]
    return f * v, d


def _peak_input() -> float:
    """V* in (0, 1]: the root of dF/dV (a quartic in V^2) where F peaks; 1 if F rises to 1."""
    quartic = [k * BENZON2022_POLYNOMIAL[k] for k in (9, 7, 5, 3, 1)]   # dF/dV in V^2
    roots = [r.real for r in np.roots(quartic) if abs(r.imag) < 1e-12 and 0 < r.real <= 1]
    return math.sqrt(min(roots)) if roots else 1.0


#: V* = 0.9717, where the Eq. 18 polynomial peaks (30.62 N)
BENZON2022_PEAK_INPUT = _peak_input()
#: the start of the inverse's Newton iteration: F on 4097 points of [0, V*] (increasing)
_V_GRID = np.linspace(0.0, BENZON2022_PEAK_INPUT, 4097)
_F_GRID = _polynomial(_V_GRID)


def benzon2022_state_space() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of Eq. 19, balanced: with s = a0^(1/3) (47.7 rad/s) and xi the solution of
    xi''' + a2 xi'' + a1 xi' + a0 xi = a0 u, the state is z = (xi, xi'/s, xi''/s^2) [N] and
    the output y = (b0 xi + b1 xi') / a0.  At rest under u: z = (u, 0, 0), y = u."""
    b1, b0 = BENZON2022_NUMERATOR
    _, a2, a1, a0 = BENZON2022_DENOMINATOR
    s = a0 ** (1.0 / 3.0)
    A = np.array([[0.0, s, 0.0],
                  [0.0, 0.0, s],
                  [-a0 / s ** 2, -a1 / s, -a2]])
    B = np.array([0.0, 0.0, a0 / s ** 2])
    C = np.array([b0 / a0, b1 * s / a0, 0.0])
    return A, B, C


@dataclass(frozen=True)
class Benzon2022(ThrusterModel):
    """von Benzon et al. (2022): thrust F(V) of Eq. 18 from the normalised input V in
    [-1, 1], symmetric (no dead band, no asymmetry), then the dynamics K(s) of Eq. 19.

    F(1) = 30.40 N at full input.  F is not monotonic on [-1, 1]: dF/dV(1) = -17 N, so F
    peaks at V* = 0.9717 with 30.62 N and falls to 30.40 N at 1.  The limits are the peak
    (the most the model gives); the inverse is the least |V| giving the thrust (in
    [-V*, V*], where F is increasing).
    """

    kind: ClassVar[str] = "benzon2022"
    unit: ClassVar[str] = "1"

    #: F(1) [N], the thrust at full input
    @property
    def full_input_thrust(self) -> float:
        return float(_polynomial(1.0))

    @property
    def peak_input(self) -> float:
        """V* (0.9717), where F peaks."""
        return BENZON2022_PEAK_INPUT

    def thrust(self, command):
        return _polynomial(np.clip(command, -1.0, 1.0))[()]

    def command(self, thrust):
        """The least |V| with F(V) = thrust (clipped to the limits): two Newton steps on
        [0, V*], where F rises, from the piecewise-linear inverse of F on 4097 points;
        |F(V) - thrust| < 1e-11 N.  (At the peak dF/dV = 0, but there the start is V*
        itself; the floor on the slope only guards that point.)"""
        f = np.asarray(thrust, dtype=float)
        level = np.minimum(np.abs(f), _F_GRID[-1])
        v = np.interp(level, _F_GRID, _V_GRID)
        for _ in range(2):
            value, slope = _polynomial_and_slope(v)
            v = v - (value - level) / np.maximum(slope, 1e-6)
            v = np.minimum(np.maximum(v, 0.0), BENZON2022_PEAK_INPUT)
        return (np.sign(f) * v)[()]

    def max_forward(self) -> float:
        return float(_F_GRID[-1])

    def max_reverse(self) -> float:
        return self.max_forward()

    def dynamics(self, n: int) -> ThrusterDynamics:
        return LinearLag(*benzon2022_state_space(), n)


# ------------------------------------------------------------------------ from the config

MODELS = ("ideal", "t200", "benzon2022")


def model_from_config(thruster) -> ThrusterModel:
    """The model of a :class:`uvms_pin.config.ThrusterConfig` (``model``, ``voltage``,
    ``command_unit``; a config without them is ``ideal``).

    For ``t200`` the config's ``time_constant`` is its lag; ``benzon2022`` has Eq. 19 as its
    dynamics, so its ``time_constant`` must be 0.
    """
    kind = getattr(thruster, "model", "ideal")
    if kind == "ideal":
        return IdealThruster(thruster.max_thrust, thruster.reverse_limit,
                             thruster.time_constant)
    if kind == "t200":
        return T200(getattr(thruster, "voltage", 16.0),
                    getattr(thruster, "command_unit", "pwm"), thruster.time_constant)
    if kind == "benzon2022":
        if thruster.time_constant:
            raise ValueError(f"thruster {thruster.name}: model benzon2022 has the paper's "
                             "third-order dynamics (Eq. 19); its time_constant must be 0, got "
                             f"{thruster.time_constant}")
        return Benzon2022()
    raise ValueError(f"thruster {thruster.name}: model {kind!r}; expected one of {MODELS}")


class ThrusterBank:
    """The thrusters of a vehicle, each with its model: from the allocator's thrusts to each
    thruster's command, static thrust and (lagged) thrust; vectorised per group of equal
    models.

    The limits are the models' own, capped by the config's ``max_thrust`` /
    ``max_reverse_thrust`` (default 500 N, no cap).

    Attributes:
        models: one per thruster.
        max_forward, max_reverse: [N] (p,), the limits the allocator respects (> 0).
        command: the thrusters' commands in their models' units (p,) (PWM [us], -1..1, N).
        target: [N] the static thrust of :attr:`command` (p,).
        thrust: [N] the thrust now, after the dynamics (p,).
        current: [A] (p,), NaN for a model that gives none.
        has_dynamics: whether :meth:`step` changes anything.
    """

    def __init__(self, models: Sequence[ThrusterModel],
                 caps: Sequence[tuple[float, float]] | None = None) -> None:
        self.models = tuple(models)
        p = len(self.models)
        self.max_forward = np.array([m.max_forward() for m in self.models], dtype=float)
        self.max_reverse = np.array([m.max_reverse() for m in self.models], dtype=float)
        if caps is not None:
            self.max_forward = np.minimum(self.max_forward, [c[0] for c in caps])
            self.max_reverse = np.minimum(self.max_reverse, [c[1] for c in caps])
        self.command = np.array([m.neutral for m in self.models], dtype=float)
        self.target = np.zeros(p)
        self.thrust = np.zeros(p)
        self.current = np.zeros(p)
        groups: dict[ThrusterModel, list[int]] = {}
        for i, m in enumerate(self.models):
            groups.setdefault(m, []).append(i)
        self._groups = [(m, np.array(idx), m.dynamics(len(idx))) for m, idx in groups.items()]
        self.has_dynamics = any(
            not (isinstance(d, FirstOrderLag) and not np.any(d.time_constants > 0))
            for _, _, d in self._groups)
        self.reset()

    @classmethod
    def from_configs(cls, thrusters: Sequence) -> ThrusterBank:
        """The bank of ``ThrusterConfig`` s."""
        return cls([model_from_config(t) for t in thrusters],
                   [(t.max_thrust, t.reverse_limit) for t in thrusters])

    def reset(self) -> None:
        self.set_thrust(np.zeros(len(self.models)))
        self.thrust[:] = 0.0
        for _, _, dyn in self._groups:
            dyn.reset()

    def set_thrust(self, thrust: np.ndarray) -> None:
        """Take the allocator's thrusts [N] (p,), within the limits: each thruster's command
        and its static thrust (equal to ``thrust`` to round-off), and its current."""
        wanted = np.clip(thrust, -self.max_reverse, self.max_forward)
        for model, idx, _ in self._groups:
            c = np.asarray(model.command(wanted[idx]), dtype=float)
            self.command[idx] = c
            self.target[idx] = model.thrust(c)
            self.current[idx] = model.current(c)
        if not self.has_dynamics:
            self.thrust[:] = self.target

    def step(self, dt: float, out: np.ndarray | None = None) -> np.ndarray:
        """Advance the dynamics by dt (the targets held); the thrusts into ``out`` too."""
        for _, idx, dyn in self._groups:
            self.thrust[idx] = dyn.step(self.target[idx], dt)
        if out is not None:
            out[:] = self.thrust
        return self.thrust


# ------------------------------------------------------------------- terminal speeds

def terminal_speed(linear: float, quadratic: float, force: float) -> float:
    """[m/s] the root v >= 0 of linear v + quadratic v^2 = force >= 0 (in the form that
    stays exact when quadratic = 0 or linear = 0)."""
    if force <= 0.0:
        return 0.0
    return 2.0 * force / (linear + math.sqrt(linear ** 2 + 4.0 * quadratic * force))


def terminal_speeds(linear_damping: Sequence[float], quadratic_damping: Sequence[float],
                    thrust: float, *, n_horizontal: int = 4, n_vertical: int = 4,
                    horizontal_angle: float = math.pi / 4) -> dict[str, float]:
    """[m/s] the steady surge, sway and heave speeds of a vectored vehicle (the BlueROV2
    Heavy's layout) with every thruster at ``thrust`` [N] in its useful sense.

    The ``n_horizontal`` thrusters lie at ``horizontal_angle`` to the surge axis, so together
    they push n_h F cos(angle) in surge or n_h F sin(angle) in sway; the ``n_vertical`` push
    n_v F in heave.  Each speed solves d_l v + d_q v^2 = force with the axis' linear and
    quadratic damping (Fossen's diagonal D(nu), entries 0, 1, 2 of the 6-vectors: X_u, Y_v,
    Z_w and X_u|u|, Y_v|v|, Z_w|w|).  Net weight, cross-coupling and lag are not in it.

    With the BlueROV2 Heavy's Table A1 damping and F(1) = 30.4 N this gives 0.734, 0.629 and
    0.718 m/s against Table 4's 0.72, 0.63 and 0.71 m/s.
    """
    forces = {"surge": n_horizontal * thrust * math.cos(horizontal_angle),
              "sway": n_horizontal * thrust * math.sin(horizontal_angle),
              "heave": n_vertical * thrust}
    return {axis: terminal_speed(linear_damping[k], quadratic_damping[k], forces[axis])
            for k, axis in enumerate(("surge", "sway", "heave"))}
