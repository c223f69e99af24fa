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
import operator
import re
import types
import typing
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..config import from_dict, read_yaml
from ..errors import ConfigError, close_matches
from ..loading.config_loader import load_config

#: every distribution a parameter may have
Distribution = typing.Literal["uniform", "log_uniform", "normal", "relative_uniform",
                              "relative_normal", "horizontal", "grid", "seed"]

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
}
_OPTIONAL_FIELDS = ("low", "high", "mean", "std", "error", "nominal", "size", "values",
                    "direction_deg", "z")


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

Segment = str | int
_SEGMENT = re.compile(r"([^.\[\]]+)|\[(-?\d+)\]|(\.)")


def parse_path(path: str, where: str) -> tuple[Segment, ...]:
    """``"system.contacts[1].point[0]"`` -> ``("system", "contacts", 1, "point", 0)``."""
    out: list[Segment] = []
    pos, expect_key = 0, True
    while pos < len(path):
        m = _SEGMENT.match(path, pos)
        if m is None:
            break
        key, index, dot = m.groups()
        if key is not None:
            if not expect_key:
                break
            out.append(key)
            expect_key = False
        elif index is not None:
            if expect_key or int(index) < 0:
                break
            out.append(int(index))
        elif dot is not None:
            if expect_key:
                break
            expect_key = True
        pos = m.end()
    if pos != len(path) or expect_key or not out or not isinstance(out[0], str):
        raise ConfigError(f"{where}: '{path}' is not a parameter path; expected keys joined "
                          "by dots with list indices in brackets, e.g. "
                          "'system.contacts[0].stiffness'.")
    return tuple(out)


def format_path(segments: Sequence[Segment]) -> str:
    """The inverse of :func:`parse_path`."""
    text = ""
    for s in segments:
        text += f"[{s}]" if isinstance(s, int) else (f".{s}" if text else s)
    return text


def has_path(data: Any, segments: Sequence[Segment]) -> bool:
    """True when ``segments`` reach a value that ``data`` sets."""
    node = data
    for seg in segments:
        if isinstance(seg, int):
            if not isinstance(node, list) or seg >= len(node):
                return False
        elif not isinstance(node, Mapping) or seg not in node:
            return False
        node = node[seg]
    return True


def check_path(data: Mapping, segments: Sequence[Segment]) -> str | None:
    """None when ``segments`` name a value of the config ``data``: one it sets, or one the
    config schema (:class:`uvms_pin.config.Config`, and the plugins' ``Params``) knows and
    leaves at its default; else what is wrong.  A list entry must exist in ``data``."""
    from ..config import Config

    return _schema_problem(Config, data, tuple(segments), 0, data)


def _plugin_params(raw: Mapping, prefix: tuple[Segment, ...]) -> type | None:
    """The ``Params`` class of the plugin whose ``params`` mapping ``prefix`` names."""
    if len(prefix) != 3 or prefix[0] != "control" or prefix[2] != "params":
        return None
    from ..control import base

    registry = {"motion_controller": base.motion_controllers,
                "force_scheme": base.force_schemes}.get(str(prefix[1]))
    node = raw.get("control", {}).get(prefix[1]) if registry else None
    if not isinstance(node, Mapping):
        return None
    cls = registry().get(node.get("name"))
    params = getattr(cls, "Params", None)
    return params if dataclasses.is_dataclass(params) else None


def _schema_problem(tp: Any, node: Any, segments: tuple[Segment, ...], k: int,
                    raw: Mapping) -> str | None:
    """Walk the schema type ``tp`` and the config value ``node`` along ``segments[k:]``."""
    if k == len(segments):
        return None
    seg = segments[k]
    here = format_path(segments[:k]) or "<top level>"
    params = _plugin_params(raw, segments[:k])
    if params is not None and params is not tp:  # a plugin's params: its Params class
        return _schema_problem(params, node, segments, k, raw)
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is Any:
        if node is None:
            return None  # free-form (a task's params): the dry run checks it
        if isinstance(seg, int):
            return (None if isinstance(node, list) and seg < len(node) else
                    f"'{here}' has no entry [{seg}]")
        if not isinstance(node, Mapping):
            return f"'{here}' is {node!r}, not a mapping"
        return _schema_problem(Any, node.get(seg), segments, k + 1, raw)
    if origin in (typing.Union, types.UnionType):
        problems = [_schema_problem(a, node, segments, k, raw) for a in args
                    if a is not type(None)]
        return None if any(p is None for p in problems) else problems[0]
    if dataclasses.is_dataclass(tp):
        fields = [f.name for f in dataclasses.fields(tp)
                  if f.init and f.name not in ("base_dir", "raw")]
        if isinstance(seg, int):
            return f"'{here}' is a mapping, so [{seg}] does not apply"
        if seg not in fields:
            return (f"no key '{seg}' at '{here}'; keys there: {sorted(fields)}."
                    f"{close_matches(seg, fields)}")
        child = node.get(seg) if isinstance(node, Mapping) else None
        return _schema_problem(typing.get_type_hints(tp)[seg], child, segments, k + 1, raw)
    if origin is tuple:
        if not isinstance(seg, int):
            return f"'{here}' is a list, so '{seg}' does not apply"
        if not isinstance(node, list):
            return (f"'{here}' is not set in the base config, so there is no entry [{seg}] "
                    "to vary (vary the whole list)")
        if seg >= len(node):
            return f"'{here}' has {len(node)} entries, so [{seg}] is out of range"
        elem = (args[0] if len(args) == 2 and args[1] is Ellipsis else
                args[seg] if seg < len(args) else Any)
        return _schema_problem(elem, node[seg], segments, k + 1, raw)
    if origin in (dict, Mapping) or tp is dict:
        if isinstance(seg, int):
            return f"'{here}' is a mapping, so [{seg}] does not apply"
        child = node.get(seg) if isinstance(node, Mapping) else None
        return _schema_problem(args[1] if args else Any, child, segments, k + 1, raw)
    return f"'{here}' is a single value, so '{format_path(segments[k:])}' does not apply"


