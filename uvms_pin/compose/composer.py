"""Compose a UVMS config from a vehicle and an arm of the listing (``uvms-pin compose``).

:func:`compose` writes a complete, commented YAML config for ``VEHICLE`` + ``ARM`` (names of
:mod:`uvms_pin.model.catalog`), loadable by :func:`uvms_pin.load_system`:

* the vehicle: ``extends:`` its shipped config when that config is the vehicle alone
  (``bluerov2_heavy``: its hydrodynamics and thrusters); else its system block written out,
  with the thrusters of the shipped config that has them (``paper_vehicle``: those of
  ``paper_scheme1``) or none (an ideal 6-dof wrench actuator: example-robot-data's vehicles
  come without a thruster layout);
* the arm, mounted by default **under the front of the vehicle**: on the bottom face of the
  vehicle's collision envelope (largest z, NED), on its centre line, 10 % of the envelope's
  length behind its front face (:data:`MOUNT_SETBACK`), hanging down (a ROS arm turned by
  rpy (180, 0, 0) deg on top of the R_x(pi) of its convention; an NED arm as it is).  The
  front is +x of the body frame; a URDF whose bow is elsewhere (the Falcon's is at +y)
  needs ``--mount-xyz``;
* the hydrodynamics of every link without an entry estimated from its collision shapes
  (``estimate_missing: true``);
* a station-keeping mission: the vehicle held at its start (``frame_position`` and
  ``frame_orientation`` of ``base_ned``) and each arm joint at the middle of its range
  (a pose the arm can reach, clear of its limits), with the sliding-mode law of
  ``configs/bluerov2_alpha5_hover.yaml`` (inertia-scaled gains: bandwidths that suit any
  size);
* the sliding-mode gains checked against the zero-order hold: an arm whose joints are
  strongly coupled (M far from diagonal, e.g. the Panda's wrist) gets its gains lowered
  until the velocity loop's fastest mode is within :data:`MAX_HOLD_RATE`;
* the goals of a station keeping (:data:`STATION_GOALS`);
* with ``trim``, ``system.ballast`` from :mod:`uvms_pin.compose.trim` (lead and foam, B - W to the
  target, no static roll and pitch moments at the mission pose).
"""

from __future__ import annotations

import math
import os
import tempfile
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ConfigError, OutputError
from ..model import catalog, envelope
from ..model.catalog import ARM, VEHICLE, ModelEntry
from .config_text import MOUNT_SETBACK, STATION_GOALS, ConfigParts
from .trim import (
    DEFAULT_NET_BUOYANCY,
    Budget,
    ballast_slots,
    solve_ballast,
    statics,
)

#: [m] the station's depth when the vehicle's shipped config does not start below 0
DEFAULT_DEPTH = 10.0
#: the fastest mode of the joint-space velocity loop at the zero-order hold, T lambda_max(
#: M(q0)^-1 K), K = (k_d + k_sat / boundary_layer) diag M(q0), is kept at or below this
#: (a mode with T lambda > 1 overshoots at every control step, > 2 diverges)
MAX_HOLD_RATE = 1.0
#: [W, B] tolerance of a trim [N], and of its moments [N m]; a trim is corrected until
#: the reloaded system meets them (the ballast's own estimates are exact: one pass does)
_TRIM_FORCE_TOL, _TRIM_MOMENT_TOL = 1.0e-3, 1.0e-4


@dataclass(frozen=True)
class Composed:
    """A composed config: its YAML text, the mapping it holds, and the trim's budget."""

    name: str
    text: str
    data: dict
    budget: Budget | None


def _entry(name: str, kind: str, role: str) -> ModelEntry:
    """The listing's entry of ``name``, which must be of ``kind``."""
    entry = catalog.model_entry(name)
    if entry.kind != kind:
        others = ", ".join(catalog.model_names(kind))
        what = ("a whole UVMS (use it as system.vehicle with no arm)"
                if entry.kind == catalog.UVMS else _article(entry.kind))
        raise ConfigError(f"compose: {role} {name!r} is {what}; expected {_article(kind)}: "
                          f"{others}.")
    return entry


def _article(kind: str) -> str:
    return f"an {kind}" if kind[0] in "aeiou" else f"a {kind}"


def _vehicle_config(entry: ModelEntry) -> tuple[str | None, dict]:
    """(the bare name to extend, or None; the raw mapping of the vehicle's config)."""
    from ..config.files import read_yaml

    if entry.config is None or not entry.config.is_file():
        return None, {}
    raw = read_yaml(entry.config)
    system = raw.get("system") or {}
    urdf = (system.get("vehicle") or {}).get("urdf", "")
    same = (entry.config.parent / urdf).resolve() == entry.urdf.resolve()
    alone = system.get("arm") is None and raw.get("control") is None
    return (entry.config.stem if same and alone else None), raw


