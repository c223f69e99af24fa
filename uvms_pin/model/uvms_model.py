"""URDF -> Pinocchio model with a free-flyer root, in NED; mounting an arm on a vehicle.

This module reads URDF files (the only other reader of files is :mod:`uvms_pin.config`).
It composes the vehicle and the arm at the XML level, so no URDF is edited by hand:

* a massless root link ``base_ned`` carries the free-flyer joint; its frame is the
  paper's NED body frame (x forward, y starboard, z down);
* the vehicle URDF hangs below it with a fixed joint: identity for an NED URDF,
  R_x(pi) for a ROS-style URDF (x forward, y left, z up);
* the arm's root link is fixed to a vehicle link at the configured pose (NED), again
  with R_x(pi) when the arm is ROS-style;
* ``continuous`` joints become unbounded ``revolute`` joints (one coordinate per joint,
  so that the paper's q has n entries); joints named in ``locked_joints`` become fixed at
  the given angle;
* ``package://`` URIs are resolved to absolute paths (both ``example-robot-data`` and
  ``example_robot_data`` resolve to example-robot-data's share folder);
* trim weights (``system.ballast``) become links fixed to the link they are on
  (:func:`ballast_link`).

Fixed joints are merged by Pinocchio into their parent body, so each movable body is a
Pinocchio joint; every URDF link stays addressable as a Pinocchio frame.
"""

from __future__ import annotations

import contextlib
import copy
import math
import os
import sys
import tempfile
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..errors import ConfigError, ModelError, UrdfRepairWarning, close_matches

if TYPE_CHECKING:
    from ..config.schema import BallastConfig

ROOT_LINK = "base_ned"
#: Rotation from a ROS-style frame (x fwd, y left, z up) to NED body axes.
R_ROS_TO_NED = np.diag([1.0, -1.0, -1.0])
#: Limits given to a continuous joint turned revolute (Pinocchio enforces no limit).
UNBOUNDED_LIMIT = 1.0e4
#: Tolerance on inertia checks (kg m^2).
INERTIA_TOL = 1e-9


@lru_cache(maxsize=1)
def example_robot_data_share() -> Path | None:
    """Folder ``.../share/example-robot-data`` of the installed example-robot-data, if any."""
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        return None
    share = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data")))
    return share if share.is_dir() else None


def resolve_uri(uri: str, base_dir: Path | None = None, source: str = "") -> Path:
    """Resolve a ``package://`` URI, ``file://`` URI or a path to an absolute path.

    ``package://example-robot-data/...`` and ``package://example_robot_data/...`` map to
    example-robot-data's share folder; other packages are looked up on
    ``ROS_PACKAGE_PATH``.  Relative paths are taken from ``base_dir``.
    """
    if uri.startswith("file://"):
        uri = uri[len("file://"):]
    if uri.startswith("package://"):
        package, _, rest = uri[len("package://"):].partition("/")
        erd = package in ("example-robot-data", "example_robot_data")
        roots: list[Path] = []
        packages: list[Path] = []        # the folders that are this package
        if erd:
            share = example_robot_data_share()
            if share is not None:
                roots.append(share)
                packages.append(share)
        for entry in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
            if entry:
                roots += [Path(entry) / package, Path(entry)]
                packages += [p for p in (Path(entry) / package, Path(entry))
                             if p.name == package and p.is_dir()]
        for root in roots:
            if (root / rest).exists():
                return (root / rest).resolve()
        where = f"{source}: " if source else ""
        if packages:                     # the package is installed, the file is not in it
            searched = ", ".join(str(p) for p in dict.fromkeys(packages))
            example = (" (e.g. robots/ur_description/urdf/ur5_robot.urdf; uvms-pin models "
                       "lists the models that load)" if erd else "")
            raise ModelError(f"{where}cannot resolve {uri!r}: package {package!r} has no "
                             f"file {rest!r} (searched {searched}); expected the path of a "
                             f"file inside the package{example}.")
        hint = (" Install example-robot-data 5.x (pip install 'example-robot-data>=5,<6')."
                if erd else " Add the package's parent folder to ROS_PACKAGE_PATH.")
        raise ModelError(f"{where}cannot resolve {uri!r}: package {package!r} not found.{hint}")
    path = Path(uri).expanduser()
    if not path.is_absolute() and base_dir is not None:
        path = base_dir / path
    return path.resolve()


