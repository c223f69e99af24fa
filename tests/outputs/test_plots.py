"""The figures of Figs 5-9 (uvms_pin.outputs.plots): written, contact events where contact_events
puts them, labelled legends outside the data, and a reused figure drawing what a new one
draws."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from uvms_pin.analysis.metrics import CONTACT_HYSTERESIS, contact_events
from uvms_pin.outputs import plots
from uvms_pin.runner import build_simulator
from uvms_pin.sim.results import Result

from ..conftest import CONFIGS

BUILDERS = (plots.force_and_errors_figure, plots.configuration_figure, plots.inputs_figure)


def synthetic_result(n_joints: int = 3) -> Result:
    """10 s at 100 Hz: the floor touched at 0.3 s for good; the wall touched at 3 s, lost
    at 4 s, touched again at 5 s (after chatter inside the hysteresis band), lost at 6 s."""
    t = np.round(np.arange(0.0, 10.0 + 1e-9, 0.01), 10)
    floor = np.where(t >= 0.3, 200.0, 0.0)
    wall = np.zeros_like(t)
    wall[(t >= 3.0) & (t < 4.0)] = 20.0
    wall[(t >= 4.0) & (t < 5.0)] = 0.7 + 0.2 * np.sin(40 * t[(t >= 4.0) & (t < 5.0)])
    wall[(t >= 4.0) & (t < 4.3)] = 0.1            # below the off threshold: lost at 4 s
    wall[(t >= 5.0) & (t < 6.0)] = 15.0
    f_planes = np.zeros((t.size, 2, 3))
    f_planes[:, 0, 2] = floor
    f_planes[:, 1, 0] = -wall
    x_ee = np.column_stack([2.0 + 0.1 * np.exp(-t), 0.3 * np.exp(-t), np.ones_like(t)])
    x_ref = np.tile([2.21, 0.0, 1.0], (t.size, 1))
    f_des = np.tile([0.0, 0.0, 200.0], (t.size, 1))
    eta = np.column_stack([0.01 * t, 0.02 * t, -0.01 * t, np.radians(15 * np.exp(-t)),
                           np.radians(np.sin(t)), np.zeros_like(t)])
    q = np.radians(np.column_stack([45 + np.sin(t * (k + 1)) for k in range(n_joints)]))
    tau = np.column_stack([np.cos(t * (k + 1)) * 10 * (k + 1) for k in range(6 + n_joints)])
    arrays = {"t": t, "f_planes": f_planes, "f_contact": f_planes.sum(axis=1), "x_ee": x_ee,
              "x_ee_ref": x_ref, "f_des": f_des, "eta": eta, "q": q, "tau": tau,
              "tau_applied": tau}
    return Result(arrays, {}, {"planes": ["floor", "wall"]})


def expected_events(result: Result) -> dict[str, tuple[float | None, int, int]]:
    """contact_events of each plane (the reference the figures must agree with)."""
    return {name: contact_events(np.linalg.norm(result.f_planes[:, i], axis=1), result.t)
            for i, name in enumerate(result.meta["planes"])}


def event_lines(ax) -> dict[tuple[str, str], list[float]]:
    """(plane, kind) -> x positions of that axes' contact-event vertical lines."""
    out: dict[tuple[str, str], list[float]] = {}
    for line in ax.lines:
        gid = line.get_gid() or ""
        if gid.startswith("contact:"):
            _, plane, kind = gid.split(":")
            xs = np.asarray(line.get_xdata(), dtype=float)
            assert np.ptp(xs) == 0.0, "an event line is vertical"
            out.setdefault((plane, kind), []).append(float(xs[0]))
    return out


def check_markers(fig, result: Result) -> None:
    """Every panel marks each plane's first touch and as many losses and re-contacts as
    contact_events counts, at the times of the hysteresis rule; the figure's event legend
    names each once."""
    expected = expected_events(result)
    legend_texts = [text.get_text() for text in fig.legends[0].get_texts()]
    for ax in fig.axes:
        lines = event_lines(ax)
        for plane, (first, losses, recontacts) in expected.items():
            if first is None:
                assert (plane, "first touch") not in lines
                continue
            assert lines[(plane, "first touch")] == [first]
            assert len(lines.get((plane, "lost"), [])) == losses
            assert len(lines.get((plane, "re-contact"), [])) == recontacts
    for plane, (first, losses, recontacts) in expected.items():
        if first is not None:
            assert sum(t == f"{plane}: first touch {first:.2f} s" for t in legend_texts) == 1
        assert sum(t.startswith(f"{plane}: lost ") for t in legend_texts) == (losses > 0)
        assert sum(t.startswith(f"{plane}: re-contact ") for t in legend_texts) == (
            recontacts > 0)


@pytest.mark.parametrize("seed", range(5))
def test_contact_transitions_agree_with_contact_events(seed):
    rng = np.random.default_rng(seed)
    t = np.arange(3000) * 0.005
    # a random walk crossing both thresholds many times, with samples exactly on them
    force = np.abs(np.cumsum(rng.normal(0.0, 0.3, t.size)))
    force[rng.integers(0, t.size, 40)] = CONTACT_HYSTERESIS
    force[rng.integers(0, t.size, 40)] = CONTACT_HYSTERESIS / 2
    starts, ends = plots.contact_transitions(force, t)
    first, losses, recontacts = contact_events(force, t)
    assert starts.size and starts[0] == first
    assert (ends.size, starts.size - 1) == (losses, recontacts)
    assert np.all(starts[:ends.size] < ends) and np.all(ends[:starts.size - 1] < starts[1:])


