"""This checkout against another (e.g. the commit before a change), measured side by side.

    git worktree add /tmp/before <commit>
    python benchmarks/side_by_side.py --baseline /tmp/before [--rounds 7]

Each round runs one fresh process per checkout, in alternating order, and each process
times, in itself: one run (``Simulator.run`` of configs/paper_scheme2.yaml, 20 s simulated,
no output files; or another config: ``--own bluerov2_alpha5_push``, each side's own file,
or ``--config PATH``, one file for both) and one physics step (the default integrator,
velocity Verlet at 5 ms, at a state of that run, in contact).  The ratios (before / after:
> 1 is faster now) are taken round by round, so a burst of load on this shared machine
hits both alike; their median is what to read.  The probe adapts to the Simulator's API of
either side (``Integrator.step`` of a run's data, or the former ``Simulator._step``).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

PROBE = r"""
import json, statistics, time
import numpy as np
import uvms_pin
from uvms_pin.runner import build_simulator

sim = build_simulator(CONFIG)
result = sim.run()
wall = result.meta["wall_time_s"]
q, v = result.q_pin[-1].copy(), result.v[-1].copy()
if hasattr(sim, "start"):
    run = sim.start()
    run.data.actuators.set_command(result.tau[-1])
    step = run.data.integrator.step
else:
    sim.actuators.set_command(result.tau[-1])
    step = sim._step
dt = sim.config.dt
samples = []
for _ in range(15):
    t0 = time.perf_counter()
    for _ in range(400):
        step(q, v, dt)
    samples.append((time.perf_counter() - t0) / 400)
print(json.dumps({"run_s": wall, "physics_us": statistics.median(samples) * 1e6}))
"""


def probe(checkout: Path, config: Path | None, own: str = "paper_scheme2") -> dict[str, float]:
    """Time one run and one physics step in a fresh process of ``checkout``: on ``config``,
    or on the checkout's own ``configs/<own>.yaml``."""
    env = dict(os.environ, PYTHONPATH=str(checkout))
    code = PROBE.replace("CONFIG", repr(str(config or f"configs/{own}.yaml")))
    out = subprocess.run([sys.executable, "-c", code], cwd=checkout, env=env, check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", type=Path, required=True, help="the other checkout")
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--config", type=Path, default=None,
                        help="one config file for both sides (default: each checkout's own "
                             "configs/paper_scheme2.yaml, which may differ)")
    parser.add_argument("--own", default="paper_scheme2",
                        help="without --config: the name of each checkout's own config "
                             "(e.g. bluerov2_alpha5_push)")
    args = parser.parse_args(argv)
    label = args.config.stem if args.config else args.own
    rows = []
    for k in range(args.rounds):
        order = [("after", ROOT), ("before", args.baseline.resolve())]
        if k % 2:
            order.reverse()
        got = {name: probe(path, args.config, args.own) for name, path in order}
        rows.append(got)
        print(f"round {k + 1}: {label} run {got['before']['run_s']:.3f} s -> "
              f"{got['after']['run_s']:.3f} s; physics step "
              f"{got['before']['physics_us']:.1f} us -> {got['after']['physics_us']:.1f} us",
              flush=True)
    for key, what in (("run_s", f"{label} run"), ("physics_us", "physics step")):
        ratios = [r["before"][key] / r["after"][key] for r in rows]
        print(f"{what}: speed after / before, median of {len(ratios)} rounds "
              f"{statistics.median(ratios):.3f} (min {min(ratios):.3f}, max {max(ratios):.3f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
