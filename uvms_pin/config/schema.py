"""The config schema: frozen dataclasses, one per section (``uvms-pin`` YAML files).

Every dataclass is frozen; defaults are documented next to the field.  Angles in keys
ending in ``_deg`` are in degrees; everything else is SI.  This module reads nothing and
checks nothing: :mod:`.convert` builds it from a mapping, :mod:`.checks` checks values.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass

from .fault_schema import FaultConfig
from .goal_schema import GoalsConfig

_EMPTY: Mapping = types.MappingProxyType({})
#: metadata of a field the loader sets, which a file may not (not listed as a known key)
_LOADER_FIELD: Mapping = types.MappingProxyType({"set_by_loader": True})


@dataclass(frozen=True)
class PartConfig:
    """A URDF part: the vehicle, or an arm mounted on it
    (see :class:`uvms_pin.model.composition.PartSpec`)."""

    urdf: str                                    # path (relative to the config) or package://
    convention: typing.Literal["ned", "ros"] = "ned"  # ros: x fwd, y left, z up -> R_x(pi)
    parent_link: str | None = None               # arm only: link it is mounted on; default
                                                 # base_ned, the vehicle's NED body frame
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)      # [m] mount position in parent
    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [deg] mount orientation
    prefix: str = ""                             # prepended to the part's link/joint names
    # joint name (as in the part's URDF) -> angle [rad]; the joint is made fixed there
    locked_joints: Mapping[str, float] = dataclasses.field(default_factory=lambda: _EMPTY)
    # joint name (as in the part's URDF) -> armature [kg m^2]: the motor rotor's inertia
    # reflected through the gearbox (r^2 J_rotor), added to M(q)'s diagonal by Pinocchio
    armature: Mapping[str, float] = dataclasses.field(default_factory=lambda: _EMPTY)


@dataclass(frozen=True)
class FossenBlock:
    """A UVMS Simulator-style ``fossen`` block, read as it is (Fossen signs: X_u < 0)."""

    volume: float | None = None
    center_of_buoyancy: tuple[float, float, float] | None = None
    added_mass: tuple[float, ...] | None = None          # 36 numbers (6x6), positive
    linear_damping: tuple[float, ...] | None = None      # 6 (diagonal) or 36, <= 0
    quadratic_damping: tuple[float, ...] | None = None   # 6 (diagonal) or 36, <= 0


@dataclass(frozen=True)
class LinkHydroConfig:
    """Hydrodynamic parameters of one link, link frame.  Positive damping coefficients."""

    volume: float | None = None                          # [m^3]
    center_of_buoyancy: tuple[float, float, float] | None = None  # [m]
    added_mass: tuple[float, ...] | None = None          # 6 (diagonal) or 36 [kg, kg m^2]
    linear_damping: tuple[float, ...] | None = None      # 6 or 36, >= 0 [N s/m, N m s]
    quadratic_damping: tuple[float, ...] | None = None   # 6, >= 0 [N s^2/m^2, N m s^2]
    fossen: FossenBlock | None = None


@dataclass(frozen=True)
class HydroTermsConfig:
    """Switches for each hydrodynamic term (all on by default)."""

    weight: bool = True
    buoyancy: bool = True
    added_mass: bool = True
    added_mass_coriolis: bool = True
    linear_damping: bool = True
    quadratic_damping: bool = True
    current: bool = True


@dataclass(frozen=True)
class HydrodynamicsConfig:
    """Per-body hydrodynamics (see :mod:`uvms_pin.physics.hydrodynamics`)."""

    fluid_density: float = 1025.0                # [kg/m^3], sea water
    estimate_missing: bool = True                # estimate unlisted links from their shapes
    # the sea surface z = 0 (NED): buoyancy, added mass and damping of each body times its
    # submerged fraction (bounding box; docs/physics.md, "Free surface").  Off by default:
    # the paper's configs put the world origin at the vehicle's start, not at the surface.
    free_surface: bool = False
    terms: HydroTermsConfig = HydroTermsConfig()
    links: Mapping[str, LinkHydroConfig] = dataclasses.field(default_factory=lambda: _EMPTY)


@dataclass(frozen=True)
class GaussMarkovConfig:
    """First-order Gauss-Markov speed: s_dot = -mu (s - s_0) + w, w ~ N(0, sigma^2)."""

    mu: float = 0.0                              # [1/s] mean reversion
    sigma: float = 0.0                           # [m/s^1.5] noise intensity
    min_speed: float = 0.0                       # [m/s]
    max_speed: float = 1.0                       # [m/s]


@dataclass(frozen=True)
class CurrentConfig:
    """Ocean current in inertial (NED) axes."""

    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)   # [m/s], constant part
    gauss_markov: GaussMarkovConfig | None = None            # varies the speed in time
    seed: int = 0


@dataclass(frozen=True)
class PlaneConfig:
    """A unilateral, frictionless, compliant plane (eq. 11-12)."""

    name: str
    point: tuple[float, float, float]            # [m] a point of the undeformed plane
    normal: tuple[float, float, float]           # points into the environment
    stiffness: float = 1.0e4                     # k [N/m] (paper: 1e4)
    damping: float = 0.0                         # [N s/m]
    frame: str | None = None                     # contact frame; None -> end effector
    move_time: float | None = None               # [s] when the plane jumps (a step in the
    move_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)  # floor), by this [m]


@dataclass(frozen=True)
class ThrusterConfig:
    """A thruster in the vehicle's body frame."""

    name: str
    position: tuple[float, float, float]         # [m], body frame (NED)
    direction: tuple[float, float, float]        # unit thrust direction, body frame
    max_thrust: float = 500.0                    # [N] along +direction (forward)
    time_constant: float = 0.0                   # [s] first-order lag; 0 = none
    max_reverse_thrust: float | None = None      # [N] along -direction; None -> max_thrust
    # how command becomes thrust (uvms_pin.physics.thruster_models): ideal (thrust as allocated,
    # first-order lag), t200 (Blue Robotics' published table at `voltage`, commanded in PWM
    # or normalised; the limits are the table's, capped by max_thrust / max_reverse_thrust),
    # benzon2022 (von Benzon et al. 2022, Eq. 18-19: polynomial, third-order dynamics)
    model: typing.Literal["ideal", "t200", "benzon2022"] = "ideal"
    voltage: float = 16.0                        # [V] t200 supply, 10-20
    command_unit: typing.Literal["pwm", "normalized"] = "pwm"   # t200: us, or -1..1

    @property
    def reverse_limit(self) -> float:
        """[N] the largest thrust along -direction (``max_reverse_thrust`` or ``max_thrust``)."""
        return self.max_thrust if self.max_reverse_thrust is None else self.max_reverse_thrust


