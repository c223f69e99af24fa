"""The models checked against their sources: one row per check, written to docs/validation.md.

``python -m uvms_pin.validation`` runs every check and writes the page; ``--check``
compares it with the page on disk instead (tests/validation/test_validation.py does both).
Each :class:`Check` holds the quantity, its published value and source, what this toolkit
computes, and the tolerance: the source's own precision where it gives one, else what the
comparison can hold (written beside the row).  A row that misses its tolerance makes the
command exit 1.

The simulated rows run the shipped configs and short scenarios (about 20 s in all).
"""

from __future__ import annotations

import argparse
import copy
import math
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: the page this module writes
PAGE = Path("docs") / "validation.md"


@dataclass(frozen=True)
class Check:
    """One model check: ``model`` against ``published`` within ``tolerance`` (relative, or
    absolute in ``unit`` when ``absolute``)."""

    area: str
    quantity: str
    published: float
    source: str
    model: float
    tolerance: float
    unit: str
    absolute: bool = False

    @property
    def error(self) -> float:
        """|model - published|, relative to |published| unless absolute."""
        diff = abs(self.model - self.published)
        return diff if self.absolute else diff / abs(self.published)

    @property
    def passed(self) -> bool:
        return bool(self.error <= self.tolerance)

    def row(self) -> str:
        err = (f"{self.error:.3g} {self.unit}" if self.absolute
               else f"{100 * self.error:.2f} %")
        tol = (f"{self.tolerance:g} {self.unit}" if self.absolute
               else f"{100 * self.tolerance:g} %")
        return (f"| {self.quantity} | {self.published:.4g} {self.unit} | {self.source} | "
                f"{self.model:.4g} {self.unit} | {err} | {tol} | "
                f"{'yes' if self.passed else '**no**'} |")


# ----------------------------------------------------------------------------- BlueROV2

BENZON = "von Benzon et al. (2022)"


def _bluerov2_raw() -> dict:
    from .config.shipped import configs_dir
    from .loading.config_loader import load_config

    return copy.deepcopy(dict(load_config(configs_dir() / "bluerov2_heavy.yaml").raw))


def _load(raw: dict):
    import warnings

    from .config.shipped import configs_dir
    from .loading.config_loader import load_config
    from .loading.system_loader import load_system

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return load_system(load_config(raw, base_dir=configs_dir()))


class _AxisPush:
    """A controller: a fixed body force on one axis (0 surge, 1 sway, 2 heave), a PD on
    the attitude and damping on the other translations, so that the vehicle stays level
    while it runs to its terminal speed (open loop it pitches or rolls over)."""

    def __init__(self, axis: int, force: float) -> None:
        self.axis, self.force = axis, force

    def reset(self, state, period) -> None:
        self.z_ref = float(state.q_pin[2])

    def __call__(self, m) -> np.ndarray:
        from .physics import kinematics as kin

        eta = kin.pin_q_to_paper(m.q_pin)[0]
        u, v, w, p, q, r = m.v[:6]
        out = np.array([-50.0 * u, -50.0 * v, -200.0 * (eta[2] - self.z_ref) - 100.0 * w,
                        -40.0 * eta[3] - 10.0 * p, -40.0 * eta[4] - 10.0 * q,
                        -20.0 * eta[5] - 10.0 * r])
        out[self.axis] = self.force
        return out


