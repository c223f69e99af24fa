"""Thruster models: a thruster's static thrust as a function of its own command, its limits,
and its dynamics.

One interface, :class:`ThrusterModel`, three models (``ThrusterConfig.model``):

- ``ideal`` (:class:`IdealThruster`, the default): the command is the thrust [N], its limits
  are the config's ``max_thrust`` / ``max_reverse_thrust``, with a first-order lag of
  ``time_constant``.  This is the model the package had before these.
- ``t200`` (:class:`T200`): the Blue Robotics T200 as published, "T200 Public Performance Data
  10-20V (September 2019)" (the shipped ``urdf/thrusters/t200_2019-09.csv``, its source in
  its header).  Thrust and current are functions of the PWM command (1100-1900 us) and of the
  supply voltage (10-20 V), with the table's dead band and forward / reverse asymmetry.  The
  table gives no dynamics: the config's first-order lag is kept.
- ``benzon2022`` (:class:`Benzon2022`): the thruster model of M. von Benzon, F. F. Sorensen,
  E. Uth, J. Jouffroy, J. Liniger and S. Pedersen, "An Open-Source Benchmark Simulator:
  Control of a BlueROV2 Underwater Robot", J. Mar. Sci. Eng. 10(12), 1898 (2022),
  doi:10.3390/jmse10121898: the symmetric polynomial of Eq. 18 from a normalised input, and
  the third-order dynamics of Eq. 19.  It is the model the paper identified its damping with.

A model is frozen: parameters only.  Its dynamics, the part with a state, is a separate
object, ``model.dynamics(n)``, stepped for n thrusters at once (:class:`FirstOrderLag`,
:class:`LinearLag`).  :class:`ThrusterBank` puts the thrusters of a vehicle together for
:class:`uvms_pin.physics.actuators.Actuators`: the allocator's thrusts in, each thruster's command
(recorded) and its thrust out.

The inverse ``command(thrust)`` of a model whose thrust is not monotonic in its command (the
T200 table at 10, 12, 14 and 18 V; the Eq. 18 polynomial beyond V = 0.9717) is the **first
command from neutral outwards that gives the thrust**: the inverse of the monotone envelope
(the running maximum of |thrust| outwards from neutral), taking the least |command| where
the envelope is flat.  It is exact, ``thrust(command(f)) == f`` to round-off for every
reachable f, and monotone, and it maps 0 N to neutral (1500 us, 0).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .benzon2022 import Benzon2022
from .t200 import T200
from .thruster_base import FirstOrderLag, IdealThruster, ThrusterModel

# ------------------------------------------------------------------ the models' interface


# ------------------------------------------------------------------------------ dynamics


# ----------------------------------------------------------------------- the ideal model


# ------------------------------------------------------------------ first-crossing inverse


# ------------------------------------------------------------------------- the T200 table


# ------------------------------------------------------------- von Benzon et al. (2022)


# ------------------------------------------------------------------------ from the config

MODELS = ("ideal", "t200", "benzon2022")


def model_from_config(thruster) -> ThrusterModel:
    """The model of a :class:`uvms_pin.config.ThrusterConfig` (``model``, ``voltage``,
    ``command_unit``; a config without them is ``ideal``).

    For ``t200`` the config's ``time_constant`` is its lag; ``benzon2022`` has Eq. 19 as its
    dynamics, so its ``time_constant`` must be 0.
    """
    kind = getattr(thruster, "model", "ideal")
    if kind == "ideal":
        return IdealThruster(thruster.max_thrust, thruster.reverse_limit,
                             thruster.time_constant)
    if kind == "t200":
        return T200(getattr(thruster, "voltage", 16.0),
                    getattr(thruster, "command_unit", "pwm"), thruster.time_constant)
    if kind == "benzon2022":
        if thruster.time_constant:
            raise ValueError(f"thruster {thruster.name}: model benzon2022 has the paper's "
                             "third-order dynamics (Eq. 19); its time_constant must be 0, got "
                             f"{thruster.time_constant}")
        return Benzon2022()
    raise ValueError(f"thruster {thruster.name}: model {kind!r}; expected one of {MODELS}")


class ThrusterBank:
    """The thrusters of a vehicle, each with its model: from the allocator's thrusts to each
    thruster's command, static thrust and (lagged) thrust; vectorised per group of equal
    models.

    The limits are the models' own, capped by the config's ``max_thrust`` /
    ``max_reverse_thrust`` (default 500 N, no cap).

    Attributes:
        models: one per thruster.
        max_forward, max_reverse: [N] (p,), the limits the allocator respects (> 0).
        command: the thrusters' commands in their models' units (p,) (PWM [us], -1..1, N).
        target: [N] the static thrust of :attr:`command` (p,).
        thrust: [N] the thrust now, after the dynamics (p,).
        current: [A] (p,), NaN for a model that gives none.
        has_dynamics: whether :meth:`step` changes anything.
    """

    def __init__(self, models: Sequence[ThrusterModel],
                 caps: Sequence[tuple[float, float]] | None = None) -> None:
        self.models = tuple(models)
        p = len(self.models)
        self.max_forward = np.array([m.max_forward() for m in self.models], dtype=float)
        self.max_reverse = np.array([m.max_reverse() for m in self.models], dtype=float)
        if caps is not None:
            self.max_forward = np.minimum(self.max_forward, [c[0] for c in caps])
            self.max_reverse = np.minimum(self.max_reverse, [c[1] for c in caps])
        self.command = np.array([m.neutral for m in self.models], dtype=float)
        self.target = np.zeros(p)
        self.thrust = np.zeros(p)
        self.current = np.zeros(p)
        groups: dict[ThrusterModel, list[int]] = {}
        for i, m in enumerate(self.models):
            groups.setdefault(m, []).append(i)
        self._groups = [(m, np.array(idx), m.dynamics(len(idx))) for m, idx in groups.items()]
        self.has_dynamics = any(
            not (isinstance(d, FirstOrderLag) and not np.any(d.time_constants > 0))
            for _, _, d in self._groups)
        self.reset()

    @classmethod
    def from_configs(cls, thrusters: Sequence) -> ThrusterBank:
        """The bank of ``ThrusterConfig`` s."""
        return cls([model_from_config(t) for t in thrusters],
                   [(t.max_thrust, t.reverse_limit) for t in thrusters])

    def reset(self) -> None:
        self.set_thrust(np.zeros(len(self.models)))
        self.thrust[:] = 0.0
        for _, _, dyn in self._groups:
            dyn.reset()

    def set_thrust(self, thrust: np.ndarray) -> None:
        """Take the allocator's thrusts [N] (p,), within the limits: each thruster's command
        and its static thrust (equal to ``thrust`` to round-off), and its current."""
        wanted = np.clip(thrust, -self.max_reverse, self.max_forward)
        for model, idx, _ in self._groups:
            c = np.asarray(model.command(wanted[idx]), dtype=float)
            self.command[idx] = c
            self.target[idx] = model.thrust(c)
            self.current[idx] = model.current(c)
        if not self.has_dynamics:
            self.thrust[:] = self.target

    def current_at(self, thrust: np.ndarray, out: np.ndarray) -> np.ndarray:
        """[A] into ``out``: the current each thruster draws while it delivers ``thrust``
        [N] (p,), through its model's command (NaN for a model that gives none)."""
        wanted = np.clip(thrust, -self.max_reverse, self.max_forward)
        for model, idx, _ in self._groups:
            out[idx] = model.current(np.asarray(model.command(wanted[idx]), dtype=float))
        return out

    def step(self, dt: float, out: np.ndarray | None = None) -> np.ndarray:
        """Advance the dynamics by dt (the targets held); the thrusts into ``out`` too."""
        for _, idx, dyn in self._groups:
            self.thrust[idx] = dyn.step(self.target[idx], dt)
        if out is not None:
            out[:] = self.thrust
        return self.thrust


# ------------------------------------------------------------------- terminal speeds


