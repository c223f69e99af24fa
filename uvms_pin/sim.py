"""Simulator: integration on the configuration manifold, controllers with zero-order hold.

The physics runs at ``dt`` with velocity Verlet (second order, one evaluation: the
default), semi-implicit Euler (first order, one), Heun's RK2 (second order, two) or RK4
(fourth order, four), all integrating the configuration with
``pin.integrate`` so that the quaternion stays on the unit sphere.  A controller runs at
its own rate (200 Hz in the paper); its output is held between calls (zero-order hold) and
goes through the actuators (eq. 7).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import pinocchio as pin

from . import kinematics as kin
from .actuators import Actuators
from .config import OpenLoopConfig, SimulationConfig
from .dynamics import Dynamics
from .errors import ConfigError, SimulationDiverged
from .recorder import Channels, TelemetryChannels
from .results import Result
from .sensors import ForceSensor, StateSensor
from .state import State
from .system import System


@dataclass
class Measurement:
    """What a controller sees at a control instant.

    Attributes:
        t: time [s].
        q_pin, v: measured state (Pinocchio coordinates; v is the paper's zeta).
        force: measured contact force f (eq. 11), inertial axes [N].
    """

    t: float
    q_pin: np.ndarray
    v: np.ndarray
    force: np.ndarray


class Controller(Protocol):
    """A controller: ``reset`` once, then called at the control rate."""

    def reset(self, system: System, state: State) -> None: ...

    def __call__(self, measurement: Measurement) -> np.ndarray: ...


class OpenLoop:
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

    def reset(self, system: System, state: State) -> None:
        pass

    def __call__(self, measurement: Measurement) -> np.ndarray:
        on = self.config.start <= measurement.t < self.config.stop
        tau = self.tau if on else self._zero
        if self.config.compensate_restoring:
            state = State(measurement.q_pin, measurement.v, measurement.t)
            tau = tau + self.system.restoring_forces(state)
        return tau


class Simulator:
    """Closed-loop simulation of a :class:`System`.

    Args:
        system: the UVMS.
        controller: called at ``control_rate_hz`` with a :class:`Measurement`; returns the
            commanded generalized force (6+n).  None: zero input (or the config's open loop).
        config: integration settings; default the system config's ``simulation`` section.
        telemetry: optional callable returning name -> 1-D array of controller internals,
            recorded with the state.
    """

    def __init__(self, system: System, controller: Controller | None = None,
                 config: SimulationConfig | None = None,
                 telemetry: Callable[[], dict[str, np.ndarray]] | None = None) -> None:
        self.system = system
        self.config = config or system.config.simulation
        cfg = self.config
        if cfg.dt <= 0 or cfg.duration < 0 or cfg.control_rate_hz <= 0 or cfg.record_rate_hz <= 0:
            raise ConfigError(f"simulation: expected dt > 0, duration >= 0 and rates > 0, got "
                              f"{cfg}.")
        if controller is None and system.config.open_loop is not None:
            controller = OpenLoop(system.config.open_loop, system)
        self.controller = controller
        if telemetry is None and hasattr(controller, "telemetry"):
            telemetry = controller.telemetry
        self.telemetry = telemetry
        self.actuators = Actuators(system.config.system.actuators, system.nv)
        self.force_sensor = ForceSensor(system.config.system.sensors.force)
        self.state_sensor = StateSensor(system.config.system.sensors.state, system.n_joints)
        self.control_every = max(1, round(1.0 / (cfg.control_rate_hz * cfg.dt)))
        # a private Dynamics: controllers may use system.dynamics for their own models
        self.dynamics = Dynamics(system.model, system.hydro, system.contacts)
        self.dynamics.tip_frame = system.end_effector_frame
        self._a: np.ndarray | None = None
        self._still = self._still_water()
        self._a_tau = np.zeros(system.nv)
        self._a_version = -1
        self._dq = np.zeros(system.nv)
        self.record_every = max(1, round(1.0 / (cfg.record_rate_hz * cfg.dt)))

    # ------------------------------------------------------------------ integration
    def _still_water(self) -> bool:
        current = self.system.current
        return not current.time_varying and not np.any(current.velocity)

    def _accel(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        current = None if self._still else self.system.current.velocity
        return self.dynamics.evaluate(q, v, self.actuators.applied, current)

    def _step(self, q: np.ndarray, v: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        model = self.system.model
        if self.config.integrator == "semi_implicit_euler":
            v_next = v + dt * self._accel(q, v)
            return pin.integrate(model, q, v_next * dt), v_next
        if self.config.integrator == "verlet":
            return self._verlet_step(q, v, dt)
        if self.config.integrator == "rk2":
            # Heun's method: Euler predictor, trapezoidal corrector, on the manifold
            a1 = self._accel(q, v).copy()
            v2 = v + dt * a1
            a2 = self._accel(pin.integrate(model, q, dt * v), v2)
            return (pin.integrate(model, q, 0.5 * dt * (v + v2)),
                    v + 0.5 * dt * (a1 + a2))
        # RK4 with stages on the manifold through pin.integrate
        a1 = self._accel(q, v).copy()
        v2 = v + 0.5 * dt * a1
        a2 = self._accel(pin.integrate(model, q, 0.5 * dt * v), v2).copy()
        v3 = v + 0.5 * dt * a2
        a3 = self._accel(pin.integrate(model, q, 0.5 * dt * v2), v3).copy()
        v4 = v + dt * a3
        a4 = self._accel(pin.integrate(model, q, dt * v3), v4).copy()
        q_next = pin.integrate(model, q, dt / 6.0 * (v + 2 * v2 + 2 * v3 + v4))
        return q_next, v + dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)

    def _verlet_step(self, q: np.ndarray, v: np.ndarray,
                     dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Velocity Verlet with a predicted velocity: one evaluation per step, second order.

        q+ = q (+) (v dt + a dt^2 / 2); a+ = f(q+, v + a dt); v+ = v + (a + a+) dt / 2.
        a+ is reused as the next step's a; a change of the applied input since it was
        evaluated is added exactly, M^-1 (tau_new - tau_old), with the stored factor of M.
        """
        model, dyn = self.system.model, self.dynamics
        applied = self.actuators.applied
        version = self.actuators.version
        if self._a is None:
            self._a = self._accel(q, v).copy()
            self._a_tau = applied.copy()
        elif version != self._a_version:
            self._a += pin.cholesky.solve(model, dyn.data, applied - self._a_tau)
            self._a_tau[:] = applied
        a = self._a
        step = self._dq
        np.multiply(a, 0.5 * dt * dt, out=step)
        step += dt * v
        q_next = pin.integrate(model, q, step)
        np.multiply(a, dt, out=step)
        step += v                                   # predicted velocity v + a dt
        a_next = self._accel(q_next, step)
        v_next = a + a_next
        v_next *= 0.5 * dt
        v_next += v
        self._a[:] = a_next
        self._a_tau[:] = applied
        self._a_version = self.actuators.version
        return q_next, v_next

    def _measure(self, t: float, q: np.ndarray, v: np.ndarray) -> Measurement:
        sensor = self.state_sensor
        if sensor.noisy:
            eta, joints = kin.pin_q_to_paper(q)
            eta_q, v_meas = sensor.measure(np.concatenate([eta, joints]), v)
            q_meas = kin.paper_to_pin_q(eta_q[:6], eta_q[6:])
        else:
            q_meas, v_meas = q.copy(), v.copy()
        return Measurement(t, q_meas, v_meas, self.force_sensor.reading.copy())

    # ------------------------------------------------------------------ run
    def run(self, initial_state: State | None = None, duration: float | None = None,
            progress: bool = False) -> Result:
        """Simulate and return a :class:`Result`.

        Raises:
            SimulationDiverged: NaN, Inf or |zeta| beyond ``divergence_speed``; names the
                time and the dof.
        """
        system, cfg = self.system, self.config
        state = initial_state or system.initial_state()
        duration = cfg.duration if duration is None else duration
        dt = cfg.dt
        n_steps = round(duration / dt)
        n_rec = n_steps // self.record_every + 1
        nv, nq, n_planes = system.nv, system.model.nq, system.contacts.n
        system.current.reset()
        self._still = self._still_water()
        system.contacts.set_time(0.0)
        moving_planes = bool(system.contacts.moves)
        varying_current = system.current.time_varying
        self.actuators.reset()
        self.force_sensor.reset()
        self.state_sensor.reset()
        q, v = state.q_pin.copy(), state.v.copy()
        self._a = None
        channels = Channels({
            "q_pin": (nq,), "v": (nv,), "x_ee": (3,), "f_contact": (3,),
            "f_planes": (n_planes, 3), "penetration": (n_planes,), "f_measured": (3,),
            "tau": (nv,), "tau_applied": (nv,), "thrust": (len(self.actuators.names),),
            "current": (3,)}, n_rec)
        times = np.zeros(n_rec)
        telemetry_rec: TelemetryChannels | None = None
        forces_flat = system.contacts.forces.reshape(-1)
        oMf = self.dynamics.data.oMf
        tau_cmd = np.zeros(nv)
        if self.controller is not None:
            self.controller.reset(system, state)
        bar = _progress(n_steps, progress)
        wall = time.perf_counter()
        ee = system.end_effector_frame
        k_rec = 0
        for k in range(n_steps + 1):
            t = k * dt
            # contact forces at the current state (the dynamics evaluation refreshes them)
            if k == 0:
                self._accel(q, v)
            f_total = system.contacts.total_force()
            self.force_sensor.update(t, f_total)
            if k % self.control_every == 0:
                if self.controller is not None:
                    tau_cmd = np.asarray(self.controller(self._measure(t, q, v)), dtype=float)
                    if tau_cmd.shape != (nv,) or not math.isfinite(float(tau_cmd.sum())):
                        raise SimulationDiverged(
                            f"controller returned {tau_cmd!r} at t = {t:.4f} s; expected "
                            f"{nv} finite numbers.", t, -1)
                self.actuators.set_command(tau_cmd)
            if k % self.record_every == 0 and k_rec < n_rec:
                times[k_rec] = t
                channels.write(k_rec, (
                    q, v, oMf[ee].translation, f_total, forces_flat,
                    system.contacts.penetrations, self.force_sensor.reading, tau_cmd,
                    self.actuators.applied, self.actuators.thrust, system.current.velocity))
                if self.telemetry is not None:
                    signals = self.telemetry()
                    if telemetry_rec is None:
                        telemetry_rec = TelemetryChannels(signals, n_rec)
                    telemetry_rec.record(k_rec, signals)
                k_rec += 1
            if k == n_steps:
                break
            if moving_planes:
                system.contacts.set_time(t)
            q, v = self._step(q, v, dt)
            self.actuators.step(dt)
            if varying_current:
                system.current.step(dt)
            self._check(q, v, t + dt)
            if bar is not None and k % 1000 == 0:
                bar.update(min(1000, n_steps - k))
        if bar is not None:
            bar.close()
        wall = time.perf_counter() - wall
        arrays = {"t": times[:k_rec].copy(), **channels.arrays(k_rec)}
        telemetry = {} if telemetry_rec is None else telemetry_rec.arrays(k_rec)
        return self._result(arrays, telemetry, k_rec, wall, duration)

    def _check(self, q: np.ndarray, v: np.ndarray, t: float) -> None:
        limit = self.config.divergence_speed
        if float(v @ v) <= limit * limit:  # then every |v_i| <= limit; False for NaN too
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

    def _result(self, arrays: dict, telemetry: dict, n: int, wall: float,
                duration: float) -> Result:
        system = self.system
        eta = np.zeros((n, 6))
        for i in range(n):
            eta[i] = kin.pin_q_to_paper(arrays["q_pin"][i])[0]
        eta[:, 3:] = np.unwrap(eta[:, 3:], axis=0)
        arrays["eta"] = eta
        arrays["q"] = arrays["q_pin"][:, 7:].copy()
        arrays["nu"] = arrays["v"][:, :6].copy()
        arrays["qdot"] = arrays["v"][:, 6:].copy()
        arrays.update(telemetry)
        meta = {
            "planes": list(system.contacts.names), "thrusters": list(self.actuators.names),
            "joints": list(system.uvms.joint_names), "dt": self.config.dt,
            "integrator": self.config.integrator, "wall_time_s": wall,
            "real_time_factor": duration / wall if wall > 0 else math.inf,
            "name": system.config.name,
            "config_dir": system.config.base_dir,
        }
        return Result(arrays, dict(system.config.raw or {}), meta)


def _progress(total: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="step", mininterval=0.5, leave=False)


def simulate(system: System, controller: Controller | None = None, **kwargs) -> Result:
    """Convenience: ``Simulator(system, controller).run(**kwargs)``."""
    return Simulator(system, controller).run(**kwargs)
