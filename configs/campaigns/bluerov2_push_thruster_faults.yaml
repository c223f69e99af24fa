# The BlueROV2 Heavy + Alpha 5 pushing 10 N on the floor (configs/bluerov2_alpha5_push.yaml)
# while one of its eight T200s fails (issue 28): which one, and when during the push, are
# drawn; the allocation knows at once (fault_knowledge: ideal) or once the current residual
# detector declares it (detected, uvms_pin.physics.fault_detection).
#   uvms-pin sweep configs/campaigns/bluerov2_push_thruster_faults.yaml
name: bluerov2_push_thruster_faults
description: >
  64 runs of the BlueROV2 + Alpha 5 push (20 s): one of the 8 T200 thrusters goes off at a
  time drawn over the approach and the push (2 to 16 s), with an allocation that knows at
  once (ideal) or once its detector declares the thruster failed (detected); the criterion
  is 10 +- 0.5 N over the last 2 s.
base: ../bluerov2_alpha5_push.yaml
samples: 32
seed: 28
sampling: lhs
parameters:
  - name: thruster_fault                   # which thruster, when (an off T200)
    path: faults
    distribution: fault
    names: [t1, t2, t3, t4, t5, t6, t7, t8]
    kinds: ["off"]                         # quoted: YAML reads off as false
    low: 2.0                               # [s]
    high: 16.0
  - name: knowledge                        # what the allocation knows of the fault
    path: system.actuators.fault_knowledge
    distribution: grid
    values: [ideal, detected]
criteria:
  force: steady_force_error_max_n.z < 0.5            # 10 N held within 0.5 N, last 2 s
