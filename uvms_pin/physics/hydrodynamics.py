"""Per-body hydrodynamics after Fossen (Handbook of Marine Craft Hydrodynamics, 2011).

Each rigid body b (the vehicle and every link) moving in water with relative velocity
nu_r = nu - nu_c (nu_c: current, linear only) receives, in its link frame,

    w_b = - M_A nu_r_dot - C_A(nu_r) nu_r - D_l nu_r - D_q |nu_r| nu_r + w_buoyancy

with (Fossen 2011, eq. 6.43, 6.59, 4.6):

* ``added_mass``: M_A (6x6, symmetric, positive semidefinite) at the link origin, link
  axes.  M_A = -[X_udot ...] in Fossen's notation.  Its acceleration part is folded into
  the system's mass matrix (sum_b J_b^T M_A J_b); it is never fed back from the last
  step's acceleration.
* ``added_mass_coriolis``: C_A(nu_r) nu_r = nu_r x* (M_A nu_r), the spatial cross product
  (Fossen 2011, Thm 3.2, eq. 6.43): [w x p_1; w x p_2 + v x p_1] with p = M_A nu_r.
* ``linear_damping``: D_l nu_r with D_l positive semidefinite.  **Sign convention**: our
  coefficients are positive, D_l = -diag(X_u, Y_v, Z_w, K_p, M_q, N_r); Fossen (and UUV
  Simulator's ``fossen`` block) write X_u < 0.  A ``fossen`` block is read as Fossen writes it.
* ``quadratic_damping``: diag(d_q) |nu_r| nu_r, d_q >= 0, d_q = -[X_|u|u ...].
* ``buoyancy``: rho V g upwards (-z in NED) at the centre of buoyancy (Fossen eq. 4.6).
  Weight acts at the centre of gravity through Pinocchio's gravity (``weight`` term).
* ``current``: nu_c = [R_b^T v_c; 0] for an inertial current v_c.  With a current that is
  constant over a step, nu_r_dot = nu_dot + [omega x R^T v_c; 0]: that term enters the
  bias forces, not the mass matrix.

This module holds :class:`HydroModel` (the bodies and the terms switched on), the
buoyancy levers and :func:`hydro_wrenches`, whose loop over the bodies is compiled
(:mod:`uvms_pin.physics.hydro_kernel`, the formula above term by term).  A body's parameters are
:mod:`uvms_pin.model.hydro_params`, estimated from its collision shapes where not given
(:mod:`uvms_pin.model.hydro_estimates`); the free surface scales them by each body's
submerged fraction (:mod:`uvms_pin.physics.free_surface`, docs/physics.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..model.hydro_params import BodyHydro, HydroTerms
from .hydro_kernel import body_wrenches

# ----------------------------------------------------------------------------- estimation


# ----------------------------------------------------------------------------- config input


# ----------------------------------------------------------------------------- plausibility


# ----------------------------------------------------------------------------- runtime


@dataclass
class HydroModel:
    """Stacked parameters of all hydrodynamic bodies (immutable during a run).

    Attributes:
        bodies: per-body parameters, in order.
        frame_ids: Pinocchio frame id of each body's link, shape (nb,).
        rho, g: fluid density [kg/m^3] and gravity [m/s^2].
        terms: which terms are on (a mapping {name: on} is read into one).
    """

    bodies: list[BodyHydro]
    frame_ids: np.ndarray
    rho: float
    g: float
    terms: HydroTerms = field(default_factory=HydroTerms)
    free_surface: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.terms, HydroTerms):
            self.terms = HydroTerms.from_mapping(self.terms, "HydroModel.terms")
        nb = len(self.bodies)
        self.nb = nb
        # bounding boxes for the free surface; no shape: the sphere of equal volume at r_b
        self.extent_centre = np.zeros((nb, 3))
        self.half_extent = np.zeros((nb, 3))
        for i, b in enumerate(self.bodies):
            if b.half_extent is not None:
                self.extent_centre[i] = b.extent_centre
                self.half_extent[i] = b.half_extent
            else:
                self.extent_centre[i] = b.center_of_buoyancy
                self.half_extent[i] = (3.0 * b.volume / (4.0 * math.pi)) ** (1.0 / 3.0)
        self.M_A = np.array([b.added_mass for b in self.bodies]).reshape(nb, 6, 6)
        self.D_l = np.array([b.linear_damping for b in self.bodies]).reshape(nb, 6, 6)
        self.d_q = np.array([b.quadratic_damping for b in self.bodies]).reshape(nb, 6)
        self.r_b = np.array([b.center_of_buoyancy for b in self.bodies]).reshape(nb, 3)
        self.buoyancy = self.rho * self.g * np.array([b.volume for b in self.bodies])


def cross_rows(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (k, 3) arrays into ``out``; cheaper than np.cross."""
    np.multiply(a[:, 1], b[:, 2], out=out[:, 0])
    out[:, 0] -= a[:, 2] * b[:, 1]
    np.multiply(a[:, 2], b[:, 0], out=out[:, 1])
    out[:, 1] -= a[:, 0] * b[:, 2]
    np.multiply(a[:, 0], b[:, 1], out=out[:, 2])
    out[:, 2] -= a[:, 1] * b[:, 0]
    return out


