"""The course's commands: ``mjwalker assignment DIR`` writes a student's kit, ``mjwalker grade
SUBMISSION...`` grades what students hand in (:mod:`mjwalker.course`)."""

from __future__ import annotations

import argparse

from mjwalker.core import validate
from mjwalker.course import grading, kit, scoring


def add_assignment_parser(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "assignment",
        help="write a student's kit: the lab's notebook without its answers, stubs and checks",
        description="Write the student's kit into DIR (new or empty): lab.ipynb with TODO cells, "
        "student.py (the functions the grader calls, as stubs), test_student.py and a README.",
    )
    parser.add_argument("folder", metavar="DIR", help="where to write the kit")
    parser.add_argument(
        "--solutions",
        action="store_true",
        help="also write solution.py, the reference's answers (for the teacher, not the class)",
    )


def cmd_assignment(args: argparse.Namespace) -> int:
    for path in kit.write(args.folder, args.solutions):
        print(f"wrote {path}")
    print(f"hand out {args.folder}; grade what comes back with: mjwalker grade SUBMISSION...")
    return 0


def add_grade_parser(commands: argparse._SubParsersAction) -> None:
    questions = ", ".join(f"{name} ({worth:g})" for name, worth in scoring.WORTH.items())
    parser = commands.add_parser(
        "grade",
        help="grade students' notebooks, modules or policy files against the reference",
        description="Grade each SUBMISSION (a student.py, a notebook whose cells tagged 'student' "
        "hold the functions, a policy JSON, or a folder with one of them and optionally "
        f"policy.json) on the table and in physics. Questions: {questions}. The student's code "
        "runs in child processes, each with a time limit, never in this one.",
    )
    parser.add_argument("submissions", nargs="+", metavar="SUBMISSION")
    parser.add_argument(
        "--time-limit",
        type=validate.duration_arg("time limit", grading.MAX_TIME_LIMIT),
        default=grading.TIME_LIMIT,
        metavar="S",
        help="seconds each question may run the student's code (default: %(default)g)",
    )
    parser.add_argument(
        "--hidden-seed",
        type=validate.seed,
        default=grading.HIDDEN_SEED,
        metavar="N",
        help="the seed of the hidden rewards policy iteration is graded on (set your own)",
    )
    parser.add_argument("--csv", metavar="FILE", help="write one row per submission")
    parser.add_argument("--json", metavar="FILE", help="write every score and reason")


def cmd_grade(args: argparse.Namespace) -> int:
    found = [grading.submission(path) for path in args.submissions]  # every name checked first
    grades = []
    for submission in found:
        grades.append(grading.grade(submission.name, args.time_limit, args.hidden_seed))
        print(grading.report(grades[-1:]), flush=True)
    if args.csv:
        grading.write_csv(args.csv, grades)
        print(f"wrote {args.csv}")
    if args.json:
        grading.write_json(args.json, grades)
        print(f"wrote {args.json}")
    return 0