@dataclass(frozen=True)
class FaultDetectionConfig:
    """The thruster fault detector of ``fault_knowledge: detected``
    (:mod:`uvms_pin.physics.fault_detection`): a thruster is declared failed when the current
    it draws differs from the current its model draws for its thrust by more than
    ``current_tolerance_a + relative_tolerance |I_model|`` for ``delay_s`` without a break."""

    current_tolerance_a: float = 0.1             # [A]
    relative_tolerance: float = 0.1              # of the model's current
    delay_s: float = 0.2                         # [s]


@dataclass(frozen=True)
class ActuatorsConfig:
    """Thrusters (tau = B u, eq. 7) and joint torque limits."""

    thrusters: tuple[ThrusterConfig, ...] = ()   # () -> an ideal 6-dof wrench actuator
    allocation: typing.Literal["pseudoinverse", "qp"] = "pseudoinverse"
    joint_torque_limit: float | None = None      # [N m], for every joint
    # what the allocation and the controller know of the faults (a config's faults:):
    # none (it allocates over every thruster), ideal (it knows at once, and allocates over
    # the healthy ones: the pseudoinverse of B with the failed columns removed), detected
    # (a thruster is known to have failed once the detector below declares it)
    fault_knowledge: typing.Literal["none", "ideal", "detected"] = "none"
    fault_detection: FaultDetectionConfig = FaultDetectionConfig()