# ----------------------------------------------------------------------------- parsing


def _parse_urdf(path: Path) -> ET.Element:
    if not path.is_file():
        raise ModelError(f"URDF file not found: {path}. Expected an existing .urdf file.")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ModelError(f"{path}: malformed URDF (XML error: {exc}).") from exc
    if root.tag != "robot":
        raise ModelError(f"{path}: malformed URDF: the root element is <{root.tag}>; "
                         "expected <robot>.")
    return root


def _floats(text: str | None, n: int, where: str) -> np.ndarray:
    if text is None:
        return np.zeros(n)
    try:
        vals = np.array([float(t) for t in text.split()])
    except ValueError as exc:
        raise ModelError(f"{where}: cannot read numbers from {text!r}; expected {n} "
                         "numbers separated by spaces.") from exc
    if vals.size != n:
        raise ModelError(f"{where}: expected {n} numbers, got {text!r}.")
    return vals


def _origin_se3(elem: ET.Element | None, where: str) -> pin.SE3:
    if elem is None:
        return pin.SE3.Identity()
    xyz = _floats(elem.get("xyz"), 3, f"{where} origin xyz")
    rpy = _floats(elem.get("rpy"), 3, f"{where} origin rpy")
    return pin.SE3(pin.rpy.rpyToMatrix(*rpy), xyz)


def _set_origin(elem: ET.Element, placement: pin.SE3) -> None:
    origin = elem.find("origin")
    if origin is None:
        origin = ET.SubElement(elem, "origin")
    origin.set("xyz", " ".join(repr(float(v)) for v in placement.translation))
    origin.set("rpy", " ".join(repr(float(v)) for v in pin.rpy.matrixToRpy(placement.rotation)))


def check_inertials(robot: ET.Element, source: str) -> None:
    """Reject non-physical inertials, which Pinocchio accepts silently.

    Checks, per link: mass >= 0; the inertia tensor is symmetric positive semidefinite;
    its principal moments satisfy the triangle inequality I_a + I_b >= I_c; a link of zero
    mass has zero inertia.

    Raises:
        ModelError: naming the file, the link and the offending value.
    """
    for link in robot.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        name = link.get("name")
        mass_el = inertial.find("mass")
        try:
            mass = float(mass_el.get("value", "0")) if mass_el is not None else 0.0
        except ValueError as exc:
            raise ModelError(f"{source}: link '{name}' has <mass value="
                             f"{mass_el.get('value')!r}/>; expected a number of kg >= 0."
                             ) from exc
        if not math.isfinite(mass) or mass < 0.0:
            raise ModelError(f"{source}: link '{name}' has mass {mass}; expected a finite "
                             "mass >= 0 kg.")
        inertia_el = inertial.find("inertia")
        if inertia_el is None:
            continue
        keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        try:
            ixx, ixy, ixz, iyy, iyz, izz = (float(inertia_el.get(k, "0")) for k in keys)
        except ValueError as exc:
            values = {k: inertia_el.get(k) for k in keys if inertia_el.get(k) is not None}
            raise ModelError(f"{source}: link '{name}' has an unreadable inertia {values}; "
                             "expected numbers in kg m^2.") from exc
        tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        if not np.all(np.isfinite(tensor)):
            raise ModelError(f"{source}: link '{name}' has a non-finite inertia {tensor}.")
        moments = np.linalg.eigvalsh(tensor)
        if moments[0] < -INERTIA_TOL:
            raise ModelError(f"{source}: link '{name}' has an inertia tensor with a negative "
                             f"principal moment {moments[0]:.6g} kg m^2; expected a positive "
                             "semidefinite tensor.")
        a, b, c = moments
        if a + b < c - INERTIA_TOL * max(1.0, c):
            raise ModelError(f"{source}: link '{name}' breaks the triangle inequality of "
                             f"inertia: principal moments {a:.6g} + {b:.6g} < {c:.6g} kg m^2. "
                             "No rigid body has this inertia.")
        if mass == 0.0 and c > INERTIA_TOL:
            raise ModelError(f"{source}: link '{name}' has zero mass but inertia "
                             f"{c:.6g} kg m^2; expected both zero or a positive mass.")


