"""The free surface z = 0 (NED): each body's submerged fraction from a box around it, and
warnings where that box is far from the body's displaced volume."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..model.hydro_params import BodyHydro
from .hydrodynamics import HydroModel

#: the free-surface box of a body may hold at most this many times its displaced volume:
#: the shipped configs' largest ratio is the BlueROV2 Heavy's open frame, 4.98 (its
#: 457 x 575 x 254 mm envelope around 13.4 L); a skid frame's own volume inside its hull
#: (the Falcon's: 0.011 m^3 in a 0.215 m^3 box) is 20, so a larger ratio is warned, not refused
ENVELOPE_RATIO_MAX = 10.0


#: ... and at least this fraction of it: a body cannot displace more than its envelope
#: (the shipped configs' smallest ratio is 0.94, the Alpha 5 jaws' configured volume in
#: their boxes)
ENVELOPE_RATIO_MIN = 0.5


def free_surface_box_warnings(bodies: list[BodyHydro], rho: float, g: float,
                              label: str) -> list[str]:
    """One message per body whose free-surface box is far from its displaced volume
    (outside [ENVELOPE_RATIO_MIN, ENVELOPE_RATIO_MAX] times it).

    The submerged fraction is read from the box (:class:`FreeSurface`), the buoyancy from
    the volume: a box far larger than the volume finds the surface far from the body (a
    100 m box around 0.05 m^3 floats 23 m above the sea); a box far smaller switches the
    buoyancy rho g V on and off over the box's small height 2h, a heave stiffness
    rho g V / 2h that the physics step cannot resolve, so the body chatters at the surface
    for ever (a 0.1 mm box around 30 L at dt = 5 ms: 3e6 N/m on 13.5 kg).
    """
    out = []
    for b in bodies:
        if b.half_extent is None or not b.volume > 0.0:
            continue
        sides = 2.0 * b.half_extent
        box = float(np.prod(sides))
        ratio = box / b.volume
        if ENVELOPE_RATIO_MIN <= ratio <= ENVELOPE_RATIO_MAX:
            continue
        size = " x ".join(f"{v:.3g}" for v in sides)
        head = (f"{label}: link '{b.link}': its free-surface box, {size} m (the box of its "
                f"collision shapes), holds {box:.3g} m^3, {ratio:.3g} times its displaced "
                f"volume {b.volume:.3g} m^3 ({b.source})")
        if ratio > ENVELOPE_RATIO_MAX:
            why = ("the submerged fraction is read from that box, so the body floats where "
                   f"the box's lower part is in the water, up to {b.half_extent[2]:.3g} m "
                   f"above the surface; expected a box within {ENVELOPE_RATIO_MAX:g} times "
                   "the volume")
        else:
            buoyancy = rho * g * b.volume
            why = (f"its buoyancy, {buoyancy:.3g} N, switches on and off over the box's "
                   f"height of {sides[2]:.3g} m (a heave stiffness of "
                   f"{buoyancy / sides[2]:.3g} N/m), so it chatters at the surface; expected "
                   f"a box at least {ENVELOPE_RATIO_MIN:g} times the volume")
        out.append(f"{head}: {why}. Give the link a collision shape of its hull, or check "
                   f"'system.hydrodynamics.links.{b.link}.volume'")
    return out


#: the smallest vertical half extent [m] used for a fraction (a body with no size)
MIN_HALF_HEIGHT = 1e-9


class FreeSurface:
    """Submerged fractions of the bodies under the sea surface z = 0 (NED).

    Bounding-box model (as UUV Simulator's): body b, whose link-frame bounding box has
    centre c_b and half sides e_b, placed at p_b with rotation R_b, spans along the inertial
    vertical z_c +- h, with z_c = p_b,z + (R_b^T e_z) . c_b and h = |R_b^T e_z| . e_b, and

        f_b = clip((z_c + h) / (2 h), 0, 1),

    the fraction of its vertical extent below z = 0 (exact for an upright box).

    :meth:`vehicle_out_of_water` tests first that the free flyer is shallower than
    ``out_height``, below which no body of the vehicle can be fully out.

    Cheap test first: a body's lowest point is at most ``reach_b`` below the free flyer's
    origin, with reach_b the length of the kinematic chain to the link (the joint
    placements' translations, revolute joints only) plus |c_b| + |e_b|.  When the free
    flyer is deeper than ``deep_depth`` = max_b reach_b, every body is fully submerged and
    nothing else is computed (a scalar comparison per evaluation).

    Args:
        model: the Pinocchio model (free-flyer root).
        hydro: the bodies and their bounding boxes.
    """

    def __init__(self, model: pin.Model, hydro: HydroModel) -> None:
        self.nb = hydro.nb
        self.frame_ids = np.array(hydro.frame_ids, dtype=int)
        self.centre = hydro.extent_centre
        self.half = hydro.half_extent
        self.ff = next(j for j in range(1, model.njoints)
                       if model.joints[j].shortname() == "JointModelFreeFlyer")
        self.iq = model.joints[self.ff].idx_q
        ff_placement_identity = model.jointPlacements[self.ff].isIdentity()
        box_reach = np.linalg.norm(self.centre, axis=1) + np.linalg.norm(self.half, axis=1)
        reach = np.full(self.nb, math.inf)
        self.vehicle_bodies: list[int] = []
        for b, fid in enumerate(self.frame_ids):
            frame = model.frames[int(fid)]
            length = float(np.linalg.norm(frame.placement.translation))
            j = frame.parentJoint
            bounded = ff_placement_identity
            while j != self.ff and j != 0:
                name = model.joints[j].shortname()
                if "Prismatic" in name or "Translation" in name or "Planar" in name \
                        or "FreeFlyer" in name:
                    bounded = False
                length += float(np.linalg.norm(model.jointPlacements[j].translation))
                j = model.parents[j]
            if j == 0:
                bounded = False
            if frame.parentJoint == self.ff:
                self.vehicle_bodies.append(b)
            if bounded:
                reach[b] = length + box_reach[b]
        #: the free flyer's depth [m] below which every body is fully submerged
        self.deep_depth = float(reach.max()) if self.nb else -math.inf
        vb = self.vehicle_bodies
        # a vehicle body's lowest point is at least z_ff - |p_b + R_b c_b| + min(e_b) deep
        # (its vertical half extent is at least its smallest half side)
        lowest = [float(np.linalg.norm(model.frames[int(self.frame_ids[b])].placement.act(
            self.centre[b])) - self.half[b].min()) for b in vb]
        #: the free flyer's depth above which the vehicle may be out of the water
        self.out_height = (min(lowest) if ff_placement_identity else math.inf) if vb else 0.0
        # the vehicle's bodies: link origins and rotations in the free flyer's frame
        self._veh_p = np.array([model.frames[int(self.frame_ids[b])].placement.translation
                                for b in vb]).reshape(len(vb), 3)
        self._veh_R = np.array([model.frames[int(self.frame_ids[b])].placement.rotation
                                for b in vb]).reshape(len(vb), 3, 3)
        self._veh_c, self._veh_e = self.centre[vb], self.half[vb]
        jp = model.jointPlacements[self.ff]
        self._ff_R, self._ff_t = jp.rotation.copy(), jp.translation.copy()
        self._ff_identity = bool(np.array_equal(self._ff_R, np.eye(3)))

    def fractions(self, z_origin: np.ndarray, z_axis: np.ndarray,
                  out: np.ndarray | None = None) -> np.ndarray:
        """f_b for the bodies' link origins' depths (nb,) and R_b^T e_z (nb, 3)."""
        return self._fractions(z_origin, z_axis, self.centre, self.half, out)

    @staticmethod
    def _fractions(z_origin, z_axis, centre, half, out=None) -> np.ndarray:
        k = len(z_origin)
        z_c = z_origin + np.matmul(z_axis[:, None, :], centre[:, :, None]).reshape(k)
        h = np.matmul(np.abs(z_axis)[:, None, :], half[:, :, None]).reshape(k)
        np.maximum(h, MIN_HALF_HEIGHT, out=h)
        z_c += h
        h *= 2.0
        f = np.divide(z_c, h, out=out)
        return np.clip(f, 0.0, 1.0, out=f)

    def vehicle_out_of_water(self, q: np.ndarray) -> bool:
        """True when every body fixed to the vehicle is fully above z = 0 (f = 0); with no
        such body, when the vehicle's origin is above the surface."""
        z_ff = q[self.iq + 2]
        if z_ff > self.out_height:
            return False
        x, y, z, w = q[self.iq + 3:self.iq + 7].tolist()
        if self._ff_identity:                     # the third row of the unit quaternion's R
            row = np.array([2.0 * (x * z - w * y), 2.0 * (y * z + w * x),
                            1.0 - 2.0 * (x * x + y * y)])
        else:
            row = self._ff_R[2] @ pin.Quaternion(w, x, y, z).toRotationMatrix()
        z_v = self._ff_t[2] + self._ff_R[2] @ q[self.iq:self.iq + 3]
        if not self.vehicle_bodies:
            return bool(z_v < 0.0)
        z_axis = row @ self._veh_R                # (k, 3): third rows of R_v R_f
        # f_b = 0 where the box's lowest point, z_c + h, is at or above the surface
        z_c = self._veh_p @ row + (z_axis * self._veh_c).sum(axis=1)
        h = np.maximum((np.abs(z_axis) * self._veh_e).sum(axis=1), MIN_HALF_HEIGHT)
        return bool(np.all(z_v + z_c + h <= 0.0))
