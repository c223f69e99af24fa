# The BlueROV2 Heavy alone: the published model of von Benzon et al. (2022, J. Mar. Sci.
# Eng. 10(12), 1898, Table A1) with 8 T200 thrusters at their published places, driven
# open loop at full forward thrust.  The model checks of tests/case_study/test_bluerov2.py start here;
# configs/bluerov2_alpha5_*.yaml add the Reach Alpha 5.  "paper" below is von Benzon et al.;
# every number's source is in urdf/README.md.
name: bluerov2_heavy
description: >
  BlueROV2 Heavy (von Benzon et al. 2022) alone, released 2 m deep rolled 10 deg, thrusters
  off: it rights itself with a 3.7 s period (and sinks slowly: it is 1 N heavy).
system:
  vehicle:
    urdf: ../urdf/bluerov2_heavy.urdf      # m = 13.5 kg, I = diag(0.26, 0.23, 0.37) (paper)
  end_effector: vehicle                    # no arm: the body frame
  gravity: 9.82                            # [m/s^2] (paper)
  hydrodynamics:
    fluid_density: 1000.0                  # [kg/m^3] fresh water (paper)
    estimate_missing: false                # the vehicle's block below is the paper's
    links:
      vehicle:
        volume: 0.0134                     # [m^3] (paper): B = 131.6 N, W = 132.6 N
        center_of_buoyancy: [0.0, 0.0, -0.01]                  # [m] 1 cm above G (paper)
        added_mass: [6.36, 7.12, 18.68, 0.189, 0.135, 0.222]   # [kg, kg m^2] (paper)
        linear_damping: [13.7, 0.0, 33.0, 0.0, 0.8, 0.0]       # [N s/m, N m s] (paper)
        quadratic_damping: [141.0, 217.0, 190.0, 1.19, 0.47, 1.5]  # [N s^2/m^2, N m s^2] (paper)
  current:
    velocity: [0.0, 0.0, 0.0]
  actuators:
    # T200 at 16 V (model t200): thrust and current from Blue Robotics' published table
    # (urdf/thrusters/t200_2019-09.csv, September 2019): 51.44 N forward at 1900 us, 39.91 N
    # reverse at 1100 us, dead band 1472-1528 us; first-order lag 0.1 s (assumed).  The
    # damping of von Benzon et al. was identified with their own thruster model (about 30 N
    # at full input: model benzon2022) at speeds up to about 0.72 m/s; the T200's 1.7 times
    # that thrust drives this model to 0.91 m/s, an extrapolation (urdf/README.md).
    # Positions: the paper's thruster geometry (urdf/README.md).  Directions: each thruster's front (its strong, forward
    # direction) as Blue Robotics mounts them: the front pair t1, t2 facing backwards and
    # the rear pair t3, t4 forwards (Blue Robotics staff, discuss.bluerobotics.com/t/12044;
    # ArduSub's SUB_FRAME_VECTORED_6DOF factors, AP_Motors6DOF.cpp), the verticals t5-t8
    # facing down (ArduSub's throttle factor -1 on all four; the Heavy's SDF in
    # clydemcqueen/bluerov2_ignition; medium confidence: no Blue Robotics statement found).
    allocation: qp                         # bounded least squares: each T200 to its own limit
    thrusters:
      - {name: t1, position: [0.156, 0.111, 0.085], direction: [-0.7071, 0.7071, 0.0], model: &model t200, voltage: &volts 16.0, time_constant: &lag 0.1}
      - {name: t2, position: [0.1564, -0.1104, 0.085], direction: [-0.7071, -0.7071, 0.0], model: *model, voltage: *volts, time_constant: *lag}
      - {name: t3, position: [-0.1566, 0.1102, 0.085], direction: [0.7071, 0.7071, 0.0], model: *model, voltage: *volts, time_constant: *lag}
      - {name: t4, position: [-0.156, -0.111, 0.085], direction: [0.7071, -0.7071, 0.0], model: *model, voltage: *volts, time_constant: *lag}
      - {name: t5, position: [0.12, 0.218, 0.0], direction: [0.0, 0.0, 1.0], model: *model, voltage: *volts, time_constant: *lag}
      - {name: t6, position: [0.1204, -0.2178, 0.0], direction: [0.0, 0.0, 1.0], model: *model, voltage: *volts, time_constant: *lag}
      - {name: t7, position: [-0.1208, 0.2176, 0.0], direction: [0.0, 0.0, 1.0], model: *model, voltage: *volts, time_constant: *lag}
      - {name: t8, position: [-0.12, -0.218, 0.0], direction: [0.0, 0.0, 1.0], model: *model, voltage: *volts, time_constant: *lag}
initial_state:
  position: [0.0, 0.0, 2.0]                # [m] 2 m deep (assumed)
  attitude_deg: [10.0, 0.0, 0.0]
simulation:
  duration: 20.0
  dt: 0.005
  integrator: verlet
  control_rate_hz: 200.0
  record_rate_hz: 100.0
open_loop:                                 # thrusters off.  Full surge needs heading
  vehicle_wrench: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # control: see tests/case_study/test_bluerov2.py
goals:                                     # it rights itself (3.7 s period, damped)
  attitude_within: {limit_deg: 2.5, after_s: 10.0}   # from 10 deg: 2.2 deg after 10 s
