"""Command line: ``uvms-pin check | run | configs | plugins | view | models | compose |
sweep``.

A CONFIG is a YAML path, or the bare name of a shipped config (``uvms-pin configs``).
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings

from .console import (
    EXIT_PIPE_CLOSED,
    PRINTED,
    ClosedPipeGuard,
    print_warning,
    show_warning,
)
from .errors import UvmsError


def _cmd_check(args: argparse.Namespace) -> int:
    """Build everything ``run`` builds, short of simulating, for each config; one line per
    refused config on stderr, and exit 2 if any was refused."""
    _load_plugin_options(args)
    refused = 0
    for config in args.config:
        try:
            _check_one(config)
        except UvmsError as exc:
            print(f"uvms-pin: error: {exc}", file=sys.stderr)
            refused += 1
    return 2 if refused else 0


def _load_plugin_options(args: argparse.Namespace) -> None:
    """Import the ``--plugin`` modules and files (relative to the current folder)."""
    if getattr(args, "plugin", None):
        from .loading.plugins import load_plugins

        load_plugins(args.plugin, None, "the command line", key="--plugin")


def _check_one(config: str) -> None:
    """Build what a run builds, print the system, and judge whether its actuators can
    hold it (uvms_pin.analysis.feasibility); raises FeasibilityError when they cannot."""
    from .analysis.feasibility import check_feasibility
    from .errors import FeasibilityError
    from .loading.system_loader import load_system
    from .runner import build_simulator

    system = load_system(config)
    simulator = build_simulator(system)
    simulator.start()                  # the run's data, the controller's reset, the records
    summary = system.summary()
    print(f"config: {config}  ({system.config.name})")
    print(f"dofs: {summary['nv']} (6 vehicle + {summary['n_joints']} joints: "
          f"{', '.join(summary['joints'])})")
    print(f"end-effector frame: {summary['end_effector']}")
    print(f"frames ({len(summary['frames'])}): {', '.join(summary['frames'])}")
    for line in system.body_table():
        print(line)
    state = system.initial_state()
    x_ee = system.end_effector_position(state)
    print(f"initial end-effector position [m]: {x_ee.round(4).tolist()}")
    cfg = simulator.config
    print(f"simulation: {cfg.integrator}, dt {cfg.dt * 1e3:g} ms, control every "
          f"{simulator.control_every} step(s), {round(cfg.duration / cfg.dt)} steps")
    from .config.goal_schema import goal_fit_warnings

    for line in goal_fit_warnings(system.config.goals, cfg.duration):
        print(f"warning: {line}")
    report = check_feasibility(system, warn=False, raise_on_error=False)  # warnings: lines
    for line in report.lines():
        print(line)
    if not report.feasible:
        from .config import config_label

        raise FeasibilityError(f"{config_label(system.config)}: " + "; ".join(report.errors))
    print("ok")


def _run_targets(configs: list[str], out: str | None) -> list[tuple[str, object]]:
    """Each config with its output folder; refuses two configs onto one folder.

    Raises:
        OutputError: two configs (or one given twice) would write the same folder.
    """
    from pathlib import Path

    from .errors import OutputError

    targets = []
    for config in configs:
        if out:
            folder = Path(out) if len(configs) == 1 else Path(out) / Path(config).stem
        else:
            folder = Path("out") / Path(config).stem
        targets.append((config, folder))
    seen: dict = {}
    for config, folder in targets:
        key = folder.resolve()
        if key in seen:
            first = seen[key]
            what = ("is given twice" if Path(first).resolve() == Path(config).resolve()
                    else f"and {config} have the same name")
            raise OutputError(f"{first} {what}: both would write {folder}, and the first "
                              "run would be lost; rename one, or run them one at a time "
                              "with distinct --out folders (nothing was simulated).")
        seen[key] = config
    return targets


def _cmd_run(args: argparse.Namespace) -> int:
    """Run each config (several on worker processes, uvms_pin.run_pool); exit 2 on a
    refusal, 3 when a run finished but missed a goal
    (``uvms_pin.analysis.goals.EXIT_GOALS_FAILED``), else 0."""
    from .analysis.goals import EXIT_GOALS_FAILED
    from .run_pool import run_here, run_in_workers, worker_count

    _load_plugin_options(args)
    targets = _run_targets(args.config, args.out)
    args.interrupt_hint = "no output folder was replaced by the interrupted run"
    jobs = worker_count(args.jobs, len(targets))
    reports = (run_here(targets, args.quiet) if jobs == 1 else
               run_in_workers(targets, jobs, args.quiet, args.plugin or ()))
    failed = []
    for warnings_before, report in reports:
        for text in (*warnings_before, *report.warnings):
            print_warning(text)
        sys.stdout.write(report.text)
        if report.goals_missed:
            failed.append(report.name)
    if failed:
        print(f"uvms-pin: goals missed by {', '.join(failed)} (exit {EXIT_GOALS_FAILED})",
              file=sys.stderr)
        return EXIT_GOALS_FAILED
    return 0


def _param_list(params: type) -> list[str]:
    """``key=default`` (or ``key (required)``) for every field of a plugin's Params."""
    import dataclasses
    from collections.abc import Mapping

    out = []
    for field in dataclasses.fields(params):
        if field.default is not dataclasses.MISSING:
            value = field.default
        elif field.default_factory is not dataclasses.MISSING:
            value = field.default_factory()
        else:
            out.append(f"{field.name} (required)")
            continue
        out.append(f"{field.name}={dict(value) if isinstance(value, Mapping) else value!r}")
    return out


