"""``uvms-pin sweep CAMPAIGN.yaml``: the command line of a campaign."""

from __future__ import annotations

import argparse
import sys

from ..errors import UvmsError


def _cmd_sweep(args: argparse.Namespace) -> int:
    from .plan import make_plan
    from .run import run_campaign
    from .spec import load_campaign

    if args.dry_run:
        plan = make_plan(load_campaign(args.campaign))
        print(f"campaign {plan.spec.name}: {len(plan.runs)} runs "
              f"({plan.spec.samples} samples x {plan.n_grid_points} grid point(s)); "
              f"parameter columns: {', '.join(plan.parameter_columns)}")
        print(f"criteria: {', '.join(c.expression for c in plan.criteria) or 'none'}")
        return 0
    args.interrupt_hint = ("the finished runs are saved: go on with uvms-pin sweep "
                           f"{args.campaign}{' --out ' + args.out if args.out else ''} "
                           "--resume")
    outcome = run_campaign(args.campaign, args.out, serial=args.serial, jobs=args.jobs,
                           workers=args.workers, scheduler=args.scheduler,
                           resume=args.resume, overwrite=args.overwrite,
                           retry_failed=args.retry_failed, max_runs=args.max_runs,
                           progress=not args.quiet)
    if not args.quiet:
        print(f"{outcome.n_finished} of {outcome.n_runs} runs finished "
              f"({outcome.n_failed} failed; {outcome.n_executed} run now in "
              f"{outcome.wall_time_s:.1f} s)")
        for name, rate in outcome.pass_rates.items():
            print(f"  {name}: {100 * rate:.1f} % of the finished runs")
        for path in outcome.paths:
            print(f"wrote {_shown(path)}")
    return 0


def _shown(path) -> str:
    """A path relative to the working folder when inside it, else absolute."""
    from pathlib import Path

    path, cwd = Path(path).resolve(), Path.cwd()
    return str(path.relative_to(cwd)) if path.is_relative_to(cwd) else str(path)


def add_sweep_command(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``sweep`` on the ``uvms-pin`` sub-command parsers."""
    sweep = subparsers.add_parser(
        "sweep", help="run a campaign of simulations (parameter sweep / Monte Carlo)",
        description="Run every run of a campaign file, save each as it finishes "
                    "(OUT/runs/run_NNNNN.json), then write OUT/results.csv (and .parquet) "
                    "and OUT/report.md.  See docs/campaigns.md.")
    sweep.add_argument("campaign", help="campaign file (YAML), or the name of a shipped "
                                        "campaign (scheme2_robustness)")
    sweep.add_argument("--out", help="output folder (default: out/<campaign file name>)")
    where = sweep.add_mutually_exclusive_group()
    where.add_argument("--serial", action="store_true", help="run in this process")
    where.add_argument("--jobs", "-j", type=int, metavar="N",
                       help="local worker processes (the default executor; default: one "
                            "per core)")
    where.add_argument("--workers", type=int, metavar="N",
                       help="start a Dask LocalCluster of N single-threaded workers")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="use an existing Dask cluster, e.g. tcp://10.0.0.5:8786")
    again = sweep.add_mutually_exclusive_group()
    again.add_argument("--resume", action="store_true",
                       help="keep the finished runs in OUT and run the others")
    again.add_argument("--overwrite", action="store_true",
                       help="delete the runs in OUT and start again")
    sweep.add_argument("--retry-failed", action="store_true",
                       help="with --resume, run the failed runs again too")
    sweep.add_argument("--max-runs", type=int, metavar="K",
                       help="run at most K of the remaining runs, then stop (go on with "
                            "--resume)")
    sweep.add_argument("--dry-run", action="store_true",
                       help="check the campaign and print its runs' columns; run nothing")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar, no messages")
    sweep.set_defaults(func=_cmd_sweep)
    return sweep


def main(argv: list[str] | None = None) -> int:
    """``python -m uvms_pin.campaign CAMPAIGN ...``: the sweep command on its own."""
    parser = argparse.ArgumentParser(prog="uvms-pin")
    add_sweep_command(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["sweep", *(sys.argv[1:] if argv is None else argv)])
    try:
        return args.func(args)
    except UvmsError as exc:
        print(f"uvms-pin sweep: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        hint = getattr(args, "interrupt_hint", None)
        print(f"uvms-pin sweep: error: interrupted (Ctrl-C){'; ' + hint if hint else ''}.",
              file=sys.stderr)
        return 130
