"""Where a first run's numba time goes: each kernel's compile, and the floor under it.

    python benchmarks/bench_compile.py [--config configs/paper_scheme2.yaml] [--rounds 3]

Each round is a fresh process with an empty numba cache (``NUMBA_CACHE_DIR`` a new
folder) that builds the Simulator of the config and runs one control period, as
benchmarks/bench_startup.py's ``first`` case, timing every top-level compile (a kernel's
helpers and NumPy implementations count in the kernel that calls them).  The first kernel
compiled also carries numba's one-off set-up (its registries, which import scipy.linalg).
Then, in the same process, an empty kernel with the same argument types is compiled for
each kernel ("floor": what a kernel costs with no body, its argument unboxing and wrappers),
and numba's own start-up costs are timed on their own (``import numba``; the first compile
of a trivial function, the one-off set-up).  Medians over the rounds, in seconds.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

PROBE = r"""
import json, sys, time, importlib.util, pathlib
t0 = time.perf_counter()
import numba
import_numba = time.perf_counter() - t0
from numba.core import dispatcher

times, depth = {}, [0]
original = dispatcher.Dispatcher.compile


def timed(self, sig):
    depth[0] += 1
    tic = time.perf_counter()
    try:
        return original(self, sig)
    finally:
        depth[0] -= 1
        if depth[0] == 0 and self.py_func.__module__.startswith("uvms_pin"):
            name = self.py_func.__module__.rsplit(".", 1)[1] + "." + self.py_func.__name__
            times[name] = times.get(name, 0.0) + time.perf_counter() - tic


dispatcher.Dispatcher.compile = timed
from uvms_pin.runner import build_simulator

tic = time.perf_counter()
build_simulator(sys.argv[1]).run(duration=0.005)
run = time.perf_counter() - tic
dispatcher.Dispatcher.compile = original

# the floor: an empty kernel per kernel, same argument types, compiled in this process
import uvms_pin.control.motion.vd_kernel as vd
import uvms_pin.physics.contact_kernel as ck
import uvms_pin.physics.hydro_kernel as hk
folder = pathlib.Path(sys.argv[2])
floor = {}
for mod in (vd, ck, hk):
    for attr, kernel in vars(mod).items():
        if not isinstance(kernel, dispatcher.Dispatcher) or not kernel.signatures:
            continue
        code = kernel.py_func.__code__
        args = ", ".join(code.co_varnames[:code.co_argcount])
        path = folder / f"empty_{attr}.py"
        path.write_text(f"import numba\n\n@numba.njit(cache=True, error_model='numpy', "
                        f"no_cfunc_wrapper=True)\ndef {attr}({args}):\n    pass\n")
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        tic = time.perf_counter()
        getattr(module, attr).compile(kernel.signatures[0])
        floor[mod.__name__.rsplit(".", 1)[1] + "." + attr] = time.perf_counter() - tic
print(json.dumps({"import numba": import_numba, "build and run": run, "compile": times,
                  "floor": floor}))
"""

SETUP = r"""
import json, time
t0 = time.perf_counter()
import numba
t1 = time.perf_counter()
numba.njit(lambda x: x + 1)(1.0)
print(json.dumps({"import numba": t1 - t0, "first trivial compile": time.perf_counter() - t1}))
"""


def child(code: str, *args: str, cache: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(ROOT), NUMBA_CACHE_DIR=str(cache))
    proc = subprocess.run([sys.executable, "-c", code, *args], cwd=ROOT, env=env,
                          check=True, capture_output=True, text=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="configs/paper_scheme2.yaml")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args(argv)
    runs, setups = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.rounds):
            cache, scratch = Path(tmp) / f"cache{k}", Path(tmp) / f"empty{k}"
            cache.mkdir()
            scratch.mkdir()
            runs.append(child(PROBE, args.config, str(scratch), cache=cache))
            setups.append(child(SETUP, cache=Path(tmp) / f"setup{k}"))
    med = statistics.median
    setup = med(s["first trivial compile"] for s in setups)
    print(f"numba: import {med(s['import numba'] for s in setups):.3f}, first compile of a "
          f"trivial function (one-off set-up) {setup:.3f}")
    print(f"{'kernel':34s} {'compile':>8s} {'floor':>8s}")
    total = total_floor = 0.0
    for name in runs[0]["compile"]:
        c = med(r["compile"].get(name, 0.0) for r in runs)
        f = med(r["floor"].get(name, 0.0) for r in runs)
        total, total_floor = total + c, total_floor + f
        print(f"{name:34s} {c:8.3f} {f:8.3f}")
    print(f"{'all (first one with the set-up)':34s} {total:8.3f} {total_floor:8.3f}")
    print(f"build and run, one control period: {med(r['build and run'] for r in runs):.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
