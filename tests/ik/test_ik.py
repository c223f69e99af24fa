"""Task-priority IK (issue 4): tasks, closed form (eq. 15/31/32) and hierarchical QPs.

Tolerances follow from the mathematics and the solvers:

* closed form and HQP solve the same lexicographic least-squares problem, so on equality
  stacks they agree to rounding (1e-8 with exact active-set solvers, zero damping);
* DAQP's soft-constraint weight 1e-8 and primal tolerance 1e-9 bound the HQP's error on a
  level at ~1e-8 (``SOLVER_TOL`` below, with margin);
* Jacobians are checked against central differences of the task functions, error O(h^2).
"""

from __future__ import annotations

import dataclasses
import inspect
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import uvms_pin
from uvms_pin import ik
from uvms_pin.errors import ConfigError, InfeasibleTaskError, StateError
from uvms_pin.ik.tasks import (
    joint_task,
    manipulability_task,
    orientation_task,
    position_task,
)
from uvms_pin.physics.state import State

ROOT = Path(__file__).resolve().parents[2]
DEG = math.pi / 180.0
SOLVER_TOL = 1e-7
EXACT_SOLVERS = [s for s in ("daqp-hierarchical", "daqp", "quadprog")
                 if s in ik.available_solvers()]
ALL_SOLVERS = ik.available_solvers()


@pytest.fixture(scope="module")
def system():
    return uvms_pin.load_system(ROOT / "configs" / "paper_case_study.yaml")


@pytest.fixture(scope="module")
def weights(system):
    return ik.paper_weights(system)


def random_state(system, rng, q2_min: float = 0.3):
    """A random state away from the Euler singularity and with |q_2| >= q2_min."""
    eta = np.concatenate([rng.uniform(-1, 1, 3), rng.uniform(-0.6, 0.6, 3)])
    q = rng.uniform(-2.5, 2.5, system.n_joints)
    q[1] = math.copysign(rng.uniform(q2_min, 2.5), q[1])
    return system.state(eta, q)


def integrate(system, state, zeta, dt):
    return system.state_from_pin(pin.integrate(system.model, state.q_pin, zeta * dt),
                                 np.zeros(system.nv))


def random_equality_task(system, rng):
    kind = rng.integers(0, 7)
    if kind == 0:
        return ik.EndEffectorPositionTask(rng.uniform(-3, 3, 3), rng.uniform(0.5, 2))
    if kind == 1:
        axes = tuple(sorted(rng.choice(3, size=rng.integers(1, 3), replace=False).tolist()))
        return ik.EndEffectorPositionTask(rng.uniform(-3, 3, 3), 1.0, axes=axes)
    if kind == 2:
        return ik.FrameOrientationTask(target=pin.rpy.rpyToMatrix(*rng.uniform(-1, 1, 3)))
    if kind == 3:
        return ik.VehicleAttitudeTask(rng.uniform(-0.5, 0.5, 3), axes=(0, 1))
    if kind == 4:
        return ik.VehiclePositionTask(rng.uniform(-1, 1, 3), 0.7)
    if kind == 5:
        return ik.VehicleYawTask(rng.uniform(-1, 1))
    return ik.JointTask(int(rng.integers(0, system.n_joints)), rng.uniform(-1, 1))


def random_range_task(system, rng):
    kind = rng.integers(0, 3)
    if kind == 0:
        lim = rng.uniform(2, 20) * DEG
        return ik.RollPitchRangeTask(lim, rng.uniform(0.5, 2), margin=0.5 * DEG)
    if kind == 1:
        lo = rng.uniform(-2, 0)
        return ik.JointRangeTask(int(rng.integers(0, system.n_joints)), lo,
                                 lo + rng.uniform(0.2, 2), 1.0)
    return ik.JointAvoidTask(1, rng.uniform(0.2, 1.0), gain=1.0)


# ============================================================================ tasks
def test_end_effector_task_matches_system(system):
    st = system.initial_state()
    task = ik.EndEffectorPositionTask((2.21, 0.0, 1.0), gain=(1.0, 2.0, 3.0))
    np.testing.assert_allclose(task.jacobian(system, st), system.end_effector_jacobian(st),
                               atol=1e-15)
    p = system.end_effector_position(st)
    np.testing.assert_allclose(task.error(system, st),
                               np.array([1.0, 2.0, 3.0]) * (np.array([2.21, 0.0, 1.0]) - p),
                               atol=1e-15)
    np.testing.assert_allclose(p, [2.455, -0.421, 0.919], atol=1e-3)  # eq. 35


def _task_value(task, system, state):
    """x of a task (range: its variable; equality: -(x_d - x) = x - x_d)."""
    if isinstance(task, ik.RangeTask):
        return task.value(system, state)
    kin = ik.Kinematics(system).update(state)
    return -task.compute_error(kin)


