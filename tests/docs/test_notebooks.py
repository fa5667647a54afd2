"""The worked notebooks in examples/ run top to bottom (nbclient, a fresh
kernel each, in a temporary directory). Each asserts what it shows: the
quick start the paper's e_final 0.9992; tether sizing that at a fixed
length a thicker tether captures deeper, and that its breaking load is the
preset's; the corridor that e_final falls with the density at periapsis.
"""

from __future__ import annotations

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
NOTEBOOKS = ["quickstart.ipynb", "tether_sizing.ipynb", "dispersion_corridor.ipynb"]


def test_the_three_notebooks_are_there():
    assert sorted(p.name for p in EXAMPLES.glob("*.ipynb")) == sorted(NOTEBOOKS)


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_runs(name, tmp_path):
    if name == "dispersion_corridor.ipynb":
        pytest.importorskip("pandas")
        pytest.importorskip("pyarrow")
    book = nbformat.read(EXAMPLES / name, as_version=4)
    assert not any(c.get("outputs") for c in book.cells if c.cell_type == "code"), \
        f"{name}: commit notebooks without outputs"
    client = nbclient.NotebookClient(book, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # raises CellExecutionError, with the cell, on any failure
    errors = [o for c in book.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors, errors
