"""Trim a UVMS with ballast: lead, and syntactic foam as negative ballast (``compose --trim``).

Signs (NED, z down).  W is the weight in air of the whole trimmed system, B its buoyancy
rho g V; the *net buoyancy* is B - W, positive when the system would rise.  Real vehicles are
trimmed slightly positive (they surface when the power fails): the default target is
B - W = +0.5 % of W (:data:`DEFAULT_NET_BUOYANCY`).

What the trim zeroes is read from the System itself: g(q, R) of eq. 6
(:meth:`uvms_pin.sim.system.System.restoring_forces`, the generalized restoring force, on the
left of M zeta_dot + ... + g = tau) at the mission state, the vehicle level.  Its heave entry
is B - W, its roll and pitch entries the static moments about the body origin.  A ballast
item of mass m and volume V at p (body frame) adds a downward net force F = (m - rho V) g at
p: it changes g by (0, 0, -F, -p_y F, p_x F, 0) and the roll and pitch stiffness
dg_roll / dphi = dg_pitch / dtheta = sum_i z_i F_i = W z_G - B z_B by z_p F.  The
*metacentric heights* of a submerged body are these stiffnesses over W (GM_T, GM_L; both
equal BG = z_G - z_B when W = B): positive means the centre of gravity is below the centre
of buoyancy and the vehicle rights itself.

The items sit at 8 places in the vehicle's frame, the corners of its collision envelope
(the axis-aligned box of its collision shapes, :func:`uvms_pin.model.envelope.collision_extent`):
lead at the 4 bottom corners, foam at the 4 top ones, each a sphere inset so that it stays
inside the envelope.  A tenth of the envelope is taken as free for them
(:data:`FREE_FRACTION`, assumed: open-frame ROVs carry their lead and foam inside the
frame), an eighth of that per place.  The masses are the least total mass (a linear
programme) that meets: B - W = target, roll and pitch moments zero, GM_T and GM_L at least
:data:`MIN_METACENTRIC_HEIGHT`.  When no masses within the places' capacity meet them, the
trim is refused with the numbers (:class:`~uvms_pin.errors.ConfigError`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..model.composition import LEAD_DENSITY

#: [kg/m^3] syntactic foam of a ROV's buoyancy, rated to about 1000 m: Balmoral's composite
#: foams are 385-417 kg/m^3 at 915-1220 m; solid syntactics range 290-670 kg/m^3 with the
#: service depth (Christ & Wernli, The ROV Manual, 2nd ed., 2014, section 5.1.2.2). Assumed.
FOAM_DENSITY = 400.0
#: B - W as a fraction of W, the default target (+0.5 %: slightly positive, as ROVs are)
DEFAULT_NET_BUOYANCY = 0.005
#: the fraction of the vehicle's collision envelope free for ballast and foam (assumed)
FREE_FRACTION = 0.10
#: [m] the smallest metacentric height a trim accepts (assumed: half the BlueROV2 Heavy's
#: published BG of 1 cm, von Benzon et al. 2022)
MIN_METACENTRIC_HEIGHT = 0.005
#: [rad] the roll and pitch step of the stiffness differences
_ANGLE_STEP = 1.0e-3
#: [kg] items lighter than this are dropped
_MIN_MASS = 1.0e-6


@dataclass(frozen=True)
class Statics:
    """The restoring budget of a system at one state (the vehicle level).

    Attributes:
        weight_n, buoyancy_n: W = g sum m and B = rho g sum V [N].
        moments_nm: roll and pitch entries of g(q, R) [N m] (the static moments, body axes).
        stiffness_nm: dg_roll/dphi and dg_pitch/dtheta [N m/rad] (central differences).
        z_g, z_b: depth of the centre of gravity and of buoyancy below the body origin [m].
    """

    weight_n: float
    buoyancy_n: float
    moments_nm: tuple[float, float]
    stiffness_nm: tuple[float, float]
    z_g: float
    z_b: float

    @property
    def net_buoyancy_n(self) -> float:
        """B - W [N]: positive rises."""
        return self.buoyancy_n - self.weight_n

    @property
    def metacentric_heights_m(self) -> tuple[float, float]:
        """(GM_T, GM_L) = stiffness / W [m] (submerged: both are BG)."""
        return (self.stiffness_nm[0] / self.weight_n, self.stiffness_nm[1] / self.weight_n)


def statics(system, state) -> Statics:
    """W, B, the static roll and pitch moments and stiffnesses of ``system`` at ``state``
    (whose vehicle is level), from the System's own g(q, R) and its bodies.

    Raises:
        ConfigError: the state's vehicle is not level (roll and pitch 0).
    """
    import pinocchio as pin

    eta = state.eta
    if abs(eta[3]) > 1e-12 or abs(eta[4]) > 1e-12:
        raise ConfigError(f"trim: the mission state has roll {math.degrees(eta[3]):g} deg "
                          f"and pitch {math.degrees(eta[4]):g} deg; expected a level vehicle.")
    g_rest = system.restoring_forces(state)
    stiffness = []
    for axis in (3, 4):
        rates = []
        for sign in (1.0, -1.0):
            tilted = eta.copy()
            tilted[axis] += sign * _ANGLE_STEP
            rates.append(system.restoring_forces(system.state(tilted, state.q_pin[7:]))[axis])
        stiffness.append((rates[0] - rates[1]) / (2.0 * _ANGLE_STEP))
    grav = system.config.system.gravity
    model, hydro = system.model, system.hydro
    data = model.createData()
    com = pin.centerOfMass(model, data, state.q_pin)
    mass = float(sum(inertia.mass for inertia in model.inertias))
    pin.updateFramePlacements(model, data)
    volume = sum(body.volume for body in hydro.bodies)
    z_b = sum(body.volume * data.oMf[int(fid)].act(np.asarray(body.center_of_buoyancy))[2]
              for body, fid in zip(hydro.bodies, hydro.frame_ids, strict=True))
    origin_z = float(eta[2])
    return Statics(weight_n=mass * grav, buoyancy_n=hydro.rho * grav * volume,
                   moments_nm=(float(g_rest[3]), float(g_rest[4])),
                   stiffness_nm=(float(stiffness[0]), float(stiffness[1])),
                   z_g=float(com[2]) - origin_z,
                   z_b=(z_b / volume - origin_z) if volume > 0 else math.nan)


@dataclass(frozen=True)
class BallastItem:
    """One trim item: a sphere of lead or foam fixed to the vehicle's body frame.

    Attributes:
        name: its link name (``lead_fwd_stbd``).
        material: ``"lead"`` or ``"foam"``.
        mass: [kg] in air.
        volume: [m^3] displaced.
        xyz: [m] its centre, the vehicle's NED body frame.
        net_weight_n: (m - rho V) g [N], its weight in water (negative: it lifts).
    """

    name: str
    material: str
    mass: float
    volume: float
    xyz: tuple[float, float, float]
    net_weight_n: float

    def config(self) -> dict:
        """Its ``system.ballast`` entry (a lead item leaves ``volume`` to the loader's
        default, mass / 11340 kg/m^3)."""
        out: dict = {"name": self.name, "mass": self.mass, "xyz": list(self.xyz)}
        if self.material != "lead":
            out["volume"] = self.volume
        return out


@dataclass(frozen=True)
class Slot:
    """A place for one item: its centre (vehicle body frame), material and capacity."""

    name: str
    material: str
    density: float
    xyz: tuple[float, float, float]
    max_volume: float


def ballast_slots(lo: np.ndarray, hi: np.ndarray,
                  free_fraction: float = FREE_FRACTION) -> list[Slot]:
    """The 8 places of the module docstring in the envelope [lo, hi] (body frame, NED):
    lead at the bottom corners (largest z), foam at the top ones, centres inset by the
    radius of a full place's sphere and rounded to 1 mm towards the inside.

    Raises:
        ConfigError: an envelope of zero size.
    """
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    size = hi - lo
    if not np.all(size > 0):
        raise ConfigError(f"trim: the vehicle's collision envelope is {size.tolist()} m; "
                          "expected a box of positive size to place ballast in (give the "
                          "vehicle collision shapes).")
    max_volume = free_fraction * float(np.prod(size)) / 8.0
    radius = (3.0 * max_volume / (4.0 * math.pi)) ** (1.0 / 3.0)
    inset = np.minimum(radius, 0.5 * size)
    centre = 0.5 * (lo + hi)

    def inward(point: np.ndarray) -> tuple[float, float, float]:
        """``point`` to the mm, rounded towards the envelope's centre."""
        mm = np.where(point > centre, np.floor(point * 1e3), np.ceil(point * 1e3)) / 1e3
        return tuple(float(v) for v in mm)

    slots = []
    for material, density, z in (("lead", LEAD_DENSITY, hi[2] - inset[2]),
                                 ("foam", FOAM_DENSITY, lo[2] + inset[2])):
        for x, fore in ((hi[0] - inset[0], "fwd"), (lo[0] + inset[0], "aft")):
            for y, side in ((hi[1] - inset[1], "stbd"), (lo[1] + inset[1], "port")):
                slots.append(Slot(f"{material}_{fore}_{side}", material, density,
                                  inward(np.array([x, y, z])), max_volume))
    return slots


