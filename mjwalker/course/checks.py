"""The checks a student may run on their own work, in their own process.

``check("q2 policy iteration")`` asks the question of the functions defined in the notebook (or of
``student``, a module), scores the answers as the grader does, prints the score and raises
AssertionError with a line for each point lost. It uses public rewards (``PUBLIC_SEED``); the
grader asks the same questions on hidden ones, in a child process.
"""

from __future__ import annotations

import sys
from types import ModuleType

from mjwalker.core.errors import InvalidArgumentError
from mjwalker.course import questions, sandbox, scoring

PUBLIC_SEED = 0  # the grader's hidden rewards use another


def check(question: str, student: ModuleType | None = None) -> scoring.Score:
    """Score ``question`` (a name in :data:`~mjwalker.course.scoring.WORTH`) on ``student``'s
    functions, by default those defined in the running notebook."""
    asked = next((q for q in questions.QUESTIONS if q.name == question), None)
    if asked is None:
        raise InvalidArgumentError(
            f"unknown question {question!r}: use one of {list(scoring.WORTH)}"
        )
    student = sys.modules["__main__"] if student is None else student
    outputs = sandbox.PROBES[asked.probe](student, asked.args(PUBLIC_SEED))
    score = asked.score(outputs, PUBLIC_SEED)
    print(f"{score.question}: {score.points:g}/{score.out_of:g}")
    if score.lost:
        raise AssertionError("\n".join(score.lost))
    return score
