"""The estimates of the virtual-decomposition controller (eq. 25, 27): theta_hat(0), the
adaptation gains K_theta^-1 and the projection bounds, from its parameters.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ...errors import close_matches
from .gains import _fail, per_body, perturbation_factors
from .regressors import FULL_COLUMNS, FULL_SIZE, QUADRATIC_GROUP
from .restoring import (
    _NET_MOMENT,
    _NET_WEIGHT,
    RESTORING_COLUMNS,
    RESTORING_SIZE,
    restoring_parameters,
)

if TYPE_CHECKING:
    from ...sim.system import System


def initial_estimates(system: System, name: str, p: Any, theta: np.ndarray,
                      quad: np.ndarray, full: bool) -> tuple[np.ndarray, np.ndarray]:
    """theta_hat(0): the truth ``theta``, ``quad`` times the factors of ``p`` (the
    controller's Params: ``initial_factors``, or draws of +- ``initial_error``)."""
    n_par = theta.size + quad.size
    if p.initial_factors or not full:
        f = perturbation_factors(name, n_par, p.initial_error, p.seed,
                                 p.initial_factors, "initial_factors", "initial_error")
        return (theta * f[:theta.size].reshape(theta.shape),
                quad * f[theta.size:].reshape(quad.shape))
    # full: the restoring combination carries the restoring regressor's error (same
    # draw), the inertial and hydrodynamic parameters their own; B_hat and (B r_b)_hat
    # follow from W_hat - (W - B)_hat and (W r_g)_hat - (W r_g - B r_b)_hat.
    restoring = restoring_parameters(system)
    n_rest = restoring.size
    f = perturbation_factors(name, n_rest + n_par, p.initial_error, p.seed, (),
                             "initial_factors", "initial_error")
    restoring *= f[:n_rest].reshape(restoring.shape)
    f = f[n_rest:]
    theta0 = theta * f[:theta.size].reshape(theta.shape)
    columns, g = FULL_COLUMNS, system.effective_gravity
    theta0[:, columns["buoyancy"]] = (g * theta0[:, columns["mass"]]
                                      - restoring[:, _NET_WEIGHT])
    theta0[:, columns["buoyancy_moment"]] = (g * theta0[:, columns["first_moment"]]
                                             - restoring[:, _NET_MOMENT])
    return theta0, quad * f[theta.size:].reshape(quad.shape)


def adaptation_gains(name: str, p: Any, nb: int, full: bool, quad_shape: tuple[int, ...]
                     ) -> tuple[np.ndarray, np.ndarray]:
    """K_theta^-1 of eq. 25, 27 per estimate (nb bodies), and of the quadratic damping.

    Raises:
        ConfigError: an unknown ``adaptation_full`` group, or a negative gain.
    """
    g_force = per_body(name, "adaptation_force", p.adaptation_force, nb, True)[:, None]
    g_moment = per_body(name, "adaptation_moment", p.adaptation_moment, nb, True)[:, None]
    if not full:
        if p.adaptation_full:
            raise _fail(name, "adaptation_full", "only used with regressor: full.")
        gains = np.zeros((nb, RESTORING_SIZE))
        gains[:, _NET_WEIGHT] = g_force
        gains[:, _NET_MOMENT] = g_moment
        return gains, np.zeros((0, QUADRATIC_GROUP[1]))
    known = [*FULL_COLUMNS, QUADRATIC_GROUP[0]]
    for key, val in p.adaptation_full.items():
        if key not in known:
            raise _fail(name, f"adaptation_full.{key}", f"unknown group. Known: {known}."
                        f"{close_matches(key, known)}")
        if not (math.isfinite(val) and val >= 0.0):
            raise _fail(name, f"adaptation_full.{key}", f"{val}; expected >= 0.")
    gains = np.zeros((nb, FULL_SIZE))
    for group, columns in FULL_COLUMNS.items():
        if group in p.adaptation_full:
            gains[:, columns] = p.adaptation_full[group]
        elif group == "buoyancy":
            gains[:, columns] = g_force
        elif group == "buoyancy_moment":
            gains[:, columns] = g_moment
    quad = np.full(quad_shape, float(p.adaptation_full.get(QUADRATIC_GROUP[0], 0.0)))
    return gains, quad


def estimate_bounds(name: str, beta: float | None, theta0: np.ndarray, quad0: np.ndarray,
                    full: bool) -> tuple[np.ndarray, ...]:
    """(lo, hi, lo_q, hi_q): the projection of the estimates, theta_hat(0) +- beta times
    the largest |theta_hat(0)| of each parameter group; +-inf when ``beta`` is None.

    Raises:
        ConfigError: ``beta`` negative or not finite.
    """
    if beta is None:
        inf = np.full(theta0.shape, np.inf)
        infq = np.full(quad0.shape, np.inf)
        return -inf, inf, -infq, infq
    if not (math.isfinite(beta) and beta >= 0.0):
        raise _fail(name, "estimate_bound", f"{beta}; expected >= 0 or null.")
    scale = np.zeros(theta0.shape)
    for columns in (FULL_COLUMNS if full else RESTORING_COLUMNS).values():
        scale[:, columns] = np.abs(theta0[:, columns]).max(axis=1, keepdims=True)
    scale_q = np.abs(quad0).max(axis=1, keepdims=True) * np.ones((1, 6))
    return (theta0 - beta * scale, theta0 + beta * scale,
            quad0 - beta * scale_q, quad0 + beta * scale_q)
