"""A System from a config file, a dict or a :class:`~uvms_pin.config.Config`: the config
loaded, its model built, and the values whose valid range depends on the model checked
(sizes, frame names, the IK solver)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ..config import Config, PartConfig, config_label
from ..errors import ConfigError, ModelError, StateError, UvmsError, close_matches
from ..model.composition import PartSpec
from ..model.uvms_model import UvmsModel, load_uvms_model
from ..physics.integrators import integrator_class
from ..sim.system import System
from .config_loader import load_config


def part_spec(part: PartConfig) -> PartSpec:
    """A config's part (angles in degrees) as the model's :class:`PartSpec` (radians)."""
    return PartSpec(urdf=part.urdf, convention=part.convention, parent_link=part.parent_link,
                    xyz=tuple(part.xyz), rpy=tuple(np.radians(part.rpy_deg)),
                    prefix=part.prefix, locked_joints=tuple(part.locked_joints.items()),
                    armature=tuple(part.armature.items()))


def _check_against_model(cfg: Config, uvms: UvmsModel, label: str) -> None:
    """Config values whose valid range depends on the model: sizes and frame names."""
    n = uvms.model.nv - 6
    nv = uvms.model.nv
    joints = cfg.initial_state.joints_deg
    if joints and len(joints) != n:
        raise ConfigError(f"{label}: key 'initial_state.joints_deg' has {len(joints)} entries "
                          f"{list(joints)}; expected {n} (one per joint: "
                          f"{', '.join(uvms.joint_names) or 'none'}) or [] for zeros.")
    for i, fault in enumerate(cfg.faults):
        size = {"joint_encoders": n, "velocity": nv}.get(fault.component)
        if size is not None and fault.value is not None and len(fault.value) != size:
            raise ConfigError(
                f"{label}: key 'faults[{i}].value' has {len(fault.value)} entries "
                f"{list(fault.value)}; expected {size}, one per entry of the "
                f"{fault.component.replace('_', ' ')} signal ("
                + ("q_1..q_n" if size == n else "nu_1, nu_2 and qdot") + ").")
        if fault.component == "joint" and fault.name not in uvms.joint_names:
            raise ConfigError(
                f"{label}: key 'faults[{i}].name' is {fault.name!r}, which is not a joint of "
                f"the model.{close_matches(str(fault.name), uvms.joint_names)} Expected one "
                f"of: {list(uvms.joint_names) or 'none (the model has no joint)'}.")
    frames = [f.name for f in uvms.model.frames]
    for i, plane in enumerate(cfg.system.contacts):
        if plane.frame is not None and plane.frame not in frames:
            raise ConfigError(f"{label}: key 'system.contacts[{i}].frame' is {plane.frame!r}, "
                              "which is not a frame of the model."
                              f"{close_matches(plane.frame, frames)} Frames: {frames}.")
    if cfg.open_loop is not None and cfg.open_loop.joint_torques \
            and len(cfg.open_loop.joint_torques) != n:
        raise ConfigError(f"{label}: key 'open_loop.joint_torques' has "
                          f"{len(cfg.open_loop.joint_torques)} entries; expected {n} (one per "
                          "joint) or [] for zeros.")
    control = cfg.control
    if control is not None and control.ik.solver != "closed_form":
        from ..ik.hqp import available_solvers, solver_available

        if not solver_available(control.ik.solver):
            solvers = available_solvers()
            raise ConfigError(f"{label}: key 'control.ik.solver' is {control.ik.solver!r}, "
                              f"which is not available; expected 'closed_form' or one of "
                              f"{solvers}.{close_matches(control.ik.solver, solvers)}")
    if control is not None and control.ik.weights is not None \
            and len(control.ik.weights) != nv:
        raise ConfigError(f"{label}: key 'control.ik.weights' has {len(control.ik.weights)} "
                          f"entries; expected {nv} (6 vehicle dofs + {n} joints), e.g. the "
                          "paper's W = blockdiag{10 I_6, I_n}, or null for it.")


def _with_label(exc: UvmsError, label: str) -> UvmsError:
    """``exc`` with the config's label in front of its message (if it does not name it)."""
    message = str(exc)
    if label in message:
        return exc
    try:
        return type(exc)(f"{label}: {message}")
    except TypeError:               # an error class with its own constructor
        return exc


def load_system(config: str | Path | Mapping | Config, base_dir: str | Path | None = None
                ) -> System:
    """Load a UVMS from a YAML config path, a dict or a :class:`Config`.

    ``base_dir`` resolves the relative paths (URDFs) of a dict config; a file's relative
    paths resolve against its own folder.

    Raises:
        ConfigError: malformed config; every message names the file (or ``<dict 'name'>``),
            the key path and the value.
        ModelError: missing or malformed URDF, non-physical inertia, missing frame.
    """
    cfg = load_config(config, base_dir)
    label = config_label(cfg)
    integrator_class(cfg.simulation.integrator, f"{label}: simulation.integrator")
    sysc = cfg.system
    try:
        uvms = load_uvms_model(part_spec(sysc.vehicle),
                               part_spec(sysc.arm) if sysc.arm is not None else None,
                               sysc.end_effector, sysc.gravity,
                               Path(cfg.base_dir) if cfg.base_dir else None, sysc.ballast)
        _check_against_model(cfg, uvms, label)
        return System(cfg, uvms)
    except (ConfigError, ModelError, StateError) as exc:
        new = _with_label(exc, label)
        if new is exc:
            raise
        raise new from exc