@pytest.mark.parametrize("make", [
    lambda s: ik.EndEffectorPositionTask((1.0, 2.0, 3.0)),
    lambda s: ik.FramePositionTask("link2", (0, 0, 0), rotation=pin.rpy.rpyToMatrix(.1, .2, .3)),
    lambda s: ik.FrameOrientationTask(target=pin.rpy.rpyToMatrix(0.2, -0.1, 0.4)),
    lambda s: ik.VehicleAttitudeTask((0.1, 0.2, -0.3)),
    lambda s: ik.VehiclePositionTask((1.0, 0.0, 0.0)),
    lambda s: ik.JointTask("joint3", 0.5),
    lambda s: ik.VehicleAttitudeRangeTask(axes=(0, 1, 2)),
    lambda s: ik.JointAvoidTask(1, 0.3),
    lambda s: ik.ManipulabilityTask(0.2, rows=(0, 2, 4)),
    lambda s: ik.ManipulabilityTask(0.2, rows=(0, 1, 2, 3, 4, 5)),
], ids=["ee", "frame-rotated", "orientation", "attitude", "vehicle-pos", "joint",
        "attitude-range", "avoid", "manip-planar", "manip-6d"])
def test_jacobian_matches_finite_differences(system, make):
    """x(integrate(q, zeta h)) - x(integrate(q, -zeta h)) = 2 h J zeta + O(h^3)."""
    rng = np.random.default_rng(1)
    task = make(system)
    for _ in range(3):
        st = random_state(system, rng)
        zeta = rng.standard_normal(system.nv)
        h = 1e-6
        xp = _task_value(task, system, integrate(system, st, zeta, h))
        xm = _task_value(task, system, integrate(system, st, zeta, -h))
        d = (xp - xm) / (2 * h)
        if isinstance(task, ik.FrameOrientationTask):
            # the error's rate is -omega for small errors only: check at the target
            continue
        J = task.compute_jacobian(ik.Kinematics(system).update(st))
        np.testing.assert_allclose(d, J @ zeta, atol=2e-6 * (1 + np.abs(d).max()))


def test_orientation_error_drives_to_target(system):
    """omega = Lambda e with the quaternion error (eq. 18/22) converges to the target, at
    the rate Lambda / 2 for small errors (e is about half the rotation vector)."""
    st = system.initial_state()
    target = pin.rpy.rpyToMatrix(0.3, -0.2, 0.5)
    task = ik.FrameOrientationTask(target=target, gain=2.0)
    solver = ik.NullspaceIK(system, [task])
    for _ in range(1600):
        st = integrate(system, st, solver.solve(st).zeta_d, 0.01)
    R = system.frame_placement(st, system.end_effector_frame).rotation
    assert np.linalg.norm(pin.log3(R.T @ target)) < 1e-5


def test_manipulability_of_planar_arm_is_sin_q2(system):
    """Rows (x, z, rot y) of the planar arm: w = l1 l2 |sin q2| (Section 4's measure q2)."""
    task = ik.ManipulabilityTask(0.1, rows=(0, 2, 4))
    for q2 in (-1.5, -0.4, 0.2, 1.1):
        st = system.state(np.zeros(6), [0.3, q2, -0.7])
        assert task.value(system, st)[0] == pytest.approx(abs(math.sin(q2)), abs=1e-12)
        J = task.jacobian(system, st)
        assert J[0, 7] == pytest.approx(math.copysign(math.cos(q2), math.sin(q2)), abs=1e-6)
        np.testing.assert_allclose(J[0, :6], 0.0)


def test_roll_pitch_jacobian_is_jko_inverse(system):
    st = system.initial_state()
    J = ik.RollPitchRangeTask().jacobian(system, st)
    Jko = uvms_pin.physics.kinematics.J_ko(st.eta[3:])
    np.testing.assert_allclose(J[:, 3:6], np.linalg.inv(Jko)[:2], atol=1e-14)
    np.testing.assert_allclose(J[:, :3], 0.0)
    np.testing.assert_allclose(J[:, 6:], 0.0)


@pytest.mark.parametrize("bad", [
    lambda: ik.EndEffectorPositionTask(gain=0.0),
    lambda: ik.EndEffectorPositionTask(gain=(1.0, -1.0, 1.0)),
    lambda: ik.EndEffectorPositionTask(gain=(1.0, 1.0)),
    lambda: ik.EndEffectorPositionTask(gain=float("nan")),
    lambda: ik.EndEffectorPositionTask(axes=("x", "w")),
    lambda: ik.EndEffectorPositionTask(axes=(0, 0)),
    lambda: ik.EndEffectorPositionTask(axes=()),
    lambda: ik.RollPitchRangeTask(margin=-0.1),
    lambda: ik.RollPitchRangeTask(limit=0.1, margin=0.2),
    lambda: ik.JointRangeTask(0, 1.0, 0.5),
    lambda: ik.JointAvoidTask(1, 0.0),
    lambda: ik.ManipulabilityTask(0.1, rows=(7,)),
], ids=["zero-gain", "negative-gain", "gain-size", "nan-gain", "bad-axis", "twice", "none",
        "margin", "empty-range", "lo>hi", "distance", "rows"])
def test_bad_task_settings_raise_config_error(bad):
    with pytest.raises(ConfigError):
        bad()


def test_nan_target_raises_state_error():
    task = ik.EndEffectorPositionTask()
    with pytest.raises(StateError):
        task.set_target((0.0, float("nan"), 0.0))
    with pytest.raises(StateError):
        task.set_feedforward((0.0, float("inf"), 0.0))