def default_mount(vehicle: ModelEntry, arm: ModelEntry
                  ) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """The default mount (xyz [m], rpy [deg], NED body frame): under the front of the
    vehicle, hanging down (see the module docstring)."""
    lo, hi = envelope.collision_extent(vehicle)
    x = hi[0] - MOUNT_SETBACK * (hi[0] - lo[0])
    xyz = tuple(round(float(v), 4) for v in (x, 0.5 * (lo[1] + hi[1]), hi[2]))
    rpy = (180.0, 0.0, 0.0) if arm.convention == "ros" else (0.0, 0.0, 0.0)
    return xyz, rpy


def _depth(depth: float | None, base: dict) -> float:
    if depth is not None:
        if not (math.isfinite(depth) and depth > 0):
            raise ConfigError(f"compose: --depth {depth!r}; expected a depth > 0 m (NED z, "
                              "down).")
        return float(depth)
    start = ((base.get("initial_state") or {}).get("position") or [0.0, 0.0, 0.0])[2]
    return float(start) if float(start) > 0 else DEFAULT_DEPTH


def _vector(value: Sequence[float] | None, default: tuple, what: str) -> tuple:
    if value is None:
        return default
    if len(value) != 3 or not all(math.isfinite(v) for v in value):
        raise ConfigError(f"compose: {what} {list(value)!r}; expected 3 finite numbers.")
    return tuple(float(v) for v in value)


def compose(vehicle: str, arm: str, *, mount_xyz: Sequence[float] | None = None,
            mount_rpy_deg: Sequence[float] | None = None, trim: bool = False,
            net_buoyancy: float = DEFAULT_NET_BUOYANCY, depth: float | None = None,
            command: str = "") -> Composed:
    """Compose the config of ``arm`` mounted on ``vehicle`` (names of ``uvms-pin models``).

    Args:
        mount_xyz: [m] the arm's base in the vehicle's NED body frame (default: under the
            front, :func:`default_mount`).
        mount_rpy_deg: [deg] its orientation (default: hanging down).
        trim: compute ``system.ballast`` (:mod:`uvms_pin.compose.trim`).
        net_buoyancy: the trim's target B - W as a fraction of W (+: rises).
        depth: [m] the station's depth (default: the vehicle config's start, else 10 m).
        command: the command line, for the header.

    Raises:
        ConfigError: an unknown model or one of the wrong kind, a bad vector or depth, an
            impossible trim (with the numbers).
    """
    v_entry = _entry(vehicle, VEHICLE, "vehicle")
    a_entry = _entry(arm, ARM, "arm")
    if not (math.isfinite(net_buoyancy) and -0.5 < net_buoyancy < 0.5):
        raise ConfigError(f"compose: --net-buoyancy {net_buoyancy!r}; expected B - W as a "
                          "fraction of W, e.g. 0.005 (+0.5 %: slightly positive).")
    extends, base = _vehicle_config(v_entry)
    xyz_default, rpy_default = default_mount(v_entry, a_entry)
    xyz = _vector(mount_xyz, xyz_default, "--mount-xyz")
    rpy = _vector(mount_rpy_deg, rpy_default, "--mount-rpy")
    z = _depth(depth, base if extends else {})
    pose = catalog.mid_range_pose(a_entry)
    name = f"{a_entry.name}_on_{v_entry.name}"
    inherited = ()
    if extends is not None:                  # goals that `extends:` would bring in
        from ..loading.config_loader import load_config

        goals = (load_config(v_entry.config).raw or {}).get("goals") or {}
        inherited = tuple(key for key in goals if key not in STATION_GOALS)
    parts = ConfigParts(v_entry, a_entry, extends, base, xyz, rpy, z, pose, name,
                   xyz == xyz_default and rpy == rpy_default, command, inherited)
    data, notes = parts.mapping(ballast=[])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")            # the user sees them when loading it
        system = _load_text(parts.render(data, notes, None))
    if not trim:
        return _with_gains(parts, data, notes, None, system)
    state = system.state([0.0, 0.0, z, 0.0, 0.0, 0.0], np.asarray(pose))
    before = statics(system, state)
    slots = ballast_slots(*envelope.collision_extent(v_entry))
    rho, grav = system.hydro.rho, system.config.system.gravity
    items = solve_ballast(before, slots, rho, grav, net_buoyancy)
    data, notes = parts.mapping(ballast=items)
    text = parts.render(data, notes, None)
    trimmed = _load_text(text)
    after = statics(trimmed, trimmed.state(state.eta, state.q_pin[7:]))
    error = after.net_buoyancy_n - net_buoyancy * after.weight_n
    if abs(error) > _TRIM_FORCE_TOL or max(map(abs, after.moments_nm)) > _TRIM_MOMENT_TOL:
        raise ConfigError(f"compose: the trim left B - W {error:+.3g} N off its target and "
                          f"moments {after.moments_nm} N m (a bug: expected below "
                          f"{_TRIM_FORCE_TOL} N and {_TRIM_MOMENT_TOL} N m).")
    budget = Budget(before, after, tuple(items), net_buoyancy)
    return _with_gains(parts, data, notes, budget, trimmed)


