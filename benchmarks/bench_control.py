"""Cost of one physics step and of one 200 Hz control step, and the paper runs' speed.

1. Physics: one step of ``configs/paper_scheme2.yaml``'s integrator (velocity Verlet at
   5 ms, one dynamics evaluation: 4 hydrodynamic bodies, the floor and the wall) against
   the floor, Pinocchio's ``aba`` + ``computeJointJacobians`` on the same model (as in
   bench_physics.py).
2. Control: one step of the scheme-2 loop (``ControlLoop.__call__`` then
   ``Actuators.set_command``), split into the IK (3-level hierarchical QP, DAQP), force
   scheme 2 (eq. 14), the adaptive virtual-decomposition controller (eq. 21-30) and the
   thruster allocation (eq. 7); "rest of the loop" is the whole minus the parts (the
   end-effector Jacobian, eq. 31's switch, integrating the reference).  Timed at a
   realistic state: the scheme-2 run is simulated for ``--settle`` seconds (4 s: pushing
   on the floor and on the wall it hit at 3 s) and every part is called on the state and
   measurement reached there, with the controller's internal state of that instant.
3. Real-time factor of both paper runs (``configs/paper_scheme1.yaml`` and
   ``paper_scheme2.yaml``) end to end: ``Simulator.run`` (physics, control, sensors,
   actuators, recording), the configs' 20 s, without writing outputs.
4. The physics step inside the scheme-2 run (each step timed within ``Simulator.run``,
   between control steps) against the same steps alone (the run's own states, one after
   the other), round by round: how much colder a part runs in the loop.

All times in one run, cases interleaved round by round; ratios are medians of the ratios
per round.

    python benchmarks/bench_control.py            # about 15 s here
    python benchmarks/bench_control.py --quick    # everything once, tiny (smoke test)
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin
from common import ROOT, Stats, finite, header, interleaved, markdown_table, ratio

from uvms_pin.control import MotionReference
from uvms_pin.physics.integrators import integrators
from uvms_pin.physics.state import State
from uvms_pin.runner import build_simulator
from uvms_pin.sim.simulator import Controller, Measurement, Run, Simulator

SCHEME1 = ROOT / "configs" / "paper_scheme1.yaml"
SCHEME2 = ROOT / "configs" / "paper_scheme2.yaml"


def settle(config, duration: float) -> tuple[Run, Measurement]:
    """Simulate ``config`` for ``duration`` s; the run and its last measurement.

    The controller, actuators and sensors keep their state of that instant (the last
    control call was at t = duration).
    """
    sim = build_simulator(config)
    run = sim.start(duration=duration)
    while not run.done:
        run.advance(1000)
    run.data.probe.evaluate(run.q, run.v)  # contact forces at that state
    return run, run._measure(run.k * run.dt, run.q, run.v)


def step_cases(run: Run, m: Measurement) -> dict[str, Callable[[], object]]:
    """name -> callable: the floor, one evaluation, one physics step, the control parts."""
    sim = run.simulator
    system = sim.system
    loop = sim.controller
    model, data = system.model, system.model.createData()
    integrator, dt = run.data.integrator, sim.config.dt
    dyn = integrator.dynamics.workspace
    q, v = m.q_pin.copy(), m.v.copy()
    tau_applied = run.data.actuators.applied.copy()
    current = run.data.current.velocity

    J_pos = pin.computeFrameJacobian(loop.model, loop.model.createData(), m.q_pin,
                                     system.end_effector_frame,
                                     pin.LOCAL_WORLD_ALIGNED)[:3].copy()
    x_dot = J_pos @ m.v
    reference = MotionReference(loop.q_r.copy(), loop.zeta_r.copy(), loop.zeta_r_dot.copy())
    q_r0 = loop.q_r.copy()
    tau = loop.tau.copy()
    actuators = run.data.actuators

    def floor() -> None:
        pin.aba(model, data, q, v, tau_applied)
        pin.computeJointJacobians(model, data, q)

    def fresh_allocation(command: np.ndarray) -> None:
        # a run never repeats a closed-loop command; a repeated one would be skipped
        actuators._last_command = None
        actuators.set_command(command)

    def control_step() -> None:
        loop.q_r[:] = q_r0  # the same instant every call (the loop advances q_r)
        fresh_allocation(loop(m))

    return {
        "floor": floor,
        "evaluation": lambda: dyn.evaluate(q, v, tau_applied, current),
        "physics": lambda: integrator.step(q, v, dt),
        "control": control_step,
        # a new State per call: the same one would reuse its kinematics (Kinematics.update)
        "ik": lambda: loop.ik.solve(State(m.q_pin, m.v, m.t)),
        "daqp": loop.ik._daqp_call,  # the problem the last solve loaded
        "force": lambda: loop.force.compute(m, J_pos, x_dot, loop.f_desired, loop.period),
        "motion": lambda: loop.motion.compute(m, reference, loop.period),
        "allocation": lambda: fresh_allocation(tau),
    }


#: dynamics evaluations per step of each integrator
EVALUATIONS = {name: cls.evaluations for name, cls in integrators().items()}

LABELS = {
    "floor": "floor: aba + computeJointJacobians",
    "evaluation": "one dynamics evaluation (eq. 9-10)",
    "physics": "physics step",
    "control": "control step (scheme 2 loop + allocation)",
    "ik": "- IK: 3-level HQP (daqp-hierarchical)",
    "daqp": "  - of which DAQP's solve alone",
    "force": "- force scheme 2 (eq. 14)",
    "motion": "- motion: adaptive VD (eq. 21-30)",
    "allocation": "- allocation (Actuators.set_command)",
    "rest": "- rest of the loop (Jacobian, eq. 31, reference)",
}


def physics_label(sim: Simulator) -> str:
    """'physics step (verlet, 5 ms: 1 evaluation)' for the simulator's settings."""
    integ = sim.config.integrator
    n = EVALUATIONS.get(integ, 0)
    return (f"physics step ({integ}, {sim.config.dt * 1e3:g} ms: {n} evaluation"
            f"{'s' if n != 1 else ''})")


