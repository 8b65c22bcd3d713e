"""The one validation layer: every public entry point checks its inputs with these functions.

Each check returns the value in its canonical type (``int``, ``float``, ``numpy`` array) or raises
:class:`~mjwalker.core.errors.InvalidArgumentError` with a message that names the value and the fix.
"""

from __future__ import annotations

import difflib
import math
import numbers
import os
from collections.abc import Collection, Iterable, Sequence

import numpy as np

from mjwalker.core.errors import InvalidArgumentError

# Upper bounds on every size and count, checked before any work starts (docs/performance.md:
# Reliability).
MAX_STEPS = 100_000_000  # Q-learning steps (about 70 s on the table)
MAX_SIM_STEPS = 100_000  # Q-learning actions in the sim from the CLI (about 7 min)
MAX_CYCLES = 1000  # gait cycles of one walk (at most 16,000 actions, about 80 s)
MAX_ACTION_TIME = 10.0  # s of sim time per action
MAX_SECONDS = 3600.0  # s of sim time in one video
MAX_VIEW_SECONDS = 24 * 3600.0  # s of wall time the viewer stays open
MAX_WIDTH, MAX_HEIGHT = 1280, 720  # pixels of a frame: the offscreen buffer of models/scene.xml
MAX_Q0 = 1e6  # size of the initial Q values: rewards are metres or units of the table
MIN_SPEED, MAX_SPEED = 0.01, 100.0  # the viewer's sim time per second of wall time
MAX_FPS = 240  # video frames per second of sim time
MAX_FRAMES = 108_000  # frames in one video (an hour at 30 fps)
MAX_FILE_BYTES = 1 << 20  # reward and policy files: 1 MiB
MAX_JSON_DEPTH = 8  # nesting of lists and objects in a JSON file
MAX_STATES = 4096  # states of a table given to the solvers
MAX_ACTIONS = 64  # actions of a table given to the solvers
# Largest max |reward| / (1 - gamma): the discounted values must stay far from float overflow.
MAX_VALUE_SCALE = 1e306


def _describe(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def did_you_mean(word: str, known: Iterable[str]) -> str:
    """``"; did you mean NAME?"`` for the one of ``known`` nearest ``word`` (as
    :func:`difflib.get_close_matches` finds it), or ``""`` if none is near."""
    near = difflib.get_close_matches(word, list(known), n=1)
    return f"; did you mean {near[0]}?" if near else ""


def integer(value: object, name: str, low: int, high: int | None = None) -> int:
    """An integer in ``[low, high]`` (``high=None``: no upper bound). Rejects bools and floats."""
    if type(value) is int and low <= value and (high is None or value <= high):
        return value  # the common case, checked first: this runs on every action
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral):
        raise InvalidArgumentError(
            f"{name} must be an integer, got {_describe(value)} ({type(value).__name__})"
        )
    number = int(value)
    if number < low or (high is not None and number > high):
        bounds = f"in {low}..{high}" if high is not None else f">= {low}"
        raise InvalidArgumentError(f"{name} must be {bounds}, got {number}")
    return number


def real(
    value: object,
    name: str,
    low: float,
    high: float,
    *,
    low_open: bool = False,
    high_open: bool = False,
    hint: str = "",
) -> float:
    """A finite real number in an interval; ``low_open``/``high_open`` exclude the ends."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise InvalidArgumentError(
            f"{name} must be a number, got {_describe(value)} ({type(value).__name__})"
        )
    number = float(value)
    inside = (
        math.isfinite(number)
        and (number > low if low_open else number >= low)
        and (number < high if high_open else number <= high)
    )
    if not inside:
        interval = f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
        raise InvalidArgumentError(f"{name} must be in {interval}, got {number!r}{hint}")
    return number


def choice(value: object, name: str, options: Collection[str]) -> str:
    """``value`` if it is one of ``options``."""
    if not isinstance(value, str) or value not in options:
        near = did_you_mean(value, options) if isinstance(value, str) else ""
        raise InvalidArgumentError(
            f"{name} must be one of {', '.join(options)}, not {_describe(value)}{near}"
        )
    return value


def body(value: object) -> str:
    """A body: a registered name or a pose map's path (``str`` or path-like), as text."""
    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if not isinstance(value, str) or not value.strip():
        raise InvalidArgumentError(
            f"body must be a body's name or a pose map file, not {_describe(value)}"
        )
    return value


def action(value: object, n_actions: int = 4) -> int:
    return integer(value, "action", 0, n_actions - 1)


def state(value: object, n_states: int = 16) -> int:
    return integer(value, "state", 0, n_states - 1)


def gamma(value: object) -> float:
    return real(value, "gamma", 0.0, 1.0, low_open=True, high_open=True, hint=" (try 0.9)")


def eta(value: object) -> float:
    return real(value, "eta", 0.0, 1.0, low_open=True, hint=" (try 0.1)")


