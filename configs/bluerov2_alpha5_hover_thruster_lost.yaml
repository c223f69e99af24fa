# Station keeping with a thruster lost (issue 28): configs/bluerov2_alpha5_hover.yaml, and
# thruster t3 (aft port, horizontal) stops delivering thrust at 10 s.  The allocation knows
# at once (fault_knowledge: ideal) and allocates over the seven others (the pseudoinverse of
# B with t3's column removed, uvms_pin.physics.faults); the controller is not told.
extends: bluerov2_alpha5_hover.yaml
name: bluerov2_alpha5_hover_thruster_lost
description: >
  BlueROV2 Heavy + Reach Alpha 5 holding station 2 m deep in a 0.2 m/s head current; its
  aft port thruster t3 goes off at 10 s and the allocation uses the other seven: the
  vehicle stays within 10 cm and 5 deg.
system:
  actuators:
    fault_knowledge: ideal
faults:
  - {component: thruster, name: t3, kind: "off", start: 10.0}   # quoted: YAML reads off as false
goals:
  station: {position_m: 0.10, attitude_deg: 5.0}   # within 10 cm and 5 deg, all run
  settles: {speed_mm_s: 1.0, after_s: 25.0}        # at rest again over the last 5 s
  max_saturation_fraction: null                    # seven thrusters may saturate at times
