"""A run's output folder, replaced as a whole (``uvms-pin run --out``).

Every output is written into a staging folder beside the target (``.<name>.uvms-staging``,
one name, reused), which is then swapped in.  On Linux the swap is one atomic step
(``renameat2(RENAME_EXCHANGE)``); elsewhere, or on a filesystem without it, the old run is
first renamed aside to ``.<name>.uvms-old`` and the new one renamed in.  The next run into
the same folder recovers from an interrupted swap (it puts the old run back if the new one
never arrived) and removes stale staging folders, so that a kill -9 at any moment leaves
one whole run, the old or the new, and no hidden folders pile up.

Before simulating, the target is checked: a file where the folder goes, a read-only
folder, a folder that holds anything a run does not write (so that ``--out .`` cannot wipe
a folder), and the free disk space against an estimate of the results' size.

Concurrent runs into nested folders (``--out nest`` and ``--out nest/inner``): the outer
run's swap would remove the inner run's folder, so a run refuses an ``--out`` inside or
around a folder that another live run is writing (its staging folder is locked).  Each run
takes its own staging lock *first* and only then looks for live runs above and below its
folder, so of two runs started together at least one sees the other.
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import stat
import sys
from collections.abc import Iterator
from pathlib import Path

from ..errors import OutputError

#: suffix of the staging folder (``.<name>`` + it), beside the target
STAGING_SUFFIX = ".uvms-staging"
#: suffix of the old run while it is moved aside (the non-atomic swap only)
OLD_SUFFIX = ".uvms-old"
#: the kinds of file a run (or ``uvms-pin view`` beside it) writes into its folder
RUN_FILE_SUFFIXES = (".npz", ".json", ".png", ".pdf", ".svg", ".html", ".tmp")


def _hidden(out_dir: Path, suffix: str) -> Path:
    return out_dir.parent / f".{out_dir.name}{suffix}"


def os_reason(exc: OSError) -> str:
    """The reason an OSError gives, without its errno prefix."""
    return exc.strerror or str(exc) if exc.errno else str(exc)


def _read_only(path: Path) -> bool:
    """No write permission bit for the owner (checked by mode, so root is told too), or
    a read-only filesystem."""
    try:
        st = path.stat()
        ro_fs = bool(os.statvfs(path).f_flag & os.ST_RDONLY)
    except OSError:
        return False
    return ro_fs or not (st.st_mode & stat.S_IWUSR) or not os.access(path, os.W_OK)


def foreign_entries(out_dir: Path) -> list[str]:
    """What in an existing ``out_dir`` a run did not write (a run folder holds only
    results.npz, figures, summary.json and HTML replays; no folders)."""
    odd = []
    for entry in sorted(out_dir.iterdir()):
        if entry.is_symlink() or not entry.is_file():
            kind = "a symlink" if entry.is_symlink() else "a folder"
            odd.append(f"{entry.name} ({kind})")
        elif entry.suffix not in RUN_FILE_SUFFIXES:
            odd.append(entry.name)
    has_results = (out_dir / "results.npz").is_file()
    if not odd and not has_results and any(out_dir.iterdir()):
        odd.append("no results.npz")
    return odd


def check_output_folder(out_dir: Path) -> None:
    """Refuse, before any work, an ``out_dir`` a run cannot replace as a whole.

    Raises:
        OutputError: a file where the folder goes, a parent that is a file, a read-only
            folder or parent, a folder holding files a run does not write.
    """
    try:
        recover(out_dir)
    except OSError as exc:
        raise OutputError(f"--out {out_dir}: cannot recover an interrupted earlier run "
                          f"beside it: {os_reason(exc)}.") from exc
    refuse_nested_runs(out_dir)
    for parent in (out_dir, *out_dir.parents):
        if parent.exists() or parent.is_symlink():
            break
    else:  # pragma: no cover - the root exists
        parent = Path(out_dir.anchor or ".")
    if parent != out_dir and not parent.is_dir():
        raise OutputError(f"--out {out_dir}: {parent} is a file, not a folder.")
    if parent == out_dir:
        if not out_dir.is_dir():
            raise OutputError(f"--out {out_dir} is a file, not a folder; a run writes a "
                              "folder (results.npz, figures, summary.json): choose another "
                              "--out or remove the file.")
        if _read_only(out_dir):
            raise OutputError(f"--out {out_dir} is read-only (mode "
                              f"{stat.filemode(out_dir.stat().st_mode)}); a run replaces "
                              "the folder as a whole: make it writable or choose another "
                              "--out.")
        odd = foreign_entries(out_dir)
        if odd:
            raise OutputError(f"--out {out_dir} holds {', '.join(odd[:4])}"
                              f"{' ...' if len(odd) > 4 else ''}, which a run does not write; "
                              "a run replaces its folder as a whole, so it refuses to replace "
                              "this one: choose a new or empty --out, or move them away.")
        parent = out_dir.parent
    if _read_only(parent):
        raise OutputError(f"--out {out_dir}: the folder {parent} is read-only; the run's "
                          "folder is built beside its target: choose another --out.")


def check_free_space(out_dir: Path, needed: float) -> None:
    """Raises OutputError when the disk of ``out_dir`` has less free space than needed."""
    for folder in (out_dir, *out_dir.parents):
        if folder.is_dir():
            break
    try:
        free = shutil.disk_usage(folder).free
    except OSError:
        return
    if needed > free:
        raise OutputError(f"--out {out_dir}: the run needs about {_size(needed)} on disk and "
                          f"{folder} has {_size(free)} free; free some space or choose "
                          "another --out (nothing was simulated).")


def _size(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if n < 1024 or unit == "TiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n} B"  # pragma: no cover


def recover(out_dir: Path) -> None:
    """Finish or undo an interrupted swap into ``out_dir`` and remove stale staging:

    - the old run moved aside and no new run in its place: the old run goes back;
    - the old run moved aside and the new run in place: the old run is removed;
    - a staging folder no live run holds: removed.
    """
    old = _hidden(out_dir, OLD_SUFFIX)
    if old.is_dir() and not old.is_symlink():
        if not out_dir.exists() and not out_dir.is_symlink():
            os.rename(old, out_dir)
        else:
            shutil.rmtree(old, ignore_errors=True)
    staging = _hidden(out_dir, STAGING_SUFFIX)
    if staging.is_dir() and not staging.is_symlink():
        with contextlib.suppress(OSError), _locked(staging, blocking=False):
            shutil.rmtree(staging, ignore_errors=True)


#: at most this many folders are searched under an --out for live runs inside it (a run
#: folder holds no folders, so only a folder that will be refused anyway is larger)
MAX_NESTED_SEARCH = 2000


def _live_staging(staging: Path) -> bool:
    """Whether ``staging`` is a staging folder that a live run holds locked."""
    if not staging.is_dir() or staging.is_symlink():
        return False
    try:
        with _locked(staging, blocking=False):
            return False
    except BlockingIOError:
        return True
    except OSError:                           # gone meanwhile, or unreadable: not a live run
        return False


def _runs_inside(out_dir: Path) -> Iterator[Path]:
    """The target folders of the live runs writing somewhere inside ``out_dir``."""
    if not out_dir.is_dir() or out_dir.is_symlink():
        return
    for n, (root, dirs, _files) in enumerate(os.walk(out_dir)):
        if n >= MAX_NESTED_SEARCH:
            return
        for name in dirs:
            if name.startswith(".") and name.endswith(STAGING_SUFFIX) \
                    and _live_staging(Path(root) / name):
                yield Path(root) / name[1:-len(STAGING_SUFFIX)]


def refuse_nested_runs(out_dir: Path) -> None:
    """Refuse an ``out_dir`` inside or around a folder that another live run is writing:
    the outer run's swap would remove the inner run's folder.

    Raises:
        OutputError: naming the other run's folder.
    """
    for parent in out_dir.parents:
        if _live_staging(_hidden(parent, STAGING_SUFFIX)):
            raise OutputError(
                f"--out {out_dir} is inside {parent}, which another uvms-pin run is writing "
                "now; that run replaces its folder as a whole when it ends, and this run's "
                f"outputs would go with it: wait for it to finish, or choose an --out "
                f"outside {parent} (nothing was simulated).")
    inner = next(_runs_inside(out_dir), None)
    if inner is not None:
        raise OutputError(
            f"--out {out_dir} holds {inner}, which another uvms-pin run is writing now; "
            "replacing the folder as a whole would remove that run's outputs: wait for it "
            "to finish, or choose another --out (nothing was simulated).")


@contextlib.contextmanager
def _locked(folder: Path, blocking: bool = True) -> Iterator[None]:
    """An exclusive flock on a folder (released by the kernel if the process dies);
    OSError (EWOULDBLOCK) when another process holds it and not ``blocking``."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | (0 if blocking else fcntl.LOCK_NB))
        yield
    finally:
        os.close(fd)


