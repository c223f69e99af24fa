"""A campaign's pass criteria: conditions on a run's metrics (``max_abs_force_error_N <
0.5``), parsed from the campaign file and judged on each run's row.
"""

from __future__ import annotations

import math
import operator
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from ..errors import ConfigError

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
