"""The ``goals:`` section of a config: what success is for its own mission (typed
entries, one dataclass each), its value checks, and what a run of a given length cannot
judge.  :mod:`uvms_pin.analysis.goals` judges them on a run's Result."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any


@dataclass(frozen=True)
class ForceGoal:
    """The contact force holds ``target_n`` along control.mission.force's direction:
    max |f(t) - f_target| <= ``tolerance_n`` over the run's last ``window_s`` (eq. 11's f,
    the force the end-effector exerts; components off the axis count, e.g. a wall's)."""

    target_n: float                               # [N] along f_d's direction
    tolerance_n: float                            # [N]
    window_s: float = 2.0                         # [s] at the end of the run


@dataclass(frozen=True)
class StationGoal:
    """The vehicle stays within ``position_m`` and ``attitude_deg`` (the angle of R_t^T R)
    of its station over the window (null: the whole run).  The station is its start, or
    ``target_position_m`` / ``target_attitude_deg`` when given."""

    position_m: float                             # [m]
    attitude_deg: float | None = None             # [deg]; None: not judged
    window_s: float | None = None                 # [s] at the end; None: the whole run
    target_position_m: tuple[float, float, float] | None = None    # NED [m]
    target_attitude_deg: tuple[float, float, float] | None = None  # phi theta psi [deg]


@dataclass(frozen=True)
class TrackingGoal:
    """The end-effector follows its reference (the IK's x_d): max |x_ref - x_ee| along
    ``axes`` <= ``position_m`` over the run's last ``window_s``."""

    position_m: float                             # [m]
    window_s: float = 2.0                         # [s]
    axes: str = "xy"                              # inertial axes judged, e.g. "y"


@dataclass(frozen=True)
class SettlesGoal:
    """The vehicle comes to rest: mean |nu_1| over [``after_s``, end] <= ``speed_mm_s``."""

    speed_mm_s: float                             # [mm/s]
    after_s: float                                # [s]


@dataclass(frozen=True)
class AttitudeWithinGoal:
    """|roll| and |pitch| stay within ``limit_deg`` over [``after_s``, end] (the paper's
    secondary task keeps them inside +-10 deg, Section 4)."""

    limit_deg: float                              # [deg]
    after_s: float = 0.0                          # [s]


@dataclass(frozen=True)
class GoalsConfig:
    """What success is for this config; every entry optional (see the classes above)."""

    force: ForceGoal | None = None
    station: StationGoal | None = None
    tracking: TrackingGoal | None = None
    settles: SettlesGoal | None = None
    max_saturation_fraction: float | None = None  # thrusters saturated, steps / steps
    attitude_within: AttitudeWithinGoal | None = None

    def entries(self) -> list[tuple[str, Any]]:
        """The goals that are set, ``(name, entry)``, in declaration order."""
        return [(f.name, getattr(self, f.name)) for f in fields(self)
                if getattr(self, f.name) is not None]

def check_goals(goals: GoalsConfig, mission_force: tuple[float, float, float] | None,
                has_reference: bool, source: str) -> None:
    """Values and consistency that need no model: tolerances > 0, windows > 0, times
    >= 0, a force goal only with a desired force.  A window longer than the run is not an
    error (a shortened run is judged over what it has: :func:`goal_fit_warnings`).

    Raises:
        ConfigError: naming ``source``, the key, the value and what was expected.
    """
    from ..errors import ConfigError

    def bad(key: str, value: Any, expected: str) -> ConfigError:
        return ConfigError(f"{source}: key 'goals.{key}' is {value!r}; expected {expected}.")

    def positive(key: str, value: float | None) -> None:
        if value is not None and not (math.isfinite(value) and value > 0):
            raise bad(key, value, "a finite tolerance > 0")

    def window(key: str, value: float | None) -> None:
        if value is not None and not (math.isfinite(value) and value > 0):
            raise bad(key, value, "a window > 0 s at the end of the run")

    def time(key: str, value: float | None) -> None:
        if value is not None and not (math.isfinite(value) and value >= 0):
            raise bad(key, value, "a time >= 0 s from the start of the run")

    if goals.force is not None:
        g = goals.force
        positive("force.tolerance_n", g.tolerance_n)
        window("force.window_s", g.window_s)
        if not (math.isfinite(g.target_n) and g.target_n >= 0):
            raise bad("force.target_n", g.target_n, "a force magnitude >= 0 N along "
                      "control.mission.force")
        if mission_force is None or not any(mission_force):
            raise bad("force", "set", "no force goal, or a control.mission.force to judge "
                      "it along (this config has no desired contact force)")
    if goals.station is not None:
        g = goals.station
        positive("station.position_m", g.position_m)
        positive("station.attitude_deg", g.attitude_deg)
        window("station.window_s", g.window_s)
    if goals.tracking is not None:
        g = goals.tracking
        positive("tracking.position_m", g.position_m)
        window("tracking.window_s", g.window_s)
        if not g.axes or set(g.axes) - set("xyz") or len(set(g.axes)) != len(g.axes):
            raise bad("tracking.axes", g.axes, "inertial axes such as 'xy' or 'z'")
        if not has_reference:
            raise bad("tracking", "set", "a control section whose first IK level is the "
                      "end-effector position: only then does a run have an end-effector "
                      "reference to track")
    if goals.settles is not None:
        positive("settles.speed_mm_s", goals.settles.speed_mm_s)
        time("settles.after_s", goals.settles.after_s)
    if goals.max_saturation_fraction is not None:
        value = goals.max_saturation_fraction
        if not (0 <= value <= 1):
            raise bad("max_saturation_fraction", value, "a fraction of the run in [0, 1]")
    if goals.attitude_within is not None:
        positive("attitude_within.limit_deg", goals.attitude_within.limit_deg)
        time("attitude_within.after_s", goals.attitude_within.after_s)


def goal_fit_warnings(goals: GoalsConfig, duration: float) -> list[str]:
    """The goals a run of ``duration`` cannot judge as written: a window longer than the
    run (judged over the whole run), a start at or after its end (judged failed)."""
    out = []
    for name, entry in goals.entries():
        window = getattr(entry, "window_s", None)
        after = getattr(entry, "after_s", None)
        if window is not None and window > duration:
            out.append(f"goals.{name}.window_s = {window:g} s is longer than the run "
                       f"({duration:g} s): it is judged over the whole run")
        if after is not None and after >= duration:
            out.append(f"goals.{name}.after_s = {after:g} s is not before the run's end "
                       f"({duration:g} s): nothing to judge, so it fails")
    return out


__all__ = ["AttitudeWithinGoal", "ForceGoal", "GoalsConfig", "SettlesGoal", "StationGoal",
           "TrackingGoal", "check_goals", "goal_fit_warnings"]
