"""A thruster fault detector: each thruster's current against the current its model draws.

With ``system.actuators.fault_knowledge: detected`` the allocation learns of a thruster's
fault only from this detector.  At every instant it compares, for each thruster i,

* I_model,i: the current the thruster's model draws for the thrust a healthy thruster
  would deliver now (the lagged thrust of its command), and
* I_i: the current it draws for the thrust it delivers (0 N off, the held thrust stuck,
  ``factor`` times it weakened, the opposite reversed), as a motor's current follows its
  load,

and declares it failed once r_i = |I_i - I_model,i| has exceeded
``current_tolerance_a + relative_tolerance |I_model,i|`` for ``delay_s`` without a break
(a threshold and a persistence time on a residual, as in the thruster fault detection
surveyed by Antonelli, Fossen and Yoerger, "Underwater Robotics", *Springer Handbook of
Robotics*, 2008, Sec. 43.2.8, and in Antonelli's *Underwater Robots*, its chapter on fault
detection/tolerance strategies for AUVs and ROVs).  A declared thruster stays declared
(latched) to the run's end.  A fault the thruster's load does not show (a thruster
commanded near zero) is not seen: the detector only knows what the currents tell.
"""

from __future__ import annotations

import numpy as np

from ..config.schema import FaultDetectionConfig
from .thruster_models import ThrusterBank


class CurrentResidualDetector:
    """The detector of one run (module docstring).

    Attributes:
        declared: (p,): 1.0 for each thruster declared failed (the recorded
            ``thruster_detected``).
        residual: (p,): |I - I_model| [A] at the last check.
    """

    def __init__(self, config: FaultDetectionConfig, bank: ThrusterBank) -> None:
        self.config = config
        self.bank = bank
        p = len(bank.models)
        self.declared = np.zeros(p)
        self.residual = np.zeros(p)
        self._model_current = np.zeros(p)
        self._current = np.zeros(p)
        self._exceeded_since = [None] * p

    def reset(self) -> None:
        self.declared[:] = 0.0
        self.residual[:] = 0.0
        self._exceeded_since = [None] * len(self._exceeded_since)

    def check(self, t: float, healthy_thrust: np.ndarray, delivered: np.ndarray) -> bool:
        """Compare the currents at t; True when a thruster is newly declared failed.

        Args:
            healthy_thrust: [N] (p,) what each thruster would deliver now if it were healthy.
            delivered: [N] (p,) what each delivers.
        """
        model_current = self.bank.current_at(healthy_thrust, self._model_current)
        current = self.bank.current_at(delivered, self._current)
        np.abs(current - model_current, out=self.residual)
        cfg = self.config
        newly = False
        for i, (r, i_model) in enumerate(zip(self.residual.tolist(), model_current.tolist(),
                                             strict=True)):
            if self.declared[i]:
                continue
            if r <= cfg.current_tolerance_a + cfg.relative_tolerance * abs(i_model):
                self._exceeded_since[i] = None
                continue
            since = self._exceeded_since[i]
            if since is None:
                since = self._exceeded_since[i] = t
            if t - since >= cfg.delay_s - 1e-12:
                self.declared[i] = 1.0
                newly = True
        return newly