def bluerov2_checks() -> list[Check]:
    """Table 4's maximum speeds with the paper's own thruster model (benzon2022 on all
    eight, pushed on one axis at 99.9 % of capacity), and the roll period of Table A1."""
    from .physics.benzon2022 import BENZON2022_TABLE4_SPEEDS, Benzon2022
    from .runner import simulate
    from .sim.measurement import Controller
    from .sim.simulator import Simulator

    class Push(_AxisPush, Controller):
        """:class:`_AxisPush` as a Simulator controller."""

    raw = _bluerov2_raw()
    raw.pop("open_loop", None)
    raw["initial_state"]["attitude_deg"] = [0.0, 0.0, 0.0]
    for t in raw["system"]["actuators"]["thrusters"]:
        t.pop("voltage", None)
        t.update(model="benzon2022", time_constant=0.0)
    system = _load(raw)
    peak = Benzon2022().max_forward()
    out = []
    for axis, name, total in ((0, "surge", 4 * peak / math.sqrt(2)),
                              (1, "sway", 4 * peak / math.sqrt(2)), (2, "heave", 4 * peak)):
        result = simulate(system, Push(axis, 0.999 * total), duration=10.0)
        speed = float(result.nu[result.t >= 7.0, axis].mean())
        out.append(Check("BlueROV2 Heavy", f"maximum {name} speed, benzon2022 thrusters",
                         BENZON2022_TABLE4_SPEEDS[name], f"{BENZON}, Table 4", speed,
                         0.03, "m/s"))
    # roll: J phi'' + B BG phi = 0 linearised, J = I_xx + K_pdot (Table A1)
    from .config import SimulationConfig

    shipped = _load(_bluerov2_raw())
    hydro = shipped.config.system.hydrodynamics.links["vehicle"]
    rho, g = shipped.config.system.hydrodynamics.fluid_density, shipped.config.system.gravity
    inertia = shipped.model.inertias[1].inertia[0, 0]
    J = inertia + hydro.added_mass[3]
    period = 2 * math.pi * math.sqrt(J / (rho * g * hydro.volume
                                          * -hydro.center_of_buoyancy[2]))
    sim = Simulator(shipped, config=SimulationConfig(dt=0.005, duration=15.0,
                                                      record_rate_hz=200.0))
    res = sim.run(shipped.state([0, 0, 2.0, math.radians(2.0), 0, 0]))
    phi, t = res.eta[:, 3], res.t
    z = np.flatnonzero(np.sign(phi[1:]) != np.sign(phi[:-1]))
    crossings = t[z] - phi[z] * (t[1] - t[0]) / (phi[z + 1] - phi[z])
    measured = float(np.mean(crossings[2:] - crossings[:-2]))
    out.append(Check("BlueROV2 Heavy", "roll period, free decay from 2 deg", period,
                     f"{BENZON}, Table A1: 2 pi sqrt((I_x + K_pdot) / (rho g V BG))",
                     measured, 0.03, "s"))
    return out


# ----------------------------------------------------------------------------- T200

def t200_checks() -> list[Check]:
    """The table's limits at 12, 16 and 20 V against the model's, and the inverse."""
    from .physics.t200 import T200, t200_table

    table = t200_table()
    out = []
    source = "Blue Robotics, T200 Public Performance Data (2019-09)"
    for volts in (12.0, 16.0, 20.0):
        model = T200(volts)
        for pwm, label in ((1900.0, "forward"), (1100.0, "reverse")):
            published = float(abs(table.thrust(pwm, volts)))
            back = float(abs(model.thrust(model.thrust_to_command(
                model.thrust(pwm)))))
            out.append(Check("T200", f"{label} thrust at {pwm:g} us, {volts:g} V, through "
                             "thrust_to_command", published, source, back, 1e-9, "N"))
    return out


# ----------------------------------------------------------------------------- Alpha 5

#: Reach Robotics, "Reach Alpha MKII, Kinematic and Dynamic Properties", V7 (August 2022),
#: Table 2-3: mass [kg] and displaced volume [L] of links 0-4 (4 with the closed jaws)
REACH_V7 = {"masses": (0.234, 0.161, 0.380, 0.142, 0.355),
            "volumes": (0.157, 0.032, 0.218, 0.032, 0.134)}
REACH_SOURCE = "Reach Robotics, Alpha MKII Kinematic and Dynamic Properties V7 (2022)"
#: our links of Reach's links 0-4 (urdf/README.md, the Alpha 5's frame table)
REACH_LINKS = ("m3_inline_link", "m2_1_1_link", "m2_joint_link", "m2_1_2_link", "m1_link")


