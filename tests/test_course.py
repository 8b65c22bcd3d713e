"""The course: the student's kit made from the reference notebook, and the autograder, which gives
the reference full marks, the blank kit none, and hostile submissions zero with a reason while it
survives them."""

import csv
import json
import sys
import textwrap
import types

import numpy as np
import pytest

from mjwalker.app.cli import main
from mjwalker.core import files
from mjwalker.course import checks, grading, notebooks, scoring
from mjwalker.lab import solvers, table
from mjwalker.physics import trials

ANSWERS = ("### BEGIN SOLUTION", "### END SOLUTION", "<!-- BEGIN SOLUTION", 'EPSILON_ANSWER = "b"')
ANSWER_TEXT = ("entries are enough:", "A purely greedy learner", "learn the optimal gait")


@pytest.fixture(scope="module")
def kit_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("course") / "kit"
    assert main(["assignment", str(folder), "--solutions"]) == 0
    return folder


def reference_module() -> types.ModuleType:
    module = types.ModuleType("reference")
    source = notebooks.student_source(notebooks.read(notebooks.reference_path()))
    exec(compile(source, "reference", "exec"), module.__dict__)
    return module


def test_the_kit_holds_the_notebook_stubs_checks_and_no_answers(kit_folder):
    assert sorted(p.name for p in kit_folder.iterdir()) == [
        "README.md", "lab.ipynb", "solution.py", "student.py", "test_student.py",
    ]  # fmt: skip
    handed_out = [kit_folder / name for name in ("lab.ipynb", "student.py", "test_student.py")]
    for path in handed_out:
        text = path.read_text()
        assert not [marker for marker in ANSWERS + ANSWER_TEXT if marker in text], path
    book = notebooks.read(kit_folder / "lab.ipynb")
    assert all(not c.get("outputs") for c in book["cells"] if c["cell_type"] == "code")
    assert sum(notebooks.ANSWER in notebooks.source(c) for c in book["cells"]) == 2
    # the notebook's student cells are student.py: one source for both
    assert notebooks.student_source(book) == (kit_folder / "student.py").read_text()


def test_the_kits_stubs_have_the_signatures_the_grader_calls_and_do_nothing(kit_folder):
    stub = types.ModuleType("stub")
    exec((kit_folder / "student.py").read_text(), stub.__dict__)
    assert stub.EPSILON_ANSWER == "" and 0 < stub.GAMMA < 1
    calls = [
        stub.reward,
        lambda: stub.policy_iteration(table.TRANS, table.REWARDS["walk"], 0.9),
        lambda: stub.q_learning(table.Environment(), 10, eta=0.5, gamma=0.9, epsilon=0.3, seed=0),
    ]
    for call in calls:
        with pytest.raises(NotImplementedError):
            call()


def test_a_kit_is_never_written_over_what_is_there(kit_folder, capsys):
    before = (kit_folder / "student.py").read_text()
    assert main(["assignment", str(kit_folder)]) == 2
    assert "already holds" in capsys.readouterr().err
    assert (kit_folder / "student.py").read_text() == before


def test_the_reference_answers_agree_with_the_library():
    reference = reference_module()
    assert np.array_equal(reference.reward(), table.REWARDS["walk"])
    for rew, gamma in zip(scoring.random_rewards(7), scoring.GAMMAS, strict=True):
        policy, value = reference.policy_iteration(table.TRANS, rew, gamma)
        exact = solvers.policy_iteration(table.TRANS, rew, gamma)
        assert np.array_equal(policy, exact.policy) and np.allclose(value, exact.value)


def test_the_students_checks_pass_the_reference_and_name_what_is_wrong():
    reference = reference_module()
    for question in scoring.WORTH:
        assert checks.check(question, reference).lost == []
    wrong = types.ModuleType("wrong")
    wrong.policy_iteration = lambda trans, rew, gamma: reference.policy_iteration(trans, rew, 0.5)
    with pytest.raises(AssertionError, match="hidden reward 1: the policy is not optimal"):
        checks.check("q2 policy iteration", wrong)


