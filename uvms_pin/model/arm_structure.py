"""The arm rule of :mod:`uvms_pin.model.catalog`, read off a URDF's tree.

An *arm* is one serial chain of at least ``MIN_ARM_JOINTS`` movable joints from its root
link (fixed joints anywhere), which may end in a gripper: a last chain joint named like a
gripper (``grip``, ``finger``, ``jaw``) and/or up to ``MAX_FINGERS`` branches of at most
``MAX_FINGER_JOINTS`` movable joints each, at the chain's last link.  Gripper joints are
locked (at 0, or at the limit nearest 0), and the end-effector frame is the first link
past the chain that matches a tool pattern.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass

#: the URDF joint types that move
MOVABLE_JOINTS = ("revolute", "continuous", "prismatic")
#: arm rule: at least this many chain joints; fingers: at most this many, this long
MIN_ARM_JOINTS = 3
MAX_FINGERS = 3
MAX_FINGER_JOINTS = 3
_GRIPPER_NAME = re.compile(r"grip|finger|jaw", re.IGNORECASE)
#: the end-effector frame: the first pattern that a link past the arm's last joint matches
_TOOL_PATTERNS = tuple(re.compile(p, re.IGNORECASE) for p in (
    r"tcp", r"tool", r"grasp", r"end_?effector", r"eef", r"(^|_)ee(_|$)", r"tip",
    r"contact", r"frame"))


@dataclass(frozen=True)
class ArmStructure:
    """What the rules read off a URDF's tree."""

    is_arm: bool                           # whether the tree passes the arm rule
    locked: tuple[tuple[str, float], ...]  # gripper joints and their lock angles
    end_effector: str | None               # the tool frame (URDF name)


def _lock_angle(joint: ET.Element) -> float:
    """0, or the joint's limit nearest 0 when 0 is outside its limits."""
    limit = joint.find("limit")
    if joint.get("type") == "continuous" or limit is None:
        return 0.0
    lower, upper = float(limit.get("lower", "0")), float(limit.get("upper", "0"))
    return min(max(0.0, lower), upper) if lower <= upper else 0.0


def arm_structure(robot: ET.Element) -> ArmStructure:
    """Apply the arm rule of the module docstring to a URDF tree (its gripper locked)."""
    joints = robot.findall("joint")
    children: dict[str, list[ET.Element]] = {}
    child_links = set()
    for joint in joints:
        parent, child = joint.find("parent"), joint.find("child")
        if parent is None or child is None:
            return ArmStructure(False, (), None)
        children.setdefault(parent.get("link"), []).append(joint)
        child_links.add(child.get("link"))
    roots = [link.get("name") for link in robot.findall("link")
             if link.get("name") not in child_links and link.get("name") in children]
    if len(roots) != 1:
        return ArmStructure(False, (), None)

    def movable_below(joint: ET.Element) -> list[ET.Element]:
        out = [joint] if joint.get("type") in MOVABLE_JOINTS else []
        for sub in children.get(joint.find("child").get("link"), []):
            out += movable_below(sub)
        return out

    # follow the links while exactly one branch holds movable joints
    chain: list[ET.Element] = []
    link, fingers = roots[0], []
    while True:
        active = [j for j in children.get(link, []) if movable_below(j)]
        if len(active) != 1:
            fingers = active
            break
        if active[0].get("type") in MOVABLE_JOINTS:
            chain.append(active[0])
        link = active[0].find("child").get("link")
    # the last chain joint is a gripper's when its name says so and the one before's
    # does not (every joint of example-robot-data's finger_edu is named finger_...)
    gripper = []
    if len(chain) > 1 and _GRIPPER_NAME.search(chain[-1].get("name", "")) \
            and not _GRIPPER_NAME.search(chain[-2].get("name", "")):
        gripper.append(chain.pop())
    if fingers:
        if len(fingers) > MAX_FINGERS:
            return ArmStructure(False, (), None)
        for branch in fingers:
            below = movable_below(branch)
            if len(below) > MAX_FINGER_JOINTS or not _serial(branch, children):
                return ArmStructure(False, (), None)
            gripper += below
    if len(chain) < MIN_ARM_JOINTS:
        return ArmStructure(False, (), None)
    locked = {j.get("name"): _lock_angle(j) for j in gripper}
    for joint in joints:                      # a joint that mimics a locked one is locked
        mimic = joint.find("mimic")
        if mimic is not None and mimic.get("joint") in locked:
            locked.setdefault(joint.get("name"), _lock_angle(joint))
    tool = _tool_frame(chain[-1].find("child").get("link"), children, set(locked))
    return ArmStructure(True, tuple(locked.items()), tool)


def _serial(joint: ET.Element, children: dict[str, list[ET.Element]]) -> bool:
    """Whether the movable joints at and below ``joint`` form one chain (no branching)."""
    link = joint.find("child").get("link")
    while True:
        active = [j for j in children.get(link, [])
                  if j.get("type") in MOVABLE_JOINTS or children.get(j.find("child").get("link"))]
        if not active:
            return True
        if len(active) > 1:
            return False
        link = active[0].find("child").get("link")


def _tool_frame(last: str, children: dict[str, list[ET.Element]], locked: set[str]) -> str:
    """The end-effector frame: among the links fixed (or locked) to the arm's last link,
    the first that matches a tool pattern (``_TOOL_PATTERNS`` in order), else the deepest."""
    reached: list[tuple[int, str]] = [(0, last)]
    frontier = [(0, last)]
    while frontier:
        depth, link = frontier.pop(0)
        for joint in children.get(link, []):
            if joint.get("type") == "fixed" or joint.get("name") in locked:
                item = (depth + 1, joint.find("child").get("link"))
                reached.append(item)
                frontier.append(item)
    names = [name for _, name in reached]
    for pattern in _TOOL_PATTERNS:
        for name in names:
            if pattern.search(name):
                return name
    return max(reached, key=lambda item: item[0])[1]
