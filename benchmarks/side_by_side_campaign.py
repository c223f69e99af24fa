"""A campaign on 2 cores, this checkout against another, in fresh processes side by side.

    python benchmarks/side_by_side_campaign.py --baseline /tmp/before [--runs 64]
        [--duration 20] [--rounds 2]

Each checkout runs the shipped ``configs/campaigns/scheme2_robustness.yaml`` (its own file,
its base config resolved in that checkout) with ``--runs`` samples of ``--duration``
seconds on 2 local worker processes (``run_campaign(jobs=2)``), in alternating order
round by round.  The time is the campaign's own execution time (first run submitted to
last record saved, worker start-up included).  The ratio before / after (> 1: faster now)
is taken round by round; its median is what to read.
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
import json, sys, tempfile
from pathlib import Path
import yaml
from uvms_pin.campaign import run_campaign

runs, duration = int(sys.argv[1]), float(sys.argv[2])
shipped = Path("configs/campaigns/scheme2_robustness.yaml").resolve()
data = yaml.safe_load(shipped.read_text())
data.update(name="bench", base=str((shipped.parent / data["base"]).resolve()),
            samples=runs, overrides={"simulation.duration": duration})
with tempfile.TemporaryDirectory() as tmp:
    path = Path(tmp) / "bench.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    outcome = run_campaign(path, Path(tmp) / "out", progress=False, jobs=2)
print(json.dumps({"execution_s": outcome.wall_time_s, "runs": outcome.n_executed}))
"""


def campaign_time(checkout: Path, runs: int, duration: float) -> dict:
    env = dict(os.environ, PYTHONPATH=str(checkout))
    out = subprocess.run([sys.executable, "-c", PROBE, str(runs), str(duration)],
                         cwd=checkout, env=env, check=True, capture_output=True,
                         text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", type=Path, required=True, help="the other checkout")
    parser.add_argument("--runs", type=int, default=64)
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--rounds", type=int, default=2)
    args = parser.parse_args(argv)
    ratios = []
    for k in range(args.rounds):
        order = [("after", ROOT), ("before", args.baseline.resolve())]
        if k % 2:
            order.reverse()
        got = {name: campaign_time(path, args.runs, args.duration) for name, path in order}
        ratios.append(got["before"]["execution_s"] / got["after"]["execution_s"])
        print(f"round {k + 1}: {args.runs} runs of {args.duration:g} s on 2 workers: "
              f"{got['before']['execution_s']:.1f} s -> {got['after']['execution_s']:.1f} s "
              f"({ratios[-1]:.3f})", flush=True)
    print(f"campaign: speed after / before, median of {len(ratios)} rounds "
          f"{statistics.median(ratios):.3f} (min {min(ratios):.3f}, max {max(ratios):.3f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
