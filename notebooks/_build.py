"""Write the notebooks of this folder, with no outputs: ``python notebooks/_build.py``.

The notebooks are generated so that they stay small, reviewable and free of outputs; edit
the cells here and run this script again (cell ids are stable, so diffs stay small).
Each notebook reads ``UVMS_PIN_NOTEBOOK_SHORT``: set to 1 (as ``tests/house/test_notebooks.py``
does) it runs a few simulated seconds instead of the paper's 20 s.
"""

from __future__ import annotations

from pathlib import Path
from textwrap import dedent

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent

SETUP = '''
import os
from pathlib import Path

# UVMS_PIN_NOTEBOOK_SHORT=1 (the tests): a few simulated seconds instead of 20 s
SHORT = os.environ.get("UVMS_PIN_NOTEBOOK_SHORT", "0") not in ("", "0")
# the repository root (the folder holding configs/); the notebook runs from notebooks/
ROOT = next(p for p in (Path.cwd(), *Path.cwd().parents)
            if (p / "configs" / "paper_case_study.yaml").is_file())
print("short mode" if SHORT else "full mode", "| repository:", ROOT)
'''


def md(text: str):
    return new_markdown_cell(dedent(text).strip())


def code(text: str):
    return new_code_cell(dedent(text).strip())


def build(name: str, cells: list) -> nbformat.NotebookNode:
    """The notebook ``name`` from its cells, with stable cell ids and no outputs."""
    nb = new_notebook(cells=cells, metadata={
        "kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"},
        "language_info": {"name": "python"},
    })
    stem = name.split("_")[0]
    for i, cell in enumerate(nb.cells):
        cell["id"] = f"nb{stem}-{i:02d}"
    nbformat.validate(nb)
    return nb


# ============================================================================= 01
NB01 = [
    md('''
    # 01 - The paper's case study: explicit force control schemes 1 and 2

    Antonelli, Sarkar & Chiaverini (2002), Section 4: a 2 x 1 x 0.5 m box vehicle with a
    3-link planar arm (9 dofs) starts at the non-dexterous configuration of eq. 35 and must
    push 200 N along z_I on a floor of stiffness k = 1e4 N/m (eq. 11-12) while moving the
    end effector to x = 2.21 m, y = 0 (primary task), keeping roll and pitch within
    +-10 deg (secondary) and q_2 away from its singularity (tertiary) - the stack of
    eq. 34, solved by the task-priority IK (eq. 15, here as a hierarchy of QPs).

    | run | force control | motion control | paper |
    | --- | --- | --- | --- |
    | 1 | scheme 1 (eq. 13), on tau | sliding mode (eq. 16-20) | Figs 5-6 |
    | 2 | scheme 2 (eq. 14), on zeta_r | adaptive virtual decomposition (eq. 21-30) | Figs 7-9 |

    Run 2 also meets a wall at x = 2.25 m that the planner does not know about (4 cm short
    of the target): the force along x must go back to zero. Every number the paper does
    not give is marked *assumed* in `configs/paper_scheme*.yaml`.

    With `UVMS_PIN_NOTEBOOK_SHORT=1` the runs last 3 s instead of 20 s (the numbers of the
    summary then describe the transient only).
    '''),
    code(SETUP),
    code('''
    import tempfile
    import time

    import matplotlib.pyplot as plt
    import numpy as np
    from IPython.display import Image, display

    import uvms_pin
    from uvms_pin import runner
    from uvms_pin.analysis import metrics
    from uvms_pin.outputs import plots, viz

    DURATION = 3.0 if SHORT else None      # None: the configs' 20 s
    FRAMES = 60 if SHORT else 600          # replay keyframes
    # figures go to a temporary folder (removed when the kernel exits), not into the repo
    _tmp = tempfile.TemporaryDirectory(prefix="uvms_pin_nb01_")
    OUT = Path(_tmp.name)
    '''),
    md('''
    ## The system

    `load_system` composes the URDF (`urdf/uvms_paper.urdf`, NED), builds the Pinocchio
    model with a free-flyer root and estimates every body's hydrodynamic parameters from its
    collision shape (volume and buoyancy, added mass, damping; `docs/physics.md`). The
    state is given in the paper's coordinates: eta = [x y z phi theta psi], q (eq. 1).
    '''),
    code('''
    system = uvms_pin.load_system(ROOT / "configs" / "paper_case_study.yaml")
    print(f"nv = 6 + n = {system.nv}")
    print("\\n".join(system.body_table()))
    start = system.initial_state()                                   # eq. 35
    print("eta(0) =", start.eta.round(4), "| q(0) =", np.degrees(start.q).round(1), "deg")
    print("end effector eta_ee1(0) =", system.end_effector_position(start).round(4), "m")
    '''),
    md('''
    ## Run 1: scheme 1 + sliding mode (Figs 5-6)

    tau = tau^M + tau^F with tau^F = J_pos^T (f + k_fp f~ - k_fv f_dot + k_fi int f~)
    (eq. 13, f~ = f_d - f; the +f cancels the contact force, the paper's -f in its sign
    convention; f_dot is estimated from x_dot, Section 3.7) and tau^M the sliding-mode law
    of eq. 16 with the sat function of eq. 20, which compensates the restoring forces with
    a +-10 % error.
    '''),
    code('''
    def run(config):
        """Build the config's simulator (system + control loop) and run it."""
        sim = runner.build_simulator(ROOT / "configs" / config)
        tic = time.perf_counter()
        result = sim.run(duration=DURATION)
        print(f"{sim.system.config.name}: {result.t[-1]:.1f} s simulated in "
              f"{time.perf_counter() - tic:.1f} s of wall time")
        return sim, result


    def show_figures(result, label):
        """The paper's figures (uvms_pin.outputs.plots, as `uvms-pin run` writes them), inline."""
        folder = OUT / label
        folder.mkdir(exist_ok=True)
        for name in plots.write_figures(result, folder, label):
            display(Image(filename=str(folder / name)))


    sim1, res1 = run("paper_scheme1.yaml")
    show_figures(res1, "scheme 1 + sliding mode")
    '''),
    md('''
    ## Run 2: scheme 2 + adaptive virtual decomposition (Figs 7-9)

    zeta_r = zeta_d + zeta_F with zeta_F = K_dim J_pos^T (k_fp f~ - k_fv f_dot + k_fi int f~)
    (eq. 14): the force loop corrects the velocity reference that the adaptive virtual
    decomposition controller (eq. 21-30, 16 restoring parameters adapted) tracks. The
    third figure is the paper's Fig. 9 (control inputs).
    '''),
    code('''
    sim2, res2 = run("paper_scheme2.yaml")
    show_figures(res2, "scheme 2 + adaptive VD")
    '''),
    md('''
    ## Summary numbers

    `uvms_pin.analysis.metrics.summarize` gives what `uvms-pin run` prints and writes to
    `summary.json` (steady values: mean over the last 2 s). The README's table holds the
    numbers of the full 20 s runs.
    '''),
    code('''
    s1, s2 = metrics.summarize(res1), metrics.summarize(res2)


    def fmt(value, spec, scale=1.0):
        return "-" if value is None else format(value * scale, spec)


    def wall(s, key):
        return s["contacts"].get("wall", {}).get(key)


    rows = [
        ("duration [s]", lambda s: fmt(s["duration_s"], ".1f")),
        ("steady z force (target 200 N) [N]", lambda s: fmt(s["steady_force_n"]["z"], ".2f")),
        ("force within 2 N from [s]", lambda s: fmt(s["force_settling_time_s"], ".2f")),
        ("steady x error [mm]", lambda s: fmt(s["steady_motion_error_m"]["x"], ".1f", 1e3)),
        ("steady y error [mm]", lambda s: fmt(s["steady_motion_error_m"]["y"], ".1f", 1e3)),
        ("wall: first touch [s]", lambda s: fmt(wall(s, "first_contact_s"), ".2f")),
        ("steady x force [N]", lambda s: fmt(s["steady_force_n"]["x"], ".2f")),
        ("vehicle's largest displacement [cm]",
         lambda s: fmt(s["vehicle_max_displacement_m"], ".1f", 100)),
        ("roll inside +-10 deg from [s]", lambda s: fmt(s["roll_enters_range_s"], ".2f")),
        ("floor contact losses after the first touch",
         lambda s: str(s["contacts"]["floor"]["losses"])),
    ]
    print(f"{'':44} {'scheme 1 + SM':>14} {'scheme 2 + VD':>14}")
    for label, get in rows:
        print(f"{label:44} {get(s1):>14} {get(s2):>14}")

    for s in (s1, s2):
        assert s["contacts"]["floor"]["first_contact_s"] is not None   # both reach the floor
        if not SHORT:                                                 # the paper's outcome
            assert abs(s["steady_force_n"]["z"] - 200.0) < 2.0
    '''),
    md('''
    The two runs side by side: the contact force along z (the paper's Figs 5 and 7, top)
    and, for run 2, the force along x at the unplanned wall, which scheme 2 drives back
    to zero at the price of the x error (the wall is 4 cm short of the target).
    '''),
    code('''
    %matplotlib inline
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 3.6))
    ax1.plot(res1.t, res1.f_contact[:, 2], label="scheme 1 + SM")
    ax1.plot(res2.t, res2.f_contact[:, 2], label="scheme 2 + VD")
    ax1.axhline(200.0, color="k", ls="--", lw=0.8)
    ax1.set(xlabel="time [s]", ylabel="f_z [N]", title="floor force")
    ax2.plot(res2.t, res2.f_contact[:, 0], color="C3", label="f_x (wall)")
    ax2.set(xlabel="time [s]", ylabel="f_x [N]", title="run 2: the unplanned wall")
    ax3 = ax2.twinx()
    ax3.plot(res2.t, 1e3 * (res2.x_ee_ref - res2.x_ee)[:, 0], color="C2", label="e_x")
    ax3.axhline(-40.0, color="C2", ls=":", lw=0.8)          # the wall: 4 cm short of x_d
    ax3.set(ylabel="e_x [mm]")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    ax1.legend()
    ax2.legend(loc="center right")
    ax3.legend(loc="lower right")
    plt.show()
    '''),
    md('''
    ## 3D replay

    `viz.notebook_replay` embeds the offline meshcat replay (three.js inlined, no server,
    no network): contact force in magenta, thrust in cyan, the end-effector path in green.
    Open Controls > Animations to play, pause or scrub. `viz.write_replay_html` writes the
    same page to a file (`uvms-pin run` writes it as `replay.html`).
    '''),
    code('''
    viz.notebook_replay(sim2.system, res2, height=480, max_frames=FRAMES)
    '''),
    code('''
    viz.notebook_replay(sim1.system, res1, height=480, max_frames=FRAMES)
    '''),
]


