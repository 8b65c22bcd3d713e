"""Reading user files as data (JSON and CSV only) and writing artefacts atomically."""

from __future__ import annotations

import contextlib
import csv
import json
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

import numpy as np

from mjwalker import validate
from mjwalker.errors import InvalidArgumentError, InvalidFileError

POLICY_FORMAT = "mjwalker.policy/1"


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; it replaces ``path`` only if the block succeeds.

    An error or Ctrl-C inside the block leaves ``path`` as it was (absent or the old file) and no
    temporary file behind.
    """
    target = Path(path)
    if target.is_dir():
        raise InvalidFileError(f"{target}: is a folder; give a file name to write")
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise InvalidFileError(f"{target}: folder {parent} does not exist; create it first")
    try:
        handle, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=target.suffix, dir=parent)
    except OSError as error:
        raise InvalidFileError(f"{target}: cannot write here ({error.strerror})") from None
    os.close(handle)
    temporary = Path(name)
    try:
        yield temporary
        os.chmod(temporary, _mode_for(target))  # mkstemp makes files private (0600)
        os.replace(temporary, target)
    finally:
        temporary.unlink(missing_ok=True)


def _mode_for(target: Path) -> int:
    """The permissions a new file would get (0666 less the umask), or those of the file replaced."""
    if target.exists():
        return target.stat().st_mode & 0o7777
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


@contextlib.contextmanager
def atomic_open(path: str | Path, mode: str = "w") -> Iterator[IO[Any]]:
    with atomic_path(path) as temporary, open(temporary, mode) as handle:
        yield handle


def write_json(path: str | Path, payload: Any) -> None:
    with atomic_open(path) as handle:
        json.dump(payload, handle, indent=2)
        handle.write("\n")


def _read_text(path: Path, what: str) -> str:
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise InvalidFileError(f"{path}: {what} file not found") from None
    except (OSError, UnicodeDecodeError) as error:
        raise InvalidFileError(f"{path}: cannot read {what} file ({error})") from None
    if not text.strip():
        raise InvalidFileError(f"{path}: {what} file is empty")
    return text


def _read_json(path: Path, what: str) -> Any:
    try:
        return json.loads(_read_text(path, what))
    except json.JSONDecodeError as error:
        raise InvalidFileError(
            f"{path}: malformed JSON in {what} file (line {error.lineno}: {error.msg})"
        ) from None


def _read_csv(path: Path, what: str) -> list[list[float]]:
    rows = []
    for number, row in enumerate(csv.reader(_read_text(path, what).splitlines()), start=1):
        cells = [cell.strip() for cell in row]
        if not any(cells) or cells[0].startswith("#"):
            continue
        try:
            rows.append([float(cell) for cell in cells])
        except ValueError:
            raise InvalidFileError(
                f"{path}: line {number} of {what} file is not all numbers: {','.join(cells)}"
            ) from None
    return rows


def read_reward_file(path: str | Path) -> np.ndarray:
    """A 16x4 reward matrix from JSON (a list of 16 lists, or ``{"rew": ...}``) or CSV."""
    path = Path(path)
    if path.suffix.lower() == ".csv":
        values: Any = _read_csv(path, "reward")
    elif path.suffix.lower() == ".json":
        values = _read_json(path, "reward")
        if isinstance(values, dict):
            values = values.get("rew", values.get("reward"))
    else:
        raise InvalidFileError(f"{path}: reward files must end in .json or .csv")
    try:
        return validate.matrix(values, "reward matrix", (16, 4))
    except InvalidArgumentError as error:
        raise InvalidFileError(f"{path}: {error}") from None


def write_policy(path: str | Path, policy: Any, q: Any = None, **extra: Any) -> None:
    payload = {"format": POLICY_FORMAT, "policy": validate.policy(policy).tolist()}
    if q is not None:
        payload["Q"] = np.asarray(q, dtype=float).tolist()
    payload.update(extra)
    write_json(path, payload)


def read_policy(path: str | Path) -> np.ndarray:
    """The ``policy`` list of a JSON file written by ``mjwalker learn --out`` (or a bare list)."""
    path = Path(path)
    values = _read_json(path, "policy")
    if isinstance(values, dict):
        if "policy" not in values:
            raise InvalidFileError(f'{path}: policy file has no "policy" key')
        values = values["policy"]
    try:
        return validate.policy(values)
    except InvalidArgumentError as error:
        raise InvalidFileError(f"{path}: {error}") from None
