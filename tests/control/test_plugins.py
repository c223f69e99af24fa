"""The plugin contract, run over every registered motion controller and force scheme, and
the registry: names, parameters, entry points, compatibility (Section 3.4)."""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass
from importlib import metadata

import numpy as np
import pytest

import uvms_pin
from uvms_pin.control import (
    FORCE_GROUP,
    MOTION_GROUP,
    ForceOutput,
    ForceScheme,
    MotionController,
    MotionReference,
    base,
    check_compatible,
    force_schemes,
    make_force_scheme,
    make_motion_controller,
    motion_controllers,
    refresh_plugins,
    register_motion_controller,
)
from uvms_pin.errors import ConfigError
from uvms_pin.physics import kinematics as kin
from uvms_pin.sim.measurement import Measurement

from ..bodies import body_config, body_urdf

MOTION = sorted(motion_controllers())
FORCE = sorted(force_schemes())
DT = 0.005
Q_REF = kin.paper_to_pin_q(np.zeros(6), np.radians([45.0, -90.0, -45.0]))


def _measurements(system):
    """Two different measured states: eq. 35's start at rest, then moving and in contact."""
    st = system.initial_state()
    v = np.linspace(-0.2, 0.2, system.nv)
    return [Measurement(0.0, st.q_pin.copy(), np.zeros(system.nv), np.zeros(3)),
            Measurement(DT, st.q_pin.copy(), v, np.array([0.0, 0.0, 150.0]))]


def _check_telemetry(first: dict, second: dict) -> None:
    assert set(first) == set(second)
    for key, value in first.items():
        assert isinstance(key, str) and key
        value = np.asarray(value, dtype=float)
        assert value.shape == np.asarray(second[key]).shape, key
        assert np.all(np.isfinite(value)), key


def test_the_built_in_plugins_are_registered():
    assert {"sliding_mode", "model_based_sliding_mode", "virtual_decomposition"} <= set(MOTION)
    for name, cls in motion_controllers().items():
        assert issubclass(cls, MotionController) and cls.name == name
    for name, cls in force_schemes().items():
        assert issubclass(cls, ForceScheme) and cls.name == name


@pytest.mark.parametrize("name", MOTION)
def test_motion_controller_contract(paper_system, name):
    """Default parameters build; reset; compute gives a finite (6+n) tau that the next call
    does not overwrite; telemetry keeps its keys and shapes."""
    ctrl = make_motion_controller(paper_system, name, {})
    assert isinstance(ctrl, MotionController)
    assert dataclasses.is_dataclass(ctrl.Params) and ctrl.Params.__dataclass_params__.frozen
    assert isinstance(ctrl.has_integral_action, bool)
    ctrl.reset(paper_system.initial_state())
    ref = MotionReference.hold(Q_REF)
    m1, m2 = _measurements(paper_system)
    tau1 = np.asarray(ctrl.compute(m1, ref, DT))
    assert tau1.shape == (paper_system.nv,) and np.all(np.isfinite(tau1))
    kept = tau1.copy()
    tel1 = ctrl.telemetry()
    moving = MotionReference(Q_REF.copy(), np.full(paper_system.nv, 0.05),
                             np.full(paper_system.nv, 0.01))
    tau2 = np.asarray(ctrl.compute(m2, moving, DT))
    assert tau2.shape == (paper_system.nv,) and np.all(np.isfinite(tau2))
    np.testing.assert_array_equal(tau1, kept)
    _check_telemetry(tel1, ctrl.telemetry())


@pytest.fixture(scope="module")
def vehicle_only(tmp_path_factory) -> uvms_pin.System:
    """A vehicle without an arm (n = 0): one body, 6 dofs."""
    urdf = body_urdf(tmp_path_factory.mktemp("body") / "body.urdf", 500.0, com=(0, 0, 0.05))
    return uvms_pin.load_system(body_config(urdf, {"volume": 0.5, "added_mass": [100.0] * 6,
                                                   "linear_damping": [50.0] * 6}))


@pytest.mark.parametrize(("name", "params"), [(n, {}) for n in MOTION]
                         + [("virtual_decomposition", {"regressor": "full"})])
def test_motion_controllers_run_on_a_vehicle_without_arm(vehicle_only, name, params):
    ctrl = make_motion_controller(vehicle_only, name, params)
    st = vehicle_only.initial_state()
    ctrl.reset(st)
    m = Measurement(0.0, st.q_pin, np.full(6, 0.1), np.zeros(3))
    tau = ctrl.compute(m, MotionReference.hold(st.q_pin), DT)
    assert tau.shape == (6,) and np.all(np.isfinite(tau))
    _check_telemetry(ctrl.telemetry(), ctrl.telemetry())


