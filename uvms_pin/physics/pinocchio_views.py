"""Zero-copy NumPy views of Pinocchio's per-joint std::vectors (data.oMi, data.v, fext...).

Reading ``data.v[i].vector`` from Python costs a call per element; a :class:`Stacked`
array reads all of them at once, and is normally a strided view of Pinocchio's own memory.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence

import numpy as np


class Stacked:
    """A (k, ...) array over elements of a Pinocchio std::vector (data.oMi, data.v, ...).

    Pinocchio stores them contiguously with a fixed stride, so ``array`` is normally a
    zero-copy strided view: :meth:`refresh` and :meth:`flush` are then no-ops.  If the
    layout check fails, ``array`` is a buffer copied from (refresh) or to (flush) the
    per-element views.
    """

    def __init__(self, seq, indices: Sequence[int], get: Callable, writeable: bool = False):
        self.views = [get(seq[i]) for i in indices]
        self.direct = False
        self.array = self._strided(writeable)
        if self.array is None:
            self.array = np.array(self.views)
        else:
            self.direct = True

    def _strided(self, writeable: bool) -> np.ndarray | None:
        views = self.views
        first = views[0]
        addr = [v.__array_interface__["data"][0] for v in views]
        step = addr[1] - addr[0] if len(views) > 1 else first.itemsize * first.size
        if any(v.shape != first.shape or v.strides != first.strides or v.dtype != first.dtype
               for v in views) or any(b - a != step for a, b in itertools.pairwise(addr)):
            return None
        out = np.lib.stride_tricks.as_strided(first, shape=(len(views), *first.shape),
                                              strides=(step, *first.strides),
                                              writeable=writeable)
        if not all(np.shares_memory(out[k], v) and np.array_equal(out[k], v)
                   for k, v in enumerate(views)):
            return None
        return out

    def refresh(self) -> None:
        if not self.direct:
            for k, v in enumerate(self.views):
                self.array[k] = v

    def flush(self) -> None:
        if not self.direct:
            for k, v in enumerate(self.views):
                v[:] = self.array[k]
