"""Bad input, round two (issue 24): thrusters, shipped names, the Python API's values,
controllers' outputs and results with NaN.  Each case has a variant beside it.

The cases that are accepted (NumPy values, a folder named like a shipped config, a closed
stdout) and those that need real processes (concurrent nested outputs, Ctrl-C at start-up)
are in tests/bad_input/test_bad_input_io2.py.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

import uvms_pin
from uvms_pin.errors import ConfigError, SimulationDiverged, StateError, UvmsError
from uvms_pin.sim.results import Result
from uvms_pin.sim.simulator import Controller

from ..conftest import CONFIGS
from .rows import ApiRow, CliRow, ConfigRow

BLUEROV2 = "bluerov2_heavy.yaml"
#: the thrusters' key, and the paper's four vertical thrusters (indices 4-7) with their
#: roll levers (y) cut to 1e-7 m: B has rank 6, condition number 1e7
THR = "system.actuators.thrusters"


def _short_levers(base: str) -> dict:
    raw = uvms_pin.load_config(CONFIGS / base).raw
    out = {}
    for i, t in enumerate(raw["system"]["actuators"]["thrusters"]):
        if t["direction"][2] != 0:
            x, y, z = t["position"]
            out[f"{THR}[{i}].position"] = [x, 1e-7 if y > 0 else -1e-7, z]
    return out


CONFIG_ROWS: list[ConfigRow] = [
    # --- thrusters: directions and positions bounded, B well conditioned
    ConfigRow("thruster_direction_norm_1e_300", {f"{THR}[0].direction": [1e-300, 1e-300, 0.0]},
              ConfigError, f"key '{THR}[0].direction' is [1e-300, 1e-300, 0.0] (norm 1.41e-300)"),
    ConfigRow("thruster_direction_norm_1e_300_bluerov2",
              {f"{THR}[4].direction": [0.0, 0.0, -1e-300]}, ConfigError,
              f"key '{THR}[4].direction' is [0.0, 0.0, -1e-300] (norm 1e-300)", base=BLUEROV2),
    ConfigRow("thruster_direction_norm_1e_300_huge", {f"{THR}[1].direction": [1e300, 0.0, 0.0]},
              ConfigError, "expected a direction of norm between 1e-6 and 1e6"),
    ConfigRow("thruster_position_1e200", {f"{THR}[3].position": [1e200, 0.0, 0.0]},
              ConfigError, f"key '{THR}[3].position' is [1e+200, 0.0, 0.0], 1e+200 m"),
    ConfigRow("thruster_position_in_mm_bluerov2", {f"{THR}[0].position": [156.0, 111.0, 85.0]},
              ConfigError, f"key '{THR}[0].position' is [156.0, 111.0, 85.0], 209 m",
              base=BLUEROV2),
    ConfigRow("thrusters_ill_conditioned_lever_1e_7", _short_levers("paper_scheme2.yaml"),
              ConfigError, "B has rank 6 but condition number 1e+07"),
    ConfigRow("thrusters_ill_conditioned_lever_1e_7_bluerov2", _short_levers(BLUEROV2),
              ConfigError, "B has rank 6 but condition number", base=BLUEROV2),
]


# --- the Python API --------------------------------------------------------------------

@functools.cache
def _system() -> uvms_pin.System:
    return uvms_pin.load_system(CONFIGS / "paper_case_study.yaml")


NV = 9


class _Returns(Controller):
    """A controller that returns ``tau`` at every call and ``signals`` as its telemetry."""

    def __init__(self, tau, signals=None) -> None:
        self.tau, self.signals = tau, signals

    def reset(self, state, period) -> None:
        pass

    def __call__(self, measurement):
        return self.tau

    def telemetry(self):
        return {} if self.signals is None else self.signals


def _run(tau, signals=None):
    return uvms_pin.simulate(_system(), _Returns(tau, signals), duration=0.02)


_ZERO = np.zeros(NV)

API_ROWS: list[ApiRow] = [
    # System.state: radians and numbers only, as the config loader
    ApiRow("state_joints_in_degrees", lambda tmp: _system().state(np.zeros(6), [46, -89, -44]),
           StateError, "q[0] = 46 rad is 7.32 turns; expected an angle in radians"),
    ApiRow("state_attitude_in_degrees",
           lambda tmp: _system().state([0, 0, 0, 15.0, 0, -4.0]), StateError,
           "eta[3] = 15 rad is 2.39 turns"),
    ApiRow("state_joints_as_strings", lambda tmp: _system().state(np.zeros(6), ["1", "2", "3"]),
           StateError, "q[0] is '1' (str); expected a number (write numbers without quotes)"),
    ApiRow("state_nu_with_a_string",
           lambda tmp: _system().state(np.zeros(6), nu=[0, 0, "0.1", 0, 0, 0]), StateError,
           "nu[2] is '0.1' (str)"),
    ApiRow("state_joints_with_a_bool", lambda tmp: _system().state(np.zeros(6), [True, 0, 0]),
           StateError, "q[0] is True (bool)"),
    ApiRow("state_time_as_a_string", lambda tmp: _system().state(np.zeros(6), t="1"),
           StateError, "t is '1'; expected a time in seconds"),
    # simulate(): the duration a number
    ApiRow("simulate_duration_string", lambda tmp: uvms_pin.simulate(_system(), duration="1"),
           ConfigError, "simulate: duration is '1' (str); expected a number of seconds"),
    ApiRow("simulate_duration_bool", lambda tmp: uvms_pin.simulate(_system(), duration=True),
           ConfigError, "simulate: duration is True (bool)"),
    ApiRow("simulate_initial_state_a_list",
           lambda tmp: uvms_pin.simulate(_system(), initial_state=[0.0] * 10), StateError,
           "initial_state is [0.0,"),
    # what a controller returns
    ApiRow("controller_returns_none", lambda tmp: _run(None), SimulationDiverged,
           "controller _Returns returned None (a missing return?) at t = 0.0000 s; "
           "_Returns.__call__ must return the generalized force tau: 9 finite numbers"),
    ApiRow("controller_returns_strings", lambda tmp: _run(["push"] * NV), SimulationDiverged,
           "controller _Returns returned strings: ['push',"),
    ApiRow("controller_returns_numeric_strings", lambda tmp: _run(["1.0"] * NV),
           SimulationDiverged, "returned strings: ['1.0',"),
    ApiRow("controller_returns_1e308", lambda tmp: _run([1e308, 1e308] + [0.0] * (NV - 2)),
           SimulationDiverged, "entries as large as 1e+308, too large (they are finite"),
    ApiRow("controller_returns_nan_at_2", lambda tmp: _run([0.0, 0.0, np.nan] + [0.0] * 6),
           SimulationDiverged, "returned NaN or Inf at index [2]"),
    ApiRow("controller_returns_3x3", lambda tmp: _run(np.zeros((3, 3))), SimulationDiverged,
           "returned an array of shape (3, 3)"),
    ApiRow("telemetry_returns_a_string", lambda tmp: _run(_ZERO, "abc"), UvmsError,
           "controller _Returns.telemetry() returned 'abc' (str)"),
    ApiRow("telemetry_signal_is_a_string", lambda tmp: _run(_ZERO, {"gain": "high"}),
           UvmsError, "returned signal 'gain' = 'high', strings"),
    ApiRow("telemetry_returns_an_array", lambda tmp: _run(_ZERO, np.zeros(3)), UvmsError,
           "telemetry() returned array([0., 0., 0.]) (ndarray)"),
]


# --- the command line --------------------------------------------------------------------

@functools.cache
def _run_arrays() -> tuple[dict, dict, dict]:
    """A real 0.2 s run of paper_release (its arrays, config and meta), made once."""
    result = uvms_pin.simulate(uvms_pin.load_system(CONFIGS / "paper_release.yaml"),
                               duration=0.2)
    return dict(result.arrays), dict(result.config), dict(result.meta)


def nan_result(path: Path, **nan_rows) -> Path:
    """A real run's results.npz at ``path`` with NaN in the rows given per array
    (``q_pin=slice(None)``: every sample)."""
    arrays, config, meta = _run_arrays()
    arrays = {k: v.copy() for k, v in arrays.items()}
    for name, rows in nan_rows.items():
        arrays[name][rows] = np.nan
    Result(arrays, config, meta).save(path)
    return path


def _write(tmp: Path, name: str, text: str) -> str:
    (tmp / name).write_text(text)
    return name


def _folder(tmp: Path, name: str) -> str:
    (tmp / name).mkdir()
    return name


_CAMPAIGN = """name: camp
base: {base}
samples: 1
seed: 1
overrides:
  simulation.duration: 0.5