#: primitive shapes and their size attributes (all lengths > 0 m)
_SHAPE_SIZES = {"box": ("size", 3), "cylinder": ("radius", 1), "capsule": ("radius", 1),
                "sphere": ("radius", 1)}


def check_shapes(robot: ET.Element, source: str) -> None:
    """Reject collision and visual primitives with a non-positive or unreadable size, and
    origins that are not numbers (the hydrodynamic estimates use the collision shapes).

    Raises:
        ModelError: naming the file, the link, the shape and its size.
    """
    for link in robot.iter("link"):
        name = link.get("name")
        for kind in ("collision", "visual"):
            for elem in link.findall(kind):
                origin = elem.find("origin")
                if origin is not None:
                    for attr in ("xyz", "rpy"):
                        if origin.get(attr) is not None:
                            _floats(origin.get(attr), 3,
                                    f"{source}: link '{name}' {kind} origin {attr}")
                geometry = elem.find("geometry")
                if geometry is None or len(geometry) == 0:
                    continue
                shape = geometry[0]
                if shape.tag == "mesh":
                    _check_mesh(shape, f"{source}: link '{name}' {kind} mesh")
                    continue
                sizes = [(attr, n) for attr, n in [_SHAPE_SIZES.get(shape.tag, (None, 0))]
                         if attr]
                if shape.tag in ("cylinder", "capsule"):
                    sizes.append(("length", 1))
                for attr, n in sizes:
                    text = shape.get(attr)
                    where = f"{source}: link '{name}' {kind} {shape.tag} {attr}"
                    if text is None:
                        raise ModelError(f"{where} is missing; expected {n} number(s) > 0 m.")
                    vals = _floats(text, n, where)
                    if not (np.all(np.isfinite(vals)) and np.all(vals > 0)):
                        raise ModelError(f"{where} is '{text}'; expected {n} finite "
                                         f"number{'s' if n > 1 else ''} > 0 m.")


def _check_mesh(mesh: ET.Element, where: str) -> None:
    """A ``<mesh>`` needs a file name and, if it has one, a scale of three finite non-zero
    numbers (a negative one mirrors the mesh; zero would flatten it to nothing)."""
    if not (mesh.get("filename") or "").strip():
        raise ModelError(f"{where} has no filename; expected <mesh filename=\"...\"/> "
                         "naming an STL, OBJ or DAE file (or a package:// URI).")
    text = mesh.get("scale")
    if text is None:
        return
    scale = _floats(text, 3, f"{where} scale")
    if not (np.all(np.isfinite(scale)) and np.all(scale != 0.0)):
        raise ModelError(f"{where} scale is '{text}'; expected three finite non-zero "
                         "factors, one per axis (e.g. '0.001 0.001 0.001' for a mesh in mm).")


def check_joint_axes(robot: ET.Element, source: str) -> None:
    """Reject a moving joint whose axis is zero or not three finite numbers.

    Raises:
        ModelError: naming the file, the joint and its axis.
    """
    for joint in robot.iter("joint"):
        if joint.get("type") not in ("revolute", "continuous", "prismatic"):
            continue
        axis_el = joint.find("axis")
        if axis_el is None or axis_el.get("xyz") is None:
            continue                 # the URDF default, 1 0 0
        where = f"{source}: joint '{joint.get('name')}' axis"
        axis = _floats(axis_el.get("xyz"), 3, where)
        if not np.all(np.isfinite(axis)) or np.linalg.norm(axis) < 1e-9:
            raise ModelError(f"{where} is '{axis_el.get('xyz')}'; expected a non-zero "
                             "direction of three finite numbers (e.g. '0 0 1').")


def _lock_joint(joint: ET.Element, angle: float, where: str) -> None:
    """Turn a revolute/prismatic joint into a fixed one at ``angle`` (rad or m)."""
    axis = _floats(joint.find("axis").get("xyz") if joint.find("axis") is not None else
                   "1 0 0", 3, f"{where} axis")
    origin = _origin_se3(joint.find("origin"), where)
    if joint.get("type") == "prismatic":
        motion = pin.SE3(np.eye(3), axis * angle)
    else:
        motion = pin.SE3(pin.AngleAxis(angle, axis / np.linalg.norm(axis)).matrix(), np.zeros(3))
    _set_origin(joint, origin * motion)
    joint.set("type", "fixed")
    for tag in ("axis", "limit", "dynamics", "mimic", "safety_controller", "calibration"):
        for child in joint.findall(tag):
            joint.remove(child)