@pytest.mark.parametrize("name", FORCE)
def test_force_scheme_contract(paper_system, name):
    """Default parameters build; reset; compute gives a ForceOutput with finite (6+n)
    tau_F and zeta_F; telemetry keeps its keys and shapes."""
    scheme = make_force_scheme(paper_system, name, {})
    assert isinstance(scheme, ForceScheme)
    assert isinstance(scheme.compatible_with_integral_motion, bool)
    scheme.reset(paper_system.initial_state())
    J_pos = paper_system.end_effector_jacobian(paper_system.initial_state())
    telemetry = []
    for m in _measurements(paper_system):
        out = scheme.compute(m, J_pos, J_pos @ m.v, np.array([0.0, 0.0, 200.0]), DT)
        assert isinstance(out, ForceOutput)
        for field in (out.tau_F, out.zeta_F):
            field = np.asarray(field)
            assert field.shape == (paper_system.nv,) and np.all(np.isfinite(field))
        telemetry.append(scheme.telemetry())
    _check_telemetry(*telemetry)


@pytest.mark.parametrize(("make", "name"), [(make_motion_controller, n) for n in MOTION]
                         + [(make_force_scheme, n) for n in FORCE])
def test_unknown_parameter_lists_the_known_ones(paper_system, make, name):
    with pytest.raises(ConfigError, match="Known keys here") as info:
        make(paper_system, name, {"no_such_gain": 1.0}, source="run.yaml",
             prefix="control.params")
    message = str(info.value)
    assert "run.yaml" in message and "control.params.no_such_gain" in message
    cls = motion_controllers().get(name) or force_schemes()[name]
    fields = [f.name for f in dataclasses.fields(cls.Params)]
    assert all(f in message for f in fields)


def test_unknown_name_lists_the_known_ones(paper_system):
    with pytest.raises(ConfigError, match="sliding_mode") as info:
        make_motion_controller(paper_system, "sliding_mod", source="run.yaml",
                               prefix="control.motion_controller")
    message = str(info.value)
    assert "Did you mean 'sliding_mode'" in message and "run.yaml" in message
    assert all(name in message for name in MOTION)
    with pytest.raises(ConfigError, match="unknown force scheme") as info:
        make_force_scheme(paper_system, "scheme3")
    assert all(name in str(info.value) for name in FORCE)


@pytest.mark.parametrize(("name", "params", "key"), [
    ("sliding_mode", {"k_d": [1.0, 2.0, 3.0]}, "k_d"),
    ("sliding_mode", {"lambda_s": [-1.0]}, "lambda_s"),
    ("sliding_mode", {"restoring_error": 1.5}, "restoring_error"),
    ("sliding_mode", {"restoring_factors": [1.0] * 3}, "restoring_factors"),
    ("model_based_sliding_mode", {"inertia_scale": -0.1}, "inertia_scale"),
    ("virtual_decomposition", {"lambda_p": [1.0, 2.0, 3.0]}, "lambda_p"),
    ("virtual_decomposition", {"k_vq": [1.0, 2.0]}, "k_vq"),
    ("virtual_decomposition", {"integral_gain": -1.0}, "integral_gain"),
    ("virtual_decomposition", {"adaptation_full": {"mass": 1.0}}, "adaptation_full"),
    ("virtual_decomposition", {"regressor": "full", "adaptation_full": {"mas": 1.0}},
     "adaptation_full.mas"),
    ("virtual_decomposition", {"estimate_bound": -1.0}, "estimate_bound"),
])
def test_invalid_parameter_values_name_the_parameter(paper_system, name, params, key):
    with pytest.raises(ConfigError, match=f"parameter '{key}'"):
        make_motion_controller(paper_system, name, params)


def test_mistyped_parameter_and_literal(paper_system):
    with pytest.raises(ConfigError, match="must be a number"):
        make_motion_controller(paper_system, "virtual_decomposition", {"k_p": "stiff"})
    with pytest.raises(ConfigError, match="expected one of"):
        make_motion_controller(paper_system, "virtual_decomposition", {"regressor": "ful"})


def test_scheme_1_rejects_integral_motion_laws(paper_system):
    """Section 3.4: force scheme 1 is incompatible with integral or adaptive motion laws."""
    vd = make_motion_controller(paper_system, "virtual_decomposition")
    sm = make_motion_controller(paper_system, "sliding_mode")
    for scheme in force_schemes().values():
        built = make_force_scheme(paper_system, scheme.name)
        check_compatible(built, sm)
        if built.compatible_with_integral_motion:
            check_compatible(built, vd)
        else:
            with pytest.raises(ConfigError, match="integral or adaptive"):
                check_compatible(built, vd)
    assert any(not s.compatible_with_integral_motion for s in force_schemes().values())


