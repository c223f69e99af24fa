"""Compose a UVMS config from a vehicle and an arm of the listing (``uvms-pin compose``).

:func:`compose` writes a complete, commented YAML config for ``VEHICLE`` + ``ARM`` (names of
:mod:`uvms_pin.model.catalog`), loadable by :func:`uvms_pin.load_system`:

* the vehicle: ``extends:`` its shipped config when that config is the vehicle alone
  (``bluerov2_heavy``: its hydrodynamics and thrusters); else its system block written out,
  with the thrusters of the shipped config that has them (``paper_vehicle``: those of
  ``paper_scheme1``) or none (an ideal 6-dof wrench actuator: example-robot-data's vehicles
  come without a thruster layout);
* the arm, mounted by default **under the front of the vehicle**: on the bottom face of the
  vehicle's collision envelope (largest z, NED), on its centre line, 10 % of the envelope's
  length behind its front face (:data:`MOUNT_SETBACK`), hanging down (a ROS arm turned by
  rpy (180, 0, 0) deg on top of the R_x(pi) of its convention; an NED arm as it is).  The
  front is +x of the body frame; a URDF whose bow is elsewhere (the Falcon's is at +y)
  needs ``--mount-xyz``;
* the hydrodynamics of every link without an entry estimated from its collision shapes
  (``estimate_missing: true``);
* a station-keeping mission: the vehicle held at its start (``frame_position`` and
  ``frame_orientation`` of ``base_ned``) and each arm joint at the middle of its range
  (a pose the arm can reach, clear of its limits), with the sliding-mode law of
  ``configs/bluerov2_alpha5_hover.yaml`` (inertia-scaled gains: bandwidths that suit any
  size);
* the sliding-mode gains checked against the zero-order hold: an arm whose joints are
  strongly coupled (M far from diagonal, e.g. the Panda's wrist) gets its gains lowered
  until the velocity loop's fastest mode is within :data:`MAX_HOLD_RATE`;
* the goals of a station keeping (:data:`STATION_GOALS`);
* with ``trim``, ``system.ballast`` from :mod:`uvms_pin.compose.trim` (lead and foam, B - W to the
  target, no static roll and pitch moments at the mission pose).
"""

from __future__ import annotations

import math
import os
import tempfile
import textwrap
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from ..errors import ConfigError, OutputError
from ..model import catalog
from ..model.catalog import ARM, VEHICLE, ModelEntry
from .trim import (
    DEFAULT_NET_BUOYANCY,
    FOAM_DENSITY,
    FREE_FRACTION,
    MIN_METACENTRIC_HEIGHT,
    Budget,
    ballast_slots,
    solve_ballast,
    statics,
)

#: [m] the station's depth when the vehicle's shipped config does not start below 0
DEFAULT_DEPTH = 10.0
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
#: the fastest mode of the joint-space velocity loop at the zero-order hold, T lambda_max(
#: M(q0)^-1 K), K = (k_d + k_sat / boundary_layer) diag M(q0), is kept at or below this
#: (a mode with T lambda > 1 overshoots at every control step, > 2 diverges)
MAX_HOLD_RATE = 1.0
#: [W, B] tolerance of a trim [N], and of its moments [N m]; a trim is corrected until
#: the reloaded system meets them (the ballast's own estimates are exact: one pass does)
_TRIM_FORCE_TOL, _TRIM_MOMENT_TOL = 1.0e-3, 1.0e-4


@dataclass(frozen=True)
class Composed:
    """A composed config: its YAML text, the mapping it holds, and the trim's budget."""

    name: str
    text: str
    data: dict
    budget: Budget | None


def _entry(name: str, kind: str, role: str) -> ModelEntry:
    """The listing's entry of ``name``, which must be of ``kind``."""
    entry = catalog.model_entry(name)
    if entry.kind != kind:
        others = ", ".join(catalog.model_names(kind))
        what = ("a whole UVMS (use it as system.vehicle with no arm)"
                if entry.kind == catalog.UVMS else _article(entry.kind))
        raise ConfigError(f"compose: {role} {name!r} is {what}; expected {_article(kind)}: "
                          f"{others}.")
    return entry


def _article(kind: str) -> str:
    return f"an {kind}" if kind[0] in "aeiou" else f"a {kind}"


def _vehicle_config(entry: ModelEntry) -> tuple[str | None, dict]:
    """(the bare name to extend, or None; the raw mapping of the vehicle's config)."""
    from ..config.files import read_yaml

    if entry.config is None or not entry.config.is_file():
        return None, {}
    raw = read_yaml(entry.config)
    system = raw.get("system") or {}
    urdf = (system.get("vehicle") or {}).get("urdf", "")
    same = (entry.config.parent / urdf).resolve() == entry.urdf.resolve()
    alone = system.get("arm") is None and raw.get("control") is None
    return (entry.config.stem if same and alone else None), raw


