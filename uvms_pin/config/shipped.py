"""The models and configs that ship with the package: ``urdf/`` and ``configs/``.

In a checkout (and an editable install) they are the repository's top-level ``urdf/`` and
``configs/``; a wheel carries the same two folders as ``uvms_pin/_data/urdf`` and
``uvms_pin/_data/configs`` (see ``pyproject.toml``).  Either way they sit side by side, so
a config's relative ``../urdf/...`` paths and ``extends:`` siblings resolve unchanged.

A *bare name* (``paper_scheme2``: no folder, no ``.yaml``) names a shipped config:
:func:`shipped_config` finds its file, :func:`shipped_configs` lists them with their
one-line descriptions (``uvms-pin configs``).

:func:`resolve_config` is the one resolution order of a config (or campaign) argument, used
by ``check``, ``run``, ``view --config``, ``extends:``, ``sweep`` and a campaign's ``base:``:

1. a file at that path (relative to the folder of the file that names it, or the working
   folder); a folder of that name is not a config and is passed over;
2. then a shipped config of that bare name.

When a local file and a shipped config both match (a file named exactly so, or a local
``NAME.yaml``/``NAME.yml`` beside a shipped ``NAME``), a :class:`ShippedNameWarning` says
which one was used and how to choose the other.
"""

from __future__ import annotations

import os
import re
import warnings
from pathlib import Path

import yaml

from ..errors import ConfigError, close_matches

_PACKAGE = Path(__file__).resolve().parent.parent        # uvms_pin/
_SUFFIXES = (".yaml", ".yml")


def data_dir() -> Path:
    """The folder holding ``urdf/`` and ``configs/``: ``uvms_pin/_data`` in an installed
    wheel, else the checkout's root (the folder above the package)."""
    for root in (_PACKAGE / "_data", _PACKAGE.parent):
        if (root / "configs").is_dir() and (root / "urdf").is_dir():
            return root
    raise ConfigError(f"the shipped urdf/ and configs/ folders are missing from {_PACKAGE} "
                      "(and from the folder above it); reinstall uvms-pin.")


def configs_dir() -> Path:
    """The shipped ``configs/`` folder."""
    return data_dir() / "configs"


def urdf_dir() -> Path:
    """The shipped ``urdf/`` folder."""
    return data_dir() / "urdf"


def is_bare_name(value: object) -> bool:
    """True for a string such as ``paper_scheme2``: no folder separator, no leading ``~`` or
    ``.``, no ``.yaml``/``.yml`` suffix.  Such a string may name a shipped config (after a
    file of that name: :func:`resolve_config`)."""
    if not isinstance(value, str) or not value.strip():
        return False
    if "/" in value or "\\" in value or value.startswith(("~", ".")):
        return False
    return not value.lower().endswith(_SUFFIXES)


def shipped_names(folder: Path | None = None) -> list[str]:
    """The names of the shipped configs (``configs/*.yaml``; or of the YAML files of
    ``folder``, e.g. the shipped campaigns), sorted."""
    try:
        folder = configs_dir() if folder is None else folder
        return sorted(p.stem for p in folder.iterdir()
                      if p.suffix in _SUFFIXES and p.is_file())
    except (ConfigError, OSError):
        return []


def shipped_config(name: str) -> Path:
    """The file of the shipped config ``name`` (a bare name, e.g. ``paper_scheme2``).

    Raises:
        ConfigError: no shipped config has that name; the message lists the shipped names,
            with a close match when there is one.
    """
    folder = configs_dir()
    for suffix in _SUFFIXES:
        path = folder / f"{name}{suffix}"
        if path.is_file():
            return path
    names = shipped_names()
    raise ConfigError(f"{name}: no such config file, and no shipped config has that name."
                      f"{close_matches(name, names)} Shipped configs (uvms-pin configs): "
                      f"{', '.join(names) or 'none'}; or give a path to a YAML file.")


def campaigns_dir() -> Path:
    """The shipped campaigns' folder, ``configs/campaigns``."""
    return configs_dir() / "campaigns"


class ShippedNameWarning(UserWarning):
    """A name matched both a local file and a shipped config (or campaign); the message says
    which one was used and how to choose the other (:func:`resolve_config`)."""


def _same(a: Path, b: Path | None) -> bool:
    if b is None:
        return False
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def _shown(path: Path) -> str:
    """A path as a user would type it: ``./name.yaml`` for a relative one."""
    return str(path) if path.is_absolute() or path.parts[:1] in (("..",), (".",)) \
        else f"./{path}"