"""

CLI_ROWS: list[CliRow] = [
    # shipped names: hints for a missing file
    CliRow("check_yml_of_a_shipped_name", lambda tmp: ["check", "paper_scheme2.yml"],
           "The shipped config 'paper_scheme2' is named without folder or suffix: give the "
           "bare name paper_scheme2"),
    CliRow("check_wrong_yaml_name", lambda tmp: ["check", "paper_schem2.yaml"],
           "paper_schem2.yaml: config file not found. Did you mean 'paper_scheme2'"),
    CliRow("check_a_folder_that_is_no_config",
           lambda tmp: ["check", _folder(tmp, "paper_schem2")],
           "paper_schem2: is a folder, not a config file"),
    CliRow("extends_yml_of_a_shipped_name",
           lambda tmp: ["check", _write(tmp, "mine.yaml", "extends: paper_scheme1.yml\n")],
           "key 'extends' is 'paper_scheme1.yml'"),
    CliRow("sweep_unknown_shipped_campaign", lambda tmp: ["sweep", "scheme2_robust", "--dry-run"],
           "scheme2_robust: no such campaign file, and no shipped campaign has that name. Did "
           "you mean 'scheme2_robustness'"),
    CliRow("campaign_base_unknown_name",
           lambda tmp: ["sweep", _write(tmp, "camp.yaml", _CAMPAIGN.format(base="paper_schem2")),
                        "--dry-run"],
           "base config 'paper_schem2': paper_schem2: no such config file"),
    # view: a result with no finite sample
    CliRow("view_result_all_nan",
           lambda tmp: ["view", str(nan_result(tmp / "R.npz", q_pin=slice(None))), "--no-open"],
           "every one of its 21 samples holds NaN or Inf (in q_pin)"),
    CliRow("view_result_all_nan_times",
           lambda tmp: ["view", str(nan_result(tmp / "R.npz", t=slice(None))), "--no-open"],
           "every one of its 21 samples holds NaN or Inf (in t)"),
]