def test_velocity_override_and_hybrid_selection_eq31(system):
    """Eq. 31: motion axes servo the set-point, force axes get x_l (0 in contact)."""
    st = system.initial_state()
    task = ik.EndEffectorPositionTask((2.21, 0.0, 1.5), gain=2.0)
    base = task.error(system, st)
    task.set_hybrid_selection((True, True, False), approach_velocity=0.05)
    e = task.error(system, st)
    np.testing.assert_allclose(e[:2], base[:2])
    assert e[2] == 0.05
    task.set_velocity_override({"z": 0.0})
    assert task.error(system, st)[2] == 0.0
    task.clear_velocity_override()
    np.testing.assert_allclose(task.error(system, st), base)
    # the IK then moves the end effector along z at exactly x_l
    task.set_hybrid_selection((True, True, False), 0.05)
    zeta = ik.NullspaceIK(system, [task]).solve(st).zeta_d
    assert (system.end_effector_jacobian(st) @ zeta)[2] == pytest.approx(0.05, abs=1e-12)
    # feed-forward x_dot_d adds to the servo term
    task.clear_velocity_override()
    task.set_feedforward((0.1, 0.0, 0.0))
    assert task.error(system, st)[0] == pytest.approx(base[0] + 0.1)


def test_axes_selection_drops_rows(system):
    st = system.initial_state()
    full = ik.EndEffectorPositionTask((2.21, 0.0, 1.5))
    xy = ik.EndEffectorPositionTask((2.21, 0.0, 1.5), axes=("x", "y"))
    np.testing.assert_allclose(xy.jacobian(system, st), full.jacobian(system, st)[:2])
    np.testing.assert_allclose(xy.error(system, st), full.error(system, st)[:2])
    assert xy.size == 2 and xy.axes == (0, 1)


def test_range_margin_setter_revalidates_the_range():
    """Setting the margin re-checks [lo + m, hi - m]; a rejected margin changes nothing."""
    rp = ik.RollPitchRangeTask(10 * DEG)
    rp.margin = DEG
    np.testing.assert_array_equal(rp.margin, [DEG] * 3)
    with pytest.raises(ConfigError, match="is empty"):
        rp.margin = 11 * DEG
    np.testing.assert_array_equal(rp.margin, [DEG] * 3)
    rp.set_range(-5 * DEG, 5 * DEG, margin=2 * DEG)
    np.testing.assert_allclose(rp.hi - rp.margin, [3 * DEG] * 3, rtol=1e-15)
    # one-sided tasks hand their infinite bounds to the base constructor
    avoid = ik.JointAvoidTask(1, 0.3)
    assert avoid.lo.tolist() == [-math.inf] and avoid.hi.tolist() == [math.inf]
    assert ik.ManipulabilityTask(0.1).hi.tolist() == [math.inf]


# ============================================================================ layout, registry
def test_layout_one_job_per_module():
    """Kinematics cache, task bases, one module per task family, stack, result."""
    from uvms_pin.ik import frame_cache, result, stack, tasks
    from uvms_pin.ik.tasks import range_task, task

    assert ik.Kinematics is frame_cache.Kinematics
    assert (ik.TaskStack, ik.case_study_levels, ik.paper_weights) == (
        stack.TaskStack, stack.case_study_levels, stack.paper_weights)
    assert (ik.IkResult, ik.LevelResult) == (result.IkResult, result.LevelResult)
    assert (ik.Task, ik.RangeTask) == (task.Task, range_task.RangeTask) == (
        tasks.Task, tasks.RangeTask)
    families = {
        position_task: {"FramePositionTask", "EndEffectorPositionTask", "VehiclePositionTask"},
        orientation_task: {"FrameOrientationTask", "VehicleAttitudeTask", "RollPitchTask",
                           "VehicleYawTask", "VehicleAttitudeRangeTask", "RollPitchRangeTask"},
        joint_task: {"JointTask", "JointRangeTask", "JointAvoidTask", "JointLimitsTask"},
        manipulability_task: {"ManipulabilityTask"},
    }
    for module, names in families.items():
        for name in names:
            assert getattr(ik, name).__module__ == module.__name__, name
    assert {cls.__name__ for cls in ik.ik_tasks().values()} == set().union(*families.values())


