"""Python API rows (issue 15): garbage given to the API is refused with a named culprit."""

from __future__ import annotations

import functools

import numpy as np

import uvms_pin
from uvms_pin.config import SimulationConfig
from uvms_pin.errors import ConfigError, ModelError, StateError
from uvms_pin.physics.state import State
from uvms_pin.sim.simulator import Simulator

from ..conftest import CONFIGS
from .rows import ApiRow


@functools.cache
def _system() -> uvms_pin.System:
    return uvms_pin.load_system(CONFIGS / "paper_case_study.yaml")


def _start():
    return _system().initial_state()


def _q_pin(**changes) -> np.ndarray:
    q = _start().q_pin.copy()
    for index, value in changes.items():
        q[int(index[1:])] = value
    return q


def _stiff(k: float, damping: float = 0.0, dt: float = 5e-3):
    cfg = dict(uvms_pin.load_config(CONFIGS / "paper_scheme2.yaml").raw)
    cfg = {**cfg, "system": {**cfg["system"], "contacts": [
        {"name": "floor", "point": [0.0, 0.0, 1.0], "normal": [0.0, 0.0, 1.0],
         "stiffness": k, "damping": damping}]}}
    system = uvms_pin.load_system(uvms_pin.load_config(cfg, base_dir=CONFIGS))
    return Simulator(system, config=SimulationConfig(dt=dt, duration=0.1)).start()


def _simulate(**settings):
    return Simulator(_system(), config=SimulationConfig(**settings))


def _binary(tmp):
    path = tmp / "binary.yaml"
    path.write_bytes(bytes(range(256)) * 4)
    return path


