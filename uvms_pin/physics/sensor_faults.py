"""Faults of the state sensors: what the controller reads of the pose, the joints and the
velocities when a sensor drops out, is biased, spikes or lags.

A config's ``faults:`` on the ``vehicle_pose`` (eta, 6), the ``joint_encoders`` (q, n) or
the ``velocity`` (zeta, 6 + n) sensor (:mod:`uvms_pin.config.fault_schema`) act on the
reading at each control instant, after the sensor's own noise:

* ``dropout``: the last reading is held and ``valid`` is False;
* ``bias``: its ``value`` is added;
* ``spikes``: with probability ``rate_hz`` T per reading (T the control period), one entry,
  drawn at random, reads ``size`` more or less (either sign, equally likely);
* ``delay``: the reading of ``periods`` readings before is handed on, with its validity
  (the oldest kept, early in a run).

Spikes draw from their own seeded stream, so the sensor's noise draws stay as they are.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence

import numpy as np

from ..config.fault_schema import FaultConfig


class SignalFaults:
    """The faults of one measured signal, read once per control instant.

    Args:
        faults: this signal's fault events.
        size: the signal's length.
        period: the control period T [s] (the time between readings).
        seed: the spikes' stream seed (the sensor's seed and the signal's number).

    Attributes:
        valid: whether the reading last handed on is a fresh one (False in a dropout).
    """

    def __init__(self, faults: Sequence[FaultConfig], size: int, period: float,
                 seed: Sequence[int]) -> None:
        self.faults = tuple(faults)
        self.size = int(size)
        self.period = float(period)
        self.seed = tuple(seed)
        self._bias = {id(f): np.asarray(f.value, dtype=float) for f in self.faults
                      if f.kind == "bias"}
        depth = max((f.periods for f in self.faults if f.kind == "delay"), default=0) + 1
        self._history: deque[tuple[np.ndarray, bool]] = deque(maxlen=depth)
        self.reset()

    def reset(self) -> None:
        self.valid = True
        self._held: np.ndarray | None = None
        self._history.clear()
        self._rng = np.random.default_rng([*self.seed, 0x53544154])

    def read(self, t: float, signal: np.ndarray, fresh: bool = True
             ) -> tuple[np.ndarray, bool]:
        """(reading, valid) handed to the controller at the control instant t, for the
        sensor's ``signal`` (a new array; ``signal`` is not changed); ``fresh``: whether
        ``signal`` is itself a fresh reading (a sensor with dropouts of its own)."""
        now = [f for f in self.faults if f.active(t)]
        if any(f.kind == "dropout" for f in now):
            reading, valid = (signal.copy() if self._held is None else self._held), False
        else:
            reading, valid = signal.copy(), fresh
            for fault in now:
                if fault.kind == "bias":
                    reading += self._bias[id(fault)]
                elif fault.kind == "spikes" and (self._rng.random()
                                                 < fault.rate_hz * self.period):
                    entry = int(self._rng.integers(self.size))
                    reading[entry] += fault.size if self._rng.random() < 0.5 else -fault.size
        self._held = reading
        periods = max((f.periods for f in now if f.kind == "delay"), default=0)
        if self._history.maxlen > 1:
            self._history.append((reading, valid))
            reading, valid = self._history[max(len(self._history) - 1 - periods, 0)]
        self.valid = valid
        return reading, valid
