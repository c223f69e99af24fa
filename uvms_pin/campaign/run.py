"""Run a campaign: plan it (every check before the first run), execute the runs not yet
finished, save each run as it finishes, then write the table and the report.

Output folder::

    OUT/campaign.json         what was run (campaign, base config, columns, runs)
    OUT/runs/run_00012.json   one per finished run, written atomically (temp + rename)
    OUT/results.csv           the table; results.parquet too when pyarrow is installed
    OUT/report.md             criteria success rates, statistics, failed runs; + 2 PNGs
"""

from __future__ import annotations

import contextlib
import json
import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from .. import __version__
from ..errors import OutputError, UvmsError
from ..sim.results import write_atomic_text
from .executors import make_executor
from .plan import Plan, make_plan
from .report import HISTOGRAM_PNG, SCATTER_PNG, write_report
from .spec import CampaignSpec, load_campaign
from .table import build_rows, write_csv, write_parquet

RUN_FILE = "run_{:05d}.json"


@dataclass
class CampaignOutcome:
    """What a campaign produced."""

    out_dir: Path
    n_runs: int                                  # runs in the campaign
    n_finished: int                              # with a record (this time or before)
    n_failed: int
    n_executed: int                              # run by this call
    pass_rates: dict[str, float]                 # criterion (and "all") -> fraction
    paths: list[Path] = field(default_factory=list)
    wall_time_s: float = 0.0


def run_file(out_dir: Path, index: int) -> Path:
    """The record file of run ``index``."""
    return Path(out_dir) / "runs" / RUN_FILE.format(index)


def _read_records(runs_dir: Path) -> dict[int, dict]:
    """The readable run records in ``runs_dir`` (a torn or foreign file is skipped)."""
    out = {}
    for path in sorted(runs_dir.glob("run_*.json")):
        try:
            record = json.loads(path.read_text())
            out[int(record["run"])] = record
        except (OSError, ValueError, KeyError, TypeError):
            continue
    return out


#: what a campaign derives from its records (rewritten at the end of every execution)
DERIVED_FILES = ("results.csv", "results.parquet", "report.md", HISTOGRAM_PNG, SCATTER_PNG)


def remove_derived(out_dir: Path) -> None:
    """Delete the table and the report of ``out_dir`` (kept: campaign.json, the records)."""
    for name in DERIVED_FILES:
        (Path(out_dir) / name).unlink(missing_ok=True)


def _check_out(out_dir: Path) -> None:
    """Refuse, before any run, an output folder that is a file or read-only.

    Raises:
        OutputError: as above.
    """
    import os

    for folder in (out_dir, *out_dir.parents):
        if folder.exists():
            break
    if not folder.is_dir():
        raise OutputError(f"--out {out_dir}: {folder} is a file, not a folder; a campaign "
                          "writes a folder (runs/, results.csv, report.md).")
    if not (folder.stat().st_mode & 0o200) or not os.access(folder, os.W_OK):
        raise OutputError(f"--out {out_dir}: {folder} is read-only; make it writable or "
                          "choose another --out.")


def _manifest(plan: Plan) -> dict[str, Any]:
    spec = plan.spec
    return {"name": spec.name, "campaign": spec.source, "uvms_pin_version": __version__,
            "base": str(spec.base_path),
            "spec": {k: v for k, v in asdict(spec).items() if k not in ("source", "base_dir")},
            "n_runs": len(plan.runs), "parameter_columns": plan.parameter_columns,
            "runs": [{"run": r.index, "config_hash": r.config_hash, "parameters": r.columns}
                     for r in plan.runs]}


