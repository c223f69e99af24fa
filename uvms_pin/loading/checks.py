"""Value checks that need no model: signs, units, NED habits, rates, goals, the primary
task's one target (docs/errors.md)."""

from __future__ import annotations

import math
from typing import Any

from ..config.fault_schema import FAULT_KINDS, NAMED, STATE_SENSORS
from ..config.goal_schema import check_goals
from ..config.schema import (
    Config,
    ControlConfig,
    InitialStateConfig,
    PartConfig,
    SimulationConfig,
    SystemConfig,
)
from ..errors import ConfigError, close_matches


# ----------------------------------------------------------------------------- values
def _bad(source: str, key: str, value: Any, expected: str) -> ConfigError:
    return ConfigError(f"{source}: key '{key}' is {value!r}; expected {expected}.")


def _fmt(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def check_config(cfg: Config, source: str) -> None:
    """Value checks that need no model: signs, units, NED habits, rates.

    Raises:
        ConfigError: naming ``source``, the key path, the value and what was expected.
        SingularityError: ``initial_state.attitude_deg`` pitch at +-90 deg.
    """
    _check_system(cfg.system, source)
    _check_initial_state(cfg.initial_state, source)
    _check_simulation(cfg.simulation, source)
    _check_faults(cfg, source)
    if cfg.control is not None:
        _check_control(cfg.control, cfg.system, source)
    mission = cfg.control.mission if cfg.control is not None else None
    check_goals(cfg.goals, mission.force if mission is not None else None,
                _tracks_end_effector(cfg), source)


def _tracks_end_effector(cfg: Config) -> bool:
    """Whether a run records x_ee_ref, the end-effector reference a tracking goal judges:
    a control section whose primary task is not on another frame (a first level that is
    no position task at all is the control loop's error, not this one's)."""
    if cfg.control is None or not cfg.control.ik.levels:
        return cfg.control is not None
    first = cfg.control.ik.levels[0]
    frame = first.params.get("frame")
    return not (first.task == "vehicle_position" or (
        first.task == "frame_position" and frame not in (None, cfg.system.end_effector)))


def _differs(a: Any, b: Any) -> bool:
    """Whether two position vectors from a config differ (or cannot be compared)."""
    try:
        return any(abs(float(x) - float(y)) > 1e-12 for x, y in zip(a, b, strict=True))
    except (TypeError, ValueError):
        return True


def _check_angle_rad(source: str, key: str, value: float) -> None:
    if abs(value) > 2 * math.pi:
        raise _bad(source, key, value, f"an angle in radians, |value| <= 2 pi; {value:g} rad "
                   f"is {value / (2 * math.pi):.3g} turns. Degrees? {value:g} deg = "
                   f"{math.radians(value):.4g} rad")


def _check_part(part: PartConfig | None, key: str, source: str) -> None:
    if part is None:
        return
    for joint, angle in part.locked_joints.items():
        _check_angle_rad(source, f"{key}.locked_joints.{joint}", angle)
    for joint, value in part.armature.items():
        if not value >= 0.0:
            raise _bad(source, f"{key}.armature.{joint}", value,
                       "a reflected rotor inertia >= 0 kg m^2")


def _check_system(system: SystemConfig, source: str) -> None:
    _check_part(system.vehicle, "system.vehicle", source)
    _check_part(system.arm, "system.arm", source)
    g = system.gravity
    if g < 0:
        raise _bad(source, "system.gravity", g, "+9.81 m/s^2: NED's z axis points down, so "
                   "gravity is positive along z (a negative value is the ROS z-up habit and "
                   "makes the robot fall up)")
    if g > 100.0:
        raise _bad(source, "system.gravity", g, "m/s^2, about 9.81 on Earth (cm/s^2 or a "
                   "typo?)")
    rho = system.hydrodynamics.fluid_density
    if rho <= 0:
        raise _bad(source, "system.hydrodynamics.fluid_density", rho,
                   "a density > 0 in kg/m^3 (water: ~1000-1030)")
    if rho < 100.0:
        raise _bad(source, "system.hydrodynamics.fluid_density", rho,
                   f"kg/m^3 (water: ~1000-1030); this looks like g/cm^3: {rho:g} g/cm^3 = "
                   f"{rho * 1000:g} kg/m^3")
    if rho > 2.0e4:
        raise _bad(source, "system.hydrodynamics.fluid_density", rho,
                   "kg/m^3 (water: ~1000-1030); no liquid is denser than ~20000 kg/m^3")
    gm = system.current.gauss_markov
    if gm is not None:
        key = "system.current.gauss_markov"
        for name in ("mu", "sigma", "min_speed", "max_speed"):
            if getattr(gm, name) < 0:
                raise _bad(source, f"{key}.{name}", getattr(gm, name), ">= 0")
        if gm.min_speed > gm.max_speed:
            raise _bad(source, f"{key}.min_speed", gm.min_speed,
                       f"<= {key}.max_speed = {gm.max_speed}")
    names = [p.name for p in system.contacts]
    for i, plane in enumerate(system.contacts):
        key = f"system.contacts[{i}]"
        if plane.name in names[:i]:
            raise _bad(source, f"{key}.name", plane.name, "a name no other plane has")
        if not any(plane.normal):
            raise _bad(source, f"{key}.normal", _fmt(plane.normal),
                       "a non-zero vector (it points into the environment)")
        if plane.stiffness <= 0:
            raise _bad(source, f"{key}.stiffness", plane.stiffness, "k > 0 N/m")
        if plane.damping < 0:
            raise _bad(source, f"{key}.damping", plane.damping, ">= 0 N s/m")
        if plane.move_time is not None and plane.move_time < 0:
            raise _bad(source, f"{key}.move_time", plane.move_time,
                       "a time >= 0 s (or null for a plane that never moves)")
    ballast_names = [b.name for b in system.ballast]
    for i, weight in enumerate(system.ballast):
        key = f"system.ballast[{i}]"
        if not weight.name.strip() or weight.name in ballast_names[:i]:
            raise _bad(source, f"{key}.name", weight.name,
                       "a link name no other ballast weight has")
        if weight.mass <= 0:
            raise _bad(source, f"{key}.mass", weight.mass, "a mass > 0 kg (in air); a "
                       "buoyant item (foam, a float) is a positive mass with a volume larger "
                       "than mass / rho, e.g. {mass: 4.0, volume: 0.01}: foam of 400 kg/m^3 "
                       "that lifts (rho V - m) g = 61 N in sea water")
        if weight.volume is not None and weight.volume < 0:
            raise _bad(source, f"{key}.volume", weight.volume, "a displaced volume >= 0 "
                       "m^3 (0: a point mass; null: lead, mass / 11340 kg/m^3)")
    act = system.actuators
    thr_names = [t.name for t in act.thrusters]
    for i, t in enumerate(act.thrusters):
        key = f"system.actuators.thrusters[{i}]"
        if t.name in thr_names[:i]:
            raise _bad(source, f"{key}.name", t.name, "a name no other thruster has")
        if t.max_thrust <= 0:
            raise _bad(source, f"{key}.max_thrust", t.max_thrust, "a thrust limit > 0 N")
        if t.max_reverse_thrust is not None and t.max_reverse_thrust <= 0:
            raise _bad(source, f"{key}.max_reverse_thrust", t.max_reverse_thrust,
                       "a reverse thrust limit > 0 N (or null: the same as max_thrust)")
        if t.time_constant < 0:
            raise _bad(source, f"{key}.time_constant", t.time_constant,
                       "a lag >= 0 s (0: no lag)")
        if t.model != "ideal":
            from ..physics.thruster_models import model_from_config

            try:
                model_from_config(t)
            except ValueError as exc:
                raise _bad(source, f"{key}.model", t.model, f"a thruster model its other "
                           f"keys suit ({exc})") from None
    if act.thrusters:
        # directions and positions bounded, B of rank 6 and well conditioned
        from ..physics.actuators import check_allocation

        check_allocation(act.thrusters, source)
    if act.joint_torque_limit is not None and act.joint_torque_limit <= 0:
        raise _bad(source, "system.actuators.joint_torque_limit", act.joint_torque_limit,
                   "a limit > 0 N m (or null for none)")
    if act.fault_knowledge == "detected":
        _check_detection(act, source)
    force = system.sensors.force
    key = "system.sensors.force"
    if force.rate_hz <= 0:
        raise _bad(source, f"{key}.rate_hz", force.rate_hz, "a rate > 0 Hz")
    if force.noise_std < 0:
        raise _bad(source, f"{key}.noise_std", force.noise_std, "a standard deviation >= 0 N "
                   "(0: no noise)")
    if force.cutoff_hz is not None and force.cutoff_hz <= 0:
        raise _bad(source, f"{key}.cutoff_hz", force.cutoff_hz,
                   "a cut-off frequency > 0 Hz, or null for no filter")
    state = system.sensors.state
    for name in ("position_noise_std", "attitude_noise_std", "velocity_noise_std",
                 "joint_noise_std", "joint_rate_noise_std"):
        value = getattr(state, name)
        if value < 0:
            raise _bad(source, f"system.sensors.state.{name}", value,
                       "a standard deviation >= 0 (0: no noise)")
    for name in ("attitude_noise_std", "joint_noise_std"):
        _check_angle_rad(source, f"system.sensors.state.{name}", getattr(state, name))


def _check_initial_state(init: InitialStateConfig, source: str) -> None:
    pitch = init.attitude_deg[1]
    if abs(math.cos(math.radians(pitch))) < 1e-6:
        from ..errors import SingularityError

        raise SingularityError(f"{source}: key 'initial_state.attitude_deg' has pitch "
                               f"theta = {pitch:g} deg: the ZYX Euler angles (eq. 2) are "
                               "singular at +-90 deg (J_k,o is not invertible); expected "
                               "|pitch| < 90 deg.")


def _check_simulation(sim: SimulationConfig, source: str) -> None:
    key = "simulation"
    if sim.duration <= 0:
        raise _bad(source, f"{key}.duration", sim.duration, "a duration > 0 s")
    if sim.dt <= 0:
        raise _bad(source, f"{key}.dt", sim.dt, "a physics step > 0 s (e.g. 0.005)")
    if sim.dt > sim.duration:
        raise _bad(source, f"{key}.dt", sim.dt, f"a step <= simulation.duration = "
                   f"{sim.duration:g} s")
    for name in ("control_rate_hz", "record_rate_hz"):
        rate = getattr(sim, name)
        if rate <= 0:
            raise _bad(source, f"{key}.{name}", rate, "a rate > 0 Hz")
    if sim.divergence_speed <= 0:
        raise _bad(source, f"{key}.divergence_speed", sim.divergence_speed,
                   "a speed > 0 m/s beyond which the run is reported as diverged")


def _check_control(control: ControlConfig, system: SystemConfig, source: str) -> None:
    mission = control.mission
    if mission.approach_velocity < 0:
        raise _bad(source, "control.mission.approach_velocity", mission.approach_velocity,
                   "a speed >= 0 m/s along f_d (eq. 31); the direction comes from "
                   "control.mission.force")
    f_norm = math.sqrt(sum(f * f for f in mission.force))
    thrusters = system.actuators.thrusters
    if thrusters:
        total = sum(t.max_thrust for t in thrusters)
        if f_norm > total:
            raise _bad(source, "control.mission.force", _fmt(mission.force),
                       f"|f_d| <= {total:g} N, the sum of the thrusters' max_thrust: "
                       f"|f_d| = {f_norm:.4g} N cannot be produced by the actuators")
    ik = control.ik
    if ik.levels:
        level_target = ik.levels[0].params.get("target")
        if mission.position is None and level_target is None:
            raise _bad(source, "control.mission.position", None, "x_d, the primary task's "
                       "target [m] (or a 'target' in control.ik.levels[0].params)")
        if (mission.position is not None and level_target is not None
                and _differs(level_target, mission.position)):
            raise ConfigError(
                f"{source}: control.ik.levels[0].params.target is {_fmt(level_target)} and "
                f"control.mission.position is {_fmt(mission.position)}: two targets for "
                "the primary task (a mission position may come from an 'extends:' base). "
                "The loop uses control.mission.position when it is set; give one of the "
                "two, or write 'position: null' under control.mission to use the level's.")
    if ik.weights is not None:
        for i, w in enumerate(ik.weights):
            if w <= 0:
                raise _bad(source, f"control.ik.weights[{i}]", w,
                           "a weight > 0 (W is a positive diagonal)")
    for name in ("damping", "damping_max"):
        if getattr(ik, name) < 0:
            raise _bad(source, f"control.ik.{name}", getattr(ik, name), ">= 0")
    if not ik.levels:
        raise _bad(source, "control.ik.levels", [], "at least one level (the end-effector "
                   "position task first)")


def _check_faults(cfg: Config, source: str) -> None:
    """Each fault is a kind its component has, names a thruster the config has (a
    thruster's), starts within the run, ends after it starts, and carries a factor (an
    efficiency's, 0 to 1) or a value (a bias's) exactly when its kind takes one."""
    thrusters = [t.name for t in cfg.system.actuators.thrusters]
    planes = [p.name for p in cfg.system.contacts]
    for i, fault in enumerate(cfg.faults):
        key = f"faults[{i}]"
        kinds = FAULT_KINDS[fault.component]
        if fault.kind not in kinds:
            raise _bad(source, f"{key}.kind", fault.kind, f"a fault of a {fault.component}: "
                       f"one of {list(kinds)}")
        if fault.component == "joint":
            if not fault.name:
                raise _bad(source, f"{key}.name", fault.name, "the name of one of the "
                           "model's joints")
        elif fault.component in NAMED:
            names, where = ((thrusters, "system.actuators.thrusters") if fault.component ==
                            "thruster" else (planes, "system.contacts"))
            if fault.name not in names:
                raise ConfigError(
                    f"{source}: key '{key}.name' is {fault.name!r}, which is not a "
                    f"{fault.component.replace('_', ' ')} of this config."
                    f"{close_matches(str(fault.name), names)} Expected one of {where}' "
                    f"names: {names or 'none (the list is empty)'}.")
        elif fault.name is not None:
            raise _bad(source, f"{key}.name", fault.name, f"no name: the {fault.component} "
                       "is the only one")
        if not (math.isfinite(fault.start) and 0.0 <= fault.start <= cfg.simulation.duration):
            raise _bad(source, f"{key}.start", fault.start, "a time in the run: 0 to "
                       f"simulation.duration = {cfg.simulation.duration:g} s")
        if fault.end is not None and not fault.end > fault.start:
            raise _bad(source, f"{key}.end", fault.end, f"a time after its start "
                       f"({fault.start:g} s), or null (to the run's end)")
        if fault.kind == "efficiency":
            if fault.factor is None or not 0.0 <= fault.factor <= 1.0:
                raise _bad(source, f"{key}.factor", fault.factor, "the fraction of its thrust "
                           "the thruster still delivers, from 0 to 1")
        elif fault.factor is not None:
            raise _bad(source, f"{key}.factor", fault.factor, f"no factor: only an "
                       f"'efficiency' fault has one (this one is '{fault.kind}')")
        what = _VALUE_OF.get(fault.kind)
        if what is not None:
            size = 3 if fault.component in ("force_sensor", "current", "contact_plane") else (
                6 if fault.component == "vehicle_pose" else None)   # else: the model's size
            if fault.component in STATE_SENSORS:
                what = f"the {fault.component.replace('_', ' ')} sensor's bias"
            if fault.value is None or not all(math.isfinite(v) for v in fault.value) or (
                    size is not None and len(fault.value) != size):
                raise _bad(source, f"{key}.value", fault.value, f"{what}: " + (
                    "one finite number per entry of the signal" if size is None else
                    "6 finite numbers (x y z [m], roll pitch yaw [rad])" if size == 6 else
                    "3 finite numbers, inertial axes"))
        elif fault.value is not None:
            raise _bad(source, f"{key}.value", _fmt(fault.value), f"no value: only a "
                       f"{', '.join(map(repr, _VALUE_OF))} fault has one (this one is "
                       f"'{fault.kind}')")
        if fault.kind == "torque_limited":
            if fault.limit is None or not (math.isfinite(fault.limit) and fault.limit > 0):
                raise _bad(source, f"{key}.limit", fault.limit, "the joint's new torque "
                           "limit, > 0 N m")
        elif fault.limit is not None:
            raise _bad(source, f"{key}.limit", fault.limit, "no limit: only a "
                       "'torque_limited' fault has one")
        _check_sensor_fault_keys(fault, key, source)
        if fault.kind == "gust":
            if not (math.isfinite(fault.ramp_s) and fault.ramp_s >= 0.0):
                raise _bad(source, f"{key}.ramp_s", fault.ramp_s, "the gust's rise time "
                           ">= 0 s (0: a step)")
        elif fault.ramp_s != 0.0:
            raise _bad(source, f"{key}.ramp_s", fault.ramp_s, "no ramp: only a 'gust' has one")


def _check_detection(act, source: str) -> None:
    """``fault_knowledge: detected`` compares each thruster's current with its model's: every
    thruster needs a model that gives its current, and the detector positive settings."""
    key = "system.actuators.fault_knowledge"
    if not act.thrusters:
        raise _bad(source, key, "detected", "'none' or 'ideal': the detector watches the "
                   "thrusters' currents, and system.actuators.thrusters is empty")
    for t in act.thrusters:
        if t.model != "t200":
            raise _bad(source, key, "detected", f"thrusters whose model gives the current "
                       f"they draw (model: t200): thruster {t.name!r} has model {t.model!r}; "
                       "or fault_knowledge: ideal or none")
    det = act.fault_detection
    for name in ("current_tolerance_a", "relative_tolerance", "delay_s"):
        value = getattr(det, name)
        if not (math.isfinite(value) and value >= 0.0) or (name == "current_tolerance_a"
                                                            and value == 0.0):
            raise _bad(source, f"system.actuators.fault_detection.{name}", value,
                       "a finite number > 0 A" if name == "current_tolerance_a" else
                       "a finite number >= 0")


#: the faults that carry a value, and what it is
_VALUE_OF = {"bias": "the bias [N]", "gust": "the gust's velocity [m/s]",
             "moved": "the plane's shift [m]"}


def _check_sensor_fault_keys(fault, key: str, source: str) -> None:
    """``rate_hz`` and ``size`` exactly for spikes (both > 0), ``periods`` for a delay."""
    for name, kind in (("rate_hz", "spikes"), ("size", "spikes"), ("periods", "delay")):
        value = getattr(fault, name)
        if fault.kind != kind:
            if value is not None:
                raise _bad(source, f"{key}.{name}", value, f"no {name}: only a '{kind}' "
                           f"fault has one (this one is '{fault.kind}')")
        elif name == "periods":
            if value is None or value < 1:
                raise _bad(source, f"{key}.periods", value, "the delay in whole control "
                           "periods, >= 1")
        elif value is None or not (math.isfinite(value) and value > 0):
            raise _bad(source, f"{key}.{name}", value, "a number > 0 ("
                       + ("spikes a second" if name == "rate_hz" else "N a spike") + ")")
