# The paper's UVMS released at the start configuration of eq. 35, with no controller:
# it settles under the restoring forces (weight, buoyancy), then a constant surge thrust
# acts for 5 s through the thrusters (open loop).  An uncontrolled first scenario (issue 3).
name: paper_release
description: >
  Released at eq. 35's attitude and joints 10 m deep (roll 15 deg, end-effector at
  [2.455 -0.421 10.929] m); 300 N of surge thrust between t = 10 s and 15 s; 20 s in all.
system:
  vehicle:
    urdf: ../urdf/uvms_paper.urdf
  end_effector: end_effector
  hydrodynamics:
    fluid_density: 1025.0          # [kg/m^3] sea water
    estimate_missing: true         # every body's parameters from its collision shape
  current:
    velocity: [0.0, 0.0, 0.0]      # [m/s] still water
  actuators:                       # assumed layout (the paper gives none), see paper_case_study
    thrusters: &thrusters
      - {name: h_fl, position: [0.8, -0.4, 0.0], direction: [0.7071, 0.7071, 0.0], max_thrust: 500.0, time_constant: 0.1}
      - {name: h_fr, position: [0.8, 0.4, 0.0], direction: [0.7071, -0.7071, 0.0], max_thrust: 500.0, time_constant: 0.1}
      - {name: h_rl, position: [-0.8, -0.4, 0.0], direction: [0.7071, -0.7071, 0.0], max_thrust: 500.0, time_constant: 0.1}
      - {name: h_rr, position: [-0.8, 0.4, 0.0], direction: [0.7071, 0.7071, 0.0], max_thrust: 500.0, time_constant: 0.1}
      - {name: v_fl, position: [0.6, -0.35, 0.0], direction: [0.0, 0.0, 1.0], max_thrust: 500.0, time_constant: 0.1}
      - {name: v_fr, position: [0.6, 0.35, 0.0], direction: [0.0, 0.0, 1.0], max_thrust: 500.0, time_constant: 0.1}
      - {name: v_rl, position: [-0.6, -0.35, 0.0], direction: [0.0, 0.0, 1.0], max_thrust: 500.0, time_constant: 0.1}
      - {name: v_rr, position: [-0.6, 0.35, 0.0], direction: [0.0, 0.0, 1.0], max_thrust: 500.0, time_constant: 0.1}
    joint_torque_limit: 2000.0     # [N m]
initial_state:                     # eq. 35 (paper), but 10 m deep (assumed): the released
  position: [0.0, 0.0, 10.0]       # UVMS is 114 N light and rises 3 m in 20 s; from eq. 35's
                                   # z = -0.01 it would leave the water (z = 0 is the surface)
  attitude_deg: [15.0, 0.0, -4.0]
  joints_deg: [46.0, -89.0, -44.0]
simulation:
  duration: 20.0                   # [s]
  dt: 0.005                        # [s] (Verlet: within 0.05 mm of RK4 at 0.1 ms)
  integrator: verlet
  control_rate_hz: 200.0
  record_rate_hz: 100.0
open_loop:
  vehicle_wrench: [300.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # [N, N m] body frame
  start: 10.0
  stop: 15.0
# An uncontrolled release: no mission to succeed at.  What it shows (the restoring forces
# pitch it to 35 deg under the arm's weight; the surge) is checked by tests/physics/test_dynamics.py.
goals: {}