def config_urdf(entry: ModelEntry) -> str:
    """How a composed config names the model's URDF: by the model's name, which the
    loader resolves (``uvms-pin models``), so that the file keeps working when moved."""
    return entry.name


def default_mount(vehicle: ModelEntry, arm: ModelEntry
                  ) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """The default mount (xyz [m], rpy [deg], NED body frame): under the front of the
    vehicle, hanging down (see the module docstring)."""
    lo, hi = catalog.collision_extent(vehicle)
    x = hi[0] - MOUNT_SETBACK * (hi[0] - lo[0])
    xyz = tuple(round(float(v), 4) for v in (x, 0.5 * (lo[1] + hi[1]), hi[2]))
    rpy = (180.0, 0.0, 0.0) if arm.convention == "ros" else (0.0, 0.0, 0.0)
    return xyz, rpy


def _depth(depth: float | None, base: dict) -> float:
    if depth is not None:
        if not (math.isfinite(depth) and depth > 0):
            raise ConfigError(f"compose: --depth {depth!r}; expected a depth > 0 m (NED z, "
                              "down).")
        return float(depth)
    start = ((base.get("initial_state") or {}).get("position") or [0.0, 0.0, 0.0])[2]
    return float(start) if float(start) > 0 else DEFAULT_DEPTH


def _vector(value: Sequence[float] | None, default: tuple, what: str) -> tuple:
    if value is None:
        return default
    if len(value) != 3 or not all(math.isfinite(v) for v in value):
        raise ConfigError(f"compose: {what} {list(value)!r}; expected 3 finite numbers.")
    return tuple(float(v) for v in value)


def compose(vehicle: str, arm: str, *, mount_xyz: Sequence[float] | None = None,
            mount_rpy_deg: Sequence[float] | None = None, trim: bool = False,
            net_buoyancy: float = DEFAULT_NET_BUOYANCY, depth: float | None = None,
            command: str = "") -> Composed:
    """Compose the config of ``arm`` mounted on ``vehicle`` (names of ``uvms-pin models``).

    Args:
        mount_xyz: [m] the arm's base in the vehicle's NED body frame (default: under the
            front, :func:`default_mount`).
        mount_rpy_deg: [deg] its orientation (default: hanging down).
        trim: compute ``system.ballast`` (:mod:`uvms_pin.compose.trim`).
        net_buoyancy: the trim's target B - W as a fraction of W (+: rises).
        depth: [m] the station's depth (default: the vehicle config's start, else 10 m).
        command: the command line, for the header.

    Raises:
        ConfigError: an unknown model or one of the wrong kind, a bad vector or depth, an
            impossible trim (with the numbers).
    """
    v_entry = _entry(vehicle, VEHICLE, "vehicle")
    a_entry = _entry(arm, ARM, "arm")
    if not (math.isfinite(net_buoyancy) and -0.5 < net_buoyancy < 0.5):
        raise ConfigError(f"compose: --net-buoyancy {net_buoyancy!r}; expected B - W as a "
                          "fraction of W, e.g. 0.005 (+0.5 %: slightly positive).")
    extends, base = _vehicle_config(v_entry)
    xyz_default, rpy_default = default_mount(v_entry, a_entry)
    xyz = _vector(mount_xyz, xyz_default, "--mount-xyz")
    rpy = _vector(mount_rpy_deg, rpy_default, "--mount-rpy")
    z = _depth(depth, base if extends else {})
    pose = catalog.mid_range_pose(a_entry)
    name = f"{a_entry.name}_on_{v_entry.name}"
    inherited = ()
    if extends is not None:                  # goals that `extends:` would bring in
        from ..loading.config_loader import load_config

        goals = (load_config(v_entry.config).raw or {}).get("goals") or {}
        inherited = tuple(key for key in goals if key not in STATION_GOALS)
    parts = _Parts(v_entry, a_entry, extends, base, xyz, rpy, z, pose, name,
                   xyz == xyz_default and rpy == rpy_default, command, inherited)
    data, notes = parts.mapping(ballast=[])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")            # the user sees them when loading it
        system = _load_text(parts.render(data, notes, None))
    if not trim:
        return _with_gains(parts, data, notes, None, system)
    state = system.state([0.0, 0.0, z, 0.0, 0.0, 0.0], np.asarray(pose))
    before = statics(system, state)
    slots = ballast_slots(*catalog.collision_extent(v_entry))
    rho, grav = system.hydro.rho, system.config.system.gravity
    items = solve_ballast(before, slots, rho, grav, net_buoyancy)
    data, notes = parts.mapping(ballast=items)
    text = parts.render(data, notes, None)
    trimmed = _load_text(text)
    after = statics(trimmed, trimmed.state(state.eta, state.q_pin[7:]))
    error = after.net_buoyancy_n - net_buoyancy * after.weight_n
    if abs(error) > _TRIM_FORCE_TOL or max(map(abs, after.moments_nm)) > _TRIM_MOMENT_TOL:
        raise ConfigError(f"compose: the trim left B - W {error:+.3g} N off its target and "
                          f"moments {after.moments_nm} N m (a bug: expected below "
                          f"{_TRIM_FORCE_TOL} N and {_TRIM_MOMENT_TOL} N m).")
    budget = Budget(before, after, tuple(items), net_buoyancy)
    return _with_gains(parts, data, notes, budget, trimmed)


