"""Explicit stability limits of the contact planes, checked before a run starts.

A compliant plane of stiffness k and damping c acts on its contact frame like a spring
and a damper on the effective mass m_eff = 1 / (n^T J M^-1 J^T n) along its normal n
(J: the frame's linear Jacobian, M the mass matrix with the added mass).  The explicit
schemes of :mod:`uvms_pin.physics.integrators` are stable on it only for

    dt < 2 sqrt(m_eff / k)     (the undamped oscillator, omega dt < 2)
    dt < 2 m_eff / c           (the damper alone)

A stiffer plane at a 5 ms step gives forces of hundreds of kN and speeds of tens of m/s
before anything looks wrong; it is refused with the largest stable step instead.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..config.schema import config_label
from ..errors import ConfigError

if TYPE_CHECKING:
    from ..physics.state import State
    from .system import System


def contact_time_step_limits(system: System, state: State) -> list[tuple[int, float, float]]:
    """(plane index, m_eff [kg], largest stable dt [s]) of every plane at ``state``."""
    contacts = system.contacts
    if not contacts.n:
        return []
    M = system.mass_matrix(state)
    model, data = system.model, system.model.createData()
    pin.computeJointJacobians(model, data, state.q_pin)
    out = []
    for i in range(contacts.n):
        J = pin.getFrameJacobian(model, data, contacts.frame_ids[i], pin.LOCAL_WORLD_ALIGNED)[:3]
        row = contacts.normals[i] @ J
        m_eff = 1.0 / float(row @ np.linalg.solve(M, row))
        limit = 2.0 * math.sqrt(m_eff / contacts.stiffness[i])
        if contacts.damping[i] > 0:
            limit = min(limit, 2.0 * m_eff / contacts.damping[i])
        out.append((i, m_eff, limit))
    return out


def check_contact_stability(system: System, state: State, dt: float) -> None:
    """Refuse a step dt beyond a plane's explicit stability limit at ``state``.

    Raises:
        ConfigError: names the config, the plane, its stiffness (and damping), the effective
            mass and the largest stable dt.
    """
    contacts = system.contacts
    for i, m_eff, limit in contact_time_step_limits(system, state):
        if dt < limit:
            continue
        k, c = contacts.stiffness[i], contacts.damping[i]
        damping = f" and damping {c:g} N s/m" if c > 0 else ""
        raise ConfigError(
            f"{config_label(system.config)}: system.contacts[{i}] ({contacts.names[i]}): stiffness "
            f"{k:g} N/m{damping} on an effective mass of {m_eff:.4g} kg is unstable at "
            f"simulation.dt = {dt * 1e3:g} ms; explicit integration needs dt < "
            f"2 sqrt(m/k){' and 2 m/c' if c > 0 else ''} = {limit * 1e3:.4g} ms. Use "
            f"dt <= {0.5 * limit * 1e3:.3g} ms or a softer plane.")
