"""The reference notebook and what is made from it: the student's notebook and module.

The reference (``notebooks/lab.ipynb``) marks its answers as nbgrader and Otter do:

- in code, the lines between ``### BEGIN SOLUTION`` and ``### END SOLUTION`` are the answer. The
  student's copy has ``raise NotImplementedError()`` there, or the code after ``stub:`` on the
  BEGIN line (``### BEGIN SOLUTION stub: EPSILON_ANSWER = ""``);
- in Markdown, the text between ``<!-- BEGIN SOLUTION -->`` and ``<!-- END SOLUTION -->``
  becomes *Your answer here.*;
- code cells tagged ``student`` hold the functions the grader calls: together, in order, they are
  the student's module (``student.py``), and the grader reads them from a submitted notebook.

Notebooks are read as JSON data; nothing in them is executed here.
"""

from __future__ import annotations

import json
import re
from importlib.resources import files
from pathlib import Path

from mjwalker.core.errors import InvalidFileError, ModelNotFoundError

STUDENT_TAG = "student"
_CODE = re.compile(
    r"^(?P<indent>[ \t]*)### BEGIN SOLUTION(?: stub: (?P<stub>[^\n]*))?\n"
    r".*?^[ \t]*### END SOLUTION\n?",
    re.DOTALL | re.MULTILINE,
)
_MARKDOWN = re.compile(r"<!-- BEGIN SOLUTION -->.*?<!-- END SOLUTION -->", re.DOTALL)
TODO = "raise NotImplementedError()  # TODO: your code here"
ANSWER = "*Your answer here.*"


def reference_path() -> Path:
    """The reference notebook: ``mjwalker/notebooks`` in an installed package, or the top-level
    ``notebooks/`` of a source checkout (and an editable install)."""
    installed = Path(str(files("mjwalker").joinpath("notebooks", "lab.ipynb")))
    source = Path(__file__).resolve().parents[2] / "notebooks" / "lab.ipynb"
    found = next((path for path in (installed, source) if path.is_file()), None)
    if found is None:
        raise ModelNotFoundError(
            "cannot find notebooks/lab.ipynb: reinstall mjwalker (pip install .) or run from its "
            "checkout"
        )
    return found


def read(path: str | Path) -> dict:
    try:
        notebook = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as error:
        raise InvalidFileError(f"{path}: not a readable notebook ({error})") from None
    if not isinstance(notebook, dict) or not isinstance(notebook.get("cells"), list):
        raise InvalidFileError(f"{path}: not a Jupyter notebook (no list of cells)")
    return notebook


def source(cell: dict) -> str:
    text = cell.get("source", "")
    return "".join(text) if isinstance(text, list) else str(text)


def _with_source(cell: dict, text: str) -> dict:
    return cell | {"source": text.splitlines(keepends=True)}


def strip_code(text: str) -> str:
    """``text`` with each solution block replaced by its stub."""

    def stub(block: re.Match) -> str:
        return f"{block['indent']}{block['stub'] or TODO}\n"

    return _CODE.sub(stub, text)


def strip_markdown(text: str) -> str:
    return _MARKDOWN.sub(ANSWER, text)


def student_notebook(reference: dict) -> dict:
    """The student's copy of ``reference``: every answer replaced, every output cleared."""
    cells = []
    for cell in reference["cells"]:
        text = source(cell)
        if cell.get("cell_type") == "code":
            cleared = {"outputs": [], "execution_count": None}
            cells.append(_with_source(cell, strip_code(text)) | cleared)
        else:
            cells.append(_with_source(cell, strip_markdown(text)))
    return reference | {"cells": cells}


def student_source(notebook: dict) -> str:
    """The cells tagged ``student``, in order, as one module (Jupyter's magics left out)."""
    tagged = [
        source(cell)
        for cell in notebook["cells"]
        if cell.get("cell_type") == "code"
        and STUDENT_TAG in cell.get("metadata", {}).get("tags", [])
    ]
    if not tagged:
        raise InvalidFileError(f'the notebook has no code cell tagged "{STUDENT_TAG}"')
    kept = [
        "\n".join(line for line in text.splitlines() if not line.lstrip().startswith(("%", "!")))
        for text in tagged
    ]
    return "\n\n\n".join(kept) + "\n"
