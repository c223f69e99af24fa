"""A body's hydrodynamic parameters (Fossen 2011, ch. 6-8): the terms a config switches on
(:class:`HydroTerms`), one body's added mass, damping and volume (:class:`BodyHydro`), and a
config entry merged over a shape estimate (:func:`body_from_config`)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields

import numpy as np

from ..errors import ConfigError


@dataclass(frozen=True, slots=True)
class HydroTerms:
    """Which terms of the hydrodynamic wrench are on (module docstring); all by default.

    ``added_mass_coriolis`` and ``current`` name the switches as configured; the properties
    say which terms of the wrench they leave on, since both act through M_A.
    """

    weight: bool = True
    buoyancy: bool = True                 # Fossen 2011, eq. 4.6
    added_mass: bool = True               # M_A, folded into M (eq. 6.43)
    added_mass_coriolis: bool = True      # C_A(nu_r) nu_r (eq. 6.43)
    linear_damping: bool = True           # D_l nu_r (eq. 6.59)
    quadratic_damping: bool = True        # D_q |nu_r| nu_r (eq. 6.59)
    current: bool = True                  # nu_r = nu - nu_c

    @property
    def added_coriolis(self) -> bool:
        """-C_A(nu_r) nu_r is in the wrench: needs M_A and its Coriolis switch."""
        return self.added_mass and self.added_mass_coriolis

    @property
    def added_current(self) -> bool:
        """-M_A [w x nu_c; 0] (a current constant over a step) is in the wrench."""
        return self.added_mass and self.current

    @classmethod
    def from_mapping(cls, terms: Mapping[str, bool], where: str = "terms") -> HydroTerms:
        """From {name: on}; names left out are on.

        Raises:
            ConfigError: an unknown name (with the closest known one).
        """
        from ..errors import close_matches

        for name in terms:
            if name not in TERMS:
                raise ConfigError(f"{where}: unknown hydrodynamic term {name!r}; expected one "
                                  f"of {list(TERMS)}.{close_matches(str(name), TERMS)}")
        return cls(**{name: bool(on) for name, on in terms.items()})


TERMS = tuple(f.name for f in fields(HydroTerms))


@dataclass(frozen=True)
class BodyHydro:
    """Hydrodynamic parameters of one body, in its link frame.

    Attributes:
        link: URDF link name (a Pinocchio frame).
        volume: displaced volume [m^3].
        center_of_buoyancy: r_b [m], link frame.
        added_mass: M_A (6, 6) [kg, kg m, kg m^2], symmetric positive semidefinite.
        linear_damping: D_l (6, 6), positive semidefinite (see module docstring for signs).
        quadratic_damping: d_q (6,), >= 0.
        source: "config", "fossen" or "estimated: <shape>".
        extent_centre, half_extent: the axis-aligned bounding box of the link's collision
            shapes, link frame [m] (centre, half sides); None: the sphere of the body's
            volume centred at its centre of buoyancy (see :class:`FreeSurface`).
    """

    link: str
    volume: float
    center_of_buoyancy: np.ndarray
    added_mass: np.ndarray
    linear_damping: np.ndarray
    quadratic_damping: np.ndarray
    source: str = "config"
    extent_centre: np.ndarray | None = None
    half_extent: np.ndarray | None = None

    def __post_init__(self) -> None:
        where = f"hydrodynamics of link '{self.link}'"
        if not (math.isfinite(self.volume) and self.volume >= 0.0):
            raise ConfigError(f"{where}: volume {self.volume}; expected >= 0 m^3.")
        for name, mat in (("added_mass", self.added_mass),
                          ("linear_damping", self.linear_damping)):
            if mat.shape != (6, 6) or not np.all(np.isfinite(mat)):
                raise ConfigError(f"{where}: {name} must be a finite 6x6 matrix.")
            if not np.allclose(mat, mat.T, atol=1e-9 * max(1.0, np.abs(mat).max())):
                raise ConfigError(f"{where}: {name} must be symmetric.")
            if np.linalg.eigvalsh(mat).min() < -1e-9 * max(1.0, np.abs(mat).max()):
                raise ConfigError(f"{where}: {name} has a negative eigenvalue; expected "
                                  "positive semidefinite (our coefficients are positive; put "
                                  "Fossen-signed values, X_u < 0, in a 'fossen' block).")
        if self.quadratic_damping.shape != (6,) or np.any(self.quadratic_damping < 0):
            raise ConfigError(f"{where}: quadratic_damping must be 6 numbers >= 0; got "
                              f"{self.quadratic_damping.tolist()}.")


def _matrix6(value, name: str, where: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape == (6,):
        return np.diag(arr)
    if arr.shape == (36,):
        return arr.reshape(6, 6)
    if arr.shape == (6, 6):
        return arr
    raise ConfigError(f"{where}.{name}: expected 6 numbers (a diagonal), 36 numbers or a "
                      f"6x6 list; got shape {arr.shape}.")


def _diag6(value, name: str, where: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape == (6, 6):
        if np.count_nonzero(arr - np.diag(np.diag(arr))):
            raise ConfigError(f"{where}.{name}: quadratic damping must be diagonal.")
        return np.diag(arr).copy()
    if arr.shape == (36,):
        return _diag6(arr.reshape(6, 6), name, where)
    if arr.shape != (6,):
        raise ConfigError(f"{where}.{name}: expected 6 numbers; got shape {arr.shape}.")
    return arr


def body_from_config(link: str, entry, estimate: BodyHydro | None, where: str) -> BodyHydro:
    """Merge a link's config entry (native keys, or a UUV Simulator ``fossen`` block) over
    its shape estimate.  Missing keys fall back to the estimate, then to zero."""
    base = estimate or BodyHydro(link, 0.0, np.zeros(3), np.zeros((6, 6)), np.zeros((6, 6)),
                                 np.zeros(6), "zero")
    if entry is None:
        return base
    fossen = entry.fossen
    for key, value in (("volume", entry.volume),
                       ("fossen.volume", fossen.volume if fossen is not None else None)):
        if value is not None and not value >= 0.0:
            raise ConfigError(f"{where}.{key}: {value!r}; expected a displaced volume >= 0 "
                              "m^3.")
    volume = entry.volume if entry.volume is not None else (
        fossen.volume if fossen is not None and fossen.volume is not None else base.volume)
    cob = entry.center_of_buoyancy if entry.center_of_buoyancy is not None else (
        fossen.center_of_buoyancy if fossen is not None and fossen.center_of_buoyancy
        is not None else base.center_of_buoyancy)
    if entry.added_mass is not None:
        added = _matrix6(entry.added_mass, "added_mass", where)
    elif fossen is not None and fossen.added_mass is not None:
        added = _matrix6(fossen.added_mass, "fossen.added_mass", where)
    else:
        added = base.added_mass
    if entry.linear_damping is not None:
        lin = _matrix6(entry.linear_damping, "linear_damping", where)
    elif fossen is not None and fossen.linear_damping is not None:
        lin = -_matrix6(fossen.linear_damping, "fossen.linear_damping", where)  # X_u < 0
    else:
        lin = base.linear_damping
    if entry.quadratic_damping is not None:
        quad = _diag6(entry.quadratic_damping, "quadratic_damping", where)
    elif fossen is not None and fossen.quadratic_damping is not None:
        quad = -_diag6(fossen.quadratic_damping, "fossen.quadratic_damping", where)
    else:
        quad = base.quadratic_damping
    source = "fossen" if fossen is not None else "config"
    if estimate is not None and source == "config":
        source = "config over " + estimate.source
    return BodyHydro(link, float(volume), np.asarray(cob, dtype=float), symmetric_part(added),
                     symmetric_part(lin), quad, source)


class HydroWarning(UserWarning):
    """A body's hydrodynamics are missing or implausible (the message names the link)."""


def symmetric_part(m: np.ndarray) -> np.ndarray:
    """(M + M^T) / 2: keeps a body's added mass and linear damping symmetric, as M_A and
    D_l are in Fossen (2011)."""
    return 0.5 * (m + m.T)
