"""A registry of plugin classes for one family, keyed by name, with lazily loaded entry points.

Used by the motion controllers and force schemes (:mod:`uvms_pin.control.base`), the IK
tasks (:mod:`uvms_pin.ik.tasks.task_registry`) and the integrators
(:mod:`uvms_pin.physics.integrators`, no entry points and no parameters).  A plugin class
with parameters has a frozen dataclass ``Params``; :meth:`PluginRegistry.make` validates
a parameter mapping into it with :func:`uvms_pin.config.from_dict` and builds the plugin.
"""

from __future__ import annotations

import dataclasses
import importlib
import warnings
from collections.abc import Callable, Mapping
from importlib import metadata
from typing import Any

from .config import from_dict
from .errors import ConfigError, UvmsError, close_matches


class PluginRegistry:
    """Name -> plugin class for one family (``kind``), with the entry points of ``group``
    loaded lazily the first time the registry is read.

    Args:
        kind: what a plugin is, for messages ("motion controller", "IK task").
        group: entry point group; None: none (plugins register by being imported).
        base: the class every plugin derives from.
        builtin: modules that register the built-in plugins (imported on first read).
        name_attr: class attribute that :meth:`register` sets to the plugin's name.
        name_key: config key beside ``params`` that holds the name (for messages).
        build: ``build(cls, system, params)`` makes a plugin from its validated Params;
            None calls ``cls(system, params)``.
        params: whether a plugin class must have a frozen dataclass ``Params``.
    """

    def __init__(self, kind: str, group: str | None, base: type, builtin: tuple[str, ...], *,
                 name_attr: str = "name", name_key: str = "name",
                 build: Callable[[type, Any, Any], Any] | None = None,
                 params: bool = True) -> None:
        self.kind = kind                 # "motion controller" / "force scheme" / "IK task"
        self.group = group
        self.base = base
        self.builtin = builtin           # modules that register the built-in plugins
        self.name_attr = name_attr
        self.name_key = name_key
        self.build = build
        self.params = params
        self.classes: dict[str, type] = {}
        self.failures: dict[str, str] = {}   # entry point name -> why it did not load
        self.loaded = False

    def register(self, name: str, cls: type) -> type:
        if not isinstance(name, str) or not name:
            raise TypeError(f"a {self.kind} name must be a non-empty string, got {name!r}.")
        if not (isinstance(cls, type) and issubclass(cls, self.base)):
            raise TypeError(f"{cls!r} is not a subclass of {self.base.__name__}.")
        params = getattr(cls, "Params", None)
        if self.params and not (dataclasses.is_dataclass(params)
                                and params.__dataclass_params__.frozen):
            raise TypeError(f"{cls.__name__}.Params must be a frozen dataclass.")
        known = self.classes.get(name)
        if known is not None and known is not cls:
            raise ValueError(f"{self.kind} name '{name}' is already taken by "
                             f"{known.__module__}.{known.__qualname__}.")
        setattr(cls, self.name_attr, name)
        self.classes[name] = cls
        return cls

    def _load(self) -> None:
        if self.loaded:
            return
        self.loaded = True
        for module in self.builtin:
            try:
                importlib.import_module(module)
            except ModuleNotFoundError as exc:
                if exc.name != module:   # a missing dependency inside it: a real error
                    raise
        if self.group is None:
            return
        for ep in metadata.entry_points(group=self.group):
            if ep.name in self.classes:
                continue
            try:
                obj = ep.load()
            except Exception as exc:  # a broken third-party plugin must not hide the rest
                self._fail(ep, f"{type(exc).__name__}: {exc}")
                continue
            if not (isinstance(obj, type) and issubclass(obj, self.base)):
                self._fail(ep, f"{obj!r} is not a {self.base.__name__} subclass")
                continue
            if obj not in self.classes.values():
                try:
                    self.register(ep.name, obj)
                except (TypeError, ValueError) as exc:
                    self._fail(ep, str(exc))

    def _fail(self, ep: metadata.EntryPoint, why: str) -> None:
        self.failures[ep.name] = f"entry point {ep.name} = {ep.value}: {why}"
        warnings.warn(f"uvms_pin: {self.kind} plugin {self.failures[ep.name]}", stacklevel=3)

    def refresh(self) -> None:
        """Read the entry points again at the next access (e.g. after an install)."""
        self.loaded = False
        self.failures.clear()

    def all(self) -> dict[str, type]:
        self._load()
        return dict(self.classes)

    def get(self, name: str, source: str, where: str) -> type:
        classes = self.all()
        if name in classes:
            return classes[name]
        failed = self.failures.get(name)
        if failed is not None:
            raise ConfigError(f"{source}: {where}{self.kind} '{name}' failed to load ({failed}).")
        raise ConfigError(f"{source}: {where}unknown {self.kind} '{name}'. Known: "
                          f"{sorted(classes)}.{close_matches(str(name), classes)}")

    def make(self, system: Any, name: str, params: Mapping | None, source: str,
             prefix: str) -> Any:
        """The plugin ``name`` built for ``system`` (the :class:`~uvms_pin.sim.system.System`,
        typed loosely so that the registry stands below the simulator) from its checked
        ``params``; messages name ``source`` and the key ``prefix``."""
        # the name sits beside the parameters: "<x>.params" -> "<x>.<name_key>"
        key = (prefix[:-len(".params")] + "." + self.name_key if prefix.endswith(".params")
               else prefix)
        # messages name the config file the system was loaded from (source is its name)
        config = getattr(system, "config", None)
        file = getattr(config, "source_file", None)
        label = file if file and source in (getattr(config, "name", None), "<dict>") \
            else source
        cls = self.get(name, label, f"key '{key}': " if key else "")
        pars = from_dict(cls.Params, params, source=label, prefix=prefix)
        try:
            return cls(system, pars) if self.build is None else self.build(cls, system, pars)
        except UvmsError as exc:
            message = str(exc)
            if label in message:
                raise
            where = f"key '{prefix}' ({self.kind} '{name}')" if prefix else \
                f"{self.kind} '{name}'"
            try:
                new = type(exc)(f"{label}: {where}: {message}")
            except TypeError:       # an error class with its own constructor
                raise exc from None
            raise new from exc
