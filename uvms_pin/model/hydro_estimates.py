"""A link's hydrodynamic parameters estimated from its URDF collision shapes: volume and
centre of buoyancy, added mass (ellipsoid / strip theory) and drag (Fossen 2011, ch. 6-7)."""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import ModelError
from .hydro_params import BodyHydro, symmetric_part

# Drag coefficients (Hoerner, Fluid-Dynamic Drag, 1965): flat-faced box, cylinder in cross
# flow, cylinder end-on (L/D > 2), sphere (subcritical).
CD_BOX = 1.05


CD_CYLINDER_CROSS = 1.2


CD_CYLINDER_AXIAL = 0.82


CD_SPHERE = 0.47


#: Speed [m/s] at which the estimated linear and quadratic damping are equal.
LINEAR_DAMPING_REFERENCE_SPEED = 0.1


@functools.cache
def _gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The n-point Gauss-Legendre nodes and weights on [-1, 1], read only, computed once
    (an eigenvalue problem of size n: 40 ms for n = 200, once per process, not per shape)."""
    nodes, weights = np.polynomial.legendre.leggauss(n)
    nodes.flags.writeable = weights.flags.writeable = False
    return nodes, weights


def _ellipsoid_coefficients(a: float, b: float, c: float) -> tuple[np.ndarray, np.ndarray]:
    """Lamb's integrals alpha_0, beta_0, gamma_0 of an ellipsoid with semi-axes a, b, c.

    alpha_0 = a b c int_0^inf du / ((a^2 + u) Delta), Delta = sqrt((a^2+u)(b^2+u)(c^2+u))
    (Lamb, Hydrodynamics, 1932, Sec. 114), by Gauss-Legendre on u = s^2 / (1 - s)^2.
    """
    nodes, weights = _gauss_legendre(200)
    s = 0.5 * (nodes + 1.0)
    w = 0.5 * weights
    u = (s / (1.0 - s)) ** 2
    du = 2.0 * s / (1.0 - s) ** 3
    delta = np.sqrt((a * a + u) * (b * b + u) * (c * c + u))
    axes = np.array([a, b, c])
    lamb = np.array([a * b * c * np.sum(w * du / ((ax * ax + u) * delta)) for ax in axes])
    return axes, lamb


def ellipsoid_added_mass(a: float, b: float, c: float, rho: float) -> np.ndarray:
    """Diagonal added mass of an ellipsoid with semi-axes (a, b, c) along (x, y, z).

    Translation: m_i = alpha_i / (2 - alpha_i) rho V.  Rotation about x:
    I_x = rho V / 5 (b^2 - c^2)^2 (gamma - beta) / (2 (b^2 - c^2) + (b^2 + c^2)(beta - gamma))
    and cyclically (Lamb 1932; Imlay 1961, DTMB report 1528).  V = 4/3 pi a b c.
    """
    axes, lamb = _ellipsoid_coefficients(a, b, c)
    volume = 4.0 / 3.0 * math.pi * a * b * c
    trans = lamb / (2.0 - lamb) * rho * volume
    rot = np.zeros(3)
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3
        bj, ck = axes[j] ** 2, axes[k] ** 2
        denom = 2.0 * (bj - ck) + (bj + ck) * (lamb[j] - lamb[k])
        rot[i] = 0.0 if abs(bj - ck) < 1e-15 else (
            rho * volume / 5.0 * (bj - ck) ** 2 * (lamb[k] - lamb[j]) / denom)
    return np.concatenate([trans, rot])


def _shape_parameters(kind: str, dims: np.ndarray, rho: float) -> tuple[float, np.ndarray,
                                                                       np.ndarray]:
    """(volume, added-mass diagonal, quadratic-damping diagonal) of a primitive in its frame.

    * box (sides a, b, c): volume abc; added mass of the inscribed ellipsoid's shape
      scaled to the box's volume; d_q,x = 1/2 rho C_d b c, rotation about x:
      1/2 rho C_d a (b^4 + c^4) / 32 (strip theory on the two faces swept), cyclically.
    * cylinder (radius r, length L along z): volume pi r^2 L; transverse added mass
      rho pi r^2 L and rotational rho pi r^2 L^3 / 12 (strip theory); axial added mass of the
      prolate spheroid (L/2, r, r); drag 1/2 rho C_d 2 r L across, 1/2 rho C_d pi r^2 along,
      rotation across 1/2 rho C_d 2r L^4 / 32.
    * sphere (radius r): added mass rho V / 2 per translation (exact), none in rotation;
      d_q = 1/2 rho C_d pi r^2.
    """
    half_rho = 0.5 * rho
    if kind == "box":
        a, b, c = dims
        volume = a * b * c
        ell = ellipsoid_added_mass(a / 2, b / 2, c / 2, rho)
        added = ell * volume / (4.0 / 3.0 * math.pi * (a / 2) * (b / 2) * (c / 2))
        quad = np.array([half_rho * CD_BOX * b * c, half_rho * CD_BOX * a * c,
                         half_rho * CD_BOX * a * b,
                         half_rho * CD_BOX * a * (b ** 4 + c ** 4) / 32,
                         half_rho * CD_BOX * b * (a ** 4 + c ** 4) / 32,
                         half_rho * CD_BOX * c * (a ** 4 + b ** 4) / 32])
        return volume, added, quad
    if kind == "cylinder":
        r, length = dims
        volume = math.pi * r * r * length
        axial = ellipsoid_added_mass(r, r, length / 2, rho)[2] * volume / (
            4.0 / 3.0 * math.pi * r * r * length / 2)
        m_t = rho * math.pi * r * r * length
        i_t = rho * math.pi * r * r * length ** 3 / 12.0
        added = np.array([m_t, m_t, axial, i_t, i_t, 0.0])
        cross = half_rho * CD_CYLINDER_CROSS * 2 * r * length
        rot = half_rho * CD_CYLINDER_CROSS * 2 * r * length ** 4 / 32
        quad = np.array([cross, cross, half_rho * CD_CYLINDER_AXIAL * math.pi * r * r,
                         rot, rot, 0.0])
        return volume, added, quad
    if kind == "sphere":
        (r,) = dims
        volume = 4.0 / 3.0 * math.pi * r ** 3
        added = np.array([0.5 * rho * volume] * 3 + [0.0] * 3)
        quad = np.array([half_rho * CD_SPHERE * math.pi * r * r] * 3 + [0.0] * 3)
        return volume, added, quad
    raise ModelError(f"unknown shape {kind!r}")


def _rotate_wrench_matrix(matrix: np.ndarray, placement: pin.SE3) -> np.ndarray:
    """Express a 6x6 (force = K motion) matrix given in a shape frame in the link frame."""
    A = placement.inverse().toActionMatrix()  # motion coordinates: link -> shape
    return A.T @ matrix @ A


@dataclass(frozen=True)
class CollisionShape:
    """One ``<collision>`` element of a link, as the estimates read it.

    Attributes:
        kind: "box", "cylinder", "capsule", "sphere" or "mesh".
        placement: the collision origin, shape frame -> link frame.
        dims: box sides; cylinder and capsule (radius, length of the cylindrical part,
            along z); sphere (radius,); for a mesh, the sides of its axis-aligned bounding
            box in the shape frame.
        label: "box", ..., or "mesh <file name>", for :attr:`BodyHydro.source`.
        box_centre: a mesh's bounding-box centre in the shape frame (zero for primitives).
        hull_volume, hull_centroid: a mesh's convex hull volume [m^3] and centroid (shape
            frame); None for primitives.
    """

    kind: str
    placement: pin.SE3
    dims: np.ndarray
    label: str
    box_centre: np.ndarray = field(default_factory=lambda: np.zeros(3))
    hull_volume: float | None = None
    hull_centroid: np.ndarray | None = None

    def half_sides(self) -> np.ndarray:
        """Half sides of the shape's own axis-aligned bounding box (shape frame)."""
        if self.kind in ("cylinder", "capsule"):
            r, length = self.dims
            return np.array([r, r, 0.5 * length + (r if self.kind == "capsule" else 0.0)])
        if self.kind == "sphere":
            return np.full(3, self.dims[0])
        return 0.5 * self.dims