def test_contact_transitions_never_in_contact_and_in_contact_from_the_start():
    t = np.linspace(0.0, 1.0, 11)
    starts, ends = plots.contact_transitions(np.full(11, 0.9 * CONTACT_HYSTERESIS), t)
    assert starts.size == 0 and ends.size == 0
    starts, ends = plots.contact_transitions(np.full(11, 5.0), t)
    assert starts.tolist() == [0.0] and ends.size == 0


def test_synthetic_events_are_where_the_run_says():
    result = synthetic_result()
    assert expected_events(result) == {"floor": (0.3, 0, 0), "wall": (3.0, 2, 1)}
    events = plots.contact_event_list(result)
    assert [(e.plane, e.kind, round(e.t, 6)) for e in events] == [
        ("floor", "first touch", 0.3), ("wall", "first touch", 3.0), ("wall", "lost", 4.0),
        ("wall", "lost", 6.0), ("wall", "re-contact", 5.0)]
    for build in BUILDERS:
        fig = build(result, "synthetic")
        check_markers(fig, result)
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    assert texts == ["floor: first touch 0.30 s", "wall: first touch 3.00 s",
                     "wall: lost 4.00, 6.00 s", "wall: re-contact 5.00 s"]


def test_labels_band_and_error_sign():
    result = synthetic_result()
    fig = plots.force_and_errors_figure(result, "labels")
    assert "e = x_ref - x" in fig.axes[1].get_ylabel()
    assert [t.get_text() for t in fig.axes[1].get_legend().get_texts()] == ["e_x", "e_y"]
    fig = plots.configuration_figure(result, "labels")
    orientation = fig.axes[1]
    labels = [t.get_text() for t in orientation.get_legend().get_texts()]
    assert any("10 deg band" in label for label in labels)
    guides = sorted(float(line.get_ydata()[0]) for line in orientation.lines
                    if line.get_gid() == "guide")
    assert guides == [-10.0, 10.0]


@pytest.mark.parametrize("build", BUILDERS)
def test_legends_stand_outside_the_data(build):
    fig = build(synthetic_result(), "outside")
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    boxes = [ax.get_window_extent(renderer) for ax in fig.axes]
    for ax, box in zip(fig.axes, boxes, strict=True):
        legend = ax.get_legend().get_window_extent(renderer)
        assert legend.x0 >= box.x1, "the panel's legend is right of its data"
        assert legend.x1 <= fig.bbox.x1 + 0.5, "and inside the figure"
    events = fig.legends[0].get_window_extent(renderer)
    assert events.y1 <= min(b.y0 for b in boxes), "the event legend is under the time axis"
    assert events.y0 >= -0.5


def test_reused_figure_draws_what_a_new_one_draws():
    result = synthetic_result()

    def pixels(fig):
        canvas = FigureCanvasAgg(fig)
        canvas.draw()
        return np.asarray(canvas.buffer_rgba()).copy()

    fresh = pixels(plots.inputs_figure(result, "inputs"))
    fig = plots.configuration_figure(result, "configuration")
    pixels(fig)
    reused = plots.inputs_figure(result, "inputs", fig)
    assert reused is fig
    assert np.array_equal(pixels(reused), fresh)
    # a figure of another shape is not reused
    assert plots.force_and_errors_figure(result, "force", fig) is not fig


def test_no_planes_no_markers():
    result = synthetic_result()
    del result.arrays["f_planes"]
    fig = plots.force_and_errors_figure(result, "free flight")
    assert not fig.legends and not any(event_lines(ax) for ax in fig.axes)


def test_many_events_are_listed_briefly():
    result = synthetic_result()
    wall = np.zeros_like(result.t)
    wall[(np.floor(result.t * 2) % 2) == 1] = 10.0          # on 0.5 s, off 0.5 s: 10 losses
    result.arrays["f_planes"][:, 1, 0] = wall
    fig = plots.force_and_errors_figure(result, "chatter")
    check_markers(fig, result)
    lost = next(t.get_text() for t in fig.legends[0].get_texts() if "wall: lost" in t.get_text())
    assert lost == "wall: lost 1.00, 2.00, 3.00, 4.00 s +6 more"


def test_write_figures(tmp_path):
    names = plots.write_figures(synthetic_result(), tmp_path, "synthetic")
    assert names == ["fig_force_errors.png", "fig_configuration.png", "fig_inputs.png"]
    for name in names:
        data = (tmp_path / name).read_bytes()
        assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 10_000
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(names)  # no temporary left


@pytest.fixture(scope="module")
def short_scheme2() -> Result:
    """4 s of the scheme-2 case study: the floor touched in the first second, then the
    unplanned wall (at about 2.6-3 s, depending on the gains)."""
    return build_simulator(CONFIGS / "paper_scheme2.yaml").run(duration=4.0)


def test_scheme2_markers_at_contact_events(short_scheme2, tmp_path):
    expected = expected_events(short_scheme2)
    assert expected["floor"][0] is not None and expected["floor"][0] < 1.0
    assert expected["wall"][0] is not None and expected["wall"][0] > expected["floor"][0]
    for build in BUILDERS:
        check_markers(build(short_scheme2, "paper_scheme2"), short_scheme2)
    names = plots.write_figures(short_scheme2, tmp_path, "paper_scheme2")
    assert all((tmp_path / name).stat().st_size > 10_000 for name in names)
