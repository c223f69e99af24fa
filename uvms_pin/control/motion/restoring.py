"""The restoring model (Section 4): the 4 parameters [W - B, W r_g - B r_b] per body and the
restoring wrench."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ...errors import ConfigError
from ...physics.hydrodynamics import cross_rows
from ...physics.pinocchio_views import Stacked
from .gains import group_columns

if TYPE_CHECKING:
    from ...sim.system import System



def _check_tree(system: System, plugin: str) -> None:
    model = system.model
    if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
        raise ConfigError(f"motion controller '{plugin}': the model's first joint must be the "
                          "vehicle's free-flyer (load it with uvms_pin.load_system).")


# ----------------------------------------------------------------------------- restoring


#: restoring parameters of each body, in order (name, size): theta_i of the module docstring
RESTORING_GROUPS: tuple[tuple[str, int], ...] = (
    ("net_weight", 1),    # W - B [N]
    ("net_moment", 3))    # W r_g - B r_b [N m], body frame
RESTORING_COLUMNS = group_columns(RESTORING_GROUPS)
RESTORING_SIZE = sum(size for _, size in RESTORING_GROUPS)
_NET_WEIGHT, _NET_MOMENT = RESTORING_COLUMNS["net_weight"], RESTORING_COLUMNS["net_moment"]


def restoring_parameters(system: System) -> np.ndarray:
    """True restoring parameters of every body, (nb, 4): [W - B, W r_g - B r_b] in the
    body's joint frame (links merged into a joint body are summed through their frame
    placements), columns :data:`RESTORING_COLUMNS`.  Honours the config's ``weight`` and
    ``buoyancy`` switches."""
    model, hydro = system.model, system.hydro
    nb = model.njoints - 1
    theta = np.zeros((nb, RESTORING_SIZE))
    g = float(np.linalg.norm(model.gravity.linear)) if hydro.terms.weight else 0.0
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        theta[j - 1, _NET_WEIGHT] += inertia.mass * g
        theta[j - 1, _NET_MOMENT] += inertia.mass * g * inertia.lever
    if hydro.terms.buoyancy:
        for b, fid in enumerate(hydro.frame_ids):
            frame = model.frames[int(fid)]
            k = frame.parentJoint - 1
            theta[k, _NET_WEIGHT] -= hydro.buoyancy[b]
            theta[k, _NET_MOMENT] -= hydro.buoyancy[b] * frame.placement.act(hydro.r_b[b])
    return theta


class RestoringModel:
    """g(q, R) of eq. 6 from per-body restoring parameters theta (nb, 4).

    Each body's required force is f_i = -[theta_0 z_i; theta_m x z_i]; g = sum_i J_i^T f_i,
    accumulated tip to base by Pinocchio's RNEA backward pass (zero gravity, zero motion,
    f_ext = -f_i), which is the recursion of eq. 28-30.
    """

    def __init__(self, system: System) -> None:
        self.model = pin.Model(system.model)
        self.model.gravity = pin.Motion.Zero()
        self.data = self.model.createData()
        self.nb = self.model.njoints - 1
        self.theta = restoring_parameters(system)
        bodies = range(1, self.model.njoints)
        self.R = Stacked(self.data.oMi, bodies, lambda m: m.rotation)
        self.fext = pin.StdVec_Force()
        for _ in range(self.model.njoints):
            self.fext.append(pin.Force.Zero())
        self.f = Stacked(self.fext, bodies, lambda f: f.vector, writeable=True)
        self.zero = np.zeros(self.model.nv)
        self._cross_a = np.zeros((self.nb, 3))

    def generalized(self, q: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """g_hat(q, R) (6+n,) for parameters theta (nb, 4)."""
        pin.forwardKinematics(self.model, self.data, q)
        self.R.refresh()
        z = self.R.array[:, 2, :]  # R_i^T e_z
        fext = self.f.array
        np.multiply(z, theta[:, _NET_WEIGHT], out=fext[:, :3])    # -f_lin = theta_0 z
        cross_rows(theta[:, _NET_MOMENT], z, fext[:, 3:])         # -f_ang = theta_m x z
        self.f.flush()
        return pin.rnea(self.model, self.data, q, self.zero, self.zero, self.fext)


# ----------------------------------------------------------------------------- sliding mode
