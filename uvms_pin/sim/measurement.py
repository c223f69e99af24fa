"""What the Simulator hands a controller, and what it expects back (the controller contract).

At every control instant t_k = k T (T the control period, an integer multiple of the
physics step) the Simulator measures the state and the wrist force *at t_k*, calls the
controller with a :class:`Measurement`, and holds the returned generalized force until
the next instant (zero-order hold), through the actuators (eq. 7).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..physics.state import State


@dataclass(frozen=True)
class Measurement:
    """What a controller sees at a control instant.

    Attributes:
        t: time of the instant [s].
        q_pin: measured configuration, Pinocchio coordinates
            [x y z qx qy qz qw q_1..q_n] (NED position, unit quaternion R_B^I), (7+n,).
        v: measured velocity zeta = [nu_1 nu_2 qdot] (eq. 1; vehicle part in the body
            frame), (6+n,).
        force: measured contact force f (eq. 11): the force the end-effector exerts on the
            environment, inertial axes [N], (3,).  The force sensor's reading at t.
        force_valid: False while the force sensor is in a dropout (a config's faults:):
            ``force`` is then the last reading it took, held.
        pose_valid, joints_valid, velocity_valid: False while the vehicle pose, the joint
            encoders or the velocity sensor is in a dropout: that part of ``q_pin`` or
            ``v`` is then the last reading, held.
        locked_joints: the joints (0 for q_1) the arm reports locked (a ``locked`` joint
            fault, with ``system.actuators.fault_knowledge`` ideal or detected).
    """

    t: float
    q_pin: np.ndarray
    v: np.ndarray
    force: np.ndarray
    force_valid: bool = True
    pose_valid: bool = True
    joints_valid: bool = True
    velocity_valid: bool = True
    locked_joints: tuple[int, ...] = ()


class Controller(ABC):
    """A controller run by the Simulator with zero-order hold.

    The Simulator calls :meth:`reset` once at the start of a run, with the control period
    it will call at, then calls the controller at every control instant.
    """

    @abstractmethod
    def reset(self, state: State, period: float) -> None:
        """Start a run from ``state``; the controller is called every ``period`` seconds."""

    @abstractmethod
    def __call__(self, measurement: Measurement) -> np.ndarray:
        """The commanded generalized force tau (6+n,) for this instant."""

    def telemetry(self) -> dict[str, np.ndarray]:
        """Internal signals of the last call, recorded with the state (name -> 1-D array).

        The key set and every shape are the same at every call.  Returned arrays may be the
        controller's own buffers, valid until the next call (the Simulator copies them).
        """
        return {}
