"""The models a user can mount (``uvms-pin models``): vehicles, arms and whole UVMSs.

Two sources are listed:

* the shipped URDFs (``urdf/``, :func:`uvms_pin.config.shipped.urdf_dir`): ``bluerov2_heavy`` and
  ``paper_vehicle`` are vehicles, ``reach_alpha5`` an arm, and ``uvms_paper`` the paper's
  whole UVMS (its vehicle and its 3-link arm in one file);
* every URDF of example-robot-data 5.x (``robots/*/**.urdf`` in its share folder) that is
  a vehicle or an arm by the rules below and that loads
  (:func:`uvms_pin.model.uvms_model.load_uvms_model` with its defaults: gripper joints locked).

**What counts as what.**

* A *vehicle* is a marine vehicle: a rigid body (no movable joint) from a marine model.
  A URDF does not say that it floats, so the marine models are named: the shipped two and
  example-robot-data's ``falcon_description`` (Saab Seaeye Falcon) and
  ``bluevolta_description`` (BlueVolta).  Drones (``hector``, ``iris``) are rigid bodies too
  and are not vehicles here.
* A *UVMS* is a marine model with movable joints (``uvms_paper``; example-robot-data's
  ``falcon_bravo7_*`` and ``bluevolta_bravo7_*``): it is a config's ``system.vehicle`` with
  no ``system.arm``; ``uvms-pin compose`` does not mount an arm on it.
* An *arm* passes the rule of :mod:`uvms_pin.model.arm_structure`: one serial chain of at
  least 3 movable joints, which may end in a gripper (locked by default).  Flying arms (a
  drone with an arm: ``borinot``, ``hextilt``) are excluded by name.
* Legged robots, humanoids, hands and mobile manipulators branch at their root (legs,
  arms, fingers): they are neither, and are not listed.

**Names.**  A shipped model is its file's stem (``bluerov2_heavy``); an example-robot-data
model is its file's stem without a ``_robot`` suffix (``ur5_robot.urdf`` is ``ur5``,
``so101.urdf`` is ``so101``), unless another file already has that name.

Every example-robot-data model follows ROS axes (x forward, y left, z up: convention
``ros``); the shipped ones are NED (``ned``).  The listing reads each URDF and, for
:func:`available_models`, each collision mesh (its convex hull, for the displaced volume):
a few seconds, cached in the process (nothing is written to disk).
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from functools import cache, lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import ConfigError, ModelError, close_matches
from .arm_structure import MOVABLE_JOINTS, ArmStructure, arm_structure

if TYPE_CHECKING:
    from .uvms_model import UvmsModel

VEHICLE, ARM, UVMS = "vehicle", "arm", "uvms"
KINDS = (VEHICLE, ARM, UVMS)
#: the fluid density of the volume estimates [kg/m^3] (a volume does not depend on it)
_RHO = 1025.0
#: a joint limit beyond this [rad or m] is no limit (continuous joints)
_UNBOUNDED = 1.0e3

#: the shipped URDFs: name -> (kind, the shipped config that gives its thrusters and
#: hydrodynamics, or None).  paper_vehicle's thrusters are those of the paper's runs
#: (paper_scheme1.yaml mounts them on the same vehicle body); the paper gives none.
_SHIPPED = {
    "bluerov2_heavy": (VEHICLE, "bluerov2_heavy"),
    "paper_vehicle": (VEHICLE, "paper_scheme1"),
    "reach_alpha5": (ARM, "bluerov2_alpha5_hover"),
    "uvms_paper": (UVMS, "paper_case_study"),
}
#: example-robot-data folders of marine vehicles (rigid: vehicle; with joints: UVMS)
_MARINE_FOLDERS = ("falcon_description", "bluevolta_description")
#: example-robot-data folders of aerial robots: never a vehicle or an arm here
_AERIAL_FOLDERS = ("borinot_description", "hector_description", "hextilt_description",
                   "iris_description")
#: the prefix an arm's links and joints get by default (vehicle names never clash with it)
ARM_PREFIX = "arm_"


@dataclass(frozen=True)
class PartDefaults:
    """What a config's ``system.vehicle`` / ``system.arm`` needs for this model, besides
    its URDF and mount (see :class:`uvms_pin.config.PartConfig`).

    Attributes:
        convention: ``"ned"`` or ``"ros"``.
        prefix: prepended to the part's link and joint names (``arm_`` for an arm).
        locked_joints: gripper joints fixed at an angle, ``((joint, rad), ...)``.
        end_effector: the tool frame, as named in the part's URDF (without the prefix).
        armature: ``((joint, kg m^2), ...)`` where a shipped config gives one.
    """

    convention: str
    prefix: str = ""
    locked_joints: tuple[tuple[str, float], ...] = ()
    end_effector: str | None = None
    armature: tuple[tuple[str, float], ...] = ()

    def part_config(self, urdf: str) -> dict:
        """The ``system.vehicle`` / ``system.arm`` mapping of a config (without a mount)."""
        out: dict = {"urdf": urdf, "convention": self.convention}
        if self.prefix:
            out["prefix"] = self.prefix
        if self.locked_joints:
            out["locked_joints"] = dict(self.locked_joints)
        if self.armature:
            out["armature"] = dict(self.armature)
        return out

    @property
    def end_effector_frame(self) -> str | None:
        """The end-effector frame's name in a composed system (prefix included)."""
        return None if self.end_effector is None else self.prefix + self.end_effector


