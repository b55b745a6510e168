"""The example notebooks in examples/ run top to bottom, as a student would run them.

They are kept as .ipynb (what Jupyter opens) without outputs, so that a change to one is a
readable diff, and executed here with nbclient in a fresh kernel, in their own folder.
"""
from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
NOTEBOOKS = sorted(EXAMPLES.glob("*.ipynb"))
#: Each notebook is meant to run within a few tens of seconds; a hung kernel fails here.
CELL_TIMEOUT_S = 300


def test_there_are_notebooks():
    assert [p.name for p in NOTEBOOKS] == ["01_paper_in_ten_cells.ipynb",
                                           "02_your_buoy_file.ipynb", "03_sweep.ipynb"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_is_committed_without_outputs(path):
    nbformat = pytest.importorskip("nbformat")
    book = nbformat.read(path, as_version=4)
    nbformat.validate(book)
    for cell in book.cells:
        if cell.cell_type == "code":
            assert not cell.outputs and cell.execution_count is None, path.name


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs(path, request, tmp_path):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    if path.stem.startswith("02"):
        request.getfixturevalue("real_waves_dir")  # skipped locally, required in CI
    if path.stem.startswith("03"):
        pytest.importorskip("distributed", reason="the sweep extra is not installed")
    book = nbformat.read(path, as_version=4)
    env_before = dict(os.environ)
    # the kernel inherits this process's environment: the sources under test, a headless
    # plotting backend and the notebook's own temporary folder
    os.environ["PYTHONPATH"] = os.pathsep.join(
        [str(ROOT / "src")] + ([os.environ["PYTHONPATH"]] if os.environ.get("PYTHONPATH")
                               else []))
    os.environ["MPLBACKEND"] = "Agg"
    os.environ["TMPDIR"] = str(tmp_path)
    os.environ.pop("WECTUNE_BUOY_FILE", None)
    try:
        client = nbclient.NotebookClient(book, timeout=CELL_TIMEOUT_S, kernel_name="python3",
                                         resources={"metadata": {"path": str(EXAMPLES)}})
        client.execute()
    finally:
        os.environ.clear()
        os.environ.update(env_before)
    errors = [o for c in book.cells if c.cell_type == "code" for o in c.outputs
              if o.output_type == "error"]
    assert not errors
    # every code cell ran
    assert all(c.execution_count for c in book.cells if c.cell_type == "code")
