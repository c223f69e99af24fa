"""Sensors: a wrist force sensor and state measurement, with seeded noise.

The force sensor samples the true contact force f (eq. 11, inertial axes) at its own rate,
adds a constant bias and white noise, and low-pass filters it with a first-order filter of
cut-off ``cutoff_hz`` (exact discretisation).  A config's force-sensor faults
(:mod:`uvms_pin.config.fault_schema`) act here: a ``dropout`` takes no sample (the reading
holds, :attr:`ForceSensor.valid` is 0), a ``bias`` fault adds its value to each sample,
``spikes`` add random spikes, and a ``delay`` hands the controller an older reading
(:meth:`ForceSensor.at_control`).
State measurement adds white noise to eta, nu and qdot.  All randomness comes from seeded
generators: a run is reproducible bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..config.fault_schema import FaultConfig
from ..config.schema import ForceSensorConfig, StateSensorConfig
from ..errors import SensorError
from .sensor_faults import SignalFaults


class ForceSensor:
    """Samples, biases, corrupts and filters the contact force.

    Attributes:
        reading: the latest filtered reading [N], shape (3,).
        valid: (1,): 1.0 while the sensor delivers samples, 0.0 in a dropout (its reading
            then holds the last sample's value).
    """

    def __init__(self, config: ForceSensorConfig, faults: Sequence[FaultConfig] = ()) -> None:
        if config.rate_hz <= 0:
            raise SensorError(f"sensors.force.rate_hz: expected > 0, got {config.rate_hz}.")
        self.config = config
        self.period = 1.0 / config.rate_hz
        self.bias = np.asarray(config.bias, dtype=float)
        self.ideal = not (config.noise_std > 0 or config.cutoff_hz or np.any(self.bias))
        #: the force-sensor fault events of the config
        self.faults = tuple(f for f in faults if f.component == "force_sensor")
        self._bias = {id(f): np.asarray(f.value, dtype=float) for f in self.faults
                      if f.value is not None}
        delays = [f for f in self.faults if f.kind == "delay"]
        # the delay acts on what the controller reads, as a state sensor's does
        self._delay = SignalFaults(delays, 3, math.nan, (config.seed,)) if delays else None
        self.valid = np.ones(1)
        self.reset()

    def reset(self) -> None:
        self.rng = np.random.default_rng(self.config.seed)
        self.reading = np.zeros(3)
        self.next_sample = 0.0
        self.valid[0] = 1.0
        # the spikes' own stream, so that they leave the noise's draws as they are
        self._spike_rng = np.random.default_rng([self.config.seed, 0x53504B])
        if self._delay is not None:
            self._delay.reset()

    def due(self, t: float) -> bool:
        """Whether a sample is due at t (then :meth:`update` takes one)."""
        return t + 1e-12 >= self.next_sample

    def update(self, t: float, true_force: np.ndarray) -> None:
        """Sample ``true_force`` (the contact force at t) if a sample is due; raises
        SensorError on a non-finite force."""
        if not self.due(t):
            return
        self.next_sample += self.period
        if not math.isfinite(float(true_force.sum())):
            raise SensorError(f"force sensor at t = {t:.4f} s read {true_force.tolist()}; "
                              "expected finite forces.")
        if self.faults:
            true_force = self._faulty(t, true_force)
            if true_force is None:         # a dropout: no sample, the reading holds
                return
        if self.ideal:
            self.reading[:] = true_force
            return
        raw = true_force + self.bias
        if self.config.noise_std > 0:
            raw = raw + self.config.noise_std * self.rng.standard_normal(3)
        if self.config.cutoff_hz:
            alpha = 1.0 - math.exp(-2 * math.pi * self.config.cutoff_hz * self.period)
            self.reading += alpha * (raw - self.reading)
        else:
            self.reading = raw


    def _faulty(self, t: float, true_force: np.ndarray) -> np.ndarray | None:
        """The force this sample reads under the faults active at t; None in a dropout."""
        force = true_force
        for fault in self.faults:
            if not fault.active(t):
                continue
            if fault.kind == "dropout":
                self.valid[0] = 0.0
                return None
            if fault.kind == "bias":
                force = force + self._bias[id(fault)]
            elif fault.kind == "spikes" and (self._spike_rng.random()
                                             < fault.rate_hz * self.period):
                direction = self._spike_rng.standard_normal(3)
                force = force + fault.size * direction / np.linalg.norm(direction)
        self.valid[0] = 1.0
        return force

    def at_control(self, t: float) -> tuple[np.ndarray, bool]:
        """(reading, valid) handed to the controller at the control instant t: the latest,
        or, in a ``delay`` fault, the one of ``periods`` control instants before (the
        oldest kept, early in a run).  Call it once per control instant."""
        fresh = bool(self.valid[0] == 1.0)
        if self._delay is None:
            return self.reading.copy(), fresh
        return self._delay.read(t, self.reading, fresh)


class StateSensor:
    """Adds white noise to the state (eta, nu, q, qdot) in paper coordinates, and applies the
    state sensors' faults (:mod:`uvms_pin.physics.sensor_faults`).

    Attributes:
        has_faults: whether a state sensor has a fault event in this run.
        valid: (3,): 1.0 while the pose, the joint encoders and the velocity sensor each
            deliver fresh readings, 0.0 in a dropout (the recorded ``state_valid``).
    """

    def __init__(self, config: StateSensorConfig, n_joints: int,
                 faults: Sequence[FaultConfig] = (), period: float = math.nan) -> None:
        self.config = config
        self.n = n_joints
        self.std = np.concatenate([[config.position_noise_std] * 3,
                                   [config.attitude_noise_std] * 3,
                                   [config.joint_noise_std] * n_joints])
        self.std_v = np.concatenate([[config.velocity_noise_std] * 6,
                                     [config.joint_rate_noise_std] * n_joints])
        self.noisy = bool(np.any(self.std) or np.any(self.std_v))
        sizes = {"vehicle_pose": 6, "joint_encoders": n_joints, "velocity": 6 + n_joints}
        #: each state sensor's faults, by component name (STATE_SENSORS' order)
        self.signals = {name: SignalFaults([f for f in faults if f.component == name], size,
                                           period, (config.seed, i))
                        for i, (name, size) in enumerate(sizes.items())}
        self.has_faults = any(s.faults for s in self.signals.values())
        self.valid = np.ones(3)
        self.reset()

    def reset(self) -> None:
        self.rng = np.random.default_rng(self.config.seed)
        for signal in self.signals.values():
            signal.reset()
        self.valid[:] = 1.0

    def measure(self, eta_q: np.ndarray, zeta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Noisy copies of [eta q] and zeta."""
        if not self.noisy:
            return eta_q, zeta
        return (eta_q + self.std * self.rng.standard_normal(eta_q.size),
                zeta + self.std_v * self.rng.standard_normal(zeta.size))

    def faulty(self, t: float, eta_q: np.ndarray, zeta: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, tuple[bool, bool, bool]]:
        """([eta q], zeta, (pose, joints, velocity valid)) as the faulty sensors read them
        at the control instant t (new arrays).  Call it once per control instant."""
        signals = self.signals
        pose, pose_ok = signals["vehicle_pose"].read(t, eta_q[:6])
        joints, joints_ok = signals["joint_encoders"].read(t, eta_q[6:])
        velocity, velocity_ok = signals["velocity"].read(t, zeta)
        self.valid[:] = (pose_ok, joints_ok, velocity_ok)
        return np.concatenate([pose, joints]), velocity, (pose_ok, joints_ok, velocity_ok)