def collision_shapes(link: ET.Element) -> list[CollisionShape]:
    """Every ``<collision>`` shape of a link, in document order (elements without a
    geometry are skipped; sizes were checked when the URDF was loaded).

    Raises:
        ModelError: a geometry that is not a box, cylinder, capsule, sphere or mesh, or a
            mesh that cannot be read.
    """
    shapes = []
    name = link.get("name")
    for collision in link.findall("collision"):
        geometry = collision.find("geometry")
        if geometry is None or len(geometry) == 0:
            continue
        origin = collision.find("origin")
        xyz, rpy = ((np.array([float(t) for t in origin.get(key, "0 0 0").split()])
                     for key in ("xyz", "rpy")) if origin is not None else
                    (np.zeros(3), np.zeros(3)))
        placement = pin.SE3(pin.rpy.rpyToMatrix(*rpy), xyz)
        shape = geometry[0]
        if shape.tag == "box":
            dims = np.array([float(t) for t in shape.get("size").split()])
            shapes.append(CollisionShape("box", placement, dims, "box"))
        elif shape.tag in ("cylinder", "capsule"):
            dims = np.array([float(shape.get("radius")), float(shape.get("length"))])
            shapes.append(CollisionShape(shape.tag, placement, dims, shape.tag))
        elif shape.tag == "sphere":
            dims = np.array([float(shape.get("radius"))])
            shapes.append(CollisionShape("sphere", placement, dims, "sphere"))
        elif shape.tag == "mesh":
            shapes.append(_mesh_shape(name, shape, placement))
        else:
            raise ModelError(f"link '{name}': collision geometry <{shape.tag}> is not one of "
                             "<box>, <cylinder>, <capsule>, <sphere>, <mesh>, from which the "
                             "hydrodynamics and the free-surface box are estimated; replace "
                             "it by one of them.")
    return shapes


