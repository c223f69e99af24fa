"""Goals: what success is for a config's own mission, judged after the run.

A config's ``goals:`` section holds typed entries (:mod:`uvms_pin.config.goal_schema`); after a run,
:func:`evaluate_goals` measures each one on the :class:`~uvms_pin.sim.results.Result` and
returns one :class:`GoalOutcome` per goal (``passed``, ``measured``, ``target``).  ``uvms-pin
run`` prints one PASS/FAIL line per goal, writes them into ``summary.json`` under
``goals``, and exits with :data:`EXIT_GOALS_FAILED` when any fails.

:func:`run_warnings` holds what is always worth a word, whatever the goals: thrusters
saturated for much of the run, a vehicle rolled or pitched far, a vehicle still moving at
the end of a controlled run.

This module reads no files and imports no config: the loader builds the dataclasses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..config.goal_schema import GoalsConfig

if TYPE_CHECKING:
    from ..sim.results import Result

#: exit code of ``uvms-pin run`` when a run finished but missed a goal (2: refused)
EXIT_GOALS_FAILED = 3
#: end-of-run warnings, whatever the goals (DESIGN.md, "A user's own system")
WARN_SATURATION_FRACTION = 0.2
WARN_ROLL_PITCH_DEG = 30.0
WARN_SPEED_MM_S = 5.0
WARN_SPEED_WINDOW_S = 5.0



@dataclass(frozen=True)
class GoalOutcome:
    """One goal judged: ``measured`` against ``target`` in ``unit``."""

    name: str
    passed: bool
    measured: float
    target: float
    unit: str
    what: str                                     # what was measured, for the report

    def line(self) -> str:
        """``PASS force: ... 9.93 N (target <= 0.2 N)``."""
        verdict = "PASS" if self.passed else "FAIL"
        return (f"{verdict} {self.name}: {self.what} {self.measured:.4g} {self.unit} "
                f"(goal <= {self.target:.4g} {self.unit})")

    def record(self) -> dict:
        """The summary.json record."""
        return {"name": self.name, "passed": self.passed, "measured": self.measured,
                "target": self.target, "unit": self.unit, "what": self.what}


def _window(t: np.ndarray, window_s: float | None) -> np.ndarray:
    """The samples of the last ``window_s`` seconds (all of them for None)."""
    if window_s is None:
        return np.ones(t.shape, dtype=bool)
    return t >= t[-1] - window_s - 1e-9


def _rotation(rpy: np.ndarray) -> np.ndarray:
    """R(phi, theta, psi), ZYX (Fossen's R_b^n, eq. 2's rotation)."""
    from ..physics.kinematics import euler_to_rotation

    return euler_to_rotation(rpy)


def _too_late(out: list[GoalOutcome], name: str, after_s: float, t: np.ndarray,
              target: float, unit: str) -> bool:
    """A goal that starts at or after the run's last sample: appended as failed (NaN)."""
    if after_s <= t[-1] + 1e-9:
        return False
    out.append(GoalOutcome(name, False, math.nan, target, unit,
                           f"not judged: the run ended at {t[-1]:g} s, before {after_s:g} s;"))
    return True


