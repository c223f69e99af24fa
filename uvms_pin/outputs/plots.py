"""Matplotlib figures reproducing the paper's Figs 5-9 from a Result (no GUI backend).

Every figure is a stack of panels over a shared time axis.  Each contact plane's first
touch, losses of contact and re-contacts (the hysteresis of
:func:`uvms_pin.analysis.metrics.contact_events`) are vertical lines on every panel, named once per
figure in a legend under the time axis; each panel's legend stands to the right of its
data.  The layout is fixed in inches (no ``tight_layout``: it measures the figure by
drawing it, and leaves a layout engine that makes ``savefig`` draw it once more before the
real draw), and the figures are :class:`matplotlib.figure.Figure` objects that never
touch pyplot's global state (``*_figure`` builds one, :func:`save_figure` writes it).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING
from weakref import WeakKeyDictionary

import numpy as np

from ..analysis.metrics import CONTACT_HYSTERESIS
from ..sim.results import Result, atomic_path
from .fault_marks import FaultSpan, fault_spans

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: dots per inch of the PNGs
DPI = 110
#: fixed layout [in]: figure width, left margin (tick labels and a two-line y label),
#: legend column on the right, panel height, gap between panels, title band, time axis band
WIDTH, LEFT, RIGHT, PANEL, GAP, TOP, BOTTOM = 7.8, 0.95, 1.35, 2.15, 0.22, 0.45, 0.5
#: columns and height of one row of the contact-event legend under the time axis [in]
EVENT_COLUMNS, EVENT_ROW = 2, 0.2
#: at most this many times are listed in one legend entry ("... +3 more")
MAX_TIMES_LISTED = 4
#: line style of each kind of contact event
EVENT_STYLES = {"first touch": "-", "lost": "--", "re-contact": ":"}
#: colours of the planes' event lines (after the C0-C2 of the curves, not black)
#: the shading and label of a fault's span (config faults:, issue 28)
FAULT_COLOUR = "tab:red"
PLANE_COLOURS = ("tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan", "tab:gray")

#: figure -> (panels, event groups, time samples) it was made for (see _stacked_figure)
_LAYOUTS: WeakKeyDictionary = WeakKeyDictionary()


@dataclass(frozen=True)
class Panel:
    """One panel: y-axis label, curves (values, legend label), horizontal guide lines
    (drawn dotted, named ``guide_label`` once in the legend)."""

    ylabel: str
    curves: Sequence[tuple[np.ndarray, str]]
    guides: Sequence[float] = ()
    guide_label: str | None = None


@dataclass(frozen=True)
class ContactEvent:
    """A change of one plane's contact state: ``kind`` is 'first touch', 'lost' or
    're-contact'."""

    plane: str
    kind: str
    t: float


def contact_transitions(force_norm: np.ndarray, t: np.ndarray,
                        hysteresis: float = CONTACT_HYSTERESIS
                        ) -> tuple[np.ndarray, np.ndarray]:
    """(start times, end times) of one plane's contacts, with the hysteresis rule of
    :func:`uvms_pin.analysis.metrics.contact_events`.

    Contact starts when |f| rises above ``hysteresis`` and ends when it falls below
    ``hysteresis / 2``; in between, the state holds.  ``starts[0]`` is the first touch
    (``contact_events``' first time), ``starts[1:]`` the re-contacts and ``ends`` the
    losses (as many as ``contact_events`` counts).
    """
    f = np.asarray(force_norm, dtype=float)
    t = np.asarray(t, dtype=float)
    on, off = hysteresis, 0.5 * hysteresis
    above = f > on
    # the state after sample k is set by the last sample that was above `on` or below `off`
    last = np.where(above | (f < off), np.arange(f.size), -1)
    np.maximum.accumulate(last, out=last)
    state = (last >= 0) & above[np.maximum(last, 0)]
    change = np.diff(state.astype(np.int8), prepend=np.int8(0))
    return t[change == 1], t[change == -1]


def contact_event_list(result: Result) -> list[ContactEvent]:
    """Every plane's first touch, losses and re-contacts, in the planes' order, from the
    true per-plane forces ``f_planes`` (empty when the run has none)."""
    if "f_planes" not in result:
        return []
    f_planes = result.f_planes
    names = list(result.meta.get("planes", []))
    names += [f"plane {i}" for i in range(len(names), f_planes.shape[1])]
    events = []
    for i, name in enumerate(names[:f_planes.shape[1]]):
        starts, ends = contact_transitions(np.linalg.norm(f_planes[:, i], axis=1), result.t)
        if starts.size:
            events.append(ContactEvent(name, "first touch", float(starts[0])))
        events += [ContactEvent(name, "lost", float(s)) for s in ends]
        events += [ContactEvent(name, "re-contact", float(s)) for s in starts[1:]]
    return events


def _times_text(times: Sequence[float]) -> str:
    listed = ", ".join(f"{s:.2f}" for s in times[:MAX_TIMES_LISTED])
    more = len(times) - MAX_TIMES_LISTED
    return f"{listed} s" + (f" +{more} more" if more > 0 else "")


def _event_groups(events: Sequence[ContactEvent]) -> list[tuple[str, str, list[float]]]:
    """(plane, kind, times) per plane and kind, in order of appearance."""
    groups: dict[tuple[str, str], list[float]] = {}
    for ev in events:
        groups.setdefault((ev.plane, ev.kind), []).append(ev.t)
    return [(plane, kind, times) for (plane, kind), times in groups.items()]


def _new_figure(t: np.ndarray, n: int, groups: Sequence[tuple[str, str, list[float]]]
                ) -> Figure:
    """An empty stack of ``n`` panels over ``t`` with the contact events drawn."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    colours: dict[str, str] = {}
    for plane, _, _ in groups:
        colours.setdefault(plane, PLANE_COLOURS[len(colours) % len(PLANE_COLOURS)])
    event_rows = -(-len(groups) // EVENT_COLUMNS)
    bottom = BOTTOM + (EVENT_ROW * event_rows + 0.1 if groups else 0.0)
    height = TOP + n * PANEL + (n - 1) * GAP + bottom
    fig = Figure(figsize=(WIDTH, height), dpi=DPI)
    axes = np.atleast_1d(fig.subplots(n, 1, sharex=True, gridspec_kw={
        "left": LEFT / WIDTH, "right": 1 - RIGHT / WIDTH, "top": 1 - TOP / height,
        "bottom": bottom / height, "hspace": GAP / PANEL}))
    for ax in axes:
        for plane, kind, times in groups:
            for s in times:
                ax.axvline(s, color=colours[plane], ls=EVENT_STYLES[kind], lw=1.0,
                           alpha=0.8, zorder=1.5, gid=f"contact:{plane}:{kind}")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    axes[-1].set_xlim(t[0], t[-1])
    if groups:
        handles = [Line2D([], [], color=colours[plane], ls=EVENT_STYLES[kind], lw=1.0)
                   for plane, kind, _ in groups]
        labels = [f"{plane}: {kind} {_times_text(times)}" for plane, kind, times in groups]
        fig.legend(handles, labels, loc="lower left", ncols=EVENT_COLUMNS, fontsize=8,
                   bbox_to_anchor=(LEFT / WIDTH, 0.05 / height), borderaxespad=0.0,
                   title=f"contact events (true force: touch above {CONTACT_HYSTERESIS:g} N, "
                         f"lost below {CONTACT_HYSTERESIS / 2:g} N)",
                   title_fontsize=8, alignment="left", frameon=False)
    _LAYOUTS[fig] = (n, groups, t)
    return fig


def _stacked_figure(t: np.ndarray, panels: Sequence[Panel], title: str,
                    events: Sequence[ContactEvent] = (), figure: Figure | None = None,
                    faults: Sequence[FaultSpan] = ()) -> Figure:
    """Panels stacked over a shared time axis, the contact events on each (not saved).

    ``figure``, a figure this function returned before, is drawn into (its curves,
    guides and legends replaced) when it has as many panels, the same events and the
    same time samples: its tick and text objects are reused, which is cheaper than a new
    figure and draws the same pixels.  Otherwise a new figure is made.
    """
    groups = _event_groups(events)
    layout = _LAYOUTS.get(figure) if figure is not None else None
    if layout is None or layout[0] != len(panels) or layout[1] != groups or not (
            layout[2] is t or np.array_equal(layout[2], t)):
        figure = _new_figure(t, len(panels), groups)
    for ax, panel in zip(figure.axes, panels, strict=True):
        for line in [line for line in ax.lines if line.get_gid() in ("curve", "guide")]:
            line.remove()
        if ax.get_legend() is not None:
            ax.get_legend().remove()
        ax.set_prop_cycle(None)
        for values, label in panel.curves:
            style = {"color": "k", "ls": "--", "lw": 0.8} if label.startswith("f_d") else {}
            ax.plot(t, values, label=label, gid="curve", **style)
        for k, y in enumerate(panel.guides):
            ax.axhline(y, color="k", ls=":", lw=0.8, gid="guide",
                       label=panel.guide_label if k == 0 and panel.guide_label else None)
        ax.relim()
        ax.autoscale_view()
        ax.set_ylabel(panel.ylabel)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0,
                      fontsize=8)
    _mark_faults(figure, faults)
    figure.suptitle(title, y=1 - 0.12 / figure.get_figheight(), va="top")
    return figure


def _mark_faults(figure: Figure, faults: Sequence[FaultSpan]) -> None:
    """Shade each fault's span on every panel and name it on the top one (issue 28)."""
    for ax in figure.axes:
        for artist in [*ax.patches, *ax.texts]:
            if str(artist.get_gid()).startswith("fault:"):
                artist.remove()
        for span in faults:
            ax.axvspan(span.start, span.end, color=FAULT_COLOUR, alpha=0.12, lw=0,
                       zorder=0.5, gid=f"fault:{span.label}")
    top = figure.axes[0]
    for span in faults:
        top.text(span.start, 0.98, f" {span.label}", transform=top.get_xaxis_transform(),
                 color=FAULT_COLOUR, fontsize=8, va="top", gid=f"fault:{span.label}")


def save_figure(fig: Figure, path: Path) -> Path:
    """Write the figure as a PNG, atomically (a temporary file, then a rename)."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=DPI)
    return Path(path)


def force_and_errors_figure(result: Result, title: str, figure: Figure | None = None) -> Figure:
    """Figs 5 and 7: contact force (top) and end-effector errors e = x_ref - x along the
    motion directions (bottom)."""
    forces = [(result.f_contact[:, k], f"f_{name}") for k, name in enumerate("xyz")]
    if "f_des" in result:
        forces.append((result.f_des[:, 2], "f_d,z"))
    errors = []
    if "x_ee_ref" in result:
        err = result.x_ee_ref - result.x_ee
        errors = [(err[:, k] * 100, f"e_{'xyz'[k]}") for k in range(3)
                  if "f_des" not in result or abs(result.f_des[-1, k]) < 1e-12]
    return _stacked_figure(result.t, [
        Panel("contact force [N]", forces),
        Panel("end-effector error [cm]\ne = x_ref - x", errors),
    ], title, contact_event_list(result), figure, fault_spans(result))


def configuration_figure(result: Result, title: str, figure: Figure | None = None) -> Figure:
    """Figs 6 and 8: vehicle position, vehicle orientation (with the +-10 deg band of the
    roll and pitch task), joint positions."""
    eta, q = result.eta, result.q
    return _stacked_figure(result.t, [
        Panel("vehicle position [m]", [(eta[:, k], n) for k, n in enumerate("xyz")]),
        Panel("vehicle orientation [deg]",
              [(np.degrees(eta[:, 3 + k]), n) for k, n in enumerate(("roll", "pitch", "yaw"))],
              (-10.0, 10.0), "\u00b110 deg band\n(roll, pitch)"),
        Panel("joint positions [deg]",
              [(np.degrees(q[:, k]), f"q_{k + 1}") for k in range(q.shape[1])]),
    ], title, contact_event_list(result), figure, fault_spans(result))


def inputs_figure(result: Result, title: str, figure: Figure | None = None) -> Figure:
    """Fig. 9: vehicle forces, vehicle moments, joint torques (as applied)."""
    tau = result.tau_applied if "tau_applied" in result else result.tau
    return _stacked_figure(result.t, [
        Panel("vehicle forces [N]", [(tau[:, k], n) for k, n in enumerate("XYZ")]),
        Panel("vehicle moments [N m]", [(tau[:, 3 + k], n) for k, n in enumerate("KMN")]),
        Panel("joint torques [N m]",
              [(tau[:, 6 + k], f"tau_{k + 1}") for k in range(tau.shape[1] - 6)]),
    ], title, contact_event_list(result), figure, fault_spans(result))


#: file name and builder of each figure, with the title's suffix
FIGURES = (("fig_force_errors.png", force_and_errors_figure, "force and errors"),
           ("fig_configuration.png", configuration_figure, "vehicle and joints"),
           ("fig_inputs.png", inputs_figure, "control inputs"))


def write_figures(result: Result, folder: Path, label: str) -> list[str]:
    """All three figures into ``folder``; returns the file names."""
    folder = Path(folder)
    fig = None
    for name, build, what in FIGURES:
        fig = build(result, f"{label}: {what}", fig)  # the 3-panel figures share one
        save_figure(fig, folder / name)
    return [name for name, _, _ in FIGURES]
