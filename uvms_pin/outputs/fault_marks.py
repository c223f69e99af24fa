"""The faults of a run as the figures and the replay mark them (issue 28): one span each.

Read from the Result's ``meta["faults"]`` (the config's events,
:mod:`uvms_pin.config.fault_schema`), an open end clipped to the run's last sample.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..sim.results import Result


@dataclass(frozen=True)
class FaultSpan:
    """One fault over [start, end] of the run, named as a reader says it: ``t3 off``."""

    label: str
    start: float
    end: float


def fault_spans(result: Result) -> list[FaultSpan]:
    """The run's faults, in the config's order (none for a run without, or from before)."""
    t_end = float(result.t[-1]) if len(result.t) else 0.0
    spans = []
    for fault in result.meta.get("faults", []):
        who = fault.get("name") or fault["component"].replace("_", " ")
        end = t_end if fault.get("end") is None else min(float(fault["end"]), t_end)
        spans.append(FaultSpan(f"{who} {fault['kind']}", float(fault["start"]), end))
    return spans


def faults_text(spans: list[FaultSpan]) -> str:
    """``t3 off 10.00-30.00 s; force sensor dropout 12.00-12.50 s`` ('' without faults)."""
    return "; ".join(f"{s.label} {s.start:.2f}-{s.end:.2f} s" for s in spans)
