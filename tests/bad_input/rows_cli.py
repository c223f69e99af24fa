"""Command-line rows (issue 15): a one-line message, a non-zero exit, nothing lost.

Every row is refused before anything is simulated, so each takes about a second (the
interpreter's start and, for ``run``, building the simulator).  The results files given
to ``view`` are small fakes written with :meth:`Result.save` (no simulation)."""

from __future__ import annotations

import copy
import os
import stat
from pathlib import Path

import numpy as np
import yaml

import uvms_pin
from uvms_pin.sim.results import Result

from ..conftest import CONFIGS
from .rows import CliRow

# --- helpers: files the rows need ---------------------------------------------------------


def short_config(folder: Path, name: str = "short", base: str = "paper_release.yaml",
                 duration: float = 0.5) -> Path:
    """A full copy of a shipped config (no ``extends``; absolute URDF paths) with a short
    duration, as ``folder/<name>.yaml``; without the config's goals, which judge the whole
    run (these configs test outputs, not outcomes)."""
    data = copy.deepcopy(dict(uvms_pin.load_config(CONFIGS / base).raw))
    data["name"] = name
    data.setdefault("simulation", {})["duration"] = duration
    data.pop("goals", None)
    for part in ("vehicle", "arm"):
        body = data.get("system", {}).get(part)
        if isinstance(body, dict) and isinstance(body.get("urdf"), str) \
                and not body["urdf"].startswith(("/", "package://")):
            body["urdf"] = str((CONFIGS / body["urdf"]).resolve())
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def fake_result(path: Path, arrays: dict | None = None) -> Path:
    """A small results.npz (no simulation): t and q_pin of 3 samples by default."""
    if arrays is None:
        rng = np.random.default_rng(0)
        arrays = {"t": np.arange(3.0), "q_pin": rng.random((3, 9)),
                  "noise": rng.random((200, 50))}           # room to corrupt
    path.parent.mkdir(parents=True, exist_ok=True)
    Result(arrays, {"name": "fake"}, {}).save(path)
    return path


def old_run(folder: Path) -> Path:
    """A folder that looks like an earlier run's (results.npz and summary.json)."""
    fake_result(folder / "results.npz")
    (folder / "summary.json").write_text('{"name": "old"}\n')
    return folder


def _snapshot(folder: Path) -> dict[str, bytes | None]:
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None)
            for p in sorted(folder.rglob("*"))}


_SNAPSHOTS: dict[str, dict] = {}


def keep(tmp: Path, *names: str) -> None:
    """Remember what ``tmp/<name>`` holds, for :func:`unchanged`."""
    for name in names:
        path = tmp / name
        _SNAPSHOTS[str(path)] = (_snapshot(path) if path.is_dir() else
                                 {"": path.read_bytes()} if path.is_file() else {})


def unchanged(*names: str):
    """An ``after`` check: ``tmp/<name>`` is byte for byte what it was, and no hidden
    staging folder was left beside it."""
    def after(tmp: Path) -> None:
        for name in names:
            path = tmp / name
            now = (_snapshot(path) if path.is_dir() else
                   {"": path.read_bytes()} if path.is_file() else {})
            assert now == _SNAPSHOTS[str(path)], f"{path} changed"
        leftovers = [p.name for p in tmp.rglob(".*uvms-*")]
        assert not leftovers, leftovers
    return after


def absent(*names: str):
    """An ``after`` check: nothing was written at ``tmp/<name>``."""
    def after(tmp: Path) -> None:
        for name in names:
            assert not (tmp / name).exists(), f"{tmp / name} was written"
    return after


def both(*checks):
    def after(tmp: Path) -> None:
        for check in checks:
            check(tmp)
    return after


def _read_only(path: Path) -> Path:
    path.chmod(stat.S_IRUSR | stat.S_IXUSR | stat.S_IRGRP | stat.S_IXGRP)
    return path


def writable_again(name: str):
    """Restore the owner's write bit (so that the temporary folder can be removed)."""
    def after(tmp: Path) -> None:
        (tmp / name).chmod(0o755)
    return after