NV, NQ = 9, 10
ROWS: list[ApiRow] = [
    # --- State: built directly or checked
    ApiRow("state_with_nan_eta", lambda tmp: _system().state([np.nan, 0, 0, 0, 0, 0]),
           StateError, "eta"),
    ApiRow("state_with_inf_joint", lambda tmp: _system().state(np.zeros(6), [0, np.inf, 0]),
           StateError, "q holds a non-finite value"),
    ApiRow("state_with_nan_nu", lambda tmp: _system().state(np.zeros(6), nu=[0, 0, np.nan, 0, 0,
                                                                            0]),
           StateError, "nu"),
    ApiRow("state_with_2d_eta", lambda tmp: _system().state(np.zeros((2, 3))), StateError,
           "eta has shape (2, 3)"),
    ApiRow("state_with_short_eta", lambda tmp: _system().state(np.zeros(5)), StateError,
           "eta has shape (5,)"),
    ApiRow("state_with_text_eta", lambda tmp: _system().state("north"), StateError, "eta"),
    ApiRow("state_with_nan_time", lambda tmp: _system().state(np.zeros(6), t=float("nan")),
           StateError, "time t = nan"),
    ApiRow("state_direct_nan", lambda tmp: State(_q_pin(i0=np.nan), np.zeros(NV)), StateError,
           "q_pin holds a non-finite value at index [0]"),
    ApiRow("state_direct_non_unit_quaternion",
           lambda tmp: State(_q_pin(i6=2.0), np.zeros(NV)), StateError, "unit quaternion"),
    ApiRow("state_direct_zero_quaternion",
           lambda tmp: State(_q_pin(i3=0.0, i4=0.0, i5=0.0, i6=0.0), np.zeros(NV)), StateError,
           "norm 0.000000000"),
    ApiRow("state_direct_lists", lambda tmp: State(list(_start().q_pin), [0.0] * NV),
           StateError, "State.checked"),
    ApiRow("state_direct_wrong_sizes", lambda tmp: State(_start().q_pin, np.zeros(NV + 1)),
           StateError, "expected 1-D vectors of 7+n and 6+n"),
    ApiRow("state_direct_2d_velocity",
           lambda tmp: State(_start().q_pin, np.zeros((NV, 1))), StateError, "v (9, 1)"),
    ApiRow("state_direct_nan_time", lambda tmp: State(_start().q_pin, np.zeros(NV), np.nan),
           StateError, "time t = nan"),
    ApiRow("state_checked_text", lambda tmp: State.checked("q", np.zeros(NV)), StateError,
           "must be numbers"),
    ApiRow("state_from_pin_wrong_size",
           lambda tmp: _system().state_from_pin(np.r_[_start().q_pin, 0.0], np.zeros(NV + 1)),
           StateError, "q_pin has 11 entries"),
    # --- dynamics and kinematics queries
    ApiRow("forward_dynamics_overflow",
           lambda tmp: _system().forward_dynamics(_start(), [1e308] * NV), StateError,
           "forward dynamics overflow"),
    ApiRow("forward_dynamics_3x3_tau",
           lambda tmp: _system().forward_dynamics(_start(), np.ones((3, 3))), StateError,
           "tau has shape (3, 3)"),
    ApiRow("forward_dynamics_nan_tau",
           lambda tmp: _system().forward_dynamics(_start(), [np.nan] * NV), StateError, "tau"),
    ApiRow("forward_dynamics_short_tau",
           lambda tmp: _system().forward_dynamics(_start(), np.zeros(6)), StateError,
           "tau has shape (6,)"),
    ApiRow("forward_dynamics_2d_tip_force",
           lambda tmp: _system().forward_dynamics(_start(), np.zeros(NV), np.zeros((1, 3))),
           StateError, "tip_force has shape (1, 3)"),
    ApiRow("frame_id_out_of_range",
           lambda tmp: _system().frame_placement(_start(), 10_000), ModelError,
           "frame 10000: expected a frame name or an id in [0,"),
    ApiRow("frame_id_negative", lambda tmp: _system().frame_jacobian(_start(), -1), ModelError,
           "frame -1"),
    ApiRow("frame_name_unknown",
           lambda tmp: _system().frame_placement(_start(), "end_efector"), ModelError,
           "Did you mean 'end_effector'"),
    ApiRow("mass_matrix_of_another_system",
           lambda tmp: _system().mass_matrix(State(np.r_[_start().q_pin, 0.0],
                                                   np.zeros(NV + 1))),
           StateError, "this system expects 10 and 9"),
    # --- the simulator's settings and the run's arguments
    ApiRow("simulate_dt_zero", lambda tmp: _simulate(dt=0.0), ConfigError,
           "simulation.dt = 0.0; expected a finite number > 0"),
    ApiRow("simulate_dt_nan", lambda tmp: _simulate(dt=float("nan")), ConfigError,
           "simulation.dt = nan"),
    ApiRow("simulate_control_rate_zero", lambda tmp: _simulate(control_rate_hz=0.0),
           ConfigError, "simulation.control_rate_hz = 0.0"),
    ApiRow("simulate_record_rate_negative", lambda tmp: _simulate(record_rate_hz=-1.0),
           ConfigError, "simulation.record_rate_hz = -1.0"),
    ApiRow("simulate_divergence_speed_negative",
           lambda tmp: _simulate(divergence_speed=-1.0), ConfigError,
           "simulation.divergence_speed = -1.0"),
    ApiRow("simulate_duration_negative", lambda tmp: _simulate(duration=-1.0), ConfigError,
           "simulation.duration = -1.0"),
    ApiRow("simulate_record_faster_than_physics",
           lambda tmp: _simulate(record_rate_hz=1000.0), ConfigError,
           "simulation.record_rate_hz: 1000 Hz"),
    ApiRow("run_duration_negative", lambda tmp: _simulate().run(duration=-1.0), ConfigError,
           "run duration -1.0"),
    ApiRow("run_duration_nan", lambda tmp: _simulate().run(duration=float("nan")),
           ConfigError, "run duration nan"),
    ApiRow("run_dt_tiny_is_1e12_steps",
           lambda tmp: _simulate(dt=1e-12, control_rate_hz=1e12, record_rate_hz=1e12,
                                 duration=1.0).start(),
           ConfigError, "1e+12 steps"),
    ApiRow("run_records_too_big",
           lambda tmp: _simulate(duration=1e5).start(), ConfigError, "GiB (limit 4 GiB)"),
    ApiRow("contact_stiffness_unstable_at_5ms", lambda tmp: _stiff(1e9), ConfigError,
           "needs dt < 2 sqrt(m/k) = 0.5"),
    ApiRow("contact_damping_unstable_at_5ms", lambda tmp: _stiff(1e4, damping=1e6),
           ConfigError, "and 2 m/c"),
    ApiRow("contact_unstable_names_the_plane", lambda tmp: _stiff(1e10), ConfigError,
           "system.contacts[0] (floor): stiffness 1e+10 N/m"),
    # --- loading
    ApiRow("load_system_none", lambda tmp: uvms_pin.load_system(None), ConfigError,
           "None"),
    ApiRow("load_system_binary_file", lambda tmp: uvms_pin.load_system(_binary(tmp)),
           ConfigError, "binary.yaml"),
    ApiRow("load_system_missing_file",
           lambda tmp: uvms_pin.load_system(tmp / "missing.yaml"), ConfigError,
           "missing.yaml"),
    ApiRow("controller_not_a_controller",
           lambda tmp: Simulator(_system(), lambda m: np.zeros(NV)), TypeError,
           "is not a uvms_pin.sim.measurement.Controller"),
]
