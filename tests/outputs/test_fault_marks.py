"""A run's faults are marked on its figures (a shaded span on every panel, named on the
top one) and in its replay's caption (issue 28)."""

from __future__ import annotations

import pytest

from uvms_pin.outputs import plots
from uvms_pin.outputs.fault_marks import fault_spans
from uvms_pin.runner import build_simulator

from ..conftest import CONFIGS


@pytest.fixture(scope="module")
def lost():
    sim = build_simulator(CONFIGS / "bluerov2_alpha5_hover_thruster_lost.yaml")
    return sim, sim.run(duration=10.5)


def test_the_spans_are_the_configs_faults_clipped_to_the_run(lost):
    _, result = lost
    [span] = fault_spans(result)
    assert (span.label, span.start, span.end) == ("t3 off", 10.0, float(result.t[-1]))


@pytest.mark.parametrize("build", [plots.force_and_errors_figure, plots.configuration_figure,
                                   plots.inputs_figure])
def test_every_panel_shades_the_fault(lost, build):
    _, result = lost
    figure = build(result, "lost")
    for ax in figure.axes:
        shaded = [p for p in ax.patches if p.get_gid() == "fault:t3 off"]
        assert len(shaded) == 1
        x0, x1 = shaded[0].get_x(), shaded[0].get_x() + shaded[0].get_width()
        assert (x0, x1) == pytest.approx((10.0, float(result.t[-1])))
    assert [t.get_text() for t in figure.axes[0].texts if t.get_gid() == "fault:t3 off"] \
        == [" t3 off"]
    # a figure drawn again into (write_figures reuses one) keeps one span, not two
    again = build(result, "lost", figure)
    assert sum(p.get_gid() == "fault:t3 off" for p in again.axes[0].patches) == 1


def test_a_run_without_faults_has_no_mark():
    result = build_simulator(CONFIGS / "bluerov2_alpha5_hover.yaml").run(duration=0.5)
    assert fault_spans(result) == []
    figure = plots.inputs_figure(result, "healthy")
    assert not [p for ax in figure.axes for p in ax.patches
                if str(p.get_gid()).startswith("fault:")]


def test_the_replay_names_the_fault(lost):
    from uvms_pin.outputs.replay_page import replay_html

    system, result = lost[0].system, lost[1]
    html = replay_html(system, result, max_frames=20)
    assert "faults: t3 off 10.00-10.50 s" in html