def alpha5_checks() -> list[Check]:
    """The Alpha 5's mass in air and displaced volume in the shipped hover config."""
    from .config.shipped import configs_dir
    from .loading.system_loader import load_system
    from .sim.hydro_assembly import link_masses

    system = load_system(configs_dir() / "bluerov2_alpha5_hover.yaml")
    masses = link_masses(system.uvms)
    volumes = {b.link: b.volume for b in system.hydro.bodies}
    out = []
    for i, link in enumerate(REACH_LINKS):
        name = f"alpha_{link}"
        out.append(Check("Reach Alpha 5", f"link {i} ({link}) mass", REACH_V7["masses"][i],
                         REACH_SOURCE, masses[name], 0.005, "kg"))
        out.append(Check("Reach Alpha 5", f"link {i} ({link}) displaced volume",
                         REACH_V7["volumes"][i], REACH_SOURCE, 1e3 * volumes[name], 0.005,
                         "L"))
    mass = sum(m for name, m in masses.items() if name.startswith("alpha_"))
    volume = sum(v for name, v in volumes.items() if name.startswith("alpha_"))
    out += [
        Check("Reach Alpha 5", "mass in air (links 0-4 and jaws)", sum(REACH_V7["masses"]),
              REACH_SOURCE, mass, 0.005, "kg"),
        Check("Reach Alpha 5", "displaced volume", sum(REACH_V7["volumes"]), REACH_SOURCE,
              1e3 * volume, 0.01, "L"),
    ]
    return out


# ----------------------------------------------------------------------------- free surface

_BOX_URDF = """<?xml version="1.0"?>
<robot name="box">
  <link name="box">
    <inertial><origin xyz="0 0 0.1"/><mass value="{mass}"/>
      <inertia ixx="20" ixy="0" ixz="0" iyy="20" iyz="0" izz="25"/></inertial>
    <collision><geometry><box size="1 1 0.5"/></geometry></collision>
  </link>
</robot>
"""


def free_surface_checks() -> list[Check]:
    """A 1 x 1 x 0.5 m box of mass 0.6 rho V floats with its bottom 0.3 m deep
    (Archimedes, with the bounding-box fraction of docs/physics.md)."""
    from .config import SimulationConfig
    from .loading.system_loader import load_system
    from .sim.simulator import Simulator

    rho, volume, fraction = 1025.0, 0.25, 0.6
    with tempfile.TemporaryDirectory() as folder:
        urdf = Path(folder) / "box.urdf"
        urdf.write_text(_BOX_URDF.format(mass=rho * volume * fraction))
        system = load_system({"name": "floating_box", "system": {
            "vehicle": {"urdf": str(urdf)}, "end_effector": "box",
            "hydrodynamics": {"estimate_missing": False, "free_surface": True, "links": {
                "box": {"volume": volume, "center_of_buoyancy": [0, 0, 0],
                        "added_mass": [100, 100, 150, 10, 10, 10],
                        "linear_damping": [800] * 6, "quadratic_damping": [200] * 6}}}}})
        result = Simulator(system, config=SimulationConfig(dt=1e-3, duration=40.0)).run(
            system.state(np.array([0, 0, 2.0, 0, 0, 0])))
    draft = float(result.eta[-1, 2]) + 0.25            # the bottom, 0.25 m below the centre
    return [Check("free surface", "draft of a box floating at 0.6 of its volume",
                  fraction * 0.5, "Archimedes: rho g V f = m g", draft, 1e-3, "m",
                  absolute=True)]


# ----------------------------------------------------------------------------- Fossen terms

