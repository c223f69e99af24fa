"""The static feasibility check (uvms_pin.analysis.feasibility; issue 23 section 3, issue 24
case 5):
can the thrusters and joint motors hold the system still?

The support function and the zonotope gauge are checked against hand-worked cases and a
brute force (random thrusts in the box, and the bounded least squares of qpsolvers/daqp);
the hold's sign against the forward dynamics and a run's steady thrust; the verdicts on
the shipped configs and on arms from example-robot-data mounted on the BlueROV2 Heavy.
"""

from __future__ import annotations

import copy
import math
import re
import warnings

import numpy as np
import pytest

import uvms_pin
from uvms_pin.analysis.buoyancy import BuoyancyWarning
from uvms_pin.analysis.feasibility import FeasibilityWarning, check_feasibility, describe_direction
from uvms_pin.analysis.mission_targets import mission_target_state
from uvms_pin.analysis.thrust_envelope import ThrusterEnvelope, support_function
from uvms_pin.errors import ConfigError, FeasibilityError
from uvms_pin.model.urdf_checks import example_robot_data_share

from ..conftest import CONFIGS, ERD

SHIPPED = sorted(CONFIGS.glob("*.yaml"))
BLUEROV2_ARMS = {   # example-robot-data arm: (urdf, end effector, locked joints)
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0", {}),
    "bravo7": ("bravo7_description/urdf/bravo7_gripper.urdf", "grasping_poing",
               {"bravo_finger1_joint": 0.0, "bravo_finger2_joint": 0.0}),
    "so101": ("so_arm_description/urdf/so101.urdf", "gripper_frame_link", {"gripper": 0.0}),
}


def _raw(name: str) -> dict:
    """A shipped config's mapping (``extends`` resolved), to edit."""
    return copy.deepcopy(dict(uvms_pin.load_config(CONFIGS / name).raw))


def _load(cfg: dict) -> uvms_pin.System:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return uvms_pin.load_system(uvms_pin.load_config(cfg, base_dir=CONFIGS))


def _check(system: uvms_pin.System):
    """check_feasibility and the warnings it issued, by category."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        report = check_feasibility(system)
    found: dict[type, list[str]] = {}
    for w in caught:
        found.setdefault(w.category, []).append(str(w.message))
    return report, found


def _push(force_z: float, **actuators) -> uvms_pin.System:
    cfg = _raw("bluerov2_alpha5_push.yaml")
    cfg["name"] = f"push_{force_z:g}"
    cfg["control"]["mission"]["force"] = [0.0, 0.0, force_z]
    cfg["system"]["actuators"].update(actuators)
    return _load(cfg)


def _arm_on_bluerov2(arm: str, joints_deg: list[float]) -> dict:
    """An example-robot-data arm (ROS convention) under the BlueROV2 Heavy's bow, where
    configs/bluerov2_alpha5_hover.yaml mounts the Alpha 5, hanging down; station keeping
    with the vehicle's levels of the hover config."""
    urdf, ee, locked = BLUEROV2_ARMS[arm]
    share = example_robot_data_share()
    assert share is not None and (share / "robots" / urdf).is_file(), urdf
    cfg = _raw("bluerov2_alpha5_hover.yaml")
    cfg["name"] = f"{arm}_on_bluerov2"
    cfg["system"]["arm"] = {"urdf": ERD + urdf, "convention": "ros",
                            "xyz": [0.22, 0.0, 0.15], "rpy_deg": [180.0, 0.0, 0.0],
                            "prefix": "arm_", "locked_joints": locked}
    cfg["system"]["end_effector"] = "arm_" + ee
    hydro = cfg["system"]["hydrodynamics"]
    hydro["links"] = {k: v for k, v in hydro["links"].items() if not k.startswith("alpha_")}
    cfg["initial_state"]["joints_deg"] = joints_deg
    cfg["control"]["ik"]["levels"] = cfg["control"]["ik"]["levels"][:2]  # vehicle pose
    return cfg


# ----------------------------------------------------------------- the support function

