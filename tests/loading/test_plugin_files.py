"""docs/plugins.md's examples, taken from the page itself, loaded as plugin files and run in
the real control loop on the case study; and load_plugins' errors, each naming its entry.

A fenced block of the page titled ``title=NAME`` is written to ``NAME``.
"""

from __future__ import annotations

import copy
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

import uvms_pin
from uvms_pin.control import MotionReference, motion_controllers
from uvms_pin.errors import ConfigError, PluginError
from uvms_pin.ik import Kinematics
from uvms_pin.loading.plugins import FILE_MODULE_PREFIX, _forget, load_plugins, plugin_module_name
from uvms_pin.physics.integrators import integrators
from uvms_pin.runner import build_simulator
from uvms_pin.sim.measurement import Measurement

from ..conftest import ROOT

PAGE = ROOT / "docs" / "plugins.md"
BLOCK = re.compile(r"^```(\w+) title=(\S+)\n(.*?)^```\s*$", re.M | re.S)
SOURCE = "cfg.yaml"


def page_examples() -> dict[str, str]:
    """File name -> text of every titled block of docs/plugins.md."""
    blocks = {m.group(2): m.group(3) for m in BLOCK.finditer(PAGE.read_text(encoding="utf-8"))}
    assert blocks, f"no ```python title=NAME block in {PAGE}"
    return blocks


@pytest.fixture(scope="module")
def examples(tmp_path_factory) -> Path:
    """The page's examples, written to a folder of their own."""
    folder = tmp_path_factory.mktemp("plugins_md")
    for name, text in page_examples().items():
        (folder / name).write_text(text, encoding="utf-8")
    return folder


@pytest.fixture(autouse=True)
def _unload_plugins():
    """Every plugin file a test imports is forgotten afterwards (module and registrations),
    so that no other test module sees the page's plugins."""
    before = set(sys.modules)
    yield
    for name in set(sys.modules) - before:
        if name.startswith((FILE_MODULE_PREFIX, "uvms_pin_test_")):
            _forget(name)


def load_example(path: Path, duration: float, **simulation) -> uvms_pin.Config:
    """The example config ``path`` with its plugins loaded, shortened to ``duration``."""
    raw = copy.deepcopy(dict(uvms_pin.load_config(path).raw))
    raw.pop("goals", None)                 # the paper's goals judge 20 s runs
    raw["simulation"] = {**raw.get("simulation", {}), "duration": duration, **simulation}
    return uvms_pin.load_config(raw, base_dir=path.parent)


def plugin_module(examples: Path, name: str):
    return sys.modules[plugin_module_name(examples / name)]


def spy(obj, record: list, copy_out=lambda out: out.copy()):
    """Record a copy of every output of ``obj.compute``."""
    compute = obj.compute

    def wrapped(*args):
        out = compute(*args)
        record.append(copy_out(out))
        return out

    obj.compute = wrapped


# ----------------------------------------------------------------------------- the page


def test_the_page_has_a_plugin_file_and_a_config_per_family():
    blocks = page_examples()
    families = ("my_pd", "my_force", "my_depth", "my_midpoint")
    assert set(blocks) == {f"{f}.{ext}" for f in families for ext in ("py", "yaml")}
    for family in families:
        assert yaml.safe_load(blocks[f"{family}.yaml"])["plugins"] == [f"./{family}.py"]


def test_the_examples_are_ruff_clean(examples):
    files = sorted(map(str, examples.glob("my_*.py")))
    run = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "--config",
                          str(ROOT / "pyproject.toml"), *files], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr


def test_the_motion_controller_example_drives_the_loop(examples):
    """my_pd on scheme 1 (2 s): it is the loop's motion law with the YAML's parameters, its
    output is what the loop sends on (tau = tau^M + tau^F), and it reaches the floor."""
    sim = build_simulator(load_example(examples / "my_pd.yaml", 2.0))
    motion = sim.controller.motion
    assert type(motion) is plugin_module(examples, "my_pd.py").RestoringPD
    assert motion.params.restoring_scale == 0.9 and not motion.has_integral_action
    state = sim.system.initial_state()        # at rest on its reference: 0.9 g(q, R)
    tau = motion.compute(Measurement(0.0, state.q_pin, state.v, np.zeros(3)),
                         MotionReference.hold(state.q_pin), 0.005)
    np.testing.assert_allclose(tau, 0.9 * sim.system.restoring_forces(state), atol=1e-9)

    outputs: list[np.ndarray] = []
    spy(motion, outputs)
    result = sim.run()
    tau_M = result.arrays["tau_M"]
    assert tau_M.shape[0] == result.t.size and len(outputs) == result.t.size
    np.testing.assert_array_equal(tau_M, np.array(outputs))
    np.testing.assert_allclose(result.arrays["tau"], tau_M + result.arrays["tau_F"], atol=1e-9)
    assert result.arrays["motion_error_norm"].shape == (result.t.size, 1)
    for key in ("tau", "tau_applied", "v", "q_pin"):
        assert np.all(np.isfinite(result.arrays[key])), key
    contact = result.in_contact[:, 0] > 0
    assert contact.any() and result.t[np.argmax(contact)] < 0.6
    assert abs(result.f_contact[-1, 2] - 200.0) < 5.0


def test_the_force_scheme_example_drives_the_loop(examples):
    """my_force with the sliding mode (4 s): its tau_F is what the loop adds, its declared
    in_contact is what the loop switched on (eq. 31), and it holds 200 N."""
    sim = build_simulator(load_example(examples / "my_force.yaml", 4.0))
    force = sim.controller.force
    assert type(force) is plugin_module(examples, "my_force.py").FeedforwardIntegralForce
    outputs: list[tuple[np.ndarray, np.ndarray, bool]] = []
    spy(force, outputs, lambda out: (out.tau_F.copy(), out.zeta_F.copy(), out.in_contact))
    result = sim.run()
    tau_F, zeta_F, declared = (np.array(x) for x in zip(*outputs, strict=True))
    assert tau_F.shape[0] == result.t.size
    np.testing.assert_array_equal(result.arrays["tau_F"], tau_F)
    assert not zeta_F.any()                                 # it acts on tau only
    np.testing.assert_array_equal(result.in_contact[:, 0], declared.astype(float))
    assert not declared[0] and declared[-1] and np.count_nonzero(np.diff(declared)) == 1
    first = result.t[np.argmax(declared)]
    assert 1.5 < first < 2.5                                # approached at x_l (eq. 31)
    assert not tau_F[~declared].any() and np.all(np.isfinite(result.arrays["tau"]))
    assert abs(result.f_contact[-1, 2] - 200.0) < 2.0
    assert np.any(result.arrays["force_integral"][:, 2] != 0.0)


def test_the_ik_task_example_runs_as_a_fourth_level(examples):
    """vehicle_depth below the paper's three levels (scheme 1, 5 s): the task the loop
    built, its Jacobian against finite differences, the IK meeting it in the null space
    of the levels above, and the vehicle nearer its depth than without it."""
    config = load_example(examples / "my_depth.yaml", 5.0)
    sim = build_simulator(config)
    task = sim.controller.ik.stack.levels[3][0]
    assert type(task) is plugin_module(examples, "my_depth.py").VehicleDepthTask
    assert task.task_type == "vehicle_depth" and task.depth == -0.01
    result = sim.run()
    assert result.ik_residuals.shape == (result.t.size, 4)
    for key in ("tau", "zeta_d", "ik_residuals"):
        assert np.all(np.isfinite(result.arrays[key])), key

    model, kin = sim.system.model, Kinematics(sim.system)
    for k in range(0, result.t.size, 50):     # J zeta_d = Lambda (z_d - z) at the instants
        kin.update(uvms_pin.State(result.q_pin[k], result.v[k]))
        np.testing.assert_allclose(task.compute_jacobian(kin) @ result.arrays["zeta_d"][k],
                                   task.gain * task.compute_error(kin), atol=1e-9)
    q, v = result.q_pin[-1], np.linspace(-0.3, 0.3, sim.system.nv)   # J zeta = z_dot
    J = task.compute_jacobian(kin.update(uvms_pin.State(q, v))).copy()
    h = 1e-6
    z = [pin.integrate(model, q, s * h * v)[2] for s in (-1.0, 1.0)]
    np.testing.assert_allclose(J @ v, (z[1] - z[0]) / (2 * h), rtol=1e-6, atol=1e-9)

    raw = copy.deepcopy(dict(config.raw))      # the same run without the fourth level
    raw["control"]["ik"]["levels"] = raw["control"]["ik"]["levels"][:3]
    without = build_simulator(uvms_pin.load_config(raw, base_dir=config.base_dir)).run()
    last = result.t > 4.0
    off = [np.mean(np.abs(r.eta[last, 2] + 0.01)) for r in (result, without)]
    assert off[0] < 0.3 * off[1], off          # measured: 1.7 mm against 10.2 mm