def step_table(samples: dict[str, list[float]], physics: str = LABELS["physics"]) -> str:
    """Markdown table: time, / floor, / physics step, for each case (and the rest)."""
    parts = ("ik", "force", "motion", "allocation")
    samples = dict(samples)
    samples["rest"] = [c - sum(samples[p][i] for p in parts)
                       for i, c in enumerate(samples["control"])]
    rows = []
    for key, label in LABELS.items():
        t = samples[key]
        label = physics if key == "physics" else label
        rows.append((label, Stats.of(t).us(), ratio(t, samples["floor"]).x(1),
                     ratio(t, samples["physics"]).x(3)))
    return markdown_table(("what", "time [us]", "/ floor", "/ physics step"), rows)


def real_time_factors(duration: float | None, repeat: int) -> tuple[str, list[float]]:
    """Markdown table of both paper runs end to end; and the median RTFs."""
    walls: dict[str, list[float]] = {"scheme1": [], "scheme2": []}
    sims = {"scheme1": build_simulator(SCHEME1), "scheme2": build_simulator(SCHEME2)}
    for _ in range(repeat):
        for name, sim in sims.items():  # interleaved
            walls[name].append(sim.run(duration=duration).meta["wall_time_s"])
    rows, rtfs = [], []
    for name, sim in sims.items():
        cfg = sim.config
        dur = cfg.duration if duration is None else duration
        n_steps = round(dur / cfg.dt)
        wall = Stats.of(walls[name])
        rtf = Stats(dur / wall.median, dur / wall.max, dur / wall.min)
        per_step = Stats(wall.median / n_steps, wall.min / n_steps, wall.max / n_steps)
        rtfs.append(rtf.median)
        rows.append((f"paper_{name} ({sim.system.config.control.force_scheme.name} + "
                     f"{sim.system.config.control.motion_controller.name})",
                     f"{dur:g}", f"{wall.median:.2f} ({wall.min:.2f}-{wall.max:.2f})",
                     rtf.x(2), per_step.us(0)))
    table = markdown_table(("run", "simulated [s]", "wall [s]", "real-time factor",
                            "per 5 ms step [us]"), rows)
    return table, rtfs