def hold_rate(system, state, params: Mapping) -> float:
    """T lambda_max(M(q)^-1 K) of the sliding-mode law's velocity loop (see
    :data:`MAX_HOLD_RATE`), ``params`` its ``gain_scaling: inertia`` parameters per
    (vehicle, arm), T the config's control period."""
    inertia = system.mass_matrix(state)
    per_group = [k + s / b for k, s, b in zip(params["k_d"], params["k_sat"],
                                               params["boundary_layer"], strict=True)]
    gains = np.array([per_group[0]] * 6 + [per_group[1]] * system.n_joints)
    rates = np.linalg.eigvals(np.linalg.solve(inertia, np.diag(gains * np.diag(inertia))))
    return float(rates.real.max()) / system.config.simulation.control_rate_hz


def _scaled(params: Mapping, group: int, factor: float) -> dict:
    """``params`` with ``k_d`` and ``k_sat`` of one group (0 vehicle, 1 arm) times
    ``factor``, to 3 digits."""
    out = dict(params)
    for key in ("k_d", "k_sat"):
        out[key] = list(params[key])
        out[key][group] = float(f"{params[key][group] * factor:.3g}")
    return out


def _with_gains(parts: _Parts, data: dict, notes: dict[str, str], budget: Budget | None,
                system) -> Composed:
    """The composed config, the arm's gains (then the vehicle's) scaled down until the
    velocity loop's fastest mode is within :data:`MAX_HOLD_RATE` (an arm with strongly
    coupled joints makes M far from diagonal, which the inertia-scaled gains ignore)."""
    params = data["control"]["motion_controller"]["params"]
    state = system.state([0.0, 0.0, parts.depth, 0.0, 0.0, 0.0], np.asarray(parts.pose))
    rate = hold_rate(system, state, params)
    if rate > MAX_HOLD_RATE:
        scaled = dict(params)
        for group in (1, 0):                   # the arm first, then the vehicle too
            low, high = 1.0e-3, 1.0
            if hold_rate(system, state, _scaled(scaled, group, low)) > MAX_HOLD_RATE:
                scaled = _scaled(scaled, group, low)
                continue
            for _ in range(30):                # bisection: the rate grows with the gains
                mid = math.sqrt(low * high)
                fast = hold_rate(system, state, _scaled(scaled, group, mid)) > MAX_HOLD_RATE
                low, high = (low, mid) if fast else (mid, high)
            scaled = _scaled(scaled, group, low)
            break
        data["control"]["motion_controller"]["params"] = scaled
        notes["control.motion_controller.params.k_d"] = (
            f"vehicle, arm; lowered from {params['k_d']} (and k_sat): the loop's fastest "
            f"mode T lambda_max(M^-1 K) was {rate:.3g}, now "
            f"{hold_rate(system, state, scaled):.3f} (compose keeps it <= {MAX_HOLD_RATE:g})")
    return Composed(parts.name, parts.render(data, notes, budget), data, budget)


def _load_text(text: str):
    """Load a config's text through the real loader (``extends:`` included)."""
    from ..loading.system_loader import load_system

    with tempfile.TemporaryDirectory(prefix="uvms-compose-") as folder:
        path = Path(folder) / "composed.yaml"
        path.write_text(text, encoding="utf-8")
        return load_system(path)


def write_composed(composed: Composed, out: str | Path, overwrite: bool = False) -> Path:
    """Write ``composed.text`` to ``out`` (atomically: a temporary file, then renamed).

    Raises:
        OutputError: ``out`` exists (and not ``overwrite``), is a folder, or its folder is
            missing or not writable.
    """
    out = Path(out)
    if out.is_dir():
        raise OutputError(f"{out}: a folder; expected the path of the YAML file to write.")
    if out.exists() and not overwrite:
        raise OutputError(f"{out}: exists; give another --out, or --force to replace it.")
    if not out.parent.resolve().is_dir():
        raise OutputError(f"{out}: the folder {out.parent} does not exist.")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent)
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(composed.text)
        os.replace(tmp, out)
    except OSError as exc:
        raise OutputError(f"{out}: cannot write it: {exc.strerror or exc}.") from exc
    return out


# ----------------------------------------------------------------------------- the text


@dataclass(frozen=True)
class _Parts:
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
        lo, hi = catalog.collision_extent(v)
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


__all__ = ["DEFAULT_DEPTH", "DURATION", "MAX_HOLD_RATE", "MOUNT_SETBACK", "SLIDING_MODE",
           "STATION_GOALS", "Composed", "compose", "config_urdf", "default_mount", "hold_rate",
           "write_composed"]
