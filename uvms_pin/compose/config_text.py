"""The text of a composed config: what :func:`uvms_pin.compose.composer.compose` writes, in
block-style YAML with a comment header and trailing notes that say where each value comes
from, and the mission defaults it writes.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Mapping
from dataclasses import dataclass

import yaml

from ..model import envelope
from ..model.catalog import ModelEntry
from .trim import FOAM_DENSITY, FREE_FRACTION, MIN_METACENTRIC_HEIGHT, Budget

#: the mount's setback behind the envelope's front face, a fraction of its length
MOUNT_SETBACK = 0.10
#: [s] a composed run's duration
DURATION = 30.0
#: the goals of a composed station keeping (the schema of uvms_pin.analysis.goals)
STATION_GOALS = {
    "station": {"position_m": 0.02, "attitude_deg": 2.0, "window_s": None},
    "settles": {"speed_mm_s": 5.0, "after_s": 20.0},
    "max_saturation_fraction": 0.2,
}
#: the sliding-mode law of configs/bluerov2_alpha5_hover.yaml, per (vehicle, arm)
SLIDING_MODE = {
    "gain_scaling": "inertia",
    "k_d": [4.0, 10.0],
    "k_sat": [0.5, 0.5],
    "lambda_s": [1.0, 4.0],
    "boundary_layer": [0.05, 0.05],
    "restoring_error": 0.0,
}


def config_urdf(entry: ModelEntry) -> str:
    """How a composed config names the model's URDF: by the model's name, which the
    loader resolves (``uvms-pin models``), so that the file keeps working when moved."""
    return entry.name


@dataclass(frozen=True)
class ConfigParts:
    """Everything the config says, and how it says it."""

    vehicle: ModelEntry
    arm: ModelEntry
    extends: str | None
    base: dict
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    depth: float
    pose: tuple[float, ...]
    name: str
    default_mount: bool
    command: str
    inherited_goals: tuple[str, ...] = ()

    def mapping(self, ballast) -> tuple[dict, dict[str, str]]:
        """The config's mapping, and inline comments by dotted key path."""
        v, a = self.vehicle, self.arm
        notes: dict[str, str] = {}
        system: dict = {}
        if self.extends is None:
            base_system = self.base.get("system") or {}
            system["vehicle"] = v.defaults.part_config(config_urdf(v))
            notes["system.vehicle"] = f"the model {v.name} (uvms-pin models)"
            system["gravity"] = float(base_system.get("gravity", 9.81))
            notes["system.gravity"] = "[m/s^2] along +z (NED)"
        arm_block = a.defaults.part_config(config_urdf(a))
        arm_block["xyz"] = list(self.xyz)
        arm_block["rpy_deg"] = list(self.rpy)
        notes["system.arm.urdf"] = f"the model {a.name} (uvms-pin models)"
        notes["system.arm.xyz"] = ("[m] NED body frame: under the front (compose's default)"
                                   if self.default_mount else "[m] NED body frame")
        notes["system.arm.rpy_deg"] = (
            "[deg] the ROS arm's z axis turned down: it hangs" if a.convention == "ros"
            and self.rpy == (180.0, 0.0, 0.0) else "[deg]")
        if a.defaults.locked_joints:
            notes["system.arm.locked_joints"] = "[rad] its gripper, locked"
        if a.defaults.armature:
            notes["system.arm.armature"] = (f"[kg m^2] reflected rotor inertia (as "
                                            f"{a.config.name})" if a.config else "[kg m^2]")
        system["arm"] = arm_block
        system["end_effector"] = a.defaults.end_effector_frame
        hydro: dict = {}
        if self.extends is None:
            base_hydro = (self.base.get("system") or {}).get("hydrodynamics") or {}
            hydro["fluid_density"] = float(base_hydro.get("fluid_density", 1025.0))
            notes["system.hydrodynamics.fluid_density"] = "[kg/m^3]"
        hydro["estimate_missing"] = True
        notes["system.hydrodynamics.estimate_missing"] = (
            "every link without an entry: volume, added mass, drag from its collision shapes")
        system["hydrodynamics"] = hydro
        if self.extends is None:
            actuators = (self.base.get("system") or {}).get("actuators") or {}
            thrusters = actuators.get("thrusters")
            if thrusters:
                system["actuators"] = {key: actuators[key] for key in ("allocation",)
                                       if key in actuators}
                system["actuators"]["thrusters"] = [dict(t) for t in thrusters]
        if ballast:
            system["ballast"] = [item.config() for item in ballast]
            for i, item in enumerate(ballast):
                what = ("lead" if item.material == "lead" else
                        f"syntactic foam, {FOAM_DENSITY:g} kg/m^3")
                notes[f"system.ballast[{i}]"] = f"{what}: {item.net_weight_n:+.4g} N in water"
        data: dict = {}
        if self.extends is not None:
            data["extends"] = self.extends
        data["name"] = self.name
        data["description"] = (
            f"{a.name} on {v.name} (composed): station keeping {self.depth:g} m deep, the "
            f"arm held at the middle of its joints' ranges"
            + (", trimmed with ballast." if ballast else ", untrimmed."))
        data["system"] = system
        data["initial_state"] = {
            "position": [0.0, 0.0, self.depth],
            "attitude_deg": [0.0, 0.0, 0.0],
            "joints_deg": [round(math.degrees(q), 4) for q in self.pose]}
        notes["initial_state.position"] = "[m] NED: the station"
        notes["initial_state.q_pin[7:]_deg"] = "the middle of each joint's range: " + ", ".join(
            a.joints)
        data["simulation"] = {"duration": DURATION}
        if self.extends is None:
            data["simulation"]["record_rate_hz"] = 100.0
        else:
            data["open_loop"] = None
            notes["open_loop"] = f"{self.extends}'s open loop is replaced by the control below"
        station = [0.0, 0.0, self.depth]
        levels = [{"task": "frame_position",
                   "params": {"frame": "base_ned", "target": station, "gain": 1.0}},
                  {"task": "frame_orientation", "params": {"frame": "base_ned", "gain": 1.0}}]
        levels += [{"task": "joint", "params": {"joint": i, "target_deg": angle, "gain": 2.0}}
                   for i, angle in enumerate(data["initial_state"]["joints_deg"])]
        data["control"] = {
            "mission": {"position": station},
            "ik": {"levels": levels},
            "motion_controller": {"name": "sliding_mode", "params": dict(SLIDING_MODE)}}
        notes["control.mission.position"] = ("[m] x_d: the target of control.ik.levels[0] "
                                             "(the vehicle's), the one the loop uses")
        notes["control.motion_controller.params.gain_scaling"] = (
            "K_D = k_d diag M(q0): k_d are bandwidths [1/s]")
        notes["control.motion_controller.params.k_d"] = "vehicle, arm"
        data["goals"] = {key: (dict(value) if isinstance(value, dict) else value)
                         for key, value in STATION_GOALS.items()}
        for key in self.inherited_goals:          # the vehicle config's goals are its own
            data["goals"].setdefault(key, None)
            notes[f"goals.{key}"] = f"{self.extends}'s goal, not this mission's"
        notes["goals.station"] = ("the vehicle vs its station (its start); null window: "
                                  "the whole run")
        notes["goals.settles"] = "mean |nu_1| over [after_s, end]"
        notes["goals.max_saturation_fraction"] = "thrusters saturated, steps / steps"
        return data, notes

    def header(self, budget: Budget | None) -> list[str]:
        """The comment block at the top of the file."""
        v, a = self.vehicle, self.arm
        lo, hi = envelope.collision_extent(v)
        lines = ["Every number is the models', or a default of compose marked assumed; edit "
                 "freely."]
        if self.extends is not None:
            lines.append(f"Vehicle: {v.name} ({v.source}); its hydrodynamics and thrusters "
                         f"are those of the shipped config {self.extends}.yaml, extended.")
        else:
            has_thrusters = bool(((self.base.get("system") or {}).get("actuators") or {})
                                 .get("thrusters"))
            thrusters = (f"the thrusters of {v.config.name} (assumed there)" if has_thrusters
                         and v.config is not None else "no thruster layout (an ideal 6-dof "
                         "wrench actuator; add system.actuators.thrusters)")
            lines.append(f"Vehicle: {v.name} ({v.source}, {v.convention.upper()} axes), "
                         f"hydrodynamics estimated from its collision shapes, {thrusters}.")
        locked = ", ".join(joint for joint, _ in a.defaults.locked_joints)
        lines.append(f"Arm: {a.name} ({a.source}, {a.convention.upper()} axes), {a.dof} "
                     "joints" + (f", gripper locked ({locked})" if locked else "")
                     + f"; {a.mass:.3g} kg in air, {1e3 * a.volume:.3g} L estimated "
                     "from its collision shapes.")
        if self.default_mount:
            lines.append(
                f"Mount (compose's default, assumed): under the front of the vehicle, on the "
                f"bottom face of its collision envelope (x {lo[0]:.3f}..{hi[0]:.3f}, y "
                f"{lo[1]:.3f}..{hi[1]:.3f}, z {lo[2]:.3f}..{hi[2]:.3f} m, NED body frame), "
                f"{MOUNT_SETBACK:.0%} of its length behind the front face, on the centre line, "
                "hanging down.")
        lines.append("Mission: station keeping, the vehicle held where it starts and the "
                     "arm's joints at the middle of their ranges (a reachable pose clear of "
                     "the limits); sliding mode with the gains of bluerov2_alpha5_hover.yaml "
                     "(assumed).")
        if budget is not None:
            lines.append(
                f"Trim (uvms_pin.compose.trim): lead ({11340:g} kg/m^3) low and syntactic foam "
                f"({FOAM_DENSITY:g} kg/m^3, assumed) high at the envelope's corners, "
                f"{FREE_FRACTION:.0%} of the envelope free for them (assumed), the least mass "
                f"that makes B - W = {100 * budget.target_fraction:+.3g} % of W, the static "
                "roll and pitch moments at the mission pose zero, and GM >= "
                f"{100 * MIN_METACENTRIC_HEIGHT:g} cm. The budget:")
        else:
            lines.append("Untrimmed: uvms-pin compose ... --trim computes system.ballast.")
        first = (f"{a.name} on {v.name}, composed by "
                 + (f"`{self.command}`" if self.command else "uvms_pin.compose.composer") + ".")
        wrapped = [first] + [line for text in lines for line in textwrap.wrap(text, 88)]
        return wrapped + ([f"  {line}" for line in budget.lines()] if budget else [])

    def render(self, data: dict, notes: dict[str, str], budget: Budget | None) -> str:
        """The YAML text: the header, then the mapping with its comments."""
        lines = [f"# {line}".rstrip() for line in self.header(budget)]
        lines += _emit(data, notes, {"goals.station", "goals.settles",
                                     "system.arm.locked_joints", "system.arm.armature"})
        return "\n".join(lines) + "\n"


