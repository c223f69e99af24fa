"""Result: named arrays of a run, saved atomically as .npz, with the config it ran."""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import tempfile
import zipfile
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ResultFileError
from ..physics import kinematics as kin
from ..physics.faults import FAULT_CODES

if TYPE_CHECKING:
    from ..config import SimulationConfig
    from ..physics.actuators import Actuators
    from .system import System


@dataclass
class Result:
    """A simulation's recorded signals, each readable as an attribute (``result.eta``).

    Attributes:
        arrays: name -> array, first axis time (N samples; n joints, p thrusters, P planes):

            * always: ``t`` (N,) [s]; ``q_pin`` (N, 7+n) and ``v`` (N, 6+n), Pinocchio's;
              ``eta`` (N, 6) [m, rad] and ``nu`` (N, 6), the vehicle (eq. 1); ``q``,
              ``qdot`` (N, n), the joints; ``x_ee`` (N, 3) the end effector, inertial;
              ``f_contact`` (N, 3) the force it exerts (eq. 11), ``f_planes`` (N, P, 3)
              and ``penetration`` (N, P) per plane, ``f_measured`` (N, 3) the sensor's;
              ``tau`` and ``tau_applied`` (N, 6+n) commanded and applied; ``thrust``
              (N, p), ``thrust_saturated`` (N, 1); ``current`` (N, 3) [m/s];
            * with a control loop: ``x_ee_ref`` (the end-effector reference; or
              ``x_primary_ref`` when the primary task is on another frame), ``f_des``,
              ``zeta_d``, ``zeta_r``, ``q_pin_r``, ``tau_M``, ``tau_F``, ``in_contact``,
              ``ik_residuals``, ``ik_relaxed``, and the plugins' ``motion_*``, ``force_*``;
            * with faults (docs/faults.md): ``fault_active`` (N, events) 1 while each
              event acts, and as they apply ``thruster_fault``, ``thruster_detected``
              (N, p), ``force_valid`` (N, 1), ``state_valid`` (N, 3), ``joint_locked``
              (N, n).
        config: the configuration mapping it ran (JSON-serialisable).
        meta: names of planes, thrusters, joints, wall time, saturation count, ...
    """

    arrays: dict[str, np.ndarray]
    config: Mapping = field(default_factory=dict)
    meta: dict = field(default_factory=dict)

    def __repr__(self) -> str:
        t = self.arrays.get("t")
        span = f"{float(t[-1]):g} s, {t.size} samples" if t is not None and t.size else "empty"
        name = self.meta.get("name") or (self.config or {}).get("name", "")
        shown = ", ".join(list(self.arrays)[:6])
        more = f", ... ({len(self.arrays)} in all)" if len(self.arrays) > 6 else ""
        return f"Result({name + ': ' if name else ''}{span}; arrays {shown}{more})"

    def __dir__(self) -> list[str]:
        return sorted({*super().__dir__(), *self.__dict__.get("arrays", {})})

    def __getattr__(self, name: str) -> np.ndarray:
        arrays = self.__dict__.get("arrays", {})
        if name in arrays:
            return arrays[name]
        raise AttributeError(f"Result has no array {name!r}; it has {sorted(arrays)}.")

    def __contains__(self, name: str) -> bool:
        return name in self.arrays

    def save(self, path: str | Path) -> Path:
        """Write an .npz atomically: a temporary file in the same folder, then a rename."""
        payload = dict(self.arrays)
        payload["__config__"] = np.array(json.dumps(_jsonable(self.config)))
        payload["__meta__"] = np.array(json.dumps(_jsonable(self.meta)))
        with atomic_path(path) as tmp, open(tmp, "wb") as handle:
            np.savez_compressed(handle, **payload)
        return Path(path)


def _jsonable(value):
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    return value