def test_the_grader_gives_the_reference_notebook_full_marks_and_the_blank_kit_none(
    kit_folder, tmp_path, capsys
):
    reference = str(notebooks.reference_path())
    table_csv, every = tmp_path / "class.csv", tmp_path / "class.json"
    command = ["grade", reference, str(kit_folder / "lab.ipynb"), "--csv", str(table_csv)]
    assert main([*command, "--json", str(every)]) == 0
    with table_csv.open() as handle:
        rows = list(csv.DictReader(handle))
    assert [(row["submission"], row["total"]) for row in rows] == [
        (reference, "10"), (str(kit_folder / "lab.ipynb"), "0"),
    ]  # fmt: skip
    graded = json.loads(every.read_text())
    assert all(q["lost"] == [] for q in graded[0]["questions"].values())
    assert all("NotImplementedError" in q["lost"][0] for q in graded[1]["questions"].values())
    assert "student" not in sys.modules  # the grader never imported a submission
    out = capsys.readouterr().out
    assert f"{reference}: 10/10" in out and "your code raised NotImplementedError" in out


HOSTILE = """
import time

GAMMA = 0.9


def reward():
    with open({outside!r}, "w") as handle:  # outside its folder
        handle.write("pwned")
    return [[0.0] * 4] * 16


def policy_iteration(trans, rew, gamma):
    while True:  # never returns
        pass


def q_learning(env, steps, eta, gamma, epsilon, seed):
    if epsilon == 0:  # the epsilon question's first run
        raise ZeroDivisionError("no exploration")
    while True:  # the convergence question's: prints without end
        print("x" * 100_000)
"""


def test_hostile_code_scores_zero_with_a_reason_and_the_grader_survives(tmp_path):
    outside = tmp_path / "outside.txt"
    submission = tmp_path / "hostile" / "student.py"
    submission.parent.mkdir()
    submission.write_text(HOSTILE.format(outside=str(outside)))
    graded = grading.grade(submission.parent, time_limit=3)
    lost = {score.question: (score.points, score.lost) for score in graded.scores}
    assert not outside.exists()
    assert lost["q1 reward"] == (0, [f"-2: your code wrote outside its folder ({outside})"])
    assert lost["q2 policy iteration"] == (0, ["-3: your code ran past its 3 s time limit"])
    assert lost["q3 Q-learning"] == (0, ["-2: your code printed or wrote more than 1 MiB"])
    assert lost["q4 physics"][0] == 0
    assert lost["q5 epsilon"][0] == 0 and "ZeroDivisionError" in lost["q5 epsilon"][1][0]
    assert graded.total == 0


def test_code_that_reaches_out_at_import_is_stopped(tmp_path):
    marker = tmp_path / "ran"
    submission = tmp_path / "student.py"
    submission.write_text(f"import os\nos.system('touch {marker}')\n")
    graded = grading.grade(submission, time_limit=10)
    assert not marker.exists() and graded.total == 0
    assert all("called os.system" in score.lost[0] for score in graded.scores)


def test_a_policy_file_is_walked_in_physics_and_has_no_code_to_grade(tmp_path):
    policy = tmp_path / "policy.json"
    files.write_policy(policy, trials.table_walk_policy())
    graded = grading.grade(policy)
    assert [score.points for score in graded.scores] == [0, 0, 0, 2, 0]
    assert "only a policy" in graded.scores[0].lost[0]


@pytest.mark.parametrize(
    ("given", "problem"),
    [
        ("missing", "no such file or folder"),
        ("notes.txt", "a submission is a .py module"),
        ("empty", "no student.py, single notebook or policy.json"),
    ],
)
def test_what_is_no_submission_gets_one_line(given, problem, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "notes.txt").write_text("hi")
    (tmp_path / "empty").mkdir()
    assert main(["grade", given]) == 2
    err = capsys.readouterr().err
    assert problem in err and err.count("\n") == 1


def test_the_solution_blocks_become_stubs():
    code = textwrap.dedent("""\
        def f():
            ### BEGIN SOLUTION
            return 1
            ### END SOLUTION
        ### BEGIN SOLUTION stub: X = None
        X = 2
        ### END SOLUTION
        """)
    assert notebooks.strip_code(code) == (f"def f():\n    {notebooks.TODO}\nX = None\n")