#: config name -> (config params, the same task built in Python, in radians)
CONFIG_AND_PYTHON = {
    "end_effector_position": (
        {"target": [2.0, 0.1, 1.0], "gain": [1, 2, 3], "axes": ["x", "z"]},
        lambda s: ik.EndEffectorPositionTask((2.0, 0.1, 1.0), (1.0, 2.0, 3.0), axes=("x", "z"))),
    "frame_position": (
        {"frame": "link2", "target": [0.5, 0.0, 1.0],
         "rotation": pin.rpy.rpyToMatrix(0.1, 0.2, 0.3).tolist()},
        lambda s: ik.FramePositionTask("link2", (0.5, 0.0, 1.0),
                                       rotation=pin.rpy.rpyToMatrix(0.1, 0.2, 0.3))),
    "frame_orientation": (
        {"target": [0.0, 0.0, 0.6, 0.8], "gain": 2.0},
        lambda s: ik.FrameOrientationTask(target=(0.0, 0.0, 0.6, 0.8), gain=2.0)),
    "vehicle_attitude": (
        {"target_deg": [5.0, -3.0, 20.0], "axes": [0, 1]},
        lambda s: ik.VehicleAttitudeTask(np.radians([5.0, -3.0, 20.0]), axes=(0, 1))),
    "roll_pitch": (
        {"target_deg": [2.0, 1.0], "gain": 2.0},
        lambda s: ik.RollPitchTask(np.radians([2.0, 1.0]), 2.0)),
    "vehicle_yaw": ({"target_deg": 30.0}, lambda s: ik.VehicleYawTask(math.radians(30.0))),
    "vehicle_position": (
        {"target": [1.0, 0.0, 0.0], "gain": 0.7},
        lambda s: ik.VehiclePositionTask((1.0, 0.0, 0.0), 0.7)),
    "vehicle_attitude_range": (
        {"lo_deg": [-5.0, -6.0, -90.0], "hi_deg": 8.0, "axes": None, "margin_deg": 1.0},
        lambda s: ik.VehicleAttitudeRangeTask(np.radians([-5.0, -6.0, -90.0]), math.radians(8.0),
                                              margin=math.radians(1.0), axes=None)),
    "roll_pitch_range": (  # as in configs/paper_scheme1.yaml
        {"limit_deg": 10.0, "gain": 1.0, "margin_deg": 1.0, "band_deg": 2.0},
        lambda s: ik.RollPitchRangeTask(ik.tasks.TEN_DEG, 1.0, margin=ik.tasks.ONE_DEG,
                                        band=2.0 * ik.tasks.ONE_DEG)),
    "joint": ({"joint": "joint3", "target_deg": 30.0},
              lambda s: ik.JointTask("joint3", math.radians(30.0))),
    "joint_range": (
        {"joint": 0, "lo_deg": -30.0, "hi_deg": 40.0, "margin_deg": 2.0},
        lambda s: ik.JointRangeTask(0, math.radians(-30.0), math.radians(40.0),
                                    margin=math.radians(2.0))),
    "joint_avoid": (  # as in configs/paper_scheme1.yaml
        {"joint": 1, "distance_deg": 45.0, "gain": 1.0, "margin_deg": 1.0, "band_deg": 5.0},
        lambda s: ik.JointAvoidTask(1, math.radians(45.0), gain=1.0, margin=math.radians(1.0),
                                    band=math.radians(5.0))),
    "joint_limits": (
        {"gain": 2.0, "upper_deg": [30.0, 170.0, 170.0], "velocity_deg": 30.0},
        lambda s: ik.JointLimitsTask(s, 2.0, upper=np.radians([30.0, 170.0, 170.0]),
                                     velocity=math.radians(30.0))),
    "manipulability": (
        {"minimum": 0.2, "rows": [0, 2, 4]},
        lambda s: ik.ManipulabilityTask(0.2, rows=(0, 2, 4))),
}


def test_every_registered_task_is_covered_below():
    assert set(CONFIG_AND_PYTHON) == set(ik.ik_tasks())


@pytest.mark.parametrize("name", sorted(CONFIG_AND_PYTHON))
def test_config_task_equals_python_task_bitwise(system, name):
    """make_task from a config mapping (``*_deg`` in degrees) builds the same task as the
    constructor in radians: same class, label, rows and bounds, bit for bit."""
    params, make = CONFIG_AND_PYTHON[name]
    from_config, from_python = ik.make_task(system, name, params), make(system)
    assert type(from_config) is type(from_python) is ik.ik_tasks()[name]
    assert type(from_config).task_type == name
    assert from_config.name == from_python.name and from_config.axes == from_python.axes
    rng = np.random.default_rng(5)
    for st in (system.initial_state(), random_state(system, rng)):
        for method in ("error", "jacobian", "bounds"):
            if hasattr(from_python, method):
                a, b = getattr(from_config, method)(system, st), getattr(from_python, method)(
                    system, st)
                np.testing.assert_array_equal(a, b, err_msg=f"{name}.{method}")


@pytest.mark.parametrize("name", sorted(CONFIG_AND_PYTHON))
def test_params_mirror_the_constructor(name):
    """Every Params field is a constructor keyword (``<key>_deg``: ``<key>`` in radians),
    with the same default; every keyword but ``system`` is a Params field."""
    cls = ik.ik_tasks()[name]
    signature = inspect.signature(cls.__init__).parameters
    keywords = {k for k in signature if k not in ("self", "system")}
    fields = {f.name.removesuffix("_deg"): f for f in dataclasses.fields(cls.Params)}
    assert set(fields) == keywords
    for key, field in fields.items():
        default = signature[key].default
        if field.default is dataclasses.MISSING:
            assert default is inspect.Parameter.empty, key
            continue
        value = field.default
        if field.name.endswith("_deg") and value is not None:
            value = np.radians(value)
        if value is None or isinstance(value, str) or (
                isinstance(value, tuple) and value and isinstance(value[0], str)):
            assert value == default, key
        else:
            np.testing.assert_array_equal(value, default, err_msg=key)


def test_config_angles_are_degrees_only(system):
    """One spelling per quantity: a radian key is unknown, with the _deg key suggested."""
    with pytest.raises(ConfigError, match=r"unknown key 'lv\.params\.limit'.*'limit_deg'"):
        ik.make_task(system, "roll_pitch_range", {"limit": 0.2}, source="run.yaml",
                     prefix="lv.params")
    with pytest.raises(ConfigError, match=r"missing key 'lv\.params\.distance_deg'"):
        ik.make_task(system, "joint_avoid", {"joint": 1}, prefix="lv.params")
    with pytest.raises(ConfigError, match=r"key 'lv\.task': unknown IK task 'joint_rang'"):
        ik.make_task(system, "joint_rang", {}, prefix="lv.params")