# ============================================================================= 02
NB02 = [
    md('''
    # 02 - Mounting another arm: a Reach Bravo 7 on the Falcon ROV

    A config composes URDFs at load time (README, "Mounting any arm on any vehicle"): here
    the Reach Bravo 7 (6 joints, gripper) on the SeaEye Falcon, both from
    example-robot-data and both ROS-style (x forward, y left, z up), rotated by R_x(pi)
    into the paper's NED frames. Neither URDF carries hydrodynamic parameters: they are
    estimated from the collision shapes (volume and centre of buoyancy from the convex
    hull, added mass and drag from the bounding box; `docs/physics.md`), and any of them
    can be overridden in `system.hydrodynamics.links`.

    The result is a 12-dof UVMS obeying eq. 6: M(q) zeta_dot + C zeta + D zeta + g(q, R) = tau.
    '''),
    code(SETUP),
    code('''
    import tempfile
    import time
    import xml.etree.ElementTree as ET

    import matplotlib.pyplot as plt
    import numpy as np
    import pinocchio as pin

    import uvms_pin
    from uvms_pin import runner, viz
    from uvms_pin.config import deep_merge
    from uvms_pin.model.urdf_checks import resolve_uri
    from uvms_pin.sim.hydro_assembly import link_masses

    DURATION = 2.0 if SHORT else 5.0       # [s] simulated
    FRAMES = 40 if SHORT else 300          # replay keyframes
    # generated files go to a temporary folder (removed when the kernel exits)
    _tmp = tempfile.TemporaryDirectory(prefix="uvms_pin_nb02_")
    TMP = Path(_tmp.name)
    %matplotlib inline
    '''),
    md('''
    ## The configuration

    The arm is mounted on `base_ned`, the model's root link, whose frame is the NED body
    frame: `xyz` and `rpy_deg` then read in NED whatever the vehicle URDF's convention (the
    Falcon's own root link is z up; its origin is at the bottom of the hull, on top of the
    lower frame, which reaches 0.28 m below it).
    `rpy_deg: [180, 0, 180]` hangs the arm below the vehicle with its shoulder bending
    towards the bow. The gripper fingers have no mass: movable massless links would make
    M(q) singular, so they are locked. Loading warns about a dangling propeller link of the
    Falcon URDF (it is dropped).
    '''),
    code('''
    ERD = "package://example-robot-data/robots"
    FALCON = f"{ERD}/falcon_description/urdf/falcon.urdf"
    bravo_on_falcon = {
        "name": "bravo7_on_falcon",
        "system": {
            "vehicle": {"urdf": FALCON, "convention": "ros"},
            "arm": {
                "urdf": f"{ERD}/bravo7_description/urdf/bravo7_gripper.urdf",
                "convention": "ros",
                "parent_link": "base_ned",       # the NED body frame
                "xyz": [0.2, 0.0, 0.3],          # under the bow, below the frame [m]
                "rpy_deg": [180.0, 0.0, 180.0],  # hang the arm, shoulder towards the bow
                "prefix": "arm_",
                "locked_joints": {"bravo_finger1_joint": 0.0, "bravo_finger2_joint": 0.0},
            },
            "end_effector": "arm_grasping_poing",   # (sic) the frame's name in the URDF
            "hydrodynamics": {"fluid_density": 1025.0, "estimate_missing": True},
        },
        "initial_state": {"joints_deg": [0.0, 115.0, 170.0, 0.0, 170.0, 0.0]},
        "simulation": {"dt": 0.005, "integrator": "rk2", "control_rate_hz": 200.0,
                       "record_rate_hz": 100.0},
    }
    system = uvms_pin.load_system(bravo_on_falcon)
    state = system.initial_state()
    print(f"nv = {system.nv}, joints: {system.uvms.joint_names}")
    for frame in ("arm_link1", "arm_grasping_poing"):
        print(f"{frame:>20} at {system.frame_placement(state, frame).translation.round(3)} m "
              "(NED: z > 0.28 m is below the vehicle)")
    assert system.frame_placement(state, "arm_link1").translation[2] > 0.28   # hangs below
    '''),
    md('''
    ## Hydrodynamic parameters estimated from geometry

    `system.body_table()` is what `uvms-pin check` prints: per body its mass, volume and
    buoyancy rho g V, and where the numbers come from; `system.hydro.bodies` holds the full
    6 x 6 added-mass and damping matrices (link frame, positive coefficients).
    '''),
    code('''
    print("\\n".join(system.body_table()))
    print()
    print(f"{'':33} {'added mass, diagonal [kg, kg m^2]':^53}  quadratic damping")
    print(f"{'body':<33} " + " ".join(f"{h:>8}" for h in ("u", "v", "w", "p", "q", "r"))
          + f"  {'u':>7} {'w':>7}")
    for body in system.hydro.bodies:
        added = " ".join(f"{v:8.3g}" for v in np.diag(body.added_mass))
        print(f"{body.link:<33} {added}  {body.quadratic_damping[0]:7.2f} "
              f"{body.quadratic_damping[2]:7.2f}")
    print("\\ng(q, R) on the vehicle [N, N m]:", system.restoring_forces(state)[:6].round(1))
    '''),
    md('''
    ## Two fixes before simulating, in data only

    1. The Falcon URDF says "Inertial parameters are not correct": the 200 kg chassis and
       the floaters carry their mass at their link origins, which are corners of their
       meshes (the chassis' sits 0.73 m to starboard), hence the -1190 N m roll moment in
       g(q, R) above. Assume homogeneous bodies: move their centres of mass to their
       hulls' centroids (the estimated centres of buoyancy), in a patched copy of the URDF
       written to a temporary folder. The Falcon's frame keeps its mass at the bottom, below
       its centre of buoyancy: the vehicle is statically stable.
    2. The Falcon is an open-frame ROV: its convex hull over-estimates the displaced volume,
       so the system floats up with about 860 N. Trim it the way a pilot would, by
       overriding one number: the Falcon body's volume, chosen so that weight equals
       buoyancy (the other parameters keep their estimates: "config over estimated").
    '''),
    code('''
    centroid = {body.link: body.center_of_buoyancy for body in system.hydro.bodies}
    tree = ET.parse(resolve_uri(FALCON))
    for link in tree.getroot().findall("link"):
        if link.get("name") in ("chassis", "floaterR", "floaterL"):
            origin = link.find("inertial/origin")
            print(f"{link.get('name')}: centre of mass {origin.get('xyz')} -> "
                  f"{centroid[link.get('name')].round(3)} (link frame)")
            origin.set("xyz", " ".join(f"{v:.5f}" for v in centroid[link.get("name")]))
    tree.write(TMP / "falcon_homogeneous.urdf")    # meshes stay package:// URIs

    rho, g0 = 1025.0, system.config.system.gravity
    weight = system.summary()["total_mass_kg"] * g0
    buoyancy = sum(rho * g0 * body.volume for body in system.hydro.bodies)
    falcon = next(body for body in system.hydro.bodies if body.link == "falcon")
    trimmed_volume = falcon.volume - (buoyancy - weight) / (rho * g0)
    print(f"W = {weight:.1f} N, B = {buoyancy:.1f} N: the Falcon's volume "
          f"{falcon.volume:.4f} -> {trimmed_volume:.4f} m^3")

    trimmed = deep_merge(bravo_on_falcon, {
        "name": "bravo7_on_falcon_trimmed",
        "system": {"vehicle": {"urdf": str(TMP / "falcon_homogeneous.urdf")},
                   "hydrodynamics": {"links": {"falcon": {"volume": trimmed_volume}}}}})
    system = uvms_pin.load_system(trimmed)
    state = system.initial_state()
    print("\\n".join(system.body_table()[:1] + system.body_table()[-1:]))
    print("g(q, R) on the vehicle [N, N m]:", system.restoring_forces(state)[:6].round(1))
    '''),
    md('''
    ## The mass matrix is symmetric positive definite

    M(q) of eq. 6 holds the rigid-body inertia (Pinocchio's CRBA) plus every body's added
    mass J_b^T M_A,b J_b. Its Cholesky factorisation exists only if it is SPD.
    '''),
    code('''
    M = system.mass_matrix(state)
    M_rigid = pin.crba(system.model, system.model.createData(), state.q_pin)
    M_rigid = np.triu(M_rigid) + np.triu(M_rigid, 1).T       # CRBA fills the upper triangle
    eig = np.linalg.eigvalsh(M)
    np.linalg.cholesky(M)                                     # raises unless SPD
    assert np.allclose(M, M.T) and eig.min() > 0.0
    print(f"M: {M.shape}, symmetric, eigenvalues in [{eig.min():.3g}, {eig.max():.3g}] "
          "(the smallest: the wrist's light links)")
    print("added mass on the vehicle's diagonal [kg, kg m^2]:",
          np.diag(M - M_rigid)[:6].round(1))
    '''),
    md('''
    ## Uncontrolled: the arm moves under g(q, R), the vehicle answers

    With tau = 0 the trimmed system has no net force, but its links are not neutrally
    buoyant one by one: with the estimated volumes the arm as a whole is slightly buoyant
    (link 3's convex hull is much larger than the link), so the joints move under the
    restoring terms of g(q, R), slowed by the damping D(zeta) and the added mass, and the
    vehicle rolls, pitches and drifts in reaction. (The simulator has no joint end stops:
    an unactuated arm may pass its URDF limits.)
    '''),
    code('''
    masses = link_masses(system.uvms)
    arm = [body for body in system.hydro.bodies if body.link.startswith("arm_")]
    arm_w_minus_b = sum(masses[b.link] * g0 - rho * g0 * b.volume for b in arm)
    print(f"the arm's weight minus buoyancy: {arm_w_minus_b:+.1f} N")

    sim = runner.build_simulator(trimmed)               # no control section: tau = 0
    tic = time.perf_counter()
    free = sim.run(duration=DURATION)
    print(f"{DURATION:.0f} s simulated in {time.perf_counter() - tic:.1f} s")

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.4))
    axes[0].plot(free.t, 100 * free.eta[:, :3], label=["x", "y", "z"])
    axes[0].set(ylabel="vehicle position [cm]")
    axes[1].plot(free.t, np.degrees(free.eta[:, 3:]), label=["roll", "pitch", "yaw"])
    axes[1].set(ylabel="vehicle attitude [deg]")
    axes[2].plot(free.t, np.degrees(free.q), label=[f"q_{i + 1}" for i in range(6)])
    axes[2].set(ylabel="joints [deg]")
    for ax in axes:
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    plt.show()
    assert np.all(np.isfinite(free.q_pin)) and np.abs(free.eta[:, 3:5]).max() < np.radians(30)
    '''),
    md('''
    ## Open loop: a torque pulse on the arm's base joint

    An `open_loop` section applies a constant generalized force over [start, stop);
    `compensate_restoring` adds the true g(q, R) so that the system would hover. A 2 N m
    pulse on joint 1 (the arm's rotation about its base, whose axis points up along -z_I)
    turns the arm one way and the vehicle the other: the coupling carried by the
    off-diagonal blocks of M(q).
    '''),
    code('''
    pulse = deep_merge(trimmed, {"name": "bravo7_on_falcon_pulse", "open_loop": {
        "joint_torques": [2.0, 0.0, 0.0, 0.0, 0.0, 0.0], "start": 0.0, "stop": 0.5,
        "compensate_restoring": True}})
    kicked = runner.build_simulator(pulse).run(duration=DURATION)

    def heading(q_pin, frame="arm_link2"):
        """Heading of an arm link about z_I [deg]."""
        R = system.frame_placement(system.state_from_pin(q_pin, np.zeros(system.nv)),
                                   frame).rotation
        return np.degrees(np.arctan2(R[1, 0], R[0, 0]))

    arm_heading = np.unwrap(np.radians([heading(q) for q in kicked.q_pin]))
    arm_heading = np.degrees(arm_heading - arm_heading[0])
    yaw = np.degrees(kicked.eta[:, 5])
    fig, ax = plt.subplots(figsize=(6, 3.4))
    ax.plot(kicked.t, arm_heading, label="arm (link 2) heading")
    ax.plot(kicked.t, yaw, label="vehicle yaw psi")
    ax.axvspan(0.0, 0.5, color="k", alpha=0.08, label="2 N m on joint 1")
    ax.set(xlabel="time [s]", ylabel="rotation about z_I [deg]")
    ax.grid(alpha=0.3)
    ax.legend()
    plt.show()
    print(f"after {DURATION:.0f} s: arm {arm_heading[-1]:+.1f} deg, vehicle {yaw[-1]:+.2f} deg")
    assert arm_heading[-1] * yaw[-1] < 0.0                    # they turn opposite ways
    '''),
    md('''
    ## Replay of the uncontrolled run
    '''),
    code('''
    viz.notebook_replay(system, free, height=480, max_frames=FRAMES)
    '''),
    md('''
    ## The same arm on the paper's box

    Any vehicle URDF works. For the paper's 2 x 1 x 0.5 m box (`urdf/uvms_paper.urdf`
    has the paper's arm built in) write a box-only URDF - here in the temporary folder -
    and mount the Bravo 7 under its bow. Its hydrodynamics are estimated from the box
    shape (added mass of the inscribed ellipsoid, scaled to the box's volume).
    '''),
    code('''
    box_urdf = TMP / "box_vehicle.urdf"
    box_urdf.write_text("""<?xml version="1.0"?>
    <robot name="box_vehicle">
      <link name="vehicle">
        <inertial>
          <origin xyz="0 0 0.05"/>
          <mass value="1020.0"/>
          <inertia ixx="106.25" ixy="0" ixz="0" iyy="361.25" iyz="0" izz="425"/>
        </inertial>
        <visual><geometry><box size="2.0 1.0 0.5"/></geometry></visual>
        <collision><geometry><box size="2.0 1.0 0.5"/></geometry></collision>
      </link>
    </robot>
    """)
    bravo_on_box = deep_merge(bravo_on_falcon, {
        "name": "bravo7_on_box",
        "system": {"vehicle": {"urdf": str(box_urdf), "convention": "ned"},
                   "arm": {"parent_link": "vehicle", "xyz": [0.8, 0.0, 0.25]}}})
    box_system = uvms_pin.load_system(bravo_on_box)
    print("\\n".join(box_system.body_table()))
    M_box = box_system.mass_matrix(box_system.initial_state())
    np.linalg.cholesky(M_box)
    print(f"M: eigenvalues in [{np.linalg.eigvalsh(M_box).min():.3g}, "
          f"{np.linalg.eigvalsh(M_box).max():.3g}]")
    '''),
]