@dataclass(frozen=True)
class ForceSensorConfig:
    """Wrist force sensor."""

    rate_hz: float = 1000.0                      # sampling rate
    noise_std: float = 0.0                       # [N] white noise per axis
    bias: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [N]
    cutoff_hz: float | None = None               # first-order low-pass; None = none
    seed: int = 1


@dataclass(frozen=True)
class StateSensorConfig:
    """Navigation and joint sensors."""

    position_noise_std: float = 0.0              # [m] on eta_1
    attitude_noise_std: float = 0.0              # [rad] on eta_2
    velocity_noise_std: float = 0.0              # [m/s, rad/s] on nu
    joint_noise_std: float = 0.0                 # [rad] on q
    joint_rate_noise_std: float = 0.0            # [rad/s] on qdot
    seed: int = 2


@dataclass(frozen=True)
class SensorsConfig:
    """Force and state sensors."""

    force: ForceSensorConfig = ForceSensorConfig()
    state: StateSensorConfig = StateSensorConfig()


@dataclass(frozen=True)
class BallastConfig:
    """A trim weight fixed to a link (see :func:`uvms_pin.model.composition.ballast_link`): a solid
    sphere of ``mass`` and ``volume`` centred at ``xyz``; its weight acts there, and its
    buoyancy rho V g too (estimated from the sphere, whatever ``estimate_missing`` says)."""

    name: str                                    # the new link's name (unique)
    mass: float                                  # [kg] in air, > 0
    link: str = "base_ned"                       # link it is fixed to; default the NED body
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [m] in that link's frame
    volume: float | None = None                  # [m^3] displaced; None: lead, mass / 11340;
                                                 # 0: a point mass, no buoyancy


@dataclass(frozen=True)
class SystemConfig:
    """The UVMS: vehicle, optional arm, end-effector frame and environment constants."""

    vehicle: PartConfig
    arm: PartConfig | None = None
    end_effector: str = "end_effector"           # frame name of the tool tip
    gravity: float = 9.81                        # [m/s^2], along +z (NED, down)
    hydrodynamics: HydrodynamicsConfig = HydrodynamicsConfig()
    current: CurrentConfig = CurrentConfig()
    contacts: tuple[PlaneConfig, ...] = ()
    actuators: ActuatorsConfig = ActuatorsConfig()
    sensors: SensorsConfig = SensorsConfig()
    ballast: tuple[BallastConfig, ...] = ()     # trim weights, added to the composed URDF


@dataclass(frozen=True)
class InitialStateConfig:
    """Initial state in paper coordinates (eq. 35 for the case study)."""

    position: tuple[float, float, float] = (0.0, 0.0, 0.0)      # eta_1 [m], NED
    attitude_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)  # eta_2 = phi theta psi [deg]
    joints_deg: tuple[float, ...] = ()                          # q [deg]; () -> zeros


@dataclass(frozen=True)
class SimulationConfig:
    """Integration and rates."""

    duration: float = 10.0                       # [s]
    # [s] physics step: 5 ms with velocity Verlet (second order, one evaluation per step)
    # keeps the end-effector within 0.05 mm of RK4 at 0.1 ms over 10 s of the released UVMS,
    # and within 0.2 mm of RK4 at 0.5 ms in the scheme-2 run (benchmarks/bench_physics.py)
    dt: float = 5.0e-3
    # a name registered in uvms_pin.physics.integrators: semi_implicit_euler, verlet, rk2, rk4
    integrator: str = "verlet"
    control_rate_hz: float = 200.0               # controllers run with zero-order hold
    record_rate_hz: float = 200.0                # samples in the Result
    divergence_speed: float = 100.0              # [m/s, rad/s] |zeta| beyond this diverges


