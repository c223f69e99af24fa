"""The notebooks in notebooks/ run headless, in their short mode, and are committed clean.

Each notebook is executed top to bottom with nbclient on the ``python3`` kernel, from the
notebooks folder, with ``UVMS_PIN_NOTEBOOK_SHORT=1`` (a few simulated seconds instead of
the paper's 20 s): a cell that raises fails the test.  jupyter_client starts the
``python3`` kernel with this interpreter; a probe cell checks that it did (same
``sys.prefix``), so the notebooks test this installation of uvms_pin.  Without nbclient,
nbformat, ipykernel or meshcat these tests are skipped: pip install -e '.[notebooks]'.
"""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import pytest

NOTEBOOKS_DIR = Path(__file__).resolve().parents[2] / "notebooks"
NOTEBOOKS = (
    "01_paper_case_study.ipynb",
    "02_mount_another_arm.ipynb",
    "03_task_priority_playground.ipynb",
    "04_custom_controller_plugin.ipynb",
    "05_bluerov2_alpha5.ipynb",
)
SHORT_ENV = "UVMS_PIN_NOTEBOOK_SHORT"
CELL_TIMEOUT_S = 300

MISSING = [name for name in ("nbclient", "nbformat", "ipykernel", "meshcat")
           if importlib.util.find_spec(name) is None]
needs_jupyter = pytest.mark.skipif(
    bool(MISSING), reason=f"the notebook tests need {', '.join(MISSING)}: "
                          "pip install -e '.[notebooks]'")


def test_every_notebook_is_listed():
    assert sorted(p.name for p in NOTEBOOKS_DIR.glob("[0-9][0-9]_*.ipynb")) == list(NOTEBOOKS)


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_is_committed_without_outputs(name):
    nb = json.loads((NOTEBOOKS_DIR / name).read_text(encoding="utf-8"))
    assert nb["metadata"]["kernelspec"]["name"] == "python3"
    for cell in nb["cells"]:
        if cell["cell_type"] == "code":
            assert cell["outputs"] == [] and cell["execution_count"] is None, cell["source"]


@needs_jupyter
def test_notebooks_match_their_generator():
    """notebooks/_build.py is the source of the notebooks: edit it, then run it."""
    import nbformat

    spec = importlib.util.spec_from_file_location("_nb_build", NOTEBOOKS_DIR / "_build.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert sorted(module.NOTEBOOKS) == list(NOTEBOOKS)
    for name, cells in module.NOTEBOOKS.items():
        built = module.build(name, cells)
        committed = nbformat.read(NOTEBOOKS_DIR / name, as_version=4)
        assert committed == built, (f"{name} differs from notebooks/_build.py: run "
                                    "python notebooks/_build.py")


@needs_jupyter
@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_runs_in_short_mode(name, monkeypatch):
    import nbformat
    from nbclient import NotebookClient

    monkeypatch.setenv(SHORT_ENV, "1")
    nb = nbformat.read(NOTEBOOKS_DIR / name, as_version=4)
    probe = nbformat.v4.new_code_cell("import sys\nprint(sys.prefix)")
    nb.cells.insert(0, probe)
    client = NotebookClient(nb, kernel_name="python3", timeout=CELL_TIMEOUT_S,
                            resources={"metadata": {"path": str(NOTEBOOKS_DIR)}})
    client.execute()                      # raises CellExecutionError when a cell fails

    kernel_prefix = probe.outputs[0]["text"].strip()
    assert Path(kernel_prefix).resolve() == Path(sys.prefix).resolve(), (
        f"the python3 kernel runs {kernel_prefix}, not this interpreter's {sys.prefix}")
    printed = "".join(out.get("text", "") for cell in nb.cells if cell.cell_type == "code"
                      for out in cell.outputs if out.output_type == "stream")
    assert "short mode |" in printed, f"{name} did not see {SHORT_ENV}=1"
