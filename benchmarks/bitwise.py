"""Are this checkout's runs the same as another's, array for array?  (A check for a
redesign that must not change behaviour; not a timing.)

    git worktree add /tmp/before <commit>
    python benchmarks/bitwise.py --baseline /tmp/before [--duration 5] [--configs ...]

Each side runs each config in a fresh process of its own checkout (``Simulator.run`` for
``--duration`` seconds, or the config's own with ``--duration 0``) and saves its arrays;
then every array both sides record is compared: bitwise, or within ``--rtol`` of the
largest value of that array (plus ``--atol``, for arrays that are round-off noise in exact
arithmetic, such as the IK residuals of a met level) when given.  Exit 1 when any differs,
naming the array.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
#: the paper's and the BlueROV2's runs
DEFAULT_CONFIGS = ("paper_scheme1", "paper_scheme2", "paper_release", "bluerov2_heavy",
                   "bluerov2_alpha5_hover", "bluerov2_alpha5_push")

PROBE = r"""
import sys
import numpy as np
import uvms_pin
from uvms_pin.runner import build_simulator

config, duration, out = sys.argv[1], float(sys.argv[2]), sys.argv[3]
sim = build_simulator(config)
result = sim.run(duration=duration or None)
np.savez(out, **result.arrays)
"""


def _run(checkout: Path, config: str, duration: float, out: Path) -> None:
    env = {"PYTHONPATH": str(checkout), "PATH": "/usr/bin:/bin"}
    proc = subprocess.run([sys.executable, "-c", PROBE, config, str(duration), str(out)],
                          cwd=checkout, env=env, capture_output=True, text=True)
    if proc.returncode:
        raise SystemExit(f"{checkout}: {config} failed:\n{proc.stderr[-2000:]}")


def compare(a: Path, b: Path, rtol: float, atol: float = 0.0) -> list[str]:
    """The arrays of ``a`` and ``b`` that differ (bitwise, or beyond rtol of their max plus
    atol)."""
    before, after = np.load(a), np.load(b)
    out = []
    for name in sorted(set(before.files) & set(after.files)):
        x, y = before[name], after[name]
        if x.shape != y.shape:
            out.append(f"{name}: shape {x.shape} -> {y.shape}")
        elif rtol == 0.0 and atol == 0.0 and not np.array_equal(x, y, equal_nan=True):
            out.append(f"{name}: max |diff| {np.nanmax(np.abs(x - y)):.3g}")
        elif rtol > 0.0 or atol > 0.0:
            scale = max(float(np.nanmax(np.abs(x))) if x.size else 0.0, 1e-300)
            diff = float(np.nanmax(np.abs(x - y))) if x.size else 0.0
            if diff > rtol * scale + atol:
                out.append(f"{name}: max |diff| {diff:.3g} > {rtol:g} x {scale:.3g} + {atol:g}")
    for name in sorted(set(before.files) ^ set(after.files)):
        out.append(f"{name}: only {'before' if name in before.files else 'after'}")
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--baseline", required=True, type=Path)
    parser.add_argument("--configs", nargs="+", default=list(DEFAULT_CONFIGS))
    parser.add_argument("--duration", type=float, default=5.0,
                        help="seconds simulated per config (0: the config's own)")
    parser.add_argument("--rtol", type=float, default=0.0,
                        help="0: bitwise; else relative to each array's largest value")
    parser.add_argument("--atol", type=float, default=0.0,
                        help="an absolute floor added to the rtol bound (e.g. 1e-15)")
    args = parser.parse_args()
    failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        for config in args.configs:
            a, b = Path(tmp) / f"{config}_before.npz", Path(tmp) / f"{config}_after.npz"
            _run(args.baseline.resolve(), config, args.duration, a)
            _run(ROOT, config, args.duration, b)
            diffs = compare(a, b, args.rtol, args.atol)
            print(f"{config}: {'same' if not diffs else 'DIFFERS'}")
            for line in diffs:
                print(f"  {line}")
            failed += bool(diffs)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
