"""The parameter checks and angle helpers every task shares: vectors, axis selections, the
reference checks of eq. 15's x_d, and DAQP's stand-in for an infinite bound.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ...errors import ConfigError, StateError

if TYPE_CHECKING:
    from ...sim.system import System


#: DAQP's and this package's stand-in for an infinite bound.
INF = 1.0e30


#: The case study's roll/pitch range (Section 4) and the default q_2 clearance [rad].
TEN_DEG = math.radians(10.0)
ONE_DEG = math.radians(1.0)


# Types of ``Params`` fields (config values; see :func:`uvms_pin.config.from_dict`).
#: a positive scalar or one value per axis (gains, margins, bands)
PerAxis = float | tuple[float, ...]


#: a 3-vector
Vec3 = tuple[float, float, float]


#: a 3 x 3 matrix, row by row
Matrix3 = tuple[Vec3, Vec3, Vec3]


#: a unit quaternion [x y z w]
Quaternion = tuple[float, float, float, float]


#: axis selection: indices or labels
Axes = tuple[int | str, ...]


#: Suffix of a ``Params`` field given in degrees (the project's config convention).
DEG_SUFFIX = "_deg"


# ============================================================================ validation
def positive_vector(name: str, value: Any, dim: int, allow_zero: bool = False) -> np.ndarray:
    """``value`` (a scalar or ``dim`` entries) as a positive (or non-negative) vector.

    Raises:
        ConfigError: wrong size, a non-finite or a non-positive (negative) entry.
    """
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(dim, float(arr))
    if arr.shape != (dim,):
        raise ConfigError(f"{name} must be a scalar or a vector of {dim} entries; got shape "
                          f"{arr.shape}.")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name} must be finite; got {arr.tolist()}.")
    if np.any(arr < 0.0) or (not allow_zero and np.any(arr == 0.0)):
        raise ConfigError(f"{name} must be {'non-negative' if allow_zero else 'positive'}; got "
                          f"{arr.tolist()}.")
    return arr


def finite_vector(name: str, value: Any, dim: int) -> np.ndarray:
    """``value`` as a finite vector of ``dim`` entries (a new array).

    Raises:
        ConfigError: wrong size.
        StateError: a non-finite entry.
    """
    arr = np.array(value, dtype=float).reshape(-1)
    if arr.size != dim:
        raise ConfigError(f"{name} must have {dim} entries; got {arr.size}.")
    if not np.all(np.isfinite(arr)):
        raise StateError(f"{name} holds a non-finite value: {arr.tolist()}. Expected finite "
                         "numbers.")
    return arr


def select_axes(value: Sequence[int | str] | None, dim: int,
                labels: Sequence[str]) -> np.ndarray | None:
    """Row indices of an axis selection (indices or labels); None when all rows are kept.

    Raises:
        ConfigError: unknown label, index out of range, an axis twice, or no axis.
    """
    if value is None:
        return None
    out: list[int] = []
    for a in value:
        if isinstance(a, str):
            if a not in labels:
                raise ConfigError(f"axis '{a}' is not one of {list(labels)}.")
            a = labels.index(a)
        if not isinstance(a, (int, np.integer)) or not 0 <= int(a) < dim:
            raise ConfigError(f"axis {a!r} is out of range [0, {dim}) (labels {list(labels)}).")
        if int(a) in out:
            raise ConfigError(f"axis {a!r} is selected twice.")
        out.append(int(a))
    if not out:
        raise ConfigError("axes selects no axis; leave the task out instead.")
    return None if out == list(range(dim)) else np.array(out, dtype=int)


def wrap_angle(angle: np.ndarray | float) -> np.ndarray:
    """Wrap angles to [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def params_keywords(params: Any) -> dict[str, Any]:
    """Constructor keywords from a task's ``Params``: the one place degrees become radians.

    A field ``<name>_deg`` becomes the keyword ``<name>`` in radians (a sequence entry by
    entry; None stays None); every other field is passed as it is.
    """
    out: dict[str, Any] = {}
    for field in dataclasses.fields(params):
        value = getattr(params, field.name)
        key = field.name
        if key.endswith(DEG_SUFFIX):
            key = key[:-len(DEG_SUFFIX)]
            if isinstance(value, (list, tuple)):
                value = np.radians(value).tolist()
            elif value is not None:
                value = math.radians(value)
        out[key] = value
    return out


def check_references(system: System, params: Any) -> None:
    """Check a task's ``joint`` and ``frame`` parameters against ``system``.

    Raises:
        ConfigError: a joint index out of range or an unknown joint name; a frame id out
            of range or an unknown frame name (the message names the parameter and lists
            the valid ones).
    """
    from ...errors import close_matches

    joint = getattr(params, "joint", None)
    if joint is not None:
        names = list(system.uvms.joint_names)
        n = len(names)
        if isinstance(joint, bool) or not isinstance(joint, (int, str)):
            raise ConfigError(f"parameter 'joint' is {joint!r}; expected a joint name or a "
                              f"0-based index in [0, {n}).")
        if isinstance(joint, int) and not 0 <= joint < n:
            raise ConfigError(f"parameter 'joint' is {joint}, out of range: expected a 0-based "
                              f"index in [0, {n}) (the paper's q_2 is index 1) or a joint "
                              f"name {names}.")
        if isinstance(joint, str) and joint not in names:
            raise ConfigError(f"parameter 'joint' is {joint!r}, which is not a manipulator "
                              f"joint; joints are {names}.{close_matches(joint, names)}")
    if hasattr(params, "frame"):
        frame = params.frame
        frames = [f.name for f in system.model.frames]
        if isinstance(frame, bool):
            raise ConfigError(f"parameter 'frame' is {frame!r}; expected a frame name or id.")
        if isinstance(frame, int) and not 0 <= frame < len(frames):
            raise ConfigError(f"parameter 'frame' is {frame}, out of range: expected a frame "
                              f"id in [0, {len(frames)}) or a frame name {frames}.")
        if isinstance(frame, str) and frame not in frames:
            raise ConfigError(f"parameter 'frame' is {frame!r}, which is not a frame of the "
                              f"model.{close_matches(frame, frames)} Frames: {frames}.")
