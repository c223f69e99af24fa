"""Preallocated recording of named channels: one ``np.concatenate`` per record.

The :class:`~uvms_pin.sim.simulator.Simulator` records about a dozen state channels and the
controller's telemetry (references, estimates, contact state...) at the record rate.
Writing each channel into its own array costs a NumPy call per channel and record; here
all channels of a record go into one row of a (records, width) buffer in one call, and
:meth:`Channels.arrays` splits the buffer into named arrays at the end.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from operator import attrgetter
from typing import Any

import numpy as np

from ..config.fault_schema import STATE_SENSORS
from ..errors import UvmsError


@dataclass(frozen=True)
class Channel:
    """One channel that a run records at every record instant.

    Attributes:
        name: its array's name in the Result.
        shape: ``shape(system)`` -> the shape of one sample, or None when the system does
            not record it (thruster-model channels without a modelled thruster).
        source: attribute path of the sample on the :class:`~uvms_pin.sim.simulator.Run`, read at
            each record (``"data.probe.x_ee"``); a 1-D float array of the shape's size.
    """

    name: str
    shape: Callable[[Any], tuple[int, ...] | None]
    source: str


def _modelled(system) -> bool:
    # the rule of uvms_pin.physics.actuators.Actuators: a bank when any thruster has a model
    return any(t.model != "ideal" for t in system.config.system.actuators.thrusters)


def _thruster_faults(system) -> bool:
    # the rule of Actuators: a ThrusterFaults when a fault event is on a thruster
    return any(f.component == "thruster" for f in system.config.faults)


def _sensor_faults(system) -> bool:
    return any(f.component == "force_sensor" for f in system.config.faults)


def _detects(system) -> bool:
    return system.config.system.actuators.fault_knowledge == "detected"


def _state_sensor_faults(system) -> bool:
    return any(f.component in STATE_SENSORS for f in system.config.faults)


def _locks(system) -> bool:
    return any(f.kind == "locked" for f in system.config.faults)


def _n_thrusters(system) -> int:
    return len(system.config.system.actuators.thrusters)


#: everything a run records besides its times and the controller's telemetry, in order:
#: the one place that fixes the records' layout (the Run's buffer, its record call and the
#: size guard all read it)
RUN_CHANNELS: tuple[Channel, ...] = (
    Channel("q_pin", lambda s: (s.model.nq,), "q"),
    Channel("v", lambda s: (s.nv,), "v"),
    Channel("x_ee", lambda s: (3,), "data.probe.x_ee"),
    Channel("f_contact", lambda s: (3,), "data.probe.f_total"),
    Channel("f_planes", lambda s: (s.contacts.n, 3), "_forces_flat"),
    Channel("penetration", lambda s: (s.contacts.n,), "data.probe.contact.penetrations"),
    Channel("f_measured", lambda s: (3,), "data.force_sensor.reading"),
    Channel("tau", lambda s: (s.nv,), "tau_command"),
    Channel("tau_applied", lambda s: (s.nv,), "data.actuators.applied"),
    Channel("thrust", lambda s: (_n_thrusters(s),), "data.actuators.delivered"),
    Channel("thrust_saturated", lambda s: (1,), "data.actuators.saturation"),
    Channel("current", lambda s: (3,), "data.current.velocity"),
    # thrusters with a model (uvms_pin.physics.thruster_models): their commands (PWM [us] or -1..1,
    # to compare with an ArduSub log) and the current they draw [A]
    Channel("thruster_command", lambda s: (_n_thrusters(s),) if _modelled(s) else None,
            "data.actuators.bank.command"),
    Channel("thruster_current", lambda s: (_n_thrusters(s),) if _modelled(s) else None,
            "data.actuators.current_drawn"),
    # a run with faults: 1 while each event of the config's faults: acts (its order)
    Channel("fault_active", lambda s: (len(s.config.faults),) if s.config.faults else None,
            "data.fault_timeline.active"),
    # a run with thruster faults: each thruster's fault code (0 healthy; physics.faults)
    Channel("thruster_fault", lambda s: (_n_thrusters(s),) if _thruster_faults(s) else None,
            "data.actuators.faults.codes"),
    # fault_knowledge: detected: 1 for each thruster the detector has declared failed
    Channel("thruster_detected", lambda s: (_n_thrusters(s),) if _detects(s) else None,
            "data.actuators.detector.declared"),
    # a run with force-sensor faults: 1 while the sensor samples, 0 in a dropout
    Channel("force_valid", lambda s: (1,) if _sensor_faults(s) else None,
            "data.force_sensor.valid"),
    # a run with state-sensor faults: 1 while the pose, the joint encoders and the velocity
    # sensor each deliver fresh readings, 0 in a dropout (at the control instants)
    Channel("state_valid", lambda s: (3,) if _state_sensor_faults(s) else None,
            "data.state_sensor.valid"),
    # a run with locked-joint faults: 1 for each joint locked now
    Channel("joint_locked", lambda s: (s.n_joints,) if _locks(s) else None,
            "data.locks.locked"),
)


def run_channels(system, table: Sequence[Channel] = RUN_CHANNELS
                 ) -> list[tuple[Channel, tuple[int, ...]]]:
    """The channels of ``table`` that ``system`` records, each with its shape."""
    out = []
    for channel in table:
        shape = channel.shape(system)
        if shape is not None:
            out.append((channel, tuple(int(d) for d in shape)))
    return out


def record_width(system, table: Sequence[Channel] = RUN_CHANNELS) -> int:
    """Floats per record of ``table`` for ``system``, the time included."""
    return 1 + sum(int(np.prod(shape, dtype=int)) for _, shape in run_channels(system, table))


def record_bytes(system, n_records: int, table: Sequence[Channel] = RUN_CHANNELS) -> int:
    """Bytes of ``n_records`` records of ``table`` (and their times), telemetry aside."""
    return int(n_records) * record_width(system, table) * 8


def source_reader(channels: Sequence[Channel]) -> Callable[[Any], tuple]:
    """``reader(run)`` -> the channels' samples, in order, in one C call."""
    if not channels:
        return lambda run: ()
    getter = attrgetter(*(c.source for c in channels))
    return getter if len(channels) > 1 else lambda run: (getter(run),)