def epsilon(value: object) -> float:
    return real(value, "epsilon", 0.0, 1.0, hint=" (try 0.1)")


def steps(value: object, high: int = MAX_STEPS) -> int:
    return integer(value, "steps", 1, high)


def q0(value: object) -> float:
    """Q-learning's initial Q value."""
    return real(value, "q0", -MAX_Q0, MAX_Q0)


def seed(value: object) -> int | None:
    return None if value is None else integer(value, "seed", 0)


def positive_int(value: object, name: str) -> int:
    return integer(value, name, 1)


def duration(value: object, name: str, high: float) -> float:
    """A positive, finite time in seconds, at most ``high`` (each duration has its own bound:
    ``MAX_ACTION_TIME``, ``MAX_SECONDS``, ``MAX_VIEW_SECONDS``)."""
    return real(value, name, 0.0, high, low_open=True)


def speed(value: object) -> float:
    """The viewer's speed: sim seconds per wall second."""
    return real(value, "speed", MIN_SPEED, MAX_SPEED)


def output_name(value: object, name: str, what: str = "file") -> str:
    """The name of a ``what`` ("file" or "folder") to write: a non-empty path (an empty one
    would quietly name the current folder)."""
    text = os.fspath(value) if isinstance(value, str | os.PathLike) else None
    if not isinstance(text, str):
        raise InvalidArgumentError(f"{name} must be a path, got {_describe(value)}")
    if not text:
        raise InvalidArgumentError(f"{name} is empty: name the {what} to write")
    return text


def matrix(values: object, name: str, shape: tuple[int, int]) -> np.ndarray:
    """A finite float matrix of exactly ``shape`` (e.g. a 16x4 reward matrix)."""
    try:
        array = np.array(values)
    except (TypeError, ValueError):
        array = None  # ragged rows
    if array is None or array.dtype.kind not in "iuf":  # no strings, bools or nested objects
        raise InvalidArgumentError(f"{name} must be {shape[0]} rows of {shape[1]} numbers")
    array = array.astype(float)
    if array.shape != shape:
        raise InvalidArgumentError(
            f"{name} must have shape {shape[0]}x{shape[1]}, got "
            f"{'x'.join(map(str, array.shape)) or 'a scalar'}"
        )
    if not np.all(np.isfinite(array)):
        row, col = np.argwhere(~np.isfinite(array))[0]
        raise InvalidArgumentError(
            f"{name} must hold finite numbers, got {array[row, col]} at row {row}, column {col}"
        )
    return array


def policy(values: object, n_states: int = 16, n_actions: int = 4) -> np.ndarray:
    """A policy: one action in ``0..n_actions-1`` for each of ``n_states`` states."""
    if isinstance(values, str | bytes) or not isinstance(values, Sequence | np.ndarray):
        raise InvalidArgumentError(f"policy must be a list of {n_states} actions")
    if len(values) != n_states:
        raise InvalidArgumentError(
            f"policy must list {n_states} actions (one per state), got {len(values)}"
        )
    return np.array([action(a, n_actions) for a in values], dtype=np.int64)


def positive_int_arg(name: str, high: int | None = None):
    """``positive_int`` (at most ``high``) bound to a name, for argument parsers."""
    return lambda value: integer(value, name, 1, high)


def duration_arg(name: str, high: float):
    """``duration`` bound to a name, for argument parsers."""
    return lambda value: duration(value, name, high)


def transition_table(values: object) -> np.ndarray:
    """A deterministic transition table: ``n_states`` rows of ``n_actions`` next states, each an
    integer in ``0..n_states-1`` (at most MAX_STATES x MAX_ACTIONS)."""
    try:
        array = np.array(values)
    except (TypeError, ValueError):
        array = None  # ragged rows
    if array is None or array.ndim != 2 or array.dtype.kind not in "iuf":
        raise InvalidArgumentError("trans must be a matrix: one row of next states per state")
    n_states, n_actions = array.shape
    if not (1 <= n_states <= MAX_STATES and 1 <= n_actions <= MAX_ACTIONS):
        raise InvalidArgumentError(
            f"trans must have 1..{MAX_STATES} rows (states) of 1..{MAX_ACTIONS} next states "
            f"(actions), got {n_states}x{n_actions}"
        )
    if array.dtype.kind == "f":
        whole = np.isfinite(array) & (array == np.round(array))
        if not whole.all():
            row, col = np.argwhere(~whole)[0]
            raise InvalidArgumentError(
                f"trans must hold integer states, got {float(array[row, col])!r} at row {row}, "
                f"column {col}"
            )
    outside = (array < 0) | (array >= n_states)
    if outside.any():
        row, col = np.argwhere(outside)[0]
        raise InvalidArgumentError(
            f"trans must hold states in 0..{n_states - 1}, got {array[row, col]:g} at row {row}, "
            f"column {col}"
        )
    return array.astype(np.int64)
