"""The simulator and the system it runs.

* :mod:`.system`: :class:`~uvms_pin.sim.system.System`, the model of a UVMS (read only);
* :mod:`.run_data`: the data of one run; :mod:`.measurement`: what a controller sees and
  returns; :mod:`.contract`: checks of what it returns; :mod:`.stability`: the planes'
  explicit stability limits;
* :mod:`.simulator`: :class:`~uvms_pin.sim.simulator.Simulator`, the stepping loop;
  :mod:`.recorder`: the recorded channels (one table); :mod:`.results`: ``Result``.

The simulator takes any controller; it imports no IK and no control law.
"""


def __getattr__(name: str):
    """The names of the old module ``uvms_pin.sim``, with a DeprecationWarning."""
    from .._moved import moved_name

    return moved_name("sim", name)
