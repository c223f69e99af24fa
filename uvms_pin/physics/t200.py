"""The Blue Robotics T200 as published: "T200 Public Performance Data 10-20V (September
2019)" (the shipped ``urdf/thrusters/t200_2019-09.csv``), thrust and current of the PWM
command and the supply voltage, with the table's dead band and asymmetry."""

from __future__ import annotations

import csv
import functools
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from .thruster_base import G0, FirstOrderLag, ThrusterDynamics, ThrusterModel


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
