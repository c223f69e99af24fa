"""The campaign report: ``report.md`` with the success rate of each criterion, metric
statistics and the failed runs, and two figures (matplotlib, Agg canvas): histograms of
the key metrics and each key metric against each varied parameter."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..sim.results import write_atomic_text
from .plan import Plan, PlotColumn

#: metrics reported besides those of the criteria (when the runs have them)
DEFAULT_METRICS = ("force_settling_time_s", "peak_force_n", "max_penetration_m",
                   "vehicle_max_displacement_m", "steady_motion_error_m.x",
                   "steady_motion_error_m.y", "final_roll_deg")
MAX_METRICS = 9
HISTOGRAM_PNG = "report_histograms.png"
SCATTER_PNG = "report_scatter.png"


def _numbers(rows: list[dict], column: str) -> np.ndarray:
    out = [r.get(column) for r in rows]
    return np.array([v if isinstance(v, (int, float)) and not isinstance(v, bool)
                     and v is not None else np.nan for v in out], dtype=float)


def key_metrics(plan: Plan, columns: list[str], rows: list[dict]) -> list[str]:
    """The report's metrics: the campaign's ``report.metrics``, or the criteria's metrics
    then :data:`DEFAULT_METRICS`, those with at least one finite value."""
    wanted = list(plan.spec.report.metrics) or [
        *[m for c in plan.criteria for m in c.metrics], *DEFAULT_METRICS]
    ok = [r for r in rows if r["status"] == "ok"]
    out = [m for m in dict.fromkeys(wanted)
           if m in columns and np.isfinite(_numbers(ok, m)).any()]
    return out[:MAX_METRICS]


def _fmt(x: Any) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    if isinstance(x, float):
        return f"{x:.4g}"
    return str(x)


def _settings(p) -> str:
    keys = ("low", "high", "mean", "std", "error", "nominal", "size", "values",
            "direction_deg", "z", "component", "names", "kinds", "factor")
    parts = []
    for k in keys:
        v = getattr(p, k)
        if v is None:
            continue
        if isinstance(v, tuple) and len(v) > 6:
            v = f"[{len(v)} values]"
        parts.append(f"{k} {v}")
    return ", ".join(parts)


def write_report(plan: Plan, columns: list[str], rows: list[dict], out_dir: Path,
                 executor: str = "", tables: Sequence[Path] = ()) -> list[Path]:
    """Write ``report.md`` and its figures into ``out_dir``; returns the paths."""
    spec = plan.spec
    n_total, n_done = len(plan.runs), len(rows)
    ok = [r for r in rows if r["status"] == "ok"]
    failed = [r for r in rows if r["status"] != "ok"]
    metrics = key_metrics(plan, columns, rows)
    paths: list[Path] = []
    figures = []
    if ok and metrics:
        paths.append(_histograms(plan, ok, metrics, out_dir / HISTOGRAM_PNG))
        figures.append(("Histograms of the key metrics (completed runs; red: each criterion "
                        "on the metric, x, and how many runs meet it)", HISTOGRAM_PNG))
        if plan.plot_columns:
            paths.append(_scatter(plan, ok, metrics, plan.plot_columns, out_dir / SCATTER_PNG))
            figures.append(("Each key metric against each varied parameter (blue: meets "
                            "every criterion; red: misses one)", SCATTER_PNG))

    def rel(p: Path) -> str:  # relative to the working folder when inside it
        p = Path(p).resolve()
        return str(p.relative_to(Path.cwd())) if p.is_relative_to(Path.cwd()) else str(p)

    lines = [f"# Campaign `{spec.name}`", ""]
    if spec.description:
        lines += [" ".join(spec.description.split()), ""]
    walls = [r["wall_time_s"] for r in rows if isinstance(r.get("wall_time_s"), float)]
    source = rel(Path(spec.source)) if spec.source != "<dict>" else spec.source
    lines += [
        f"- base config: `{rel(spec.base_path)}`; campaign file: `{source}`",
        f"- runs: {n_done} of {n_total} finished ({len(ok)} completed, {len(failed)} failed)"
        f"; {spec.samples} samples x {plan.n_grid_points} grid point(s), sampling "
        f"`{spec.sampling}`, seed {spec.seed}",
        f"- table: {', '.join(f'`{p.name}`' for p in tables)} (one row per run)",
    ]
    if walls:
        lines.append(f"- wall time per run: mean {np.mean(walls):.2f} s, max "
                     f"{np.max(walls):.2f} s" + (f"; executor: {executor}" if executor else ""))
    lines += ["", "## Success criteria", ""]
    if plan.criteria:
        lines += ["| criterion | expression | runs meeting it | rate (of all finished) |",
                  "| --- | --- | --- | --- |"]
        for c in plan.criteria:
            n = sum(bool(r.get(f"pass.{c.name}")) for r in rows)
            lines.append(f"| {c.name} | `{c.expression}` | {n} / {n_done} | "
                         f"{_pct(n, n_done)} |")
        n = sum(bool(r.get("pass")) for r in rows)
        lines.append(f"| **all** | every criterion, run completed | {n} / {n_done} | "
                     f"**{_pct(n, n_done)}** |")
    else:
        lines.append("No criteria.")
    lines += ["", "A failed run (it raised or diverged) meets no criterion."]
    lines += _by_fault(plan, rows)
    lines += ["", "## Parameters", "", "| name | path | distribution | settings |",
              "| --- | --- | --- | --- |"]
    for p in spec.parameters:
        lines.append(f"| {p.label} | `{p.path}` | {p.distribution} | {_settings(p)} |")
    if spec.overrides:
        lines += ["", "Fixed for every run: " + ", ".join(
            f"`{k}` = {v!r}" for k, v in spec.overrides.items()) + "."]
    if metrics:
        lines += ["", "## Key metrics (completed runs)", "",
                  "| metric | min | median | 95th percentile | max |",
                  "| --- | --- | --- | --- | --- |"]
        for m in metrics:
            x = _numbers(ok, m)
            x = x[np.isfinite(x)]
            lines.append(f"| {m} | {_fmt(float(x.min()))} | {_fmt(float(np.median(x)))} | "
                         f"{_fmt(float(np.percentile(x, 95)))} | {_fmt(float(x.max()))} |")
    for c in plan.criteria:
        missing = [r for r in ok if not r.get(f"pass.{c.name}")]
        if missing:
            lines += ["", f"Completed runs missing `{c.expression}` ({len(missing)}): " +
                      ", ".join(f"{r['run']} (" + ", ".join(_fmt(r.get(m)) for m in c.metrics)
                                + ")" for r in missing[:20])
                      + (" ..." if len(missing) > 20 else "")]
    if failed:
        lines += ["", "## Failed runs", "", "| run | error |", "| --- | --- |"]
        for r in failed[:50]:
            error = " ".join(str(r.get("error")).split()).replace("|", "/")
            lines.append(f"| {r['run']} | {error[:300]} |")
    for caption, name in figures:
        lines += ["", f"![{caption}]({name})", "", f"*{caption}.*"]
    report = out_dir / "report.md"
    write_atomic_text(report, "\n".join(lines) + "\n")
    return [report, *paths]


def _by_fault(plan: Plan, rows: list[dict]) -> list[str]:
    """Per fault axis, the runs meeting every criterion for each kind, part and grid
    value drawn with it (issue 28); nothing for a campaign without a fault axis."""
    lines: list[str] = []
    grids = [p.label for p in plan.spec.parameters if p.distribution == "grid"]
    for axis in (p for p in plan.spec.parameters if p.distribution == "fault"):
        lines += ["", f"## Faults: `{axis.label}`", "",
                  "| kind | " + "".join(f"{g} | " for g in grids) + "runs | meeting every "
                  "criterion | rate |", "| --- | " + "--- | " * len(grids) + "--- | --- | --- |"]
        groups: dict[tuple, list[dict]] = {}
        for r in rows:
            key = (r.get(f"{axis.label}.kind"), *(r.get(g) for g in grids))
            groups.setdefault(key, []).append(r)
        for key in sorted(groups, key=lambda k: tuple(map(str, k))):
            group = groups[key]
            n = sum(bool(r.get("pass")) for r in group)
            lines.append("| " + " | ".join(_fmt(v) for v in key) +
                         f" | {len(group)} | {n} | {_pct(n, len(group))} |")
    return lines


def _pct(n: int, total: int) -> str:
    return f"{100.0 * n / total:.1f} %" if total else "-"


def _figure(n_rows: int, n_cols: int, w: float, h: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    # fixed margins [in]: a constrained layout costs seconds on a 9 x 4 grid
    left, right, bottom, top = 0.75, 0.15, 0.5, 0.35
    width, height = w * n_cols + left + right, h * n_rows + bottom + top
    fig = Figure(figsize=(width, height))
    fig.subplots_adjust(left=left / width, right=1 - right / width, bottom=bottom / height,
                        top=1 - top / height, wspace=0.35, hspace=0.45)
    FigureCanvasAgg(fig)
    axes = np.atleast_1d(fig.subplots(n_rows, n_cols, squeeze=False)).reshape(n_rows, n_cols)
    return fig, axes


def _save(fig, path: Path) -> Path:
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=90)
    os.replace(tmp, path)
    return path


def _histograms(plan: Plan, ok: list[dict], metrics: list[str], path: Path) -> Path:
    from matplotlib.ticker import MaxNLocator

    n_cols = min(3, len(metrics))
    n_rows = math.ceil(len(metrics) / n_cols)
    fig, axes = _figure(n_rows, n_cols, 3.6, 2.6)
    for ax, m in zip(axes.ravel(), metrics, strict=False):
        x = _numbers(ok, m)
        x = x[np.isfinite(x)]
        ax.hist(x, bins=int(np.clip(np.sqrt(x.size) * 1.5, 5, 30)), color="#4477aa")
        lo, hi = float(x.min()), float(x.max())
        span = max(hi - lo, 1e-12, 1e-3 * max(abs(lo), abs(hi)))
        notes = []
        for condition in (d for c in plan.criteria for d in c.conditions):
            if condition.metric != m:
                continue
            n = sum(condition(r) for r in ok)
            notes.append(f"{condition.expression.replace(m, 'x')}: {n}/{len(ok)}")
            for t in ((-condition.threshold, condition.threshold) if condition.absolute
                      else (condition.threshold,)):
                if lo - 0.3 * span <= t <= hi + 0.3 * span:  # else it would squash the bars
                    ax.axvline(t, color="#cc3311", ls="--", lw=1.2)
        if notes:
            ax.text(0.98, 0.95, "\n".join(notes), transform=ax.transAxes, ha="right",
                    va="top", fontsize=7, color="#cc3311",
                    bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "none"})
        ax.xaxis.set_major_locator(MaxNLocator(5))
        ax.set_xlabel(m, fontsize=8)
        ax.set_ylabel("runs", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in axes.ravel()[len(metrics):]:
        ax.set_visible(False)
    fig.suptitle(f"{plan.spec.name}: {len(ok)} completed runs", fontsize=10)
    return _save(fig, path)


def _scatter(plan: Plan, ok: list[dict], metrics: list[str], params: list[PlotColumn],
             path: Path) -> Path:
    from matplotlib.ticker import MaxNLocator, NullFormatter

    fig, axes = _figure(len(metrics), len(params), 2.7, 2.1)
    passed = np.array([bool(r.get("pass")) for r in ok])
    for i, m in enumerate(metrics):
        y = _numbers(ok, m)
        for j, p in enumerate(params):
            ax = axes[i, j]
            x = _numbers(ok, p.column)
            for mask, color in ((passed, "#4477aa"), (~passed, "#cc3311")):
                ax.scatter(x[mask], y[mask], s=9, color=color, alpha=0.8, linewidths=0)
            if p.log:
                ax.set_xscale("log")
                ax.xaxis.set_minor_formatter(NullFormatter())
            else:
                ax.xaxis.set_major_locator(MaxNLocator(4))
            ax.yaxis.set_major_locator(MaxNLocator(5))
            ax.tick_params(labelsize=6)
            if i == len(metrics) - 1:
                ax.set_xlabel(p.column, fontsize=7)
            if j == 0:
                ax.set_ylabel(m, fontsize=7)
    return _save(fig, path)