def evaluate_goals(goals: GoalsConfig, result: Result,
                   mission_force: tuple[float, float, float] | None = None,
                   saturation_fraction: float | None = None) -> list[GoalOutcome]:
    """Judge every goal of ``goals`` on ``result``; one :class:`GoalOutcome` each.

    ``mission_force`` is control.mission.force (f_d of eq. 13-14), the axis of the force
    goal; ``saturation_fraction`` the run's counted fraction of saturated steps.
    """
    t = result.t
    out: list[GoalOutcome] = []
    if goals.force is not None:
        g = goals.force
        axis = np.asarray(mission_force, dtype=float)
        f_target = g.target_n * axis / np.linalg.norm(axis)
        w = _window(t, g.window_s)
        err = float(np.linalg.norm(result.f_contact[w] - f_target, axis=1).max())
        out.append(GoalOutcome("force", err <= g.tolerance_n, err, g.tolerance_n, "N",
                               f"max |f - {g.target_n:g} N f_d/|f_d|| over the last "
                               f"{g.window_s:g} s"))
    if goals.station is not None:
        g = goals.station
        w = _window(t, g.window_s)
        eta = result.eta
        p0 = (np.asarray(g.target_position_m, dtype=float) if g.target_position_m is not None
              else eta[0, :3])
        span = "the whole run" if g.window_s is None else f"the last {g.window_s:g} s"
        dist = float(np.linalg.norm(eta[w, :3] - p0, axis=1).max())
        out.append(GoalOutcome("station position", dist <= g.position_m, dist, g.position_m,
                               "m", f"max |eta_1 - station| over {span}"))
        if g.attitude_deg is not None:
            a0 = (np.radians(g.target_attitude_deg) if g.target_attitude_deg is not None
                  else eta[0, 3:6])
            R0 = _rotation(a0)
            angle = 0.0
            for rpy in eta[w, 3:6]:
                c = (np.trace(R0.T @ _rotation(rpy)) - 1.0) / 2.0
                angle = max(angle, math.degrees(math.acos(min(1.0, max(-1.0, c)))))
            out.append(GoalOutcome("station attitude", angle <= g.attitude_deg, angle,
                                   g.attitude_deg, "deg",
                                   f"max angle of R_station^T R over {span}"))
    if goals.tracking is not None:
        g = goals.tracking
        w = _window(t, g.window_s)
        axes = ["xyz".index(a) for a in g.axes]
        err = result.x_ee_ref[w][:, axes] - result.x_ee[w][:, axes]
        worst = float(np.abs(err).max())
        out.append(GoalOutcome("tracking", worst <= g.position_m, worst, g.position_m, "m",
                               f"max |x_ref - x_ee| along {g.axes} over the last "
                               f"{g.window_s:g} s"))
    if goals.settles is not None:
        g = goals.settles
        w = t >= g.after_s - 1e-9
        if not _too_late(out, "settles", g.after_s, t, g.speed_mm_s, "mm/s"):
            speed = 1e3 * float(np.linalg.norm(result.nu[w, :3], axis=1).mean())
            out.append(GoalOutcome("settles", speed <= g.speed_mm_s, speed, g.speed_mm_s,
                                   "mm/s", f"mean |nu_1| from {g.after_s:g} s"))
    if goals.max_saturation_fraction is not None:
        frac = float(saturation_fraction or 0.0)
        out.append(GoalOutcome("saturation", frac <= goals.max_saturation_fraction,
                               100 * frac, 100 * goals.max_saturation_fraction, "%",
                               "thrusters saturated (steps / steps)"))
    if goals.attitude_within is not None:
        g = goals.attitude_within
        w = t >= g.after_s - 1e-9
        if not _too_late(out, "attitude", g.after_s, t, g.limit_deg, "deg"):
            worst = float(np.degrees(np.abs(result.eta[w, 3:5]).max()))
            out.append(GoalOutcome("attitude", worst <= g.limit_deg, worst, g.limit_deg,
                                   "deg", f"max |roll|, |pitch| from {g.after_s:g} s"))
    return out


def run_warnings(result: Result, saturation_fraction: float | None,
                 controlled: bool) -> list[str]:
    """What always deserves a warning at the end of a run, whatever the goals."""
    out = []
    if saturation_fraction is not None and saturation_fraction > WARN_SATURATION_FRACTION:
        out.append(f"the thrusters were saturated {100 * saturation_fraction:.0f} % of the run "
                   f"(over {100 * WARN_SATURATION_FRACTION:.0f} %): the applied wrench was "
                   "not the commanded one; the system is near or beyond what its thrusters "
                   "can hold (uvms-pin check)")
    eta = result.eta
    for k, name in ((3, "roll"), (4, "pitch")):
        i = int(np.argmax(np.abs(eta[:, k])))
        peak = math.degrees(eta[i, k])
        if abs(peak) > WARN_ROLL_PITCH_DEG:
            out.append(f"the vehicle's {name} reached {peak:.1f} deg at {result.t[i]:.3g} s "
                       f"(beyond +-{WARN_ROLL_PITCH_DEG:g} deg)")
    t = result.t
    if controlled and t[-1] >= WARN_SPEED_WINDOW_S:
        recent = t >= t[-1] - WARN_SPEED_WINDOW_S
        speed = 1e3 * float(np.linalg.norm(result.nu[recent, :3], axis=1).mean())
        if speed > WARN_SPEED_MM_S:
            out.append(f"the vehicle was still moving at {speed:.1f} mm/s (mean |nu_1| over "
                       f"the last {WARN_SPEED_WINDOW_S:g} s, over {WARN_SPEED_MM_S:g} mm/s): "
                       "it has not settled; run longer or check the gains")
    return out


__all__ = ["EXIT_GOALS_FAILED", "GoalOutcome", "evaluate_goals", "run_warnings"]
