"""Hydrodynamic estimates from a link's collision shapes, several shapes per link included.

The estimate of one shape is the formula table of docs/physics.md; several shapes add up
(volume, volume-weighted centroid, summed added mass and damping) and their free-surface
bounding box is the box that holds them all.  Checked against the single-shape estimates
and against geometry worked by hand.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import uvms_pin
from uvms_pin.errors import ModelError
from uvms_pin.model.hydro_estimates import collision_shapes, estimate_from_shapes, shapes_extent

RHO = 1025.0
BOX = ('<collision><origin xyz="0.3 0 0.1"/>'
       '<geometry><box size="0.4 0.2 0.1"/></geometry></collision>')
CYLINDER = ('<collision><origin xyz="-0.2 0.05 0" rpy="0 1.5707963267948966 0"/>'
            '<geometry><cylinder radius="0.05" length="0.3"/></geometry></collision>')
SPHERE = ('<collision><origin xyz="0 0 -0.2"/>'
          '<geometry><sphere radius="0.08"/></geometry></collision>')


def _link(*collisions: str, name: str = "link") -> ET.Element:
    return ET.fromstring(f'<link name="{name}">{"".join(collisions)}</link>')


def _estimate(*collisions: str):
    link = _link(*collisions)
    return estimate_from_shapes("link", collision_shapes(link), RHO)


def test_several_shapes_add_up_to_the_sum_of_their_single_estimates():
    parts = [_estimate(c) for c in (BOX, CYLINDER, SPHERE)]
    whole = _estimate(BOX, CYLINDER, SPHERE)
    volumes = [0.4 * 0.2 * 0.1, math.pi * 0.05 ** 2 * 0.3, 4 / 3 * math.pi * 0.08 ** 3]
    for part, volume in zip(parts, volumes, strict=True):
        assert part.volume == pytest.approx(volume, rel=1e-12)
    assert whole.volume == pytest.approx(sum(volumes), rel=1e-12)
    centroids = np.array([[0.3, 0, 0.1], [-0.2, 0.05, 0], [0, 0, -0.2]])
    np.testing.assert_allclose(whole.center_of_buoyancy,
                               np.array(volumes) @ centroids / sum(volumes), rtol=0,
                               atol=1e-15)
    for attr in ("added_mass", "linear_damping", "quadratic_damping"):
        np.testing.assert_allclose(getattr(whole, attr),
                                   sum(getattr(p, attr) for p in parts), rtol=1e-12,
                                   atol=1e-12)
    assert whole.source == "estimated: box + cylinder + sphere"


def test_the_order_of_the_shapes_does_not_matter():
    a, b = _estimate(BOX, CYLINDER, SPHERE), _estimate(SPHERE, BOX, CYLINDER)
    assert a.volume == pytest.approx(b.volume, rel=1e-14)
    for attr in ("center_of_buoyancy", "added_mass", "linear_damping", "quadratic_damping"):
        np.testing.assert_allclose(getattr(a, attr), getattr(b, attr), rtol=1e-12,
                                   atol=1e-15)


def test_a_shape_off_the_link_origin_carries_its_added_mass_there():
    """A sphere at r: its added mass m_a I_3 at r seen from the link origin is
    [m_a I, -m_a S(r); m_a S(r), -m_a S(r)^2] (the rigid-body transport of a point mass)."""
    est = _estimate(SPHERE)
    m_a = 0.5 * RHO * 4 / 3 * math.pi * 0.08 ** 3
    r = np.array([0.0, 0.0, -0.2])
    S = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    want = np.block([[m_a * np.eye(3), -m_a * S], [m_a * S, -m_a * S @ S]])
    np.testing.assert_allclose(est.added_mass, want, rtol=1e-12, atol=1e-12)


def test_the_bounding_box_holds_every_shape():
    shapes = collision_shapes(_link(BOX, CYLINDER, SPHERE))
    centre, half = shapes_extent(shapes)
    # by hand: box x 0.1..0.5, y -0.1..0.1, z 0.05..0.15; the cylinder's axis turned to x:
    # x -0.35..-0.05, y 0..0.1, z -0.05..0.05; sphere x, y -0.08..0.08, z -0.28..-0.12
    lo, hi = np.array([-0.35, -0.1, -0.28]), np.array([0.5, 0.1, 0.15])
    np.testing.assert_allclose(centre, 0.5 * (lo + hi), atol=1e-12)
    np.testing.assert_allclose(half, 0.5 * (hi - lo), atol=1e-12)
    one_centre, one_half = shapes_extent(collision_shapes(_link(BOX)))
    np.testing.assert_allclose(one_centre, [0.3, 0, 0.1], atol=1e-15)
    np.testing.assert_allclose(one_half, [0.2, 0.1, 0.05], atol=1e-15)
    assert shapes_extent([]) is None and estimate_from_shapes("link", [], RHO) is None


def test_a_capsule_is_the_cylinder_of_its_volume_in_a_box_that_holds_its_caps():
    capsule = ('<collision><origin xyz="0 0.1 0" rpy="1.5707963267948966 0 0"/><geometry>'
               '<capsule radius="0.05" length="0.3"/></geometry></collision>')
    cylinder = ('<collision><origin xyz="0 0.1 0" rpy="1.5707963267948966 0 0"/><geometry>'
                f'<cylinder radius="0.05" length="{0.3 + 4 * 0.05 / 3!r}"/></geometry>'
                '</collision>')
    est, same = _estimate(capsule), _estimate(cylinder)
    assert est.volume == pytest.approx(math.pi * 0.05 ** 2 * 0.3 + 4 / 3 * math.pi * 0.05 ** 3,
                                       rel=1e-12)
    for attr in ("added_mass", "linear_damping", "quadratic_damping", "center_of_buoyancy"):
        np.testing.assert_allclose(getattr(est, attr), getattr(same, attr), rtol=1e-12,
                                   atol=1e-15)
    assert est.source == "estimated: capsule"
    centre, half = shapes_extent(collision_shapes(_link(capsule)))
    # the axis turned from z to -y: the caps reach 0.15 + 0.05 m along y
    np.testing.assert_allclose(centre, [0, 0.1, 0], atol=1e-12)
    np.testing.assert_allclose(half, [0.05, 0.2, 0.05], atol=1e-12)


def test_an_unknown_geometry_names_the_link_and_the_shapes_it_can_read():
    link = _link('<collision><geometry><cone radius="0.1" length="0.2"/></geometry>'
                 '</collision>', name="forearm")
    with pytest.raises(ModelError, match=r"link 'forearm'.*<cone>.*<box>, <cylinder>, "
                                         r"<capsule>, <sphere>, <mesh>"):
        collision_shapes(link)


def test_a_two_box_body_is_buoyed_by_both_boxes(tmp_path):
    """End to end through load_system: the estimated restoring force of a body made of two
    boxes is (m - rho (V_1 + V_2)) g along z, and its moment that of the buoyancy at the
    volume-weighted centroid."""
    mass, g = 30.0, 9.81
    urdf = tmp_path / "two_boxes.urdf"
    urdf.write_text(f"""<?xml version="1.0"?>