def test_the_integrator_example_is_second_order_in_the_loop(examples):
    """midpoint in the scheme 1 loop, over the 0.4 s before the first touch, with the
    thruster lag off (the input is then the same staircase at every dt): halving dt
    divides the error against RK4 at dt / 8 by 4."""
    def run(integrator: str, dt: float):
        config = load_example(examples / "my_midpoint.yaml", 0.4, dt=dt)
        raw = copy.deepcopy(dict(config.raw))
        if integrator:
            raw["simulation"]["integrator"] = integrator
        for thruster in raw["system"]["actuators"]["thrusters"]:
            thruster["time_constant"] = 0.0
        sim = build_simulator(uvms_pin.load_config(raw, base_dir=config.base_dir))
        run = sim.start()
        assert type(run.data.integrator).__name__ == ("RungeKutta4" if integrator
                                                      else "ExplicitMidpoint")
        while not run.done:
            run.advance(1000)
        return sim.system.model, run.result()

    model, reference = run("rk4", 0.005 / 8)
    assert integrators()["midpoint"] is plugin_module(examples, "my_midpoint.py").ExplicitMidpoint
    assert not reference.f_contact.any()                   # smooth: no contact yet
    errors = []
    for dt in (0.005, 0.0025):
        _, result = run("", dt)
        assert result.meta["integrator"] == "midpoint"
        assert np.all(np.isfinite(result.arrays["v"]))
        errors.append([np.linalg.norm(pin.difference(model, reference.q_pin[-1],
                                                     result.q_pin[-1])),
                       np.linalg.norm(result.v[-1] - reference.v[-1])])
    ratio = np.array(errors[0]) / np.array(errors[1])
    assert np.all((ratio > 3.6) & (ratio < 4.4)), ratio
    assert errors[0][0] < 1e-5                             # [m | rad]: close to RK4


# ----------------------------------------------------------------------------- loading


def _write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


GOOD = "X = 1\n"
ERROR_ROWS = {
    # name: (files to write, entries, what the message says)
    "missing file": ({}, ["./good.py", "./nowhere.py"],
                     ["plugins[1]", "'./nowhere.py' not found", "nowhere.py"]),
    "syntax error": ({"bad_syntax.py": "X = 1\n\ndef f(:\n    pass\n"}, ["./bad_syntax.py"],
                     ["plugins[0]", "bad_syntax.py raised SyntaxError", "bad_syntax.py:3"]),
    "raises at import": ({"raises.py": "import math\n\nLIMIT = math.sqrt(-1.0)\n"},
                         ["good.py", "raises.py"],
                         ["plugins[1]", "raises.py raised ValueError: math domain error",
                          "raises.py:3", "Fix it there"]),
    "unknown module": ({}, ["uvms_pin_no_such_plugin"],
                       ["plugins[0]", "no module named 'uvms_pin_no_such_plugin'", "Install"]),
    "missing dependency": ({"needs.py": "import uvms_pin_no_such_dependency\n"}, ["needs.py"],
                           ["needs.py raised ModuleNotFoundError",
                            "'uvms_pin_no_such_dependency'", "needs.py:1", "Install"]),
    "neither name nor path": ({}, ["my-controllers"],
                              ["'my-controllers' is neither a module name", "./my-controllers.py"]),
    "a path but no .py": ({}, ["./sub/controllers"], ["is a path but not a .py file"]),
}


