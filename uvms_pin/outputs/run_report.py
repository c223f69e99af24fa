"""Outputs of a run: figures (Figs 5-9), summary.json with its goals judged, the 3D replay."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

from ..analysis.goals import GoalOutcome, evaluate_goals, run_warnings
from ..analysis.metrics import summarize
from ..sim.results import Result, write_atomic_text
from .plots import write_figures


class RunWarning(UserWarning):
    """Something a finished run should not hide (saturation, a large roll, no settling)."""


def judge_run(system, result: Result, summary: dict) -> list[GoalOutcome]:
    """The config's goals judged on ``result`` (uvms_pin.analysis.goals); warns
    (:class:`RunWarning`) of what deserves it whatever the goals."""
    cfg = system.config
    mission = cfg.control.mission if cfg.control is not None else None
    fraction = summary.get("thruster_saturation_fraction")
    outcomes = evaluate_goals(cfg.goals, result,
                              mission_force=mission.force if mission is not None else None,
                              saturation_fraction=fraction)
    for message in run_warnings(result, fraction, controlled=cfg.control is not None):
        warnings.warn(f"{cfg.name}: {message}", RunWarning, stacklevel=2)
    return outcomes


def write_case_study_outputs(system, result: Result, folder: Path) -> list[str]:
    """Write figures and ``summary.json`` (with ``goals``: one record per goal) and
    ``replay.html`` when meshcat is installed into ``folder``; returns the file names."""
    names = write_figures(result, folder, system.config.name)
    summary = summarize(result)
    summary["goals"] = [o.record() for o in judge_run(system, result, summary)]
    write_atomic_text(folder / "summary.json", json.dumps(summary, indent=2) + "\n")
    names.append("summary.json")
    try:
        from .replay_page import write_replay_html
    except ImportError:
        return names
    write_replay_html(system, result, folder / "replay.html")
    names.append("replay.html")
    return names
