"""Smoke test of the benchmark suite: every benchmark runs once at tiny size (``--quick``).

Nothing here times anything or checks a number: it checks that each benchmark script runs
to exit status 0 and prints a table, so that the suite does not rot.  MuJoCo's benchmark
is skipped when MuJoCo is not installed (``pip install mujoco``).
"""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "benchmarks"
BENCHMARKS = ("bench_physics", "bench_control", "bench_ik", "bench_motion", "bench_scaling",
              "bench_mujoco", "bench_figures", "bench_outputs", "bench_bluerov2_push",
              "bench_budget")
TABLE = re.compile(r"^\|.*\|.*\|\s*$|median us", re.MULTILINE)


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=300, check=False)


@pytest.mark.parametrize("name", BENCHMARKS)
def test_benchmark_quick(name: str) -> None:
    if name == "bench_mujoco" and importlib.util.find_spec("mujoco") is None:
        pytest.skip("MuJoCo is not installed: pip install mujoco (or the 'bench' extra)")
    proc = _run(str(BENCH / f"{name}.py"), "--quick")
    assert proc.returncode == 0, f"{name} --quick failed:\n{proc.stdout}\n{proc.stderr}"
    assert "Traceback" not in proc.stderr, proc.stderr
    assert TABLE.search(proc.stdout), f"{name} printed no table:\n{proc.stdout}"


def test_run_all_writes_report(tmp_path: Path) -> None:
    out = tmp_path / "report.md"
    proc = _run(str(BENCH / "run_all.py"), "--quick", "--only", "bench_control",
                "--out", str(out))
    assert proc.returncode == 0, f"{proc.stdout}\n{proc.stderr}"
    text = out.read_text()
    assert "- pinocchio:" in text and "| bench_control | 0 |" in text
    assert TABLE.search(text)