def load_result(path: str | Path) -> Result:
    """Read a Result written by :meth:`Result.save`.

    Raises:
        ResultFileError: the file is missing, a folder, empty, not an .npz (zip archive),
            truncated or corrupted, or lacks the config and meta a result holds.
    """
    path = Path(path)
    if not path.exists():
        raise ResultFileError(f"result file not found: {path}.")
    what = "not a uvms_pin result (.npz written by Result.save)"
    if path.is_dir():
        raise ResultFileError(f"{path}: is a folder, {what}; give its results.npz.")
    try:
        size = path.stat().st_size
        with open(path, "rb") as handle:
            head = handle.read(8)
    except OSError as exc:
        raise ResultFileError(f"{path}: cannot be read: {exc.strerror or exc}.") from exc
    if size == 0:
        raise ResultFileError(f"{path}: is empty (0 bytes), {what}.")
    if head.startswith(b"\x93NUMPY"):
        raise ResultFileError(f"{path}: is a single .npy array, {what}.")
    if not head.startswith(b"PK\x03\x04"):
        raise ResultFileError(f"{path}: is not an .npz (zip) archive, {what}: it starts "
                              f"with the bytes {head[:4]!r}.")
    if not zipfile.is_zipfile(path):
        raise ResultFileError(f"{path}: is truncated or corrupted ({size} bytes, no complete "
                              f"zip directory), {what}; run it again.")
    member = "?"
    try:
        with np.load(path, allow_pickle=False) as npz:
            names = list(npz.files)
            arrays = {}
            for member in names:
                if not member.startswith("__"):
                    arrays[member] = npz[member]
            for member in ("__config__", "__meta__"):
                if member not in names:
                    raise ResultFileError(f"{path}: has no {member!r} entry, {what}; it "
                                          f"holds {sorted(names)}.")
            member = "__config__"
            config = json.loads(str(npz["__config__"]))
            member = "__meta__"
            meta = json.loads(str(npz["__meta__"]))
    except ResultFileError:
        raise
    except ValueError as exc:
        if "pickle" in str(exc):
            raise ResultFileError(f"{path}: entry {member!r} is an object array, {what} "
                                  "(a result holds numeric arrays only).") from exc
        raise ResultFileError(f"{path}: entry {member!r} is corrupted, {what}: "
                              f"{exc}.") from exc
    except (KeyError, OSError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
        raise ResultFileError(f"{path}: is truncated or corrupted (entry {member!r}: "
                              f"{exc}), {what}; run it again.") from exc
    return Result(arrays, config, meta)


@contextlib.contextmanager
def atomic_path(path: str | Path):
    """Yield a temporary path beside ``path``; on success it replaces ``path`` (mode 0644),
    on any error it is removed: the file is written completely or not at all."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o644)  # mkstemp creates 0600
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_atomic_text(path: str | Path, text: str) -> Path:
    """Write a text file atomically (temporary file, then rename)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def result_from_records(system: System, cfg: SimulationConfig, control_period: float,
                        arrays: dict[str, np.ndarray], telemetry: dict[str, np.ndarray],
                        n: int, wall: float, duration: float,
                        saturated_time: float, saturated_fraction: float,
                        actuators: Actuators) -> Result:
    """The :class:`Result` of ``n`` records: the recorded ``arrays``, those derived from
    them (eta with unwrapped angles, eq. 1; q, nu, qdot), the controller's ``telemetry``,
    and the run's meta: names, limits, periods, saturation and speed."""
    eta = np.zeros((n, 6))
    for i in range(n):
        eta[i] = kin.pin_q_to_paper(arrays["q_pin"][i])[0]
    eta[:, 3:] = np.unwrap(eta[:, 3:], axis=0)
    arrays["eta"] = eta
    arrays["q"] = arrays["q_pin"][:, 7:].copy()
    arrays["nu"] = arrays["v"][:, :6].copy()
    arrays["qdot"] = arrays["v"][:, 6:].copy()
    arrays.update(telemetry)
    meta = {
        "planes": list(system.contacts.names),
        "thrusters": [t.name for t in system.config.system.actuators.thrusters],
        # [N] each thruster's limits along +direction and -direction (its model's, capped
        # by the config's), and the model and command unit of each
        "thrust_limits": {"forward": actuators.max_thrust.tolist(),
                          "reverse": actuators.max_reverse_thrust.tolist()},
        "thruster_models": [t.model for t in system.config.system.actuators.thrusters],
        # the config's fault events, and what the codes of the thruster_fault array mean
        "faults": [dataclasses.asdict(f) for f in system.config.faults],
        "thruster_fault_codes": {"0": "healthy", **{str(code): kind for kind, code
                                                      in FAULT_CODES.items()}},
        "joints": list(system.uvms.joint_names), "dt": cfg.dt,
        "control_period": control_period,
        # [s] simulated time with the thrust command scaled down to the thrusters' limits,
        # counted step by step (the records sample the flag at the record rate)
        "thruster_saturation_time_s": saturated_time,
        "thruster_saturation_fraction": saturated_fraction,   # of the steps taken
        "integrator": cfg.integrator, "wall_time_s": wall,
        "real_time_factor": duration / wall if wall > 0 else math.inf,
        "name": system.config.name,
        "config_dir": system.config.base_dir,
    }
    return Result(arrays, dict(system.config.raw or {}), meta)