# ============================================================================= 03
NB03 = [
    md('''
    # 03 - Task-priority playground: the hierarchical QP and eq. 15

    The IK of Section 3.3 computes the desired system velocity zeta_d = [nu_1 nu_2 qdot]
    from the *actual* state. Each task asks for J zeta = x_dot_d + Lambda (x_d - x) = e; the
    paper combines a primary and a secondary task in closed form (eq. 15),

    zeta_d = J_p^# e_p + (I - J_p^# J_p) J_s^# e_s,

    nested once more for the tertiary task of the case study, with the weighted
    pseudoinverse J^# = W^-1 J^T (J W^-1 J^T)^-1, W = blockdiag{10 I_6, I_3} (Section 4).
    `uvms_pin.ik` has two solvers for any number of levels:

    * `NullspaceIK`: eq. 15 with augmented projectors (strict priority) and variable damping
      (`projection="paper"` is the literal eq. 15);
    * `HqpIK`: a lexicographic hierarchy of QPs (DAQP's hierarchical mode by default).

    The case-study stack (eq. 34): end-effector position; roll and pitch in +-10 deg (a
    *range* task, Section 3.7: active only outside the range); |q_2| >= 20 deg.
    '''),
    code(SETUP),
    code('''
    import time

    import matplotlib.pyplot as plt
    import numpy as np
    import pinocchio as pin

    import uvms_pin
    from uvms_pin import ik

    T_LOOP = 3.0 if SHORT else 8.0         # [s] of kinematic closed loop
    %matplotlib inline

    system = uvms_pin.load_system(ROOT / "configs" / "paper_case_study.yaml")
    start = system.initial_state()                     # eq. 35: roll 15 deg, q_2 = -89 deg
    W = ik.paper_weights(system)                       # W = blockdiag{10 I_6, I_3}
    levels = ik.case_study_levels(system)              # eq. 34
    for k, task in enumerate(levels):
        print(f"level {k + 1}: {task}")
    '''),
    md('''
    ## One solve at eq. 35

    At the start roll is 15 deg, outside +-10 deg, so the secondary task is active; q_2 is
    far from 0, so the tertiary task is inactive. The HQP (DAQP hierarchical or a cascade
    of QPs) and the closed form with augmented projectors agree to machine precision. The
    literal eq. 15 projects the secondary task's own solution J_s^# e_s instead of solving
    the secondary task in the primary's null space, (J_s P)^# (e_s - J_s zeta_p): the
    projection and the primary's motion distort it, and it misses the secondary task
    although that is feasible ("relaxed").
    '''),
    code('''
    solvers = {
        "HQP, DAQP hierarchical": ik.HqpIK(system, levels, weights=W),
        "HQP, cascade of DAQP QPs": ik.HqpIK(system, levels, weights=W, solver="daqp"),
        "eq. 15, augmented projectors": ik.NullspaceIK(system, levels, weights=W),
        "eq. 15, literal (paper)": ik.NullspaceIK(system, levels, weights=W,
                                                  projection="paper"),
    }
    reference = solvers["HQP, DAQP hierarchical"].solve(start).zeta_d
    print(f"{'solver':30} {'us/solve':>9} {'max |diff|':>11}   level status (residual)")
    for label, solver in solvers.items():
        tic = time.perf_counter()
        for _ in range(200):
            result = solver.solve(start)
        us = (time.perf_counter() - tic) / 200 * 1e6
        status = ", ".join(f"{lv.status} ({lv.residual:.1e})" for lv in result.levels)
        print(f"{label:30} {us:9.0f} {np.abs(result.zeta_d - reference).max():11.1e}   {status}")
    print("zeta_d =", reference.round(4))
    assert np.allclose(solvers["eq. 15, augmented projectors"].solve(start).zeta_d,
                       reference, atol=1e-9)
    '''),
    md('''
    ## Range tasks: inactive inside the range, active outside

    Sweep the vehicle's roll from -16 to 16 deg (everything else at eq. 35) and look at the
    roll rate phi_dot_d that each solver asks for. Without the range task the primary task
    alone would roll the vehicle (the dotted line). The range task, returned to
    [-9, 9] deg from outside (margin 1 deg), is handled differently by the two solvers:

    * the HQP takes it as the velocity bounds Lambda (lo + m - phi) <= phi_dot <=
      Lambda (hi - m - phi): inside the range zeta = 0 satisfies them and the task is
      *inactive* (the free motion passes unchanged); outside it clips the rate only if the
      free motion would not bring phi back fast enough;
    * the closed form takes it as an equality row phi_dot = Lambda (clip(phi) - phi)
      switched on by a smooth activation (0 farther than 2 deg inside [-9, 9], 1 outside):
      in the band it blends in phi_dot = 0, outside it imposes the return rate exactly.
    '''),
    code('''
    rp = levels[1]                                     # the roll/pitch range task
    hqp = solvers["HQP, DAQP hierarchical"]
    closed = solvers["eq. 15, augmented projectors"]
    free = ik.HqpIK(system, [levels[0], levels[2]], weights=W)     # no range task

    rolls = np.radians(np.linspace(-16.0, 16.0, 161))
    rate = {"no range task": [], "HQP": [], "eq. 15": []}
    bounds, active = [], []
    for phi in rolls:
        eta = start.eta.copy()
        eta[3] = phi
        st = system.state(eta, start.q)
        J = rp.jacobian(system, st)[0]                 # phi_dot = J zeta
        rate["no range task"].append(J @ free.solve(st).zeta_d)
        res = hqp.solve(st)
        rate["HQP"].append(J @ res.zeta_d)
        rate["eq. 15"].append(J @ closed.solve(st).zeta_d)
        lo, hi = rp.bounds(system, st)
        bounds.append((lo[0], hi[0]))
        active.append(res.levels[1].status != "inactive")

    deg = np.degrees
    bounds = np.array(bounds)
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.fill_between(deg(rolls), deg(bounds[:, 0]), deg(bounds[:, 1]), color="C0", alpha=0.12,
                    label="HQP velocity bounds")
    ax.plot(deg(rolls), deg(np.array(rate["no range task"])), "k:", label="no range task")
    ax.plot(deg(rolls), deg(np.array(rate["HQP"])), lw=2, label="HQP")
    ax.plot(deg(rolls), deg(np.array(rate["eq. 15"])), "--", lw=2, label="eq. 15 (closed form)")
    for edge in (-10, -9, 9, 10):
        ax.axvline(edge, color="k", lw=0.6, ls="-" if abs(edge) == 10 else ":")
    ax.set(xlabel="roll phi [deg]", ylabel="commanded roll rate [deg/s]", ylim=(-10, 10))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    plt.show()

    active = np.array(active)
    inside = np.abs(deg(rolls)) < 9.0
    print("HQP: the range level is inactive everywhere inside +-9 deg:", not active[inside].any())
    print(f"     active for roll <= {deg(rolls[active & (rolls < 0)].max()):.1f} deg and >= "
          f"{deg(rolls[active & (rolls > 0)].min()):.1f} deg (from 9 deg up to there the free "
          "motion already meets the bound)")
    assert not active[inside].any() and active[np.abs(deg(rolls)) > 15].all()
    '''),
    md('''
    ## Kinematic closed loop

    What the IK alone does (no dynamics): from eq. 35, solve at the current configuration,
    integrate zeta_d on the manifold with `pinocchio.integrate` at 200 Hz, repeat. The end
    effector converges to [2.21, 0] with the primary gain (2 /s); the roll, 15 deg at the
    start, is brought back inside the range and approaches its inner edge (9 deg); q_2
    stays far from its singularity. The two solvers follow the same path: roll stays above
    9 deg, where the range task is active in both (the closed form's activation is 1).
    '''),
    code('''
    def closed_loop(solver, duration, dt=0.005):
        q = start.q_pin.copy()
        zero = np.zeros(system.nv)
        log = {"t": [], "x_ee": [], "rp": [], "q": [], "status": []}
        for k in range(int(round(duration / dt)) + 1):
            st = system.state_from_pin(q, zero)
            res = solver.solve(st)
            log["t"].append(k * dt)
            log["x_ee"].append(system.end_effector_position(st))
            log["rp"].append(st.eta[3:5])
            log["q"].append(st.q)
            log["status"].append([lv.status for lv in res.levels])
            q = pin.integrate(system.model, q, res.zeta_d * dt)
        return {key: np.array(val) for key, val in log.items()}


    runs = {}
    for label in ("HQP, DAQP hierarchical", "eq. 15, augmented projectors"):
        tic = time.perf_counter()
        runs[label] = closed_loop(solvers[label], T_LOOP)
        print(f"{label}: {T_LOOP:.0f} s in {time.perf_counter() - tic:.2f} s")

    target = levels[0].target
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.6))
    for (label, log), ls in zip(runs.items(), ("-", "--"), strict=True):
        e = target - log["x_ee"]
        axes[0].plot(log["t"], 100 * e[:, 0], ls, label=f"e_x, {label}")
        axes[0].plot(log["t"], 100 * e[:, 1], ls, label=f"e_y, {label}")
        axes[1].plot(log["t"], np.degrees(log["rp"]), ls, label=["roll", "pitch"])
        axes[2].plot(log["t"], np.degrees(log["q"][:, 1]), ls, label=label)
    axes[0].set(ylabel="end-effector error [cm]")
    axes[1].set(ylabel="roll, pitch [deg]")
    axes[1].axhline(10, color="k", lw=0.6)
    axes[1].axhline(9, color="k", lw=0.6, ls=":")
    axes[2].set(ylabel="q_2 [deg]")
    for ax in axes:
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
    for ax in axes:
        ax.legend(fontsize=7)
    plt.show()

    log = runs["HQP, DAQP hierarchical"]
    other = runs["eq. 15, augmented projectors"]
    print("final end-effector error [mm]:", (1e3 * (target - log["x_ee"][-1])).round(3))
    print("final roll, pitch [deg]:", np.degrees(log["rp"][-1]).round(2),
          "| min |q_2| [deg]:", np.degrees(np.abs(log["q"][:, 1]).min()).round(1))
    print("largest difference between the solvers' paths [m]:",
          f"{np.abs(log['x_ee'] - other['x_ee']).max():.1e}")
    assert np.linalg.norm((target - log["x_ee"][-1])[:2]) < 2e-3
    assert abs(np.degrees(log["rp"][-1, 0])) <= 10.0
    assert all(s != "relaxed" for row in log["status"] for s in row)
    '''),
]


