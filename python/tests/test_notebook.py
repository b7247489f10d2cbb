"""The MuJoCo notebook runs top to bottom, as Jupyter would run it from its own directory, and
its robot ends where the script's does: on nhpid's D-critical line."""

import json
import os
import sys

import numpy as np

from conftest import ROOT

NOTEBOOK = ROOT / "examples" / "python" / "mujoco_diffdrive.ipynb"


def code_cells(path):
    with open(path) as f:
        nb = json.load(f)
    assert nb["nbformat"] == 4
    return ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "code"]


def test_the_notebook_has_no_stored_outputs():
    # A committed notebook carries its code only: outputs are the reader's, and would go stale.
    with open(NOTEBOOK) as f:
        nb = json.load(f)
    for cell in nb["cells"]:
        if cell["cell_type"] == "code":
            assert cell["outputs"] == [] and cell["execution_count"] is None


def test_the_notebook_runs_and_the_robot_comes_to_rest_on_the_d_critical_line(monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    directory = NOTEBOOK.parent
    monkeypatch.chdir(directory)
    monkeypatch.syspath_prepend(str(directory))
    namespace = {"__name__": "__main__"}
    for source in code_cells(NOTEBOOK):
        # A cell is plain Python (no magics), so it runs outside Jupyter too.
        exec(compile(source, str(NOTEBOOK), "exec"), namespace)
    q, v = namespace["mj"]["q"][-1], namespace["mj"]["v"][-1]
    assert abs(q[0]) < 5e-3 and abs(np.sin(q[2])) < 5e-3, q
    assert np.linalg.norm(v) < 1e-3, v
    import matplotlib.pyplot as plt

    assert plt.get_fignums(), "the last cell draws the figure"
    plt.close("all")
