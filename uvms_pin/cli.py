"""Command line: ``uvms-pin check | run | configs | plugins | view | models | compose |
sweep``.

A CONFIG is a YAML path, or the bare name of a shipped config (``uvms-pin configs``).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
import warnings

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
    """Run each config; exit 2 on a refusal, 3 when a run finished but missed a goal
    (``uvms_pin.analysis.goals.EXIT_GOALS_FAILED``), else 0."""
    from .analysis.feasibility import check_feasibility
    from .analysis.goals import EXIT_GOALS_FAILED, GoalOutcome
    from .runner import build_simulator, check_output_folder, run_config

    _load_plugin_options(args)
    targets = _run_targets(args.config, args.out)
    args.interrupt_hint = "no output folder was replaced by the interrupted run"
    simulators = []
    for config, folder in targets:               # every check before the first run
        check_output_folder(folder.resolve())
        simulators.append(build_simulator(config))
        check_feasibility(simulators[-1].system)  # the actuators can hold it, or refuse
    failed = []
    for simulator, (_config, out) in zip(simulators, targets, strict=True):
        with _warnings_after() as caught:
            written = run_config(simulator, out, progress=not args.quiet, check=False)
        _print_warnings(caught)
        summary = _read_summary(out / "summary.json")
        if not args.quiet:
            for path in written:
                print(f"wrote {path}")
            if summary is not None:
                _print_summary(summary, simulator.system.config)
        goals = (summary or {}).get("goals", [])
        for goal in goals:
            if not args.quiet or not goal["passed"]:
                print("  " + GoalOutcome(**goal).line())
        if any(not g["passed"] for g in goals):
            failed.append(simulator.system.config.name)
    if failed:
        print(f"uvms-pin: goals missed by {', '.join(failed)} (exit {EXIT_GOALS_FAILED})",
              file=sys.stderr)
        return EXIT_GOALS_FAILED
    return 0


@contextlib.contextmanager
def _warnings_after():
    """Hold the warnings raised inside, to print them after the progress bar."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield caught


#: the warnings this command has printed (each once, however often it is raised: a model
#: loaded for the run and again for its replay repeats its load warnings)
_PRINTED: set[str] = set()


def _print_warnings(caught) -> None:
    """``uvms-pin: warning: ...``, one line each, each once per command."""
    for w in caught:
        _print_warning(str(w.message))


def _print_warning(text: str) -> None:
    if text not in _PRINTED:
        _PRINTED.add(text)
        print(f"uvms-pin: warning: {text}", file=sys.stderr)


def _read_summary(path) -> dict | None:
    """summary.json, its keys as today's (an older file's upgraded), or None."""
    import json

    from .analysis.metrics import upgrade_summary

    return upgrade_summary(json.loads(path.read_text())) if path.is_file() else None



def _at(value) -> str:
    """``at 1.23 s``, or ``never`` for a time that never came."""
    return "never" if value is None else f"at {value:.3g} s"


def _print_summary(s: dict, cfg) -> None:
    """The headline numbers of a run that belong to its own mission: the force where it
    has a desired force, the end-effector errors where its primary task is the end
    effector, the paper's roll band and min |q2| only where its IK has those tasks."""
    control = cfg.control
    tasks = {lv.task for lv in control.ik.levels} if control is not None else set()
    if control is not None and any(control.mission.force):
        f = s.get("steady_force_n", {})
        print(f"  steady force [N]: x {f.get('x', 0):.2f}  y {f.get('y', 0):.2f}  "
              f"z {f.get('z', 0):.2f};  within 2 N {_at(s.get('force_settling_time_s'))};  "
              f"peak {s.get('peak_force_n', 0):.1f} N")
    errors = s.get("steady_motion_error_m", {})
    if errors:
        print("  end-effector steady motion error [mm]: "
              + "  ".join(f"{k} {1e3 * v:.2f}" for k, v in errors.items()))
    print(f"  vehicle displacement: max {100 * s['vehicle_max_displacement_m']:.1f} cm, at the "
          f"end {100 * s['vehicle_displacement_end_m']:.1f} cm;  mean speed over the last 5 s "
          f"{s['steady_vehicle_speed_mm_s']:.2f} mm/s")
    line = (f"  final roll {s['final_roll_deg']:.2f} deg, pitch "
            f"{s.get('final_pitch_deg', float('nan')):.2f} deg")
    if "roll_pitch_range" in tasks:
        line += f";  roll inside +-10 deg {_at(s.get('roll_enters_range_s'))}"
    if tasks & {"joint_avoid", "manipulability"}:
        line += f";  min |q2| {s.get('min_abs_q2_deg', float('nan')):.1f} deg"
    print(line)
    if "thruster_saturation_fraction" in s:
        print(f"  thrusters saturated {100 * s['thruster_saturation_fraction']:.1f} % of the "
              f"run ({s['thruster_saturation_time_s']:.3g} s)")
    print(f"  real-time factor {s['real_time_factor']:.1f}")
    for name, c in s.get("contacts", {}).items():
        print(f"  contact {name}: first {_at(c['first_contact_s'])}, losses {c['losses']}, "
              f"peak {c['peak_n']:.1f} N")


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


#: exit status when the reader of stdout closed it early (``uvms-pin configs | head -1``):
#: 128 + SIGPIPE, what a shell reports for a Unix tool that the closed pipe stopped
EXIT_PIPE_CLOSED = 141


class _ClosedPipeGuard:
    """``sys.stdout`` while a command runs: writes pass through until the reader closes the
    pipe (EPIPE); from then on they are dropped, so the command still finishes its work
    (a run still writes its folder) and ends with :data:`EXIT_PIPE_CLOSED`."""

    def __init__(self, stream) -> None:
        self.stream = stream
        self.closed_by_reader = False

    def write(self, text: str) -> int:
        if not self.closed_by_reader:
            try:
                return self.stream.write(text)
            except BrokenPipeError:
                self._closed()
        return len(text)

    def flush(self) -> None:
        if not self.closed_by_reader:
            try:
                self.stream.flush()
            except BrokenPipeError:
                self._closed()

    def _closed(self) -> None:
        """Point the file descriptor at /dev/null, so that the interpreter's last flush at
        exit does not fail again."""
        import os

        self.closed_by_reader = True
        with contextlib.suppress(OSError, ValueError, AttributeError):
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, self.stream.fileno())
            os.close(devnull)

    def __getattr__(self, name: str):
        return getattr(self.stream, name)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``uvms-pin`` console script.  Importing this module loads
    neither NumPy nor Pinocchio (the package's names load lazily): each command imports
    what it needs inside the error handling below, so a Ctrl-C while they load is one line.

    Exit status: 0 done; 2 refused; 3 a goal missed; 130 interrupted; 141 the reader of
    stdout closed it early (the command's work was done, the rest of its output dropped).
    """
    guard = _ClosedPipeGuard(sys.stdout)
    sys.stdout = guard
    shown = warnings.showwarning
    warnings.showwarning = _show_warning
    _PRINTED.clear()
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


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning as one ``uvms-pin: warning: ...`` line (not Python's two-line form)."""
    _print_warning(str(message))


if __name__ == "__main__":
    sys.exit(main())
