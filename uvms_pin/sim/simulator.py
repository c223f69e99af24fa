"""Simulator: integration on the configuration manifold, controllers with zero-order hold.

The physics runs at ``dt`` with one of the schemes of :mod:`uvms_pin.physics.integrators`
(velocity Verlet by default), all integrating the configuration with ``pin.integrate`` so
that the quaternion stays on the unit sphere.  A controller runs every control period
T = m dt (200 Hz in the paper; T must be an integer multiple of dt); its output is held
between calls (zero-order hold) and goes through the actuators (eq. 7).

At every instant t_k the outputs (end-effector position, contact forces, the force
sensor's input) are computed at the state (q_k, zeta_k) itself, never read from what an
integrator's last stage left behind.  Everything that changes during a run lives in one
:class:`~uvms_pin.sim.run_data.RunData`, made per run.
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np

from ..config import OpenLoopConfig, SimulationConfig, config_label
from ..errors import ConfigError, SimulationDiverged
from ..physics import kinematics as kin
from ..physics.free_surface import FreeSurface
from ..physics.integrators import integrator_class
from ..physics.state import State
from .contract import check_telemetry, controller_output, telemetry_error
from .measurement import Controller, Measurement
from .recorder import (
    Channels,
    TelemetryChannels,
    record_bytes,
    run_channels,
    source_reader,
)
from .results import Result, result_from_records
from .run_data import RunData
from .run_size import check_record_bytes, run_size
from .stability import check_contact_stability
from .system import System

__all__ = ["Controller", "Measurement", "OpenLoop", "Run", "Simulator",
           "simulate", "steps_per_period"]


def steps_per_period(key: str, rate_hz: float, dt: float, source: str = "") -> int:
    """The number of physics steps in one period of ``rate_hz``, which must be an integer.

    Raises:
        ConfigError: the period 1/rate is not an integer multiple of dt; names the config
            (``source``), both values and the nearest valid rates.
    """
    ratio = 1.0 / (rate_hz * dt)
    m = round(ratio)
    if m >= 1 and abs(ratio - m) <= 1e-9 * ratio:
        return m
    candidates = sorted({max(1, math.floor(ratio)), max(1, math.ceil(ratio))})
    rates = " or ".join(f"{1.0 / (c * dt):g} Hz" for c in candidates)
    where = f"{source}: simulation.{key}" if source else f"simulation.{key}"
    raise ConfigError(
        f"{where}: {rate_hz:g} Hz is a period of {1e3 / rate_hz:g} ms, which is "
        f"not an integer multiple of simulation.dt = {dt * 1e3:g} ms. Nearest valid rates: "
        f"{rates} (or change dt).")


class OpenLoop(Controller):
    """A constant generalized force over [start, stop), optionally plus the true g(q, R)."""

    def __init__(self, config: OpenLoopConfig, system: System) -> None:
        self.config = config
        self.system = system
        joints = np.zeros(system.n_joints)
        if config.joint_torques:
            joints = kin.as_vector("open_loop.joint_torques", config.joint_torques,
                                   system.n_joints)
        self.tau = np.concatenate([config.vehicle_wrench, joints])
        self._zero = np.zeros_like(self.tau)
        self._restoring = None

    def reset(self, state: State, period: float) -> None:
        if self.config.compensate_restoring and self._restoring is None:
            self._restoring = self.system.new_dynamics()

    def __call__(self, measurement: Measurement) -> np.ndarray:
        on = self.config.start <= measurement.t < self.config.stop
        tau = self.tau if on else self._zero
        if self.config.compensate_restoring:
            tau = tau + self._restoring.restoring_forces(measurement.q_pin)
        return tau


class Simulator:
    """Closed-loop simulation of a :class:`System`.

    Args:
        system: the UVMS (read only: every run makes its own :class:`RunData`).
        controller: called every control period with a :class:`Measurement`; returns the
            commanded generalized force (6+n).  None: zero input (or the config's open loop).
        config: integration settings; default the system config's ``simulation`` section.

    Raises:
        ConfigError: non-positive dt or rates, a control or record period that is not an
            integer multiple of dt, an unknown integrator.
    """

    def __init__(self, system: System, controller: Controller | None = None,
                 config: SimulationConfig | None = None) -> None:
        self.system = system
        self.config = config or system.config.simulation
        cfg = self.config
        source = config_label(system.config)
        for key, value, ok in (("dt", cfg.dt, cfg.dt > 0),
                               ("duration", cfg.duration, cfg.duration >= 0),
                               ("control_rate_hz", cfg.control_rate_hz, cfg.control_rate_hz > 0),
                               ("record_rate_hz", cfg.record_rate_hz, cfg.record_rate_hz > 0),
                               ("divergence_speed", cfg.divergence_speed,
                                cfg.divergence_speed > 0)):
            if not (ok and math.isfinite(value)):
                raise ConfigError(f"{source}: simulation.{key} = {value}; expected a finite "
                                  f"number {'>= 0' if key == 'duration' else '> 0'}.")
        if controller is None and system.config.open_loop is not None:
            controller = OpenLoop(system.config.open_loop, system)
        if controller is not None and not isinstance(controller, Controller):
            raise TypeError(f"controller {controller!r} is not a "
                            "uvms_pin.sim.measurement.Controller: "
                            "subclass it and implement reset(state, period) and __call__.")
        self.controller = controller
        self.control_every = steps_per_period("control_rate_hz", cfg.control_rate_hz, cfg.dt,
                                              source)
        self.record_every = steps_per_period("record_rate_hz", cfg.record_rate_hz, cfg.dt,
                                             source)
        #: the control period T handed to the controller [s]
        self.control_period = self.control_every * cfg.dt
        records_telemetry = (controller is not None
                             and type(controller).telemetry is not Controller.telemetry)
        if records_telemetry and self.record_every % self.control_every:
            raise ConfigError(
                f"{source}: simulation.record_rate_hz: {cfg.record_rate_hz:g} Hz records "
                f"between the control instants ({cfg.control_rate_hz:g} Hz), where the "
                "controller's telemetry is not computed; expected a record period that is a "
                "multiple of the control period.")
        integrator_class(cfg.integrator)

    def start(self, initial_state: State | None = None, duration: float | None = None) -> Run:
        """A new run from ``initial_state`` (default the config's), with fresh run data."""
        return Run(self, initial_state or self.system.initial_state(),
                   self.config.duration if duration is None else duration)

    def run(self, initial_state: State | None = None, duration: float | None = None,
            progress: bool = False) -> Result:
        """Simulate and return a :class:`Result`.

        Raises:
            SimulationDiverged: NaN, Inf or |zeta| beyond ``divergence_speed``; names the
                time and the dof.
        """
        run = self.start(initial_state, duration)
        bar = _progress(run.n_steps, progress)
        while not run.done:
            run.advance(1000)
            if bar is not None:
                bar.update(min(1000, run.n_steps - bar.n))
        if bar is not None:
            bar.close()
        return run.result()


#: the runtime instability check: |zeta| growing GROWTH_FACTOR times within GROWTH_WINDOW
#: steps, sampled every GROWTH_EVERY steps
GROWTH_FACTOR, GROWTH_WINDOW, GROWTH_EVERY = 100.0, 100, 10


class Run:
    """One run in progress: its :class:`RunData`, its clock and its records.

    At each instant t_k = k dt: the outputs at (q_k, zeta_k); the force sensor if a sample
    is due; the controller at control instants; a record at record instants; then one
    integration step to t_{k+1}.
    """

    def __init__(self, simulator: Simulator, state: State, duration: float) -> None:
        self.simulator = simulator
        system, cfg = simulator.system, simulator.config
        self.system, self.config = system, cfg
        self.controller = simulator.controller
        self.n_steps, self.n_records = run_size(system, cfg, simulator.record_every, duration)
        check_contact_stability(system, state, cfg.dt)
        self.data = data = RunData.create(system, cfg)
        self.dt = cfg.dt
        self.duration = duration
        self.control_every, self.record_every = simulator.control_every, simulator.record_every
        self.k = 0
        self.done = False
        self._speed2_history: list[float] = []   # peak |zeta|^2 of each block of steps
        self._block_peak = 0.0
        self.q, self.v = state.q_pin.copy(), state.v.copy()
        self.tau_command = np.zeros(system.nv)
        # the records' layout: uvms_pin.sim.recorder.RUN_CHANNELS, read in one call per record
        layout = run_channels(system)
        self.channels = Channels({c.name: shape for c, shape in layout}, self.n_records)
        self._samples = source_reader([c for c, _ in layout])
        if ("thruster_command" in self.channels.names) != (data.actuators.bank is not None):
            raise RuntimeError("uvms_pin.sim.recorder.RUN_CHANNELS disagrees with the actuators "
                               "on whether the thrusters have models.")
        self.times = np.zeros(self.n_records)
        self.telemetry: TelemetryChannels | None = None
        self.k_record = 0
        self._forces_flat = data.probe.contact.forces.reshape(-1)
        # the arm's drives report a locked joint when the faults are known (ideal, detected)
        self._reports_locks = system.config.system.actuators.fault_knowledge != "none"
        if self.controller is not None:
            self.controller.reset(state, simulator.control_period)
        self.wall_time = 0.0
        self.saturated_steps = 0   # steps over which the thrust command was scaled down
        # warn once when the vehicle is fully out of the water, checked at every instant
        # (a scalar test first: a depth against out_height), the start included
        self._surface = FreeSurface(system.model, system.hydro)
        self._surface_iz = self._surface.iq + 2
        self._out_height = self._surface.out_height
        self._out_warned = False
        if self.q[self._surface_iz] <= self._out_height:
            self._warn_out_of_water(self.q, 0.0, start=True)

    def advance(self, n_steps: int = 1) -> None:
        """Up to ``n_steps`` instants (each ends with a step, the last one with none)."""
        wall = time.perf_counter()
        for _ in range(n_steps):
            if self.done:
                break
            self._instant()
        self.wall_time += time.perf_counter() - wall

    def _instant(self) -> None:
        data, k, dt = self.data, self.k, self.dt
        t = k * dt
        if data.contact_state.moves:
            data.contact_state.set_time(t)
        if data.actuators.has_faults:
            data.actuators.set_time(t)
        if data.locks and data.locks.update(t):
            if data.locks.dofs:        # a lock engages: its joint stops (an impulse)
                self.v = data.integrator.dynamics.stop_locked(self.q, self.v)
            data.integrator.restart()
        q, v = self.q, self.v
        control = k % self.control_every == 0
        record = k % self.record_every == 0 and self.k_record < self.n_records
        sensor = data.force_sensor
        sample = sensor.due(t)
        if control or record or sample:
            data.probe.evaluate(q, v)
        if sample:
            sensor.update(t, data.probe.f_total)
        if control:
            if self.controller is not None:
                out = self.controller(self._measure(t, q, v))
                # the usual case tested here; anything else converted or refused by
                # uvms_pin.sim.contract (None, strings, a wrong shape, NaN, too large)
                if not (type(out) is np.ndarray and out.dtype == np.float64
                        and out.shape == (self.system.nv,) and math.isfinite(float(out @ out))):
                    out = controller_output(self.controller, out, self.system.nv, t)
                self.tau_command = out
            data.actuators.set_command(self.tau_command)
        if record:
            self._record(t)
        if not self._out_warned and q[self._surface_iz] <= self._out_height:
            self._warn_out_of_water(q, t)
        if k == self.n_steps:
            self.done = True
            return
        if data.actuators.saturated:
            self.saturated_steps += 1
        self.q, self.v = data.integrator.step(q, v, dt)
        data.actuators.step(dt)
        if data.current.time_varying:
            data.current.step(dt)
        self.k = k + 1
        self._check(self.v, t + dt)

    def _warn_out_of_water(self, q: np.ndarray, t: float, start: bool = False) -> None:
        """Warn once, at the first instant (the start included) at which every body fixed
        to the vehicle is fully above z = 0."""
        if not self._surface.vehicle_out_of_water(q):
            return
        self._out_warned = True
        on = self.system.hydro.free_surface
        what = ("it has no buoyancy, added mass or damping there (free surface on)" if on else
                "system.hydrodynamics.free_surface is off, so it keeps its full buoyancy, "
                "added mass and damping in the air")
        when = (f"starts out of the water (fully above the sea surface z = 0, NED) at z = "
                f"{q[self._surface_iz]:.3f} m; {what}. Check initial_state.position (z is "
                "the depth, positive down)" if start else
                f"is out of the water (fully above the sea surface z = 0, NED) at t = "
                f"{t:.4f} s, at z = {q[self._surface_iz]:.3f} m; {what}")
        warnings.warn(f"{config_label(self.system.config)}: the vehicle {when}.", UserWarning,
                      stacklevel=3)

    def _measure(self, t: float, q: np.ndarray, v: np.ndarray) -> Measurement:
        data = self.data
        sensor = data.state_sensor
        state_valid = (True, True, True)
        if sensor.noisy or sensor.has_faults:
            eta, joints = kin.pin_q_to_paper(q)
            eta_q, v_meas = sensor.measure(np.concatenate([eta, joints]), v)
            if sensor.has_faults:
                eta_q, v_meas, state_valid = sensor.faulty(t, eta_q, v_meas)
            q_meas = kin.paper_to_pin_q(eta_q[:6], eta_q[6:])
        else:
            q_meas, v_meas = q.copy(), v.copy()
        force, valid = data.force_sensor.at_control(t)
        locked = data.locks.joints if self._reports_locks else ()
        return Measurement(t, q_meas, v_meas, force, valid, *state_valid, locked)

    def _record(self, t: float) -> None:
        k_rec = self.k_record
        self.times[k_rec] = t
        if self.data.fault_timeline:
            self.data.fault_timeline.update(t)
        self.channels.write(k_rec, self._samples(self))
        if self.controller is not None:
            signals = self.controller.telemetry()
            if self.telemetry is None:           # the first record fixes the channels
                signals = check_telemetry(self.controller, signals, t)
            try:
                if signals:
                    if self.telemetry is None:
                        self._check_telemetry_bytes(signals)
                        self.telemetry = TelemetryChannels(signals, self.n_records)
                    self.telemetry.record(k_rec, signals)
            except (TypeError, ValueError, AttributeError) as exc:  # no longer numbers
                raise telemetry_error(self.controller, signals, t) from exc
        self.k_record = k_rec + 1

    def _check_telemetry_bytes(self, signals) -> None:
        """The size guard once the first record fixes the telemetry's channels."""
        width = sum(int(np.size(value)) for value in signals.values())
        n = self.n_records
        check_record_bytes(self.system, self.simulator.config, self.duration, n,
                           record_bytes(self.system, n) + n * width * 8,
                           " with the controller's telemetry")

    def _check(self, v: np.ndarray, t: float) -> None:
        limit = self.config.divergence_speed
        speed2 = float(v @ v)
        if speed2 > self._block_peak:
            self._block_peak = speed2
        if self.k % GROWTH_EVERY == 0:
            self._check_growth(self._block_peak, t)
            self._block_peak = 0.0
        if speed2 <= limit * limit:  # then every |v_i| <= limit; False for NaN too
            return
        if np.abs(v).max() <= limit:  # q is finite when v is
            return
        bad = ~np.isfinite(v) | (np.abs(v) > limit)
        if np.any(bad):
            dof = int(np.flatnonzero(bad)[0])
            raise SimulationDiverged(
                f"simulation diverged at t = {t:.4f} s: zeta[{dof}] = "
                f"{v[dof] if dof >= 0 else float('nan')} (limit {limit}). Reduce "
                "simulation.dt, use integrator: rk4, or soften the contact stiffness.", t, dof)
        raise SimulationDiverged(f"simulation diverged at t = {t:.4f} s: non-finite "
                                 "configuration.", t, -1)

    def _check_growth(self, speed2: float, t: float) -> None:
        """A numerical instability (a too stiff contact, a too large step) kicks |zeta| up by
        orders of magnitude within a few steps: refuse a peak |zeta| of GROWTH_EVERY steps
        that exceeds GROWTH_FACTOR times the one of up to GROWTH_WINDOW steps before (taken
        as at least 0.1 m/s), long before the divergence speed.  A UVMS in water does not
        gain a hundredfold speed, to above 10 m/s, within half a second."""
        history = self._speed2_history
        history.append(speed2)
        if len(history) > GROWTH_WINDOW // GROWTH_EVERY:
            history.pop(0)
        earlier = max(history[0], 0.01)
        if speed2 > GROWTH_FACTOR ** 2 * earlier:
            raise SimulationDiverged(
                f"{config_label(self.system.config)}: simulation unstable at t = {t:.4f} s: |zeta| "
                f"jumped from {math.sqrt(history[0]):.3g} to {math.sqrt(speed2):.3g} within "
                f"{len(history) * GROWTH_EVERY * self.dt:g} s. Reduce simulation.dt or soften "
                "the contact stiffness; or the closed loop itself is unstable (gains too high "
                "for the control period, a sensor's delay fault).", t, -1)

    def result(self) -> Result:
        """The records so far as a :class:`Result`."""
        n = self.k_record
        arrays = {"t": self.times[:n].copy(), **self.channels.arrays(n)}
        telemetry = {} if self.telemetry is None else self.telemetry.arrays(n)
        return result_from_records(
            self.system, self.config, self.simulator.control_period, arrays, telemetry, n,
            self.wall_time, self.duration, self.saturated_steps * self.dt,
            self.saturated_steps / max(self.k, 1), self.data.actuators)


def _progress(total: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="step", mininterval=0.5, leave=False)


def simulate(system: System, controller: Controller | None = None, **kwargs) -> Result:
    """Convenience: ``Simulator(system, controller).run(**kwargs)``."""
    return Simulator(system, controller).run(**kwargs)
