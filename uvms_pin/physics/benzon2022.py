"""The thruster model of von Benzon et al., "An Open-Source Benchmark Simulator: Control of a
BlueROV2 Underwater Robot", J. Mar. Sci. Eng. 10(12), 1898 (2022): the polynomial of Eq. 18
and the third-order dynamics of Eq. 19, and the terminal speeds of their Table 4."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .thruster_base import LinearLag, ThrusterDynamics, ThrusterModel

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