@dataclass(frozen=True)
class OpenLoopConfig:
    """A constant generalized force applied over [start, stop) (an open-loop scenario)."""

    vehicle_wrench: tuple[float, float, float, float, float, float] = (0.0,) * 6  # body [N, N m]
    joint_torques: tuple[float, ...] = ()        # [N m]
    start: float = 0.0                           # [s]
    stop: float = 1.0e9                          # [s]
    compensate_restoring: bool = False           # add the true g(q, R) to hover


@dataclass(frozen=True)
class MissionConfig:
    """The interaction task (Section 4): a position set-point and a desired force."""

    # x_d [m], inertial (NED): the target of control.ik.levels[0]; null: that level's own
    # ``target`` (giving both, different, is an error)
    position: tuple[float, float, float] | None = None
    force: tuple[float, float, float] = (0.0, 0.0, 0.0)  # f_d [N] exerted on the environment
    approach_velocity: float = 0.05              # x_l [m/s] along f_d out of contact (eq. 31)


@dataclass(frozen=True)
class IkLevelConfig:
    """One priority level: a task type and its parameters (``*_deg`` keys in degrees)."""

    task: str
    params: Mapping[str, typing.Any] = dataclasses.field(default_factory=lambda: _EMPTY)


@dataclass(frozen=True)
class IkConfig:
    """Task-priority inverse kinematics (Section 3.3)."""

    levels: tuple[IkLevelConfig, ...]
    solver: str = "daqp-hierarchical"            # default (fastest exact); closed_form, qpsolvers
    weights: tuple[float, ...] | None = None     # W diagonal; None -> the paper's {10 I_6, I_n}
    damping: float = 0.0                         # constant damping of the pseudoinverse
    damping_max: float = 0.05                    # variable damping near singular values
    manipulator_primary: bool = False            # eq. 32: primary task by the arm alone
    allow_fallback: bool = True                  # False: a QP solver failure is an error


@dataclass(frozen=True)
class PluginConfig:
    """A plugin chosen by name, with its parameters."""

    name: str
    params: Mapping[str, typing.Any] = dataclasses.field(default_factory=lambda: _EMPTY)


@dataclass(frozen=True)
class ControlConfig:
    """IK + force scheme + motion controller, run at simulation.control_rate_hz."""

    mission: MissionConfig
    ik: IkConfig
    motion_controller: PluginConfig
    force_scheme: PluginConfig | None = None


@dataclass(frozen=True)
class Config:
    """A whole uvms_pin configuration file."""

    name: str
    system: SystemConfig
    description: str = ""
    initial_state: InitialStateConfig = InitialStateConfig()
    simulation: SimulationConfig = SimulationConfig()
    open_loop: OpenLoopConfig | None = None
    control: ControlConfig | None = None
    # modules or .py files (relative to the file that lists them) imported before the
    # plugin names are read; a base's (extends:) come first (docs/plugins.md)
    plugins: tuple[str, ...] = ()
    goals: GoalsConfig = dataclasses.field(default_factory=GoalsConfig)  # uvms_pin.analysis.goals
    faults: tuple[FaultConfig, ...] = ()        # events during the run (config.fault_schema)
    #: folder against which relative paths were resolved (set by the loader, not a key)
    base_dir: str | None = dataclasses.field(default=None, compare=False,
                                             metadata=_LOADER_FIELD)
    #: the file it was read from, or None for a dict (loader); named in messages
    source_file: str | None = dataclasses.field(default=None, compare=False,
                                                metadata=_LOADER_FIELD)
    #: the mapping it was read from (loader); saved with results
    raw: Mapping | None = dataclasses.field(default=None, compare=False, repr=False,
                                            metadata=_LOADER_FIELD)


def config_label(cfg: Config) -> str:
    """How messages name a config: its file, or ``<dict 'name'>``."""
    return cfg.source_file if cfg.source_file else f"<dict {cfg.name!r}>"
