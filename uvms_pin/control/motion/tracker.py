"""A controller that follows a given reference motion with a motion controller (no IK, no force
scheme)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from ...sim.measurement import Controller
from ..base import MotionController, MotionReference

if TYPE_CHECKING:
    from ...physics.state import State
    from ...sim.measurement import Measurement



class ReferenceTracker(Controller):
    """Runs a :class:`MotionController` alone in the :class:`~uvms_pin.sim.simulator.Simulator`:
    tau = tau^M for a fixed reference, or one given as a function of time.

    Args:
        controller: the motion controller.
        reference: a :class:`MotionReference`, or ``t -> MotionReference``.

    The control period is the Simulator's, given to :meth:`reset`.
    """

    def __init__(self, controller: MotionController,
                 reference: MotionReference | Callable[[float], MotionReference]) -> None:
        self.controller = controller
        self.reference = reference
        self.period = math.nan

    def reset(self, state: State, period: float) -> None:
        self.period = float(period)
        self.controller.reset(state)

    def __call__(self, measurement: Measurement) -> np.ndarray:
        ref = self.reference
        if not isinstance(ref, MotionReference):
            ref = ref(measurement.t)
        return self.controller.compute(measurement, ref, self.period)

    def telemetry(self) -> dict[str, np.ndarray]:
        """The controller's telemetry with keys prefixed ``motion_`` (as the ControlLoop)."""
        return {f"motion_{k}": v for k, v in self.controller.telemetry().items()}
