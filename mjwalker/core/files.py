"""Reading user files as data (JSON and CSV only) and writing artefacts atomically."""

from __future__ import annotations

import contextlib
import csv
import errno
import json
import math
import os
import re
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

import numpy as np

from mjwalker.core import signals, validate
from mjwalker.core.errors import InvalidArgumentError, InvalidFileError, OutputError

POLICY_FORMAT = "mjwalker.policy/1"


@contextlib.contextmanager
def output_path(path: str | Path) -> Iterator[Path]:
    """Yield the path to write ``path``'s content to, so that nothing half-written is ever left.

    - A regular file (or a new name): a temporary file beside it, which replaces it only when the
      block succeeds, keeping the old file's permissions; an error, Ctrl-C or SIGTERM inside the
      block leaves the old file (or nothing) and no temporary behind.
    - A symlink: the same for the file it points to; the link stays a link.
    - A device or FIFO (``/dev/null``, a pipe): the target itself, written directly; it is never
      replaced.

    Any OS error (no space, read-only, name too long, not a folder) becomes one-line
    :class:`~mjwalker.core.errors.OutputError`.
    """
    shown, target, mode = _resolve(path)
    if mode is not None and not stat.S_ISREG(mode):  # a device, FIFO or socket: stream into it
        try:
            yield target
        except OutputError:
            raise
        except OSError as error:
            raise OutputError(f"{shown}: cannot write ({_reason(error)})") from None
        return
    name = None
    try:
        try:
            with signals.deferred():  # a signal now would leave the temporary file unowned
                handle, name = tempfile.mkstemp(
                    prefix=f".{target.name[:40]}.", suffix=target.suffix[-16:], dir=target.parent
                )  # a short name, so that any name valid for the target fits
                os.close(handle)
        except OSError as error:
            raise OutputError(f"{shown}: cannot write here ({_reason(error)})") from None
        yield Path(name)
        os.chmod(name, _mode_for(mode))  # mkstemp makes files private (0600)
        os.replace(name, target)
    except OutputError:
        raise
    except OSError as error:
        raise OutputError(f"{shown}: cannot write ({_reason(error)})") from None
    finally:
        if name is not None:
            Path(name).unlink(missing_ok=True)


def check_output(path: str | Path) -> None:
    """Fail now, in one line, where writing ``path`` later would fail for a reason known now (no
    such folder, a folder in its place, a name too long, a read-only place); nothing is created."""
    shown, target, mode = _resolve(path)
    if (mode is None or stat.S_ISREG(mode)) and not os.access(target.parent, os.W_OK | os.X_OK):
        raise OutputError(f"{shown}: cannot write here (no write access to {shown.parent})")


def is_stream(path: str | Path) -> bool:
    """Whether ``path`` is (or links to) a device, FIFO or socket, which outputs stream into."""
    try:
        return not stat.S_ISREG(os.stat(path).st_mode) and not os.path.isdir(path)
    except (OSError, ValueError):
        return False


def _resolve(path: str | Path) -> tuple[Path, Path, int | None]:
    """``path`` as given, the file it names (symlinks followed) and that file's mode (None: it
    does not exist yet), or a one-line error where it cannot be an output."""
    shown = Path(validate.output_name(path, "the output"))
    try:
        target = Path(os.path.realpath(shown))  # follows symlinks, dangling ones too
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        mode = None
    except (OSError, ValueError) as error:  # ValueError: a NUL byte in the name
        reason = _reason(error) if isinstance(error, OSError) else str(error)
        raise OutputError(f"{shown}: cannot write here ({reason})") from None
    if mode is not None and stat.S_ISDIR(mode):
        raise InvalidFileError(f"{shown}: is a folder; give a file name to write")
    if mode is None or stat.S_ISREG(mode):
        if not target.parent.is_dir():
            raise InvalidFileError(
                f"{shown}: folder {shown.parent} does not exist; create it first"
            )
        if len(target.name.encode()) > _name_max(target.parent):
            raise OutputError(f"{shown}: cannot write here ({os.strerror(errno.ENAMETOOLONG)})")
    return shown, target, mode


def _name_max(folder: Path) -> int:
    try:
        return os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        return 255


def _reason(error: OSError) -> str:
    return error.strerror or str(error)


