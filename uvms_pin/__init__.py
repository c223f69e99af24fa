"""uvms_pin: underwater vehicle-manipulator systems on Pinocchio.

Implements Antonelli, Sarkar & Chiaverini (2002), "Explicit force control for underwater
vehicle-manipulator systems".  The curated public API:

* :func:`load_system` -> :class:`System` (kinematics and dynamics in paper coordinates);
* :func:`simulate` -> :class:`Result`; :func:`load_result`; :func:`run_config` (a run
  with its outputs written) and :func:`summarize` (its numbers);
* :class:`State`, :func:`load_config`;
* the error classes in :mod:`uvms_pin.errors`.

The names load on first use (PEP 562), so that ``import uvms_pin`` and the ``uvms-pin``
command start without NumPy and Pinocchio: the command line imports them inside its own
error handling (a Ctrl-C while they load is one line, not a traceback).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from ._moved import install as _install_moved_paths
from .errors import (
    ConfigError,
    ModelError,
    SensorError,
    SimulationDiverged,
    SingularityError,
    StateError,
    UvmsError,
)

if TYPE_CHECKING:
    from .analysis.metrics import summarize
    from .config import Config
    from .loading.config_loader import load_config
    from .loading.system_loader import load_system
    from .physics.state import State
    from .runner import run_config, simulate
    from .sim.results import Result, load_result
    from .sim.system import System

_install_moved_paths()

#: public name -> the module that defines it
_LAZY = {"Config": "config", "load_config": "loading.config_loader",
         "summarize": "analysis.metrics", "Result": "sim.results",
         "load_result": "sim.results", "run_config": "runner", "simulate": "runner",
         "State": "physics.state", "System": "sim.system",
         "load_system": "loading.system_loader"}


def __getattr__(name: str):
    """A public name, or a submodule (``uvms_pin.physics.kinematics``), imported on first use."""
    module = _LAZY.get(name)
    if module is not None:
        value = getattr(importlib.import_module(f".{module}", __name__), name)
    elif not name.startswith("__"):
        try:
            value = importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
            raise AttributeError(f"module 'uvms_pin' has no attribute {name!r}") from None
    else:
        raise AttributeError(f"module 'uvms_pin' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})


__all__ = [
    "Config",
    "ConfigError",
    "ModelError",
    "Result",
    "SensorError",
    "SimulationDiverged",
    "SingularityError",
    "State",
    "StateError",
    "System",
    "UvmsError",
    "load_config",
    "load_result",
    "load_system",
    "run_config",
    "simulate",
    "summarize",
]
__version__ = "0.1.0"
