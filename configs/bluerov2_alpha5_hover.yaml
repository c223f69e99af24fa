# Station keeping: the BlueROV2 Heavy (configs/bluerov2_heavy.yaml, von Benzon et al. 2022)
# carrying a Reach Alpha 5 under its bow holds its pose 2 m deep in a 0.2 m/s current, the
# arm held at a pose.  Every number's source: urdf/README.md; gains are assumed.
extends: bluerov2_heavy.yaml
name: bluerov2_alpha5_hover
description: >
  BlueROV2 Heavy + Reach Alpha 5, station keeping 2 m deep in a 0.2 m/s head current with
  the arm held out under the bow; the vehicle stays within 5 cm and 3 deg.
system:
  arm:
    urdf: ../urdf/reach_alpha5.urdf
    xyz: [0.22, 0.0, 0.15]               # [m] under the bow, below the frame (assumed)
    rpy_deg: [180.0, -90.0, 0.0]         # the arm's axis E (its z) along the vehicle's x
    prefix: alpha_
    locked_joints: {axis_a: 0.0, rs1_130_joint: 0.0, rs1_139_joint: 0.0}  # jaws locked
    # [kg m^2] each joint's motor rotor through its gearbox (assumed: Reach's data sheet V7,
    # Table 4, gives the gear ratios, 1754.4 for E, D, C and 340.4 for B, but no rotor
    # inertia; 0.05 kg m^2 is a 1.6e-8 kg m^2 rotor on E, D, C and 4.3e-7 on B).  It
    # dominates the links' own inertia (down to 6e-5 kg m^2 about the wrist) and lets a
    # 200 Hz joint loop be stiff
    armature: {axis_e: 0.05, axis_d: 0.05, axis_c: 0.05, axis_b: 0.05}
  end_effector: alpha_end_effector
  hydrodynamics:
    estimate_missing: true               # the arm's added mass and drag from its shapes
    links:
      # [m^3, m] Reach's data sheet V7, Table 3: 0.573 L in all, 1.272 kg in air, so 0.699 kg
      # heavy in this fresh water.  Centres of buoyancy moved from Reach's frames into the
      # link frames (urdf/README.md); the collision shapes hold the same volumes.  The jaws
      # are in link 4 (m1_link, jaws closed): the fingers displace nothing of their own
      alpha_m3_inline_link: {volume: 1.57e-04, center_of_buoyancy: [-0.053, -0.003, -0.001]}
      alpha_m2_1_1_link: {volume: 3.2e-05, center_of_buoyancy: [-0.002, 0.004, 0.017]}
      alpha_m2_joint_link: {volume: 2.18e-04, center_of_buoyancy: [-0.02017, -0.001, -0.07327]}
      # the sheet's (2, -4, 29) mm lies outside this link (29 mm along axis C, the bracket
      # is 40 mm wide): it is link 1's value; the same bracket's, carried over (the mesh's
      # centroid is within 0.5 mm)
      alpha_m2_1_2_link: {volume: 3.2e-05, center_of_buoyancy: [0.018, -0.004, 0.016]}
      alpha_m1_link: {volume: 1.34e-04, center_of_buoyancy: [0.0, 0.0, 0.064]}
  current:
    velocity: [-0.2, 0.0, 0.0]           # [m/s] 0.2 m/s head current, inertial (assumed)
initial_state:
  position: [0.0, 0.0, 2.0]              # [m] 2 m deep
  attitude_deg: [0.0, 0.0, 0.0]
  joints_deg: [180.0, 60.0, 90.0, 90.0]  # E D C B (assumed pose: the jaws out and down)
simulation:
  duration: 30.0
open_loop: null
control:
  mission:
    # x_d: the target of the first IK level (here the vehicle's position, so the level's own
    # target must agree); control.mission.position is the one the loop uses
    position: [0.0, 0.0, 2.0]
  ik:
    levels:
      - {task: frame_position, params: {frame: vehicle, target: [0.0, 0.0, 2.0], gain: 1.0}}
      - {task: frame_orientation, params: {frame: vehicle, gain: 1.0}}
      - {task: joint, params: {joint: 0, target_deg: 180.0, gain: 2.0}}
      - {task: joint, params: {joint: 1, target_deg: 60.0, gain: 2.0}}
      - {task: joint, params: {joint: 2, target_deg: 90.0, gain: 2.0}}
      - {task: joint, params: {joint: 3, target_deg: 90.0, gain: 2.0}}
  motion_controller:
    name: sliding_mode
    params:
      gain_scaling: inertia              # K_D = k_d diag M(q0): k_d are bandwidths [1/s]
      k_d: [4.0, 10.0]                   # vehicle, arm
      k_sat: [0.5, 0.5]
      lambda_s: [1.0, 4.0]
      boundary_layer: [0.05, 0.05]
      restoring_error: 0.0
goals:                                   # what success is (uvms_pin.analysis.goals)
  station: {position_m: 0.05, attitude_deg: 3.0}   # within 5 cm and 3 deg of the start, all run
  settles: {speed_mm_s: 1.0, after_s: 20.0}        # at rest over the last 10 s
  max_saturation_fraction: 0.0                     # the thrusters hold it with margin
  attitude_within: null                            # bluerov2_heavy's (a release) goes
