"""The autograder: ``mjwalker grade SUBMISSION``.

A submission is a student's ``student.py``, their notebook (its cells tagged ``student``), a
policy JSON (``mjwalker learn --out``), or a folder holding one of the first two and optionally a
``policy.json``. Each probe of the student's code runs in its own child process
(:mod:`mjwalker.course.sandbox`) on a copy of the submission, with a time limit, a cap on what it
may write and print, and no access outside its folder; this process never imports the student's
code. What the child returns is scored here (:mod:`mjwalker.course.scoring`), against the
reference: the table, hidden rewards, and physics.
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import resource
import signal
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

from mjwalker.core import files
from mjwalker.core.errors import InvalidArgumentError, InvalidFileError
from mjwalker.course import notebooks, questions, scoring
from mjwalker.course.sandbox import MEMORY_LIMIT, OUTPUT_LIMIT, TIME_LIMIT


@dataclass(frozen=True)
class Submission:
    name: str
    module: Path | None  # the student's code as one module, or None (a policy file only)
    policy: Path | None  # a policy file to walk in physics instead of the reward's policy


class Probe(NamedTuple):
    """What one child process gave back: its outputs, or why it gave none."""

    outputs: dict | None
    failure: str | None = None


@dataclass(frozen=True)
class Grade:
    submission: str
    scores: list[scoring.Score]

    @property
    def total(self) -> float:
        return round(sum(score.points for score in self.scores), 6)

    @property
    def out_of(self) -> float:
        return sum(score.out_of for score in self.scores)

    def summary(self) -> dict:
        return {
            "submission": self.submission,
            "total": self.total,
            "out_of": self.out_of,
            "questions": {
                s.question: {"points": round(s.points, 6), "out_of": s.out_of, "lost": s.lost}
                for s in self.scores
            },
        }


def submission(path: str | Path) -> Submission:
    """What ``path`` holds, or one line saying why it is no submission."""
    path = Path(path)
    if path.is_dir():
        module = next((p for p in (path / "student.py",) if p.is_file()), None)
        books = sorted(path.glob("*.ipynb"))
        policy = path / "policy.json"
        if module is None and len(books) == 1:
            module = books[0]
        if module is None and not policy.is_file():
            raise InvalidArgumentError(
                f"{path}: no student.py, single notebook or policy.json in it: pass the "
                "student's file itself"
            )
        return Submission(str(path), module, policy if policy.is_file() else None)
    if not path.is_file():
        raise InvalidArgumentError(f"{path}: no such file or folder")
    if path.suffix == ".json":
        files.read_policy(path)  # one clear line if it is not a policy file
        return Submission(str(path), None, path)
    if path.suffix in (".py", ".ipynb"):
        return Submission(str(path), path, None)
    raise InvalidArgumentError(
        f"{path}: a submission is a .py module, a .ipynb notebook, a policy .json or a folder"
    )


def _limits(seconds: float) -> None:
    """In the child, before it starts: CPU time, file size and memory limits."""
    os.setsid()
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails, loudly
    cpu = int(seconds) + 1
    resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu + 1))
    resource.setrlimit(resource.RLIMIT_FSIZE, (OUTPUT_LIMIT, OUTPUT_LIMIT))
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


def _copy(module: Path, folder: Path) -> Path:
    """The student's code as ``folder/student.py``: a module copied, a notebook's cells tagged
    ``student`` written out."""
    if module.suffix == ".ipynb":
        source = notebooks.student_source(notebooks.read(module))
    else:
        source = module.read_text(encoding="utf-8", errors="replace")
    target = folder / "student.py"
    target.write_text(source, encoding="utf-8")
    return target


def probe(module: Path, name: str, args: dict, time_limit: float = TIME_LIMIT) -> Probe:
    """Run probe ``name`` of ``module`` in a child process and return what it gave back."""
    with tempfile.TemporaryDirectory(prefix="mjwalker-grade-") as scratch:
        folder = Path(scratch, "submission")
        folder.mkdir()
        try:
            student = _copy(module, folder)
        except (OSError, InvalidFileError) as error:
            return Probe(None, f"cannot read the submission ({error})")
        result = Path(scratch, "result.json")
        with open(result, "w+") as answer, open(folder / "output.txt", "wb") as output:
            command = [sys.executable, "-I", "-B", "-m", "mjwalker.course.sandbox"]
            command += [str(student), name, json.dumps(args), str(answer.fileno())]
            env = {"PATH": os.environ.get("PATH", ""), "HOME": str(folder), "TMPDIR": str(folder)}
            env |= {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
            child = subprocess.Popen(
                command,
                cwd=folder,
                env=env,
                stdin=subprocess.DEVNULL,
                stdout=output,
                stderr=output,
                pass_fds=(answer.fileno(),),
                preexec_fn=lambda: _limits(time_limit),
            )
            try:
                child.wait(timeout=time_limit)
            except subprocess.TimeoutExpired:
                os.killpg(child.pid, signal.SIGKILL)
                child.wait()
                return Probe(None, f"ran past its {time_limit:g} s time limit")
            finally:
                _kill_group(child.pid)
            answer.seek(0)
            text = answer.read(OUTPUT_LIMIT)
        printed = (folder / "output.txt").stat().st_size
    return _outcome(text, child.returncode, printed)


def _kill_group(pid: int) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(pid, signal.SIGKILL)  # anything the student's code left running


def _outcome(text: str, returncode: int, printed: int) -> Probe:
    try:
        outcome = json.loads(text)
    except ValueError:
        outcome = None
    if not isinstance(outcome, dict):
        if returncode == -signal.SIGXCPU or returncode == -signal.SIGKILL:
            return Probe(None, "ran past its time limit")
        if printed >= OUTPUT_LIMIT:
            return Probe(None, f"printed or wrote more than {OUTPUT_LIMIT >> 20} MiB")
        return Probe(None, f"ended without an answer (exit status {returncode})")
    if outcome.get("violations"):
        return Probe(None, "; ".join(outcome["violations"]))
    if printed >= OUTPUT_LIMIT:
        return Probe(None, f"printed or wrote more than {OUTPUT_LIMIT >> 20} MiB")
    if "error" in outcome:
        return Probe(None, f"raised {outcome['error']}")
    return Probe(outcome["ok"])


def grade(
    path: str | Path, time_limit: float = TIME_LIMIT, hidden_seed: int = scoring.HIDDEN_SEED
) -> Grade:
    """Grade one submission: five questions, ten points (:data:`~mjwalker.course.scoring.WORTH`)."""
    found = submission(path)
    probed: dict[str, Probe] = {}
    scores = []
    for question in questions.QUESTIONS:
        if found.policy is not None and question.name == "q4 physics":
            scores.append(questions.score_walk(files.read_policy(found.policy), found.policy.name))
            continue
        if found.module is None:
            scores.append(scoring.Score.zero(question.name, "no student code, only a policy"))
            continue
        args = question.args(hidden_seed)
        key = question.probe + json.dumps(args)
        if key not in probed:  # q1 and q4 ask the same of the student's code
            probed[key] = probe(found.module, question.probe, args, time_limit)
        outputs, failure = probed[key]
        if outputs is None:
            scores.append(scoring.Score.zero(question.name, f"your code {failure}"))
        else:
            scores.append(question.score(outputs, hidden_seed))
    return Grade(found.name, scores)


def report(grades: list[Grade]) -> str:
    """Per-question scores, the total, and a line for each point lost."""
    lines = []
    for graded in grades:
        lines.append(f"{graded.submission}: {graded.total:g}/{graded.out_of:g}")
        for score in graded.scores:
            lines.append(f"  {score.question:<20} {score.points:>5.2f}/{score.out_of:g}")
            lines.extend(f"      {reason}" for reason in score.lost)
    return "\n".join(lines)


def write_csv(path: str | Path, grades: list[Grade]) -> None:
    """One row per submission: its name, each question's points and the total."""
    questions = [score.question for score in grades[0].scores]
    rows = [["submission", *questions, "total"]]
    for graded in grades:
        rows.append(
            [graded.submission, *(f"{s.points:g}" for s in graded.scores), f"{graded.total:g}"]
        )
    with files.open_output(path) as handle:
        csv.writer(handle, lineterminator="\n").writerows(rows)


def write_json(path: str | Path, grades: list[Grade]) -> None:
    files.write_json(path, [graded.summary() for graded in grades])
