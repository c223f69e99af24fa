"""The wrenches the thrusters can make: the zonotope B [u_min, u_max] (eq. 7), each thruster
with its own forward and reverse limit, held exactly by its support function."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from ..physics.actuators import Actuators


# ----------------------------------------------------------------------------- thrusters
def support_function(B: np.ndarray, forward: np.ndarray, reverse: np.ndarray,
                     d: np.ndarray) -> np.ndarray:
    """h(d) = max {d . B u : -reverse <= u <= forward} = sum_i max(fwd_i c_i, -rev_i c_i),
    c = B^T d: the thrusters' capacity along d (eq. 7), exact.

    Args:
        B: allocation matrix (6, p).
        forward, reverse: each thruster's limit along +-its direction [N], > 0, (p,).
        d: one direction (6,) or several (k, 6), any length.

    Returns:
        h(d), a float array of shape () or (k,).
    """
    c = np.asarray(d, dtype=float) @ B
    return np.maximum(forward * c, -reverse * c).sum(axis=-1)


def zonotope_normals(B: np.ndarray) -> np.ndarray:
    """Unit normals, both signs, of the hyperplanes spanned by 5 of B's columns (k, 6).

    Every facet of the reachable set {B u : u in a box} is parallel to such a hyperplane,
    so the half-spaces d . x <= h(d) over these d cut out the set exactly.  A 5-subset of
    lower rank gives some vector of its null space: still a valid half-space, never a
    wrong refusal.  There are C(p, 5) subsets (56 for 8 thrusters).
    """
    p = B.shape[1]
    subsets = np.array(list(itertools.combinations(range(p), 5)), dtype=int)
    _, _, vt = np.linalg.svd(B.T[subsets])          # (k, 5, 6) -> null vector: vt[:, 5]
    normals = vt[:, 5, :]
    return np.concatenate([normals, -normals])


@dataclass(frozen=True)
class ThrusterEnvelope:
    """The reachable set of the vehicle wrench, P = {B u : -rev <= u <= fwd} (eq. 7).

    Attributes:
        B: allocation matrix (6, p); forward, reverse: the thrusters' limits [N] (p,).
        normals: facet normals d (k, 6), unit; h: h(d) for each (k,), > 0.
    """

    B: np.ndarray
    forward: np.ndarray
    reverse: np.ndarray
    normals: np.ndarray = field(init=False, repr=False)
    h: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.B.shape[0] != 6 or np.linalg.matrix_rank(self.B) < 6:
            raise ValueError(f"B must be 6 x p of rank 6 (eq. 7), got shape {self.B.shape} "
                             f"of rank {np.linalg.matrix_rank(self.B)}.")
        normals = zonotope_normals(self.B)
        object.__setattr__(self, "normals", normals)
        object.__setattr__(self, "h", self.support(normals))

    @classmethod
    def from_actuators(cls, actuators: Actuators) -> ThrusterEnvelope | None:
        """The thrusters' envelope; None for an ideal actuator (no thrusters)."""
        if not actuators.names:
            return None
        return cls(actuators.B, actuators.max_thrust, actuators.max_reverse_thrust)

    def support(self, d: np.ndarray) -> np.ndarray:
        """h(d), see :func:`support_function`."""
        return support_function(self.B, self.forward, self.reverse, d)

    def axis_capacity(self) -> np.ndarray:
        """h(+e_k) and h(-e_k) for the 6 axes, shape (2, 6): the largest force or moment the
        thrusters give along each axis in each sense (the other components free)."""
        eye = np.eye(6)
        return np.stack([self.support(eye), self.support(-eye)])

    def gauge(self, w: np.ndarray) -> tuple[float, np.ndarray]:
        """gamma(w) = max_d (d . w) / h(d) and the maximising facet normal d.

        w is reachable if and only if gamma <= 1; w / gamma is on the boundary of P.
        """
        ratios = self.normals @ w / self.h
        k = int(np.argmax(ratios))
        return max(float(ratios[k]), 0.0), self.normals[k]

    def largest_scale(self, w0: np.ndarray, a: np.ndarray) -> tuple[float, np.ndarray | None]:
        """The largest s >= 0 with w0 + s a in P, and the facet normal that stops it (None:
        unbounded).  Exact: the half-spaces are linear in s.  Negative when w0 is outside."""
        slope = self.normals @ a
        slack = self.h - self.normals @ w0
        rising = slope > 1e-12 * np.abs(self.h)
        if not np.any(rising):
            return math.inf, None
        limits = np.where(rising, slack / np.where(rising, slope, 1.0), np.inf)
        k = int(np.argmin(limits))
        return float(limits[k]), self.normals[k]
