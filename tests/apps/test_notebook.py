"""The tutorial notebook runs top to bottom, headless (nbclient), and is stored without outputs."""

import nbformat
import pytest
from nbclient import NotebookClient

from helpers import ROOT

NOTEBOOK = ROOT / "notebooks" / "tutorial.ipynb"


def test_the_notebook_is_stored_without_outputs():
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    for cell in notebook.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, "strip the outputs before committing"


@pytest.mark.slow
def test_the_notebook_executes_headless(tmp_path):
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    NotebookClient(
        notebook, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    text = "\n".join(o.get("text", "") for c in notebook.cells if c.cell_type == "code" for o in c.outputs)
    assert "kernel direction:" in text and "Meshcat at http" in text, text[-2000:]
    assert "re-anchored every 0.02 rad of q7" in text, "the drift experiment ran"
    outputs = [o for c in notebook.cells if c.cell_type == "code" for o in c.outputs]
    svg = any("image/svg+xml" in o.get("data", {}) for o in outputs)
    as_text = "(Graphviz's dot is not installed" in text and " -> " in text
    assert svg or as_text, "the diagram, as SVG or its named connections"
    assert "the longest period that keeps the turn under 5 mrad" in text and "our x deviation" in text, "exercises"
    assert "under the push" in text and "of wall time" in text
    images = [o for c in notebook.cells if c.cell_type == "code" for o in c.outputs if "image/png" in o.get("data", {})]
    assert len(images) >= 4, "the figure set is displayed"
