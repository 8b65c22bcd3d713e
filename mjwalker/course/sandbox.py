"""The grader's child process: runs one probe of a student's code and writes what it returned.

``python -I -B -m mjwalker.course.sandbox MODULE PROBE ARGS_JSON RESULT_FD`` is started by
:mod:`mjwalker.course.grading`, never imported by it: the student's module is executed only here.
Before it runs, an audit hook refuses (and records) every write, rename or removal outside the
module's folder, every new process, signal, socket and ctypes call. Time, file size and memory
limits (below) are set by the parent. The probe's outputs go back as JSON on ``RESULT_FD``; the
parent grades them. This keeps mistakes and mischief away from the grader; it is not a security
boundary against a determined attacker (run untrusted code in a container for that).
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import sys
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from mjwalker.lab import table

TIME_LIMIT = 60.0  # s, for each probe of the student's code (the default of --time-limit)
MAX_TIME_LIMIT = 3600.0
OUTPUT_LIMIT = 1 << 20  # bytes any file the student's code writes may reach (its printout too)
MEMORY_LIMIT = 4 << 30  # bytes of address space
_WRITE_FLAGS = os.O_WRONLY | os.O_RDWR | os.O_CREAT | os.O_APPEND | os.O_TRUNC
_PATH_EVENTS = {
    "os.remove",
    "os.rename",
    "os.replace",
    "os.rmdir",
    "os.mkdir",
    "os.symlink",
    "os.link",
    "os.truncate",
    "os.chmod",
    "os.chown",
    "os.utime",
    "shutil.rmtree",
    "shutil.copyfile",
    "shutil.move",
}
_REFUSED_PREFIXES = ("subprocess.", "os.exec", "os.spawn", "os.posix_spawn", "ctypes.", "socket.")
_REFUSED = {"os.system", "os.fork", "os.forkpty", "os.kill", "os.killpg", "signal.pthread_kill"}
violations: list[str] = []


def _inside(folder: str, path: object) -> bool:
    if isinstance(path, int) or path is None:
        return True  # an open file descriptor, or no path at all
    try:
        resolved = os.path.realpath(os.fsdecode(path))
    except (TypeError, ValueError):
        return True
    return resolved == os.devnull or resolved.startswith(folder + os.sep)


def _guard(folder: str) -> Callable[[str, tuple], None]:
    def hook(event: str, args: tuple) -> None:
        if event == "open":
            path, mode, flags = args
            writes = any(c in (mode or "") for c in "wax+") or bool((flags or 0) & _WRITE_FLAGS)
            if writes and not _inside(folder, path):
                _refuse(f"wrote outside its folder ({os.fsdecode(path)})")
        elif event in _PATH_EVENTS:
            outside = [p for p in args[:2] if isinstance(p, str | bytes | os.PathLike)]
            if any(not _inside(folder, p) for p in outside):
                _refuse(f"changed files outside its folder ({event} {os.fsdecode(outside[0])})")
        elif event in _REFUSED or event.startswith(_REFUSED_PREFIXES):
            _refuse(f"called {event}, which the grader does not allow")

    return hook


def _refuse(reason: str) -> None:
    if reason not in violations:
        violations.append(reason)
    raise PermissionError(f"mjwalker grade: {reason}")


def load(path: Path) -> Any:
    """Execute the student's module (``student.py``, or a notebook's cells written out as one)."""
    spec = importlib.util.spec_from_file_location("student", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules["student"] = module
    spec.loader.exec_module(module)
    return module


def _floats(value: object, shape: tuple[int, ...]) -> list:
    array = np.asarray(value, dtype=float)
    if array.shape != shape:
        raise ValueError(f"returned shape {array.shape}, expected {shape}")
    return [x if math.isfinite(x) else None for x in array.ravel().tolist()]


def probe_reward(student: Any, args: dict) -> dict:
    return {"reward": _floats(student.reward(), (16, 4)), "gamma": float(student.GAMMA)}


def probe_policy_iteration(student: Any, args: dict) -> dict:
    solved = []
    for rew, gamma in zip(args["rewards"], args["gammas"], strict=True):
        policy, value = student.policy_iteration(table.TRANS, np.array(rew), gamma)
        solved.append({"policy": _floats(policy, (16,)), "value": _floats(value, (16,))})
    return {"solved": solved}


def probe_q_learning(student: Any, args: dict) -> dict:
    tables = []
    for run in args["runs"]:
        env = table.Environment(0, run.get("rew", "walk"))
        q = student.q_learning(
            env,
            run["steps"],
            eta=run["eta"],
            gamma=run["gamma"],
            epsilon=run["epsilon"],
            seed=run["seed"],
        )
        tables.append(_floats(q, (16, 4)))
    answer = getattr(student, "EPSILON_ANSWER", None) if args.get("answer") else None
    return {"q": tables, "answer": answer if isinstance(answer, str) else None}


PROBES = {
    "reward": probe_reward,
    "policy_iteration": probe_policy_iteration,
    "q_learning": probe_q_learning,
}


def _error_line(error: BaseException, module: Path) -> str:
    frames = [f for f in traceback.extract_tb(error.__traceback__) if f.filename == str(module)]
    where = f" ({module.name} line {frames[-1].lineno})" if frames else ""
    text = f"{type(error).__name__}{where}" + (f": {error}" if str(error) else "")
    return text if len(text) <= 200 else text[:200] + "..."


def run(module: Path, probe: str, args: dict) -> dict:
    sys.addaudithook(_guard(os.path.realpath(module.parent)))
    try:
        return {"ok": PROBES[probe](load(module), args)}
    except BaseException as error:  # the student's code may raise anything, SystemExit included
        return {"error": _error_line(error, module)}


def main() -> None:
    module, probe, args, result_fd = sys.argv[1:]
    with os.fdopen(int(result_fd), "w") as result:  # opened before the student's code can run
        outcome = run(Path(module), probe, json.loads(args))
        outcome["violations"] = list(violations)
        result.write(json.dumps(outcome, allow_nan=False))
    sys.stdout.flush()
    os._exit(0)  # no atexit handler of the student's may run


if __name__ == "__main__":
    main()
