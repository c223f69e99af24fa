"""Time one IK solve of three stacks on the paper's UVMS (9 dof), W = blockdiag{10 I_6, I_3}.

* "case study" (eq. 34): end-effector position (primary), roll/pitch in +-10 deg
  (secondary, range), q_2 away from 0 (tertiary, range); state of eq. 35;
* "issue 17": three equality levels, end-effector position, roll and pitch, q_2;
* "4 levels": end-effector position; roll/pitch range; joint-1 range (active); q_2 range.

The default solver is ``uvms_pin.ik.DEFAULT_SOLVER`` (the config schema's default).

Timed, each from the state to zeta_d (kinematics included):

* the closed form (eq. 15 generalised, :class:`~uvms_pin.ik.NullspaceIK`);
* the HQP with DAQP's hierarchical mode and the per-level cascade with every installed
  qpsolvers back end (:class:`~uvms_pin.ik.HqpIK`);
* pink's ``solve_ik`` (pip package ``pin-pink``) on the same model with the primary task
  only (a FrameTask with zero orientation cost), if pink is installed: pink solves one
  weighted QP, not a hierarchy, so it is a reference for the QP-building overhead.

Usage::

    python benchmarks/bench_ik.py            # 2000 timed solves each (after warm-up)
    python benchmarks/bench_ik.py --quick    # each solver once (smoke test)
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import uvms_pin
from uvms_pin import ik

ROOT = Path(__file__).resolve().parents[1]


def _time(fn, n: int, warmup: int) -> list[float]:
    for _ in range(warmup):
        fn()
    out = []
    clock = time.perf_counter_ns
    for _ in range(n):
        t0 = clock()
        fn()
        out.append((clock() - t0) * 1e-3)
    return out


def _pink_case(system, state):
    """pink's solve_ik on the same model and primary task, or None if pink is missing."""
    try:
        import pink
        from pink.tasks import FrameTask
    except ImportError:
        return None
    import pinocchio as pin

    model = system.model
    data = model.createData()
    frame = model.frames[system.end_effector_frame].name
    task = FrameTask(frame, position_cost=1.0, orientation_cost=0.0)
    config = pink.Configuration(model, data, state.q_pin)
    target = config.get_transform_frame_to_world(frame).copy()
    target.translation = np.array([2.21, 0.0, target.translation[2]])
    task.set_target(target)
    q = state.q_pin
    solver = "daqp"

    def solve():
        config.update(q)  # forward kinematics + Jacobians, as the other solvers do
        return pink.solve_ik(config, [task], dt=1.0, solver=solver, damping=1e-12)

    del pin
    return solve


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="run each solver once")
    parser.add_argument("-n", type=int, default=2000, help="timed solves per solver")
    args = parser.parse_args(argv)
    n, warmup = (1, 0) if args.quick else (args.n, 200)

    system = uvms_pin.load_system(ROOT / "configs" / "paper_case_study.yaml")
    state = system.initial_state()
    weights = ik.paper_weights(system)
    z0 = float(system.initial_state().eta[2])
    deg = np.pi / 180.0
    stacks = {
        "case study": ik.case_study_levels(system),
        "issue 17 (3 equality levels)": [ik.EndEffectorPositionTask((2.21, 0.0, z0), 2.0),
                                         ik.RollPitchTask((0.0, 0.0)),
                                         ik.JointTask(1, -1.2)],
        "4 levels with range tasks": [ik.EndEffectorPositionTask((2.21, 0.0, z0), 2.0),
                                      ik.RollPitchRangeTask(10 * deg, margin=deg),
                                      ik.JointRangeTask(0, 0.9, 1.5),
                                      ik.JointAvoidTask(1, 20 * deg)],
    }
    for title, levels in stacks.items():
        _table(title, system, state, weights, levels, n, warmup)
    return 0


def _table(title, system, state, weights, levels, n, warmup) -> None:

    cases: list[tuple[str, object]] = [
        ("closed form (eq. 15, augmented)", ik.NullspaceIK(system, levels, weights=weights).solve),
    ]
    for name in ik.available_solvers():
        label = "HQP daqp hierarchical" if name == "daqp-hierarchical" else f"HQP cascade {name}"
        if name == ik.DEFAULT_SOLVER:
            label += " (default)"
        cases.append((label, ik.HqpIK(system, levels, weights=weights, solver=name).solve))
    ref = cases[0][1](state).zeta_d
    rows = []
    for label, solve in cases:
        res = solve(state)
        err = float(np.max(np.abs(res.zeta_d - ref)))
        # a new State per call, as in a run (the same one would reuse its kinematics)
        t = _time(lambda s=solve: s(type(state)(state.q_pin, state.v, state.t)), n, warmup)
        rows.append((label, t, f"{err:.1e}"))
    pink_solve = _pink_case(system, state)
    if pink_solve is not None:
        pink_solve()
        rows.append(("pink solve_ik (primary task only)", _time(pink_solve, n, warmup), "n/a"))
    else:
        print("pink (pip install pin-pink) is not installed: skipped.", file=sys.stderr)

    base = statistics.median(rows[0][1])
    print(f"\n{title}: one solve, {n} runs each "
          f"(numpy {np.__version__}, pinocchio {uvms_pin.sim.system.pin.__version__})")
    head = f"| {'solver':36s} | median us | min us | max us | ratio | max abs diff |"
    print(head)
    print("|" + "|".join("-" * (len(c)) for c in head.split("|")[1:-1]) + "|")
    for label, t, err in rows:
        med = statistics.median(t)
        print(f"| {label:36s} | {med:9.1f} | {min(t):6.1f} | {max(t):6.1f} | "
              f"{med / base:5.2f} | {err:>12s} |")


if __name__ == "__main__":
    raise SystemExit(main())
