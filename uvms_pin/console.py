"""What ``uvms-pin`` prints on the terminal besides its commands' own output: a run's
headline numbers, each warning once as one line, and stdout guarded against a reader that
closes the pipe early.
"""

from __future__ import annotations

import contextlib
import sys
import warnings


@contextlib.contextmanager
def warnings_after():
    """Hold the warnings raised inside, to print them after the progress bar."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield caught


#: the warnings this command has printed (each once, however often it is raised: a model
#: loaded for the run and again for its replay repeats its load warnings)
PRINTED: set[str] = set()


def print_warnings(caught) -> None:
    """``uvms-pin: warning: ...``, one line each, each once per command."""
    for w in caught:
        print_warning(str(w.message))


def print_warning(text: str) -> None:
    if text not in PRINTED:
        PRINTED.add(text)
        print(f"uvms-pin: warning: {text}", file=sys.stderr)


def read_summary(path) -> dict | None:
    """summary.json, its keys as today's (an older file's upgraded), or None."""
    import json

    from .analysis.metrics import upgrade_summary

    return upgrade_summary(json.loads(path.read_text())) if path.is_file() else None


def _at(value) -> str:
    """``at 1.23 s``, or ``never`` for a time that never came."""
    return "never" if value is None else f"at {value:.3g} s"


def print_summary(s: dict, cfg) -> None:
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


#: exit status when the reader of stdout closed it early (``uvms-pin configs | head -1``):
#: 128 + SIGPIPE, what a shell reports for a Unix tool that the closed pipe stopped
EXIT_PIPE_CLOSED = 141


class ClosedPipeGuard:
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


def show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning as one ``uvms-pin: warning: ...`` line (not Python's two-line form)."""
    print_warning(str(message))
