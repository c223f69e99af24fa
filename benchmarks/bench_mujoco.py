"""The paper's 9-dof UVMS in MuJoCo (ellipsoid fluid model) beside uvms_pin: step cost and
real-time factor at 1 ms and 5 ms.

The MJCF is built from ``urdf/uvms_paper.urdf`` (masses, inertias, joint placements and
collision shapes): the 2 x 1 x 0.5 m box vehicle on a free joint, three 1 m links on hinges
about body y, the arm's base at (1, 0, 0) m.  Every geom has ``fluidshape="ellipsoid"``;
``option density="1025" viscosity="0.00108"`` (sea water).  The world keeps uvms_pin's NED
axes (``gravity="0 0 9.81"``); the start is eq. 35, and a small sphere at the tip presses
a frictionless floor (condim 1, ``solref`` for about 1e4 N/m: :func:`floor_solref`), as in
bench_physics.py's case (floor at z = 0.9 m, k = 1e4 N/m).  No input (released).

MuJoCo has no buoyancy.  It is emulated with ``gravcomp``, which acts at a body's centre
of mass: a link (CoB = CoM) gets gravcomp = rho V / m; the vehicle (CoB 5 cm above its
CoM) puts half its mass on a welded child body at its CoB carrying gravcomp = rho V / m_b,
the rest keeping the total mass, CoM and inertia, so that buoyancy gives its restoring
moment too.  Which terms each model has: the table printed at the end (and
docs/benchmarks.md).  A check of the MJCF: with the fluid forces off in both (MuJoCo
density 0; uvms_pin with weight and buoyancy only), no contact, RK4 at 1 ms, the tips are
compared over 1 s.

Timed side by side in one run: one step (``mujoco.mj_step`` / ``Integrator.step``) per
integrator and time step, cases interleaved; and a run of ``--duration`` simulated seconds
(a Python loop of mj_step that records qpos / ``Simulator.run``) for the real-time factor.

    python benchmarks/bench_mujoco.py            # about 30 s here
    python benchmarks/bench_mujoco.py --quick    # each once, tiny (smoke test)

Needs ``pip install mujoco`` (the ``bench`` extra); says so and exits 0 without it.
"""

from __future__ import annotations

import argparse
import math
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable

import numpy as np
import pinocchio as pin
from common import ROOT, Stats, finite, header, interleaved, markdown_table, ratio

import uvms_pin
from uvms_pin.config import SimulationConfig
from uvms_pin.sim.simulator import Simulator

URDF = ROOT / "urdf" / "uvms_paper.urdf"
RHO = 1025.0          # [kg/m^3] sea water, as the configs
VISCOSITY = 1.08e-3   # [Pa s] sea water at about 20 C
FLOOR_Z = 0.9         # [m] as bench_physics.case_study_system
STIFFNESS = 1.0e4     # [N/m] the paper's k
TIP_RADIUS = 0.005    # [m] the sphere that touches the floor (uvms_pin: a point)
DTS = (1e-3, 5e-3)
MJ_INTEGRATORS = ("Euler", "implicitfast", "RK4")
OUR_INTEGRATORS = ("semi_implicit_euler", "verlet", "rk2", "rk4")
DEFAULT = SimulationConfig().integrator  # the column of ratios divides by this one

TERMS = (
    ("rigid-body dynamics", "Pinocchio: crba + rnea, sparse Cholesky",
     "MuJoCo: CRB mass matrix, sparse factorisation"),
    ("added mass in M (-M_A nu_dot)", "yes: sum_b J_b^T M_A,b J_b folded into M",
     "no: the added-mass term gets no acceleration, M is rigid-body only"),
    ("added-mass Coriolis C_A(nu) nu", "yes, per body (6x6 M_A from the shape)",
     "yes: velocity-only virtual-mass/inertia forces (diagonal, ellipsoid)"),
    ("linear damping", "yes, per body", "viscous resistance (Stokes, from viscosity)"),
    ("quadratic damping", "yes, per body", "blunt, slender and angular drag"),
    ("lift", "no", "Kutta and Magnus lift"),
    ("buoyancy", "yes, per body at its centre of buoyancy",
     "none; emulated here with gravcomp (at the CoB: see the module doc)"),
    ("ocean current", "yes (relative velocity in damping and added mass)",
     "option wind (relative velocity in the fluid forces); zero here"),
    ("contact", "compliant frictionless planes f = k delta (eq. 11-12), explicit",
     "soft constraint (solref -k -c), condim 1, constraint solver"),
)


