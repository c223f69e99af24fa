"""Start-up of a run: from a fresh process to its first physics step, before and after.

    python benchmarks/bench_startup.py --baseline /tmp/before [--rounds 7]

Each round starts, in alternating order, fresh processes that import uvms_pin, build the
Simulator of configs/paper_scheme2.yaml and run one control period (the compiled kernels
are compiled or loaded before the first step):

* ``before``: the baseline checkout;
* ``first``: this checkout with an empty numba cache (``NUMBA_CACHE_DIR`` a new folder):
  the first run after installing, every kernel compiled;
* ``cached``: this checkout with the cache the ``first`` process left: every later run.

The time is the wall time of the whole process (``python -c ...``), as a user waits for
it.  Issue 27's bound: ``first`` at most 1.5 s above ``before``, ``cached`` not above it.

``--other PATH`` adds a second checkout of this package (e.g. a copy from before a change
to the kernels) to the same rounds, as ``other first`` and ``other cached``, so that both
are measured under the same load.  Where a first run's time goes, kernel by kernel:
benchmarks/bench_compile.py.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PROBE = ("from uvms_pin.runner import build_simulator; "
         "build_simulator('configs/paper_scheme2.yaml').run(duration=0.005)")


def start(checkout: Path, cache: Path | None) -> float:
    """Seconds from launching a fresh process to its end (one control period run)."""
    env = dict(os.environ, PYTHONPATH=str(checkout))
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = str(cache)
    tic = time.perf_counter()
    subprocess.run([sys.executable, "-c", PROBE], cwd=checkout, env=env, check=True,
                   capture_output=True)
    return time.perf_counter() - tic


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", type=Path, required=True, help="the other checkout")
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--other", type=Path, help="another checkout of this package")
    args = parser.parse_args(argv)
    times: dict[str, list[float]] = {"before": [], "first": [], "cached": []}
    if args.other:
        times.update({"other first": [], "other cached": []})
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.rounds):
            cache = Path(tmp) / f"round{k}"
            cache.mkdir()
            cases = [("before", args.baseline.resolve(), None), ("first", ROOT, cache),
                     ("cached", ROOT, cache)]
            if args.other:
                other = Path(tmp) / f"other{k}"
                other.mkdir()
                cases += [("other first", args.other.resolve(), other),
                          ("other cached", args.other.resolve(), other)]
            if k % 2:        # the baseline last in odd rounds; first always before cached
                cases = cases[1:] + cases[:1]
            for name, checkout, folder in cases:
                times[name].append(start(checkout, folder))
            print(f"round {k + 1}: " + ", ".join(f"{n} {v[-1]:.2f} s"
                                                 for n, v in times.items()), flush=True)
    med = {name: statistics.median(v) for name, v in times.items()}
    print(f"median of {args.rounds} rounds: before {med['before']:.2f} s, first run "
          f"{med['first']:.2f} s ({med['first'] - med['before']:+.2f} s), cached "
          f"{med['cached']:.2f} s ({med['cached'] - med['before']:+.2f} s)")
    if args.other:
        print(f"{args.other}: first run {med['other first']:.2f} s "
              f"({med['other first'] - med['before']:+.2f} s), cached "
              f"{med['other cached']:.2f} s ({med['other cached'] - med['before']:+.2f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
