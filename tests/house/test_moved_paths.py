"""The old import paths of the modules issue 26 moved still work for one release, warn with
the new path, and give the new modules' own objects."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

from uvms_pin._moved import MOVED_MODULES, MOVED_NAMES, REPLACED_MODULES


@pytest.mark.parametrize("old", sorted(MOVED_MODULES))
def test_an_old_module_path_warns_and_gives_the_new_objects(old):
    code = (f"import warnings; warnings.simplefilter('error'); import uvms_pin.{old}")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode != 0 and "DeprecationWarning" in proc.stderr, proc.stderr
    assert f"uvms_pin.{MOVED_MODULES[old][0]}" in proc.stderr
    with pytest.warns(DeprecationWarning):
        alias = importlib.import_module(f"uvms_pin.{old}")
    new = importlib.import_module(f"uvms_pin.{MOVED_MODULES[old][0]}")
    public = [n for n in vars(new) if not n.startswith("_")]
    assert public
    for name in public:
        assert getattr(alias, name) is getattr(new, name), name


def test_the_readme_paths_still_work():
    from uvms_pin.loading.config_loader import load_config
    from uvms_pin.loading.system_loader import load_system
    from uvms_pin.physics.kinematics import euler_to_rotation

    with pytest.warns(DeprecationWarning, match="uvms_pin.loading.config_loader"):
        from uvms_pin.config import load_config as old_load_config
    assert old_load_config is load_config
    old_system = importlib.import_module("uvms_pin.system")   # warned: the test above
    assert old_system.load_system is load_system
    assert importlib.import_module("uvms_pin.kinematics").euler_to_rotation is euler_to_rotation


@pytest.mark.parametrize(("package", "module"), sorted(
    (p, m) for p, modules in REPLACED_MODULES.items() for m in modules))
def test_a_package_where_a_module_stood_gives_its_old_names(package, module):
    """Every public name of the modules that hold the old module's names (``__all__``, or
    each class and function defined there) is reachable from the package, with a warning."""
    new = importlib.import_module(f"uvms_pin.{module}")
    names = getattr(new, "__all__", None) or [
        n for n in sorted(vars(new)) if not n.startswith("_")
        and getattr(getattr(new, n), "__module__", None) == new.__name__]
    stand = importlib.import_module(f"uvms_pin.{package}")
    names = [n for n in names if n not in vars(stand)]
    assert names
    for name in names:
        with pytest.warns(DeprecationWarning, match=f"uvms_pin.[a-z_.]+.{name}"):
            value = getattr(stand, name)
        assert value is getattr(new, name), name


def test_a_name_that_never_existed_is_an_attribute_error():
    import uvms_pin.config
    import uvms_pin.sim

    with pytest.raises(AttributeError, match="no_such_name"):
        uvms_pin.sim.no_such_name  # noqa: B018
    with pytest.raises(AttributeError):
        uvms_pin.config.no_such_name  # noqa: B018
    assert ("config", "load_config") in MOVED_NAMES
