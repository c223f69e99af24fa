"""How the physics step and the virtual-decomposition controller grow with the number of joints.

Planar chains of n = 3, 6, 12, 24 revolute joints (about body y, 0.5 m, 5 kg links) on the
case-study vehicle, from ``bench_motion.chain_urdf``, loaded with hydrodynamics estimated
from the collision shapes on every body (added mass, damping, buoyancy) and a floor plane
1 cm into which the tip presses (the contact is active).  At a random state, per n:

* the floor: Pinocchio's ``aba`` + ``computeJointJacobians`` (as in bench_physics.py);
* one physics step with the default settings (``Integrator.step``; velocity Verlet at
  5 ms, one dynamics evaluation);
* one step of the adaptive virtual-decomposition controller (eq. 21-30; restoring
  regressor, 4 parameters per body, as in ``configs/paper_scheme2.yaml``).

The exponent k of t ~ n^k is fitted by least squares on log t against log n (medians).
The cases are timed interleaved, round by round, in one run.

    python benchmarks/bench_scaling.py            # about 15 s here
    python benchmarks/bench_scaling.py --quick    # n = 3 and 6, each once (smoke test)
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin
from bench_motion import chain_urdf
from common import Stats, finite, fit_exponent, header, interleaved, markdown_table, ratio

import uvms_pin
from uvms_pin.control import MotionReference, make_motion_controller
from uvms_pin.physics import kinematics as kin
from uvms_pin.sim.simulator import Measurement, Simulator

JOINTS = (3, 6, 12, 24)
CASES = ("floor", "physics", "vd")


def chain_system(n: int, folder: Path, rng: np.random.Generator
                 ) -> tuple[uvms_pin.System, Measurement, MotionReference]:
    """The n-joint chain with hydrodynamics and an active floor; a state and a reference."""
    path = folder / f"chain{n}.urdf"
    path.write_text(chain_urdf(n))
    eta = np.array([0.1, -0.05, 0.02, 0.2, -0.1, 0.05])
    q = rng.uniform(-0.8, 0.8, n)
    q_pin = kin.paper_to_pin_q(eta, q)
    cfg = {"name": f"chain{n}", "system": {
        "vehicle": {"urdf": str(path)}, "end_effector": "end_effector",
        "hydrodynamics": {"fluid_density": 1025.0, "estimate_missing": True}}}
    tip_z = uvms_pin.load_system(cfg).end_effector_position(
        uvms_pin.State(q_pin, np.zeros(6 + n)))[2]
    cfg["system"]["contacts"] = [{"name": "floor", "point": [0.0, 0.0, tip_z - 0.01],
                                  "normal": [0.0, 0.0, 1.0], "stiffness": 1.0e4}]
    system = uvms_pin.load_system(cfg)
    nv = system.nv
    m = Measurement(0.0, q_pin, rng.normal(0.0, 0.1, nv), np.zeros(3))
    ref = MotionReference(kin.paper_to_pin_q(np.zeros(6), q + 0.05),
                          rng.normal(0.0, 0.05, nv), rng.normal(0.0, 0.05, nv))
    return system, m, ref


def cases_for(system: uvms_pin.System, m: Measurement, ref: MotionReference
              ) -> tuple[dict, str]:
    """name -> callable for the floor, one physics step and one VD step; the physics
    step's label (integrator, dt)."""
    model, data = system.model, system.model.createData()
    q, v = m.q_pin, m.v
    tau = np.zeros(system.nv)
    sim = Simulator(system)
    run = sim.start()
    run.data.actuators.set_command(tau)
    vd = make_motion_controller(system, "virtual_decomposition")
    dt = sim.config.dt
    integrator = run.data.integrator

    def floor() -> None:
        pin.aba(model, data, q, v, tau)
        pin.computeJointJacobians(model, data, q)

    cases = {"floor": floor, "physics": lambda: integrator.step(q, v, dt),
             "vd": lambda: vd.compute(m, ref, 0.005)}
    return cases, f"physics step ({sim.config.integrator}, {dt * 1e3:g} ms)"


def main(argv: list[str] | None = None) -> int:
    """Print the per-n table and the fitted exponents."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="n = 3 and 6, each once")
    parser.add_argument("--repeat", type=int, default=25, help="rounds")
    parser.add_argument("--number", type=int, default=200, help="calls per round and case")
    parser.add_argument("--joints", type=int, nargs="+", default=list(JOINTS))
    args = parser.parse_args(argv)
    repeat, number = (1, 1) if args.quick else (args.repeat, args.number)
    joints = [3, 6] if args.quick else args.joints
    rng = np.random.default_rng(0)

    print(header("bench_scaling: physics step and VD controller against the number of joints",
                 repeat, number))
    medians: dict[str, list[float]] = {c: [] for c in CASES}
    rows = []
    physics = "physics step"
    with tempfile.TemporaryDirectory() as tmp:
        for n in joints:
            system, m, ref = chain_system(n, Path(tmp), rng)
            cases, physics = cases_for(system, m, ref)
            s = interleaved(cases, number, repeat)
            for c in CASES:
                medians[c].append(Stats.of(s[c]).median)
            f = system.contact_forces(uvms_pin.State(m.q_pin, m.v))[0]  # at the timed state
            rows.append((n, 6 + n, len(system.hydro.bodies), f"{np.linalg.norm(f):.0f}",
                         Stats.of(s["floor"]).us(), Stats.of(s["physics"]).us(),
                         Stats.of(s["vd"]).us(), ratio(s["physics"], s["floor"]).x(1),
                         ratio(s["vd"], s["physics"]).x(2)))
    print("\n## One step [us] against the number of joints n\n")
    print(markdown_table(("n", "dofs", "hydro bodies", "floor force [N]", "floor (aba + jac)",
                          physics, "VD step", "physics / floor",
                          "VD / physics"), rows))
    print(f"\nFitted exponent k of t ~ n^k (least squares on log-log, n = {joints}, medians):\n")
    names = {"floor": "floor (aba + computeJointJacobians)", "physics": physics,
             "vd": "virtual decomposition (restoring)"}
    exp_rows = []
    for c in CASES:
        t = medians[c]
        exp_rows.append((names[c], f"{fit_exponent(joints, t):.2f}",
                         f"{t[-1] / t[-2]:.2f} (n {joints[-2]} -> {joints[-1]})"))
    print(markdown_table(("what", "k", "t(last) / t(previous)"), exp_rows))
    return 0 if all(finite(t) for t in medians.values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
