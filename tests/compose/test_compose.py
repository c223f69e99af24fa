"""A user's own UVMS (issue 23, 1-2): the models a config can use, ``compose`` and its trim.

(a) The listing holds the shipped models and example-robot-data's arms and marine vehicles,
    each with its URDF's mass; a bare name resolves to its URDF.
(b) ``compose --trim``: the composed system's B - W is the target and its static roll and
    pitch moments at the mission pose vanish, read from the System's own g(q, R), with its
    centre of gravity below its centre of buoyancy; an impossible trim says its numbers.
(c) Composed and trimmed, three vehicle-arm pairs run their own mission and pass its goals.
"""

from __future__ import annotations

import argparse
import math
import re
import warnings
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import uvms_pin
from uvms_pin.analysis.metrics import summarize
from uvms_pin.compose.commands import add_compose_command, add_models_command
from uvms_pin.compose.composer import compose, write_composed
from uvms_pin.compose.config_text import STATION_GOALS
from uvms_pin.config.shipped import urdf_dir
from uvms_pin.errors import ConfigError, ModelError
from uvms_pin.model import catalog, envelope
from uvms_pin.model.urdf_checks import example_robot_data_share, resolve_uri
from uvms_pin.outputs.run_report import judge_run
from uvms_pin.runner import build_simulator

#: pairs composed once for the module: (vehicle, arm)
PAIRS = [("bluerov2_heavy", "so101"), ("bluerov2_heavy", "reach_alpha5"),
         ("paper_vehicle", "panda")]


def _load(path) -> uvms_pin.System:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)   # the arm's buoyancy warnings
        return uvms_pin.load_system(path)


@pytest.fixture(scope="module")
def composed(tmp_path_factory):
    """``(vehicle, arm) -> (Composed, path)``, each composed with --trim once."""
    folder = tmp_path_factory.mktemp("composed")
    cache: dict = {}

    def get(vehicle: str, arm: str):
        if (vehicle, arm) not in cache:
            result = compose(vehicle, arm, trim=True)
            cache[vehicle, arm] = (result, write_composed(result, folder / f"{result.name}.yaml"))
        return cache[vehicle, arm]

    return get


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="uvms-pin")
    sub = parser.add_subparsers(dest="command", required=True)
    add_models_command(sub)
    add_compose_command(sub)
    return parser


def _urdf_mass(path) -> float:
    return sum(float(m.get("value")) for m in ET.parse(path).getroot().iter("mass"))


# ----------------------------------------------------------------------------- (a) listing


def test_the_listing_holds_the_shipped_models_and_example_robot_datas():
    entries = {e.name: e for e in catalog.available_models()}
    kinds = {name: e.kind for name, e in entries.items()}
    for name, kind in [("bluerov2_heavy", "vehicle"), ("paper_vehicle", "vehicle"),
                       ("reach_alpha5", "arm"), ("uvms_paper", "uvms"), ("falcon", "vehicle"),
                       ("bluevolta", "vehicle"), ("ur5", "arm"), ("panda", "arm"),
                       ("so101", "arm"), ("bravo7_gripper", "arm")]:
        assert kinds.get(name) == kind, (name, kinds.get(name))
    # legged robots, humanoids, hands and drones are neither
    for other in ("solo12", "go2", "talos_reduced", "allegro_right_hand", "iris",
                  "hextilt_flying_arm_5", "baxter", "double_pendulum"):
        assert other not in entries
    # dofs once the grippers are locked; masses are the URDFs' own, arms of 0.5-40 kg
    for name, dof in [("ur5", 6), ("panda", 7), ("so101", 5), ("bravo7_gripper", 6),
                      ("reach_alpha5", 4)]:
        entry = entries[name]
        assert entry.dof == dof, (name, entry.joints)
        assert entry.mass == pytest.approx(_urdf_mass(entry.urdf), rel=1e-9)
        assert 0.5 < entry.mass < 40.0 and 0.0 < entry.volume < 0.05, (name, entry)
    assert entries["ur5"].mass == pytest.approx(20.99, abs=0.01)
    assert entries["bluerov2_heavy"].mass == pytest.approx(13.5)
    assert entries["bluerov2_heavy"].config_volume == pytest.approx(0.0134)  # its config's
    # the box of the paper's vehicle, 2 x 1 x 0.5 m, is exact
    assert entries["paper_vehicle"].volume == pytest.approx(1.0, rel=1e-12)
    assert entries["falcon"].convention == "ros" and entries["so101"].defaults.locked_joints