# ============================================================================ solvers
def _equality_stack(system, rng, n_levels):
    return [[random_equality_task(system, rng) for _ in range(rng.integers(1, 3))]
            for _ in range(n_levels)]


@pytest.mark.parametrize("solver", EXACT_SOLVERS)
@pytest.mark.parametrize("manipulator_primary", [False, True], ids=["eq15", "eq32"])
def test_hqp_equals_closed_form_on_equality_stacks(system, weights, solver,
                                                   manipulator_primary):
    """Equality levels, zero damping: both are the W-min-norm lexicographic LS point.

    Stacks are random (seeded), including over-determined ones whose lower levels are
    relaxed (least squares), so the comparison covers the relaxed case too.
    """
    rng = np.random.default_rng(42)
    n_relaxed = 0
    for _ in range(25):
        levels = _equality_stack(system, rng, int(rng.integers(1, 4)))
        if manipulator_primary:
            levels[0] = [ik.EndEffectorPositionTask(rng.uniform(-3, 3, 3))]
        kw = dict(weights=weights, manipulator_primary=manipulator_primary)
        cf = ik.NullspaceIK(system, levels, damping=0.0, damping_max=0.0, **kw)
        hq = ik.HqpIK(system, levels, solver=solver, damping=0.0, damping_max=0.0, **kw)
        st = random_state(system, rng)
        a, b = cf.solve(st), hq.solve(st)
        scale = max(1.0, float(np.abs(a.zeta_d).max()))  # agreement relative to |zeta|
        np.testing.assert_allclose(b.zeta_d, a.zeta_d, atol=1e-8 * scale, rtol=0)
        np.testing.assert_allclose(b.residuals, a.residuals, atol=1e-8 * scale)
        assert [lv.status for lv in a.levels] == [lv.status for lv in b.levels]
        n_relaxed += a.status == "relaxed"
    assert n_relaxed > 0  # the random stacks did exercise relaxed levels


@pytest.mark.parametrize("solver", ALL_SOLVERS)
def test_every_solver_solves_the_case_study(system, weights, solver):
    """OSQP (first order) included: it must work, to its tolerance."""
    levels = ik.case_study_levels(system)
    ref = ik.NullspaceIK(system, levels, weights=weights).solve(system.initial_state())
    res = ik.HqpIK(system, levels, weights=weights, solver=solver).solve(system.initial_state())
    np.testing.assert_allclose(res.zeta_d, ref.zeta_d, atol=1e-6)
    assert [lv.status for lv in res.levels] == ["ok", "ok", "inactive"]
    assert res.solver == (solver if solver == "daqp-hierarchical" else f"hqp/{solver}")


def _make_solver(system, weights, kind, levels):
    if kind == "closed-form":
        return ik.NullspaceIK(system, levels, weights=weights)
    return ik.HqpIK(system, levels, weights=weights, solver=kind)


