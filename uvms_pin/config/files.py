"""Config files: reading YAML, resolving paths against the file that names them, and
``extends:`` (a child merged over its base).  The only part of the config that reads files."""

from __future__ import annotations

import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from ..errors import ConfigError


def read_yaml(path: str | Path) -> dict:
    """Read a YAML mapping from ``path``; errors name the file."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: config file not found.")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not a text file (byte {exc.start} is not UTF-8); expected "
                          "a YAML config.") from exc
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read the config: {exc.strerror or exc}.") from exc
    if "\x00" in text:
        raise ConfigError(f"{path}: not a text file (it holds NUL bytes); expected a YAML "
                          "config.")
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from exc
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: the top level must be a mapping, got {type(data).__name__}.")
    return data


def is_model_name(value: object) -> bool:
    """A bare model name (``ur5``, ``bluerov2_heavy``: no folder, no suffix, no URI), which
    ``uvms-pin models`` lists, as opposed to a URDF path."""
    return (isinstance(value, str) and bool(re.fullmatch(r"[A-Za-z0-9_\-]+", value))
            and not value.startswith("-"))


def resolve_path(value: str, base_dir: Path | None) -> str:
    """Resolve a relative file path in a config against the config's folder.

    ``package://`` URIs are left for :mod:`uvms_pin.model.uvms_model` to resolve, bare model
    names for :func:`_named_models`.
    """
    if value.startswith("package://") or base_dir is None or is_model_name(value):
        return value
    p = Path(value).expanduser()
    return str(p if p.is_absolute() else (base_dir / p).resolve())


#: lists of named items that a child merges into its base's by name (``extends:``)
MERGED_BY_NAME = (("system", "ballast"), ("system", "contacts"))
#: lists of named items that a child replaces as a whole, with a warning for each base item
#: it drops (a thruster layout is one design: its allocation matrix B is the set's)
REPLACED_WITH_WARNING = (("system", "actuators", "thrusters"),)


class ExtendsWarning(UserWarning):
    """A config that ``extends:`` another drops items of the base's list."""


def deep_merge(base: Mapping, override: Mapping, source: str = "",
               _path: tuple[str, ...] = ()) -> dict:
    """``override`` on top of ``base``; mappings merge key by key, ``null`` deletes the
    base's key (its default applies), anything else replaces.

    A mapping that names a different plugin (``name`` differs) replaces the base's whole,
    so that one plugin's parameters never leak into another's.  Lists replace, except
    ``system.ballast`` and ``system.contacts`` (:data:`MERGED_BY_NAME`), whose items merge
    by ``name``: a child's item of a base item's name merges over it key by key, new names
    are added after the base's, and ``{name: X, remove: true}`` drops the base's item X.
    ``system.actuators.thrusters`` replaces, with an :class:`ExtendsWarning` (naming
    ``source``, the child's file) for the base's thrusters it drops.

    Raises:
        ConfigError: a ``remove: true`` item that names no item of the base's list.
    """
    out = dict(base)
    for key, value in override.items():
        path = (*_path, key)
        if value is None:                 # `key: null` deletes an inherited key
            out.pop(key, None)
            continue
        old = out.get(key)
        if (isinstance(value, Mapping) and isinstance(old, Mapping)
                and ("name" not in value or value.get("name") == old.get("name"))):
            out[key] = deep_merge(out[key], value, source, path)
        elif path in MERGED_BY_NAME and _named_items(value) and _named_items(old):
            out[key] = _merge_by_name(old, value, source, ".".join(path))
        else:
            if path in REPLACED_WITH_WARNING and _named_items(value) and _named_items(old):
                _warn_dropped(old, value, source, ".".join(path))
            out[key] = value
    return out


def _named_items(value: Any) -> bool:
    """A non-empty list whose every item is a mapping with a string ``name``."""
    return isinstance(value, list) and bool(value) and all(
        isinstance(v, Mapping) and isinstance(v.get("name"), str) for v in value)


def _merge_by_name(base: list, override: list, source: str, key: str) -> list:
    """The base's items with the child's merged in by name (see :func:`deep_merge`)."""
    out = [dict(item) for item in base]
    for item in override:
        index = next((i for i, old in enumerate(out) if old["name"] == item["name"]), None)
        if item.get("remove") is True:
            if index is None:
                where = f"{source}: " if source else ""
                raise ConfigError(
                    f"{where}key '{key}': {{name: {item['name']}, remove: true}} names no "
                    f"item of the base config's list {[o['name'] for o in out]}; expected "
                    "the name of an inherited item to drop.")
            del out[index]
        elif index is None:
            out.append(dict(item))
        else:
            out[index] = deep_merge(out[index], item, source)
    return out


