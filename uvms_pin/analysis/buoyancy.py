"""Links whose buoyancy is far above their weight: warned about before a run (foam or a
volume in the wrong units)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..config import config_label

if TYPE_CHECKING:
    from ..sim.system import System


#: estimated buoyancy over weight above which a link is warned about (mean density below
#: half the water's, ~500 kg/m^3)
BUOYANCY_RATIO = 2.0
#: a massless link's buoyancy below this fraction of the system's weight is not warned
#: about (a URDF's placeholder box of 1 cm^3)
NEGLIGIBLE = 1e-3


class BuoyancyWarning(UserWarning):
    """A link's estimated buoyancy is implausible: over twice its weight, or no mass."""


def check_buoyancy(system: System) -> list[str]:
    """Messages for links whose estimated buoyancy exceeds BUOYANCY_RATIO times their
    weight (mean density below rho / 2), or that displace water with no mass (unless
    negligibly: under NEGLIGIBLE times the system's weight).

    A link whose volume the config gives (``system.hydrodynamics.links.<link>.volume``),
    and ballast (foam is light on purpose), is not judged on its density.
    """
    from ..sim.hydro_assembly import link_masses

    cfg = system.config.system
    rho, g = system.hydro.rho, cfg.gravity
    masses = link_masses(system.uvms)
    ballast = {b.name for b in cfg.ballast}
    label = config_label(system.config)
    total_weight = sum(masses.values()) * g
    out = []
    for body in system.hydro.bodies:
        if body.volume <= 0.0 or body.link in ballast:
            continue
        entry = cfg.hydrodynamics.links.get(body.link)
        given = entry is not None and (entry.volume is not None or (
            entry.fossen is not None and entry.fossen.volume is not None))
        mass = masses.get(body.link, 0.0)
        buoyancy = rho * g * body.volume
        key = f"system.hydrodynamics.links.{body.link}.volume"
        if mass <= 0.0:
            if buoyancy < NEGLIGIBLE * total_weight:
                continue
            out.append(f"{label}: link '{body.link}' has no mass but displaces "
                       f"{body.volume:.3g} m^3 ({buoyancy:.1f} N of buoyancy, "
                       f"{'given' if given else body.source}): give it its mass in the URDF, "
                       f"or its displaced volume with '{key}' (0 for none)")
        elif not given and buoyancy > BUOYANCY_RATIO * mass * g:
            out.append(f"{label}: link '{body.link}': {mass:.3g} kg in "
                       f"{body.volume:.3g} m^3 ({body.source}) is {mass / body.volume:.0f} "
                       f"kg/m^3, a buoyancy of {buoyancy:.1f} N against a weight of "
                       f"{mass * g:.1f} N ({buoyancy / (mass * g):.1f} times): the collision "
                       f"shapes overstate its volume or the URDF understates its mass; give "
                       f"its displaced volume with '{key}'")
    return out