def _prepare_part(robot: ET.Element, source: Path, prefix: str,
                  locked: dict[str, float]) -> ET.Element:
    """Copy a URDF tree with resolved URIs, continuous->revolute, locked joints fixed."""
    robot = copy.deepcopy(robot)
    check_inertials(robot, str(source))
    check_shapes(robot, str(source))
    check_joint_axes(robot, str(source))
    for mesh in robot.iter("mesh"):
        filename = mesh.get("filename")
        if filename:
            mesh.set("filename", str(resolve_uri(filename, source.parent, str(source))))
    link_names = {link.get("name") for link in robot.findall("link")}
    for joint in list(robot.findall("joint")):
        missing = [el.get("link") for el in (joint.find("parent"), joint.find("child"))
                   if el is None or el.get("link") not in link_names]
        if not missing:
            continue
        if joint.get("type") != "fixed":
            raise ModelError(f"{source}: joint '{joint.get('name')}' refers to links "
                             f"{missing} that do not exist; expected existing parent and "
                             "child links.")
        warnings.warn(f"{source}: fixed joint '{joint.get('name')}' refers to missing links "
                      f"{missing}; it is dropped.", UrdfRepairWarning, stacklevel=3)
        robot.remove(joint)
    joint_names = [j.get("name") for j in robot.findall("joint")]
    for name in locked:
        if name not in joint_names:
            raise ModelError(f"{source}: locked joint '{name}' does not exist. Joints: "
                             f"{joint_names}.{close_matches(name, joint_names)}")
    for joint in robot.findall("joint"):
        jtype = joint.get("type")
        name = joint.get("name")
        if jtype == "floating" or jtype == "planar":
            raise ModelError(f"{source}: joint '{name}' is {jtype}; uvms_pin adds the "
                             "free-flyer root itself, so a URDF may hold only fixed, "
                             "revolute, continuous and prismatic joints.")
        if name in locked:
            _lock_joint(joint, locked[name], f"{source}: joint '{name}'")
        elif jtype == "continuous":
            joint.set("type", "revolute")
            limit = joint.find("limit")
            if limit is None:
                limit = ET.SubElement(joint, "limit")
                limit.set("effort", "1e6")
                limit.set("velocity", "1e3")
            limit.set("lower", repr(-UNBOUNDED_LIMIT))
            limit.set("upper", repr(UNBOUNDED_LIMIT))
    if prefix:
        for link in robot.findall("link"):
            link.set("name", prefix + link.get("name"))
        for joint in robot.findall("joint"):
            joint.set("name", prefix + joint.get("name"))
            for tag in ("parent", "child"):
                el = joint.find(tag)
                el.set("link", prefix + el.get("link"))
    return robot


def _root_link(robot: ET.Element, source: Path) -> str:
    """The URDF's root link, found by structure (never a child), not by name.

    A link joined to nothing (the Falcon's ``top_propeller``) is dropped with a
    :class:`~uvms_pin.errors.UrdfRepairWarning` when it carries no mass; with a mass it is
    an error.
    """
    links = [link.get("name") for link in robot.findall("link")]
    children = {j.find("child").get("link") for j in robot.findall("joint")}
    parents = {j.find("parent").get("link") for j in robot.findall("joint")}
    roots = [name for name in links if name not in children]
    if len(links) > 1:
        for link in list(robot.findall("link")):
            name = link.get("name")
            if name in children or name in parents:
                continue
            mass_el = link.find("inertial/mass")
            if mass_el is not None and float(mass_el.get("value", "0")) > 0.0:
                raise ModelError(f"{source}: link '{name}' has a mass but no joint attaches "
                                 "it to the robot; expected a connected tree.")
            warnings.warn(f"{source}: link '{name}' is attached by no joint; it carries no "
                          "mass and is dropped.", UrdfRepairWarning, stacklevel=3)
            robot.remove(link)
            roots.remove(name)
    if len(roots) != 1:
        raise ModelError(f"{source}: malformed URDF: expected one root link, found {roots}.")
    return roots[0]


# ----------------------------------------------------------------------------- composition


