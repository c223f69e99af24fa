"""docs/validation.md is what `python -m uvms_pin.validation` gives, and every row holds."""

from __future__ import annotations

from uvms_pin import validation

from ..conftest import ROOT


def test_every_model_check_holds_and_the_page_is_current():
    """Each row (a model against its source) within its tolerance, and the committed page
    regenerated identically; a missed row names its quantity."""
    checks = validation.run_checks()
    missed = [f"{c.quantity}: {c.model:.4g} vs {c.published:.4g} {c.unit}"
              for c in checks if not c.passed]
    assert not missed, missed
    areas = {c.area for c in checks}
    assert {"BlueROV2 Heavy", "T200", "Reach Alpha 5", "free surface", "Fossen terms",
            "case study"} <= areas
    page = (ROOT / validation.PAGE).read_text()
    assert page == validation.render(checks), "run: python -m uvms_pin.validation"


def test_a_missed_row_reads_as_missed():
    c = validation.Check("x", "a speed", 1.0, "a table", 1.05, 0.03, "m/s")
    assert not c.passed and "**no**" in c.row() and "5.00 %" in c.row()