def campaign(tmp: Path, samples, *, grid: int = 0, extra: str = "") -> Path:
    """A campaign file over paper_scheme2 (0.5 s runs)."""
    params = ("  - {name: k, path: 'system.contacts[0].stiffness', distribution: uniform, "
              "low: 1000, high: 2000}\n")
    if grid:
        params = "".join(f"  - {{name: g{i}, path: 'system.contacts[0].{key}', "
                         f"distribution: grid, values: {list(range(1, grid + 1))}}}\n"
                         for i, key in enumerate(("stiffness", "damping")))
    path = tmp / "camp.yaml"
    path.write_text(f"name: camp\nbase: {CONFIGS / 'paper_scheme2.yaml'}\n"
                    f"samples: {samples}\nseed: 1\n"
                    "overrides: {simulation.duration: 0.5}\n"
                    f"parameters:\n{params}{extra}")
    return path


# --- argv builders ------------------------------------------------------------------------


def _run_out_is_a_file(tmp):
    (tmp / "X").write_text("a file the user keeps\n")
    keep(tmp, "X")
    return ["run", str(short_config(tmp)), "--out", "X"]


def _run_out_parent_is_a_file(tmp):
    (tmp / "F").write_text("a file\n")
    keep(tmp, "F")
    return ["run", str(short_config(tmp)), "--out", "F/sub"]


def _run_out_read_only(tmp):
    _read_only(old_run(tmp / "X"))
    keep(tmp, "X")
    return ["run", str(short_config(tmp)), "--out", "X"]


def _run_out_parent_read_only(tmp):
    _read_only(old_run(tmp / "P" / "X").parent)
    keep(tmp, "P")
    return ["run", str(short_config(tmp)), "--out", "P/X"]


def _run_summary_is_a_folder(tmp):
    old_run(tmp / "X")
    (tmp / "X" / "summary.json").unlink()
    (tmp / "X" / "summary.json").mkdir()
    (tmp / "X" / "summary.json" / "inside.txt").write_text("kept\n")
    keep(tmp, "X")
    return ["run", str(short_config(tmp, base="paper_scheme2.yaml")), "--out", "X"]


def _run_out_holds_foreign_files(tmp):
    old_run(tmp / "X")
    (tmp / "X" / "notes.txt").write_text("my notes\n")
    keep(tmp, "X")
    return ["run", str(short_config(tmp)), "--out", "X"]


def _run_out_is_a_foreign_folder(tmp):
    (tmp / "X").mkdir()
    (tmp / "X" / "thesis.tex").write_text("\\documentclass{article}\n")
    keep(tmp, "X")
    return ["run", str(short_config(tmp)), "--out", "X"]


def _run_out_is_the_working_folder(tmp):
    config = short_config(tmp / "cfg")
    keep(tmp, "cfg")
    return ["run", str(config), "--out", "."]


def _run_out_is_a_symlink_to_a_foreign_folder(tmp):
    (tmp / "data").mkdir()
    (tmp / "data" / "measurements.csv").write_text("t,f\n0,1\n")
    (tmp / "X").symlink_to(tmp / "data", target_is_directory=True)
    keep(tmp, "data")
    return ["run", str(short_config(tmp)), "--out", "X"]


def _run_same_stem_two_folders(tmp):
    a = short_config(tmp / "a", "short1")
    b = short_config(tmp / "b", "short1")
    return ["run", str(a), str(b), "--out", "X"]


def _run_same_stem_default_out(tmp):
    a = short_config(tmp / "a", "short1")
    b = short_config(tmp / "b", "short1")
    return ["run", str(a), str(b), "--quiet"]


def _run_same_config_twice(tmp):
    a = short_config(tmp, "short1")
    return ["run", str(a), str(a), "--out", "X"]


def _run_same_stem_other_suffix(tmp):
    a = short_config(tmp, "short1")
    b = tmp / "short1.yml"
    b.write_text(a.read_text())
    return ["run", str(a), str(b), "--out", "X"]


_LOCKS: list[int] = []