@dataclass(frozen=True)
class PartSpec:
    """One URDF to compose: the vehicle, or an arm mounted on it.

    Attributes:
        urdf: path or ``package://`` URI of the URDF.
        convention: ``"ned"`` (z down) or ``"ros"`` (z up); a ROS part gets R_x(pi).
        parent_link: for an arm, the link it is mounted on (default: ``base_ned``, the
            vehicle's NED body frame); xyz and rpy are in that link's frame.
        xyz: mount position in the parent link [m] (NED body axes by default).
        rpy: mount orientation in the parent link [rad], applied before R_x(pi).
        prefix: string prepended to every link and joint name of the part.
        locked_joints: joint name -> angle [rad], fixed at that angle.
        armature: joint name -> the motor rotor's inertia reflected through its gearbox
            [kg m^2], Pinocchio's ``model.armature`` (crba and aba add it to M(q)).
    """

    urdf: str
    convention: str = "ned"
    parent_link: str | None = None
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    prefix: str = ""
    locked_joints: tuple[tuple[str, float], ...] = ()
    armature: tuple[tuple[str, float], ...] = ()


def _mount_placement(spec: PartSpec) -> pin.SE3:
    rot = pin.rpy.rpyToMatrix(*spec.rpy)
    if spec.convention == "ros":
        rot = rot @ R_ROS_TO_NED
    elif spec.convention != "ned":
        raise ModelError(f"{spec.urdf}: convention {spec.convention!r}; expected 'ned' or 'ros'.")
    return pin.SE3(rot, np.asarray(spec.xyz, dtype=float))


def _fixed_joint(name: str, parent: str, child: str, placement: pin.SE3) -> ET.Element:
    joint = ET.Element("joint", name=name, type="fixed")
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    _set_origin(joint, placement)
    return joint


#: density of lead [kg/m^3], the volume of a ballast weight given without one
LEAD_DENSITY = 11340.0
#: the heaviest ballast item accepted, in multiples of the vehicle's and arm's own mass: a
#: trim needs at most about rho V - m of lead, which is 10 m only for a system whose mean
#: density is below ~100 kg/m^3 (feasibility.py warns below 500 kg/m^3)
BALLAST_MASS_RATIO = 10.0


def _links_mass(robot: ET.Element, names: Sequence[str] | None = None) -> float:
    """The sum of a URDF's link masses [kg] (their inertials were checked), or of the links
    ``names``."""
    return sum(float(el.get("value", "0")) for link in robot.findall("link")
               if names is None or link.get("name") in names
               for el in link.findall("inertial/mass"))


def _rigid_body_links(robot: ET.Element, root: str) -> list[str]:
    """``root`` and the links fixed to it through fixed joints: one rigid body."""
    body, stack = [root], [root]
    while stack:
        parent = stack.pop()
        for joint in robot.findall("joint"):
            if joint.get("type") == "fixed" and joint.find("parent").get("link") == parent:
                child = joint.find("child").get("link")
                body.append(child)
                stack.append(child)
    return body


def ballast_link(name: str, mass: float, volume: float | None = None) -> ET.Element:
    """A trim weight as a URDF link: a solid sphere of ``mass`` [kg] and ``volume`` [m^3]
    (None: lead, mass / 11340 kg/m^3) centred at the link origin.

    Inertia 2/5 m r^2 about its centre, r = (3 V / 4 pi)^(1/3); the sphere is its visual
    and collision shape, so that its buoyancy rho V g, added mass and drag are estimated
    like any link's (:func:`uvms_pin.model.hydro_estimates.estimate_from_shapes`).  ``volume`` 0:
    a point mass with no inertia, no shape and no buoyancy.
    """
    volume = mass / LEAD_DENSITY if volume is None else volume
    radius = (3.0 * volume / (4.0 * math.pi)) ** (1.0 / 3.0)
    moment = 0.4 * mass * radius ** 2
    link = ET.Element("link", name=name)
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=repr(float(mass)))
    ET.SubElement(inertial, "inertia", ixx=repr(moment), ixy="0", ixz="0", iyy=repr(moment),
                  iyz="0", izz=repr(moment))
    if volume > 0.0:
        for kind in ("visual", "collision"):
            shape = ET.SubElement(link, kind)
            ET.SubElement(shape, "origin", xyz="0 0 0", rpy="0 0 0")
            ET.SubElement(ET.SubElement(shape, "geometry"), "sphere", radius=repr(radius))
            if kind == "visual":
                ET.SubElement(shape, "material", name="uvms_ballast")
    return link


