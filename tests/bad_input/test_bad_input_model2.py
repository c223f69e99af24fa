"""Bad input, round two (issue 24): tests/bad_input/rows_model2.py's error rows run in
tests/bad_input/test_bad_input.py's table; here its warning rows (through the API, then one
``uvms-pin check`` over all), and the behaviour behind each rule: a system with no hydrodynamic
body runs (free fall), a ballast item's volume always counts, the out-of-water warning
comes at the physics step it happens, a child config's ballast merges by name."""

from __future__ import annotations

import copy
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

import uvms_pin
from uvms_pin.config import ExtendsWarning, SimulationConfig
from uvms_pin.model.hydro_params import HydroWarning
from uvms_pin.physics.free_surface import ENVELOPE_RATIO_MAX, ENVELOPE_RATIO_MIN, FreeSurface
from uvms_pin.runner import build_simulator
from uvms_pin.sim.simulator import Simulator

from ..conftest import CONFIGS
from . import rows_model2
from .rows import ConfigRow
from .test_bad_input import _write_config

ROWS = rows_model2.ROWS
WARN_ROWS = rows_model2.WARN_ROWS
API_ROWS = rows_model2.API_ROWS


def _cli(*argv: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "uvms_pin.cli", *argv], cwd=cwd,
                          capture_output=True, text=True, timeout=600, check=False)


def test_ids_are_unique_and_every_case_has_a_variant():
    ids = [r.id for r in (*ROWS, *WARN_ROWS, *API_ROWS)]
    assert len(set(ids)) == len(ids), sorted(i for i in ids if ids.count(i) > 1)
    assert len(ROWS) >= 28 and len(WARN_ROWS) >= 10 and len(API_ROWS) >= 2


def _as_config_row(row: rows_model2.WarnRow) -> ConfigRow:
    return ConfigRow(row.id, row.patch, UserWarning, row.culprit, row.base)  # type: ignore


@pytest.mark.parametrize("row", WARN_ROWS, ids=lambda r: r.id)
def test_warning_row_through_the_api(row, tmp_path):
    path = _write_config(_as_config_row(row), tmp_path)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        build_simulator(path).start()
    mine = [str(w.message) for w in caught if issubclass(w.category, row.category)
            and row.culprit in str(w.message)]
    assert mine and row.id in mine[0], [str(w.message) for w in caught]


def test_warning_rows_through_the_cli(tmp_path):
    """One ``uvms-pin check`` over every warning row: each is checked ("ok", exit 0) and
    its warning is one ``uvms-pin: warning:`` line naming the config; no traceback."""
    paths = [_write_config(_as_config_row(row), tmp_path) for row in WARN_ROWS]
    proc = _cli("check", *map(str, paths), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr, proc.stderr[-3000:]
    assert proc.stdout.count("\nok\n") + proc.stdout.startswith("ok\n") == len(WARN_ROWS)
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("uvms-pin: warning: ")]
    for row in WARN_ROWS:
        mine = [ln for ln in lines if f"{row.id}.yaml" in ln and row.culprit in ln]
        assert mine, (row.id, [ln for ln in lines if row.id in ln])


# ----------------------------------------------------------------------------- 1, 4: surface


def test_the_shipped_bodies_lie_within_the_envelope_rule():
    """The thresholds are measured: every shipped body, the free surface on, is within
    [ENVELOPE_RATIO_MIN, ENVELOPE_RATIO_MAX] (the BlueROV2's open frame is the largest,
    4.98; the Alpha 5 jaws the smallest, 0.94), so none warns."""
    ratios = []
    for name in ("bluerov2_alpha5_hover", "bravo7_on_paper_box", "paper_case_study"):
        raw = copy.deepcopy(dict(uvms_pin.load_config(name).raw))
        raw["system"].setdefault("hydrodynamics", {})["free_surface"] = True
        with warnings.catch_warnings():
            warnings.simplefilter("error", HydroWarning)
            system = uvms_pin.load_system(raw, base_dir=CONFIGS)
        ratios += [float(np.prod(2 * b.half_extent)) / b.volume for b in system.hydro.bodies]
    assert min(ratios) > ENVELOPE_RATIO_MIN and max(ratios) < ENVELOPE_RATIO_MAX
    assert max(ratios) == pytest.approx(4.98, abs=0.01)