# ----------------------------------------------------------------------------- entry points


class EntryPointController(MotionController):
    """A plugin another package would ship: not decorated, found through its entry point."""

    @dataclass(frozen=True)
    class Params:
        gain: float = 2.0

    def compute(self, measurement, reference, dt):
        return self.params.gain * (reference.zeta_r - measurement.v)


@pytest.fixture
def fake_entry_points(monkeypatch):
    """Entry points of a fake installed package; the registry is restored afterwards."""
    points = []

    def entry_points(group=None, **kwargs):
        return [ep for ep in points if ep.group == group]

    monkeypatch.setattr(metadata, "entry_points", entry_points)
    before = (dict(base._MOTION.classes), dict(base._FORCE.classes))
    refresh_plugins()
    yield points
    base._MOTION.classes.clear()
    base._MOTION.classes.update(before[0])
    base._FORCE.classes.clear()
    base._FORCE.classes.update(before[1])
    refresh_plugins()


def test_entry_point_plugin_is_found_without_editing_the_package(paper_system,
                                                                  fake_entry_points):
    fake_entry_points.append(metadata.EntryPoint(
        name="other_package_law", value=f"{__name__}:EntryPointController", group=MOTION_GROUP))
    assert motion_controllers()["other_package_law"] is EntryPointController
    ctrl = make_motion_controller(paper_system, "other_package_law", {"gain": 3.0})
    m = _measurements(paper_system)[1]
    np.testing.assert_allclose(ctrl.compute(m, MotionReference.hold(Q_REF), DT), -3.0 * m.v)


def test_broken_entry_point_is_reported_not_hidden(paper_system, fake_entry_points):
    fake_entry_points.append(metadata.EntryPoint(
        name="broken_law", value="tests.no_such_module:Law", group=MOTION_GROUP))
    fake_entry_points.append(metadata.EntryPoint(
        name="not_a_scheme", value=f"{__name__}:EntryPointController", group=FORCE_GROUP))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert "broken_law" not in motion_controllers()
        assert "not_a_scheme" not in force_schemes()
    assert any("broken_law" in str(w.message) for w in caught)
    with pytest.raises(ConfigError, match=r"failed to load.*no_such_module"):
        make_motion_controller(paper_system, "broken_law")
    with pytest.raises(ConfigError, match="not a ForceScheme subclass"):
        make_force_scheme(paper_system, "not_a_scheme")


def test_registration_checks_the_plugin(fake_entry_points):
    with pytest.raises(TypeError, match="frozen dataclass"):
        @register_motion_controller("unfrozen")
        class Unfrozen(EntryPointController):
            @dataclass
            class Params:
                gain: float = 1.0

    with pytest.raises(TypeError, match="not a subclass"):
        register_motion_controller("not_a_controller")(dict)
    with pytest.raises(ValueError, match="already taken"):
        @register_motion_controller("sliding_mode")
        class Duplicate(EntryPointController):
            pass
    assert motion_controllers()["sliding_mode"].__name__ == "SlidingModeController"


# ----------------------------------------------------------------------------- IK tasks


def _ik_module():
    """uvms_pin.ik, imported here so that the IK-task tests stay in one block."""
    from uvms_pin import ik

    return ik


ik_api = _ik_module()
IK_TASKS = sorted(ik_api.ik_tasks())
#: the parameters without a default of the built-in tasks (everything else defaults)
IK_REQUIRED = {
    "joint": {"joint": 1},
    "joint_range": {"joint": "joint2", "lo_deg": -100.0, "hi_deg": 100.0},
    "joint_avoid": {"joint": 1, "distance_deg": 20.0},
    "manipulability": {"minimum": 0.1},
}


def test_the_built_in_ik_tasks_are_registered():
    """The names configs use (control.ik.levels[i].task) are the registry's."""
    assert set(IK_TASKS) >= {
        "end_effector_position", "frame_position", "frame_orientation", "roll_pitch",
        "roll_pitch_range", "vehicle_attitude", "vehicle_attitude_range", "vehicle_position",
        "vehicle_yaw", "joint", "joint_range", "joint_avoid", "joint_limits", "manipulability"}
    for name, cls in ik_api.ik_tasks().items():
        assert issubclass(cls, ik_api.Task) and cls.task_type == name