def fossen_checks() -> list[Check]:
    """g(eta) of the BlueROV2 at a 10 deg roll (Fossen 2011, eq. 4.6): its roll moment
    -(z_G W - z_B B) cos(theta) sin(phi), with the CG at the origin: z_B B sin(phi)."""
    system = _load(_bluerov2_raw())
    hydro = system.config.system.hydrodynamics
    link = hydro.links["vehicle"]
    phi = math.radians(10.0)
    g = system.restoring_forces(system.state([0, 0, 2.0, phi, 0, 0]))
    B = hydro.fluid_density * system.config.system.gravity * link.volume
    z_b = link.center_of_buoyancy[2]
    return [Check("Fossen terms", "roll restoring moment g_K at phi = 10 deg",
                  -z_b * B * math.sin(phi), "Fossen (2011), eq. 4.6", float(g[3]), 1e-9,
                  "N m")]


# ----------------------------------------------------------------------------- case study

def case_study_checks() -> list[Check]:
    """The paper's two runs: the force reached, the wall's force gone, the roll range."""
    from .config.shipped import configs_dir
    from .runner import build_simulator

    out = []
    paper = "Antonelli et al. (2002), Section 4"
    for name, figs in (("paper_scheme1", "Figs 5-6"), ("paper_scheme2", "Figs 7-9")):
        result = build_simulator(configs_dir() / f"{name}.yaml").run()
        steady = result.t >= result.t[-1] - 2.0
        f = result.f_contact[steady].mean(axis=0)
        out.append(Check("case study", f"{name}: steady contact force f_z", 200.0,
                         f"{paper}, {figs}", float(f[2]), 0.01, "N"))
        wall = " (the unplanned wall's)" if name == "paper_scheme2" else ""
        out.append(Check("case study", f"{name}: steady f_x{wall}", 0.0,
                         f"{paper}, {figs}", float(f[0]), 0.5, "N", absolute=True))
        late = result.t >= 5.0
        roll = float(np.degrees(np.abs(result.eta[late, 3])).max())
        out.append(Check("case study", f"{name}: largest |roll| from 5 s (the +-10 deg "
                         "range of the secondary task)", 0.0, f"{paper}, {figs}", roll,
                         10.0, "deg", absolute=True))
    return out


#: every family of checks, in page order
CHECKS: tuple[Callable[[], list[Check]], ...] = (
    bluerov2_checks, t200_checks, alpha5_checks, free_surface_checks, fossen_checks,
    case_study_checks)


def run_checks() -> list[Check]:
    """Every check, in page order."""
    return [c for family in CHECKS for c in family()]


def render(checks: list[Check]) -> str:
    """The markdown page."""
    lines = ["# Validation: the models against their sources", "",
             "Generated by `python -m uvms_pin.validation` (do not edit by hand); "
             "`tests/validation/test_validation.py` regenerates it and fails on a missed row or "
             "a page that differs. Tolerances: relative unless a unit is given.", ""]
    area = None
    for c in checks:
        if c.area != area:
            area = c.area
            lines += ["", f"## {area}", "",
                      "| quantity | source value | source | this model | error | "
                      "tolerance | within |", "| --- | --- | --- | --- | --- | --- | --- |"]
        lines.append(c.row())
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Write docs/validation.md (or, with ``--check``, compare with it); exit 1 when a
    check misses its tolerance or (``--check``) the page differs."""
    parser = argparse.ArgumentParser(prog="python -m uvms_pin.validation")
    parser.add_argument("--out", default=str(PAGE), help="the page to write")
    parser.add_argument("--check", action="store_true",
                        help="compare with the page instead of writing it")
    args = parser.parse_args(argv)
    checks = run_checks()
    text = render(checks)
    failed = [c for c in checks if not c.passed]
    path = Path(args.out)
    if args.check:
        if not path.is_file() or path.read_text() != text:
            print(f"{path} differs from what the checks give; run python -m "
                  "uvms_pin.validation", file=sys.stderr)
            return 1
    else:
        from .sim.results import write_atomic_text

        write_atomic_text(path, text)
        print(f"wrote {path}")
    for c in failed:
        print(f"missed: {c.quantity}: {c.model:.4g} against {c.published:.4g} {c.unit}",
              file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
