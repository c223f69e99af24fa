"""YAML values into the annotated types of the schema: :func:`from_dict` checks every key
(unknown keys with close matches, missing keys, wrong types, in words)."""

from __future__ import annotations

import contextlib
import dataclasses
import math
import re
import types
import typing
from collections.abc import Mapping
from typing import Any, Union

import numpy as np

from ..errors import ConfigError, close_matches

#: words that YAML 1.1 (PyYAML) reads as booleans when unquoted
_YAML_BOOLEAN_WORDS = ("on", "off", "yes", "no", "true", "false", "y", "n")


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", str(tp))


def _describe(tp: Any) -> str:
    """The type ``tp`` in words, for messages: 'a number or a list of numbers'."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if tp is type(None):
        return "null"
    if origin in (Union, types.UnionType):
        words = [_describe(a) for a in args if a is not type(None)]
        words = list(dict.fromkeys(words))
        if type(None) in args:
            words.append("null")
        return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " or " + words[-1]
    if origin is typing.Literal:
        return f"one of {list(args)}"
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of {_plural(args[0])}"
        if len(set(args)) == 1:
            return f"a list of {len(args)} {_plural(args[0])}"
        return f"a list of {len(args)} entries"
    if dataclasses.is_dataclass(tp) or origin in (dict, Mapping, typing.Mapping) or tp is dict:
        return "a mapping"
    return {float: "a number", int: "an integer", bool: "true or false",
            str: "a string"}.get(tp, _type_name(tp))


def _plural(tp: Any) -> str:
    word = _describe(tp)
    for article in ("a ", "an "):
        if word.startswith(article):
            word = word[len(article):]
            if word.startswith("list of "):       # a list of 3 numbers -> lists of 3 numbers
                return "lists" + word[len("list"):]
            return {"number": "numbers", "integer": "integers", "string": "strings",
                    "mapping": "mappings"}.get(word, word + "s")
    return word


#: a float that PyYAML (YAML 1.1) reads as a string: 1.0e4, 1e-3 (no dot or no exponent sign)
_YAML11_FLOAT = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+$")


def plain_values(value: Any) -> Any:
    """``value`` with NumPy scalars (``np.float32``, ``np.int64``, ``np.True_``) and arrays
    made the Python values they hold (floats, ints, bools, nested lists), in mappings and
    lists at any depth: a dict config reads as its YAML would."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Mapping):
        return {plain_values(k): plain_values(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(plain_values(v) for v in value)
    return value


def _convert(value: Any, tp: Any, where: str, source: str) -> Any:
    """Convert a YAML value to the annotated type ``tp``, or raise ConfigError.  A NumPy
    scalar or array is read as the Python value it holds (:func:`plain_values`)."""
    if isinstance(value, (np.generic, np.ndarray)):
        value = plain_values(value)
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if tp is Any:
        return value
    if origin in (Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _convert(value, arg, where, source)
            except ConfigError as exc:
                errors.append(str(exc))
        if len(errors) == 1:
            raise ConfigError(errors[0])
        raise ConfigError(f"{source}: key '{where}' has value {value!r}; expected "
                          f"{_describe(tp)}.")
    if origin is typing.Literal:
        if value not in args or (isinstance(value, bool) and not any(
                isinstance(a, bool) for a in args)):
            words = sorted(a for a in args if isinstance(a, str)
                           and a.lower() in _YAML_BOOLEAN_WORDS)
            hint = (f" YAML reads an unquoted {' / '.join(words)} as true or false: write "
                    f"it in quotes, e.g. kind: \"{words[0]}\"."
                    if isinstance(value, bool) and words else "")
            raise ConfigError(f"{source}: key '{where}' is {value!r}; expected one of "
                              f"{list(args)}.{close_matches(str(value), map(str, args))}{hint}")
        return value
    if dataclasses.is_dataclass(tp):
        return from_dict(tp, value, source=source, prefix=where)
    if origin in (tuple,):
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{source}: key '{where}' must be a list, got {value!r}.")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(v, args[0], f"{where}[{i}]", source)
                         for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(f"{source}: key '{where}' must have {len(args)} entries, "
                              f"got {len(value)}: {value!r}.")
        return tuple(_convert(v, a, f"{where}[{i}]", source)
                     for i, (v, a) in enumerate(zip(value, args, strict=True)))
    if origin in (dict, Mapping, typing.Mapping) or tp is dict:
        if not isinstance(value, Mapping):
            raise ConfigError(f"{source}: key '{where}' must be a mapping, got {value!r}.")
        ktp, vtp = args if args else (Any, Any)
        return types.MappingProxyType({
            _convert(k, ktp, where, source): _convert(v, vtp, f"{where}.{k}", source)
            for k, v in value.items()})
    if tp is float:
        if isinstance(value, str) and _YAML11_FLOAT.match(value.strip()):
            # PyYAML (YAML 1.1) reads 1.0e4 as a string: accept exponent float literals
            with contextlib.suppress(ValueError):
                value = float(value)
        if isinstance(value, str):
            raise ConfigError(f"{source}: key '{where}' must be a number, got the string "
                              f"{value!r} (write numbers without quotes).")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{source}: key '{where}' must be a number, got {value!r}.")
        if not math.isfinite(value):
            raise ConfigError(f"{source}: key '{where}' must be finite, got {value!r}.")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{source}: key '{where}' must be an integer, got {value!r}.")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{source}: key '{where}' must be true or false, got {value!r}.")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{source}: key '{where}' must be a string, got {value!r}.")
        return value
    raise TypeError(f"unsupported config type {tp!r} at {where}")  # a bug in the schema


def from_dict(cls: type, data: Any, source: str = "<dict>", prefix: str = "") -> Any:
    """Build the frozen dataclass ``cls`` from a mapping, checking every key.

    Raises:
        ConfigError: on an unknown key (with close matches), a missing key or a wrong type.
    """
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        where = prefix or "<top level>"
        raise ConfigError(f"{source}: key '{where}' must be a mapping, got {data!r}.")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)
              if f.init and not f.metadata.get("set_by_loader")}
    for key in data:
        if key not in fields:
            path = f"{prefix}.{key}" if prefix else str(key)
            raise ConfigError(f"{source}: unknown key '{path}'. Known keys here: "
                              f"{sorted(fields)}.{close_matches(str(key), fields)}")
    kwargs = {}
    for name, field in fields.items():
        path = f"{prefix}.{name}" if prefix else name
        if name in data:
            kwargs[name] = _convert(data[name], hints[name], path, source)
        elif (field.default is dataclasses.MISSING
              and field.default_factory is dataclasses.MISSING):
            raise ConfigError(f"{source}: missing key '{path}' "
                              f"(expected {_type_name(hints[name])}).")
    return cls(**kwargs)