def _mode_for(mode: int | None) -> int:
    """The permissions of the file replaced, or those a new file gets (0666 less the umask)."""
    if mode is not None:
        return mode & 0o7777
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


@contextlib.contextmanager
def open_output(path: str | Path, mode: str = "w") -> Iterator[IO[Any]]:
    """An open file that becomes ``path`` when the block succeeds (see :func:`output_path`)."""
    with output_path(path) as where:
        try:
            with open(where, mode) as handle:
                yield handle
        except OutputError:
            raise
        except OSError as error:
            raise OutputError(f"{path}: cannot write ({_reason(error)})") from None


def write_json(path: str | Path, payload: Any) -> None:
    try:
        text = json.dumps(payload, indent=2, allow_nan=False) + "\n"
    except ValueError:
        raise InvalidArgumentError(f"{path}: NaN or infinity cannot be written as JSON") from None
    with open_output(path) as handle:
        handle.write(text)


def make_folder(path: str | Path) -> Path:
    """Create ``path`` (and its parents) for outputs, or say in one line why it cannot be."""
    folder = Path(validate.output_name(path, "the output folder", "folder"))
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise OutputError(f"{folder}: exists and is not a folder") from None
    except OSError as error:
        raise OutputError(f"{folder}: cannot create the folder ({_reason(error)})") from None
    return folder


# -- reading -------------------------------------------------------------------------------------


class _Rejected(Exception):
    """A value in a JSON file that mjwalker does not read (NaN, Infinity, a huge number)."""


def _reject_constant(name: str) -> Any:
    raise _Rejected(f"{name} is not a finite number")


def _parse_float(text: str) -> float:
    number = float(text)
    if not math.isfinite(number):
        raise _Rejected(f"{_shorten(text)} is beyond float range")
    return number


def _parse_int(text: str) -> int | float:
    if len(text.lstrip("-")) <= 18:
        return int(text)
    return _parse_float(text)  # past 18 digits only its size matters: as a float, or too large


def _shorten(text: str) -> str:
    return text if len(text) <= 24 else f"{text[:12]}...({len(text)} characters)"


def _read_text(path: Path, what: str) -> str:
    limit = validate.MAX_FILE_BYTES
    try:
        with open(path, "rb") as handle:
            data = handle.read(limit + 1)
    except FileNotFoundError:
        raise InvalidFileError(f"{path}: {what} file not found") from None
    except IsADirectoryError:
        raise InvalidFileError(f"{path}: is a folder, not a {what} file") from None
    except OSError as error:
        raise InvalidFileError(f"{path}: cannot read {what} file ({_reason(error)})") from None
    if len(data) > limit:
        raise InvalidFileError(
            f"{path}: {what} file is larger than {limit // 1024} KiB, the limit for {what} files"
        )
    try:
        text = data.decode("utf-8-sig")  # a byte-order mark (as Excel writes) is skipped
    except UnicodeDecodeError as error:
        raise InvalidFileError(
            f"{path}: {what} file is not UTF-8 text (byte {error.start})"
        ) from None
    if not text.strip():
        raise InvalidFileError(f"{path}: {what} file is empty")
    return text


# The closing quote is optional so that an unterminated string is consumed once: without it,
# every quote of a long unterminated string would rescan to the end of the text (quadratic).
_STRING = re.compile(r'"(?:[^"\\]|\\.)*"?')


def _json_depth(text: str) -> int:
    """How deeply lists and objects nest in ``text`` (strings ignored)."""
    brackets = _STRING.sub("", text).encode()
    steps = np.frombuffer(brackets, dtype=np.uint8)
    change = np.isin(steps, (ord("["), ord("{"))).astype(np.int64) - np.isin(
        steps, (ord("]"), ord("}"))
    )
    return int(np.cumsum(change).max(initial=0))


def _read_json(path: Path, what: str) -> Any:
    text = _read_text(path, what)
    if _json_depth(text) > validate.MAX_JSON_DEPTH:
        raise InvalidFileError(
            f"{path}: {what} file nests lists or objects deeper than {validate.MAX_JSON_DEPTH} "
            "levels, the limit"
        )
    try:
        return json.loads(
            text,
            parse_constant=_reject_constant,
            parse_float=_parse_float,
            parse_int=_parse_int,
        )
    except json.JSONDecodeError as error:
        raise InvalidFileError(
            f"{path}: malformed JSON in {what} file (line {error.lineno}: {error.msg})"
        ) from None
    except _Rejected as error:
        raise InvalidFileError(f"{path}: {what} file: {error}; use finite numbers") from None
    except RecursionError:  # guarded by the depth limit; kept as a last line of defence
        raise InvalidFileError(f"{path}: {what} file nests too deeply") from None


