"""A campaign file (YAML) into frozen dataclasses, checked before any run starts.

A campaign names a base config, the parameters to vary (a dotted path into the config
and a distribution each), the number of samples and a seed, and success criteria on the
metrics of :func:`uvms_pin.analysis.metrics.summarize`.  See ``docs/campaigns.md``.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import math
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..config import from_dict, read_yaml
from ..config.fault_schema import FAULT_KINDS, NAMED
from ..errors import ConfigError
from ..loading.config_loader import load_config
from .config_paths import parse_path
from .criteria import Criterion, parse_criterion

#: every distribution a parameter may have
Distribution = typing.Literal["uniform", "log_uniform", "normal", "relative_uniform",
                              "relative_normal", "horizontal", "grid", "seed", "fault"]

#: the keys (besides path, name, distribution) that each distribution takes: required, optional
_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "uniform": (("low", "high"), ("size",)),
    "log_uniform": (("low", "high"), ("size",)),
    "normal": (("mean", "std"), ("size",)),
    "relative_uniform": (("error",), ("nominal", "size")),
    "relative_normal": (("error",), ("nominal", "size")),
    "horizontal": (("low", "high"), ("direction_deg", "z")),
    "grid": (("values",), ()),
    "seed": ((), ()),
    "fault": (("kinds", "low", "high"), ("names", "component", "factor", "value", "lasts_s")),
}
_OPTIONAL_FIELDS = ("low", "high", "mean", "std", "error", "nominal", "size", "values",
                    "direction_deg", "z", "names", "kinds", "component", "factor", "value",
                    "lasts_s")


@dataclass(frozen=True)
class ParameterSpec:
    """One varied parameter: where it goes in the config and how it is drawn.

    ``path`` names a value of the base config (list indices in brackets): one the file
    sets, or one the config schema (or the chosen plugin's ``Params``) knows and leaves at
    its default; a list entry must exist in the file.

    Distributions (the keys each one takes):

    * ``uniform`` (low, high): U(low, high); ``size`` n draws n independent values.
    * ``log_uniform`` (low, high): exp U(ln low, ln high), 0 < low < high.
    * ``normal`` (mean, std): N(mean, std^2).
    * ``relative_uniform`` (error): nominal * (1 + U(-error, error)), element by element.
    * ``relative_normal`` (error): nominal * (1 + N(0, error^2)), element by element.
      The nominal is the base config's value at ``path``, or ``nominal`` (a number,
      ``size`` copies of a number, a list, or ``model``: the value the loaded model uses,
      for ``system.hydrodynamics.links.<link>.<field>`` estimated from the link's shape).
    * ``horizontal`` (low, high): a vector [s cos a, s sin a, z] with the speed s ~
      U(low, high) and the direction a ~ U(direction_deg) [deg] (default 0..360).
    * ``grid`` (values): every value in turn; several grids make a full factorial.
    * ``seed``: an integer in [0, 2^31) for the config's own random generators.
    * ``fault`` (kinds, low, high): one fault event (a ``faults:`` list of one, the path
      ``faults``): a ``component`` (default ``thruster``), one of ``names`` for a
      component with several parts (a thruster, joint or contact plane; none for the
      others), of one of ``kinds``, starting at U(low, high) [s], lasting ``lasts_s``
      seconds or to the run's end; ``factor`` for an efficiency fault, ``value`` for a
      kind that takes one (a bias, a gust, a plane's shift).  Its columns are
      ``<name>.name`` (none without names), ``.kind`` and ``.start``.
    """

    path: str                                    # e.g. "system.contacts[0].stiffness"
    distribution: Distribution
    name: str | None = None                      # column name; default: the path
    low: float | None = None
    high: float | None = None
    mean: float | None = None
    std: float | None = None
    error: float | None = None                   # relative half-width (uniform) or std
    nominal: float | tuple[float, ...] | typing.Literal["model"] | None = None
    size: int | None = None
    values: tuple[Any, ...] | None = None
    direction_deg: tuple[float, float] | None = None  # horizontal: range of the angle
    z: float | None = None                       # horizontal: the third component
    names: tuple[str, ...] | None = None         # fault: the parts drawn from
    kinds: tuple[str, ...] | None = None         # fault: the kinds drawn from
    component: str | None = None                 # fault: default "thruster"
    factor: float | None = None                  # fault: an efficiency fault's factor
    value: tuple[float, ...] | None = None       # fault: a bias's, gust's or shift's value
    lasts_s: float | None = None                 # fault: [s] its length; none: to the end

    @property
    def label(self) -> str:
        """The parameter's column name."""
        return self.name or self.path


@dataclass(frozen=True)
class ReportSpec:
    """What the report plots."""

    metrics: tuple[str, ...] = ()                # () -> criteria metrics + a default set


@dataclass(frozen=True)
class CampaignSpec:
    """A whole campaign file.  ``samples`` runs per point of the grid (1 point without a
    ``grid`` parameter); run i draws from ``numpy.random.default_rng([seed, i])``."""

    name: str
    base: str                                    # base config, relative to the campaign
    samples: int
    seed: int
    description: str = ""
    sampling: typing.Literal["random", "lhs"] = "random"
    parameters: tuple[ParameterSpec, ...] = ()
    overrides: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    criteria: Mapping[str, str] | tuple[str, ...] = dataclasses.field(default_factory=dict)
    report: ReportSpec = ReportSpec()
    #: the file it was read from (not a YAML key)
    source: str = dataclasses.field(default="<dict>", compare=False)
    #: the folder ``base`` is relative to (not a YAML key)
    base_dir: str | None = dataclasses.field(default=None, compare=False)

    @property
    def base_path(self) -> Path:
        """The base config file, resolved as ``extends:`` is
        (uvms_pin.config.shipped.resolve_config: a file relative to the campaign's
        folder, else a shipped config's name); where neither is found, the path it would be
        (the error is :func:`base_raw`'s)."""
        from ..config.shipped import resolve_config

        try:
            return resolve_config(self.base, self.base_dir, note=False).resolve()
        except ConfigError:
            p = Path(self.base).expanduser()
            if not p.is_absolute() and self.base_dir is not None:
                p = Path(self.base_dir) / p
            return p.resolve()


# ----------------------------------------------------------------------------- paths


# ----------------------------------------------------------------------------- criteria


# ----------------------------------------------------------------------------- loading


def _number(value: Any) -> Any:
    """YAML 1.1 reads ``1.0e9`` as a string: turn finite numeric strings into floats."""
    if isinstance(value, str):
        with contextlib.suppress(ValueError):
            f = float(value)
            if math.isfinite(f):
                return f
        return value
    if isinstance(value, list):
        return [_number(v) for v in value]
    if isinstance(value, Mapping):
        return {k: _number(v) for k, v in value.items()}
    return value


def _check_parameter(p: ParameterSpec, where: str) -> ParameterSpec:
    """Check the keys and numbers a distribution takes; raise ConfigError naming them."""
    required, optional = _KEYS[p.distribution]
    for key in required:
        if getattr(p, key) is None:
            raise ConfigError(f"{where}: distribution '{p.distribution}' needs key '{key}' "
                              f"(it takes {list(required + optional)}).")
    for key in _OPTIONAL_FIELDS:
        if getattr(p, key) is not None and key not in required + optional:
            raise ConfigError(f"{where}: key '{key}' does not apply to distribution "
                              f"'{p.distribution}' (it takes {list(required + optional)}).")
    d = p.distribution
    if d in ("uniform", "horizontal") and not p.low <= p.high:
        raise ConfigError(f"{where}: low {p.low} > high {p.high}.")
    if d == "log_uniform" and not 0 < p.low <= p.high:
        raise ConfigError(f"{where}: log_uniform needs 0 < low <= high, got {p.low}, {p.high}.")
    if d == "horizontal" and p.low < 0:
        raise ConfigError(f"{where}: the speed range must be >= 0, got low {p.low}.")
    if d == "normal" and p.std < 0:
        raise ConfigError(f"{where}: std {p.std} < 0.")
    if d.startswith("relative_") and p.error < 0:
        raise ConfigError(f"{where}: error {p.error} < 0.")
    if p.size is not None and p.size < 1:
        raise ConfigError(f"{where}: size {p.size}; expected >= 1.")
    if p.size is not None and isinstance(p.nominal, tuple):
        raise ConfigError(f"{where}: give either a list `nominal` or a number and `size`.")
    if d == "fault":
        component = p.component or "thruster"
        if component not in FAULT_KINDS:
            raise ConfigError(f"{where}: component {component!r}; expected one of "
                              f"{list(FAULT_KINDS)}.")
        if not p.kinds:
            raise ConfigError(f"{where}: a fault axis needs at least one kind.")
        if component in NAMED and not p.names:
            raise ConfigError(f"{where}: a fault axis on a {component} needs at least one "
                              "name (which of them fails).")
        if component not in NAMED and p.names:
            raise ConfigError(f"{where}: names {list(p.names)}: a {component} is the only "
                              "one; expected no names.")
        if p.lasts_s is not None and not (math.isfinite(p.lasts_s) and p.lasts_s > 0):
            raise ConfigError(f"{where}: lasts_s {p.lasts_s}; expected a length > 0 s (or "
                              "none: to the run's end).")
        if not 0.0 <= p.low <= p.high:
            raise ConfigError(f"{where}: the start range needs 0 <= low <= high, got "
                              f"{p.low}, {p.high}.")
    if d == "grid":
        if not p.values:
            raise ConfigError(f"{where}: a grid needs at least one value.")
        p = dataclasses.replace(p, values=tuple(_number(list(p.values))))
    return p


def campaign_from_dict(data: Mapping, source: str = "<dict>",
                       base_dir: str | Path | None = None) -> CampaignSpec:
    """A :class:`CampaignSpec` from a mapping; the file's own checks (not the base config's).

    Raises:
        ConfigError: unknown, missing or mistyped key; a negative sample count; an unknown
            distribution; a bad path, criterion or distribution parameter.
    """
    spec: CampaignSpec = from_dict(CampaignSpec, data, source=source)
    if spec.samples < 0:
        raise ConfigError(f"{source}: key 'samples' is {spec.samples}; expected >= 0.")
    params = []
    labels: set[str] = set()
    for i, p in enumerate(spec.parameters):
        where = f"{source}: parameters[{i}] ({p.label})"
        parse_path(p.path, where)
        p = _check_parameter(p, where)
        if p.label in labels:
            raise ConfigError(f"{where}: the name '{p.label}' is used twice; give `name:`.")
        labels.add(p.label)
        params.append(p)
    overrides = {}
    for path, value in spec.overrides.items():
        parse_path(path, f"{source}: overrides")
        overrides[path] = _number(copy.deepcopy(value))
    raw_criteria = (dict(spec.criteria) if isinstance(spec.criteria, Mapping)
                    else {c: c for c in spec.criteria})
    for name, expr in raw_criteria.items():
        parse_criterion(name, expr, f"{source}: criteria.{name}")
    return dataclasses.replace(spec, parameters=tuple(params), overrides=overrides,
                               criteria=raw_criteria, source=source,
                               base_dir=None if base_dir is None else str(base_dir))


def load_campaign(path: str | Path | Mapping) -> CampaignSpec:
    """Read a campaign file (or a mapping, with ``base`` relative to the working folder).

    A file that exists, else the bare name of a shipped campaign (``scheme2_robustness``:
    ``configs/campaigns/``), as configs resolve (uvms_pin.config.shipped.resolve_config).

    Raises:
        ConfigError: no such file and no shipped campaign of that name (the shipped ones
            listed), or a malformed campaign.
    """
    if isinstance(path, Mapping):
        return campaign_from_dict(path, "<dict>", Path.cwd())
    from ..config.shipped import campaigns_dir, resolve_config

    path = resolve_config(path, shipped=campaigns_dir(), what="campaign")
    return campaign_from_dict(read_yaml(path), str(path), path.resolve().parent)


def criteria_of(spec: CampaignSpec) -> list[Criterion]:
    """The campaign's criteria, parsed."""
    return [parse_criterion(n, e, f"{spec.source}: criteria.{n}")
            for n, e in dict(spec.criteria).items()]


def base_raw(spec: CampaignSpec) -> dict:
    """The base config's merged mapping (``extends`` applied) with absolute URDF paths, so
    that it loads from a dict anywhere; the overrides are *not* applied."""
    from ..config.shipped import resolve_config

    try:
        cfg = load_config(resolve_config(spec.base, spec.base_dir))
    except ConfigError as exc:
        raise ConfigError(f"{spec.source}: base config '{spec.base}': {exc}") from exc
    raw = copy.deepcopy(dict(cfg.raw))
    raw["system"]["vehicle"]["urdf"] = cfg.system.vehicle.urdf
    if cfg.system.arm is not None:
        raw["system"]["arm"]["urdf"] = cfg.system.arm.urdf
    return raw
