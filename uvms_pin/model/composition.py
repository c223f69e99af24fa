"""A vehicle and an arm composed into one URDF: each part prepared (gripper joints locked,
its root found), the arm mounted on the vehicle, ballast links added."""

from __future__ import annotations

import copy
import math
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..errors import ConfigError, ModelError, UrdfRepairWarning, close_matches
from .urdf_checks import (
    check_inertials,
    check_joint_axes,
    check_shapes,
    origin_se3,
    parse_floats,
    parse_urdf,
    resolve_uri,
    set_origin,
)

if TYPE_CHECKING:
    from ..config.schema import BallastConfig


ROOT_LINK = "base_ned"
#: Rotation from a ROS-style frame (x fwd, y left, z up) to NED body axes.
R_ROS_TO_NED = np.diag([1.0, -1.0, -1.0])
#: Limits given to a continuous joint turned revolute (Pinocchio enforces no limit).
UNBOUNDED_LIMIT = 1.0e4


def _lock_joint(joint: ET.Element, angle: float, where: str) -> None:
    """Turn a revolute/prismatic joint into a fixed one at ``angle`` (rad or m)."""
    axis = parse_floats(joint.find("axis").get("xyz") if joint.find("axis") is not None else
                   "1 0 0", 3, f"{where} axis")
    origin = origin_se3(joint.find("origin"), where)
    if joint.get("type") == "prismatic":
        motion = pin.SE3(np.eye(3), axis * angle)
    else:
        motion = pin.SE3(pin.AngleAxis(angle, axis / np.linalg.norm(axis)).matrix(), np.zeros(3))
    set_origin(joint, origin * motion)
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
    set_origin(joint, placement)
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
        part = _prepare_part(parse_urdf(path), path, spec.prefix, dict(spec.locked_joints))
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