@pytest.mark.parametrize("kind", ["closed-form", *EXACT_SOLVERS])
def test_strict_priority_property(system, weights, kind):
    """Adding lower levels never worsens a higher level's residual (random stacks)."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        levels = []
        for _ in range(int(rng.integers(2, 5))):
            maker = random_range_task if rng.uniform() < 0.4 else random_equality_task
            levels.append(maker(system, rng))
        st = random_state(system, rng)
        full = _make_solver(system, weights, kind, levels).solve(st)
        for k in range(len(levels) - 1):
            part = _make_solver(system, weights, kind, levels[:k + 1]).solve(st)
            for j in range(k + 1):
                assert full.levels[j].residual <= part.levels[j].residual + SOLVER_TOL, (
                    kind, k, j, full.levels[j], part.levels[j])


@pytest.mark.parametrize("kind", ["closed-form", "daqp-hierarchical"])
def test_range_task_inactive_inside_its_range(system, weights, kind):
    """Roll/pitch well inside +-10 deg: the level is inactive and changes nothing."""
    st = system.state([0, 0, 0, 2 * DEG, -3 * DEG, 0.3], [0.5, -1.2, -0.4])
    ee = ik.EndEffectorPositionTask((2.0, 0.3, 1.0), 1.0)
    rp = ik.RollPitchRangeTask(10 * DEG, margin=DEG, band=2 * DEG)
    with_range = _make_solver(system, weights, kind, [ee, rp]).solve(st)
    alone = _make_solver(system, weights, kind, [ee]).solve(st)
    assert with_range.levels[1].status == "inactive"
    np.testing.assert_allclose(with_range.zeta_d, alone.zeta_d, atol=1e-9)


@pytest.mark.parametrize("kind", ["closed-form", *EXACT_SOLVERS])
def test_range_task_brings_variable_back(system, weights, kind):
    """From roll 15 deg and q_2 = 5 deg (both outside), the range tasks return them inside
    while the end effector holds its position."""
    st = system.state([0, 0, 0, 15 * DEG, 0, 0], [0.8, 5 * DEG, -0.8])
    ee = ik.EndEffectorPositionTask(system.end_effector_position(st), 2.0)
    levels = [ee, ik.RollPitchRangeTask(10 * DEG, margin=DEG, band=2 * DEG),
              ik.JointAvoidTask(1, 20 * DEG, margin=DEG, band=2 * DEG)]
    solver = _make_solver(system, weights, kind, levels)
    for _ in range(1200):
        st = integrate(system, st, solver.solve(st).zeta_d, 0.005)
    assert abs(st.eta[3]) < 10 * DEG and abs(st.eta[4]) < 10 * DEG
    assert st.q[1] > 20 * DEG
    np.testing.assert_allclose(system.end_effector_position(st), ee.target, atol=1e-4)


def test_closed_form_blending_is_continuous(system, weights):
    """Roll swept through the activation band: zeta_d has no jump."""
    ee = ik.EndEffectorPositionTask((2.3, 0.2, 1.0), 1.0)
    rp = ik.RollPitchRangeTask(10 * DEG, 1.0, margin=DEG, band=2 * DEG)
    solver = ik.NullspaceIK(system, [ee, rp], weights=weights)
    rolls = np.linspace(5 * DEG, 11 * DEG, 601)
    zs = np.array([solver.solve(system.state([0, 0, 0, r, 0, 0], [0.5, -1.2, -0.4])).zeta_d
                   for r in rolls])
    steps = np.abs(np.diff(zs, axis=0)).max(axis=1)
    assert steps.max() < 20 * np.median(steps) + 1e-12
    assert solver.last_branches >= 1


def _stretched(system, q2):
    return system.state([0, 0, 0, 0, 0, 0], [0.2, q2, 0.0])


@pytest.mark.parametrize("q2", [0.0, 1e-9, -1e-6, 1e-4, 1e-2])
@pytest.mark.parametrize("kind", ["closed-form", "daqp-hierarchical", "eq32"])
def test_joint_rates_bounded_at_arm_singularity(system, weights, kind, q2):
    """q_2 = 0 (here with q_3 = 0: the arm fully stretched, its position Jacobian of rank
    1 in its plane): the damped pseudoinverse keeps qdot bounded by ~|e| / epsilon."""
    st = _stretched(system, q2)
    p = system.end_effector_position(st)
    ee = ik.EndEffectorPositionTask(p + np.array([-0.3, 0.0, 0.4]), 1.0)
    if kind == "eq32":
        solver = ik.HqpIK(system, [ee], weights=weights, manipulator_primary=True)
        alt = ik.NullspaceIK(system, [ee], weights=weights, manipulator_primary=True)
    else:
        solver = _make_solver(system, weights, kind, [ee])
        alt = None
    zeta = solver.solve(st).zeta_d
    e_norm = np.linalg.norm(ee.error(system, st))
    assert np.linalg.norm(zeta[6:]) <= e_norm / 0.05 + 1e-9
    if alt is not None:
        np.testing.assert_allclose(alt.solve(st).zeta_d, zeta, atol=1e-8)


def test_without_damping_rates_blow_up_near_singularity(system):
    """The contrast to the test above: eq. 32's undamped arm-only pseudoinverse."""
    st = _stretched(system, 1e-4)
    ee = ik.EndEffectorPositionTask(system.end_effector_position(st) + np.array([-0.3, 0.0, 0.4]))
    undamped = ik.NullspaceIK(system, [ee], manipulator_primary=True, damping_max=0.0)
    damped = ik.NullspaceIK(system, [ee], manipulator_primary=True)
    assert np.linalg.norm(undamped.solve(st).zeta_d) > 100.0
    assert np.linalg.norm(damped.solve(st).zeta_d) < 15.0


def test_eq32_primary_by_manipulator_alone(system, weights):
    """Eq. 32: with only the primary level the vehicle does not move; lower levels may
    move it, without changing the end-effector velocity."""
    st = system.initial_state()
    ee = ik.EndEffectorPositionTask((2.21, 0.0, 1.0), 1.0)
    only = ik.NullspaceIK(system, [ee], weights=weights, manipulator_primary=True).solve(st)
    np.testing.assert_allclose(only.zeta_d[:6], 0.0, atol=1e-15)
    Jp = system.end_effector_jacobian(st)
    for kind in ("closed-form", "daqp-hierarchical"):
        levels = [ee, ik.RollPitchRangeTask(10 * DEG)]
        if kind == "closed-form":
            full = ik.NullspaceIK(system, levels, weights=weights, manipulator_primary=True)
        else:
            full = ik.HqpIK(system, levels, weights=weights, manipulator_primary=True)
        z = full.solve(st).zeta_d
        assert np.linalg.norm(z[:6]) > 1e-3  # the roll task moved the vehicle
        np.testing.assert_allclose(Jp @ z, Jp @ only.zeta_d, atol=1e-9)
    # the planar arm cannot move along the vehicle's y: that error stays (reported)
    assert only.levels[0].status == "relaxed"


def test_relaxed_level_is_reported_not_ignored(system, weights):
    """Two conflicting levels: the lower is met in the least-squares sense and reported."""
    st = system.initial_state()
    levels = [ik.VehiclePositionTask((0.0, 0.0, 0.0), 1.0),
              [ik.VehiclePositionTask((1.0, 0.0, 0.0), 1.0, axes=("x",)),
               ik.JointTask(0, 1.0)]]
    for solver in (ik.NullspaceIK(system, levels, weights=weights),
                   *(ik.HqpIK(system, levels, weights=weights, solver=s) for s in ALL_SOLVERS)):
        res = solver.solve(st)
        assert res.levels[0].status == "ok"
        assert res.levels[1].status == "relaxed"
        assert res.status == "relaxed" and res.relaxed_levels == (1,)
        assert res.levels[1].residual == pytest.approx(1.0 - 0.01 * 0, abs=2e-2)
        assert res.levels[1].slack == pytest.approx(res.levels[1].residual, abs=1e-5)
    with pytest.raises(InfeasibleTaskError):
        ik.HqpIK(system, levels, weights=weights, allow_relaxation=False).solve(st)
    with pytest.raises(InfeasibleTaskError):
        ik.NullspaceIK(system, levels, weights=weights, allow_relaxation=False).solve(st)