def _run_into_a_folder_being_written(tmp):
    import fcntl

    old_run(tmp / "X")
    staging = tmp / ".X.uvms-staging"
    staging.mkdir()
    fd = os.open(staging, os.O_RDONLY)
    fcntl.flock(fd, fcntl.LOCK_EX)           # held by this process until the row's end
    _LOCKS.append(fd)
    keep(tmp, "X")
    return ["run", str(short_config(tmp)), "--out", "X"]


def _release_locks(tmp):
    while _LOCKS:
        os.close(_LOCKS.pop())
    assert (tmp / ".X.uvms-staging").is_dir()    # the other run's folder was not touched
    assert _snapshot(tmp / "X") == _SNAPSHOTS[str(tmp / "X")]


def _view_truncated(tmp):
    path = fake_result(tmp / "R.npz")
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    return ["view", str(path), "--no-open"]


def _view_empty(tmp):
    path = tmp / "R.npz"
    path.write_bytes(b"")
    return ["view", str(path), "--no-open"]


def _view_corrupted(tmp):
    path = fake_result(tmp / "R.npz")
    data = bytearray(path.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 64] = bytes(64)                  # zeros over compressed data
    path.write_bytes(bytes(data))
    return ["view", str(path), "--no-open"]


def _view_missing_q_pin(tmp):
    path = fake_result(tmp / "R.npz", {"t": np.arange(3.0), "eta": np.zeros((3, 6))})
    return ["view", str(path), "--no-open"]


def _view_random_bytes(tmp):
    path = tmp / "R.npz"
    path.write_bytes(np.random.default_rng(1).bytes(4096))
    return ["view", str(path), "--no-open"]


def _view_pickle_bytes(tmp):
    import pickle

    path = tmp / "R.npz"
    path.write_bytes(pickle.dumps({"q_pin": [1, 2, 3]}))
    return ["view", str(path), "--no-open"]


def _view_npy(tmp):
    path = tmp / "R.npz"
    with open(path, "wb") as handle:
        np.save(handle, np.zeros((3, 9)))
    return ["view", str(path), "--no-open"]


def _view_plain_npz(tmp):
    path = tmp / "R.npz"
    np.savez(path, t=np.arange(3.0), q_pin=np.zeros((3, 9)))    # not Result.save
    return ["view", str(path), "--no-open"]


def _view_a_folder(tmp):
    (tmp / "R.npz").mkdir()
    return ["view", str(tmp / "R.npz"), "--no-open"]


def _view_out_is_the_input(tmp):
    path = fake_result(tmp / "R.npz")
    keep(tmp, "R.npz")
    return ["view", str(path), "--no-open", "--out", str(path)]


def _view_out_is_the_input_by_another_name(tmp):
    fake_result(tmp / "run" / "results.npz")
    keep(tmp, "run")
    return ["view", "run/results.npz", "--no-open", "--out", "run/../run/results.npz"]


def _view_out_is_another_npz(tmp):
    path = fake_result(tmp / "R.npz")
    other = fake_result(tmp / "S.npz")
    keep(tmp, "S.npz")
    return ["view", str(path), "--no-open", "--out", str(other)]


def _view_out_is_a_folder(tmp):
    path = fake_result(tmp / "R.npz")
    (tmp / "html").mkdir()
    return ["view", str(path), "--no-open", "--out", "html"]


def _sweep_too_many_samples(tmp):
    return ["sweep", str(campaign(tmp, 1_000_000_000)), "--dry-run"]


def _sweep_too_big_a_grid(tmp):
    return ["sweep", str(campaign(tmp, 1, grid=400)), "--dry-run"]


def _sweep_out_is_a_file(tmp):
    (tmp / "S").write_text("a file\n")
    keep(tmp, "S")
    return ["sweep", str(campaign(tmp, 2)), "--out", "S", "--serial", "--quiet"]


def _sweep_out_read_only(tmp):
    (tmp / "ro").mkdir()
    _read_only(tmp / "ro")
    return ["sweep", str(campaign(tmp, 2)), "--out", "ro/S", "--serial", "--quiet"]