def run_campaign(campaign: str | Path | Mapping | CampaignSpec, out: str | Path | None = None,
                 *, serial: bool = False, jobs: int | None = None, workers: int | None = None,
                 scheduler: str | None = None, resume: bool = False, overwrite: bool = False,
                 retry_failed: bool = False, max_runs: int | None = None,
                 progress: bool = True) -> CampaignOutcome:
    """Run a campaign file; see the module docstring for what it writes.

    Args:
        campaign: a campaign file, mapping or spec.
        out: output folder (default ``out/<campaign file stem>``).
        serial, jobs, workers, scheduler: the executor (default: local processes, one per
            core); ``workers`` starts a Dask LocalCluster, ``scheduler`` uses a cluster.
        resume: keep the finished runs in ``out`` (those whose config is unchanged).
        overwrite: delete the run records in ``out`` and start again.
        retry_failed: with ``resume``, run the failed runs again.
        max_runs: run at most this many of the remaining runs (the rest with ``resume``).
        progress: a progress bar on stderr.

    Raises:
        ConfigError: a bad campaign, before any run starts.
        UvmsError: ``out`` holds runs and neither ``resume`` nor ``overwrite`` is given.
    """
    spec = campaign if isinstance(campaign, CampaignSpec) else load_campaign(campaign)
    plan = make_plan(spec)
    if out is None:
        stem = Path(spec.source).stem if spec.source != "<dict>" else spec.name
        out = Path("out") / stem
    out_dir = Path(out)
    runs_dir = out_dir / "runs"
    existing = _read_records(runs_dir) if runs_dir.is_dir() else {}
    if existing and not (resume or overwrite):
        raise UvmsError(f"{runs_dir} already holds {len(existing)} run(s): pass --resume to "
                        "go on with them or --overwrite to start again.")
    _check_out(out_dir)
    if overwrite:
        # the table and the report first: a kill on the way leaves records of the old
        # campaign (resumable) and no table of them beside the new records, never a mix
        remove_derived(out_dir)
        for path in runs_dir.glob("run_*.json"):
            path.unlink()
        existing = {}
    if max_runs is not None and max_runs < 0:
        raise UvmsError(f"max_runs must be >= 0, got {max_runs}.")
    executor = make_executor(serial, jobs, workers, scheduler)  # its errors before any write
    done: dict[int, dict] = {}
    for run in plan.runs:
        record = existing.get(run.index)
        if (record is not None and record.get("config_hash") == run.config_hash
                and not (retry_failed and record.get("status") != "ok")):
            done[run.index] = record
    pending = [r for r in plan.runs if r.index not in done]
    if max_runs is not None:
        pending = pending[:max_runs]
    runs_dir.mkdir(parents=True, exist_ok=True)
    write_atomic_text(out_dir / "campaign.json", json.dumps(_manifest(plan), indent=1) + "\n")

    t0 = time.perf_counter()
    by_index = {r.index: r for r in pending}
    tasks = [{"run": r.index, "config": r.config} for r in pending]
    bar = _progress_bar(len(plan.runs), len(done), spec.name, progress)
    n_failed = sum(r.get("status") != "ok" for r in done.values())
    try:
        with executor, contextlib.closing(executor.map_unordered(tasks)) as records:
            for record in records:
                planned = by_index[record["run"]]
                record["config_hash"] = planned.config_hash
                record["parameters"] = planned.columns
                record["uvms_pin_version"] = __version__
                write_atomic_text(run_file(out_dir, planned.index),
                                  json.dumps(record, indent=1) + "\n")
                done[planned.index] = record
                n_failed += record["status"] != "ok"
                if bar is not None:
                    bar.set_postfix(failed=n_failed, refresh=False)
                    bar.update()
    finally:
        if bar is not None:
            bar.close()
    elapsed = time.perf_counter() - t0

    columns, rows = build_rows([done[i] for i in sorted(done)], plan.parameter_columns,
                               plan.criteria, plan.metric_names)
    tables = [write_csv(out_dir / "results.csv", columns, rows)]
    parquet = write_parquet(out_dir / "results.parquet", columns, rows)
    if parquet is not None:
        tables.append(parquet)
    paths = [*tables, *write_report(plan, columns, rows, out_dir, executor.description, tables)]
    n_done = len(rows)
    rates = {c.name: (sum(bool(r[f"pass.{c.name}"]) for r in rows) / n_done if n_done
                      else float("nan")) for c in plan.criteria}
    rates["all"] = sum(bool(r["pass"]) for r in rows) / n_done if n_done else float("nan")
    return CampaignOutcome(out_dir, len(plan.runs), n_done,
                           sum(r["status"] != "ok" for r in rows), len(pending), rates,
                           paths, elapsed)


def _progress_bar(total: int, initial: int, name: str, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc=name, unit="run", dynamic_ncols=True)
