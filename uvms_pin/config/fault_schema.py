"""The ``faults:`` section of a config: events that break a part of the system during a run.

Each event names the part, what goes wrong and when (``start``, and optionally ``end``; no
``end`` lasts to the run's end).  Faults act in the physics or in the sensor, never in the
controller (:mod:`uvms_pin.physics.faults`, :mod:`uvms_pin.physics.sensors`).

A ``thruster`` (``name``: one of system.actuators.thrusters) acts on the thrust it delivers:

* ``off``: it delivers no thrust;
* ``stuck``: it keeps delivering the thrust it had when the fault started;
* ``efficiency``: it delivers ``factor`` (0 to 1) of its thrust (a fouled propeller);
* ``reversed``: it delivers the opposite of its thrust (a wiring mistake).

The ``force_sensor`` (no ``name``) misreads the contact force:

* ``dropout``: no sample; the reading holds its last value and the measurement says it is
  not valid (``Measurement.force_valid``);
* ``bias``: ``value`` [N] (3, inertial axes) is added to every sample;
* ``spikes``: a sample takes a spike of ``size`` [N] in a random direction, at
  ``rate_hz`` spikes a second on average (seeded: the sensor's ``seed``);
* ``delay``: the controller gets the reading of ``periods`` control periods before.

The ``vehicle_pose`` (eta = [x y z phi theta psi], navigation), the ``joint_encoders``
(q_1..q_n) and the ``velocity`` sensors (zeta = [nu_1 nu_2 qdot]) misread the state the
controller gets at each control instant (:mod:`uvms_pin.physics.sensor_faults`):

* ``dropout``: the last reading is held and the measurement says it is not valid
  (``Measurement.pose_valid``, ``joints_valid``, ``velocity_valid``);
* ``bias``: ``value`` (one number per entry: 6, n or 6 + n) is added;
* ``spikes``: at ``rate_hz`` spikes a second on average, one entry drawn at random reads
  ``size`` more or less (its own unit: m, rad, m/s or rad/s);
* ``delay``: the controller gets the reading of ``periods`` control periods before.

A ``joint`` (``name``: one of the model's joints) fails:

* ``torque_limited``: its actuator delivers at most ``limit`` [N m] either way;
* ``locked``: it stops and holds its angle (a seized gear or an engaged brake), and lets go
  at ``end`` (:mod:`uvms_pin.physics.joint_locks`).

The environment changes:

* ``current`` ``gust``: ``value`` [m/s] (3, inertial axes) is added to the current, in a
  step, or rising linearly over ``ramp_s`` seconds;
* ``contact_plane`` ``moved`` (``name``: one of system.contacts): the plane shifts by
  ``value`` [m] (inertial axes), and back at ``end``.

Whether the thruster allocation and the controller know of a fault is
``system.actuators.fault_knowledge``: ``none``, ``ideal`` (at once) or ``detected`` (a
thruster declared failed by a residual detector, :mod:`uvms_pin.physics.fault_detection`;
a locked joint reported by its drive).
This module reads nothing and checks nothing: :mod:`uvms_pin.loading.checks` checks values.
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass

#: what can go wrong with a thruster, in the order of the codes the records use (1, 2, ...)
THRUSTER_FAULTS = ("off", "stuck", "efficiency", "reversed")


#: what can go wrong with the force sensor
FORCE_SENSOR_FAULTS = ("dropout", "bias", "spikes", "delay")
#: the state sensors, each misreading one part of the measured state
STATE_SENSORS = ("vehicle_pose", "joint_encoders", "velocity")
#: what can go wrong with a joint
JOINT_FAULTS = ("torque_limited", "locked")
#: the kinds of fault of each component
FAULT_KINDS = {"thruster": THRUSTER_FAULTS, "force_sensor": FORCE_SENSOR_FAULTS,
               **{sensor: FORCE_SENSOR_FAULTS for sensor in STATE_SENSORS},
               "joint": JOINT_FAULTS, "current": ("gust",), "contact_plane": ("moved",)}
#: the components whose faults name one of several parts (the joints' names are the
#: model's: checked when it is built)
NAMED = ("thruster", "contact_plane", "joint")


@dataclass(frozen=True)
class FaultConfig:
    """One fault event (see the module docstring)."""

    component: typing.Literal["thruster", "force_sensor", "vehicle_pose", "joint_encoders",
                              "velocity", "joint", "current", "contact_plane"]
    kind: typing.Literal["off", "stuck", "efficiency", "reversed", "dropout", "bias",
                         "spikes", "delay", "torque_limited", "locked", "gust", "moved"]
    start: float                                 # [s] when it starts
    end: float | None = None                     # [s] when it ends; null: at the run's end
    name: str | None = None                      # a thruster's or a plane's name
    factor: float | None = None                  # efficiency: the fraction of thrust, 0..1
    # force bias [N], gust [m/s], moved [m]: 3, inertial axes; a state sensor's bias: one
    # per entry of its signal
    value: tuple[float, ...] | None = None
    ramp_s: float = 0.0                          # gust: [s] its rise (0: a step)
    limit: float | None = None                   # torque_limited: [N m], > 0
    rate_hz: float | None = None                 # spikes: [1/s] mean rate, > 0
    size: float | None = None                    # spikes: each spike's magnitude, > 0
    periods: int | None = None                   # delay: whole control periods, >= 1

    @property
    def stop(self) -> float:
        """[s] when it stops acting: ``end``, or infinity (no end: to the run's end)."""
        return math.inf if self.end is None else float(self.end)

    def active(self, t: float) -> bool:
        """Whether it acts at t: start <= t < stop."""
        return self.start <= t < self.stop