ROWS: list[CliRow] = [
    CliRow("check_a_missing_file", lambda tmp: ["check", str(tmp / "nope.yaml")], "nope.yaml"),
    # run: the output folder (issue 15 items 1-3)
    CliRow("run_out_is_a_file", _run_out_is_a_file, "is a file, not a folder",
           unchanged("X")),
    CliRow("run_out_parent_is_a_file", _run_out_parent_is_a_file, "F is a file",
           unchanged("F")),
    CliRow("run_out_read_only", _run_out_read_only, "is read-only",
           both(writable_again("X"), unchanged("X"))),
    CliRow("run_out_parent_read_only", _run_out_parent_read_only, "is read-only",
           both(writable_again("P"), unchanged("P"))),
    CliRow("run_out_summary_json_is_a_folder", _run_summary_is_a_folder,
           "summary.json (a folder)", unchanged("X")),
    CliRow("run_out_holds_files_a_run_does_not_write", _run_out_holds_foreign_files,
           "notes.txt", unchanged("X")),
    CliRow("run_out_is_a_folder_of_other_files", _run_out_is_a_foreign_folder,
           "thesis.tex", unchanged("X")),
    CliRow("run_out_is_the_working_folder", _run_out_is_the_working_folder, "cfg (a folder)",
           unchanged("cfg")),
    CliRow("run_out_is_a_symlink_to_other_files", _run_out_is_a_symlink_to_a_foreign_folder,
           "measurements.csv", unchanged("data")),
    CliRow("run_into_a_folder_another_run_is_writing", _run_into_a_folder_being_written,
           "another uvms-pin run is writing it", _release_locks),
    CliRow("run_two_configs_of_one_name", _run_same_stem_two_folders,
           "short1.yaml have the same name", absent("X")),
    CliRow("run_two_configs_of_one_name_default_out", _run_same_stem_default_out,
           "out/short1", absent("out")),
    CliRow("run_one_config_given_twice", _run_same_config_twice, "short1.yaml is given twice",
           absent("X")),
    CliRow("run_two_configs_of_one_stem", _run_same_stem_other_suffix, "short1.yml",
           absent("X")),
    # view: the result file (item 6) and the HTML output (item 4)
    CliRow("view_a_truncated_npz", _view_truncated, "is truncated or corrupted"),
    CliRow("view_an_empty_npz", _view_empty, "is empty (0 bytes)"),
    CliRow("view_a_corrupted_npz", _view_corrupted, "corrupted"),
    CliRow("view_an_npz_without_q_pin", _view_missing_q_pin, "has no array 'q_pin'"),
    CliRow("view_random_bytes", _view_random_bytes, "is not an .npz (zip) archive"),
    CliRow("view_a_pickle", _view_pickle_bytes, "is not an .npz (zip) archive"),
    CliRow("view_an_npy_array", _view_npy, "is a single .npy array"),
    CliRow("view_an_npz_not_written_by_a_run", _view_plain_npz, "has no '__config__' entry"),
    CliRow("view_a_folder", _view_a_folder, "R.npz: is a folder"),
    CliRow("view_a_missing_file", lambda tmp: ["view", str(tmp / "none.npz"), "--no-open"],
           "result file not found"),
    CliRow("view_out_is_the_input", _view_out_is_the_input, "is the result file being viewed",
           unchanged("R.npz")),
    CliRow("view_out_is_the_input_by_another_name", _view_out_is_the_input_by_another_name,
           "is the result file being viewed", unchanged("run")),
    CliRow("view_out_is_another_npz", _view_out_is_another_npz, "is an .npz",
           unchanged("S.npz")),
    CliRow("view_out_is_a_folder", _view_out_is_a_folder, "html is a folder",
           absent("html/R.html")),
    # sweep: bounded work (item 9) and the output folder
    CliRow("sweep_a_billion_samples_dry_run", _sweep_too_many_samples,
           "1e+09 runs"),
    CliRow("sweep_a_grid_of_160000_points", _sweep_too_big_a_grid,
           "1.6e+05 runs"),
    CliRow("sweep_out_is_a_file", _sweep_out_is_a_file, "S is a file, not a folder",
           unchanged("S")),
    CliRow("sweep_out_read_only", _sweep_out_read_only, "is read-only",
           both(writable_again("ro"), absent("ro/S"))),
    CliRow("unknown_subcommand", lambda tmp: ["swep", "x.yaml"], "invalid choice: 'swep'"),
]