def _thrown_out(tmp_path: Path, record_rate_hz: float) -> tuple[list[str], uvms_pin.Result]:
    """tests/physics/test_free_surface.py's buoyant box thrown out of the water from 1 m
    deep (3000 N up for 2 s), recorded at ``record_rate_hz``: its out-of-water warnings,
    and the run."""
    from ..physics.test_free_surface import _buoyant_box

    cfg = _buoyant_box(tmp_path)
    cfg["name"] = f"thrown_out_{record_rate_hz:g}_hz"
    cfg["open_loop"] = {"vehicle_wrench": [0, 0, -3000.0, 0, 0, 0], "stop": 2.0}
    system = uvms_pin.load_system(cfg)
    sim = Simulator(system, config=SimulationConfig(dt=1e-3, duration=4.0,
                                                    record_rate_hz=record_rate_hz))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = sim.run(system.state(np.array([0, 0, 1.0, 0, 0, 0])))
    return [str(w.message) for w in caught if "out of the water" in str(w.message)], result


def test_leaving_the_water_is_seen_at_the_physics_step_it_happens(tmp_path):
    """Recorded at every step, at 1 Hz and at 0.1 Hz: one warning each, all with the time
    of the first step at which every body of the vehicle is above z = 0."""
    messages, every_step = _thrown_out(tmp_path, 1000.0)
    system = uvms_pin.load_system(every_step.config)
    surface = FreeSurface(system.model, system.hydro)
    first = next(t for t, q in zip(every_step.t, every_step.q_pin, strict=True)
                 if surface.vehicle_out_of_water(q))
    assert 0.3 < first < 3.0 and len(messages) == 1
    assert f"t = {first:.4f} s" in messages[0], (first, messages)
    for rate in (1.0, 0.1):
        slow, _ = _thrown_out(tmp_path, rate)
        assert len(slow) == 1 and f"t = {first:.4f} s" in slow[0], (rate, slow)


def test_check_reports_the_submerged_fraction_at_the_start(tmp_path):
    raw = copy.deepcopy(dict(uvms_pin.load_config("bluerov2_heavy").raw))
    raw["system"]["hydrodynamics"]["free_surface"] = True
    raw["initial_state"]["position"] = [0.0, 0.0, 0.0]          # its centre at the surface
    system = uvms_pin.load_system(raw, base_dir=CONFIGS)
    assert system.submerged_fractions(system.initial_state()) == pytest.approx([0.5])
    table = system.body_table()
    assert "50 % submerged at the start" in table[0]
    assert table[-2].startswith("at the start, under the free surface z = 0: buoyancy 65.8 N")
    assert table[-1].startswith("total weight 132.6 N, buoyancy 131.6 N")   # last, as before


# ----------------------------------------------------------------------------- 2: ballast


@pytest.mark.parametrize("item, buoyancy", [
    ({"name": "foam", "mass": 1.0, "volume": 0.01, "xyz": [0, 0, -0.1]}, 98.2),
    ({"name": "lead", "mass": 1.0, "xyz": [0, 0, 0.1]}, 1000 * 9.82 / 11340),
])
def test_a_ballast_volume_counts_whatever_estimate_missing_says(tmp_path, item, buoyancy):
    """bluerov2_heavy sets estimate_missing: false; foam and lead still displace water."""
    path = tmp_path / "trimmed.yaml"
    path.write_text(yaml.safe_dump({"extends": str(CONFIGS / "bluerov2_heavy.yaml"),
                                    "name": "trimmed", "system": {"ballast": [item]}}))
    system = uvms_pin.load_system(path)
    body = next(b for b in system.hydro.bodies if b.link == item["name"])
    assert 1000 * 9.82 * body.volume == pytest.approx(buoyancy, abs=0.05)
    weight = (13.5 + 1.0) * 9.82
    g = system.restoring_forces(system.state(np.zeros(6)))
    assert g[2] == pytest.approx(131.588 + 1000 * 9.82 * body.volume - weight, abs=1e-6)  # B - W


# ----------------------------------------------------------------------------- 3: no bodies


@pytest.mark.parametrize("row", [r for r in WARN_ROWS if r.id.startswith("no_hydrodynamic")],
                         ids=lambda r: r.id)