def _cmd_plugins(args: argparse.Namespace) -> int:
    from .control.base import force_schemes, motion_controllers
    from .ik import ik_tasks

    for title, registry in (("motion controllers", motion_controllers()),
                            ("force schemes", force_schemes()),
                            ("IK tasks (control.ik.levels[i].task)", ik_tasks())):
        print(f"{title}:")
        for name, cls in sorted(registry.items()):
            doc = (cls.__doc__ or "").strip().splitlines()
            print(f"  {name:28s} {cls.__module__}.{cls.__qualname__}  {doc[0] if doc else ''}")
            first, *rest = _param_list(cls.Params) or ["none"]
            line = f"      params: {first}"
            for item in rest:              # wrapped at 100 columns, between parameters
                if len(line) + len(item) + 2 > 100:
                    print(line + ",")
                    line = " " * 14 + item
                else:
                    line += ", " + item
            print(line)
    from .physics.integrators import integrators

    print("integrators (simulation.integrator):")
    for name, cls in sorted(integrators().items()):
        doc = (cls.__doc__ or "").strip().splitlines()
        print(f"  {name:28s} order {cls.order}, {cls.evaluations} evaluation(s) per step  "
              f"{doc[0] if doc else ''}")
    return 0


def _cmd_configs(args: argparse.Namespace) -> int:
    """The shipped configs, one a line: the name (for ``run``, ``check``, ``load_system``)
    and the first sentence of its description."""
    import shutil

    from .config.shipped import configs_dir, shipped_configs

    folder = configs_dir()
    configs = shipped_configs()
    width = max(60, shutil.get_terminal_size((100, 24)).columns)
    pad = max((len(name) for name, _ in configs), default=0) + 2
    print(f"shipped configs ({folder}); run one by name: uvms-pin run NAME")
    for name, description in configs:
        line = f"  {name:{pad}s}{description}"
        if len(line) > width and not args.full:
            line = line[:width - 3].rsplit(" ", 1)[0] + "..."
        print(line)
    campaigns = sorted((folder / "campaigns").glob("*.yaml"))
    if campaigns:
        print("campaigns (uvms-pin sweep NAME):")
        for path in campaigns:
            print(f"  {path.stem:{pad}s}{path}")
    return 0


