"""``load_config``: a YAML path, a mapping or a Config into a checked :class:`Config`
(``extends:`` merged, plugins imported, model names resolved, values checked)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path

from ..config.convert import from_dict, plain_values
from ..config.files import _read_with_extends, is_model_name, resolve_path
from ..config.schema import Config
from ..errors import ConfigError, close_matches
from .checks import check_config


def _resolve_paths(cfg: Config) -> Config:
    base = Path(cfg.base_dir) if cfg.base_dir else None
    system = cfg.system
    vehicle = dataclasses.replace(system.vehicle, urdf=resolve_path(system.vehicle.urdf, base))
    arm = (dataclasses.replace(system.arm, urdf=resolve_path(system.arm.urdf, base))
           if system.arm is not None else None)
    return dataclasses.replace(cfg, system=dataclasses.replace(system, vehicle=vehicle, arm=arm))


def load_config(config: str | Path | Mapping | Config, base_dir: str | Path | None = None
                ) -> Config:
    """Load a configuration from a YAML path, a dict or an existing :class:`Config`.

    ``base_dir`` resolves the relative paths of a dict (a file's own folder is used for a
    path).  Values are checked too (:func:`check_config`): signs, units and NED mistakes.

    Raises:
        ConfigError: naming the file and key path for unknown, missing or mistyped keys and
            for values out of range.
        SingularityError: a start at the Euler pitch singularity (+-90 deg).
    """
    if isinstance(config, Config):
        return config
    if isinstance(config, Mapping):
        data, source = plain_values(config), "<dict>"   # NumPy values as Python's
        if base_dir is not None and not isinstance(base_dir, (str, Path)):
            raise ConfigError(f"<dict>: base_dir must be a folder path, got {base_dir!r}.")
        base_dir = str(Path(base_dir).resolve()) if base_dir is not None else None
        source_file = None
    elif isinstance(config, (str, Path)) or hasattr(config, "__fspath__"):
        from ..config.shipped import resolve_config

        # a file that exists, else a shipped config of that bare name (uvms_pin.config.shipped);
        # unknown ones list the shipped names
        path = resolve_config(config)
        data, source, base_dir = _read_with_extends(path, ()), str(path), str(
            path.resolve().parent)
        source_file = str(path)
    else:
        raise ConfigError(f"expected a config: a YAML file path, a mapping or a Config; got "
                          f"{config!r} ({type(config).__name__}).")
    for reserved in ("base_dir", "raw", "source_file"):
        if reserved in data:
            raise ConfigError(f"{source}: '{reserved}' is set by the loader, not by the file.")
    data = _named_models(data, base_dir, source)
    if data.get("plugins") is not None:          # before their names are read
        from .plugins import load_plugins

        load_plugins(data["plugins"], base_dir, source)
    cfg = from_dict(Config, data, source=source)
    if source == "<dict>" and cfg.name:
        source = f"<dict {cfg.name!r}>"
    check_config(cfg, source)
    cfg = dataclasses.replace(cfg, base_dir=base_dir, raw=data, source_file=source_file)
    return _resolve_paths(cfg)


def _named_models(data: dict, base_dir: str | None, source: str) -> dict:
    """``system.vehicle/arm.urdf`` given by a model's name (``urdf: ur5``) replaced by its
    file (:mod:`uvms_pin.model.catalog`), with the model's convention, prefix and locked gripper
    joints where the config gives none.  A path that exists wins over a name.

    Raises:
        ConfigError: a name no listed model has (with the close ones).
    """
    system = data.get("system")
    if not isinstance(system, Mapping):
        return data
    parts = {}
    for part in ("vehicle", "arm"):
        spec = system.get(part)
        urdf = spec.get("urdf") if isinstance(spec, Mapping) else None
        if not is_model_name(urdf) or (Path(base_dir or ".") / urdf).exists():
            continue
        from ..model import catalog

        path = catalog.resolve_model(urdf)
        if path is None:
            names = catalog.model_names()
            raise ConfigError(f"{source}: key 'system.{part}.urdf' is {urdf!r}: no such file, "
                              f"and no model of that name.{close_matches(urdf, names)} "
                              "Expected a URDF path, a package:// URI or a name that "
                              "`uvms-pin models` lists.")
        defaults = catalog.part_defaults(urdf).part_config(str(path))
        if part == "vehicle":              # an arm's prefix keeps its links apart
            defaults.pop("prefix", None)
        parts[part] = {**defaults, **spec, "urdf": str(path)}
    if not parts:
        return data
    return {**data, "system": {**system, **parts}}