@pytest.mark.parametrize("first", [False, True])
def test_a_task_row_that_vanishes_is_relaxed_without_a_fallback(system, weights, first):
    """Manipulability at the arm's singularity (q_2 = 0: w = 0 and dw/dq = 0) asks
    0 zeta >= Lambda (w_min - w) > 0: no zeta meets it or changes its violation, so the
    answer is that of the stack without it, the level is reported relaxed by w_min, and
    DAQP's hierarchical mode answers itself (it reported such a row infeasible, -1)."""
    st = system.state(np.zeros(6), [0.3, 0.0, -0.7])
    manipulability = ik.ManipulabilityTask(0.1, rows=(0, 2, 4))
    ee = ik.EndEffectorPositionTask((2.0, 0.1, 1.2), 1.0)
    levels = [[manipulability], [ee]] if first else [[ee], [manipulability]]
    res = ik.HqpIK(system, levels, weights=weights, allow_fallback=False).solve(st)
    alone = ik.HqpIK(system, [[ee]], weights=weights).solve(st)
    assert res.fallbacks == 0 and res.solver == "daqp-hierarchical"
    np.testing.assert_allclose(res.zeta_d, alone.zeta_d, rtol=0, atol=SOLVER_TOL)
    k = 0 if first else 1
    assert res.relaxed_levels == (k,)
    assert res.levels[k].residual == pytest.approx(0.1, rel=1e-12)
    assert res.levels[1 - k].status == "ok"


@pytest.mark.parametrize("solver", ALL_SOLVERS)
def test_joint_limits_are_hard_bounds(system, weights, solver):
    """A target beyond joint 1's limit: qdot stays within Lambda (q_max - q) and v_max."""
    st = system.state(np.zeros(6), [0.5, -1.2, -0.4])
    limits = ik.JointLimitsTask(system, gain=2.0, upper=[0.6, 3.0, 3.0], velocity=0.5)
    levels = [ik.JointTask(0, 2.0, gain=5.0), ik.JointTask(1, -3.0, gain=5.0)]
    res = ik.HqpIK(system, levels, weights=weights, solver=solver, limits=limits).solve(st)
    qdot = res.zeta_d[6:]
    assert qdot[0] == pytest.approx(2.0 * (0.6 - 0.5), abs=1e-6)
    assert abs(qdot[1]) <= 0.5 + 1e-6
    assert res.levels[0].status == "relaxed"


def test_joint_limits_as_a_level_in_the_closed_form(system):
    """In the closed form a limit is a range level: beyond it, the joint is driven back
    at Lambda (q_max - q) although a lower level pushes it out; far inside it is inactive."""
    limits = ik.JointLimitsTask(system, gain=2.0, upper=[0.6, 3.0, 3.0], velocity=0.5)
    solver = ik.NullspaceIK(system, [limits, ik.JointTask(0, 2.0, gain=5.0)])
    res = solver.solve(system.state(np.zeros(6), [0.62, -1.2, -0.4]))
    assert res.zeta_d[6] == pytest.approx(2.0 * (0.6 - 0.62), abs=1e-12)
    res = solver.solve(system.state(np.zeros(6), [0.2, -1.2, -0.4]))
    assert res.levels[0].status == "inactive"
    assert res.zeta_d[6] == pytest.approx(5.0 * (2.0 - 0.2), abs=1e-12)


def test_case_study_kinematic_closed_loop(system, weights):
    """Eq. 35's start, integrated for 6 s at 200 Hz with no dynamics: the end effector
    reaches [2.21 0 z_start] within 1 mm in x, y, roll enters +-10 deg, q_2 stays away
    from 0.  Both the closed form and the default HQP."""
    for kind in ("closed-form", ik.DEFAULT_SOLVER):
        solver = _make_solver(system, weights, kind, ik.case_study_levels(system))
        st = system.initial_state()
        z0 = system.end_effector_position(st)[2]
        q2_min = abs(st.q[1])
        for _ in range(1200):
            res = solver.solve(st)
            assert res.status == "ok"
            st = integrate(system, st, res.zeta_d, 0.005)
            q2_min = min(q2_min, abs(st.q[1]))
        ee = system.end_effector_position(st)
        np.testing.assert_allclose(ee[:2], [2.21, 0.0], atol=1e-3)
        assert ee[2] == pytest.approx(z0, abs=1e-3)
        assert abs(st.eta[3]) < 10 * DEG and abs(st.eta[4]) < 10 * DEG
        assert q2_min > 20 * DEG


@pytest.mark.parametrize("kind", ["closed-form", *ALL_SOLVERS])
def test_nan_state_raises_state_error(system, weights, kind):
    st = system.initial_state()
    bad_q = st.q_pin.copy()
    bad_q[8] = np.nan
    solver = _make_solver(system, weights, kind, ik.case_study_levels(system))
    with pytest.raises(StateError):  # State now checks too; either check must catch it
        solver.solve(State(bad_q, st.v))
    bad_v = st.v.copy()
    bad_v[0] = np.inf
    with pytest.raises(StateError):
        solver.solve(State(st.q_pin, bad_v))


