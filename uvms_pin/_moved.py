"""Old import paths of the modules that moved into packages (issue 26), kept for one release.

``import uvms_pin.system`` still works and warns (``DeprecationWarning``) with the new
path; the names it gives are the new modules' own objects.  These are not imports of the
house: the new modules never read this table, and it goes in the next release.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import types
import warnings

#: old module (under uvms_pin) -> the modules that now hold its names, first match wins
MOVED_MODULES: dict[str, tuple[str, ...]] = {
    "actuators": ("physics.actuators",),
    "catalog": ("model.catalog", "model.envelope", "compose.commands"),
    "compose_cli": ("compose.commands",),
    "contact": ("physics.contact",),
    "contract": ("sim.contract",),
    "current": ("physics.current",),
    "data": ("config.shipped",),
    "dynamics": ("physics.dynamics",),
    "feasibility": ("analysis.feasibility",),
    "goals": ("analysis.goals", "config.goal_schema"),
    "hydrodynamics": ("physics.hydrodynamics",),
    "integrators": ("physics.integrators",),
    "kinematics": ("physics.kinematics",),
    "measurement": ("sim.measurement",),
    "metrics": ("analysis.metrics",),
    "pinocchio_views": ("physics.pinocchio_views",),
    "plots": ("outputs.plots",),
    "plugin_loader": ("loading.plugins",),
    "recorder": ("sim.recorder",),
    "report": ("outputs.run_report",),
    "results": ("sim.results",),
    "run_data": ("sim.run_data",),
    "sensors": ("physics.sensors",),
    "stability": ("sim.stability",),
    "state": ("physics.state",),
    "system": ("sim.system", "sim.hydro_assembly", "loading.system_loader"),
    "thruster_models": ("physics.thruster_models",),
    "trim": ("compose.trim",),
    "viz": ("outputs.viz",),
}

#: names that left a package that still stands: (package, name) -> their module now
MOVED_NAMES: dict[tuple[str, str], str] = {
    ("config", "load_config"): "loading.config_loader",
    ("config", "check_config"): "loading.checks",
}
#: packages that stand where a module stood: (package) -> the modules that hold its names
REPLACED_MODULES: dict[str, tuple[str, ...]] = {
    "sim": ("sim.simulator",),
    "model": ("model.uvms_model", "model.composition", "model.urdf_checks"),
    "compose": ("compose.composer", "compose.config_text"),
}


def _new_paths(modules: tuple[str, ...]) -> str:
    return " / ".join(f"uvms_pin.{m}" for m in modules)


def moved_name(package: str, name: str):
    """``name`` of ``uvms_pin.<package>`` from where it lives now, with a DeprecationWarning;
    AttributeError for a name that never moved."""
    module = MOVED_NAMES.get((package, name))
    for candidate in REPLACED_MODULES.get(package, ()) if module is None else ():
        if not name.startswith("__") and hasattr(
                importlib.import_module(f"uvms_pin.{candidate}"), name):
            module = candidate
            break
    if module is None:
        raise AttributeError(f"module 'uvms_pin.{package}' has no attribute {name!r}")
    warnings.warn(f"uvms_pin.{package}.{name} moved to uvms_pin.{module}.{name}; the old "
                  "path goes in the next release.", DeprecationWarning, stacklevel=3)
    return getattr(importlib.import_module(f"uvms_pin.{module}"), name)


class _AliasModule(types.ModuleType):
    """An old module path: each name is looked up in the new modules, in order."""

    def __init__(self, name: str, targets: tuple[str, ...]) -> None:
        super().__init__(name)
        self.__targets = tuple(f"uvms_pin.{t}" for t in targets)

    def __getattr__(self, name: str):
        if name.startswith("__"):
            raise AttributeError(name)
        for target in self.__targets:
            module = importlib.import_module(target)
            if hasattr(module, name):
                value = getattr(module, name)
                setattr(self, name, value)
                return value
        raise AttributeError(f"module {self.__name__!r} has no attribute {name!r}")

    def __dir__(self) -> list[str]:
        return sorted({n for t in self.__targets for n in dir(importlib.import_module(t))})


class _MovedFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds ``uvms_pin.<old>`` for the modules of :data:`MOVED_MODULES`."""

    def find_spec(self, fullname, path=None, target=None):
        package, _, old = fullname.rpartition(".")
        if package != "uvms_pin" or old not in MOVED_MODULES:
            return None
        return importlib.machinery.ModuleSpec(fullname, self)

    def create_module(self, spec):
        old = spec.name.rpartition(".")[2]
        targets = MOVED_MODULES[old]
        warnings.warn(f"{spec.name} moved to {_new_paths(targets)}; the old path goes in the "
                      "next release.", DeprecationWarning, stacklevel=2)
        return _AliasModule(spec.name, targets)

    def exec_module(self, module):
        pass


def install() -> None:
    """Put the old paths' finder on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, _MovedFinder) for f in sys.meta_path):
        sys.meta_path.append(_MovedFinder())