def _solve(c, A_eq, b_eq, A_ub, b_ub, bounds):
    from scipy.optimize import linprog

    return linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq, bounds=bounds,
                   method="highs")


def solve_ballast(start: Statics, slots: list[Slot], rho: float, gravity: float,
                  net_buoyancy: float = DEFAULT_NET_BUOYANCY,
                  min_gm: float = MIN_METACENTRIC_HEIGHT) -> list[BallastItem]:
    """The least total mass of ballast in ``slots`` that brings ``start`` to B - W =
    ``net_buoyancy`` W (W of the trimmed system), zero roll and pitch moments, and
    GM_T, GM_L >= ``min_gm`` (see the module docstring).

    Raises:
        ConfigError: no ballast within the places' capacity does it; the message gives
            what the trim needs (without the capacity) and what the places hold.
    """
    n = len(slots)
    p = np.array([s.xyz for s in slots])
    # per kg of each item: its net downward force (m - rho V) g and its added weight g
    force = np.array([gravity * (1.0 - rho / s.density) for s in slots])
    A_eq = np.vstack([
        gravity * net_buoyancy + force,        # B - W = f W:  -dF - f g dm = (B0 - W0) - f W0
        -p[:, 1] * force,                      # roll:  g0_roll - sum y F = 0
        p[:, 0] * force])                      # pitch: g0_pitch + sum x F = 0
    b_eq = np.array([start.net_buoyancy_n - net_buoyancy * start.weight_n,
                     -start.moments_nm[0], -start.moments_nm[1]])
    # stiffness: K0 + sum z F >= min_gm (W0 + g sum m), for roll and for pitch
    row = -(p[:, 2] * force - min_gm * gravity)
    A_ub = np.vstack([row, row])
    b_ub = np.array([k - min_gm * start.weight_n for k in start.stiffness_nm])
    cost = np.ones(n)
    bounded = [(0.0, s.max_volume * s.density) for s in slots]
    result = _solve(cost, A_eq, b_eq, A_ub, b_ub, bounded)
    if result.status != 0:
        raise ConfigError(_refusal(start, slots, rho, gravity, net_buoyancy, min_gm,
                                   _solve(cost, A_eq, b_eq, A_ub, b_ub, [(0.0, None)] * n)))
    items = []
    for slot, mass in zip(slots, result.x, strict=True):
        if mass > _MIN_MASS:
            mass = round(float(mass), 6)
            volume = mass / slot.density
            if slot.material != "lead":
                volume = float(f"{volume:.6g}")
            items.append(BallastItem(slot.name, slot.material, mass, volume, slot.xyz,
                                     (mass - rho * volume) * gravity))
    return items