def _mesh_shape(link_name: str, shape: ET.Element, placement: pin.SE3) -> CollisionShape:
    """A mesh's bounding box and convex hull, scaled.

    Raises:
        ModelError: no file name, a scale that is not three finite non-zero numbers, a file
            that cannot be read, or a mesh with no volume (empty, one triangle, flat).
    """
    import trimesh  # a dependency of yourdfpy; imported only for meshes
    from scipy.spatial import QhullError

    where = f"link '{link_name}': collision mesh"
    filename = shape.get("filename")
    if not (filename or "").strip():
        raise ModelError(f"{where} has no filename; expected <mesh filename=\"...\"/>.")
    try:
        scale = np.array([float(t) for t in shape.get("scale", "1 1 1").split()])
    except ValueError:
        scale = np.zeros(0)
    if scale.shape != (3,) or not np.all(np.isfinite(scale)) or np.any(scale == 0.0):
        raise ModelError(f"{where} {filename} has scale {shape.get('scale')!r}; expected "
                         "three finite non-zero factors.")
    try:
        mesh = trimesh.load(Path(filename), force="mesh")
    except (OSError, ValueError) as exc:
        raise ModelError(f"{where}: cannot read mesh {filename}: {exc}") from exc
    faces = len(getattr(mesh, "faces", ()))
    try:
        if faces == 0:
            raise ValueError("no triangles")
        mesh.apply_scale(scale)
        hull = mesh.convex_hull
        hull_volume = float(hull.volume)
        if not (math.isfinite(hull_volume) and hull_volume > 0.0):
            raise ValueError("a convex hull of no volume")
    except (QhullError, ValueError) as exc:  # qhull: fewer than 4 points, or all coplanar
        raise ModelError(
            f"{where} {filename} has {faces} triangle{'s' if faces != 1 else ''} and no "
            "volume: it is empty or flat, so neither its "
            "displaced volume nor its free-surface box can be read from it. Expected a "
            "closed mesh; or replace it by a <box>, <cylinder> or <sphere>.") from exc
    lo, hi = mesh.bounds
    return CollisionShape("mesh", placement, np.maximum(hi - lo, 1e-6),
                          f"mesh {Path(filename).name}", box_centre=0.5 * (lo + hi),
                          hull_volume=hull_volume,
                          hull_centroid=np.asarray(hull.center_mass, dtype=float))