def _cmd_view(args: argparse.Namespace) -> int:
    from .outputs.viz import load_run, view, view_result

    if args.live:
        system, result = load_run(args.result, args.config)
        vis = view(system, result, open=not args.no_open)
        print(f"meshcat is playing {args.result} at {vis.url()}; Ctrl-C to stop.")
        try:
            while True:
                time.sleep(3600)
        except KeyboardInterrupt:
            return 0
    path = view_result(args.result, args.config, html_out=args.out, open=not args.no_open)
    print(f"wrote {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = argparse.ArgumentParser(prog="uvms-pin", description=__doc__)
    parser.add_argument("--version", action="version", version=f"uvms-pin {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    check = sub.add_parser("check", help="build everything a run builds, short of "
                                          "simulating, and print a summary")
    check.add_argument("config", nargs="+", help="one or more configs: YAML paths or "
                                                 "shipped names (uvms-pin configs)")
    check.add_argument("--plugin", action="append", metavar="MODULE_OR_FILE",
                       help="import a plugin module or .py file first (repeatable; "
                            "docs/plugins.md)")
    check.set_defaults(func=_cmd_check)
    run = sub.add_parser("run", help="simulate a config and write results.npz (and more)")
    run.add_argument("config", nargs="+", help="one or more configs: YAML paths or shipped "
                                               "names (uvms-pin configs)")
    run.add_argument("--out", help="output folder (default: out/<config name>; with several "
                                   "configs, one subfolder each)")
    run.add_argument("--quiet", action="store_true", help="no progress bar, no messages")
    run.add_argument("--jobs", "-j", type=int, metavar="N",
                     help="with several configs, run them on N worker processes (default: "
                          "one per core; 1: one after the other in this process)")
    run.add_argument("--plugin", action="append", metavar="MODULE_OR_FILE",
                     help="import a plugin module or .py file first (repeatable; "
                          "docs/plugins.md)")
    run.set_defaults(func=_cmd_run)
    configs = sub.add_parser("configs", help="list the shipped configs (run them by name: "
                                              "uvms-pin run paper_scheme2)")
    configs.add_argument("--full", action="store_true",
                         help="do not cut descriptions to the terminal's width")
    configs.set_defaults(func=_cmd_configs)
    plugins = sub.add_parser("plugins", help="list installed motion controllers, force "
                                              "schemes, IK tasks (with their parameters) and "
                                              "integrators")
    plugins.set_defaults(func=_cmd_plugins)
    view = sub.add_parser("view", help="write (and open) a 3D replay of a results.npz")
    view.add_argument("result")
    view.add_argument("--config", help="config to rebuild the system, a path or a shipped "
                                       "name (default: the one saved)")
    view.add_argument("--out", help="HTML file to write (default: beside the result)")
    view.add_argument("--no-open", action="store_true", help="do not open a browser")
    view.add_argument("--live", action="store_true",
                      help="play it in a live meshcat server instead of writing a file")
    view.set_defaults(func=_cmd_view)
    from .campaign import add_sweep_command
    from .compose.commands import add_compose_command, add_models_command

    add_models_command(sub)
    add_compose_command(sub)
    add_sweep_command(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``uvms-pin`` console script.  Importing this module loads
    neither NumPy nor Pinocchio (the package's names load lazily): each command imports
    what it needs inside the error handling below, so a Ctrl-C while they load is one line.

    Exit status: 0 done; 2 refused; 3 a goal missed; 130 interrupted; 141 the reader of
    stdout closed it early (the command's work was done, the rest of its output dropped).
    """
    guard = ClosedPipeGuard(sys.stdout)
    sys.stdout = guard
    shown = warnings.showwarning
    warnings.showwarning = show_warning
    PRINTED.clear()
    args = None
    try:
        args = build_parser().parse_args(argv)
        status = args.func(args)
    except UvmsError as exc:
        print(f"uvms-pin: error: {exc}", file=sys.stderr)
        status = 2
    except KeyboardInterrupt:
        hint = getattr(args, "interrupt_hint", None)
        print(f"uvms-pin: error: interrupted (Ctrl-C){'; ' + hint if hint else ''}.",
              file=sys.stderr)
        status = 130
    except OSError as exc:                  # a safety net: the file and the reason, one line
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"uvms-pin: error: {where}{exc.strerror or exc}", file=sys.stderr)
        status = 2
    finally:                                # also after --help and --version (SystemExit)
        guard.flush()
        warnings.showwarning = shown
        if sys.stdout is guard:
            sys.stdout = guard.stream
    if guard.closed_by_reader and status == 0:
        return EXIT_PIPE_CLOSED
    return status


if __name__ == "__main__":
    sys.exit(main())
