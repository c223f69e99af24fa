"""YAML configuration into frozen dataclasses (``uvms_pin.config``).

* :mod:`.schema`: the dataclasses, one per section, and :func:`config_label`;
* :mod:`.convert`: a mapping into the schema, every key checked (:func:`from_dict`);
* :mod:`.files`: YAML files, paths relative to the file that names them, ``extends:``;
* :mod:`.goal_schema`: the ``goals:`` section and its checks;
* :mod:`.shipped`: where the shipped configs and URDFs are.

This package only describes a run; :func:`uvms_pin.loading.config_loader.load_config`
reads a file into it, loads its plugins and checks its values.

Unknown keys, missing keys and wrong types raise :class:`~uvms_pin.errors.ConfigError`
with the file, the key path and close matches.
"""

from __future__ import annotations

from .convert import from_dict, plain_values
from .fault_schema import FaultConfig
from .files import (
    MERGED_BY_NAME,
    REPLACED_WITH_WARNING,
    ExtendsWarning,
    deep_merge,
    is_model_name,
    read_yaml,
    resolve_path,
)
from .schema import (
    ActuatorsConfig,
    BallastConfig,
    Config,
    ControlConfig,
    CurrentConfig,
    FaultDetectionConfig,
    ForceSensorConfig,
    FossenBlock,
    GaussMarkovConfig,
    HydrodynamicsConfig,
    HydroTermsConfig,
    IkConfig,
    IkLevelConfig,
    InitialStateConfig,
    LinkHydroConfig,
    MissionConfig,
    OpenLoopConfig,
    PartConfig,
    PlaneConfig,
    PluginConfig,
    SensorsConfig,
    SimulationConfig,
    StateSensorConfig,
    SystemConfig,
    ThrusterConfig,
    config_label,
)

__all__ = [
    "MERGED_BY_NAME", "REPLACED_WITH_WARNING", "ActuatorsConfig", "BallastConfig", "Config",
    "ControlConfig", "CurrentConfig", "ExtendsWarning", "FaultConfig", "FaultDetectionConfig",
    "ForceSensorConfig",
    "FossenBlock",
    "GaussMarkovConfig", "HydroTermsConfig", "HydrodynamicsConfig", "IkConfig",
    "IkLevelConfig", "InitialStateConfig", "LinkHydroConfig", "MissionConfig",
    "OpenLoopConfig", "PartConfig", "PlaneConfig", "PluginConfig", "SensorsConfig",
    "SimulationConfig", "StateSensorConfig", "SystemConfig", "ThrusterConfig",
    "config_label", "deep_merge", "from_dict", "is_model_name", "plain_values",
    "read_yaml", "resolve_path",
]


def __getattr__(name: str):
    """``load_config`` and ``check_config`` from their new home, with a DeprecationWarning."""
    from .._moved import moved_name

    return moved_name("config", name)