def get_path(data: Mapping, segments: Sequence[Segment]) -> Any:
    """The value at ``segments``, or KeyError/IndexError."""
    node: Any = data
    for seg in segments:
        node = node[seg]
    return node


def set_path(data: dict, segments: Sequence[Segment], value: Any) -> None:
    """Set the value at ``segments`` in place, creating missing mappings on the way."""
    node: Any = data
    for seg in segments[:-1]:
        if isinstance(seg, str) and seg not in node:
            node[seg] = {}
        node = node[seg]
    node[segments[-1]] = value


# ----------------------------------------------------------------------------- criteria

_OPS: dict[str, Callable[[float, float], bool]] = {
    "<=": operator.le, ">=": operator.ge, "<": operator.lt, ">": operator.gt,
    "==": operator.eq, "!=": operator.ne}
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_CRITERION = re.compile(r"^\s*(?:(abs)\(\s*([A-Za-z_][\w.\[\]]*)\s*\)|([A-Za-z_][\w.\[\]]*))"
                        rf"\s*(<=|>=|==|!=|<|>)\s*({_NUMBER})\s*$")


@dataclass(frozen=True)
class Condition:
    """``metric OP number`` or ``abs(metric) OP number`` on one flattened metric."""

    expression: str
    metric: str
    op: str
    threshold: float
    absolute: bool = False

    def __call__(self, metrics: Mapping[str, Any]) -> bool:
        """True when the run's metric meets the condition; a missing, None or NaN metric
        does not."""
        value = metrics.get(self.metric)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return False
        if math.isnan(value):
            return False
        return bool(_OPS[self.op](abs(value) if self.absolute else value, self.threshold))


@dataclass(frozen=True)
class Criterion:
    """A named criterion: one :class:`Condition`, or several joined by ``and`` (all must
    hold), e.g. ``vehicle_displacement_end_m < 0.1 and steady_vehicle_speed_mm_s < 0.5``."""

    name: str
    expression: str
    conditions: tuple[Condition, ...]

    def __call__(self, metrics: Mapping[str, Any]) -> bool:
        return all(condition(metrics) for condition in self.conditions)

    @property
    def metrics(self) -> tuple[str, ...]:
        """The metrics it reads, in order."""
        return tuple(c.metric for c in self.conditions)


def _current_metric(metric: str, threshold: float, where: str) -> tuple[str, float]:
    """A metric named as before every summary key carried its unit (``peak_force_N``,
    ``steady_vehicle_speed`` in m/s) as today's, with its threshold converted; warns."""
    import warnings

    from ..analysis.metrics import LEGACY_SUMMARY_KEYS

    segments = metric.split(".")
    for i, segment in enumerate(segments):
        if segment in LEGACY_SUMMARY_KEYS and (i == 0 or segments[0] == "contacts"):
            new, factor = LEGACY_SUMMARY_KEYS[segment]
            segments[i] = new
            renamed = ".".join(segments)
            warnings.warn(f"{where}: metric {metric!r} is now {renamed!r}"
                          f"{f' (x {factor:g})' if factor != 1.0 else ''}; the old name "
                          "still reads, for one release.", DeprecationWarning, stacklevel=3)
            return renamed, threshold * factor
    return metric, threshold


def parse_criterion(name: str, expression: str, where: str) -> Criterion:
    """Parse ``"steady_force_error_max_n.z < 2"``, or conditions joined by ``and``; raise
    ConfigError naming the part that does not parse."""
    conditions = []
    for part in re.split(r"\s+and\s+", expression.strip()):
        m = _CRITERION.match(part)
        if m is None:
            raise ConfigError(f"{where}: criterion {expression!r} does not parse at {part!r}; "
                              "expected 'METRIC OP NUMBER' or 'abs(METRIC) OP NUMBER' with OP "
                              f"one of {list(_OPS)}, joined by 'and', e.g. "
                              "'steady_force_error_max_n.z < 2'.")
        absolute, m_abs, m_plain, op, number = m.groups()
        metric, threshold = _current_metric(m_abs or m_plain, float(number), where)
        conditions.append(Condition(part.strip(), metric, op, threshold,
                                    absolute is not None))
    return Criterion(name, expression.strip(), tuple(conditions))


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