# ============================================================================= 04
NB04 = [
    md('''
    # 04 - A custom motion controller plugin

    The motion controller is the inner loop of Figs 2 and 3: from the measured state and
    the reference motion (zeta_r, integrated from the IK's zeta_d, plus zeta_F under scheme
    2, eq. 14) it computes tau^M; scheme 1 adds tau^F (eq. 13). The paper uses a sliding-mode
    law (eq. 16-20) and an adaptive virtual-decomposition law (eq. 21-30). Here we write a
    third one, a PD with restoring-force compensation,

    tau^M = K_p e + K_d (zeta_r - zeta) + g_hat(q, R),

    with e the configuration error on the manifold (`pinocchio.difference`: body-frame
    position error, rotation vector, q_r - q) and g_hat = g_scale g(q, R) the restoring
    term of eq. 6. It has no integral action, so force scheme 1 accepts it (Section 3.4).
    '''),
    code(SETUP),
    code('''
    from dataclasses import dataclass

    import matplotlib.pyplot as plt
    import numpy as np
    import pinocchio as pin

    import uvms_pin
    from uvms_pin import runner
    from uvms_pin.analysis import metrics
    from uvms_pin.config import deep_merge
    from uvms_pin.control.base import (
        MotionController,
        MotionReference,
        make_motion_controller,
        motion_controllers,
        register_motion_controller,
    )
    from uvms_pin.errors import ConfigError
    from uvms_pin.sim.measurement import Measurement

    DURATION = 3.0 if SHORT else 20.0
    %matplotlib inline
    '''),
    md('''
    ## The plugin

    A plugin is a `MotionController` subclass with a frozen dataclass `Params` (every field
    with a default: `{}` builds it; configs fill it by name, with type checks), registered
    by name. `compute(measurement, reference, dt)` returns tau^M, shape (6+n,);
    `telemetry()` returns internal signals that the simulator records as `motion_<key>`.
    Re-running the next cell raises `ValueError` (the name is taken by the class of the
    first run): restart the kernel instead.
    '''),
    code('''
    def per_dof(values, n_joints):
        """(vehicle, arm) gains -> one gain per dof, (6+n,)."""
        vehicle, arm = values
        return np.concatenate([np.full(6, vehicle), np.full(n_joints, arm)])


    @register_motion_controller("pd_gravity")
    class PdGravityController(MotionController):
        """tau^M = K_p e + K_d (zeta_r - zeta) + g_scale g(q, R)."""

        @dataclass(frozen=True)
        class Params:
            k_p: tuple[float, float] = (300.0, 800.0)    # (vehicle, arm) [N/m | N m/rad]
            k_d: tuple[float, float] = (1000.0, 400.0)   # (vehicle, arm) [N s/m | N m s/rad]
            g_scale: float = 1.0                         # g_hat = g_scale g (1: exact)

        def __init__(self, system, params=None):
            super().__init__(system, params)
            if min(self.params.k_p + self.params.k_d) <= 0.0:
                raise ConfigError(f"{self.name}: gains must be positive, got {self.params}.")
            n = system.n_joints
            self.k_p = per_dof(self.params.k_p, n)
            self.k_d = per_dof(self.params.k_d, n)
            self.e = np.zeros(system.nv)

        def compute(self, measurement, reference, dt):
            q, zeta = measurement.q_pin, measurement.v
            # configuration error q_r - q on the manifold, in the body frame (6+n,)
            self.e = pin.difference(self.system.model, q, reference.q_pin_r)
            g = self.system.restoring_forces(uvms_pin.State(q, zeta, measurement.t))
            return (self.k_p * self.e + self.k_d * (reference.zeta_r - zeta)
                    + self.params.g_scale * g)

        def telemetry(self):
            return {"e_norm": np.array([np.linalg.norm(self.e)])}


    print(sorted(motion_controllers()))
    '''),
    md('''
    ## Building it by name, and what a wrong parameter says

    `make_motion_controller` is what a config's `control.motion_controller` goes through;
    an unknown key raises a `ConfigError` that lists the known ones.
    '''),
    code('''
    system = uvms_pin.load_system(ROOT / "configs" / "paper_case_study.yaml")
    ctrl = make_motion_controller(system, "pd_gravity", {"k_p": [200.0, 600.0]})
    print(ctrl.params, "| integral action:", ctrl.has_integral_action)
    try:
        make_motion_controller(system, "pd_gravity", {"kp": [200.0, 600.0]})
    except ConfigError as exc:
        print("ConfigError:", exc)

    # at rest on its reference, the law is pure restoring-force compensation: tau^M = g(q, R)
    state = system.initial_state()
    ctrl.reset(state)
    tau = ctrl.compute(Measurement(0.0, state.q_pin, state.v, np.zeros(3)),
                       MotionReference.hold(state.q_pin), 0.005)
    assert tau.shape == (system.nv,) and np.allclose(tau, system.restoring_forces(state))
    print("tau^M at rest =", tau.round(1))
    '''),
    md('''
    ## The case study with it (scheme 1, eq. 13)

    A config dict selects the plugin: `control.motion_controller.name` (a mapping naming a
    different plugin replaces the base's whole, so the sliding mode's parameters do not
    leak into ours). We run the paper's scheme 1 case with the sliding mode (the config as
    shipped), with the PD and an exact g, and with the PD and a g under-estimated by 10 %.
    '''),
    code('''
    base = uvms_pin.load_config(ROOT / "configs" / "paper_scheme1.yaml")
    # base.raw is the YAML as a dict; give it the URDF path resolved against configs/
    case = deep_merge(base.raw, {"system": {"vehicle": {"urdf": base.system.vehicle.urdf}},
                                 "simulation": {"duration": DURATION}})


    def with_controller(name, params, label):
        return deep_merge(case, {"name": label, "control": {
            "motion_controller": {"name": name, "params": params}}})


    configs = {
        "sliding mode (eq. 16-20)": case,
        "PD + g": with_controller("pd_gravity", {}, "scheme1_pd_gravity"),
        "PD + 0.9 g": with_controller("pd_gravity", {"g_scale": 0.9}, "scheme1_pd_0.9g"),
    }
    results = {}
    for label, cfg in configs.items():
        results[label] = runner.build_simulator(cfg).run()
        print(f"{label}: done, wall time {results[label].meta['wall_time_s']:.1f} s")
    print("recorded telemetry:", [k for k in results["PD + g"].arrays if k.startswith("motion")])
    '''),
    code('''
    def fmt(value, spec, scale=1.0):
        return "-" if value is None else format(value * scale, spec)


    summaries = {label: metrics.summarize(res) for label, res in results.items()}
    print(f"{'':28}" + "".join(f"{label:>26}" for label in summaries))
    for name, get in [
        ("steady f_z [N]", lambda s: fmt(s["steady_force_n"]["z"], ".2f")),
        ("f_z within 2 N from [s]", lambda s: fmt(s["force_settling_time_s"], ".2f")),
        ("steady e_x [mm]", lambda s: fmt(s["steady_motion_error_m"]["x"], ".2f", 1e3)),
        ("steady e_y [mm]", lambda s: fmt(s["steady_motion_error_m"]["y"], ".2f", 1e3)),
        ("vehicle displacement [cm]", lambda s: fmt(s["vehicle_max_displacement_m"], ".1f", 100)),
        ("roll inside +-10 deg from [s]", lambda s: fmt(s["roll_enters_range_s"], ".2f")),
    ]:
        print(f"{name:28}" + "".join(f"{get(s):>26}" for s in summaries.values()))
    offsets = [res.arrays.get("motion_e_norm") for res in results.values()]
    print(f"{'PD offset |q_r - q| at the end':28}"
          + "".join(f"{fmt(None if e is None else e[-1, 0], '.4f'):>26}" for e in offsets))

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 3.6))
    for label, res in results.items():
        ax1.plot(res.t, res.f_contact[:, 2], label=label)
        ax2.plot(res.t, 100 * (res.x_ee_ref - res.x_ee)[:, 0], label=label)
    ax1.axhline(200.0, color="k", ls="--", lw=0.8)
    ax1.set(xlabel="time [s]", ylabel="f_z [N]")
    ax2.set(xlabel="time [s]", ylabel="e_x [cm]")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    plt.show()
    for s in summaries.values():
        assert s["contacts"]["floor"]["first_contact_s"] is not None
    '''),
    md('''
    In the full 20 s runs all three reach 200 N and sub-millimetre motion errors, even
    with g_hat 10 % off: scheme 1 integrates the force error (k_fi), and the reference
    configuration q_r is integrated from zeta_d, which the IK computes from the *actual*
    state (Section 3.3): while the actual end effector is off target q_r keeps moving,
    until the PD's offset K_p (q_r - q) balances the error of g_hat. The kinematic loop
    gives the integral action that the PD lacks; the offset shows in the last row.

    ## Section 3.4: scheme 1 rejects integral motion laws

    Scheme 1 closes the position loop around the force loop: an integral or adaptive motion
    law would reject its steady force action. A plugin declares that with the class
    attribute `integral_action = True` (or the `has_integral_action` property), and the
    control loop refuses the pair:
    '''),
    code('''
    adaptive = deep_merge(case, {"control": {"motion_controller": {
        "name": "virtual_decomposition", "params": {}}}})
    try:
        runner.build_simulator(adaptive)
    except ConfigError as exc:
        print("ConfigError:", exc)
    '''),
    md('''
    ## Loading it from a file or a package

    In a notebook the decorator registers the class. Outside one, a config loads the file
    that holds it with `plugins: [./pd_gravity.py]` (or `uvms-pin run CONFIG --plugin
    ./pd_gravity.py`); docs/plugins.md is the one page on writing and loading plugins.
    Another package ships it without touching uvms_pin through an entry point (loaded the
    first time the registry is read; `uvms-pin plugins` lists it):

    ```toml
    [project.entry-points."uvms_pin.motion_controllers"]
    pd_gravity = "my_package.controllers:PdGravityController"
    ```

    and a YAML config selects it as any built-in:

    ```yaml
    extends: paper_scheme1.yaml
    control:
      motion_controller: {name: pd_gravity, params: {k_p: [300.0, 800.0], g_scale: 1.0}}
    ```
    '''),
]