def test_uvms_pin_models_prints_name_kind_dof_mass_and_volume(capsys):
    args = _parser().parse_args(["models", "--kind", "arm"])
    assert args.func(args) == 0
    out = capsys.readouterr().out
    row = next(line for line in out.splitlines() if line.startswith("so101 "))
    assert row.split()[:5] == ["so101", "arm", "5", "0.632", "0.001661"], row
    assert "bluerov2_heavy" not in out                     # --kind arm


def test_a_bare_name_resolves_to_its_urdf():
    assert catalog.resolve_model("ur5") == (example_robot_data_share() / "robots" /
                                            "ur_description/urdf/ur5_robot.urdf")
    assert catalog.resolve_model("so101").name == "so101.urdf"
    assert catalog.resolve_model("bluerov2_heavy") == urdf_dir() / "bluerov2_heavy.urdf"
    assert catalog.resolve_model("no_such_arm") is None
    assert catalog.resolve_model("so101.urdf") is None     # a file name is not a model name
    defaults = catalog.part_defaults("bravo7_gripper")
    assert defaults.convention == "ros" and defaults.prefix == "arm_"
    assert dict(defaults.locked_joints) == {"bravo_finger1_joint": 0.0,
                                            "bravo_finger2_joint": 0.0}
    assert defaults.end_effector_frame == "arm_grasping_poing"
    with pytest.raises(ConfigError, match=r"'so10'.*Did you mean 'so101' or 'so100'"):
        catalog.model_entry("so10")


def test_a_missing_file_of_an_installed_package_names_the_file_and_the_folder():
    share = example_robot_data_share()
    with pytest.raises(ModelError) as info:
        resolve_uri("package://example-robot-data/robots/nope_description/nope.urdf")
    message = str(info.value)
    assert "'robots/nope_description/nope.urdf'" in message and str(share) in message
    assert "not found" not in message
    with pytest.raises(ModelError, match="package 'no_such_pkg' not found"):
        resolve_uri("package://no_such_pkg/robot.urdf")


# ----------------------------------------------------------------------------- (b) trim


def _statics(system, state):
    """(W, B - W, roll and pitch moments, roll and pitch stiffness) from g(q, R)."""
    weight = system.config.system.gravity * sum(i.mass for i in system.model.inertias)
    g_rest = system.restoring_forces(state)
    np.testing.assert_allclose(g_rest[:2], 0.0, atol=1e-9)    # level: no horizontal force
    step = 1e-4
    stiffness = []
    for axis in (3, 4):
        up, down = state.eta.copy(), state.eta.copy()
        up[axis] += step
        down[axis] -= step
        stiffness.append((system.restoring_forces(system.state(up, state.q_pin[7:]))[axis]
                          - system.restoring_forces(system.state(down, state.q_pin[7:]))[axis])
                         / (2 * step))
    # g is on the left of eq. 6: its heave entry is -(W - B) = B - W (NED)
    return weight, float(g_rest[2]), g_rest[3:5], np.array(stiffness)


@pytest.mark.parametrize("pair", [PAIRS[0], PAIRS[2]], ids=lambda p: "_on_".join(p[::-1]))
def test_the_trim_meets_its_target_and_zeroes_the_static_moments(composed, pair):
    result, path = composed(*pair)
    system = _load(path)
    start = system.initial_state()
    np.testing.assert_allclose(start.eta[3:], 0.0)            # the mission pose, level
    mission = system.config.control.ik.levels
    assert [lv.params["target_deg"] for lv in mission[2:]] == pytest.approx(
        np.degrees(start.q_pin[7:]))                              # held where it starts
    weight, net, moments, stiffness = _statics(system, start)
    assert net == pytest.approx(0.005 * weight, abs=0.1)      # B - W = +0.5 % of W
    assert np.all(np.abs(moments) < 0.01), moments
    assert np.all(stiffness > 0), stiffness                   # G below B: it rights itself
    # every item is a sphere inside the vehicle's collision envelope
    lo, hi = envelope.collision_extent(catalog.model_entry(pair[0]))
    for item in system.config.system.ballast:
        volume = item.mass / 11340.0 if item.volume is None else item.volume
        radius = (3 * volume / (4 * math.pi)) ** (1 / 3)
        assert np.all(np.asarray(item.xyz) - radius >= lo - 1e-9), item
        assert np.all(np.asarray(item.xyz) + radius <= hi + 1e-9), item
    # untrimmed it is off: the trim did the work (SO-101: 9 N buoyant, 3 N m of pitch)
    before = result.budget.before
    assert abs(before.net_buoyancy_n - 0.005 * before.weight_n) > 1.0
    # the default mount: under the front of the envelope, on its bottom face
    xyz = system.config.system.arm.xyz
    assert xyz == pytest.approx((hi[0] - 0.1 * (hi[0] - lo[0]), 0.5 * (lo[1] + hi[1]), hi[2]),
                                abs=1e-4)


