"""Thruster faults during a run: what each thruster delivers, and what the allocation knows.

A run's :class:`ThrusterFaults` holds the ``faults:`` events of its config
(:mod:`uvms_pin.config.fault_schema`) on thrusters.  At each instant :meth:`update` finds
the events active at t; :meth:`deliver` turns the thrusts the thruster models produce
into the thrusts the vehicle receives:

* ``off``: 0;
* ``stuck``: the thrust it delivered when the fault started, held;
* ``efficiency``: ``factor`` times its thrust;
* ``reversed``: minus its thrust.

The fault acts here, in the physics, and the controller is never told.  With
``fault_knowledge: ideal`` the allocation is (:meth:`known_allocation`): it allocates
with B diag(g), g_i = 0 for a thruster off or stuck, ``factor`` for a weakened one and -1
for a reversed one, and takes the stuck thrusters' wrench B_i u_held,i off the command
first.  Its pseudoinverse is the minimum-norm allocation over the healthy thrusters: the
weighted pseudoinverse with the failed columns removed (Antonelli, *Underwater Robots*,
its chapter on fault detection/tolerance strategies: fault-tolerant allocation by
reconfiguring the thruster matrix;
Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control*, 2011, Sec. 12.3.2).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..config.fault_schema import THRUSTER_FAULTS, FaultConfig

#: the recorded code of each thruster fault (0: healthy), in THRUSTER_FAULTS' order
FAULT_CODES = {kind: code for code, kind in enumerate(THRUSTER_FAULTS, start=1)}
OFF, STUCK, EFFICIENCY, REVERSED = (FAULT_CODES[k] for k in THRUSTER_FAULTS)


class ThrusterFaults:
    """The thruster faults of one run.

    Args:
        faults: the config's fault events (those on other components are not read).
        names: the thrusters' names, in the allocation's order.

    Attributes:
        codes: (p,) each thruster's fault now, as a float for the records: 0 healthy, else
            :data:`FAULT_CODES` of its kind (the last event listed wins where two overlap).
    """

    def __init__(self, faults: Sequence[FaultConfig], names: Sequence[str]) -> None:
        index = {name: i for i, name in enumerate(names)}
        self.events = [(index[f.name], FAULT_CODES[f.kind], float(f.start),
                        f.stop,
                        1.0 if f.factor is None else float(f.factor))
                       for f in faults if f.component == "thruster"]
        n = len(names)
        self.codes = np.zeros(n)
        self._code_list = [0] * n
        self._factor = [1.0] * n
        self._held = [0.0] * n

    def __bool__(self) -> bool:
        return bool(self.events)

    def update(self, t: float, delivered: np.ndarray) -> bool:
        """Make the events active at t the faults now; True when that changed anything.

        ``delivered`` are the thrusts delivered until now: a thruster that gets stuck at t
        keeps its entry.
        """
        codes = [0] * len(self._code_list)
        factor = [1.0] * len(codes)
        for i, code, start, end, value in self.events:
            if start <= t < end:
                codes[i], factor[i] = code, value
        if codes == self._code_list and factor == self._factor:
            return False
        now = delivered.tolist()
        for i, code in enumerate(codes):
            if code == STUCK and self._code_list[i] != STUCK:
                self._held[i] = now[i]
        self._code_list, self._factor = codes, factor
        self.codes[:] = codes
        return True

    def deliver(self, thrust: np.ndarray, out: np.ndarray) -> None:
        """The thrusts the vehicle receives, from those the thrusters produce, into ``out``."""
        np.copyto(out, thrust)
        for i, code in enumerate(self._code_list):
            if code == OFF:
                out[i] = 0.0
            elif code == STUCK:
                out[i] = self._held[i]
            elif code == EFFICIENCY:
                out[i] *= self._factor[i]
            elif code == REVERSED:
                out[i] = -out[i]

    def known_allocation(self, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(B diag(g), B u_held): the thruster matrix an allocation that knows the faults
        uses, and the wrench the stuck thrusters deliver (module docstring)."""
        gain = np.ones(B.shape[1])
        held = np.zeros(B.shape[1])
        for i, code in enumerate(self._code_list):
            if code in (OFF, STUCK):
                gain[i] = 0.0
                if code == STUCK:
                    held[i] = self._held[i]
            elif code == EFFICIENCY:
                gain[i] = self._factor[i]
            elif code == REVERSED:
                gain[i] = -1.0
        return B * gain, B @ held
