"""The BlueROV2 Heavy + Reach Alpha 5 configs: the arm's model, station keeping, the push.

The arm's model (issue 25): masses, centres of mass and inertias are Reach's data sheet V7
(Table 2), volumes and centres of buoyancy its Table 3, moved from Reach's frames (its
Figure 7, on the DH frames of Table 1) into our link frames; urdf/README.md gives the frame
relations, checked here against the DH kinematics at random poses.

Outcomes (issue 16): the hover keeps the vehicle within 5 cm and 3 deg in a 0.2 m/s current;
the push holds 10 +- 0.2 N over [18, 20] s with scheme 2 and the adaptive virtual
decomposition, the vehicle comes back, and (past the window) everything settles by 60 s.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

import uvms_pin
from uvms_pin.analysis.metrics import summarize
from uvms_pin.errors import ModelError
from uvms_pin.model.hydro_estimates import collision_shapes, estimate_from_shapes

from ..conftest import ROOT
from ..outputs.test_viz import embedded_commands

HOVER = ROOT / "configs" / "bluerov2_alpha5_hover.yaml"
PUSH = ROOT / "configs" / "bluerov2_alpha5_push.yaml"
URDF = ROOT / "urdf" / "reach_alpha5.urdf"
#: Reach's links 0-4 are these URDF links (link 4 with the jaws closed)
REACH_LINKS = ("m3_inline_link", "m2_1_1_link", "m2_joint_link", "m2_1_2_link", "m1_link")
FINGERS = ("rs1_130_link", "rs1_139_link")

# "Reach Alpha MKII, Kinematic and Dynamic Properties", Version 7, August 2022 (the copy in
# Robotic-Decision-Making-Lab/reach @ 5e37b9d, datasheets/
# Reach_Alpha_MK2_Kinematic_and_Dynamic_Properties_V007.pdf), as printed.
#: Table 2: mass [kg], COM [mm], I_COM [kg mm^2] (xx, yy, zz, xy, xz, yz; products in the
#: SolidWorks convention, + integral of x y dm), I_Link about the link frame, the same way
TABLE2 = {
    0: (0.234, (-52.425, -7.120, -0.037), (45.012, 393.932, 397.995, 2.832, -4.115, -0.010),
        (56.495, 1043.265, 1059.604, 91.063, -3.655, 0.059)),
    1: (0.161, (7.746, 0.112, 25.038), (109.469, 122.362, 43.987, 0.808, 29.828, 0.544),
        (209.962, 232.445, 53.581, 0.976, 60.874, 1.089)),
    2: (0.38, (73.563, -0.091, -0.734), (82.697, 847.148, 868.483, -74.836, -1.866, 0.317),
        (82.905, 2903.184, 2924.317, -77.380, -22.366, 0.342)),
    3: (0.142, (11.188, -16.660, 0.148), (63.596, 40.651, 75.158, -21.363, -0.802, 0.337),
        (102.986, 58.418, 132.308, -47.813, -0.566, -0.014)),
    4: (0.355, (-0.030, -1.482, -100.881), (615.921, 625.307, 62.574, 0.067, -7.916, -0.428),
        (4233.813, 4242.419, 63.355, 0.083, -6.827, 52.693)),
}
#: Table 3: displaced volume [L] and centre of buoyancy [mm]
TABLE3 = {0: (0.157, (-53, -3, -1)), 1: (0.032, (2, -4, 31)), 2: (0.218, (76, 0, -1)),
          3: (0.032, (2, -4, 29)), 4: (0.134, (0, 0, -97))}
#: Table 1 (standard DH: d [mm], theta offset, a [mm], alpha), theta_c = atan(40 / 145.3)
THETA_C = math.atan2(40.0, 145.3)
DH = ((46.2, math.pi, 20.0, math.pi / 2),
      (0.0, THETA_C - math.pi / 2, math.hypot(40.0, 145.3), math.pi),
      (0.0, THETA_C - math.pi / 2, 20.0, -math.pi / 2),
      (-180.0, math.pi / 2, 0.0, math.pi / 2))


def _rot(axis: str, angle: float) -> np.ndarray:
    return pin.utils.rotate(axis, angle)


#: urdf/README.md: Reach's frame {i} in our link frame (rotation, origin [m])
REACH_FRAMES = {
    "m3_inline_link": (np.eye(3), np.zeros(3)),
    "m2_1_1_link": (_rot("z", math.pi), np.array([0.0, 0.0, -0.014])),
    "m2_joint_link": (_rot("y", THETA_C - math.pi / 2) @ _rot("z", math.pi)
                      @ _rot("x", math.pi / 2), np.zeros(3)),
    "m2_1_2_link": (_rot("x", -math.pi / 2), np.zeros(3)),
    "m1_link": (np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]),
                np.array([0.0, 0.0, -0.033])),
}
#: ... and Reach's joint angles from ours (theta_3's offset is Reach's file's 2.09439 yaw)
JOINT_OFFSETS = (math.pi, 0.0, 0.0, -2.09439)


def _tensor(six) -> np.ndarray:
    """Table 2's (xx, yy, zz, xy, xz, yz) [kg mm^2], SolidWorks products, as a tensor
    [kg m^2] (off-diagonal entries are minus the products)."""
    xx, yy, zz, xy, xz, yz = six
    return 1e-6 * np.array([[xx, -xy, -xz], [-xy, yy, -yz], [-xz, -yz, zz]])


def _links() -> dict[str, ET.Element]:
    return {link.get("name"): link for link in ET.parse(URDF).getroot().findall("link")}


def _inertial(link: ET.Element) -> tuple[float, np.ndarray, np.ndarray]:
    el = link.find("inertial")
    mass = float(el.find("mass").get("value"))
    com = np.array([float(v) for v in el.find("origin").get("xyz").split()])
    assert el.find("origin").get("rpy", "0 0 0").split() == ["0", "0", "0"]
    i = {k: float(v) for k, v in el.find("inertia").attrib.items()}
    tensor = np.array([[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]],
                       [i["ixz"], i["iyz"], i["izz"]]])
    return mass, com, tensor


def _reach_frames(q: np.ndarray) -> list[np.ndarray]:
    """Reach's frames {0}..{4} (Section 2 of the sheet) in our base frame, from Table 1 at
    our joint angles q: {0} is DH {0} turned by pi; {i} is at the origin of DH {i-1},
    turned by its theta."""
    def h(rotation=None, translation=(0.0, 0.0, 0.0)):
        out = np.eye(4)
        out[:3, :3] = np.eye(3) if rotation is None else rotation
        out[:3, 3] = translation
        return out
    theta = np.asarray(q) + np.array(JOINT_OFFSETS)
    dh = [h(_rot("z", math.pi))]                 # DH {0} in our base frame (= Reach {0})
    frames = [dh[0] @ h(_rot("z", math.pi))]
    for (d, offset, a, alpha), th in zip(DH, theta, strict=True):
        turned = dh[-1] @ h(_rot("z", th + offset))
        frames.append(turned)
        dh.append(turned @ h(translation=(0.0, 0.0, d * 1e-3)) @ h(translation=(a * 1e-3,
                  0.0, 0.0)) @ h(_rot("x", alpha)))
    return frames


def _inside(point: np.ndarray, shapes) -> bool:
    for shape in shapes:
        local = shape.placement.actInv(point)
        if shape.kind == "cylinder":
            r, length = shape.dims
            if math.hypot(local[0], local[1]) <= r and abs(local[2]) <= length / 2:
                return True
        elif shape.kind == "box" and np.all(np.abs(local) <= shape.dims / 2):
            return True
    return False


@pytest.fixture(scope="module")
def push_system():
    return uvms_pin.load_system(PUSH)


@pytest.fixture(scope="module")
def push_60s(push_system):
    return uvms_pin.simulate(push_system, duration=60.0)


def test_alpha5_joints_are_reachs(push_system):
    """4 revolute joints E, D, C, B with Reach's limits; the jaws are locked."""
    model = push_system.model
    assert list(model.names)[2:] == ["alpha_axis_e", "alpha_axis_d", "alpha_axis_c",
                                     "alpha_axis_b"]
    # bpl_alpha_description: E [0, 6.3], D [0, 3.8], C [0, 3.5], B [0, 6.2] rad
    np.testing.assert_array_equal(model.lowerPositionLimit[7:], [0.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(model.upperPositionLimit[7:], [6.3, 3.8, 3.5, 6.2])
    assert model.nv == 10


def test_reach_frames_follow_from_the_dh_table():
    """The frame relations of urdf/README.md hold at every pose: Reach's frames built from
    Table 1 (d_0 = 46.2 mm) and Section 2 equal our link frames times REACH_FRAMES, to
    1e-5 rad and 0.8 mm (Reach's own URDF puts joint D 47 mm above the base, the sheet
    46.2 mm: the only disagreement between the two)."""
    model = pin.buildModelFromUrdf(str(URDF))
    data = model.createData()
    rng = np.random.default_rng(0)
    worst = np.zeros(2)
    for _ in range(50):
        q = pin.neutral(model)
        q[:4] = rng.uniform(model.lowerPositionLimit[:4], model.upperPositionLimit[:4])
        pin.framesForwardKinematics(model, data, q)
        for name, reach in zip(REACH_LINKS, _reach_frames(q[:4]), strict=True):
            rotation, origin = REACH_FRAMES[name]
            ours = data.oMf[model.getFrameId(name)]
            worst = np.maximum(worst, [
                np.abs(ours.rotation @ rotation - reach[:3, :3]).max(),
                np.linalg.norm(ours.act(origin) - reach[:3, 3])])
    assert worst[0] < 1e-5 and worst[1] < 0.85e-3, worst


def test_alpha5_inertials_are_reachs_table_2_in_our_frames():
    """Each link's mass, centre of mass and inertia about it are Table 2's, moved by
    REACH_FRAMES (I = R I_Reach R^T, the products of inertia negated), to the sheet's
    digits (1 g, 1 um, 0.001 kg mm^2).  Table 2's I_Link agrees with its I_COM moved by the
    parallel-axis theorem only with + integral of xy dm products (within 1 %: its
    rounding), which is how the sign convention is checked."""
    links = _links()
    for k, name in enumerate(REACH_LINKS):
        mass, com, i_com, i_link = TABLE2[k]
        c = np.array(com) * 1e-3
        parallel = _tensor(i_com) + mass * (c @ c * np.eye(3) - np.outer(c, c))
        assert np.abs(parallel - _tensor(i_link)).max() <= 0.01 * np.abs(_tensor(i_link)).max()
        rotation, origin = REACH_FRAMES[name]
        got_mass, got_com, got_tensor = _inertial(links[name])
        assert got_mass == mass, name
        np.testing.assert_allclose(got_com, rotation @ c + origin, atol=1e-6, err_msg=name)
        np.testing.assert_allclose(got_tensor, rotation @ _tensor(i_com) @ rotation.T,
                                   atol=1e-9, err_msg=name)
    for name in FINGERS:       # in link 4 ("includes interlocking jaws in the closed position")
        assert links[name].find("inertial") is None and not collision_shapes(links[name])


def test_the_arms_centre_of_mass_is_the_sheets_at_any_pose():
    """The whole arm's centre of mass (base housing included) from our URDF and from Table 2
    on Table 1's frames agree within 0.6 mm at the hover's pose and at random poses (the
    0.8 mm of d_0 on the moving 1.038 kg)."""
    model = pin.buildModelFromUrdf(str(URDF))
    data = model.createData()
    rng = np.random.default_rng(1)
    poses = [np.radians([180.0, 60.0, 90.0, 90.0])] + [
        rng.uniform(model.lowerPositionLimit[:4], model.upperPositionLimit[:4])
        for _ in range(20)]
    for q4 in poses:
        q = pin.neutral(model)
        q[:4] = q4
        pin.forwardKinematics(model, data, q)
        # Pinocchio's centerOfMass leaves out the base's own body: sum every joint's
        ours = sum(model.inertias[j].mass * data.oMi[j].act(model.inertias[j].lever)
                   for j in range(model.njoints)) / 1.272
        theirs = sum(TABLE2[k][0] * (f[:3, :3] @ (np.array(TABLE2[k][1]) * 1e-3) + f[:3, 3])
                     for k, f in enumerate(_reach_frames(q4))) / 1.272
        assert np.linalg.norm(ours - theirs) < 0.6e-3, q4


def test_alpha5_mass_and_weight_in_water(push_system):
    """1.272 kg in air (Table 2's five links, the jaws in link 4), 0.573 L displaced (Table
    3): 0.699 kg heavy in the config's fresh water (0.685 kg at 1025 kg/m^3).  Reach's
    meshes enclose 0.563 L (hkolano/arm-kinematics-dynamics' AlphaMeshes, the jaws
    included), 1.8 % less.  The arm's joints carry links 1-4; the base housing is merged
    into the vehicle's body (13.5 kg, von Benzon et al.)."""
    model = push_system.model
    masses = [model.inertias[model.getJointId("alpha_" + j)].mass
              for j in ("axis_e", "axis_d", "axis_c", "axis_b")]
    np.testing.assert_allclose(masses, [TABLE2[k][0] for k in (1, 2, 3, 4)], atol=1e-12)
    arm_mass = pin.computeTotalMass(model) - 13.5
    assert arm_mass == pytest.approx(1.272, abs=1e-9)
    volumes = {b.link: b.volume for b in push_system.hydro.bodies}
    arm_volume = sum(v for link, v in volumes.items() if link.startswith("alpha_"))
    assert arm_volume == pytest.approx(0.573e-3, abs=1e-9)
    assert abs(arm_volume / 0.5626e-3 - 1.0) < 0.02
    rho = push_system.config.system.hydrodynamics.fluid_density
    assert rho == 1000.0
    assert arm_mass - rho * arm_volume == pytest.approx(0.699, abs=1e-9)
    assert arm_mass - 1025.0 * arm_volume == pytest.approx(0.685, abs=5e-4)


def test_alpha5_volumes_are_the_sheets_and_so_are_its_shapes(push_system):
    """Each link's configured volume is Table 3's and its centre of buoyancy Table 3's moved
    by REACH_FRAMES (to the sheet's 1 mm); its collision shapes hold the same volume
    within 5 % (the added mass and drag are estimated from them), their centroid within
    1 mm of it, and its centre of mass lies inside them.  Link 3's Table 3 centre, (2, -4,
    29) mm, lies 29 mm along axis C, outside the 40 mm wide bracket: it is link 1's; link 3
    is the same bracket (Reach's meshes M2-1-1 and M2-1-3 are congruent, 26.90 mL each), so
    its centre is link 1's carried over, (x + 20, -y, 33 - z) mm."""
    links = _links()
    bodies = {b.link: b for b in push_system.hydro.bodies}
    for name in FINGERS:
        assert "alpha_" + name not in bodies
    for k, name in enumerate(REACH_LINKS):
        litres, cob = TABLE3[k]
        rotation, origin = REACH_FRAMES[name]
        body = bodies["alpha_" + name]
        assert body.volume == pytest.approx(litres * 1e-3, abs=1e-12), name
        expected = rotation @ (np.array(cob) * 1e-3) + origin
        if name == "m2_1_2_link":
            assert not _inside(expected, collision_shapes(links[name]))
            one = REACH_FRAMES["m2_1_1_link"][0] @ (np.array(TABLE3[1][1]) * 1e-3) \
                + REACH_FRAMES["m2_1_1_link"][1]
            expected = np.array([one[0] + 0.020, -one[1], 0.033 - one[2]])
        np.testing.assert_allclose(body.center_of_buoyancy, expected, atol=5e-4,
                                   err_msg=name)
        shapes = collision_shapes(links[name])
        estimate = estimate_from_shapes(name, shapes, 1000.0)
        assert abs(estimate.volume / (litres * 1e-3) - 1.0) < 0.05, name
        assert np.linalg.norm(estimate.center_of_buoyancy - body.center_of_buoyancy) < 1e-3
        assert _inside(_inertial(links[name])[1], shapes), name
        assert _inside(body.center_of_buoyancy, shapes), name


def test_massless_fingers_must_stay_locked():
    """The fingers carry nothing of their own (link 4 holds the closed jaws): left free,
    the loader refuses the massless joints instead of building a singular mass matrix."""
    from uvms_pin.model.uvms_model import build_model

    with pytest.raises(ModelError, match="massless"):
        build_model(URDF.read_text(), "end_effector")


def test_hover_keeps_station_in_a_current():
    """2 m deep, 0.2 m/s head current, arm held: within 5 cm and 3 deg over 30 s."""
    result = uvms_pin.simulate(uvms_pin.load_system(HOVER))
    assert result.t[-1] == pytest.approx(30.0)
    assert np.allclose(result.current[-1], [-0.2, 0.0, 0.0])
    displacement = np.linalg.norm(result.eta[:, :3] - result.eta[0, :3], axis=1)
    assert displacement.max() < 0.05
    assert np.degrees(np.abs(result.eta[:, 3:] - result.eta[0, 3:])).max() < 3.0
    np.testing.assert_allclose(np.degrees(result.q[-1]), [180.0, 60.0, 90.0, 90.0], atol=1.0)
    # it settles: still and back at its start over the last 10 s, not held at an offset
    # (measured: home by 10 s, and still there at 120 s)
    late = result.t >= 20.0
    assert np.linalg.norm(result.nu[late, :3], axis=1).max() < 1e-4
    assert displacement[late].max() < 1e-3
    # the current's drag is held by the horizontal thrusters: X_u u + X_uu u^2 of the
    # paper's vehicle at 0.2 m/s is 8.4 N, the arm adds a little (the front pair faces
    # backwards, the aft pair forwards: surge = (-u1 - u2 + u3 + u4) / sqrt 2)
    horizontal = result.thrust[-1, :4] @ np.array([-1, -1, 1, 1]) / math.sqrt(2)
    assert 8.4 <= horizontal <= 10.0


def test_push_holds_10N_and_the_vehicle_recovers(push_60s):
    result = push_60s
    t, f = result.t, result.f_contact
    window = (t >= 18.0) & (t <= 20.0)
    assert np.all(np.abs(f[window, 2] - 10.0) <= 0.2)
    assert np.abs(f[window, :2]).max() < 1e-9             # a frictionless floor
    displacement = np.linalg.norm(result.eta[:, :3] - result.eta[0, :3], axis=1)
    k20 = np.searchsorted(t, 20.0)
    assert displacement[:k20].max() > 5e-4                # the impact moves it ...
    assert displacement[k20] < 0.5 * displacement[:k20].max()   # ... and it comes back


def test_push_settles_past_the_window(push_60s):
    """Over [55, 60] s: the force at 10 +- 0.02 N, the vehicle still, no drift."""
    result = push_60s
    t = result.t
    late = t >= 55.0
    assert np.abs(result.f_contact[late, 2] - 10.0).max() < 0.02
    assert np.linalg.norm(result.nu[late, :3], axis=1).mean() < 1e-4
    displacement = np.linalg.norm(result.eta[:, :3] - result.eta[0, :3], axis=1)
    assert displacement[late].max() < 1e-3
    assert np.degrees(np.abs(result.eta[late, 3:5])).max() < 0.5
    summary = summarize(result)
    # the run's step-by-step count (tests/case_study/test_bluerov2.py checks it against a known
    # saturation); the push stays within the limits, so it is 0
    assert summary["thruster_saturation_time_s"] == result.meta["thruster_saturation_time_s"]
    assert summary["thruster_saturation_time_s"] == float(result.thrust_saturated.sum()) == 0.0


def test_push_thrusts_stay_within_the_T200_limits(push_60s):
    """The T200's at 16 V: 5.25 and 4.1 kgf (51.5 and 40.2 N) in Blue Robotics' technical
    details, 51.44 and 39.91 N at 1900 and 1100 us in its performance table (the `t200`
    model): within 1 % of each other."""
    limits = push_60s.meta["thrust_limits"]
    forward, reverse = np.array(limits["forward"]), np.array(limits["reverse"])
    assert forward.shape == reverse.shape == (8,)
    np.testing.assert_allclose(forward, 51.5, rtol=0.01)
    np.testing.assert_allclose(reverse, 40.2, rtol=0.01)
    thrust = push_60s.thrust
    assert np.all(thrust <= forward + 1e-9) and np.all(thrust >= -reverse - 1e-9)


def test_push_cli_writes_the_paper_runs_outputs(tmp_path):
    out = tmp_path / "push"
    proc = subprocess.run([sys.executable, "-m", "uvms_pin.cli", "run", str(PUSH), "--out",
                           str(out)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    names = {p.name for p in out.iterdir()}
    assert {"results.npz", "summary.json", "replay.html", "fig_force_errors.png",
            "fig_configuration.png", "fig_inputs.png"} <= names
    summary = json.loads((out / "summary.json").read_text())
    assert "thruster_saturation_time_s" in summary
    # the replay draws the URDFs' own shapes: every visual, as the box or cylinder it is
    commands = embedded_commands((out / "replay.html").read_text(encoding="utf-8"))
    drawn = {c["path"]: c["object"]["geometries"][0]["type"] for c in commands
             if c["type"] == "set_object" and "/robot/visuals/" in c["path"]}
    visuals = uvms_pin.load_system(PUSH).uvms.build_geometry("visual").geometryObjects
    expected = {f"/meshcat/uvms_ned/robot/visuals/{g.name}":
                {"Cylinder": "CylinderGeometry", "Box": "BoxGeometry"}[
                    type(g.geometry).__name__] for g in visuals}
    assert len(expected) == 22                 # 14 on the vehicle (8 thrusters), 8 on the arm
    assert drawn == expected

