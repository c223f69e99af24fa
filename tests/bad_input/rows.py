"""The row types of tests/bad_input/test_bad_input.py (issue 15): one row per bad input."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from uvms_pin.errors import UvmsError

#: a patch value that deletes the key
DELETE = object()


@dataclass(frozen=True)
class ConfigRow:
    """A config that must be refused by ``uvms-pin check`` and by the API (load the system,
    build the simulator and start a run: everything ``run`` does short of simulating).

    ``patch`` maps dotted key paths (``system.contacts[0].stiffness``) to values set on the
    base config (``DELETE`` removes the key).  The message must contain ``culprit`` and
    the config's name (the row id: the file is written as ``<id>.yaml`` with ``name: <id>``).
    """

    id: str
    patch: Mapping[str, Any]
    error: type[UvmsError]
    culprit: str
    base: str = "paper_scheme2.yaml"


@dataclass(frozen=True)
class ApiRow:
    """A Python API call that must raise ``error`` with ``culprit`` in its message.

    ``call(tmp)`` gets a temporary folder and makes the call.
    """

    id: str
    call: Callable[[Path], Any]
    error: type[Exception]
    culprit: str


@dataclass(frozen=True)
class CliRow:
    """A command line that must exit non-zero with a one-line message on stderr containing
    ``culprit``, no traceback; ``argv(tmp)`` builds the arguments after ``uvms-pin`` in a
    temporary folder (creating any files it needs); ``after(tmp)`` (optional) checks
    what is on disk afterwards (nothing lost, nothing mixed)."""

    id: str
    argv: Callable[[Path], list[str]]
    culprit: str
    after: Callable[[Path], None] | None = None
    env: Mapping[str, str] = field(default_factory=dict)