def test_support_function_of_one_thruster_by_hand():
    """One thruster along +x at the origin, 50 N forward, 20 N reverse: h(+x) = 50,
    h(-x) = 20, nothing across it, and h is positively homogeneous."""
    B = np.array([[1.0, 0, 0, 0, 0, 0]]).T
    fwd, rev = np.array([50.0]), np.array([20.0])
    e = np.eye(6)
    assert support_function(B, fwd, rev, e[0]) == 50.0
    assert support_function(B, fwd, rev, -e[0]) == 20.0
    assert support_function(B, fwd, rev, e[1]) == 0.0
    assert support_function(B, fwd, rev, 3 * e[0] + e[1]) == 150.0


def test_support_function_of_two_opposed_thrusters_with_asymmetric_limits():
    """t1 along +x (50 N fwd, 20 N rev), t2 along -x (30 N fwd, 10 N rev), both on the x
    axis: +x gets t1 forward and t2 reversed, 50 + 10 = 60 N; -x gets 20 + 30 = 50 N."""
    B = np.zeros((6, 2))
    B[0] = [1.0, -1.0]
    fwd, rev = np.array([50.0, 30.0]), np.array([20.0, 10.0])
    np.testing.assert_array_equal(support_function(B, fwd, rev, np.array([[1.0, 0, 0, 0, 0, 0],
                                                                          [-1.0, 0, 0, 0, 0, 0]])),
                                  [60.0, 50.0])


def _random_envelope(rng, p: int = 8) -> ThrusterEnvelope:
    B = rng.normal(size=(6, p))
    return ThrusterEnvelope(B, rng.uniform(10, 60, p), rng.uniform(5, 50, p))


def test_support_function_against_brute_force(rng):
    """h(d) bounds d . B u for every u in the box, and the vertex u_i = fwd_i (c_i > 0)
    or -rev_i attains it: exact to rounding (1e-12 relative)."""
    env = _random_envelope(rng)
    u = rng.uniform(-env.reverse, env.forward, size=(20000, env.B.shape[1]))
    for d in rng.normal(size=(50, 6)):
        h = env.support(d)
        assert np.max((env.B @ u.T).T @ d) <= h * (1 + 1e-12)
        c = env.B.T @ d
        vertex = np.where(c > 0, env.forward, -env.reverse)
        assert d @ env.B @ vertex == pytest.approx(h, rel=1e-12)


def test_gauge_is_exact_on_an_axis_aligned_box():
    """B = I: P is the box [-rev, fwd], gamma(w) = max_i w_i / fwd_i or -w_i / rev_i, and
    w0 + s a leaves it where the first component reaches its bound."""
    fwd, rev = np.arange(1.0, 7.0) * 10, np.arange(1.0, 7.0) * 5
    env = ThrusterEnvelope(np.eye(6), fwd, rev)
    w = np.array([5.0, -4.0, 12.0, 0.0, -20.0, 30.0])
    expected = max(np.max(np.where(w >= 0, w / fwd, -w / rev)), 0.0)
    gamma, d = env.gauge(w)
    assert gamma == pytest.approx(expected, rel=1e-12)   # 20 / 25 on axis 4
    assert describe_direction(d) == "pitch (-, bow down)"
    s, _ = env.largest_scale(np.zeros(6), np.array([0, 0, 1.0, 0, 0, 0]))
    assert s == pytest.approx(30.0, rel=1e-12)
    s, _ = env.largest_scale(np.array([0, 0, 10.0, 0, 0, 0]), np.array([0, 0, -1.0, 0, 0, 0]))
    assert s == pytest.approx(10.0 + 15.0, rel=1e-12)


def test_gauge_agrees_with_bounded_least_squares(rng):
    """Inside (gamma <= 1) exactly when daqp's bounded least squares reproduces w; every
    B u with u in the box has gamma <= 1, and w / gamma is on the boundary (some thrust
    at its limit).  Points within 1e-3 of the boundary are left out (the QP's tolerance)."""
    from qpsolvers import solve_ls

    env = _random_envelope(rng)
    p = env.B.shape[1]
    u = rng.uniform(-env.reverse, env.forward, size=(500, p))
    assert max(env.gauge(env.B @ ui)[0] for ui in u) <= 1 + 1e-9
    tested = {True: 0, False: 0}
    for w in rng.normal(scale=60.0, size=(300, 6)):
        gamma, _ = env.gauge(w)
        if abs(gamma - 1) < 1e-3:
            continue
        x = solve_ls(env.B, w, lb=-env.reverse, ub=env.forward, solver="daqp")
        reached = np.linalg.norm(env.B @ x - w) < 1e-6 * np.linalg.norm(w)
        assert reached == (gamma < 1), (gamma, np.linalg.norm(env.B @ x - w))
        tested[reached] += 1
        # the boundary point: the least-squares thrusts of w / gamma touch a limit
        xb = solve_ls(env.B, w / gamma, lb=-env.reverse, ub=env.forward, solver="daqp")
        assert np.linalg.norm(env.B @ xb - w / gamma) < 1e-6 * np.linalg.norm(w / gamma)
    assert min(tested.values()) > 20