def _refusal(start: Statics, slots: list[Slot], rho: float, gravity: float,
             net_buoyancy: float, min_gm: float, unbounded) -> str:
    """The message of an impossible trim: what it needs, what fits."""
    per_place = slots[0].max_volume
    lead_cap = sum(s.max_volume * s.density for s in slots if s.material == "lead")
    foam_cap = sum(s.max_volume for s in slots if s.material == "foam")
    lift = foam_cap * (rho - FOAM_DENSITY) * gravity
    have = (f"the vehicle's frame holds {len(slots)} items of at most {1e3 * per_place:.3g} L "
            f"({FREE_FRACTION:.0%} of its collision envelope): up to {lead_cap:.3g} kg of "
            f"lead and {1e3 * foam_cap:.3g} L of foam ({lift:.4g} N of lift)")
    state = (f"untrimmed system: W = {start.weight_n:.5g} N, B = {start.buoyancy_n:.5g} N, "
             f"B - W = {start.net_buoyancy_n:+.5g} N (target {100 * net_buoyancy:+.3g} % of "
             f"W), roll and pitch moments {start.moments_nm[0]:+.4g} and "
             f"{start.moments_nm[1]:+.4g} N m, GM_T {start.metacentric_heights_m[0]:+.4g} m, "
             f"GM_L {start.metacentric_heights_m[1]:+.4g} m (at least {min_gm:g} m)")
    if unbounded.status == 0:
        masses = unbounded.x
        lead = sum(m for m, s in zip(masses, slots, strict=True) if s.material == "lead")
        foam = sum(m / s.density for m, s in zip(masses, slots, strict=True)
                   if s.material == "foam")
        biggest = max(m / s.density for m, s in zip(masses, slots, strict=True))
        need = (f"the trim needs {lead:.4g} kg of lead ({1e3 * lead / LEAD_DENSITY:.3g} L) and "
                f"{1e3 * foam:.4g} L of foam, up to {1e3 * biggest:.3g} L in one place")
    else:
        need = "no ballast on the vehicle's frame can balance these moments"
    return (f"trim: more ballast than fits: {need}, but {have}. The {state}. Give the models "
            "their real masses and volumes (system.hydrodynamics.links), mount the arm "
            "elsewhere (--mount-xyz), or trim by hand (system.ballast).")


