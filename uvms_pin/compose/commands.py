"""``uvms-pin models`` and ``uvms-pin compose VEHICLE ARM``: the command lines of
:mod:`uvms_pin.model.catalog` and :mod:`uvms_pin.compose.composer`."""

from __future__ import annotations

import argparse

from ..model.catalog import KINDS, ModelEntry
from .trim import DEFAULT_NET_BUOYANCY


def _cmd_models(args: argparse.Namespace) -> int:
    from ..model.catalog import available_models

    for line in describe_models(available_models(args.kind)):
        print(line)
    print("A config names a model by its name (system.arm.urdf: so101), a path or a "
          "package:// URI; volumes are estimated from the collision shapes (meshes: their "
          "convex hulls), or given by the vehicle's config. uvms-pin compose VEHICLE ARM "
          "writes a config.")
    return 0


def add_models_command(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``models`` on the ``uvms-pin`` sub-command parsers."""
    models = subparsers.add_parser(
        "models", help="list the vehicles and arms a config can use (shipped and "
                       "example-robot-data)",
        description="List the vehicles, arms and whole UVMSs that load: the shipped URDFs "
                    "and example-robot-data's. For each: the name to use in a config, "
                    "kind, dof, mass in air and estimated displaced volume.")
    models.add_argument("--kind", choices=KINDS, help="only this kind")
    models.set_defaults(func=_cmd_models)
    return models


def _command_line(args: argparse.Namespace) -> str:
    """The compose command as typed (for the config's header)."""
    words = ["uvms-pin compose", args.vehicle, args.arm]
    for flag, value in (("--mount-xyz", args.mount_xyz), ("--mount-rpy", args.mount_rpy)):
        if value is not None:
            words.append(f"{flag} {' '.join(f'{v:g}' for v in value)}")
    if args.trim:
        words.append("--trim")
        if args.net_buoyancy != DEFAULT_NET_BUOYANCY:
            words.append(f"--net-buoyancy {args.net_buoyancy:g}")
    if args.depth is not None:
        words.append(f"--depth {args.depth:g}")
    return " ".join(words)


def _cmd_compose(args: argparse.Namespace) -> int:
    from .composer import compose, write_composed

    composed = compose(args.vehicle, args.arm, mount_xyz=args.mount_xyz,
                       mount_rpy_deg=args.mount_rpy, trim=args.trim,
                       net_buoyancy=args.net_buoyancy, depth=args.depth,
                       command=_command_line(args))
    path = write_composed(composed, args.out or f"{composed.name}.yaml",
                          overwrite=args.force)
    if composed.budget is not None:
        print("trim budget:")
        for line in composed.budget.lines():
            print(f"  {line}")
    print(f"wrote {path}")
    print(f"next: uvms-pin check {path}; uvms-pin run {path}")
    return 0


def add_compose_command(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``compose`` on the ``uvms-pin`` sub-command parsers."""
    comp = subparsers.add_parser(
        "compose", help="write a config: an arm mounted on a vehicle, optionally trimmed",
        description="Write a complete, commented config of ARM mounted on VEHICLE (names "
                    "of uvms-pin models): the vehicle's hydrodynamics and thrusters, the "
                    "arm under the front of the vehicle, hydrodynamics estimated where "
                    "missing, a station-keeping mission and its goals.  --trim adds lead "
                    "and syntactic foam that bring B - W to the target and the static roll "
                    "and pitch moments to zero.")
    comp.add_argument("vehicle", help="a vehicle of uvms-pin models (e.g. bluerov2_heavy)")
    comp.add_argument("arm", help="an arm of uvms-pin models (e.g. so101)")
    comp.add_argument("--out", help="the YAML file to write (default: ARM_on_VEHICLE.yaml)")
    comp.add_argument("--mount-xyz", type=float, nargs=3, metavar=("X", "Y", "Z"),
                      help="[m] the arm's base in the vehicle's NED body frame (default: "
                           "under the front of the vehicle)")
    comp.add_argument("--mount-rpy", type=float, nargs=3, metavar=("R", "P", "Y"),
                      help="[deg] the arm's orientation (default: hanging down)")
    comp.add_argument("--trim", action="store_true",
                      help="compute system.ballast: lead and syntactic foam")
    comp.add_argument("--net-buoyancy", type=float, default=DEFAULT_NET_BUOYANCY,
                      metavar="FRACTION",
                      help="the trim's B - W as a fraction of the weight W (default "
                           f"{DEFAULT_NET_BUOYANCY:g}: +0.5 %%, slightly positive: it rises)")
    comp.add_argument("--depth", type=float, metavar="Z",
                      help="[m] the station's depth (default: the vehicle config's, else 10)")
    comp.add_argument("--force", action="store_true", help="replace --out if it exists")
    comp.set_defaults(func=_cmd_compose)
    return comp


__all__ = ["add_compose_command", "add_models_command"]


def describe_models(entries: tuple[ModelEntry, ...]) -> list[str]:
    """The lines ``uvms-pin models`` prints: name, kind, dof, mass, volume, source."""
    rows = [("name", "kind", "dof", "mass [kg]", "volume [m^3]", "source")]
    for e in entries:
        volume = f"{e.volume:.4g}"
        if e.config_volume is not None:
            volume += f" (config: {e.config_volume:.4g})"
        source = e.source if e.config is None else f"{e.source}, {e.config.stem}.yaml"
        rows.append((e.name, e.kind, str(e.dof), f"{e.mass:.4g}", volume, source))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return ["  ".join(cell.ljust(w) for cell, w in zip(r, widths, strict=True)).rstrip()
            for r in rows]