def hold_rate(system, state, params: Mapping) -> float:
    """T lambda_max(M(q)^-1 K) of the sliding-mode law's velocity loop (see
    :data:`MAX_HOLD_RATE`), ``params`` its ``gain_scaling: inertia`` parameters per
    (vehicle, arm), T the config's control period."""
    inertia = system.mass_matrix(state)
    per_group = [k + s / b for k, s, b in zip(params["k_d"], params["k_sat"],
                                               params["boundary_layer"], strict=True)]
    gains = np.array([per_group[0]] * 6 + [per_group[1]] * system.n_joints)
    rates = np.linalg.eigvals(np.linalg.solve(inertia, np.diag(gains * np.diag(inertia))))
    return float(rates.real.max()) / system.config.simulation.control_rate_hz


def _scaled(params: Mapping, group: int, factor: float) -> dict:
    """``params`` with ``k_d`` and ``k_sat`` of one group (0 vehicle, 1 arm) times
    ``factor``, to 3 digits."""
    out = dict(params)
    for key in ("k_d", "k_sat"):
        out[key] = list(params[key])
        out[key][group] = float(f"{params[key][group] * factor:.3g}")
    return out


def _with_gains(parts: ConfigParts, data: dict, notes: dict[str, str], budget: Budget | None,
                system) -> Composed:
    """The composed config, the arm's gains (then the vehicle's) scaled down until the
    velocity loop's fastest mode is within :data:`MAX_HOLD_RATE` (an arm with strongly
    coupled joints makes M far from diagonal, which the inertia-scaled gains ignore)."""
    params = data["control"]["motion_controller"]["params"]
    state = system.state([0.0, 0.0, parts.depth, 0.0, 0.0, 0.0], np.asarray(parts.pose))
    rate = hold_rate(system, state, params)
    if rate > MAX_HOLD_RATE:
        scaled = dict(params)
        for group in (1, 0):                   # the arm first, then the vehicle too
            low, high = 1.0e-3, 1.0
            if hold_rate(system, state, _scaled(scaled, group, low)) > MAX_HOLD_RATE:
                scaled = _scaled(scaled, group, low)
                continue
            for _ in range(30):                # bisection: the rate grows with the gains
                mid = math.sqrt(low * high)
                fast = hold_rate(system, state, _scaled(scaled, group, mid)) > MAX_HOLD_RATE
                low, high = (low, mid) if fast else (mid, high)
            scaled = _scaled(scaled, group, low)
            break
        data["control"]["motion_controller"]["params"] = scaled
        notes["control.motion_controller.params.k_d"] = (
            f"vehicle, arm; lowered from {params['k_d']} (and k_sat): the loop's fastest "
            f"mode T lambda_max(M^-1 K) was {rate:.3g}, now "
            f"{hold_rate(system, state, scaled):.3f} (compose keeps it <= {MAX_HOLD_RATE:g})")
    return Composed(parts.name, parts.render(data, notes, budget), data, budget)


def _load_text(text: str):
    """Load a config's text through the real loader (``extends:`` included)."""
    from ..loading.system_loader import load_system

    with tempfile.TemporaryDirectory(prefix="uvms-compose-") as folder:
        path = Path(folder) / "composed.yaml"
        path.write_text(text, encoding="utf-8")
        return load_system(path)


def write_composed(composed: Composed, out: str | Path, overwrite: bool = False) -> Path:
    """Write ``composed.text`` to ``out`` (atomically: a temporary file, then renamed).

    Raises:
        OutputError: ``out`` exists (and not ``overwrite``), is a folder, or its folder is
            missing or not writable.
    """
    out = Path(out)
    if out.is_dir():
        raise OutputError(f"{out}: a folder; expected the path of the YAML file to write.")
    if out.exists() and not overwrite:
        raise OutputError(f"{out}: exists; give another --out, or --force to replace it.")
    if not out.parent.resolve().is_dir():
        raise OutputError(f"{out}: the folder {out.parent} does not exist.")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent)
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(composed.text)
        os.replace(tmp, out)
    except OSError as exc:
        raise OutputError(f"{out}: cannot write it: {exc.strerror or exc}.") from exc
    return out


# ----------------------------------------------------------------------------- the text


__all__ = ["DEFAULT_DEPTH", "MAX_HOLD_RATE", "Composed", "compose", "default_mount",
           "hold_rate", "write_composed"]
