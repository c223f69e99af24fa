"""One way from a config's ``control.ik`` section to an :class:`~uvms_pin.ik.IkSolver`.

``control.ik.solver`` names the back end: ``"closed_form"`` (:class:`NullspaceIK`),
``"daqp-hierarchical"`` (the default) or any installed qpsolvers name (:class:`HqpIK`;
``"osqp"`` is solved by OSQP itself).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from ..errors import ConfigError
from .hqp import HqpIK, available_solvers, solver_available
from .nullspace import NullspaceIK
from .solver import IkSolver
from .stack import paper_weights

if TYPE_CHECKING:
    from ..config import IkConfig
    from ..sim.system import System
    from .tasks import Task

#: the config's name of the closed form
CLOSED_FORM = "closed_form"


def solver_names() -> list[str]:
    """Every name ``control.ik.solver`` accepts here (closed form first)."""
    return [CLOSED_FORM, *available_solvers()]


def make_ik(system: System, ik_config: IkConfig, levels: Sequence[Task | Sequence[Task]]
            ) -> IkSolver:
    """The solver ``ik_config`` names, on ``levels`` (highest priority first).

    ``ik_config.weights`` None is the paper's W = blockdiag{10 I_6, I_n}.

    Raises:
        ConfigError: unknown solver, bad weights or damping, eq. 32 without an equality
            first level.
    """
    weights = ik_config.weights or paper_weights(system)
    common = {"weights": weights, "damping": ik_config.damping,
              "damping_max": ik_config.damping_max,
              "manipulator_primary": ik_config.manipulator_primary}
    if ik_config.solver == CLOSED_FORM:
        return NullspaceIK(system, levels, **common)
    if not solver_available(ik_config.solver):
        raise ConfigError(f"IK solver {ik_config.solver!r} is not available; choose one of "
                          f"{solver_names()}.")
    return HqpIK(system, levels, solver=ik_config.solver,
                 allow_fallback=ik_config.allow_fallback, **common)