# ============================================================================= 05
NB05 = [
    md('''
    # 05 - A research UVMS: BlueROV2 Heavy + Reach Alpha 5 pushing 10 N on a floor

    The paper's force control on a small, thruster-driven system instead of its 1000 kg
    box: the BlueROV2 Heavy (Blue Robotics) with the rigid body, hydrodynamics and thruster
    geometry published by von Benzon, Sorensen, Uth, Jouffroy, Liniger & Pedersen (2022),
    "An open-source benchmark simulator: control of a BlueROV2 underwater robot",
    J. Mar. Sci. Eng. 10(12), 1898, carrying a Reach Alpha 5 (4 joints and jaws; kinematics
    from Reach's `bpl_alpha_description`) under its bow. `configs/bluerov2_alpha5_push.yaml`
    drives it with force control scheme 2 (eq. 14) and the adaptive virtual-decomposition
    controller (eq. 21-30, restoring estimates off by up to +-10 %): the jaws go down and
    push 10 N on a floor 5 cm below them, and the generalized force is allocated to the 8
    T200 thrusters within their limits. Every number's source is in `urdf/README.md`;
    the gains are *assumed*.

    The push lasts 20 s and runs in a few seconds of wall time, so this notebook runs it
    whole also with `UVMS_PIN_NOTEBOOK_SHORT=1` (only the replays get fewer frames).
    '''),
    code(SETUP),
    code('''
    import time

    import matplotlib.pyplot as plt
    import numpy as np

    import uvms_pin
    from uvms_pin.analysis import metrics
    from uvms_pin.outputs import viz
    from uvms_pin.sim.simulator import Simulator
    from uvms_pin.sim.hydro_assembly import link_masses

    CONFIG = ROOT / "configs" / "bluerov2_alpha5_push.yaml"
    F_TARGET, BAND, WINDOW = 10.0, 0.2, (18.0, 20.0)   # [N], [N], [s]: the config's claim
    FRAMES = 60 if SHORT else 400                      # replay keyframes
    %matplotlib inline
    '''),
    md('''
    ## The system

    `load_system` mounts the Alpha 5 URDF (`urdf/reach_alpha5.urdf`) under the bow of the
    BlueROV2 Heavy (`urdf/bluerov2_heavy.urdf`), locks the jaws and builds the 10-dof
    Pinocchio model (6 + 4 joints). The vehicle's block is von Benzon et al.'s Table A1
    (13.5 kg, 13.4 L, fresh water, g = 9.82 m/s^2); the arm's masses (1.272 kg) and volumes
    (0.573 L) are Reach's own data sheet's, its added mass and drag estimated from its
    cylinders. The vehicle is slightly heavy (W - B = 1 N); with the arm, the system sinks
    with about 7.8 N.
    '''),
    code('''
    system = uvms_pin.load_system(CONFIG)
    cfg = system.config.system
    rho, g0 = cfg.hydrodynamics.fluid_density, cfg.gravity
    masses = link_masses(system.uvms)
    print(f"{system.config.name}: nv = {system.nv}, joints {system.uvms.joint_names}, "
          f"rho = {rho:g} kg/m^3, g = {g0:g} m/s^2")
    print(f"{'body':<22} {'mass [kg]':>10} {'volume [L]':>11} {'W [N]':>8} {'B [N]':>8} "
          f"{'W - B [N]':>10}")
    total = np.zeros(3)
    for body in system.hydro.bodies:
        weight, buoyancy = masses[body.link] * g0, rho * g0 * body.volume
        total += (masses[body.link], weight, buoyancy)
        print(f"{body.link:<22} {masses[body.link]:10.3f} {1e3 * body.volume:11.3f} "
              f"{weight:8.2f} {buoyancy:8.2f} {weight - buoyancy:+10.2f}")
    print(f"{'total':<22} {total[0]:10.3f} {'':>11} {total[1]:8.2f} {total[2]:8.2f} "
          f"{total[1] - total[2]:+10.2f}")
    assert abs(total[1] - total[2] - 7.8) < 0.5          # the system sinks with ~7.8 N
    '''),
    md('''
    ## The 8 thrusters

    `system.config.system.actuators` lists the thrusters in the vehicle's NED body frame
    (x forward, y starboard, z down): t1-t4 horizontal, vectored at 45 deg, t5-t8 vertical,
    at von Benzon et al.'s places, facing as Blue Robotics mounts them. Each is a T200 at
    16 V (`model: t200`): thrust and current from Blue Robotics' published table, 51.44 N
    forward and 39.91 N reverse, with a first-order lag of 0.1 s (assumed). The allocation
    (`qp`) is a bounded least squares: each thruster within its own limits.
    '''),
    code('''
    act = cfg.actuators
    limits = Simulator(system).start().data.actuators
    print(f"allocation: {act.allocation}")
    print(f"{'':4} {'position [m]':^26} {'direction':^26} {'forward [N]':>12} "
          f"{'reverse [N]':>12} {'lag [s]':>8}")


    def vec(v):
        return " ".join(f"{x:+8.4f}" for x in v)


    for i, t in enumerate(act.thrusters):
        print(f"{t.name:4} {vec(t.position):>26} {vec(t.direction):>26} "
              f"{limits.max_thrust[i]:12.2f} {limits.max_reverse_thrust[i]:12.2f} "
              f"{t.time_constant:8.2f}")
    assert len(act.thrusters) == 8
    assert np.allclose(limits.max_thrust, 51.436, atol=1e-3)
    assert np.allclose(limits.max_reverse_thrust, 39.908, atol=1e-3)
    '''),
    md('''
    ## A look in meshcat

    `viz.notebook_replay` embeds an offline meshcat scene (three.js inlined, no server, no
    network). A zero-length run gives the system at its initial state: the vehicle 2 m
    deep, the arm out and down under the bow, the floor 5 cm below the jaws. Drag to turn
    the view, scroll to zoom.
    '''),
    code('''
    still = uvms_pin.simulate(system, duration=0.0)      # one record: the initial state
    print("jaws at", system.end_effector_position(system.initial_state()).round(3), "m (NED)")
    viz.notebook_replay(system, still, height=420)
    '''),
    md('''
    ## The push

    `uvms_pin.simulate(system)` runs the config's control loop for its 20 s: the
    task-priority IK (jaws' position, then the vehicle's attitude, then its position),
    scheme 2 correcting the velocity reference along z (f_d = 10 N), the adaptive
    controller computing tau, the QP allocation turning the vehicle's part of tau into
    the 8 thrusts.
    '''),
    code('''
    tic = time.perf_counter()
    result = uvms_pin.simulate(system)
    print(f"{result.t[-1]:.1f} s simulated in {time.perf_counter() - tic:.1f} s of wall time")
    summary = metrics.summarize(result)
    print(f"first touch of the floor at {summary['contacts']['floor']['first_contact_s']:.2f} s, "
          f"f_z within 2 N of the target from {summary['force_settling_time_s']:.2f} s, "
          f"peak {summary['peak_force_n']:.2f} N")
    print(f"steady f_z (last 2 s) {summary['steady_force_n']['z']:.3f} N | vehicle's largest "
          f"displacement {100 * summary['vehicle_max_displacement_m']:.1f} cm, "
          f"{100 * summary['vehicle_displacement_end_m']:.1f} cm at the end")
    '''),
    md('''
    ## The contact force against its target

    The floor is a frictionless compliant plane (k = 1e4 N/m, eq. 11-12): f_z is k times
    the jaws' penetration. The config claims 10 +- 0.2 N over the last 2 s (shaded).
    '''),
    code('''
    f_z = result.f_contact[:, 2]
    late = (result.t >= WINDOW[0]) & (result.t <= WINDOW[1])
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 3.6), width_ratios=(2, 1))
    for ax in (ax1, ax2):
        ax.plot(result.t, f_z, label="f_z")
        ax.axhline(F_TARGET, color="k", ls="--", lw=0.8, label="f_d = 10 N")
        ax.fill_between(WINDOW, F_TARGET - BAND, F_TARGET + BAND, color="C2", alpha=0.2,
                        label="+-0.2 N over [18, 20] s")
        ax.set(xlabel="time [s]", ylabel="f_z [N]")
        ax.grid(alpha=0.3)
    ax1.set_title("contact force on the floor")
    ax1.legend(fontsize=8)
    ax2.set(xlim=(WINDOW[0] - 1.0, WINDOW[1]), ylim=(F_TARGET - 3 * BAND, F_TARGET + 3 * BAND),
            title="the last seconds")
    plt.show()
    print(f"f_z over [18, 20] s: {f_z[late].min():.3f} .. {f_z[late].max():.3f} N")
    assert np.all(np.abs(f_z[late] - F_TARGET) <= BAND)
    '''),
    md('''
    ## The thrusters' usage

    `result.thrust` holds each thruster's thrust along its direction (names in
    `result.meta["thrusters"]`); reverse thrust is negative, bounded by
    -`result.meta["thrust_limits"]["reverse"]`. Pushing down on the floor, the vehicle
    gets 10 N back up through the arm: the vertical thrusters hold it down (and its pitch,
    since the jaws are under the bow), the horizontal ones have little to do.
    `metrics.summarize` gives the time during which the allocation had to scale the
    commanded force down to the limits (`thruster_saturation_time_s`).
    '''),
    code('''
    names = result.meta["thrusters"]
    forward = np.array(result.meta["thrust_limits"]["forward"])
    reverse = np.array(result.meta["thrust_limits"]["reverse"])
    fig, axes = plt.subplots(2, 4, figsize=(14, 5.2), sharex=True, sharey=True)
    for k, (ax, name) in enumerate(zip(axes.flat, names, strict=True)):
        ax.plot(result.t, result.thrust[:, k], color="C0")
        ax.axhline(forward[k], color="C3", ls="--", lw=0.8)
        ax.axhline(-reverse[k], color="C3", ls=":", lw=0.8)
        ax.axhline(0.0, color="k", lw=0.4)
        ax.set_title(name)
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    for ax in axes[:, 0]:
        ax.set_ylabel("thrust [N]")
    fig.suptitle("thrust along each thruster's direction; limits: forward (--), reverse (:)")
    plt.show()

    print(f"{'':4} {'min [N]':>8} {'max [N]':>8} {'peak use of its limit':>22}")
    for k, name in enumerate(names):
        low, high = result.thrust[:, k].min(), result.thrust[:, k].max()
        use = max(high / forward[k], -low / reverse[k], 0.0)
        print(f"{name:4} {low:8.2f} {high:8.2f} {100 * use:21.0f}%")
    print(f"saturated: {summary['thruster_saturation_time_s']:.2f} s of {result.t[-1]:.0f} s "
          f"({100 * summary['thruster_saturation_fraction']:.1f} %)")
    assert np.all(result.thrust <= forward + 1e-9) and np.all(result.thrust >= -reverse - 1e-9)
    '''),
    md('''
    ## Replay of the push

    The same offline viewer with the run: contact force in magenta, thrust in cyan, the
    jaws' path in green. Open Controls > Animations to play, pause or scrub.
    '''),
    code('''
    viz.notebook_replay(system, result, height=480, max_frames=FRAMES)
    '''),
]


NOTEBOOKS = {
    "01_paper_case_study.ipynb": NB01,
    "02_mount_another_arm.ipynb": NB02,
    "03_task_priority_playground.ipynb": NB03,
    "04_custom_controller_plugin.ipynb": NB04,
    "05_bluerov2_alpha5.ipynb": NB05,
}


def main() -> None:
    for name, cells in NOTEBOOKS.items():
        nbformat.write(build(name, cells), HERE / name)
        print("wrote", HERE / name)


if __name__ == "__main__":
    main()
