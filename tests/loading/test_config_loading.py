"""Config loading conveniences (issue 15): ``extends:`` across folders, with the base's own
relative paths resolved against the base's folder, and ``load_system(dict, base_dir=)``."""

from __future__ import annotations

import copy
import os

import numpy as np
import yaml

import uvms_pin

from ..conftest import CONFIGS


def test_extends_a_config_in_another_folder(tmp_path):
    """A config in tmp/sub extends ../../configs/paper_scheme2.yaml by a relative path: the
    base's ``../urdf/uvms_paper.urdf`` resolves against configs/, not against tmp/sub."""
    sub = tmp_path / "sub"
    sub.mkdir()
    relative = os.path.relpath(CONFIGS / "paper_scheme2.yaml", sub)
    (sub / "mine.yaml").write_text(yaml.safe_dump(
        {"extends": relative, "name": "mine", "simulation": {"duration": 0.5}}))
    system = uvms_pin.load_system(sub / "mine.yaml")
    base = uvms_pin.load_system(CONFIGS / "paper_scheme2.yaml")
    assert system.config.name == "mine" and system.config.simulation.duration == 0.5
    assert system.nv == base.nv
    state = base.initial_state()
    np.testing.assert_array_equal(system.mass_matrix(state), base.mass_matrix(state))


def test_load_system_from_a_dict_with_its_base_dir():
    raw = copy.deepcopy(dict(uvms_pin.load_config(CONFIGS / "paper_scheme1.yaml").raw))
    assert raw["system"]["vehicle"]["urdf"].startswith("..")   # relative to configs/
    system = uvms_pin.load_system(raw, base_dir=CONFIGS)
    assert system.config.name == "paper_scheme1"
    assert system.contacts.names == ("floor",)