def compose_urdf(vehicle: PartSpec, arm: PartSpec | None = None,
                 base_dir: Path | None = None,
                 ballast: Sequence[BallastConfig] = ()) -> str:
    """Compose the UVMS URDF (XML text): NED root, vehicle, optionally an arm, and trim
    weights.

    ``ballast`` holds :class:`~uvms_pin.config.BallastConfig` entries (name, mass, link,
    xyz, volume): each becomes a :func:`ballast_link` fixed to ``link`` at ``xyz`` (that
    link's frame; ``base_ned`` is the NED body frame).

    Raises:
        ModelError: for a missing/malformed URDF, an unknown parent link or locked joint,
            or duplicated link names (use ``prefix``).
        ConfigError: a ballast weight on an unknown link or named like an existing link
            (key ``system.ballast[i]``).
    """
    out = ET.Element("robot", name="uvms")
    ET.SubElement(out, "link", name=ROOT_LINK)
    links_seen = {ROOT_LINK}
    materials_seen: set[str] = set()
    own_mass = 0.0                   # [kg] the vehicle's and the arm's, without ballast
    for role, spec in (("vehicle", vehicle), ("arm", arm)):
        if spec is None:
            continue
        path = resolve_uri(spec.urdf, base_dir)
        part = _prepare_part(_parse_urdf(path), path, spec.prefix, dict(spec.locked_joints))
        root = _root_link(part, path)
        names = [link.get("name") for link in part.findall("link")]
        clash = links_seen.intersection(names)
        if clash:
            raise ModelError(f"{path}: link names {sorted(clash)} already exist in the "
                             f"composed system; set a 'prefix' for the {role}.")
        own_mass += _links_mass(part)
        if role == "vehicle":
            body = _rigid_body_links(part, root)
            if not _links_mass(part, body) > 0.0:
                raise ModelError(f"{path}: the vehicle has no mass: the links fixed to its "
                                 f"root link '{root}' ({', '.join(body)}) carry 0 kg; "
                                 "expected the vehicle's mass in air, > 0 kg, in their "
                                 "<inertial><mass value=\"...\"/> (the free flyer moves "
                                 "that body).")
            parent, placement = ROOT_LINK, _mount_placement(
                PartSpec(urdf=spec.urdf, convention=spec.convention))
        else:
            # default: the NED body frame, so that xyz / rpy are NED for any vehicle
            parent = spec.parent_link or ROOT_LINK
            if parent not in links_seen:
                raise ModelError(f"{path}: arm parent link '{parent}' is not a vehicle link. "
                                 f"Links: {sorted(links_seen)}."
                                 f"{close_matches(parent, links_seen)}")
            placement = _mount_placement(spec)
        links_seen.update(names)
        for material in part.findall("material"):
            if material.get("name") not in materials_seen:
                materials_seen.add(material.get("name"))
                out.append(material)
        for elem in part:
            if elem.tag in ("link", "joint"):
                out.append(elem)
        out.append(_fixed_joint(f"{role}_mount", parent, root, placement))
    if ballast:
        material = ET.SubElement(out, "material", name="uvms_ballast")
        ET.SubElement(material, "color", rgba="0.3 0.3 0.35 1")
    # every name that becomes a Pinocchio frame: a ballast link and its mount joint must
    # take none of them (a duplicate frame name makes frame lookups ambiguous)
    taken = {name: "a link of the composed system" for name in links_seen}
    taken.update({j.get("name"): "a joint of the composed system" for j in out.iter("joint")})
    taken.update({"universe": "Pinocchio's world frame",
                  "root_joint": "the free-flyer joint that Pinocchio adds"})
    for i, weight in enumerate(ballast):
        key = f"system.ballast[{i}]"
        if weight.link not in links_seen:
            raise ConfigError(f"key '{key}.link' is {weight.link!r}; expected a link of the "
                              f"composed system.{close_matches(weight.link, links_seen)} "
                              f"Links: {sorted(links_seen)}.")
        mount = f"{weight.name}_mount"
        for name, made in ((weight.name, "its link"), (mount, "the joint that fixes it")):
            if name in taken:
                raise ConfigError(
                    f"key '{key}.name' is {weight.name!r}: {made}, '{name}', would take the "
                    f"name of {taken[name]}; expected a name such that neither it nor "
                    f"'<name>_mount' is a link, joint or frame already (e.g. "
                    f"'ballast_{weight.name}').")
        if weight.mass > BALLAST_MASS_RATIO * own_mass:
            raise ConfigError(
                f"key '{key}.mass' is {weight.mass:g} kg, more than {BALLAST_MASS_RATIO:g} "
                f"times the system's own mass ({own_mass:.4g} kg in its URDFs); expected a "
                "trim weight of a physical size (kg in air), which a vehicle can carry.")
        taken[weight.name] = f"the link of ballast '{weight.name}'"
        taken[mount] = f"the joint that fixes ballast '{weight.name}'"
        links_seen.add(weight.name)
        out.append(ballast_link(weight.name, weight.mass, weight.volume))
        out.append(_fixed_joint(mount, weight.link, weight.name,
                                pin.SE3(np.eye(3), np.asarray(weight.xyz, dtype=float))))
    return ET.tostring(out, encoding="unicode")