@pytest.mark.parametrize("name", IK_TASKS)
def test_ik_task_contract(paper_system, name):
    """Params is a frozen dataclass; a config mapping builds the task; an unknown key is a
    ConfigError naming its path and the known keys; the task gives a finite error and
    Jacobian of the right shapes (and a stack of it fills), at rest and moving."""
    cls = ik_api.ik_tasks()[name]
    assert dataclasses.is_dataclass(cls.Params) and cls.Params.__dataclass_params__.frozen
    fields = [f.name for f in dataclasses.fields(cls.Params)]
    required = {f.name for f in dataclasses.fields(cls.Params)
                if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING}
    params = IK_REQUIRED.get(name, {})
    assert required == set(params)
    prefix = "control.ik.levels[1].params"
    task = ik_api.make_task(paper_system, name, params, source="run.yaml", prefix=prefix)
    assert type(task) is cls and task.kind in ("equality", "range")
    with pytest.raises(ConfigError, match="Known keys here") as info:
        ik_api.make_task(paper_system, name, {**params, "no_such_gain": 1.0},
                         source="run.yaml", prefix=prefix)
    message = str(info.value)
    assert "run.yaml" in message and f"{prefix}.no_such_gain" in message
    assert all(f in message for f in fields)
    nv = paper_system.nv
    stack = ik_api.TaskStack(paper_system, [task])
    for m in _measurements(paper_system):
        st = uvms_pin.State(m.q_pin, m.v)
        e, J = task.error(paper_system, st), task.jacobian(paper_system, st)
        assert e.shape == (task.size,) and np.all(np.isfinite(e))
        assert J.shape == (task.size, nv) and np.all(np.isfinite(J))
        stack.fill(st)
        np.testing.assert_array_equal(stack.A, J)
        if task.kind == "range":
            lower, upper = task.bounds(paper_system, st)
            assert lower.shape == upper.shape == (task.size,) and np.all(lower <= upper)


class EntryPointIkTask(ik_api.Task):
    """An IK task another package would ship (not decorated): the vehicle's depth."""

    @dataclass(frozen=True)
    class Params:
        depth: float = 1.0
        gain: float = 1.0

    def __init__(self, depth=1.0, gain=1.0):
        super().__init__(1, gain, name="depth")
        self.depth = depth

    def compute_error(self, kin):
        return np.array([self.depth - kin.q_pin[2]])

    def compute_jacobian(self, kin):
        J = np.zeros((1, kin.nv))
        J[0, :3] = kin.vehicle_rotation()[2]
        return J


@pytest.fixture
def fake_ik_entry_points(fake_entry_points):
    """The fake installed package's entry points, read by the IK-task registry too."""
    registry = ik_api.tasks.task_registry._TASKS
    before = dict(registry.classes)
    ik_api.refresh_ik_tasks()
    yield fake_entry_points
    registry.classes.clear()
    registry.classes.update(before)
    ik_api.refresh_ik_tasks()


def test_entry_point_ik_task_is_found_and_listed(paper_system, fake_ik_entry_points, capsys):
    from uvms_pin.cli import main

    fake_ik_entry_points.append(metadata.EntryPoint(
        name="depth", value=f"{__name__}:EntryPointIkTask", group=ik_api.IK_TASK_GROUP))
    fake_ik_entry_points.append(metadata.EntryPoint(
        name="broken_task", value="tests.no_such_module:Task", group=ik_api.IK_TASK_GROUP))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert ik_api.ik_tasks()["depth"] is EntryPointIkTask
    assert any("broken_task" in str(w.message) for w in caught)
    task = ik_api.make_task(paper_system, "depth", {"depth": 2.0, "gain": 3.0})
    st = paper_system.initial_state()
    np.testing.assert_allclose(task.error(paper_system, st), 3.0 * (2.0 - st.q_pin[2]))
    with pytest.raises(ConfigError, match=r"failed to load.*no_such_module"):
        ik_api.make_task(paper_system, "broken_task")
    assert main(["plugins"]) == 0
    out = capsys.readouterr().out
    assert f"depth{' ' * 23} {__name__}.EntryPointIkTask" in out
    assert "params: depth=1.0, gain=1.0" in out


def test_cli_plugins_lists_ik_tasks_with_parameters(capsys):
    from uvms_pin.cli import main

    assert main(["plugins"]) == 0
    out = capsys.readouterr().out
    tasks = out[out.index("IK tasks"):]
    for name in IK_TASKS:
        assert f"  {name} " in tasks
    assert "limit_deg=10.0" in tasks and "distance_deg (required)" in tasks
    for name in MOTION + FORCE:
        assert f"  {name} " in out[:out.index("IK tasks")]


