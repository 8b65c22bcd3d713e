"""``mjwalker assignment DIR``: the student's kit, made from the reference notebook.

The kit holds the notebook with its answers taken out, ``student.py`` (the functions the grader
calls, as stubs: the notebook's cells tagged ``student``), ``test_student.py`` (the checks a
student may run) and a README. With ``solutions``, the teacher also gets ``solution.py``, the
reference's answers, which ``mjwalker grade`` gives full marks.
"""

from __future__ import annotations

import json
from pathlib import Path

from mjwalker.core import files
from mjwalker.core.errors import InvalidArgumentError
from mjwalker.course import notebooks, scoring

TESTS = '''"""The checks you may run on your work: python -m pytest test_student.py

They ask the grader's questions on public rewards; mjwalker grade asks them on hidden ones."""

import pytest

import student
from mjwalker.course import checks


@pytest.mark.parametrize("question", {questions!r})
def test_question(question):
    checks.check(question, student)
'''

README = """# The walking-robot lab: your kit

- `lab.ipynb`: the lab, step by step. Fill in the cells marked TODO (their functions are tagged
  `student`) and answer the questions marked *Your answer here.*
- `student.py`: the same functions as a module, if you prefer an editor to the notebook.
- `test_student.py`: checks of your functions on public rewards:
  `python -m pytest test_student.py`.

Grade yourself as your teacher will (on hidden rewards): `mjwalker grade lab.ipynb` or
`mjwalker grade student.py`. The questions: {questions}.
"""


def contents(solutions: bool = False) -> dict[str, str]:
    """The kit's files by name, as text."""
    reference = notebooks.read(notebooks.reference_path())
    module = notebooks.student_source(reference)
    questions = list(scoring.WORTH)
    kit = {
        "lab.ipynb": json.dumps(notebooks.student_notebook(reference), indent=1) + "\n",
        "student.py": notebooks.strip_code(module),
        "test_student.py": TESTS.format(questions=questions),
        "README.md": README.format(questions=", ".join(questions)),
    }
    if solutions:
        kit["solution.py"] = module
    return kit


def write(folder: str | Path, solutions: bool = False) -> list[Path]:
    """Write the kit into ``folder`` (new, or empty); never over a file that is there."""
    folder = Path(folder)
    kit = contents(solutions)
    taken = [name for name in kit if (folder / name).exists()]
    if taken:
        raise InvalidArgumentError(
            f"{folder}: already holds {', '.join(taken)}: choose a new folder for the kit"
        )
    files.make_folder(folder)
    written = []
    for name, text in kit.items():
        with files.open_output(folder / name) as handle:
            handle.write(text)
        written.append(folder / name)
    return written