def _floats(text: str | None, default: str = "0 0 0") -> list[float]:
    return [float(x) for x in (text or default).split()]


def _fmt(values) -> str:
    rounded = np.round(np.asarray(values, dtype=float), 12) + 0.0  # no "-0"
    return " ".join(f"{float(x):.9g}" for x in rounded)


def _geom(link: ET.Element, extra: str) -> tuple[str, float, np.ndarray]:
    """The MJCF geom of a URDF link's collision shape, its volume and its centroid (the
    centre of buoyancy)."""
    coll = link.find("collision")
    origin = coll.find("origin")
    xyz = np.array(_floats(origin.get("xyz") if origin is not None else None))
    rpy = _floats(origin.get("rpy") if origin is not None else None)
    box, cyl = coll.find("geometry/box"), coll.find("geometry/cylinder")
    if box is not None:
        size = np.array(_floats(box.get("size")))
        quat = pin.Quaternion(pin.rpy.rpyToMatrix(*rpy))
        return (f'<geom type="box" size="{_fmt(size / 2)}" pos="{_fmt(xyz)}" '
                f'quat="{_fmt([quat.w, quat.x, quat.y, quat.z])}" {extra}/>', float(size.prod()),
                xyz)
    if cyl is not None:
        r, length = float(cyl.get("radius")), float(cyl.get("length"))
        axis = pin.rpy.rpyToMatrix(*rpy)[:, 2]
        ends = np.concatenate([xyz - 0.5 * length * axis, xyz + 0.5 * length * axis])
        return (f'<geom type="cylinder" size="{r:.9g}" fromto="{_fmt(ends)}" {extra}/>',
                math.pi * r * r * length, xyz)
    raise ValueError(f"link {link.get('name')}: expected a box or cylinder collision shape")


def mjcf(urdf_path=URDF, floor_z: float = FLOOR_Z, solref: tuple[float, float] = (-200.0, -3.0)
         ) -> str:
    """MJCF text of the URDF's serial UVMS (free-flying root, revolute chain, fixed tip).

    ``solref`` is the floor contact's (-stiffness, -damping) in MuJoCo's units, which are
    accelerations: see :func:`floor_solref`.
    """
    robot = ET.parse(urdf_path).getroot()
    links = {lk.get("name"): lk for lk in robot.findall("link")}
    children = {j.find("parent").get("link"): j for j in robot.findall("joint")}
    parents = {j.find("child").get("link") for j in robot.findall("joint")}
    root = next(name for name in links if name not in parents)
    fluid = 'fluidshape="ellipsoid" contype="0" conaffinity="0"'

    def body(name: str, pos, joint_xml: str, depth: int) -> str:
        link = links[name]
        inertial = link.find("inertial")
        mass = float(inertial.find("mass").get("value"))
        com = np.array(_floats(inertial.find("origin").get("xyz")))
        it = inertial.find("inertia")
        inertia = np.array([[float(it.get(f"i{a}{b}" if a <= b else f"i{b}{a}", 0.0))
                             for b in "xyz"] for a in "xyz"])
        geom, volume, cob = _geom(link, fluid)
        pad = "  " * depth
        inner = [f"{pad}  {joint_xml}", *_buoyant_inertial(mass, com, inertia, volume, cob,
                                                           name, pad + "  "), f"{pad}  {geom}"]
        joint = children.get(name)
        while joint is not None:
            origin = _floats(joint.find("origin").get("xyz"))
            child = joint.find("child").get("link")
            if joint.get("type") == "revolute":
                axis = _floats(joint.find("axis").get("xyz"))
                inner.append(body(child, origin, f'<joint name="{joint.get("name")}" '
                                  f'type="hinge" axis="{_fmt(axis)}"/>', depth + 1))
                break
            # fixed: the tip; a small sphere at its origin touches the floor
            inner.append(f'{pad}  <site name="tip" pos="{_fmt(origin)}"/>')
            inner.append(f'{pad}  <geom name="tip" type="sphere" size="{TIP_RADIUS}" '
                         f'pos="{_fmt(origin)}" mass="0" contype="1" conaffinity="0" '
                         f'condim="1" fluidshape="none"/>')
            joint = children.get(child)
        gravcomp = RHO * volume / mass if np.allclose(com, cob) else 0.0
        return "\n".join([f'{pad}<body name="{name}" pos="{_fmt(pos)}" '
                          f'gravcomp="{gravcomp:.9g}">', *inner, f"{pad}</body>"])

    return f"""<mujoco model="{robot.get('name')}">
  <!-- built from {urdf_path.name} by benchmarks/bench_mujoco.py; NED axes (z down) -->
  <option timestep="0.005" density="{RHO}" viscosity="{VISCOSITY}" gravity="0 0 9.81"/>
  <worldbody>
    <!-- floor: free space at z < {floor_z} (plane normal -z) -->
    <geom name="floor" type="plane" size="0 0 1" pos="0 0 {floor_z}" quat="0 1 0 0"
          contype="0" conaffinity="1" condim="1" solref="{_fmt(solref)}"/>
{body(root, [0, 0, 0], "<freejoint/>", 2)}
  </worldbody>
</mujoco>
"""