def buoyancy_levers(model: HydroModel) -> np.ndarray:
    """The buoyancy lever L_b (nb, 6, 3) of each body, w_buoyancy,b = L_b z_b with
    z_b = R_b^T e_z: -rho g V_b [I; S(r_b)] (Fossen 2011, eq. 4.6); zero with the term off."""
    levers = np.zeros((model.nb, 6, 3))
    if model.terms.buoyancy:
        for b in range(model.nb):
            r = model.r_b[b]
            S = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
            levers[b] = -model.buoyancy[b] * np.vstack([np.eye(3), S])
    return levers


class HydroData:
    """The inputs and constants of :func:`hydro_wrenches` for one evaluation workspace.

    The caller (the :class:`~uvms_pin.physics.dynamics.Dynamics`) fills :attr:`nu` (body
    twists), :attr:`a_bias` (Jdot_b zeta) and :attr:`fraction` (submerged fractions), and
    points :attr:`rotations` / :attr:`rotation_rows` at the bodies' link rotations (by
    default its own (nb, 3, 3) buffer, row b for body b).

    :attr:`L_buoyancy` (:func:`buoyancy_levers`, shared read only between the data of one
    DynamicsModel) gives the restoring forces alone.
    """

    def __init__(self, model: HydroModel, L_buoyancy: np.ndarray | None = None) -> None:
        nb = model.nb
        self.L_buoyancy = buoyancy_levers(model) if L_buoyancy is None else L_buoyancy
        self.model = model
        terms = model.terms
        self.added_mass = terms.added_mass
        self.added_coriolis = terms.added_coriolis
        self.linear_damping = terms.linear_damping
        self.quadratic_damping = terms.quadratic_damping
        self.buoyancy = terms.buoyancy
        self.current = terms.current
        self.nu = np.zeros((nb, 6))                   # body twists nu_b, link frames
        self.a_bias = np.zeros((nb, 6))               # Jdot_b zeta, link frames
        self.fraction = np.ones(nb)                   # submerged fractions f_b
        self.rotations = np.tile(np.eye(3), (nb, 1, 1))
        self.rotation_rows = np.arange(nb)
        self.no_current = np.zeros(3)


def hydro_wrenches(hdata: HydroData, out: np.ndarray, current: np.ndarray | None = None) -> None:
    """All hydrodynamic wrenches of the bodies, link frames, (nb, 6) into ``out``.

    Needs, per body, the twist ``hdata.nu``, Jdot_b zeta (``hdata.a_bias``), the link
    rotation ``hdata.rotations[hdata.rotation_rows[b]]`` and the submerged fraction
    ``hdata.fraction``; ``current`` is the inertial current v_c (None: still water).

    ``out`` = f_b (-M_A (a_bias + [w x R^T v_c; 0]) - C_A(nu_r) nu_r - D(nu_r) nu_r
    + buoyancy) with nu_r = nu - [R^T v_c; 0], the terms of the model switched on
    (:func:`~uvms_pin.physics.hydro_kernel.body_wrenches`).
    """
    m, h = hdata.model, hdata
    moving = h.current and current is not None
    body_wrenches(m.M_A, m.D_l, m.d_q, m.r_b, m.buoyancy, h.added_mass, h.added_coriolis,
                  h.linear_damping, h.quadratic_damping, h.buoyancy, moving, h.rotations,
                  h.rotation_rows, h.nu, h.a_bias, current if moving else h.no_current,
                  h.fraction, out)