@dataclass(frozen=True)
class ModelEntry:
    """One model of the listing.

    Attributes:
        name: the name to use in a config or on the command line (``so101``).
        kind: ``"vehicle"``, ``"arm"`` or ``"uvms"``.
        urdf: the URDF file.
        uri: how a config names the file: ``package://example-robot-data/...`` or the path.
        source: ``"shipped"`` or ``"example-robot-data"``.
        convention: ``"ned"`` or ``"ros"`` (also ``defaults.convention``).
        dof: movable joints once the gripper joints are locked.
        joints: their names (the part's URDF names), in Pinocchio's (the paper's) order.
        joint_limits: their [lower, upper] limits [rad or m]; None for an unbounded joint.
        mass: mass in air [kg], the sum of the URDF's inertials.
        volume: displaced volume [m^3] estimated from the collision shapes
            (:func:`uvms_pin.model.hydro_estimates.estimate_from_shapes`: primitives exact, meshes
            by their convex hulls).
        config: the shipped config that gives the vehicle's thrusters and hydrodynamics
            (for an arm: the one that mounts it), or None.
        config_volume: the displaced volume that config gives the model's links [m^3], or
            None (then the estimate is what a run uses).
        defaults: the part's config defaults (:class:`PartDefaults`).
    """

    name: str
    kind: str
    urdf: Path
    uri: str
    source: str
    convention: str
    dof: int
    joints: tuple[str, ...]
    joint_limits: tuple[tuple[float, float] | None, ...]
    mass: float
    volume: float
    config: Path | None = None
    config_volume: float | None = None
    defaults: PartDefaults = field(default_factory=lambda: PartDefaults("ned"))


# ----------------------------------------------------------------------------- the scan


@dataclass(frozen=True)
class _Found:
    """A model that passed the rules and loaded (everything but its volume)."""

    name: str
    kind: str
    urdf: Path
    uri: str
    source: str
    defaults: PartDefaults
    joints: tuple[str, ...]
    joint_limits: tuple[tuple[float, float] | None, ...]
    mass: float
    config: Path | None


def _erd_files() -> list[tuple[Path, str]]:
    """``(file, package:// URI)`` of every example-robot-data URDF (none if not installed)."""
    from .urdf_checks import example_robot_data_share

    share = example_robot_data_share()
    if share is None:
        return []
    return [(path, f"package://example-robot-data/{path.relative_to(share).as_posix()}")
            for path in sorted((share / "robots").rglob("*.urdf"))]


def load_part(urdf: Path, defaults: PartDefaults) -> UvmsModel | None:
    """The part alone as a UVMS model (free flyer, NED root), or None if it does not load."""
    from .composition import ROOT_LINK, PartSpec, compose_urdf
    from .uvms_model import build_model

    spec = PartSpec(urdf=str(urdf), convention=defaults.convention,
                    locked_joints=defaults.locked_joints)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # repaired URDF defects, urdfdom notes
        try:
            xml = compose_urdf(spec)
            return build_model(xml, ROOT_LINK, source=str(urdf))
        except (ModelError, ConfigError, ValueError, KeyError):
            return None