def test_bluerov2_vertical_capacity_is_directional():
    """Issue 24 case 5: the four vertical T200s face down (body +z, as ArduSub drives
    them), so a downward force takes them forward, 4 x 51.44 N, and an upward one in
    reverse, 4 x 39.91 N (the T200 table at 16 V)."""
    system = _load(_raw("bluerov2_heavy.yaml"))
    thrusters = system.config.system.actuators.thrusters
    down = [i for i, t in enumerate(thrusters) if tuple(t.direction) == (0.0, 0.0, 1.0)]
    assert len(down) == 4
    actuators = uvms_pin.physics.actuators.Actuators(system.config.system.actuators, system.nv)
    env = ThrusterEnvelope.from_actuators(actuators)
    down_cap, up_cap = env.axis_capacity()[:, 2]
    assert down_cap == pytest.approx(actuators.max_thrust[down].sum(), rel=1e-12)  # 205.7
    assert up_cap == pytest.approx(actuators.max_reverse_thrust[down].sum(), rel=1e-12)
    assert down_cap == pytest.approx(205.74, abs=0.01) and up_cap == pytest.approx(159.63,
                                                                                     abs=0.01)


# ----------------------------------------------------------------- the hold and its sign

def test_the_hold_balances_the_dynamics_with_current_and_contact():
    """tau = g + current load + J_pos^T f_d gives zeta_dot = 0 when the environment pushes
    back with -f_d (eq. 9-11): at the push's mission target (off the floor, so the plane
    adds nothing) and at the hover's start in its 0.2 m/s current."""
    system = _push(10.0)
    report = check_feasibility(system)
    target = report.checks[-1]
    assert target.label == "mission target" and target.force.tolist() == [0, 0, 10.0]
    assert not system.contact_forces(target.state).any()
    zeta_dot = system.forward_dynamics(target.state, target.needed, tip_force=-target.force)
    np.testing.assert_allclose(zeta_dot, 0.0, atol=1e-9)
    hover = _load(_raw("bluerov2_alpha5_hover.yaml"))
    start = check_feasibility(hover).checks[0]
    assert start.current[0] > 8.0     # the head current's drag, held by surge thrust
    np.testing.assert_allclose(hover.forward_dynamics(start.state, start.needed), 0.0,
                               atol=1e-9)


