"""The Simulator's checks of what a controller gives back (the contract of
:class:`uvms_pin.sim.measurement.Controller`): ``__call__`` returns tau, 6+n finite numbers;
``telemetry()`` a mapping of signal names to numeric arrays.

The Simulator tests the usual case itself (a float64 array of the right shape and a finite
squared norm); only an output that fails that test comes here, to be converted or refused
with a message that names the controller and what it must return.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..errors import SimulationDiverged, UvmsError

#: NumPy kinds that a telemetry signal may have: floats, integers, booleans (flags)
_TELEMETRY_KINDS = "fiub"


def _short(value: Any, limit: int = 80) -> str:
    text = " ".join(repr(value).split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _kind_words(arr: np.ndarray) -> str:
    return {"U": "strings", "S": "bytes", "O": "objects that are not numbers (None?)",
            "b": "booleans", "c": "complex numbers", "M": "dates",
            "m": "time deltas"}.get(arr.dtype.kind, f"values of dtype {arr.dtype}")


def controller_output(controller: Any, out: Any, nv: int, t: float) -> np.ndarray:
    """``out``, what ``controller`` returned at ``t``, as tau (nv,) float64, or refused.

    Raises:
        SimulationDiverged: None, anything but numbers (strings, booleans, a ragged list),
            a shape other than (nv,), a NaN or Inf (its index named), or entries so large
            that their squares overflow (|tau| beyond ~1e154, "too large"); the message
            names the controller's class and the contract.
    """
    name = type(controller).__qualname__

    def refuse(what: str) -> SimulationDiverged:
        return SimulationDiverged(
            f"controller {name} returned {what} at t = {t:.4f} s; {name}.__call__ must "
            f"return the generalized force tau: {nv} finite numbers [N, N m] (6 vehicle + "
            f"{nv - 6} joints), e.g. a NumPy array of shape ({nv},) (the contract of "
            "uvms_pin.sim.measurement.Controller).", t, -1)

    if out is None:
        raise refuse("None (a missing return?)")
    try:
        raw = out if isinstance(out, np.ndarray) else np.asarray(out)
    except (TypeError, ValueError) as exc:              # a ragged list
        raise refuse(f"{_short(out)}, which is not an array of numbers") from exc
    if raw.dtype.kind not in "fiu":
        raise refuse(f"{_kind_words(raw)}: {_short(out)}")
    tau = np.asarray(raw, dtype=float)
    if tau.shape != (nv,):
        raise refuse(f"an array of shape {tau.shape}: {_short(out)}")
    bad = np.flatnonzero(~np.isfinite(tau))
    if bad.size:
        raise refuse(f"NaN or Inf at index {bad.tolist()}: {_short(out)}")
    with np.errstate(over="ignore"):
        if not math.isfinite(float(tau @ tau)):
            raise refuse(f"entries as large as {float(np.abs(tau).max()):.3g}, too large (they "
                         "are finite, but their squares overflow: |tau| beyond 1e154)")
    return tau


def telemetry_error(controller: Any, signals: Any, t: float, why: str = "") -> UvmsError:
    """The error for a ``telemetry()`` that broke its contract, naming the controller."""
    name = type(controller).__qualname__
    what = why or _short(signals)
    return UvmsError(f"controller {name}.telemetry() returned {what} at t = {t:.4f} s; it must "
                     "return a mapping of signal names to numeric arrays (floats, integers "
                     "or booleans), with the same names and shapes at every call, or {} for "
                     "none (the contract of uvms_pin.sim.measurement.Controller.telemetry).")


def check_telemetry(controller: Any, signals: Any, t: float) -> Mapping:
    """``signals`` (the first ``telemetry()`` of a run) checked: a mapping of string names
    to numeric arrays.

    Raises:
        UvmsError: anything else, naming the controller and the signal.
    """
    if not isinstance(signals, Mapping):
        raise telemetry_error(controller, signals, t,
                              f"{_short(signals)} ({type(signals).__name__})")
    for key, value in signals.items():
        if not isinstance(key, str):
            raise telemetry_error(controller, signals, t, f"a signal named {key!r}, not a "
                                  "string")
        try:
            arr = np.asarray(value)
        except (TypeError, ValueError) as exc:
            raise telemetry_error(controller, signals, t, f"signal {key!r} = "
                                  f"{_short(value)}, not an array") from exc
        if arr.dtype.kind not in _TELEMETRY_KINDS:
            raise telemetry_error(controller, signals, t, f"signal {key!r} = "
                                  f"{_short(value)}, {_kind_words(arr)}")
    return signals
