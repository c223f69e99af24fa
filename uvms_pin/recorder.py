"""Preallocated recording of named channels: one ``np.concatenate`` per record.

The :class:`~uvms_pin.sim.Simulator` records about a dozen state channels and the
controller's telemetry (references, estimates, contact state...) at the record rate.
Writing each channel into its own array costs a NumPy call per channel and record; here
all channels of a record go into one row of a (records, width) buffer in one call, and
:meth:`Channels.arrays` splits the buffer into named arrays at the end.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from .errors import UvmsError


class Channels:
    """Named channels of fixed shapes, recorded row by row.

    Args:
        shapes: channel name -> shape of one sample, in recording order.
        n: number of records.
        what: what the channels are, for error messages.
    """

    def __init__(self, shapes: Mapping[str, tuple[int, ...]], n: int,
                 what: str = "channel") -> None:
        self.names = list(shapes)
        self.shapes = [tuple(int(d) for d in s) for s in shapes.values()]
        self.sizes = [int(np.prod(s, dtype=int)) for s in self.shapes]
        self.offsets = np.concatenate([[0], np.cumsum(self.sizes, dtype=int)]).tolist()
        self.what = what
        self._index = {name: i for i, name in enumerate(self.names)}
        self.buffer = np.zeros((n, self.offsets[-1]))
        self._rows = list(self.buffer)  # a view per record, made once

    def write(self, k: int, samples: Sequence[np.ndarray]) -> None:
        """Record ``samples`` (1-D arrays, channel order) as record k."""
        np.concatenate(samples, out=self._rows[k])

    def arrays(self, n: int) -> dict[str, np.ndarray]:
        """The first n records, one contiguous (n, *shape) array per channel."""
        out = {}
        for name, shape, a, b in zip(self.names, self.shapes, self.offsets, self.offsets[1:],
                                     strict=False):
            out[name] = np.ascontiguousarray(self.buffer[:n, a:b]).reshape(n, *shape)
        return out

    def check(self, name: str, value) -> np.ndarray:
        """``value`` as a flat float array of channel ``name``'s size.

        Raises:
            UvmsError: unknown channel or a size other than the first record's.
        """
        i = self._index.get(name)
        if i is None:
            raise UvmsError(f"{self.what} '{name}' appeared after the first record; the "
                            f"channels are fixed then: {self.names}.")
        flat = np.ravel(np.asarray(value, dtype=float))
        if flat.size != self.sizes[i]:
            raise UvmsError(f"{self.what} '{name}' changed size from {self.sizes[i]} to "
                            f"{flat.size} during the run; expected a fixed shape "
                            f"{self.shapes[i]}.")
        return flat


class TelemetryChannels(Channels):
    """The controller's telemetry (name -> array), its channels fixed by the first record.

    Controllers usually return their own buffers, updated in place; the flat view of such a
    buffer is made once and reused while the controller returns the same object, so a
    record is a single concatenate.  Anything else (a fresh array, a non-contiguous view,
    another dtype) is flattened again at every record.
    """

    def __init__(self, first: Mapping[str, np.ndarray], n: int) -> None:
        super().__init__({k: np.shape(v) for k, v in first.items()}, n, "telemetry signal")
        self._values: list = [None] * len(self.names)   # objects whose flat view is live
        self._flat: list[np.ndarray] = [np.zeros(size) for size in self.sizes]

    def record(self, k: int, signals: Mapping[str, np.ndarray]) -> None:
        """Record the telemetry ``signals`` as record k.

        Raises:
            UvmsError: a signal was added, removed or changed size since the first record.
        """
        values, flat = self._values, self._flat
        if len(signals) != len(values):
            self._names_changed(signals)
        for i, value in enumerate(signals.values()):
            if value is not values[i]:
                self._refresh(i, signals)
        self.write(k, flat)

    def _refresh(self, i: int, signals: Mapping[str, np.ndarray]) -> None:
        if list(signals) != self.names:
            self._names_changed(signals)
        name = self.names[i]
        value = signals[name]
        flat = self.check(name, value)
        self._flat[i] = flat
        live = (isinstance(value, np.ndarray) and value.dtype == np.float64
                and np.shares_memory(flat, value))
        self._values[i] = value if live else None

    def _names_changed(self, signals: Mapping[str, np.ndarray]) -> None:
        missing = [n for n in self.names if n not in signals]
        extra = [n for n in signals if n not in self._index]
        raise UvmsError(f"telemetry signals changed during the run (missing {missing}, new "
                        f"{extra}); the channels are fixed by the first record.")