@dataclass(frozen=True)
class Budget:
    """The trim's budget, printed by ``uvms-pin compose --trim``."""

    before: Statics
    after: Statics
    items: tuple[BallastItem, ...]
    target_fraction: float

    def lines(self) -> list[str]:
        """One line per quantity: W, B, B - W, each item, GM_T, GM_L, BG, moments."""
        a, b = self.after, self.before
        gm_t, gm_l = a.metacentric_heights_m
        out = [f"untrimmed: W = {b.weight_n:.5g} N, B = {b.buoyancy_n:.5g} N, "
               f"B - W = {b.net_buoyancy_n:+.5g} N, roll / pitch moments "
               f"{b.moments_nm[0]:+.4g} / {b.moments_nm[1]:+.4g} N m, GM_T / GM_L "
               f"{100 * b.metacentric_heights_m[0]:+.3g} / "
               f"{100 * b.metacentric_heights_m[1]:+.3g} cm"]
        if self.items:
            out.append("ballast (body frame, NED):")
        for item in self.items:
            material = ("lead (11340 kg/m^3)" if item.material == "lead" else
                        f"syntactic foam ({FOAM_DENSITY:g} kg/m^3)")
            out.append(f"  {item.name}: {item.mass:.4g} kg of {material}, "
                       f"{1e3 * item.volume:.4g} L at {list(item.xyz)} m, "
                       f"{item.net_weight_n:+.4g} N in water")
        out += [f"trimmed: W = {a.weight_n:.5g} N, B = {a.buoyancy_n:.5g} N, B - W = "
                f"{a.net_buoyancy_n:+.4g} N = {100 * a.net_buoyancy_n / a.weight_n:+.3f} % of W "
                f"(target {100 * self.target_fraction:+.3g} %)",
                f"  static moments at the mission pose: roll {a.moments_nm[0]:+.2e} N m, "
                f"pitch {a.moments_nm[1]:+.2e} N m",
                f"  metacentric heights: GM_T = {100 * gm_t:.3g} cm, GM_L = "
                f"{100 * gm_l:.3g} cm; BG = z_G - z_B = {100 * (a.z_g - a.z_b):.3g} cm "
                f"({'G below B' if a.z_g > a.z_b else 'G above B: unstable'})"]
        return out


__all__ = ["DEFAULT_NET_BUOYANCY", "FOAM_DENSITY", "FREE_FRACTION", "MIN_METACENTRIC_HEIGHT",
           "BallastItem", "Budget", "Slot", "Statics", "ballast_slots", "solve_ballast",
           "statics"]
