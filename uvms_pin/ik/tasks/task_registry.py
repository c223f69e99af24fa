"""Registry of IK tasks, keyed by the names configs use (``control.ik.levels[i].task``).

Tasks are plugins like the motion controllers and force schemes
(:mod:`uvms_pin.control.base`), on the same :class:`~uvms_pin.registry.PluginRegistry`.
A task class declares its config parameters as a frozen dataclass ``Params`` (see
:class:`~uvms_pin.ik.tasks.task.Task`: angles as ``<name>_deg`` fields in degrees) and is
registered with a decorator::

    @register_task("my_task")
    class MyTask(Task):
        @dataclass(frozen=True)
        class Params:
            target_deg: float = 0.0       # [deg] -> the constructor's target [rad]
            gain: float = 1.0             # [1/s]

        def __init__(self, target=0.0, gain=1.0): ...

Another package adds a task without editing this one through a Python entry point in the
group ``uvms_pin.ik_tasks`` (name = task name, value = ``package.module:Class``), loaded
lazily the first time the registry is read.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any, TypeVar

from ...registry import PluginRegistry
from .task import Task

if TYPE_CHECKING:
    from ...sim.system import System

#: Entry point group of IK task plugins.
IK_TASK_GROUP = "uvms_pin.ik_tasks"

_T = TypeVar("_T", bound=type)


def _build(cls: type[Task], system: System, params: Any) -> Task:
    return cls.from_params(system, params)


_TASKS = PluginRegistry("IK task", IK_TASK_GROUP, Task, ("uvms_pin.ik.tasks",),
                        name_attr="task_type", name_key="task", build=_build)


def register_task(name: str) -> Callable[[_T], _T]:
    """Class decorator: register a :class:`Task` subclass under the config name ``name``.

    Raises:
        TypeError: not a Task, or ``Params`` is not a frozen dataclass.
        ValueError: the name is taken by another class.
    """
    return lambda cls: _TASKS.register(name, cls)


def ik_tasks() -> dict[str, type[Task]]:
    """Registered IK tasks, name -> class (built-ins and entry points)."""
    return _TASKS.all()


def refresh_ik_tasks() -> None:
    """Read the ``uvms_pin.ik_tasks`` entry points again (e.g. after installing a plugin)."""
    _TASKS.refresh()


def make_task(system: System, name: str, params: Mapping | None = None, *,
              source: str = "<dict>", prefix: str = "") -> Task:
    """Build the IK task ``name`` for ``system`` from a config parameter mapping.

    Args:
        params: parameter name -> value in config units (``*_deg`` keys in degrees);
            missing keys take the task's defaults.
        source, prefix: file and key path named in error messages, e.g.
            ``prefix="control.ik.levels[1].params"``.

    Raises:
        ConfigError: unknown task (lists the known ones), unknown, missing or mistyped
            parameter (names its key path and lists the known keys), invalid value.
    """
    return _TASKS.make(system, name, params, source, prefix)
