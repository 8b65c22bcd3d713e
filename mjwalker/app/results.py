"""A sweep's results in SQLite: one row per run, committed as the run finishes.

The database is tied to its spec (the spec's digest, :attr:`mjwalker.app.sweep.Spec.digest`), is in
WAL mode with one transaction per result, and is held by one sweep at a time (an advisory lock on
the file, beside SQLite's own). So a killed sweep loses only the runs in flight, and running the
spec again does only the runs not yet done. A database that is another spec's, not a sweep's, not
SQLite, or locked is refused before anything is written to it.
"""

from __future__ import annotations

import fcntl
import json
import sqlite3
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mjwalker.core.errors import ConcurrentUseError, InvalidFileError

SCHEMA = """
CREATE TABLE sweep (digest TEXT NOT NULL, spec TEXT NOT NULL);
CREATE TABLE runs (
    key TEXT PRIMARY KEY,       -- the run's settings, canonical JSON (sweep.run_key)
    digest TEXT NOT NULL,       -- the spec's
    settings TEXT NOT NULL,     -- JSON
    seed INTEGER NOT NULL,
    figures TEXT NOT NULL,      -- JSON
    version TEXT NOT NULL,      -- mjwalker's
    mujoco TEXT NOT NULL,
    host TEXT NOT NULL,
    wall_s REAL NOT NULL
);
"""
BUSY_MS = 2000  # how long a write waits for another connection's before it is called locked


@dataclass(frozen=True)
class Row:
    key: str
    settings: dict[str, Any]
    seed: int
    figures: dict[str, Any]
    version: str
    mujoco: str
    host: str
    wall_s: float


def _readable(path: Path) -> str | None:
    """The digest of the spec whose results ``path`` holds (None if the file does not exist),
    read without writing to it."""
    if not path.exists() or (path.is_file() and path.stat().st_size == 0):
        return None  # new, or made by a sweep killed before its first commit
    if not path.is_file():
        raise InvalidFileError(f"{path} is not a file: give --db a database file")
    try:
        with _connect(f"file:{path}?mode=ro", uri=True) as reader:
            tables = {name for (name,) in reader.execute("SELECT name FROM sqlite_master")}
            if not {"sweep", "runs"} <= tables:
                raise InvalidFileError(
                    f"{path} is a SQLite database, but not a sweep's results: give another --db"
                )
            return reader.execute("SELECT digest FROM sweep").fetchone()[0]
    except sqlite3.OperationalError as error:
        if "locked" in str(error):
            raise ConcurrentUseError(_locked(path)) from None
        raise InvalidFileError(f"{path} is not a readable sweep database ({error})") from None
    except sqlite3.DatabaseError as error:
        raise InvalidFileError(
            f"{path} is not a sweep database (SQLite: {error}): give another --db"
        ) from None


def _locked(path: Path) -> str:
    return (
        f"{path} is locked by another process (a sweep still running?): wait, or give another --db"
    )


def _connect(target: str | Path, **options: Any) -> sqlite3.Connection:
    return sqlite3.connect(target, timeout=BUSY_MS / 1000, isolation_level=None, **options)


class Results:
    """The results of one spec, open for a sweep to add to (a context manager)."""

    def __init__(self, path: str | Path, digest: str, spec_json: str):
        self.path = Path(path)
        found = _readable(self.path)
        if found is not None and found != digest:
            raise InvalidFileError(
                f"{self.path} holds the results of another spec: give this spec another --db"
            )
        self._lock = open(self.path, "ab")  # noqa: SIM115 (held until close)
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._lock.close()
            raise ConcurrentUseError(_locked(self.path)) from None
        self.db = _connect(self.path)
        try:
            self.db.execute("PRAGMA journal_mode = WAL")
            self.db.execute("PRAGMA synchronous = FULL")
            self.db.execute("BEGIN IMMEDIATE")  # waits BUSY_MS for another writer, then fails
            if found is None:
                for statement in SCHEMA.split(";")[:-1]:
                    self.db.execute(statement)
                self.db.execute("INSERT INTO sweep VALUES (?, ?)", (digest, spec_json))
            self.db.execute("COMMIT")
        except sqlite3.OperationalError as error:
            self.close()
            if "locked" in str(error) or "busy" in str(error):
                raise ConcurrentUseError(_locked(self.path)) from None
            raise InvalidFileError(f"{self.path}: SQLite could not write it ({error})") from None
        self.digest = digest

    def done(self) -> set[str]:
        return {key for (key,) in self.db.execute("SELECT key FROM runs")}

    def add(self, key: str, run: dict, seed: int, done: dict[str, Any]) -> None:
        """One finished run (:func:`mjwalker.app.sweep.execute`'s result: its figures, and the
        versions, host and time of the worker that ran it), in a transaction of its own; a run
        recorded already is kept as it was (a run that Dask retried after its worker died is
        recorded once)."""
        with self.db:
            self.db.execute("BEGIN IMMEDIATE")
            self.db.execute(
                "INSERT OR IGNORE INTO runs VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    key,
                    self.digest,
                    json.dumps(run, sort_keys=True),
                    seed,
                    json.dumps(done["figures"], sort_keys=True),
                    done["version"],
                    done["mujoco"],
                    done["host"],
                    done["wall_s"],
                ),
            )

    def close(self) -> None:
        self.db.close()
        self._lock.close()

    def __enter__(self) -> Results:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read(path: str | Path) -> tuple[str, list[Row]]:
    """The spec (its JSON) and the rows of a sweep database, in key order, read only."""
    path = Path(path)
    if _readable(path) is None:
        raise InvalidFileError(f"no sweep database {path}: run mjwalker sweep SPEC --db {path}")
    with _connect(f"file:{path}?mode=ro", uri=True) as reader:
        spec = reader.execute("SELECT spec FROM sweep").fetchone()[0]
        rows = [_row(values) for values in reader.execute("SELECT * FROM runs ORDER BY key")]
    return spec, rows


def _row(values: tuple) -> Row:
    key, _, settings, seed, figures, version, mujoco, host, wall_s = values
    return Row(key, json.loads(settings), seed, json.loads(figures), version, mujoco, host, wall_s)
