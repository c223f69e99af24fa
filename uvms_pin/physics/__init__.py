"""The physics of one instant, in the paper's coordinates.

* :mod:`.kinematics`: eta <-> quaternion, J_k and J_k,o (eq. 1-2), attitude errors (eq. 18,
  22); :mod:`.state`: :class:`State`; :mod:`.pinocchio_views`: Pinocchio's per-joint
  vectors as NumPy views;
* :mod:`.hydrodynamics`: per-body Fossen terms (added mass, damping, buoyancy, current);
  :mod:`.contact`: compliant planes (eq. 11-12); :mod:`.current`: the ocean current;
* :mod:`.thruster_models`, :mod:`.actuators`: thrusters, allocation (eq. 7), limits;
  :mod:`.sensors`: force and state sensors;
* :mod:`.dynamics`: M, C, D, g and zeta_dot (eq. 9-10); :mod:`.integrators`: one step on
  the manifold; :mod:`.probe`: the outputs recorded with a state.

Nothing here imports the simulator, the IK, the controllers or the outputs.
"""
