"""A URDF part read and checked before Pinocchio sees it: ``package://`` URIs resolved (both
example-robot-data spellings), inertials physical, collision shapes sized, joint axes unit."""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from functools import lru_cache
from importlib import metadata
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import ModelError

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


def parse_urdf(path: Path) -> ET.Element:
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


def parse_floats(text: str | None, n: int, where: str) -> np.ndarray:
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


def origin_se3(elem: ET.Element | None, where: str) -> pin.SE3:
    if elem is None:
        return pin.SE3.Identity()
    xyz = parse_floats(elem.get("xyz"), 3, f"{where} origin xyz")
    rpy = parse_floats(elem.get("rpy"), 3, f"{where} origin rpy")
    return pin.SE3(pin.rpy.rpyToMatrix(*rpy), xyz)


def set_origin(elem: ET.Element, placement: pin.SE3) -> None:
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
                            parse_floats(origin.get(attr), 3,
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
                    vals = parse_floats(text, n, where)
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
    scale = parse_floats(text, 3, f"{where} scale")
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
        axis = parse_floats(axis_el.get("xyz"), 3, where)
        if not np.all(np.isfinite(axis)) or np.linalg.norm(axis) < 1e-9:
            raise ModelError(f"{where} is '{axis_el.get('xyz')}'; expected a non-zero "
                             "direction of three finite numbers (e.g. '0 0 1').")
