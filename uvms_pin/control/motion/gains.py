"""Gains and parameter vectors of the motion controllers: per-body and per-dof gain expansion,
the initial-error factors, parameter groups."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from types import MappingProxyType

import numpy as np

from ...errors import ConfigError

# ----------------------------------------------------------------------------- helpers


def _fail(plugin: str, key: str, message: str) -> ConfigError:
    return ConfigError(f"motion controller '{plugin}', parameter '{key}': {message}")


def _expand_gain(plugin: str, key: str, value: Sequence[float], n_vehicle: int, n_rest: int,
                 rest: str, each: str, allow_zero: bool) -> np.ndarray:
    """A gain vector (n_vehicle + n_rest,) from 1 value, (vehicle, rest) or one per entry."""
    size = n_vehicle + n_rest
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.size == 1:
        out = np.full(size, arr[0])
    elif arr.size == 2:
        out = np.concatenate([np.full(n_vehicle, arr[0]), np.full(n_rest, arr[1])])
    elif arr.size == size:
        out = arr.copy()
    else:
        raise _fail(plugin, key, f"{arr.size} values {arr.tolist()}; expected 1, 2 "
                                 f"(vehicle, {rest}) or {size} (one per {each}).")
    _check_gain(plugin, key, out, allow_zero)
    return out


def per_dof(plugin: str, key: str, value: Sequence[float], n_joints: int,
            allow_zero: bool = False) -> np.ndarray:
    """A per-dof gain vector (6+n,) from 1 value, (vehicle, arm) or 6+n values.

    Raises:
        ConfigError: wrong length, non-finite, negative (or zero unless ``allow_zero``).
    """
    return _expand_gain(plugin, key, value, 6, n_joints, "arm", "dof", allow_zero)


def per_body(plugin: str, key: str, value: Sequence[float], nb: int,
             allow_zero: bool = False) -> np.ndarray:
    """A per-body gain (nb,) from 1 value, (vehicle, links) or one value per body."""
    return _expand_gain(plugin, key, value, 1, nb - 1, "links", "body", allow_zero)


def _check_gain(plugin: str, key: str, arr: np.ndarray, allow_zero: bool) -> None:
    bad = ~np.isfinite(arr) | (arr < 0) | ((arr == 0) & (not allow_zero))
    if np.any(bad):
        raise _fail(plugin, key, f"{arr.tolist()}; every entry must be finite and "
                                 f"{'>= 0' if allow_zero else '> 0'}.")


def perturbation_factors(plugin: str, n: int, error: float, seed: int,
                         explicit: Sequence[float], key: str, error_key: str) -> np.ndarray:
    """Factors theta_hat / theta, (n,): ``explicit`` if given, else 1 + U(-error, error)
    drawn with ``seed`` (the same seed gives the same factors in every controller)."""
    if explicit:
        arr = np.asarray(explicit, dtype=float)
        if arr.size != n or not np.all(np.isfinite(arr)):
            raise _fail(plugin, key, f"{arr.size} factors; expected {n} finite numbers "
                                     "(one per estimated parameter).")
        return arr
    if not (math.isfinite(error) and 0.0 <= error < 1.0):
        raise _fail(plugin, error_key, f"{error}; expected a relative error in [0, 1).")
    return 1.0 + np.random.default_rng(seed).uniform(-error, error, n)


def group_columns(groups: Sequence[tuple[str, int]]) -> Mapping[str, slice]:
    """The column slice of each (name, size) parameter group: consecutive from column 0,
    in the groups' order (a regressor's columns, a parameter vector's entries)."""
    columns, start = {}, 0
    for name, size in groups:
        columns[name] = slice(start, start + size)
        start += size
    return MappingProxyType(columns)


def skew_rows(v: np.ndarray, out: np.ndarray) -> np.ndarray:
    """S(v_k) for every row of v (k, 3) into out (k, 3, 3): S(a) b = a x b."""
    out[:, 0, 1] = -v[:, 2]
    out[:, 0, 2] = v[:, 1]
    out[:, 1, 0] = v[:, 2]
    out[:, 1, 2] = -v[:, 0]
    out[:, 2, 0] = -v[:, 1]
    out[:, 2, 1] = v[:, 0]
    return out
