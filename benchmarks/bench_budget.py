"""The budget of one closed-loop step, part by part, measured inside a real run.

    python benchmarks/bench_budget.py [--config configs/paper_scheme2.yaml] [--duration 10]
    python benchmarks/bench_budget.py --quick

One ``Simulator.run`` of the config; every part below is timed where the run calls it (a
timer around the bound method of that run's own object), so the times include what the
loop does to the caches.  A part's time is inclusive: "IK" holds "IK fill", "QP" and "IK
result"; each group's "rest" is its total minus its parts.  Per 5 ms step (one physics
step; the control period of the paper configs is one step too).  The timers add about
0.3 us a part; the whole step is also given untimed, from a second run.

* physics (the integrator's one dynamics evaluation): kinematics, hydrodynamics, contact,
  mass matrix (crba + added mass), the rest (rnea, factor and solve, the integrator);
* control: IK (fill, QP, result), force scheme, motion law, telemetry, allocation;
* loop: the output probe, the measurement, recording.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

from common import ROOT, markdown_table, versions_line

from uvms_pin.runner import build_simulator

#: (group, part, owner path from the Run, attribute): the parts timed, in table order
PARTS = (
    ("physics", "kinematics", "data.integrator.dynamics.workspace", "_kinematics"),
    ("physics", "hydrodynamics", "data.integrator.dynamics.workspace", "_hydro_wrenches"),
    ("physics", "contact", "data.integrator.dynamics.workspace.contact", "evaluate"),
    ("physics", "mass matrix", "data.integrator.dynamics.workspace", "_mass_matrix"),
    ("physics", "step", "data.integrator", "step"),
    ("control", "IK fill", "controller.ik.stack", "fill"),
    ("control", "QP (DAQP)", "controller.ik", "_daqp_call"),
    ("control", "IK result", "controller.ik", "_result"),
    ("control", "IK", "controller.ik", "solve"),
    ("control", "force scheme", "controller.force", "compute"),
    ("control", "motion law", "controller.motion", "compute"),
    ("control", "telemetry (called by the recording)", "controller", "telemetry"),
    ("control", "allocation", "data.actuators", "set_command"),
    ("control", "step", "controller", "__call__"),
    ("loop", "probe", "data.probe", "evaluate"),
    ("loop", "measurement", "", "_measure"),
    ("loop", "recording (telemetry included)", "", "_record"),
)
#: the parts each group's total holds (the rest is the total minus them)
INSIDE = {
    ("physics", "step"): tuple(("physics", p) for p in ("kinematics", "hydrodynamics",
                                                        "contact", "mass matrix")),
    ("control", "IK"): tuple(("control", p) for p in ("IK fill", "QP (DAQP)", "IK result")),
    ("control", "step"): tuple(("control", p) for p in ("IK", "force scheme", "motion law")),
    ("loop", "recording (telemetry included)"): (
        ("control", "telemetry (called by the recording)"),),
}


def _owner(run, path: str):
    obj = run
    for name in filter(None, path.split(".")):
        obj = getattr(obj, name, None)
        if obj is None:
            return None
    return obj


def _timed(function: Callable, total: list[float]) -> Callable:
    clock = time.perf_counter

    def timed(*args, **kwargs):
        t0 = clock()
        out = function(*args, **kwargs)
        total[0] += clock() - t0
        return out

    return timed


class _TimedController:
    """The run's controller, its calls timed; everything else is the controller's."""

    def __init__(self, controller, total: list[float]) -> None:
        self._controller = controller
        self._call = _timed(controller, total)

    def __call__(self, measurement):
        return self._call(measurement)

    def __getattr__(self, name: str):
        return getattr(self._controller, name)


def budget(config: str, duration: float) -> tuple[dict[tuple[str, str], float], float, int]:
    """Seconds per step of each part found (the whole step untimed too), and the steps."""
    sim = build_simulator(config)
    untimed = sim.run(duration=duration).meta["wall_time_s"]
    run = sim.start(duration=duration)
    totals: dict[tuple[str, str], list[float]] = {}
    for group, part, path, attribute in PARTS:
        owner = _owner(run, path)
        if owner is None or not hasattr(owner, attribute):    # said, not skipped in silence
            print(f"not timed: {group} {part} ({path or 'Run'}.{attribute} not found)")
            continue
        totals[group, part] = [0.0]
        if attribute == "__call__":          # a controller is called through the Run
            run.controller = _TimedController(owner, totals[group, part])
            continue
        setattr(owner, attribute, _timed(getattr(owner, attribute), totals[group, part]))
    wall = time.perf_counter()
    while not run.done:
        run.advance(1000)
    wall = time.perf_counter() - wall
    steps = run.k
    out = {key: value[0] / steps for key, value in totals.items()}
    out["loop", "step (timed)"] = wall / steps
    return out, untimed / steps, steps


def table(parts: dict[tuple[str, str], float], untimed: float) -> str:
    rows = []
    for (group, part), seconds in parts.items():
        rows.append((group, part, f"{seconds * 1e6:.1f}", f"{100 * seconds / untimed:.0f} %"))
        held = INSIDE.get((group, part))
        if held:
            rest = seconds - sum(parts.get(key, 0.0) for key in held)
            rows.append((group, "  rest of it", f"{rest * 1e6:.1f}",
                         f"{100 * rest / untimed:.0f} %"))
    loop = parts.get(("loop", "step (timed)"), 0.0)
    inside = sum(parts.get(k, 0.0) for k in (("physics", "step"), ("control", "step"),
                                             ("control", "allocation"), ("loop", "probe"),
                                             ("loop", "measurement"),
                                             ("loop", "recording (telemetry included)")))
    rows.append(("loop", "  rest of it", f"{(loop - inside) * 1e6:.1f}",
                 f"{100 * (loop - inside) / untimed:.0f} %"))
    rows.append(("whole", "step, untimed", f"{untimed * 1e6:.1f}", "100 %"))
    return markdown_table(("group", "part", "per step [us]", "of the step"), rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default=str(ROOT / "configs" / "paper_scheme2.yaml"))
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--quick", action="store_true", help="0.2 s (a smoke test)")
    args = parser.parse_args(argv)
    duration = 0.2 if args.quick else args.duration
    print(f"# The budget of one closed-loop step\n\n{versions_line()}.")
    parts, untimed, steps = budget(args.config, duration)
    print(f"\n## The budget of one step ({args.config}, {duration:g} s, {steps} steps)\n")
    print(table(parts, untimed))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