@contextlib.contextmanager
def staging_folder(out_dir: Path) -> Iterator[Path]:
    """A fresh staging folder beside ``out_dir``, locked while the run writes it and
    removed afterwards (whatever happens); it is always the same name.  Once it is locked,
    a live run inside or around ``out_dir`` is refused (:func:`refuse_nested_runs`).

    Raises:
        OutputError: another run is writing the same folder, or one inside or around it;
            or the staging folder cannot be created (permissions, a read-only filesystem).
    """
    staging = _hidden(out_dir, STAGING_SUFFIX)
    try:
        out_dir.parent.mkdir(parents=True, exist_ok=True)
        staging.mkdir()
    except FileExistsError as exc:
        raise OutputError(f"--out {out_dir}: another uvms-pin run is writing it (its "
                          f"staging folder {staging} is in use); wait for it or choose "
                          "another --out.") from exc
    except OSError as exc:
        raise OutputError(f"--out {out_dir}: cannot create the staging folder {staging}: "
                          f"{os_reason(exc)}.") from exc
    try:
        with _locked(staging):
            refuse_nested_runs(out_dir)       # after the lock: a later run now sees this one
            yield staging
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def swap_in(staging: Path, out_dir: Path) -> None:
    """Put the staged run in place of ``out_dir``: one atomic exchange where the system
    has it, else rename the old run aside, rename the new one in, remove the old one."""
    if out_dir.is_dir() and _exchange(staging, out_dir):
        shutil.rmtree(staging, ignore_errors=True)      # now the old run
        return
    if not out_dir.exists():
        os.rename(staging, out_dir)
        return
    old = _hidden(out_dir, OLD_SUFFIX)
    shutil.rmtree(old, ignore_errors=True)
    os.rename(out_dir, old)
    os.rename(staging, out_dir)
    shutil.rmtree(old, ignore_errors=True)


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _exchange(a: Path, b: Path) -> bool:
    """Swap two directories atomically (Linux renameat2 RENAME_EXCHANGE); False when the
    system or the filesystem cannot."""
    if not sys.platform.startswith("linux"):
        return False
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                          ctypes.c_uint]
    renameat2.restype = ctypes.c_int
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP, errno.EXDEV):
        return False
    raise OSError(err, os.strerror(err), str(b))