def _csv_rows(path: Path, what: str) -> list[tuple[int, list[str]]]:
    """The numbered rows of cells of a CSV file, blank and ``#`` lines left out, its cells
    separated by ``,``, ``;`` or whitespace (one of them, whichever the file uses)."""
    lines = [
        (number, line)
        for number, line in enumerate(_read_text(path, what).splitlines(), start=1)
        if line.strip() and not line.strip().startswith("#")
    ]
    used = [mark for mark in (",", ";") if any(mark in line for _, line in lines)]
    if len(used) == 2:
        raise InvalidFileError(
            f"{path}: {what} file separates with both ',' and ';': use one of them between the "
            "numbers, and '.' in them"
        )
    if not used:
        return [(number, line.split()) for number, line in lines]
    rows = [(number, next(csv.reader([line], delimiter=used[0]))) for number, line in lines]
    cells = [(number, [cell.strip() for cell in row]) for number, row in rows]
    return [(number, row) for number, row in cells if any(row)]


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def _read_csv(path: Path, what: str) -> list[list[float]]:
    rows = _csv_rows(path, what)
    if len(rows) > 1 and not any(_is_number(cell) for cell in rows[0][1]):
        rows = rows[1:]  # a header row: names, not numbers
    return [_csv_numbers(path, what, number, cells) for number, cells in rows]


def _csv_numbers(path: Path, what: str, number: int, cells: list[str]) -> list[float]:
    """The numbers of line ``number`` of a CSV file, or an error naming the line."""
    try:
        values = [float(cell) for cell in cells]
    except ValueError:
        shown = _shorten(",".join(cells))
        raise InvalidFileError(
            f"{path}: line {number} of {what} file is not all numbers: {shown}"
        ) from None
    for cell, value in zip(cells, values, strict=True):
        if not math.isfinite(value):
            problem = (
                "is beyond float range"
                if cell.lower().lstrip("+-") not in ("inf", "infinity", "nan")
                else "is not a finite number"
            )
            raise InvalidFileError(
                f"{path}: line {number} of {what} file: {_shorten(cell)} {problem}; "
                "use finite numbers"
            )
    return values


def read_reward_file(path: str | Path) -> np.ndarray:
    """A 16x4 reward matrix from JSON (a list of 16 lists, or ``{"rew": ...}``) or CSV."""
    path = Path(path)
    if path.suffix.lower() == ".csv":
        values: Any = _read_csv(path, "reward")
    elif path.suffix.lower() == ".json":
        values = _read_json(path, "reward")
        if isinstance(values, dict) and "policy" in values:
            raise InvalidFileError(
                f"{path} is a policy file (it has a policy), not a reward matrix: pass it as "
                "--policy to walk, video or view"
            )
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


def _is_reward(values: Any) -> bool:
    """Whether JSON read as a policy is a reward matrix: 16 rows of 4 numbers, bare or under
    "rew" or "reward"."""
    if isinstance(values, dict) and "policy" not in values:
        values = values.get("rew", values.get("reward"))
    try:
        validate.matrix(values, "reward matrix", (16, 4))
    except InvalidArgumentError:
        return False
    return True


def read_policy(path: str | Path) -> np.ndarray:
    """The ``policy`` list of a JSON file written by ``mjwalker learn --out`` (or a bare list)."""
    path = Path(path)
    if path.suffix.lower() == ".csv":
        raise InvalidFileError(
            f"{path}: policy files are JSON (from learn --out), and a .csv is read as a reward "
            "matrix: pass it as --reward"
        )
    values = _read_json(path, "policy")
    if _is_reward(values):
        raise InvalidFileError(
            f"{path} is a reward matrix (16 rows of 4 numbers), not a policy: pass it as --reward"
        )
    if isinstance(values, dict):
        if "policy" not in values:
            raise InvalidFileError(f'{path}: policy file has no "policy" key')
        values = values["policy"]
    try:
        return validate.policy(values)
    except InvalidArgumentError as error:
        raise InvalidFileError(f"{path}: {error}") from None