class Channels:
    """Named channels of fixed shapes, recorded row by row.

    Args:
        shapes: channel name -> shape of one sample, in recording order.
        n: number of records.
        what: what the channels are, for error messages.
    """

    def __init__(self, shapes: Mapping[str, tuple[int, ...]], n: int,
                 what: str = "channel") -> None:
        self.names = list(shapes)
        self.shapes = [tuple(int(d) for d in s) for s in shapes.values()]
        self.sizes = [int(np.prod(s, dtype=int)) for s in self.shapes]
        self.offsets = np.concatenate([[0], np.cumsum(self.sizes, dtype=int)]).tolist()
        self.what = what
        self._index = {name: i for i, name in enumerate(self.names)}
        self.buffer = np.zeros((n, self.offsets[-1]))
        self._rows = list(self.buffer)  # a view per record, made once

    def write(self, k: int, samples: Sequence[np.ndarray]) -> None:
        """Record ``samples`` (1-D arrays, channel order) as record k."""
        np.concatenate(samples, out=self._rows[k])

    def arrays(self, n: int) -> dict[str, np.ndarray]:
        """The first n records, one contiguous (n, *shape) array per channel."""
        out = {}
        for name, shape, a, b in zip(self.names, self.shapes, self.offsets, self.offsets[1:],
                                     strict=False):
            out[name] = np.ascontiguousarray(self.buffer[:n, a:b]).reshape(n, *shape)
        return out

    def check(self, name: str, value) -> np.ndarray:
        """``value`` as a flat float array of channel ``name``'s size.

        Raises:
            UvmsError: unknown channel or a size other than the first record's.
        """
        i = self._index.get(name)
        if i is None:
            raise UvmsError(f"{self.what} '{name}' appeared after the first record; the "
                            f"channels are fixed then: {self.names}.")
        flat = np.ravel(np.asarray(value, dtype=float))
        if flat.size != self.sizes[i]:
            raise UvmsError(f"{self.what} '{name}' changed size from {self.sizes[i]} to "
                            f"{flat.size} during the run; expected a fixed shape "
                            f"{self.shapes[i]}.")
        return flat


class TelemetryChannels(Channels):
    """The controller's telemetry (name -> array), its channels fixed by the first record.

    Controllers usually return their own buffers, updated in place; the flat view of such a
    buffer is made once and reused while the controller returns the same object, so a
    record is a single concatenate.  Anything else (a fresh array, a non-contiguous view,
    another dtype) is flattened again at every record.
    """

    def __init__(self, first: Mapping[str, np.ndarray], n: int) -> None:
        super().__init__({k: np.shape(v) for k, v in first.items()}, n, "telemetry signal")
        self._values: list = [None] * len(self.names)   # objects whose flat view is live
        self._flat: list[np.ndarray] = [np.zeros(size) for size in self.sizes]

    def record(self, k: int, signals: Mapping[str, np.ndarray]) -> None:
        """Record the telemetry ``signals`` as record k.

        Raises:
            UvmsError: a signal was added, removed or changed size since the first record.
        """
        values, flat = self._values, self._flat
        if len(signals) != len(values):
            self._names_changed(signals)
        for i, value in enumerate(signals.values()):
            if value is not values[i]:
                self._refresh(i, signals)
        self.write(k, flat)

    def _refresh(self, i: int, signals: Mapping[str, np.ndarray]) -> None:
        if list(signals) != self.names:
            self._names_changed(signals)
        name = self.names[i]
        value = signals[name]
        flat = self.check(name, value)
        self._flat[i] = flat
        live = (isinstance(value, np.ndarray) and value.dtype == np.float64
                and np.shares_memory(flat, value))
        self._values[i] = value if live else None

    def _names_changed(self, signals: Mapping[str, np.ndarray]) -> None:
        missing = [n for n in self.names if n not in signals]
        extra = [n for n in signals if n not in self._index]
        raise UvmsError(f"telemetry signals changed during the run (missing {missing}, new "
                        f"{extra}); the channels are fixed by the first record.")