<robot name="two_boxes">
  <link name="body">
    <inertial><mass value="{mass}"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <collision><origin xyz="0.25 0 0"/><geometry><box size="0.3 0.2 0.1"/></geometry>
    </collision>
    <collision><origin xyz="-0.25 0 0"/><geometry><box size="0.1 0.2 0.1"/></geometry>
    </collision>
  </link>
  <link name="tip"/>
  <joint name="tip_joint" type="fixed"><parent link="body"/><child link="tip"/></joint>
</robot>
""")
    system = uvms_pin.load_system({"name": "two_boxes", "system": {
        "vehicle": {"urdf": str(urdf)}, "end_effector": "tip",
        "hydrodynamics": {"fluid_density": RHO}}})
    (body,) = system.hydro.bodies
    v1, v2 = 0.3 * 0.2 * 0.1, 0.1 * 0.2 * 0.1
    assert body.volume == pytest.approx(v1 + v2, rel=1e-12)
    x_b = (0.25 * v1 - 0.25 * v2) / (v1 + v2)
    np.testing.assert_allclose(body.center_of_buoyancy, [x_b, 0, 0], atol=1e-15)
    g_q = system.restoring_forces(system.state(np.zeros(6)))
    buoyancy = RHO * g * (v1 + v2)
    # Fossen's g(eta) (2011, eq. 4.6) at eta = 0: heave -(W - B), pitch x_g W - x_b B, x_g = 0
    np.testing.assert_allclose(g_q, [0, 0, -(mass * g - buoyancy), 0, -buoyancy * x_b, 0],
                               rtol=1e-10, atol=1e-10)