def test_a_system_with_no_hydrodynamic_body_checks_and_runs(row, tmp_path):
    """`uvms-pin check` says ok and `uvms-pin run` runs it: a free fall from rest."""
    path = _write_config(_as_config_row(row), tmp_path)
    data = yaml.safe_load(path.read_text())
    data["goals"] = None
    data["simulation"]["duration"] = 0.5
    data["initial_state"]["attitude_deg"] = [0.0, 0.0, 0.0]
    path.write_text(yaml.safe_dump(data))
    proc = _cli("run", str(path), "--out", "out", "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr and "no body displaces water" in proc.stderr
    result = uvms_pin.load_result(tmp_path / "out" / "results.npz")
    t, z = result.t, result.eta[:, 2]
    # no buoyancy, no damping, no added mass: z = z_0 + g t^2 / 2
    np.testing.assert_allclose(z, 2.0 + 0.5 * 9.82 * t ** 2, rtol=0, atol=1e-9)


# ----------------------------------------------------------------------------- 5: extends


def _family(tmp_path: Path, child_ballast: list) -> uvms_pin.System:
    (tmp_path / "parent.yaml").write_text(yaml.safe_dump({
        "extends": str(CONFIGS / "bluerov2_heavy.yaml"), "name": "parent",
        "system": {"ballast": [{"name": "lead", "mass": 2.0, "xyz": [0.0, 0.0, 0.1]}]}}))
    (tmp_path / "child.yaml").write_text(yaml.safe_dump({
        "extends": "parent.yaml", "name": "child", "system": {"ballast": child_ballast}}))
    return uvms_pin.load_system(tmp_path / "child.yaml")


def test_a_child_ballast_adds_to_its_parents(tmp_path):
    system = _family(tmp_path, [{"name": "foam", "mass": 0.5, "volume": 0.002,
                                 "xyz": [0.0, 0.0, -0.1]}])
    assert [b.name for b in system.config.system.ballast] == ["lead", "foam"]
    assert {"lead", "foam"} <= {b.link for b in system.hydro.bodies}


def test_a_child_ballast_item_of_a_parents_name_merges_over_it(tmp_path):
    system = _family(tmp_path, [{"name": "lead", "mass": 3.0}])
    (lead,) = system.config.system.ballast
    assert lead.mass == 3.0 and lead.xyz == (0.0, 0.0, 0.1)   # the parent's place kept


def test_a_child_removes_a_parents_item_by_name(tmp_path):
    system = _family(tmp_path, [{"name": "lead", "remove": True},
                                {"name": "foam", "mass": 0.5, "volume": 0.002}])
    assert [b.name for b in system.config.system.ballast] == ["foam"]


def test_a_child_contacts_merge_by_name(tmp_path):
    """paper_scheme2 keeps paper_scheme1's floor and adds its wall; a child adding a
    second wall keeps both."""
    path = tmp_path / "walls.yaml"
    path.write_text(yaml.safe_dump({"extends": str(CONFIGS / "paper_scheme2.yaml"),
                                    "name": "walls", "system": {"contacts": [
                                        {"name": "wall2", "point": [0.0, 3.0, 0.0],
                                         "normal": [0.0, -1.0, 0.0]}]}}))
    cfg = uvms_pin.load_config(path)
    assert [c.name for c in cfg.system.contacts] == ["floor", "wall", "wall2"]


def test_a_child_thruster_list_replaces_with_a_warning_naming_the_dropped(tmp_path):
    base = uvms_pin.load_config("bluerov2_heavy").raw["system"]["actuators"]["thrusters"]
    path = tmp_path / "fewer.yaml"
    path.write_text(yaml.safe_dump({"extends": str(CONFIGS / "bluerov2_heavy.yaml"),
                                    "name": "fewer", "system": {"actuators": {
                                        "thrusters": [dict(t) for t in base[:7]]}}}))
    with pytest.warns(ExtendsWarning, match=r"\['t8'\] are dropped"):
        cfg = uvms_pin.load_config(path)
    assert [t.name for t in cfg.system.actuators.thrusters] == [f"t{i}" for i in range(1, 8)]


# ----------------------------------------------------------------------------- 6: meshes


def test_a_mirroring_mesh_scale_is_accepted(tmp_path):
    """A negative factor mirrors the mesh (as URDFs do for left and right parts)."""
    text = (Path(__file__).parents[1] / "fixtures" / "bad_mesh_scale_zero.urdf").read_text()
    urdf = tmp_path / "mirrored.urdf"
    urdf.write_text(text.replace('scale="0 0 0"', 'scale="-1 1 1"').replace(
        'filename="cube.stl"', f'filename="{Path(__file__).parents[1] / "fixtures" / "cube.stl"}"'))
    raw = copy.deepcopy(dict(uvms_pin.load_config("paper_release").raw))
    raw["system"]["vehicle"]["urdf"] = str(urdf)
    system = uvms_pin.load_system(raw)
    link1 = next(b for b in system.hydro.bodies if b.link == "link1")
    assert link1.volume == pytest.approx(0.2 * 0.2 * 1.0, rel=1e-9)


def test_simulator_default_config_sees_no_start_warning_in_the_water(tmp_path):
    """A start below the surface does not warn (the scalar test decides)."""
    system = uvms_pin.load_system("bluerov2_heavy")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Simulator(system, config=SimulationConfig(dt=0.005, duration=0.1)).run()
