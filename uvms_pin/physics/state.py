"""The UVMS state: Pinocchio's (q, v), readable in the paper's coordinates."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import StateError
from . import kinematics as kin

#: [rad] the largest |angle| that System.state accepts, as the config loader (2 pi): a
#: larger one is most likely in degrees
MAX_ANGLE_RAD = 2.0 * math.pi


def _is_number(x: object) -> bool:
    return (isinstance(x, (int, float, np.integer, np.floating))
            and not isinstance(x, (bool, np.bool_)))


def numbers(name: str, value, size: int) -> np.ndarray:
    """``value`` as a finite 1-D float vector of ``size`` entries, numbers only: a string
    (``'0.5'``), a bool or None is refused, as the config loader refuses them.

    Raises:
        StateError: naming the entry and what to write instead.
    """
    if not (isinstance(value, np.ndarray) and value.dtype.kind in "fiu"):
        if value is None or isinstance(value, (str, bytes, bool, np.bool_)):
            raise StateError(f"{name} is {value!r}; expected {size} numbers (SI units, "
                             "radians), e.g. a list or a NumPy array of floats.")
        try:
            items = np.asarray(value, dtype=object).ravel().tolist()
        except (TypeError, ValueError):          # ragged: as_vector says what is wrong
            items = []
        for i, x in enumerate(items):
            if not _is_number(x):
                hint = " (write numbers without quotes)" if isinstance(x, str) else ""
                raise StateError(f"{name}[{i}] is {x!r} ({type(x).__name__}); expected a "
                                 f"number{hint}: {name} takes {size} numbers (SI units, "
                                 "radians).")
    return kin.as_vector(name, value, size)


def check_angles(name: str, values: np.ndarray, indices) -> None:
    """Refuse an angle in radians beyond +-2 pi at ``indices`` of ``values``, as the config
    loader does (``config._check_angle_rad``): it is most likely in degrees.

    Raises:
        StateError: naming the entry, the turns it makes and its value in radians.
    """
    for i in indices:
        angle = float(values[i])
        if abs(angle) > MAX_ANGLE_RAD:
            raise StateError(f"{name}[{i}] = {angle:g} rad is {angle / (2 * math.pi):.3g} "
                             f"turns; expected an angle in radians, |angle| <= 2 pi. Degrees? "
                             f"{angle:g} deg = {math.radians(angle):.4g} rad (np.radians).")


def revolute_joints(model) -> list[int]:
    """The indices in the paper's q (0 for the first joint) of the revolute joints of a
    Pinocchio model with a free-flyer root (prismatic joints are in metres)."""
    out = []
    for joint in list(model.joints)[2:]:
        kind = joint.shortname()
        if joint.nq == 1 and (kind.startswith("JointModelR") or "Revolute" in kind):
            out.append(joint.idx_q - 7)
    return out


@dataclass(frozen=True)
class State:
    """A UVMS state, checked when it is built.

    Attributes:
        q_pin: Pinocchio configuration [x y z qx qy qz qw q_1..q_n], shape (7+n,).
        v: Pinocchio velocity = the paper's zeta = [nu_1 nu_2 qdot], shape (6+n,).
        t: time [s].

    Raises:
        StateError: arrays that are not 1-D floats of sizes 7+n and 6+n, a NaN or Inf, a
            quaternion that is not unit norm, or a non-finite time.
    """

    q_pin: np.ndarray
    v: np.ndarray
    t: float = 0.0

    def __post_init__(self) -> None:
        q, v = self.q_pin, self.v
        if not (isinstance(q, np.ndarray) and isinstance(v, np.ndarray)):
            raise StateError(f"State needs NumPy arrays q_pin and v, got "
                             f"{type(q).__name__} and {type(v).__name__}; use "
                             "State.checked(q_pin, v, t) to convert.")
        if q.ndim != 1 or v.ndim != 1 or q.size < 7 or v.size != q.size - 1:
            raise StateError(f"state shapes q_pin {q.shape}, v {v.shape}; expected 1-D "
                             "vectors of 7+n and 6+n entries.")
        if not math.isfinite(float(q @ q) + float(v @ v)):  # a NaN or Inf (or an overflow)
            kin.check_finite("q_pin", q)
            kin.check_finite("v (zeta)", v)
        quaternion = q[3:7]
        if abs(float(quaternion @ quaternion) - 1.0) > 2.0 * kin.QUATERNION_NORM_TOL:
            kin.check_quaternion("q_pin", q)
        if not math.isfinite(self.t):
            raise StateError(f"state time t = {self.t}; expected a finite number of seconds.")

    @classmethod
    def checked(cls, q_pin, v, t: float = 0.0) -> State:
        """A read-only state from anything array-like (copied), checked as in the class.

        Raises:
            StateError: see the class.
        """
        try:
            q_arr = np.array(q_pin, dtype=float)
            v_arr = np.array(v, dtype=float)
            t = float(t)
        except (TypeError, ValueError) as exc:
            raise StateError(f"state: q_pin, v and t must be numbers ({exc}).") from exc
        q_arr.flags.writeable = False
        v_arr.flags.writeable = False
        return cls(q_arr, v_arr, t)

    @property
    def eta(self) -> np.ndarray:
        """eta = [x y z phi theta psi] (ZYX Euler angles, rad)."""
        return kin.pin_q_to_paper(self.q_pin)[0]

    @property
    def q(self) -> np.ndarray:
        """Joint positions q [rad] (the paper's q, eq. 1; ``Result.q``, ``System.state(q=)``)."""
        return np.array(self.q_pin[7:])

    @property
    def joints(self) -> np.ndarray:
        """Deprecated name of :attr:`q` (one vocabulary: q are the joints everywhere)."""
        import warnings

        warnings.warn("State.joints is deprecated; use State.q (the joint positions, as in "
                      "Result.q and System.state(q=...)).", DeprecationWarning, stacklevel=2)
        return self.q

    @property
    def zeta(self) -> np.ndarray:
        """zeta = [nu_1 nu_2 qdot] (eq. 1)."""
        return np.array(self.v)

    @property
    def nu(self) -> np.ndarray:
        """Body-fixed vehicle velocity nu = [nu_1 nu_2]."""
        return np.array(self.v[:6])

    @property
    def qdot(self) -> np.ndarray:
        """Joint rates."""
        return np.array(self.v[6:])

    @property
    def rotation(self) -> np.ndarray:
        """R_B^I, vehicle attitude."""
        return kin.quaternion_to_rotation(self.q_pin[3:7])
