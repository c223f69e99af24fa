"""The per-body hydrodynamics of a loaded system, assembled from its config: each link's
configured entry over the estimate from its collision shapes, the ballast items checked
against the system's envelope, and the free surface's warnings.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pinocchio as pin

from ..config import Config
from ..errors import ConfigError
from ..model.hydro_estimates import collision_shapes, estimate_from_shapes, shapes_extent
from ..model.hydro_params import TERMS, BodyHydro, HydroTerms, HydroWarning, body_from_config
from ..model.uvms_model import UvmsModel
from ..physics.free_surface import free_surface_box_warnings
from ..physics.hydrodynamics import HydroModel


def link_masses(uvms: UvmsModel) -> dict[str, float]:
    """Mass of each URDF link (from the composed URDF's inertials)."""
    import xml.etree.ElementTree as ET

    out = {}
    for link in ET.fromstring(uvms.urdf_xml).findall("link"):
        mass = link.find("inertial/mass")
        out[link.get("name")] = float(mass.get("value")) if mass is not None else 0.0
    return out


def build_hydro_model(config: Config, uvms: UvmsModel) -> HydroModel:
    """Per-body hydrodynamics: config entries over estimates from collision shapes.

    Raises:
        ConfigError: a configured link that is not in the model, a density out of range.
        ModelError: a collision geometry the estimates cannot read, or a mesh file that
            cannot be read.
    """
    import xml.etree.ElementTree as ET

    from ..config import config_label
    from ..errors import close_matches

    label = config_label(config)
    hcfg = config.system.hydrodynamics
    rho = hcfg.fluid_density
    if not rho > 0:
        raise ConfigError(f"{label}: key 'system.hydrodynamics.fluid_density' is {rho!r}; "
                          "expected > 0 kg/m^3 (water: ~1000-1030).")
    links = {link.get("name"): link for link in ET.fromstring(uvms.urdf_xml).findall("link")}
    for name in hcfg.links:
        if name not in links:
            raise ConfigError(f"{label}: key 'system.hydrodynamics.links.{name}': no such link "
                              f"in the model.{close_matches(name, links)} Links: "
                              f"{sorted(links)}.")
    ballast = {b.name for b in config.system.ballast}
    masses = link_masses(uvms)
    total_mass = sum(masses.values())
    bodies: list[BodyHydro] = []
    no_shape: list[str] = []
    for name, link in links.items():
        entry = hcfg.links.get(name)
        # a ballast item's sphere is always read: its volume is part of the item
        estimate_it = hcfg.estimate_missing or name in ballast
        if entry is None and not estimate_it:
            continue
        shapes = collision_shapes(link)
        estimate = estimate_from_shapes(name, shapes, rho) if estimate_it else None
        if entry is None and estimate is None:
            # a link whose weight matters (a placeholder frame of 1e-9 kg does not)
            if masses.get(name, 0.0) > NEGLIGIBLE_MASS * total_mass and name not in ballast:
                no_shape.append(name)
            continue
        body = body_from_config(name, entry, estimate,
                                f"{label}: system.hydrodynamics.links.{name}")
        extent = shapes_extent(shapes)  # for the free surface; None: a sphere of its volume
        if extent is not None:
            body = dataclasses.replace(body, extent_centre=extent[0], half_extent=extent[1])
        bodies.append(body)
    frame_ids = np.array([uvms.frame_id(b.link) for b in bodies], dtype=int)
    _check_ballast_places(config, uvms, bodies, label)
    for name in no_shape:
        warnings.warn(f"{label}: link '{name}' has a mass of {masses[name]:.4g} kg but no "
                      "<collision> shape to estimate its volume from, and no "
                      f"'system.hydrodynamics.links.{name}' entry: it displaces no water (no "
                      "buoyancy, added mass or damping). Give it a collision shape, or its "
                      f"volume with 'system.hydrodynamics.links.{name}.volume' (0 if it "
                      "displaces none).", HydroWarning, stacklevel=3)
    if not bodies:
        how = ("no link has a collision shape or a 'system.hydrodynamics.links' entry"
               if hcfg.estimate_missing else
               "'system.hydrodynamics.estimate_missing' is false and no link is listed "
               "under 'system.hydrodynamics.links'")
        warnings.warn(f"{label}: no body displaces water ({how}): the system moves as in a "
                      "vacuum, with its weight and no buoyancy, added mass or damping. Give "
                      "its links collision shapes, or their parameters under "
                      "'system.hydrodynamics.links'.", HydroWarning, stacklevel=3)
    if hcfg.free_surface:
        for message in free_surface_box_warnings(bodies, rho, config.system.gravity, label):
            warnings.warn(message, HydroWarning, stacklevel=3)
    terms = HydroTerms(**{t: bool(getattr(hcfg.terms, t)) for t in TERMS})
    return HydroModel(bodies, frame_ids, rho, config.system.gravity, terms,
                      free_surface=hcfg.free_surface)


#: a link with no collision shape is warned about when its mass is above this fraction of
#: the system's (as feasibility.NEGLIGIBLE for a massless link's buoyancy)
NEGLIGIBLE_MASS = 1e-3
#: a ballast item may reach at most this far outside the system's envelope, in multiples of
#: the envelope's largest side, and at least BALLAST_MIN_REACH [m]
BALLAST_REACH, BALLAST_MIN_REACH = 1.0, 0.5


def system_envelope(uvms: UvmsModel, bodies: list[BodyHydro], skip: set[str] = frozenset()
                    ) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) corners [m] of the system's envelope in the NED body frame at zero
    joint angles: the axis-aligned box of the bodies' free-surface boxes and of every link
    origin (links in ``skip`` left out)."""
    import xml.etree.ElementTree as ET

    model = uvms.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    names = [link.get("name") for link in ET.fromstring(uvms.urdf_xml).findall("link")]
    points = [data.oMf[uvms.frame_id(n)].translation for n in names if n not in skip]
    lo, hi = np.min(points, axis=0), np.max(points, axis=0)
    for b in bodies:
        if b.link in skip or b.half_extent is None:
            continue
        placement = data.oMf[uvms.frame_id(b.link)]
        centre = placement.act(b.extent_centre)
        half = np.abs(placement.rotation) @ b.half_extent
        lo, hi = np.minimum(lo, centre - half), np.maximum(hi, centre + half)
    return lo, hi


def _check_ballast_places(config: Config, uvms: UvmsModel, bodies: list[BodyHydro],
                          label: str) -> None:
    """Refuse a ballast item whose sphere reaches far outside the rest of the system.

    Raises:
        ConfigError: naming the item's key, where it is, and the envelope.
    """
    items = config.system.ballast
    if not items:
        return
    from ..model.composition import LEAD_DENSITY

    lo, hi = system_envelope(uvms, bodies, skip={b.name for b in items})
    reach = max(BALLAST_REACH * float(np.max(hi - lo)), BALLAST_MIN_REACH)
    model = uvms.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    for i, item in enumerate(items):
        centre = data.oMf[uvms.frame_id(item.name)].translation
        volume = item.mass / LEAD_DENSITY if item.volume is None else item.volume
        radius = (3.0 * volume / (4.0 * np.pi)) ** (1.0 / 3.0)
        outside = float(np.max(np.maximum(lo - (centre - radius), centre + radius - hi)))
        if outside <= reach:
            continue
        box = ", ".join(f"{axis} {a:.3g}..{b:.3g}" for axis, a, b in zip("xyz", lo, hi,
                                                                            strict=True))
        raise ConfigError(
            f"{label}: key 'system.ballast[{i}]': ballast '{item.name}' (a sphere of radius "
            f"{radius:.3g} m) at [{', '.join(f'{v:.4g}' for v in centre)}] m, NED body "
            f"frame, reaches {outside:.3g} m outside the system's envelope ({box} m: the "
            "box of its collision shapes and link origins at zero joint angles); expected "
            f"within {reach:.3g} m of it (the envelope's largest side, at least "
            f"{BALLAST_MIN_REACH:g} m). Check 'xyz' (in the frame of its 'link'), its "
            "volume and its units.")