def _shipped_defaults(name: str, structure: ArmStructure) -> PartDefaults:
    """A shipped arm's defaults: the rules', with the prefix and armature of the shipped
    config that mounts it (reach_alpha5: bluerov2_alpha5_hover.yaml)."""
    from ..config.files import read_yaml
    from ..config.shipped import configs_dir

    arm = read_yaml(configs_dir() / f"{_SHIPPED[name][1]}.yaml").get("system", {}).get("arm")
    arm = arm if isinstance(arm, dict) else {}
    locked = arm.get("locked_joints") or dict(structure.locked)
    return PartDefaults("ned", str(arm.get("prefix", ARM_PREFIX)),
                        tuple((str(k), float(v)) for k, v in locked.items()),
                        structure.end_effector,
                        tuple((str(k), float(v)) for k, v in
                              (arm.get("armature") or {}).items()))


def _found(name: str, kind: str, urdf: Path, uri: str, source: str, defaults: PartDefaults,
           config: Path | None) -> _Found | None:
    uvms = load_part(urdf, defaults)
    if uvms is None:
        return None
    try:    # a link with collision shapes is a hydrodynamic body: its frame must be one
        for link in ET.fromstring(uvms.urdf_xml).findall("link"):
            if link.find("collision") is not None:
                uvms.frame_id(link.get("name"))
    except (ModelError, ValueError):
        return None
    model = uvms.model
    limits = []
    for j in range(2, model.njoints):
        idx = model.joints[j].idx_q
        lo, hi = float(model.lowerPositionLimit[idx]), float(model.upperPositionLimit[idx])
        limits.append((lo, hi) if max(abs(lo), abs(hi)) < _UNBOUNDED and lo < hi else None)
    mass = sum(float(model.inertias[j].mass) for j in range(model.njoints))
    return _Found(name, kind, urdf, uri, source, defaults, tuple(uvms.joint_names),
                  tuple(limits), mass, config)


@lru_cache(maxsize=1)
def _scan() -> dict[str, _Found]:
    """Every listed model by name (cached: the URDFs are read once per process)."""
    from ..config.shipped import configs_dir, urdf_dir

    found: dict[str, _Found] = {}
    for name, (kind, config) in _SHIPPED.items():
        path = urdf_dir() / f"{name}.urdf"
        if not path.is_file():
            continue
        structure = arm_structure(ET.parse(path).getroot())
        if kind == ARM:
            defaults = _shipped_defaults(name, structure)
        else:
            defaults = PartDefaults("ned", end_effector=structure.end_effector
                                    if kind == UVMS else None)
        entry = _found(name, kind, path, str(path), "shipped", defaults,
                       configs_dir() / f"{config}.yaml")
        if entry is not None:
            found[name] = entry
    # the files named ..._robot last, so that the name without the suffix is taken only
    # when no file that loads has it (ur3.urdf does not load: ur3_robot.urdf is ur3)
    files = sorted(_erd_files(), key=lambda item: item[0].stem.endswith("_robot"))
    for path, uri in files:
        folder = path.parents[1].name
        if folder in _AERIAL_FOLDERS:
            continue
        try:
            robot = ET.parse(path).getroot()
        except ET.ParseError:
            continue
        structure = arm_structure(robot)
        movable = any(j.get("type") in MOVABLE_JOINTS for j in robot.iter("joint"))
        if folder in _MARINE_FOLDERS:
            kind = UVMS if movable else VEHICLE
            defaults = PartDefaults("ros", locked_joints=structure.locked,
                                    end_effector=structure.end_effector if movable else None)
        elif structure.is_arm:
            kind = ARM
            defaults = PartDefaults("ros", ARM_PREFIX, structure.locked,
                                    structure.end_effector)
        else:
            continue
        name = path.stem
        if name.endswith("_robot") and name[:-len("_robot")] not in found:
            name = name[:-len("_robot")]
        if name in found:
            continue
        entry = _found(name, kind, path, uri, "example-robot-data", defaults, None)
        if entry is not None:
            found[name] = entry
    return found


def model_names(kind: str | None = None) -> list[str]:
    """The names of the listed models (of one kind), sorted."""
    return sorted(name for name, f in _scan().items() if kind is None or f.kind == kind)


