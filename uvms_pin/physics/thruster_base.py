"""The interface every thruster model implements (:class:`ThrusterModel`: thrust of its own
command, limits, dynamics), the ideal thruster, and the dynamics with a state: a first-order
lag and a linear state-space model stepped by its zero-order hold."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

#: [m/s^2] standard gravity: kgf to N (the T200 table is in kgf)
G0 = 9.80665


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
