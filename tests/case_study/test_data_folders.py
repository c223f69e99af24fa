"""urdf/ and configs/ are data: documented, loadable, and they step without a warning."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

import uvms_pin
from uvms_pin.config import deep_merge
from uvms_pin.errors import UrdfRepairWarning
from uvms_pin.runner import build_simulator

from ..conftest import CONFIGS, ROOT

CONFIG_FILES = sorted(CONFIGS.glob("*.yaml"))


def test_urdf_folder_is_documented():
    readme = (ROOT / "urdf" / "README.md").read_text()
    for urdf in (ROOT / "urdf").glob("*.urdf"):
        assert urdf.name in readme
    assert "assumed" in readme


@pytest.mark.parametrize("path", CONFIG_FILES, ids=[p.stem for p in CONFIG_FILES])
def test_config_loads_and_steps_without_warning(path):
    cfg = uvms_pin.load_config(path)
    raw = deep_merge(cfg.raw, {"simulation": {"duration": 0.2}})
    for fault in raw.get("faults") or []:   # a fault starts within the short run (a start
        fault.update(start=0.1, end=None)   # after the run's end is a ConfigError)
    raw["system"]["vehicle"]["urdf"] = cfg.system.vehicle.urdf
    if cfg.system.arm is not None:
        raw["system"]["arm"]["urdf"] = cfg.system.arm.urdf
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # a repaired third-party URDF defect (the Falcon's orphan propeller link) is
        # reported in its own category; tests/compose/test_falcon_trim.py checks it
        warnings.simplefilter("ignore", UrdfRepairWarning)
        result = build_simulator(raw).run()
    assert np.all(np.isfinite(result.v))
    assert result.t[-1] == pytest.approx(0.2)


def test_the_bluerov2_benchmark_paper_is_cited_with_its_authors():
    """von Benzon, Sorensen, Uth, Jouffroy, Liniger & Pedersen (2022), J. Mar. Sci. Eng.
    10(12), 1898: every file that cites it by its first author names all six, and no file
    carries the two wrong names an earlier issue text gave."""
    authors = ("Sorensen", "Uth", "Jouffroy", "Liniger", "Pedersen")
    cited = 0
    for folder in ("urdf", "configs", "docs", "notebooks", "uvms_pin"):
        for path in sorted((ROOT / folder).rglob("*")):
            if not path.is_file() or path.suffix not in {".md", ".urdf", ".yaml", ".py",
                                                           ".ipynb"}:
                continue
            text = path.read_text(encoding="utf-8", errors="ignore")
            assert "Ouerghi" not in text and "Hillebrand" not in text, path
            for match in re.finditer(r"von Benzon, Sorensen", text):
                cited += 1
                window = " ".join(text[match.start():match.start() + 160].split())
                window = window.replace('\\n", "', " ")
                assert all(a in window for a in authors), (path, window)
    assert cited >= 3