def _warn_dropped(base: list, override: list, source: str, key: str) -> None:
    kept = {item["name"] for item in override}
    dropped = [item["name"] for item in base if item["name"] not in kept]
    if dropped:
        import warnings

        where = f"{source}: " if source else ""
        warnings.warn(f"{where}key '{key}' replaces the base config's list, so its "
                      f"{dropped} are dropped; list them again to keep them (a child's "
                      f"'{key.rsplit('.', 1)[-1]}' is the whole set).", ExtendsWarning,
                      stacklevel=3)


#: config keys that hold file paths, resolved against the folder of the file that sets them
_PATH_KEYS = (("system", "vehicle", "urdf"), ("system", "arm", "urdf"))


def _absolute_paths(data: dict, folder: Path) -> dict:
    """``data`` with its relative file paths made absolute against ``folder``."""
    out = dict(data)
    for keys in _PATH_KEYS:
        parents, node = [out], out
        for key in keys[:-1]:
            node = node.get(key) if isinstance(node, Mapping) else None
            if not isinstance(node, Mapping):
                break
            parents.append(node)
        else:
            value = node.get(keys[-1]) if isinstance(node, Mapping) else None
            if isinstance(value, str) and value and not value.startswith("package://"):
                # copy the mappings on the way down, then set the resolved path
                copies = [dict(p) for p in parents]
                copies[-1][keys[-1]] = resolve_path(value, folder)
                for i in range(len(keys) - 2, -1, -1):
                    copies[i][keys[i]] = copies[i + 1]
                out = copies[0]
    return out


def _read_with_extends(path: Path, chain: tuple[Path, ...]) -> dict:
    """Read ``path``; an ``extends: other.yaml`` key merges this file over that one.

    ``extends`` is a path relative to the extending file's folder (or absolute); the base
    may live in another folder, and its own relative paths resolve against *its* folder.
    """
    data = read_yaml(path)
    parent = data.pop("extends", None)
    if parent is None:
        return data
    if not isinstance(parent, str) or not parent.strip():
        raise ConfigError(f"{path}: key 'extends' must be a file path (relative to "
                          f"{path.parent}), got {parent!r}.")
    from .shipped import resolve_config

    # one resolution order (uvms_pin.config.shipped): a file relative to this one, then a
    # shipped name
    try:
        parent_path = resolve_config(parent, path.resolve().parent, ignore=path).resolve()
    except ConfigError as exc:
        raise ConfigError(f"{path}: key 'extends' is {parent!r} (a path relative to "
                          f"{path.resolve().parent}, or a shipped config's name): {exc}"
                          ) from exc
    if parent_path in chain or parent_path == path.resolve():
        raise ConfigError(f"{path}: 'extends: {parent}' makes a cycle.")
    base = _absolute_plugin_files(_read_with_extends(parent_path, (*chain, path.resolve())),
                                  parent_path.parent)
    if parent_path.parent != path.resolve().parent:
        base = _absolute_paths(base, parent_path.parent)
    merged = deep_merge(base, data, str(path))
    if isinstance(base.get("plugins"), list) and isinstance(data.get("plugins"), list):
        # the base's plugins stay loaded: a child's list adds to them
        merged["plugins"] = list(dict.fromkeys([*base["plugins"], *data["plugins"]]))
    return merged


def _absolute_plugin_files(data: dict, folder: Path) -> dict:
    """``data`` with the relative ``.py`` entries of its ``plugins:`` made absolute
    against ``folder``, the folder of the file that lists them."""
    entries = data.get("plugins")
    if not isinstance(entries, list):
        return data
    out = dict(data)
    out["plugins"] = [resolve_path(e, folder) if isinstance(e, str) and is_file_entry(e)
                      and not e.startswith("~") else e for e in entries]
    return out


def is_file_entry(text: str) -> bool:
    """Whether a ``plugins:`` entry names a file (``.py``, a separator or ``~``), not a
    module."""
    seps = {"/", os.sep} | ({os.altsep} if os.altsep else set())
    return text.endswith(".py") or text.startswith("~") or any(s in text for s in seps)
