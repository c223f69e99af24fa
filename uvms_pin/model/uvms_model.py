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
import os
import sys
import tempfile
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..errors import ConfigError, ModelError, close_matches
from .composition import PartSpec, compose_urdf

if TYPE_CHECKING:
    from ..config.schema import BallastConfig



# ----------------------------------------------------------------------------- parsing


# ----------------------------------------------------------------------------- composition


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