@pytest.mark.parametrize("row", ERROR_ROWS)
def test_a_plugin_that_cannot_be_imported_is_a_plugin_error_naming_it(tmp_path, row):
    files, entries, expected = ERROR_ROWS[row]
    _write(tmp_path, "good.py", GOOD)
    for name, text in files.items():
        _write(tmp_path, name, text)
    path_before = list(sys.path)
    with pytest.raises(PluginError) as info:
        load_plugins(entries, tmp_path, SOURCE)
    message = str(info.value)
    assert isinstance(info.value, ConfigError)
    assert message.startswith(f"{SOURCE}: plugins[") and "\n" not in message
    for part in expected:
        assert part in message, (part, message)
    assert sys.path == path_before


def test_the_command_line_names_its_option(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(PluginError, match=r"^the command line: --plugin\[0\]: plugin file "
                                          r"'missing\.py' not found"):
        load_plugins(["missing.py"], None, "the command line", key="--plugin")
    _write(tmp_path, "boom.py", "raise RuntimeError('no')\n")
    with pytest.raises(PluginError, match="or drop that option"):
        load_plugins(["boom.py"], None, "the command line", key="--plugin")


def test_one_file_is_imported_once_and_same_stems_do_not_clash(tmp_path):
    """The same file by three spellings and a symlink is one module (executing it twice
    would register the name twice, a ValueError); a.py in two folders is two modules."""
    law = ("from uvms_pin.control.motion import SlidingModeController\n"
           "from uvms_pin.control import register_motion_controller\n\n\n"
           "@register_motion_controller('uvms_pin_test_{0}')\n"
           "class Law(SlidingModeController):\n    FOLDER = '{0}'\n")
    first = _write(tmp_path / "one", "a.py", law.format("one"))
    _write(tmp_path / "two", "a.py", law.format("two"))
    (tmp_path / "link.py").symlink_to(first)
    path_before = list(sys.path)
    modules = load_plugins(["one/a.py", "./one/a.py", str(first), "link.py", "two/a.py"],
                           tmp_path, SOURCE)
    assert len({id(m) for m in modules[:4]}) == 1 and modules[4] is not modules[0]
    assert [m.Law.FOLDER for m in (modules[0], modules[4])] == ["one", "two"]
    assert modules[0].__name__ == plugin_module_name(first)
    assert modules[0].__name__.startswith(FILE_MODULE_PREFIX + "a_")
    assert motion_controllers()["uvms_pin_test_two"] is modules[4].Law
    assert load_plugins(["one/a.py"], tmp_path, "other.yaml")[0] is modules[0]
    assert sys.path == path_before


def test_a_module_name_is_imported_from_sys_path_never_as_a_file(tmp_path, monkeypatch):
    _write(tmp_path, "uvms_pin_test_mod.py", "X = 3\n")
    with pytest.raises(PluginError, match=r"There is a file .*uvms_pin_test_mod\.py, but a "
                                          r"name without '/' or \.py is a module .* write "
                                          r"'\./uvms_pin_test_mod\.py'"):
        load_plugins(["uvms_pin_test_mod"], tmp_path, SOURCE)
    monkeypatch.syspath_prepend(str(tmp_path))
    (module,) = load_plugins(["uvms_pin_test_mod"], tmp_path, SOURCE)
    assert module is sys.modules["uvms_pin_test_mod"] and module.X == 3
    assert load_plugins(["./uvms_pin_test_mod.py"], tmp_path, SOURCE)[0] is not module


def test_a_plugin_that_raised_registers_nothing_and_loads_once_fixed(tmp_path):
    text = ("from uvms_pin.control.motion import SlidingModeController\n"
            "from uvms_pin.control import register_motion_controller\n\n\n"
            "@register_motion_controller('uvms_pin_test_half')\n"
            "class Law(SlidingModeController):\n    pass\n\n\n")
    path = _write(tmp_path, "half.py", text + "raise RuntimeError('not yet')\n")
    with pytest.raises(PluginError, match=r"RuntimeError: not yet \(at .*half\.py:10\)"):
        load_plugins(["half.py"], tmp_path, SOURCE)
    assert "uvms_pin_test_half" not in motion_controllers()
    assert plugin_module_name(path) not in sys.modules
    path.write_text(text, encoding="utf-8")
    (module,) = load_plugins(["half.py"], tmp_path, SOURCE)
    assert motion_controllers()["uvms_pin_test_half"] is module.Law


def test_a_name_that_is_taken_is_a_plugin_error_at_the_decorator(tmp_path):
    _write(tmp_path, "clash.py", "from uvms_pin.control.motion import SlidingModeController\n"
           "from uvms_pin.control import register_motion_controller\n\n"
           "register_motion_controller('sliding_mode')(\n"
           "    type('Mine', (SlidingModeController,), {}))\n")
    with pytest.raises(PluginError, match=r"ValueError: motion controller name 'sliding_mode' "
                                          r"is already taken .* \(at .*clash\.py:[45]\)"):
        load_plugins(["clash.py"], tmp_path, SOURCE)
    assert motion_controllers()["sliding_mode"].__module__ == "uvms_pin.control.motion.sliding_mode"


def test_the_entries_must_be_a_list():
    with pytest.raises(PluginError, match=r"plugins must be a list .* write plugins: \[x\.py\]"):
        load_plugins("x.py", None, SOURCE)
    assert load_plugins(None, None, SOURCE) == [] and load_plugins([], None, SOURCE) == []
    with pytest.raises(PluginError, match=r"plugins must be a list"):
        load_plugins({"my_pd": "./my_pd.py"}, None, SOURCE)
    with pytest.raises(PluginError, match=r"plugins\[1\]: expected a module name or a path"):
        load_plugins(["uvms_pin.control", 3], None, SOURCE)


# ----------------------------------------------------------------------------- wiring


def test_a_config_loads_its_plugins_list(examples):
    """`plugins:` in the page's YAML loads the file beside it (relative to the config)."""
    sim = build_simulator(uvms_pin.load_config(examples / "my_pd.yaml"))
    assert type(sim.controller.motion) is plugin_module(examples, "my_pd.py").RestoringPD
    with pytest.raises(PluginError, match=r"my_typo\.yaml: plugins\[0\]: plugin file "
                                          r"'\./nowhere\.py' not found"):
        bad = examples / "my_typo.yaml"
        bad.write_text("extends: paper_scheme1\nplugins: [./nowhere.py]\n", encoding="utf-8")
        uvms_pin.load_config(bad)


def test_the_cli_loads_plugin_options(examples):
    """`uvms-pin check CONFIG --plugin FILE` loads the file from the current folder."""
    data = yaml.safe_load((examples / "my_pd.yaml").read_text(encoding="utf-8"))
    data.pop("plugins")
    (examples / "cli_my_pd.yaml").write_text(yaml.safe_dump(data), encoding="utf-8")
    run = subprocess.run([sys.executable, "-m", "uvms_pin.cli", "check", "cli_my_pd.yaml",
                          "--plugin", "./my_pd.py"], cwd=examples, capture_output=True,
                         text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    run = subprocess.run([sys.executable, "-m", "uvms_pin.cli", "check", "cli_my_pd.yaml",
                          "--plugin", "./nowhere.py"], cwd=examples, capture_output=True,
                         text=True)
    assert run.returncode != 0 and "--plugin" in run.stderr and "nowhere.py" in run.stderr