def resolve_config(value: str | os.PathLike, folder: str | Path | None = None, *,
                   shipped: Path | None = None, what: str = "config",
                   ignore: Path | None = None, note: bool = True) -> Path:
    """The file that a config argument names, in the one resolution order:

    1. a file at that path (relative to ``folder``, else to the working folder); a folder
       of that name is not a config and is passed over;
    2. then the shipped config of that bare name (``shipped``: the folder of the shipped
       files, by default ``configs/``; ``campaigns_dir()`` for campaigns).

    When both a local file and a shipped one match (a file named exactly ``value``, or a
    ``value.yaml``/``.yml`` in ``folder`` other than ``ignore``, the file that names it), a
    :class:`ShippedNameWarning` (unless not ``note``) says which one was used.

    Raises:
        ConfigError: neither matches; the message lists the shipped names (with the close
            ones), says when the path is a folder, and names the shipped config that a
            missing ``NAME.yaml`` may have meant.
    """
    raw = os.fspath(value)
    if not isinstance(raw, str):
        raise ConfigError(f"{raw!r}: expected a {what} path or name as text.")
    path = Path(raw).expanduser()
    if folder is not None and not path.is_absolute():
        path = Path(folder) / path
    bare = isinstance(value, str) and is_bare_name(raw)
    try:
        home = configs_dir() if shipped is None else shipped
    except ConfigError:
        home = None
    found = None
    if bare and home is not None:
        found = next((home / f"{raw}{s}" for s in _SUFFIXES if (home / f"{raw}{s}").is_file()),
                     None)
    if path.is_file():
        if found is not None and note and not _same(path, found):
            warnings.warn(f"{raw}: used the local file {_shown(path)}, not the shipped {what} "
                          f"of that name ({found}).", ShippedNameWarning, stacklevel=3)
        return path
    if found is not None:
        local = [path.with_name(raw + s) for s in _SUFFIXES]
        local = [p for p in local if p.is_file() and not _same(p, found) and not _same(p, ignore)]
        if local and note:
            typed = local[0].name if folder is not None else _shown(local[0])
            warnings.warn(f"{raw}: used the shipped {what} {found}, not the local file "
                          f"{_shown(local[0])} (a bare name is a shipped {what} unless a file "
                          f"has exactly that name); to use the local file, give its path: "
                          f"{typed}.", ShippedNameWarning, stacklevel=3)
        return found
    raise ConfigError(_not_found(raw, path, bare, home, what))


def _not_found(raw: str, path: Path, bare: bool, home: Path | None, what: str) -> str:
    """The message for a config argument that names no file and no shipped config."""
    names = shipped_names(home) if home is not None else []
    listing = (f"Shipped {what}s (uvms-pin configs): {', '.join(names) or 'none'}")
    if path.is_dir():
        return (f"{raw}: is a folder, not a {what} file, and no shipped {what} has that name."
                f"{close_matches(path.name, names)} {listing}; or give a path to a YAML file.")
    if bare:
        return (f"{raw}: no such {what} file, and no shipped {what} has that name."
                f"{close_matches(raw, names)} {listing}; or give a path to a YAML file.")
    stem = path.name[:-len(path.suffix)] if path.suffix.lower() in _SUFFIXES else path.name
    if stem in names:
        return (f"{path}: {what} file not found. The shipped {what} '{stem}' is named "
                f"without folder or suffix: give the bare name {stem}.")
    return (f"{path}: {what} file not found.{close_matches(stem, names)} A shipped {what} is "
            f"given by its bare name, without .yaml. {listing}.")


_SENTENCE_END = re.compile(r"(?<=[.!?])\s+(?=[A-Z(])")


def first_sentence(text: str) -> str:
    """The first sentence of ``text``, on one line ("eq. 35" does not end a sentence)."""
    text = " ".join(text.split())
    return _SENTENCE_END.split(text, maxsplit=1)[0] if text else ""


def describe(path: str | Path) -> str:
    """A config's one-line description: the first sentence of its ``description:`` key,
    else that of its first block of comment lines, else ''."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return ""
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        data = None
    if isinstance(data, dict) and isinstance(data.get("description"), str) \
            and data["description"].strip():
        return first_sentence(data["description"])
    comment: list[str] = []                  # the first block of comment lines
    for line in text.splitlines():
        line = line.strip()
        if line.startswith("#") and line.lstrip("#").strip():
            comment.append(line.lstrip("#").strip())
        elif comment:
            break
    return first_sentence(" ".join(comment))


def shipped_configs() -> list[tuple[str, str]]:
    """``(name, one-line description)`` of every shipped config, sorted by name."""
    folder = configs_dir()
    out = []
    for name in shipped_names():
        path = next(folder / f"{name}{s}" for s in _SUFFIXES if (folder / f"{name}{s}").is_file())
        out.append((name, describe(path)))
    return out


__all__ = ["ShippedNameWarning", "campaigns_dir", "configs_dir", "data_dir", "describe",
           "first_sentence", "is_bare_name", "resolve_config", "shipped_config",
           "shipped_configs", "shipped_names", "urdf_dir"]
