"""``uvms-pin models`` and ``uvms-pin compose``:
:mod:`.composer` (a vehicle and an arm into a config), :mod:`.trim` (ballast by a
least-mass LP) and :mod:`.commands` (their command lines).
"""


def __getattr__(name: str):
    """The names of the old module ``uvms_pin.compose``, with a DeprecationWarning."""
    from .._moved import moved_name

    return moved_name("compose", name)