def resolve_model(name: str) -> Path | None:
    """The URDF of the model ``name`` (a bare name: no folder, no ``.urdf``), or None when
    no listed model has that name (see :func:`model_names`)."""
    found = _scan().get(name) if isinstance(name, str) else None
    return None if found is None else found.urdf


def part_defaults(name: str) -> PartDefaults | None:
    """The config defaults of the model ``name`` (convention, prefix, locked gripper
    joints, end-effector frame), or None when no listed model has that name."""
    found = _scan().get(name) if isinstance(name, str) else None
    return None if found is None else found.defaults


def _config_volume(found: _Found) -> float | None:
    """The volume the vehicle's shipped config gives the model's links [m^3], if any."""
    if found.config is None or found.kind != VEHICLE:
        return None
    from ..config.files import read_yaml

    links = (read_yaml(found.config).get("system", {}).get("hydrodynamics", {})
             .get("links") or {})
    robot = ET.parse(found.urdf).getroot()
    volumes = [float(links[link.get("name")]["volume"]) for link in robot.findall("link")
               if isinstance(links.get(link.get("name")), dict)
               and links[link.get("name")].get("volume") is not None]
    return sum(volumes) if volumes else None


@cache
def _link_volume(collisions: str) -> float:
    """The displaced volume of a link's ``<collision>`` elements (their text) [m^3],
    estimated from the shapes; cached, as example-robot-data's variants of one arm share
    their meshes."""
    from .hydro_estimates import collision_shapes, estimate_from_shapes

    link = ET.fromstring(f"<link name='link'>{collisions}</link>")
    estimate = estimate_from_shapes("link", collision_shapes(link), _RHO)
    return estimate.volume if estimate is not None else 0.0


@cache
def model_entry(name: str) -> ModelEntry:
    """The listing's entry of the model ``name``, with its estimated displaced volume.

    Raises:
        ConfigError: no listed model has that name; the message lists the names.
    """
    from .composition import PartSpec, compose_urdf

    found = _scan().get(name)
    if found is None:
        names = model_names()
        raise ConfigError(f"model {name!r}: no vehicle or arm of that name."
                          f"{close_matches(name, names)} Models (uvms-pin models): "
                          f"{', '.join(names) or 'none'}.")
    spec = PartSpec(urdf=str(found.urdf), convention=found.defaults.convention,
                    locked_joints=found.defaults.locked_joints)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = ET.fromstring(compose_urdf(spec))
    volume = sum(_link_volume("".join(ET.tostring(shape, encoding="unicode")
                                      for shape in link.findall("collision")))
                 for link in robot.findall("link"))
    return ModelEntry(found.name, found.kind, found.urdf, found.uri, found.source,
                      found.defaults.convention, len(found.joints), found.joints,
                      found.joint_limits, found.mass, volume, found.config,
                      _config_volume(found), found.defaults)


def available_models(kind: str | None = None) -> tuple[ModelEntry, ...]:
    """Every listed model (of one kind: ``"vehicle"``, ``"arm"``, ``"uvms"``), sorted by
    kind and name.  The first call reads every collision mesh (a few seconds); the
    entries are cached in the process.

    Raises:
        ConfigError: ``kind`` is not one of the kinds.
    """
    if kind is not None and kind not in KINDS:
        raise ConfigError(f"model kind {kind!r}; expected one of {list(KINDS)}.")
    names = model_names(kind)
    entries = []
    for name in names:
        try:
            entries.append(model_entry(name))
        except (ModelError, ConfigError):     # a collision mesh the estimate cannot read
            continue
    return tuple(sorted(entries, key=lambda e: (KINDS.index(e.kind), e.name)))


def mid_range_pose(entry: ModelEntry) -> tuple[float, ...]:
    """A reachable pose of an arm [rad]: the middle of each joint's range, 0 for an
    unbounded joint (clear of the limits, whatever the arm)."""
    return tuple(0.0 if lim is None else 0.5 * (lim[0] + lim[1])
                 for lim in entry.joint_limits)


__all__ = ["ARM", "KINDS", "UVMS", "VEHICLE", "ModelEntry", "PartDefaults",
           "available_models", "load_part", "mid_range_pose",
           "model_entry", "model_names", "part_defaults", "resolve_model"]