def test_cli_plugins_lists_the_integrators_with_their_order(capsys):
    from uvms_pin.cli import main
    from uvms_pin.physics.integrators import integrators

    assert main(["plugins"]) == 0
    listed = capsys.readouterr().out.split("integrators (simulation.integrator):")[1]
    for name, cls in integrators().items():
        assert f"  {name} " in listed and f"order {cls.order}," in listed
    assert "verlet" in listed and "rk4" in listed


# ---------------------------------------------------------------- IK solvers (issue 26)
IK_SOLVERS = uvms_pin.ik.solver_names()


def _ik_states(system):
    st = system.initial_state()
    q = st.q_pin.copy()
    q[7:] += np.radians([10.0, -20.0, 5.0])[: system.n_joints]
    return [st, uvms_pin.State(q, np.linspace(-0.1, 0.1, system.nv), 0.0)]


@pytest.mark.parametrize("name", IK_SOLVERS)
def test_ik_solver_contract(paper_system, name):
    """Every back end the factory names meets IkSolver: weights, stack, solve -> IkResult,
    statuses from the Enums, a SolveTrace."""
    from uvms_pin import ik
    from uvms_pin.config import IkConfig

    system = paper_system
    levels = ik.case_study_levels(system)
    conflict = ik.EndEffectorPositionTask((1.0, 0.5, -1.0), 2.0, name="other_target")
    stacks = {"case study": levels,
              "conflicting": [ik.EndEffectorPositionTask((2.21, 0.0, -1.5), 2.0), conflict]}
    for label, stack in stacks.items():
        solver = ik.make_ik(system, IkConfig(levels=(), solver=name), stack)
        assert isinstance(solver, ik.IkSolver), label
        assert isinstance(solver.name, str) and solver.name
        assert isinstance(solver.stack, ik.TaskStack)
        assert len(solver.stack.levels) == len(stack)
        np.testing.assert_array_equal(solver.weights, ik.paper_weights(system))
        assert solver.last_trace is None
        for state in _ik_states(system):
            res = solver.solve(state)
            assert type(res) is ik.IkResult, label
            assert res.zeta_d.shape == (system.nv,) and np.all(np.isfinite(res.zeta_d))
            assert len(res.levels) == len(stack)
            for lv in res.levels:
                assert type(lv) is ik.LevelResult
                assert type(lv.status) is ik.LevelStatus, (label, lv.status)
            assert type(res.status) is ik.LevelStatus
            assert isinstance(res.solver, str) and res.solver.startswith(solver.name)
            trace = solver.last_trace
            assert type(trace) is ik.SolveTrace
            assert type(trace.path) is ik.SolvePath, (label, trace.path)
            assert trace.fallbacks == res.fallbacks
            if label == "conflicting":
                assert res.levels[1].status is ik.LevelStatus.RELAXED
                assert res.status is ik.LevelStatus.RELAXED and res.relaxed_levels == (1,)
        # the deprecated dict view of the trace
        with pytest.warns(DeprecationWarning, match="last_trace"):
            info = solver.last_info
        assert info["path"] == trace.path


def test_ik_statuses_are_str_enums():
    """Old string comparisons keep working (StrEnum), and every registered task's kind is a
    TaskKind."""
    from uvms_pin import ik

    assert ik.LevelStatus.RELAXED == "relaxed" and f"{ik.LevelStatus.OK}" == "ok"
    assert ik.SolvePath.DAQP == "daqp" and ik.TaskKind.RANGE == "range"
    for name, cls in ik.ik_tasks().items():
        assert type(cls.kind) is ik.TaskKind, name
    with pytest.raises(TypeError):
        ik.IkSolver()


def test_make_ik_rejects_unknown_solver_and_old_names_warn(paper_system):
    from uvms_pin import ik
    from uvms_pin.config import IkConfig
    from uvms_pin.ik import daqp_hierarchical

    with pytest.raises(ConfigError, match="closed_form"):
        ik.make_ik(paper_system, IkConfig(levels=(), solver="nope"),
                   ik.case_study_levels(paper_system))
    with pytest.warns(DeprecationWarning, match="daqp_hierarchical"):
        from uvms_pin.ik.hqp import DAQP_MET_TOL
    assert DAQP_MET_TOL == daqp_hierarchical.DAQP_MET_TOL
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        from uvms_pin.ik.hqp import DEFAULT_SOLVER, HqpIK, available_solvers  # noqa: F401
