"""Loading, composition and the errors of bad input (issue 2)."""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest

import uvms_pin
from uvms_pin.errors import ConfigError, ModelError, StateError

from ..conftest import CONFIGS, ERD, ROOT, load_quiet

PAPER_URDF = str(ROOT / "urdf" / "uvms_paper.urdf")

ARMS = {
    "bravo7": (ERD + "bravo7_description/urdf/bravo7_gripper.urdf",
               {"bravo_finger1_joint": 0.0, "bravo_finger2_joint": 0.0}, "grasping_poing", 6),
    "panda": (ERD + "panda_description/urdf/panda.urdf",
              {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}, "panda_hand", 7),
    "ur5": (ERD + "ur_description/urdf/ur5_robot.urdf", {}, "tool0", 6),
    "kinova": (ERD + "kinova_description/robots/kinova.urdf", {}, "j2s6s200_end_effector", 6),
}
VEHICLES = {
    "paper_box": (PAPER_URDF, "ned", 3),  # the box URDF carries the paper's arm
    "falcon": (ERD + "falcon_description/urdf/falcon.urdf", "ros", 0),
    "bluevolta": (ERD + "bluevolta_description/urdf/bluevolta.urdf", "ros", 0),
}


def _config(vehicle, arm):
    vurdf, vconv, _ = VEHICLES[vehicle]
    aurdf, locked, ee, _ = ARMS[arm]
    return {"name": f"{vehicle}+{arm}", "system": {
        "vehicle": {"urdf": vurdf, "convention": vconv},
        "arm": {"urdf": aurdf, "convention": "ros", "xyz": [0.4, 0.0, 0.3],
                "rpy_deg": [180.0, 0.0, 0.0], "prefix": "arm_", "locked_joints": locked},
        "end_effector": "arm_" + ee}}


def _full_mass_matrix(system, q_pin):
    M = pin.crba(system.model, system.model.createData(), q_pin)
    return np.triu(M) + np.triu(M, 1).T


@pytest.mark.parametrize(("vehicle", "arm"), list(itertools.product(VEHICLES, ARMS)))
def test_every_arm_on_every_vehicle_loads_with_spd_mass_matrix(vehicle, arm, rng):
    system = load_quiet(_config(vehicle, arm))
    assert system.n_joints == VEHICLES[vehicle][2] + ARMS[arm][3]
    assert system.nv == 6 + system.n_joints
    for _ in range(3):
        q_pin = pin.randomConfiguration(system.model, -np.ones(system.model.nq),
                                        np.ones(system.model.nq))
        M = _full_mass_matrix(system, q_pin)
        np.testing.assert_allclose(M, M.T, atol=0)
        assert np.linalg.eigvalsh(M).min() > 0.0


def test_model_is_ned_with_gravity_down(paper_system):
    np.testing.assert_array_equal(paper_system.model.gravity.linear, [0.0, 0.0, 9.81])
    # the free flyer is the root, found by type
    assert paper_system.model.joints[1].shortname() == "JointModelFreeFlyer"


def test_ros_vehicle_is_mounted_upside_down_into_ned():
    system = load_quiet({"name": "falcon", "system": {
        "vehicle": {"urdf": VEHICLES["falcon"][0], "convention": "ros"},
        "end_effector": "falcon"}})
    state = system.state(np.zeros(6))
    R = system.frame_placement(state, "falcon").rotation
    # ROS z (up) is NED -z; ROS y (left) is NED -y; x stays forward
    np.testing.assert_allclose(R, np.diag([1.0, -1.0, -1.0]), atol=1e-12)


def test_ros_arm_mount_rotation():
    cfg = _config("paper_box", "ur5")
    cfg["system"]["arm"]["rpy_deg"] = [0.0, 0.0, 0.0]
    system = load_quiet(cfg)
    R = system.frame_placement(system.state(np.zeros(6)), "arm_base_link").rotation
    np.testing.assert_allclose(R @ [0, 0, 1], [0, 0, -1], atol=1e-12)  # arm's up is NED up


def test_massless_links_are_rejected_unless_locked():
    cfg = _config("falcon", "bravo7")
    cfg["system"]["arm"]["locked_joints"] = {}
    with pytest.raises(ModelError, match=r"bravo_finger1_joint.*massless.*locked_joints"):
        load_quiet(cfg)


def test_vehicle_without_arm_is_valid():
    system = load_quiet({"name": "v", "system": {
        "vehicle": {"urdf": VEHICLES["bluevolta"][0], "convention": "ros"},
        "end_effector": "bluevolta_rov"}})
    assert system.nv == 6 and system.n_joints == 0


# ---------------------------------------------------------------- bad input

def _urdf(tmp_path, body):
    path = tmp_path / "bad.urdf"
    path.write_text(f'<?xml version="1.0"?>\n<robot name="bad">{body}</robot>')
    return path


def _link(name, mass="10", inertia=("1", "1", "1")):
    ixx, iyy, izz = inertia
    return (f'<link name="{name}"><inertial><mass value="{mass}"/>'
            f'<inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/>'
            "</inertial></link>")


def _cfg_for(path, end_effector="body"):
    return {"name": "bad", "system": {"vehicle": {"urdf": str(path)},
                                      "end_effector": end_effector}}


def test_missing_urdf(tmp_path):
    with pytest.raises(ModelError, match=r"not found.*nope.urdf"):
        uvms_pin.load_system(_cfg_for(tmp_path / "nope.urdf"))


