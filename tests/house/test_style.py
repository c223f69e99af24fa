"""The standards' "ruff is clean", held by the test command (ruff is a test dependency)."""

from __future__ import annotations

import subprocess
import sys

from ..conftest import ROOT


def test_ruff_is_clean():
    run = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", str(ROOT)],
                         capture_output=True, text=True, cwd=ROOT)
    assert run.returncode == 0, f"ruff check found problems:\n{run.stdout}{run.stderr}"