# ----------------------------------------------------------------------------- Pinocchio


@dataclass
class UvmsModel:
    """A Pinocchio model of a UVMS with a free-flyer root in NED.

    Attributes:
        model: Pinocchio model, gravity +g along z (NED).
        urdf_xml: the composed URDF the model was built from.
        end_effector_frame: id of the end-effector frame.
        joint_names: names of the n manipulator joints, in paper order.
    """

    model: pin.Model
    urdf_xml: str
    end_effector_frame: int
    joint_names: list[str]

    @property
    def n_joints(self) -> int:
        return self.model.nv - 6

    def frame_id(self, name: str) -> int:
        """Frame id of ``name``; raises ModelError listing close matches."""
        if not self.model.existFrame(name):
            names = [f.name for f in self.model.frames]
            raise ModelError(f"frame '{name}' does not exist in the model."
                             f"{close_matches(name, names)} Frames: {names}.")
        return self.model.getFrameId(name)

    def build_geometry(self, kind: str = "visual") -> pin.GeometryModel:
        """Visual or collision geometry (meshes resolved to absolute paths).

        Pinocchio's URDF parser (urdfdom) drops the elements of a link that it cannot read
        (all of its visuals when one is a ``<capsule>``) and says so on the C++ stderr only;
        that is turned into one ``UserWarning`` naming the link, which is then not drawn.
        """
        gtype = pin.GeometryType.VISUAL if kind == "visual" else pin.GeometryType.COLLISION
        with _captured_stderr() as stderr_text:
            geometry = pin.buildGeomFromUrdfString(self.model, self.urdf_xml, gtype)
        skipped = stderr_text()
        if skipped:
            warnings.warn(f"Pinocchio's URDF parser skipped {kind} geometry, which is not "
                          f"drawn (it reads box, cylinder, sphere and mesh): "
                          f"{skipped[0].strip()}", UserWarning, stacklevel=2)
        return geometry


@contextlib.contextmanager
def _captured_stderr():
    """Capture what C++ code writes to file descriptor 2 (urdfdom's reasons)."""
    lines: list[str] = []
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield lambda: lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            text = tmp.read().decode(errors="replace")
            lines[:] = [" ".join(text.split())] if text.strip() else []


def _find_free_flyer(model: pin.Model, source: str) -> int:
    """Index of the free-flyer root joint, identified by type (not by name)."""
    roots = [j for j in range(1, model.njoints)
             if model.joints[j].shortname() == "JointModelFreeFlyer"]
    if roots != [1] or model.parents[1] != 0:
        raise ModelError(f"{source}: expected exactly one free-flyer joint at the root, "
                         f"found free flyers at joints {roots}.")
    for j in range(2, model.njoints):
        if model.joints[j].nq != 1 or model.joints[j].nv != 1:
            raise ModelError(f"{source}: joint '{model.names[j]}' has nq={model.joints[j].nq}, "
                             f"nv={model.joints[j].nv}; expected 1-dof joints only.")
    return 1


