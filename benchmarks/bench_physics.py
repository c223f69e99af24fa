"""Physics step cost against Pinocchio's floor, and the default settings' accuracy.

    python benchmarks/bench_physics.py            # full run (about a minute)
    python benchmarks/bench_physics.py --quick    # each measurement once (smoke test)

Measured side by side in one run; ratios are what to read, since absolute times on a
shared machine are noise.  The floor is Pinocchio's ``aba`` plus ``computeJointJacobians``
on the same model, called from Python.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import uvms_pin
from uvms_pin.config import SimulationConfig
from uvms_pin.physics.integrators import integrators
from uvms_pin.sim.simulator import Simulator

ROOT = Path(__file__).resolve().parent.parent


def timed(fn, number: int, repeat: int) -> tuple[float, float, float]:
    """(median, min, max) seconds per call over ``repeat`` batches of ``number`` calls."""
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        samples.append((time.perf_counter() - t0) / number)
    return statistics.median(samples), min(samples), max(samples)


def case_study_system(with_contact: bool = True) -> uvms_pin.System:
    cfg = dict(uvms_pin.load_config(ROOT / "configs" / "paper_release.yaml").raw)
    system = dict(cfg["system"])
    system["vehicle"] = {"urdf": str(ROOT / "urdf" / "uvms_paper.urdf")}
    if with_contact:
        system["contacts"] = [{"name": "floor", "point": [0, 0, 10.9], "normal": [0, 0, 1],
                               "stiffness": 1.0e4}]
    cfg["system"] = system
    return uvms_pin.load_system(cfg)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    number, repeat = (1, 1) if args.quick else (2000, 7)
    system = case_study_system()
    dyn = system.new_dynamics()
    state = system.initial_state()
    q, v = state.q_pin.copy(), state.v.copy() + 0.05
    tau = np.zeros(system.nv)
    current = np.array([0.1, 0.0, 0.0])
    model, data = system.model, system.model.createData()

    def floor():
        pin.aba(model, data, q, v, tau)
        pin.computeJointJacobians(model, data, q)

    dmodel, ddata, zero = dyn.model, dyn.model.createData(), np.zeros(system.nv)
    tip = system.end_effector_frame

    def pinocchio_calls():
        """The Pinocchio calls one evaluation makes, with nothing around them."""
        pin.forwardKinematics(dmodel, ddata, q, v, zero)
        pin.updateFramePlacements(dmodel, ddata)
        pin.computeJointJacobians(dmodel, ddata)
        for fid in dyn.frame_ids:
            pin.getFrameJacobian(dmodel, ddata, fid, pin.LOCAL)
            pin.getFrameAcceleration(dmodel, ddata, fid, pin.LOCAL)
        pin.rnea(dmodel, ddata, q, v, zero, dyn.fext)
        pin.getFrameJacobian(dmodel, ddata, tip, pin.LOCAL_WORLD_ALIGNED)
        pin.crba(dmodel, ddata, q)
        pin.cholesky.decompose(dmodel, ddata)
        pin.cholesky.solve(dmodel, ddata, zero)

    rows = [("floor: aba + computeJointJacobians", timed(floor, number, repeat))]
    rows.append(("the Pinocchio calls of one evaluation, alone",
                 timed(pinocchio_calls, number, repeat)))
    rows.append(("uvms_pin: one dynamics evaluation (4 bodies, contact)",
                 timed(lambda: dyn.evaluate(q, v, tau, current), number, repeat)))
    for integrator in integrators():
        run = Simulator(system, config=SimulationConfig(dt=5e-3, integrator=integrator)).start()
        run.data.actuators.set_command(tau)
        rows.append((f"uvms_pin: one {integrator} step",
                     timed(lambda s=run.data.integrator: s.step(q, v, 5e-3), number, repeat)))
    base = rows[0][1][0]
    print(f"{'what':58s} {'median us':>10s} {'min':>8s} {'max':>8s} {'/ floor':>8s}")
    for name, (med, lo, hi) in rows:
        print(f"{name:58s} {med * 1e6:10.1f} {lo * 1e6:8.1f} {hi * 1e6:8.1f} "
              f"{med / base:8.1f}")

    # accuracy and real-time factor of the settings, against RK4 at 0.1 ms
    duration = 0.5 if args.quick else 10.0
    default = SimulationConfig()
    cases = {"released": (uvms_pin.load_system(ROOT / "configs" / "paper_release.yaml"),
                          ((1e-3, "semi_implicit_euler"), (1e-3, "verlet"), (5e-3, "rk2"),
                           (default.dt, default.integrator), (5e-3, "rk4"))),
             "tip on a floor": (case_study_system(),
                                ((1e-3, "verlet"), (default.dt, default.integrator)))}
    refs = {name: Simulator(system, config=SimulationConfig(duration=duration, dt=1e-4,
                                                            integrator="rk4")).run()
            for name, (system, _) in cases.items()}
    print(f"\nend-effector error against RK4 at 0.1 ms over {duration} s (paper_release: "
          "released at eq. 35; tip on a floor: the same with a k = 1e4 N/m floor at "
          "z = 10.9 m, in contact)")
    print(f"{'case':16s} {'settings':32s} {'max error mm':>13s} "
          f"{'real-time factor, median (min-max)':>36s}")
    rounds = 1 if args.quick else 3
    errors, factors = {}, {}
    for _ in range(rounds):  # interleaved, so that a burst of load hits every setting alike
        for name, (system, settings) in cases.items():
            for dt, integrator in settings:
                res = Simulator(system, config=SimulationConfig(duration=duration, dt=dt,
                                                                integrator=integrator)).run()
                key = name, dt, integrator
                errors[key] = np.abs(res.x_ee - refs[name].x_ee).max() * 1e3
                factors.setdefault(key, []).append(res.meta["real_time_factor"])
    for (name, dt, integrator), f in factors.items():
        tag = " (default)" if (dt, integrator) == (default.dt, default.integrator) else ""
        print(f"{name:16s} {integrator + f' {dt * 1e3:g} ms' + tag:32s} "
              f"{errors[name, dt, integrator]:13.4f} "
              f"{statistics.median(f):18.1f} ({min(f):.1f}-{max(f):.1f})")


if __name__ == "__main__":
    main()