def test_compose_on_the_command_line_with_another_target(tmp_path, capsys):
    out = tmp_path / "bravo.yaml"
    args = _parser().parse_args(["compose", "bluerov2_heavy", "bravo7_gripper", "--trim",
                                 "--net-buoyancy", "0.01", "--depth", "5", "--out", str(out)])
    assert args.func(args) == 0
    printed = capsys.readouterr().out
    assert re.search(r"B - W = \+[\d.]+ N = \+1\.000 % of W", printed), printed
    assert "GM_T" in printed and f"wrote {out}" in printed
    text = out.read_text()
    assert "# bravo7_gripper on bluerov2_heavy, composed by `uvms-pin compose bluerov2_heavy " \
           "bravo7_gripper --trim --net-buoyancy 0.01 --depth 5`" in text
    system = _load(out)
    weight, net, moments, _ = _statics(system, system.initial_state())
    assert system.initial_state().eta[2] == 5.0
    assert net == pytest.approx(0.01 * weight, abs=0.1) and np.all(np.abs(moments) < 0.01)
    assert system.config.raw["goals"]["station"] == STATION_GOALS["station"]
    # the vehicle config's own goal (its roll decay) is not this mission's
    assert system.config.goals.attitude_within is None
    again = _parser().parse_args(["compose", "bluerov2_heavy", "bravo7_gripper", "--out",
                                  str(out)])
    with pytest.raises(uvms_pin.UvmsError, match="exists; give another --out, or --force"):
        again.func(again)


def test_an_impossible_trim_is_refused_with_its_numbers(tmp_path):
    # the Falcon's placeholder masses: 860 N buoyant and 1.2 kN m of heel (bravo7_on_falcon)
    with pytest.raises(ConfigError) as info:
        compose("falcon", "bravo7_gripper", trim=True)
    message = str(info.value)
    assert re.search(r"needs [\d.]+ kg of lead \([\d.]+ L\) and [\d.]+ L of foam", message)
    assert re.search(r"holds 8 items of at most [\d.]+ L \(10% of its collision envelope\): "
                     r"up to [\d.]+ kg of lead and [\d.]+ L of foam", message)
    assert re.search(r"B - W = \+859\.\d+ N", message), message
    out = tmp_path / "falcon.yaml"
    args = _parser().parse_args(["compose", "falcon", "bravo7_gripper", "--trim", "--out",
                                 str(out)])
    with pytest.raises(ConfigError):
        args.func(args)
    assert not out.exists()                                   # nothing absurd written


def test_compose_refuses_models_of_the_wrong_kind():
    with pytest.raises(ConfigError, match=r"vehicle 'so101' is an arm; expected a vehicle"):
        compose("so101", "bluerov2_heavy")
    with pytest.raises(ConfigError, match=r"'uvms_paper' is a whole UVMS"):
        compose("uvms_paper", "so101")
    with pytest.raises(ConfigError, match=r"--mount-xyz \[0.1, 0.2\]; expected 3"):
        compose("bluerov2_heavy", "so101", mount_xyz=[0.1, 0.2])


# ----------------------------------------------------------------------------- (c) runs


@pytest.mark.parametrize("pair", PAIRS, ids=lambda p: "_on_".join(p[::-1]))
def test_a_composed_and_trimmed_uvms_holds_station(composed, pair):
    """The composed config's own run (30 s) passes its goals: the vehicle within 2 cm and
    2 deg of its station all run, at rest after 20 s, thrusters saturated < 20 %."""
    _, path = composed(*pair)
    simulator = build_simulator(_load(path))
    result = simulator.run()
    assert result.t[-1] == pytest.approx(30.0)
    eta = result.eta
    drift = np.linalg.norm(eta[:, :3] - eta[0, :3], axis=1).max()
    tilt = np.degrees(np.abs(eta[:, 3:5]).max())
    assert drift <= 0.02 and tilt <= 2.0, (drift, tilt)
    outcomes = judge_run(simulator.system, result, summarize(result))
    assert {o.name for o in outcomes} == {"station position", "station attitude", "settles",
                                          "saturation"}
    assert all(o.passed for o in outcomes), [o.line() for o in outcomes]
