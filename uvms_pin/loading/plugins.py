"""Plugins without packaging: import the modules and files a config's ``plugins:`` lists.

Importing a plugin module runs its register decorators (``@register_motion_controller``,
``@register_force_scheme``, ``@register_task``, ``@register_integrator``), after which a
config names its classes like the built-in ones (docs/plugins.md).  An entry is either

* a **file**: it ends in ``.py`` or contains a path separator (``./my_force.py``,
  ``~/uvms/my_pd.py``, ``/abs/path/my_task.py``).  A relative path is relative to
  ``base_dir`` (a config's folder; the current folder for ``--plugin``); ``~`` is
  expanded.  The file is imported under a name derived from its resolved path
  (:func:`plugin_module_name`), so the same file reached twice (two configs, ``extends:``,
  a symlink) is imported once, and two files with the same stem in different folders do
  not clash.  Its folder is *not* put on ``sys.path``: a plugin file is self-contained
  (shared code goes into a package, listed by its module name).  A ``__init__.py`` is
  imported as a package, so its relative imports work;
* a **module name**: anything else (``my_controllers``, ``my_pkg.laws``), imported with
  :func:`importlib.import_module` from ``sys.path``, never looked up as a file beside the
  config.  When no such module exists but ``<base_dir>/<name>.py`` does, the error says to
  write ``./<name>.py``.

So a name is a module and a path is a file, whatever exists on disk: ``my_pd`` is never
``./my_pd.py``, and ``my_pd.py`` is always a file (a submodule called ``py`` cannot be
listed).  Nothing here changes ``sys.path``.  Every failure is a
:class:`~uvms_pin.errors.PluginError` naming the entry, its key (``plugins[i]`` in
``source``) and, for an import that raised, the original error's type, message and the
line of the plugin where it raised; a module that raised registers nothing.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import os
import re
import sys
import traceback
from collections.abc import Iterable, Mapping
from pathlib import Path
from types import ModuleType

from ..config.files import is_file_entry
from ..errors import PluginError

#: Prefix of the module names that plugin files are imported under.
FILE_MODULE_PREFIX = "uvms_pin_plugin_"

_MESSAGE_MAX = 300          # characters of the original error kept in a message


def plugin_module_name(path: str | os.PathLike[str]) -> str:
    """The module name a plugin file is imported under: stable for one resolved path.

    ``uvms_pin_plugin_<stem>_<8 hex digits of the path's SHA-1>``; a package's
    ``__init__.py`` takes its folder's name as stem.
    """
    path = Path(path).resolve()
    stem = path.parent.name if path.name == "__init__.py" else path.stem
    digest = hashlib.sha1(str(path).encode("utf-8")).hexdigest()[:8]
    return f"{FILE_MODULE_PREFIX}{re.sub(r'[^0-9A-Za-z_]', '_', stem)}_{digest}"


def load_plugins(entries: Iterable[str | os.PathLike[str]] | None,
                 base_dir: str | os.PathLike[str] | None = None,
                 source: str = "the command line", *, key: str = "plugins"
                 ) -> list[ModuleType]:
    """Import every plugin of ``entries`` (module names or ``.py`` paths), in order.

    Args:
        entries: the config's ``plugins:`` list (or the ``--plugin`` values); None: none.
        base_dir: folder that relative file paths start from: the config's folder, or the
            current folder (None) for the command line.
        source: where the entries come from, for messages: the config's file, or
            ``"the command line"``.
        key: the entries' key, for messages: ``plugins[i]`` (``--plugin`` for the CLI).

    Returns:
        the imported modules, one per entry (a module already imported is returned again,
        not re-executed).

    Raises:
        PluginError: not a list; an entry that is neither a module name nor a path; a
            missing file; no such module; an import that raised (its type, message and
            the plugin line where it raised).
    """
    if entries is None:
        return []
    if (isinstance(entries, (str, bytes, os.PathLike, Mapping))
            or not isinstance(entries, Iterable)):
        raise PluginError(f"{source}: {key} must be a list of module names or .py paths, got "
                          f"{entries!r}; write {key}: [{entries}].")
    entries = list(entries)
    if not entries:
        return []
    base = Path(base_dir).expanduser() if base_dir is not None else Path.cwd()
    _load_registries()
    modules = []
    for i, entry in enumerate(entries):
        where = f"{source}: {key}[{i}]"
        text = os.fspath(entry) if isinstance(entry, (str, os.PathLike)) else entry
        if not isinstance(text, str) or not text.strip():
            raise PluginError(f"{where}: expected a module name or a path to a .py file, got "
                              f"{entry!r}.")
        text = text.strip()
        if is_file_entry(text):
            modules.append(_load_file(text, base, where, key))
        else:
            modules.append(_load_module(text, base, where, key))
    return modules


# ----------------------------------------------------------------------------- helpers


def _load_registries() -> None:
    """Read the built-in plugins and the entry points first, so that a plugin whose name
    is taken fails at its own import (and is named) rather than later, in a registry."""
    from ..control.base import force_schemes, motion_controllers
    from ..ik import ik_tasks

    motion_controllers()
    force_schemes()
    ik_tasks()


def _load_file(text: str, base: Path, where: str, key: str) -> ModuleType:
    path = Path(os.path.expanduser(text))
    path = (path if path.is_absolute() else base / path).resolve()
    if path.suffix != ".py":
        raise PluginError(f"{where}: '{text}' is a path but not a .py file ({path}); give a "
                          "Python file, or a module name (no '/' and no .py) to import from "
                          "sys.path.")
    if not path.is_file():
        raise PluginError(f"{where}: plugin file '{text}' not found (looked for {path}); a "
                          f"relative path starts from {base.resolve()}.")
    name = plugin_module_name(path)
    loaded = sys.modules.get(name)
    if loaded is not None:
        return loaded
    package = path.name == "__init__.py"
    spec = importlib.util.spec_from_file_location(
        name, path, submodule_search_locations=[str(path.parent)] if package else None)
    if spec is None or spec.loader is None:         # pragma: no cover - a .py always has one
        raise PluginError(f"{where}: cannot import plugin file {path}.")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module       # before running it: dataclasses look their module up
    try:
        spec.loader.exec_module(module)
    except (Exception, SystemExit) as exc:
        _forget(name)
        raise PluginError(f"{where}: importing plugin file {path} raised "
                          f"{_describe(exc, path.parent if package else path)} "
                          f"{_remedy(exc, key)}") from exc
    return module


def _load_module(name: str, base: Path, where: str, key: str) -> ModuleType:
    if not all(part.isidentifier() for part in name.split(".")):
        raise PluginError(f"{where}: '{name}' is neither a module name (dotted identifiers, "
                          "e.g. my_package.laws) nor a path to a .py file (e.g. "
                          f"./{name}.py).")
    try:
        return importlib.import_module(name)
    except (Exception, SystemExit) as exc:
        missing = getattr(exc, "name", None) if isinstance(exc, ModuleNotFoundError) else None
        if missing and (name == missing or name.startswith(missing + ".")):
            hint = _file_hint(name, base) or (" Install the package that provides it, or "
                                              "put its folder on PYTHONPATH.")
            raise PluginError(f"{where}: no module named '{missing}' (ModuleNotFoundError)."
                              f"{hint}") from exc
        _forget(name)
        raise PluginError(f"{where}: importing plugin module '{name}' raised "
                          f"{_describe(exc, _module_root(name))} {_remedy(exc, key)}"
                          ) from exc


def _remedy(exc: BaseException, key: str) -> str:
    """What to do about an import that raised."""
    drop = "drop that option" if key.startswith("-") else f"remove the entry from {key}"
    if isinstance(exc, ModuleNotFoundError):
        return f"Install the module it imports, or {drop}."
    return f"Fix it there, or {drop}."


def _file_hint(name: str, base: Path) -> str:
    """' There is <base>/<name>.py: ...' when a file of that name sits in ``base``."""
    candidate = base / (name.replace(".", os.sep) + ".py")
    if not candidate.is_file():
        return ""
    return (f" There is a file {candidate.resolve()}, but a name without '/' or .py is a "
            f"module imported from sys.path: write './{name.replace('.', '/')}.py' to load "
            "the file.")


def _module_root(name: str) -> Path | None:
    """The file or folder of the top-level package of ``name`` (nothing is executed)."""
    try:
        spec = importlib.util.find_spec(name.split(".")[0])
    except (ImportError, ValueError):
        return None
    if spec is None:
        return None
    if spec.submodule_search_locations:
        return Path(next(iter(spec.submodule_search_locations))).resolve()
    return Path(spec.origin).resolve() if spec.origin else None


def _describe(exc: BaseException, root: Path | None) -> str:
    """'<Type>: <message, one line> (at <file>:<line>).' with the plugin's own line."""
    if isinstance(exc, SyntaxError):
        message = exc.msg or str(exc)
        location = f"{exc.filename}:{exc.lineno}" if exc.filename else None
    else:
        message = str(exc)
        location = _raising_line(exc, root)
    message = " ".join(message.split()) or "(no message)"
    if len(message) > _MESSAGE_MAX:
        message = message[:_MESSAGE_MAX - 3] + "..."
    at = f" (at {location})" if location else ""
    return f"{type(exc).__name__}: {message}{at}."