def test_the_hold_is_the_steady_thrust_of_a_push_run():
    """The push (10 N down) run's last 2 s: the applied generalized force equals the hold
    at the recorded states with the measured contact force (the vehicle is still there:
    the residual M zeta_dot + C zeta + D zeta is below 0.02 N and 0.01 N m)."""
    system = _push(10.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        result = uvms_pin.simulate(system)
    last = np.flatnonzero(result.t >= result.t[-1] - 2.0)
    hold = []
    for k in last[::20]:
        state = system.state(result.eta[k], result.q[k])
        f = result.f_contact[k].reshape(-1, 3).sum(axis=0)
        hold.append(system.bias_forces(state) + system.end_effector_jacobian(state).T @ f)
    applied = result.tau_applied[last[::20]]
    np.testing.assert_allclose(np.mean(hold, axis=0)[:3], applied.mean(axis=0)[:3], atol=0.02)
    np.testing.assert_allclose(np.mean(hold, axis=0)[3:], applied.mean(axis=0)[3:], atol=0.01)


def test_mission_target_reads_the_levels_targets():
    """The vehicle goes to its frame_position / frame_orientation targets, a joint to its
    joint task's target (a higher level wins), a roll range clamps the start's roll."""
    cfg = _raw("bluerov2_alpha5_hover.yaml")
    cfg["control"]["mission"]["position"] = None
    levels = cfg["control"]["ik"]["levels"]
    levels[0]["params"]["target"] = [0.5, -0.2, 3.0]
    yaw = math.radians(30.0)
    levels[1]["params"]["target"] = [0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]
    levels[2]["params"]["target_deg"] = 150.0
    levels.append({"task": "joint", "params": {"joint": 0, "target_deg": 100.0}})
    levels.append({"task": "roll_pitch_range", "params": {"limit_deg": 5.0}})
    cfg["initial_state"]["attitude_deg"] = [0.0, 0.0, 0.0]
    system = _load(cfg)
    eta, joints = uvms_pin.physics.kinematics.pin_q_to_paper(mission_target_state(system).q_pin)
    np.testing.assert_allclose(eta, [0.5, -0.2, 3.0, 0.0, 0.0, yaw], atol=1e-12)
    np.testing.assert_allclose(np.degrees(joints), [150.0, 60.0, 90.0, 90.0], atol=1e-12)
    paper = _load(_raw("paper_scheme1.yaml"))           # roll 15 deg; range 10 - 1 deg
    eta, _ = uvms_pin.physics.kinematics.pin_q_to_paper(mission_target_state(paper).q_pin)
    np.testing.assert_allclose(np.degrees(eta[3:5]), [9.0, 0.0], atol=1e-12)


# ----------------------------------------------------------------- the verdicts

@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_every_shipped_config_can_be_held(path):
    system = _load(_raw(path.name))
    report, found = _check(system)
    assert report.feasible and FeasibilityWarning not in found, report.lines()
    assert report.lines()[-1] == "feasible"


@pytest.mark.parametrize("name", ["bluerov2_alpha5_push.yaml", "paper_scheme1.yaml"])
def test_no_buoyancy_warning_on_the_shipped_arms(name):
    """The Alpha 5 (volumes from Reach's numbers) and the paper's arm (estimated)."""
    _, found = _check(_load(_raw(name)))
    assert BuoyancyWarning not in found, found.get(BuoyancyWarning)


def test_push_at_150_n_is_refused_by_its_pitch_moment():
    """f_d = 150 N down, 0.42 m ahead of the vehicle's centre: the hold needs 61 N m bow
    down, beyond the 33 N m the thrusters can give (the vertical ones are only 0.12 m
    from it).  Refusing is right: run, this push saturates the thrusters for 89 % of its
    20 s and reaches 45.6 N, the vehicle pitched 5 deg and the arm folded."""
    with pytest.raises(FeasibilityError) as err:
        _check(_push(150.0))
    message = str(err.value)
    assert "<dict 'push_150'>" in message and "at the mission target" in message
    assert "pitch (-, bow down) needs 60.9 of at most 33.0 N m" in message
    at_most = float(re.search(r"hold at most ([\d.]+) N along key 'control.mission.force'",
                              message).group(1))
    assert 30.0 < at_most < 60.0                       # 51.1 N
    # the largest force is the boundary: just below it passes (with a warning), above not
    report, found = _check(_push(0.995 * at_most))
    assert report.feasible and FeasibilityWarning in found
    assert report.max_force == pytest.approx(at_most, abs=0.06)
    with pytest.raises(FeasibilityError):
        _check(_push(1.005 * at_most))


def test_push_at_300_n_is_refused_by_the_downward_capacity():
    """Issue 24 case 5: 300 N down passes the sum of the thrusters' limits (412 N) but not
    the downward capacity, the four verticals' forward thrust (4 x 51.44 N)."""
    system = _push(300.0)
    vertical = [i for i, t in enumerate(system.config.system.actuators.thrusters)
                if t.direction[2] != 0]
    actuators = uvms_pin.physics.actuators.Actuators(system.config.system.actuators, system.nv)
    down = actuators.max_thrust[vertical].sum()
    with pytest.raises(FeasibilityError) as err:
        check_feasibility(system)
    assert f"heave (+z, down) needs 292.2 of at most {down:.1f} N" in str(err.value)


def test_ur5_on_the_bluerov2_is_refused_naming_pitch_and_the_numbers():
    """The UR5 (21 kg in air, 60 N heavy in water with its estimated volumes) held out at
    its zero pose under the bow: the pitch moment (bow up, 22.9 N m with the surge thrust
    that holds the current) is beyond what the thrusters give along that direction, and
    bounded least squares (qpsolvers/daqp) cannot reproduce the wrench either."""
    from qpsolvers import solve_ls

    system = _load(_arm_on_bluerov2("ur5", [0.0] * 6))
    with pytest.raises(FeasibilityError) as err:
        check_feasibility(system)
    message = str(err.value)
    assert "initial state (also the mission target)" in message
    assert "short along pitch (+, bow up)" in message
    needed, available = map(float, re.search(
        r"needs ([\d.]+) N m along it, they give at most ([\d.]+) N m", message).groups())
    assert needed > available > 0
    act = uvms_pin.physics.actuators.Actuators(system.config.system.actuators, system.nv)
    w = system.bias_forces(system.initial_state())[:6]
    u = solve_ls(act.B, w, lb=-act.max_reverse_thrust, ub=act.max_thrust, solver="daqp")
    assert np.linalg.norm(act.B @ u - w) > 0.1


def test_bravo7_on_the_bluerov2_can_be_held_and_its_light_links_are_warned_about():
    """The Bravo 7 (its URDF's 7.5 kg in air, near neutral with its hull volumes) needs 9 %
    of the thrusters; its massless jaws and sensor, and link3 (399 kg/m^3), are warned
    about."""
    report, found = _check(_load(_arm_on_bluerov2("bravo7", [0, 30, 60, 0, 30, 0])))
    assert report.feasible and FeasibilityWarning not in found
    assert report.checks[0].utilisation < 0.2
    buoyancy = "\n".join(found[BuoyancyWarning])
    assert "link 'arm_link3'" in buoyancy and "link 'arm_force_torque_sensor' has no mass" \
        in buoyancy


def test_so101_buoyancy_warning_names_the_link_and_how_to_give_its_volume():
    cfg = _arm_on_bluerov2("so101", [0.0] * 5)
    _, found = _check(_load(cfg))
    base = [m for m in found[BuoyancyWarning] if "'arm_base_link'" in m]
    assert len(base) == 1
    assert "0.147 kg" in base[0] and "5.1 N" in base[0] and "3.5 times" in base[0]
    assert "system.hydrodynamics.links.arm_base_link.volume" in base[0]
    cfg["system"]["hydrodynamics"]["links"]["arm_base_link"] = {"volume": 1.0e-4}
    _, found = _check(_load(cfg))
    assert not any("'arm_base_link'" in m for m in found.get(BuoyancyWarning, []))


def test_joint_torque_limit_refuses_and_warns():
    """The push's hold needs 1.71 N m at joint 2 (the arm against the floor's 10 N):
    refused under a 1.5 N m limit, warned under 2 N m (85 %), silent under 5 N m."""
    system = _push(10.0)
    need = abs(check_feasibility(system).checks[-1].needed[6 + 2])
    assert need == pytest.approx(1.71, abs=0.01)
    with pytest.raises(FeasibilityError, match=r"joint 2 \(alpha_axis_c\) needs .* beyond key "
                       r"'system.actuators.joint_torque_limit' = 1.5 N m"):
        check_feasibility(_push(10.0, joint_torque_limit=1.5))
    _, found = _check(_push(10.0, joint_torque_limit=2.0))
    assert any("joint 2 (alpha_axis_c) needs 1.7 N m, 85 %" in m
               for m in found[FeasibilityWarning])
    _, found = _check(_push(10.0, joint_torque_limit=5.0))
    assert FeasibilityWarning not in found


def test_feasibility_error_is_a_config_error():
    assert issubclass(FeasibilityError, ConfigError)


def test_an_infeasible_report_can_be_printed_instead_of_raised():
    """``raise_on_error=False`` returns the report (what ``uvms-pin check`` prints); the
    raised error carries the same report; ``as_dict`` is JSON-ready."""
    import json

    system = _push(300.0)
    report = check_feasibility(system, raise_on_error=False)
    assert not report.feasible and report.lines()[-1] == "infeasible"
    assert any(line.startswith("refused: at the mission target") for line in report.lines())
    with pytest.raises(FeasibilityError) as err:
        check_feasibility(system)
    assert err.value.report.errors == report.errors
    data = json.loads(json.dumps(report.as_dict()))
    assert data["feasible"] is False and data["max_force_n"] == pytest.approx(
        report.max_force)
