"""The UVMS model: URDF parts composed into one free-flyer model, and the catalogue of
models that load.

* :mod:`.uvms_model`: URDF reading, repair and composition, the NED free-flyer model;
* :mod:`.catalog`: the shipped and example-robot-data vehicles and arms (``uvms-pin models``).
"""


def __getattr__(name: str):
    """The names of the old module ``uvms_pin.model``, with a DeprecationWarning."""
    from .._moved import moved_name

    return moved_name("model", name)
