"""The data of one run: everything that changes while a Simulator runs (Model/Data split).

The :class:`~uvms_pin.sim.system.System` is the model: the Pinocchio model, hydrodynamic
parameters, contact planes and thruster layout, fixed after loading.  A Simulator makes
one :class:`RunData` per run, so two runs on one System never see each other:

* ``contact_state``: where the planes are now (a floor may step down);
* ``current``: the ocean current's state (its Gauss-Markov speed and generator);
* ``actuators``: the thrusters' lag states, their faults and the applied generalized
  force;
* ``locks``: which joints are locked now (a ``locked`` joint fault);
* ``fault_timeline``: which fault events act now (the recorded ``fault_active``);
* ``force_sensor``, ``state_sensor``: filters, sample clocks, noise generators and faults;
* ``integrator``: the scheme and its cache, with an evaluation workspace
  (Pinocchio data, hydrodynamic scratch) that nothing else uses, on the System's
  :class:`~uvms_pin.physics.dynamics.DynamicsModel` (its constants, built once);
* ``probe``: an :class:`~uvms_pin.physics.probe.OutputProbe`, the recorded outputs at the
  recorded state, on a Pinocchio data of its own.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..physics.actuators import Actuators
from ..physics.contact import ContactState
from ..physics.current import Current
from ..physics.integrators import Integrator, StepDynamics, integrator_class
from ..physics.joint_locks import JointLocks
from ..physics.probe import OutputProbe
from ..physics.sensors import ForceSensor, StateSensor
from .fault_timeline import FaultTimeline

if TYPE_CHECKING:
    from ..config import SimulationConfig
    from .system import System


@dataclass
class RunData:
    """Everything that changes during one run (see the module docstring)."""

    contact_state: ContactState
    current: Current
    actuators: Actuators
    force_sensor: ForceSensor
    state_sensor: StateSensor
    integrator: Integrator
    probe: OutputProbe
    locks: JointLocks
    fault_timeline: FaultTimeline

    @classmethod
    def create(cls, system: System, config: SimulationConfig) -> RunData:
        """Fresh data for a run of ``system`` with the integration settings ``config``.

        Raises:
            ConfigError: unknown integrator (lists the known ones).
        """
        integrator_cls = integrator_class(config.integrator)
        sysc = system.config.system
        contact_state = system.contacts.new_state()
        current = Current(sysc.current, system.config.faults)
        actuators = Actuators(sysc.actuators, system.nv, system.config.faults,
                              system.uvms.joint_names)
        locks = JointLocks(system.config.faults, system.uvms.joint_names)
        workspace = system.dynamics_model.create_data(contact_state)  # shared constants
        integrator = integrator_cls(StepDynamics(workspace, actuators, current, locks))
        force_sensor = ForceSensor(sysc.sensors.force, system.config.faults)
        state_sensor = StateSensor(sysc.sensors.state, system.n_joints, system.config.faults,
                                   1.0 / config.control_rate_hz)
        return cls(contact_state, current, actuators, force_sensor, state_sensor, integrator,
                   OutputProbe(system.model, system.contacts,
                               system.end_effector_frame, contact_state), locks,
                   FaultTimeline(system.config.faults))