def _shift(d: np.ndarray) -> np.ndarray:
    """Parallel-axis term |d|^2 I - d d^T (per unit mass)."""
    return float(d @ d) * np.eye(3) - np.outer(d, d)


def _buoyant_inertial(mass: float, com: np.ndarray, inertia: np.ndarray, volume: float,
                      cob: np.ndarray, name: str, pad: str) -> list[str]:
    """MJCF lines for a body's inertia, with its buoyancy rho V g emulated by gravcomp.

    gravcomp acts at a body's centre of mass.  When the centre of buoyancy is the centre
    of mass, the body gets gravcomp = rho V / m (the caller's).  Otherwise half the mass
    goes to a welded child body at the centre of buoyancy carrying gravcomp = rho V / m_b,
    and the rest keeps the same total mass, centre of mass and inertia (parallel axes), so
    that buoyancy also gives its restoring moment.
    """
    if np.allclose(com, cob):
        return [f'{pad}<inertial pos="{_fmt(com)}" mass="{mass:.9g}" '
                f'fullinertia="{_fmt(_full(inertia))}"/>']
    m_b = 0.5 * mass
    m_p = mass - m_b
    c_p = (mass * com - m_b * cob) / m_p
    i_b = 1e-6 * np.eye(3)
    i_p = inertia - m_p * _shift(c_p - com) - m_b * _shift(cob - com) - i_b
    if np.linalg.eigvalsh(i_p).min() <= 0:
        raise ValueError(f"link {name}: cannot split the inertia to put buoyancy at the CoB")
    return [f'{pad}<inertial pos="{_fmt(c_p)}" mass="{m_p:.9g}" '
            f'fullinertia="{_fmt(_full(i_p))}"/>',
            f'{pad}<body name="{name}_buoyancy" pos="{_fmt(cob)}" '
            f'gravcomp="{RHO * volume / m_b:.9g}">',
            f'{pad}  <inertial pos="0 0 0" mass="{m_b:.9g}" diaginertia="1e-6 1e-6 1e-6"/>',
            f"{pad}</body>"]


def _full(i: np.ndarray) -> list[float]:
    """MJCF fullinertia order: ixx iyy izz ixy ixz iyz."""
    return [i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]


def floor_solref(mujoco, qpos0: np.ndarray, stiffness: float = STIFFNESS,
                 zeta: float = 0.1) -> tuple[float, float]:
    """MuJoCo's (-k, -b) giving about ``stiffness`` [N/m] at the tip at ``qpos0``.

    MuJoCo's direct solref is in acceleration units (per unit of the contact's effective
    mass): k = stiffness / m_eff with m_eff = 1 / (J_z M^-1 J_z^T) at the tip (rigid-body
    M); b gives the damping ratio ``zeta`` (uvms_pin's plane has none; MuJoCo needs some).
    """
    model = mujoco.MjModel.from_xml_string(mjcf())
    data = mujoco.MjData(model)
    data.qpos[:] = qpos0
    mujoco.mj_forward(model, data)
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jacp, jacr, model.site("tip").id)
    x = np.zeros((1, model.nv))
    mujoco.mj_solveM(model, data, x, jacp[2:3].copy())
    m_eff = 1.0 / float(jacp[2] @ x[0])
    k = stiffness / m_eff
    return -k, -2.0 * zeta * math.sqrt(k)


