"""notebooks/lab.ipynb runs top to bottom, as a student would run it from a fresh install."""

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOK = Path(__file__).resolve().parent.parent / "notebooks" / "lab.ipynb"


@pytest.fixture(scope="module")
def stored():
    return nbformat.read(NOTEBOOK, as_version=4)


def test_the_notebook_is_stored_without_outputs(stored):
    nbformat.validate(stored)
    for cell in stored.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, cell.source[:60]


# Small budgets, injected after the cell tagged "parameters" as papermill injects them: the claim is
# that every cell runs and shows its pictures and films, not what the lab's full budgets learn.
SMALL = """\
sim_q_settings = dataclasses.replace(sim_q_settings, steps=100)
energy_weights = [0.01]
lapse_steps, lapse_first = 12, 1
film_seconds, lapse_walk_seconds = 1.6, 0.8
film_size = (240, 180)
walk_actions = 16
body_walk_actions = 16
"""


def with_small_budgets(stored):
    notebook = nbformat.from_dict(stored)
    tagged = [
        i for i, cell in enumerate(notebook.cells) if "parameters" in cell.metadata.get("tags", [])
    ]
    assert len(tagged) == 1
    notebook.cells.insert(tagged[0] + 1, nbformat.v4.new_code_cell(SMALL))
    return notebook


def test_the_notebook_runs_top_to_bottom_and_shows_the_videos(stored, tmp_path):
    notebook = with_small_budgets(stored)
    # any error in any cell raises CellExecutionError, naming the cell
    NotebookClient(
        notebook, timeout=300, kernel_name="python3", resources={"metadata": {"path": tmp_path}}
    ).execute()
    outputs = [output for cell in notebook.cells for output in cell.get("outputs", [])]
    assert not [output for output in outputs if output.output_type == "error"]
    videos = [
        output.data["text/html"]
        for output in outputs
        if "text/html" in output.get("data", {}) and "<video" in output.data["text/html"]
    ]
    assert len(videos) == 2  # the walk, and the time-lapse of learning in the sim
    for video in videos:
        assert "data:video/mp4;base64," in video and len(video) > 10_000  # the MP4, embedded
    pictures = [output for output in outputs if "image/png" in output.get("data", {})]
    assert len(pictures) >= 6
    for name in ("walk.mp4", "learning.mp4"):
        assert (tmp_path / "lab-out" / name).stat().st_size > 10_000
    # the sliders' cell drew the defaults once, widgets or not
    assert any(
        "epsilon 0.3, alpha 0.5, gamma 0.9, 10000 steps:" in output.get("text", "")
        for output in outputs
    )
