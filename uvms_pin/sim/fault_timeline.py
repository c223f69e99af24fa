"""Which of a config's fault events act at an instant: the recorded ``fault_active``.

One column per event of the config's ``faults:`` list, in its order (``meta["faults"]``
names them): 1.0 from the event's start to its end (none: the run's end), else 0.0.  It
says when each event acts, whatever its component; what it does is in the channels of
that component (``thrust``, ``force_valid``, ``state_valid``, ``joint_locked``,
``current``, ``penetration``, ...).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..config.fault_schema import FaultConfig


class FaultTimeline:
    """The config's fault events against the clock.

    Attributes:
        active: (number of events,): 1.0 for each event acting at the last :meth:`update`.
    """

    def __init__(self, faults: Sequence[FaultConfig]) -> None:
        self.spans = [(float(f.start), f.stop) for f in faults]
        self.active = np.zeros(len(self.spans))

    def __bool__(self) -> bool:
        return bool(self.spans)

    def update(self, t: float) -> None:
        """The events acting at t: start <= t < end."""
        for i, (start, end) in enumerate(self.spans):
            self.active[i] = 1.0 if start <= t < end else 0.0