def _flow(value) -> str:
    """One YAML value on one line (flow style)."""
    text = yaml.safe_dump(value, default_flow_style=True, width=1 << 20,
                          sort_keys=False).strip()
    return text[:-len("\n...")].strip() if text.endswith("\n...") else text


def _emit(data: Mapping, notes: Mapping[str, str], flow_keys: set[str], path: str = "",
          indent: int = 0) -> list[str]:
    """Block-style YAML of ``data``: mappings nested, lists of mappings one item a line,
    everything else (and ``flow_keys``) in flow style; ``notes`` as trailing comments."""
    lines = []
    pad = "  " * indent
    for key, value in data.items():
        here = f"{path}.{key}" if path else str(key)
        tail = f"  # {notes[here]}" if here in notes else ""
        if key == "description" and isinstance(value, str):
            lines.append(f"{pad}{key}: >")
            lines += [f"{pad}  {line}" for line in textwrap.wrap(value, 86 - len(pad))]
        elif isinstance(value, Mapping) and value and here not in flow_keys:
            lines.append(f"{pad}{key}:{tail}")
            lines += _emit(value, notes, flow_keys, here, indent + 1)
        elif isinstance(value, list) and value and all(isinstance(v, Mapping) for v in value):
            lines.append(f"{pad}{key}:{tail}")
            for i, item in enumerate(value):
                note = notes.get(f"{here}[{i}]")
                lines.append(f"{pad}  - {_flow(item)}" + (f"  # {note}" if note else ""))
        else:
            lines.append(f"{pad}{key}: {_flow(value)}{tail}")
    return lines


__all__ = ["DURATION", "MOUNT_SETBACK", "SLIDING_MODE", "STATION_GOALS", "ConfigParts",
           "config_urdf"]