def test_malformed_xml(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text("<robot><link name='a'></robot>")
    with pytest.raises(ModelError, match=r"broken.urdf.*malformed"):
        uvms_pin.load_system(_cfg_for(path))


def test_urdfdom_reason_is_reported(tmp_path):
    # a revolute joint without an axis limit is rejected by urdfdom on stderr only
    body = (_link("body") + _link("arm") +
            '<joint name="j" type="revolute"><parent link="body"/><child link="arm"/>'
            '<axis xyz="0 1 0"/></joint>')
    with pytest.raises(ModelError, match=r"urdfdom says: .*limit"):
        uvms_pin.load_system(_cfg_for(_urdf(tmp_path, body)))


def test_geometry_pinocchio_cannot_read_is_a_warning_that_names_it(tmp_path):
    """urdfdom drops the visuals of a link with a <capsule> among them and says so on the
    C++ stderr only; building the replay's geometry turns that into a UserWarning naming
    the link (measured: its box is dropped too)."""
    body = ('<link name="body"><inertial><mass value="10"/>'
            '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>'
            '<visual><geometry><capsule radius="0.1" length="0.3"/></geometry></visual>'
            '<visual><geometry><box size="0.1 0.1 0.1"/></geometry></visual></link>')
    system = uvms_pin.load_system(_cfg_for(_urdf(tmp_path, body)))
    with pytest.warns(UserWarning, match=r"skipped visual geometry.*Link \[body\]"):
        geometry = system.uvms.build_geometry("visual")
    assert geometry.ngeoms == 0


def test_negative_mass(tmp_path):
    with pytest.raises(ModelError, match=r"bad.urdf.*'body'.*mass -3"):
        uvms_pin.load_system(_cfg_for(_urdf(tmp_path, _link("body", mass="-3"))))


def test_triangle_inequality(tmp_path):
    with pytest.raises(ModelError, match=r"'body'.*triangle inequality"):
        uvms_pin.load_system(_cfg_for(_urdf(tmp_path, _link("body", inertia=("1", "1", "5")))))


def test_negative_inertia(tmp_path):
    with pytest.raises(ModelError, match=r"'body'.*negative principal moment"):
        uvms_pin.load_system(_cfg_for(_urdf(tmp_path, _link("body", inertia=("-1", "1", "1")))))


def test_missing_frame_lists_close_matches():
    cfg = {"name": "x", "system": {"vehicle": {"urdf": PAPER_URDF},
                                   "end_effector": "end_efector"}}
    with pytest.raises(ModelError, match=r"'end_efector' does not exist.*'end_effector'"):
        uvms_pin.load_system(cfg)


def test_unknown_config_key_suggests_close_match(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text(f"name: x\nsystem:\n  vehicle:\n    urdf: {PAPER_URDF}\n    convension: ned\n")
    with pytest.raises(ConfigError, match=r"c.yaml.*system.vehicle.convension.*'convention'"):
        uvms_pin.load_system(path)


def test_missing_config_key():
    with pytest.raises(ConfigError, match=r"missing key 'system.vehicle.urdf'"):
        uvms_pin.load_system({"name": "x", "system": {"vehicle": {}}})


def test_wrong_config_type():
    with pytest.raises(ConfigError, match=r"'system.gravity' must be a number"):
        uvms_pin.load_system({"name": "x", "system": {"vehicle": {"urdf": PAPER_URDF},
                                                      "gravity": "down"}})


def test_bad_literal():
    with pytest.raises(ConfigError, match=r"'system.vehicle.convention'.*'ned', 'ros'"):
        uvms_pin.load_system({"name": "x", "system": {
            "vehicle": {"urdf": PAPER_URDF, "convention": "enu"}}})


def test_wrong_vector_size(paper_system):
    with pytest.raises(StateError, match=r"q has shape \(2,\); expected a vector of 3"):
        paper_system.state(np.zeros(6), [0.0, 0.0])


def test_nan_in_state(paper_system):
    with pytest.raises(StateError, match=r"eta holds a non-finite value at index \[4\]"):
        paper_system.state([0, 0, 0, 0, np.nan, 0], np.zeros(3))


def test_unnormalised_quaternion(paper_system):
    q_pin = np.zeros(10)
    q_pin[6] = 0.9
    with pytest.raises(StateError, match=r"norm 0.9.*unit quaternion"):
        paper_system.state_from_pin(q_pin, np.zeros(9))


def test_paper_config_initial_state(paper_system):
    x = paper_system.end_effector_position(paper_system.initial_state())
    np.testing.assert_allclose(x, [2.455, -0.421, 0.919], atol=6e-4)


def test_every_config_loads():
    for path in sorted(CONFIGS.glob("*.yaml")):
        uvms_pin.load_config(path)


def test_arm_mount_pose_is_in_the_ned_body_frame_for_a_ros_vehicle():
    cfg = _config("falcon", "ur5")
    cfg["system"]["arm"].update(xyz=[0.4, 0.0, 0.3], rpy_deg=[180.0, 0.0, 0.0])
    system = load_quiet(cfg)
    base = system.frame_placement(system.state(np.zeros(6)), "arm_base_link")
    np.testing.assert_allclose(base.translation, [0.4, 0.0, 0.3], atol=1e-12)  # 0.3 m below
    # rpy (180, 0, 0) undoes R_x(pi): the ROS arm's z axis points down, it hangs
    np.testing.assert_allclose(base.rotation @ [0, 0, 1], [0, 0, 1], atol=1e-12)