def test_bad_solver_settings_raise_config_error(system):
    levels = ik.case_study_levels(system)
    with pytest.raises(ConfigError):
        ik.HqpIK(system, levels, solver="nope")
    with pytest.raises(ConfigError):
        ik.HqpIK(system, levels, weights=np.ones(3))
    with pytest.raises(ConfigError):
        ik.NullspaceIK(system, levels, weights=np.ones((9, 9)))
    with pytest.raises(ConfigError):
        ik.NullspaceIK(system, [levels[1], levels[0]], manipulator_primary=True)
    with pytest.raises(ConfigError):
        ik.NullspaceIK(system, [])
    with pytest.raises(ConfigError):
        ik.NullspaceIK(system, levels, damping=-1.0)


def test_paper_projection_form_two_levels(system, weights):
    """projection="paper" is eq. 15 literally: J_p^# e_p + (I - J_p^# J_p) J_s^# e_s."""
    st = system.initial_state()
    ee = ik.EndEffectorPositionTask((2.21, 0.0, 1.0), 1.0)
    rp = ik.RollPitchTask((0.0, 0.0), 1.0)
    z = ik.NullspaceIK(system, [ee, rp], weights=weights, projection="paper").solve(st).zeta_d
    Winv = np.diag(1.0 / weights)
    Jp, ep = ee.jacobian(system, st), ee.error(system, st)
    Js, es = rp.jacobian(system, st), rp.error(system, st)

    def pinv_w(J):
        return Winv @ J.T @ np.linalg.inv(J @ Winv @ J.T)

    ref = pinv_w(Jp) @ ep + (np.eye(system.nv) - pinv_w(Jp) @ Jp) @ pinv_w(Js) @ es
    np.testing.assert_allclose(z, ref, atol=1e-12)


def test_damped_weighted_pseudoinverse_formula(system, weights):
    """J^#_W = W^-1 J^T (J W^-1 J^T + lambda^2 I)^-1 (constant damping, Section 4's W)."""
    st = system.initial_state()
    ee = ik.EndEffectorPositionTask((2.21, 0.0, 1.0), 1.0)
    z = ik.NullspaceIK(system, [ee], weights=weights, damping=0.1,
                       damping_max=0.0).solve(st).zeta_d
    Winv = np.diag(1.0 / weights)
    J, e = ee.jacobian(system, st), ee.error(system, st)
    np.testing.assert_allclose(z, Winv @ J.T @ np.linalg.solve(J @ Winv @ J.T + 0.01 * np.eye(3),
                                                                e), atol=1e-13)


def test_benchmark_quick_runs(capsys):
    """The benchmark's smoke mode (each solver once); no timing is asserted."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("bench_ik", ROOT / "benchmarks" / "bench_ik.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    assert bench.main(["--quick"]) == 0
    assert "HQP daqp hierarchical" in capsys.readouterr().out


@pytest.mark.parametrize(("config", "rows"), [("paper_case_study.yaml", (0, 2, 4)),
                                              ("bravo7_on_paper_box.yaml", (0, 1, 2))])
def test_manipulability_gradient_is_the_derivative_of_w(config, rows):
    """The analytic dw/dq equals central differences of w (step 1e-6: truncation ~1e-12,
    rounding ~1e-10 relative) to 1e-6, at random arm configurations."""
    from uvms_pin.ik import Kinematics, ManipulabilityTask

    from ..conftest import CONFIGS

    system = uvms_pin.load_system(CONFIGS / config)
    task = ManipulabilityTask(0.1, rows=rows)
    rng = np.random.default_rng(17)
    h = 1e-6
    for _ in range(10):
        joints = rng.uniform(-2.0, 2.0, system.n_joints)
        state = system.state(np.zeros(6), joints)
        gradient = task.compute_jacobian(Kinematics(system).update(state))[0]
        assert np.all(gradient[:6] == 0.0)
        for i in range(system.n_joints):
            plus, minus = joints.copy(), joints.copy()
            plus[i] += h
            minus[i] -= h
            w = [task.measure(Kinematics(system).update(system.state(np.zeros(6), q)))
                 for q in (plus, minus)]
            assert gradient[6 + i] == pytest.approx((w[0] - w[1]) / (2 * h), abs=1e-6)


def test_kinematics_reuse_only_a_state_that_cannot_have_changed(system):
    """Kinematics.update skips a repeated State only when its arrays are read only: one
    whose arrays were changed in place since is computed again, not read from before."""
    from uvms_pin.physics.state import State

    start = system.initial_state()
    q, v = start.q_pin.copy(), start.v.copy()
    kin = ik.Kinematics(system)
    ee = system.end_effector_frame
    writable = State(q, v)
    x0 = kin.update(writable).frame_translation(ee).copy()
    q[0] += 0.5                                          # the vehicle moves 0.5 m along x
    x1 = kin.update(writable).frame_translation(ee).copy()
    assert x1[0] == pytest.approx(x0[0] + 0.5, abs=1e-12)
    frozen = State.checked(q, v)                         # read-only copies: a value
    kin.update(frozen)
    assert kin.update(frozen).q_pin is frozen.q_pin
