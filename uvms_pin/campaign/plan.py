"""The runs of a campaign: parameter values drawn, configs built, all checked up front.

Every draw is made here, in the calling process, before any run starts: run i's values
come from ``numpy.random.default_rng([seed, i])`` (random sampling) or from a Latin
hypercube design seeded by (seed, grid point) (``sampling: lhs``), so the same campaign
gives the same runs on every executor and on resume.  Values are drawn as uniform
variates u in [0, 1) and mapped through each distribution's inverse CDF.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from statistics import NormalDist
from typing import Any

import numpy as np

from ..errors import ConfigError, UvmsError, close_matches
from .config_paths import Segment, check_path, get_path, has_path, parse_path, set_path
from .criteria import Criterion
from .spec import CampaignSpec, ParameterSpec, base_raw, criteria_of

#: a vector parameter with more elements than this is plotted through one summary column
MAX_PLOTTED_ELEMENTS = 4
_LHS_TAG = 0x4C4853  # separates the Latin hypercube streams from the per-run ones
_HYDRO_FIELDS = ("added_mass", "linear_damping", "quadratic_damping", "volume",
                 "center_of_buoyancy")


@dataclass(frozen=True)
class PlotColumn:
    """A table column the report plots metrics against."""

    column: str
    log: bool = False


@dataclass
class ResolvedParameter:
    """A parameter with its path checked against the base config and its nominal value."""

    spec: ParameterSpec
    segments: tuple[Segment, ...]
    nominal: np.ndarray | None = None            # relative distributions
    dims: int = 0                                # uniform variates per run

    def value(self, u: np.ndarray, grid_value: Any, seed_value: int) -> Any:
        """The config value from ``dims`` uniform variates (or the grid value, or seed)."""
        p = self.spec
        d = p.distribution
        if d == "grid":
            return copy.deepcopy(grid_value)
        if d == "seed":
            return int(seed_value)
        if d == "fault":    # one event: a part, a kind, a start (the faults: list)
            kind = p.kinds[min(int(u[1] * len(p.kinds)), len(p.kinds) - 1)]
            fault = {"component": p.component or "thruster", "kind": kind,
                     "start": float(p.low + (p.high - p.low) * u[2])}
            if p.names:
                fault["name"] = p.names[min(int(u[0] * len(p.names)), len(p.names) - 1)]
            if p.lasts_s is not None:
                fault["end"] = fault["start"] + float(p.lasts_s)
            if p.factor is not None and kind == "efficiency":  # the others take none
                fault["factor"] = float(p.factor)
            if p.value is not None and kind in ("bias", "gust", "moved"):
                fault["value"] = [float(v) for v in p.value]
            return [fault]
        if d == "horizontal":
            lo, hi = p.direction_deg or (0.0, 360.0)
            speed = p.low + (p.high - p.low) * u[0]
            angle = math.radians(lo + (hi - lo) * u[1])
            return [float(speed * math.cos(angle)), float(speed * math.sin(angle)),
                    float(p.z or 0.0)]
        if d == "uniform":
            x = p.low + (p.high - p.low) * u
        elif d == "log_uniform":
            x = np.exp(math.log(p.low) + (math.log(p.high) - math.log(p.low)) * u)
        elif d == "normal":
            x = np.array([_normal_icdf(v, p.mean, p.std) for v in u])
        elif d == "relative_uniform":
            x = self.nominal * (1.0 + p.error * (2.0 * u - 1.0))
        else:  # relative_normal
            x = self.nominal * (1.0 + np.array([_normal_icdf(v, 0.0, p.error) for v in u]))
        vector = (p.size is not None if d in ("uniform", "log_uniform", "normal")
                  else self.nominal is not None and self.nominal.ndim == 1)
        return [float(v) for v in x] if vector else float(x[0])

    def columns(self, value: Any) -> dict[str, Any]:
        """The table columns of one value: ``label``, ``label[k]``, and for a horizontal
        vector ``label.speed`` / ``label.direction_deg``; a long relative vector adds
        ``label.rms_rel_error``."""
        label = self.spec.label
        out: dict[str, Any] = {}
        if self.spec.distribution == "fault":
            return {f"{label}.{key}": value[0][key] for key in ("name", "kind", "start")
                    if key in value[0]}
        if self.spec.distribution == "horizontal":
            out[f"{label}.speed"] = math.hypot(value[0], value[1])
            out[f"{label}.direction_deg"] = math.degrees(math.atan2(value[1], value[0])) % 360.0
        if isinstance(value, list):
            out.update({f"{label}[{k}]": v for k, v in enumerate(value)})
        else:
            out[label] = value
        if self._summarised():
            nominal = self.nominal.ravel()
            rel = np.asarray(value, dtype=float) / np.where(nominal == 0, 1.0, nominal) - 1.0
            out[f"{label}.rms_rel_error"] = float(np.sqrt(np.mean(rel ** 2)))
        return out

    def plot_columns(self, value: Any) -> list[PlotColumn]:
        """The numeric columns worth plotting metrics against."""
        d, label = self.spec.distribution, self.spec.label
        if d == "seed":
            return []
        if d == "horizontal":
            return [PlotColumn(f"{label}.speed"), PlotColumn(f"{label}.direction_deg")]
        if d == "fault":
            return [PlotColumn(f"{label}.start")]
        if self._summarised():
            return [PlotColumn(f"{label}.rms_rel_error")]
        cols = self.columns(value)
        if isinstance(value, list) and len(value) > MAX_PLOTTED_ELEMENTS:
            return []
        return [PlotColumn(c, d == "log_uniform") for c, v in cols.items()
                if isinstance(v, (int, float)) and not isinstance(v, bool)]

    def _summarised(self) -> bool:
        return (self.spec.distribution.startswith("relative_") and self.nominal is not None
                and self.nominal.size > MAX_PLOTTED_ELEMENTS)


@dataclass
class PlannedRun:
    """One run: its index, parameter values, table columns and whole config."""

    index: int
    values: dict[str, Any]                       # parameter label -> value in the config
    columns: dict[str, Any]                      # the parameter columns of the table
    config: dict
    config_hash: str


@dataclass
class Plan:
    """Every run of a campaign, with what the table and the report need to know."""

    spec: CampaignSpec
    runs: list[PlannedRun]
    criteria: list[Criterion]
    parameter_columns: list[str]
    plot_columns: list[PlotColumn]
    metric_names: list[str] = field(default_factory=list)  # from the dry run, if any
    n_grid_points: int = 1


def _normal_icdf(u: float, mean: float, std: float) -> float:
    if std == 0.0:
        return float(mean)
    return NormalDist(mean, std).inv_cdf(min(max(float(u), 1e-16), 1.0 - 1e-16))


def config_hash(config: Mapping) -> str:
    """A short hash of a run's config (a finished run is kept on resume only if it matches)."""
    text = json.dumps(config, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def _model_nominal(spec: CampaignSpec, raw: dict, p: ParameterSpec,
                   segments: Sequence[Segment], where: str) -> np.ndarray:
    """``nominal: model``: the value the loaded model uses for a hydrodynamic field."""
    from ..loading.system_loader import load_system

    if (len(segments) != 5 or tuple(segments[:3]) != ("system", "hydrodynamics", "links")
            or segments[4] not in _HYDRO_FIELDS):
        raise ConfigError(f"{where}: `nominal: model` applies to "
                          f"system.hydrodynamics.links.<link>.<{'|'.join(_HYDRO_FIELDS)}>, "
                          f"not to '{p.path}'.")
    system = load_system(raw)
    bodies = {b.link: b for b in system.hydro.bodies}
    link, name = segments[3], segments[4]
    if link not in bodies:
        raise ConfigError(f"{where}: the model has no hydrodynamic body '{link}'; bodies: "
                          f"{sorted(bodies)}.")
    value = np.asarray(getattr(bodies[link], name), dtype=float)
    if value.ndim == 2:  # 6 x 6: its diagonal when it is diagonal, else all 36
        value = (value.diagonal().copy() if np.count_nonzero(value - np.diag(value.diagonal()))
                 == 0 else value.ravel())
    return value


def resolve_parameters(spec: CampaignSpec, raw: dict) -> list[ResolvedParameter]:
    """Check every parameter path against ``raw`` (the base config with the overrides) and
    find each relative parameter's nominal value.

    Raises:
        ConfigError: naming the campaign file, the parameter and the path.
    """
    out = []
    for i, p in enumerate(spec.parameters):
        where = f"{spec.source}: parameters[{i}] ({p.label})"
        segments = parse_path(p.path, where)
        problem = check_path(raw, segments)
        if problem is not None:
            raise ConfigError(f"{where}: path '{p.path}' is not in the base config "
                              f"{spec.base_path}: {problem}")
        rp = ResolvedParameter(p, segments)
        d = p.distribution
        if d.startswith("relative_"):
            if p.nominal == "model":
                nominal = _model_nominal(spec, raw, p, segments, where)
            elif p.nominal is not None:
                nominal = np.asarray(p.nominal, dtype=float)
                if p.size is not None:
                    nominal = np.full(p.size, float(p.nominal))
            else:
                if not has_path(raw, segments):
                    raise ConfigError(f"{where}: '{p.path}' is not set in the base config "
                                      f"{spec.base_path}, so a relative error needs "
                                      "`nominal:` (a number, a list or `model`).")
                base_value = get_path(raw, segments)
                try:
                    nominal = np.asarray(base_value, dtype=float)
                except (TypeError, ValueError):
                    nominal = np.array(np.nan)
                if nominal.ndim > 1 or not np.all(np.isfinite(nominal)):
                    raise ConfigError(f"{where}: the base value at '{p.path}' is "
                                      f"{base_value!r}, not a number or a list of numbers.")
                if p.size is not None:
                    if nominal.ndim != 0:
                        raise ConfigError(f"{where}: `size` applies to a scalar nominal; the "
                                          f"base value is a list of {nominal.size}.")
                    nominal = np.full(p.size, float(nominal))
            rp.nominal = nominal
            rp.dims = int(nominal.size)
        elif d in ("uniform", "log_uniform", "normal"):
            rp.dims = p.size or 1
        elif d == "horizontal":
            rp.dims = 2
        elif d == "fault":
            rp.dims = 3
        out.append(rp)
    return out


def _apply_overrides(spec: CampaignSpec, raw: dict) -> dict:
    raw = copy.deepcopy(raw)
    for path, value in spec.overrides.items():
        segments = parse_path(path, f"{spec.source}: overrides")
        problem = check_path(raw, segments)
        if problem is not None:
            raise ConfigError(f"{spec.source}: overrides: path '{path}' is not in the base "
                              f"config {spec.base_path}: {problem}")
        set_path(raw, segments, copy.deepcopy(value))
    return raw


def _lhs(rng: np.random.Generator, n: int, dims: int) -> np.ndarray:
    """A Latin hypercube design on [0, 1)^dims with n points: each axis cut into n equal
    strata, one point per stratum, strata paired at random across the axes."""
    u = np.empty((n, dims))
    for d in range(dims):
        u[:, d] = (rng.permutation(n) + rng.random(n)) / n
    return u


#: the most runs a campaign may have (the plan holds every run's config in memory)
MAX_RUNS = 100_000


def check_size(spec: CampaignSpec, n_points: int, raw: Mapping) -> None:
    """Refuse a campaign of more than :data:`MAX_RUNS` runs before drawing any, with what
    it would cost.

    Raises:
        ConfigError: too many runs.
    """
    n_runs = n_points * spec.samples
    if n_runs <= MAX_RUNS:
        return
    sim = raw.get("simulation", {}) if isinstance(raw, Mapping) else {}
    duration = sim.get("duration") if isinstance(sim, Mapping) else None
    cost = ""
    if isinstance(duration, (int, float)) and duration > 0:
        cost = (f"; at {duration:g} s simulated each, about {n_runs * duration / 36000:.3g} "
                "CPU-hours (at a real-time factor of 10)")
    raise ConfigError(f"{spec.source}: samples {spec.samples} x {n_points} grid point(s) = "
                      f"{n_runs:.4g} runs{cost}; a campaign may have at most {MAX_RUNS} runs: "
                      "lower `samples` (or the grid), or split it into several campaigns.")


def make_plan(spec: CampaignSpec, dry_run: bool = True) -> Plan:
    """Draw every run's parameters and build its config, checking everything first.

    With ``dry_run`` a simulator is built for a representative run (each distribution at
    its median, each grid at its first value) and simulated for a moment, so that a key
    the config schema does not know and a criterion on an unknown metric raise here.

    Raises:
        ConfigError: a path not in the base config, a bad value or criterion.
    """
    raw = _apply_overrides(spec, base_raw(spec))
    params = resolve_parameters(spec, raw)
    criteria = criteria_of(spec)
    grids = [p.spec.values if p.spec.distribution == "grid" else (None,) for p in params]
    n_points = math.prod(len(g) for g in grids)
    check_size(spec, n_points, raw)
    points = list(itertools.product(*grids))
    n_runs = len(points) * spec.samples
    offsets = np.cumsum([0] + [p.dims for p in params])
    n_seeds = sum(p.spec.distribution == "seed" for p in params)

    u_all = np.empty((n_runs, int(offsets[-1])))
    seeds = np.zeros((n_runs, n_seeds), dtype=np.int64)
    for i in range(n_runs):
        rng = np.random.default_rng([spec.seed, i])
        u_all[i] = rng.random(int(offsets[-1]))
        seeds[i] = rng.integers(0, 2 ** 31, n_seeds)
    if spec.sampling == "lhs" and spec.samples > 0:
        for g in range(len(points)):
            rng = np.random.default_rng([spec.seed, g, _LHS_TAG])
            rows = slice(g * spec.samples, (g + 1) * spec.samples)
            u_all[rows] = _lhs(rng, spec.samples, int(offsets[-1]))

    def build(index: int, u: np.ndarray, point: tuple, seed_row: np.ndarray) -> PlannedRun:
        config = copy.deepcopy(raw)
        values, columns = {}, {}
        k_seed = 0
        for j, p in enumerate(params):
            seed_value = 0
            if p.spec.distribution == "seed":
                seed_value, k_seed = int(seed_row[k_seed]), k_seed + 1
            v = p.value(u[offsets[j]:offsets[j + 1]], point[j], seed_value)
            set_path(config, p.segments, v)
            values[p.spec.label] = v
            columns.update(p.columns(v))
        return PlannedRun(index, values, columns, config, config_hash(config))

    runs = [build(i, u_all[i], points[i // spec.samples], seeds[i]) for i in range(n_runs)]
    probe = build(-1, np.full(int(offsets[-1]), 0.5), points[0], np.zeros(n_seeds, int))
    parameter_columns = list(probe.columns)
    plot_columns = [c for p in params for c in p.plot_columns(probe.values[p.spec.label])]
    clash = set(parameter_columns) & {"run", "status", "error", "diverged_at_s", "wall_time_s",
                                     "pass"}
    if clash:
        raise ConfigError(f"{spec.source}: parameter names {sorted(clash)} are reserved "
                          "table columns; give another `name:`.")
    plan = Plan(spec, runs, criteria, parameter_columns, plot_columns,
                n_grid_points=len(points))
    if dry_run:
        plan.metric_names = _dry_run(spec, probe.config, criteria)
    return plan


def _dry_run(spec: CampaignSpec, config: dict, criteria: list[Criterion]) -> list[str]:
    """Build the representative run's simulator (the config schema checks every key) and
    simulate 0.6 s to learn the metric names; check the criteria against them."""
    from ..analysis.metrics import summarize
    from ..runner import build_simulator
    from .table import flatten_metrics

    try:
        simulator = build_simulator(config)
    except UvmsError as exc:
        raise ConfigError(f"{spec.source}: the base config {spec.base_path} with the "
                          f"campaign's overrides and parameters does not load: {exc}") from exc
    if simulator.controller is None:
        raise ConfigError(f"{spec.source}: the base config {spec.base_path} has no `control:` "
                          "section; a campaign needs a controlled run to measure.")
    duration = min(0.6, simulator.config.duration)
    try:
        names = list(flatten_metrics(summarize(simulator.run(duration=duration))))
    except Exception:
        return []
    for c in criteria:
        for metric in c.metrics:
            if metric not in names:
                raise ConfigError(f"{spec.source}: criteria.{c.name}: unknown metric "
                                  f"'{metric}'.{close_matches(metric, names)} Metrics: "
                                  f"{names}.")
    return names
