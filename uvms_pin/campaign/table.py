"""The results table: one row per run (parameters, pass/fail, flattened metrics, status,
error, wall time), written as CSV always and as Parquet when pyarrow is installed.

Every column but ``wall_time_s`` depends only on the campaign, so two executions of the
same campaign give the same table, bit for bit (floats are written with ``repr``, which
reads back exactly).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from ..sim.results import atomic_path, write_atomic_text

#: metrics left out of the table: they measure the machine, not the run
TIMING_METRICS = ("real_time_factor",)
#: columns that are the same for every execution of a campaign; all but wall_time_s
TIMING_COLUMNS = ("wall_time_s",)


def flatten_metrics(summary: Mapping | None, prefix: str = "") -> dict[str, Any]:
    """``{"contacts": {"floor": {"losses": 0}}}`` -> ``{"contacts.floor.losses": 0}``;
    lists become ``name[k]``; the timing metrics are left out."""
    out: dict[str, Any] = {}
    for key, value in (summary or {}).items():
        name = f"{prefix}{key}"
        if name in TIMING_METRICS:
            continue
        if isinstance(value, Mapping):
            out.update(flatten_metrics(value, name + "."))
        elif isinstance(value, (list, tuple)):
            out.update({f"{name}[{k}]": v for k, v in enumerate(value)})
        else:
            out[name] = value
    return out


def build_rows(records: Iterable[Mapping], parameter_columns: list[str], criteria,
               metric_names: Iterable[str] = ()) -> tuple[list[str], list[dict[str, Any]]]:
    """Columns and rows, sorted by run index.  ``criteria`` are
    :class:`~uvms_pin.campaign.criteria.Criterion`; a failed run meets none."""
    records = sorted(records, key=lambda r: r["run"])
    metric_cols = list(dict.fromkeys(metric_names))
    flat = []
    for r in records:
        m = flatten_metrics(r.get("metrics")) if r["status"] == "ok" else {}
        flat.append(m)
        metric_cols.extend(k for k in m if k not in metric_cols)
    crit_cols = [f"pass.{c.name}" for c in criteria]
    columns = ["run", "status", "pass", *crit_cols, *parameter_columns, *metric_cols,
               "error", "diverged_at_s", "wall_time_s"]
    rows = []
    for r, m in zip(records, flat, strict=True):
        ok = [c(m) for c in criteria]
        row = {"run": r["run"], "status": r["status"], "pass": all(ok) and r["status"] == "ok"}
        row.update(zip(crit_cols, ok, strict=True))
        params = r.get("parameters", {})
        row.update({c: params.get(c) for c in parameter_columns})
        row.update({c: m.get(c) for c in metric_cols})
        row["error"] = r.get("error")
        row["diverged_at_s"] = r.get("diverged_at_s")   # [s] a run that diverged, else None
        row["wall_time_s"] = r.get("wall_time_s")
        rows.append(row)
    return columns, rows


def csv_cell(value: Any) -> str:
    """A value as results.csv writes it."""
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return " ".join(value.split("\n"))
    return str(value)


def table_csv(columns: list[str], rows: list[dict[str, Any]]) -> str:
    """The table as CSV text (None -> empty cell, floats by ``repr``)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([csv_cell(row.get(c)) for c in columns])
    return buf.getvalue()


def write_csv(path: Path, columns: list[str], rows: list[dict[str, Any]]) -> Path:
    """Write the table as CSV, atomically."""
    return write_atomic_text(path, table_csv(columns, rows))


def _column_type(values: list[Any]) -> str:
    present = [v for v in values if v is not None]
    if present and all(isinstance(v, bool) for v in present):
        return "bool"
    if present and all(isinstance(v, int) and not isinstance(v, bool) for v in present):
        return "int64"
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
        return "float64"
    return "string"


def write_parquet(path: Path, columns: list[str], rows: list[dict[str, Any]]) -> Path | None:
    """Write the table as Parquet, atomically; None when pyarrow is not installed."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    arrays = {}
    for c in columns:
        values = [row.get(c) for row in rows]
        kind = _column_type(values)
        if kind == "float64":
            values = [None if v is None else float(v) for v in values]
        elif kind == "string":
            values = [None if v is None else str(v) for v in values]
        arrays[c] = pa.array(values, type=getattr(pa, kind)() if kind != "bool"
                             else pa.bool_())
    table = pa.table(arrays)
    with atomic_path(path) as tmp:
        pq.write_table(table, str(tmp))
    return path


def read_csv(path: str | Path) -> tuple[list[str], list[list[str]]]:
    """The header and the rows of a table written by :func:`write_csv`, as text."""
    with open(path, newline="") as handle:
        reader = csv.reader(handle)
        header = next(reader)
        return header, list(reader)
