"""Bad input, round two (issue 24): the free surface, ballast, collision shapes, a vehicle
with no mass or no hydrodynamic body, armature.  Each case has a variant beside it.

``ROWS`` (refused configs) and ``API_ROWS`` run as the first table's rows do;
``WARN_ROWS`` are configs that load, check and run, with a warning naming the culprit
(tests/bad_input/test_bad_input_model2.py runs them through the API and ``uvms-pin check``).
URDF faults point ``system.vehicle.urdf`` at a small file in tests/fixtures/.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import uvms_pin
from uvms_pin.errors import ConfigError, ModelError

from .rows import DELETE, ApiRow, ConfigRow

FIXTURES = Path(__file__).resolve().parent.parent / "fixtures"
ROV = "bluerov2_heavy.yaml"
ALPHA = "bluerov2_alpha5_push.yaml"
RELEASE = "paper_release.yaml"


@dataclass(frozen=True)
class WarnRow:
    """A config that loads, checks and starts, with a warning (of ``category``) whose
    message holds ``culprit`` and the row id (the config's name)."""

    id: str
    patch: Mapping[str, Any]
    culprit: str
    base: str = ROV
    category: type[Warning] = UserWarning


def _urdf(name: str) -> dict:
    return {"system.vehicle.urdf": str(FIXTURES / name)}


def _ballast(*items: dict) -> dict:
    return {"system.ballast": list(items)}


def _surface(**more) -> dict:
    return {"system.hydrodynamics.free_surface": True, **more}


ROWS: list[ConfigRow] = [
    # --- 2. a buoyant item is a mass with a volume larger than mass / rho
    ConfigRow("ballast_foam_of_zero_mass", _ballast({"name": "foam", "mass": 0.0,
                                                     "volume": 0.01}),
              ConfigError, "a positive mass with a volume larger than mass / rho", base=ROV),
    ConfigRow("ballast_foam_of_negative_mass_paper",
              _ballast({"name": "foam", "mass": -1.0, "volume": 0.01, "link": "vehicle"}),
              ConfigError, "a positive mass with a volume larger than mass / rho"),
    # --- 5. ballast: a physical mass, names no frame has, a place on the vehicle
    ConfigRow("ballast_mass_1e12", _ballast({"name": "lead", "mass": 1e12}), ConfigError,
              "key 'system.ballast[0].mass' is 1e+12 kg, more than 10 times the system's own "
              "mass (13.5 kg", base=ROV),
    ConfigRow("ballast_mass_ten_times_the_paper_uvms",
              _ballast({"name": "lead", "mass": 20000.0}), ConfigError,
              "more than 10 times the system's own mass (1110 kg"),
    ConfigRow("ballast_named_vehicle_mount", _ballast({"name": "vehicle_mount", "mass": 1.0}),
              ConfigError, "'vehicle_mount', would take the name of a joint", base=ROV),
    ConfigRow("ballast_named_arm_mount", _ballast({"name": "arm_mount", "mass": 1.0}),
              ConfigError, "'arm_mount', would take the name of a joint", base=ALPHA),
    ConfigRow("ballast_named_root_joint", _ballast({"name": "root_joint", "mass": 1.0}),
              ConfigError, "the free-flyer joint that Pinocchio adds", base=ROV),
    ConfigRow("ballast_named_like_a_joint_of_the_urdf",
              _ballast({"name": "joint1", "mass": 1.0}), ConfigError,
              "'joint1', would take the name of a joint"),
    ConfigRow("ballast_a_beside_a_mount",
              _ballast({"name": "a", "mass": 1.0}, {"name": "a_mount", "mass": 1.0}),
              ConfigError, "key 'system.ballast[1].name' is 'a_mount': its link, 'a_mount', "
              "would take the name of the joint that fixes ballast 'a'", base=ROV),
    ConfigRow("ballast_a_mount_beside_a",
              _ballast({"name": "a_mount", "mass": 1.0}, {"name": "a", "mass": 1.0}),
              ConfigError, "key 'system.ballast[1].name' is 'a': the joint that fixes it, "
              "'a_mount', would take the name of the link of ballast 'a_mount'", base=ROV),
    ConfigRow("ballast_50_m_forward", _ballast({"name": "lead", "mass": 1.0,
                                                "xyz": [50.0, 0.0, 0.0]}),
              ConfigError, "reaches 49.8 m outside the system's envelope (x -0.229..0.229",
              base=ROV),
    ConfigRow("ballast_lead_30_m_below_with_the_free_surface",
              {**_surface(), **_ballast({"name": "lead", "mass": 5.0,
                                         "xyz": [0.0, 0.0, 30.0]})},
              ConfigError, "key 'system.ballast[0]': ballast 'lead'", base=ROV),
    ConfigRow("ballast_foam_of_1000_m3", _ballast({"name": "foam", "mass": 10.0,
                                                   "volume": 1000.0}),
              ConfigError, "(a sphere of radius 6.2 m)", base=ROV),
    ConfigRow("ballast_20_m_from_an_arm_link",
              _ballast({"name": "lead", "mass": 0.5, "link": "alpha_m1_link",
                        "xyz": [0.0, 0.0, 20.0]}),
              ConfigError, "outside the system's envelope", base=ALPHA),
    # --- 6. collision meshes (each a copy of urdf/uvms_paper.urdf with link1's mesh)
    ConfigRow("mesh_without_filename", _urdf("bad_mesh_no_filename.urdf"), ModelError,
              "link 'link1' collision mesh has no filename"),
    ConfigRow("visual_mesh_with_an_empty_filename", _urdf("bad_mesh_visual_no_filename.urdf"),
              ModelError, "link 'link1' visual mesh has no filename"),
    ConfigRow("mesh_scale_not_numbers", _urdf("bad_mesh_scale_abc.urdf"), ModelError,
              "collision mesh scale: cannot read numbers from 'a b c'"),
    ConfigRow("mesh_scale_infinite", _urdf("bad_mesh_scale_inf.urdf"), ModelError,
              "collision mesh scale is 'inf 1 1'; expected three finite non-zero"),
    ConfigRow("mesh_scale_zero", _urdf("bad_mesh_scale_zero.urdf"), ModelError,
              "collision mesh scale is '0 0 0'; expected three finite non-zero"),
    ConfigRow("mesh_scale_one_factor_zero", _urdf("bad_mesh_scale_one_zero.urdf"), ModelError,
              "collision mesh scale is '1 0 1'"),
    ConfigRow("mesh_scale_two_numbers", _urdf("bad_mesh_scale_two.urdf"), ModelError,
              "collision mesh scale: expected 3 numbers, got '1 1'"),
    ConfigRow("mesh_scale_four_numbers", _urdf("bad_mesh_scale_four.urdf"), ModelError,
              "expected 3 numbers, got '1 1 1 1'"),
    ConfigRow("mesh_of_one_triangle", _urdf("bad_mesh_one_triangle.urdf"), ModelError,
              "one_triangle.stl has 1 triangle and no volume"),
    ConfigRow("mesh_flat", _urdf("bad_mesh_flat.urdf"), ModelError,
              "flat_square.stl has 2 triangles and no volume"),
    ConfigRow("mesh_empty_file", _urdf("bad_mesh_empty.urdf"), ModelError,
              "empty.stl has 0 triangles and no volume"),
    ConfigRow("mesh_binary_stl_of_no_triangle", _urdf("bad_mesh_empty_binary.urdf"),
              ModelError, "empty_binary.stl has 0 triangles and no volume"),
    # --- 7. a vehicle of zero mass
    ConfigRow("vehicle_of_zero_mass_with_a_massive_arm", _urdf("bad_vehicle_massless.urdf"),
              ModelError, "the vehicle has no mass: the links fixed to its root link "
              "'vehicle' (vehicle) carry 0 kg"),
    ConfigRow("vehicle_without_inertial", _urdf("bad_vehicle_no_inertial.urdf"), ModelError,
              "the vehicle has no mass", base=ROV),
    # --- 8. a vehicle-level armature naming an arm joint
    ConfigRow("armature_of_an_arm_joint_under_the_vehicle",
              {"system.vehicle.armature": {"alpha_axis_e": 0.07}}, ConfigError,
              "key 'system.vehicle.armature.alpha_axis_e': no movable joint of that name in "
              "the vehicle; expected one of []. 'alpha_axis_e' is a joint of the arm: set it "
              "under 'system.arm.armature.axis_e'", base=ALPHA),
    ConfigRow("armature_of_an_arm_joint_under_the_vehicle_unprefixed",
              {"system.vehicle.armature": {"axis_d": 0.07}}, ConfigError,
              "set it under 'system.arm.armature.axis_d'", base=ALPHA),
]


WARN_ROWS: list[WarnRow] = [
    # --- 1. a free-surface box far larger than the volume
    WarnRow("surface_box_of_100_m_around_50_litres",
            {**_urdf("vehicle_box_100m.urdf"), **_surface(),
             "system.hydrodynamics.links.vehicle.volume": 0.05,
             "initial_state.position": [0.0, 0.0, 1.0]},
            "2e+07 times its displaced volume 0.05 m^3"),
    WarnRow("surface_box_20_times_the_paper_vehicle",
            {**_surface(), "system.hydrodynamics.links": {"vehicle": {"volume": 0.05}}},
            "link 'vehicle': its free-surface box, 2 x 1 x 0.5 m", base=RELEASE),
    # --- 4. ... or far smaller: the buoyancy switches within a step (chatter)
    WarnRow("surface_box_of_0_1_mm_around_30_litres",
            {**_urdf("vehicle_box_tiny.urdf"), **_surface(),
             "system.hydrodynamics.links.vehicle.volume": 0.03},
            "so it chatters at the surface"),
    WarnRow("surface_box_a_third_of_the_paper_vehicle",
            {**_surface(), "system.hydrodynamics.links": {"vehicle": {"volume": 3.0}}},
            "0.333 times its displaced volume 3 m^3", base=RELEASE),
    # --- 4. a start in the air
    WarnRow("start_in_the_air_with_the_free_surface",
            {**_surface(), "initial_state.position": [0.0, 0.0, -1.0]},
            "the vehicle starts out of the water (fully above the sea surface z = 0, NED) at "
            "z = -1.000 m; it has no buoyancy"),
    WarnRow("start_in_the_air_without_the_free_surface",
            {"initial_state.position": [0.0, 0.0, -5.0]},
            "starts out of the water (fully above the sea surface z = 0, NED) at z = -5.000 m; "
            "system.hydrodynamics.free_surface is off", base=RELEASE),
    # --- 6. a link with mass and no collision shape vanishes from the body table
    WarnRow("link_with_mass_and_no_collision", _urdf("paper_link2_no_collision.urdf"),
            "link 'link2' has a mass of 30 kg but no <collision> shape", base=RELEASE),
    WarnRow("vehicle_with_mass_and_no_collision", _urdf("paper_vehicle_no_collision.urdf"),
            "link 'vehicle' has a mass of 1020 kg but no <collision> shape", base=RELEASE),
    # --- 3. no body displaces water: it runs, as in a vacuum, with a warning
    WarnRow("no_hydrodynamic_body_no_collision_estimated",
            {**_urdf("vehicle_no_collision.urdf"),
             "system.hydrodynamics.estimate_missing": True,
             "system.hydrodynamics.links": DELETE},
            "no body displaces water (no link has a collision shape"),
    WarnRow("no_hydrodynamic_body_estimate_missing_false",
            {"system.hydrodynamics.links": DELETE},
            "no body displaces water ('system.hydrodynamics.estimate_missing' is false"),
]


def _write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text)
    return path


def _remove_unknown_ballast(tmp: Path):
    parent = _write(tmp, "parent.yaml", "extends: bluerov2_heavy\nname: parent\nsystem:\n"
                    "  ballast: [{name: lead, mass: 2.0, xyz: [0, 0, 0.1]}]\n")
    child = _write(tmp, "child.yaml", f"extends: {parent.name}\nname: child\nsystem:\n"
                   "  ballast: [{name: leed, remove: true}]\n")
    return uvms_pin.load_config(child)


def _remove_unknown_contact(tmp: Path):
    child = _write(tmp, "child.yaml", "extends: paper_scheme2\nname: child\nsystem:\n"
                   "  contacts: [{name: walll, remove: true}]\n")
    return uvms_pin.load_config(child)


API_ROWS: list[ApiRow] = [
    # --- 5. a child's ballast (and contacts) merge by name; `remove` must name an item
    ApiRow("extends_removes_a_ballast_item_the_base_lacks", _remove_unknown_ballast,
           ConfigError, "{name: leed, remove: true} names no item of the base config's list "
           "['lead']"),
    ApiRow("extends_removes_a_contact_the_base_lacks", _remove_unknown_contact, ConfigError,
           "key 'system.contacts': {name: walll, remove: true} names no item"),
]