def initial_qpos(system: uvms_pin.System) -> np.ndarray:
    """MuJoCo qpos of the system's initial state (eq. 35): quaternion w first."""
    q = system.initial_state().q_pin
    return np.concatenate([q[:3], [q[6], q[3], q[4], q[5]], q[7:]])


def _reset(mujoco, model, data, qpos0: np.ndarray) -> None:
    """Back to eq. 35 at rest, t = 0."""
    mujoco.mj_resetData(model, data)
    data.qpos[:] = qpos0
    mujoco.mj_forward(model, data)


def _mj_case(mujoco, xml: str, qpos0: np.ndarray, integrator: str, dt: float):
    """A MuJoCo model and data with the given integrator and time step, at eq. 35."""
    model = mujoco.MjModel.from_xml_string(xml)
    model.opt.timestep = dt
    model.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}")
    data = mujoco.MjData(model)
    _reset(mujoco, model, data, qpos0)
    return model, data


def same_rigid_body_model(mujoco, system: uvms_pin.System, duration: float) -> float:
    """Largest tip distance [m] between MuJoCo and uvms_pin over ``duration`` with only
    weight and buoyancy (fluid forces and contact off), RK4 at 1 ms, from eq. 35."""
    cfg = dict(system.config.raw)
    sysd = dict(cfg["system"])
    sysd["contacts"] = []
    sysd["hydrodynamics"] = {**sysd.get("hydrodynamics", {}), "terms": {
        "added_mass": False, "added_mass_coriolis": False, "linear_damping": False,
        "quadratic_damping": False, "current": False}}
    ours = uvms_pin.load_system({**cfg, "system": sysd})
    dt = 1e-3
    res = Simulator(ours, config=SimulationConfig(dt=dt, integrator="rk4", duration=duration,
                                                  record_rate_hz=1.0 / dt)).run()
    model, data = _mj_case(mujoco, mjcf(floor_z=1e3), initial_qpos(ours), "RK4", dt)
    model.opt.density = 0.0
    err = float(np.linalg.norm(data.site("tip").xpos - res.x_ee[0]))
    for k in range(1, res.x_ee.shape[0]):
        mujoco.mj_step(model, data)
        mujoco.mj_kinematics(model, data)  # mj_step leaves xpos at the state before it
        err = max(err, float(np.linalg.norm(data.site("tip").xpos - res.x_ee[k])))
    return err


