"""The course's commands: ``mjwalker assignment DIR`` writes a student's kit, ``mjwalker grade
SUBMISSION...`` grades what students hand in (:mod:`mjwalker.course`; their options are in
:mod:`mjwalker.app.arguments`)."""

from __future__ import annotations

import argparse

from mjwalker.core import files
from mjwalker.course import kit


def cmd_assignment(args: argparse.Namespace) -> int:
    for path in kit.write(args.folder, args.solutions):
        print(f"wrote {path}")
    print(f"hand out {args.folder}; grade what comes back with: mjwalker grade SUBMISSION...")
    return 0


def cmd_grade(args: argparse.Namespace) -> int:
    from mjwalker.course import grading  # it walks in physics: loaded only to grade

    found = [grading.submission(path) for path in args.submissions]  # all checked before any run
    for target in filter(None, (args.csv, args.json)):
        files.check_output(target)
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
