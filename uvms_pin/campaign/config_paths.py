"""Dotted paths into a config (``control.force.params.k_f``, ``system.thrusters[2].max``):
parsed, formatted, read, written, and checked against the config schema and the plugins'
parameters, so that a campaign axis names a key that exists.
"""

from __future__ import annotations

import dataclasses
import re
import types
import typing
from collections.abc import Mapping, Sequence
from typing import Any

from ..errors import ConfigError, close_matches

Segment = str | int
_SEGMENT = re.compile(r"([^.\[\]]+)|\[(-?\d+)\]|(\.)")


def parse_path(path: str, where: str) -> tuple[Segment, ...]:
    """``"system.contacts[1].point[0]"`` -> ``("system", "contacts", 1, "point", 0)``."""
    out: list[Segment] = []
    pos, expect_key = 0, True
    while pos < len(path):
        m = _SEGMENT.match(path, pos)
        if m is None:
            break
        key, index, dot = m.groups()
        if key is not None:
            if not expect_key:
                break
            out.append(key)
            expect_key = False
        elif index is not None:
            if expect_key or int(index) < 0:
                break
            out.append(int(index))
        elif dot is not None:
            if expect_key:
                break
            expect_key = True
        pos = m.end()
    if pos != len(path) or expect_key or not out or not isinstance(out[0], str):
        raise ConfigError(f"{where}: '{path}' is not a parameter path; expected keys joined "
                          "by dots with list indices in brackets, e.g. "
                          "'system.contacts[0].stiffness'.")
    return tuple(out)


def format_path(segments: Sequence[Segment]) -> str:
    """The inverse of :func:`parse_path`."""
    text = ""
    for s in segments:
        text += f"[{s}]" if isinstance(s, int) else (f".{s}" if text else s)
    return text


def has_path(data: Any, segments: Sequence[Segment]) -> bool:
    """True when ``segments`` reach a value that ``data`` sets."""
    node = data
    for seg in segments:
        if isinstance(seg, int):
            if not isinstance(node, list) or seg >= len(node):
                return False
        elif not isinstance(node, Mapping) or seg not in node:
            return False
        node = node[seg]
    return True


def check_path(data: Mapping, segments: Sequence[Segment]) -> str | None:
    """None when ``segments`` name a value of the config ``data``: one it sets, or one the
    config schema (:class:`uvms_pin.config.Config`, and the plugins' ``Params``) knows and
    leaves at its default; else what is wrong.  A list entry must exist in ``data``."""
    from ..config import Config

    return _schema_problem(Config, data, tuple(segments), 0, data)


def _plugin_params(raw: Mapping, prefix: tuple[Segment, ...]) -> type | None:
    """The ``Params`` class of the plugin whose ``params`` mapping ``prefix`` names."""
    if len(prefix) != 3 or prefix[0] != "control" or prefix[2] != "params":
        return None
    from ..control import base

    registry = {"motion_controller": base.motion_controllers,
                "force_scheme": base.force_schemes}.get(str(prefix[1]))
    node = raw.get("control", {}).get(prefix[1]) if registry else None
    if not isinstance(node, Mapping):
        return None
    cls = registry().get(node.get("name"))
    params = getattr(cls, "Params", None)
    return params if dataclasses.is_dataclass(params) else None


def _schema_problem(tp: Any, node: Any, segments: tuple[Segment, ...], k: int,
                    raw: Mapping) -> str | None:
    """Walk the schema type ``tp`` and the config value ``node`` along ``segments[k:]``."""
    if k == len(segments):
        return None
    seg = segments[k]
    here = format_path(segments[:k]) or "<top level>"
    params = _plugin_params(raw, segments[:k])
    if params is not None and params is not tp:  # a plugin's params: its Params class
        return _schema_problem(params, node, segments, k, raw)
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is Any:
        if node is None:
            return None  # free-form (a task's params): the dry run checks it
        if isinstance(seg, int):
            return (None if isinstance(node, list) and seg < len(node) else
                    f"'{here}' has no entry [{seg}]")
        if not isinstance(node, Mapping):
            return f"'{here}' is {node!r}, not a mapping"
        return _schema_problem(Any, node.get(seg), segments, k + 1, raw)
    if origin in (typing.Union, types.UnionType):
        problems = [_schema_problem(a, node, segments, k, raw) for a in args
                    if a is not type(None)]
        return None if any(p is None for p in problems) else problems[0]
    if dataclasses.is_dataclass(tp):
        fields = [f.name for f in dataclasses.fields(tp)
                  if f.init and f.name not in ("base_dir", "raw")]
        if isinstance(seg, int):
            return f"'{here}' is a mapping, so [{seg}] does not apply"
        if seg not in fields:
            return (f"no key '{seg}' at '{here}'; keys there: {sorted(fields)}."
                    f"{close_matches(seg, fields)}")
        child = node.get(seg) if isinstance(node, Mapping) else None
        return _schema_problem(typing.get_type_hints(tp)[seg], child, segments, k + 1, raw)
    if origin is tuple:
        if not isinstance(seg, int):
            return f"'{here}' is a list, so '{seg}' does not apply"
        if not isinstance(node, list):
            return (f"'{here}' is not set in the base config, so there is no entry [{seg}] "
                    "to vary (vary the whole list)")
        if seg >= len(node):
            return f"'{here}' has {len(node)} entries, so [{seg}] is out of range"
        elem = (args[0] if len(args) == 2 and args[1] is Ellipsis else
                args[seg] if seg < len(args) else Any)
        return _schema_problem(elem, node[seg], segments, k + 1, raw)
    if origin in (dict, Mapping) or tp is dict:
        if isinstance(seg, int):
            return f"'{here}' is a mapping, so [{seg}] does not apply"
        child = node.get(seg) if isinstance(node, Mapping) else None
        return _schema_problem(args[1] if args else Any, child, segments, k + 1, raw)
    return f"'{here}' is a single value, so '{format_path(segments[k:])}' does not apply"


def get_path(data: Mapping, segments: Sequence[Segment]) -> Any:
    """The value at ``segments``, or KeyError/IndexError."""
    node: Any = data
    for seg in segments:
        node = node[seg]
    return node


def set_path(data: dict, segments: Sequence[Segment], value: Any) -> None:
    """Set the value at ``segments`` in place, creating missing mappings on the way."""
    node: Any = data
    for seg in segments[:-1]:
        if isinstance(seg, str) and seg not in node:
            node[seg] = {}
        node = node[seg]
    node[segments[-1]] = value