def _shape_estimate(link: str, shape: CollisionShape, rho: float) -> BodyHydro:
    """One shape's parameters, link frame (see :func:`estimate_from_shapes`)."""
    if shape.kind == "mesh":
        box_volume, added, quad = _shape_parameters("box", shape.dims, rho)
        added = added * shape.hull_volume / box_volume
        frame = shape.placement * pin.SE3(np.eye(3), shape.box_centre)
        volume, centroid = shape.hull_volume, shape.placement.act(shape.hull_centroid)
    else:
        kind, dims = shape.kind, shape.dims
        if kind == "capsule":   # the cylinder of the same radius and volume
            kind, dims = "cylinder", np.array([dims[0], dims[1] + 4.0 * dims[0] / 3.0])
        volume, added, quad = _shape_parameters(kind, dims, rho)
        frame = shape.placement
        centroid = shape.placement.translation.copy()
    M_A = _rotate_wrench_matrix(np.diag(added), frame)
    D_l = _rotate_wrench_matrix(np.diag(quad * LINEAR_DAMPING_REFERENCE_SPEED), frame)
    return BodyHydro(link, float(volume), np.asarray(centroid, dtype=float), symmetric_part(M_A),
                     symmetric_part(D_l), _rotated_diag(quad, frame), "estimated: " + shape.label)


def estimate_from_shapes(link: str, shapes: list[CollisionShape], rho: float
                         ) -> BodyHydro | None:
    """Estimate a link's parameters from its collision shapes (None if it has none).

    Each shape: box, cylinder and sphere use :func:`_shape_parameters`; a capsule (radius
    r, cylindrical part L) is the cylinder of radius r and length L + 4 r / 3, of the same
    volume pi r^2 L + 4/3 pi r^3; a mesh uses its convex hull's volume and centroid and its
    bounding box for added mass and drag.
    Linear damping is the quadratic damping times LINEAR_DAMPING_REFERENCE_SPEED.
    Parameters computed in a shape's frame are moved to the link frame by its collision
    origin (added mass and damping as 6x6 matrices, transformed as stiffness-like maps
    X^-T K X^-1).  Several shapes add up: V = sum V_i, the centre of buoyancy is the
    volume-weighted mean of their centroids, and M_A, D_l, d_q are sums (strip-theory
    superposition: the shapes' hydrodynamic interaction is neglected).
    """
    if not shapes:
        return None
    parts = [_shape_estimate(link, shape, rho) for shape in shapes]
    if len(parts) == 1:
        return parts[0]
    volume = sum(p.volume for p in parts)
    centre = (sum(p.volume * p.center_of_buoyancy for p in parts) / volume if volume > 0
              else parts[0].center_of_buoyancy)
    return BodyHydro(link, float(volume), centre, sum(p.added_mass for p in parts),
                     sum(p.linear_damping for p in parts),
                     sum(p.quadratic_damping for p in parts),
                     "estimated: " + " + ".join(s.label for s in shapes))


def shapes_extent(shapes: list[CollisionShape]) -> tuple[np.ndarray, np.ndarray] | None:
    """(centre, half sides) of the axis-aligned bounding box, in the link frame, that
    contains all of a link's collision shapes; None if it has none.

    A shape tilted by its collision origin contributes the link-frame box that contains
    it: half sides |R| e for the shape's own half sides e.
    """
    if not shapes:
        return None
    lo, hi = np.full(3, math.inf), np.full(3, -math.inf)
    for shape in shapes:
        R = shape.placement.rotation
        centre = shape.placement.translation + R @ shape.box_centre
        half = np.abs(R) @ shape.half_sides()
        lo, hi = np.minimum(lo, centre - half), np.maximum(hi, centre + half)
    return 0.5 * (lo + hi), 0.5 * (hi - lo)


def _rotated_diag(diag: np.ndarray, placement: pin.SE3) -> np.ndarray:
    """Quadratic damping stays diagonal: rotate its axes by |R| (exact for axis-aligned
    shapes, an approximation for tilted ones)."""
    R = np.abs(placement.rotation)
    return np.concatenate([R @ diag[:3], R @ diag[3:]])