def _check_massless(model: pin.Model, source: str) -> None:
    """Reject movable subtrees of zero mass: they make the mass matrix singular."""
    subtree_mass = np.array([model.inertias[j].mass for j in range(model.njoints)])
    for j in range(model.njoints - 1, 0, -1):
        subtree_mass[model.parents[j]] += subtree_mass[j]
    for j in range(2, model.njoints):
        if subtree_mass[j] <= 0.0:
            raise ModelError(f"{source}: joint '{model.names[j]}' moves only massless links, "
                             "which makes the mass matrix singular. Lock it in the config "
                             f"(locked_joints: {{{model.names[j]}: 0.0}}) or give its links "
                             "a mass.")


def build_model(urdf_xml: str, end_effector: str, gravity: float = 9.81,
                source: str = "<composed URDF>") -> UvmsModel:
    """Build the NED Pinocchio model with a free-flyer root from composed URDF text.

    Raises:
        ModelError: when Pinocchio rejects the URDF, the root is not a single free flyer,
            a movable subtree is massless, or the end-effector frame is missing.
    """
    with _captured_stderr() as stderr_text:
        try:
            model = pin.buildModelFromXML(urdf_xml, pin.JointModelFreeFlyer())
        except (RuntimeError, ValueError) as exc:
            error = exc
        else:
            error = None
    if error is not None:
        reason = " ".join(stderr_text()[-1:] or [""]) or str(error)
        raise ModelError(f"{source}: Pinocchio could not build the model: {error}. "
                         f"urdfdom says: {reason.strip()}") from error
    _find_free_flyer(model, source)
    _check_massless(model, source)
    model.gravity = pin.Motion(np.array([0.0, 0.0, gravity, 0.0, 0.0, 0.0]))
    uvms = UvmsModel(model=model, urdf_xml=urdf_xml, end_effector_frame=-1,
                     joint_names=list(model.names)[2:])
    uvms.end_effector_frame = uvms.frame_id(end_effector)
    return uvms


def load_uvms_model(vehicle: PartSpec, arm: PartSpec | None, end_effector: str,
                    gravity: float = 9.81, base_dir: Path | None = None,
                    ballast: Sequence[BallastConfig] = ()) -> UvmsModel:
    """Compose and build a UVMS model (see :func:`compose_urdf`, :func:`build_model`)."""
    xml = compose_urdf(vehicle, arm, base_dir, ballast)
    source = vehicle.urdf if arm is None else f"{vehicle.urdf} + {arm.urdf}"
    uvms = build_model(xml, end_effector, gravity, source)
    arm_joints = _subtree_joints(xml, "arm_mount")
    parts = (("system.vehicle", "vehicle", vehicle), ("system.arm", "arm", arm))
    for key, role, part in parts:
        own = [n for n in uvms.joint_names if (n in arm_joints) == (role == "arm")]
        for joint, value in part.armature if part is not None else ():
            name = part.prefix + joint
            if name not in own:
                movable = [n[len(part.prefix):] for n in own if n.startswith(part.prefix)]
                where = ""
                other_key, other_role, other = parts[role == "vehicle"]
                tries = (name, joint, other.prefix + joint) if other is not None else ()
                for cand in tries:
                    if cand in uvms.joint_names and cand not in own \
                            and cand.startswith(other.prefix):
                        where = (f" '{cand}' is a joint of the {other_role}: set it under "
                                 f"'{other_key}.armature.{cand[len(other.prefix):]}'.")
                        break
                raise ConfigError(f"key '{key}.armature.{joint}': no movable joint of that "
                                  f"name in the {role}; expected one of {movable}.{where}")
            model = uvms.model
            model.armature[model.joints[model.getJointId(name)].idx_v] = value
    return uvms


def _subtree_joints(urdf_xml: str, mount: str) -> set[str]:
    """The joints below the joint ``mount`` of a composed URDF (none if it has no such
    joint): the arm's, below ``arm_mount``."""
    robot = ET.fromstring(urdf_xml)
    below: dict[str, list[ET.Element]] = {}
    start = None
    for joint in robot.iter("joint"):
        below.setdefault(joint.find("parent").get("link"), []).append(joint)
        if joint.get("name") == mount:
            start = joint.find("child").get("link")
    found: set[str] = set()
    stack = [start] if start is not None else []
    while stack:
        for joint in below.get(stack.pop(), ()):
            found.add(joint.get("name"))
            stack.append(joint.find("child").get("link"))
    return found
