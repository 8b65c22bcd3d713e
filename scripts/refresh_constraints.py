"""Refresh ``constraints.txt``: README's test install resolved afresh, every version recorded.

    python scripts/refresh_constraints.py

It installs the project with its test extras (which hold the notebook's and the browser's) and
the docs' (which .ci/run builds with the same file) into a new, temporary
virtual environment, with no constraints, and writes what pip installed there, less mjwalker
itself, as ``constraints.txt``. Each line carries the Python version it was resolved on, so that
other versions fall back to the bounds in ``pyproject.toml``. Run the tests with the new file
(README's test command uses it), then commit it.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import venv
from pathlib import Path

from mjwalker.core import files

ROOT = Path(__file__).resolve().parent.parent
CONSTRAINTS = ROOT / "constraints.txt"
HEADER = """\
# A known-good resolve of README's test install (pip install ".[test]") and of the docs'
# (".[docs]"), which README's test command and .ci/run install with -c constraints.txt, so that
# an upstream release cannot turn a fresh clone red. Made by: python scripts/refresh_constraints.py
# (do not edit by hand). Resolved on Python {python}; other Python versions get the bounds in
# pyproject.toml alone.
"""


def resolve() -> list[str]:
    """``name==version`` of every package a fresh ``pip install ".[test,docs]"`` installs."""
    with tempfile.TemporaryDirectory(prefix="mjwalker-resolve-") as folder:
        venv.create(folder, with_pip=True)
        python = str(Path(folder) / "bin" / "python")
        pip = [python, "-m", "pip", "--disable-pip-version-check", "-q"]
        subprocess.run([*pip, "install", "--upgrade", "pip"], check=True)
        subprocess.run([*pip, "install", f"{ROOT}[test,docs]"], check=True)
        frozen = subprocess.run(
            [*pip, "freeze", "--exclude", "mjwalker", "--exclude", "pip"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
    return sorted(line for line in frozen.splitlines() if "==" in line)


def main() -> None:
    python = ".".join(map(str, sys.version_info[:2]))
    marker = f'; python_version == "{python}"'
    pins = resolve()
    with files.open_output(CONSTRAINTS) as out:
        out.write(HEADER.format(python=python))
        out.writelines(f"{pin}{marker}\n" for pin in pins)
    print(f"wrote {CONSTRAINTS} ({len(pins)} packages, Python {python})")


if __name__ == "__main__":
    main()