class _HeldZero(Controller):
    """A controller that returns zeros: the loop without the control step's work."""

    def __init__(self, nv: int) -> None:
        self.tau = np.zeros(nv)

    def reset(self, state, period: float) -> None:
        pass

    def __call__(self, measurement) -> np.ndarray:
        return self.tau


def in_loop_against_alone(rounds: int, duration: float) -> tuple[str, dict[str, list[float]]]:
    """Markdown table: the physics step timed inside a scheme-2 run and alone at the run's
    states, per round, with the scheme-2 loop and with a controller holding zero."""
    clock = time.perf_counter
    controllers = {"scheme-2 loop": None, "held zero": None}
    rows, ratios = [], {name: [] for name in controllers}
    sims = {name: build_simulator(SCHEME2) for name in controllers}
    sims["held zero"].controller = _HeldZero(sims["held zero"].system.nv)
    for k in range(rounds):
        for name, sim in sims.items():
            run = sim.start(duration=duration)
            step = run.data.integrator.step
            inside: list[float] = []

            def timed_step(q, v, dt, step=step, inside=inside):
                t0 = clock()
                out = step(q, v, dt)
                inside.append(clock() - t0)
                return out

            run.data.integrator.step = timed_step
            while not run.done:
                run.advance(1000)
            result = run.result()
            t_in = statistics.median(inside[len(inside) // 4:])
            alone = []
            for i in range(len(result.t) // 4, len(result.t) - 1, 4):
                q, v = result.q_pin[i].copy(), result.v[i].copy()
                t0 = clock()
                for _ in range(5):
                    step(q, v, sim.config.dt)
                alone.append((clock() - t0) / 5)
            t_alone = statistics.median(alone)
            ratios[name].append(t_in / t_alone)
            rows.append((str(k + 1), name, f"{t_in * 1e6:.1f}", f"{t_alone * 1e6:.1f}",
                         f"{t_in / t_alone:.2f}"))
    table = markdown_table(("round", "controller", "in the run [us]", "alone [us]", "ratio"),
                           rows)
    return table, ratios


def main(argv: list[str] | None = None) -> int:
    """Print the physics/control step table and the paper runs' real-time factors."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="everything once, tiny")
    parser.add_argument("--repeat", type=int, default=25, help="rounds of the step timing")
    parser.add_argument("--number", type=int, default=200, help="calls per round and case")
    parser.add_argument("--settle", type=float, default=4.0,
                        help="simulated seconds of scheme 2 before timing [s]")
    parser.add_argument("--runs", type=int, default=3, help="repeats of each paper run")
    args = parser.parse_args(argv)
    if args.quick:
        repeat, number, settle_s, runs, duration = 1, 1, 0.1, 1, 0.1
    else:
        repeat, number, settle_s, runs, duration = (args.repeat, args.number, args.settle,
                                                    args.runs, None)

    print(header("bench_control: physics step, control step, paper runs", repeat, number))
    run, m = settle(SCHEME2, settle_s)
    sim = run.simulator
    f = run.data.probe.contact.forces
    print(f"\n## One physics step and one control step (scheme 2 at t = {m.t:g} s)\n")
    print("State: " + ", ".join(f"{name} force {np.linalg.norm(fi):.1f} N"
                                for name, fi in zip(sim.system.contacts.names, f, strict=True))
          + f"; IK solver {sim.controller.ik.solver}.\n")
    samples = interleaved(step_cases(run, m), number, repeat)
    print(step_table(samples, physics_label(sim)))

    print("\n## Real-time factor of the paper runs (Simulator.run, no output files)\n")
    table, rtfs = real_time_factors(duration, runs)
    print(table)

    print("\n## The physics step inside the scheme-2 run against alone (same states)\n")
    table, ratios = in_loop_against_alone(1 if args.quick else 5, 0.1 if args.quick else 2.0)
    print(table)
    print()
    for name, r in ratios.items():
        print(f"- {name}: median ratio {statistics.median(r):.2f}")
    ok = (finite([t for s in samples.values() for t in s]) and finite(rtfs)
          and finite([x for r in ratios.values() for x in r]))
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
