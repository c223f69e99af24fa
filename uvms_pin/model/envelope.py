"""The envelope of a listed model: the box that holds its collision shapes, from which
``uvms-pin compose`` places the arm's mount and the ballast slots.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np

from ..errors import ConfigError
from .catalog import ModelEntry, load_part


def collision_extent(entry: ModelEntry) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) corners [m] of the axis-aligned box that holds every collision shape of the
    model, in the NED body frame of the model mounted as a vehicle (a ROS model turned by
    R_x(pi)), its joints at zero (:func:`uvms_pin.model.hydro_estimates.shapes_extent` per link).

    Raises:
        ConfigError: the model has no collision shape.
    """
    import pinocchio as pin

    from .hydro_estimates import collision_shapes, shapes_extent

    uvms = load_part(entry.urdf, entry.defaults)
    model = uvms.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for link in ET.fromstring(uvms.urdf_xml).findall("link"):
        extent = shapes_extent(collision_shapes(link))
        if extent is None or not model.existFrame(link.get("name")):
            continue
        placement = data.oMf[model.getFrameId(link.get("name"))]
        centre = placement.act(extent[0])
        half = np.abs(placement.rotation) @ extent[1]
        lo, hi = np.minimum(lo, centre - half), np.maximum(hi, centre + half)
    if not np.all(np.isfinite(lo)):
        raise ConfigError(f"model {entry.name!r} ({entry.urdf}) has no collision shape; "
                          "expected <collision> boxes, cylinders, spheres or meshes, from "
                          "which its envelope and its hydrodynamics are estimated.")
    return lo, hi
