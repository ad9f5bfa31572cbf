"""The quickstart notebook runs from top to bottom: every cell executes without an error, on a fresh
kernel, and writes the file its export cell promises."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOK = ROOT / "docs" / "notebooks" / "quickstart.ipynb"


def test_the_quickstart_notebook_executes(tmp_path):
    shutil.copy(NOTEBOOK, tmp_path)
    nb = nbformat.read(tmp_path / NOTEBOOK.name, as_version=4)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
    NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute(env=env)
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"]
    assert errors == []
    assert (tmp_path / "objective_heatmap.svg").read_text(encoding="utf-8").startswith("<svg")
    assert (tmp_path / "policy_trajectories.html").is_file()
    last = nb.cells[-1].outputs[0]["data"]["text/plain"]
    assert "objective_heatmap.svg" in last and "policy_trajectories.html" in last
    assert all(c.outputs for c in nb.cells if c.cell_type == "code"), "every cell shows its result"
