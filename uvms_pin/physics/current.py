"""Ocean current in inertial (NED) axes: constant, or with a Gauss-Markov speed.

The Gauss-Markov speed follows s_dot = -mu (s - s_0) + w, w ~ N(0, sigma^2), bounded to
[min_speed, max_speed] (Fossen 2011, Sec. 8.3; as UUV Simulator offers).  It is stepped
exactly for a zero-order-hold noise sample: s+ = s_0 + (s - s_0) e^{-mu dt} + sigma
sqrt((1 - e^{-2 mu dt}) / (2 mu)) N(0, 1).  The direction is that of ``velocity``.  A
config's ``current`` ``gust`` faults (:mod:`uvms_pin.config.fault_schema`) add their
velocity while they last, in a step or rising linearly over ``ramp_s``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..config.fault_schema import FaultConfig
from ..config.schema import CurrentConfig
from ..errors import ConfigError


class Current:
    """A seeded, reproducible current: the state of one run's water.

    Attributes:
        velocity: the current's inertial velocity now [m/s], shape (3,).
        still_water: True when the velocity is zero and stays zero (then the
            dynamics skip the current's terms).
    """

    def __init__(self, config: CurrentConfig, faults: Sequence[FaultConfig] = ()) -> None:
        self.config = config
        #: (start, end, velocity, ramp) of each gust
        self.gusts = tuple((float(f.start), f.stop,
                            np.asarray(f.value, dtype=float), float(f.ramp_s))
                           for f in faults if f.component == "current")
        base = np.asarray(config.velocity, dtype=float)
        self.base_speed = float(np.linalg.norm(base))
        self.direction = base / self.base_speed if self.base_speed > 0 else np.array([1.0, 0, 0])
        gm = config.gauss_markov
        if gm is not None and (gm.mu < 0 or gm.sigma < 0 or gm.min_speed > gm.max_speed):
            raise ConfigError("system.current.gauss_markov: expected mu >= 0, sigma >= 0 and "
                              f"min_speed <= max_speed, got {gm}.")
        self.reset()

    def reset(self) -> None:
        """Back to the initial speed and the seed's first draw."""
        self.rng = np.random.default_rng(self.config.seed)
        self.speed = self.base_speed
        self.steps = 0                 # steps taken: the run is at t = steps dt
        self.velocity = self.direction * self.speed
        if self.gusts:
            self.velocity += self._gust(0.0)
        self.still_water = not self.time_varying and not np.any(self.velocity)

    @property
    def time_varying(self) -> bool:
        gm = self.config.gauss_markov
        return bool(self.gusts) or (gm is not None and gm.sigma > 0)

    def _gust(self, t: float) -> np.ndarray:
        """The gusts' velocity at t [m/s], inertial axes."""
        out = np.zeros(3)
        for start, end, velocity, ramp in self.gusts:
            if start <= t < end:
                out += velocity * (min(1.0, (t - start) / ramp) if ramp > 0.0 else 1.0)
        return out

    def step(self, dt: float) -> None:
        """Advance the Gauss-Markov speed by dt (no-op for a constant current) and the
        gusts to the run's next instant (k dt, as the Simulator counts them)."""
        gm = self.config.gauss_markov
        if self.gusts:
            self.steps += 1
        if gm is None or gm.sigma == 0.0:
            if self.gusts:
                self.velocity = self.direction * self.speed + self._gust(self.steps * dt)
            return
        if gm.mu > 0:
            decay = math.exp(-gm.mu * dt)
            std = gm.sigma * math.sqrt((1 - decay * decay) / (2 * gm.mu))
        else:
            decay, std = 1.0, gm.sigma * math.sqrt(dt)
        s = self.base_speed + (self.speed - self.base_speed) * decay + std * self.rng.normal()
        self.speed = min(max(s, gm.min_speed), gm.max_speed)
        self.velocity = self.direction * self.speed
        if self.gusts:
            self.velocity += self._gust(self.steps * dt)