def _raising_line(exc: BaseException, root: Path | None) -> str | None:
    """file:line of the deepest frame inside the plugin (``root``: its file or folder),
    else of the deepest frame outside the import machinery."""
    frames = [f for f in traceback.extract_tb(exc.__traceback__)
              if not f.filename.startswith("<frozen")]
    if not frames:
        return None

    def inside(filename: str) -> bool:
        try:
            path = Path(filename).resolve()
        except (OSError, ValueError):
            return False
        return root is not None and (path == root or root in path.parents)

    own = [f for f in frames if inside(f.filename)]
    frame = (own or frames)[-1]
    return f"{frame.filename}:{frame.lineno}"


def _forget(module: str) -> None:
    """Undo a failed import: drop the module and whatever it registered before raising,
    so that importing it again (fixed) does not find its names taken."""
    from ..control import base
    from ..ik.tasks import task_registry as registry
    from ..physics import integrators

    sys.modules.pop(module, None)

    def ours(cls: type) -> bool:
        owner = getattr(cls, "__module__", "") or ""
        return owner == module or owner.startswith(module + ".")

    for classes in (base._MOTION.classes, base._FORCE.classes, registry._TASKS.classes,
                    integrators._INTEGRATORS):
        for name in [n for n, cls in classes.items() if ours(cls)]:
            del classes[name]
