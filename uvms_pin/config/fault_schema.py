"""The ``faults:`` section of a config: events that break a part of the system during a run.

Each event names the part, what goes wrong and when (``start``, and optionally ``end``; no
``end`` lasts to the run's end).  Thruster faults act on the thrust the thruster delivers,
in the physics (:mod:`uvms_pin.physics.faults`), never in the controller:

* ``off``: it delivers no thrust;
* ``stuck``: it keeps delivering the thrust it had when the fault started;
* ``efficiency``: it delivers ``factor`` (0 to 1) of its thrust (a fouled propeller);
* ``reversed``: it delivers the opposite of its thrust (a wiring mistake).

Whether the thruster allocation knows of a fault is ``system.actuators.fault_knowledge``.
This module reads nothing and checks nothing: :mod:`uvms_pin.loading.checks` checks values.
"""

from __future__ import annotations

import typing
from dataclasses import dataclass

#: what can go wrong with a thruster, in the order of the codes the records use (1, 2, ...)
THRUSTER_FAULTS = ("off", "stuck", "efficiency", "reversed")


@dataclass(frozen=True)
class FaultConfig:
    """One fault event (see the module docstring)."""

    component: typing.Literal["thruster"]       # the kind of part that fails
    name: str                                    # its name: system.actuators.thrusters[].name
    kind: typing.Literal["off", "stuck", "efficiency", "reversed"]
    start: float                                 # [s] when it starts
    end: float | None = None                     # [s] when it ends; null: at the run's end
    factor: float | None = None                  # efficiency: the fraction of thrust, 0..1