def main(argv: list[str] | None = None) -> int:
    """Print the step / real-time factor table and the table of modelled terms."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="each once, tiny")
    parser.add_argument("--repeat", type=int, default=25, help="rounds of the step timing")
    parser.add_argument("--number", type=int, default=200, help="calls per round and case")
    parser.add_argument("--duration", type=float, default=2.0, help="simulated s per run")
    parser.add_argument("--runs", type=int, default=3, help="runs per case (real-time factor)")
    parser.add_argument("--xml", help="also write the MJCF here")
    args = parser.parse_args(argv)
    try:
        import mujoco
    except ImportError:
        print("MuJoCo is not installed (pip install mujoco, or the 'bench' extra): skipped.")
        return 0
    repeat, number, duration, runs = ((1, 1, 0.02, 1) if args.quick else
                                      (args.repeat, args.number, args.duration, args.runs))
    print(header("bench_mujoco: the paper's UVMS in MuJoCo beside uvms_pin", repeat, number))

    import bench_physics  # uvms_pin's case: paper_release + a floor at z = 0.9 m

    system = bench_physics.case_study_system()
    qpos0 = initial_qpos(system)
    xml = mjcf(solref=floor_solref(mujoco, qpos0))
    if args.xml:
        with open(args.xml, "w") as fh:
            fh.write(xml)
    state = system.initial_state()
    q0, v0 = state.q_pin.copy(), state.v.copy()

    steps: dict[str, Callable[[], object]] = {}
    runners: dict[str, Callable[[float], tuple[float, float]]] = {}
    # mj_step advances its data: each batch of MuJoCo steps starts again from eq. 35
    # (uvms_pin's Integrator.step is a function of (q, v): every call steps from eq. 35)
    resets: dict[str, Callable[[], object]] = {}
    for dt in DTS:
        for integ in OUR_INTEGRATORS:
            key = f"uvms_pin|{integ}|{dt}"
            sim = Simulator(system, config=SimulationConfig(dt=dt, integrator=integ,
                                                            duration=duration))
            stepper = sim.start()
            stepper.data.actuators.set_command(np.zeros(system.nv))
            steps[key] = lambda s=stepper.data.integrator, dt=dt: s.step(q0, v0, dt)

            def run_ours(dur: float, s=sim) -> tuple[float, float]:
                res = s.run(duration=dur)
                return res.meta["wall_time_s"], float(res.x_ee[-1, 2])

            runners[key] = run_ours
        for integ in MJ_INTEGRATORS:
            key = f"MuJoCo|{integ}|{dt}"
            model, data = _mj_case(mujoco, xml, qpos0, integ, dt)
            steps[key] = lambda m=model, d=data: mujoco.mj_step(m, d)
            resets[key] = lambda m=model, d=data: _reset(mujoco, m, d, qpos0)

            def run_mj(dur: float, model=model, data=data, dt=dt) -> tuple[float, float]:
                _reset(mujoco, model, data, qpos0)
                n = round(dur / dt)
                rec = np.zeros((n, model.nq))
                t0 = time.perf_counter()
                for k in range(n):
                    mujoco.mj_step(model, data)
                    rec[k] = data.qpos
                wall = time.perf_counter() - t0
                mujoco.mj_kinematics(model, data)
                return wall, float(data.site("tip").xpos[2]) if np.isfinite(rec).all() \
                    else math.nan

            runners[key] = run_mj

    samples = interleaved(steps, number, repeat, setup=resets)
    walls: dict[str, list[float]] = {k: [] for k in runners}
    tips: dict[str, float] = {}
    for _ in range(runs):
        for key, run in runners.items():  # interleaved
            wall, tip = run(duration)
            walls[key].append(wall)
            tips[key] = tip

    print(f"\n## One step, and a run of {duration:g} simulated s (released at eq. 35, tip on "
          f"the floor at z = {FLOOR_Z} m)\n")
    rows = []
    for dt in DTS:
        base = samples[f"uvms_pin|{DEFAULT}|{dt}"]
        for key in steps:
            name, integ, kdt = key.split("|")
            if float(kdt) != dt:
                continue
            wall = Stats.of(walls[key])
            rtf = Stats(duration / wall.median, duration / wall.max, duration / wall.min)
            if name == "uvms_pin" and integ == DEFAULT:
                integ += " (default)"
            rows.append((name, integ, f"{dt * 1e3:g}", Stats.of(samples[key]).us(),
                         ratio(samples[key], base).x(2), rtf.x(1),
                         f"{tips[key]:.3f}" if math.isfinite(tips[key]) else "diverged"))
    print(markdown_table(("simulator", "integrator", "dt [ms]", "one step [us]",
                          f"/ uvms_pin {DEFAULT}", "real-time factor", "tip z at end [m]"), rows))
    print("\nreal-time factor = simulated time / wall time of the run (uvms_pin: "
          "Simulator.run with recording; MuJoCo: a Python loop of mj_step recording qpos).")
    check_s = 0.05 if args.quick else 1.0
    err = same_rigid_body_model(mujoco, system, check_s)
    print(f"\nCheck of the MJCF: with the fluid forces and the contact off in both (weight "
          f"and buoyancy only, RK4 at 1 ms), the tips stay within {err * 1e3:.4f} mm of "
          f"each other over {check_s:g} s.")
    print("\n## Terms each model has\n")
    print(markdown_table(("term", "uvms_pin", "MuJoCo ellipsoid fluid model"), TERMS))
    ok = finite([t for s in samples.values() for t in s]) and math.isfinite(err)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
